//! C¹ plans: tracking on a slowed path clock, rest-to-rest pauses ([`super::Limits::smooth`]).
//!
//! With exact tracking the joint motion along the desired path is a function of path time `τ`
//! alone, `y(τ) = (φ0, θ)(τ)`, whatever the clock: the tracking law is integrated in `τ` with
//! the clock at 1 exactly as in [`super::plan`] (RK4/Euler at `step`, closed loop), which gives
//! the *geometric* tracking path on the grid `τ_k` with its slopes `y'(τ_k)` (the rates at
//! clock 1). A segment of it — from the start or a resume to the end or a pause — is then
//! traversed by the time-optimal law `τ(t)` ([`crate::timelaw`]; the segment's clock problem,
//! Hermite interpolant and sampling are `timelaw::segment`'s, shared with the spatial plan)
//! under the declared limits with
//! the ceiling `τ̇ ≤ 1` (never ahead of the desired path): where tracking at full speed would
//! exceed the rate, acceleration, torque or base-rate limit the clock slows down instead.
//!
//! - Between grid points `y(τ)` is the cubic Hermite interpolant of the samples and slopes
//!   (error `h⁴/384 · max|y''''|`, far below the tracking error), so the records at uniform
//!   global time `t = k·step` have `θ̇ = θ'(τ) τ̇` and track the desired path as exactly as the
//!   grid does. On one interval the interpolant is a cubic `P`, so the acceleration
//!   `g = P' u + P'' x` is a quadratic in `τ` with `g'' = 5 P''' u`: the acceleration limit
//!   holds between grid points with the allowance `5 h²/8 |P'''| |u|`, and the rate limit with
//!   the exact maximum of the quadratic `|P'|`.
//! - A segment starts at rest (the plan's start, unless its rates are zero there, and every
//!   resume) and ends at rest (every pause and stop, and the plan's end unless its rates are
//!   zero there), so the joint rates are continuous everywhere.
//! - The QSM trigger is anticipated: a segment ends at the last grid sample with `κ ≥ κ0` (the
//!   first sample below is never tracked), so the robot comes to rest with `κ ≥ κ0` and every
//!   tracking record has `κ ≥ κ0`. The joint-rate trigger is not needed (the clock keeps the
//!   rate limit).
//! - The joint ranges are kept as on the discrete plan: a step that would leave one ends the
//!   segment at rest, where a reconfiguring method reconfigures and the others stop.
//!
//! The tracking loop is the engine's ([`super::engine::walk`]); this file is its keeper for
//! the C¹ clock (the segment and its timing).
//!
//! `Record::tau` is the slowed clock; the plan's added time is `t − τ` at the end.

use super::engine::{
    self, After, At, Core, Eval, Failed, Flow, Grid, Keeper, Policy, Step, Walk, step_count,
};
use super::{
    MAX_STEP_CHANGE, Method, Phase, Plan, PlanOptions, Record, Stop, Trigger, TriggerAt, dls,
    reconfigure_at,
};
use crate::error::Error;
use crate::model::Robot;
use crate::timelaw::segment::{self, Clocked, CoordLimit, Samples};
use crate::timelaw::{Boundary, POINTWISE_MARGIN, sampled_bound};

/// One grid sample of the geometric tracking path.
#[derive(Clone, Copy)]
struct Sample {
    tau: f64,
    y: [f64; 4],
    e: Eval,
}

/// A segment's samples: coordinates `(φ0, θ1, θ2, θ3)`.
struct Seg<'a>(&'a [Sample]);

impl Samples for Seg<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn coords(&self) -> usize {
        4
    }
    fn tau(&self, k: usize) -> f64 {
        self.0[k].tau
    }
    fn value(&self, k: usize, c: usize) -> f64 {
        self.0[k].y[c]
    }
    fn slope(&self, k: usize, c: usize) -> f64 {
        self.0[k].e.deriv[c]
    }
}

fn at_rest(e: &Eval) -> bool {
    e.deriv[1..].iter().all(|v| *v == 0.0)
}

/// The C¹ plan: the engine's tracking loop with the same law, grid, step and policy as
/// [`super::plan`], keeping segments to be timed; the plan's records are rebuilt (`records` holds the initial record on entry, or the
/// records of a preparatory reconfiguration of `lookahead`, which the tracking then resumes
/// from at rest).
///
/// Also the loop of [`Method::Timescale`] without acceleration or torque limits: the clock then
/// keeps only the rate limits (and `τ̇ ≤ 1`), and the plan's ends are free (no rest).
pub(super) struct Run<'a> {
    pub(super) core: &'a Core<'a>,
    pub(super) policy: &'a Policy,
    pub(super) method: &'a Method,
    pub(super) options: &'a PlanOptions,
}

