//! The feasible start attitudes of a path (`ffsr feasible-attitudes`): for every base attitude
//! on the reachable arcs of the path's first pose `X_d(0)`, both elbow branches, the tracking
//! of the whole path from that start (the plan's tracking law and integrator, at a screening
//! step), its smallest `κ`, the first path time with `κ < κ0`, and whether it completes; the
//! ranges of base attitudes that keep `κ ≥ κ0` over the whole path, their ends refined by
//! bisection.
//!
//! This is the look-ahead method's view of the path ([`super::Method::Lookahead`], see
//! `planner/lookahead.rs`): with exact tracking the motion is fixed by its start, so `κ(τ)` is
//! a function of `(φ0, branch)` at `X_d(0)`. Nanos & Papadopoulos (IEEE T-AES 51(3), 2015)
//! compute such ranges of initial spacecraft attitudes for base actuators; here a
//! quasi-self-motion reaches any of them with the manipulator alone.

use super::engine::{Core, Law};
use super::lookahead::{self, Reach, Screen, Start, runs};
use super::{Joints, LookaheadOptions, Method, Record, Scenario, Stop, validate};
use crate::angle::{angle_diff, wrap_pi};
use crate::error::{Error, show_number};
use crate::ik::{Branch, VmPose};
use crate::kinematics::{Pose, State};
use crate::no_qsm::{Arc, reachable_base_attitudes};
use crate::numeric::bisect_boundary;
use crate::par::*;
use std::f64::consts::PI;

/// Accepted grid steps over base attitudes, ° (the work budget, with [`MAX_SCREEN_WORK`]).
pub const FEASIBLE_STEP_RANGE_DEG: (f64, f64) = (0.01, 10.0);
/// Most integration steps of one screening: grid samples (both branches) times the steps of
/// the path at the screening step (5e7 ≈ 20 s of one core).
pub const MAX_SCREEN_WORK: f64 = 5e7;
/// Default bisection tolerance of the interval ends, rad (1e-6°).
pub const DEFAULT_TOLERANCE: f64 = 1e-6 * PI / 180.0;

/// Settings of [`feasible_attitudes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibleOptions {
    /// Grid step over base attitudes, rad.
    pub step: f64,
    /// Integration step of the simulated tracking, s; `None`: the look-ahead method's
    /// screening step (the scenario's lookahead `screen_dt`, else 10 ms), or the scenario's
    /// own step when that is coarser.
    pub dt: Option<f64>,
    /// Bisection tolerance of the interval ends, rad (default 1e-6°).
    pub tolerance: f64,
}

impl Default for FeasibleOptions {
    /// 1° grid, the lookahead screening step, ends to 1e-6°.
    fn default() -> FeasibleOptions {
        FeasibleOptions { step: 1f64.to_radians(), dt: None, tolerance: DEFAULT_TOLERANCE }
    }
}

/// The simulated tracking from one start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibleSample {
    /// The elbow branch of the start.
    pub branch: Branch,
    /// `φ0` on the arc's parameterization (from the arc's start, may exceed π), rad.
    pub base_attitude: f64,
    /// Smallest `κ` over the tracked part (the whole path when it completes).
    pub min_kappa: f64,
    /// First path time with `κ < κ0`, s.
    pub first_below: Option<f64>,
    /// The whole path is tracked: no singular blow-up (`κ < 1e-3`, a sign change of
    /// `det J_g`, rates above 1e4 °/s), no joint leaves its range, the desired path stays in the
    /// workspace, and (without acceleration or torque limits, where the path clock does not
    /// slow down) no joint rate exceeds the limit.
    pub completes: bool,
    /// Path time where the simulated tracking ended (the path's duration when it completes).
    pub tracked_until: f64,
}

impl FeasibleSample {
    /// Completes with `κ ≥ κ0` throughout.
    pub fn feasible(&self) -> bool {
        self.completes && self.first_below.is_none()
    }
}

/// A range of feasible start attitudes on one branch, rad (on the arc's parameterization:
/// `start ≤ end`, `end` may exceed π; a range across the seam of a full circle has its start
/// below and end above it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibleInterval {
    /// The elbow branch.
    pub branch: Branch,
    /// Lowest feasible `φ0`, rad.
    pub start: f64,
    /// Highest feasible `φ0`, rad.
    pub end: f64,
    /// Whether `start` was refined by bisection (not at the end of an arc).
    pub start_refined: bool,
    /// Whether `end` was refined by bisection.
    pub end_refined: bool,
    /// The grid start with the largest smallest `κ`, rad.
    pub best_attitude: f64,
    /// That largest smallest `κ` over the path.
    pub best_min_kappa: f64,
}

