//! The tracking engine: the law every method tracks with, the step and its rules, and the
//! per-method [`Policy`] the drivers ask.
//!
//! - The *law* ([`Core`], [`Law`]): `θ̇ = J⁻¹ (Ẋ_d(τ) + K (X_d(τ) − X_e))` with `J = J_g`
//!   (RMRC, Eq. 20), its damped form (DLS, Eq. 39 with the Eq. 40 damping) or `J = J_m` (the
//!   fixed-base Jacobian), and `φ̇0` from the momentum constraint (Eq. 10). On the paper's
//!   three-link robot the unrolled kinematics ([`crate::kinematics::Kin3`]) evaluates it
//!   without allocation; RK4 reuses the frame of a step's start for its stages.
//! - The *step* ([`Core::advance`]): one integrator step with its rules, in order: a stage or
//!   the end that is not finite is the blow-up; a coordinate moving by more than
//!   [`MAX_STEP_CHANGE`] is not resolved (unless the policy's own blow-up rule bounds its
//!   steps); a joint leaving its range is reported with the step.
//! - The *policy* ([`Policy`], one constructor per method file: `none.rs`, `dls.rs`, `qsm.rs`,
//!   `lookahead.rs`, `timescale.rs`, `fixedbase.rs`): the law, the stop rule at a tracking
//!   state (`none`'s blow-up, `timescale`'s stalled clock), and whether and when the method
//!   reconfigures (κ0, the rate trigger, the anticipated trigger, the count cap).
//!
//! The drivers — the discrete plan ([`super::plan`]), the C¹ path clock (`smooth.rs`) and the
//! look-ahead screening (`lookahead.rs`, `Screen`) — walk the same grid with this law, step
//! and policy; they differ only in what they keep (records, a segment to be timed, a reach).

use super::{
    Integrator, MAX_STEP_CHANGE, Method, NoneOptions, Phase, Record, Stop, TimescaleOptions, dls,
    fixedbase, lookahead, none, qsm, timescale,
};
use crate::kinematics::{Kin3, Pose, Trig3};
use crate::model::{JointRange, Robot};
use crate::path::DesiredPath;

/// Number of steps over a path of length `duration` at `step`: the last step ends exactly at
/// `duration` and may be shorter (a relative 1e-9 slack avoids a sliver step from rounding).
pub(super) fn step_count(duration: f64, step: f64) -> usize {
    ((duration / step) * (1.0 - 1e-12) - 1e-9).ceil().max(1.0) as usize
}

/// How the joint rates solve the commanded end-effector velocity `v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Law {
    /// `θ̇ = J_g⁻¹ v` (Eq. 20).
    Rmrc,
    /// Damped least squares (Eq. 39) with the Eq. 40 damping below `threshold`.
    Damped {
        /// `κ0`.
        threshold: f64,
        /// `λ²_m,i`.
        max_damping: [f64; 3],
    },
    /// `θ̇ = J_m⁻¹ v` with the fixed-base Jacobian of the real link lengths `lengths` (m).
    FixedBase {
        /// The link lengths, m.
        lengths: [f64; 3],
    },
}

/// One evaluation of the planner ODE at a state.
#[derive(Debug, Clone, Copy)]
pub(super) struct Eval {
    /// `(φ̇0, θ̇1, θ̇2, θ̇3)`.
    pub(super) deriv: [f64; 4],
    pub(super) pose: Pose,
    /// `det J_g` (signed: a sign change between steps means the singular surface was crossed).
    pub(super) det: f64,
    pub(super) kappa: f64,
    pub(super) damping: [f64; 3],
    /// The frame of the state it was evaluated at.
    pub(super) trig: Trig3,
}

