//! The quasi-self-motion step of Sec. 5.3.2 (the step list at its end):
//! at a tracking state with `κ < κ0`, pause the path, find the max-κ configuration `q*` of the
//! current end-effector pose ([`crate::max_kappa::best_attitude`], ties broken by the smallest
//! amplitude, unwrapped towards the current state), move there with a Basis-Algorithm
//! reconfiguration ([`crate::reconfigure::plan_reconfiguration`], time-scaled to the joint-rate
//! limit), check that the end-effector came back to where it left the path, resume.
//!
//! When the max-κ configuration cannot be reached, or tracking could not go on from it within
//! the joint-rate limit, other configurations of the same pose are tried ([`reconfigure`]).
//!
//! With joint ranges ([`crate::model::Robot::joint_ranges`]) every target lies inside them
//! ([`crate::max_kappa::within_joint_ranges`]) and a sampled path that leaves a range is
//! rejected for the next target; a `joint_range` trigger (the next tracking step would leave a
//! range) runs the same step.

use super::engine::{Law, Policy, Reconfigures};
use super::{
    LookaheadOptions, Method, Phase, PlanOptions, QsmOptions, ReconfigReport, Record, Stop,
    TriggerAt,
};
use crate::error::Error;
use crate::kinematics::State;
use crate::max_kappa::{MaxKappaOptions, best_attitude, fiber_targets};
use crate::model::Robot;
use crate::reconfigure::{
    BoundedOptions, Excursion, ExcursionBound, ReconfigOptions, Reconfiguration,
    TIME_LAW_INTERVALS, Timing, Unmet, plan_bounded, plan_reconfiguration_timed,
};
use crate::timelaw::{Boundary, TimeLaw};

/// Largest accepted `|X_e(after) − X_e(before)|_∞` of a reconfiguration (rad and m). The
/// reconfiguration meets its base-attitude target to ~1e-12 rad; with lever arms of ~15 m that
/// is ~1e-11 m, so 1e-9 only fails on a real defect.
pub const LOOP_CLOSURE_TOLERANCE: f64 = 1e-9;

/// RMRC with a reconfiguration at `κ < κ0` (and, with `rate_trigger`, before a step that would
/// end above the joint-rate limit) to the max-κ configuration of the pose.
pub(super) fn policy(o: &QsmOptions) -> Policy {
    Policy {
        law: Law::Rmrc,
        state_rule: None,
        reconfigures: Some(Reconfigures {
            threshold: o.threshold,
            max_count: o.max_reconfigurations,
            rate_trigger: o.rate_trigger,
            anticipate: false,
            screened: false,
        }),
        resolve: true,
        clocked: false,
    }
}

/// The reconfiguration solver's options of a plan: the joint-rate limit, the method's time
/// scaling and (when given) its fixed basis size.
pub(super) fn reconfig_options(
    options: &PlanOptions,
    harmonics: Option<usize>,
    time_scaling: crate::reconfigure::TimeScaling,
) -> ReconfigOptions {
    let mut ro = ReconfigOptions {
        max_joint_rate: options.max_joint_rate,
        time_scaling,
        ..Default::default()
    };
    if let Some(h) = harmonics {
        // A user's basis size is kept as given.
        ro.harmonics = h;
        ro.grow_harmonics = false;
    }
    ro
}

/// The work a method's reconfigurations may spend on their least-time reshaping
/// ([`ReconfigOptions::min_time_work`], quadrature subintervals): lookahead's few
/// reconfigurations [`LOOKAHEAD_RESHAPE_WORK`], qsm's cost-aware targets
/// [`QSM_RESHAPE_WORK`] (a qsm plan may reconfigure many times, and a study runs thousands),
/// none for qsm's max-κ target, whose minimum-energy loops are the paper's.
pub(super) fn min_time_work(method: &Method) -> usize {
    match method {
        Method::Lookahead(_) => LOOKAHEAD_RESHAPE_WORK,
        Method::Qsm(QsmOptions { target: super::Target::MaxKappa, .. }) => 0,
        _ => QSM_RESHAPE_WORK,
    }
}

