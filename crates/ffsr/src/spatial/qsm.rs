//! Quasi-self-motion for spatial free-floating robots (`qsm`, `lookahead`): exact tracking
//! (RMRC with `J_g⁻¹`, no damping) that pauses the path before `κ = |det J_g|` would fall
//! below `κ0` and reconfigures to another configuration of the same end-effector pose.
//!
//! **At a trigger** (the next step would have `κ < κ0`, or with `rate_trigger` a joint rate
//! above its limit), at the state `(R0_S, θ_S)` with end-effector pose `S`:
//! 1. the fiber of `S` is sampled around `R0_S` on both signs of `det J_g`
//!    ([`super::fiber`]), within `max_rotation` of base rotation — a bounded radius: the
//!    global max-κ configuration of a 3-D fiber lies far away (150° on the UR5 example) and
//!    its loop would be long, so it is never sought;
//! 2. the points with `κ ≥ κ0 + margin` are candidates; the target rule picks among them:
//!    - `nearest` (default) and `lookahead`: ranked by the straight-line attitude deficit (the
//!      angle between the attitude the straight joint line `θ_S → θ*` reaches and `R0*`: the
//!      rotation the loop must add), each screened in that order by simulating the rest of
//!      the path by exact RMRC at `screen_dt` (kept if `κ ≥ κ0 + margin` and, with the rate
//!      trigger, every rate within its limit throughout); the first `loops` kept ones are
//!      solved and the shortest loop wins. With none kept, `nearest` takes the cheapest
//!      candidates unscreened (the plan may trigger again), `lookahead` stops
//!      ([`Stop::NoClearTarget`], class `no_escape`); no candidate at all is
//!      [`Stop::NoEscape`];
//!    - `max_kappa`: the largest `κ` within `max_rotation`;
//! 3. the loop ([`super::qsm_loop`]) is solved to the target and timed to the joint-rate
//!    limits; it is recorded at the plan's step (phase `reconfigure`, path time paused) and
//!    the end-effector closure checked (≤ [`CLOSURE_TOLERANCE`]). Tracking resumes from the
//!    reached state.
//!
//! `lookahead` first screens the initial state over the whole path; if it does not stay at
//! `κ ≥ κ0`, it reconfigures at `τ = 0` to a screened target that does (when one exists),
//! then tracks as `qsm`.
//!
//! Requirements: 6 revolute joints (`J_g` square) and a joint-rate limit for every joint
//! (the scenario's `max_joint_rate` or the URDF `<limit velocity>`): the loops are timed to
//! them.

use super::fiber::{FiberPoint, FiberSampling, det_jg, fiber_points};
use super::kinematics::Core;
use super::model::SpatialRobot;
use super::qsm_loop::{
    LoopOptions, LoopPath, SolvedLoop, limited_time_law, loop_rotation, magnus6_step, rate_demand,
    solve_loop,
};
use super::tracking::{
    Config, Discrete, Log, SpatialTracker, TRACKING_TOLERANCE_M, TRACKING_TOLERANCE_RAD, Tracking,
    TrackingRecord, TrackingScenario, Triggers, frames,
};
use crate::error::Error;
use crate::planner::engine::{self, After, At, AtOf, Failed, Flow, Grid, Keeper, Step, Walk};
use crate::planner::{Integrator, MAX_RECONFIGURATIONS, MAX_RECORDS, Phase, Stop, Target, Trigger};
use crate::reconfigure::TimeScaling;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// Largest end-effector closure error of a loop, m and rad.
pub const CLOSURE_TOLERANCE: f64 = 1e-9;
/// Most ray directions of the fiber sampling.
pub const MAX_DIRECTIONS: usize = 200;
/// Most fiber points one trigger may sample (directions × rays × roots).
pub const MAX_FIBER_POINTS: usize = 20_000;
/// Most candidates screened at one trigger.
pub const MAX_SCREENED: usize = 10_000;
/// Most loops solved at one trigger.
pub const MAX_LOOPS: usize = 10;
/// Range of the screening step, s.
pub const SCREEN_DT_RANGE_S: (f64, f64) = (1e-3, 0.1);
/// Range of the largest base rotation of the fiber sampling, degrees.
pub const MAX_ROTATION_RANGE_DEG: (f64, f64) = (0.5, 90.0);
/// Range of the continuation step along a ray, degrees.
pub const RADIUS_STEP_RANGE_DEG: (f64, f64) = (0.1, 10.0);
/// Roots the enumeration may find at the trigger attitude (the current joints and the flip
/// seeds: at most `1 + 2·6`).
const MAX_ROOTS: usize = 13;
/// Samples of the joint-range check along a loop.
const RANGE_SAMPLES: usize = 1000;
/// Intervals of the time-law table (Simpson per interval).
const TIME_GRID: usize = 4096;

