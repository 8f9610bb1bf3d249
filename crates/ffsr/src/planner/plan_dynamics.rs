//! Accelerations and joint torques along a plan's records ([`plan_dynamics`]): the inverse
//! dynamics of [`crate::dynamics`] applied to the recorded motion, with the accelerations
//! recovered from the records by finite differences within each phase.

use super::Plan;
use crate::error::Error;
use crate::model::Robot;
use crate::numeric::sampled::{derivative_weights, stencil};

/// A phase boundary of a plan (e.g. a QSM trigger or resume) and what the motion does across
/// it. Today's QSM steps the joint rates there; a C¹ plan does not.
#[derive(Debug, Clone, PartialEq)]
pub struct RateStep {
    /// Index of the first record after the boundary.
    pub record: usize,
    /// Global time of that record, s.
    pub t: f64,
    /// `Δθ̇` between the two records, rad/s.
    pub rate_change: [f64; 3],
    /// The chord acceleration `Δθ̇/Δt` over the boundary interval, rad/s² — what a controller
    /// sampling at the plan's step must deliver to follow the recorded rates.
    pub chord_acceleration: [f64; 3],
    /// The torque of that chord, `H* Δθ̇/Δt + c*` at the interval's mid state and mean rates, N·m.
    pub chord_torques: [f64; 3],
    /// `H* j`, the joint-torque impulse of the rate step `j` (`rate_jump`), N·m·s: zero up to
    /// `O(Δt²)` for C¹ motion (whose rates change smoothly across the boundary), `H* Δθ̇`
    /// where the rates jump.
    pub impulse: [f64; 3],
}

/// The rate step at a phase boundary: per joint, the smaller in magnitude of the two
/// one-sided misfits `Δθ̇ − Δt θ̈_a` and `Δθ̇ − Δt θ̈_b` (`θ̈_a`, `θ̈_b` the accelerations of
/// the two phases at their boundary records, `Δt` the interval). The interval lies in one of
/// the two phases, whose acceleration then explains `Δθ̇` up to `O(Δt²)`: smooth motion gives
/// ≈ 0 whichever phase it is, a true step `Δθ̇` from both sides.
pub fn rate_jump(rate_change: [f64; 3], dt: f64, acc_a: [f64; 3], acc_b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| {
        let (ea, eb) = (rate_change[i] - dt * acc_a[i], rate_change[i] - dt * acc_b[i]);
        if ea.abs() <= eb.abs() { ea } else { eb }
    })
}

/// Joint accelerations and torques along a plan ([`plan_dynamics`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanDynamics {
    /// `θ̈` per record, rad/s².
    pub accelerations: Vec<[f64; 3]>,
    /// `τ = H* θ̈ + c*` per record, N·m.
    pub torques: Vec<[f64; 3]>,
    /// Every phase boundary, in order.
    pub steps: Vec<RateStep>,
    /// Per record: its `θ̈` is the one-sided three-point rule at a phase end, an
    /// extrapolation past the last chord rather than an interpolation (see [`plan_dynamics`]).
    pub extrapolated: Vec<bool>,
    /// Largest `|Δθ̇_i/Δt|` over all consecutive record pairs, rad/s².
    max_chord: f64,
}

fn max_abs<'a>(values: impl Iterator<Item = &'a [f64; 3]>) -> f64 {
    values.flat_map(|v| v.iter()).fold(0.0, |m: f64, v| m.max(v.abs()))
}

impl PlanDynamics {
    /// Peak `|θ̈_i|`, rad/s²: over every sample interval's chord `|Δθ̇_i|/Δt` (so a rate
    /// step shows as `Δθ̇/h`, never as a small number) and over the records whose `θ̈` is
    /// interpolated. A phase end's one-sided value is left to the chord of its interval: it
    /// extrapolates, and where `θ̈` has a kink within two samples of the end (a time law
    /// coming to rest at its acceleration limit) it overshoots the motion's true peak, while a
    /// chord is the mean of the true `θ̈` over its interval.
    pub fn max_joint_accel(&self) -> f64 {
        max_abs(
            self.accelerations.iter().zip(&self.extrapolated).filter(|(_, e)| !**e).map(|(a, _)| a),
        )
        .max(self.max_chord)
    }
    /// Peak `|τ_i|`, N·m: over the records and the chord torques of the phase boundaries.
    pub fn max_joint_torque(&self) -> f64 {
        max_abs(self.torques.iter()).max(max_abs(self.steps.iter().map(|s| &s.chord_torques)))
    }
    /// Peak `|τ_i|` over the records only (each phase's own smooth motion), N·m.
    pub fn max_record_torque(&self) -> f64 {
        max_abs(self.torques.iter())
    }
    /// Largest joint-torque impulse `|H* Δθ̇|_i` at a phase boundary, N·m·s.
    pub fn max_impulse(&self) -> f64 {
        max_abs(self.steps.iter().map(|s| &s.impulse))
    }
}

