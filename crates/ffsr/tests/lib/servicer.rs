//! Quasi-self-motion on a robot that is not the paper's: the small servicer of issue 8
//! (150 kg base, 4.8 m arm), on the paper's trapezoid path and on variants of it (waypoint
//! paths, a slower rate limit, other starts). With the fixed three-harmonic solve, three of five
//! such cases failed; every one here must complete with exact tracking and closed loops, and
//! each reconfiguration's end attitude is checked by an independent integration.

use crate::common::servicer;

use ffsr::ik::{Branch, position_ik};
use ffsr::kinematics::Pose;
use ffsr::nonholonomic::JointPath;
use ffsr::path::{DesiredPath, Interpolation, Trapezoid, Waypoint};
use ffsr::planner::{Method, Phase, Plan, PlanOptions, Stop, plan};
use ffsr::reconfigure::{ReconfigOptions, plan_reconfiguration};
use ffsr::{Robot, State};

fn deg_state(phi0: f64, q: [f64; 3]) -> State {
    State::new(phi0.to_radians(), q.iter().map(|v| v.to_radians()).collect())
}

fn paper_profile(start: Pose) -> DesiredPath {
    let tr = |rate, ramp| Trapezoid { rate, ramp, duration: 15.0 };
    DesiredPath::trapezoid(
        start,
        [tr((-0.07f64).to_radians(), 0.35), tr(-0.05, 0.25), tr(0.04, 0.2)],
    )
    .unwrap()
}

/// Everything issue 8 asks of a completed QSM plan.
fn check(robot: &Robot, p: &Plan, rate_limit: f64, label: &str) {
    assert!(p.completed(), "{label}: {:?}", p.stop_reason());
    assert!(!p.reconfigurations.is_empty(), "{label}: the case must exercise QSM");
    let e = p.max_tracking_error();
    assert!(e.iter().all(|v| *v <= 1e-9), "{label}: tracking error {e:?}");
    for r in p.tracking_records() {
        assert!(r.kappa >= p.threshold().unwrap(), "{label}: κ {} at t = {}", r.kappa, r.t);
    }
    for w in p.records.windows(2) {
        let dt = w[1].t - w[0].t;
        for j in 0..3 {
            let chord = (w[1].joints[j] - w[0].joints[j]).abs() / dt;
            assert!(
                chord <= rate_limit * (1.0 + 1e-6),
                "{label}: chord rate {chord} at {}",
                w[0].t
            );
        }
    }
    for (i, r) in p.reconfigurations.iter().enumerate() {
        assert!(r.loop_closure_error <= 1e-9, "{label}: loop {i} closure {}", r.loop_closure_error);
        // The pose at the end equals the pose at the start, from the direct kinematics.
        let (a, b) = (robot.pose(&r.start), robot.pose(&r.end));
        assert!((a.x - b.x).abs() <= 1e-9 && (a.y - b.y).abs() <= 1e-9, "{label}: loop {i}");
        assert!((a.attitude - b.attitude).abs() <= 1e-9, "{label}: loop {i}");
        // The end attitude, integrated independently along the same joint path (RK4 with a
        // Richardson estimate, nonholonomic module) instead of the solver's Gauss rule.
        let opts = ReconfigOptions {
            harmonics: r.harmonics,
            grow_harmonics: false,
            max_joint_rate: rate_limit,
            ..Default::default()
        };
        let rec = plan_reconfiguration(robot, &r.start, &r.end, &opts).unwrap();
        let path: &dyn JointPath = &rec;
        let int =
            robot.integrate_base_attitude(r.start.base_attitude, path, 0.0, 1.0, 4000).unwrap();
        let miss = (int.base_attitude - r.end.base_attitude).abs();
        assert!(
            miss <= 1e-11 + int.error_estimate,
            "{label}: loop {i} attitude misses by {miss:e}"
        );
        assert!(int.error_estimate < 1e-12, "{label}: {:e}", int.error_estimate);
    }
    // Records are the trajectory: tracking resumes where each reconfiguration ended.
    assert_eq!(p.records.last().unwrap().phase, Phase::Track);
}

