//! Look-ahead quasi-self-motion ([`Method::Lookahead`]): the reconfigurations are planned with
//! the whole path in view.
//!
//! Along a given end-effector path `X_d(τ)` the tracking motion is determined by its start, so
//! `κ` over the rest of the path is a function of where on the fiber of `X_d(τ0)` (the
//! configurations with that end-effector pose) the robot starts: one base attitude `φ0` and an
//! elbow branch (position IK, [`crate::ik`]). The fiber is *screened*: every base attitude of a
//! grid on its reachable arcs, both branches, is the start of a simulated tracking ([`Screen`]:
//! the plan's tracking law and integrator at a coarser step, no records), which says how far
//! the start carries the path — the first `τ` with `κ < κ0`, or a stop (singular blow-up, a
//! joint range, the joint-rate limit, the workspace) — and the smallest `κ` on the way.
//!
//! Before the motion starts ([`prepare`]): the current state's own future is simulated at the
//! plan's own step — exactly the motion the plan would make — and if it keeps `κ ≥ κ0` to the
//! end (and the limits), the path is just tracked: no start is cheaper. Otherwise the screened
//! starts that *clear* the whole path are the candidates, kept at `κ ≥ level` (a margin against
//! the screening's coarser step), `level = κ0 + min(margin, ½(κ_best − κ0))` (`κ_best` the best
//! clearing start's smallest κ), their runs on the grid refined at
//! both ends by bisection ([`REFINE_TOLERANCE`]); of the ends, the best start of each run and
//! the points half-way between, the cheapest is taken — least reconfiguration time under the
//! plan's limits ([`super::qsm::duration`], the Basis-Algorithm path on its time law), times
//! within [`TIME_TIE`] counting as equal, then the largest smallest κ. When no start clears the
//! path the one that carries it furthest is taken (furthest reach first makes the fewest
//! pauses), the same way among those within [`REACH_TIE`] of the furthest; the current state
//! is kept when it goes as far, or when one reconfiguration where its own future triggers
//! clears the rest of the path (then staying makes one pause, as few as moving first would,
//! with one reconfiguration less). Every later trigger (the qsm triggers; `κ < κ0` anticipated by
//! one step, so tracking keeps `κ ≥ κ0`) screens its own fiber and chooses the same way, with
//! qsm's max-κ target as a candidate, taken when nothing goes clearly further; when no start
//! carries the path beyond the trigger, qsm's reconfiguration is made — unless even the max-κ
//! configuration goes below κ0 within the next step, where the plan stops
//! ([`Stop::NoEscapeAhead`]: the path enters poses without escape).
//!
//! The reconfigurations themselves are qsm's ([`super::qsm::reach`]: the solver, the quick and
//! full passes, the fallbacks to the next target, the time laws under the declared limits), so
//! they compose with everything qsm's do. The screening only chooses targets: the plan is then
//! run at its own step, and if its `κ` still drops below `κ0` the trigger fires as usual.

use super::engine::{
    self, After, At, Core, Eval, Failed, Flow, Grid, Keeper, Law, Policy, Reconfigures, Step, Walk,
};
use super::{
    LookaheadOptions, Method, PlanOptions, ReconfigReport, Record, Stop, Trigger, TriggerAt, qsm,
};
use crate::angle::{angle_diff, unwrap_near};
use crate::error::Error;
use crate::ik::{Branch, VmPose};
use crate::kinematics::{Pose, State};
use crate::max_kappa::{MaxKappaOptions, best_attitude, within_joint_ranges};
use crate::model::Robot;
use crate::no_qsm::{Arc, reachable_base_attitudes};
use crate::numeric::bisect_boundary;
use crate::par::*;
use crate::reconfigure::ReconfigOptions;
use std::f64::consts::{PI, TAU};

/// qsm's triggers with `κ < κ0` anticipated by one step and the rate trigger always on; the
/// targets screened along the path ahead.
pub(super) fn policy(o: &LookaheadOptions) -> Policy {
    Policy {
        law: Law::Rmrc,
        state_rule: None,
        reconfigures: Some(Reconfigures {
            threshold: o.threshold,
            max_count: o.max_reconfigurations,
            rate_trigger: true,
            anticipate: true,
            screened: true,
        }),
        resolve: true,
        clocked: false,
    }
}

