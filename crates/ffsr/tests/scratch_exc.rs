use ffsr::planner::{Scenario, limit_violations};

#[test]
fn scratch() {
    let mut sc = Scenario::paper("qsm").unwrap();
    sc.options.limits.joint_accel = Some(100f64.to_radians());
    let p = sc.run().unwrap();
    eprintln!("{:?}", limit_violations(&sc.robot, &p, None));
    for r in &p.reconfigurations { eprintln!("{} {}", r.t_start, r.t_end); }
}
