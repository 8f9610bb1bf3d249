//! Why a plan ended before the end of its path.
//!
//! A plan that cannot go on is a result, not an error: [`super::plan`] returns what it
//! computed up to that point with a [`Stop`] saying why (`Plan::completed` is then false).
//! Only bad input (a malformed robot, an invalid option, a singular start) is an
//! [`crate::Error`].

use crate::error::Error;
use crate::kinematics::Pose;
use std::fmt;

/// The class of a [`Stop`], for tables and statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum StopClass {
    /// The method met a singularity it cannot handle (`none`'s blow-up, diverging rates).
    Singular,
    /// No configuration with the current end-effector pose has `κ ≥ κ0`: no quasi-self-motion
    /// can escape (a property of the pose, not of the solver).
    NoEscape,
    /// The desired path leaves the workspace of the robot.
    Workspace,
    /// A declared limit cannot be kept (e.g. tracking needs a joint rate above the limit even at
    /// the best configuration of the pose), or the plan would exceed its record budget.
    Limit,
    /// `max_reconfigurations` was reached.
    ReconfigurationLimit,
    /// A numerical solver failed where an answer exists (a defect to be fixed).
    Solver,
}

impl StopClass {
    /// Every class, in the order of the tables.
    pub const ALL: [StopClass; 6] = [
        StopClass::Singular,
        StopClass::NoEscape,
        StopClass::Workspace,
        StopClass::Limit,
        StopClass::ReconfigurationLimit,
        StopClass::Solver,
    ];

    /// `singular`, `no_escape`, `workspace`, `limit`, `reconfiguration_limit` or `solver`.
    pub fn name(self) -> &'static str {
        match self {
            StopClass::Singular => "singular",
            StopClass::NoEscape => "no_escape",
            StopClass::Workspace => "workspace",
            StopClass::Limit => "limit",
            StopClass::ReconfigurationLimit => "reconfiguration_limit",
            StopClass::Solver => "solver",
        }
    }
}

