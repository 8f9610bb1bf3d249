//! Declared limits on real plans: `limit_violations` and `plan_metrics` on the paper path for
//! every method (measures recomputed here from the records and the direct kinematics), and
//! joint ranges: qsm keeps them by `joint_range` reconfigurations, none/dls stop at them.

use crate::common;

use ffsr::max_kappa::{MaxKappaOptions, best_attitude, fiber_targets, within_joint_ranges};
use ffsr::model::JointRange;
use ffsr::planner::plan_dynamics;
use ffsr::planner::{
    LimitKind, Limits, Phase, Plan, Scenario, Stop, StopClass, Trigger, limit_violations,
    plan_metrics,
};
use ffsr::{Robot, State};

fn deg(v: f64) -> f64 {
    v.to_radians()
}

fn max_rate(plan: &Plan) -> (f64, f64) {
    let mut best = (0.0, 0.0);
    for r in &plan.records {
        for v in r.rates {
            if v.abs() > best.0 {
                best = (v.abs(), r.t);
            }
        }
    }
    best
}

#[test]
fn dls_on_the_paper_path_exceeds_a_low_rate_limit() {
    let mut s = Scenario::paper("dls").unwrap();
    // DLS peaks at ≈ 21 °/s on this path (K = 10 1/s).
    s.options.max_joint_rate = deg(10.0);
    let plan = s.run().unwrap();
    assert!(plan.completed());
    let v = limit_violations(&s.robot, &plan, None);
    assert_eq!(v.len(), 1, "{v:?}");
    let v = v[0];
    assert_eq!(v.limit, LimitKind::JointRate);
    let (worst, t) = max_rate(&plan);
    assert_eq!((v.worst, v.t), (worst, t));
    assert!(v.worst > deg(10.0) * 2.0, "{}", v.worst.to_degrees());
    // Every record over the limit is counted.
    let over = plan
        .records
        .iter()
        .flat_map(|r| r.rates)
        .filter(|w| w.abs() > deg(10.0) * (1.0 + 1e-9))
        .count();
    assert_eq!(v.samples, over);
    assert_eq!(v.phase, Phase::Track);
}

#[test]
fn paper_qsm_keeps_the_rate_limit_and_measures_its_swings() {
    let s = Scenario::paper("qsm").unwrap();
    let plan = s.run().unwrap();
    assert!(plan.completed());
    // The rate trigger and the rate-optimal time law keep 50 °/s on every record.
    assert!(limit_violations(&s.robot, &plan, None).is_empty());

    // Excursion from the direct kinematics of each record against the pose at the trigger
    // state (the report's start), independent of the records' `desired` field.
    let m = plan_metrics(&s.robot, &plan, None);
    assert_eq!(m.reconfiguration_excursions.len(), plan.reconfigurations.len());
    for (i, rc) in plan.reconfigurations.iter().enumerate() {
        let p0 = s.robot.pose(&rc.start);
        let (mut dm, mut da) = (0.0f64, 0.0f64);
        for r in plan.records.iter().filter(|r| r.t >= rc.t_start && r.t <= rc.t_end) {
            let p = s.robot.pose(&r.state());
            dm = dm.max((p.x - p0.x).hypot(p.y - p0.y));
            da = da.max((p.attitude - p0.attitude).abs());
        }
        let e = m.reconfiguration_excursions[i];
        assert!((e.position - dm).abs() < 1e-9, "{i}: {e:?} vs {dm}");
        assert!((e.attitude - da).abs() < 1e-9, "{i}: {e:?} vs {da}");
        assert!(dm > 1.0, "reconfiguration {i} swings by {dm} m");
    }
    // The numbers: up to 5.4 m and 50°.
    assert!((5.0..6.0).contains(&m.max_excursion.position), "{:?}", m.max_excursion);
    let (lo, hi) = m.base_attitude_range;
    let (blo, bhi) = plan
        .records
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r.base_attitude), b.max(r.base_attitude)));
    assert_eq!((lo, hi), (blo, bhi));
    let d = plan_dynamics(&s.robot, &plan).unwrap();
    assert_eq!(m.max_joint_accel, Some(d.max_joint_accel()));
    assert_eq!(m.max_joint_torque, Some(d.max_joint_torque()));

    // The same plan checked against limits it was not planned for (set afterwards, so the
    // check does not depend on how a planner honours them).
    let mut checked = plan.clone();
    checked.options.limits = Limits {
        joint_accel: Some(deg(100.0)),
        joint_torque: Some([1000.0; 3]),
        base_rate: Some(deg(10.0)),
        excursion_m: Some(1.0),
        excursion_rad: Some(deg(10.0)),
    };
    let v = limit_violations(&s.robot, &checked, Some(&d));
    let kinds: Vec<LimitKind> = v.iter().map(|v| v.limit).collect();
    assert_eq!(
        kinds,
        [
            LimitKind::JointAccel,
            LimitKind::JointTorque,
            LimitKind::BaseRate,
            LimitKind::ExcursionPosition,
            LimitKind::ExcursionAttitude
        ]
    );
    // The worst excursion is the largest one, in a reconfiguration.
    assert_eq!(v[3].worst, m.max_excursion.position);
    assert_eq!(v[4].worst, m.max_excursion.attitude);
    assert_eq!(v[3].phase, Phase::Reconfigure);
    assert!(v[3].reconfiguration.is_some());
    // The rate steps at the triggers are the worst accelerations (≈ 83 000 °/s², issue 9).
    assert!(v[0].worst.to_degrees() > 1e4, "{}", v[0]);
    assert_eq!(v[0].worst, d.max_joint_accel());
    assert_eq!(v[1].worst, d.max_joint_torque());
    assert_eq!(v[2].worst, m.max_base_rate);
}

