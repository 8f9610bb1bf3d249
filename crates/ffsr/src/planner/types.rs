//! The planner's types: the problem ([`Scenario`], [`PlanOptions`], [`Integrator`]) and the
//! result ([`Plan`] with its [`Record`]s and [`ReconfigReport`]s); the engine that turns one
//! into the other is the parent module ([`plan`](super::plan)).

use super::{Limits, Method, Stop, StopClass, plan_task, validate};
use crate::error::Error;
use crate::kinematics::{Pose, State};
use crate::model::{MAX_LINKS, Robot};
use crate::path::DesiredPath;
use crate::task::Task;

/// Fixed-step integrator of the planner ODE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classic fourth-order Runge–Kutta.
    Rk4,
    /// Explicit Euler (first order); with a 10 ms step it reproduces the paper's printed digits
    /// (docs/paper-notes.md).
    Euler,
}

impl Integrator {
    /// `rk4` or `euler` (the names [`FromStr`](std::str::FromStr) reads).
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Euler => "euler",
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = Error;

    /// `rk4` or `euler`.
    fn from_str(name: &str) -> Result<Integrator, Error> {
        [Integrator::Rk4, Integrator::Euler].into_iter().find(|i| i.name() == name).ok_or_else(
            || Error::InvalidArgument {
                what: format!("unknown integrator '{name}' (expected rk4 or euler)"),
            },
        )
    }
}

/// Settings shared by all methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// The fixed-step integrator of the planner ODE (RK4 by default).
    pub integrator: Integrator,
    /// Fixed integration step, s (path time while tracking, global time while reconfiguring).
    pub step: f64,
    /// Closed-loop correction gain `K`, 1/s (`0` = the paper's open loop).
    pub feedback_gain: f64,
    /// Joint-rate limit, rad/s: reconfigurations are time-scaled to it; tracking rates are
    /// reported against it.
    pub max_joint_rate: f64,
    /// The other declared limits (none by default: the paper's settings).
    pub limits: Limits,
}

impl Default for PlanOptions {
    /// RK4, 1 ms, `K = 10` 1/s, 50 °/s.
    fn default() -> PlanOptions {
        PlanOptions {
            integrator: Integrator::Rk4,
            step: 1e-3,
            feedback_gain: 10.0,
            max_joint_rate: 50f64.to_radians(),
            limits: Limits::none(),
        }
    }
}

/// What the robot is doing at a record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Following the desired path (RMRC).
    Track,
    /// A quasi-self-motion reconfiguration (path time paused).
    Reconfigure,
}

impl Phase {
    /// `track` or `reconfigure`.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Track => "track",
            Phase::Reconfigure => "reconfigure",
        }
    }
}

/// The joint angles (rad) or rates (rad/s) of one record: up to [`MAX_LINKS`] values, stored
/// inline so a [`Record`] stays `Copy` and a plan's records one allocation. Reads as a slice.
#[derive(Clone, Copy)]
pub struct Joints {
    len: u8,
    values: [f64; MAX_LINKS],
}

impl Joints {
    /// The values of `v` (at most [`MAX_LINKS`]).
    ///
    /// # Panics
    /// When `v` has more than [`MAX_LINKS`] values (a robot has at most that many joints).
    pub fn new(v: &[f64]) -> Joints {
        assert!(v.len() <= MAX_LINKS, "{} joints: at most {MAX_LINKS}", v.len());
        let mut values = [0.0; MAX_LINKS];
        values[..v.len()].copy_from_slice(v);
        Joints { len: v.len() as u8, values }
    }

    /// `f` applied to each value.
    pub fn map(mut self, f: impl Fn(f64) -> f64) -> Joints {
        self.iter_mut().for_each(|v| *v = f(*v));
        self
    }
}

impl From<[f64; 3]> for Joints {
    #[inline(always)]
    fn from(v: [f64; 3]) -> Joints {
        let mut values = [0.0; MAX_LINKS];
        values[..3].copy_from_slice(&v);
        Joints { len: 3, values }
    }
}

