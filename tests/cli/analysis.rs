//! End-to-end tests of `ffsr ik`, `ffsr best-attitude` and `ffsr no-qsm-region`: run the
//! binary, read its JSON and files, and check them against the library and `ffsr eval`.

use super::common::{fails_with, ffsr, floats, json, num};
use ffsr::ik::Branch;
use ffsr::max_kappa::{MaxKappaOptions, best_attitude};
use ffsr::no_qsm::{QsmClass, classify_pose, reachable_base_attitudes};
use ffsr::{Pose, Robot, State};
use serde_json::Value;

fn join(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

fn k1() -> State {
    let d = f64::to_radians;
    State::new(d(-10.1), vec![d(-9.6), d(34.6), d(-10.2)])
}

fn pose_arg(p: &Pose) -> String {
    format!("{:?},{:?},{:?}", p.attitude.to_degrees(), p.x, p.y)
}

/// The pose of `ffsr eval` at a base attitude and joints (degrees).
fn eval_pose(phi0_deg: f64, joints_deg: &[f64]) -> (Value, f64) {
    let v = json(&[
        "eval",
        "--base-attitude",
        &format!("{phi0_deg:?}"),
        "--joints",
        &join(joints_deg),
        "--format",
        "json",
    ]);
    let k = num(&v["kappa"]);
    (v["pose"].clone(), k)
}

#[test]
fn ik_solutions_reproduce_the_pose_through_eval() {
    let robot = Robot::paper();
    let pose = robot.pose(&k1());
    for phi0 in ["-10.1", "30", "-75.5"] {
        let v =
            json(&["ik", "--pose", &pose_arg(&pose), "--base-attitude", phi0, "--format", "json"]);
        assert_eq!(v["reachable"], true);
        assert!(v["reason"].is_null());
        let sols = v["solutions"].as_array().unwrap();
        assert_eq!(sols.len(), 2);
        assert_eq!(sols[0]["branch"], 1);
        assert_eq!(sols[1]["branch"], -1);
        for s in sols {
            let q = floats(&s["joints_deg"]);
            let (p, kappa) = eval_pose(phi0.parse().unwrap(), &q);
            assert!((num(&p["x"]) - pose.x).abs() < 1e-10, "{p}");
            assert!((num(&p["y"]) - pose.y).abs() < 1e-10, "{p}");
            assert!((num(&p["attitude_deg"]) - pose.attitude.to_degrees()).abs() < 1e-9);
            assert!((num(&s["kappa"]) - kappa).abs() < 1e-12);
            let branch = s["branch"].as_i64().unwrap();
            assert!(branch as f64 * q[1] >= 0.0, "θ2 {} on branch {branch}", q[1]);
        }
    }
    // The K1 joints come back on branch +1 at the K1 base attitude.
    let v =
        json(&["ik", "--pose", &pose_arg(&pose), "--base-attitude", "-10.1", "--format", "json"]);
    let q = floats(&v["solutions"][0]["joints_deg"]);
    for (a, b) in q.iter().zip([-9.6, 34.6, -10.2]) {
        assert!((a - b).abs() < 1e-9, "{q:?}");
    }
}

#[test]
fn ik_unreachable_is_an_answer() {
    let out = ffsr(&["ik", "--pose", "0,30,0", "--base-attitude", "0", "--format", "json"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reachable"], false);
    assert_eq!(v["solutions"].as_array().unwrap().len(), 0);
    assert!(v["reason"].as_str().unwrap().contains("outside"), "{v}");
    let text = ffsr(&["ik", "--pose", "0,30,0", "--base-attitude", "0"]);
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("no solution"));
}

#[test]
fn bad_input_exits_2() {
    fails_with(&["ik", "--pose", "1,2", "--base-attitude", "0"], "--pose");
    fails_with(&["ik", "--pose", "1,2,x", "--base-attitude", "0"], "not a number");
    fails_with(&["ik", "--pose", "1,2,3", "--base-attitude", "inf"], "--base-attitude");
    fails_with(&["ik", "--pose", "1,2,3"], "--base-attitude");
    fails_with(
        &["ik", "--robot", "/nonexistent.toml", "--pose", "1,2,3", "--base-attitude", "0"],
        "does not exist",
    );
    fails_with(&["best-attitude"], "--pose");
    fails_with(&["best-attitude", "--pose", "0,30,0"], "unreachable");
    fails_with(&["best-attitude", "--current-joints", "1,2,3"], "--pose");
    fails_with(
        &["best-attitude", "--pose", "0,10,0", "--current-base-attitude", "3"],
        "--current-joints",
    );
    fails_with(
        &["best-attitude", "--pose", "5,14,0.5", "--grid-step", "0"],
        "--grid-step must be a number of degrees in [0.001, 45]",
    );
    fails_with(&["no-qsm-region"], "--out");
    fails_with(&["no-qsm-region", "--out", "/tmp/x", "--pose", "0,1,2"], "cannot be used with");
    fails_with(&["no-qsm-region", "--pose", "0,1"], "--pose");

    // A two-link robot: the analysis needs three.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two.toml");
    std::fs::write(
        &file,
        "[base]\nmass = 10.0\ninertia = 1.0\njoint_offset = 0.5\n\
         [[link]]\nmass = 1.0\ninertia = 0.1\nlength = 1.0\ncom = 0.5\n\
         [[link]]\nmass = 1.0\ninertia = 0.1\nlength = 1.0\ncom = 0.5\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    fails_with(&["ik", "--robot", f, "--pose", "0,1,0", "--base-attitude", "0"], "exactly 3 links");
    fails_with(&["best-attitude", "--robot", f, "--pose", "0,1,0"], "exactly 3 links");
    fails_with(&["no-qsm-region", "--robot", f, "--pose", "0,1,0"], "exactly 3 links");
}

#[test]
fn best_attitude_matches_library_and_reference() {
    let robot = Robot::paper();
    let reference: Value =
        serde_json::from_str(include_str!("../../crates/ffsr/tests/data/reference.json")).unwrap();
    let rp = &reference["best_attitude_at_K1_pose"]["pose"];
    let pose = Pose::new(num(&rp["attitude_deg"]).to_radians(), num(&rp["x"]), num(&rp["y"]));
    let m1 = reference["best_attitude_at_K1_pose"]["maxima"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["branch"] == 1)
        .unwrap()
        .clone();
    let dir = tempfile::tempdir().unwrap();
    let curve = dir.path().join("kappa.csv");
    // Only the current joints: φ0 = φ_e − Σθ = 4.7 − 14.8 = −10.1°, the K1 state.
    let v = json(&[
        "best-attitude",
        "--pose",
        &pose_arg(&pose),
        "--current-joints",
        "-9.6,34.6,-10.2",
        "--format",
        "json",
        "--curve",
        curve.to_str().unwrap(),
    ]);
    assert_eq!(v["branch"], 1);
    assert!((num(&v["base_attitude_deg"]) - num(&m1["base_attitude_deg"])).abs() < 1e-4);
    for (a, b) in floats(&v["joints_deg"]).iter().zip(floats(&m1["joints_deg"])) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }
    assert!((num(&v["kappa"]) - num(&m1["kappa"])).abs() < 1e-9);
    assert!((num(&v["current"]["base_attitude_deg"]) + 10.1).abs() < 1e-9);
    // The library gives the same numbers.
    let lib = best_attitude(&robot, &pose, Some(&k1()), &MaxKappaOptions::default()).unwrap();
    assert!((num(&v["base_attitude_deg"]) - lib.state.base_attitude.to_degrees()).abs() < 1e-9);
    assert!((num(&v["amplitude_deg"]) - lib.amplitude.unwrap().to_degrees()).abs() < 1e-9);
    // The answer is a configuration of the same pose.
    let (p, kappa) = eval_pose(num(&v["base_attitude_deg"]), &floats(&v["joints_deg"]));
    assert!((num(&p["x"]) - pose.x).abs() < 1e-10 && (num(&p["y"]) - pose.y).abs() < 1e-10);
    assert!((num(&p["attitude_deg"]) - 4.7).abs() < 1e-9);
    assert!((kappa - num(&v["kappa"])).abs() < 1e-12);

    // The full current state gives the same; so does the state alone (pose from it).
    let full = json(&[
        "best-attitude",
        "--current-joints",
        "-9.6,34.6,-10.2",
        "--current-base-attitude",
        "-10.1",
        "--format",
        "json",
    ]);
    // (Its pose is the FK of the state, which differs from the reference pose by rounding; κ
    // is so flat at its maximum that this moves the argmax by ~1e-6°.)
    assert!((num(&full["base_attitude_deg"]) - num(&v["base_attitude_deg"])).abs() < 1e-5);
    for (a, b) in floats(&full["joints_deg"]).iter().zip(floats(&v["joints_deg"])) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    assert!((num(&full["kappa"]) - num(&v["kappa"])).abs() < 1e-12);

    // Without a current configuration: one of the two tied maxima.
    let none = json(&["best-attitude", "--pose", &pose_arg(&pose), "--format", "json"]);
    assert!(none.get("amplitude_deg").is_none());
    let m = reference["best_attitude_at_K1_pose"]["maxima"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["branch"] == none["branch"])
        .unwrap();
    assert!((num(&none["base_attitude_deg"]) - num(&m["base_attitude_deg"])).abs() < 1e-4);

    // A current state that is not at the pose is refused.
    fails_with(
        &["best-attitude", "--pose", &pose_arg(&pose), "--current-joints", "-9.6,34.6,-10.0"],
        "current configuration",
    );

    // The curve: header, 3600 rows at 0.1°, κ matching the library, empty where unreachable.
    let text = std::fs::read_to_string(&curve).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("base_attitude_deg,kappa_branch_pos,kappa_branch_neg"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3600);
    let arcs = reachable_base_attitudes(&robot, &pose).unwrap();
    let mut empty = 0;
    for (i, row) in rows.iter().enumerate() {
        let phi: f64 = row[0].parse().unwrap();
        assert!((phi - (-180.0 + 0.1 * i as f64)).abs() < 1e-9, "{row:?}");
        let inside = arcs.iter().any(|a| a.contains(phi.to_radians(), 1e-9));
        let outside = !arcs.iter().any(|a| a.contains(phi.to_radians(), -1e-9));
        if row[1].is_empty() {
            empty += 1;
            assert!(row[2].is_empty() && !inside, "{row:?}");
            continue;
        }
        assert!(!outside, "{row:?}");
        for (cell, branch) in [(row[1], Branch::Positive), (row[2], Branch::Negative)] {
            let k: f64 = cell.parse().unwrap();
            let s = ffsr::ik::position_ik(&robot, &pose, phi.to_radians(), branch).unwrap();
            assert!((robot.kappa(&s).unwrap() - k).abs() < 1e-12, "{row:?}");
        }
    }
    assert!(empty > 100 && empty < 3500, "{empty} unreachable rows");
    for f in ["kappa.png", "kappa.svg"] {
        assert!(std::fs::metadata(dir.path().join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn no_qsm_region_files() {
    let robot = Robot::paper();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("region");
    let v = json(&["no-qsm-region", "--out", out.to_str().unwrap(), "--format", "json"]);
    let names: Vec<&str> =
        v["surfaces"].as_array().unwrap().iter().map(|s| s["surface"].as_str().unwrap()).collect();
    assert_eq!(names, ["outer", "inner_folded"]);
    let csv = std::fs::read_to_string(out.join("no_qsm_region.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("surface,end_effector_attitude_deg,circle_angle_deg,x,y"));
    let mut count = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let pose = Pose::new(
            f[1].parse::<f64>().unwrap().to_radians(),
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
        );
        let region = classify_pose(&robot, &pose).unwrap();
        assert_eq!(region.class, QsmClass::UniqueBaseAttitude, "{line}");
        assert_eq!(region.surface.unwrap().name(), f[0]);
        count += 1;
    }
    assert_eq!(count, 2 * 72 * 72);
    for f in ["no_qsm_region.png", "no_qsm_region.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    // Deterministic: a second run writes the same bytes.
    let again = dir.path().join("again");
    json(&["no-qsm-region", "--out", again.to_str().unwrap(), "--format", "json"]);
    for f in ["no_qsm_region.csv", "no_qsm_region.svg"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn no_qsm_region_query() {
    let robot = Robot::paper();
    let v3 = robot.virtual_lengths();
    // The K1 pose: quasi-self-motion over one arc; check the arc against `ffsr ik`.
    let pose = robot.pose(&k1());
    let q = json(&["no-qsm-region", "--pose", &pose_arg(&pose), "--format", "json"]);
    assert_eq!(q["reachable"], true);
    assert_eq!(q["quasi_self_motion"], true);
    assert_eq!(q["class"], "quasi_self_motion");
    assert!(q["unique_base_attitude_deg"].is_null());
    let ranges = q["base_attitude_ranges_deg"].as_array().unwrap();
    assert!(!ranges.is_empty());
    for r in ranges {
        let (s, e) = (num(&r["start_deg"]), num(&r["end_deg"]));
        assert!((e - s - num(&r["length_deg"])).abs() < 1e-9);
        let ik = |phi: f64| {
            json(&[
                "ik",
                "--pose",
                &pose_arg(&pose),
                "--base-attitude",
                &format!("{phi:?}"),
                "--format",
                "json",
            ])
        };
        assert_eq!(ik(0.5 * (s + e))["reachable"], true);
        assert_eq!(ik(s + 1e-4)["reachable"], true);
        assert_eq!(ik(e - 1e-4)["reachable"], true);
        assert_eq!(ik(s - 1e-4)["reachable"], false);
        assert_eq!(ik(e + 1e-4)["reachable"], false);
    }
    // A pose on the outer surface (Eq. 84): unique base attitude, the direction of Ĵ3.
    let rho = v3[0] + v3[1] + v3[2];
    let (phie, psi) = (0.3f64, 2.0f64);
    let on =
        Pose::new(phie, v3[3] * phie.cos() + rho * psi.cos(), v3[3] * phie.sin() + rho * psi.sin());
    let u = json(&["no-qsm-region", "--pose", &pose_arg(&on), "--format", "json"]);
    assert_eq!(u["class"], "unique_base_attitude");
    assert_eq!(u["surface"], "outer");
    assert_eq!(u["quasi_self_motion"], false);
    assert!((num(&u["unique_base_attitude_deg"]) - psi.to_degrees()).abs() < 1e-9, "{u}");
    // Beyond it: unreachable.
    let far = json(&["no-qsm-region", "--pose", "0,30,-1", "--format", "json"]);
    assert_eq!(far["reachable"], false);
    assert_eq!(far["base_attitude_ranges_deg"].as_array().unwrap().len(), 0);
    // Text form names the answer.
    let t = ffsr(&["no-qsm-region", "--pose", &pose_arg(&pose)]);
    assert!(String::from_utf8_lossy(&t.stdout).contains("quasi-self-motion exists"));
}