impl fmt::Display for StopClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a plan stopped early. Times `t` are global, `tau` path time, s; rates rad/s.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Stop {
    /// `none` reached the singular blow-up: `κ` below its floor, a rate above `blowup_rate`,
    /// non-finite rates, or a sign change of `det J_g` within a step.
    Singular {
        /// Global time of the stop, s.
        t: f64,
        /// `κ = |det J_g|` there.
        kappa: f64,
        /// The method's `kappa_floor`.
        kappa_floor: f64,
        /// Largest `|θ̇_i|` there, rad/s.
        max_rate: f64,
        /// The method's blow-up rate, rad/s.
        blowup_rate: f64,
        /// `det J_g` changed sign over the last step (the step jumped the surface).
        crossed: bool,
        /// The rates blew up inside an integrator step rather than at a sample.
        within_step: bool,
    },
    /// Joint rates grew without bound or became non-finite (the integration diverged).
    Diverged {
        /// Global time of the stop, s.
        t: f64,
        /// Largest `|θ̇_i|` there, rad/s (may be infinite).
        max_rate: f64,
    },
    /// `timescale`: at path time `tau` the tracking needs `κ` below `kappa_floor` (or `det J_g`
    /// changed sign over a step: the path crosses the singular surface), where the joint rates
    /// of the path grow like `1/κ` and the clock that keeps them at the limit tends to zero
    /// (`clock_rate`, the largest `τ̇` the joint-rate limit allows there): the time scaling
    /// cannot pass the singularity.
    ClockStalled {
        /// Global time of the stop, s.
        t: f64,
        /// Path time of the stop, s.
        tau: f64,
        /// `κ` of the tracking state there.
        kappa: f64,
        /// The method's floor.
        kappa_floor: f64,
        /// Largest clock rate `τ̇` (dimensionless) the joint-rate limit allows there:
        /// `min(limit / max_i |θ'_i(τ)|, 1)` with `θ' = dθ/dτ`.
        clock_rate: f64,
        /// `det J_g` changed sign over the step.
        crossed: bool,
    },
    /// One integrator step would move a joint or the base by more than `max_change` (rad):
    /// the fixed step no longer resolves the motion (diverging explicit integration).
    Unresolved {
        /// Global time of the step's start, s.
        t: f64,
        /// Path time at the step's end, s.
        tau_next: f64,
        /// Largest change of a joint or the base over the step, rad.
        change: f64,
        /// The bound, rad ([`MAX_STEP_CHANGE`](super::MAX_STEP_CHANGE)).
        max_change: f64,
        /// Whether a smaller step would resolve the motion (false where the commanded rates
        /// themselves diverge, as `fixedbase`'s at the fixed-base singularity).
        smaller_step_helps: bool,
    },
    /// The best `κ*` over every configuration with the trigger's end-effector pose is below
    /// the threshold (or the pose has no quasi-self-motion at all).
    NoEscape {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// `κ*`, the largest `κ` over the configurations of the trigger pose.
        best_kappa: f64,
        /// `κ0`.
        threshold: f64,
    },
    /// `lookahead` at a trigger: no configuration of the pose carries the path beyond the next
    /// step — even the max-κ one (`best_kappa`) goes below `threshold` there — so the path is
    /// entering poses without escape, and a reconfiguration would only postpone the stop by a
    /// step (qsm would make it and then stop with [`Stop::NoEscape`]).
    NoEscapeAhead {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// `κ` of the max-κ configuration of the trigger pose.
        best_kappa: f64,
        /// `κ0`.
        threshold: f64,
    },
    /// Spatial `qsm` / `lookahead` (target `lookahead`) at a trigger: of the `candidates`
    /// fiber configurations with `κ ≥ κ0 + margin` within the sampled base rotations,
    /// `screened` were simulated along the rest of the path and none keeps `κ ≥ κ0 + margin`
    /// (and the joint-rate limits, with the rate trigger) to its end.
    NoClearTarget {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// Fiber configurations with `κ ≥ κ0 + margin`.
        candidates: usize,
        /// How many of them were screened.
        screened: usize,
        /// `κ0 + margin`.
        floor: f64,
    },
    /// The desired pose at path time `tau` is outside the workspace (found before tracking:
    /// the plan holds its start record only).
    Workspace {
        /// Path time of the first unreachable sample, s.
        tau: f64,
        /// The desired pose `X_d(τ)` there (rad, m, m).
        pose: Pose,
    },
    /// The desired pose at path time `tau` is inside the workspace of the free chain but not
    /// within the joint ranges: the distance of the end-effector (or, on the pose task, of the
    /// wrist point `r_e − L̂_n u_e`) from the system centre of mass is outside the interval
    /// `reach` that the ranges allow ([`crate::reach`]; found before tracking, the plan holds
    /// its start record only).
    JointRangeReach {
        /// Path time of the first unreachable sample, s.
        tau: f64,
        /// The desired pose `X_d(τ)` there (rad, m, m).
        pose: Pose,
        /// The point's distance from the system centre of mass, m.
        distance: f64,
        /// `[r_min, r_max]` within the joint ranges, m.
        reach: (f64, f64),
        /// Whether the point is the wrist point `r_e − L̂_n u_e` (pose task), else `r_e`.
        wrist: bool,
    },
    /// Tracking needs a joint rate above the limit even right after a reconfiguration (qsm
    /// tries the targets from which the next step stays within the limit first; none of them
    /// could be reached, or there were none).
    JointRateLimit {
        /// Global time of the stop, s.
        t: f64,
        /// Path time of the stop, s.
        tau: f64,
        /// The largest joint rate tracking needs there, rad/s.
        rate: f64,
        /// The joint-rate limit, rad/s ([`PlanOptions::max_joint_rate`](super::PlanOptions)).
        limit: f64,
        /// The joint ranges exclude the max-κ configuration of the pose: the targets left
        /// inside them all need rates above the limit.
        excluded_by_ranges: bool,
    },
    /// The next tracking step would take joint `joint` (0-based) to `angle` outside its range
    /// `[min, max]` (rad): `none` and `dls` stop there; `qsm` only if that happens right after
    /// a reconfiguration.
    JointRange {
        /// Global time of the stop, s.
        t: f64,
        /// Path time of the stop, s.
        tau: f64,
        /// The joint, 0-based.
        joint: usize,
        /// Its angle after the next step, rad.
        angle: f64,
        /// The range's lower end, rad.
        min: f64,
        /// The range's upper end, rad.
        max: f64,
    },
    /// At a trigger no configuration of the end-effector pose inside the joint ranges has `κ`
    /// well above κ0 (`best_kappa` is the largest κ of the pose, ranges ignored).
    NoTargetInRanges {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// The largest `κ` of the pose, joint ranges ignored.
        best_kappa: f64,
        /// `κ0`.
        threshold: f64,
    },
    /// Every one of the `targets` reconfiguration paths tried at this trigger leaves a joint
    /// range (`cause`: the last one's).
    JointRangePath {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// How many reconfiguration targets were tried.
        targets: usize,
        /// Why the last one failed (usually [`Error::LeavesJointRange`]).
        cause: Error,
    },
    /// A reconfiguration is needed again after `count` = `max_reconfigurations`.
    ReconfigurationLimit {
        /// Global time of the trigger that found the limit reached, s.
        t: f64,
        /// `κ` there.
        kappa: f64,
        /// `κ0`.
        threshold: f64,
        /// Reconfigurations made (= `max_reconfigurations`).
        count: usize,
    },
    /// The next reconfiguration would take the plan past its record budget.
    RecordBudget {
        /// Global time of the trigger, s.
        t: f64,
        /// Duration of the reconfiguration that does not fit, s.
        duration: f64,
        /// Records of the plan so far.
        records: usize,
        /// The budget, [`MAX_RECORDS`](super::MAX_RECORDS).
        budget: usize,
    },
    /// A reconfiguration could not be planned or did not close the end-effector loop.
    Solver {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// The solver's error (also [`source`](std::error::Error::source)).
        cause: Error,
    },
    /// No time law of a tracking segment keeps the declared acceleration or torque limits (a
    /// C¹ plan, [`Limits::smooth`](super::Limits::smooth)): the geometric path is followed from
    /// `tau` but the limits cannot be kept along it.
    TimeLaw {
        /// Global time of the segment's start, s.
        t: f64,
        /// Path time of the segment's start, s.
        tau: f64,
        /// The time-law solver's error (also [`source`](std::error::Error::source)).
        cause: Error,
    },
    /// No reconfiguration to any target found keeps the end-effector within the declared
    /// excursion bound (`limits.excursion_m` m, `limits.excursion_deg` as rad here);
    /// `smallest` is the least excursion reached (m, rad), if any chain was planned at all.
    Excursion {
        /// Global time of the trigger, s.
        t: f64,
        /// Path time of the trigger, s.
        tau: f64,
        /// The position bound, m (`limits.excursion_m`), if declared.
        bound_m: Option<f64>,
        /// The attitude bound, rad (`limits.excursion_deg`), if declared.
        bound_rad: Option<f64>,
        /// The least excursion of any planned chain (m, rad), if any was planned.
        smallest: Option<crate::reconfigure::Excursion>,
    },
    /// Spatial robots: the desired end-effector position at path time `tau` is farther from
    /// the system centre of mass (the inertial origin) than the arm can reach at all
    /// (`distance > reach`, the reach bound of [`crate::spatial::SpatialRobot::reach_bound`];
    /// found before tracking, the run holds its start record only).
    OutOfReach {
        /// Path time of the first unreachable sample, s.
        tau: f64,
        /// The desired end-effector position there, m (inertial frame).
        position: [f64; 3],
        /// `|p_d(τ)|`, m.
        distance: f64,
        /// The reach bound, m.
        reach: f64,
    },
    /// Spatial robots: the end-effector fell behind the desired path by more than the tracking
    /// tolerance (`position` m or `orientation` rad above `tolerance_m` / `tolerance_rad`).
    /// `beyond_reach`: the desired position is farther from the system centre of mass than
    /// the end-effector got, so the path is leaving the workspace (class `workspace`); else the
    /// method cannot follow the path near a singularity (class `singular`).
    TrackingLost {
        /// Global time of the stop, s.
        t: f64,
        /// Position error `|p_d − p_e|`, m.
        position: f64,
        /// Orientation error, the angle of `R_d R_eᵀ`, rad.
        orientation: f64,
        /// The position tolerance, m.
        tolerance_m: f64,
        /// The orientation tolerance, rad.
        tolerance_rad: f64,
        /// `κ` there.
        kappa: f64,
        /// Whether the desired position lies beyond the end-effector, seen from the system CoM.
        beyond_reach: bool,
    },
    /// Spatial robots: the next tracking step would take joint `joint` (0-based) to `value`
    /// outside its declared range `[lower, upper]` (URDF `<limit lower upper>`; rad, or m for
    /// a prismatic joint).
    UrdfJointRange {
        /// Global time of the stop, s.
        t: f64,
        /// The joint, 0-based.
        joint: usize,
        /// Its coordinate after the next step, rad or m.
        value: f64,
        /// The range's lower end, rad or m.
        lower: f64,
        /// The range's upper end, rad or m.
        upper: f64,
        /// Whether the joint is prismatic (values in m).
        prismatic: bool,
    },
}