/// A start of the path: the current state, or the one the look-ahead method chooses.
#[derive(Debug, Clone, PartialEq)]
pub struct StartChoice {
    /// The state (unwrapped towards the current one).
    pub state: State,
    /// Its elbow branch.
    pub branch: Branch,
    /// `φ0` on the arcs' parameterization (as [`FeasibleSample::base_attitude`]), rad.
    pub base_attitude: f64,
    /// Its simulated tracking.
    pub sample: FeasibleSample,
    /// Whether it needs a reconfiguration (false: the current state is kept).
    pub reconfigure: bool,
}

/// The result of [`feasible_attitudes`].
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibleAttitudes {
    /// `κ0` (the scenario method's threshold, else 0.05).
    pub threshold: f64,
    /// Grid step of the screening over base attitudes, rad.
    pub step: f64,
    /// Integration step of the simulated tracking, s.
    pub dt: f64,
    /// Bisection tolerance on the interval ends, rad.
    pub tolerance: f64,
    /// `X_d(0)`.
    pub pose: Pose,
    /// The reachable arcs of `X_d(0)`.
    pub arcs: Vec<Arc>,
    /// Every grid start, positive branch first, in arc and grid order.
    pub samples: Vec<FeasibleSample>,
    /// The feasible ranges, positive branch first, by start.
    pub intervals: Vec<FeasibleInterval>,
    /// The scenario's initial state.
    pub current: StartChoice,
    /// The look-ahead method's start (the scenario's lookahead parameters, else the paper's).
    pub chosen: StartChoice,
}

impl FeasibleAttitudes {
    /// Total length of the feasible ranges of one branch, rad.
    pub fn feasible_length(&self, branch: Branch) -> f64 {
        self.intervals.iter().filter(|i| i.branch == branch).fold(0.0, |a, i| a + (i.end - i.start))
    }
}

