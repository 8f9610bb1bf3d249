//! The tracking engine: the law every method tracks with, the step and its rules, and the
//! per-method [`Policy`] the keepers ask, and the one tracking loop ([`walk`]).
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
//! - The *loop* ([`walk`]): the grid from a point to the end of the path, each point shown to
//!   a [`Keeper`] before its step, the workspace end, the step, and the keeper's answer to it.
//!   The discrete plan (`mod.rs`, `Discrete`), the C¹ path clock (`smooth.rs`, `Clock`) and
//!   the look-ahead screening (`lookahead.rs`, `Reaching`) are keepers of the one loop; they
//!   differ only in what they keep (records, a segment to be timed, a reach) and in how they
//!   date a stop.
//! - The *tracker* ([`Tracker`]): the loop is generic over the robot's law — the planar
//!   [`Core`] and [`CoreN`] (with what the planar keepers ask besides, [`Planar`]) and the
//!   spatial URDF chain's `spatial::tracking::SpatialTracker`, whose keepers (the records of
//!   `none`/`dls`, `qsm`'s tracking segments and its screening of the path ahead) live in
//!   `spatial/`. Each tracker's walk is compiled for its own types.

use super::{
    Integrator, Joints, MAX_STEP_CHANGE, Method, NoneOptions, Phase, Record, Stop,
    TimescaleOptions, dls, fixedbase, lookahead, none, nullspace, qsm, timescale,
};
use crate::kinematics::{Kin3, Pose, State, Trig3, kappa_of};
use crate::model::{JointRange, Robot};
use crate::path::DesiredPath;
use crate::redundancy::{NullspaceOptions, gradient_projection, pseudo_inverse};
use crate::robot::FreeFloating;
use crate::task::Task;
use nalgebra::{DMatrix, DVector};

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
    /// `θ̇ = J⁺ v + (I − J⁺J) k ∇_θκ` (gradient projection, [`crate::redundancy`]).
    Nullspace(NullspaceOptions),
    /// `θ̇ = J_m⁻¹ v` with the fixed-base Jacobian of the real link lengths `lengths` (m).
    FixedBase {
        /// The link lengths, m.
        lengths: [f64; 3],
    },
}

/// One evaluation of the planner ODE at a state: on the three-link fast path `D` is
/// `[f64; 4]` and `F` the frame [`Trig3`]; on the general path (any number of links,
/// [`CoreN`]) `D` is a `Vec` of `n + 1` values and there is no frame to keep.
#[derive(Debug, Clone, Copy)]
pub(super) struct Eval<D = [f64; 4], F = Trig3> {
    /// `(φ̇0, θ̇1, …, θ̇n)`.
    pub(super) deriv: D,
    pub(super) pose: Pose,
    /// `det J_g` (signed: a sign change between steps means the singular surface was crossed);
    /// κ where the task Jacobian is not square (no sign to change).
    pub(super) det: f64,
    pub(super) kappa: f64,
    pub(super) damping: [f64; 3],
    /// The frame of the state it was evaluated at.
    pub(super) trig: F,
}