impl std::ops::Deref for Joints {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values[..self.len as usize]
    }
}

impl std::ops::DerefMut for Joints {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.values[..self.len as usize]
    }
}

impl IntoIterator for Joints {
    type Item = f64;
    type IntoIter = std::iter::Take<std::array::IntoIter<f64, MAX_LINKS>>;
    fn into_iter(self) -> Self::IntoIter {
        self.values.into_iter().take(self.len as usize)
    }
}

impl<'a> IntoIterator for &'a Joints {
    type Item = &'a f64;
    type IntoIter = std::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl PartialEq for Joints {
    fn eq(&self, other: &Joints) -> bool {
        **self == **other
    }
}

impl PartialEq<[f64; 3]> for Joints {
    fn eq(&self, other: &[f64; 3]) -> bool {
        **self == other[..]
    }
}

/// Written as a sequence of numbers (as a `[f64; n]` would be).
#[cfg(feature = "serde")]
impl serde::Serialize for Joints {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.iter())
    }
}

impl std::fmt::Debug for Joints {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// One sample of a plan. Angles rad, rates rad/s, positions m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Global time, s.
    pub t: f64,
    /// Path time, s.
    pub tau: f64,
    /// Tracking or reconfiguring.
    pub phase: Phase,
    /// `φ0`.
    pub base_attitude: f64,
    /// `θ1..θn`.
    pub joints: Joints,
    /// `θ̇1..θ̇n` commanded at this state (for the first sample of a reconfiguration: the
    /// reconfiguration's rates, the motion that leaves this state).
    pub rates: Joints,
    /// `φ̇0` from the momentum constraint.
    pub base_rate: f64,
    /// Actual end-effector pose `X_e`.
    pub pose: Pose,
    /// Desired pose `X_d(τ)`.
    pub desired: Pose,
    /// Tracking error `X_e − X_d` (actual minus desired; attitude as a plain difference).
    pub error: [f64; 3],
    /// `κ = |det J_g|`.
    pub kappa: f64,
    /// DLS damping factors `λ_i²` (zero for the other methods).
    pub damping: [f64; 3],
}

impl Record {
    /// The state `(φ0, θ)`.
    pub fn state(&self) -> State {
        State::new(self.base_attitude, self.joints.to_vec())
    }
}

/// What started a reconfiguration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// `κ < κ0` (the paper's rule).
    Kappa,
    /// The next tracking step would exceed the joint-rate limit (`Method::Qsm::rate_trigger`).
    Rate,
    /// The next tracking step would take a joint outside its range
    /// ([`crate::model::Robot::joint_ranges`]): reconfigure to a configuration of the same
    /// pose inside the ranges.
    JointRange,
    /// `lookahead`: the reconfiguration before the motion starts (`τ = 0`), to a start whose
    /// future along the path is clear (or goes furthest).
    Preparatory,
}

impl Trigger {
    /// `kappa`, `joint_rate`, `joint_range` or `preparatory`.
    pub fn name(self) -> &'static str {
        match self {
            Trigger::Kappa => "kappa",
            Trigger::Rate => "joint_rate",
            Trigger::JointRange => "joint_range",
            Trigger::Preparatory => "preparatory",
        }
    }
}