/// Joint accelerations and torques for every record of a three-link `plan` of `robot`.
///
/// Accelerations are differentiated from the recorded joint rates — the exact commanded rates
/// at each sample — by the second-order three-point rule on the (possibly uneven) sample
/// times, central inside each phase (a maximal run of records with the same
/// [`crate::planner::Phase`]) and one-sided at its ends, so a rate step at a trigger or resume
/// never smears into the neighbouring phase. This does not depend on how the planner made the
/// rates (tracking law, damping, path clock, time law). On smooth motion its error is
/// `h²/6 · |d³θ̇/dt³|`; measured against the exact accelerations ([`crate::dynamics::tracking_motion`],
/// [`crate::reconfigure::Reconfiguration::motion_at`]) on the paper plans at `h` = 1 ms it is
/// below 1e-4 of the peak acceleration (crates/ffsr/tests/lib/plan_dynamics.rs: ≈ 5e-5 in the
/// reconfigurations, 9e-5 in DLS tracking, 4e-6 in QSM tracking). Where `θ̈` jumps or has a
/// kink inside a phase (the corners of a trapezoidal path, the DLS damping switching on at
/// `κ0`, a switch of the fastest joint in a rate-optimal reconfiguration) the central rule
/// gives the record there a convex combination of the two sides' chords — never outside them,
/// so an acceleration limit met on both sides is met there too (a wider, higher-order stencil
/// would overshoot). The one-sided rule at a phase end extrapolates: it can overshoot only if
/// `θ̈` also jumps within two samples of that end.
///
/// Torques are exact for those accelerations: `τ = H*(θ) θ̈ + c*(θ, θ̇)` at each record.
/// Each phase boundary is reported as a [`RateStep`].
///
/// Errors: a robot without three links, or a plan without two records at distinct times.
pub fn plan_dynamics(robot: &Robot, plan: &Plan) -> Result<PlanDynamics, Error> {
    robot.require_three_links()?;
    let recs = &plan.records;
    let t: Vec<f64> = recs.iter().map(|r| r.t).collect();
    // Samples closer than this are the same instant to rounding (e.g. a reconfiguration's
    // final sample a few ulps after the last full step).
    let gap = 1e-3 * plan.options.step;
    let mut accelerations = Vec::with_capacity(recs.len());
    let mut extrapolated = Vec::with_capacity(recs.len());
    let mut lo = 0;
    while lo < recs.len() {
        let mut hi = lo + 1;
        while hi < recs.len() && recs[hi].phase == recs[lo].phase {
            hi += 1;
        }
        for k in lo..hi {
            // A phase of a single instant borrows its neighbours.
            let idx = stencil(&t, k, lo, hi, gap)
                .or_else(|| stencil(&t, k, 0, recs.len(), gap))
                .ok_or_else(|| Error::InvalidArgument {
                    what: "plan dynamics need at least two records at distinct times".into(),
                })?;
            let mut acc = [0.0; 3];
            extrapolated.push(idx.len() == 3 && idx[1] != k);
            if idx.len() == 2 {
                let (a, b) = (idx[0], idx[1]);
                for i in 0..3 {
                    acc[i] = (recs[b].rates[i] - recs[a].rates[i]) / (t[b] - t[a]);
                }
            } else {
                let w = derivative_weights([t[idx[0]], t[idx[1]], t[idx[2]]], t[k]);
                for i in 0..3 {
                    acc[i] = (0..3).map(|p| w[p] * recs[idx[p]].rates[i]).sum();
                }
            }
            accelerations.push(acc);
        }
        lo = hi;
    }
    let torques: Vec<[f64; 3]> = recs
        .iter()
        .zip(&accelerations)
        .map(|(r, a)| {
            let tau = robot.torques_at(&r.joints, &r.rates, a);
            [tau[0], tau[1], tau[2]]
        })
        .collect();
    let mut steps = Vec::new();
    let mut max_chord: f64 = 0.0;
    for k in 1..recs.len() {
        let (a, b) = (&recs[k - 1], &recs[k]);
        let dt = (t[k] - t[k - 1]).max(gap);
        let rate_change = [0, 1, 2].map(|i| b.rates[i] - a.rates[i]);
        let chord = rate_change.map(|d| d / dt);
        max_chord = chord.iter().fold(max_chord, |m, v| m.max(v.abs()));
        if a.phase != b.phase {
            let mid = [0, 1, 2].map(|i| 0.5 * (a.joints[i] + b.joints[i]));
            let mean = [0, 1, 2].map(|i| 0.5 * (a.rates[i] + b.rates[i]));
            let tau = robot.torques_at(&mid, &mean, &chord);
            let h = robot.reduced_terms(&b.joints, |_, _| {});
            let jump =
                rate_jump(rate_change, t[k] - t[k - 1], accelerations[k - 1], accelerations[k]);
            let impulse = [0, 1, 2].map(|i| (0..3).map(|c| h[i][c] * jump[c]).sum());
            steps.push(RateStep {
                record: k,
                t: b.t,
                rate_change,
                chord_acceleration: chord,
                chord_torques: [tau[0], tau[1], tau[2]],
                impulse,
            });
        }
    }
    Ok(PlanDynamics { accelerations, torques, steps, extrapolated, max_chord })
}
