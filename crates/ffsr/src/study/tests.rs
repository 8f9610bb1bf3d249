use super::*;

#[test]
fn explore() {
    let seed: u64 = std::env::var("SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let n: usize = std::env::var("N").ok().and_then(|s| s.parse().ok()).unwrap_or(30);
    let t0 = std::time::Instant::now();
    let cases = generate(seed, n);
    eprintln!("generated {n} in {:?}", t0.elapsed());
    let mut below = 0;
    let mut counts = std::collections::BTreeMap::new();
    for c in &cases {
        let mut line = format!("{:4} {:9} {:5}", c.index(), c.shape(), c.aim().name());
        line += &format!(" T={:6.2}", c.path().duration());
        for m in ["none", "dls", "qsm"] {
            let t = std::time::Instant::now();
            let o = run_case(c, m).unwrap();
            let dt = t.elapsed();
            *counts.entry((m, o.stop_class.unwrap_or("ok"))).or_insert(0) += 1;
            if m == "none" && o.metrics.is_some_and(|x| x.went_below_threshold) {
                below += 1;
            }
            let mm = o.metrics;
            line += &format!(
                " | {m} {} {:?} k={:.3} rate={:.1} {:.1}ms",
                o.completed as u8,
                o.stop_class.unwrap_or("-"),
                mm.map(|x| x.min_tracking_kappa).unwrap_or(f64::NAN),
                mm.map(|x| x.max_joint_rate.to_degrees()).unwrap_or(f64::NAN),
                dt.as_secs_f64() * 1e3
            );
            if o.stop_class == Some("solver") {
                line += &format!(" [{}]", o.stop_reason.clone().unwrap_or_default());
            }
        }
        eprintln!("{line}");
    }
    eprintln!("none below κ0: {below}/{n}; {counts:?}; total {:?}", t0.elapsed());
}
