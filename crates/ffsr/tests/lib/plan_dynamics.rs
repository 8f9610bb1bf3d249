//! Accelerations and torques along plans (`ffsr::planner::plan_dynamics`), checked against
//! exact accelerations by independent routes: the differentiated tracking law
//! (`tracking_motion`, with `J̇_g` itself checked against finite differences of `J_g`), the
//! analytic reconfiguration motion (`Reconfiguration::motion_at`, checked against finite
//! differences of its samples), the work–energy identity `∫ τ·θ̇ dt = ΔT` on each phase, and
//! synthetic plans with known rates.

// Index loops mirror the sums of the equations.
#![allow(clippy::needless_range_loop)]

use crate::common::robot_strategy;
use ffsr::dynamics::{DesiredMotion, tracking_motion};
use ffsr::path::DesiredPath;
use ffsr::planner::plan_dynamics;
use ffsr::planner::{Phase, Plan, PlanOptions, Record, Scenario};
use ffsr::reconfigure::{ReconfigOptions, TimeScaling, plan_reconfiguration};
use ffsr::{Pose, Robot, State};
use proptest::prelude::*;

/// `Ẍ_d` of the paper path, exact: `±rate/ramp` on the ramps, 0 cruising; `None` within
/// `margin` of a corner (there the acceleration jumps).
fn paper_path_acceleration(tau: f64, margin: f64) -> Option<[f64; 3]> {
    let mut acc = [0.0; 3];
    for (c, p) in DesiredPath::paper_profiles().iter().enumerate() {
        let corners = [0.0, p.ramp, p.duration - p.ramp, p.duration];
        if corners.iter().any(|k| (tau - k).abs() < margin) {
            return None;
        }
        acc[c] = if tau < p.ramp {
            p.rate / p.ramp
        } else if tau > p.duration - p.ramp && tau < p.duration {
            -p.rate / p.ramp
        } else {
            0.0
        };
    }
    Some(acc)
}

fn max3(a: &[f64; 3]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// `J̇_g` equals the central difference of `J_g` along the zero-momentum motion.
    #[test]
    fn jacobian_rate_equals_central_difference(
        robot in robot_strategy(1..=5),
        phi in -3.1..3.1f64,
        seed in proptest::collection::vec(-1.0..1.0f64, 10),
    ) {
        let n = robot.dof();
        let state = State::new(phi, seed[..n].iter().map(|v| 3.1 * v).collect());
        let rates = seed[5..5 + n].to_vec();
        let w0 = robot.base_rate(&state, &rates);
        let h = 1e-6;
        let at = |t: f64| State::new(
            phi + w0 * t,
            state.joints.iter().zip(&rates).map(|(q, r)| q + r * t).collect(),
        );
        let fd = (robot.jacobian(&at(h)) - robot.jacobian(&at(-h))) / (2.0 * h);
        let exact = robot.jacobian_rate(&state, &rates);
        let scale = 1.0 + fd.amax();
        prop_assert!((&fd - &exact).amax() < 1e-6 * scale, "{fd} vs {exact}");
    }
}