/// The screening's singular stop: `κ` below this (the paper's floor of plain RMRC) ends a
/// simulated tracking as singular.
pub(crate) const SCREEN_KAPPA_FLOOR: f64 = 1e-3;
/// … and so do joint rates above this, rad/s (1e4 °/s, the paper's blow-up).
const SCREEN_BLOWUP_RATE: f64 = 1e4 * PI / 180.0;
/// Bisection tolerance of the ends of lookahead's candidate runs, rad (0.01°).
pub const REFINE_TOLERANCE: f64 = 0.01 * PI / 180.0;
/// Reconfiguration times within this fraction of the least one count as equal (then the larger
/// margin wins).
pub const TIME_TIE: f64 = 0.05;
/// Without a clearing start: reaches within this fraction of the remaining path (at least two
/// screening steps) of the furthest count as equal.
pub const REACH_TIE: f64 = 0.02;
/// Most candidate targets whose reconfiguration is solved to rank them.
const MAX_RANKED: usize = 3;
/// The ranking solves get `1/RANKING_SHARE` of the reconfiguration work budget (a hard target
/// is ranked last instead of costing seconds; it stays a fallback).
const RANKING_SHARE: usize = 32;
/// Base-attitude tolerance of the ranking solves, rad (a duration to well within
/// [`TIME_TIE`] needs no 1e-12 rad closure; the chosen target is then solved in full).
const RANKING_TOLERANCE: f64 = 1e-6;
/// The grid of a fiber is screened at this multiple of the screening step (then the
/// candidates at the step itself).
const COARSE_FACTOR: f64 = 5.0;
/// Most targets handed to the reconfiguration (the chosen one and fallbacks).
const MAX_TARGETS: usize = 6;
/// Share of the gap `κ_best − κ0` that the level keeps when the full margin cannot be kept (as
/// qsm's fallback targets).
const LEVEL_SHARE: f64 = 0.5;

/// How a simulated tracking ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ReachEnd {
    /// At the end of the path.
    Completed,
    /// At the first sample with `κ` below the stop level (only when asked to stop there).
    Below,
    /// Singular: `κ <` [`SCREEN_KAPPA_FLOOR`], `det J_g` changed sign, rates above 1e4 °/s or
    /// not finite, or a step the integrator does not resolve.
    Singular,
    /// The next step leaves a joint range.
    JointRange,
    /// The desired path leaves the workspace.
    Workspace,
}

/// The outcome of one simulated tracking (path times `τ`, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reach {
    /// Path time of the last tracked sample.
    pub(crate) tau: f64,
    /// Smallest `κ` over the tracked samples.
    pub(crate) min_kappa: f64,
    /// First `τ` with `κ < κ0`.
    pub(crate) first_below: Option<f64>,
    /// First `τ` whose step needs a joint rate above the limit (only without acceleration or
    /// torque limits, where the clock does not slow down).
    pub(crate) over_rate: Option<f64>,
    pub(crate) end: ReachEnd,
    /// Where a lookahead plan from this start would pause (with `stop_below`): the last sample
    /// before the trigger (κ below the level, the joint-rate limit, a joint range), state and
    /// path time.
    pub(crate) pause: Option<([f64; 4], f64)>,
}

impl Reach {
    /// The whole path is tracked without a stop and within the joint-rate limit.
    pub(crate) fn completes(&self) -> bool {
        self.end == ReachEnd::Completed && self.over_rate.is_none()
    }
    /// … and with `κ ≥ κ0` throughout.
    pub(crate) fn clears(&self) -> bool {
        self.completes() && self.first_below.is_none()
    }
    /// How far the start carries the path before a trigger or a stop, s.
    pub(crate) fn reach(&self) -> f64 {
        let mut r = self.tau;
        for v in [self.first_below, self.over_rate].into_iter().flatten() {
            r = r.min(v);
        }
        r
    }
}

/// Simulated tracking along the plan's path: the plan's tracking law and integrator at the
/// step `dt`, with the plan's stops, and no records.
pub(crate) struct Screen<'a> {
    pub(crate) core: &'a Core<'a>,
    pub(crate) options: &'a PlanOptions,
    /// `κ0`.
    pub(crate) threshold: f64,
    /// Integration step, s.
    pub(crate) dt: f64,
    /// Path time from which the desired path is outside the workspace.
    pub(crate) workspace_end: Option<f64>,
}

