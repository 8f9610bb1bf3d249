use ffsr::path::DesiredPath;
use ffsr::planner::{Limits, Method, PlanOptions, plan};
use ffsr::reconfigure::{BoundedOptions, ExcursionBound, ReconfigOptions, TIME_LAW_INTERVALS, plan_bounded, minimise_excursion, path_excursion, plan_reconfiguration};
use ffsr::timelaw::{Boundary, Bounds};
use ffsr::{Robot, State};

#[test]
fn scratch() {
    let robot = Robot::paper();
    let s0 = State::new(18f64.to_radians(), vec![-35f64.to_radians(), 27f64.to_radians(), -5f64.to_radians()]);
    let path = DesiredPath::paper(robot.pose(&s0)).unwrap();
    let opts = PlanOptions { limits: Limits { joint_accel: Some(100f64.to_radians()), ..Limits::none() }, ..PlanOptions::default() };
    let p = plan(&robot, &s0, &path, &Method::paper("qsm").unwrap(), &opts).unwrap();
    let bounds = Bounds { joint_rate: 50f64.to_radians(), joint_accel: Some(100f64.to_radians()), joint_torque: None, base_rate: None };
    let c1 = |x: &ffsr::reconfigure::Reconfiguration| Ok(x.time_optimal(&robot, &bounds, TIME_LAW_INTERVALS, Boundary::Rest, Boundary::Rest)?.duration());
    for r in p.reconfigurations.iter() { eprintln!("unbounded C1: t={:.3} dur {:.3} start {:?} end {:?}", r.t_start, r.duration, r.start, r.end); }
    let bound = ExcursionBound { position: Some(1.0), attitude: Some(f64::to_radians(10.0)) };
    for r in p.reconfigurations.iter() {
        let t0 = std::time::Instant::now();
        let b = plan_bounded(&robot, &r.start, &r.end, &ReconfigOptions::default(), &BoundedOptions::new(bound), &c1);
        let el = t0.elapsed();
        match b {
            Ok(b) => eprintln!("t={:.2}: pieces {} duration C1 {:.3} exc {:.3} m {:.2} deg solves {} ({:.2?})", r.t_start, b.pieces.len(), b.duration, b.excursion.position, b.excursion.attitude.to_degrees(), b.solves, el),
            Err(u) => eprintln!("t={:.2}: unmet {:?} ({:.2?})", r.t_start, u, el),
        }
    }
    let r = &p.reconfigurations[0];
    let free = plan_reconfiguration(&robot, &r.start, &r.end, &ReconfigOptions::default()).unwrap();
    let origin = robot.vm_pose(&r.start);
    for k in [4, 6, 8, 10, 12] {
        let t0 = std::time::Instant::now();
        match minimise_excursion(&robot, &free, k, 0.985, &bound, 1.5, &ReconfigOptions::default()) {
            Some(x) => { let e = path_excursion(&robot, &x, &origin); eprintln!("K={k}: rate {:.3} C1 {:.3} exc {:.3} {:.2} ({:.2?})", x.duration(), c1(&x).unwrap(), e.position, e.attitude.to_degrees(), t0.elapsed()); }
            None => eprintln!("K={k}: none"),
        }
    }
}
