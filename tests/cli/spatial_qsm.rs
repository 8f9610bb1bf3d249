//! `ffsr plan --method qsm|lookahead` with a URDF robot: the UR5 example through its wrist
//! singularity, the anthropomorphic arm through its shoulder singularity, the outputs and the
//! scenario fields.

use crate::common::{data, example, fails_with, floats, json, num, read_json};
use serde_json::Value;
use std::path::Path;

fn plan(scenario: &str, method: &str, out: &Path) -> Value {
    json(&[
        "plan",
        "--scenario",
        scenario,
        "--method",
        method,
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ])
}

/// The rows of trajectory.csv as (header, text cells).
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(String::from).collect()).collect())
}

/// The done-when bounds on a summary of the UR5 example (`pauses` reconfigurations during
/// tracking, `reconfiguration` and `total` the duration bounds).
fn check_summary(s: &Value, pauses: u64, reconfiguration: f64, total: f64) {
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert!(s["stop_class"].is_null());
    let r = s["reconfigurations"].as_array().unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(s["pauses"], pauses);
    let c = &r[0];
    assert!(num(&c["loop_closure_error"]["position_m"]) <= 1e-9);
    assert!(num(&c["loop_closure_error"]["orientation_deg"]).to_radians() <= 1e-9);
    assert!(num(&c["duration"]) <= reconfiguration, "{}", c["duration"]);
    assert_eq!(floats(&c["target_base_orientation_wxyz"]).len(), 4);
    assert!(num(&s["total_time"]) <= total, "{}", s["total_time"]);
    assert!(num(&s["max_tracking_error"]["position_m"]) <= 1e-9);
    assert!(num(&s["max_tracking_error"]["orientation_deg"]).to_radians() <= 1e-9);
    assert!(num(&s["min_kappa_tracking"]) >= 3e-3);
    assert!(num(&s["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-9));
    assert_eq!(s["settings"]["method"]["threshold"], 0.003);
}

#[test]
fn plan_ur5_qsm_reconfigures_once_and_tracks_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("qsm");
    let s = plan(&example("ur5_satellite.toml"), "qsm", &out);
    check_summary(&s, 1, 2.7, 12.7);
    let c = &s["reconfigurations"][0];
    assert_eq!(c["trigger"], "kappa");
    assert_eq!(c["sheet_change"], true);
    assert_eq!(read_json(&out.join("summary.json")), s);
    // trajectory.csv: `tau` and `phase` after `t`; the loop's rows are the reconfiguration.
    let (header, rows) = read_csv(&out.join("trajectory.csv"));
    assert_eq!(&header[..4], ["t", "tau", "phase", "q1_deg"]);
    assert_eq!(rows.len() as u64, s["records"].as_u64().unwrap());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let loop_rows: Vec<_> = rows.iter().filter(|r| r[2] == "reconfigure").collect();
    let steps = (num(&c["duration"]) / 0.001).round() as usize;
    assert_eq!(loop_rows.len(), steps - 1);
    assert!(loop_rows.iter().all(|r| r[1].parse::<f64>().unwrap() == num(&c["tau"])));
    for r in rows.iter().filter(|r| r[2] == "track") {
        let e: f64 = r[col("error_position_m")].parse().unwrap();
        assert!(e <= 1e-9, "{e}");
    }
    // Independent evaluation of recorded rows (tracking and loop): the library kinematics at
    // the recorded base orientation and joints give the recorded end-effector and κ.
    let text = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let robot = ffsr::spatial::robot_from_urdf(&text, Some("tool0")).unwrap();
    let (q1, qw, ex, kc) = (col("q1_deg"), col("base_qw"), col("ee_x"), col("kappa"));
    for r in rows.iter().step_by(211) {
        let v = |i: usize| r[i].parse::<f64>().unwrap();
        let q: Vec<f64> = (0..6).map(|i| v(q1 + i).to_radians()).collect();
        let r0 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            v(qw),
            v(qw + 1),
            v(qw + 2),
            v(qw + 3),
        ));
        let k = robot.kinematics(&r0, &q).unwrap();
        let p = k.ee_pose.translation.vector;
        assert!((p - nalgebra::Vector3::new(v(ex), v(ex + 1), v(ex + 2))).norm() < 1e-12);
        assert!((k.kappa - v(kc)).abs() <= 1e-12);
    }
    for f in ["tracking.png", "tracking.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

/// `--target` sets a URDF qsm plan's target as it does a planar one's (the summary's settings
/// record it), and is refused for another method.
#[test]
fn the_target_option_applies_to_urdf_qsm_plans() {
    let dir = tempfile::tempdir().unwrap();
    let ur5 = example("ur5_satellite.toml");
    let out = dir.path().join("max_kappa");
    let s = json(&[
        "plan",
        "--scenario",
        &ur5,
        "--method",
        "qsm",
        "--target",
        "max_kappa",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let default = plan(&ur5, "qsm", &dir.path().join("default"));
    assert_eq!(s["settings"]["method"]["target"], "max_kappa", "{}", s["settings"]);
    assert_eq!(default["settings"]["method"]["target"], "nearest", "{}", default["settings"]);
    let dls = dir.path().join("dls");
    let bad = [
        "plan",
        "--scenario",
        &ur5,
        "--method",
        "dls",
        "--target",
        "nearest",
        "--out",
        dls.to_str().unwrap(),
    ];
    fails_with(&bad, "--target is an option of method qsm, not of 'dls'");
    assert!(!dls.exists(), "no output for a refused plan");
}

/// `--method` between dls and qsm/lookahead carries the threshold κ0 over, both ways (the same
/// quantity); nothing else of the other method's table applies.
#[test]
fn method_overrides_between_dls_and_qsm_keep_the_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("../tests/data/ur5_on_satellite.urdf", &data("ur5_on_satellite.urdf"))
        .replace("step = 0.001", "step = 0.02");
    let dls_file = dir.path().join("dls.toml");
    std::fs::write(&dls_file, text.replace("threshold = 0.003", "threshold = 0.004")).unwrap();
    let qsm_file = dir.path().join("qsm.toml");
    let qsm_text = text
        .replace("name = \"dls\"", "name = \"lookahead\"")
        .replace("threshold = 0.003", "threshold = 0.005")
        .replace("max_damping = 1e-3\n", "");
    std::fs::write(&qsm_file, qsm_text).unwrap();
    let q = plan(dls_file.to_str().unwrap(), "qsm", &dir.path().join("q"));
    assert_eq!(q["settings"]["method"]["name"], "qsm");
    assert_eq!(q["settings"]["method"]["threshold"], 0.004, "{}", q["settings"]);
    let d = plan(qsm_file.to_str().unwrap(), "dls", &dir.path().join("d"));
    assert_eq!(d["settings"]["method"]["name"], "dls");
    assert_eq!(d["settings"]["method"]["threshold"], 0.005, "{}", d["settings"]);
    // The dls table's own damping is not carried into qsm, nor qsm's into dls: dls takes its
    // default damping.
    assert_eq!(d["settings"]["method"]["max_damping"], 1e-4, "{}", d["settings"]);
}

#[test]
fn plan_ur5_lookahead_reconfigures_at_the_start() {
    let dir = tempfile::tempdir().unwrap();
    let s = plan(&example("ur5_satellite.toml"), "lookahead", &dir.path().join("la"));
    check_summary(&s, 0, 3.7, 13.7);
    let c = &s["reconfigurations"][0];
    assert_eq!((num(&c["tau"]), num(&c["t_start"])), (0.0, 0.0));
    assert_eq!(c["trigger"], "preparatory");
    assert_eq!(c["future_clear"], true);
}

#[test]
fn plan_anthropomorphic_arm_through_its_shoulder_singularity() {
    let dir = tempfile::tempdir().unwrap();
    let s = plan(&data("anthro6_shoulder.toml"), "qsm", &dir.path().join("a"));
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert_eq!(s["reconfigurations"].as_array().unwrap().len(), 1);
    assert!(num(&s["max_tracking_error"]["position_m"]) <= 1e-9);
    assert!(num(&s["min_kappa_tracking"]) >= 1e-3);
    let none = plan(&data("anthro6_shoulder.toml"), "none", &dir.path().join("n"));
    assert_eq!(none["completed"], false);
}

#[test]
fn qsm_scenario_fields_are_checked_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("../tests/data/ur5_on_satellite.urdf", &data("ur5_on_satellite.urdf"));
    let qsm = base.replace("name = \"dls\"", "name = \"qsm\"").replace("max_damping = 1e-3\n", "");
    assert_ne!(qsm, base);
    let out = dir.path().join("o");
    let run = |text: &str, needle: &str| {
        let f = dir.path().join("s.toml");
        std::fs::write(&f, text).unwrap();
        fails_with(
            &["plan", "--scenario", f.to_str().unwrap(), "--out", out.to_str().unwrap()],
            needle,
        );
        assert!(!out.exists(), "no output on an error");
    };
    let with = |line: &str| qsm.replace("threshold = 0.003", &format!("threshold = 0.003\n{line}"));
    run(
        &with("target = \"max\""),
        "method.target must be one of max_kappa, nearest, lookahead, got 'max'",
    );
    run(&with("harmonics = 0"), "method.harmonics");
    run(&with("quadrature_steps = 100000"), "method.quadrature_steps");
    run(&with("screened = 100000"), "method.screened");
    run(&with("screen_dt = 5.0"), "method.screen_dt");
    run(&with("max_rotation_deg = 180.0"), "method.max_rotation_deg");
    run(&with("time_scaling = \"fast\""), "method.time_scaling");
    run(&with("max_damping = 1e-3"), "do not belong to method qsm");
    run(&qsm.replace("threshold = 0.003\n", ""), "method.threshold");
    run(
        &base.replace("max_damping = 1e-3", "max_damping = 1e-3\ntarget = \"nearest\""),
        "method.target belongs to methods qsm and lookahead",
    );
}
