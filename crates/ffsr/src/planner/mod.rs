//! Continuous end-effector path planning by resolved motion rate control (Sec. 2, Eq. 20) with
//! three ways of handling singularities (Sec. 5): none, damped least squares (Sec. 5.2) and the
//! quasi-self-motion method (Sec. 5.3.2); its look-ahead form, which plans the reconfigurations
//! with the whole path in view ([`Method::Lookahead`], [`feasible_attitudes`]); and the two
//! strategies the paper's introduction compares against: time scaling of the path
//! ([`Method::Timescale`]) and RMRC with the fixed-base Jacobian ([`Method::FixedBase`]). For
//! redundant arms, [`Method::Nullspace`] climbs κ in the null space of the task Jacobian.
//!
//! # The core
//! On the paper's three-link robot the state is `y = (φ0, θ1, θ2, θ3)`. At each evaluation
//! `θ̇ = J_g⁻¹ (Ẋ_d(τ) + K (X_d(τ) − X_e))` (or its damped form, [`Method::Dls`]) and
//! `φ̇0 = −(I_θ·θ̇)/I_ω` (Eq. 10), where the base rate is read off the attitude row of `J_g`
//! (`J_0i = 1 − I_θi/I_ω`, Eq. 16, so `φ̇0 = Σ_i (J_0i − 1) θ̇_i`) and `X_e` comes from the
//! virtual manipulator. `K` (1/s) is the closed-loop correction gain; `K = 0` is the paper's
//! open loop. The ODE is integrated with classic RK4 (default) or explicit Euler at a fixed step;
//! the evaluation at each step's start is the one recorded (and reused as RK4's first stage),
//! so the hot loop evaluates `J_g` four times per step and allocates nothing but the record.
//! Any other length, or the position task `(x, y)` ([`plan_task`]), runs the same law, step,
//! stop rules and records on the task Jacobian with the pseudo-inverse (`engine::CoreN`).
//!
//! # Time
//! `τ` is path time, `t` global time. They coincide until a reconfiguration (QSM), which runs
//! in global time while `τ` stands still (docs/paper-notes.md: K2 at t = 16.31 s is τ = 9.13 s).
//!
//! # The engine
//! One tracking engine (`engine.rs`) serves every method and keeper. It has four parts:
//!
//! - **The law** (`Core`) is the evaluation above, with `J⁻¹` per method: `J_g⁻¹`, damped, or
//!   the fixed-base `J_m⁻¹`.
//! - **The step** (`Core::advance`) is one integrator step with its rules: the blow-up (not
//!   finite), the step-size bound [`MAX_STEP_CHANGE`], and a joint-range exit.
//! - **The policy** (`Policy`) is built by each method's own file (`none.rs`, `dls.rs`,
//!   `qsm.rs`, `lookahead.rs`, `timescale.rs`, `fixedbase.rs`, `nullspace.rs`). It gives the law, the stop rule
//!   at a tracking state, and when the method reconfigures (κ0, the rate trigger, the
//!   anticipated trigger, the cap).
//!
//! - **The loop** (`engine::walk`) walks the grid: each point is shown to a keeper (the stop
//!   rules at a state, the triggers), then the step is taken and the keeper accepts it.
//!
//! Three keepers share the one loop. The discrete plan ([`plan`]) keeps a record per
//! step. The C¹ path clock (`smooth.rs`, with acceleration or torque limits, and for
//! `timescale`) keeps segments and times them. The look-ahead screening keeps a reach. A plan
//! stores no flags: [`Plan::completed`], [`Plan::singular_at`] and [`Plan::threshold`] are
//! computed from its [`Stop`] and [`Method`]. A new method is a new `Method` variant, one
//! policy file, and one arm of `Policy::of`.

pub mod dls;
pub(crate) mod engine;
mod feasible;
mod fixedbase;
mod limits;
mod lookahead;
mod method;
mod nearest;
mod none;
mod nullspace;
mod plan_dynamics;
mod qsm;
mod smooth;
mod stop;
mod timescale;
pub mod tradeoff;
mod types;
mod violations;

