//! qsm's reconfiguration targets ([`Target`]): the paper's max-κ rule and the cost-aware
//! `nearest` and `lookahead`, checked with the robot's own kinematics (κ, tracking error, loop
//! closure recomputed from the recorded states) and against each other.

use ffsr::Robot;
use ffsr::model::{Base, Link};
use ffsr::planner::{Method, Plan, QsmOptions, Scenario, Target};

/// The paper's arm on a 5000 kg base (the paper's disc: inertia `m r²/2`, `r = 0.5 m`), the
/// paper's state S and path.
fn heavy_base(target: Target) -> Scenario {
    let rod = Link::slender_rod;
    let robot = Robot::new(
        Some("paper arm, 5000 kg base".into()),
        Base { mass: 5000.0, inertia: 625.0, joint_offset: 0.5 },
        vec![rod(100.0, 5.0), rod(120.0, 6.0), rod(150.0, 7.0)],
    )
    .unwrap();
    let mut s = Scenario::paper("qsm").unwrap();
    s.path = ffsr::path::DesiredPath::paper(robot.pose(&s.initial)).unwrap();
    s.robot = robot;
    s.method = Method::Qsm(QsmOptions { target, ..QsmOptions::default() });
    s
}

fn reconfiguration_time(plan: &Plan) -> f64 {
    plan.reconfigurations.iter().map(|r| r.duration).sum()
}

/// Every tracking record on the desired path and every reconfiguration closing its loop,
/// from the robot's kinematics.
fn check_exact(s: &Scenario, plan: &Plan) {
    for r in plan.tracking_records() {
        let pose = s.robot.pose(&r.state());
        let d = s.path.pose(r.tau);
        let e = [pose.attitude - d.attitude, pose.x - d.x, pose.y - d.y];
        assert!(e.iter().all(|v| v.abs() <= 1e-9), "t = {}: {e:?}", r.t);
    }
    for rc in &plan.reconfigurations {
        let (a, b) = (s.robot.pose(&rc.start), s.robot.pose(&rc.end));
        let c = [a.attitude - b.attitude, a.x - b.x, a.y - b.y];
        assert!(c.iter().all(|v| v.abs() <= 1e-9), "closure {c:?}");
    }
}

#[test]
fn the_paper_preset_keeps_max_kappa_and_other_scenarios_weigh_the_cost() {
    let Method::Qsm(o) = Scenario::paper("qsm").unwrap().method else { unreachable!() };
    assert_eq!(o.target, Target::MaxKappa);
    let Method::Qsm(o) = Scenario::paper_smooth("qsm").unwrap().method else { unreachable!() };
    assert_eq!(o.target, Target::MaxKappa);
    let Method::Qsm(o) = Method::general("qsm").unwrap() else { unreachable!() };
    assert_eq!((o.target, o.margin), (Target::Nearest, 0.02));
    assert_eq!(Method::general("dls"), Method::paper("dls"));
    for (name, t) in [("max_kappa", Target::MaxKappa), ("nearest", Target::Nearest)] {
        assert_eq!(name.parse::<Target>().unwrap(), t);
        assert_eq!(t.to_string(), name);
    }
    let e = "max-kappa".parse::<Target>().unwrap_err().to_string();
    assert_eq!(e, "method.target must be one of max_kappa, nearest, lookahead, got 'max-kappa'");
    let bad = Method::Qsm(QsmOptions { margin: f64::NAN, ..QsmOptions::default() });
    assert_eq!(
        bad.validate().unwrap_err().to_string(),
        "method.margin must be a finite number >= 0, got NaN"
    );
}

/// A 5000 kg base: the max-κ configuration of the trigger pose is 81° of base attitude away
/// and its loop swings the end-effector by metres; `nearest` reaches a configuration with
/// `κ ≥ κ0 + margin` whose future clears the rest of the path in a fraction of the time.
#[test]
fn nearest_on_a_heavy_base_takes_a_fraction_of_the_max_kappa_loop() {
    let far = heavy_base(Target::MaxKappa);
    let near = heavy_base(Target::Nearest);
    let (pf, pn) = (far.run().unwrap(), near.run().unwrap());
    assert!(pf.completed() && pn.completed(), "{:?} {:?}", pf.stop_reason(), pn.stop_reason());
    check_exact(&far, &pf);
    check_exact(&near, &pn);
    let (tf, tn) = (reconfiguration_time(&pf), reconfiguration_time(&pn));
    eprintln!("heavy base: max_kappa {tf:.3} s, nearest {tn:.3} s");
    assert!(tn <= 0.25 * tf, "nearest {tn} s vs max_kappa {tf} s");
    // Every target keeps the margin (κ recomputed), and tracking never goes below κ0.
    let Method::Qsm(o) = near.method else { unreachable!() };
    for rc in &pn.reconfigurations {
        let k = near.robot.kappa(&rc.end).unwrap();
        assert!(k >= o.threshold + o.margin, "target κ {k}");
    }
    for r in pn.tracking_records() {
        assert!(near.robot.kappa(&r.state()).unwrap() >= o.threshold * (1.0 - 1e-9));
    }
    // The same joint-rate limit holds on every record.
    let w = near.options.max_joint_rate;
    assert!(pn.records.iter().all(|r| r.rates.iter().all(|v| v.abs() <= w * (1.0 + 1e-9))));
}