impl<D: AsRef<[f64]>, F> Eval<D, F> {
    pub(super) fn finite(&self) -> bool {
        self.deriv.as_ref().iter().all(|v| v.is_finite())
    }
    pub(super) fn max_rate(&self) -> f64 {
        self.deriv.as_ref()[1..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// The tracking law, shared by all methods and keepers.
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
pub(crate) enum Advance<T: Tracker + ?Sized> {
    /// The step was taken: the state at its end, its evaluation and the desired sample there;
    /// `range_exit` when a joint left its range.
    Moved { next: T::Y, e: T::E, desired: T::Sample, range_exit: Option<T::Exit> },
    /// A stage or the step's end is not finite (the singular blow-up within the step).
    Blowup,
    /// The step moves a joint or the base by `change` > [`MAX_STEP_CHANGE`] rad.
    Unresolved { change: f64 },
    /// The robot's kinematics refused a stage (the spatial chain's composite inertia not
    /// invertible); the planar trackers have none.
    Fault(T::Fault),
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
            // (Three joints on the pose task leave no null space: the gradient-projection law
            // is `J_g⁻¹ v`.)
            Law::Rmrc | Law::Nullspace(_) => {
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
    ) -> Advance<Self> {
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
        Advance::Moved { next, e: e_next, desired: (xd, vd), range_exit }
    }
}

/// The grid a walk follows: `τ_k = τ0 + k·step` for `k < n`, and `τ_n = end`, the end of
/// the path (the last step may be shorter, [`step_count`]; a caller with a uniform grid of its
/// own gives its own `end`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Grid {
    /// Path time of the first point, s.
    pub(crate) tau0: f64,
    /// Step, s.
    pub(crate) step: f64,
    /// Number of steps.
    pub(crate) n: usize,
    /// Path time of the last point, s.
    pub(crate) end: f64,
}

impl Grid {
    /// The grid from `tau0` to `end` at `step` (no step when `tau0` is at or past the end).
    pub(super) fn between(tau0: f64, end: f64, step: f64) -> Grid {
        let remaining = end - tau0;
        let n = if remaining > 0.0 { step_count(remaining, step) } else { 0 };
        Grid { tau0, step, n, end }
    }

    /// `τ_k`, s.
    #[inline(always)]
    pub(crate) fn tau(&self, k: usize) -> f64 {
        if k >= self.n { self.end } else { self.tau0 + k as f64 * self.step }
    }
}

/// How a walk steps: its grid, the integrator, whether the step-size bound
/// [`MAX_STEP_CHANGE`] applies, and where the desired path leaves the workspace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Walk {
    pub(crate) grid: Grid,
    pub(crate) integrator: Integrator,
    pub(crate) resolve: bool,
    /// Path time from which the desired pose is outside the workspace: a step ending at or
    /// beyond it is not taken.
    pub(crate) workspace_end: Option<f64>,
}

/// A point of a walk: grid index `k`, path time `tau` (s), state `y` evaluated as `e`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct At<Y, E> {
    pub(crate) k: usize,
    pub(crate) tau: f64,
    pub(crate) y: Y,
    pub(crate) e: E,
}

/// The point type of the tracker `T`.
pub(crate) type AtOf<T> = At<<T as Tracker>::Y, <T as Tracker>::E>;

/// A step the law took from a point: to path time `tau_next` and state `next` (evaluated as
/// `e`, towards the desired sample `desired`); `range_exit` when a joint left its range.
pub(crate) struct Step<T: Tracker + ?Sized> {
    pub(crate) tau_next: f64,
    pub(crate) next: T::Y,
    pub(crate) e: T::E,
    pub(crate) desired: T::Sample,
    pub(crate) range_exit: Option<T::Exit>,
}

/// Why a step from a point was not taken ([`Advance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Failed<F = std::convert::Infallible> {
    /// A stage or the step's end is not finite.
    Blowup,
    /// The step moves a coordinate by `change` > [`MAX_STEP_CHANGE`] rad.
    Unresolved { change: f64 },
    /// The robot's kinematics refused a stage ([`Advance::Fault`]).
    Fault(F),
}

/// A keeper's answer at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Flow {
    /// Step on from the point.
    Go,
    /// The walk ends here.
    End,
}

/// A keeper's answer to a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum After {
    /// Take the step: its end is the next point.
    Accept,
    /// Do not take it: examine the point again (a pending trigger, or a point the keeper
    /// replaced after a reconfiguration).
    Again,
    /// The walk ends here.
    End,
}

/// What a walk keeps, and what it decides at the walk's events ([`walk`]): the discrete plan
/// keeps a record per step, the C¹ path clock a segment of the geometric path to be timed, the
/// look-ahead screening a reach; on the spatial chain the discrete records of `none`/`dls`,
/// the `qsm` driver's tracking segments and its screening of the path ahead. The stop rules
/// of the policy are asked by the keeper (they are dated by what it keeps); the step and its
/// rules are the tracker's ([`Tracker::advance`]).
pub(crate) trait Keeper<T: Tracker + ?Sized> {
    /// At a point, before its step: the stop rules at a state and the triggers; a keeper that
    /// reconfigures replaces the point.
    fn point(&mut self, at: &mut AtOf<T>) -> Flow;
    /// The end of the path was reached at `at`.
    fn end(&mut self, at: &AtOf<T>);
    /// The step from `at` would end at `tau_next`, beyond the workspace.
    fn workspace(&mut self, at: &AtOf<T>, tau_next: f64);
    /// The step from `at` to `tau_next` was not taken.
    fn failed(&mut self, at: &AtOf<T>, tau_next: f64, why: Failed<T::Fault>);
    /// The law took `step` from `at` (it is taken only on [`After::Accept`]).
    fn moved(&mut self, at: &mut AtOf<T>, step: &Step<T>) -> After;
}