pub use crate::numeric::damping_factors;
pub use feasible::{
    FEASIBLE_STEP_RANGE_DEG, FeasibleAttitudes, FeasibleInterval, FeasibleOptions, FeasibleSample,
    FiberFuture, MAX_SCREEN_WORK, StartChoice, feasible_attitudes, fiber_futures,
};
pub use limits::{
    BASE_RATE_LIMIT_RANGE_DEG_S, EXCURSION_DEG_RANGE, EXCURSION_M_RANGE,
    JOINT_ACCEL_LIMIT_RANGE_DEG_S2, JOINT_TORQUE_LIMIT_RANGE_NM, Limits,
};
pub use method::{
    DlsOptions, GENERAL_TARGET, LOOKAHEAD_SCREEN_STEP_RANGE_DEG, LookaheadOptions,
    MAX_BLOWUP_RATE_DEG_S, Method, NoneOptions, NullspaceOptions, PAPER_KAPPA0, QSM_TARGET_MARGIN,
    QsmOptions, SCREEN_DT_RANGE_S, Target, TimescaleOptions,
};
pub use plan_dynamics::{PlanDynamics, RateStep, plan_dynamics};
pub use stop::{Stop, StopClass};
pub use types::{
    Integrator, Joints, Phase, Plan, PlanOptions, ReconfigReport, Record, Scenario, Trigger,
};
pub use violations::{
    Excursion, LIMIT_TOLERANCE, LimitKind, LimitViolation, PlanMetrics, limit_violations,
    plan_metrics,
};

use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use crate::path::DesiredPath;
pub use crate::reconfigure::TimeScaling;
use crate::task::Task;
use engine::{
    After, At, AtOf, Core, CoreN, Failed, Flow, Grid, Keeper, Planar, Policy, Reconfigures, Step,
    Walk, record_of, step_count,
};

/// Most integration steps over the path, `⌈duration/step⌉` (the work budget: 200 000 steps are
/// 200 s of path at the default 1 ms, ~40 MB of records and ~80 MB of CSV).
pub const MAX_STEPS: usize = 200_000;
/// Most records of a plan, tracking steps and reconfiguration samples together.
pub const MAX_RECORDS: usize = 2 * MAX_STEPS;
/// Most reconfigurations a `qsm` plan may be allowed (`max_reconfigurations`).
pub const MAX_RECONFIGURATIONS: usize = 1000;
/// Largest feedback gain `K`, 1/s (larger gains only make the explicit integrators unstable).
pub const MAX_FEEDBACK_GAIN: f64 = 1e6;
/// Accepted joint-rate limits, °/s (the option itself is rad/s).
pub const JOINT_RATE_LIMIT_RANGE_DEG_S: (f64, f64) = (1e-3, 1e6);
/// Divergence: a tracking step that moves a joint or the base by more than this (rad, 45°)
/// is not resolved by the integrator; the plan stops there with a reason instead of
/// integrating on to meaningless angles.
pub const MAX_STEP_CHANGE: f64 = std::f64::consts::FRAC_PI_4;

/// The number of steps of a path of `duration` s at `step` s, checked against [`MAX_STEPS`]
/// (messages name the field `step`).
pub fn step_budget(duration: f64, step: f64) -> Result<usize, Error> {
    use crate::error::show_number;
    let bad = |message: String| Err(Error::InvalidParameter { field: "step".into(), message });
    if !(step.is_finite() && step > 0.0) {
        return bad(format!("must be a finite number > 0 s, got {}", show_number(step)));
    }
    if step > duration {
        return bad(format!(
            "must not exceed the path length {duration} s, got {}",
            show_number(step)
        ));
    }
    let steps = duration / step;
    if steps > MAX_STEPS as f64 {
        return bad(format!(
            "gives {steps:.4e} steps over the {duration} s path; at most {MAX_STEPS} (the work \
             budget): use a step of at least {:e} s",
            duration / MAX_STEPS as f64
        ));
    }
    Ok(step_count(duration, step))
}