#[test]
fn reconfiguration_motion_matches_its_samples() {
    let robot = Robot::paper();
    let start = Scenario::paper_initial_state();
    // Any target works for the time law; take a nearby one.
    let target = State::new(0.5, vec![-0.2, 0.9, -0.4]);
    for scaling in [TimeScaling::RateOptimal, TimeScaling::Uniform] {
        let opts = ReconfigOptions { time_scaling: scaling, ..Default::default() };
        let rec = plan_reconfiguration(&robot, &start, &target, &opts).unwrap();
        let dt = 1e-3;
        let samples = rec.sample(&robot, dt);
        let mut peak: f64 = 0.0;
        let mut worst: f64 = 0.0;
        let fastest =
            |r: &[f64]| (0..3).fold(0, |b, i| if r[i].abs() > r[b].abs() { i } else { b });
        for k in 2..samples.len() - 3 {
            let m = rec.motion_at(samples[k].t);
            // Same rates and joints as the sampler.
            for i in 0..3 {
                assert!((m.rates[i] - samples[k].joint_rates[i]).abs() < 1e-12);
                assert!((m.joints[i] - samples[k].state.joints[i]).abs() < 1e-12);
            }
            // θ̈ against the fourth-order five-point difference of the sampled rates (error
            // h⁴/30 · d⁵θ̇/dt⁵), away from switches of the fastest joint (there s̈ jumps).
            let w = &samples[k - 2..=k + 2];
            if w.iter().any(|x| fastest(&x.joint_rates) != fastest(&w[0].joint_rates)) {
                continue;
            }
            for i in 0..3 {
                let r = |j: usize| w[j].joint_rates[i];
                let fd = (8.0 * (r(3) - r(1)) - (r(4) - r(0))) / (12.0 * dt);
                peak = peak.max(m.accelerations[i].abs());
                worst = worst.max((fd - m.accelerations[i]).abs());
            }
        }
        eprintln!("{scaling:?}: motion_at θ̈ vs 5-point difference: worst {worst:e} of peak {peak}");
        assert!(peak > 0.01, "{scaling:?}: peak {peak}");
        assert!(worst < 1e-8 * peak, "{scaling:?}: worst {worst:e} of peak {peak}");
    }
}

/// `(plan, worst |θ̈_diff − θ̈_exact| over the compared tracking records, their peak |θ̈|,
/// number compared)` for a paper scenario.
fn tracking_accuracy(method: &str) -> (Plan, f64, f64, usize) {
    let scenario = Scenario::paper(method).unwrap();
    let plan = scenario.run().unwrap();
    let dynamics = plan_dynamics(&scenario.robot, &plan).unwrap();
    let damping = match &scenario.method {
        ffsr::planner::Method::Dls(ffsr::planner::DlsOptions { threshold, max_damping }) => {
            Some((*threshold, *max_damping))
        }
        _ => None,
    };
    let h = scenario.options.step;
    let (mut worst, mut peak, mut count) = (0.0f64, 0.0f64, 0);
    for (k, r) in plan.records.iter().enumerate() {
        if r.phase != Phase::Track || k == 0 || k + 1 >= plan.records.len() {
            continue;
        }
        // Both neighbours must be tracking records (the stencil is then central).
        if plan.records[k - 1].phase != Phase::Track || plan.records[k + 1].phase != Phase::Track {
            continue;
        }
        let Some(acc) = paper_path_acceleration(r.tau, 1.5 * h) else { continue };
        // Nor where the DLS damping switches on (κ crossing κ0): λ² is C¹ there, so θ̈ has a
        // kink and the difference an O(h) error at that one record.
        if let Some(k0) = plan.threshold()
            && damping.is_some()
            && (k - 1..=k + 1).any(|j| (plan.records[j].kappa - k0) * (r.kappa - k0) <= 0.0)
        {
            continue;
        }
        let (pose, vel) = scenario.path.sample(r.tau);
        let desired = DesiredMotion { pose, velocity: vel, acceleration: acc };
        let (rates, exact) = tracking_motion(
            &scenario.robot,
            &r.state(),
            &desired,
            scenario.options.feedback_gain,
            damping,
        )
        .unwrap();
        // The law reproduces the planner's recorded rates.
        for i in 0..3 {
            assert!(
                (rates[i] - r.rates[i]).abs() < 1e-9 * (1.0 + r.rates[i].abs()),
                "{method} t = {}: {rates:?} vs {:?}",
                r.t,
                r.rates
            );
        }
        let diff = dynamics.accelerations[k];
        for i in 0..3 {
            worst = worst.max((diff[i] - exact[i]).abs());
        }
        peak = peak.max(max3(&exact));
        count += 1;
    }
    (plan, worst, peak, count)
}

#[test]
fn tracking_accelerations_match_the_differentiated_law() {
    for method in ["dls", "qsm"] {
        let (plan, worst, peak, count) = tracking_accuracy(method);
        assert!(count > plan.records.len() / 2, "{method}: only {count} compared");
        assert!(peak > 1e-3, "{method}: peak {peak}");
        eprintln!(
            "{method}: tracking θ̈ worst error {worst:e} rad/s² of peak {peak:e} ({count} records)"
        );
        assert!(worst < 1e-4 * peak, "{method}: worst {worst:e} of peak {peak:e}");
    }
}