impl Screen<'_> {
    /// Tracks from `y0` at path time `tau0` to the end of the path or a stop; with
    /// `stop_below = Some(level)` also stops at the first sample with `κ < level`.
    pub(crate) fn simulate(&self, y0: [f64; 4], tau0: f64, stop_below: Option<f64>) -> Reach {
        let core = self.core;
        let e = core.eval(&y0, tau0);
        let reach = Reach {
            tau: tau0,
            min_kappa: e.kappa,
            first_below: None,
            over_rate: None,
            end: ReachEnd::Completed,
            pause: None,
        };
        let mut keeper = Reaching {
            screen: self,
            stop_below,
            check_rate: !self.options.limits.clocked(),
            det0: e.det,
            before: (y0, tau0),
            reach,
        };
        let walk = Walk {
            grid: Grid::between(tau0, core.path.duration(), self.dt),
            integrator: self.options.integrator,
            resolve: true,
            workspace_end: self.workspace_end,
        };
        engine::walk(core, &walk, At { k: 0, tau: tau0, y: y0, e }, &mut keeper);
        keeper.reach
    }

    /// The start of the fiber of `pose` at base attitude `phi0` on `branch`, unwrapped towards
    /// `current` (as a reconfiguration target: `φ0` and `θ1, θ2` within π of the current ones,
    /// `θ3` closing the current end-effector attitude exactly), or `None` out of reach.
    pub(crate) fn start(
        vm: &VmPose,
        phi0: f64,
        branch: Branch,
        current: &[f64; 4],
    ) -> Option<[f64; 4]> {
        let q = vm.joints(phi0, branch).ok()?;
        let p0 = unwrap_near(phi0, current[0]);
        let t1 = unwrap_near(q[0], current[1]);
        let t2 = unwrap_near(q[1], current[2]);
        let phie = current[0] + current[1] + current[2] + current[3];
        Some([p0, t1, t2, phie - p0 - t1 - t2])
    }
}

/// The screening's keeper: the reach of one simulated tracking, with the screening's
/// singular stops (the floor [`SCREEN_KAPPA_FLOOR`], a sign change of `det J_g`, rates above
/// [`SCREEN_BLOWUP_RATE`]) and, with `stop_below`, the stop where a lookahead plan would pause.
struct Reaching<'s, 'a> {
    screen: &'s Screen<'a>,
    stop_below: Option<f64>,
    /// The joint-rate limit is checked (the clock does not slow down).
    check_rate: bool,
    /// `det J_g` at the start.
    det0: f64,
    /// The point before the current one.
    before: ([f64; 4], f64),
    reach: Reach,
}

impl Keeper<Core<'_>> for Reaching<'_, '_> {
    fn point(&mut self, at: &mut At<[f64; 4], Eval>) -> Flow {
        let (e, tau, threshold) = (&at.e, at.tau, self.screen.threshold);
        let reach = &mut self.reach;
        if at.k == 0 {
            if !e.finite() || e.kappa.is_nan() || e.kappa < SCREEN_KAPPA_FLOOR {
                reach.end = ReachEnd::Singular;
                reach.first_below = Some(tau);
                return Flow::End;
            }
            if e.kappa < threshold {
                reach.first_below = Some(tau);
            }
            if self.stop_below.is_some_and(|level| e.kappa < level) {
                reach.end = ReachEnd::Below;
                return Flow::End;
            }
            return Flow::Go;
        }
        reach.tau = tau;
        reach.min_kappa = reach.min_kappa.min(e.kappa);
        if e.kappa < SCREEN_KAPPA_FLOOR
            || e.det * self.det0 < 0.0
            || e.max_rate() > SCREEN_BLOWUP_RATE
        {
            reach.end = ReachEnd::Singular;
            reach.first_below.get_or_insert(tau);
            return Flow::End;
        }
        if e.kappa < threshold && reach.first_below.is_none() {
            reach.first_below = Some(tau);
        }
        if self.stop_below.is_some_and(|level| e.kappa < level) {
            reach.end = ReachEnd::Below;
            reach.pause = Some(self.before);
            return Flow::End;
        }
        Flow::Go
    }

    fn end(&mut self, _: &At<[f64; 4], Eval>) {}

    fn workspace(&mut self, _: &At<[f64; 4], Eval>, _: f64) {
        self.reach.end = ReachEnd::Workspace;
    }

    fn failed(&mut self, _: &At<[f64; 4], Eval>, _: f64, _: Failed) {
        self.reach.end = ReachEnd::Singular;
    }

    fn moved(&mut self, at: &mut At<[f64; 4], Eval>, step: &Step<Core<'_>>) -> After {
        let reach = &mut self.reach;
        if step.range_exit.is_some() {
            reach.end = ReachEnd::JointRange;
            reach.pause = Some((at.y, at.tau));
            return After::End;
        }
        let limit = self.screen.options.max_joint_rate;
        if self.check_rate && reach.over_rate.is_none() && step.e.max_rate() > limit {
            reach.over_rate = Some(at.tau);
            if self.stop_below.is_some() {
                // (A lookahead plan would pause here: the reach ends.)
                reach.pause = Some((at.y, at.tau));
                return After::End;
            }
        }
        self.before = (at.y, at.tau);
        After::Accept
    }
}