impl Run<'_> {
    /// Tracks from the last of `records` (evaluated as `e`) into `plan` and `records`.
    pub(super) fn run(&self, e: Eval, plan: &mut Plan, records: &mut Vec<Record>) {
        let Run { core, options, .. } = *self;
        let path = core.path;
        let duration = path.duration();
        let grid = Grid {
            tau0: 0.0,
            step: options.step,
            n: step_count(duration, options.step),
            end: duration,
        };
        let first = *records.last().expect("the initial record");
        // After a preparatory reconfiguration its records stay and tracking resumes from them.
        let prepared = records.len() > 1;
        if !prepared {
            records.clear();
        }
        let y0 = [first.base_attitude, first.joints[0], first.joints[1], first.joints[2]];
        // Rate steps are allowed at the ends unless the motion is C¹ (timescale without
        // acceleration or torque limits).
        let free_ends = !options.limits.smooth();
        // The start is at rest unless the rates are zero there anyway (or free).
        let start = if prepared {
            Boundary::Rest
        } else if at_rest(&e) || free_ends {
            Boundary::Free
        } else {
            Boundary::Rest
        };
        let mut clock = Clock {
            run: self,
            det_start: e.det,
            free_ends,
            seg: vec![Sample { tau: 0.0, y: y0, e }],
            start,
            plan,
            records,
            stop: None,
        };
        let walk = Walk {
            grid,
            integrator: options.integrator,
            resolve: self.policy.resolve,
            // (The planner reports a path that leaves the workspace before tracking.)
            workspace_end: None,
        };
        engine::walk(core, &walk, At { k: 0, tau: 0.0, y: y0, e }, &mut clock);
        let stop = clock.stop;
        if records.is_empty() {
            // Not even the first segment could be timed: the plan keeps its initial record.
            records.push(first);
        }
        plan.stop = stop;
    }
}

/// The C¹ clock's keeper: the current tracking segment (grid samples of the geometric path
/// from its start or resume), timed into records at every pause and at the end.
struct Clock<'r, 'a> {
    run: &'r Run<'a>,
    det_start: f64,
    free_ends: bool,
    /// The segment; its last sample is the walk's point.
    seg: Vec<Sample>,
    start: Boundary,
    plan: &'r mut Plan,
    records: &'r mut Vec<Record>,
    stop: Option<Stop>,
}

impl Clock<'_, '_> {
    /// Times the segment up to its end boundary `end`.
    fn flush(&mut self, end: Boundary) -> Result<(), Stop> {
        traverse(self.run.core, self.run.options, &self.seg, (self.start, end), self.records)
    }

    /// Comes to rest at the segment's last sample: one interval from rest to rest has no
    /// admissible law on its grid (zero speed at both knots), so such a segment ends at its
    /// first sample instead.
    fn end_rest(&mut self) -> Result<(), Stop> {
        let one_step = self.seg.len() == 2 && self.start == Boundary::Rest;
        let seg = if one_step { &self.seg[..1] } else { &self.seg[..] };
        traverse(self.run.core, self.run.options, seg, (self.start, Boundary::Rest), self.records)
    }

    fn last_t(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.t)
    }

    /// Comes to rest and ends the walk with `stop` dated at the segment's last record (or the
    /// timing's own stop).
    fn rest_and_stop(&mut self, stop: impl FnOnce(f64) -> Stop) -> After {
        let r = self.end_rest().err();
        self.stop = r.or_else(|| Some(stop(self.last_t())));
        After::End
    }

    /// Comes to rest at the current sample and reconfigures (`trigger`; `kappa` the κ the cap's
    /// stop reports); the walk resumes at rest from the reconfiguration's end.
    fn pause(&mut self, at: &mut At<[f64; 4], Eval>, trigger: Trigger, kappa: f64) -> After {
        let Run { core, policy, method, options } = *self.run;
        if let Err(s) = self.end_rest() {
            self.stop = Some(s);
            return After::End;
        }
        // At the last record (the segment's end, or its start when it could not move).
        let rest = *self.records.last().expect("the segment's records");
        let count = self.plan.reconfigurations.len();
        let kappa = if trigger == Trigger::Kappa { kappa } else { rest.kappa };
        if let Some(stop) = policy.reconfiguration_limit(count, rest.t, kappa) {
            self.stop = Some(stop);
            return After::End;
        }
        if rest.tau < at.tau {
            // The segment could not move: the trigger is at its first sample.
            at.k -= 1;
        }
        let report = match reconfigure_at(
            core,
            method,
            options,
            self.records,
            TriggerAt { t: rest.t, tau: rest.tau, trigger },
            // (On a slowed clock the joint-rate limit never stops tracking.)
            &|_| true,
        ) {
            Ok(report) => report,
            Err(s) => {
                self.stop = Some(s);
                return After::End;
            }
        };
        self.plan.reconfigurations.push(report);
        let last = self.records.last().expect("reconfiguration records");
        let y = [last.base_attitude, last.joints[0], last.joints[1], last.joints[2]];
        let e = core.eval(&y, rest.tau);
        (at.tau, at.y, at.e) = (rest.tau, y, e);
        self.seg = vec![Sample { tau: rest.tau, y, e }];
        self.start = Boundary::Rest;
        After::Again
    }
}

