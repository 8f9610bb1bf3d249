//! Bounded end-effector excursion during reconfigurations (issue 9, item 4): with
//! `limits.excursion_m` / `limits.excursion_rad` every reconfiguration keeps the end-effector
//! within those bounds of its trigger pose at every instant. Checked from outside the planner:
//! poses by the direct kinematics (joint positions, not the virtual manipulator the planner
//! uses), between records by the end-effector speed from the generalized Jacobian and the
//! recorded rates, base attitudes by the nonholonomic module's RK4 integration of each piece.

use crate::common;
use crate::common::servicer;

use ffsr::kinematics::Pose;
use ffsr::path::{DesiredPath, Trapezoid};
use ffsr::planner::{Limits, Method, Phase, Plan, PlanOptions, Stop, StopClass, plan};
use ffsr::reconfigure::{BoundedOptions, ExcursionBound, ReconfigOptions, plan_bounded};
use ffsr::{Robot, State};

fn deg_state(phi0: f64, q: [f64; 3]) -> State {
    State::new(phi0.to_radians(), q.iter().map(|v| v.to_radians()).collect())
}

fn paper_start() -> State {
    deg_state(18.0, [-35.0, 27.0, -5.0])
}

fn paper_profile(start: Pose) -> DesiredPath {
    let tr = |rate, ramp| Trapezoid { rate, ramp, duration: 15.0 };
    DesiredPath::trapezoid(
        start,
        [tr((-0.07f64).to_radians(), 0.35), tr(-0.05, 0.25), tr(0.04, 0.2)],
    )
    .unwrap()
}

fn limits(m: f64, deg: f64) -> Limits {
    Limits { excursion_m: Some(m), excursion_rad: Some(deg.to_radians()), ..Limits::none() }
}

fn qsm(robot: &Robot, start: &State, limits: Limits) -> Plan {
    let opts = PlanOptions { limits, ..PlanOptions::default() };
    let path = paper_profile(robot.pose(start));
    plan(robot, start, &path, &Method::paper("qsm").unwrap(), &opts).unwrap()
}

/// Distance and attitude change of `p` from `o`, m and rad.
fn excursion(o: &Pose, p: &Pose) -> (f64, f64) {
    ((p.x - o.x).hypot(p.y - o.y), (p.attitude - o.attitude).abs())
}

/// Every reconfiguration of `p` within the bound of its trigger pose at every instant
/// ([`common::dense_excursion`]); each reconfiguration's loop closed; tracking exact. Returns the
/// durations.
fn check_plan(robot: &Robot, p: &Plan, bound_m: f64, bound_rad: f64, label: &str) -> Vec<f64> {
    assert!(p.completed(), "{label}: {:?}", p.stop_reason());
    assert!(!p.reconfigurations.is_empty(), "{label}: must exercise QSM");
    let e = p.max_tracking_error();
    assert!(e.iter().all(|v| *v <= 1e-9), "{label}: tracking error {e:?}");
    for (i, r) in p.reconfigurations.iter().enumerate() {
        let origin = robot.pose(&r.start);
        let inside: Vec<_> = p
            .records
            .iter()
            .filter(|x| x.phase == Phase::Reconfigure && x.t >= r.t_start && x.t <= r.t_end)
            .collect();
        assert!(inside.len() as f64 >= r.duration / 1e-3, "{label}: loop {i} records");
        let (m, a) = common::dense_excursion(robot, &origin, &inside);
        assert!(m <= bound_m && a <= bound_rad, "{label}: loop {i}: {m} m, {}°", a.to_degrees());
        // The plan's own measure (records only) agrees to the 1 ms sampling.
        let reported = ffsr::planner::plan_metrics(robot, p, None).reconfiguration_excursions[i];
        assert!(reported.position <= m && m - reported.position < 1e-3, "{label}: {reported:?}");
        let (cm, ca) = excursion(&origin, &robot.pose(&r.end));
        assert!(cm <= 1e-9 && ca <= 1e-9, "{label}: loop {i} closure {cm:e} m {ca:e} rad");
        assert!(r.loop_closure_error <= 1e-9);
        eprintln!(
            "{label}: loop {i} at t = {:.3} s: {} piece(s), {:.3} s, excursion {m:.3} m {:.2}°",
            r.t_start,
            r.pieces,
            r.duration,
            a.to_degrees()
        );
    }
    p.reconfigurations.iter().map(|r| r.duration).collect()
}

