//! A user's own scenario start to finish: path primitives (arc, screw, CSV), reachability up
//! front, and studies of the user's robot (`ffsr study --robot`).

use super::common::{Csv, example, fails_with, ffsr, read_json};
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn an_arc_scenario_tracks_its_circle_and_a_csv_of_it_replays() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("arc");
    let o = out.to_str().unwrap();
    let r =
        ffsr(&["plan", "--scenario", &example("smallsat-arc.toml"), "--method", "dls", "--out", o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = Csv::trajectory(&out);
    // The desired positions lie on the circle about (-0.42, 3.03) through the start, and the
    // speed along it is the trapezoid's (cruise 0.1 m/s between the 1 s ramps).
    let (x0, y0) = (csv.num(0, "desired_x"), csv.num(0, "desired_y"));
    let radius = (x0 + 0.42).hypot(y0 - 3.03);
    for row in 0..csv.rows.len() {
        let (x, y) = (csv.num(row, "desired_x"), csv.num(row, "desired_y"));
        assert!(((x + 0.42).hypot(y - 3.03) - radius).abs() < 1e-12, "row {row}");
    }
    let t = csv.nums("t");
    let k = t.iter().position(|&v| (v - 5.0).abs() < 1e-9).unwrap();
    let chord = (csv.num(k + 1, "desired_x") - csv.num(k - 1, "desired_x"))
        .hypot(csv.num(k + 1, "desired_y") - csv.num(k - 1, "desired_y"));
    assert!((chord / (t[k + 1] - t[k - 1]) - 0.1).abs() < 1e-5, "cruise speed");
    // The same path as a CSV file (every 10th sample): the knots are followed.
    let mut text = String::from("t,attitude_deg,x,y\n");
    for row in (0..csv.rows.len()).step_by(10) {
        let c = |name: &str| csv.rows[row][csv.col(name)].clone();
        text += &format!(
            "{},{},{},{}\n",
            c("t"),
            c("desired_attitude_deg"),
            c("desired_x"),
            c("desired_y")
        );
    }
    write(dir.path(), "arc.csv", &text);
    let scenario = std::fs::read_to_string(example("smallsat-arc.toml"))
        .unwrap()
        .replace("robot = \"smallsat.toml\"", &format!("robot = {:?}", example("smallsat.toml")));
    let arc_line = scenario.lines().find(|l| l.starts_with("arc = ")).unwrap().to_string();
    let from_csv = scenario.replace(&arc_line, "csv = \"arc.csv\"\ninterpolation = \"cubic\"");
    let file = write(dir.path(), "csv.toml", &from_csv);
    let out2 = dir.path().join("csv");
    let r =
        ffsr(&["plan", "--scenario", &file, "--method", "dls", "--out", out2.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let replay = Csv::trajectory(&out2);
    for row in (0..csv.rows.len()).step_by(10) {
        for c in ["desired_x", "desired_y"] {
            assert!((replay.num(row, c) - csv.num(row, c)).abs() < 1e-12, "row {row} {c}");
        }
    }
    // A bad cell is named by its line and column.
    let second = text.lines().nth(1).unwrap();
    write(dir.path(), "arc.csv", &text.replacen(second, &second.replacen(',', ",oops", 1), 1));
    fails_with(&["plan", "--scenario", &file, "--out", o], "path.csv line 2, column attitude_deg");
}

#[test]
fn a_path_leaving_the_workspace_of_a_four_link_arm_is_a_workspace_stop() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "robot = {:?}\nstep = 0.01\n[initial]\nbase_attitude_deg = 0.0\n\
         joints_deg = [20.0, -40.0, 50.0, -30.0]\n[path]\nx = {{ rate = 0.2, ramp = 0.5, duration = 5.0 }}\n\
         [method]\nname = \"dls\"\n",
        example("planar4.toml")
    );
    let file = write(dir.path(), "out.toml", &text);
    let out = dir.path().join("plan");
    let r = ffsr(&["plan", "--scenario", &file, "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "workspace");
    let reason = s["stop_reason"].as_str().unwrap();
    assert!(reason.starts_with("the desired pose at τ = "), "{reason}");
    let tau: f64 =
        reason["the desired pose at τ = ".len()..].split(' ').next().unwrap().parse().unwrap();
    assert!(tau > 0.5 && tau < 5.0, "{tau}");
    // Found before tracking: the plan holds its start only.
    assert_eq!(s["path_time"].as_f64(), Some(0.0));
    assert_eq!(s["records"].as_u64(), Some(1), "{s}");
}

#[test]
fn a_screw_path_of_the_ur5_stays_on_its_helix() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("\"../tests/data/", &format!("\"{}/tests/data/", env!("CARGO_MANIFEST_DIR")))
        .replace("step = 0.001", "step = 0.01");
    let wp = text.lines().find(|l| l.starts_with("waypoints = ")).unwrap().to_string();
    let screw = "screw = { axis_point = [0.3, 0.1, 0.0], axis = [0.0, 0.0, 1.0], sweep_deg = 30.0, \
                 advance = 0.02, duration = 4.0, ramp = 1.0 }";
    let file = write(dir.path(), "screw.toml", &text.replace(&wp, screw));
    let out = dir.path().join("screw");
    let r = ffsr(&["plan", "--scenario", &file, "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = Csv::trajectory(&out);
    let r0 = (csv.num(0, "desired_x") - 0.3).hypot(csv.num(0, "desired_y") - 0.1);
    let z0 = csv.num(0, "desired_z");
    let last = csv.rows.len() - 1;
    for row in 0..csv.rows.len() {
        let r = (csv.num(row, "desired_x") - 0.3).hypot(csv.num(row, "desired_y") - 0.1);
        assert!((r - r0).abs() < 1e-12, "row {row}: off the helix by {}", r - r0);
    }
    assert!((csv.num(last, "desired_z") - z0 - 0.02).abs() < 1e-12, "the advance");
    fails_with(
        &[
            "plan",
            "--scenario",
            &write(dir.path(), "bad.toml", &text.replace(&wp, &screw.replace("1.0 }", "3.0 }"))),
            "--out",
            out.to_str().unwrap(),
        ],
        "path.screw.ramp must be in [0, duration/2]",
    );
}

#[test]
fn a_study_of_the_users_robot_records_it_in_every_case() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = out.to_str().unwrap();
    let robot = example("smallsat.toml");
    let args = ["study", "--robot", &robot, "--cases", "4", "--methods", "dls,qsm"];
    let r = ffsr(&[&args[..], &["--duration", "2,20", "--out", o]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("4 cases of robot smallsat-150"));
    let robot_text = std::fs::read_to_string(&robot).unwrap();
    let mass = |t: &str| t.contains("mass = 150.0") && t.contains("inertia = 25.0");
    assert!(mass(&robot_text));
    for i in 0..4 {
        let case = std::fs::read_to_string(out.join(format!("cases/{i:04}.toml"))).unwrap();
        assert!(case.contains("name = \"smallsat-150\"") && mass(&case), "case {i}");
        // The case replays as a scenario of that robot.
        let replay = dir.path().join(format!("replay{i}"));
        let file = out.join(format!("cases/{i:04}.toml"));
        let p = ffsr(&[
            "plan",
            "--scenario",
            file.to_str().unwrap(),
            "--method",
            "dls",
            "--out",
            replay.to_str().unwrap(),
        ]);
        assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    }
    let summary = read_json(&out.join("summary.json"));
    let text = summary.to_string();
    assert!(text.contains("smallsat-150") && text.contains("\"duration_s\":[2.0,20.0]"), "{text}");
    // Sharded runs of the family merge to the same files.
    let mut shards = Vec::new();
    for k in 0..2 {
        let d = dir.path().join(format!("shard{k}"));
        let shard = format!("{k}/2");
        let r = ffsr(
            &[&args[..], &["--duration", "2,20", "--shard", &shard, "--out", d.to_str().unwrap()]]
                .concat(),
        );
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    let r = ffsr(&[
        "study",
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in ["cases.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f}"
        );
    }
    fails_with(
        &["study", "--robot", &example("planar4.toml"), "--cases", "2", "--out", o],
        "--robot needs three links",
    );
    fails_with(
        &["study", "--duration", "1,5", "--cases", "2", "--out", o],
        "--duration must be LO,HI",
    );
    fails_with(
        &["study", "--joint-motion-deg", "500", "--cases", "2", "--out", o],
        "--joint-motion-deg must be in",
    );
}
