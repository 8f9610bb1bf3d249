//! qsm's cost-aware target ([`Target::Nearest`]): at a trigger, the cheapest reconfiguration
//! whose result keeps `κ ≥ κ0 + margin` over the rest of the known path, else the cheapest
//! whose own `κ ≥ κ0 + margin`.
//!
//! The candidates are the configurations of the trigger pose's fiber on a grid of base
//! attitudes (qsm's `grid_step`, both elbow branches, every reachable arc) with
//! `κ ≥ κ0 + margin`, inside the joint ranges, unwrapped towards the current state. A short
//! list is kept by two cheap measures of cost: the joint amplitude `max_i |θ*_i − θˢ_i|` (the
//! least time of any path is at least amplitude / rate limit) and the straight-line attitude
//! deficit ([`straight_line_deficit`]: the base rotation the joint loops must add, which sets
//! their size). Each listed candidate's future is simulated (lookahead's screening, the plan's
//! tracking law at a coarse step) and its reconfiguration solved and timed under the plan's
//! limits ([`super::qsm::duration`]). The cheapest of those whose future keeps the margin is
//! the target (the others, and the max-κ configuration, are its fallbacks). When none does,
//! the whole fiber is screened as [`Target::Lookahead`](super::Target::Lookahead) screens it:
//! the cheapest start that clears the path, else the one that carries it furthest — a near
//! target that only postpones the trigger a little would pause again at once, and the max-κ
//! configuration, which often clears, is rarely the cheapest start that does.
//!
//! On a heavy base the difference is large: the base hardly turns, so the max-κ target's base
//! attitude must come from large joint loops, while κ is often ample a degree or two of base
//! attitude away.

use super::engine::Core;
use super::lookahead::{Screen, arc_grid, y_of};
use super::{Method, PlanOptions, QsmOptions, ReconfigReport, Record, Stop, TriggerAt, qsm};
use crate::error::Error;
use crate::ik::{Branch, VmPose};
use crate::kinematics::State;
use crate::max_kappa::{MaxKappaOptions, best_attitude, within_joint_ranges};
use crate::no_qsm::reachable_base_attitudes;
use crate::par::*;
use crate::reconfigure::{ReconfigOptions, straight_line_deficit};

/// Candidates kept by each cheap measure (amplitude, deficit) for the screening and timing.
const SHORT_LIST: usize = 3;
/// Candidates of one branch closer than this many grid steps of base attitude count as one
/// (the short list holds distinct alternatives).
const DISTINCT_STEPS: f64 = 3.0;
/// The timing solves of the short list get `1/RANKING_SHARE` of the reconfiguration work
/// budget (≈ 10–20 ms of one core; a near target's loop is small, and a candidate whose loop
/// needs more is ranked last instead of costing seconds: it stays a fallback, solved in full
/// if it is tried).
const RANKING_SHARE: usize = 256;
/// Base-attitude tolerance of the timing solves, rad (a duration for ranking needs no 1e-12
/// rad closure; the chosen target is then solved in full).
const RANKING_TOLERANCE: f64 = 1e-6;

/// One candidate: its state, how it was listed and what it costs.
#[derive(Debug, Clone)]
struct Candidate {
    state: State,
    branch: Branch,
    amplitude: f64,
    deficit: f64,
    /// Its simulated future keeps `κ ≥ κ0 + margin` to the end of the path.
    clears: bool,
    /// Reconfiguration time under the plan's limits, s (`None`: the timing solve failed).
    duration: Option<f64>,
}