/// The grid of base attitudes on `arcs` at spacing at most `step` (full circle: `−π + 2πk/n`;
/// an arc: both ends and evenly between), as `(arc index, φ0)`; every arc has at least two
/// samples.
pub(crate) fn arc_grid(arcs: &[Arc], step: f64) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for (a, arc) in arcs.iter().enumerate() {
        if arc.is_full() {
            let n = ((TAU / step) - 1e-9).ceil().max(3.0) as usize;
            out.extend((0..n).map(|k| (a, -PI + TAU * k as f64 / n as f64)));
        } else if arc.length == 0.0 {
            out.push((a, arc.start));
        } else {
            let m = ((arc.length / step) - 1e-9).ceil().max(1.0) as usize;
            out.extend((0..=m).map(|k| (a, arc.start + arc.length * k as f64 / m as f64)));
        }
    }
    out
}

/// One screened start.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start {
    pub(crate) arc: usize,
    /// Index on its arc's grid.
    pub(crate) index: usize,
    /// Number of grid samples of its arc, and whether the arc is the full circle (then the
    /// last sample's neighbour is the first).
    pub(crate) count: usize,
    pub(crate) full: bool,
    pub(crate) branch: Branch,
    /// `φ0` as on the grid (not unwrapped), rad.
    pub(crate) phi0: f64,
    /// The start, unwrapped towards the current state.
    pub(crate) y: [f64; 4],
    pub(crate) reach: Reach,
}

impl Start {
    /// Its grid neighbour on the same arc and branch among `starts`, towards `dir` (−1:
    /// smaller φ0); `None` past an end of the arc. On a full circle the grid wraps: the
    /// neighbour of the last sample is the first.
    pub(crate) fn neighbour<'a>(&self, starts: &'a [Start], dir: i32) -> Option<&'a Start> {
        let want = self.index as i64 + dir as i64;
        let want = if self.full { want.rem_euclid(self.count as i64) } else { want };
        starts
            .iter()
            .find(|o| o.arc == self.arc && o.branch == self.branch && o.index as i64 == want)
    }
}

/// A candidate target with its cost.
#[derive(Debug, Clone)]
struct Candidate {
    y: [f64; 4],
    reach: Reach,
    duration: Option<f64>,
    /// Always ranked (the best score of its run).
    keep: bool,
}

/// What to do at a fiber.
enum Choice {
    /// Keep the current state (nothing on the fiber is better).
    Stay,
    /// Reconfigure to the first of these that can be reached (chosen first, then fallbacks).
    Targets(Vec<[f64; 4]>),
    /// No start carries the path beyond the trigger.
    Nothing,
}

/// The screening parameters of a lookahead method.
struct Params {
    threshold: f64,
    margin: f64,
    screen_step: f64,
    screen_dt: f64,
    ro: ReconfigOptions,
}

impl Params {
    /// The parameters of a lookahead method, or of a qsm method with the screened target
    /// ([`super::Target::Lookahead`]: its threshold, margin and max-κ grid step as the
    /// screening step, lookahead's default screening integration step).
    fn of(method: &Method, options: &PlanOptions) -> Params {
        let (threshold, margin, screen_step, screen_dt, harmonics, time_scaling) = match *method {
            Method::Lookahead(LookaheadOptions {
                threshold,
                margin,
                screen_step,
                screen_dt,
                harmonics,
                time_scaling,
                ..
            }) => (threshold, margin, screen_step, screen_dt, harmonics, time_scaling),
            Method::Qsm(super::QsmOptions {
                threshold,
                margin,
                grid_step,
                harmonics,
                time_scaling,
                ..
            }) => (
                threshold,
                margin,
                grid_step,
                LookaheadOptions::default().screen_dt,
                harmonics,
                time_scaling,
            ),
            _ => unreachable!("lookahead parameters of another method"),
        };
        Params {
            threshold,
            margin,
            screen_step,
            // Never finer than the plan itself.
            screen_dt: screen_dt.max(options.step),
            ro: ReconfigOptions {
                min_time_work: qsm::min_time_work(method),
                ..qsm::reconfig_options(options, harmonics, time_scaling)
            },
        }
    }
}