/// A heavy base as a user would write it: the small servicer's arm (`examples/smallsat.toml`)
/// on a 5000 kg base of 15000 kg m² (joint 1 m from its centre), its paper-path scenario
/// (`examples/smallsat-paperpath.toml`). At τ = 9.05 s the arm is nearly stretched and the
/// joint-rate trigger fires; the max-κ configuration is 68° of base attitude away and its loop
/// takes 176 s (9.2 m of end-effector excursion). Configurations a degree away already have
/// 2.6 times the κ, but every one within 9° of base attitude only postpones the trigger (by
/// 0.2–2.5 s of path): the least base rotation whose future clears the path is ≈ 20°, and
/// the heavy base makes nearly all of it from loops. `nearest` then screens the whole fiber
/// for the cheapest start that clears, instead of taking the max-κ one because it clears.
#[test]
fn nearest_on_a_heavy_servicer_screens_for_the_cheapest_clearing_start() {
    let link = |mass, inertia, length| Link { mass, inertia, length, com: 0.5 };
    let robot = Robot::new(
        Some("smallsat arm, 5000 kg base".into()),
        Base { mass: 5000.0, inertia: 15000.0, joint_offset: 1.0 },
        vec![link(20.0, 6.6667, 2.0), link(15.0, 4.05, 1.8), link(10.0, 0.8333, 1.0)],
    )
    .unwrap();
    let run = |target| {
        let mut s = Scenario::paper("qsm").unwrap();
        s.initial = ffsr::State::new(0.0, [80f64, 60.0, -60.0].map(f64::to_radians).to_vec());
        s.path = ffsr::path::DesiredPath::paper(robot.pose(&s.initial)).unwrap();
        s.robot = robot.clone();
        s.method = Method::Qsm(QsmOptions { target, ..QsmOptions::default() });
        let p = s.run().unwrap();
        assert!(p.completed(), "{:?}", p.stop_reason());
        check_exact(&s, &p);
        let Method::Qsm(o) = s.method else { unreachable!() };
        for r in p.tracking_records() {
            assert!(s.robot.kappa(&r.state()).unwrap() >= o.threshold * (1.0 - 1e-9));
        }
        p
    };
    let (pf, pn) = (run(Target::MaxKappa), run(Target::Nearest));
    let (tf, tn) = (reconfiguration_time(&pf), reconfiguration_time(&pn));
    let turn = |p: &Plan| {
        let r = &p.reconfigurations[0];
        (r.end.base_attitude - r.start.base_attitude).to_degrees()
    };
    eprintln!(
        "heavy servicer: max_kappa {tf:.3} s ({:.1}° of base attitude), nearest {tn:.3} s \
         ({:.1}°), ratio {:.3}",
        turn(&pf),
        turn(&pn),
        tn / tf
    );
    assert_eq!((pf.reconfigurations.len(), pn.reconfigurations.len()), (1, 1));
    assert!(tf > 150.0, "max_kappa {tf} s");
    assert!(tn <= 0.45 * tf, "nearest {tn} s vs max_kappa {tf} s");
    assert!(turn(&pn) < 0.5 * turn(&pf));
}

/// qsm with the screened target on the paper path: completes, exact, and pauses no more
/// often than the paper's max-κ rule.
#[test]
fn qsm_with_the_lookahead_target_completes_the_paper_path() {
    let mut s = Scenario::paper("qsm").unwrap();
    s.method = Method::Qsm(QsmOptions { target: Target::Lookahead, ..QsmOptions::default() });
    let p = s.run().unwrap();
    assert!(p.completed(), "{:?}", p.stop_reason());
    check_exact(&s, &p);
    let paper = Scenario::paper("qsm").unwrap().run().unwrap();
    assert!(p.pauses() <= paper.pauses(), "{} vs {}", p.pauses(), paper.pauses());
    assert!(p.total_time() < paper.total_time(), "{} vs {}", p.total_time(), paper.total_time());
}
