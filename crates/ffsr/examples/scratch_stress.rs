use ffsr::path::{DesiredPath, Trapezoid};
use ffsr::planner::{Method, PlanOptions, plan};
use ffsr::{Base, Link, Robot, State};
struct Lcg(u64);
impl Lcg {
    fn u(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    fn r(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
}
fn main() {
    let seed: u64 = std::env::args().nth(1).map_or(1, |s| s.parse().unwrap());
    let cases: usize = std::env::args().nth(2).map_or(50, |s| s.parse().unwrap());
    let mut g = Lcg(seed);
    let mut counts = std::collections::BTreeMap::new();
    for c in 0..cases {
        let bm = g.r(50.0, 5000.0);
        let links: Vec<Link> = (0..3)
            .map(|_| {
                let m = g.r(5.0, 300.0);
                let l = g.r(0.5, 8.0);
                Link {
                    mass: m,
                    inertia: m * l * l / 12.0 * g.r(0.7, 1.3),
                    length: l,
                    com: g.r(0.3, 0.7),
                }
            })
            .collect();
        let side = (bm / 500.0f64).sqrt().max(0.3);
        let robot = match Robot::new(
            None,
            Base { mass: bm, inertia: bm * side * side / 6.0, joint_offset: side / 2.0 },
            links,
        ) {
            Ok(r) => r,
            Err(_) => continue,
        };
        let mut st;
        loop {
            st = State::new(g.r(-3.0, 3.0), vec![g.r(-3.0, 3.0), g.r(-3.0, 3.0), g.r(-3.0, 3.0)]);
            if robot.kappa(&st).unwrap()
                > 0.1 * robot.links().iter().map(|l| l.length).sum::<f64>().powi(2) / 100.0
            {
                break;
            }
        }
        let reach: f64 = robot.links().iter().map(|l| l.length).sum();
        let dur = 15.0;
        let tr = |rate: f64| Trapezoid { rate, ramp: 1.0, duration: dur };
        let path = DesiredPath::trapezoid(
            robot.pose(&st),
            [tr(g.r(-0.02, 0.02)), tr(g.r(-0.02, 0.02) * reach), tr(g.r(-0.02, 0.02) * reach)],
        )
        .unwrap();
        let k0 = robot.kappa(&st).unwrap() * 0.5;
        let m = Method::Qsm {
            threshold: k0,
            grid_step: 1f64.to_radians(),
            harmonics: None,
            max_reconfigurations: 20,
            rate_trigger: true,
            time_scaling: ffsr::planner::TimeScaling::RateOptimal,
        };
        let t0 = std::time::Instant::now();
        match plan(&robot, &st, &path, &m, &PlanOptions::default()) {
            Ok(p) => {
                let cls = p.stop_class().map_or("completed", |c| c.name());
                *counts.entry(cls).or_insert(0) += 1;
                if cls == "solver" {
                    println!("case {c}: {} ({:?})", p.stop_reason().unwrap(), t0.elapsed());
                } else if !p.reconfigurations.is_empty() {
                    println!(
                        "case {c}: {cls} recs {} ranks {:?} K {:?} dur {:.2} ({:?})",
                        p.reconfigurations.len(),
                        p.reconfigurations.iter().map(|r| r.target_rank).collect::<Vec<_>>(),
                        p.reconfigurations.iter().map(|r| r.harmonics).collect::<Vec<_>>(),
                        p.reconfiguration_time(),
                        t0.elapsed()
                    );
                }
            }
            Err(e) => {
                *counts.entry("error").or_insert(0) += 1;
                println!("case {c}: error {e}");
            }
        }
    }
    println!("{counts:?}");
}