#[test]
fn none_exceeds_the_rate_limit_before_its_blow_up() {
    let s = Scenario::paper("none").unwrap();
    let plan = s.run().unwrap();
    assert!(!plan.completed());
    let v = limit_violations(&s.robot, &plan, None);
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].worst, max_rate(&plan).0);
}

/// The paper robot with `θ1 ∈ [−120°, −20°]`: on the paper path θ1 rises from −35° to −10°
/// before the first κ trigger, so tracking meets the range end first.
fn ranged_robot() -> Robot {
    Robot::paper()
        .with_joint_ranges(vec![Some(JointRange { min: deg(-120.0), max: deg(-20.0) }), None, None])
        .unwrap()
}

fn ranged(method: &str) -> Scenario {
    let mut s = Scenario::paper(method).unwrap();
    s.robot = ranged_robot();
    s
}

fn inside(robot: &Robot, plan: &Plan) -> bool {
    plan.records.iter().all(|r| robot.joint_range_exit(&r.joints).is_none())
}

#[test]
fn qsm_keeps_a_joint_range_by_joint_range_reconfigurations() {
    let s = ranged("qsm");
    let plan = s.run().unwrap();
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    assert!(inside(&s.robot, &plan));
    let first = &plan.reconfigurations[0];
    assert_eq!(first.trigger, Trigger::JointRange);
    // Triggered just before θ1 would pass −20°, well above κ0.
    assert!(first.start.joints[0] <= deg(-20.0) && first.start.joints[0] > deg(-20.5));
    assert!(first.kappa_before > 0.05);
    for rc in &plan.reconfigurations {
        assert!(within_joint_ranges(&s.robot, &rc.end), "{:?}", rc.end);
        assert!(rc.loop_closure_error < 1e-9);
    }
    assert!(limit_violations(&s.robot, &plan, None).is_empty());
    // Tracking stays exact.
    let e = plan.max_tracking_error();
    assert!(e.iter().all(|v| *v < 1e-9), "{e:?}");
}

#[test]
fn none_and_dls_stop_at_a_joint_range() {
    for method in ["none", "dls"] {
        let s = ranged(method);
        let plan = s.run().unwrap();
        assert!(!plan.completed());
        assert_eq!(plan.stop_class(), Some(StopClass::Limit), "{method}");
        let Some(Stop::JointRange { joint, angle, max, .. }) = plan.stop else {
            panic!("{method}: {:?}", plan.stop)
        };
        assert_eq!(joint, 0);
        assert!(angle > max && max == deg(-20.0));
        assert!(inside(&s.robot, &plan), "{method}");
        assert!(limit_violations(&s.robot, &plan, None).is_empty());
        let last = plan.records.last().unwrap();
        assert!(last.joints[0] > deg(-20.5), "{method}: {}", last.joints[0].to_degrees());
    }
}