/// [`min_time_work`] of lookahead: an eighth of a reconfiguration's solver budget
/// ([`crate::reconfigure::WORK_BUDGET`], ≈ 0.15–0.3 s of one core; ≈ 1 s when a declared
/// acceleration limit's time law takes what the surrogate's descent leaves).
pub const LOOKAHEAD_RESHAPE_WORK: usize = crate::reconfigure::WORK_BUDGET / 8;
/// [`min_time_work`] of qsm's `nearest` and `lookahead` targets (≈ 20–40 ms of one core).
pub const QSM_RESHAPE_WORK: usize = crate::reconfigure::WORK_BUDGET / 128;

/// Runs one reconfiguration from the state of the last record (the trigger, global time `t`,
/// path time `tau`) to the max-κ configuration of its pose or a fallback of its fiber
/// ([`reach`]): relabels that record as the reconfiguration's first sample and appends
/// the others, the last one exactly at the reached state.
///
/// The targets from which tracking can go on (`resumes`: the next step within the joint-rate
/// limit) are tried first, each group in the paper's order (max κ, then the fallbacks nearest
/// first): a target with the largest `κ` can still need a joint rate above the limit at once
/// (`θ̇ = J_g⁻¹ v` is not bounded by `1/κ` alone), and reaching it only moves the stop.
pub(super) fn reconfigure(
    robot: &Robot,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    due: TriggerAt,
    resumes: &dyn Fn(&State) -> bool,
) -> Result<ReconfigReport, Stop> {
    let TriggerAt { t, tau, .. } = due;
    let (threshold, grid_step, harmonics, time_scaling) = match *method {
        Method::Qsm(QsmOptions { threshold, grid_step, harmonics, time_scaling, .. }) => {
            (threshold, grid_step, harmonics, time_scaling)
        }
        // lookahead's fallback when no screened target carries the path further.
        Method::Lookahead(LookaheadOptions { threshold, harmonics, time_scaling, .. }) => {
            (threshold, MaxKappaOptions::default().grid_step, harmonics, time_scaling)
        }
        _ => unreachable!("reconfigure is only called for qsm and lookahead"),
    };
    let at = *records.last().expect("the trigger record");
    let start = at.state();
    let before = at.pose;
    let mk = MaxKappaOptions { grid_step, ..MaxKappaOptions::default() };
    let solver = |cause: Error| Stop::Solver { t, tau, cause };
    let best = best_attitude(robot, &before, Some(&start), &mk).map_err(solver)?;
    if best.kappa <= threshold {
        return Err(Stop::NoEscape { t, tau, best_kappa: best.kappa, threshold });
    }
    let ro = ReconfigOptions {
        min_time_work: min_time_work(method),
        ..reconfig_options(options, harmonics, time_scaling)
    };
    // The max-κ configuration first (the paper's choice); when it cannot be reached, other
    // configurations of the same pose with κ well above κ0, nearest first.
    let min_kappa = threshold + TARGET_MARGIN * (best.kappa - threshold);
    // With joint ranges every target must lie inside them: the fiber's list is filtered
    // (it starts with the max-κ configuration when that one is inside).
    let targets: Vec<_> = if robot.has_joint_ranges() {
        let targets = fiber_targets(robot, &start, min_kappa, MAX_TARGETS, &mk).map_err(solver)?;
        if targets.is_empty() {
            return Err(Stop::NoTargetInRanges { t, tau, best_kappa: best.kappa, threshold });
        }
        targets
    } else {
        std::iter::once(best.clone())
            .chain(
                fiber_targets(robot, &start, min_kappa, MAX_TARGETS, &mk)
                    .map_err(solver)?
                    .into_iter()
                    .skip(1),
            )
            .collect()
    };
    let (mut order, held): (Vec<usize>, Vec<usize>) =
        (0..targets.len()).partition(|&i| resumes(&targets[i].state));
    order.extend(held);
    let tried: Vec<State> = order.iter().map(|&i| targets[i].state.clone()).collect();
    let mut report = reach(robot, options, &ro, records, due, &tried)?;
    // The rank names the target in the fiber's order (0 = max κ), not in the order tried.
    report.target_rank = order[report.target_rank];
    Ok(report)
}

