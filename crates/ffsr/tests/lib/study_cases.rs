//! Planning on the study's seeded random cases (`ffsr::study::generate_case`): how
//! `lookahead` weighs its screened schedule against the reactive one, and qsm's preference
//! for targets from which tracking goes on within the rate limit.

use ffsr::planner::{
    Method, Phase, better_than, limit_violations, plan, plan_once, reactive_alternative,
};
use ffsr::{State, Task};

/// `lookahead` weighs its screened schedule against the reactive one: on study case 378 of
/// seed 1 the screened start leads to more pauses than qsm's single one, and the plan it returns
/// pauses no more often than qsm's (both complete).
#[test]
fn lookahead_never_pauses_more_than_the_reactive_schedule() {
    let case = ffsr::study::generate_case(1, 378);
    let la = case.scenario("lookahead").unwrap();
    let qsm = case.scenario("qsm").unwrap();
    let (r, i, p, o) = (&la.robot, &la.initial, &la.path, &la.options);
    let screened = plan_once(r, Task::Pose, i, p, &la.method, o).unwrap();
    let reactive =
        plan_once(r, Task::Pose, i, p, &reactive_alternative(&la.method).unwrap(), o).unwrap();
    let chosen = plan(r, i, p, &la.method, o).unwrap();
    let q = qsm.run().unwrap();
    assert!(screened.completed() && reactive.completed() && chosen.completed() && q.completed());
    assert!(screened.pauses() > reactive.pauses(), "{} {}", screened.pauses(), reactive.pauses());
    assert!(chosen.pauses() <= q.pauses(), "{} > {}", chosen.pauses(), q.pauses());
    assert_eq!(chosen.method.name(), "lookahead");
    assert_eq!(chosen.records, reactive.records);
    assert!(reactive_alternative(&qsm.method).is_none());
}

/// Where both schedules stop, `lookahead` takes the one with fewer pauses, and at equal
/// pauses its own. Since qsm tries first the targets from which tracking goes on, no stopped
/// case of seed 1 has a screened schedule with more pauses than qsm's (at the rule's
/// introduction cases 234, 388, 406 and 457 did), so the order is checked on real plans of
/// both kinds: case 388 (both stop; screened 2 pauses, qsm 8) in both argument orders, and
/// case 234 (both stop after 3 pauses; the screened plan is returned).
#[test]
fn a_lookahead_plan_that_stops_pauses_no_more_than_qsm() {
    let schedules = |i: usize| {
        let case = ffsr::study::generate_case(1, i);
        let la = case.scenario("lookahead").unwrap();
        let qsm = case.scenario("qsm").unwrap();
        let (r, init, p, o) = (&la.robot, &la.initial, &la.path, &la.options);
        let screened = plan_once(r, Task::Pose, init, p, &la.method, o).unwrap();
        let chosen = plan(r, init, p, &la.method, o).unwrap();
        (screened, chosen, qsm.run().unwrap())
    };
    let (screened, chosen, q) = schedules(388);
    assert!(!screened.completed() && !q.completed() && !chosen.completed());
    assert!(screened.pauses() < q.pauses(), "{} {}", screened.pauses(), q.pauses());
    assert!(better_than(&screened, &q) && !better_than(&q, &screened));
    assert_eq!(chosen.records, screened.records);

    let (screened, chosen, q) = schedules(234);
    assert!(!screened.completed() && !q.completed() && !chosen.completed());
    assert_eq!(screened.pauses(), q.pauses());
    assert_ne!(screened.records, q.records);
    assert!(!better_than(&q, &screened) && !better_than(&screened, &q));
    assert_eq!(chosen.records, screened.records);
    assert_eq!(chosen.method.name(), "lookahead");
}

/// `plan` skips the reactive schedule when the screened plan completes without a pause: the
/// reactive one is then never better (fewer pauses is impossible, and with none it is the
/// current state's own tracking, which lookahead takes itself). Checked on study cases.
#[test]
fn a_completed_plan_without_pauses_is_never_beaten_by_the_reactive_schedule() {
    let mut checked = 0;
    for i in 0..12 {
        let case = ffsr::study::generate_case(1, i);
        let la = case.scenario("lookahead").unwrap();
        let (r, init, p, o) = (&la.robot, &la.initial, &la.path, &la.options);
        let screened = plan_once(r, Task::Pose, init, p, &la.method, o).unwrap();
        if !(screened.completed() && screened.pauses() == 0) {
            continue;
        }
        let reactive = reactive_alternative(&la.method).unwrap();
        let reactive = plan_once(r, Task::Pose, init, p, &reactive, o).unwrap();
        assert!(!better_than(&reactive, &screened), "case {i}");
        if reactive.completed() && reactive.pauses() == 0 {
            // Both tracked from the current state: the same motion.
            assert_eq!(reactive.records, screened.records, "case {i}");
        }
        checked += 1;
    }
    assert!(checked >= 4, "{checked} cases checked");
}

/// Study case 225 of seed 1: the trigger pose's fiber has two
/// configurations of the largest `κ` (θ1 ≈ ±92.7°, equal κ = 1.757). The one qsm took, the
/// smaller amplitude away, needs ≈ 158 °/s at once (computed here from `J_g` itself, not the
/// planner's tracking law), so reaching it only moved the stop to right after the pause. qsm
/// tries first the targets from which tracking goes on within the limit: it reaches the
/// other one and completes, keeping the joint-rate limit on every record, with zero tracking
/// error after the pause.
#[test]
fn qsm_prefers_a_target_from_which_tracking_goes_on_within_the_rate_limit() {
    let case = ffsr::study::generate_case(1, 225);
    let mut s = case.scenario("qsm").unwrap();
    // The paper's max-κ rule and its fallbacks (a study's qsm targets by cost).
    s.method = Method::paper("qsm").unwrap();
    let plan = s.run().unwrap();
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    assert_eq!(plan.reconfigurations.len(), 1);
    let rc = &plan.reconfigurations[0];
    assert!(rc.target_rank > 0, "a fallback of the fiber was reached");
    assert!(limit_violations(&s.robot, &plan, None).is_empty());
    assert!(plan.max_tracking_error().iter().all(|e| e.abs() < 1e-9));

    // θ̇ = J_g⁻¹ Ẋ_d(τ) at a configuration of the trigger pose (on the path: no feedback).
    let need = |state: &State| {
        let j = s.robot.jacobian3(state).unwrap();
        let v = s.path.velocity(rc.tau);
        j.lu().solve(&nalgebra::Vector3::new(v[0], v[1], v[2])).unwrap().amax()
    };
    let trigger = &plan.records.iter().find(|r| r.phase == Phase::Reconfigure).unwrap();
    let best = ffsr::max_kappa::best_attitude(
        &s.robot,
        &trigger.pose,
        Some(&trigger.state()),
        &ffsr::max_kappa::MaxKappaOptions::default(),
    )
    .unwrap();
    let limit = s.options.max_joint_rate;
    assert!(need(&best.state) > 2.0 * limit, "max-κ needs {} °/s", need(&best.state).to_degrees());
    assert!(need(&rc.end) < limit, "the reached one needs {} °/s", need(&rc.end).to_degrees());
    // Another configuration, not the same one unwrapped differently.
    let d = ffsr::angle::angle_diff(rc.end.joints[0], best.state.joints[0]).abs();
    assert!(d > 1.0, "θ1 differs by {d} rad");
    let kappa_end = s.robot.kappa(&rc.end).unwrap();
    assert!((kappa_end - best.kappa).abs() < 1e-9 * best.kappa, "{kappa_end} {}", best.kappa);
}