impl Stop {
    /// Whether `duration / step` more records fit beside `records` in the plan's budget
    /// ([`MAX_RECORDS`](super::MAX_RECORDS)); else the [`Stop::RecordBudget`] dated `t`.
    pub(crate) fn check_records(
        t: f64,
        duration: f64,
        step: f64,
        records: usize,
    ) -> Result<(), Stop> {
        let budget = super::MAX_RECORDS;
        let count = duration / step;
        if (count + records as f64).partial_cmp(&(budget as f64)) != Some(std::cmp::Ordering::Less)
        {
            return Err(Stop::RecordBudget { t, duration, records, budget });
        }
        Ok(())
    }

    /// Moves the stop's global time later by `dt` (a plan retimed before it; path times
    /// stay).
    pub(crate) fn delay(&mut self, dt: f64) {
        match self {
            Stop::Singular { t, .. }
            | Stop::Diverged { t, .. }
            | Stop::ClockStalled { t, .. }
            | Stop::Unresolved { t, .. }
            | Stop::NoEscape { t, .. }
            | Stop::NoEscapeAhead { t, .. }
            | Stop::NoClearTarget { t, .. }
            | Stop::JointRateLimit { t, .. }
            | Stop::JointRange { t, .. }
            | Stop::NoTargetInRanges { t, .. }
            | Stop::JointRangePath { t, .. }
            | Stop::ReconfigurationLimit { t, .. }
            | Stop::RecordBudget { t, .. }
            | Stop::Solver { t, .. }
            | Stop::TimeLaw { t, .. }
            | Stop::Excursion { t, .. }
            | Stop::TrackingLost { t, .. }
            | Stop::UrdfJointRange { t, .. } => *t += dt,
            Stop::Workspace { .. } | Stop::JointRangeReach { .. } | Stop::OutOfReach { .. } => {}
        }
    }