pub(crate) fn y_of(r: &Record) -> [f64; 4] {
    [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]]
}

pub(crate) fn state_of(y: &[f64; 4]) -> State {
    State::new(y[0], y[1..].to_vec())
}

/// The preparatory step of a lookahead plan at `τ = 0`, from the initial record (the last of
/// `records`): `None` to track from the current state, else the report of the reconfiguration
/// appended to `records`. A preparatory reconfiguration that no solver attempt reaches is
/// skipped (tracking from the current state is still a plan; its triggers reconfigure later).
pub(super) fn prepare(
    core: &Core,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
) -> Result<Option<ReconfigReport>, Stop> {
    let at = *records.last().expect("the initial record");
    // (The planner reports a path that leaves the workspace before tracking.)
    let targets = preparatory_targets(core, method, options, None, &at);
    if targets.is_empty() {
        return Ok(None);
    }
    let targets: Vec<State> = targets.iter().map(state_of).collect();
    let ro = Params::of(method, options).ro;
    let due = TriggerAt { t: 0.0, tau: 0.0, trigger: Trigger::Preparatory };
    match qsm::reach(core.robot, options, &ro, records, due, &targets) {
        Ok(report) => Ok(Some(report)),
        Err(Stop::Solver { .. } | Stop::JointRangePath { .. }) => Ok(None),
        Err(stop) => Err(stop),
    }
}

/// The targets of the preparatory reconfiguration from the initial record `at` (chosen first,
/// then fallbacks), empty to track from the current state (module docs).
pub(super) fn preparatory_targets(
    core: &Core,
    method: &Method,
    options: &PlanOptions,
    workspace_end: Option<f64>,
    at: &Record,
) -> Vec<[f64; 4]> {
    let p = Params::of(method, options);
    let screen = Screen { core, options, threshold: p.threshold, dt: p.screen_dt, workspace_end };
    // The current state's future at the plan's own step: exactly the motion the plan would
    // make, so a start that clears κ0 here needs no margin — it is the cheapest start.
    let exact = Screen { dt: options.step, ..screen };
    let own = exact.simulate(y_of(at), 0.0, Some(p.threshold));
    if own.clears() {
        return Vec::new();
    }
    let targets = match choose(&screen, &p, at, 0.0, Some(own)) {
        Choice::Targets(t) => t,
        Choice::Stay | Choice::Nothing => return Vec::new(),
    };
    // No start may clear the path: then staying costs one pause where the current state's
    // future triggers. If one reconfiguration there clears the rest, staying makes as few
    // pauses as any start can (one) and one reconfiguration less than moving first.
    let moved = screen.simulate(targets[0], 0.0, Some(p.threshold));
    if !moved.clears()
        && let Some((y, tau)) = own.pause
        && tau > 0.0
        && clears_from(&screen, &p, &y, tau)
    {
        return Vec::new();
    }
    targets
}

/// Whether some start of the fiber of state `y`'s pose at path time `tau` clears the rest of
/// the path (screened as [`choose`] does).
fn clears_from(screen: &Screen, p: &Params, y: &[f64; 4], tau: f64) -> bool {
    let coarse = Screen { dt: coarse_dt(screen), ..*screen };
    let pose = screen.core.robot.kin3(y).pose;
    let robot = screen.core.robot;
    screen_fiber(&coarse, &pose, tau, y, p.screen_step, Some(p.threshold)).is_ok_and(|starts| {
        starts.iter().any(|s| s.reach.clears() && within_joint_ranges(robot, &state_of(&s.y)))
    })
}

/// The step of the coarse first screening of a fiber.
fn coarse_dt(screen: &Screen) -> f64 {
    (COARSE_FACTOR * screen.dt).min(super::SCREEN_DT_RANGE_S.1).max(screen.dt)
}