/// Whether `robot` on `task` runs on the engine's three-link fast path ([`Core`]): the
/// paper's robot class, where every method applies. Any other length or task runs on the
/// general path ([`CoreN`]).
fn fast_path(robot: &Robot, task: Task) -> bool {
    robot.dof() == 3 && task == Task::Pose
}

/// Errors unless `method` and `options` apply to `robot` on `task` off the three-link fast
/// path: `qsm` and `lookahead` reconfigure through the closed-form fiber and singular
/// surfaces of the three-link robot, `timescale` and declared acceleration or torque limits
/// need the C¹ path clock (three links, and its torques the three-link dynamics), `fixedbase`
/// the three-link fixed-base Jacobian; `nullspace` needs a null space (more joints than task
/// coordinates).
fn check_method_applies(
    robot: &Robot,
    task: Task,
    method: &Method,
    options: &PlanOptions,
) -> Result<(), Error> {
    let (n, m) = (robot.dof(), task.dim());
    let refuse = |field: &str, why: &str| {
        Err(Error::InvalidParameter {
            field: field.into(),
            message: format!(
                "'{}' does not apply to this robot ({n} links, task '{task}'): {why}",
                method.name()
            ),
        })
    };
    if let Method::Nullspace(_) = method
        && n <= m
    {
        return refuse(
            "method.name",
            &format!(
                "it needs a redundant arm, more joints than the task's {m} coordinates (use \
                 none or dls)"
            ),
        );
    }
    if fast_path(robot, task) {
        return Ok(());
    }
    let general = "use none, dls or (for a redundant arm) nullspace";
    match method {
        Method::Qsm(_) | Method::Lookahead(_) => refuse(
            "method.name",
            &format!(
                "its quasi-self-motion uses the closed-form fiber and singular surfaces of the \
                 three-link robot on the pose task; {general}"
            ),
        ),
        Method::Timescale(_) => refuse(
            "method.name",
            &format!("its C¹ path clock runs on the three-link robot only; {general}"),
        ),
        Method::FixedBase => refuse(
            "method.name",
            &format!("its fixed-base Jacobian is the three-link one; {general}"),
        ),
        _ if options.limits.clocked() => Err(Error::InvalidParameter {
            field: "limits".into(),
            message: format!(
                "acceleration, torque and base-rate limits (kept by the path clock) apply to \
                 the three-link robot on the pose task only; this robot has {n} links, task \
                 '{task}'"
            ),
        }),
        _ => Ok(()),
    }
}

fn validate(
    robot: &Robot,
    task: Task,
    initial: &State,
    path: &DesiredPath,
    method: &Method,
    options: &PlanOptions,
) -> Result<Option<Stop>, Error> {
    task.check_links(robot.dof())?;
    robot.check_state(initial)?;
    robot.check_joint_ranges(initial, "initial.joints_deg")?;
    method.validate()?;
    let bad = |field: &str, message: String| {
        Err(Error::InvalidParameter { field: field.into(), message })
    };
    let PlanOptions { step, feedback_gain, max_joint_rate, limits, .. } = *options;
    let n = step_budget(path.duration(), step)?;
    limits.validate()?;
    if !(feedback_gain.is_finite() && (0.0..=MAX_FEEDBACK_GAIN).contains(&feedback_gain)) {
        return bad(
            "feedback_gain",
            format!(
                "must be a number in [0, {MAX_FEEDBACK_GAIN:e}] 1/s, got {}",
                crate::error::show_number(feedback_gain)
            ),
        );
    }
    let (r0, r1) = JOINT_RATE_LIMIT_RANGE_DEG_S;
    let rate_deg = max_joint_rate.to_degrees();
    // A relative slack so the ends typed in °/s pass their round trip through radians.
    if !(rate_deg.is_finite() && rate_deg >= r0 * (1.0 - 1e-12) && rate_deg <= r1 * (1.0 + 1e-12)) {
        return bad(
            "max_joint_rate",
            format!(
                "must be in [{r0}, {r1:e}] °/s, got {} °/s",
                crate::error::show_number(rate_deg)
            ),
        );
    }
    // (After the ranges: a bad value is named before the method's fit to the robot.)
    check_method_applies(robot, task, method, options)?;
    if let Method::Lookahead(LookaheadOptions { screen_step, screen_dt, .. }) = method {
        // The screening's work: grid samples (both branches) times integration steps.
        let samples = 2.0 * (std::f64::consts::TAU / screen_step).ceil() + 2.0;
        let work = samples * (path.duration() / screen_dt.max(step)).ceil();
        if work > MAX_SCREEN_WORK {
            return bad(
                "method.screen_dt",
                format!(
                    "with screen_step {}° over the {} s path gives {work:.3e} screening steps \
                     per fiber; at most {MAX_SCREEN_WORK:e} (the work budget): use a coarser \
                     screen_step or screen_dt",
                    screen_step.to_degrees(),
                    path.duration()
                ),
            );
        }
    }
    // The first sample whose desired pose is outside the workspace (the virtual manipulator's
    // annulus, any length and task, and the distances the joint ranges allow): the plan stops
    // at its start with that `workspace` stop.
    let workspace = crate::reach::Workspace::of(robot, task)?;
    for k in 0..=n {
        let tau = if k == n { path.duration() } else { k as f64 * step };
        let pose = path.pose(tau);
        match workspace.check(robot, &pose)? {
            None => {}
            Some(crate::reach::Outside::Annulus) => return Ok(Some(Stop::Workspace { tau, pose })),
            Some(crate::reach::Outside::Ranges { distance, reach, wrist }) => {
                return Ok(Some(Stop::JointRangeReach { tau, pose, distance, reach, wrist }));
            }
        }
    }
    Ok(None)
}

