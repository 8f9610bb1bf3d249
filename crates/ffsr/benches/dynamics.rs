//! Free-floating inverse dynamics of the paper robot (three links): the reduced inertia `H*`,
//! the joint torques `τ = H* θ̈ + c*` at one state, and torques for every record of the paper
//! plans.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::dynamics::joint_torques;
use ffsr::planner::{Scenario, plan_dynamics};
use ffsr::{Robot, State};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::paper();
    let d = f64::to_radians;
    let s = State::new(d(18.0), vec![d(-35.0), d(27.0), d(-5.0)]);
    let (rates, acc) = ([0.4, -0.7, 0.9], [1.1, 0.3, -2.0]);
    c.bench_function("reduced_inertia (paper robot)", |b| {
        b.iter(|| robot.reduced_inertia(black_box(&s.joints)))
    });
    c.bench_function("joint_torques (paper robot)", |b| {
        b.iter(|| joint_torques(&robot, black_box(&s), black_box(&rates), black_box(&acc)).unwrap())
    });
    for method in ["dls", "qsm"] {
        let scenario = Scenario::paper(method).unwrap();
        let plan = scenario.run().unwrap();
        let name = format!("plan_dynamics (paper {method}, {} records)", plan.records.len());
        c.bench_function(&name, |b| b.iter(|| plan_dynamics(&robot, black_box(&plan)).unwrap()));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