    /// The class of this stop.
    pub fn class(&self) -> StopClass {
        match self {
            Stop::Singular { .. }
            | Stop::Diverged { .. }
            | Stop::Unresolved { .. }
            | Stop::ClockStalled { .. } => StopClass::Singular,
            Stop::NoEscape { .. } | Stop::NoEscapeAhead { .. } | Stop::NoClearTarget { .. } => {
                StopClass::NoEscape
            }
            Stop::Workspace { .. } | Stop::JointRangeReach { .. } | Stop::OutOfReach { .. } => {
                StopClass::Workspace
            }
            Stop::TrackingLost { beyond_reach: true, .. } => StopClass::Workspace,
            Stop::TrackingLost { beyond_reach: false, .. } => StopClass::Singular,
            Stop::JointRateLimit { .. }
            | Stop::RecordBudget { .. }
            | Stop::JointRange { .. }
            | Stop::NoTargetInRanges { .. }
            | Stop::JointRangePath { .. }
            | Stop::Excursion { .. }
            | Stop::UrdfJointRange { .. }
            | Stop::TimeLaw { .. } => StopClass::Limit,
            Stop::ReconfigurationLimit { .. } => StopClass::ReconfigurationLimit,
            Stop::Solver { .. } => StopClass::Solver,
        }
    }

