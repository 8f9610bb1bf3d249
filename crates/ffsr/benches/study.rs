//! A 100-case study (seed 1): generation alone, and generation plus none + dls + qsm on every
//! case, one thread (the per-case figure is the time / 100; qsm as the study runs it, with the
//! `nearest` target). The goal is 1000 cases ×
//! {none, dls, qsm} in < 60 s on 2 cores, i.e. < 120 ms of one core per case.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::study::{generate, generate_case, run_case};
use std::hint::black_box;

const CASES: usize = 100;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    g.bench_function("generate 100 cases (seed 1)", |b| b.iter(|| black_box(generate(1, CASES))));
    g.bench_function("100-case study: generate + none + dls + qsm (seed 1)", |b| {
        b.iter(|| {
            for i in 0..CASES {
                let case = generate_case(1, i);
                for m in ["none", "dls", "qsm"] {
                    black_box(run_case(&case, m).unwrap());
                }
            }
        })
    });
    let cases = generate(1, CASES);
    for m in ["none", "dls", "qsm"] {
        g.bench_function(format!("100-case study: {m} only"), |b| {
            b.iter(|| {
                for case in &cases {
                    black_box(run_case(case, m).unwrap());
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
