//! The look-ahead method on the paper path (issue 10's target: < 100 ms on one core) and the
//! feasible start attitudes at a 0.1° grid (target: < 1 s on two cores); the qsm paper plan
//! and the `jacobian3` kernel alongside as references for the machine's load.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::Robot;
use ffsr::planner::{FeasibleOptions, Scenario, feasible_attitudes};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let la = Scenario::paper("lookahead").unwrap();
    let qsm = Scenario::paper("qsm").unwrap();
    let robot = Robot::paper();
    let state = Scenario::paper_initial_state();
    let mut g = c.benchmark_group("lookahead");
    g.sample_size(10);
    g.bench_function("jacobian3 + det (load reference)", |b| {
        b.iter(|| robot.jacobian_det(black_box(&state)).unwrap())
    });
    g.bench_function("paper qsm plan, 1 thread (reference)", |b| {
        b.iter(|| one.install(|| black_box(&qsm).run().unwrap()))
    });
    g.bench_function("paper lookahead plan, 1 thread", |b| {
        b.iter(|| one.install(|| black_box(&la).run().unwrap()))
    });
    let opts = FeasibleOptions { step: 0.1f64.to_radians(), ..FeasibleOptions::default() };
    g.bench_function("feasible attitudes, paper path, 0.1°, 2 threads", |b| {
        b.iter(|| two.install(|| feasible_attitudes(black_box(&la), &opts).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