impl Keeper<Core<'_>> for Clock<'_, '_> {
    fn point(&mut self, at: &mut At<[f64; 4], Eval>) -> Flow {
        let (policy, rate) = (self.run.policy, self.run.options.max_joint_rate);
        let e = at.e;
        // The state rule is dated at the end of the segment's records (it is timed first).
        if policy.state_stop(&e, self.det_start, (0.0, at.tau), rate).is_some() {
            self.stop = match self.flush(Boundary::Rest) {
                Err(s) => Some(s),
                Ok(()) => policy.state_stop(&e, self.det_start, (self.last_t(), at.tau), rate),
            };
            return Flow::End;
        }
        if !e.finite() {
            let r = self.flush(Boundary::Rest).err();
            self.stop = r.or(Some(Stop::Diverged { t: self.last_t(), max_rate: e.max_rate() }));
            return Flow::End;
        }
        Flow::Go
    }

    fn end(&mut self, at: &At<[f64; 4], Eval>) {
        let free = at_rest(&at.e) || self.free_ends;
        let end = if free { Boundary::Free } else { Boundary::Rest };
        self.stop = self.flush(end).err();
    }

    fn workspace(&mut self, _: &At<[f64; 4], Eval>, tau: f64) {
        let pose = self.run.core.path.pose(tau);
        self.rest_and_stop(|_| Stop::Workspace { tau, pose });
    }

    fn failed(&mut self, at: &At<[f64; 4], Eval>, tau_next: f64, why: Failed) {
        let policy = self.run.policy;
        let (core, integrator) = (self.run.core, self.run.options.integrator);
        let smaller_step_helps =
            super::finer_steps_resolve(core, integrator, self.run.method, at, tau_next);
        let e = at.e;
        self.rest_and_stop(|t| match why {
            Failed::Blowup => policy.blowup_stop(&e, t),
            Failed::Unresolved { change } => Stop::Unresolved {
                t,
                tau_next,
                change,
                max_change: MAX_STEP_CHANGE,
                smaller_step_helps,
            },
            Failed::Fault(never) => match never {},
        });
    }

    fn moved(&mut self, at: &mut At<[f64; 4], Eval>, step: &Step<Core<'_>>) -> After {
        let policy = self.run.policy;
        if let Some((joint, angle, range)) = step.range_exit {
            // The step would leave a joint range: a reconfiguring method comes to rest here
            // and reconfigures (unless it just did, at this very sample), the others stop.
            let just_reconfigured = self.seg.len() == 1
                && self.records.last().map(|r| r.phase) == Some(Phase::Reconfigure);
            if policy.reconfigures.is_none() || just_reconfigured {
                let (min, max) = (range.min, range.max);
                let tau = at.tau;
                return self.rest_and_stop(|t| Stop::JointRange { t, tau, joint, angle, min, max });
            }
            return self.pause(at, Trigger::JointRange, step.e.kappa);
        }
        if let Some(r) = policy.reconfigures
            && step.e.kappa < r.threshold
        {
            // Anticipated trigger: come to rest at the current sample (κ ≥ κ0) and
            // reconfigure.
            return self.pause(at, Trigger::Kappa, step.e.kappa);
        }
        self.seg.push(Sample { tau: step.tau_next, y: step.next, e: step.e });
        After::Accept
    }
}