/// Options of spatial `qsm` and `lookahead`. `Default`: `κ0 = 3e-3` (the UR5 example),
/// margin 2 % of it, rate trigger on, at most 20 reconfigurations, rate-optimal loops with 3
/// harmonics, target `nearest`, a fiber of 26 rays at 1° out to 24°, 20 ms screening of at
/// most 2000 candidates (a simulation that leaves the floor ends there), 3 loops solved per
/// trigger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialQsmOptions {
    /// `κ0`.
    pub threshold: f64,
    /// Margin above `κ0` that a target and its screened future must keep.
    pub margin: f64,
    /// Also trigger when the next step would take a joint rate above its limit.
    pub rate_trigger: bool,
    /// Most reconfigurations (1..=[`MAX_RECONFIGURATIONS`]).
    pub max_reconfigurations: usize,
    /// Time law of the loops.
    pub time_scaling: TimeScaling,
    /// Target rule.
    pub target: Target,
    /// Loop solver work (harmonics, quadrature steps, Newton and duration iterations).
    pub solver: LoopOptions,
    /// Ray directions of the fiber sampling (1..=[`MAX_DIRECTIONS`]).
    pub directions: usize,
    /// Continuation step along a ray, rad ([`RADIUS_STEP_RANGE_DEG`]).
    pub radius_step: f64,
    /// Largest base rotation of a target, rad ([`MAX_ROTATION_RANGE_DEG`]).
    pub max_rotation: f64,
    /// Screening step, s ([`SCREEN_DT_RANGE_S`]).
    pub screen_dt: f64,
    /// Most candidates screened per trigger (1..=[`MAX_SCREENED`]).
    pub screened: usize,
    /// Loops solved per trigger (1..=[`MAX_LOOPS`]); the shortest is taken.
    pub loops: usize,
}

impl Default for SpatialQsmOptions {
    fn default() -> SpatialQsmOptions {
        SpatialQsmOptions {
            threshold: 3e-3,
            margin: 6e-5,
            rate_trigger: true,
            max_reconfigurations: 20,
            time_scaling: TimeScaling::RateOptimal,
            target: Target::Nearest,
            solver: LoopOptions::default(),
            directions: 26,
            radius_step: 1f64.to_radians(),
            max_rotation: 24f64.to_radians(),
            screen_dt: 0.02,
            screened: 2000,
            loops: 3,
        }
    }
}

impl SpatialQsmOptions {
    /// Checks every field (the work-sizing ones against their budgets); errors name
    /// `method.<field>` (angles in degrees).
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |f: &str, m: String| {
            Err(Error::InvalidParameter { field: format!("method.{f}"), message: m })
        };
        let show = crate::error::show_number;
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return bad(
                "threshold",
                format!("must be a finite number > 0, got {}", show(self.threshold)),
            );
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad(
                "margin",
                format!("must be a finite number >= 0, got {}", show(self.margin)),
            );
        }
        if !(1..=MAX_RECONFIGURATIONS).contains(&self.max_reconfigurations) {
            return bad(
                "max_reconfigurations",
                format!(
                    "must be in [1, {MAX_RECONFIGURATIONS}], got {}",
                    self.max_reconfigurations
                ),
            );
        }
        self.solver.validate()?;
        if !(1..=MAX_DIRECTIONS).contains(&self.directions) {
            return bad(
                "directions",
                format!("must be in [1, {MAX_DIRECTIONS}], got {}", self.directions),
            );
        }
        let in_deg = |f: &str, v: f64, (lo, hi): (f64, f64)| {
            let d = v.to_degrees();
            if d.is_finite() && d >= lo * (1.0 - 1e-12) && d <= hi * (1.0 + 1e-12) {
                Ok(())
            } else {
                bad(f, format!("must be in [{lo}, {hi}] degrees, got {}", show(d)))
            }
        };
        in_deg("radius_step_deg", self.radius_step, RADIUS_STEP_RANGE_DEG)?;
        in_deg("max_rotation_deg", self.max_rotation, MAX_ROTATION_RANGE_DEG)?;
        let rays = (self.max_rotation / self.radius_step).floor() as usize;
        let points = rays * self.directions * MAX_ROOTS;
        if points > MAX_FIBER_POINTS {
            return bad(
                "directions",
                format!(
                    "× rays (max_rotation_deg / radius_step_deg = {rays}) × {MAX_ROOTS} roots = \
                     {points} fiber points, above the budget of {MAX_FIBER_POINTS}"
                ),
            );
        }
        let (d0, d1) = SCREEN_DT_RANGE_S;
        if !(self.screen_dt.is_finite() && self.screen_dt >= d0 && self.screen_dt <= d1) {
            return bad(
                "screen_dt",
                format!("must be in [{d0}, {d1}] s, got {}", show(self.screen_dt)),
            );
        }
        if !(1..=MAX_SCREENED).contains(&self.screened) {
            return bad(
                "screened",
                format!("must be in [1, {MAX_SCREENED}], got {}", self.screened),
            );
        }
        if !(1..=MAX_LOOPS).contains(&self.loops) {
            return bad("loops", format!("must be in [1, {MAX_LOOPS}], got {}", self.loops));
        }
        Ok(())
    }

    fn floor(&self) -> f64 {
        self.threshold + self.margin
    }

    fn sampling(&self) -> FiberSampling {
        FiberSampling {
            directions: self.directions,
            radius_step: self.radius_step,
            max_rotation: self.max_rotation,
        }
    }
}

