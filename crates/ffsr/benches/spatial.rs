//! Spatial kinematics: one evaluation of `J̃_g` + κ for the UR5 on its satellite (6 joints,
//! target ≤ 1 µs), the full world-axes evaluation, the base twist of the integrator, and a
//! 6-D tracking run of 10 s at 1 ms (`dls`, through the wrist singularity).

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::spatial::robot_from_urdf;
use ffsr::spatial::{PosePath, PoseWaypoint, TrackingMethod, TrackingScenario};
use nalgebra::{UnitQuaternion, Vector3};
use std::hint::black_box;

const UR5: &str = include_str!("../../../tests/data/ur5_on_satellite.urdf");

fn bench(c: &mut Criterion) {
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
    let q: Vec<f64> =
        [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].iter().map(|d| d.to_radians()).collect();
    let qd = vec![0.1; 6];
    let mut cols = [[0.0; 6]; 6];
    let mut ws = ffsr::spatial::Workspace::new();
    c.bench_function("spatial J_g + kappa (UR5 on satellite, 6 joints)", |b| {
        b.iter(|| robot.jacobian_base_kappa_into(&mut ws, black_box(&q), &mut cols).unwrap())
    });
    c.bench_function("spatial kappa (UR5 on satellite)", |b| {
        b.iter(|| robot.kappa(black_box(&q)).unwrap())
    });
    c.bench_function("spatial base twist (UR5 on satellite)", |b| {
        b.iter(|| robot.base_twist_base_axes_with(&mut ws, black_box(&q), black_box(&qd)).unwrap())
    });
    let r0 = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    c.bench_function("spatial full kinematics, world axes (UR5 on satellite)", |b| {
        b.iter(|| robot.kinematics(black_box(&r0), black_box(&q)).unwrap())
    });
}

fn tracking(c: &mut Criterion) {
    // The scenario of examples/ur5_satellite.toml.
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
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
    let s = TrackingScenario {
        base_orientation: r0,
        joints: q,
        path: PosePath::new(start, &[target]).unwrap(),
        method: TrackingMethod::Dls { threshold: 0.003, max_damping: 1e-3 },
        step: 0.001,
        feedback_gain: 10.0,
        limits: Vec::new(),
        max_joint_rate: None,
        declared: ffsr::planner::Limits::none(),
    };
    let mut g = c.benchmark_group("spatial tracking");
    g.sample_size(10);
    g.bench_function("UR5 on satellite, dls, 10 s at 1 ms", |b| {
        b.iter(|| robot.track(black_box(&s)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench, tracking);
criterion_main!(benches);
