//! The look-ahead method and the two comparison methods (issue 10), checked with computations
//! outside the method under test: the desired path and the kinematics for tracking errors,
//! plain RMRC (`none`) at the plan's own step for the feasible ranges, the time derivative of
//! the written joints for the rates.

use ffsr::Pose;
use ffsr::ik::{Branch, position_ik};
use ffsr::planner::{
    FeasibleOptions, LookaheadOptions, Method, Phase, Plan, QsmOptions, Scenario, Stop, StopClass,
    TimescaleOptions, Trigger, feasible_attitudes, fiber_futures,
};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn paper(method: &str) -> (Scenario, Plan) {
    let sc = Scenario::paper(method).unwrap();
    let plan = sc.run().unwrap();
    (sc, plan)
}

/// `|X_e − X_d|_∞` of a record from the robot's own kinematics and the desired path (not the
/// record's stored error).
fn tracking_error(sc: &Scenario, r: &ffsr::planner::Record) -> f64 {
    let pose: Pose = sc.robot.pose(&r.state());
    let d = sc.path.pose(r.tau);
    [pose.attitude - d.attitude, pose.x - d.x, pose.y - d.y]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

fn kappa(sc: &Scenario, r: &ffsr::planner::Record) -> f64 {
    sc.robot.kappa(&r.state()).unwrap()
}

#[test]
fn lookahead_on_the_paper_path_never_pauses() {
    let (sc, plan) = paper("lookahead");
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    assert_eq!(plan.pauses(), 0);
    // At most one reconfiguration, before the motion.
    assert!(plan.reconfigurations.len() <= 1);
    let prep = plan.preparatory().expect("the paper start goes singular: a preparatory one");
    assert_eq!(prep.trigger, Trigger::Preparatory);
    assert_eq!((prep.tau, prep.t_start), (0.0, 0.0));
    assert!(prep.loop_closure_error <= 1e-9);
    // Tracking: κ ≥ 0.07 and exact on every tracking record, recomputed.
    let mut min_kappa = f64::INFINITY;
    for r in plan.tracking_records() {
        min_kappa = min_kappa.min(kappa(&sc, r));
        assert!(tracking_error(&sc, r) <= 1e-9, "t = {}: {:e}", r.t, tracking_error(&sc, r));
    }
    assert!(min_kappa >= 0.07, "min tracking κ {min_kappa}");
    // No record of the motion after the reconfiguration is a reconfiguration.
    let first_track = plan.records.iter().position(|r| r.phase == Phase::Track && r.t > 0.0);
    let first_track = first_track.unwrap();
    assert!(plan.records[first_track..].iter().all(|r| r.phase == Phase::Track));
    // The added time is the preparatory reconfiguration, and less than qsm's three pauses.
    let added = plan.total_time() - plan.path_time();
    assert!((added - prep.duration).abs() < 1e-9, "{added} vs {}", prep.duration);
    // The least-time reshaped loop: within 2.6 % of the 3.90 s that the lattice programme
    // (`reconfigure::min_reconfiguration_time`, checked in its own tests) finds for any joint
    // path to a start whose future keeps κ ≥ 0.07.
    assert!(added <= 4.0, "added time {added} s");
    let (_, q) = paper("qsm");
    assert_eq!(q.pauses(), 3);
    assert!(plan.total_time() < q.total_time(), "{} vs {}", plan.total_time(), q.total_time());
    // Rates within the limit everywhere, chords included.
    let w = sc.options.max_joint_rate;
    for pair in plan.records.windows(2) {
        let dt = pair[1].t - pair[0].t;
        for i in 0..3 {
            assert!(pair[1].rates[i].abs() <= w * (1.0 + 1e-9));
            let chord = (pair[1].joints[i] - pair[0].joints[i]).abs() / dt;
            assert!(chord <= w * (1.0 + 1e-6), "chord {} °/s", chord / DEG);
        }
    }
}

/// The start lookahead chose, tracked by plain RMRC at the plan's step, is the same motion:
/// starting there, lookahead has nothing to prepare and its records are `none`'s.
#[test]
fn a_clear_start_is_just_tracked() {
    let (sc, plan) = paper("lookahead");
    let start = plan.preparatory().unwrap().end.clone();
    let mut la = sc.clone();
    la.initial = start.clone();
    la.path = ffsr::path::DesiredPath::paper(la.robot.pose(&start)).unwrap();
    let p = la.run().unwrap();
    assert!(p.completed());
    assert!(p.reconfigurations.is_empty());
    let mut none = la.clone();
    none.method = Method::paper("none").unwrap();
    let n = none.run().unwrap();
    assert!(n.completed());
    assert_eq!(p.records, n.records);
}

#[test]
fn lookahead_with_an_acceleration_limit_never_pauses() {
    let mut sc = Scenario::paper("lookahead").unwrap();
    sc.options.limits.joint_accel = Some(100.0 * DEG);
    let plan = sc.run().unwrap();
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    assert_eq!(plan.pauses(), 0);
    assert_eq!(plan.reconfigurations.len(), 1);
    let h = sc.options.step;
    let alpha = 100.0 * DEG;
    for pair in plan.records.windows(2) {
        for i in 0..3 {
            let step = (pair[1].rates[i] - pair[0].rates[i]).abs();
            assert!(step <= alpha * h * (1.0 + 1e-9), "rate step {step} at t = {}", pair[1].t);
        }
    }
    for r in plan.tracking_records() {
        assert!(tracking_error(&sc, r) <= 1e-9);
        assert!(kappa(&sc, r) >= 0.07);
    }
    assert!(ffsr::planner::limit_violations(&sc.robot, &plan, None).is_empty());
    // The preparatory loop is reshaped for the limited law (its corners cost time there) and
    // its duration on that law descended: 4.750 s, and 0.126 s more on the slowed clock (the
    // path's own ramps need joint accelerations above the limit at clock 1 from this start).
    let prep = plan.preparatory().unwrap();
    let added = plan.total_time() - plan.path_time();
    eprintln!("lookahead at 100 °/s²: added {added:.3} s, preparatory {:.3} s", prep.duration);
    assert!(prep.duration <= 4.76, "preparatory {} s", prep.duration);
    assert!(added <= 4.885, "added {added} s");
}

/// The feasible ranges of the paper path, checked by plain RMRC at 1 ms from starts just
/// inside and just outside each refined end.
#[test]
fn feasible_ranges_of_the_paper_path() {
    let sc = Scenario::paper("lookahead").unwrap();
    let f = feasible_attitudes(&sc, &FeasibleOptions { step: 0.5 * DEG, ..Default::default() })
        .unwrap();
    assert_eq!(f.threshold, 0.05);
    assert_eq!(f.intervals.len(), 1, "{:?}", f.intervals);
    let i = f.intervals[0];
    assert_eq!(i.branch, Branch::Negative);
    assert!(i.start_refined && i.end_refined);
    // The independent estimate of the issue: around 60° on branch −1 with κ ≥ 0.073.
    assert!(i.start < 60.0 * DEG && 60.0 * DEG < i.end);
    assert!(i.best_min_kappa >= 0.073);
    let none = |phi0: f64| {
        let mut s = sc.clone();
        s.initial = position_ik(&s.robot, &f.pose, phi0, Branch::Negative).unwrap();
        s.method = Method::paper("none").unwrap();
        let p = s.run().unwrap();
        p.completed() && p.min_kappa() >= f.threshold
    };
    let eps = 0.01 * DEG;
    for (end, inward) in [(i.start, 1.0), (i.end, -1.0)] {
        assert!(none(end + inward * eps), "inside the end {}°", end / DEG);
        assert!(!none(end - inward * eps), "outside the end {}°", end / DEG);
    }
    // Every sample: the feasible ones lie in the interval, the others outside.
    for s in &f.samples {
        let inside = s.branch == i.branch && s.base_attitude >= i.start && s.base_attitude <= i.end;
        assert_eq!(s.feasible(), inside, "{s:?}");
        if s.feasible() {
            assert!(s.min_kappa >= f.threshold && s.first_below.is_none());
        }
    }
    // The current state is not feasible; lookahead's start is, with the full margin.
    assert!(!f.current.sample.feasible());
    assert_eq!(f.current.sample.first_below.map(|t| (t * 100.0).round()), Some(252.0));
    assert!(f.chosen.reconfigure && f.chosen.sample.feasible());
    assert!(f.chosen.sample.min_kappa >= 0.07);
    // Samples per branch: the arc's grid.
    let per = f.samples.iter().filter(|s| s.branch == Branch::Positive).count();
    assert_eq!(2 * per, f.samples.len());
}

#[test]
fn feasible_attitudes_checks_its_inputs() {
    let sc = Scenario::paper("qsm").unwrap();
    let err = |o: FeasibleOptions| feasible_attitudes(&sc, &o).unwrap_err().to_string();
    let e = err(FeasibleOptions { step: 0.0, ..Default::default() });
    assert!(e.contains("step"), "{e}");
    let e = err(FeasibleOptions { step: 20.0 * DEG, ..Default::default() });
    assert!(e.contains("step"), "{e}");
    let e = err(FeasibleOptions { dt: Some(0.5), ..Default::default() });
    assert!(e.contains("dt"), "{e}");
    let e = err(FeasibleOptions { dt: Some(f64::NAN), ..Default::default() });
    assert!(e.contains("dt"), "{e}");
    // The work budget: 0.01° at 0.1 ms.
    let e = err(FeasibleOptions { step: 0.01 * DEG, dt: Some(1e-4), ..Default::default() });
    assert!(e.contains("work budget"), "{e}");
}

/// The fiber screened from a trigger: from the path's start it is feasible_attitudes'
/// screening sample for sample; from qsm's first trigger every configuration is on the
/// trigger pose's fiber (direct kinematics) and its future starts at the trigger's path time.
#[test]
fn fiber_futures_screens_the_fiber_of_a_trigger() {
    let sc = Scenario::paper("qsm").unwrap();
    let o = FeasibleOptions { step: 2.0 * DEG, ..Default::default() };
    let f = feasible_attitudes(&sc, &o).unwrap();
    let at_start = fiber_futures(&sc, 0.0, &sc.initial, &o).unwrap();
    assert_eq!(at_start.len(), f.samples.len());
    for (a, b) in at_start.iter().zip(&f.samples) {
        assert_eq!(&a.sample, b);
    }
    let plan = sc.run().unwrap();
    let r = &plan.reconfigurations[0];
    let futures = fiber_futures(&sc, r.tau, &r.start, &o).unwrap();
    assert!(futures.len() > 100, "{}", futures.len());
    let pose = sc.robot.pose(&r.start);
    let mut completes = 0;
    for f in &futures {
        let p = sc.robot.pose(&f.state);
        let miss = (p.x - pose.x).hypot(p.y - pose.y).max((p.attitude - pose.attitude).abs());
        assert!(miss < 1e-9, "{:?}: {miss}", f.state);
        assert!(f.sample.tracked_until >= r.tau);
        assert!(f.sample.first_below.is_none_or(|t| t >= r.tau));
        completes += f.sample.completes as usize;
    }
    assert!(completes > 0);
    let err = |tau: f64| fiber_futures(&sc, tau, &r.start, &o).unwrap_err().to_string();
    assert!(err(-1.0).contains("tau"));
    assert!(err(f64::NAN).contains("tau"));
    assert!(err(sc.path.duration() + 1.0).contains("tau"));
}

/// Time scaling keeps every rate at or below the limit with exact tracking, slows down
/// towards the singular surface, and stops in it with its own reason.
#[test]
fn timescale_stalls_in_the_singularity() {
    let (sc, plan) = paper("timescale");
    assert!(!plan.completed());
    let Some(Stop::ClockStalled { tau, kappa: k, kappa_floor, clock_rate, .. }) = plan.stop else {
        panic!("{:?}", plan.stop);
    };
    assert_eq!(plan.stop_class(), Some(StopClass::Singular));
    assert!(k < kappa_floor && clock_rate < 0.1, "{k} {clock_rate}");
    // Plain RMRC blows up at the same path time (the exact limit is 3.142 s, notes.md).
    let (_, none) = paper("none");
    let t_none = none.singular_at().unwrap();
    assert!((tau - t_none).abs() < 0.02, "{tau} vs {t_none}");
    // …but time scaling took longer to get there.
    assert!(plan.total_time() > tau + 0.1);
    let w = sc.options.max_joint_rate;
    for r in &plan.records {
        assert!(r.rates.iter().all(|v| v.abs() <= w * (1.0 + 1e-9)), "t = {}", r.t);
        if kappa(&sc, r) >= 0.01 {
            assert!(tracking_error(&sc, r) <= 1e-9, "t = {}: {:e}", r.t, tracking_error(&sc, r));
        }
    }
    // The path clock: τ̇ = 1 far from the singularity, then slower and slower.
    let recs = &plan.records;
    let speed = |k: usize| (recs[k + 1].tau - recs[k].tau) / (recs[k + 1].t - recs[k].t);
    assert!((speed(100) - 1.0).abs() < 1e-9);
    let last = recs.len() - 2;
    assert!(speed(last - 1) < 0.1, "{}", speed(last - 1));
}

/// A clear path under a slow rate limit: the clock slows instead of passing the limit,
/// tracking stays exact, and the path completes later.
#[test]
fn timescale_slows_the_clock_to_the_rate_limit() {
    let (sc, plan) = paper("lookahead");
    let start = plan.preparatory().unwrap().end.clone();
    let mut ts = Scenario::paper("timescale").unwrap();
    ts.initial = start.clone();
    ts.path = ffsr::path::DesiredPath::paper(sc.robot.pose(&start)).unwrap();
    ts.options.max_joint_rate = 10.0 * DEG;
    let p = ts.run().unwrap();
    assert!(p.completed(), "{:?}", p.stop_reason());
    assert!(p.total_time() > ts.path.duration() + 1.0, "{}", p.total_time());
    let w = ts.options.max_joint_rate;
    let mut at_limit = false;
    for r in &p.records {
        let m = r.rates.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(m <= w * (1.0 + 1e-9));
        // (The clock keeps the largest rate of each grid interval at the limit, so a record
        // between grid points may be a little below it.)
        at_limit |= m >= 0.99 * w;
        assert!(tracking_error(&ts, r) <= 1e-9);
    }
    assert!(at_limit, "the limit is reached somewhere");
    // The written rates are the time derivative of the written joints: over each record
    // interval the mean rate (the chord) lies between the rates at its ends.
    for pair in p.records.windows(2) {
        let dt = pair[1].t - pair[0].t;
        for i in 0..3 {
            let chord = (pair[1].joints[i] - pair[0].joints[i]) / dt;
            let (a, b) = (pair[0].rates[i], pair[1].rates[i]);
            // (The clock has kinks at the grid points, so the rate is not quite monotone.)
            let slack = 1e-4 * w;
            assert!(
                chord >= a.min(b) - slack && chord <= a.max(b) + slack,
                "t = {}: chord {chord} outside [{a}, {b}]",
                pair[1].t
            );
        }
    }
}

/// RMRC with the fixed-base Jacobian: the base still turns, so the end-effector leaves the
/// path; the plan reports it.
#[test]
fn fixedbase_has_a_tracking_error() {
    let (sc, plan) = paper("fixedbase");
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    let worst = plan.tracking_records().map(|r| tracking_error(&sc, r)).fold(0.0, f64::max);
    assert!(worst > 1e-2, "{worst}");
    let reported = plan.max_tracking_error().iter().fold(0.0f64, |m, v| m.max(*v));
    assert!((worst - reported).abs() <= 1e-9 * (1.0 + worst), "{worst} vs {reported}");
    assert!(plan.reconfigurations.is_empty() && plan.threshold().is_none());
    // With the paper's open loop the error is larger still.
    let mut open = sc.clone();
    open.options.feedback_gain = 0.0;
    let p = open.run().unwrap();
    let e = p.max_tracking_error().iter().fold(0.0f64, |m, v| m.max(*v));
    assert!(e > worst, "{e} vs {worst}");
}

#[test]
fn every_method_name_is_a_method() {
    for name in Method::NAMES {
        let m = Method::paper(name).unwrap();
        assert_eq!(m.name(), name);
        let mut sc = Scenario { method: m, ..Scenario::paper("qsm").unwrap() };
        // nullspace needs a redundant arm: the paper robot on the position task (3 joints for
        // 2 task rows).
        if name == "nullspace" {
            sc.task = ffsr::Task::Position;
        }
        sc.validate().unwrap();
    }
    assert!(Method::paper("magic").is_none());
}

#[test]
fn lookahead_parameters_are_checked() {
    let base = Scenario::paper("lookahead").unwrap();
    let with = |f: &dyn Fn(&mut Method)| {
        let mut s = base.clone();
        f(&mut s.method);
        s.validate().err().map(|e| e.to_string()).unwrap_or_default()
    };
    let e = with(&|m| {
        if let Method::Lookahead(LookaheadOptions { margin, .. }) = m {
            *margin = -1.0;
        }
    });
    assert!(e.contains("method.margin"), "{e}");
    let e = with(&|m| {
        if let Method::Lookahead(LookaheadOptions { screen_step, .. }) = m {
            *screen_step = 0.0;
        }
    });
    assert!(e.contains("method.screen_step"), "{e}");
    let e = with(&|m| {
        if let Method::Lookahead(LookaheadOptions { screen_dt, .. }) = m {
            *screen_dt = 1.0;
        }
    });
    assert!(e.contains("method.screen_dt"), "{e}");
    let e = with(&|m| {
        if let Method::Lookahead(LookaheadOptions { screen_step, screen_dt, .. }) = m {
            *screen_step = 0.1 * DEG;
            *screen_dt = 1e-4;
        }
    });
    assert!(e.contains("work budget"), "{e}");
    let e = with(&|m| *m = Method::Timescale(TimescaleOptions { kappa_floor: 0.0 }));
    assert!(e.contains("method.kappa_floor"), "{e}");
}

/// With κ0 above what any start keeps over the whole paper path (the best is ≈ 0.0746), no
/// start clears it: lookahead starts where the path goes furthest and pauses when it must —
/// never more often than qsm, and with κ ≥ κ0 on every tracking record.
#[test]
fn without_a_clear_start_lookahead_pauses_no_more_than_qsm() {
    let k0 = 0.08;
    let with = |name: &str| {
        let mut s = Scenario::paper(name).unwrap();
        match &mut s.method {
            Method::Qsm(QsmOptions { threshold, .. })
            | Method::Lookahead(LookaheadOptions { threshold, .. }) => *threshold = k0,
            _ => unreachable!(),
        }
        s
    };
    let la = with("lookahead");
    let p = la.run().unwrap();
    let q = with("qsm").run().unwrap();
    assert!(p.completed(), "{:?}", p.stop_reason());
    assert!(q.completed(), "{:?}", q.stop_reason());
    assert!(p.pauses() >= 1);
    assert!(p.pauses() <= q.pauses(), "{} vs {}", p.pauses(), q.pauses());
    for r in p.tracking_records() {
        assert!(kappa(&la, r) >= k0, "t = {}: κ {}", r.t, kappa(&la, r));
        assert!(tracking_error(&la, r) <= 1e-9);
    }
    for r in &p.reconfigurations {
        assert!(r.loop_closure_error <= 1e-9);
    }
}

/// Study case 36 of seed 1 runs into poses whose best κ is below κ0 (no escape): qsm pauses
/// once and stops there; lookahead sees, one step before, that even the max-κ configuration
/// goes below κ0 within the next step and stops without a useless second pause.
#[test]
#[cfg(feature = "study")]
fn a_path_into_no_escape_is_stopped_a_step_ahead() {
    let case = ffsr::study::generate_case(1, 36);
    let q = case.scenario("qsm").unwrap().run().unwrap();
    let la = case.scenario("lookahead").unwrap();
    let p = la.run().unwrap();
    assert_eq!(q.stop_class(), Some(StopClass::NoEscape), "{:?}", q.stop_reason());
    let Some(Stop::NoEscapeAhead { tau, best_kappa, threshold, .. }) = p.stop else {
        panic!("{:?}", p.stop_reason());
    };
    assert_eq!(p.stop_class(), Some(StopClass::NoEscape));
    assert!(best_kappa > threshold, "{best_kappa}");
    assert!(p.pauses() <= q.pauses(), "{} vs {}", p.pauses(), q.pauses());
    // The same place, one step apart.
    assert!((tau - q.path_time()).abs() <= 2.0 * la.options.step, "{tau} vs {}", q.path_time());
    // Independently: the max-κ configuration of the desired pose one step ahead is below κ0.
    let pose = la.path.pose(tau + la.options.step);
    let best = ffsr::max_kappa::best_attitude(&la.robot, &pose, None, &Default::default()).unwrap();
    assert!(best.kappa < threshold, "{}", best.kappa);
}