/// One reconfiguration of a spatial plan.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialReconfiguration {
    /// Global start time, s.
    pub t_start: f64,
    /// Global end time, s.
    pub t_end: f64,
    /// `t_end − t_start`, s.
    pub duration: f64,
    /// Path time of the pause, s.
    pub tau: f64,
    /// What started it.
    pub trigger: Trigger,
    /// Base rotation to the target, rotation vector in world axes (`R0* = exp([r]ₓ) R0_S`), rad.
    pub rotation: Vector3<f64>,
    /// Base orientation at the start.
    pub base_start: UnitQuaternion<f64>,
    /// Target base orientation `R0*`.
    pub base_target: UnitQuaternion<f64>,
    /// Base orientation reached by the recorded loop.
    pub base_end: UnitQuaternion<f64>,
    /// Joints at the start `θ_S` (rad).
    pub joints_start: Vec<f64>,
    /// Joints at the end `θ*` (rad).
    pub joints_end: Vec<f64>,
    /// `κ` at the start.
    pub kappa_before: f64,
    /// `κ` at the end.
    pub kappa_after: f64,
    /// `det J_g` changed sign (the loop crossed the singular surface).
    pub sheet_change: bool,
    /// End-effector position closure `|p_e(end) − p_e(start)|`, m.
    pub closure_position: f64,
    /// End-effector orientation closure (angle), rad.
    pub closure_orientation: f64,
    /// Largest joint rate of the loop, rad/s.
    pub max_joint_rate: f64,
    /// Largest end-effector excursion from the start pose during the loop, m and rad.
    pub max_excursion: (f64, f64),
    /// Straight-line attitude deficit of the target, rad.
    pub deficit: f64,
    /// Sine harmonics of the loop.
    pub harmonics: usize,
    /// Constraint residual `|log(R0*ᵀ R0(1))|` of the solve, rad.
    pub residual: f64,
    /// Fiber points sampled.
    pub fiber_points: usize,
    /// Candidates (`κ ≥ κ0 + margin`).
    pub candidates: usize,
    /// Candidates screened.
    pub screened: usize,
    /// Screened candidates whose future stays clear.
    pub clear: usize,
    /// Whether the chosen target's screened future stays clear.
    pub future_clear: bool,
}

/// What a screening simulation checks: its step, the `κ` floor and (optionally) the rate
/// limits.
#[derive(Clone, Copy)]
struct Screen<'a> {
    dt: f64,
    floor: f64,
    limits: Option<&'a [f64]>,
}

/// The loop's records and report, or the stop.
type Reconfigured = Result<(Vec<TrackingRecord>, SpatialReconfiguration), Stop>;

/// A candidate with its ranking data.
struct Candidate {
    point: FiberPoint,
    deficit: f64,
    clear: bool,
}

/// The trigger state.
struct TriggerState<'a> {
    t: f64,
    tau: f64,
    q: &'a [f64],
    r0: UnitQuaternion<f64>,
    ee: Isometry3<f64>,
    kappa: f64,
    trigger: Trigger,
}

impl SpatialRobot {
    /// The rate limit of every joint (required by `qsm` and `lookahead`), rad/s.
    fn qsm_rate_limits(&self, s: &TrackingScenario) -> Result<Vec<f64>, Error> {
        (0..self.dof())
            .map(|i| {
                s.rate_limit(self, i).ok_or_else(|| Error::InvalidParameter {
                    field: "max_joint_rate_deg_s".into(),
                    message: format!(
                        "is needed by method {}: the reconfigurations are timed to the joint-rate \
                         limits (joint {} has no URDF <limit velocity> either)",
                        s.method.name(),
                        i + 1
                    ),
                })
            })
            .collect()
    }

    /// Simulates the rest of the path from `(q, r0)` at path time `tau` by exact RMRC at
    /// `dt`: whether every state keeps `κ ≥ floor`, the tracking tolerance and (when
    /// `limits` is given) every rate within its limit, with no stop. The simulation is the
    /// engine's walk ([`Screening`]) on a uniform grid of `⌈(T − τ)/dt⌉` steps.
    fn screen_future(
        &self,
        s: &TrackingScenario,
        tau: f64,
        q: &[f64],
        r0: &UnitQuaternion<f64>,
        screen: &Screen<'_>,
    ) -> Result<bool, Error> {
        let duration = s.path.duration();
        let m = ((duration - tau) / screen.dt).ceil().max(0.0) as usize;
        let h = if m > 0 { (duration - tau) / m as f64 } else { 0.0 };
        let grid = Grid { tau0: tau, step: h, n: m, end: tau + h * m as f64 };
        let walk = Walk { grid, integrator: Integrator::Rk4, resolve: true, workspace_end: None };
        let tracker = SpatialTracker::new(self, s);
        let y = Config { q: q.to_vec(), r0: *r0 };
        let e = tracker.eval(&y, tau)?;
        let mut keeper = Screening { screen, n: self.dof(), clear: false, fault: None };
        engine::walk(&tracker, &walk, At { k: 0, tau, y, e }, &mut keeper);
        match keeper.fault {
            Some(error) => Err(error),
            None => Ok(keeper.clear),
        }
    }