/// On the C¹ path clock (an acceleration limit) the joint ranges are kept while tracking too:
/// `dls` comes to rest before θ1 passes −20° and stops there; `qsm` reconfigures there.
#[test]
fn the_c1_clock_keeps_the_joint_ranges() {
    for method in ["dls", "qsm"] {
        let mut s = Scenario::paper_smooth(method).unwrap();
        s.robot = ranged_robot();
        let plan = s.run().unwrap();
        assert!(inside(&s.robot, &plan), "{method}");
        let last = plan.records.last().unwrap();
        assert!(last.rates.iter().all(|v| *v == 0.0), "{method}: at rest");
        if method == "dls" {
            let Some(Stop::JointRange { joint, angle, max, .. }) = plan.stop else {
                panic!("{method}: {:?}", plan.stop)
            };
            assert_eq!(joint, 0);
            assert!(angle > max && max == deg(-20.0));
            assert!(last.joints[0] > deg(-20.5), "{}", last.joints[0].to_degrees());
        } else {
            let first = &plan.reconfigurations[0];
            assert_eq!(first.trigger, Trigger::JointRange, "{:?}", plan.stop_reason());
            assert!(first.start.joints[0] <= deg(-20.0) && first.start.joints[0] > deg(-20.5));
            for rc in &plan.reconfigurations {
                assert!(within_joint_ranges(&s.robot, &rc.end), "{:?}", rc.end);
            }
        }
    }
}

#[test]
fn an_initial_state_outside_a_range_is_bad_input() {
    let mut s = ranged("qsm");
    s.initial = State::new(deg(18.0), vec![deg(-10.0), deg(27.0), deg(-5.0)]);
    let e = s.run().unwrap_err().to_string();
    assert!(e.contains("initial.joints_deg[1]") && e.contains("link[1].angle_range_deg"), "{e}");
}

#[test]
fn fiber_targets_lie_inside_the_ranges() {
    // K1 of the paper: its max-κ configuration has θ1 ≈ −80°. A range θ1 ∈ [−60°, 60°]
    // excludes it; every listed target is inside (with the margin) and at the same pose.
    let k1 = State::new(deg(-9.862), vec![deg(-9.720), deg(34.586), deg(-10.167)]);
    let free = Robot::paper();
    let best =
        best_attitude(&free, &free.pose(&k1), Some(&k1), &MaxKappaOptions::default()).unwrap();
    assert!(best.state.joints[0] < deg(-60.0), "{:?}", best.state);
    let robot = Robot::paper()
        .with_joint_ranges(vec![Some(JointRange { min: deg(-60.0), max: deg(60.0) }), None, None])
        .unwrap();
    let targets = fiber_targets(&robot, &k1, 0.06, 6, &MaxKappaOptions::default()).unwrap();
    assert!(!targets.is_empty());
    let pose = robot.pose(&k1);
    for t in &targets {
        assert!(t.state.joints[0] >= deg(-55.0) && t.state.joints[0] <= deg(55.0), "{t:?}");
        assert!(t.kappa >= 0.06);
        let p = robot.pose(&t.state);
        assert!((p.x - pose.x).abs() < 1e-9 && (p.y - pose.y).abs() < 1e-9);
        assert!((p.attitude - pose.attitude).abs() < 1e-9);
    }
    // Without ranges the list starts with the max-κ configuration.
    let all = fiber_targets(&free, &k1, 0.06, 6, &MaxKappaOptions::default()).unwrap();
    assert_eq!(all[0], best);
}

/// The small servicer of issue 8 (150 kg base, 4.8 m arm); its unconstrained first
/// reconfiguration on the paper path swings θ1 to 236°, through the base.
fn servicer(range: Option<JointRange>) -> Robot {
    common::servicer().with_joint_ranges(vec![range, None, None]).unwrap()
}

#[test]
fn a_range_no_path_keeps_is_a_limit_stop_not_a_solver_failure() {
    use ffsr::path::{DesiredPath, Trapezoid};
    use ffsr::planner::{Method, PlanOptions, plan};
    let initial = State::new(0.0, vec![deg(80.0), deg(60.0), deg(-60.0)]);
    let run = |robot: &Robot| {
        let tr = |rate, ramp| Trapezoid { rate, ramp, duration: 15.0 };
        let path = DesiredPath::trapezoid(
            robot.pose(&initial),
            [tr(deg(-0.07), 0.35), tr(-0.05, 0.25), tr(0.04, 0.2)],
        )
        .unwrap();
        plan(robot, &initial, &path, &Method::paper("qsm").unwrap(), &PlanOptions::default())
            .unwrap()
    };
    let free = run(&servicer(None));
    assert!(free.completed());
    let peak = free.records.iter().map(|r| r.joints[0]).fold(f64::MIN, f64::max);
    assert!(peak > deg(180.0), "{}", peak.to_degrees());
    let robot = servicer(Some(JointRange { min: deg(-150.0), max: deg(150.0) }));
    let p = run(&robot);
    assert!(inside(&robot, &p));
    if p.completed() {
        assert!(limit_violations(&robot, &p, None).is_empty());
    } else {
        // Today every Basis-Algorithm path of the first trigger swings θ1 past 150°.
        assert_eq!(p.stop_class(), Some(StopClass::Limit), "{:?}", p.stop_reason());
        assert!(matches!(p.stop, Some(Stop::JointRangePath { targets, .. }) if targets >= 1));
        assert!(p.stop_reason().unwrap().contains("link[1].angle_range_deg"));
    }
}

