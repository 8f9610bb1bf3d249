//! Random planning cases — the project's benchmark of the methods (`ffsr study`).
//!
//! [`generate_case`] is a pure function of `(seed, index)`: a random three-link robot, a random
//! start state with `κ ≥ 2κ0` and a random desired path inside the workspace. [`run_case`]
//! plans one case with one method and measures the outcome ([`Outcome`]); [`summarize`]
//! aggregates the outcomes of one method. No I/O: the front end writes the files.
//!
//! # Determinism
//! Case `i` of seed `s` draws from its own ChaCha8 stream (`seed_from_u64(s)`, stream `i`),
//! and every number is derived from the raw 64-bit outputs by the formulas below (not by a
//! library distribution whose algorithm could change), so a case does not depend on how many
//! cases are generated, in which order, or on how many threads: the same seed gives the same
//! cases. The scenario inputs are kept in the units of the scenario file (degrees for angles),
//! and the library values are made from them exactly as the scenario parser does
//! (`deg.to_radians()`), so a case written as a scenario file replays bit for bit.
//!
//! # Robots
//! Base mass log-uniform in 50–5000 kg, a disc of radius log-uniform 0.3–2 m with inertia
//! `m r²/2 · f`, `f ∈ [0.5, 1.5]`, joint 1 at `r · [0.5, 1]` from its centre. Links: mass
//! log-uniform 5–300 kg, length log-uniform 0.5–8 m, CoM fraction 0.3–0.7, inertia
//! `m L²/12 · f` (slender rod times `f ∈ [0.5, 1.5]`). Values are rounded to 0.1 kg, 1 mm,
//! 0.001 and 0.001 kg m² so the files read well (the rounded values *are* the robot).
//!
//! # Start states and paths
//! The start is drawn uniformly (`θ2` kept 15°–165° from the stretched and folded arm) until
//! `κ ≥ 2κ0` and the start pose has quasi-self-motion. The desired path is built from a
//! straight joint-space motion `θ(s) = θ_s + s (θ_t − θ_s)`, `s ∈ [0, 1]`, with the base
//! attitude integrated along it (zero angular momentum, [`Robot::integrate_base_attitude`]):
//! the poses of that motion at `s = k/K` are the waypoints, so the path is one the robot can
//! follow. Two kinds of target (fixed by the case index, so every seed gets the same mix):
//! - [`Aim::Singular`] (indices `i mod 3 ∈ {0, 1}`): `θ_t` lies beyond the singular surface
//!   `M(θ1, θ2) = 0` ([`crate::singularity`]): `θ1` moves by up to ±30°, `θ2` goes to the
//!   nearest root of `M(θ1_t, ·)` and 25–60 % of that distance past it, and the joint motion
//!   must change the sign of `M` at `s ∈ [0.2, 0.85]`; plain RMRC on the path must go below
//!   `κ0/2` (see the probe below), so `none` goes below `κ0` in at least two thirds of the
//!   cases for any seed.
//! - [`Aim::Free`] (`i mod 3 = 2`): every joint moves by up to ±60°.
//!
//! Path shapes (cubic interpolation, `C²`, rest to rest): `i mod 3 = 0` waypoints (`K ∈ 3..=8`
//! knots), `i mod 3 = 1` a straight line in pose space to the end pose (one waypoint),
//! `i mod 3 = 2` either.
//!
//! Duration: a probe run of plain RMRC on the path at a nominal duration (1000 steps) gives
//! the peak joint rate away from singularities (records with `κ ≥ 2κ0`); the joint motion of
//! RMRC on a time-scaled path is the same curve with rates scaled by the inverse factor, so
//! the duration is set to put that peak at `f ∈ [0.25, 0.5]` of the limit (50 °/s), rounded up
//! to 10 ms, at least 2 s, at most 15 s (the paper path's length). The probe also makes the aim sure: an
//! [`Aim::Singular`] path whose probe stays above `κ0/2` is drawn again. Every pose the
//! planner will ask for (every 1 ms step) is checked with
//! [`is_reachable`](crate::no_qsm::is_reachable).

use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use crate::path::{DesiredPath, Interpolation};
use crate::planner::{Method, Plan, PlanOptions, Scenario, Stop, StopClass};