/// Times the tracking segment `seg` (grid samples of the geometric path) by the time-optimal
/// law under the plan's limits and appends its records at `t_0 + j·step` and at its end, `t_0`
/// being the last record's time (or 0 for the plan's first segment, whose first sample is then
/// recorded too; otherwise that sample is the last record already).
fn traverse(
    core: &Core,
    options: &PlanOptions,
    seg: &[Sample],
    (start, end): (Boundary, Boundary),
    records: &mut Vec<Record>,
) -> Result<(), Stop> {
    let robot = core.robot;
    let t0 = records.last().map_or(0.0, |r| r.t);
    let include_first = records.is_empty();
    let first = &seg[0];
    if seg.len() == 1 {
        if include_first {
            let speed = if start == Boundary::Free { 1.0 } else { 0.0 };
            let at = ClockedState { tau: first.tau, y: &first.y, slope: first.e.deriv, speed };
            records.push(track_record(core, t0, at));
        }
        return Ok(());
    }
    let infeasible = |cause: Error| Stop::TimeLaw { t: t0, tau: first.tau, cause };
    let law = time_law(robot, options, seg, start, end).map_err(infeasible)?;
    Stop::check_records(t0, law.duration(), options.step, records.len())?;
    segment::visit_clocked(&Seg(seg), &law, options.step, include_first, |at: Clocked| {
        let y = [at.y[0], at.y[1], at.y[2], at.y[3]];
        let slope = [at.slope[0], at.slope[1], at.slope[2], at.slope[3]];
        let state = ClockedState { tau: at.tau, y: &y, slope, speed: at.speed };
        records.push(track_record(core, t0 + at.t, state));
    });
    Ok(())
}

/// A state on the clocked geometric path: path time `tau`, state `y`, its slope `y'(τ)` and
/// the clock rate `τ̇`.
struct ClockedState<'a> {
    tau: f64,
    y: &'a [f64; 4],
    slope: [f64; 4],
    speed: f64,
}

/// The tracking record at global time `t` of a clocked state, with rates `θ'(τ) τ̇`.
fn track_record(core: &Core, t: f64, at: ClockedState) -> Record {
    let ClockedState { tau, y, slope, speed } = at;
    let kin = core.robot.kin3(y);
    let rates = [slope[1] * speed, slope[2] * speed, slope[3] * speed];
    let kappa = dls::det3(&kin.j).abs();
    let desired = core.path.pose(tau);
    let pose = kin.pose;
    Record {
        t,
        tau,
        phase: Phase::Track,
        base_attitude: y[0],
        joints: [y[1], y[2], y[3]].into(),
        rates: rates.into(),
        base_rate: kin.base_rate(&rates),
        pose,
        desired,
        error: [pose.attitude - desired.attitude, pose.x - desired.x, pose.y - desired.y],
        kappa,
        damping: core.damping_at(kappa),
    }
}

/// The time-optimal clock `τ(t)` of a tracking segment (ceiling `τ̇ ≤ 1`). Per interval and
/// joint, on the Hermite cubic `P` of the interval (see the module docs): the rate limit with
/// `max|P'|`, the acceleration limit at both ends with the allowance `5h²/8 |P'''| |u|`, the
/// torque limit (less [`POINTWISE_MARGIN`]) at both ends and the midpoint with `A = H* P'`,
/// `B = H* P'' + c*(θ, P')`, the base-rate limit (less the margin) with the parabola bound of
/// the momentum-constraint base rate `φ0' = F(θ)·θ'` at the ends and the midpoint.
fn time_law(
    robot: &Robot,
    options: &PlanOptions,
    seg: &[Sample],
    start: Boundary,
    end: Boundary,
) -> Result<crate::timelaw::TimeLaw, Error> {
    let limits = &options.limits;
    let seg = Seg(seg);
    let joints = [1, 2, 3].map(|coord| CoordLimit {
        coord,
        rate: options.max_joint_rate,
        accel: limits.joint_accel,
    });
    let mut problem = segment::clock_problem(&seg, &joints)?;
    let torque = limits.joint_torque.map(|t| t.map(Some));
    let base = limits.base_rate.map(|v| v * (1.0 - POINTWISE_MARGIN));
    for i in 0..seg.len() - 1 {
        let h = seg.tau(i + 1) - seg.tau(i);
        let p = [0, 1, 2, 3].map(|c| segment::cubic(&seg, i, c));
        let joints = |s: f64| [p[1].value(s), p[2].value(s), p[3].value(s)];
        let slopes = |s: f64| [p[1].slope(s), p[2].slope(s), p[3].slope(s)];
        // One-sided curvatures: P'' of this interval at its ends and midpoint.
        let curv = |s: f64| [p[1].curvature(s), p[2].curvature(s), p[3].curvature(s)];
        let pts = [0.0, 0.5 * h, h];
        if let Some(limits) = &torque {
            for (frac, s) in [0.0, 0.5, 1.0].into_iter().zip(pts) {
                let (q, d, dd) = (joints(s), slopes(s), curv(s));
                let a = robot.torques_at(&q, &[0.0; 3], &d);
                let b = robot.torques_at(&q, &d, &dd);
                problem.torques_at(i, frac, &a, &b, limits);
            }
        }
        if let Some(limit) = base {
            let f = pts.map(|s| robot.attitude_slope(&joints(s), &slopes(s)));
            problem.first_order(i, sampled_bound(f[0], f[1], f[2]), limit);
        }
    }
    problem.solve(start, end)
}