/// The reconfiguration of a lookahead trigger at global time `t`, path time `tau` (the state
/// of the last record): to the screened start of its fiber that carries the path furthest
/// (cheapest among equals), or qsm's max-κ target when none carries it beyond the trigger or
/// none can be reached.
pub(super) fn reconfigure(
    core: &Core,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    due: TriggerAt,
    resumes: &dyn Fn(&State) -> bool,
) -> Result<ReconfigReport, Stop> {
    let TriggerAt { t, tau, .. } = due;
    let p = Params::of(method, options);
    // (The whole path is inside the workspace: the planner checked it before tracking.)
    let screen =
        Screen { core, options, threshold: p.threshold, dt: p.screen_dt, workspace_end: None };
    let at = *records.last().expect("the trigger record");
    match choose(&screen, &p, &at, tau, None) {
        Choice::Targets(targets) => {
            let targets: Vec<State> = targets.iter().map(state_of).collect();
            match qsm::reach(core.robot, options, &p.ro, records, due, &targets) {
                Ok(report) => return Ok(report),
                Err(Stop::Solver { .. } | Stop::JointRangePath { .. }) => {}
                Err(stop) => return Err(stop),
            }
        }
        Choice::Nothing => {
            // Does even qsm's target carry the path past the next step (at the plan's own
            // step, exactly)? If not, reconfiguring only postpones the stop.
            let robot = core.robot;
            if let Some(y) = max_kappa_target(robot, &at.pose, &y_of(&at)) {
                let exact = Screen { dt: options.step, ..screen };
                let r = exact.simulate(y, tau, Some(p.threshold));
                if r.end != ReachEnd::Completed && r.reach() <= tau + options.step * (1.0 + 1e-9) {
                    let best_kappa = robot.kappa(&state_of(&y)).unwrap_or(0.0);
                    return Err(Stop::NoEscapeAhead { t, tau, best_kappa, threshold: p.threshold });
                }
            }
        }
        Choice::Stay => {}
    }
    qsm::reconfigure(core.robot, method, options, records, due, resumes)
}

