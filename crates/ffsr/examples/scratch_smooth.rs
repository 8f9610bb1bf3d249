use ffsr::planner::{Phase, Scenario};
fn main() {
    let mut sc = Scenario::paper("qsm").unwrap();
    let args: Vec<String> = std::env::args().collect();
    if args.len() > 3 {
        sc.method = ffsr::planner::Method::paper(&args[3]).unwrap();
    }
    let acc: f64 = args.get(1).map(|v| v.parse().unwrap()).unwrap_or(100.0);
    if acc > 0.0 {
        sc.options.limits.joint_accel = Some(acc.to_radians());
    }
    if let Some(t) = args.get(2) {
        let t: f64 = t.parse().unwrap();
        if t > 0.0 {
            sc.options.limits.joint_torque = Some([t; 3]);
        }
    }
    if let Some(b) = args.get(4) {
        let b: f64 = b.parse().unwrap();
        sc.options.limits.base_rate = Some(b.to_radians());
    }
    let t0 = std::time::Instant::now();
    let plan = sc.run().unwrap();
    eprintln!(
        "planned in {:?}; completed {} stop {:?}; records {}",
        t0.elapsed(),
        plan.completed,
        plan.stop_reason(),
        plan.records.len()
    );
    for r in &plan.reconfigurations {
        eprintln!(
            "reconf t {:.3} tau {:.3} dur {:.3} closure {:e} kb {:.4} ka {:.4}",
            r.t_start, r.tau, r.duration, r.loop_closure_error, r.kappa_before, r.kappa_after
        );
    }
    let h = sc.options.step;
    let (mut max_d, mut max_d_rec, mut max_rate) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst = (0, 0.0);
    for (k, w) in plan.records.windows(2).enumerate() {
        for i in 0..3 {
            let d = (w[1].rates[i] - w[0].rates[i]).abs() / h;
            if d > max_d {
                worst = (k, d);
            }
            max_d = max_d.max(d);
            if w[1].phase == Phase::Reconfigure && w[0].phase == Phase::Reconfigure {
                max_d_rec = max_d_rec.max(d);
            }
            max_rate = max_rate.max(w[1].rates[i].abs());
        }
    }
    eprintln!(
        "max |Δrate|/h {:.9} °/s² at record {} (t {:.4}), in reconfigurations {:.9} °/s² (limit {acc}); max rate {:.9} °/s",
        max_d.to_degrees(),
        worst.0,
        plan.records[worst.0].t,
        max_d_rec.to_degrees(),
        max_rate.to_degrees()
    );
    let dy = ffsr::dynamics::plan_dynamics(&sc.robot, &plan).unwrap();
    eprintln!(
        "peak record torque {:.4} N·m; max torque {:.4}; total {:.4} s path {:.4} s added {:.4}",
        dy.max_record_torque(),
        dy.max_joint_torque(),
        plan.total_time(),
        plan.path_time(),
        plan.total_time() - plan.path_time()
    );
    let e = plan.max_tracking_error();
    eprintln!(
        "tracking err {:e} {:e} {:e}; min tracking κ {:.6}",
        e[0],
        e[1],
        e[2],
        plan.min_tracking_kappa()
    );
    let mb = plan.records.iter().map(|r| r.base_rate.abs()).fold(0.0, f64::max);
    let mbt = plan
        .records
        .iter()
        .filter(|r| r.phase == Phase::Track)
        .map(|r| r.base_rate.abs())
        .fold(0.0, f64::max);
    eprintln!("max base rate {:.6} °/s (tracking {:.6})", mb.to_degrees(), mbt.to_degrees());
    let r0 = &plan.records[0];
    let rl = plan.records.last().unwrap();
    eprintln!("first rates {:?} last rates {:?} t {}", r0.rates, rl.rates, rl.t);
}
