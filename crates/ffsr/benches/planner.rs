//! The planner on the paper's Section 6 study (RK4, 1 ms): all three methods in one iteration
//! (the target: < 20 ms on one core), each method alone, and the quasi-self-motion
//! step at the planner's own K1 state (max-κ search, reconfiguration solve, sampling).

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::max_kappa::{MaxKappaOptions, best_attitude};
use ffsr::planner::{Method, Scenario, TimeScaling};
use ffsr::reconfigure::{ReconfigOptions, plan_reconfiguration};
use std::hint::black_box;

fn paper(method: &str) -> Scenario {
    let mut s = Scenario::paper(method).unwrap();
    // The paper's open loop; the closed loop costs the same per step.
    s.options.feedback_gain = 0.0;
    s
}

fn bench(c: &mut Criterion) {
    let studies: Vec<Scenario> = ["none", "dls", "qsm"].iter().map(|m| paper(m)).collect();
    let mut g = c.benchmark_group("planner");
    g.sample_size(20);
    g.bench_function("paper study: none + dls + qsm (rk4, 1 ms)", |b| {
        b.iter(|| {
            for s in &studies {
                black_box(s.run().unwrap());
            }
        })
    });
    for s in &studies {
        g.bench_function(format!("paper {} (rk4, 1 ms)", s.method.name()), |b| {
            b.iter(|| black_box(s.run().unwrap()))
        });
    }
    g.finish();

    // The first quasi-self-motion of the paper run, as the planner does it.
    let qsm = &studies[2];
    let plan = qsm.run().unwrap();
    let start = plan.reconfigurations[0].start.clone();
    let robot = &qsm.robot;
    let pose = robot.pose(&start);
    let Method::Qsm(ffsr::planner::QsmOptions { time_scaling, .. }) = qsm.method else {
        unreachable!()
    };
    let mk = MaxKappaOptions::default();
    let target = best_attitude(robot, &pose, Some(&start), &mk).unwrap().state;
    let opts = ReconfigOptions { time_scaling, ..ReconfigOptions::default() };
    let mut g = c.benchmark_group("qsm step at K1");
    g.bench_function("max-κ search (1° grid)", |b| {
        b.iter(|| best_attitude(robot, black_box(&pose), Some(&start), &mk).unwrap())
    });
    g.bench_function("reconfiguration solve", |b| {
        b.iter(|| plan_reconfiguration(robot, black_box(&start), &target, &opts).unwrap())
    });
    let rec = plan_reconfiguration(robot, &start, &target, &opts).unwrap();
    g.bench_function("reconfiguration sampling at 1 ms (uniform)", |b| {
        b.iter(|| rec.sample(robot, black_box(1e-3)))
    });
    let ro = ReconfigOptions { time_scaling: TimeScaling::RateOptimal, ..opts };
    let rec = plan_reconfiguration(robot, &start, &target, &ro).unwrap();
    g.bench_function("reconfiguration sampling at 1 ms (rate-optimal)", |b| {
        b.iter(|| rec.sample(robot, black_box(1e-3)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