/// The tracking loop: from the point `at`, each grid point is shown to the keeper
/// ([`Keeper::point`]), then — unless it is the path's end or the next point is beyond the
/// workspace — the law takes one step ([`Tracker::advance`]) and the keeper accepts it, asks
/// for the point again, or ends the walk.
#[inline(always)]
pub(crate) fn walk<T, K>(core: &T, walk: &Walk, mut at: AtOf<T>, keeper: &mut K)
where
    T: Tracker,
    K: Keeper<T>,
{
    loop {
        if keeper.point(&mut at) == Flow::End {
            return;
        }
        if at.k >= walk.grid.n {
            keeper.end(&at);
            return;
        }
        let tau_next = walk.grid.tau(at.k + 1);
        if walk.workspace_end.is_some_and(|w| tau_next >= w) {
            keeper.workspace(&at, tau_next);
            return;
        }
        match core.advance(walk.integrator, &at.y, (at.tau, tau_next), &at.e, walk.resolve) {
            Advance::Blowup => return keeper.failed(&at, tau_next, Failed::Blowup),
            Advance::Unresolved { change } => {
                return keeper.failed(&at, tau_next, Failed::Unresolved { change });
            }
            Advance::Fault(f) => return keeper.failed(&at, tau_next, Failed::Fault(f)),
            Advance::Moved { next, e, desired, range_exit } => {
                let step = Step { tau_next, next, e, desired, range_exit };
                match keeper.moved(&mut at, &step) {
                    After::Accept => {
                        at = At { k: at.k + 1, tau: tau_next, y: step.next, e: step.e }
                    }
                    After::Again => {}
                    After::End => return,
                }
            }
        }
    }
}

/// Sub-steps of the finer integration that [`finer_steps_resolve`] tries.
pub(crate) const FINER_SUBSTEPS: usize = 16;