/// Plans the desired `path` from `initial` with `method`.
///
/// The robot tracks the full pose `(φ_e, x, y)` ([`Task::Pose`]); [`plan_task`] plans either
/// task on a robot of any length.
///
/// Errors (never a silently wrong number) are bad input only: a method that does not apply to
/// the robot (`qsm`, `lookahead`, `timescale`, `fixedbase` and the C¹ limits need three links
/// on the pose task, `nullspace` a redundant arm), an invalid state, method parameter or option (the message names the field), a
/// singular start (`κ < 1e-12`, or below `none`'s floor). When the method cannot go on — the
/// singular blow-up of `none`, a desired pose outside the workspace, no escape at a QSM trigger,
/// a limit, a failed reconfiguration — the plan up to that point is returned with
/// [`Plan::completed`] false and [`Plan::stop`] saying why.
///
/// `lookahead` returns the better of its screened schedule and the reactive schedule qsm
/// would fly with the same threshold, basis and time scaling ([`reactive_alternative`]): a
/// planner that sees the whole path can simulate the reactive rule too, so it never pauses
/// more often than qsm unless it completes where qsm stops.
pub fn plan(
    robot: &Robot,
    initial: &State,
    path: &DesiredPath,
    method: &Method,
    options: &PlanOptions,
) -> Result<Plan, Error> {
    plan_task(robot, Task::Pose, initial, path, method, options)
}

/// [`plan`] for `task`: the pose `(φ_e, x, y)` or the position `(x, y)` of the end-effector,
/// on a planar robot of any length (at least as many links as task coordinates). The
/// three-link robot on the pose task runs the unrolled fast path; any other runs the same
/// step, stop rules and records on the task Jacobian ([`Robot::task_jacobian`]), with κ of
/// [`crate::kinematics::KappaDefinition`].
pub fn plan_task(
    robot: &Robot,
    task: Task,
    initial: &State,
    path: &DesiredPath,
    method: &Method,
    options: &PlanOptions,
) -> Result<Plan, Error> {
    let screened = plan_once(robot, task, initial, path, method, options)?;
    let Some(reactive) = reactive_alternative(method) else { return Ok(screened) };
    if screened.completed() && screened.pauses() == 0 {
        // Nothing can beat it, so the reactive schedule is not flown: it pauses at least once
        // unless the current state's own future keeps κ ≥ κ0 to the end — and then lookahead
        // tracks from the current state too, the same plan (`lookahead::prepare`).
        return Ok(screened);
    }
    let Ok(mut reactive) = plan_once(robot, task, initial, path, &reactive, options) else {
        return Ok(screened);
    };
    if better_than(&reactive, &screened) {
        reactive.method = method.clone();
        return Ok(reactive);
    }
    Ok(screened)
}

