//! The max-κ module (Sec. 5.3.2) on the paper robot at the pose of the K1 state: one full
//! call (1° grid, refinement to 1e-9 rad), with and without a current configuration, plus the
//! position IK and κ evaluation it is built on.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::ik::{Branch, position_ik};
use ffsr::max_kappa::{MaxKappaOptions, best_attitude, kappa_curve};
use ffsr::{Robot, State};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::paper();
    let d = f64::to_radians;
    let k1 = State::new(d(-10.1), vec![d(-9.6), d(34.6), d(-10.2)]);
    let pose = robot.pose(&k1);
    let opts = MaxKappaOptions::default();
    c.bench_function("best_attitude (paper, K1 pose, current K1)", |b| {
        b.iter(|| best_attitude(&robot, black_box(&pose), Some(&k1), &opts).unwrap())
    });
    c.bench_function("best_attitude (paper, K1 pose, no current)", |b| {
        b.iter(|| best_attitude(&robot, black_box(&pose), None, &opts).unwrap())
    });
    c.bench_function("position_ik (paper, K1 pose)", |b| {
        b.iter(|| position_ik(&robot, black_box(&pose), black_box(0.3), Branch::Positive).unwrap())
    });
    c.bench_function("kappa_curve 1° (paper, K1 pose)", |b| {
        b.iter(|| kappa_curve(&robot, black_box(&pose), d(1.0)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