    /// The global time of a stop of class [`StopClass::Singular`] (`none`'s blow-up, a
    /// diverged or unresolved step, a stalled clock, a lost path near a singularity), s;
    /// `None` for every other stop.
    pub fn singular_time(&self) -> Option<f64> {
        match self {
            Stop::Singular { t, .. }
            | Stop::Diverged { t, .. }
            | Stop::ClockStalled { t, .. }
            | Stop::Unresolved { t, .. }
            | Stop::TrackingLost { t, beyond_reach: false, .. } => Some(*t),
            _ => None,
        }
    }

    /// The path time of a path leaving the workspace, found before tracking
    /// ([`Stop::Workspace`], [`Stop::JointRangeReach`], [`Stop::OutOfReach`]), s.
    pub fn workspace_tau(&self) -> Option<f64> {
        match self {
            Stop::Workspace { tau, .. }
            | Stop::JointRangeReach { tau, .. }
            | Stop::OutOfReach { tau, .. } => Some(*tau),
            _ => None,
        }
    }
}

/// A path time as written: rounded to 1e-9 s, shortest digits (`1.88`, not
/// `1.8800000000000001`).
fn show_time(tau: f64) -> String {
    let r = (tau * 1e9).round() / 1e9;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let deg = f64::to_degrees;
        match self {
            Stop::Singular { t, within_step: true, .. } => {
                write!(f, "singular at t = {t:.3} s: joint rates blew up within the step")
            }
            Stop::Singular { t, kappa, kappa_floor, max_rate, blowup_rate, crossed, .. } => {
                write!(
                    f,
                    "singular at t = {t:.3} s: κ = {kappa:.3e} (floor {kappa_floor:e}), largest \
                     joint rate {:.4e} °/s (limit {:e} °/s){}",
                    deg(*max_rate),
                    crate::angle::degrees_as_written(*blowup_rate),
                    if *crossed { ", det J_g changed sign" } else { "" }
                )
            }
            Stop::Diverged { t, max_rate } => write!(
                f,
                "diverged at t = {t:.3} s: the joint rates grew without bound (largest {:.4e} °/s)",
                deg(*max_rate)
            ),
            Stop::ClockStalled { t, tau, kappa, kappa_floor, clock_rate, crossed } => write!(
                f,
                "the path clock stalled at t = {t:.3} s (τ = {tau:.4} s): κ = {kappa:.3e}{} \
                 (floor {kappa_floor:e}); keeping the joint-rate limit would need τ̇ ≤ {:.3e}, \
                 so time scaling cannot pass this singularity",
                if *crossed { " and det J_g changed sign" } else { "" },
                clock_rate
            ),
            Stop::Unresolved { t, tau_next, change, max_change, smaller_step_helps } => write!(
                f,
                "diverged at t = {t:.3} s: the step to τ = {tau_next:.3} s would move a joint or \
                 the base by {:.3}° (more than {}° per step), so the integrator no longer \
                 resolves the motion; {}",
                deg(*change),
                crate::angle::degrees_as_written(*max_change),
                if *smaller_step_helps {
                    "use a smaller step"
                } else {
                    "the commanded joint rates diverge (a singularity of the method's Jacobian), \
                     which a finer integration does not avoid"
                }
            ),
            Stop::NoEscape { t, tau, best_kappa, threshold } => write!(
                f,
                "no escape at t = {t:.3} s (τ = {tau:.3} s): the largest κ at the current \
                 end-effector pose is {best_kappa:.6}, not above κ0 = {threshold}; no \
                 quasi-self-motion can leave the singular region here"
            ),
            Stop::NoClearTarget { t, tau, candidates, screened, floor } => write!(
                f,
                "no escape at t = {t:.3} s (τ = {tau:.3} s): none of the {screened} screened of \
                 {candidates} configurations of the end-effector pose with κ ≥ {floor} keeps the \
                 rest of the path at κ ≥ {floor} (within the joint-rate limits)"
            ),
            Stop::NoEscapeAhead { t, tau, best_kappa, threshold } => write!(
                f,
                "no escape ahead at t = {t:.3} s (τ = {tau:.3} s): every configuration of the \
                 current end-effector pose, the max-κ one (κ = {best_kappa:.6}) included, goes \
                 below κ0 = {threshold} within the next step; the path enters poses without \
                 quasi-self-motion out of the singular region"
            ),
            Stop::Workspace { tau, pose } => write!(
                f,
                "the desired pose at τ = {} s (attitude {:.4}°, x {:.4} m, y {:.4} m) is outside \
                 the workspace of this robot (the whole path is checked before tracking)",
                show_time(*tau),
                deg(pose.attitude),
                pose.x,
                pose.y
            ),
            Stop::JointRangeReach { tau, pose, distance, reach, wrist } => write!(
                f,
                "the desired pose at τ = {} s (attitude {:.4}°, x {:.4} m, y {:.4} m) is outside \
                 the workspace of this robot within its joint ranges: {} is {distance:.4} m from \
                 the system centre of mass, and the joint ranges (link[j].angle_range_deg) allow \
                 [{:.4}, {:.4}] m (the whole path is checked before tracking)",
                show_time(*tau),
                deg(pose.attitude),
                pose.x,
                pose.y,
                if *wrist { "its wrist point r_e − L̂n u_e" } else { "the end-effector" },
                reach.0,
                reach.1
            ),
            Stop::JointRateLimit { t, tau, rate, limit, excluded_by_ranges } => write!(
                f,
                "tracking would need a joint rate of {:.3} °/s, above the limit {} °/s, at t = \
                 {t:.3} s (τ = {tau:.3} s) even right after a reconfiguration (no configuration \
                 of this pose that lets tracking go on within the limit could be reached: the \
                 max-κ one and the fallbacks were tried); {}",
                deg(*rate),
                crate::angle::degrees_as_written(*limit),
                if *excluded_by_ranges {
                    "the joint ranges (link[j].angle_range_deg) exclude the max-κ configuration \
                     of this pose, and the targets inside them need faster joints"
                } else {
                    "the path is too fast for this limit here"
                }
            ),
            Stop::JointRange { t, tau, joint, angle, min, max } => write!(
                f,
                "joint {} would leave its range at t = {t:.3} s (τ = {tau:.3} s): the next step \
                 takes θ{} to {:.3}°, outside [{:.3}, {:.3}]° (link[{}].angle_range_deg)",
                joint + 1,
                joint + 1,
                deg(*angle),
                deg(*min),
                deg(*max),
                joint + 1
            ),
            Stop::NoTargetInRanges { t, tau, best_kappa, threshold } => write!(
                f,
                "no reconfiguration target at t = {t:.3} s (τ = {tau:.3} s): no configuration of \
                 the end-effector pose inside the joint ranges has κ well above κ0 = {threshold} \
                 (the largest κ of the pose, ranges ignored, is {best_kappa:.6})"
            ),
            Stop::JointRangePath { t, tau, targets, cause } => write!(
                f,
                "no reconfiguration inside the joint ranges at t = {t:.3} s (τ = {tau:.3} s): \
                 the paths to all {targets} targets of the pose leave a range (last: {cause})"
            ),
            Stop::ReconfigurationLimit { t, kappa, threshold, count } => write!(
                f,
                "a reconfiguration is needed again at t = {t:.3} s (κ = {kappa:.4}, κ0 = \
                 {threshold}) after {count} reconfigurations (method.max_reconfigurations); the \
                 path keeps returning to the singular region"
            ),
            Stop::RecordBudget { t, duration, records, budget } => write!(
                f,
                "the reconfiguration at t = {t:.3} s takes {duration:.4e} s; with the {records} \
                 records so far its samples exceed the budget of {budget} records (raise the \
                 joint-rate limit or the step)"
            ),
            Stop::Excursion { t, tau, bound_m, bound_rad, smallest } => {
                let show = |m: Option<f64>, r: Option<f64>| {
                    let mut parts = Vec::new();
                    if let Some(m) = m {
                        parts.push(format!("{m:.3} m"));
                    }
                    if let Some(r) = r {
                        parts.push(format!("{:.3}°", deg(r)));
                    }
                    parts.join(" and ")
                };
                write!(
                    f,
                    "no reconfiguration at t = {t:.3} s (τ = {tau:.3} s) keeps the end-effector \
                     within {} of its trigger pose (limits.excursion_m / limits.excursion_deg)",
                    show(*bound_m, *bound_rad)
                )?;
                match smallest {
                    Some(e) => write!(
                        f,
                        "; the smallest excursion found is {}",
                        show(bound_m.map(|_| e.position), bound_rad.map(|_| e.attitude))
                    ),
                    None => Ok(()),
                }
            }
            Stop::Solver { t, tau, cause } => {
                write!(f, "the reconfiguration at t = {t:.3} s (τ = {tau:.3} s) failed: {cause}")
            }
            Stop::OutOfReach { tau, position: p, distance, reach } => write!(
                f,
                "the desired end-effector position at τ = {} s (x {:.4} m, y {:.4} m, z {:.4} m) \
                 is {distance:.4} m from the system centre of mass, beyond the arm's reach of \
                 {reach:.4} m: outside the workspace of this robot (the whole path is checked \
                 before tracking)",
                show_time(*tau),
                p[0],
                p[1],
                p[2]
            ),
            Stop::TrackingLost {
                t,
                position,
                orientation,
                tolerance_m,
                tolerance_rad,
                kappa,
                beyond_reach,
            } => write!(
                f,
                "the end-effector lost the path at t = {t:.3} s: tracking error {position:.4e} m, \
                 {:.4e}° (tolerance {tolerance_m} m, {}°), κ = {kappa:.3e}; {}",
                deg(*orientation),
                crate::angle::degrees_as_written(*tolerance_rad),
                if *beyond_reach {
                    "the desired pose lies beyond the arm's reach (outside the workspace)"
                } else {
                    "the method cannot follow the path near this singularity"
                }
            ),
            Stop::UrdfJointRange { t, joint, value, lower, upper, prismatic } => {
                let (s, u) = if *prismatic { (1.0, "m") } else { (deg(1.0), "°") };
                write!(
                    f,
                    "joint {} would leave its range at t = {t:.3} s: the next step takes q{} to \
                     {:.4} {u}, outside [{:.4}, {:.4}] {u} (the URDF <limit lower upper>)",
                    joint + 1,
                    joint + 1,
                    value * s,
                    lower * s,
                    upper * s
                )
            }
            Stop::TimeLaw { t, tau, cause } => write!(
                f,
                "the declared limits cannot be kept along the tracking from t = {t:.3} s (τ = \
                 {tau:.3} s): {cause}"
            ),
        }
    }
}

