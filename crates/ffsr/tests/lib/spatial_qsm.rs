//! Spatial quasi-self-motion (`qsm`, `lookahead`) on the UR5 example and an anthropomorphic
//! arm of our own: the done-when contract of exact tracking with reconfigurations.

use ffsr::planner::{Phase, StopClass};
use ffsr::spatial::{
    PosePath, PoseWaypoint, SpatialQsmOptions, SpatialRobot, Tracking, TrackingMethod,
    TrackingScenario, robot_from_urdf, urdf_joint_limits,
};
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::OnceLock;

const UR5: &str = include_str!("../../../../tests/data/ur5_on_satellite.urdf");

/// The scenario of examples/ur5_satellite.toml with `method` at `step`.
fn ur5_scenario(method: TrackingMethod, step: f64) -> (SpatialRobot, TrackingScenario) {
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
    let limits = urdf_joint_limits(UR5, &robot).unwrap();
    let joints: Vec<f64> =
        [10.0f64, -70.0, 90.0, -110.0, 30.0, 0.0].iter().map(|v| v.to_radians()).collect();
    let r0 = UnitQuaternion::identity();
    let start = robot.kinematics(&r0, &joints).unwrap().ee_pose;
    let end = PoseWaypoint {
        time: 10.0,
        position: start.translation.vector + Vector3::new(-0.04, 0.0, 0.0),
        orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 60f64.to_radians()))
            * start.rotation,
    };
    let s = TrackingScenario {
        base_orientation: r0,
        joints,
        path: PosePath::new(start, &[end]).unwrap(),
        method,
        step,
        feedback_gain: 10.0,
        limits,
        max_joint_rate: Some(50f64.to_radians()),
    };
    (robot, s)
}

fn qsm() -> TrackingMethod {
    TrackingMethod::Qsm(SpatialQsmOptions { threshold: 3e-3, ..SpatialQsmOptions::default() })
}

/// The UR5 qsm plan at the example's 1 ms step, computed once.
fn ur5_qsm() -> &'static (SpatialRobot, TrackingScenario, Tracking) {
    static PLAN: OnceLock<(SpatialRobot, TrackingScenario, Tracking)> = OnceLock::new();
    PLAN.get_or_init(|| {
        let (robot, s) = ur5_scenario(qsm(), 0.001);
        let plan = robot.track(&s).unwrap();
        (robot, s, plan)
    })
}

#[test]
fn ur5_qsm_explore() {
    let (_, _, plan) = ur5_qsm();
    eprintln!("stop {:?}", plan.stop);
    for r in &plan.reconfigurations {
        eprintln!(
            "t {} dur {} tau {} rot {:?} deficit {} kappa {} -> {} sheet {} closure {} {} fiber {} cand {} scr {} clear {} exc {:?} res {}",
            r.t_start,
            r.duration,
            r.tau,
            r.rotation.map(f64::to_degrees),
            r.deficit.to_degrees(),
            r.kappa_before,
            r.kappa_after,
            r.sheet_change,
            r.closure_position,
            r.closure_orientation,
            r.fiber_points,
            r.candidates,
            r.screened,
            r.clear,
            r.max_excursion,
            r.residual
        );
    }
    let track: Vec<_> = plan.records.iter().filter(|r| r.phase == Phase::Track).collect();
    let mk = track.iter().map(|r| r.kappa).fold(f64::INFINITY, f64::min);
    let ep = track.iter().map(|r| r.error_position).fold(0.0, f64::max);
    let er = track.iter().map(|r| r.error_orientation).fold(0.0, f64::max);
    eprintln!(
        "total {} min kappa {mk} err {ep} {er} rate {}",
        plan.records.last().unwrap().t,
        plan.max_joint_rate().to_degrees()
    );
    let _ = StopClass::Singular;
}

#[test]
fn fiber_explore() {
    use ffsr::spatial::fiber::{FiberSampling, fiber_points};
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
    let q: Vec<f64> =
        [9.07f64, -72.67, 89.33, -102.83, 8.36, -0.84].iter().map(|v| v.to_radians()).collect();
    let r0 = UnitQuaternion::identity();
    let pose = robot.kinematics(&r0, &q).unwrap().ee_pose;
    let s = FiberSampling {
        directions: 12,
        radius_step: 2f64.to_radians(),
        max_rotation: 10f64.to_radians(),
    };
    let pts = fiber_points(&robot, &pose, &r0, &q, &s);
    eprintln!("points {}", pts.len());
    for p in pts.iter().take(5) {
        eprintln!("{:?}", p);
    }
}