/// The feasible start attitudes of `scenario`'s path (module docs). The scenario is checked
/// as for planning; the grid step must be in [`FEASIBLE_STEP_RANGE_DEG`], the integration step
/// in [`super::SCREEN_DT_RANGE_S`], the tolerance in `(0, step]`, and grid samples times
/// integration steps at most [`MAX_SCREEN_WORK`] (errors name the field: `step`, `dt`,
/// `tolerance`). Parallel over the grid (rayon); the result does not depend on the number of
/// threads.
pub fn feasible_attitudes(
    scenario: &Scenario,
    opts: &FeasibleOptions,
) -> Result<FeasibleAttitudes, Error> {
    let Scenario { robot, initial, path, options, .. } = scenario;
    let settings = ScreenSettings::of(scenario, opts, 0.0)?;
    let (threshold, dt, workspace_end, la) =
        (settings.threshold, settings.dt, settings.workspace_end, &settings.lookahead);
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0 && opts.tolerance <= opts.step) {
        return Err(Error::InvalidParameter {
            field: "tolerance".into(),
            message: format!("must be in (0, step] rad, got {}", show_number(opts.tolerance)),
        });
    }
    let duration = path.duration();
    let core = Core { robot, path, gain: options.feedback_gain, law: Law::Rmrc };
    let screen = Screen { core: &core, options, threshold, dt, workspace_end };
    let current_y =
        [initial.base_attitude, initial.joints[0], initial.joints[1], initial.joints[2]];
    let pose = robot.pose(initial);
    let arcs = reachable_base_attitudes(robot, &pose)?;
    let starts = lookahead::screen_fiber(&screen, &pose, 0.0, &current_y, opts.step, None)?;
    let mut order: Vec<&Start> = starts.iter().collect();
    // Positive branch first (the screening's order already is), then arc and grid order.
    order.sort_by_key(|s| (s.branch != Branch::Positive, s.arc, s.index));
    let samples: Vec<FeasibleSample> =
        order.iter().map(|s| sample(s.branch, s.phi0, &s.reach, duration)).collect();

    // The feasible runs, their ends refined.
    let vm = VmPose::new(robot, &pose)?;
    let ok = |y: [f64; 4]| screen.simulate(y, 0.0, Some(threshold)).clears();
    let mut found = runs(&starts, |s| s.reach.clears());
    merge_seam(&starts, &mut found);
    let ends: Vec<(usize, i32)> = found
        .iter()
        .enumerate()
        .flat_map(|(r, run)| {
            let whole = starts[run[0]].full && run.len() == starts[run[0]].count;
            if whole { Vec::new() } else { vec![(r, -1), (r, 1)] }
        })
        .collect();
    let refined: Vec<((usize, i32), Option<f64>)> = ends
        .par_iter()
        .map(|&(r, dir)| {
            let run = &found[r];
            let s = &starts[if dir < 0 { run[0] } else { *run.last().expect("a run") }];
            ((r, dir), refine(&vm, &starts, s, dir, &current_y, opts.tolerance, &ok))
        })
        .collect();
    let mut intervals = Vec::new();
    for (r, run) in found.iter().enumerate() {
        let (first, last) = (&starts[run[0]], &starts[*run.last().expect("a run")]);
        let end_of = |dir: i32, s: &Start| {
            refined
                .iter()
                .find(|(k, _)| *k == (r, dir))
                .and_then(|(_, v)| *v)
                .map_or((s.phi0, false), |v| (v, true))
        };
        let (mut start, start_refined) = end_of(-1, first);
        let (mut end, end_refined) = end_of(1, last);
        if first.full && run.len() == first.count {
            // The whole circle.
            start = -PI;
            end = PI;
        }
        // Across the seam of a full circle: the start below the end.
        while end < start {
            end += 2.0 * PI;
        }
        let best = run
            .iter()
            .map(|&i| &starts[i])
            .max_by(|a, b| a.reach.min_kappa.total_cmp(&b.reach.min_kappa))
            .expect("a run");
        intervals.push(FeasibleInterval {
            branch: first.branch,
            start,
            end,
            start_refined,
            end_refined,
            best_attitude: best.phi0,
            best_min_kappa: best.reach.min_kappa,
        });
    }
    intervals.sort_by(|a, b| {
        (a.branch != Branch::Positive)
            .cmp(&(b.branch != Branch::Positive))
            .then(a.start.total_cmp(&b.start))
    });

    // The current state and lookahead's choice.
    let full = |y: [f64; 4]| screen.simulate(y, 0.0, None);
    let branch_of = |y: &[f64; 4]| {
        if wrap_pi(y[2]) >= 0.0 { Branch::Positive } else { Branch::Negative }
    };
    let choice = |y: [f64; 4], reconfigure: bool| {
        let branch = branch_of(&y);
        let phi = on_arcs(&arcs, y[0]);
        StartChoice {
            state: lookahead::state_of(&y),
            branch,
            base_attitude: phi,
            sample: sample(branch, phi, &full(y), duration),
            reconfigure,
        }
    };
    let current = choice(current_y, false);
    let at = initial_record(robot, initial, path);
    let la_options = *options;
    let targets = lookahead::preparatory_targets(&core, la, &la_options, workspace_end, &at);
    let chosen = match targets.first() {
        Some(y) => choice(*y, true),
        None => current.clone(),
    };
    Ok(FeasibleAttitudes {
        threshold,
        step: opts.step,
        dt,
        tolerance: opts.tolerance,
        pose,
        arcs,
        samples,
        intervals,
        current,
        chosen,
    })
}

/// The screening's settings of a scenario (checked as [`feasible_attitudes`] documents), for
/// a screening of the path from path time `tau0`.
struct ScreenSettings {
    /// `κ0`.
    threshold: f64,
    /// Integration step, s.
    dt: f64,
    /// Path time from which the desired path is outside the workspace.
    workspace_end: Option<f64>,
    /// The scenario's lookahead method, else the paper's.
    lookahead: Method,
}

impl ScreenSettings {
    fn of(scenario: &Scenario, opts: &FeasibleOptions, tau0: f64) -> Result<ScreenSettings, Error> {
        let Scenario { robot, initial, path, method, options, .. } = scenario;
        // The screening is the three-link robot's (the fiber of a pose in closed form).
        robot.require_three_links()?;
        let leaves = validate(robot, crate::task::Task::Pose, initial, path, method, options)?;
        let bad = |field: &str, message: String| {
            Err(Error::InvalidParameter { field: field.into(), message })
        };
        let (s0, s1) = FEASIBLE_STEP_RANGE_DEG;
        let deg = opts.step.to_degrees();
        if !(deg.is_finite() && deg >= s0 * (1.0 - 1e-9) && deg <= s1 * (1.0 + 1e-9)) {
            return bad("step", format!("must be in [{s0}, {s1}]°, got {}°", show_number(deg)));
        }
        let la = match method {
            Method::Lookahead(_) => method.clone(),
            _ => Method::paper("lookahead").expect("lookahead is a method"),
        };
        let Method::Lookahead(LookaheadOptions { screen_dt, .. }) = la else { unreachable!() };
        let dt = opts.dt.unwrap_or(screen_dt.max(options.step));
        let (d0, d1) = super::SCREEN_DT_RANGE_S;
        if !(dt.is_finite() && (d0..=d1).contains(&dt)) {
            return bad("dt", format!("must be in [{d0}, {d1}] s, got {}", show_number(dt)));
        }
        let duration = path.duration() - tau0;
        let samples_budget = 2.0 * (2.0 * PI / opts.step).ceil() + 2.0;
        let work = samples_budget * (duration / dt).ceil();
        if work > MAX_SCREEN_WORK {
            return bad(
                "step",
                format!(
                    "with dt = {dt} s over the {duration} s path gives {work:.3e} integration \
                     steps; at most {MAX_SCREEN_WORK:e} (the work budget): use a coarser step or dt"
                ),
            );
        }
        Ok(ScreenSettings {
            threshold: method.threshold().unwrap_or(super::PAPER_KAPPA0),
            dt,
            // The screening ends at the first unreachable sample.
            workspace_end: leaves.as_ref().and_then(Stop::workspace_tau),
            lookahead: la,
        })
    }
}