impl Eval {
    pub(super) fn finite(&self) -> bool {
        self.deriv.iter().all(|v| v.is_finite())
    }
    pub(super) fn max_rate(&self) -> f64 {
        self.deriv[1..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// The tracking law, shared by all methods and drivers.
pub(super) struct Core<'a> {
    pub(super) robot: &'a Robot,
    pub(super) path: &'a DesiredPath,
    /// `K`, 1/s.
    pub(super) gain: f64,
    pub(super) law: Law,
}

/// The outcome of one tracking step ([`Core::advance`]).
// (Returned by value once per step and destructured at once: boxing the large variant would
// allocate in the hot loop.)
#[allow(clippy::large_enum_variant)]
pub(super) enum Advance {
    /// The step was taken: the state at its end, its evaluation and the desired pose there;
    /// `range_exit` when a joint left its range.
    Moved { next: [f64; 4], e: Eval, desired: Pose, range_exit: Option<(usize, f64, JointRange)> },
    /// A stage or the step's end is not finite (the singular blow-up within the step).
    Blowup,
    /// The step moves a joint or the base by `change` > [`MAX_STEP_CHANGE`] rad.
    Unresolved { change: f64 },
}

impl Core<'_> {
    /// `θ̇ = J_g⁻¹ (Ẋ_d + K (X_d − X_e))` (or damped) and `φ̇0` at state `y`, path time `tau`.
    pub(super) fn eval(&self, y: &[f64; 4], tau: f64) -> Eval {
        let (xd, vd) = self.path.sample(tau);
        self.eval_with(y, xd, vd)
    }

    #[inline(always)]
    pub(super) fn eval_with(&self, y: &[f64; 4], xd: Pose, vd: [f64; 3]) -> Eval {
        // The planner requires three links (validate), so the unrolled kinematics applies.
        self.eval_kin(self.robot.kin3(y), xd, vd)
    }

    /// An RK4 stage at `y + s·d` with `base = k.trig` the frame at `y`: the stage's sines and
    /// cosines come from `base` by the angle-sum formulas ([`Trig3::rotated`], a few ulps of
    /// `sin_cos`) — three of the four evaluations per step then need no libm call. The
    /// recorded evaluations (step ends) always take `sin_cos` directly.
    #[inline(always)]
    fn eval_stage(
        &self,
        y: &[f64; 4],
        s: f64,
        d: &[f64; 4],
        base: &Trig3,
        (x, v): (Pose, [f64; 3]),
    ) -> Eval {
        let inc = [s * d[0], s * d[1], s * d[2], s * d[3]];
        let ys = [y[0] + inc[0], y[1] + inc[1], y[2] + inc[2], y[3] + inc[3]];
        let kin = match base.rotated(&inc) {
            Some(trig) => self.robot.kin3_trig(ys[0] + ys[1] + ys[2] + ys[3], trig),
            None => self.robot.kin3(&ys),
        };
        self.eval_kin(kin, x, v)
    }

    #[inline(always)]
    fn eval_kin(&self, kin: Kin3, xd: Pose, vd: [f64; 3]) -> Eval {
        let pose = kin.pose;
        let k = self.gain;
        let v = [
            vd[0] + k * (xd.attitude - pose.attitude),
            vd[1] + k * (xd.x - pose.x),
            vd[2] + k * (xd.y - pose.y),
        ];
        let (det, rates, damping) = match self.law {
            Law::Rmrc => {
                let (det, r) = dls::solve3(&kin.j, v);
                (det, r, [0.0; 3])
            }
            Law::FixedBase { lengths } => {
                let (_, r) = dls::solve3(&fixedbase::jacobian(&kin.trig, lengths), v);
                (dls::det3(&kin.j), r, [0.0; 3])
            }
            Law::Damped { threshold, max_damping } => {
                let det = dls::det3(&kin.j);
                let d = dls::damping_factors(det.abs(), threshold, max_damping);
                (det, dls::damped_solve(&kin.j, v, d), d)
            }
        };
        let base_rate = kin.base_rate(&rates);
        Eval {
            deriv: [base_rate, rates[0], rates[1], rates[2]],
            pose,
            det,
            kappa: det.abs(),
            damping,
            trig: kin.trig,
        }
    }

    /// The damping factors of the law at `κ` (zero unless damped).
    pub(super) fn damping_at(&self, kappa: f64) -> [f64; 3] {
        match self.law {
            Law::Damped { threshold, max_damping } => {
                dls::damping_factors(kappa, threshold, max_damping)
            }
            _ => [0.0; 3],
        }
    }

    /// One integrator step from `y` at path time `tau` to `tau_next`, with `k1 = eval(y, tau)`
    /// and `end = path.sample(tau_next)` (the caller needs it again for the step's record).
    /// `None` when a stage is not finite (the singular blow-up).
    pub(super) fn step(
        &self,
        integrator: Integrator,
        y: &[f64; 4],
        (tau, tau_next): (f64, f64),
        end: (Pose, [f64; 3]),
        k1: &Eval,
    ) -> Option<[f64; 4]> {
        let h = tau_next - tau;
        let add = |a: &[f64; 4], s: f64, d: &[f64; 4]| -> [f64; 4] {
            [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2], a[3] + s * d[3]]
        };
        match integrator {
            Integrator::Euler => Some(add(y, h, &k1.deriv)),
            Integrator::Rk4 => {
                let mid = self.path.sample(tau + 0.5 * h);
                let base = &k1.trig;
                let k2 = self.eval_stage(y, 0.5 * h, &k1.deriv, base, mid);
                let k3 = self.eval_stage(y, 0.5 * h, &k2.deriv, base, mid);
                let k4 = self.eval_stage(y, h, &k3.deriv, base, end);
                if !(k2.finite() && k3.finite() && k4.finite()) {
                    return None;
                }
                let mut out = *y;
                for (i, o) in out.iter_mut().enumerate() {
                    *o += h / 6.0
                        * (k1.deriv[i] + 2.0 * k2.deriv[i] + 2.0 * k3.deriv[i] + k4.deriv[i]);
                }
                Some(out)
            }
        }
    }

