use ffsr::path::DesiredPath;
use ffsr::planner::{Method, PlanOptions, plan};
use ffsr::reconfigure::{ReconfigOptions, plan_bounded, BoundedOptions, ExcursionBound};
use ffsr::{Robot, State};

#[test]
fn scratch() {
    let robot = Robot::paper();
    let s0 = State::new(18f64.to_radians(), vec![-35f64.to_radians(), 27f64.to_radians(), -5f64.to_radians()]);
    let path = DesiredPath::paper(robot.pose(&s0)).unwrap();
    let p = plan(&robot, &s0, &path, &Method::paper("qsm").unwrap(), &PlanOptions::default()).unwrap();
    for (bm, bd) in [(3.0, 30.0), (1.0, 10.0), (0.5, 5.0)] {
    let bound = ExcursionBound { position: Some(bm), attitude: Some(f64::to_radians(bd)) };
    for r in p.reconfigurations.iter() {
        let t0 = std::time::Instant::now();
        let b = plan_bounded(&robot, &r.start, &r.end, &ReconfigOptions::default(), &BoundedOptions::new(bound, 1e-3));
        match b {
            Ok(b) => eprintln!("bound {bm} m {bd} deg t={:.2}: pieces {} duration {:.3} exc {:.3} m {:.2} deg solves {} ({:.2?})", r.t_start, b.pieces.len(), b.duration(), b.excursion.position, b.excursion.attitude.to_degrees(), b.solves, t0.elapsed()),
            Err(u) => eprintln!("bound {bm} t={:.2}: unmet {:?} ({:.2?})", r.t_start, u, t0.elapsed()),
        }
    }}
}
