//! Spatial plans under a declared joint-acceleration limit: the tracking segments on a slowed
//! path clock, at rest at every hand-over to and from a reconfiguration loop.

use super::spatial_qsm::{anthro_shoulder, options, reintegrated_base_error, ur5_scenario};
use ffsr::planner::{Limits, Phase, Stop};
use ffsr::spatial::{SpatialRobot, Tracking, TrackingMethod, TrackingScenario};

/// `s` with `[limits] joint_accel_deg_s2 = accel_deg`.
fn limited(mut s: TrackingScenario, accel_deg: f64) -> TrackingScenario {
    s.declared = Limits { joint_accel: Some(accel_deg.to_radians()), ..Limits::none() };
    s
}

/// The C¹ contract, from the records by our own computations; returns the time the clock
/// adds (`t − τ` at the end less the loops' durations), s.
fn check_clocked(robot: &SpatialRobot, s: &TrackingScenario, plan: &Tracking) -> f64 {
    let alpha = s.declared.joint_accel.unwrap();
    let rate = s.max_joint_rate.unwrap();
    assert!(plan.limit_violations(robot, s).is_empty(), "{:?}", plan.limit_violations(robot, s));
    let r = &plan.records;
    let (mut worst_chord, mut worst_ep, mut worst_er) = (0.0f64, 0.0f64, 0.0f64);
    for w in r.windows(2) {
        let dt = w[1].t - w[0].t;
        assert!(dt > 0.0 && dt <= s.step * (1.0 + 1e-9), "t {}: Δt {dt}", w[1].t);
        // Finite differences of the recorded rates, across every hand-over too (the mean
        // acceleration over a record interval is at most the largest one).
        for i in 0..6 {
            let chord = (w[1].rates[i] - w[0].rates[i]).abs() / dt;
            worst_chord = worst_chord.max(chord);
            assert!(chord <= alpha * (1.0 + 1e-9), "joint {i} at t {}: {chord}", w[1].t);
        }
        if w[1].phase == Phase::Track && w[0].phase == Phase::Track {
            // The clock never runs ahead of the desired path (τ̇ ≤ 1) and never back.
            let dtau = w[1].tau - w[0].tau;
            assert!(dtau >= 0.0 && dtau <= dt * (1.0 + 1e-9), "t {}: Δτ {dtau}", w[1].t);
        }
        if w[0].phase != w[1].phase {
            // The tracking side of a hand-over is at rest.
            let track = if w[0].phase == Phase::Track { &w[0] } else { &w[1] };
            assert!(track.rates.iter().all(|v| *v == 0.0), "t {}: {:?}", track.t, track.rates);
        }
    }
    assert!(plan.max_joint_rate() <= rate * (1.0 + 1e-9), "{}", plan.max_joint_rate());
    // Exact tracking along the slowed clock, the end-effector recomputed from the recorded
    // joints and base orientation.
    for rec in plan.tracking_records() {
        let ee = robot.kinematics(&rec.base.rotation, &rec.joints).unwrap().ee_pose;
        let d = s.path.sample(rec.tau).pose;
        let ep = (ee.translation.vector - d.translation.vector).norm();
        let er = ee.rotation.angle_to(&d.rotation);
        (worst_ep, worst_er) = (worst_ep.max(ep), worst_er.max(er));
        assert!(ep <= 1e-9 && er <= 1e-9, "t {} τ {}: {ep} m {er} rad", rec.t, rec.tau);
    }
    for c in &plan.reconfigurations {
        assert!(c.closure_position <= 1e-9 && c.closure_orientation <= 1e-9, "{c:?}");
    }
    let err = reintegrated_base_error(robot, plan);
    assert!(err < 1e-6, "re-integrated base orientation off by {err} rad");
    eprintln!(
        "largest rate chord {:.4} °/s², tracking error {worst_ep:.1e} m {worst_er:.1e} rad, \
         re-integrated base {err:.1e} rad",
        worst_chord.to_degrees()
    );
    let last = r.last().unwrap();
    let loops: f64 = plan.reconfigurations.iter().map(|c| c.duration).sum();
    last.t - last.tau - loops
}