#[cfg(feature = "study")]
mod generate;
#[cfg(feature = "study")]
pub use generate::{FIXED_ROBOT_ATTEMPTS, Family, generate, generate_case, generate_case_in};

/// `κ0` of the study: the paper's threshold, which `dls` and `qsm` use ([`Method::paper`]) and
/// against which `went_below_threshold` is measured for every method.
pub const THRESHOLD: f64 = crate::planner::PAPER_KAPPA0;

/// What the desired path of a case aims at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aim {
    /// Through the singular surface.
    Singular,
    /// A random joint motion.
    Free,
}

impl Aim {
    /// Short machine-readable name (`singular`, `free`), as in the study's tables.
    pub fn name(self) -> &'static str {
        match self {
            Aim::Singular => "singular",
            Aim::Free => "free",
        }
    }
}

/// A waypoint in the units of the scenario file: `t` s, attitude degrees, `x`, `y` m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointDeg {
    /// Path time `τ` of the knot, s.
    pub t: f64,
    /// End-effector attitude `φ_e`, degrees.
    pub attitude_deg: f64,
    /// End-effector `x`, m.
    pub x: f64,
    /// End-effector `y`, m.
    pub y: f64,
}

/// One random planning problem. The scenario-file values (degrees) are the definition; the
/// library state and path are derived from them exactly as the scenario parser derives them.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    index: usize,
    robot: Robot,
    base_attitude_deg: f64,
    joints_deg: [f64; 3],
    interpolation: Interpolation,
    waypoints: Vec<WaypointDeg>,
    aim: Aim,
    initial: State,
    path: DesiredPath,
}

impl Case {
    /// Index of the case in its study (0-based).
    pub fn index(&self) -> usize {
        self.index
    }
    /// The random three-link robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// Initial base attitude, degrees (as written to the scenario file).
    pub fn base_attitude_deg(&self) -> f64 {
        self.base_attitude_deg
    }
    /// Initial joint angles, degrees (as written to the scenario file).
    pub fn joints_deg(&self) -> [f64; 3] {
        self.joints_deg
    }
    /// How the path interpolates the waypoints (always [`Interpolation::Cubic`] here).
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
    /// The waypoints after the initial pose, in scenario-file units.
    pub fn waypoints(&self) -> &[WaypointDeg] {
        &self.waypoints
    }
    /// What the path aims at (fixed by the index: see the module doc).
    pub fn aim(&self) -> Aim {
        self.aim
    }
    /// `line` (one waypoint: a straight line in pose space) or `waypoints` (several).
    pub fn shape(&self) -> &'static str {
        if self.waypoints.len() == 1 { "line" } else { "waypoints" }
    }
    /// The initial state, rad.
    pub fn initial(&self) -> &State {
        &self.initial
    }
    /// The desired path.
    pub fn path(&self) -> &DesiredPath {
        &self.path
    }
    /// The planning problem with `method` (one of [`Method::NAMES`]) with the parameters of any
    /// scenario other than the paper's preset ([`Method::general`]: the paper's values, qsm's
    /// target `nearest`) and the default options (RK4, 1 ms, `K = 10`, 50 °/s); `None` for an
    /// unknown method name. (A case's scenario file, `qsm` without a `target`, reads the same.)
    pub fn scenario(&self, method: &str) -> Option<Scenario> {
        Some(Scenario {
            robot: self.robot.clone(),
            task: crate::task::Task::Pose,
            initial: self.initial.clone(),
            path: self.path.clone(),
            method: Method::general(method)?,
            options: PlanOptions::default(),
        })
    }
}

/// The measured numbers of a plan (also of a partial one). Angles rad, rates rad/s, times s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Some tracking record had `κ <` [`THRESHOLD`].
    pub went_below_threshold: bool,
    /// Smallest `κ = |det J_g|` over the tracking records.
    pub min_tracking_kappa: f64,
    /// Largest position error over the tracking records, `max(|e_x|, |e_y|)`, m.
    pub max_tracking_error_position: f64,
    /// Largest attitude error over the tracking records, rad.
    pub max_tracking_error_attitude: f64,
    /// Number of reconfigurations (quasi-self-motions) the plan made.
    pub reconfigurations: usize,
    /// Of these, the pauses: reconfigurations during tracking (path time `τ > 0`;
    /// [`Plan::pauses`]).
    pub pauses: usize,
    /// Global time minus path time at the last record (time spent reconfiguring), s.
    pub added_time: f64,
    /// Global time at the last record, s.
    pub total_time: f64,
    /// Largest `|θ̇_i|` over all records (tracking and reconfiguring), rad/s.
    pub max_joint_rate: f64,
    /// Number of declared limits the plan does not keep
    /// ([`crate::planner::limit_violations`]; 0 when every one held).
    pub limit_violations: usize,
}