/// Screens the fiber of the record `at`'s pose at path time `tau0` from `at`'s state and
/// chooses (module docs). `own`: the current state's reach, when it is a candidate (at
/// `τ = 0`; at a trigger it is not, it just triggered). The grid is screened at
/// [`COARSE_FACTOR`] times the screening step; the refinement and every candidate at the
/// screening step itself.
fn choose(screen: &Screen, p: &Params, at: &Record, tau0: f64, own: Option<Reach>) -> Choice {
    let robot = screen.core.robot;
    let current = y_of(at);
    let coarse = Screen { dt: coarse_dt(screen), ..*screen };
    let Ok(starts) =
        screen_fiber(&coarse, &at.pose, tau0, &current, p.screen_step, Some(p.threshold))
    else {
        return Choice::Nothing;
    };
    // Targets keep their distance from the joint-range ends (as qsm's).
    let starts: Vec<Start> =
        starts.into_iter().filter(|s| within_joint_ranges(robot, &state_of(&s.y))).collect();
    let best_clear = starts
        .iter()
        .filter(|s| s.reach.clears())
        .map(|s| s.reach.min_kappa)
        .fold(f64::NEG_INFINITY, f64::max);
    let start_state = state_of(&current);
    let cost = |y: &[f64; 4]| {
        qsm::duration(
            robot,
            screen.options,
            &ReconfigOptions {
                work_budget: p.ro.work_budget / RANKING_SHARE,
                tolerance: RANKING_TOLERANCE,
                min_time_work: 0,
                ..p.ro
            },
            &start_state,
            &state_of(y),
        )
        .ok()
    };
    if best_clear.is_finite() {
        let level = p.threshold + p.margin.min(LEVEL_SHARE * (best_clear - p.threshold));
        if own.is_some_and(|r| r.clears() && r.min_kappa >= level) {
            return Choice::Stay;
        }
        let ok = |r: &Reach| r.clears() && r.min_kappa >= level;
        let mut candidates = Vec::new();
        for run in runs(&starts, |s| ok(&s.reach)) {
            let (first, last) = (&starts[run[0]], &starts[*run.last().expect("a run")]);
            let best = run
                .iter()
                .map(|&i| &starts[i])
                .max_by(|a, b| a.reach.min_kappa.total_cmp(&b.reach.min_kappa))
                .expect("a run");
            let pred = |y: [f64; 4]| ok(&screen.simulate(y, tau0, Some(level)));
            let lo = refine_end(&at.pose, screen, &starts, first, -1, &current, pred);
            let hi = refine_end(&at.pose, screen, &starts, last, 1, &current, pred);
            let mut pts = vec![(lo, false), (hi, false), (best.y, true)];
            for (a, b) in [(lo, best.y), (best.y, hi)] {
                if let Some(y) = midpoint(screen, &at.pose, &current, &a, &b, best.branch) {
                    pts.push((y, false));
                }
            }
            for (y, keep) in pts {
                let reach = screen.simulate(y, tau0, Some(p.threshold));
                if ok(&reach) {
                    candidates.push(Candidate { y, reach, duration: None, keep });
                }
            }
        }
        return rank(&current, candidates, cost, |c| c.reach.min_kappa);
    }
    // No start clears the path: the furthest reach. qsm's own target (the max-κ configuration
    // of the pose) is a candidate too, so the furthest is never short of where qsm would go.
    let max_kappa = max_kappa_target(robot, &at.pose, &current).map(|y| Candidate {
        y,
        reach: screen.simulate(y, tau0, Some(p.threshold)),
        duration: None,
        keep: true,
    });
    let far = starts
        .iter()
        .map(|s| s.reach.reach())
        .chain(max_kappa.iter().map(|c| c.reach.reach()))
        .fold(f64::NEG_INFINITY, f64::max);
    let duration = screen.core.path.duration();
    let tie = (REACH_TIE * (duration - tau0)).max(2.0 * coarse.dt);
    if !far.is_finite() || far <= tau0 + coarse.dt {
        return Choice::Nothing;
    }
    if own.is_some_and(|r| r.reach() >= far - tie) {
        return Choice::Stay;
    }
    let mut near: Vec<&Start> = starts.iter().filter(|s| s.reach.reach() >= far - tie).collect();
    // The furthest first (the candidates are then re-simulated at the screening step).
    near.sort_by(|a, b| b.reach.reach().total_cmp(&a.reach.reach()));
    let mut candidates: Vec<Candidate> = near
        .iter()
        .take(2 * MAX_RANKED)
        .enumerate()
        .map(|(i, s)| Candidate {
            y: s.y,
            reach: screen.simulate(s.y, tau0, Some(p.threshold)),
            duration: None,
            keep: i == 0,
        })
        .collect();
    let best = candidates
        .iter()
        .chain(max_kappa.iter())
        .map(|c| c.reach.reach())
        .fold(f64::NEG_INFINITY, f64::max);
    if own.is_some_and(|r| r.reach() >= best - tie) {
        return Choice::Stay;
    }
    if let Some(m) = max_kappa
        && m.reach.reach() >= best - tie
    {
        // Nothing goes clearly further than qsm's target: take it (a start a little short of
        // it may only trigger again a little earlier).
        candidates.retain(|c| c.reach.reach() >= best - tie);
        let mut out = vec![m.y];
        out.extend(candidates.iter().take(MAX_TARGETS - 1).map(|c| c.y));
        return Choice::Targets(out);
    }
    candidates.retain(|c| c.reach.reach() >= best - tie);
    rank(&current, candidates, cost, |c| c.reach.reach())
}

/// The max-κ configuration of `pose` (qsm's target, [`best_attitude`]), unwrapped towards
/// `current`, if it lies inside the joint ranges.
fn max_kappa_target(robot: &Robot, pose: &Pose, current: &[f64; 4]) -> Option<[f64; 4]> {
    let cur = state_of(current);
    let best = best_attitude(robot, pose, Some(&cur), &MaxKappaOptions::default()).ok()?;
    let s = &best.state;
    let y = [s.base_attitude, s.joints[0], s.joints[1], s.joints[2]];
    within_joint_ranges(robot, s).then_some(y)
}

/// Orders the candidates: the ones nearest to `current` in joint space (the reconfiguration
/// amplitude `max_i |θ_i − θ_cur,i|`), and those marked `keep` (the best score of each run),
/// have their reconfiguration time computed by `cost` (at most [`MAX_RANKED`] in all); least
/// time first, times within [`TIME_TIE`] ordered by `score` (larger first); candidates whose
/// cost failed last. At most [`MAX_TARGETS`] are returned.
fn rank(
    current: &[f64; 4],
    mut candidates: Vec<Candidate>,
    cost: impl Fn(&[f64; 4]) -> Option<f64>,
    score: impl Fn(&Candidate) -> f64,
) -> Choice {
    if candidates.is_empty() {
        return Choice::Nothing;
    }
    let amplitude = |c: &Candidate| (1..4).map(|i| (c.y[i] - current[i]).abs()).fold(0.0, f64::max);
    candidates.sort_by(|a, b| b.keep.cmp(&a.keep).then(amplitude(a).total_cmp(&amplitude(b))));
    candidates.truncate(MAX_RANKED);
    for c in &mut candidates {
        c.duration = cost(&c.y);
    }
    let least = candidates.iter().filter_map(|c| c.duration).fold(f64::INFINITY, f64::min);
    let tied = |c: &Candidate| c.duration.is_some_and(|d| d <= least * (1.0 + TIME_TIE));
    candidates.sort_by(|a, b| {
        tied(b).cmp(&tied(a)).then_with(|| {
            if tied(a) && tied(b) {
                score(b).total_cmp(&score(a))
            } else {
                let inf = f64::INFINITY;
                a.duration.unwrap_or(inf).total_cmp(&b.duration.unwrap_or(inf))
            }
        })
    });
    Choice::Targets(candidates.into_iter().take(MAX_TARGETS).map(|c| c.y).collect())
}

