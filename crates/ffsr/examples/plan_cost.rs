//! One DLS plan and one qsm plan of the paper's Section 6 study (RK4, 1 ms, default options):
//! a fixed workload whose instruction count (`valgrind --tool=callgrind`, `perf stat -e
//! instructions`) compares planner versions on a loaded machine, where seconds do not.
//!
//! `cargo run --release -p ffsr --example plan_cost`

use ffsr::planner::Scenario;

fn main() {
    for method in ["dls", "qsm"] {
        let plan = Scenario::paper(method).expect("a paper method").run().expect("the paper plan");
        println!(
            "{method}: {} records, total time {:.6} s, min κ {:.6e}",
            plan.records.len(),
            plan.total_time(),
            plan.min_kappa()
        );
    }
}
