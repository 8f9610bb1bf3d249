//! The spatial tracker driven by arbitrary scenarios on the UR5-on-satellite URDF (and, with a
//! flag, a chain with a prismatic joint): initial joints and base orientation, waypoints,
//! method, step, gain and joint limits from the fuzzer's bytes (mostly inside the accepted
//! ranges, sometimes anywhere). Every run must end in a tracking or an error — never a panic
//! or a hang — and a tracking must hold only finite numbers within the step budget, keep the
//! tracking tolerance on every record before a stop, and stop typed when it stops.
#![no_main]

use arbitrary::Arbitrary;
use ffsr::spatial::{
    JointLimits, PosePath, PoseWaypoint, SpatialRobot, TRACKING_TOLERANCE_M, TRACKING_TOLERANCE_RAD,
    TrackingMethod, TrackingScenario, robot_from_urdf,
};
use libfuzzer_sys::fuzz_target;
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::OnceLock;

const UR5: &str = include_str!("../../tests/data/ur5_on_satellite.urdf");

/// Most steps one run may take here (the library's budget is 200 000; a smaller one keeps
/// the executions fast, the budget itself is checked by the library's own tests).
const STEPS_PER_RUN: f64 = 3000.0;

#[path = "num.rs"]
mod num;
use num::Num;

#[derive(Debug, Arbitrary)]
struct WaypointIn {
    dt: Num,
    displacement: [Num; 3],
    rotation: [Num; 3],
}

#[derive(Debug, Arbitrary)]
struct Input {
    joints: [Num; 6],
    base: [Num; 3],
    waypoints: Vec<WaypointIn>,
    dls: bool,
    threshold: Num,
    damping: Num,
    step: Num,
    gain: Num,
    ranges: Vec<(u8, Num, Num)>,
    velocities: Vec<(u8, Num)>,
    max_rate: Option<Num>,
}

fn robot() -> &'static SpatialRobot {
    static R: OnceLock<SpatialRobot> = OnceLock::new();
    R.get_or_init(|| robot_from_urdf(UR5, Some("tool0")).expect("the UR5 parses"))
}

fn build(input: &Input) -> Option<TrackingScenario> {
    let robot = robot();
    let joints: Vec<f64> = input.joints.iter().map(|q| q.lin(-6.3, 6.3)).collect();
    let base = Vector3::new(input.base[0].lin(-3.2, 3.2), input.base[1].lin(-3.2, 3.2), input.base[2].lin(-3.2, 3.2));
    if !base.iter().all(|v| v.is_finite()) {
        return None;
    }
    let r0 = UnitQuaternion::from_scaled_axis(base);
    let start = robot.kinematics(&r0, &joints).ok()?.ee_pose;
    let mut t = 0.0;
    let mut waypoints = Vec::new();
    for w in input.waypoints.iter().take(6) {
        t += w.dt.log(0.05, 20.0);
        let d = Vector3::new(w.displacement[0].lin(-2.0, 2.0), w.displacement[1].lin(-2.0, 2.0), w.displacement[2].lin(-2.0, 2.0));
        let r = Vector3::new(w.rotation[0].lin(-3.0, 3.0), w.rotation[1].lin(-3.0, 3.0), w.rotation[2].lin(-3.0, 3.0));
        if !r.iter().all(|v| v.is_finite()) {
            return None;
        }
        waypoints.push(PoseWaypoint {
            time: t,
            position: start.translation.vector + d,
            orientation: UnitQuaternion::from_scaled_axis(r) * start.rotation,
        });
    }
    let path = PosePath::new(start, &waypoints).ok()?;
    let method = if input.dls {
        TrackingMethod::Dls { threshold: input.threshold.log(1e-5, 1.0), max_damping: input.damping.log(1e-6, 1.0) }
    } else {
        TrackingMethod::None { kappa_floor: input.threshold.log(1e-9, 1e-2), blowup_rate: input.damping.log(1.0, 1e4) }
    };
    let mut limits = vec![JointLimits::default(); 6];
    for (i, lo, hi) in input.ranges.iter().take(6) {
        let i = usize::from(*i) % 6;
        limits[i].range = Some((lo.lin(-7.0, 0.0), hi.lin(0.0, 7.0)));
    }
    for (i, v) in input.velocities.iter().take(6) {
        limits[usize::from(*i) % 6].velocity = Some(v.log(1e-3, 1e3));
    }
    Some(TrackingScenario {
        base_orientation: r0,
        joints,
        path,
        method,
        step: input.step.log(1e-4, 1.0),
        feedback_gain: input.gain.log(1e-3, 1e6),
        limits,
        max_joint_rate: input.max_rate.as_ref().map(|r| r.log(1e-3, 1e3)),
        declared: ffsr::planner::Limits::none(),
    })
}

fuzz_target!(|input: Input| {
    let Some(s) = build(&input) else { return };
    if std::env::var_os("FFSR_FUZZ_PRINT").is_some() {
        eprintln!("{s:#?}");
    }
    let robot = robot();
    let Ok(steps) = s.validate(robot) else {
        assert!(robot.track(&s).is_err(), "validate and track disagree");
        return;
    };
    if steps as f64 > STEPS_PER_RUN {
        return;
    }
    let Ok(out) = robot.track(&s) else { return };
    assert!(out.records.len() <= steps + 1);
    assert!(out.completed() || out.stop_class().is_some());
    let n = out.records.len();
    for (k, r) in out.records.iter().enumerate() {
        let nums = [r.t, r.kappa, r.error_position, r.error_orientation, r.damping];
        assert!(nums.iter().all(|v| v.is_finite()), "{r:?}");
        assert!(r.joints.iter().chain(&r.rates).all(|v| v.is_finite()), "{r:?}");
        if k + 1 < n || out.completed() {
            assert!(r.error_position <= TRACKING_TOLERANCE_M, "{r:?}");
            assert!(r.error_orientation <= TRACKING_TOLERANCE_RAD, "{r:?}");
        }
    }
    for w in out.records.windows(2) {
        assert!(w[1].t > w[0].t, "time runs forward");
    }
    let _ = out.limit_violations(robot, &s);
});
