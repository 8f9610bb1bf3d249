//! The contract of `ffsr plan` with a URDF (spatial) scenario: work budgets and ranges checked
//! up front, typed stops instead of `completed: true` with metres of error, declared joint
//! limits, and the output-folder rules of the planar `plan`.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn ffsr(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = ffsr(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Exit code 2, `error: …` on stderr containing `needle`, quickly (no work before the check).
fn fails_with(args: &[&str], needle: &str) {
    let start = Instant::now();
    let out = ffsr(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
    assert!(start.elapsed() < Duration::from_secs(20), "{args:?} took {:?}", start.elapsed());
}

/// The UR5 example with the robot path made absolute, `edit` applied, written to `dir`.
fn scenario(dir: &Path, name: &str, edit: &dyn Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(format!(
        "{}/examples/ur5_satellite.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("../tests/data/ur5_on_satellite.urdf", &data("ur5_on_satellite.urdf"));
    let file = dir.join(name);
    std::fs::write(&file, edit(text)).unwrap();
    file.to_str().unwrap().to_string()
}

fn plan(f: &str, out: &Path, extra: &[&str]) -> Value {
    let mut args =
        vec!["plan", "--scenario", f, "--out", out.to_str().unwrap(), "--format", "json"];
    args.extend_from_slice(extra);
    json(&args)
}

fn names(p: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(p)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn budgets_and_ranges_are_checked_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario(dir.path(), "s.toml", &|t| t);
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    let run = |extra: &[&str], needle: &str| {
        let mut args = vec!["plan", "--scenario", &f, "--out", o];
        args.extend_from_slice(extra);
        fails_with(&args, needle);
    };
    run(&["--step", "1e-7"], "--step gives");
    // Just past the budget: 10 s at 4.999e-5 s is 200 040 steps (at most 200 000).
    run(&["--step", "4.999e-5"], "at most 200000");
    run(&["--feedback-gain", "1.000001e6"], "--feedback-gain must be a number in [0, 1e6]");
    run(&["--step", "1e-300"], "--step gives");
    run(&["--step", "11"], "--step must not exceed the path length");
    run(&["--step", "0"], "--step must be");
    run(&["--feedback-gain", "1e300"], "--feedback-gain must be a number in [0, 1e6]");
    run(&["--feedback-gain", "-1"], "--feedback-gain");
    let edited = |name: &str, from: &str, to: &str| {
        let (from, to) = (from.to_string(), to.to_string());
        scenario(dir.path(), name, &move |t: String| {
            assert!(t.contains(&from), "{from}");
            t.replace(&from, &to)
        })
    };
    let cases = [
        ("t = 10.0", "t = 1e5", "step gives"),
        ("t = 10.0", "t = 1e9", "waypoint 1: t must be"),
        ("t = 10.0", "t = 1e300", "waypoint 1: t must be"),
        (
            "displacement = [-0.04, 0.0, 0.0]",
            "position = [1e300, 0.0, 0.0]",
            "waypoint 1: position",
        ),
        ("displacement = [-0.04, 0.0, 0.0]", "displacement = [1e300, 0, 0]", "displacement"),
        ("rotation_deg = [0.0, 0.0, 60.0]", "rotation_deg = [0.0, 0.0, 1e300]", "rotation_deg"),
        ("feedback_gain = 10.0", "feedback_gain = 1e300", "feedback_gain must be"),
        ("step = 0.001", "step = 1e-300", "step gives"),
        ("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 1e300", "max_joint_rate_deg_s"),
        ("110.0, 30.0, 0.0]", "110.0, 30.0, 1e300]", "initial.joints_deg[6]"),
        ("max_damping = 1e-3", "max_damping = 1e999", "max_damping"),
    ];
    for (i, (from, to, needle)) in cases.iter().enumerate() {
        let g = edited(&format!("e{i}.toml"), from, to);
        fails_with(&["plan", "--scenario", &g, "--out", o], needle);
    }
    assert!(!out.exists(), "a refused run writes nothing");
}

#[test]
fn paths_it_cannot_track_stop_typed_never_completed_with_metres_of_error() {
    let dir = tempfile::tempdir().unwrap();
    // An unreachable waypoint (100 m away): a workspace stop before tracking, the start only.
    let f = scenario(dir.path(), "far.toml", &|t| {
        t.replace("displacement = [-0.04, 0.0, 0.0]", "position = [100.0, 0.0, 0.0]")
    });
    let s = plan(&f, &dir.path().join("far"), &["--step", "0.01"]);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "workspace", "{}", s["stop_reason"]);
    assert_eq!(s["records"].as_u64(), Some(1));
    assert_eq!(s["total_time"].as_f64(), Some(0.0));
    // A diverging gain at a coarse step: a typed stop, quickly.
    let f = scenario(dir.path(), "s.toml", &|t| t);
    let start = Instant::now();
    let s = plan(&f, &dir.path().join("gain"), &["--step", "0.05", "--feedback-gain", "1e6"]);
    assert!(start.elapsed() < Duration::from_secs(20));
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "singular", "{}", s["stop_reason"]);
    assert!(s["max_joint_rate_deg_s"].as_f64().unwrap().is_finite());
    // A step as long as the path: one step, and the plan stays within the tracking tolerance
    // or stops typed.
    let s = plan(&f, &dir.path().join("long"), &["--step", "10"]);
    if s["completed"] == true {
        assert!(s["max_tracking_error"]["position_m"].as_f64().unwrap() <= 0.05);
    } else {
        assert!(s["stop_class"].is_string());
    }
}

#[test]
fn the_ur5_example_keeps_its_documented_behaviour() {
    let dir = tempfile::tempdir().unwrap();
    // The URDF's rate limits only (the example's 50 °/s is for qsm and lookahead).
    let f = scenario(dir.path(), "s.toml", &|t| t.replace("max_joint_rate_deg_s = 50.0\n", ""));
    let none = plan(&f, &dir.path().join("none"), &["--method", "none"]);
    assert_eq!(none["completed"], false);
    assert_eq!(none["stop_class"], "singular");
    // The step from 4.903 s would jump over the singular surface (det J_g changes sign).
    let at = none["singular_at"].as_f64().unwrap();
    assert!((at - 4.903).abs() < 5e-4, "{at}");
    assert!(none["stop_reason"].as_str().unwrap().contains("det J_g changed sign"));
    assert!(none["max_tracking_error"]["position_m"].as_f64().unwrap() < 1e-9);
    let dls = plan(&f, &dir.path().join("dls"), &[]);
    assert_eq!(dls["completed"], true, "{}", dls["stop_reason"]);
    assert!(dls["stop_class"].is_null());
    let e = dls["max_tracking_error"]["position_m"].as_f64().unwrap();
    assert!(e <= 9.2e-3 && e > 1e-3, "{e}");
    assert!(dls["limit_violations"].is_array());
    // The URDF's <limit velocity> are in the settings (wrist joints 3.2 rad/s).
    let rates = dls["settings"]["limits"]["joint_rates"].as_array().unwrap();
    assert!((rates[5].as_f64().unwrap() - 3.2f64.to_degrees()).abs() < 1e-9);
}

#[test]
fn declared_joint_limits_stop_or_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    // The wrist (joint 5) turns from 30° towards 0 on this path: a URDF range [20°, 360°]
    // for it ends the plan with a limit stop.
    let urdf = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let from = "<limit effort=\"28.0\" lower=\"-6.28318530718\" upper=\"6.28318530718\" \
                velocity=\"3.2\"/>\n    <dynamics damping=\"0.0\" friction=\"0.0\"/>\n  </joint>\n  \
                <link name=\"wrist_2_link\">";
    assert!(urdf.contains(from));
    let to = from.replace("lower=\"-6.28318530718\"", "lower=\"0.349065850399\"");
    let limited = dir.path().join("limited.urdf");
    std::fs::write(&limited, urdf.replace(from, &to)).unwrap();
    let f = scenario(dir.path(), "s.toml", &|t| {
        t.replace(&data("ur5_on_satellite.urdf"), limited.to_str().unwrap())
    });
    let s = plan(&f, &dir.path().join("range"), &["--step", "0.01"]);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "limit", "{}", s["stop_reason"]);
    assert!(s["stop_reason"].as_str().unwrap().contains("joint 5"));
    // A scenario joint-rate limit below what the path needs: reported, the plan completes.
    let f = scenario(dir.path(), "r.toml", &|t| {
        t.replace("step = 0.001", "step = 0.01")
            .replace("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 1")
    });
    let s = plan(&f, &dir.path().join("rate"), &[]);
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    let v = s["limit_violations"].as_array().unwrap();
    assert!(!v.is_empty());
    assert!(v.iter().all(|v| v["limit"] == "joint_rate" && v["bound"].as_f64() == Some(1.0)));
    // Initial joints outside a declared range are refused up front.
    let g = scenario(dir.path(), "bad.toml", &|t| {
        t.replace(&data("ur5_on_satellite.urdf"), limited.to_str().unwrap())
            .replace("-110.0, 30.0, 0.0]", "-110.0, 10.0, 0.0]")
    });
    let o = dir.path().join("bad");
    fails_with(&["plan", "--scenario", &g, "--out", o.to_str().unwrap()], "initial.joints_deg");
}