/// A configuration of a pose's fiber and the simulated tracking of the rest of the path from
/// it ([`fiber_futures`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FiberFuture {
    /// The configuration: `φ0` and `θ1, θ2` within π of the current state's, `θ3` closing its
    /// end-effector attitude exactly (a reconfiguration target).
    pub state: State,
    /// Its simulated tracking from the path time of the screening to the end of the path
    /// (`first_below` and `tracked_until` are path times).
    pub sample: FeasibleSample,
}

/// The fiber of `state`'s end-effector pose screened from path time `tau` (a trigger of a
/// plan of `scenario`: its state and `τ`): every configuration on the grid of base attitudes
/// `opts.step` (both elbow branches, every reachable arc), with its simulated tracking of the
/// rest of the path as [`feasible_attitudes`] simulates it from the path's start (the plan's
/// tracking law at the screening step, the screening's stops). In grid order, positive branch
/// first. The scenario and options are checked as for [`feasible_attitudes`] (`tolerance` is
/// not used); `tau` must be in `[0, duration]` and `state` a state of the robot (errors name
/// `tau`, `state`). Parallel over the grid; the result does not depend on the number of
/// threads.
pub fn fiber_futures(
    scenario: &Scenario,
    tau: f64,
    state: &State,
    opts: &FeasibleOptions,
) -> Result<Vec<FiberFuture>, Error> {
    let Scenario { robot, path, options, .. } = scenario;
    let duration = path.duration();
    if !(tau.is_finite() && (0.0..=duration).contains(&tau)) {
        return Err(Error::InvalidParameter {
            field: "tau".into(),
            message: format!("must be in [0, {}] s, got {}", duration, show_number(tau)),
        });
    }
    robot.check_state(state).map_err(|e| Error::InvalidArgument { what: format!("state: {e}") })?;
    let settings = ScreenSettings::of(scenario, opts, tau)?;
    let core = Core { robot, path, gain: options.feedback_gain, law: Law::Rmrc };
    let screen = Screen {
        core: &core,
        options,
        threshold: settings.threshold,
        dt: settings.dt,
        workspace_end: settings.workspace_end,
    };
    let current = [state.base_attitude, state.joints[0], state.joints[1], state.joints[2]];
    let starts =
        lookahead::screen_fiber(&screen, &robot.pose(state), tau, &current, opts.step, None)?;
    let mut order: Vec<&Start> = starts.iter().collect();
    order.sort_by_key(|s| (s.branch != Branch::Positive, s.arc, s.index));
    Ok(order
        .iter()
        .map(|s| FiberFuture {
            state: lookahead::state_of(&s.y),
            sample: sample(s.branch, s.phi0, &s.reach, duration),
        })
        .collect())
}

fn sample(branch: Branch, phi0: f64, r: &Reach, duration: f64) -> FeasibleSample {
    FeasibleSample {
        branch,
        base_attitude: phi0,
        min_kappa: r.min_kappa,
        first_below: r.first_below,
        completes: r.completes(),
        tracked_until: if r.completes() { duration } else { r.tau },
    }
}

/// A full circle's run that ends at its last sample and one that starts at its first are one
/// range across the seam at ±π: merged (the later one first).
fn merge_seam(starts: &[Start], runs: &mut Vec<Vec<usize>>) {
    let mut i = 0;
    while i < runs.len() {
        let last = &starts[*runs[i].last().expect("a run")];
        if last.full && last.index + 1 == last.count {
            let head = runs.iter().position(|r| {
                let f = &starts[r[0]];
                f.arc == last.arc && f.branch == last.branch && f.index == 0
            });
            if let Some(h) = head
                && h != i
            {
                let head = runs.remove(h);
                let i = if h < i { i - 1 } else { i };
                runs[i].extend(head);
            }
        }
        i += 1;
    }
}

