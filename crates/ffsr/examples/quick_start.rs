//! The README's library example: plan the paper's path with quasi-self-motion.
//!
//! `cargo run --release -p ffsr --example quick_start` (tests/docs.rs checks that the README
//! shows exactly this code).

use ffsr::planner::Scenario;

fn main() -> Result<(), ffsr::Error> {
    // The paper's Section 6: its robot, state S, the 15 s path, QSM with κ0 = 0.05.
    let plan = Scenario::paper("qsm").expect("qsm is a method").run()?;
    let (done, t, kappa) = (plan.completed(), plan.total_time(), plan.min_tracking_kappa());
    println!("completed {done} in {t:.3} s, min κ while tracking {kappa:.4}");
    for r in &plan.reconfigurations {
        let (t0, k0, k1, dt) = (r.t_start, r.kappa_before, r.kappa_after, r.duration);
        println!("  reconfiguration at t = {t0:.3} s: κ {k0:.4} → {k1:.4} in {dt:.2} s");
    }
    Ok(())
}