/// The paper's first trigger (K1 of the unbounded plan) and its max-κ target, 1 m / 10°: each
/// piece's samples within the bound, closed, and its end attitude confirmed by an independent
/// integration of the base attitude along the piece.
#[test]
fn paper_first_reconfiguration_within_one_metre_and_ten_degrees() {
    let robot = Robot::paper();
    let free = qsm(&robot, &paper_start(), Limits::none());
    let k1 = &free.reconfigurations[0];
    let bound = ExcursionBound { position: Some(1.0), attitude: Some(10f64.to_radians()) };
    let ro = ReconfigOptions::default();
    let timing = |r: &ffsr::reconfigure::Reconfiguration| Ok(r.duration());
    let chain = plan_bounded(&robot, &k1.start, &k1.end, &ro, &BoundedOptions::new(bound), &timing)
        .unwrap();
    let origin = robot.pose(&k1.start);
    let mut at = k1.start.clone();
    for (i, piece) in chain.pieces.iter().enumerate() {
        assert_eq!(piece.start(), &at, "pieces are consecutive");
        let samples = piece.sample(&robot, 1e-3);
        for s in &samples {
            let (m, a) = excursion(&origin, &robot.pose(&s.state));
            assert!(m <= 1.0 && a <= 10f64.to_radians(), "piece {i} at {}: {m} m {a} rad", s.t);
        }
        let last = samples.last().unwrap();
        let (cm, ca) = excursion(&origin, &robot.pose(&last.state));
        assert!(cm <= 1e-9 && ca <= 1e-9, "piece {i} closure {cm:e} {ca:e}");
        // The base attitude reached, integrated independently along the piece's joint path.
        let int = robot.integrate_base_attitude(at.base_attitude, piece, 0.0, 1.0, 4000).unwrap();
        let miss = (int.base_attitude - piece.target().base_attitude).abs();
        assert!(miss <= 1e-12 + int.error_estimate, "piece {i}: attitude misses by {miss:e}");
        assert!(piece.attitude_error() <= 1e-12);
        assert!((last.state.base_attitude - piece.target().base_attitude).abs() <= 1e-12);
        at = piece.target().clone();
    }
    assert_eq!(&at, &k1.end, "the chain ends at the target");
    let free_duration = k1.duration;
    let free_excursion =
        ffsr::planner::plan_metrics(&robot, &free, None).reconfiguration_excursions[0];
    eprintln!(
        "K1 → max-κ: unbounded {free_duration:.3} s ({:.3} m, {:.2}°); ≤ 1 m / 10°: {} piece(s), \
         {:.3} s ({:.3} m, {:.2}°)",
        free_excursion.position,
        free_excursion.attitude.to_degrees(),
        chain.pieces.len(),
        chain.duration,
        chain.excursion.position,
        chain.excursion.attitude.to_degrees()
    );
    // The unbounded loop really is outside the bound (the test exercises the bounded path),
    // and the bounded one costs time but stays of the order of the unbounded one.
    assert!(free_excursion.position > 1.0);
    let total: f64 = chain.pieces.iter().map(|p| p.duration()).sum();
    assert_eq!(total, chain.duration);
    assert!(chain.duration > free_duration && chain.duration < 4.0 * free_duration);
}

#[test]
fn paper_plan_keeps_every_reconfiguration_within_the_bound() {
    let robot = Robot::paper();
    let p = qsm(&robot, &paper_start(), limits(1.0, 10.0));
    let d = check_plan(&robot, &p, 1.0, 10f64.to_radians(), "paper 1 m / 10°");
    let free = qsm(&robot, &paper_start(), Limits::none());
    let d0: Vec<f64> = free.reconfigurations.iter().map(|r| r.duration).collect();
    eprintln!(
        "paper: reconfiguration time {:.3} s bounded vs {:.3} s unbounded",
        d.iter().sum::<f64>(),
        d0.iter().sum::<f64>()
    );
}

#[test]
fn servicer_plan_keeps_every_reconfiguration_within_the_bound() {
    let robot = servicer();
    let start = deg_state(0.0, [80.0, 60.0, -60.0]);
    let p = qsm(&robot, &start, limits(1.0, 30.0));
    check_plan(&robot, &p, 1.0, 30f64.to_radians(), "servicer 1 m / 30°");
}

/// A bound no loop can meet stops the plan with a limit, never a silent violation.
#[test]
fn an_unreachable_bound_is_a_limit_stop() {
    let robot = Robot::paper();
    let p = qsm(&robot, &paper_start(), limits(1e-3, 0.01));
    assert!(!p.completed());
    let stop = p.stop.as_ref().unwrap();
    assert_eq!(stop.class(), StopClass::Limit, "{stop}");
    assert!(matches!(stop, Stop::Excursion { .. }), "{stop}");
    assert!(stop.to_string().contains("excursion"), "{stop}");
    // Nothing of a reconfiguration was recorded: the plan ends at the trigger, tracking.
    assert!(p.records.iter().all(|r| r.phase == Phase::Track));
}

/// Without a bound the plan is the one of today: one piece per reconfiguration; a bound the
/// unbounded loops meet anyway leaves the plan record for record the same.
#[test]
fn without_a_bound_nothing_changes() {
    let robot = Robot::paper();
    let p = qsm(&robot, &paper_start(), Limits::none());
    assert!(p.reconfigurations.iter().all(|r| r.pieces == 1));
    let loose = qsm(&robot, &paper_start(), limits(100.0, 180.0));
    assert_eq!(loose.records, p.records);
    assert_eq!(loose.reconfigurations, p.reconfigurations);
}