/// The qsm method whose reactive schedule `lookahead` weighs against its own: the same
/// threshold, harmonics, reconfiguration cap and time scaling, with the rate trigger
/// (lookahead's triggers) and qsm's max-κ grid. `None` for the other methods.
pub fn reactive_alternative(method: &Method) -> Option<Method> {
    let Method::Lookahead(la) = method else { return None };
    Some(Method::Qsm(QsmOptions {
        threshold: la.threshold,
        harmonics: la.harmonics,
        max_reconfigurations: la.max_reconfigurations,
        rate_trigger: true,
        time_scaling: la.time_scaling,
        ..QsmOptions::default()
    }))
}

/// Whether the reactive plan `a` is better than the screened plan `b` for `lookahead`'s
/// choice: a completed plan beats an incomplete one; between two completed plans, fewer
/// pauses, then less total time. Between two stopped plans, fewer pauses, and at equal pauses
/// the screened one stays (it gets further, or stops a step early on purpose,
/// [`Stop::NoEscapeAhead`]): a plan that fails either way should not interrupt the tracking
/// more often than qsm's for the few extra seconds of path the extra pauses buy.
pub fn better_than(a: &Plan, b: &Plan) -> bool {
    use std::cmp::Ordering::*;
    if a.completed() != b.completed() {
        return a.completed();
    }
    if !a.completed() {
        return a.pauses() < b.pauses();
    }
    match a.pauses().cmp(&b.pauses()) {
        Less => true,
        Greater => false,
        Equal => a.total_time() < b.total_time(),
    }
}

/// [`plan_task`] with one schedule: the method's own (`lookahead` without weighing its
/// screened schedule against the reactive one, [`reactive_alternative`]).
pub fn plan_once(
    robot: &Robot,
    task: Task,
    initial: &State,
    path: &DesiredPath,
    method: &Method,
    options: &PlanOptions,
) -> Result<Plan, Error> {
    let leaves = validate(robot, task, initial, path, method, options)?;
    let policy = Policy::of(method, robot);
    let problem = Problem { initial, path, method, options, policy, leaves };
    let (gain, law) = (options.feedback_gain, policy.law);
    if fast_path(robot, task) {
        track(&Core { robot, path, gain, law }, &problem)
    } else {
        track(&CoreN { robot, path, gain, law, task }, &problem)
    }
}

/// What [`track`] plans: the validated problem and the method's policy.
struct Problem<'a> {
    initial: &'a State,
    path: &'a DesiredPath,
    method: &'a Method,
    options: &'a PlanOptions,
    policy: Policy,
    /// The `workspace` stop at the first sample whose desired pose is outside the workspace.
    leaves: Option<Stop>,
}

/// The three-link fast path of `core`, which the reconfiguring methods and the C¹ clock run
/// on (validation refuses them elsewhere, so the error is a guard).
fn three<'c, T: Planar>(core: &'c T, method: &Method) -> Result<&'c Core<'c>, Error> {
    core.three().ok_or_else(|| Error::InvalidParameter {
        field: "method.name".into(),
        message: format!("'{}' needs the three-link robot on the pose task", method.name()),
    })
}