fn qsm(robot: &Robot, start: &State, path: &DesiredPath, rate_deg_s: f64) -> Plan {
    let opts = PlanOptions { max_joint_rate: rate_deg_s.to_radians(), ..Default::default() };
    plan(robot, start, path, &Method::paper("qsm").unwrap(), &opts).unwrap()
}

#[test]
fn the_issue_case_completes_with_default_settings() {
    let robot = servicer();
    let start = deg_state(0.0, [80.0, 60.0, -60.0]);
    let p = qsm(&robot, &start, &paper_profile(robot.pose(&start)), 50.0);
    check(&robot, &p, 50f64.to_radians(), "paper path");
}

#[test]
fn variants_complete_too() {
    let robot = servicer();
    let start = deg_state(0.0, [80.0, 60.0, -60.0]);
    let p0 = robot.pose(&start);
    // A slower joint-rate limit on the same path.
    let p = qsm(&robot, &start, &paper_profile(p0), 25.0);
    check(&robot, &p, 25f64.to_radians(), "25 °/s");
    // Cubic waypoint paths through the region where the first trigger lies.
    let wp = |t: f64, da: f64, dx: f64, dy: f64| Waypoint {
        time: t,
        pose: Pose { attitude: p0.attitude + da.to_radians(), x: p0.x + dx, y: p0.y + dy },
    };
    let path = DesiredPath::waypoints(
        p0,
        &[wp(6.0, -0.5, -0.25, 0.2), wp(12.0, -1.0, -0.6, 0.5)],
        Interpolation::Cubic,
    )
    .unwrap();
    check(&robot, &qsm(&robot, &start, &path, 50.0), 50f64.to_radians(), "waypoints");
    // Other starts on the paper profile.
    for (i, s) in [deg_state(20.0, [70.0, 70.0, -40.0]), deg_state(30.0, [60.0, 80.0, -50.0])]
        .iter()
        .enumerate()
    {
        let p = qsm(&robot, s, &paper_profile(robot.pose(s)), 50.0);
        check(&robot, &p, 50f64.to_radians(), &format!("start {i}"));
    }
}

#[test]
fn a_pose_without_escape_is_diagnosed_not_failed() {
    // From this start the paper profile at 93.5 % of its rates ends where no configuration
    // of the pose has κ ≥ κ0, inside the workspace (the full profile leaves it at τ ≈ 14 s,
    // which is reported before tracking).
    let robot = servicer();
    let start = deg_state(-10.0, [100.0, 40.0, -70.0]);
    let tr = |rate: f64, ramp| Trapezoid { rate: 0.935 * rate, ramp, duration: 15.0 };
    let path = DesiredPath::trapezoid(
        robot.pose(&start),
        [tr((-0.07f64).to_radians(), 0.35), tr(-0.05, 0.25), tr(0.04, 0.2)],
    )
    .unwrap();
    let p = qsm(&robot, &start, &path, 50.0);
    assert!(!p.completed());
    let Some(Stop::NoEscape { best_kappa, threshold, .. }) = p.stop.clone() else {
        panic!("{:?}", p.stop_reason())
    };
    // Independent brute force over the fiber of the last pose: 0.01° in φ0, both branches.
    let pose = p.records.last().unwrap().pose;
    let mut scan: f64 = 0.0;
    for k in 0..36_000 {
        let phi0 = (k as f64 * 0.01 - 180.0).to_radians();
        for b in Branch::BOTH {
            if let Ok(s) = position_ik(&robot, &pose, phi0, b) {
                scan = scan.max(robot.kappa(&s).unwrap());
            }
        }
    }
    assert!(scan < threshold, "scan finds κ {scan} ≥ κ0 {threshold}");
    assert!((scan - best_kappa).abs() < 1e-6, "{scan} vs {best_kappa}");
    // The plan up to there is exact.
    assert!(p.max_tracking_error().iter().all(|v| *v <= 1e-9));
}