impl Metrics {
    /// The metrics of `plan` for `robot` (which the limit check needs).
    pub fn of(robot: &Robot, plan: &Plan) -> Metrics {
        let e = plan.max_tracking_error();
        let min_kappa = plan.min_tracking_kappa();
        Metrics {
            went_below_threshold: min_kappa < THRESHOLD,
            min_tracking_kappa: min_kappa,
            max_tracking_error_position: e[1].max(e[2]),
            max_tracking_error_attitude: e[0],
            reconfigurations: plan.reconfigurations.len(),
            pauses: plan.pauses(),
            added_time: plan.total_time() - plan.path_time(),
            total_time: plan.total_time(),
            max_joint_rate: plan.max_joint_rate(),
            limit_violations: crate::planner::limit_violations(robot, plan, None).len(),
        }
    }
}

/// Why a plan stopped, as data: its class and its text. (The typed [`Stop`] stays with the
/// plan; an outcome is plain data so it can cross processes — shards of a study, workers of an
/// executor — and be read back unchanged.)
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StopRecord {
    /// [`Stop::class`].
    pub class: StopClass,
    /// The stop's text for people ([`Stop`]'s `Display`).
    pub reason: String,
}

impl From<&Stop> for StopRecord {
    fn from(stop: &Stop) -> StopRecord {
        StopRecord { class: stop.class(), reason: stop.to_string() }
    }
}

/// The result of one case with one method.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The method's name (one of [`Method::NAMES`]).
    pub method: &'static str,
    /// Whether the plan reached the end of the path.
    pub completed: bool,
    /// Why the plan stopped early (`None` when completed).
    pub stop: Option<StopRecord>,
    /// The numbers of the plan, partial or complete.
    pub metrics: Metrics,
}

impl Outcome {
    /// The class of the stop (`None` when completed).
    pub fn stop_class(&self) -> Option<StopClass> {
        self.stop.as_ref().map(|s| s.class)
    }
    /// The stop's text, for people.
    pub fn stop_reason(&self) -> Option<String> {
        self.stop.as_ref().map(|s| s.reason.clone())
    }
}

/// Plans `case` with `method` (one of [`Method::NAMES`]) and measures it. A method that cannot
/// go on is an outcome with its [`Stop`]; an error means the case itself is invalid (an unknown
/// method name, or a defect of the generator: it only makes valid cases).
pub fn run_case(case: &Case, method: &str) -> Result<Outcome, Error> {
    let scenario = case.scenario(method).ok_or_else(|| Error::InvalidArgument {
        what: format!("unknown method '{method}' (expected {})", Method::NAMES.join(", ")),
    })?;
    let plan = scenario.run().map_err(|e| Error::InvalidArgument {
        what: format!("study case {} is not a valid {method} problem: {e}", case.index()),
    })?;
    Ok(Outcome {
        method: scenario.method.name(),
        completed: plan.completed(),
        stop: plan.stop.as_ref().map(StopRecord::from),
        metrics: Metrics::of(&scenario.robot, &plan),
    })
}

/// Median and 95th percentile of a sample (`None` when empty).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantiles {
    /// The 0.5 quantile.
    pub median: f64,
    /// The 0.95 quantile.
    pub p95: f64,
}

impl Quantiles {
    /// Linear interpolation between order statistics (`q (n − 1)`, the common "type 7").
    pub fn of(values: &[f64]) -> Option<Quantiles> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            let x = q * (v.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
        };
        Some(Quantiles { median: at(0.5), p95: at(0.95) })
    }
}

