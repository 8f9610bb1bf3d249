//! Phase-plane time laws: the time-optimal law of the paper's first reconfiguration (K1 → M1)
//! under rate, acceleration and torque limits, and the whole C¹ paper plan (qsm, 100 °/s²).

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::planner::Scenario;
use ffsr::reconfigure::{ReconfigOptions, TIME_LAW_INTERVALS, plan_reconfiguration};
use ffsr::timelaw::{Boundary, Bounds};
use ffsr::{Robot, State};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::paper();
    let d = f64::to_radians;
    let k1 = State::new(d(-10.1), vec![d(-9.6), d(34.6), d(-10.2)]);
    let m1 = State::new(d(64.278), vec![d(-80.6338), d(25.0203), d(-3.9645)]);
    let rec = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
    let bounds = Bounds {
        joint_rate: d(50.0),
        joint_accel: Some(d(100.0)),
        joint_torque: Some(vec![2000.0; 3]),
        base_rate: None,
    };
    let name = format!("time-optimal law, K1→M1, accel + torque ({TIME_LAW_INTERVALS} intervals)");
    c.bench_function(&name, |b| {
        b.iter(|| {
            rec.time_optimal(
                &robot,
                black_box(&bounds),
                TIME_LAW_INTERVALS,
                Boundary::Rest,
                Boundary::Rest,
            )
            .unwrap()
        })
    });
    let mut sc = Scenario::paper("qsm").unwrap();
    sc.options.limits.joint_accel = Some(d(100.0));
    c.bench_function("C¹ paper plan (qsm, 100 °/s², RK4 1 ms)", |b| {
        b.iter(|| black_box(&sc).run().unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