/// Whether a smaller step would resolve the step from `at` to `tau_next` that moved a
/// coordinate by more than [`MAX_STEP_CHANGE`]: the same interval in [`FINER_SUBSTEPS`]
/// steps passes every step rule (finite, each within the bound) and every state it reaches
/// satisfies `keeps` (a method's own condition). A step too coarse for a fast but bounded
/// motion passes; rates that diverge within the interval (a singularity of the law's
/// Jacobian) do not.
pub(crate) fn finer_steps_resolve<T: Tracker>(
    core: &T,
    integrator: Integrator,
    at: &AtOf<T>,
    tau_next: f64,
    keeps: impl Fn(&T::Y) -> bool,
) -> bool {
    let h = (tau_next - at.tau) / FINER_SUBSTEPS as f64;
    let mut reached: Option<(T::Y, T::E)> = None;
    for i in 0..FINER_SUBSTEPS {
        let tau = at.tau + i as f64 * h;
        let next = if i + 1 == FINER_SUBSTEPS { tau_next } else { tau + h };
        let (y, e) = reached.as_ref().map_or((&at.y, &at.e), |(y, e)| (y, e));
        match core.advance(integrator, y, (tau, next), e, true) {
            Advance::Moved { next, e, .. } if keeps(&next) => reached = Some((next, e)),
            _ => return false,
        }
    }
    true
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
            Method::Nullspace(o) => nullspace::policy(o),
        }
    }

    /// The policy's stop at a tracking state `e` (global time `t`, path time `tau`; `det_start`
    /// the start's `det J_g`; `max_joint_rate` the limit, rad/s), if its rule fires.
    pub(super) fn state_stop<D: AsRef<[f64]>, F>(
        &self,
        e: &Eval<D, F>,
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
    pub(super) fn blowup_stop<D: AsRef<[f64]>, F>(&self, e: &Eval<D, F>, t: f64) -> Stop {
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

/// What the tracking loop ([`walk`]) asks of a robot's tracking law: one step from a state
/// with its rules ([`Advance`]). The types are the tracker's own: the state `Y` (planar
/// `(φ0, θ1, …, θn)`; spatial the joints and the base quaternion), its evaluation `E`, the
/// desired path's sample `Sample` the step's end was evaluated towards (planar the pose and
/// its velocity; spatial the pose and twist), a joint leaving its range `Exit`, and the
/// kinematics' refusal `Fault`. [`Core`] is the planar three-link pose task's unrolled fast
/// path, [`CoreN`] any number of links and either task, `spatial::tracking::SpatialTracker`
/// the spatial URDF chain.
pub(crate) trait Tracker {
    /// The state.
    type Y: Clone;
    /// The law's evaluation at a state.
    type E;
    /// A sample of the desired path.
    type Sample: Copy;
    /// A joint leaving its range in a step.
    type Exit: Copy;
    /// The kinematics' refusal of a stage.
    type Fault;
    /// One step from `y` (evaluated as `e`) at path time `taus.0` to `taus.1` with the
    /// tracker's rules, in order: the blow-up, then with `resolve` the step-size bound
    /// [`MAX_STEP_CHANGE`], then the joint ranges.
    fn advance(
        &self,
        integrator: Integrator,
        y: &Self::Y,
        taus: (f64, f64),
        e: &Self::E,
        resolve: bool,
    ) -> Advance<Self>;
}

/// The planar trackers: their evaluation is an [`Eval`] with the frame `F`, the desired
/// sample the pose and its velocity, and what the planar keepers (the discrete plan, the C¹
/// clock, the look-ahead screening) ask besides the step.
pub(super) trait Planar:
    Tracker<
        Y: AsRef<[f64]>,
        E = Eval<<Self as Tracker>::Y, <Self as Planar>::F>,
        Sample = (Pose, [f64; 3]),
        Exit = (usize, f64, JointRange),
        Fault = std::convert::Infallible,
    >
{
    /// The frame an evaluation keeps for the step's stages.
    type F: Clone;
    /// The law at state `y`, path time `tau`.
    fn eval(&self, y: &Self::Y, tau: f64) -> Self::E;
    /// The law at `y` towards the desired pose `xd` with velocity `vd`.
    fn eval_with(&self, y: &Self::Y, xd: Pose, vd: [f64; 3]) -> Self::E;
    /// [`Core::step`].
    fn step(
        &self,
        integrator: Integrator,
        y: &Self::Y,
        taus: (f64, f64),
        end: (Pose, [f64; 3]),
        k1: &Self::E,
    ) -> Option<Self::Y>;
    /// The state of a record.
    fn state_of(&self, r: &Record) -> Self::Y;
    /// The engine's state of a [`State`] (of the robot's length).
    fn state_of_state(&self, s: &State) -> Self::Y;
    /// The three-link fast path itself, which the reconfiguring methods and the C¹ clock
    /// need (`None` on the general path: validation refuses those there).
    fn three(&self) -> Option<&Core<'_>>;
}

impl Tracker for Core<'_> {
    type Y = [f64; 4];
    type E = Eval;
    type Sample = (Pose, [f64; 3]);
    type Exit = (usize, f64, JointRange);
    type Fault = std::convert::Infallible;
    #[inline(always)]
    fn advance(
        &self,
        integrator: Integrator,
        y: &[f64; 4],
        taus: (f64, f64),
        e: &Eval,
        resolve: bool,
    ) -> Advance<Self> {
        Core::advance(self, integrator, y, taus, e, resolve)
    }
}

impl Planar for Core<'_> {
    type F = Trig3;
    #[inline(always)]
    fn eval(&self, y: &[f64; 4], tau: f64) -> Eval {
        Core::eval(self, y, tau)
    }
    #[inline(always)]
    fn eval_with(&self, y: &[f64; 4], xd: Pose, vd: [f64; 3]) -> Eval {
        Core::eval_with(self, y, xd, vd)
    }
    #[inline(always)]
    fn step(
        &self,
        integrator: Integrator,
        y: &[f64; 4],
        taus: (f64, f64),
        end: (Pose, [f64; 3]),
        k1: &Eval,
    ) -> Option<[f64; 4]> {
        Core::step(self, integrator, y, taus, end, k1)
    }
    fn state_of(&self, r: &Record) -> [f64; 4] {
        [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]]
    }
    fn state_of_state(&self, s: &State) -> [f64; 4] {
        [s.base_attitude, s.joints[0], s.joints[1], s.joints[2]]
    }
    fn three(&self) -> Option<&Core<'_>> {
        Some(self)
    }
}