    /// Tracks with `qsm` (`lookahead = false`) or `lookahead` (module docs).
    pub(super) fn track_qsm(
        &self,
        s: &TrackingScenario,
        o: &SpatialQsmOptions,
        lookahead: bool,
    ) -> Result<Tracking, Error> {
        let n = self.dof();
        let steps = s.validate(self)?;
        if n != 6 || self.prismatic.iter().any(|p| *p) {
            return Err(Error::InvalidArgument {
                what: format!(
                    "method {} needs a robot with 6 revolute joints (a square J_g), this one has {n} \
                     joints{}",
                    s.method.name(),
                    if self.prismatic.iter().any(|p| *p) { " with prismatic ones" } else { "" }
                ),
            });
        }
        let limits = self.qsm_rate_limits(s)?;
        if let Some(stop) = self.first_unreachable(s, steps) {
            // Before the preparatory reconfiguration and any trigger: none is spent on a path
            // that leaves the workspace.
            return self.unreachable_run(s, stop);
        }
        let walk = SpatialRobot::tracking_walk(s, steps);
        let h = walk.grid.step;
        let last = steps;
        let rate_limits = o.rate_trigger.then_some(limits.as_slice());
        let tracker = SpatialTracker::new(self, s);
        let mut y = Config { q: s.joints.clone(), r0: s.base_orientation };
        let mut log = Log::new(last + 1);
        if lookahead
            && !self.screen_future(
                s,
                0.0,
                &y.q,
                &y.r0,
                &Screen { dt: o.screen_dt, floor: o.threshold, limits: rate_limits },
            )?
        {
            let e = tracker.eval(&y, 0.0)?;
            let at = TriggerState {
                t: 0.0,
                tau: 0.0,
                q: &y.q,
                r0: y.r0,
                ee: e.ee,
                kappa: e.kappa,
                trigger: Trigger::Preparatory,
            };
            let prep = SpatialQsmOptions { target: Target::Lookahead, ..*o };
            // No clear target: no preparatory reconfiguration (qsm's triggers handle the path).
            if let Ok((records, rec)) = self.reconfigure(s, &prep, &limits, &at, h)? {
                log.offset += rec.duration;
                y = Config { q: rec.joints_end.clone(), r0: rec.base_end };
                log.out.records.extend(records);
                log.out.reconfigurations.push(rec);
            }
        }
        let e = tracker.eval(&y, 0.0)?;
        let triggers = Reconfigures { robot: self, tracker: &tracker, o, limits: &limits, h, last };
        let mut keeper = Discrete { s, robot: self, log, triggers };
        engine::walk(&tracker, &walk, At { k: 0, tau: 0.0, y, e }, &mut keeper);
        keeper.log.finish()
    }

    /// Plans and records one reconfiguration at `at`: the loop's records (phase
    /// `reconfigure`, after the trigger record up to the one before tracking resumes) and
    /// its report, or the stop.
    fn reconfigure(
        &self,
        s: &TrackingScenario,
        o: &SpatialQsmOptions,
        limits: &[f64],
        at: &TriggerState<'_>,
        h: f64,
    ) -> Result<Reconfigured, Error> {
        let points = fiber_points(self, &at.ee, &at.r0, at.q, &o.sampling());
        let best_kappa = points.iter().map(|p| p.kappa).fold(at.kappa, f64::max);
        let in_ranges = |q: &[f64]| {
            s.limits
                .iter()
                .zip(q)
                .all(|(l, v)| l.range.is_none_or(|(lo, hi)| (lo..=hi).contains(v)))
        };
        let fiber_count = points.len();
        let mut cands: Vec<Candidate> = points
            .into_iter()
            .filter(|p| p.kappa >= o.floor() && in_ranges(&p.joints))
            .map(|point| Candidate { point, deficit: 0.0, clear: false })
            .collect();
        let candidate_count = cands.len();
        let no_escape = Stop::NoEscape { t: at.t, tau: at.tau, best_kappa, threshold: o.threshold };
        if cands.is_empty() {
            return Ok(Err(no_escape));
        }
        let rate_limits = o.rate_trigger.then_some(limits);
        let mut screened = 0;
        let mut clear = 0;
        // The loops are solved in the ranked order; a candidate whose loop does not converge,
        // leaves a joint range or (when declared) the excursion bound gives way to the next
        // one, until `loops` loops are kept or `LOOP_ATTEMPTS_PER_LOOP × loops` are tried.
        let mut tries = LoopTries::new(o.loops);
        let cx = TryContext { robot: self, s, o, limits, at, h };
        match o.target {
            Target::MaxKappa => {
                cands.sort_by(|a, b| b.point.kappa.total_cmp(&a.point.kappa));
                let mut ranked = cands.into_iter();
                for c in ranked.by_ref() {
                    if tries.done() {
                        break;
                    }
                    tries.attempt(&cx, c)?;
                }
                if tries.kept.is_empty() {
                    // The best κ lies at the sampled radius, where loops are longest and may not
                    // converge: the rest by increasing base rotation, the reachable best first.
                    let mut rest: Vec<Candidate> = ranked.collect();
                    rest.sort_by(|a, b| {
                        a.point.rotation.norm().total_cmp(&b.point.rotation.norm())
                    });
                    tries.attempts = 0;
                    for c in rest {
                        if tries.done() {
                            break;
                        }
                        tries.attempt(&cx, c)?;
                    }
                }
            }
            Target::Nearest | Target::Lookahead => {
                for c in cands.iter_mut() {
                    let line = LoopPath {
                        start: at.q.to_vec(),
                        delta: c.point.joints.iter().zip(at.q).map(|(a, b)| a - b).collect(),
                        coeffs: Vec::new(),
                    };
                    let reached = at.r0 * loop_rotation(self, &line, 8);
                    c.deficit = reached.angle_to(&c.point.base);
                }
                cands.sort_by(|a, b| {
                    a.deficit
                        .total_cmp(&b.deficit)
                        .then(a.point.rotation.norm().total_cmp(&b.point.rotation.norm()))
                });
                let mut rest = Vec::new();
                let mut ranked = cands.into_iter();
                for mut c in ranked.by_ref() {
                    if tries.done() {
                        rest.push(c);
                        break;
                    }
                    if screened < o.screened {
                        screened += 1;
                        let screen =
                            Screen { dt: o.screen_dt, floor: o.floor(), limits: rate_limits };
                        if self.screen_future(s, at.tau, &c.point.joints, &c.point.base, &screen)? {
                            c.clear = true;
                            clear += 1;
                            tries.attempt(&cx, c)?;
                            continue;
                        }
                    }
                    rest.push(c);
                }
                rest.extend(ranked);
                if clear == 0 && o.target == Target::Lookahead {
                    return Ok(Err(Stop::NoClearTarget {
                        t: at.t,
                        tau: at.tau,
                        candidates: candidate_count,
                        screened,
                        floor: o.floor(),
                    }));
                }
                if tries.kept.is_empty() && o.target == Target::Nearest {
                    // No clear future (or none reachable by a loop): the cheapest unscreened.
                    tries.attempts = 0;
                    for c in rest {
                        if tries.done() {
                            break;
                        }
                        tries.attempt(&cx, c)?;
                    }
                }
            }
        }
        let chosen = match tries.best() {
            Ok(chosen) => chosen,
            Err(cause) => return Ok(Err(cause.stop(at, &s.declared))),
        };
        let (records, rec) = chosen;
        let rec = SpatialReconfiguration {
            fiber_points: fiber_count,
            candidates: candidate_count,
            screened,
            clear,
            ..rec
        };
        Ok(Ok((records, rec)))
    }