/// The discrete plan: one record per step of the engine's loop (`engine::walk`), with the
/// policy's stop rules and reconfigurations.
fn track<T: Planar>(core: &T, problem: &Problem) -> Result<Plan, Error> {
    let Problem { initial, path, method, options, policy, ref leaves } = *problem;
    let h = options.step;
    let duration = path.duration();
    let n = step_count(duration, h);

    let mut y = core.state_of_state(initial);
    let mut e = core.eval(&y, 0.0);
    // Written so that a NaN κ also counts as singular.
    if e.kappa.partial_cmp(&1e-12) != Some(std::cmp::Ordering::Greater) || !e.finite() {
        return Err(Error::Singular {
            reason: format!("the initial state is singular (κ = {:e})", e.kappa),
        });
    }
    if let Method::None(NoneOptions { kappa_floor, .. }) = method
        && e.kappa < *kappa_floor
    {
        return Err(Error::Singular {
            reason: format!(
                "the initial state has κ = {:e}, below the floor {kappa_floor:e} of method 'none'",
                e.kappa
            ),
        });
    }

    let det_start = e.det;
    let extra = if method.reconfigures() { n } else { 0 };
    let mut records = Vec::with_capacity(n + 1 + extra);
    records.push(record_of(0.0, 0.0, Phase::Track, y.as_ref(), &e, path.pose(0.0)));
    let mut plan = Plan {
        method: method.clone(),
        records: Vec::new(),
        stop: None,
        reconfigurations: Vec::new(),
        options: *options,
    };
    if let Some(stop) = leaves {
        // The desired path leaves the workspace: reported at once, before any tracking or
        // reconfiguration (a reconfiguring method near the edge would otherwise spend
        // reconfiguration after reconfiguration before the exit). The plan holds the start.
        plan.stop = Some(stop.clone());
        plan.records = records;
        return Ok(plan);
    }
    // From here on the whole path is inside the workspace.
    if policy.reconfigures.is_some_and(|r| r.screened) {
        // Plan the start with the whole path in view: reconfigure before the motion if the
        // current state's future is not clear (lookahead.rs).
        match lookahead::prepare(three(core, method)?, method, options, &mut records) {
            Ok(None) => {}
            Ok(Some(report)) => {
                let last = records.last().expect("reconfiguration records");
                y = core.state_of(last);
                e = core.eval(&y, 0.0);
                plan.reconfigurations.push(report);
            }
            Err(stop) => {
                plan.stop = Some(stop);
                plan.records = records;
                return Ok(plan);
            }
        }
    }
    if options.limits.clocked() || policy.clocked {
        // C¹ motion: the same tracking law on a slowed path clock (smooth.rs).
        let core = three(core, method)?;
        // (The same evaluation as `e`, of the fast path's own type.)
        let e = core.eval(&Planar::state_of(core, records.last().expect("the start")), 0.0);
        let run = smooth::Run { core, policy: &policy, method, options };
        run.run(e, &mut plan, &mut records);
        plan.records = records;
        return Ok(plan);
    }
    // Global time = path time + time spent reconfiguring.
    let t_offset = plan.preparatory().map_or(0.0, |r| r.duration);
    let grid = Grid { tau0: 0.0, step: h, n, end: duration };
    let walk =
        Walk { grid, integrator: options.integrator, resolve: policy.resolve, workspace_end: None };
    let reconf = match policy.reconfigures {
        Some(r) => Some((r, three(core, method)?)),
        None => None,
    };
    let mut keeper =
        Discrete { core, problem, grid, det_start, reconf, plan, records, t_offset, pending: None };
    engine::walk(core, &walk, At { k: 0, tau: 0.0, y, e }, &mut keeper);
    let Discrete { mut plan, records, .. } = keeper;
    plan.records = records;
    Ok(plan)
}

/// The discrete plan's keeper: one record per tracking step, global time `t = τ + t_offset`
/// (the time spent reconfiguring), and the policy's stop rules and reconfigurations.
struct Discrete<'a, 'c, T: Planar> {
    core: &'a T,
    problem: &'a Problem<'a>,
    grid: Grid,
    /// `det J_g` at the start.
    det_start: f64,
    /// The method's reconfigurations and the three-link fast path they run on.
    reconf: Option<(Reconfigures, &'c Core<'c>)>,
    plan: Plan,
    records: Vec<Record>,
    t_offset: f64,
    /// QSM triggers: `κ < κ0` at the current state (the paper's rule), or, with
    /// `rate_trigger`, a step that would end above the joint-rate limit; `lookahead`
    /// anticipates the κ trigger by one step (it knows the path ahead): every tracking record
    /// keeps `κ ≥ κ0`. A trigger found at a step is pending at the point it started from.
    pending: Option<Trigger>,
}

