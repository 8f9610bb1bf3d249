//! C¹ plans (an acceleration or torque limit declared): the goals on the paper path,
//! checked on every sample with independent computations (kinematics, the desired path, the
//! inverse dynamics of `ffsr::dynamics` on the written records), never with the planner's own
//! numbers.

use crate::common;

use ffsr::planner::plan_dynamics;
use ffsr::planner::{Method, Phase, Plan, QsmOptions, Record, Scenario};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn paper(method: &str, accel_deg: Option<f64>, torque: Option<f64>) -> (Scenario, Plan) {
    let mut sc = Scenario::paper(method).unwrap();
    sc.options.limits.joint_accel = accel_deg.map(|a| a * DEG);
    sc.options.limits.joint_torque = torque.map(|t| [t; 3]);
    let plan = sc.run().unwrap();
    (sc, plan)
}

fn added_time(plan: &Plan) -> f64 {
    plan.total_time() - plan.path_time()
}

/// The goals shared by every C¹ plan: continuous, limited rates everywhere; a path clock that
/// never runs ahead; for qsm exact tracking and κ ≥ κ0 while tracking, closed loops (DLS
/// tracks with its damping error, as without limits).
fn check_c1(sc: &Scenario, plan: &Plan) {
    let h = sc.options.step;
    let w = sc.options.max_joint_rate;
    let recs = &plan.records;
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    // Rest (or zero rates) at both ends of the plan.
    assert_eq!(recs[0].rates.map(f64::abs), [0.0; 3]);
    assert_eq!(recs.last().unwrap().rates.map(f64::abs), [0.0; 3]);
    for (k, pair) in recs.windows(2).enumerate() {
        let (a, b) = (&pair[0], &pair[1]);
        let dt = b.t - a.t;
        // (Global times are sums t_0 + j·h: a few ulps of rounding.)
        assert!(dt > 0.0 && dt <= h + 1e-12, "record {k}: Δt = {dt}");
        for i in 0..3 {
            let step = (b.rates[i] - a.rates[i]).abs();
            if let Some(alpha) = sc.options.limits.joint_accel {
                // Every sample, trigger and resume included.
                assert!(
                    step <= alpha * h * (1.0 + 1e-9),
                    "record {k} ({:?} → {:?}, t = {:.4}): |Δrate_{}| = {:e} rad/s > α h",
                    a.phase,
                    b.phase,
                    b.t,
                    i + 1,
                    step
                );
            }
            assert!(b.rates[i].abs() <= w * (1.0 + 1e-9), "record {k}: rate {}", b.rates[i]);
            // The rates are the derivative of the joints: with |θ̈| ≤ α the trapezoid rule
            // misses ∫θ̇ by at most α Δt²/4.
            if let Some(alpha) = sc.options.limits.joint_accel {
                let chord = b.joints[i] - a.joints[i];
                let trap = 0.5 * (a.rates[i] + b.rates[i]) * dt;
                assert!(
                    (chord - trap).abs() <= alpha * dt * dt / 4.0 * (1.0 + 1e-6) + 1e-12,
                    "record {k}: Δθ {chord:e} vs trapezoid {trap:e}"
                );
            }
        }
        // The path clock: stopped while reconfiguring, never ahead of the desired path.
        let dtau = b.tau - a.tau;
        // (The first record of a reconfiguration is the last of the tracking segment.)
        if a.phase == Phase::Reconfigure && b.phase == Phase::Reconfigure {
            assert_eq!(dtau, 0.0, "record {k}");
        } else {
            assert!(dtau >= 0.0 && dtau <= dt * (1.0 + 1e-9), "record {k}: Δτ {dtau} Δt {dt}");
        }
    }
    let robot = &sc.robot;
    let exact = matches!(sc.method, Method::Qsm(_));
    for (k, r) in recs.iter().enumerate().filter(|(_, r)| exact && r.phase == Phase::Track) {
        // Tracking error from the kinematics and the desired path at the record's τ.
        let pose = robot.vm_pose(&r.state());
        let want = sc.path.pose(r.tau);
        let err = (pose.attitude - want.attitude)
            .abs()
            .max((pose.x - want.x).abs())
            .max((pose.y - want.y).abs());
        assert!(
            err <= 1e-9,
            "record {k} (t = {:.4}, τ = {:.4}): tracking error {err:e}",
            r.t,
            r.tau
        );
        if let Method::Qsm(QsmOptions { threshold, .. }) = sc.method {
            let kappa = robot.kappa(&r.state()).unwrap();
            assert!(kappa >= threshold, "record {k} (t = {:.4}): κ = {kappa} < κ0", r.t);
        }
    }
    // Each reconfiguration starts and ends at rest and closes its end-effector loop.
    for rc in &plan.reconfigurations {
        let phase: Vec<&Record> =
            recs.iter().filter(|r| r.t >= rc.t_start && r.t <= rc.t_end).collect();
        let (first, last) = (phase[0], phase[phase.len() - 1]);
        assert_eq!(first.rates.map(f64::abs), [0.0; 3], "reconfiguration at {}", rc.t_start);
        assert_eq!(last.rates.map(f64::abs), [0.0; 3], "reconfiguration at {}", rc.t_start);
        let (p0, p1) = (robot.vm_pose(&first.state()), robot.vm_pose(&last.state()));
        let closure =
            (p1.attitude - p0.attitude).abs().max((p1.x - p0.x).abs()).max((p1.y - p0.y).abs());
        assert!(closure <= 1e-9, "loop closure {closure:e}");
        assert!(rc.kappa_before >= sc.method.threshold().unwrap());
    }
}

