//! End-to-end tests of the URDF (spatial) robots: `ffsr eval --robot FILE.urdf`,
//! `ffsr base-motion`, and `ffsr plan` with a URDF scenario.

use serde_json::Value;
use std::process::Command;

fn ffsr(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = ffsr(args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}

/// Exit code 2 and a message on stderr containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = ffsr(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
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
    fails_with(&["eval", "--robot", "/no/such.urdf"], "cannot read robot file");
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
