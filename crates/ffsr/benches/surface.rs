//! Singular surface of the paper robot (sweep + branch tracing), at the paper's 2° θ1 step
//! and at 0.1°.

use criterion::{Criterion, criterion_group, criterion_main};
use ffsr::Robot;
use ffsr::singularity::{SurfaceOptions, singular_surface};
use std::hint::black_box;

fn surface(c: &mut Criterion) {
    let robot = Robot::paper();
    for step in [2.0f64, 0.1] {
        let opts = SurfaceOptions { step: step.to_radians(), ..SurfaceOptions::default() };
        c.bench_function(&format!("surface paper step {step}deg"), |b| {
            b.iter(|| singular_surface(black_box(&robot), &opts, None).unwrap())
        });
    }
}

criterion_group!(benches, surface);
criterion_main!(benches);