#[test]
fn qsm_with_an_acceleration_limit_is_c1_exact_and_limited() {
    let (sc, plan) = paper("qsm", Some(100.0), None);
    check_c1(&sc, &plan);
    let (_, reference) = paper("qsm", None, None);
    let added = added_time(&plan);
    eprintln!(
        "paper qsm, 100 °/s², 50 °/s: total {:.3} s, added {:.3} s ({} reconfigurations, {:.3} s \
         of them); without the acceleration limit added {:.3} s",
        plan.total_time(),
        added,
        plan.reconfigurations.len(),
        plan.reconfiguration_time(),
        added_time(&reference),
    );
    assert_eq!(plan.path_time(), sc.path.duration());
    assert_eq!(plan.reconfigurations.len(), reference.reconfigurations.len());
    // Slower than the paper's rate steps, but not by an order of magnitude.
    assert!(added > added_time(&reference) && added < 2.0 * added_time(&reference), "{added}");
    // The acceleration limit binds (time-optimal: some sample uses ≥ 99.9 % of it).
    let alpha = 100.0 * DEG;
    let peak = plan
        .records
        .windows(2)
        .flat_map(|w| {
            (0..3).map(move |i| (w[1].rates[i] - w[0].rates[i]).abs() / (w[1].t - w[0].t))
        })
        .fold(0.0f64, f64::max);
    assert!(peak >= 0.999 * alpha && peak <= alpha * (1.0 + 1e-9), "{}", peak / DEG);
}

#[test]
fn a_torque_limit_holds_on_every_record() {
    let limit = 500.0;
    let (sc, plan) = paper("qsm", Some(100.0), Some(limit));
    check_c1(&sc, &plan);
    let dynamics = plan_dynamics(&sc.robot, &plan).unwrap();
    for (k, tau) in dynamics.torques.iter().enumerate() {
        for (i, v) in tau.iter().enumerate() {
            assert!(v.abs() <= limit, "record {k}: τ_{} = {v} N·m", i + 1);
        }
    }
    // Also the chord torques over the phase boundaries, and the limit binds.
    let peak = dynamics.max_joint_torque();
    assert!(peak <= limit && peak >= 0.99 * limit, "peak {peak}");
    eprintln!(
        "paper qsm, 100 °/s², 500 N·m: added {:.3} s, peak torque {peak:.3} N·m",
        added_time(&plan)
    );

    // A torque limit alone also makes the motion C¹ (a rate step is an impulsive torque).
    let (sc, plan) = paper("qsm", None, Some(limit));
    assert!(plan.completed());
    assert_eq!(plan.records[0].rates.map(f64::abs), [0.0; 3]);
    let dynamics = plan_dynamics(&sc.robot, &plan).unwrap();
    assert!(dynamics.max_joint_torque() <= limit, "{}", dynamics.max_joint_torque());
}

#[test]
fn dls_with_an_acceleration_limit_starts_and_ends_at_rest() {
    let (sc, plan) = paper("dls", Some(100.0), None);
    check_c1(&sc, &plan);
    assert!(plan.reconfigurations.is_empty());
    // One segment: the clock only slows at the ends (and where a limit binds).
    eprintln!("paper dls, 100 °/s²: added {:.4} s", added_time(&plan));
    assert!(added_time(&plan) > 0.0 && added_time(&plan) < 2.0, "{}", added_time(&plan));
}

#[test]
fn tracking_that_would_exceed_the_rate_limit_slows_the_clock() {
    let mut sc = Scenario::paper("qsm").unwrap();
    sc.options.limits.joint_accel = Some(100.0 * DEG);
    sc.options.max_joint_rate = 20.0 * DEG;
    let plan = sc.run().unwrap();
    check_c1(&sc, &plan);
    // Somewhere while tracking the rates at full path speed (rate / τ̇) exceed the limit, and
    // the recorded rates do not.
    let mut fastest = 0.0f64;
    for w in plan.records.windows(2) {
        if w[0].phase == Phase::Track && w[1].phase == Phase::Track {
            let clock = (w[1].tau - w[0].tau) / (w[1].t - w[0].t);
            if clock > 0.05 {
                let full = w[1].rates.iter().fold(0.0f64, |m, v| m.max(v.abs())) / clock;
                fastest = fastest.max(full);
            }
        }
    }
    assert!(fastest > 1.2 * sc.options.max_joint_rate, "{}", fastest / DEG);
    eprintln!(
        "paper qsm, 20 °/s: tracking would need {:.1} °/s at full speed; added {:.3} s",
        fastest / DEG,
        added_time(&plan)
    );
}