/// The outcomes of one method over a study.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSummary {
    /// The method's name (`none`, `dls`, `qsm`).
    pub method: String,
    /// Number of cases run.
    pub cases: usize,
    /// Number of cases that reached the end of the path.
    pub completed: usize,
    /// `completed / cases` (0 without cases).
    pub completion_rate: f64,
    /// Count per stop class, in [`StopClass::ALL`] order (zeros included).
    pub stop_classes: Vec<(StopClass, usize)>,
    /// Cases whose tracking went below [`THRESHOLD`].
    pub went_below_threshold: usize,
    /// Cases with at least one pause (a reconfiguration during tracking).
    pub paused: usize,
    /// The pauses of all cases.
    pub pauses: usize,
    /// Over the completed cases: added time (s), position error (m), attitude error (rad).
    pub added_time: Option<Quantiles>,
    /// Of [`Metrics::max_tracking_error_position`], m.
    pub tracking_error_position: Option<Quantiles>,
    /// Of [`Metrics::max_tracking_error_attitude`], rad.
    pub tracking_error_attitude: Option<Quantiles>,
}

/// Aggregates the outcomes of one method (all `outcomes` must be of `method`).
pub fn summarize(method: &str, outcomes: &[&Outcome]) -> MethodSummary {
    let cases = outcomes.len();
    let completed = outcomes.iter().filter(|o| o.completed).count();
    let stop_classes = StopClass::ALL
        .iter()
        .map(|c| (*c, outcomes.iter().filter(|o| o.stop_class() == Some(*c)).count()))
        .collect();
    let done: Vec<&Metrics> = outcomes.iter().filter(|o| o.completed).map(|o| &o.metrics).collect();
    let pick =
        |f: fn(&Metrics) -> f64| Quantiles::of(&done.iter().map(|m| f(m)).collect::<Vec<_>>());
    MethodSummary {
        method: method.to_string(),
        cases,
        completed,
        completion_rate: if cases == 0 { 0.0 } else { completed as f64 / cases as f64 },
        stop_classes,
        went_below_threshold: outcomes.iter().filter(|o| o.metrics.went_below_threshold).count(),
        paused: outcomes.iter().filter(|o| o.metrics.pauses > 0).count(),
        pauses: outcomes.iter().map(|o| o.metrics.pauses).sum(),
        added_time: pick(|m| m.added_time),
        tracking_error_position: pick(|m| m.max_tracking_error_position),
        tracking_error_attitude: pick(|m| m.max_tracking_error_attitude),
    }
}

/// One method against a reference method over the same cases (e.g. `lookahead` against
/// `qsm`): how often it pauses more or less and whether it takes longer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Comparison {
    /// Cases compared.
    pub cases: usize,
    /// Cases where the method pauses more often than the reference.
    pub more_pauses: usize,
    /// Cases where the reference pauses at all.
    pub reference_paused: usize,
    /// Of those, the cases where the method pauses less often.
    pub fewer_pauses_where_reference_paused: usize,
    /// Cases both completed.
    pub both_completed: usize,
    /// Of those, the cases where the method's total time is at most the reference's.
    pub total_time_not_longer: usize,
    /// Cases only the method completed.
    pub only_method_completed: usize,
    /// Cases only the reference completed.
    pub only_reference_completed: usize,
}

/// Compares the outcomes of a method with those of a reference, case by case (the two slices
/// in the same case order; extra entries of the longer one are ignored).
pub fn compare(method: &[&Outcome], reference: &[&Outcome]) -> Comparison {
    let mut c = Comparison {
        cases: 0,
        more_pauses: 0,
        reference_paused: 0,
        fewer_pauses_where_reference_paused: 0,
        both_completed: 0,
        total_time_not_longer: 0,
        only_method_completed: 0,
        only_reference_completed: 0,
    };
    for (m, r) in method.iter().zip(reference) {
        c.cases += 1;
        let (pm, pr) = (m.metrics.pauses, r.metrics.pauses);
        c.more_pauses += usize::from(pm > pr);
        if pr > 0 {
            c.reference_paused += 1;
            c.fewer_pauses_where_reference_paused += usize::from(pm < pr);
        }
        match (m.completed, r.completed) {
            (true, true) => {
                c.both_completed += 1;
                let ok = m.metrics.total_time <= r.metrics.total_time;
                c.total_time_not_longer += usize::from(ok);
            }
            (true, false) => c.only_method_completed += 1,
            (false, true) => c.only_reference_completed += 1,
            (false, false) => {}
        }
    }
    c
}

#[cfg(all(test, feature = "study"))]
mod tests;