/// Report of one quasi-self-motion reconfiguration.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconfigReport {
    /// Global start time, s.
    pub t_start: f64,
    /// Global end time, s.
    pub t_end: f64,
    /// `t_end − t_start`, s (time-scaled to the joint-rate limit).
    pub duration: f64,
    /// Path time at which the path was paused, s.
    pub tau: f64,
    /// What started it.
    pub trigger: Trigger,
    /// `max_i |θ*_i − θ_start,i|`, rad.
    pub max_amplitude: f64,
    /// `κ` at the trigger state.
    pub kappa_before: f64,
    /// `κ` at the reached state.
    pub kappa_after: f64,
    /// `|X_e(after) − X_e(before)|_∞` (rad and m mixed; both must be tiny), the loop closure.
    pub loop_closure_error: f64,
    /// Largest joint rate of the reconfiguration, rad/s.
    pub max_joint_rate: f64,
    /// The trigger state.
    pub start: State,
    /// The reached state (same end-effector pose up to `loop_closure_error`).
    pub end: State,
    /// Sine harmonics of the reconfiguration path (the basis grows when a solve needs it).
    pub harmonics: usize,
    /// Which target of the pose's fiber was reached: 0 = the max-κ configuration, `i > 0` =
    /// the `i`-th fallback of [`crate::max_kappa::fiber_targets`] (the ones before failed).
    /// With joint ranges the list is the range-filtered fiber targets (0 = the max-κ
    /// configuration only when it lies inside the ranges).
    pub target_rank: usize,
    /// Pieces of the reconfiguration: 1, or more when an excursion bound split it into a
    /// chain of smaller loops through configurations of the same pose
    /// ([`crate::reconfigure::plan_bounded`]).
    pub pieces: usize,
}

/// The result of a planning run.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The method the plan was made with, options included (its name: [`Method::name`]).
    pub method: Method,
    /// The samples in time order, the initial state first: the state after each tracking step
    /// and the samples of each reconfiguration.
    pub records: Vec<Record>,
    /// Why the plan stopped early (`None` when the whole path was tracked).
    pub stop: Option<Stop>,
    /// The reconfigurations made, in time order (empty for the methods that do not
    /// reconfigure).
    pub reconfigurations: Vec<ReconfigReport>,
    /// The options the plan was made with.
    pub options: PlanOptions,
}

impl Plan {
    /// The whole path was tracked (no [`Plan::stop`]).
    pub fn completed(&self) -> bool {
        self.stop.is_none()
    }
    /// Global time of a stop of class `singular` ([`Stop::singular_time`]: `none`'s blow-up,
    /// a diverged or unresolved step, a stalled clock), s.
    pub fn singular_at(&self) -> Option<f64> {
        self.stop.as_ref().and_then(Stop::singular_time)
    }
    /// `κ0` of `dls`, `qsm` and `lookahead` ([`Method::threshold`]).
    pub fn threshold(&self) -> Option<f64> {
        self.method.threshold()
    }
    /// Why the plan stopped early, for people (the [`Stop`]'s text).
    pub fn stop_reason(&self) -> Option<String> {
        self.stop.as_ref().map(Stop::to_string)
    }
    /// The class of the stop, if the plan stopped early.
    pub fn stop_class(&self) -> Option<StopClass> {
        self.stop.as_ref().map(Stop::class)
    }
    fn last(&self) -> &Record {
        self.records.last().expect("a plan has at least its initial record")
    }
    /// Global time at the last record, s.
    pub fn total_time(&self) -> f64 {
        self.last().t
    }
    /// Path time at the last record, s.
    pub fn path_time(&self) -> f64 {
        self.last().tau
    }
    /// Smallest `κ` over all records.
    pub fn min_kappa(&self) -> f64 {
        self.records.iter().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
    }
    /// Smallest `κ` over tracking records.
    pub fn min_tracking_kappa(&self) -> f64 {
        self.tracking().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
    }
    /// Largest `|θ̇_i|` over all records, rad/s.
    pub fn max_joint_rate(&self) -> f64 {
        self.records.iter().flat_map(|r| r.rates.iter().map(|v| v.abs())).fold(0.0, f64::max)
    }
    /// The records of the tracking phases.
    pub fn tracking_records(&self) -> impl Iterator<Item = &Record> {
        self.tracking()
    }
    fn tracking(&self) -> impl Iterator<Item = &Record> {
        self.records.iter().filter(|r| r.phase == Phase::Track)
    }
    /// Largest `|X_e − X_d|` per coordinate over the tracking records (rad, m, m).
    pub fn max_tracking_error(&self) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for r in self.tracking() {
            for (m, e) in m.iter_mut().zip(r.error) {
                *m = m.max(e.abs());
            }
        }
        m
    }
    /// `X_e − X_d` at the last record (rad, m, m).
    pub fn final_error(&self) -> [f64; 3] {
        self.last().error
    }
    /// Global time of the first record with `κ < threshold` (the paper's K1), if any.
    pub fn first_below(&self, threshold: f64) -> Option<&Record> {
        self.records.iter().find(|r| r.kappa < threshold)
    }
    /// Total time spent reconfiguring, s.
    pub fn reconfiguration_time(&self) -> f64 {
        self.reconfigurations.iter().map(|r| r.duration).sum()
    }
    /// Number of pauses: reconfigurations during tracking (path time `τ > 0`); a
    /// reconfiguration at `τ = 0` prepares the motion and interrupts nothing.
    pub fn pauses(&self) -> usize {
        self.reconfigurations.iter().filter(|r| r.tau > 0.0).count()
    }
    /// The reconfiguration at `τ = 0` (before the motion starts), if any.
    pub fn preparatory(&self) -> Option<&ReconfigReport> {
        self.reconfigurations.first().filter(|r| r.tau == 0.0)
    }
}