/// Whether the joint ranges exclude the max-κ configuration of the end-effector pose of `at`
/// (so a stop there names the ranges, not the speed of the path, as the cause).
pub(super) fn ranges_exclude_the_best(robot: &Robot, at: &Record) -> bool {
    if !robot.has_joint_ranges() {
        return false;
    }
    let start = at.state();
    best_attitude(robot, &at.pose, Some(&start), &MaxKappaOptions::default())
        .is_ok_and(|best| robot.joint_range_exit(&best.state.joints).is_some())
}

/// Reconfigures from the state of the last record (the trigger, global time `t`, path time
/// `tau`) to the first of `targets` (configurations of the trigger's end-effector pose,
/// unwrapped towards it, in order of preference) that can be reached: relabels that record as
/// the reconfiguration's first sample and appends the others, the last one exactly at the
/// reached state. The report's `target_rank` is the index of the reached target.
pub(super) fn reach(
    robot: &Robot,
    options: &PlanOptions,
    ro: &ReconfigOptions,
    records: &mut Vec<Record>,
    due: TriggerAt,
    targets: &[State],
) -> Result<ReconfigReport, Stop> {
    let TriggerAt { t, tau, .. } = due;
    let ctx = Ctx { robot, options };
    let at = *records.last().expect("the trigger record");
    let solver = |cause: Error| Stop::Solver { t, tau, cause };
    let mut failure = None;
    // Whether some target failed for another reason than a path leaving a joint range.
    let mut solver_failed = false;
    let count = targets.len();
    // With an excursion bound: the smallest excursion any target reached, for the stop, and
    // the targets whose bounded search is settled (it does not depend on the work budget).
    let bound = bound(options);
    let mut unmet: Option<Unmet> = None;
    let mut settled = vec![false; count];
    // The excursion solves of all targets of this trigger share one budget.
    let mut solves_left = crate::reconfigure::excursion::MAX_PIECE_SOLVES;
    // Two passes: every target first with a small share of the work budget (a hard max-κ
    // target must not spend seconds before an easy fallback is tried), then each again with
    // the whole budget — so whatever one full attempt per target finds is still found.
    for budget in [ro.work_budget / QUICK_PASS_SHARE, ro.work_budget] {
        let ro = ReconfigOptions { work_budget: budget, ..*ro };
        // The stop is classified by the full-budget pass alone.
        solver_failed = false;
        for (i, target) in targets.iter().enumerate() {
            if settled[i] {
                continue;
            }
            match attempt(&ctx, records, due, &at, target, &ro, &mut solves_left) {
                Ok((pieces, duration, closure)) => {
                    let made = Made { pieces: &pieces, duration, closure, target_rank: i };
                    return Ok(report(records, due, &at, made));
                }
                Err(Attempt::Failed(e)) => {
                    solver_failed = true;
                    failure = Some(e);
                }
                Err(Attempt::OutOfRange(e)) => failure = Some(e),
                Err(Attempt::Unmet(u)) => {
                    settled[i] = u.cause.is_none();
                    let better = match (&u.smallest, unmet.as_ref().and_then(|x| x.smallest)) {
                        (Some(a), Some(b)) => a.ratio(&bound) < b.ratio(&bound),
                        (Some(_), None) => true,
                        _ => unmet.is_none(),
                    };
                    if better {
                        unmet = Some(u);
                    }
                }
                Err(Attempt::Stop(stop)) => return Err(stop),
            }
        }
    }
    if let Some(u) = unmet {
        // Some target could be reached, only not within the bound: a limit, not a defect.
        return Err(Stop::Excursion {
            t,
            tau,
            bound_m: bound.position,
            bound_rad: bound.attitude,
            smallest: u.smallest,
        });
    }
    let cause = failure.expect("at least one target was tried");
    if solver_failed {
        Err(solver(cause))
    } else {
        // Every path was planned and closed its loop, but left a joint range: a limit of
        // this robot at this pose, not a solver defect.
        Err(Stop::JointRangePath { t, tau, targets: count, cause })
    }
}