#[test]
fn damped_law_derivative_equals_central_difference() {
    // Exercise the DLS branch inside the damped region (κ < κ0) directly: θ̇(t) along the
    // motion the law itself produces, differenced, against the exact θ̈.
    let robot = Robot::paper();
    let (k0, max) = (0.05, [1e-4, 0.05, 0.08]);
    // A state with κ < κ0 (found by the DLS plan near its first singular approach).
    let scenario = Scenario::paper("dls").unwrap();
    let plan = scenario.run().unwrap();
    let r = plan.records.iter().find(|r| r.kappa < 0.5 * k0).expect("a damped record");
    let state = r.state();
    let desired = DesiredMotion {
        pose: Pose::new(r.desired.attitude + 0.01, r.desired.x - 0.05, r.desired.y + 0.02),
        velocity: [0.002, -0.03, 0.04],
        acceleration: [0.001, 0.02, -0.01],
    };
    let gain = 10.0;
    let (rates, exact) = tracking_motion(&robot, &state, &desired, gain, Some((k0, max))).unwrap();
    let w0 = robot.base_rate(&state, &rates);
    let h = 1e-6;
    let at = |t: f64| {
        let s = State::new(
            state.base_attitude + w0 * t,
            state.joints.iter().zip(&rates).map(|(q, v)| q + v * t).collect(),
        );
        let d = DesiredMotion {
            pose: Pose::new(
                desired.pose.attitude + desired.velocity[0] * t,
                desired.pose.x + desired.velocity[1] * t,
                desired.pose.y + desired.velocity[2] * t,
            ),
            velocity: [0, 1, 2].map(|i| desired.velocity[i] + desired.acceleration[i] * t),
            acceleration: desired.acceleration,
        };
        tracking_motion(&robot, &s, &d, gain, Some((k0, max))).unwrap().0
    };
    let (up, down) = (at(h), at(-h));
    for i in 0..3 {
        let fd = (up[i] - down[i]) / (2.0 * h);
        assert!((fd - exact[i]).abs() < 1e-6 * (1.0 + max3(&exact)), "{i}: {fd} vs {}", exact[i]);
    }
    // And the damping really is active there (else this would test the undamped branch).
    assert!(robot.kappa(&state).unwrap() < k0);
}

#[test]
fn reconfiguration_accelerations_match_the_analytic_motion() {
    let scenario = Scenario::paper("qsm").unwrap();
    let plan = scenario.run().unwrap();
    assert!(!plan.reconfigurations.is_empty());
    let dynamics = plan_dynamics(&scenario.robot, &plan).unwrap();
    let (mut worst, mut peak, mut count) = (0.0f64, 0.0f64, 0);
    for rep in &plan.reconfigurations {
        // The planner's reconfiguration is deterministic in (start, target, options).
        let rec = plan_reconfiguration(
            &scenario.robot,
            &rep.start,
            &rep.end,
            &ReconfigOptions {
                max_joint_rate: scenario.options.max_joint_rate,
                ..Default::default()
            },
        )
        .unwrap();
        let idx: Vec<usize> = (0..plan.records.len())
            .filter(|&k| {
                let r = &plan.records[k];
                r.phase == Phase::Reconfigure
                    && r.t >= rep.t_start - 1e-9
                    && r.t <= rep.t_end + 1e-9
            })
            .collect();
        for w in idx.windows(3) {
            let k = w[1];
            let r = &plan.records[k];
            let m = rec.motion_at(r.t - rep.t_start);
            for i in 0..3 {
                assert!((m.rates[i] - r.rates[i]).abs() < 1e-9, "rates at t = {}", r.t);
            }
            let fastest =
                |v: &[f64]| (0..3).fold(0, |b, i| if v[i].abs() > v[b].abs() { i } else { b });
            if fastest(&plan.records[w[0]].rates) != fastest(&plan.records[w[2]].rates) {
                continue;
            }
            for i in 0..3 {
                worst = worst.max((dynamics.accelerations[k][i] - m.accelerations[i]).abs());
                peak = peak.max(m.accelerations[i].abs());
            }
            count += 1;
        }
    }
    eprintln!(
        "qsm: reconfiguration θ̈ worst error {worst:e} rad/s² of peak {peak:e} ({count} records)"
    );
    assert!(count > 1000);
    assert!(worst < 1e-4 * peak, "worst {worst:e} of peak {peak:e}");
}