/// A complete planning problem: robot, initial state, desired path, method and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The planar robot, of any length (at least as many links as `task` has coordinates).
    pub robot: Robot,
    /// What the end-effector tracks: the pose `(φ_e, x, y)` or the position `(x, y)`.
    pub task: Task,
    /// The state at `t = 0`; the desired path should start at its pose.
    pub initial: State,
    /// The desired end-effector path `X_d(τ)`.
    pub path: DesiredPath,
    /// How singularities are treated.
    pub method: Method,
    /// Integrator, step, gain and limits.
    pub options: PlanOptions,
}

impl Scenario {
    /// The paper's initial state S (Sec. 6): `φ0 = 18°`, `θ = (−35°, 27°, −5°)`.
    pub fn paper_initial_state() -> State {
        State::new(
            18f64.to_radians(),
            vec![(-35f64).to_radians(), 27f64.to_radians(), (-5f64).to_radians()],
        )
    }

    /// The paper's Section 6 study: paper robot, state S, the Eqs. 85–90 path from S's pose,
    /// the given method with the paper's parameters, default options (RK4, 1 ms, `K = 10`,
    /// 50 °/s). `--feedback-gain 0` gives the paper's open loop.
    pub fn paper(method: &str) -> Option<Scenario> {
        let robot = Robot::paper();
        let initial = Scenario::paper_initial_state();
        let path = DesiredPath::paper(robot.pose(&initial)).expect("the paper path is valid");
        Some(Scenario {
            robot,
            task: Task::Pose,
            initial,
            path,
            method: Method::paper(method)?,
            options: PlanOptions::default(),
        })
    }

    /// The paper's study made flyable (issue 9): [`Scenario::paper`] with C¹ motion under
    /// `|θ̈_i| ≤ 100 °/s²` and every reconfiguration keeping the end-effector within 1 m and
    /// 10° of its trigger pose ([`Limits::paper_smooth`]).
    pub fn paper_smooth(method: &str) -> Option<Scenario> {
        let mut s = Scenario::paper(method)?;
        s.options.limits = Limits::paper_smooth();
        Some(s)
    }

    /// Checks everything [`Scenario::run`] rejects as bad input before it starts (ranges, the
    /// work budget [`MAX_STEPS`](super::MAX_STEPS)) without planning. (A desired path that
    /// leaves the workspace is not bad input: the plan stops there with [`Stop::Workspace`].)
    pub fn validate(&self) -> Result<(), Error> {
        validate(&self.robot, self.task, &self.initial, &self.path, &self.method, &self.options)
            .map(|_| ())
    }

    /// Runs the planner.
    pub fn run(&self) -> Result<Plan, Error> {
        plan_task(&self.robot, self.task, &self.initial, &self.path, &self.method, &self.options)
    }
}