    /// Records the loop at the plan's step `h` (the duration rounded up to a whole number of
    /// steps, the time law slowed by that factor).
    fn record_loop(
        &self,
        s: &TrackingScenario,
        limits: &[f64],
        at: &TriggerState<'_>,
        h: f64,
        (l, c, law): &(SolvedLoop, Candidate, LoopLaw),
    ) -> (Vec<TrackingRecord>, SpatialReconfiguration) {
        let samples = ((law.total() / h) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let duration = samples as f64 * h;
        let stretch = duration / law.total();
        let desired = s.path.sample(at.tau).pose;
        let mut core = Core::ZERO;
        let (mut q, mut qp) = (vec![0.0; 6], vec![0.0; 6]);
        let mut r0 = at.r0;
        let mut s_prev = 0.0;
        let mut records = Vec::with_capacity(samples);
        let mut max_rate: f64 = 0.0;
        let mut excursion = (0.0f64, 0.0f64);
        for j in 1..=samples {
            let (sj, speed) = if j == samples {
                (1.0, 0.0)
            } else {
                law.state(&l.path, limits, j as f64 * h / stretch)
            };
            // Magnus-6 in substeps of at most 1/RECORD_MAGNUS_STEPS of the loop parameter
            // (a coarse plan step spans more of the loop than the constraint's quadrature
            // step, and the closure must hold to 1e-9 whatever the step).
            let m = ((sj - s_prev) * RECORD_MAGNUS_STEPS as f64).ceil().max(1.0) as usize;
            let ds = (sj - s_prev) / m as f64;
            for i in 0..m {
                let s0 = s_prev + i as f64 * ds;
                r0 *= UnitQuaternion::from_scaled_axis(magnus6_step(
                    self, &mut core, &l.path, s0, ds,
                ));
            }
            s_prev = sj;
            if j == samples {
                break;
            }
            l.path.eval(sj, &mut q, &mut qp);
            let speed = speed / stretch;
            let rates: Vec<f64> = qp.iter().map(|v| v * speed).collect();
            max_rate = rates.iter().fold(max_rate, |m, v| m.max(v.abs()));
            // The joints are finite and 6 of them (checked at the start of the plan).
            self.fill(&q, &mut core).expect("joints of a loop");
            let (base, ee) = frames(self, &core, &r0);
            excursion.0 =
                excursion.0.max((ee.translation.vector - at.ee.translation.vector).norm());
            excursion.1 = excursion.1.max(ee.rotation.angle_to(&at.ee.rotation));
            records.push(TrackingRecord {
                t: at.t + j as f64 * h,
                tau: at.tau,
                phase: Phase::Reconfigure,
                joints: q.clone(),
                rates,
                base,
                ee,
                desired,
                kappa: core.kappa(),
                error_position: (desired.translation.vector - ee.translation.vector).norm(),
                error_orientation: desired.rotation.angle_to(&ee.rotation),
                damping: 0.0,
            });
        }
        let end = c.point.joints.clone();
        self.fill(&end, &mut core).expect("joints of a loop");
        let det_after = det_jg(&core);
        let (_, ee) = frames(self, &core, &r0);
        self.fill(at.q, &mut core).expect("joints of a loop");
        let det_before = det_jg(&core);
        let rec = SpatialReconfiguration {
            t_start: at.t,
            t_end: at.t + duration,
            duration,
            tau: at.tau,
            trigger: at.trigger,
            rotation: c.point.rotation,
            base_start: at.r0,
            base_target: c.point.base,
            base_end: r0,
            joints_start: at.q.to_vec(),
            joints_end: end,
            kappa_before: at.kappa,
            kappa_after: det_after.abs(),
            sheet_change: det_after.signum() != det_before.signum(),
            closure_position: (ee.translation.vector - at.ee.translation.vector).norm(),
            closure_orientation: ee.rotation.angle_to(&at.ee.rotation),
            max_joint_rate: max_rate,
            max_excursion: excursion,
            deficit: c.deficit,
            harmonics: l.path.harmonics(),
            residual: l.residual,
            fiber_points: 0,
            candidates: 0,
            screened: 0,
            clear: 0,
            future_clear: c.clear,
        };
        (records, rec)
    }
}

/// Magnus steps per unit of the loop parameter at least when a loop is recorded
/// ([`SpatialRobot::record_loop`]); twice the default quadrature of the constraint.
const RECORD_MAGNUS_STEPS: usize = 256;

/// Loops tried per loop kept at a trigger at most.
pub const LOOP_ATTEMPTS_PER_LOOP: usize = 4;

/// Why no loop was kept at a trigger, the most telling failure first.
enum LoopFailure {
    /// Loops converged and kept the ranges but each left the declared excursion bound;
    /// the least excursion (m, rad).
    Excursion((f64, f64)),
    /// Loops converged but each left a joint range (the count and the last one's cause).
    Ranges(usize, Error),
    /// No loop converged, closed or could be timed (the last cause): a solver defect.
    Solver(Error),
}

impl LoopFailure {
    fn stop(self, at: &TriggerState<'_>, declared: &crate::planner::Limits) -> Stop {
        let (t, tau) = (at.t, at.tau);
        match self {
            LoopFailure::Excursion((m, rad)) => Stop::Excursion {
                t,
                tau,
                bound_m: declared.excursion_m,
                bound_rad: declared.excursion_rad,
                smallest: Some(crate::reconfigure::Excursion { position: m, attitude: rad }),
            },
            LoopFailure::Ranges(targets, cause) => Stop::JointRangePath { t, tau, targets, cause },
            LoopFailure::Solver(cause) => Stop::Solver { t, tau, cause },
        }
    }
}

/// What every loop tried at a trigger shares.
#[derive(Clone, Copy)]
struct TryContext<'a> {
    robot: &'a SpatialRobot,
    s: &'a TrackingScenario,
    o: &'a SpatialQsmOptions,
    /// The joint-rate limits, rad/s.
    limits: &'a [f64],
    at: &'a TriggerState<'a>,
    /// The plan's step, s.
    h: f64,
}