    /// One tracking step from `y` (evaluated as `e`) at path time `tau` to `tau_next` with its
    /// rules ([`Advance`]): the blow-up (a stage, the end or its evaluation not finite), then,
    /// with `resolve`, the step-size bound [`MAX_STEP_CHANGE`], then the joint ranges.
    #[inline(always)]
    pub(super) fn advance(
        &self,
        integrator: Integrator,
        y: &[f64; 4],
        (tau, tau_next): (f64, f64),
        e: &Eval,
        resolve: bool,
    ) -> Advance {
        let (xd, vd) = self.path.sample(tau_next);
        let step = self.step(integrator, y, (tau, tau_next), (xd, vd), e);
        // A step that overflows (or whose end cannot be evaluated) is never taken.
        let step = step.map(|next| (next, self.eval_with(&next, xd, vd)));
        let step = step.filter(|(next, e)| next.iter().all(|v| v.is_finite()) && e.finite());
        let Some((next, e_next)) = step else { return Advance::Blowup };
        // (`next` is finite here, so `change` is a number.)
        let change = (0..4).fold(0.0f64, |m, i| m.max((next[i] - y[i]).abs()));
        if resolve && change > MAX_STEP_CHANGE {
            return Advance::Unresolved { change };
        }
        let range_exit = self.robot.joint_range_exit(&next[1..]);
        Advance::Moved { next, e: e_next, desired: xd, range_exit }
    }
}

/// The record of a tracking (or reconfiguration start) state `y` evaluated as `e`.
pub(super) fn record(
    t: f64,
    tau: f64,
    phase: Phase,
    y: &[f64; 4],
    e: &Eval,
    desired: Pose,
) -> Record {
    Record {
        t,
        tau,
        phase,
        base_attitude: y[0],
        joints: [y[1], y[2], y[3]].into(),
        rates: [e.deriv[1], e.deriv[2], e.deriv[3]].into(),
        base_rate: e.deriv[0],
        pose: e.pose,
        desired,
        error: [e.pose.attitude - desired.attitude, e.pose.x - desired.x, e.pose.y - desired.y],
        kappa: e.kappa,
        damping: e.damping,
    }
}