#[test]
fn ur5_qsm_and_lookahead_hand_over_at_rest_under_an_acceleration_limit() {
    for method in [TrackingMethod::Qsm(options(3e-3)), TrackingMethod::Lookahead(options(3e-3))] {
        let (robot, s) = ur5_scenario(method, 0.001);
        let s = limited(s, 100.0);
        let plan = robot.track(&s).unwrap();
        assert!(plan.completed(), "{:?}", plan.stop);
        assert_eq!(plan.reconfigurations.len(), 1);
        let added = check_clocked(&robot, &s, &plan);
        let c = &plan.reconfigurations[0];
        eprintln!(
            "UR5 {} at 100 °/s²: loop {:.3} s at τ = {:.3} s, clock adds {added:.4} s, total {:.4} s",
            method.name(),
            c.duration,
            c.tau,
            plan.records.last().unwrap().t
        );
        // Coming to rest before the loop and starting from rest after it cost time.
        assert!(added > 0.0 && added < 1.0, "{added}");
        // The report's times are the records': the loop starts at its trigger record.
        let start = plan.records.iter().position(|r| r.phase == Phase::Reconfigure).unwrap();
        let before = start.checked_sub(1).map(|k| plan.records[k].t).unwrap_or(0.0);
        assert!((c.t_start - before).abs() < 1e-12, "{} vs {before}", c.t_start);
        assert_eq!(c.tau == 0.0, method.name() == "lookahead");
    }
}

#[test]
fn anthropomorphic_arm_hands_over_at_rest_under_an_acceleration_limit() {
    for method in [TrackingMethod::Qsm(options(1e-3)), TrackingMethod::Lookahead(options(1e-3))] {
        let (robot, s) = anthro_shoulder(method, 0.002);
        let s = limited(s, 100.0);
        let plan = robot.track(&s).unwrap();
        assert!(plan.completed(), "{:?}", plan.stop);
        assert_eq!(plan.reconfigurations.len(), 1, "{}", method.name());
        let added = check_clocked(&robot, &s, &plan);
        eprintln!("anthro6 {}: clock adds {added:.4} s", method.name());
        assert!(added > 0.0, "{added}");
        assert!(plan.min_kappa_tracking() >= 1e-3);
    }
}

#[test]
fn dls_and_none_are_clocked_too_and_a_stop_comes_to_rest() {
    let (robot, s) = ur5_scenario(TrackingMethod::Dls { threshold: 3e-3, max_damping: 1e-3 }, 0.01);
    let free = robot.track(&s).unwrap();
    let s = limited(s, 20.0);
    let plan = robot.track(&s).unwrap();
    assert!(plan.completed(), "{:?}", plan.stop);
    assert!(plan.limit_violations(&robot, &s).is_empty());
    // Without a limit the path clock keeps its 10 s and the rates step up from rest at the
    // start of the path's own motion; with one the clock is slower, never faster.
    let (t_free, t) = (free.records.last().unwrap().t, plan.records.last().unwrap().t);
    assert!(t > t_free, "{t} vs {t_free}");
    // The geometric path is the unlimited plan's: the same largest tracking error (DLS
    // leaves one near the wrist singularity), to the interpolation between its samples.
    let (e_free, e) = (free.max_error_position(), plan.max_error_position());
    assert!((e - e_free).abs() <= 1e-3 * e_free, "{e} vs {e_free}");
    // A base-rate limit below the limited plan's peak slows the clock further and holds
    // (our own chords of the recorded base orientations).
    let chords = |p: &Tracking| {
        p.records
            .windows(2)
            .map(|w| w[1].base.rotation.angle_to(&w[0].base.rotation) / (w[1].t - w[0].t))
            .fold(0.0, f64::max)
    };
    let peak = chords(&plan);
    let s = TrackingScenario {
        declared: Limits { base_rate: Some(0.5 * peak), ..s.declared },
        ..s.clone()
    };
    let slow = robot.track(&s).unwrap();
    assert!(slow.completed() && slow.limit_violations(&robot, &s).is_empty());
    assert!(chords(&slow) <= 0.5 * peak, "{} vs {}", chords(&slow), 0.5 * peak);
    assert!(slow.records.last().unwrap().t > t);
    // `none` stops at the singular blow-up: the clock comes to rest at the stopping record
    // and the stop is dated there.
    let (robot, s) = ur5_scenario(
        TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 1e4f64.to_radians() },
        0.01,
    );
    let s = limited(s, 100.0);
    let plan = robot.track(&s).unwrap();
    let last = plan.records.last().unwrap();
    assert!(last.rates.iter().all(|v| *v == 0.0));
    match plan.stop {
        Some(Stop::Singular { t, .. }) => assert!((t - last.t).abs() < 1e-12, "{t} vs {}", last.t),
        ref other => panic!("{other:?}"),
    }
}
