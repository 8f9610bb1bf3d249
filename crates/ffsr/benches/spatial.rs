//! Spatial kinematics: one evaluation of `J̃_g` + κ for the UR5 on its satellite (6 joints,
//! target ≤ 1 µs), the full world-axes evaluation, and the base twist of the integrator.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::spatial::robot_from_urdf;
use nalgebra::UnitQuaternion;
use std::hint::black_box;

const UR5: &str = include_str!("../../../tests/data/ur5_on_satellite.urdf");

fn bench(c: &mut Criterion) {
    let robot = robot_from_urdf(UR5, Some("tool0")).unwrap();
    let q: Vec<f64> =
        [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].iter().map(|d| d.to_radians()).collect();
    let qd = vec![0.1; 6];
    let mut cols = [[0.0; 6]; 6];
    c.bench_function("spatial J_g + kappa (UR5 on satellite, 6 joints)", |b| {
        b.iter(|| robot.jacobian_base_kappa_into(black_box(&q), &mut cols).unwrap())
    });
    c.bench_function("spatial kappa (UR5 on satellite)", |b| {
        b.iter(|| robot.kappa(black_box(&q)).unwrap())
    });
    c.bench_function("spatial base twist (UR5 on satellite)", |b| {
        b.iter(|| robot.base_twist_base_axes(black_box(&q), black_box(&qd)).unwrap())
    });
    let r0 = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    c.bench_function("spatial full kinematics, world axes (UR5 on satellite)", |b| {
        b.iter(|| robot.kinematics(black_box(&r0), black_box(&q)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