#[test]
fn output_folder_rules_are_the_planar_ones() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario(dir.path(), "s.toml", &|t| t);
    // A foreign folder is refused and left as it was.
    let foreign = dir.path().join("mine");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("summary.json"), "my notes").unwrap();
    fails_with(
        &["plan", "--scenario", &f, "--step", "0.05", "--out", foreign.to_str().unwrap()],
        "not written by ffsr",
    );
    assert_eq!(std::fs::read_to_string(foreign.join("summary.json")).unwrap(), "my notes");
    // No writing through a symbolic link.
    #[cfg(unix)]
    {
        let target = dir.path().join("elsewhere");
        std::fs::create_dir(&target).unwrap();
        let link = dir.path().join("link");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        fails_with(
            &["plan", "--scenario", &f, "--step", "0.05", "--out", link.to_str().unwrap()],
            "symbolic link",
        );
        assert!(names(&target).is_empty());
    }
    // A planar plan's folder is replaced whole: no stale planar figures beside the 6-D plan.
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    json(&["plan", "--step", "0.05", "--out", o, "--format", "json"]);
    assert!(names(&out).len() > 4, "{:?}", names(&out));
    let s = plan(&f, &out, &["--step", "0.05"]);
    let mut want: Vec<String> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .chain([".ffsr-output".to_string()])
        .collect();
    want.sort();
    assert_eq!(names(&out), want);
    // A failed run leaves the previous output untouched; a later planar run accepts the
    // spatial output (it carries the marker).
    let before: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    fails_with(&["plan", "--scenario", &f, "--step", "1e-9", "--out", o], "--step");
    let after: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    assert_eq!(before, after);
    json(&["plan", "--step", "0.05", "--out", o, "--format", "json"]);
    assert!(!names(&out).contains(&"tracking.png".to_string()));
    let leftovers: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(".ffsr-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