/// The law on a planar robot of any number of links `n` and either [`Task`], with the task
/// Jacobian `J` (m×n, [`Robot::task_jacobian`]) in place of the unrolled 3×3 `J_g`:
/// `θ̇ = J⁺ v` (RMRC with the minimum-norm right inverse `J⁺ = Jᵀ(JJᵀ)⁻¹`; `J⁻¹` when square),
/// the damped `θ̇ = Jᵀ(JJᵀ + diag λ²)⁻¹ v` (Eq. 39, the task's rows of the Eq. 40 damping), or
/// the gradient projection `θ̇ = J⁺ v + (I − J⁺J) k ∇_θκ`; `v = Ẋ_d + K (X_d − X_e)` in the
/// task coordinates, `φ̇0` from Eq. 10. κ is [`kappa_of`] (`√det(JJᵀ)` when redundant).
pub(super) struct CoreN<'a> {
    pub(super) robot: &'a Robot,
    pub(super) path: &'a DesiredPath,
    /// `K`, 1/s.
    pub(super) gain: f64,
    pub(super) law: Law,
    pub(super) task: Task,
}

/// An evaluation on the general path.
pub(super) type EvalN = Eval<Vec<f64>, ()>;

impl CoreN<'_> {
    /// The joint rates of the law for the task velocity `v` at the state `y = (φ0, θ)` with
    /// task Jacobian `j` and κ `kappa`, and the damping factors (`NaN` rates where the law has
    /// no solution: the step's blow-up rule then stops the plan).
    fn rates(
        &self,
        y: &[f64],
        j: &DMatrix<f64>,
        v: &DVector<f64>,
        kappa: f64,
    ) -> (DVector<f64>, [f64; 3]) {
        let n = j.ncols();
        let nan = || DVector::from_element(n, f64::NAN);
        match self.law {
            Law::Rmrc | Law::FixedBase { .. } => {
                (pseudo_inverse(j).map_or_else(|_| nan(), |p| p * v), [0.0; 3])
            }
            Law::Nullspace(o) => {
                let active = n > j.nrows() && o.active(kappa);
                let g = if active {
                    let state = State::new(y[0], y[1..].to_vec());
                    self.robot.task_kappa_gradient(&state, self.task).ok()
                } else {
                    None
                };
                let rates = match g {
                    Some(g) => gradient_projection(j, v, &g, o.gain).map(|(t, null)| t + null),
                    None => pseudo_inverse(j).map(|p| p * v),
                };
                (rates.unwrap_or_else(|_| nan()), [0.0; 3])
            }
            Law::Damped { threshold, max_damping } => {
                let full = dls::damping_factors(kappa, threshold, max_damping);
                let d: Vec<f64> = self.task.rows().iter().map(|&r| full[r]).collect();
                let mut a = j * j.transpose();
                for (i, di) in d.iter().enumerate() {
                    a[(i, i)] += di;
                }
                let rates = a.lu().solve(v).map_or_else(nan, |w| j.transpose() * w);
                (rates, full)
            }
        }
    }
}

impl Tracker for CoreN<'_> {
    type Y = Vec<f64>;
    type E = EvalN;
    type Sample = (Pose, [f64; 3]);
    type Exit = (usize, f64, JointRange);
    type Fault = std::convert::Infallible;
    fn advance(
        &self,
        integrator: Integrator,
        y: &Vec<f64>,
        (tau, tau_next): (f64, f64),
        e: &EvalN,
        resolve: bool,
    ) -> Advance<Self> {
        let (xd, vd) = self.path.sample(tau_next);
        let step = self.step(integrator, y, (tau, tau_next), (xd, vd), e);
        let step = step.map(|next| {
            let e = self.eval_with(&next, xd, vd);
            (next, e)
        });
        let step = step.filter(|(next, e)| next.iter().all(|v| v.is_finite()) && e.finite());
        let Some((next, e_next)) = step else { return Advance::Blowup };
        let change = next.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if resolve && change > MAX_STEP_CHANGE {
            return Advance::Unresolved { change };
        }
        let range_exit = self.robot.joint_range_exit(&next[1..]);
        Advance::Moved { next, e: e_next, desired: (xd, vd), range_exit }
    }
}