/// The stop rule of a method at a tracking state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum StateRule {
    /// `none`: the singular blow-up ([`none::blowup`]).
    Blowup(NoneOptions),
    /// `timescale`: the clock stalls at the singularity ([`timescale::stalled`]).
    Stall(TimescaleOptions),
}

/// When a reconfiguring method reconfigures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Reconfigures {
    /// `κ0`: `κ < κ0` triggers.
    pub(super) threshold: f64,
    /// The cap on the number of reconfigurations.
    pub(super) max_count: usize,
    /// A step that would end above the joint-rate limit triggers too.
    pub(super) rate_trigger: bool,
    /// `κ < κ0` at a step's end triggers at its start (the path ahead is known).
    pub(super) anticipate: bool,
    /// The targets are screened along the path ahead (`lookahead`) rather than qsm's max-κ.
    pub(super) screened: bool,
}

/// What the engine asks a method (one constructor per method file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Policy {
    /// The tracking law.
    pub(super) law: Law,
    /// The stop rule at a tracking state, if any.
    pub(super) state_rule: Option<StateRule>,
    /// Reconfigurations, for the reconfiguring methods.
    pub(super) reconfigures: Option<Reconfigures>,
    /// The step-size bound [`MAX_STEP_CHANGE`] applies (`none`'s blow-up rule bounds its steps
    /// itself).
    pub(super) resolve: bool,
    /// Tracking runs on the C¹ path clock whatever the limits (`timescale`).
    pub(super) clocked: bool,
}

impl Policy {
    /// The policy of `method` on `robot`.
    pub(super) fn of(method: &Method, robot: &Robot) -> Policy {
        match method {
            Method::None(o) => none::policy(o),
            Method::Dls(o) => dls::policy(o),
            Method::Qsm(o) => qsm::policy(o),
            Method::Lookahead(o) => lookahead::policy(o),
            Method::Timescale(o) => timescale::policy(o),
            Method::FixedBase => fixedbase::policy(robot),
        }
    }

    /// The policy's stop at a tracking state `e` (global time `t`, path time `tau`; `det_start`
    /// the start's `det J_g`; `max_joint_rate` the limit, rad/s), if its rule fires.
    pub(super) fn state_stop(
        &self,
        e: &Eval,
        det_start: f64,
        (t, tau): (f64, f64),
        max_joint_rate: f64,
    ) -> Option<Stop> {
        match &self.state_rule {
            None => None,
            Some(StateRule::Blowup(o)) => none::blowup(o, e, det_start, t),
            Some(StateRule::Stall(o)) => {
                timescale::stalled(o, e, det_start, (t, tau), max_joint_rate)
            }
        }
    }

    /// The stop when a step from state `e` at global time `t` blows up within the step:
    /// `none`'s singular stop, the others' divergence.
    pub(super) fn blowup_stop(&self, e: &Eval, t: f64) -> Stop {
        match &self.state_rule {
            Some(StateRule::Blowup(o)) => none::within_step(o, e, t),
            _ => Stop::Diverged { t, max_rate: f64::INFINITY },
        }
    }

    /// The stop when a reconfiguration is due at global time `t` (`κ` there) but `count` have
    /// been made, the cap of the method.
    pub(super) fn reconfiguration_limit(&self, count: usize, t: f64, kappa: f64) -> Option<Stop> {
        let r = self.reconfigures?;
        (count >= r.max_count).then_some(Stop::ReconfigurationLimit {
            t,
            kappa,
            threshold: r.threshold,
            count,
        })
    }
}
