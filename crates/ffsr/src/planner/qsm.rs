//! The quasi-self-motion step of Sec. 5.3.2 (the step list at its end):
//! at a tracking state with `κ < κ0`, pause the path, find the max-κ configuration `q*` of the
//! current end-effector pose ([`crate::max_kappa::best_attitude`], ties broken by the smallest
//! amplitude, unwrapped towards the current state), move there with a Basis-Algorithm
//! reconfiguration ([`crate::reconfigure::plan_reconfiguration`], time-scaled to the joint-rate
//! limit), check that the end-effector came back to where it left the path, resume.

use super::{Method, Phase, PlanOptions, ReconfigReport, Record, Stop, Trigger};
use crate::error::Error;
use crate::kinematics::State;
use crate::max_kappa::{MaxKappaOptions, best_attitude, fiber_targets};
use crate::model::Robot;
use crate::reconfigure::{
    BoundedOptions, Excursion, ExcursionBound, ReconfigOptions, Reconfiguration, Unmet, plan_bounded,
    plan_reconfiguration,
};

/// Largest accepted `|X_e(after) − X_e(before)|_∞` of a reconfiguration (rad and m). The
/// reconfiguration meets its base-attitude target to ~1e-12 rad; with lever arms of ~15 m that
/// is ~1e-11 m, so 1e-9 only fails on a real defect.
pub const LOOP_CLOSURE_TOLERANCE: f64 = 1e-9;

pub(super) fn max_count(method: &Method) -> usize {
    match method {
        Method::Qsm { max_reconfigurations, .. } => *max_reconfigurations,
        _ => 0,
    }
}