/// The loops tried at a trigger: each candidate's loop is solved, checked against the joint
/// ranges, timed, recorded at the plan's step and checked for closure (≤
/// [`CLOSURE_TOLERANCE`]) and the declared excursion bound; the shortest kept one wins.
struct LoopTries {
    loops: usize,
    attempts: usize,
    /// The kept loops with their unrounded durations (s, the ranking).
    kept: Vec<(f64, Vec<TrackingRecord>, SpatialReconfiguration)>,
    /// Loops that converged, and of them those inside the ranges.
    converged: usize,
    inside: usize,
    smallest_excursion: Option<(f64, f64)>,
    last_range: Option<Error>,
    last_solver: Option<Error>,
}

impl LoopTries {
    fn new(loops: usize) -> LoopTries {
        LoopTries {
            loops,
            attempts: 0,
            kept: Vec::new(),
            converged: 0,
            inside: 0,
            smallest_excursion: None,
            last_range: None,
            last_solver: None,
        }
    }

    /// `loops` loops kept, or the attempts spent.
    fn done(&self) -> bool {
        self.kept.len() >= self.loops || self.attempts >= LOOP_ATTEMPTS_PER_LOOP * self.loops
    }

    fn attempt(&mut self, x: &TryContext<'_>, c: Candidate) -> Result<(), Error> {
        let TryContext { robot, s, o, limits, at, h } = *x;
        self.attempts += 1;
        let need = at.r0.inverse() * c.point.base;
        let Some(l) = solve_loop(robot, at.q, &c.point.joints, &need, limits, &o.solver) else {
            self.last_solver = Some(Error::InvalidArgument {
                what: format!(
                    "the loop to the target {:.3}° of base rotation did not converge",
                    c.point.rotation.norm().to_degrees()
                ),
            });
            return Ok(());
        };
        self.converged += 1;
        let (mut q, mut qp) = (vec![0.0; 6], vec![0.0; 6]);
        let outside = (0..=RANGE_SAMPLES).find_map(|j| {
            l.path.eval(j as f64 / RANGE_SAMPLES as f64, &mut q, &mut qp);
            s.limits.iter().zip(&q).enumerate().find_map(|(i, (lim, v))| {
                lim.range.filter(|(lo, hi)| !(lo..=hi).contains(&v)).map(|_| (i, *v))
            })
        });
        if let Some((joint, angle)) = outside {
            self.last_range = Some(Error::InvalidArgument {
                what: format!(
                    "its loop takes joint {} to {:.3}°, outside its URDF range",
                    joint + 1,
                    angle.to_degrees()
                ),
            });
            return Ok(());
        }
        self.inside += 1;
        let law = match LoopLaw::new(robot, &l.path, limits, o.time_scaling, s) {
            Ok(law) => law,
            Err(e) => {
                self.last_solver = Some(e);
                return Ok(());
            }
        };
        let total = law.total();
        let (records, rec) = robot.record_loop(s, limits, at, h, &(l, c, law));
        if !(rec.closure_position <= CLOSURE_TOLERANCE
            && rec.closure_orientation <= CLOSURE_TOLERANCE)
        {
            self.last_solver = Some(Error::InvalidArgument {
                what: format!(
                    "the loop does not close: {:e} m, {:e} rad",
                    rec.closure_position, rec.closure_orientation
                ),
            });
            return Ok(());
        }
        let (m, rad) = rec.max_excursion;
        let over = s.declared.excursion_m.is_some_and(|b| m > b)
            || s.declared.excursion_rad.is_some_and(|b| rad > b);
        if over {
            let e = self.smallest_excursion.get_or_insert((m, rad));
            *e = (e.0.min(m), e.1.min(rad));
            return Ok(());
        }
        self.kept.push((total, records, rec));
        Ok(())
    }