mod ranges_hold {
    use super::*;
    use proptest::prelude::*;

    /// A range around the paper's initial joint angle `q0` (degrees): `q0 − below … q0 + above`,
    /// or none.
    fn range(q0: f64) -> impl Strategy<Value = Option<JointRange>> {
        prop_oneof![
            1 => Just(None),
            3 => (3.0..90.0f64, 3.0..90.0f64).prop_map(move |(a, b)| Some(JointRange {
                min: deg(q0 - a),
                max: deg(q0 + b),
            })),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

        /// Whatever the ranges, no method's plan ever leaves them: qsm reconfigures (or stops
        /// with a limit), none and dls stop before the step that would leave.
        #[test]
        fn no_plan_leaves_its_ranges(r1 in range(-35.0), r2 in range(27.0), r3 in range(-5.0)) {
            let robot = Robot::paper().with_joint_ranges(vec![r1, r2, r3]).unwrap();
            for method in ["none", "dls", "qsm"] {
                let mut s = Scenario::paper(method).unwrap();
                s.robot = robot.clone();
                let plan = s.run().unwrap();
                prop_assert!(inside(&robot, &plan), "{method} left a range");
                let v = limit_violations(&robot, &plan, None);
                prop_assert!(v.iter().all(|v| v.limit != LimitKind::JointRange), "{v:?}");
                if let Some(Stop::JointRange { joint, angle, .. }) = plan.stop {
                    // The step it refused does leave the range.
                    let r = robot.joint_ranges()[joint].unwrap();
                    prop_assert!(!r.contains(angle));
                    prop_assert_eq!(plan.stop_class(), Some(StopClass::Limit));
                }
                for rc in &plan.reconfigurations {
                    prop_assert!(within_joint_ranges(&robot, &rc.end), "{:?}", rc.end);
                }
            }
        }
    }
}

/// A base-rate limit alone (no acceleration or torque limit) is kept by every method: the
/// loops are timed under it and tracking runs on a clock slowed to it (free ends), so the
/// base attitude's chords between records stay within it, tracking stays exact and the plan
/// takes longer than on the path's own clock.
#[test]
fn a_base_rate_limit_alone_slows_the_tracking_clock() {
    let limit = deg(15.0);
    for method in ["dls", "qsm", "lookahead"] {
        let mut s = Scenario::paper(method).unwrap();
        let free = s.run().unwrap();
        s.options.limits = Limits { base_rate: Some(limit), ..Limits::none() };
        let plan = s.run().unwrap();
        assert!(plan.completed(), "{method}: {:?}", plan.stop_reason());
        assert!(limit_violations(&s.robot, &plan, None).is_empty(), "{method}");
        let chord = plan
            .records
            .windows(2)
            .map(|w| (w[1].base_attitude - w[0].base_attitude).abs() / (w[1].t - w[0].t))
            .fold(0.0f64, f64::max);
        assert!(chord <= limit * (1.0 + 1e-9), "{method}: {}°/s", chord.to_degrees());
        // The path's own clock goes faster than the limit somewhere, so the clock slowed it.
        let free_peak = free
            .records
            .windows(2)
            .map(|w| (w[1].base_attitude - w[0].base_attitude).abs() / (w[1].t - w[0].t))
            .fold(0.0f64, f64::max);
        assert!(free_peak > 1.2 * limit, "{method}: {}°/s", free_peak.to_degrees());
        assert!(plan.total_time() > free.total_time(), "{method}");
        if method != "dls" {
            for r in plan.tracking_records() {
                let pose = s.robot.pose(&r.state());
                let d = s.path.pose(r.tau);
                let e = [pose.attitude - d.attitude, pose.x - d.x, pose.y - d.y];
                assert!(e.iter().all(|v| v.abs() <= 1e-9), "{method} at t = {}: {e:?}", r.t);
            }
        }
    }
}