#[allow(clippy::too_many_arguments)]
/// Runs one reconfiguration from the state of the last record (the trigger, global time `t`,
/// path time `tau`): relabels that record as the reconfiguration's first sample and appends
/// the others, the last one exactly at the reached state.
pub(super) fn reconfigure(
    robot: &Robot,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    t: f64,
    tau: f64,
    trigger: Trigger,
) -> Result<ReconfigReport, Stop> {
    let Method::Qsm { threshold, grid_step, harmonics, time_scaling, .. } = *method else {
        unreachable!("reconfigure is only called for qsm");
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
    // The max-κ configuration first (the paper's choice); when it cannot be reached, other
    // configurations of the same pose with κ well above κ0, nearest first.
    let min_kappa = threshold + TARGET_MARGIN * (best.kappa - threshold);
    let mut failure = None;
    // With an excursion bound: the smallest excursion any target reached, for the stop.
    let mut unmet: Option<Unmet> = None;
    // The excursion solves of all targets of this trigger share one budget.
    let mut solves_left = crate::reconfigure::excursion::MAX_PIECE_SOLVES;
    for (i, target) in std::iter::once(best.clone())
        .chain(
            fiber_targets(robot, &start, min_kappa, MAX_TARGETS, &mk)
                .map_err(solver)?
                .into_iter()
                .skip(1),
        )
        .enumerate()
    {
        match attempt(robot, options, records, t, tau, &at, &target.state, &ro, &mut solves_left) {
            Ok((pieces, closure)) => {
                return Ok(report(records, t, tau, trigger, &at, &pieces, closure, i));
            }
            Err(Attempt::Failed(e)) => failure = Some(e),
            Err(Attempt::Unmet(u)) => {
                solves_left = solves_left.saturating_sub(u.solves);
                let better = match (&u.smallest, unmet.as_ref().and_then(|x| x.smallest)) {
                    (Some(a), Some(b)) => a.ratio(&bound(options)) < b.ratio(&bound(options)),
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
    if let Some(u) = unmet {
        // Some target could be reached, only not within the bound: a limit, not a defect.
        let b = bound(options);
        return Err(Stop::Excursion {
            t,
            tau,
            bound_m: b.position,
            bound_rad: b.attitude,
            smallest: u.smallest,
        });
    }
    Err(solver(failure.expect("at least the max-κ target was tried")))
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

/// Why an [`attempt`] failed: the solver (another target may do), the excursion bound (another
/// target may do) or a stop of the plan.
enum Attempt {
    Failed(Error),
    Unmet(Unmet),
    Stop(Stop),
}

impl From<Error> for Attempt {
    fn from(e: Error) -> Attempt {
        Attempt::Failed(e)
    }
}

/// Plans, samples and appends one reconfiguration from the trigger record `at` (the last of
/// `records`) to `target`; checks the loop closure on the sampled path. With an excursion bound
/// ([`super::Limits::excursion_m`], [`super::Limits::excursion_rad`]) the reconfiguration is a
/// chain of pieces ([`plan_bounded`]) appended one after the other, each piece's end is checked
/// like the loop closure, and the recorded poses are checked against the bound. On failure
/// `records` is as it was.
#[allow(clippy::too_many_arguments)]
fn attempt(
    robot: &Robot,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    t: f64,
    tau: f64,
    at: &Record,
    target: &State,
    ro: &ReconfigOptions,
    solves_left: &mut usize,
) -> Result<(Vec<Reconfiguration>, f64), Attempt> {
    let start = at.state();
    let before = at.pose;
    let bound = bound(options);
    let pieces = if bound.is_bounded() {
        if *solves_left == 0 {
            return Err(Attempt::Unmet(Unmet { smallest: None, cause: None, solves: 0 }));
        }
        let bo = BoundedOptions {
            max_solves: *solves_left,
            ..BoundedOptions::new(bound, options.step)
        };
        let chain = plan_bounded(robot, &start, target, ro, &bo).map_err(Attempt::Unmet)?;
        *solves_left = solves_left.saturating_sub(chain.solves);
        chain.pieces
    } else {
        vec![plan_reconfiguration(robot, &start, target, ro)?]
    };
    let duration: f64 = pieces.iter().map(Reconfiguration::duration).sum();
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
    for rec in &pieces {
        let samples = rec.sample(robot, options.step);
        for (i, s) in samples.iter().enumerate() {
            let rates = [s.joint_rates[0], s.joint_rates[1], s.joint_rates[2]];
            if i == 0 {
                // Sample 0 is the trigger state itself (or the previous piece's end): it now
                // starts this piece, and the motion leaving it is this piece's.
                let r = records.last_mut().expect("the trigger record");
                r.phase = Phase::Reconfigure;
                r.rates = rates;
                r.base_rate = robot.base_rate(&s.state, &s.joint_rates);
                continue;
            }
            let pose = robot.vm_pose(&s.state);
            let j = &s.state.joints;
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
                joints: [j[0], j[1], j[2]],
                rates,
                base_rate: robot.base_rate(&s.state, &s.joint_rates),
                pose,
                desired,
                error: [pose.attitude - desired.attitude, pose.x - desired.x, pose.y - desired.y],
                kappa,
                damping: [0.0; 3],
            });
        }
        offset += rec.duration();
        let end = records.last().expect("at least the trigger");
        // NaN-propagating maximum: a NaN closure must fail below.
        let c = closure_of(&end.pose);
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
    Ok((pieces, closure))
}

/// The report of a reconfiguration [`attempt`] appended to `records`.
#[allow(clippy::too_many_arguments)]
fn report(
    records: &[Record],
    t: f64,
    tau: f64,
    trigger: Trigger,
    at: &Record,
    pieces: &[Reconfiguration],
    closure: f64,
    target_rank: usize,
) -> ReconfigReport {
    let end = *records.last().expect("at least the trigger");
    let first = records.len() - 1 - records.iter().rev().take_while(|r| r.t > t).count();
    let max_rate = records[first..]
        .iter()
        .flat_map(|r| r.rates.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max);
    let duration: f64 = pieces.iter().map(Reconfiguration::duration).sum();
    let start = at.state();
    let end_state = end.state();
    let max_amplitude = match pieces {
        [one] => one.max_amplitude(),
        _ => start.joints.iter().zip(&end_state.joints).fold(0.0f64, |m, (a, b)| m.max((b - a).abs())),
    };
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
        excursion: Excursion::of_poses(&at.pose, records[first..].iter().map(|r| &r.pose)),
    }
}