/// A stop is an error a caller may propagate with `?`; the solver's own error, when there is
/// one, is its [`source`](std::error::Error::source).
impl std::error::Error for Stop {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Stop::Solver { cause, .. }
            | Stop::JointRangePath { cause, .. }
            | Stop::TimeLaw { cause, .. } => Some(cause),
            _ => None,
        }
    }
}

#[cfg(test)]
mod error_tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn a_solver_stop_carries_its_cause_as_source() {
        let cause = Error::NoConvergence { what: "residual 1e-3 rad".into() };
        let stop = Stop::Solver { t: 1.0, tau: 1.0, cause: cause.clone() };
        let source = stop.source().expect("a solver stop has a source");
        assert_eq!(source.to_string(), cause.to_string());
        assert!(stop.to_string().ends_with(&cause.to_string()), "{stop}");
        let stop = Stop::Workspace { tau: 2.0, pose: crate::Pose::new(0.0, 1.0, 2.0) };
        assert!(stop.source().is_none());
    }

    #[test]
    fn the_messages_name_the_cause_in_one_unit() {
        let unresolved = |smaller_step_helps| Stop::Unresolved {
            t: 1.0,
            tau_next: 1.01,
            change: 0.3,
            max_change: 10f64.to_radians(),
            smaller_step_helps,
        };
        let helps = unresolved(true).to_string();
        assert!(helps.ends_with("use a smaller step") && helps.contains("(more than 10° per"));
        let no = unresolved(false).to_string();
        assert!(!no.contains("smaller step") && no.contains("does not avoid"), "{no}");
        let rate = |excluded_by_ranges| Stop::JointRateLimit {
            t: 3.0,
            tau: 2.0,
            rate: 1.2,
            limit: 60f64.to_radians(),
            excluded_by_ranges,
        };
        let fast = rate(false).to_string();
        assert!(
            fast.contains("above the limit 60 °/s")
                && fast.ends_with("too fast for this limit here")
        );
        let ranged = rate(true).to_string();
        assert!(
            ranged.contains("joint ranges (link[j].angle_range_deg) exclude")
                && !ranged.contains("too fast")
        );
        // One unit per message: rates in °/s, never rad/s beside them.
        for m in [helps, no, fast, ranged] {
            assert!(!m.contains("rad/s"), "{m}");
        }
    }

    #[test]
    fn angles_and_rates_read_in_degrees_as_written() {
        let singular = Stop::Singular {
            t: 3.5,
            kappa: 1e-7,
            kappa_floor: 1e-6,
            max_rate: 2.0,
            blowup_rate: 1e4f64.to_radians(),
            crossed: false,
            within_step: false,
        };
        let text = singular.to_string();
        assert!(text.contains("(limit 1e4 °/s)") && !text.contains("rad"), "{text}");
        let lost = Stop::TrackingLost {
            t: 1.0,
            position: 0.1,
            orientation: 0.01,
            tolerance_m: 0.05,
            tolerance_rad: 5f64.to_radians(),
            kappa: 1e-3,
            beyond_reach: false,
        };
        let text = lost.to_string();
        assert!(text.contains("(tolerance 0.05 m, 5°)") && !text.contains("rad"), "{text}");
        // A path time as written, not its binary rounding.
        let w = Stop::Workspace { tau: 1.88 + 2e-16, pose: crate::Pose::new(0.5, 1.0, 2.0) };
        assert!(w.to_string().starts_with("the desired pose at τ = 1.88 s (attitude 28.6479°"));
    }

    #[test]
    fn singular_time_is_given_exactly_for_the_singular_class() {
        let cause = Error::NoConvergence { what: "x".into() };
        let pose = crate::Pose::new(0.0, 1.0, 2.0);
        let stops = [
            Stop::Diverged { t: 1.0, max_rate: 1.0 },
            Stop::ClockStalled {
                t: 1.0,
                tau: 1.0,
                kappa: 1e-4,
                kappa_floor: 1e-3,
                clock_rate: 0.0,
                crossed: false,
            },
            Stop::Unresolved {
                t: 1.0,
                tau_next: 1.1,
                change: 1.0,
                max_change: 0.7,
                smaller_step_helps: true,
            },
            Stop::Workspace { tau: 1.0, pose },
            Stop::Solver { t: 1.0, tau: 1.0, cause },
            Stop::ReconfigurationLimit { t: 1.0, kappa: 0.01, threshold: 0.05, count: 20 },
        ];
        for stop in stops {
            let singular = stop.class() == StopClass::Singular;
            assert_eq!(stop.singular_time(), singular.then_some(1.0), "{stop:?}");
        }
    }
}
