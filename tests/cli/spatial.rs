//! End-to-end tests of the URDF (spatial) robots: `ffsr eval --robot FILE.urdf`,
//! `ffsr base-motion`, and `ffsr plan` with a URDF scenario.

use super::common::{data, example, fails_with, ffsr, floats, json};
use serde_json::Value;

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}

#[test]
fn eval_ur5_on_satellite_matches_the_library() {
    let robot = data("ur5_on_satellite.urdf");
    let v = json(&[
        "eval",
        "--robot",
        &robot,
        "--joints",
        "10,-60,80,-30,45,20",
        "--base-orientation",
        "0.5,0.5,-0.5,0.5",
        "--ee-frame",
        "tool0",
        "--format",
        "json",
    ]);
    let text = std::fs::read_to_string(&robot).unwrap();
    let lib = ffsr::spatial::robot_from_urdf(&text, Some("tool0")).unwrap();
    let q: Vec<f64> =
        [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].iter().map(|d| d.to_radians()).collect();
    let r0 =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.5, 0.5, -0.5, 0.5));
    let k = lib.kinematics(&r0, &q).unwrap();
    assert_eq!(v["ee_frame"], "tool0");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
    for (name, m) in [
        ("jacobian", &k.jacobian),
        ("jacobian_base", &k.jacobian_base),
        ("base_velocity_map", &k.base_velocity_map),
    ] {
        let rows = matrix(&v[name]);
        assert_eq!(rows.len(), 6, "{name}");
        for (r, row) in rows.iter().enumerate() {
            assert_eq!(row.len(), 6);
            for (c, x) in row.iter().enumerate() {
                assert!(close(*x, m[(r, c)]), "{name}[{r}][{c}]: {x} vs {}", m[(r, c)]);
            }
        }
    }
    assert!(close(v["kappa"].as_f64().unwrap(), k.kappa));
    let p = floats(&v["pose"]["position"]);
    for (a, b) in p.iter().zip(k.ee_pose.translation.vector.iter()) {
        assert!(close(*a, *b));
    }
    let o = floats(&v["pose"]["orientation_wxyz"]);
    assert!(o[0] >= 0.0 && ((o.iter().map(|x| x * x).sum::<f64>()) - 1.0).abs() < 1e-12);
    let b = floats(&v["base_pose"]["orientation_wxyz"]);
    assert!((b[0] - 0.5).abs() < 1e-15 && (b[2] + 0.5).abs() < 1e-15);
    assert!(floats(&v["com"]).iter().all(|c| c.abs() < 1e-12));
    assert_eq!(v["joints"].as_array().unwrap().len(), 6);
    assert_eq!(v["joints"][1]["value"], -60.0);
}

#[test]
fn eval_planar_paper_urdf_reproduces_planar_eval() {
    let planar =
        json(&["eval", "--base-attitude", "18", "--joints", "-35,27,-5", "--format", "json"]);
    let (s, c) = (9f64.to_radians().sin(), 9f64.to_radians().cos());
    let q = format!("{c},0,0,{s}"); // 18° about z
    let spatial = json(&[
        "eval",
        "--robot",
        &data("paper_planar.urdf"),
        "--joints",
        "-35,27,-5",
        "--base-orientation",
        &q,
        "--ee-frame",
        "ee",
        "--format",
        "json",
    ]);
    let jp = matrix(&planar["jacobian"]);
    let js = matrix(&spatial["jacobian"]);
    for col in 0..3 {
        for (srow, prow) in [(2, 0), (3, 1), (4, 2)] {
            let (a, b) = (js[srow][col], jp[prow][col]);
            assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "[{srow}][{col}] {a} vs {b}");
        }
        for srow in [0, 1, 5] {
            assert!(js[srow][col].abs() < 1e-12);
        }
    }
    let p = floats(&spatial["pose"]["position"]);
    assert!((p[0] - planar["pose"]["x"].as_f64().unwrap()).abs() < 1e-12);
    assert!((p[1] - planar["pose"]["y"].as_f64().unwrap()).abs() < 1e-12);
    let kp = planar["kappa"].as_f64().unwrap();
    assert!((spatial["kappa"].as_f64().unwrap() - kp).abs() < 1e-10 * kp);
}