#[test]
fn work_equals_energy_change_on_every_phase() {
    // ∫ τ·θ̇ dt (trapezoid rule over the records) = T*(end) − T*(start) on each phase run.
    for method in ["dls", "qsm"] {
        let scenario = Scenario::paper(method).unwrap();
        let plan = scenario.run().unwrap();
        let d = plan_dynamics(&scenario.robot, &plan).unwrap();
        let energy = |k: usize| {
            let r = &plan.records[k];
            scenario.robot.reduced_dynamics(&r.joints).kinetic_energy(&r.rates)
        };
        let power =
            |k: usize| (0..3).map(|i| d.torques[k][i] * plan.records[k].rates[i]).sum::<f64>();
        let mut lo = 0;
        let recs = &plan.records;
        while lo < recs.len() {
            let mut hi = lo + 1;
            while hi < recs.len() && recs[hi].phase == recs[lo].phase {
                hi += 1;
            }
            let mut work = 0.0;
            let mut abs_work = 0.0;
            for k in lo + 1..hi {
                let dw = 0.5 * (power(k - 1) + power(k)) * (recs[k].t - recs[k - 1].t);
                work += dw;
                abs_work += dw.abs();
            }
            let de = energy(hi - 1) - energy(lo);
            if hi - lo > 10 {
                assert!(
                    (work - de).abs() <= 1e-4 * abs_work.max(1e-12),
                    "{method} phase {:?} records {lo}..{hi}: work {work} vs ΔT {de}",
                    recs[lo].phase
                );
            }
            lo = hi;
        }
    }
}

fn synthetic_record(t: f64, phase: Phase, joints: [f64; 3], rates: [f64; 3]) -> Record {
    let pose = Pose::new(0.0, 0.0, 0.0);
    Record {
        t,
        tau: t,
        phase,
        base_attitude: 0.0,
        joints: joints.into(),
        rates: rates.into(),
        base_rate: 0.0,
        pose,
        desired: pose,
        error: [0.0; 3],
        kappa: 1.0,
        damping: [0.0; 3],
    }
}