    /// The shortest kept loop, or why there is none.
    fn best(self) -> Result<(Vec<TrackingRecord>, SpatialReconfiguration), LoopFailure> {
        let none = || Error::InvalidArgument { what: "no loop".into() };
        let best = self.kept.into_iter().reduce(|a, b| if b.0 < a.0 { b } else { a });
        match best {
            Some((_, records, rec)) => Ok((records, rec)),
            None => Err(match (self.smallest_excursion, self.inside, self.converged) {
                (Some(e), _, _) => LoopFailure::Excursion(e),
                (None, 0, n) if n > 0 => {
                    LoopFailure::Ranges(n, self.last_range.unwrap_or_else(none))
                }
                _ => LoopFailure::Solver(self.last_solver.unwrap_or_else(none)),
            }),
        }
    }
}

/// The screening's keeper ([`SpatialRobot::screen_future`]): the future is clear when the
/// walk reaches the path's end with every state at `κ ≥ floor`, finite, within the rate
/// limits (when given) and the tracking tolerance, and no step stopped.
struct Screening<'s, 'a> {
    screen: &'s Screen<'a>,
    n: usize,
    clear: bool,
    fault: Option<Error>,
}

impl<'t> Keeper<SpatialTracker<'t>> for Screening<'_, '_> {
    fn point(&mut self, at: &mut AtOf<SpatialTracker<'t>>) -> Flow {
        let (e, n) = (&at.e, self.n);
        let Screen { floor, limits, .. } = *self.screen;
        let d = &e.desired;
        let ep = (d.pose.translation.vector - e.ee.translation.vector).norm();
        let er = d.pose.rotation.angle_to(&e.ee.rotation);
        let over = |l: &[f64]| (0..n).any(|i| e.qd[i].abs() > l[i]);
        if !(e.kappa >= floor && e.finite(n))
            || limits.is_some_and(over)
            || !(ep <= TRACKING_TOLERANCE_M && er <= TRACKING_TOLERANCE_RAD)
        {
            return Flow::End;
        }
        Flow::Go
    }
    fn end(&mut self, _: &AtOf<SpatialTracker<'t>>) {
        self.clear = true;
    }
    fn workspace(&mut self, _: &AtOf<SpatialTracker<'t>>, _: f64) {}
    fn failed(&mut self, _: &AtOf<SpatialTracker<'t>>, _: f64, why: Failed<Error>) {
        if let Failed::Fault(error) = why {
            self.fault = Some(error);
        }
    }
    fn moved(
        &mut self,
        at: &mut AtOf<SpatialTracker<'t>>,
        step: &Step<SpatialTracker<'t>>,
    ) -> After {
        // A step over the singular surface does not keep κ ≥ floor between its ends.
        if step.range_exit.is_some() || at.e.unresolved(&step.e) {
            After::End
        } else {
            After::Accept
        }
    }
}

/// The triggers of `qsm` and `lookahead` (module docs): the step's end has `κ < κ0` (or a
/// NaN κ), or with `rate_trigger` a rate above its limit (or NaN); then, within the cap, a
/// reconfiguration from the step's start, after which the same path time is tracked again
/// from the reached state.
struct Reconfigures<'a, 't> {
    robot: &'a SpatialRobot,
    tracker: &'a SpatialTracker<'t>,
    o: &'a SpatialQsmOptions,
    /// The joint-rate limits, rad/s.
    limits: &'a [f64],
    /// The plan's step, s.
    h: f64,
    /// The last tracked grid index.
    last: usize,
}

impl Triggers for Reconfigures<'_, '_> {
    fn moved(
        &mut self,
        log: &mut Log,
        at: &mut AtOf<SpatialTracker<'_>>,
        step: &Step<SpatialTracker<'_>>,
    ) -> After {
        let (o, limits, n) = (self.o, self.limits, self.robot.dof());
        let (tau, t) = (at.tau, at.tau + log.offset);
        let e1 = &step.e;
        // A step over the singular surface or too coarse for the motion beside a singularity
        // ([`Eval::unresolved`]): a κ trigger too.
        let trigger = if e1.kappa.is_nan() || e1.kappa < o.threshold || at.e.unresolved(e1) {
            Trigger::Kappa
        } else if o.rate_trigger && (0..n).any(|i| e1.qd[i].is_nan() || e1.qd[i].abs() > limits[i])
        {
            Trigger::Rate
        } else {
            return After::Accept;
        };
        let out = &mut log.out;
        if out.reconfigurations.len() >= o.max_reconfigurations {
            out.stop = Some(Stop::ReconfigurationLimit {
                t,
                kappa: e1.kappa,
                threshold: o.threshold,
                count: out.reconfigurations.len(),
            });
            return After::End;
        }
        let trig = TriggerState {
            t,
            tau,
            q: &at.y.q,
            r0: at.y.r0,
            ee: at.e.ee,
            kappa: at.e.kappa,
            trigger,
        };
        let (mut records, rec) =
            match self.robot.reconfigure(self.tracker.s, o, limits, &trig, self.h) {
                Err(error) => {
                    log.fault = Some(error);
                    return After::End;
                }
                Ok(Err(stop)) => {
                    out.stop = Some(stop);
                    return After::End;
                }
                Ok(Ok(v)) => v,
            };
        if out.records.len() + records.len() + (self.last - at.k) > MAX_RECORDS {
            out.stop = Some(Stop::RecordBudget {
                t,
                duration: rec.duration,
                records: out.records.len(),
                budget: MAX_RECORDS,
            });
            return After::End;
        }
        log.offset += rec.duration;
        at.y = Config { q: rec.joints_end.clone(), r0: rec.base_end };
        out.records.append(&mut records);
        out.reconfigurations.push(rec);
        // The same path time again, from the reached state.
        match self.tracker.eval(&at.y, tau) {
            Ok(e) => {
                at.e = e;
                After::Again
            }
            Err(error) => {
                log.fault = Some(error);
                After::End
            }
        }
    }
}

/// The time law a loop is recorded at: the rate-limited one ([`TimeLaw`]) or, with a declared
/// acceleration or base-rate limit, the time-optimal one under them ([`limited_time_law`]).
enum LoopLaw {
    Rate(TimeLaw),
    Limited(crate::timelaw::TimeLaw),
}

impl LoopLaw {
    fn new(
        robot: &SpatialRobot,
        path: &LoopPath,
        limits: &[f64],
        scaling: TimeScaling,
        s: &TrackingScenario,
    ) -> Result<LoopLaw, Error> {
        if s.declared.clocked() {
            limited_time_law(robot, path, limits, &s.declared, &s.kept_efforts())
                .map(LoopLaw::Limited)
        } else {
            Ok(LoopLaw::Rate(TimeLaw::new(path, limits, scaling)))
        }
    }