/// The grid samples (both branches, in arc and grid order) of the fiber of `pose`, each
/// simulated from `tau0`, in parallel. `stop_below`: as [`Screen::simulate`].
pub(crate) fn screen_fiber(
    screen: &Screen,
    pose: &Pose,
    tau0: f64,
    current: &[f64; 4],
    step: f64,
    stop_below: Option<f64>,
) -> Result<Vec<Start>, Error> {
    let robot = screen.core.robot;
    let vm = VmPose::new(robot, pose)?;
    let arcs = reachable_base_attitudes(robot, pose)?;
    let grid = arc_grid(&arcs, step);
    let mut jobs = Vec::with_capacity(2 * grid.len());
    for branch in Branch::BOTH {
        let mut index = 0;
        let mut arc_prev = usize::MAX;
        for &(arc, phi0) in &grid {
            if arc != arc_prev {
                index = 0;
                arc_prev = arc;
            }
            jobs.push((arc, index, branch, phi0));
            index += 1;
        }
    }
    let count = |a: usize| grid.iter().filter(|g| g.0 == a).count();
    Ok(jobs
        .par_iter()
        .filter_map(|&(arc, index, branch, phi0)| {
            let y = Screen::start(&vm, phi0, branch, current)?;
            let reach = screen.simulate(y, tau0, stop_below);
            let (count, full) = (count(arc), arcs[arc].is_full());
            Some(Start { arc, index, count, full, branch, phi0, y, reach })
        })
        .collect())
}

/// Maximal runs (indices into `starts`, in grid order) of consecutive grid samples of one arc
/// and branch with `ok`. (On a full circle the last and the first sample are neighbours too;
/// the runs are not merged across that seam here.)
pub(crate) fn runs(starts: &[Start], ok: impl Fn(&Start) -> bool) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut cur: Vec<usize> = Vec::new();
    for (i, s) in starts.iter().enumerate() {
        let adjacent = cur.last().is_some_and(|&j| {
            let p = &starts[j];
            p.arc == s.arc && p.branch == s.branch && p.index + 1 == s.index
        });
        if !adjacent && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        if ok(s) {
            cur.push(i);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The end of a run at grid sample `s` towards `dir` (−1: smaller φ0), refined by bisection
/// on `φ0` between `s` (where `ok`) and its grid neighbour (where not) to
/// [`REFINE_TOLERANCE`]; `s` itself when the neighbour is off the arc or out of reach.
pub(crate) fn refine_end(
    pose: &Pose,
    screen: &Screen,
    starts: &[Start],
    s: &Start,
    dir: i32,
    current: &[f64; 4],
    ok: impl Fn([f64; 4]) -> bool,
) -> [f64; 4] {
    let Ok(vm) = VmPose::new(screen.core.robot, pose) else { return s.y };
    let Some(out) = s.neighbour(starts, dir) else { return s.y };
    let end =
        bisect_boundary(s.phi0, s.phi0 + angle_diff(out.phi0, s.phi0), REFINE_TOLERANCE, |m| {
            Screen::start(&vm, m, s.branch, current).filter(|&y| ok(y))
        });
    end.value.unwrap_or(s.y)
}

/// The start half-way (in `φ0`) between two starts of one branch.
fn midpoint(
    screen: &Screen,
    pose: &Pose,
    current: &[f64; 4],
    a: &[f64; 4],
    b: &[f64; 4],
    branch: Branch,
) -> Option<[f64; 4]> {
    let vm = VmPose::new(screen.core.robot, pose).ok()?;
    Screen::start(&vm, 0.5 * (a[0] + b[0]), branch, current)
}