#[test]
fn synthetic_plan_with_a_rate_step() {
    // Rates quadratic in t (the three-point rule is exact for them) with a step of 0.5 rad/s
    // at a phase boundary, on uneven samples and with a duplicate instant (a few ulps apart).
    let robot = Robot::paper();
    let rate = |t: f64, phase: Phase| {
        let off = if phase == Phase::Reconfigure { 0.5 } else { 0.0 };
        [0.1 + 0.3 * t - 0.2 * t * t + off, -0.4 * t * t, 0.2 - 0.1 * t]
    };
    let accel = |t: f64| [0.3 - 0.4 * t, -0.8 * t, -0.1];
    let mut times: Vec<f64> = (0..40).map(|k| k as f64 * 0.01).collect();
    times.push(0.39 + 4e-17);
    times.extend((40..80).map(|k| k as f64 * 0.01 + 0.003 * ((k % 3) as f64)));
    let records: Vec<Record> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let phase = if k < 41 { Phase::Track } else { Phase::Reconfigure };
            synthetic_record(t, phase, [0.3 * t, -0.2, 1.0 + t], rate(t, phase))
        })
        .collect();
    let plan = Plan {
        method: ffsr::planner::Method::paper("qsm").unwrap(),
        records,
        stop: None,
        reconfigurations: Vec::new(),
        options: PlanOptions { step: 0.01, ..PlanOptions::default() },
    };
    let d = plan_dynamics(&robot, &plan).unwrap();
    for (k, r) in plan.records.iter().enumerate() {
        let a = accel(r.t);
        for i in 0..3 {
            assert!(
                (d.accelerations[k][i] - a[i]).abs() < 1e-9,
                "k = {k}: {:?} vs {a:?}",
                d.accelerations[k]
            );
        }
        let tau = ffsr::dynamics::joint_torques(&robot, &r.state(), &r.rates, &a).unwrap();
        for i in 0..3 {
            assert!((d.torques[k][i] - tau[i]).abs() < 1e-9 * (1.0 + tau[i].abs()));
        }
    }
    assert_eq!(d.steps.len(), 1);
    let s = &d.steps[0];
    assert_eq!(s.record, 41);
    assert!(
        (s.rate_change[0]
            - (0.5 + rate(times[41], Phase::Track)[0] - rate(times[40], Phase::Track)[0]))
            .abs()
            < 1e-12
    );
    // The step dominates the peak: Δθ̇/Δt ≈ 0.5 rad/s over 0.013 s.
    assert!(d.max_joint_accel() > 30.0, "{}", d.max_joint_accel());
    // The impulse is that of the jump: the rate change less the phases' own accelerations
    // over the interval.
    let h = robot.reduced_inertia(&plan.records[41].joints);
    let dt = times[41] - times[40];
    let (a, b) = (d.accelerations[40], d.accelerations[41]);
    let jump: Vec<f64> = (0..3)
        .map(|c| {
            let (ea, eb) = (s.rate_change[c] - dt * a[c], s.rate_change[c] - dt * b[c]);
            if ea.abs() <= eb.abs() { ea } else { eb }
        })
        .collect();
    assert!((jump[0] - 0.5).abs() < 0.05, "the jump is the 0.5 rad/s step: {}", jump[0]);
    let expect: Vec<f64> = (0..3).map(|i| (0..3).map(|c| h[(i, c)] * jump[c]).sum()).collect();
    for i in 0..3 {
        assert!((s.impulse[i] - expect[i]).abs() < 1e-9 * (1.0 + expect[i].abs()));
    }
    assert!(d.max_joint_torque() >= d.max_record_torque());
}

#[test]
fn single_record_plan_is_an_error() {
    let robot = Robot::paper();
    let plan = Plan {
        method: ffsr::planner::Method::paper("none").unwrap(),
        records: vec![synthetic_record(0.0, Phase::Track, [0.1, 0.2, 0.3], [0.0; 3])],
        stop: None,
        reconfigurations: Vec::new(),
        options: PlanOptions::default(),
    };
    let e = plan_dynamics(&robot, &plan).unwrap_err();
    assert!(e.to_string().contains("two records"), "{e}");
}

/// A C¹ plan (qsm under the paper-smooth limits: rest-to-rest reconfigurations) has no rate
/// steps: the impulse at its phase boundaries shrinks faster than the step (the rates are
/// continuous; only their one-step change, which the phases' accelerations explain, remains),
/// while the paper's qsm keeps its true steps of ~1391 N·m·s.
#[test]
fn a_smooth_plan_has_no_impulse_and_a_stepped_one_keeps_its_steps() {
    let impulse = |mut s: Scenario, step: f64| {
        s.options.step = step;
        let plan = s.run().unwrap();
        assert!(plan.completed() && !plan.reconfigurations.is_empty());
        plan_dynamics(&s.robot, &plan).unwrap().max_impulse()
    };
    let coarse = impulse(Scenario::paper_smooth("qsm").unwrap(), 0.01);
    let fine = impulse(Scenario::paper_smooth("qsm").unwrap(), 0.005);
    assert!(coarse < 1e-3, "{coarse} N·m·s");
    // (The raw H*·Δθ̇ over a boundary interval is O(h), 12 N·m·s at 10 ms.)
    assert!(fine < coarse / 3.0, "{fine} vs {coarse}: not vanishing faster than the step");
    let stepped = impulse(Scenario::paper("qsm").unwrap(), 0.01);
    assert!(stepped > 100.0, "{stepped}");
}