#[test]
fn eval_text_output_for_urdf() {
    let out =
        ffsr(&["eval", "--robot", &data("ur5_on_satellite.urdf"), "--joints", "0,-90,90,0,90,0"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("end-effector 'wrist_3_link'"), "{text}");
    assert!(text.contains("κ = "), "{text}");
}

#[test]
fn eval_urdf_errors_name_the_cause() {
    let robot = data("ur5_on_satellite.urdf");
    fails_with(&["eval", "--robot", &robot, "--base-orientation", "1,1,0,0"], "unit quaternion");
    fails_with(&["eval", "--robot", &robot, "--base-orientation", "1,0,0"], "needs 4");
    fails_with(&["eval", "--robot", &robot, "--joints", "1,2,3"], "shoulder_pan_joint");
    fails_with(&["eval", "--robot", &robot, "--joints", "1,2,3,4,5,nan"], "finite");
    fails_with(&["eval", "--robot", &robot, "--base-attitude", "3"], "--base-orientation");
    fails_with(&["eval", "--robot", &robot, "--ee-frame", "nope"], "'nope'");
    fails_with(&["eval", "--ee-frame", "x"], "URDF");
    fails_with(&["eval", "--robot", "/no/such.urdf"], "robot file /no/such.urdf does not exist");
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("branch.urdf");
    let link = |n: &str| {
        format!(
            "<link name=\"{n}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        )
    };
    let joint = |n: &str, c: &str| {
        format!(
            "<joint name=\"{n}\" type=\"revolute\"><parent link=\"b\"/><child link=\"{c}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    };
    std::fs::write(
        &bad,
        format!(
            "<robot name=\"t\">{}{}{}{}{}</robot>",
            link("b"),
            link("x"),
            link("y"),
            joint("jx", "x"),
            joint("jy", "y")
        ),
    )
    .unwrap();
    fails_with(&["eval", "--robot", bad.to_str().unwrap()], "branching");
    std::fs::write(&bad, "<robot name=\"t\"><link name=\"b\">").unwrap();
    fails_with(&["eval", "--robot", bad.to_str().unwrap()], "invalid URDF");
}

/// A closed joint loop for the UR5 (degrees, degrees/s) over `period` s, `k` + 1 samples;
/// `reverse` writes the same loop backwards in time.
fn loop_csv(period: f64, k: usize, reverse: bool) -> String {
    let w = std::f64::consts::TAU / period;
    let q0 = [0.0, -60.0, 80.0, -30.0, 45.0, 20.0];
    let amp = [30.0, 20.0, -25.0, 40.0, -30.0, 35.0];
    let mut rows = vec!["t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6".to_string()];
    for j in 0..=k {
        let t = period * j as f64 / k as f64;
        let tp = if reverse { period - t } else { t };
        let (s, c) = (w * tp).sin_cos();
        let sign = if reverse { -1.0 } else { 1.0 };
        let mut row = vec![t];
        row.extend((0..6).map(|i| q0[i] + amp[i] * if i % 2 == 0 { 1.0 - c } else { s }));
        row.extend((0..6).map(|i| sign * amp[i] * w * if i % 2 == 0 { s } else { c }));
        rows.push(row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","));
    }
    rows.join("\n") + "\n"
}

#[test]
fn base_motion_closed_loop_and_its_reverse() {
    let dir = tempfile::tempdir().unwrap();
    let (fwd, back) = (dir.path().join("fwd.csv"), dir.path().join("back.csv"));
    std::fs::write(&fwd, loop_csv(4.0, 40, false)).unwrap();
    std::fs::write(&back, loop_csv(4.0, 40, true)).unwrap();
    let robot = data("ur5_on_satellite.urdf");
    let out = dir.path().join("out");
    let v = json(&[
        "base-motion",
        "--robot",
        &robot,
        "--joint-path",
        fwd.to_str().unwrap(),
        "--step",
        "0.01",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let net = v["net_rotation_deg"].as_f64().unwrap();
    assert!(net > 1.0, "a joint loop turns the base: {net}°");
    assert!(v["momentum_residual"]["linear_kg_m_s"].as_f64().unwrap() < 1e-10);
    assert!(v["momentum_residual"]["angular_kg_m2_s"].as_f64().unwrap() < 1e-10);
    assert!(v["error_estimate"]["rotation_deg"].as_f64().unwrap() < 1e-7);
    assert_eq!(v["samples"], 41);
    let end = floats(&v["final_base_pose"]["orientation_wxyz"]);
    let arg = end.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",");
    let r = json(&[
        "base-motion",
        "--robot",
        &robot,
        "--joint-path",
        back.to_str().unwrap(),
        "--step",
        "0.01",
        "--base-orientation",
        &arg,
        "--format",
        "json",
    ]);
    let home = floats(&r["final_base_pose"]["orientation_wxyz"]);
    // Angle between home and identity: 2 acos(|w|).
    let angle = 2.0 * home[0].abs().min(1.0).acos();
    assert!(angle < 1e-9, "{angle}");
    let p0 = floats(&v["start_base_pose"]["position"]);
    let p1 = floats(&r["final_base_pose"]["position"]);
    let d: f64 = p0.iter().zip(&p1).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    assert!(d < 1e-9, "{d}");
    // The per-sample file: header and one row per sample, ending at the final pose.
    let csv = std::fs::read_to_string(out.join("base_motion.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("t,base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz,ee_x"));
    assert_eq!(lines.len(), 42);
    let last: Vec<f64> = lines[41].split(',').map(|x| x.parse().unwrap()).collect();
    // (serde_json's default float parser may be 1 ulp off the shortest round-trip text.)
    assert!(last[4..8].iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-15), "{last:?} vs {end:?}");
}

#[test]
fn base_motion_errors_name_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let robot = data("ur5_on_satellite.urdf");
    let csv = dir.path().join("p.csv");
    let run = |text: &str, needle: &str| {
        std::fs::write(&csv, text).unwrap();
        fails_with(
            &["base-motion", "--robot", &robot, "--joint-path", csv.to_str().unwrap()],
            needle,
        );
    };
    run("0,1,2,3\n", "expected 13 columns");
    run(
        "t,q\n0,0,0,0,0,0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0,0,0,0,0,x\n",
        "line 3: column 13 'x' is not a finite number",
    );
    run("0,0,0,0,0,0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0,0,0,0,0,0\n", "increase strictly");
    run("0,0,0,0,0,0,0,0,0,0,0,0,0\n", "at least 2 samples");
    let good = dir.path().join("good.csv");
    std::fs::write(&good, loop_csv(1.0, 4, false)).unwrap();
    let g = good.to_str().unwrap();
    fails_with(&["base-motion", "--robot", "paper", "--joint-path", g], "URDF");
    fails_with(&["base-motion", "--robot", &robot, "--joint-path", g, "--step", "0"], "--step");
    fails_with(
        &["base-motion", "--robot", &robot, "--joint-path", "/no/such.csv"],
        "joint path /no/such.csv does not exist",
    );
}

fn scenario_file(dir: &std::path::Path, method: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("../tests/data/ur5_on_satellite.urdf", &data("ur5_on_satellite.urdf"))
        .replace("[method]\nname = \"dls\"\n", &format!("[method]\nname = \"{method}\"\n"));
    let file = dir.join(format!("{method}.toml"));
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn plan_urdf_none_stops_at_the_wrist_singularity_and_dls_passes() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), "dls");
    let (none_out, dls_out) = (dir.path().join("none"), dir.path().join("dls"));
    let f = file.to_str().unwrap();
    let none = json(&[
        "plan",
        "--scenario",
        f,
        "--method",
        "none",
        "--step",
        "0.01",
        "--out",
        none_out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let dls = json(&[
        "plan",
        "--scenario",
        f,
        "--step",
        "0.01",
        "--out",
        dls_out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(none["method"], "none");
    assert_eq!(none["completed"], false);
    assert!(none["singular_at"].as_f64().unwrap() > 1.0);
    assert_eq!(dls["method"], "dls");
    assert_eq!(dls["completed"], true);
    assert!(dls["min_kappa"].as_f64().unwrap() < 0.003, "the path passes below κ0");
    // DLS trades accuracy near the singularity: millimetres and tenths of a degree here.
    assert!(dls["max_tracking_error"]["position_m"].as_f64().unwrap() < 0.02);
    assert!(dls["max_tracking_error"]["orientation_deg"].as_f64().unwrap() < 0.5);
    // The closed loop recovers once past the singular region.
    assert!(dls["final_error"]["position_m"].as_f64().unwrap() < 1e-4);
    for key in [
        "total_time",
        "path_duration",
        "max_joint_rate_deg_s",
        "records",
        "settings",
        "final_base_pose",
    ] {
        assert!(!dls[key].is_null(), "{key}");
    }
    // trajectory.csv: the columns, and its numbers agree with an independent
    // evaluation of the recorded state (library kinematics at the recorded base orientation
    // and joints).
    let csv = std::fs::read_to_string(dls_out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let want: Vec<String> = ["t"]
        .into_iter()
        .map(String::from)
        .chain((1..=6).map(|i| format!("q{i}_deg")))
        .chain((1..=6).map(|i| format!("qd{i}_deg_s")))
        .chain(
            ["base", "ee", "desired"]
                .iter()
                .flat_map(|p| ["x", "y", "z", "qw", "qx", "qy", "qz"].map(|c| format!("{p}_{c}"))),
        )
        .chain(["kappa", "error_position_m", "error_orientation_deg", "damping"].map(String::from))
        .chain((1..=6).map(|i| format!("torque{i}_nm")))
        .collect();
    assert_eq!(header, want);
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len() as u64, dls["records"].as_u64().unwrap());
    assert_eq!(rows.len(), 1001);
    let text = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let robot = ffsr::spatial::robot_from_urdf(&text, Some("tool0")).unwrap();
    for row in rows.iter().step_by(97) {
        let q: Vec<f64> = row[1..7].iter().map(|d| d.to_radians()).collect();
        let r0 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            row[16], row[17], row[18], row[19],
        ));
        let k = robot.kinematics(&r0, &q).unwrap();
        let p = k.ee_pose.translation.vector;
        assert!((p - nalgebra::Vector3::new(row[20], row[21], row[22])).norm() < 1e-12);
        assert!((k.kappa - row[34]).abs() <= 1e-12 * k.kappa.max(1e-9));
        let err = (nalgebra::Vector3::new(row[27], row[28], row[29]) - p).norm();
        assert!((err - row[35]).abs() < 1e-12);
    }
    assert!(dls_out.join("tracking.png").exists() && dls_out.join("tracking.svg").exists());
}

#[test]
fn plan_urdf_scenario_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), "dls");
    let f = file.to_str().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    fails_with(
        &["plan", "--scenario", f, "--method", "timescale", "--out", o],
        "timescale is not available",
    );
    fails_with(&["plan", "--scenario", f, "--integrator", "euler", "--out", o], "rk4");
    let edit = |from: &str, to: &str| {
        let t = std::fs::read_to_string(&file).unwrap().replace(from, to);
        let g = dir.path().join("edited.toml");
        std::fs::write(&g, t).unwrap();
        g.to_str().unwrap().to_string()
    };
    fails_with(
        &["plan", "--scenario", &edit("threshold = 0.003\n", ""), "--out", o],
        "method.threshold",
    );
    fails_with(
        &["plan", "--scenario", &edit("step = 0.001", "step = 0.001\ncolour = 1"), "--out", o],
        "colour",
    );
    fails_with(
        &["plan", "--scenario", &edit("110.0, 30.0, 0.0]", "110.0, 30.0]"), "--out", o],
        "initial.joints_deg needs 6",
    );
    fails_with(&["plan", "--scenario", &edit("t = 10.0", "t = -1.0"), "--out", o], "waypoint 1");
    fails_with(
        &[
            "plan",
            "--scenario",
            &edit(
                "displacement = [-0.04, 0.0, 0.0]",
                "displacement = [-0.04, 0.0, 0.0], position = [0.0, 0.0, 0.0]",
            ),
            "--out",
            o,
        ],
        "not both",
    );
}