/// The excursion bound of a plan's limits.
fn bound(options: &PlanOptions) -> ExcursionBound {
    ExcursionBound { position: options.limits.excursion_m, attitude: options.limits.excursion_rad }
}

/// Share of the gap `κ* − κ0` a fallback target must keep above `κ0` (so tracking does not
/// re-trigger at once).
const TARGET_MARGIN: f64 = 0.5;
/// Most targets tried per trigger (the max-κ one included).
const MAX_TARGETS: usize = 6;
/// The quick first pass over the targets gets `1/QUICK_PASS_SHARE` of the work budget
/// (≈ 0.1–0.2 s; the paper's reconfigurations need < 1 % of it).
const QUICK_PASS_SHARE: usize = 8;

/// Why an [`attempt`] failed: the solver, a path leaving a joint range or the excursion bound
/// (another target may do), or a stop of the plan.
enum Attempt {
    Failed(Error),
    OutOfRange(Error),
    Unmet(Unmet),
    Stop(Stop),
}

impl From<Error> for Attempt {
    fn from(e: Error) -> Attempt {
        Attempt::Failed(e)
    }
}

/// Plans, samples and appends one reconfiguration from the trigger record `at` (the last of
/// `records`) to `target`; checks the loop closure on the sampled path. Returns the pieces of
/// the path, the duration and the closure. On failure `records` is as it was.
///
/// With an acceleration or torque limit ([`super::Limits::smooth`]) each piece is traversed
/// rest to rest by the time-optimal law under every declared limit ([`time_law`]); with only a
/// base-rate limit by the fastest law under the rate and base-rate limits; otherwise by the
/// path's own time scaling (the paper's settings).
///
/// With an excursion bound ([`super::Limits::excursion_m`], [`super::Limits::excursion_rad`])
/// the path is [`plan_bounded`]'s: one loop or a chain of loops through configurations of the
/// same pose, each certified within the bound along its whole geometric path (so under any
/// time law); the recorded poses are checked against the bound once more.
fn attempt(
    ctx: &Ctx,
    records: &mut Vec<Record>,
    due: TriggerAt,
    at: &Record,
    target: &State,
    ro: &ReconfigOptions,
    solves_left: &mut usize,
) -> Result<(Vec<Reconfiguration>, f64, f64), Attempt> {
    let Ctx { robot, options } = *ctx;
    let TriggerAt { t, tau, .. } = due;
    let start = at.state();
    let before = at.pose;
    let bound = bound(options);
    let (pieces, laws) = if bound.is_bounded() {
        let bo = BoundedOptions { max_solves: *solves_left, ..BoundedOptions::new(bound) };
        let timing = |rec: &Reconfiguration| {
            Ok(time_law(robot, options, rec)?.map_or(rec.duration(), |l| l.duration()))
        };
        match plan_bounded(robot, &start, target, ro, &bo, &timing) {
            Ok(chain) => {
                *solves_left = solves_left.saturating_sub(chain.solves);
                let mut laws = Vec::with_capacity(chain.pieces.len());
                for rec in &chain.pieces {
                    laws.push(time_law(robot, options, rec)?);
                }
                (chain.pieces, laws)
            }
            Err(u) => {
                *solves_left = solves_left.saturating_sub(u.solves);
                return Err(match (&u.cause, u.smallest) {
                    // No path could be planned at all: a solver failure like the unbounded one.
                    (Some(e), None) => Attempt::Failed(e.clone()),
                    _ => Attempt::Unmet(u),
                });
            }
        }
    } else {
        let rec = planned(robot, options, ro, &start, target)?;
        let law = time_law(robot, options, &rec)?;
        (vec![rec], vec![law])
    };
    let duration: f64 = pieces
        .iter()
        .zip(&laws)
        .map(|(rec, law)| law.as_ref().map_or(rec.duration(), TimeLaw::duration))
        .sum();
    // The record budget, checked before sampling (a slow joint-rate limit makes long
    // reconfigurations); NaN counts as over the budget.
    let count = duration / options.step;
    if (count + records.len() as f64).partial_cmp(&(super::MAX_RECORDS as f64))
        != Some(std::cmp::Ordering::Less)
    {
        return Err(Attempt::Stop(Stop::RecordBudget {
            t,
            duration,
            records: records.len(),
            budget: super::MAX_RECORDS,
        }));
    }
    let desired = at.desired;
    let first = records.len() - 1;
    let restore = |records: &mut Vec<Record>| {
        records.truncate(first + 1);
        records[first] = *at;
    };
    let closure_of = |pose: &crate::kinematics::Pose| {
        [pose.attitude - before.attitude, pose.x - before.x, pose.y - before.y]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    // Start time of the current piece, since the trigger.
    let mut offset = 0.0;
    let mut closure = 0.0f64;
    for (rec, law) in pieces.iter().zip(&laws) {
        let samples = match law {
            Some(law) => rec.sample_law(robot, law, options.step),
            None => rec.sample(robot, options.step),
        };
        for (i, s) in samples.iter().enumerate() {
            let rates = [s.joint_rates[0], s.joint_rates[1], s.joint_rates[2]];
            if i == 0 {
                // Sample 0 is the trigger state itself (or the previous piece's end): it now
                // starts this piece, and the motion leaving it is this piece's.
                let r = records.last_mut().expect("the trigger record");
                r.phase = Phase::Reconfigure;
                r.rates = rates.into();
                r.base_rate = robot.base_rate(&s.state, &s.joint_rates);
                continue;
            }
            let pose = robot.vm_pose(&s.state);
            let j = &s.state.joints;
            if let Some((joint, angle, _)) = robot.joint_range_exit(j) {
                // A path that leaves a joint range is no reconfiguration: try the next target.
                restore(records);
                return Err(Attempt::OutOfRange(Error::LeavesJointRange {
                    joint,
                    angle,
                    t: offset + s.t,
                }));
            }
            let kappa = match robot.kappa(&s.state) {
                Ok(k) => k,
                Err(e) => {
                    restore(records);
                    return Err(e.into());
                }
            };
            records.push(Record {
                t: t + offset + s.t,
                tau,
                phase: Phase::Reconfigure,
                base_attitude: s.state.base_attitude,
                joints: [j[0], j[1], j[2]].into(),
                rates: rates.into(),
                base_rate: robot.base_rate(&s.state, &s.joint_rates),
                pose,
                desired,
                error: [pose.attitude - desired.attitude, pose.x - desired.x, pose.y - desired.y],
                kappa,
                damping: [0.0; 3],
            });
        }
        offset += samples.last().map_or(0.0, |s| s.t);
        // Every piece ends on the trigger pose: its closure counts like the loop's.
        let end = records.last().expect("at least the trigger");
        let c = closure_of(&end.pose);
        // NaN-propagating maximum: a NaN closure must fail below.
        closure = if c.is_nan() || closure.is_nan() { f64::NAN } else { closure.max(c) };
    }
    if closure.is_nan() || closure > LOOP_CLOSURE_TOLERANCE {
        restore(records);
        return Err(Attempt::Failed(Error::NoConvergence {
            what: format!(
                "the end-effector loop does not close: the pose moved by {closure:e} (tolerance \
                 {LOOP_CLOSURE_TOLERANCE:e})"
            ),
        }));
    }
    if bound.is_bounded() {
        // The bound holds on the recorded samples themselves, not only inside the planner.
        let reached = Excursion::of_poses(&before, records[first..].iter().map(|r| &r.pose));
        if !reached.within(&bound) {
            restore(records);
            return Err(Attempt::Unmet(Unmet { smallest: Some(reached), cause: None, solves: 0 }));
        }
    }
    Ok((pieces, duration, closure))
}

/// The duration of a reconfiguration from `start` to `target` under the plan's limits (the
/// solved path on its time law, as [`attempt`] would run it), without sampling it: the cost of
/// a candidate target.
pub(super) fn duration(
    robot: &Robot,
    options: &PlanOptions,
    ro: &ReconfigOptions,
    start: &State,
    target: &State,
) -> Result<f64, Error> {
    let rec = planned(robot, options, ro, start, target)?;
    let law = time_law(robot, options, &rec)?;
    Ok(law.as_ref().map_or(rec.duration(), TimeLaw::duration))
}

/// The Basis-Algorithm reconfiguration from `start` to `target`; its least-time reshaping
/// (when `ro.min_time_work > 0`) is judged on the plan's time law ([`time_law`]) when the plan
/// declares a limit beyond the joint rate.
fn planned(
    robot: &Robot,
    options: &PlanOptions,
    ro: &ReconfigOptions,
    start: &State,
    target: &State,
) -> Result<Reconfiguration, Error> {
    let timed = |rec: &Reconfiguration, intervals: usize| {
        time_law_on(robot, options, rec, intervals).ok()?
    };
    let limits = &options.limits;
    let timing =
        limits.clocked().then_some(Timing { joint_accel: limits.joint_accel, law: &timed });
    plan_reconfiguration_timed(robot, start, target, ro, timing)
}

/// The phase-plane time law of a reconfiguration under the plan's declared limits, if any
/// limit beyond the joint rate is declared: rest to rest with an acceleration or torque limit
/// (C¹ motion), free ends with only a base-rate limit.
pub(super) fn time_law(
    robot: &Robot,
    options: &PlanOptions,
    rec: &Reconfiguration,
) -> Result<Option<TimeLaw>, Error> {
    time_law_on(robot, options, rec, TIME_LAW_INTERVALS)
}

/// [`time_law`] on `intervals` uniform intervals of `s`.
fn time_law_on(
    robot: &Robot,
    options: &PlanOptions,
    rec: &Reconfiguration,
    intervals: usize,
) -> Result<Option<TimeLaw>, Error> {
    let limits = &options.limits;
    if !limits.clocked() {
        return Ok(None);
    }
    let ends = if limits.smooth() { Boundary::Rest } else { Boundary::Free };
    let bounds = limits.time_law_bounds(options.max_joint_rate);
    rec.time_optimal(robot, &bounds, intervals, ends, ends).map(Some)
}

/// The robot and the plan's options a reconfiguration is made for.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    robot: &'a Robot,
    options: &'a PlanOptions,
}

