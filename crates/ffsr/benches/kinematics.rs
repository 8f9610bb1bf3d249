//! One evaluation of the generalized Jacobian and its determinant for the paper robot
//! (target ≤ 200 ns), plus the pieces around it.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::{Robot, State};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::paper();
    let d = f64::to_radians;
    let s = State::new(d(18.0), vec![d(-35.0), d(27.0), d(-5.0)]);
    c.bench_function("jacobian3 + det (paper robot)", |b| {
        b.iter(|| robot.jacobian3(black_box(&s)).unwrap().determinant())
    });
    c.bench_function("momentum row (paper robot)", |b| {
        b.iter(|| robot.momentum_row(black_box(&s)))
    });
    c.bench_function("vm pose (paper robot)", |b| b.iter(|| robot.vm_pose(black_box(&s))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
