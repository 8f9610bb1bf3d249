//! Plan the paper's path (Sec. 6) with the three methods and compare them.
//!
//! `cargo run -p ffsr --release --example paper_path`

use ffsr::planner::Scenario;

fn main() -> Result<(), ffsr::Error> {
    for method in ["none", "dls", "qsm"] {
        let plan = Scenario::paper(method).expect("a paper method").run()?;
        let e = plan.max_tracking_error();
        println!(
            "{method:>4}: completed {:5}  min κ {:.4}  max error {:.2e}° {:.2e} m  \
             reconfigurations {}  added {:.2} s",
            plan.completed(),
            plan.min_kappa(),
            e[0].to_degrees(),
            e[1].max(e[2]),
            plan.reconfigurations.len(),
            plan.total_time() - plan.path_time(),
        );
        if let Some(stop) = &plan.stop {
            println!("      stopped: {stop}");
        }
        for r in &plan.reconfigurations {
            println!(
                "      reconfiguration at t = {:.3} s: κ {:.4} → {:.4} in {:.2} s, amplitude {:.1}°",
                r.t_start,
                r.kappa_before,
                r.kappa_after,
                r.duration,
                r.max_amplitude.to_degrees()
            );
        }
    }
    Ok(())
}