/// A reconfiguration [`attempt`] made: its pieces, duration (s), loop closure and the index of
/// the reached target.
struct Made<'a> {
    pieces: &'a [Reconfiguration],
    duration: f64,
    closure: f64,
    target_rank: usize,
}

/// The report of a reconfiguration [`attempt`] appended to `records` from the trigger record
/// `at`.
fn report(records: &[Record], due: TriggerAt, at: &Record, made: Made) -> ReconfigReport {
    let TriggerAt { t, tau, trigger } = due;
    let Made { pieces, duration, closure, target_rank } = made;
    let end = *records.last().expect("at least the trigger");
    let first = records.len() - 1 - records.iter().rev().take_while(|r| r.t > t).count();
    let max_rate = records[first..]
        .iter()
        .flat_map(|r| r.rates.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max);
    let start = at.state();
    let end_state = end.state();
    // `max_i |θ_i(end) − θ_i(trigger)|` (for one piece its own amplitude, exactly).
    let max_amplitude =
        start.joints.iter().zip(&end_state.joints).fold(0.0f64, |m, (a, b)| m.max((b - a).abs()));
    ReconfigReport {
        t_start: t,
        t_end: t + duration,
        duration,
        tau,
        trigger,
        max_amplitude,
        kappa_before: at.kappa,
        kappa_after: end.kappa,
        loop_closure_error: closure,
        max_joint_rate: max_rate,
        start,
        end: end_state,
        harmonics: pieces.iter().map(Reconfiguration::harmonics).max().unwrap_or(0),
        target_rank,
        pieces: pieces.len(),
    }
}