/// The reconfiguration of a qsm trigger with [`Target::Nearest`](super::Target::Nearest) at
/// the state of the last record (module docs); qsm's own ([`qsm::reconfigure`]) when no
/// configuration of the pose keeps the margin.
pub(super) fn reconfigure(
    core: &Core,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    due: TriggerAt,
    resumes: &dyn Fn(&State) -> bool,
) -> Result<ReconfigReport, Stop> {
    let TriggerAt { t, tau, .. } = due;
    let Method::Qsm(o) = *method else { unreachable!("nearest targets of another method") };
    let robot = core.robot;
    let at = *records.last().expect("the trigger record");
    let start = at.state();
    let level = o.threshold + o.margin;
    let mut listed = match candidates(core, &at, level, &o) {
        Ok(c) => c,
        Err(cause) => return Err(Stop::Solver { t, tau, cause }),
    };
    if listed.is_empty() {
        // Nothing on the fiber keeps the margin: the paper's rule (and its stops).
        return qsm::reconfigure(robot, method, options, records, due, resumes);
    }
    // The paper's target is a candidate too: when nothing nearer clears the path it often
    // carries it furthest.
    let near_count = listed.len();
    let mk = MaxKappaOptions { grid_step: o.grid_step, ..MaxKappaOptions::default() };
    if let Ok(best) = best_attitude(robot, &at.pose, Some(&start), &mk)
        && within_joint_ranges(robot, &best.state)
        && best.kappa >= level
    {
        let c = candidate(robot, &start, best.state, best.branch)
            .map_err(|cause| Stop::Solver { t, tau, cause })?;
        listed.push(c);
    }
    let dt = super::LookaheadOptions::default().screen_dt.max(options.step);
    // (The whole path is inside the workspace: the planner checked it before tracking.)
    let screen = Screen { core, options, threshold: o.threshold, dt, workspace_end: None };
    let ro = ReconfigOptions {
        min_time_work: qsm::min_time_work(method),
        ..qsm::reconfig_options(options, o.harmonics, o.time_scaling)
    };
    // Ranked by the minimum-energy loop's time (the least-time reshaping, for the target
    // reached, shortens each by a similar share and costs many constraint evaluations).
    let timing = ReconfigOptions {
        work_budget: ro.work_budget / RANKING_SHARE,
        tolerance: RANKING_TOLERANCE,
        min_time_work: 0,
        ..ro
    };
    listed.par_iter_mut().for_each(|c| {
        let y = [c.state.base_attitude, c.state.joints[0], c.state.joints[1], c.state.joints[2]];
        let r = screen.simulate(y, tau, Some(o.threshold));
        c.clears = r.completes() && r.min_kappa >= level;
    });
    // Only the near clearing candidates are timed: the max-κ one (listed last) is the costly
    // loop the near ones exist to avoid, and stays their fallback.
    if !listed[..near_count].iter().any(|c| c.clears) {
        // No near candidate clears the path: the whole fiber screened (lookahead's rule: the
        // cheapest start that clears the path, else the one that carries it furthest; qsm's
        // max-κ target when none carries it beyond the trigger). The max-κ target clearing the
        // path does not make it the cheapest start that does: on a heavy base the base
        // attitude that clears may be a fraction of the way to it. A near target that only
        // postpones the trigger by a little would make the next pause at once.
        return super::lookahead::reconfigure(core, method, options, records, due, resumes);
    }
    listed[..near_count].par_iter_mut().for_each(|c| {
        if c.clears {
            c.duration = qsm::duration(robot, options, &timing, &start, &c.state).ok();
        }
    });
    // The clearing candidates by least time (a failed timing last), then the smaller
    // amplitude; the others after them as fallbacks; within each, the candidates tracking can
    // resume from at once first.
    let inf = f64::INFINITY;
    listed.sort_by(|a, b| {
        b.clears
            .cmp(&a.clears)
            .then(a.duration.unwrap_or(inf).total_cmp(&b.duration.unwrap_or(inf)))
            .then(a.amplitude.total_cmp(&b.amplitude))
    });
    let (mut targets, held): (Vec<State>, Vec<State>) =
        listed.into_iter().map(|c| c.state).partition(|s| resumes(s));
    targets.extend(held);
    qsm::reach(robot, options, &ro, records, due, &targets)
}

/// A candidate `state` of `branch` with its cheap costs from `start`.
fn candidate(
    robot: &crate::model::Robot,
    start: &State,
    state: State,
    branch: Branch,
) -> Result<Candidate, Error> {
    let amplitude =
        state.joints.iter().zip(&start.joints).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let deficit = straight_line_deficit(robot, start, &state)?.abs();
    Ok(Candidate { state, branch, amplitude, deficit, clears: false, duration: None })
}

/// The short list of the trigger record `at`'s fiber (module docs), costs not yet filled in.
fn candidates(
    core: &Core,
    at: &Record,
    level: f64,
    o: &QsmOptions,
) -> Result<Vec<Candidate>, Error> {
    let robot = core.robot;
    let current = y_of(at);
    let start = at.state();
    let vm = VmPose::new(robot, &at.pose)?;
    let arcs = reachable_base_attitudes(robot, &at.pose)?;
    let mut all = Vec::new();
    for (_, phi0) in arc_grid(&arcs, o.grid_step) {
        for branch in Branch::BOTH {
            let Some(y) = Screen::start(&vm, phi0, branch, &current) else { continue };
            let state = State::new(y[0], y[1..].to_vec());
            if !robot.kappa(&state).is_ok_and(|k| k >= level) || !within_joint_ranges(robot, &state)
            {
                continue;
            }
            all.push(candidate(robot, &start, state, branch)?);
        }
    }
    let mut out: Vec<Candidate> = Vec::new();
    let distinct = |out: &[Candidate], c: &Candidate| {
        !out.iter().any(|k| {
            k.branch == c.branch
                && (k.state.base_attitude - c.state.base_attitude).abs()
                    < DISTINCT_STEPS * o.grid_step
        })
    };
    for key in [|c: &Candidate| c.amplitude, |c: &Candidate| c.deficit] {
        all.sort_by(|a, b| key(a).total_cmp(&key(b)));
        let mut added = 0;
        for c in &all {
            if added == SHORT_LIST {
                break;
            }
            if distinct(&out, c) {
                out.push(c.clone());
                added += 1;
            }
        }
    }
    Ok(out)
}