impl<T: Planar> Discrete<'_, '_, T> {
    fn just_reconfigured(&self) -> bool {
        self.records.last().map(|r| r.phase) == Some(Phase::Reconfigure)
    }
    fn stop(&mut self, stop: Stop) {
        self.plan.stop = Some(stop);
    }
}

impl<T: Planar> Keeper<T> for Discrete<'_, '_, T> {
    fn point(&mut self, at: &mut AtOf<T>) -> Flow {
        let (core, options) = (self.core, self.problem.options);
        let policy = &self.problem.policy;
        let tau = at.tau;
        let mut t = tau + self.t_offset;
        if let Some(stop) =
            policy.state_stop(&at.e, self.det_start, (t, tau), options.max_joint_rate)
        {
            self.stop(stop);
            return Flow::End;
        }
        if let Some((Reconfigures { threshold, rate_trigger, .. }, three)) = self.reconf {
            let trigger = if at.e.kappa < threshold { Some(Trigger::Kappa) } else { self.pending };
            if let Some(trigger) = trigger {
                if let Some(stop) =
                    policy.reconfiguration_limit(self.plan.reconfigurations.len(), t, at.e.kappa)
                {
                    self.stop(stop);
                    return Flow::End;
                }
                // Whether tracking can go on from a reconfiguration's end state: its next
                // step stays within the joint-rate limit (else the plan stops below), so
                // qsm tries such targets first. The max-κ configuration is not always
                // one: a larger `det J_g` does not bound every joint rate.
                let (k, grid, path) = (at.k, self.grid, self.problem.path);
                let resumes = |s: &State| -> bool {
                    if !rate_trigger || k >= grid.n {
                        return true;
                    }
                    let y = core.state_of_state(s);
                    let e = core.eval(&y, tau);
                    let tau_next = grid.tau(k + 1);
                    let end = path.sample(tau_next);
                    core.step(options.integrator, &y, (tau, tau_next), end, &e)
                        .map(|next| core.eval_with(&next, end.0, end.1))
                        .is_some_and(|e| e.finite() && e.max_rate() <= options.max_joint_rate)
                };
                let due = TriggerAt { t, tau, trigger };
                let method = self.problem.method;
                let report = match reconfigure_at(
                    three,
                    method,
                    options,
                    &mut self.records,
                    due,
                    &resumes,
                ) {
                    Ok(report) => report,
                    Err(stop) => {
                        self.stop(stop);
                        return Flow::End;
                    }
                };
                self.t_offset += report.duration;
                // (A stop after the reconfiguration is dated after it.)
                t = tau + self.t_offset;
                let last = self.records.last().expect("reconfiguration records");
                at.y = core.state_of(last);
                self.plan.reconfigurations.push(report);
                at.e = core.eval(&at.y, tau);
            }
        }
        self.pending = None;
        if !at.e.finite() {
            self.stop(Stop::Diverged { t, max_rate: at.e.max_rate() });
            return Flow::End;
        }
        Flow::Go
    }

    fn end(&mut self, _: &AtOf<T>) {}

    fn workspace(&mut self, _: &AtOf<T>, tau: f64) {
        self.stop(Stop::Workspace { tau, pose: self.problem.path.pose(tau) });
    }

    fn failed(&mut self, at: &AtOf<T>, tau_next: f64, why: Failed) {
        let t = at.tau + self.t_offset;
        let stop = match why {
            Failed::Blowup => self.problem.policy.blowup_stop(&at.e, t),
            Failed::Unresolved { change } => Stop::Unresolved {
                t,
                tau_next,
                change,
                max_change: MAX_STEP_CHANGE,
                smaller_step_helps: finer_steps_resolve(
                    self.core,
                    self.problem.options.integrator,
                    self.problem.method,
                    at,
                    tau_next,
                ),
            },
            Failed::Fault(never) => match never {},
        };
        self.stop(stop);
    }

