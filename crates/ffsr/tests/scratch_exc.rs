use ffsr::planner::Scenario;
use ffsr::planner::tradeoff::{TradeoffOptions, excursion_tradeoff};

#[test]
fn scratch() {
    for sc in [Scenario::paper_smooth("qsm").unwrap(), Scenario::paper("qsm").unwrap()] {
        let t0 = std::time::Instant::now();
        let t = excursion_tradeoff(&sc, &TradeoffOptions::default()).unwrap();
        eprintln!("first at {:.3} ({:.2?})", t.first.t_start, t0.elapsed());
        for p in &t.points {
            eprintln!("{:?} {:?} -> {:?}", p.bound.position, p.bound.attitude.map(f64::to_degrees), p.found.as_ref().map(|f| (f.duration, f.excursion.position, f.excursion.attitude.to_degrees(), f.pieces)));
        }
    }
}
