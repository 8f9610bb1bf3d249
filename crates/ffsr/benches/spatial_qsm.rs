//! Spatial quasi-self-motion: the whole `qsm` and `lookahead` plans of the UR5 example
//! (examples/ur5_satellite.toml: 10 s at 1 ms through the wrist singularity, 50 °/s) on one
//! core (the planner is sequential). Goal: < 1 s per plan.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::spatial::{
    PosePath, PoseWaypoint, SpatialQsmOptions, TrackingMethod, TrackingScenario, robot_from_urdf,
    urdf_joint_limits,
};
use nalgebra::{UnitQuaternion, Vector3};
use std::hint::black_box;

const UR5: &str = include_str!("../../../tests/data/ur5_on_satellite.urdf");

fn plans(c: &mut Criterion) {
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
    let limits = urdf_joint_limits(UR5, &robot).unwrap();
    let q: Vec<f64> =
        [10.0f64, -70.0, 90.0, -110.0, 30.0, 0.0].iter().map(|d| d.to_radians()).collect();
    let r0 = UnitQuaternion::identity();
    let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
    let target = PoseWaypoint {
        time: 10.0,
        position: start.translation.vector + Vector3::new(-0.04, 0.0, 0.0),
        orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 60f64.to_radians()))
            * start.rotation,
    };
    // The CLI's options for the example: κ0 = 3e-3, margin 2 % of it.
    let o = SpatialQsmOptions { threshold: 3e-3, margin: 6e-5, ..SpatialQsmOptions::default() };
    let s = TrackingScenario {
        base_orientation: r0,
        joints: q,
        path: PosePath::new(start, &[target]).unwrap(),
        method: TrackingMethod::Qsm(o),
        step: 0.001,
        feedback_gain: 10.0,
        limits,
        max_joint_rate: Some(50f64.to_radians()),
        declared: ffsr::planner::Limits::none(),
    };
    let mut g = c.benchmark_group("spatial qsm");
    g.sample_size(10);
    g.bench_function("UR5 on satellite, qsm, 10 s at 1 ms", |b| {
        b.iter(|| robot.track(black_box(&s)).unwrap())
    });
    let la = TrackingScenario { method: TrackingMethod::Lookahead(o), ..s.clone() };
    g.bench_function("UR5 on satellite, lookahead, 10 s at 1 ms", |b| {
        b.iter(|| robot.track(black_box(&la)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, plans);
criterion_main!(benches);