impl Planar for CoreN<'_> {
    type F = ();
    fn eval(&self, y: &Vec<f64>, tau: f64) -> EvalN {
        let (xd, vd) = self.path.sample(tau);
        self.eval_with(y, xd, vd)
    }
    /// The robot's quantities come from the vocabulary ([`FreeFloating`]): the pose, `J_g`
    /// (the task's rows of it), the pose error (the task's coordinates of it) and the base
    /// rate; κ is the vocabulary's definition ([`kappa_of`]) of the task Jacobian. A state
    /// the robot refuses (not finite) evaluates to rates that are not finite, which the
    /// step's blow-up rule stops at.
    fn eval_with(&self, y: &Vec<f64>, xd: Pose, vd: [f64; 3]) -> EvalN {
        let robot = self.robot;
        let (attitude, joints) = (y[0], &y[1..]);
        let (Ok(pose), Ok(jg)) =
            (robot.ee_pose(&attitude, joints), FreeFloating::jacobian(robot, &attitude, joints))
        else {
            return Eval {
                deriv: vec![f64::NAN; y.len()],
                pose: Pose { attitude: f64::NAN, x: f64::NAN, y: f64::NAN },
                det: f64::NAN,
                kappa: f64::NAN,
                damping: [0.0; 3],
                trig: (),
            };
        };
        let rows = self.task.rows();
        let j = DMatrix::from_fn(rows.len(), jg.ncols(), |r, c| jg[(rows[r], c)]);
        let error = robot.pose_error(&xd, &pose);
        let error = DVector::from_iterator(rows.len(), rows.iter().map(|&r| error[r]));
        let v = self.task.select(vd) + error * self.gain;
        let kappa = kappa_of(&j).value;
        let det = if j.is_square() { j.determinant() } else { kappa };
        let (rates, damping) = self.rates(y, &j, &v, kappa);
        let base_rate = robot
            .base_angular_velocity(&attitude, joints, rates.as_slice())
            .map_or(f64::NAN, |w| w[0]);
        let mut deriv = Vec::with_capacity(y.len());
        deriv.push(base_rate);
        deriv.extend(rates.iter());
        Eval { deriv, pose, det, kappa, damping, trig: () }
    }
    fn step(
        &self,
        integrator: Integrator,
        y: &Vec<f64>,
        (tau, tau_next): (f64, f64),
        end: (Pose, [f64; 3]),
        k1: &EvalN,
    ) -> Option<Vec<f64>> {
        let h = tau_next - tau;
        let add =
            |s: f64, d: &[f64]| -> Vec<f64> { y.iter().zip(d).map(|(a, b)| a + s * b).collect() };
        match integrator {
            Integrator::Euler => Some(add(h, &k1.deriv)),
            Integrator::Rk4 => {
                let (xm, vm) = self.path.sample(tau + 0.5 * h);
                let k2 = self.eval_with(&add(0.5 * h, &k1.deriv), xm, vm);
                let k3 = self.eval_with(&add(0.5 * h, &k2.deriv), xm, vm);
                let k4 = self.eval_with(&add(h, &k3.deriv), end.0, end.1);
                if !(k2.finite() && k3.finite() && k4.finite()) {
                    return None;
                }
                let d: Vec<f64> = (0..y.len())
                    .map(|i| k1.deriv[i] + 2.0 * k2.deriv[i] + 2.0 * k3.deriv[i] + k4.deriv[i])
                    .collect();
                Some(add(h / 6.0, &d))
            }
        }
    }
    fn state_of(&self, r: &Record) -> Vec<f64> {
        std::iter::once(r.base_attitude).chain(r.joints.iter().copied()).collect()
    }
    fn state_of_state(&self, s: &State) -> Vec<f64> {
        std::iter::once(s.base_attitude).chain(s.joints.iter().copied()).collect()
    }
    fn three(&self) -> Option<&Core<'_>> {
        None
    }
}

/// The record of a tracking state `y` (any number of joints) evaluated as `e`.
pub(super) fn record_of<D: AsRef<[f64]>, F>(
    t: f64,
    tau: f64,
    phase: Phase,
    y: &[f64],
    e: &Eval<D, F>,
    desired: Pose,
) -> Record {
    let d = e.deriv.as_ref();
    Record {
        t,
        tau,
        phase,
        base_attitude: y[0],
        joints: Joints::new(&y[1..]),
        rates: Joints::new(&d[1..]),
        base_rate: d[0],
        pose: e.pose,
        desired,
        error: [e.pose.attitude - desired.attitude, e.pose.x - desired.x, e.pose.y - desired.y],
        kappa: e.kappa,
        damping: e.damping,
    }
}
