use ffsr::max_kappa::{MaxKappaOptions, best_attitude};
use ffsr::reconfigure::{ReconfigOptions, plan_reconfiguration};
use ffsr::{Base, Link, Robot, State};
fn main() {
    let robot = Robot::new(
        Some("s".into()),
        Base { mass: 150.0, inertia: 25.0, joint_offset: 0.5 },
        vec![
            Link { mass: 20.0, inertia: 6.6667, length: 2.0, com: 0.5 },
            Link { mass: 15.0, inertia: 4.05, length: 1.8, com: 0.5 },
            Link { mass: 10.0, inertia: 0.8333, length: 1.0, com: 0.5 },
        ],
    )
    .unwrap();
    let d = f64::to_radians;
    let start = State::new(
        d(-49.30004680242484),
        vec![d(145.3996790366865), d(22.866620318267625), d(-39.14272255252928)],
    );
    let pose = robot.pose(&start);
    let best = best_attitude(&robot, &pose, Some(&start), &MaxKappaOptions::default()).unwrap();
    println!("start k {} target {:?} k {}", robot.kappa(&start).unwrap(), best.state, best.kappa);
    let t0 = std::time::Instant::now();
    let r = plan_reconfiguration(&robot, &start, &best.state, &ReconfigOptions::default()).unwrap();
    println!(
        "default: it {} K {} dur {:.3} err {:e} in {:?}",
        r.iterations(),
        r.harmonics(),
        r.duration(),
        r.attitude_error(),
        t0.elapsed()
    );
    let probot = Robot::paper();
    let k1 = State::new(d(-10.1), vec![d(-9.6), d(34.6), d(-10.2)]);
    let b =
        best_attitude(&probot, &probot.pose(&k1), Some(&k1), &MaxKappaOptions::default()).unwrap();
    let t0 = std::time::Instant::now();
    let r = plan_reconfiguration(&probot, &k1, &b.state, &ReconfigOptions::default()).unwrap();
    println!(
        "paper K1: it {} K {} dur {:.3} err {:e} in {:?}",
        r.iterations(),
        r.harmonics(),
        r.duration(),
        r.attitude_error(),
        t0.elapsed()
    );
    for h in 1..=10 {
        let o = ReconfigOptions { harmonics: h, grow_harmonics: false, ..Default::default() };
        match plan_reconfiguration(&robot, &start, &best.state, &o) {
            Ok(r) => println!(
                "h {h}: ok it {} dur {:.3} err {:e}",
                r.iterations(),
                r.duration(),
                r.attitude_error()
            ),
            Err(e) => println!("h {h}: {e}"),
        }
    }
}
#[allow(dead_code)]
fn paper() {}