    /// Duration, s (before rounding up to the plan's step).
    fn total(&self) -> f64 {
        match self {
            LoopLaw::Rate(l) => l.total,
            LoopLaw::Limited(l) => l.duration(),
        }
    }

    /// `(s, ds/dt)` at time `t` (before the stretch).
    fn state(&self, path: &LoopPath, limits: &[f64], t: f64) -> (f64, f64) {
        match self {
            LoopLaw::Rate(l) => {
                let s = l.s_at(path, limits, t);
                (s, l.speed(path, limits, s))
            }
            LoopLaw::Limited(l) => {
                let p = l.at(t);
                (p.s, p.speed)
            }
        }
    }
}

/// The time law of a loop: `dt/ds = g(s)` (rate-optimal: `max_i |θ'_i|/L_i`; uniform: the
/// largest `g` throughout), tabulated by Simpson per interval and inverted by Newton.
struct TimeLaw {
    scaling: TimeScaling,
    /// `t` at the grid points `k / TIME_GRID`.
    table: Vec<f64>,
    /// Total duration, s.
    total: f64,
    /// Uniform: the constant `dt/ds`.
    uniform: f64,
}

impl TimeLaw {
    fn new(path: &LoopPath, limits: &[f64], scaling: TimeScaling) -> TimeLaw {
        let m = TIME_GRID;
        let h = 1.0 / m as f64;
        let g = |s: f64| rate_demand(path, limits, s);
        match scaling {
            TimeScaling::RateOptimal => {
                let mut table = Vec::with_capacity(m + 1);
                let mut t = 0.0;
                table.push(0.0);
                for k in 0..m {
                    let s = k as f64 * h;
                    t += (g(s) + 4.0 * g(s + 0.5 * h) + g(s + h)) * h / 6.0;
                    table.push(t);
                }
                TimeLaw { scaling, table, total: t, uniform: 0.0 }
            }
            TimeScaling::Uniform => {
                // The largest g on a grid 4× finer than the table, with a small safety factor
                // for the peaks between the samples.
                let fine = 4 * m;
                let top = (0..=fine).map(|k| g(k as f64 / fine as f64)).fold(0.0, f64::max)
                    * (1.0 + 1e-6);
                TimeLaw { scaling, table: Vec::new(), total: top, uniform: top }
            }
        }
    }

    /// `ds/dt` at `s` (before the stretch).
    fn speed(&self, path: &LoopPath, limits: &[f64], s: f64) -> f64 {
        let g = match self.scaling {
            TimeScaling::RateOptimal => rate_demand(path, limits, s),
            TimeScaling::Uniform => self.uniform,
        };
        if g > 0.0 { 1.0 / g } else { 0.0 }
    }

    /// The `s` reached at time `t` (before the stretch).
    fn s_at(&self, path: &LoopPath, limits: &[f64], t: f64) -> f64 {
        match self.scaling {
            TimeScaling::Uniform => (t / self.total).clamp(0.0, 1.0),
            TimeScaling::RateOptimal => {
                let m = TIME_GRID;
                let h = 1.0 / m as f64;
                let k = (self.table.partition_point(|&v| v <= t).max(1) - 1).min(m - 1);
                let s0 = k as f64 * h;
                let g = |s: f64| rate_demand(path, limits, s);
                let g0 = g(s0);
                let part = |s: f64| (g0 + 4.0 * g(0.5 * (s0 + s)) + g(s)) * (s - s0) / 6.0;
                let span = self.table[k + 1] - self.table[k];
                let mut s = if span > 0.0 { s0 + h * (t - self.table[k]) / span } else { s0 };
                for _ in 0..6 {
                    let f = self.table[k] + part(s) - t;
                    let d = g(s);
                    if d.is_nan() || d <= 0.0 {
                        break;
                    }
                    s = (s - f / d).clamp(s0, s0 + h);
                }
                s
            }
        }
    }
}
