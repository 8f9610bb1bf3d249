//! End-to-end tests of the spatial dynamics and exports: `ffsr export --robot X.urdf`
//! (MJCF, welded URDF) and the torque columns and limit check of a spatial plan.
//! (MuJoCo's own view of the exported model: python/tests/test_mujoco_spatial.py.)

use serde_json::Value;
use std::process::Command;

fn ffsr(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().unwrap()
}

fn stdout(args: &[&str]) -> String {
    let out = ffsr(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Exit code 2 and a message on stderr containing `needle`.
fn fails_with(args: &[&str], needle: &str) {
    let out = ffsr(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
}

#[test]
fn welded_urdf_export_reads_back_as_the_same_robot() {
    let path = data("ur5_on_satellite.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let welded = stdout(&[
        "export",
        "--robot",
        &path,
        "--ee-frame",
        "tool0",
        "--format",
        "urdf",
        "--out",
        "-",
    ]);
    let a = ffsr::spatial::robot_from_urdf(&text, Some("tool0")).unwrap();
    let b = ffsr::spatial::robot_from_urdf(&welded, Some("tool0")).unwrap();
    // One link per body (the fixed links merged) and the end-effector frame.
    assert_eq!(welded.matches("<link ").count(), a.dof() + 2);
    assert_eq!(welded.matches("type=\"fixed\"").count(), 1);
    for (x, y) in a.bodies().iter().zip(b.bodies()) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.mass.mass, y.mass.mass);
        assert!((x.mass.com - y.mass.com).norm() < 1e-15, "{}", x.name);
        assert!((x.mass.inertia - y.mass.inertia).norm() < 1e-15, "{}", x.name);
    }
    assert_eq!(
        ffsr::spatial::urdf_joint_limits(&text, &a).unwrap(),
        ffsr::spatial::urdf_joint_limits(&welded, &b).unwrap()
    );
    let r0 = nalgebra::UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
    for q in [[0.1, -1.2, 1.5, -2.0, 0.5, 0.3], [2.0, 0.3, -0.4, 1.0, -1.5, 2.5]] {
        let (ka, kb) = (a.kinematics(&r0, &q).unwrap(), b.kinematics(&r0, &q).unwrap());
        let d = (&ka.jacobian - &kb.jacobian).amax();
        assert!(d < 1e-14, "J_g differs by {d:e}");
        assert!((ka.ee_pose.translation.vector - kb.ee_pose.translation.vector).norm() < 1e-14);
        assert!(ka.ee_pose.rotation.angle_to(&kb.ee_pose.rotation) < 1e-14);
    }
}

#[test]
fn mjcf_export_has_a_free_base_full_inertias_and_the_site() {
    let path = data("ur5_on_satellite.urdf");
    let x = stdout(&[
        "export",
        "--robot",
        &path,
        "--ee-frame",
        "tool0",
        "--format",
        "mjcf",
        "--out",
        "-",
    ]);
    assert_eq!(x.matches("<freejoint").count(), 1);
    assert_eq!(x.matches("type=\"hinge\"").count(), 6);
    assert_eq!(x.matches("fullinertia=").count(), 7);
    assert_eq!(x.matches("<site name=\"end_effector\"").count(), 1);
    assert!(x.contains("gravity=\"0 0 0\"") && x.contains("contact=\"disable\""));
    assert!(x.contains("range=\"-3.14159265359 3.14159265359\""), "the elbow's URDF range");
    // The paper robot in URDF has rods with a zero principal moment: MuJoCo would refuse it.
    fails_with(
        &["export", "--robot", &data("paper_planar.urdf"), "--format", "mjcf", "--out", "-"],
        "link 'l1'",
    );
    fails_with(&["export", "--ee-frame", "tool0", "--format", "mjcf", "--out", "-"], "URDF robots");
    // The verbatim UR5's root link is `world`, MuJoCo's name for its world body.
    let x =
        stdout(&["export", "--robot", &data("ur5_robot.urdf"), "--format", "mjcf", "--out", "-"]);
    assert!(!x.contains("<body name=\"world\"") && x.contains("<body name=\"world_link\">"));
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    (header, rows)
}

#[test]
fn plan_torques_are_the_library_dynamics_and_the_effort_limit_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    // The UR5 with a wrist-1 effort limit below what the plan needs.
    let text = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let tight = text.replacen("effort=\"28.0\"", "effort=\"0.5\"", 1);
    assert_ne!(tight, text);
    std::fs::write(dir.path().join("ur5.urdf"), &tight).unwrap();
    // The URDF's limits only (the example's 50 °/s is for qsm and lookahead).
    let scenario = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("../tests/data/ur5_on_satellite.urdf", "ur5.urdf")
        .replace("max_joint_rate_deg_s = 50.0\n", "");
    std::fs::write(dir.path().join("s.toml"), scenario).unwrap();
    let out = dir.path().join("out");
    let s = dir.path().join("s.toml");
    let summary: Value = serde_json::from_str(&stdout(&[
        "plan",
        "--scenario",
        s.to_str().unwrap(),
        "--step",
        "0.02",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]))
    .unwrap();
    let (header, rows) = read_csv(&out.join("trajectory.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let tau: Vec<usize> = (1..=6).map(|i| col(&format!("torque{i}_nm"))).collect();
    let robot = ffsr::spatial::robot_from_urdf(&tight, Some("tool0")).unwrap();
    // An interior record: q̈ by the central difference of the recorded rates.
    let k = rows.len() / 3;
    let get = |r: usize, p: &str| -> Vec<f64> {
        (1..=6)
            .map(|i| {
                rows[r][col(&format!("{p}{i}_deg{}", if p == "q" { "" } else { "_s" }))]
                    .to_radians()
            })
            .collect()
    };
    let (q, qd) = (get(k, "q"), get(k, "qd"));
    let dt = rows[k + 1][0] - rows[k - 1][0];
    let qdd: Vec<f64> =
        get(k + 1, "qd").iter().zip(get(k - 1, "qd")).map(|(a, b)| (a - b) / dt).collect();
    let want = robot.inverse_dynamics(&q, &qd, &qdd).unwrap().torques;
    for i in 0..6 {
        let got = rows[k][tau[i]];
        assert!(
            (got - want[i]).abs() <= 1e-9 * want[i].abs().max(1e-6),
            "joint {i}: {got} vs {}",
            want[i]
        );
    }
    // Peaks are the columns' maxima.
    let peaks: Vec<f64> = summary["joint_torque_peaks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for i in 0..6 {
        let m = rows.iter().map(|r| r[tau[i]].abs()).fold(0.0, f64::max);
        assert_eq!(peaks[i], m);
    }
    let max = peaks.iter().copied().fold(0.0, f64::max);
    assert_eq!(summary["max_joint_torque_nm"].as_f64().unwrap(), max);
    assert!(summary["max_joint_force_n"].is_null());
    // The tight wrist-1 limit is reported (the plan is still a result), the others hold.
    assert_eq!(summary["completed"], true);
    let v = summary["limit_violations"].as_array().unwrap();
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0]["limit"], "joint_torque");
    assert_eq!(v[0]["joint"], 4);
    assert_eq!(v[0]["bound"], 0.5);
    assert_eq!(v[0]["worst"].as_f64().unwrap(), peaks[3]);
    assert!(peaks[3] > 0.5);
    let efforts = &summary["settings"]["limits"]["joint_torque"];
    assert_eq!(efforts[3], 0.5);
    assert_eq!(efforts[0], 150.0);
}
