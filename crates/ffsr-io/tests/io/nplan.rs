//! The planner on planar robots of other lengths than three, from the example files: the
//! redundant four-link arm with `nullspace`, `dls` and `none`, the two-link arm on the
//! position task, the refusals of the three-link methods, and independent checks of the
//! records (the base attitude re-integrated from the joint columns through the momentum
//! constraint, the pose by direct kinematics).

use ffsr::planner::{Method, NullspaceOptions, Plan, Scenario};
use ffsr::{State, Task};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Reads scenario text with robot files resolved relative to `examples/`.
fn parse(text: &str) -> Scenario {
    ffsr_io::scenario_file::from_toml_str_with(text, |robot: &str| {
        ffsr_io::robot_file::from_toml_str(
            &std::fs::read_to_string(examples().join(robot)).unwrap(),
        )
    })
    .unwrap()
}

fn load(name: &str) -> Scenario {
    parse(&std::fs::read_to_string(examples().join(name)).unwrap())
}

fn with_method(s: &Scenario, method: Method) -> Scenario {
    Scenario { method, ..s.clone() }
}

fn min_kappa(p: &Plan) -> f64 {
    p.records.iter().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
}

/// The largest tracking error over the task's rows (rad, m).
fn max_error(p: &Plan, task: Task) -> f64 {
    p.records
        .iter()
        .flat_map(|r| task.rows().iter().map(move |&i| r.error[i].abs()))
        .fold(0.0, f64::max)
}

/// Independent checks of a plan's records: each pose is the direct kinematics of its state,
/// each error the pose minus the desired pose, and the base attitude equals the one
/// re-integrated from the joint columns alone through the momentum constraint
/// `dφ0 = −(I_θ(θ)·dθ)/I_ω` (midpoint rule over each step; `φ0` does not enter `I_θ`, `I_ω`).
fn check_records(s: &Scenario, p: &Plan, base_tol: f64) {
    let robot = &s.robot;
    for r in &p.records {
        assert_eq!(r.joints.len(), robot.dof());
        let pose = robot.pose(&r.state());
        for (a, b) in [(pose.attitude, r.pose.attitude), (pose.x, r.pose.x), (pose.y, r.pose.y)] {
            assert!((a - b).abs() <= 1e-12, "pose {a} vs recorded {b} at t = {}", r.t);
        }
        assert_eq!(r.error[1], r.pose.x - r.desired.x);
    }
    let mut phi = p.records[0].base_attitude;
    let mut worst = 0.0f64;
    for w in p.records.windows(2) {
        let mid: Vec<f64> =
            w[0].joints.iter().zip(w[1].joints.iter()).map(|(a, b)| 0.5 * (a + b)).collect();
        let dtheta: Vec<f64> =
            w[0].joints.iter().zip(w[1].joints.iter()).map(|(a, b)| b - a).collect();
        // `base_rate` is linear in the rates: fed Δθ it gives Δφ0.
        phi += robot.base_rate(&State::new(0.0, mid), &dtheta);
        worst = worst.max((phi - w[1].base_attitude).abs());
    }
    assert!(worst <= base_tol, "re-integrated base attitude off by {worst:e} rad");
}

#[test]
fn planar4_line_plans_with_nullspace_dls_and_none() {
    let s = load("planar4_line.toml");
    assert_eq!((s.robot.dof(), s.task), (4, Task::Pose));
    let Method::Nullspace(o) = s.method else { panic!("the example is nullspace: {:?}", s.method) };
    let p = s.run().unwrap();
    assert!(p.completed(), "{:?}", p.stop);
    let (k, e) = (min_kappa(&p), max_error(&p, Task::Pose));
    eprintln!("planar4_line nullspace: κ_min {k}, error {e:e}");
    assert!(k >= o.threshold, "κ_min {k} below κ0 {}", o.threshold);
    assert!(e <= 1e-9, "tracking error {e:e}");
    check_records(&s, &p, 1e-6);
    for name in ["dls", "none"] {
        let p = with_method(&s, name.parse().unwrap()).run().unwrap();
        assert!(p.completed(), "{name}: {:?}", p.stop);
        let e = max_error(&p, Task::Pose);
        eprintln!("planar4_line {name}: κ_min {}, error {e:e}", min_kappa(&p));
        assert!(e <= 1e-9, "{name}: tracking error {e:e}");
        check_records(&s, &p, 1e-6);
    }
}

/// A path of the four-link arm along which plain RMRC with the minimum-norm pseudo-inverse
/// (`none`, the same law with no null-space term) lets κ fall below κ0, while `nullspace`
/// spends the self-motion on κ and keeps it above, tracking as exactly.
const DESIGNED: &str = r#"
robot = "planar4.toml"
step = 0.005
[initial]
base_attitude_deg = 0.0
joints_deg = [20.0, -40.0, 50.0, -30.0]
[path]
attitude = { rate_deg_s = 0.0, ramp = 1.0, duration = 8.0 }
x = { rate = -0.3, ramp = 1.0, duration = 8.0 }
y = { rate = -0.4, ramp = 1.0, duration = 8.0 }
[method]
name = "nullspace"
gain = 1.0
threshold = 0.87
"#;