    fn moved(&mut self, at: &mut AtOf<T>, step: &Step<T>) -> After {
        let (tau, t) = (at.tau, at.tau + self.t_offset);
        let max_joint_rate = self.problem.options.max_joint_rate;
        if let Some((joint, angle, range)) = step.range_exit {
            // The step would leave a joint range: `qsm` reconfigures here (a configuration of
            // the same pose inside the ranges), unless it just did; the others stop.
            if self.reconf.is_none() || self.just_reconfigured() {
                let (min, max) = (range.min, range.max);
                self.stop(Stop::JointRange { t, tau, joint, angle, min, max });
                return After::End;
            }
            self.pending = Some(Trigger::JointRange);
            return After::Again;
        }
        if let Some((r, _)) = self.reconf {
            if r.anticipate && step.e.kappa < r.threshold && !self.just_reconfigured() {
                // (Right after a reconfiguration the step is taken: the trigger then comes at
                // the next record, as in qsm, so the loop cannot stall.)
                self.pending = Some(Trigger::Kappa);
                return After::Again;
            }
            if r.rate_trigger && step.e.max_rate() > max_joint_rate {
                // Predictive: the step would end above the limit, so reconfigure here instead
                // (the rates grow monotonically towards the singular surface, so every
                // tracking interval then stays within the limit).
                if self.just_reconfigured() {
                    let rate = step.e.max_rate();
                    let excluded_by_ranges = self.core.three().is_some_and(|c| {
                        qsm::ranges_exclude_the_best(
                            c.robot,
                            self.records.last().expect("a record"),
                        )
                    });
                    let limit = max_joint_rate;
                    self.stop(Stop::JointRateLimit { t, tau, rate, limit, excluded_by_ranges });
                    return After::End;
                }
                self.pending = Some(Trigger::Rate);
                return After::Again;
            }
        }
        let tau_next = step.tau_next;
        let (y, e) = (step.next.as_ref(), &step.e);
        self.records.push(record_of(
            tau_next + self.t_offset,
            tau_next,
            Phase::Track,
            y,
            e,
            step.desired.0,
        ));
        After::Accept
    }
}

/// Whether a smaller step would resolve the step from `at` to `tau_next` that moved a
/// coordinate by more than [`MAX_STEP_CHANGE`] ([`engine::finer_steps_resolve`]); for
/// `fixedbase` the finer steps must also keep the sign of `det J_m = l1 l2 sin θ2` (its rates
/// diverge where it vanishes, whatever the step).
fn finer_steps_resolve<T: Planar>(
    core: &T,
    integrator: Integrator,
    method: &Method,
    at: &AtOf<T>,
    tau_next: f64,
) -> bool {
    let side = |y: &T::Y| y.as_ref().get(2).map_or(0.0, |t2| t2.sin().signum());
    let start_side = side(&at.y);
    let fixed_base = matches!(method, Method::FixedBase);
    engine::finer_steps_resolve(core, integrator, at, tau_next, |y| {
        !fixed_base || side(y) == start_side
    })
}

/// Where and why a reconfiguration starts: global time `t`, path time `tau`.
#[derive(Debug, Clone, Copy)]
pub(super) struct TriggerAt {
    pub(super) t: f64,
    pub(super) tau: f64,
    pub(super) trigger: Trigger,
}

/// The reconfiguration of a trigger of a reconfiguring method: qsm's max-κ target
/// ([`qsm::reconfigure`]) or lookahead's screened one ([`lookahead::reconfigure`]).
/// `resumes`: whether tracking can go on from a target state (qsm tries those first).
fn reconfigure_at(
    core: &Core,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    due: TriggerAt,
    resumes: &dyn Fn(&State) -> bool,
) -> Result<ReconfigReport, Stop> {
    match method {
        Method::Lookahead(_) | Method::Qsm(QsmOptions { target: Target::Lookahead, .. }) => {
            lookahead::reconfigure(core, method, options, records, due, resumes)
        }
        Method::Qsm(QsmOptions { target: Target::Nearest, .. }) => {
            nearest::reconfigure(core, method, options, records, due, resumes)
        }
        _ => qsm::reconfigure(core.robot, method, options, records, due, resumes),
    }
}

#[cfg(test)]
mod tests;