#[test]
fn a_stopped_plan_and_a_coarse_euler_plan_are_c1_too() {
    let alpha = 100.0 * DEG;
    let steps_ok = |sc: &Scenario, plan: &Plan| {
        let h = sc.options.step;
        for (k, w) in plan.records.windows(2).enumerate() {
            for i in 0..3 {
                let step = (w[1].rates[i] - w[0].rates[i]).abs();
                assert!(step <= alpha * h * (1.0 + 1e-9), "record {k}: {step:e}");
            }
        }
        assert_eq!(plan.records[0].rates.map(f64::abs), [0.0; 3]);
        assert_eq!(plan.records.last().unwrap().rates.map(f64::abs), [0.0; 3]);
    };
    // `none` stops at the singular blow-up: it comes to rest at the last sample it tracked,
    // slowing down as the rates grow (the clock keeps 50 °/s up to the blow-up).
    let (sc, plan) = paper("none", Some(100.0), None);
    assert!(!plan.completed() && plan.singular_at().is_some(), "{:?}", plan.stop_reason());
    steps_ok(&sc, &plan);
    assert!(plan.max_joint_rate() <= sc.options.max_joint_rate * (1.0 + 1e-9));
    // Euler at 10 ms (the paper's printed digits): the same goals on the coarse grid.
    let mut sc = Scenario::paper("qsm").unwrap();
    sc.options.integrator = ffsr::planner::Integrator::Euler;
    sc.options.step = 0.01;
    sc.options.limits.joint_accel = Some(alpha);
    let plan = sc.run().unwrap();
    assert!(plan.completed(), "{:?}", plan.stop_reason());
    steps_ok(&sc, &plan);
    assert!(plan.min_tracking_kappa() >= 0.05);
}

/// The built-in `paper-smooth` scenario (issue 9's goals): C¹ under 100 °/s² and 50 °/s
/// (`check_c1`: every sample), the end-effector within 1 m and 10° of each trigger pose
/// throughout each reconfiguration (between the records too), at most 25 s added in total.
#[test]
fn paper_smooth_meets_the_goals() {
    let sc = Scenario::paper_smooth("qsm").unwrap();
    assert_eq!(sc.options.limits.joint_accel, Some(100.0 * DEG));
    assert_eq!(sc.options.limits.excursion_m, Some(1.0));
    assert_eq!(sc.options.limits.excursion_rad, Some(10.0 * DEG));
    let plan = sc.run().unwrap();
    check_c1(&sc, &plan);
    assert!(!plan.reconfigurations.is_empty());
    let robot = &sc.robot;
    for (i, rc) in plan.reconfigurations.iter().enumerate() {
        let inside: Vec<&Record> = plan
            .records
            .iter()
            .filter(|r| r.phase == Phase::Reconfigure && r.t >= rc.t_start && r.t <= rc.t_end)
            .collect();
        let origin = robot.pose(&rc.start);
        let (m, a) = common::dense_excursion(robot, &origin, &inside);
        eprintln!(
            "paper-smooth: reconfiguration {} at t = {:.3} s: {:.3} s, {} piece(s), excursion \
             {m:.3} m {:.2}°",
            i + 1,
            rc.t_start,
            rc.duration,
            rc.pieces,
            a / DEG
        );
        assert!(m <= 1.0 && a <= 10.0 * DEG, "reconfiguration {}: {m} m, {}°", i + 1, a / DEG);
    }
    // The planner's own check agrees: no declared limit is exceeded (its acceleration measure
    // is the chords and the interpolated record values; a phase end's one-sided three-point
    // value, which overshoots by a few ppm where the path clock's deceleration ends at a
    // trigger, is not a measurement of the motion).
    let violations = ffsr::planner::limit_violations(robot, &plan, None);
    assert!(violations.is_empty(), "{violations:?}");
    let m = ffsr::planner::plan_metrics(robot, &plan, None);
    let peak = m.max_joint_accel.unwrap();
    assert!((0.999 * 100.0 * DEG..=100.0 * DEG * (1.0 + 1e-9)).contains(&peak), "{}", peak / DEG);
    let (_, unbounded) = paper("qsm", Some(100.0), None);
    let added = added_time(&plan);
    eprintln!(
        "paper-smooth: total {:.3} s, added {added:.3} s ({} reconfigurations, {:.3} s); \
         unbounded excursion (100 °/s² only) added {:.3} s",
        plan.total_time(),
        plan.reconfigurations.len(),
        plan.reconfiguration_time(),
        added_time(&unbounded)
    );
    assert!(added <= 25.0, "added {added} s");
    assert!(added > added_time(&unbounded));
}