/// The end of a feasible run at grid sample `s` towards `dir`, refined by bisection to
/// `tolerance` between `s` and its infeasible neighbour (`None` at the end of an arc: the arc
/// ends there).
fn refine(
    vm: &VmPose,
    starts: &[Start],
    s: &Start,
    dir: i32,
    current: &[f64; 4],
    tolerance: f64,
    ok: &(dyn Fn([f64; 4]) -> bool + Sync),
) -> Option<f64> {
    let out = s.neighbour(starts, dir)?;
    let end = bisect_boundary(s.phi0, s.phi0 + angle_diff(out.phi0, s.phi0), tolerance, |m| {
        Screen::start(vm, m, s.branch, current).filter(|&y| ok(y))
    });
    Some(end.inside)
}

/// `phi` (any turn) on the arcs' parameterization: in `[start, start + length]` of the arc that
/// holds it (else wrapped to `[−π, π)`).
fn on_arcs(arcs: &[Arc], phi: f64) -> f64 {
    for arc in arcs {
        let d = (phi - arc.start).rem_euclid(2.0 * PI);
        if d <= arc.length + 1e-12 {
            return arc.start + d;
        }
    }
    wrap_pi(phi)
}

/// The plan's initial record at `initial` (what the look-ahead choice starts from).
fn initial_record(
    robot: &crate::model::Robot,
    initial: &State,
    path: &crate::path::DesiredPath,
) -> Record {
    let pose = robot.pose(initial);
    let desired = path.pose(0.0);
    Record {
        t: 0.0,
        tau: 0.0,
        phase: super::Phase::Track,
        base_attitude: initial.base_attitude,
        joints: Joints::new(&initial.joints),
        rates: Joints::new(&[0.0; 3]),
        base_rate: 0.0,
        pose,
        desired,
        error: [pose.attitude - desired.attitude, pose.x - desired.x, pose.y - desired.y],
        kappa: robot.kappa(initial).unwrap_or(0.0),
        damping: [0.0; 3],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::lookahead::{Reach, ReachEnd};

    fn start(index: usize, count: usize, clear: bool) -> Start {
        let phi0 = -PI + 2.0 * PI * index as f64 / count as f64;
        Start {
            arc: 0,
            index,
            count,
            full: true,
            branch: Branch::Positive,
            phi0,
            y: [phi0, 0.0, 0.0, 0.0],
            reach: Reach {
                tau: 1.0,
                min_kappa: 0.1,
                first_below: (!clear).then_some(0.5),
                over_rate: None,
                end: ReachEnd::Completed,
                pause: None,
            },
        }
    }

    /// On a full circle a feasible range across ±π is one range: the run at the end of the grid
    /// and the one at its start are merged, in that order.
    #[test]
    fn runs_across_the_seam_are_one() {
        let clear = [true, true, false, false, true, true];
        let starts: Vec<Start> = (0..6).map(|i| start(i, 6, clear[i])).collect();
        let mut found = runs(&starts, |s| s.reach.clears());
        assert_eq!(found, vec![vec![0, 1], vec![4, 5]]);
        merge_seam(&starts, &mut found);
        assert_eq!(found, vec![vec![4, 5, 0, 1]]);
        // A run inside the circle is left alone.
        let clear = [false, true, true, false, false, false];
        let starts: Vec<Start> = (0..6).map(|i| start(i, 6, clear[i])).collect();
        let mut found = runs(&starts, |s| s.reach.clears());
        merge_seam(&starts, &mut found);
        assert_eq!(found, vec![vec![1, 2]]);
    }

    #[test]
    fn attitudes_map_onto_the_arcs() {
        let deg = f64::to_radians;
        // An arc from 170° over 40°: −170° is 190° on it, 175° is 175°.
        let arc = Arc { start: deg(170.0), length: deg(40.0) };
        let on = on_arcs(&[arc], deg(-170.0));
        assert!((on - deg(190.0)).abs() < 1e-12, "{}", on.to_degrees());
        let on = on_arcs(&[arc], deg(175.0) + 2.0 * PI);
        assert!((on - deg(175.0)).abs() < 1e-12, "{}", on.to_degrees());
        // Off every arc: wrapped to (−π, π].
        assert!((on_arcs(&[arc], deg(450.0)) - deg(90.0)).abs() < 1e-12);
    }
}