#[test]
fn nullspace_keeps_kappa_above_its_threshold_where_plain_rmrc_falls_below() {
    let s = parse(DESIGNED);
    let Method::Nullspace(o) = s.method else { panic!() };
    let climb = s.run().unwrap();
    let plain = with_method(&s, "none".parse().unwrap()).run().unwrap();
    // The same law with the term switched off is `none`'s (pseudo-inverse RMRC).
    let off =
        with_method(&s, Method::Nullspace(NullspaceOptions { gain: 0.0, ..o })).run().unwrap();
    assert!(climb.completed() && plain.completed() && off.completed());
    let (kc, kp, ko) = (min_kappa(&climb), min_kappa(&plain), min_kappa(&off));
    eprintln!("designed path: κ_min nullspace {kc}, plain {kp}, gain 0 {ko}; κ0 {}", o.threshold);
    assert!(kp < o.threshold, "plain RMRC stays above κ0 here ({kp}): not a test");
    assert!((ko - kp).abs() <= 1e-9 * kp, "gain 0 is not plain RMRC: {ko} vs {kp}");
    assert!(kc >= o.threshold, "nullspace let κ fall to {kc} < κ0 {}", o.threshold);
    for p in [&climb, &plain] {
        let e = max_error(p, Task::Pose);
        assert!(e <= 1e-9, "tracking error {e:e}");
        check_records(&s, p, 1e-6);
    }
    // The term only adds self-motion: the end-effector paths agree.
    let (a, b) = (climb.records.last().unwrap(), plain.records.last().unwrap());
    assert!((a.pose.x - b.pose.x).abs() < 1e-8 && (a.pose.y - b.pose.y).abs() < 1e-8);
    assert!(a.joints != b.joints);
}

#[test]
fn planar2_tracks_the_position_task_with_none_and_dls() {
    let s = load("planar2_position.toml");
    assert_eq!((s.robot.dof(), s.task), (2, Task::Position));
    for name in ["none", "dls"] {
        let p = with_method(&s, name.parse().unwrap()).run().unwrap();
        assert!(p.completed(), "{name}: {:?}", p.stop);
        let e = max_error(&p, Task::Position);
        eprintln!("planar2_position {name}: κ_min {}, error {e:e}", min_kappa(&p));
        if name == "none" {
            assert!(e <= 1e-9, "none: tracking error {e:e}");
        } else {
            // (The damping acts only below κ0; away from it dls is RMRC.)
            assert!(e <= 1e-6, "dls: tracking error {e:e}");
        }
        check_records(&s, &p, 1e-6);
    }
}

#[test]
fn three_link_methods_refuse_other_lengths_by_name() {
    let four = load("planar4_line.toml");
    let two = load("planar2_position.toml");
    for (s, name) in [
        (&four, "qsm"),
        (&four, "lookahead"),
        (&four, "timescale"),
        (&four, "fixedbase"),
        (&two, "qsm"),
        (&two, "lookahead"),
        (&two, "nullspace"),
    ] {
        let e = with_method(s, name.parse().unwrap()).run().unwrap_err().to_string();
        assert!(e.starts_with(&format!("method.name '{name}' does not apply")), "{e}");
        assert!(e.contains(&format!("({} links, task '{}')", s.robot.dof(), s.task)), "{e}");
    }
    let e = with_method(&four, "qsm".parse().unwrap()).validate().unwrap_err().to_string();
    assert!(e.contains("quasi-self-motion"), "{e}");
    // The limits the path clock keeps (acceleration, torque, base rate) are refused on the
    // general path too, naming the table.
    for limits in [
        ffsr::planner::Limits { joint_accel: Some(1.0), ..ffsr::planner::Limits::none() },
        ffsr::planner::Limits { base_rate: Some(0.5), ..ffsr::planner::Limits::none() },
    ] {
        let mut s = with_method(&four, "dls".parse().unwrap());
        s.options.limits = limits;
        let e = s.run().unwrap_err().to_string();
        assert!(e.starts_with("limits") && e.contains("path clock"), "{e}");
        assert!(e.contains("this robot has 4 links"), "{e}");
    }
}

/// The paper's three-link robot on the position task `(x, y)` is redundant: it runs the
/// general path, `nullspace` applies and tracks the paper path's position; on the pose task
/// it has no null space, and `nullspace` is refused.
#[test]
fn three_links_on_the_position_task_run_nullspace() {
    let mut s = Scenario::paper("nullspace").unwrap();
    let e = s.run().unwrap_err().to_string();
    assert!(e.contains("'nullspace' does not apply") && e.contains("redundant arm"), "{e}");
    s.task = Task::Position;
    s.options.step = 0.005;
    let p = s.run().unwrap();
    assert!(p.completed(), "{:?}", p.stop);
    let e = max_error(&p, Task::Position);
    eprintln!("paper robot, position task, nullspace: κ_min {}, error {e:e}", min_kappa(&p));
    assert!(e <= 1e-9, "tracking error {e:e}");
    check_records(&s, &p, 1e-6);
    // κ of the 2×3 task Jacobian, √det(J Jᵀ), recomputed from the robot at the last record.
    let last = p.records.last().unwrap();
    let j = s.robot.task_jacobian(&last.state(), Task::Position);
    let kappa = (&j * j.transpose()).determinant().sqrt();
    assert!((kappa - last.kappa).abs() <= 1e-12 * kappa, "{kappa} vs {}", last.kappa);
}
