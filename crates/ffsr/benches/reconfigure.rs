//! The Basis-Algorithm reconfiguration solve alone, on the paper's first reconfiguration
//! (K1 → M1 of notes.md).

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::reconfigure::{ReconfigOptions, plan_reconfiguration};
use ffsr::{Robot, State};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::paper();
    let d = f64::to_radians;
    let k1 = State::new(d(-10.1), vec![d(-9.6), d(34.6), d(-10.2)]);
    let m1 = State::new(d(64.278), vec![d(-80.6338), d(25.0203), d(-3.9645)]);
    let opts = ReconfigOptions::default();
    c.bench_function("reconfiguration solve (paper K1→M1)", |b| {
        b.iter(|| plan_reconfiguration(&robot, black_box(&k1), black_box(&m1), &opts).unwrap())
    });
    let plan = plan_reconfiguration(&robot, &k1, &m1, &opts).unwrap();
    c.bench_function("reconfiguration sampling at 1 ms (paper K1→M1)", |b| {
        b.iter(|| plan.sample(&robot, black_box(1e-3)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
