//! 6-D end-effector path tracking (resolved motion rate control with the generalized
//! Jacobian) for spatial free-floating robots.
//!
//! **Desired path.** Waypoints `(t_k, p_k, R_k)` from the start pose at `t = 0`, rest to
//! rest. Position: per coordinate a cubic Hermite interpolant with zero end velocities and
//! interior velocities from the neighbouring chords (`(p_{k+1} − p_{k−1})/(t_{k+1} − t_{k−1})`),
//! C¹. Orientation: on each segment `R(t) = R_k exp([ξ(u)]ₓ)`, `ξ` a cubic Hermite curve in
//! the tangent space of `R_k` with `ξ(0) = 0`, `ξ(1) = Δ_k = log(R_kᵀ R_{k+1})`, end slopes
//! from the knot angular velocities (zero at the ends; interior: the mean of the adjacent
//! chords' rates `Δ/h`) — so `R` is C¹ (the body angular velocity `dexp_{−ξ}(ξ̇)` is
//! continuous at knots), the rotational analogue of the position curve.
//!
//! **Control law.** With the pose error `e_p = p_d − p_e`, `e_R = log(R_d R_eᵀ)` (world
//! axes) and gain `K` (1/s), the commanded twist is `V = [ω_d + K e_R; v_d + K e_p]` and the
//! joint rates `q̇ = J_g⁺ V` (`none`: the plain (pseudo-)inverse) or
//! `q̇ = Σ_i σ_i/(σ_i² + λ²) v_i u_iᵀ V` (`dls`, SVD `J_g = Σ σ_i u_i v_iᵀ`), with
//! `λ² = λ²_m (1 + cos(π κ/κ0))/2` below the threshold `κ0` and 0 above (the planar Eq. 40
//! shape): the damping acts where `σ_i² ≲ λ²`, i.e. on the small singular values only.
//!
//! **Integration.** Joints by RK4, base orientation by RKMK4 with the same stages
//! (`Ṙ0 = R0 [B̃_ω q̇]ₓ`); the base position follows from the CoM constraint. The law and
//! its step are the planning engine's tracker for the URDF chain (`SpatialTracker`); the
//! steps are the engine's one loop (`planner::engine::walk`) with the keepers of this file
//! (`none`, `dls`) and of [`super::qsm`].

use super::base_motion::dexp_inv_neg;
use super::kinematics::Core;
use super::limits::JointLimits;
use super::model::{MAX_JOINTS, SpatialRobot};
use super::qsm::{SpatialQsmOptions, SpatialReconfiguration};
use crate::error::Error;
use crate::model::MAX_BODIES;
use crate::numeric::hermite::cubic_hermite;
use crate::planner::engine::{
    self, Advance, After, At, AtOf, Failed, Flow, Grid, Keeper, Step, Tracker, Walk,
};
use crate::planner::{
    Integrator, LIMIT_TOLERANCE, LimitKind, LimitViolation, Limits, Phase, Stop, StopClass,
};
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3, Vector6,
};
use std::cell::RefCell;
use std::f64::consts::TAU;

/// `dexp_{−ξ}(v) = v − ((1 − cos a)/a²) ξ × v + ((a − sin a)/a³) ξ × (ξ × v)`: the body
/// angular velocity of `exp([ξ(t)]ₓ)` for `ξ̇ = v`.
fn dexp_neg(xi: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let a2 = xi.norm_squared();
    let (c1, c2) = if a2 < 1e-4 {
        // Series: 1/2 − a²/24 + a⁴/720, 1/6 − a²/120 + a⁴/5040 (next terms < 1e-15 here).
        (0.5 - a2 / 24.0 + a2 * a2 / 720.0, 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0)
    } else {
        let a = a2.sqrt();
        ((1.0 - a.cos()) / a2, (a - a.sin()) / (a2 * a))
    };
    let xv = xi.cross(v);
    v - xv * c1 + xi.cross(&xv) * c2
}

/// One waypoint of a 6-D path: the end-effector pose reached at time `time` (s, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseWaypoint {
    /// Time the pose is reached, s (after the previous waypoint; the start is at `t = 0`).
    pub time: f64,
    /// m, world axes.
    pub position: Vector3<f64>,
    /// End-effector orientation `R_k` (end-effector axes to world axes).
    pub orientation: UnitQuaternion<f64>,
}

/// A desired 6-D end-effector path from a start pose at `t = 0`, rest to rest: through
/// waypoints ([`PosePath::new`]) or a screw motion ([`PosePath::screw`]); after its end it
/// rests there.
#[derive(Debug, Clone, PartialEq)]
pub struct PosePath {
    kind: PoseKind,
}

#[derive(Debug, Clone, PartialEq)]
enum PoseKind {
    Knots(Knots),
    Screw(ScrewMotion),
}

/// A screw motion of the end-effector about an axis: the position turns by `sweep` (rad,
/// right-handed about `axis`) about the line through `axis_point` along `axis` while it
/// advances `advance` (m) along it — a helix; with `rotate` the orientation turns with it
/// (a rigid screw motion), else it stays at the start's. The turned angle follows a
/// trapezoidal profile over `duration` with ramps `ramp` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Screw {
    /// A point of the axis, m, world axes.
    pub axis_point: Vector3<f64>,
    /// The axis direction (any length > 0; normalised).
    pub axis: Vector3<f64>,
    /// Turned angle, rad, `≠ 0`.
    pub sweep: f64,
    /// Advance along the axis over the whole sweep, m (0: a circle).
    pub advance: f64,
    /// Whether the end-effector orientation turns with the screw.
    pub rotate: bool,
    /// Motion time, s, in `(0, MAX_WAYPOINT_TIME]`.
    pub duration: f64,
    /// Ramp time at each end, s, in `[0, duration/2]`.
    pub ramp: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ScrewMotion {
    centre: Vector3<f64>,
    axis: nalgebra::Unit<Vector3<f64>>,
    /// `p0 − centre`.
    arm: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
    /// Advance per radian, m.
    lead: f64,
    rotate: bool,
    turn: crate::path::Trapezoid,
}

#[derive(Debug, Clone, PartialEq)]
struct Knots {
    times: Vec<f64>,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    orientations: Vec<UnitQuaternion<f64>>,
    /// `Δ_k = log(R_kᵀ R_{k+1})` per segment.
    deltas: Vec<Vector3<f64>>,
    /// Knot body angular velocities.
    omegas: Vec<Vector3<f64>>,
}

/// A sample of the desired path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// The desired end-effector pose `(p_d, R_d)` in the world frame (m).
    pub pose: Isometry3<f64>,
    /// `[ω; v]`, world axes (rad/s, m/s).
    pub twist: Vector6<f64>,
}

impl PosePath {
    /// Validates: at least one waypoint, strictly increasing times after 0 up to
    /// [`MAX_WAYPOINT_TIME`], positions within `±`[`MAX_WAYPOINT_POSITION_M`], finite
    /// orientations. Errors name the waypoint (from 1).
    pub fn new(start: Isometry3<f64>, waypoints: &[PoseWaypoint]) -> Result<PosePath, Error> {
        let bad = |what: String| Err(Error::InvalidArgument { what });
        if waypoints.is_empty() {
            return bad("a path needs at least one waypoint".into());
        }
        let mut times = vec![0.0];
        let mut positions = vec![start.translation.vector];
        let mut orientations = vec![start.rotation];
        for (k, w) in waypoints.iter().enumerate() {
            let prev = *times.last().unwrap();
            if !(w.time.is_finite() && w.time > prev && w.time <= MAX_WAYPOINT_TIME) {
                return bad(format!(
                    "waypoint {}: t must be a number greater than {prev} (the previous time) and \
                     at most {MAX_WAYPOINT_TIME:e} s, got {}",
                    k + 1,
                    crate::error::show_number(w.time)
                ));
            }
            if !w.orientation.coords.iter().all(|v| v.is_finite()) {
                return bad(format!("waypoint {}: orientation must be finite", k + 1));
            }
            if !w.position.iter().all(|v| v.is_finite() && v.abs() <= MAX_WAYPOINT_POSITION_M) {
                return bad(format!(
                    "waypoint {}: position coordinates must be numbers in [-{m:e}, {m:e}] m, got \
                     [{}, {}, {}]",
                    k + 1,
                    crate::error::show_number(w.position.x),
                    crate::error::show_number(w.position.y),
                    crate::error::show_number(w.position.z),
                    m = MAX_WAYPOINT_POSITION_M
                ));
            }
            times.push(w.time);
            positions.push(w.position);
            orientations.push(w.orientation);
        }
        let m = times.len();
        let mut velocities = vec![Vector3::zeros(); m];
        for k in 1..m - 1 {
            velocities[k] = (positions[k + 1] - positions[k - 1]) / (times[k + 1] - times[k - 1]);
        }
        let deltas: Vec<Vector3<f64>> = (0..m - 1)
            .map(|k| (orientations[k].inverse() * orientations[k + 1]).scaled_axis())
            .collect();
        let mut omegas = vec![Vector3::zeros(); m];
        for k in 1..m - 1 {
            // The rotation vector of a segment is the same in the frames at both of its ends.
            omegas[k] = (deltas[k - 1] / (times[k] - times[k - 1])
                + deltas[k] / (times[k + 1] - times[k]))
                * 0.5;
        }
        let knots = Knots { times, positions, velocities, orientations, deltas, omegas };
        Ok(PosePath { kind: PoseKind::Knots(knots) })
    }

    /// The screw motion `screw` from `start`: with `ψ(t)` the trapezoid of the sweep, `â` the
    /// axis and `r(ψ) = Rot(â, ψ)(p0 − c)`,
    /// `p(t) = c + r(ψ) + â (advance/sweep) ψ`, `v = ψ̇ (â × r + â advance/sweep)`, and with
    /// `rotate` `R(t) = Rot(â, ψ) R0`, `ω = ψ̇ â` (else `R0`, `ω = 0`): on the helix to
    /// rounding, with exactly that profile. Errors name the field (`path.screw.*`).
    pub fn screw(start: Isometry3<f64>, screw: Screw) -> Result<PosePath, Error> {
        let bad = |name: &str, message: String| {
            Err(Error::InvalidParameter { field: format!("path.screw.{name}"), message })
        };
        let m = MAX_WAYPOINT_POSITION_M;
        if !screw.axis_point.iter().all(|v| v.is_finite() && v.abs() <= m) {
            return bad("axis_point", format!("must be numbers in [-{m:e}, {m:e}] m"));
        }
        let norm = screw.axis.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return bad("axis", "must be a finite direction of length > 0".into());
        }
        if !(screw.sweep.is_finite() && screw.sweep != 0.0) {
            return bad("sweep_deg", "must be a finite angle ≠ 0".into());
        }
        if !(screw.advance.is_finite() && screw.advance.abs() <= m) {
            return bad("advance", format!("must be a number in [-{m:e}, {m:e}] m"));
        }
        if screw.duration.is_nan() || screw.duration > MAX_WAYPOINT_TIME {
            return bad("duration", format!("must be at most {MAX_WAYPOINT_TIME:e} s"));
        }
        let rate = screw.sweep / (screw.duration - screw.ramp);
        let turn = crate::path::Trapezoid::new(rate, screw.ramp, screw.duration, "path.screw")?;
        let motion = ScrewMotion {
            centre: screw.axis_point,
            axis: nalgebra::Unit::new_normalize(screw.axis),
            arm: start.translation.vector - screw.axis_point,
            orientation: start.rotation,
            lead: screw.advance / screw.sweep,
            rotate: screw.rotate,
            turn,
        };
        Ok(PosePath { kind: PoseKind::Screw(motion) })
    }

    /// The path's end time (the last waypoint's, or the screw's duration), s.
    pub fn duration(&self) -> f64 {
        match &self.kind {
            PoseKind::Knots(k) => *k.times.last().unwrap(),
            PoseKind::Screw(s) => s.turn.duration,
        }
    }

    /// The desired pose and twist at `t`.
    pub fn sample(&self, t: f64) -> PathSample {
        match &self.kind {
            PoseKind::Knots(k) => k.sample(t),
            PoseKind::Screw(s) => s.sample(t),
        }
    }
}

impl ScrewMotion {
    fn sample(&self, t: f64) -> PathSample {
        let psi = self.turn.displacement(t);
        let rate = self.turn.velocity(t);
        let turn = UnitQuaternion::from_axis_angle(&self.axis, psi);
        let r = turn * self.arm;
        let a = self.axis.into_inner();
        let p = self.centre + r + a * (self.lead * psi);
        let v = (a.cross(&r) + a * self.lead) * rate;
        let (orientation, w) = if self.rotate {
            (turn * self.orientation, a * rate)
        } else {
            (self.orientation, Vector3::zeros())
        };
        PathSample {
            pose: Isometry3::from_parts(Translation3::from(p), orientation),
            twist: Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z),
        }
    }
}

impl Knots {
    fn sample(&self, t: f64) -> PathSample {
        let last = self.times.len() - 1;
        if t <= 0.0 || t >= self.times[last] {
            let k = if t <= 0.0 { 0 } else { last };
            return PathSample {
                pose: Isometry3::from_parts(
                    Translation3::from(self.positions[k]),
                    self.orientations[k],
                ),
                twist: Vector6::zeros(),
            };
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        let u = (t - self.times[k]) / h;
        let (mut p, mut v) = (Vector3::zeros(), Vector3::zeros());
        for c in 0..3 {
            (p[c], v[c]) = cubic_hermite(
                self.positions[k][c],
                self.positions[k + 1][c],
                self.velocities[k][c],
                self.velocities[k + 1][c],
                h,
                u,
            );
        }
        // ξ: Hermite from 0 to Δ with slopes ξ̇(0) = ω_k, ξ̇(1) = dexp⁻¹_{−Δ}(ω_{k+1}).
        let delta = self.deltas[k];
        let m0 = self.omegas[k];
        let m1 = dexp_inv_neg(&delta, &self.omegas[k + 1]);
        let (mut xi, mut xid) = (Vector3::zeros(), Vector3::zeros());
        for c in 0..3 {
            (xi[c], xid[c]) = cubic_hermite(0.0, delta[c], m0[c], m1[c], h, u);
        }
        let r = self.orientations[k] * UnitQuaternion::from_scaled_axis(xi);
        let w = r * dexp_neg(&xi, &xid);
        PathSample {
            pose: Isometry3::from_parts(Translation3::from(p), r),
            twist: Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z),
        }
    }
}

/// Singularity handling of the tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackingMethod {
    /// Plain (pseudo-)inverse; stops when `κ < kappa_floor` or a joint rate exceeds
    /// `blowup_rate` (rad/s or m/s) or is not finite.
    None {
        /// Smallest `κ` tracked through; below it the run stops.
        kappa_floor: f64,
        /// Largest `|q̇_i|` tracked through, rad/s (revolute) or m/s (prismatic).
        blowup_rate: f64,
    },
    /// Damped least squares: `λ² = max_damping · (1 + cos(π κ/κ0))/2` for `κ < threshold`.
    Dls {
        /// `κ0`: damping acts for `κ < κ0`.
        threshold: f64,
        /// `λ²_m`, the damping `λ²` at `κ = 0` (units of `σ²`).
        max_damping: f64,
    },
    /// Quasi-self-motion: exact tracking, reconfigurations before `κ < κ0`
    /// ([`super::qsm`]).
    Qsm(SpatialQsmOptions),
    /// `Qsm` that first screens the initial state and reconfigures at `τ = 0` when that keeps
    /// the whole path clear ([`super::qsm`]).
    Lookahead(SpatialQsmOptions),
}

impl TrackingMethod {
    /// Short machine-readable name (`none`, `dls`, `qsm`, `lookahead`), as in scenario files
    /// and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            TrackingMethod::None { .. } => "none",
            TrackingMethod::Dls { .. } => "dls",
            TrackingMethod::Qsm(_) => "qsm",
            TrackingMethod::Lookahead(_) => "lookahead",
        }
    }

    /// Checks the parameters: `kappa_floor` finite and ≥ 0; `blowup_rate` finite, > 0 and at
    /// most [`MAX_BLOWUP_RATE_DEG_S`](crate::planner::MAX_BLOWUP_RATE_DEG_S) (as rad/s);
    /// `threshold` and `max_damping` finite and > 0. Errors name the scenario field
    /// (`method.kappa_floor`, …).
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &str, message: String| {
            Err(Error::InvalidParameter { field: field.into(), message })
        };
        let show = crate::error::show_number;
        match *self {
            TrackingMethod::None { kappa_floor, blowup_rate } => {
                if !(kappa_floor.is_finite() && kappa_floor >= 0.0) {
                    return bad(
                        "method.kappa_floor",
                        format!("must be a finite number >= 0, got {}", show(kappa_floor)),
                    );
                }
                let max = crate::planner::MAX_BLOWUP_RATE_DEG_S;
                let deg = blowup_rate.to_degrees();
                if !(deg.is_finite() && deg > 0.0 && deg <= max * (1.0 + 1e-12)) {
                    return bad(
                        "method.blowup_rate_deg_s",
                        format!("must be a number in (0, {max:e}] °/s, got {}", show(deg)),
                    );
                }
            }
            TrackingMethod::Dls { threshold, max_damping } => {
                for (field, v) in
                    [("method.threshold", threshold), ("method.max_damping", max_damping)]
                {
                    if !(v.is_finite() && v > 0.0) {
                        return bad(field, format!("must be a finite number > 0, got {}", show(v)));
                    }
                }
            }
            TrackingMethod::Qsm(o) | TrackingMethod::Lookahead(o) => o.validate()?,
        }
        Ok(())
    }
}

/// Largest accepted waypoint time, s (with the step budget
/// [`MAX_STEPS`](crate::planner::MAX_STEPS) it bounds the work of a plan).
pub const MAX_WAYPOINT_TIME: f64 = 1e6;
/// Largest accepted waypoint coordinate, m (positions beyond the arm's reach are accepted
/// and give a [`Stop::OutOfReach`]).
pub const MAX_WAYPOINT_POSITION_M: f64 = 1e6;
/// Tracking tolerance, position: a record whose error `|p_d − p_e|` exceeds it ends the run
/// with [`Stop::TrackingLost`], m.
pub const TRACKING_TOLERANCE_M: f64 = 0.05;
/// Tracking tolerance, orientation (5°): the angle of `R_d R_eᵀ` above which the run ends
/// with [`Stop::TrackingLost`], rad.
pub const TRACKING_TOLERANCE_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Everything the tracker needs besides the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingScenario {
    /// Initial base orientation.
    pub base_orientation: UnitQuaternion<f64>,
    /// Initial joints (rad, m).
    pub joints: Vec<f64>,
    /// The desired end-effector path.
    pub path: PosePath,
    /// Singularity handling.
    pub method: TrackingMethod,
    /// Fixed step, s.
    pub step: f64,
    /// Closed-loop gain `K`, 1/s.
    pub feedback_gain: f64,
    /// Per-joint limits ([`JointLimits`]: empty, none declared; else one entry per joint; the
    /// efforts bound the torques of a C¹ plan, [`TrackingScenario::declared`]). A step that would
    /// leave a range ends the run ([`Stop::UrdfJointRange`]); rates above a limit are
    /// reported ([`Tracking::limit_violations`]), as for the planar `none` and `dls`.
    pub limits: Vec<JointLimits>,
    /// Joint-rate limit of every revolute joint, rad/s (the scenario's; a joint's own
    /// `velocity` limit applies too, the smaller wins).
    pub max_joint_rate: Option<f64>,
    /// The scenario's `[limits]` table ([`Limits`], the planar fields and semantics): joint
    /// acceleration (revolute joints; `qsm` and `lookahead` then time their loops rest to rest
    /// under it, and every method tracks on a slowed path clock at rest at every hand-over),
    /// base rate and reconfiguration excursion, each reported in
    /// [`Tracking::limit_violations`]. `joint_torque` is not accepted: a URDF joint's torque
    /// bound is its `<limit effort>`, which the loops and the clock keep when the plan is C¹
    /// (an acceleration limit declared). A base-rate limit alone also puts tracking on the
    /// slowed clock, with free ends.
    pub declared: Limits,
}

impl TrackingScenario {
    /// The effective rate limit of joint `i`: the smaller of its own `velocity` and, for a
    /// revolute joint, [`TrackingScenario::max_joint_rate`].
    pub fn rate_limit(&self, robot: &SpatialRobot, i: usize) -> Option<f64> {
        let own = self.limits.get(i).and_then(|l| l.velocity);
        let all = self.max_joint_rate.filter(|_| !robot.prismatic[i]);
        match (own, all) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The torque bounds a C¹ plan keeps: with a declared acceleration limit, each joint's
    /// URDF `<limit effort>` (N·m or N) where it has one; empty without an acceleration limit
    /// (the rate steps of a plan that is not C¹ are impulsive, whatever the bound) or without
    /// efforts.
    pub(crate) fn kept_efforts(&self) -> Vec<Option<f64>> {
        if self.declared.joint_accel.is_none() || self.limits.iter().all(|l| l.effort.is_none()) {
            return Vec::new();
        }
        self.limits.iter().map(|l| l.effort).collect()
    }

    /// Checks everything that sizes or bounds the run, up front: the joints (count, finite,
    /// inside their ranges), the limits, the method, the step against the work budget
    /// ([`crate::planner::step_budget`]: at most [`MAX_STEPS`](crate::planner::MAX_STEPS)
    /// steps, and not longer than the path), the gain in
    /// `[0, `[`MAX_FEEDBACK_GAIN`](crate::planner::MAX_FEEDBACK_GAIN)`]`. Returns the number
    /// of steps. Errors name the field.
    pub fn validate(&self, robot: &SpatialRobot) -> Result<usize, Error> {
        let bad = |field: &str, message: String| {
            Err(Error::InvalidParameter { field: field.into(), message })
        };
        let show = crate::error::show_number;
        robot.check_joints(&self.joints)?;
        let n = robot.dof();
        if !self.limits.is_empty() && self.limits.len() != n {
            return Err(Error::DimensionMismatch {
                expected: n,
                got: self.limits.len(),
                what: "joint limits".into(),
            });
        }
        for (i, l) in self.limits.iter().enumerate() {
            if let Some((lo, hi)) = l.range {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return bad(
                        &format!("joint {} limit", i + 1),
                        format!("needs finite lower <= upper, got [{}, {}]", show(lo), show(hi)),
                    );
                }
                let q = self.joints[i];
                if !(lo..=hi).contains(&q) {
                    return bad(
                        "initial.joints_deg",
                        format!(
                            "puts joint {} at {} outside its range [{}, {}] ({})",
                            i + 1,
                            show(q),
                            show(lo),
                            show(hi),
                            if robot.prismatic[i] { "m" } else { "rad" }
                        ),
                    );
                }
            }
            if let Some(v) = l.velocity
                && !(v.is_finite() && v > 0.0)
            {
                return bad(
                    &format!("joint {} limit velocity", i + 1),
                    format!("must be a finite number > 0, got {}", show(v)),
                );
            }
        }
        if let Some(r) = self.max_joint_rate {
            let (r0, r1) = crate::planner::JOINT_RATE_LIMIT_RANGE_DEG_S;
            let deg = r.to_degrees();
            if !(deg.is_finite() && deg >= r0 * (1.0 - 1e-12) && deg <= r1 * (1.0 + 1e-12)) {
                return bad(
                    "max_joint_rate_deg_s",
                    format!("must be in [{r0}, {r1:e}] °/s, got {}", show(deg)),
                );
            }
        }
        self.declared.validate()?;
        if self.declared.joint_torque.is_some() {
            return bad(
                "limits.joint_torque_nm",
                "does not apply to a URDF robot: its torque limits are the joints' <limit effort>"
                    .into(),
            );
        }
        self.method.validate()?;
        let k = self.feedback_gain;
        let max = crate::planner::MAX_FEEDBACK_GAIN;
        if !(k.is_finite() && (0.0..=max).contains(&k)) {
            return bad(
                "feedback_gain",
                format!("must be a number in [0, {max:e}] 1/s, got {}", show(k)),
            );
        }
        crate::planner::step_budget(self.path.duration(), self.step)?;
        // Uniform steps that end exactly at the path's end (at most MAX_STEPS + 1 of them).
        Ok((self.path.duration() / self.step).round().max(1.0) as usize)
    }
}

/// One record of a tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRecord {
    /// Global time, s.
    pub t: f64,
    /// Path time, s (paused during a reconfiguration; equal to `t` without one, unless a
    /// declared acceleration limit puts tracking on a slowed clock: then `τ(t) ≤ t`).
    pub tau: f64,
    /// Tracking or reconfiguration (`qsm`, `lookahead`).
    pub phase: Phase,
    /// Joint coordinates `q` (rad, m).
    pub joints: Vec<f64>,
    /// Commanded joint rates `q̇` at this state (rad/s, m/s).
    pub rates: Vec<f64>,
    /// Base frame in the inertial frame (origin at the system CoM), m.
    pub base: Isometry3<f64>,
    /// End-effector frame `(p_e, R_e)` in the inertial frame, m.
    pub ee: Isometry3<f64>,
    /// Desired end-effector frame `(p_d, R_d)` at `t`, m.
    pub desired: Isometry3<f64>,
    /// `κ = |det J_g|` (n = 6) or `√det` of the Gram matrix of `J_g` (otherwise).
    pub kappa: f64,
    /// `|p_d − p_e|`, m.
    pub error_position: f64,
    /// Angle of `R_d R_eᵀ`, rad.
    pub error_orientation: f64,
    /// `λ²` applied at this record.
    pub damping: f64,
}

/// Result of a tracking run: the records up to the end of the path or up to a stop.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// One record per step from `t = 0` (on a slowed clock also one at the end of every
    /// tracking segment); after a stop the last is the stopping state (left out when its rates
    /// are not finite).
    pub records: Vec<TrackingRecord>,
    /// Why the run ended before the end of the path (`None`: the whole path was tracked).
    pub stop: Option<Stop>,
    /// The reconfigurations of `qsm` and `lookahead`, in order (empty for `none` and `dls`).
    pub reconfigurations: Vec<SpatialReconfiguration>,
}

impl Tracking {
    /// Whether the whole path was tracked.
    pub fn completed(&self) -> bool {
        self.stop.is_none()
    }
    /// The class of the stop, if any.
    pub fn stop_class(&self) -> Option<StopClass> {
        self.stop.as_ref().map(Stop::class)
    }
    /// The stop's message, if any.
    pub fn stop_reason(&self) -> Option<String> {
        self.stop.as_ref().map(|s| s.to_string())
    }
    /// Time of a stop of class `singular` ([`Stop::singular_time`]), s.
    pub fn singular_at(&self) -> Option<f64> {
        self.stop.as_ref().and_then(Stop::singular_time)
    }
    /// Smallest `κ` over the records (`+∞` without records).
    pub fn min_kappa(&self) -> f64 {
        self.records.iter().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
    }
    /// The tracking records (phase [`Phase::Track`]: every record of `none` and `dls`).
    pub fn tracking_records(&self) -> impl Iterator<Item = &TrackingRecord> {
        self.records.iter().filter(|r| r.phase == Phase::Track)
    }
    /// Smallest `κ` over the tracking records (`+∞` without any).
    pub fn min_kappa_tracking(&self) -> f64 {
        self.tracking_records().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
    }
    /// Largest `|p_d − p_e|` over the tracking records (a reconfiguration leaves the path on
    /// purpose), m.
    pub fn max_error_position(&self) -> f64 {
        self.tracking_records().map(|r| r.error_position).fold(0.0, f64::max)
    }
    /// Largest angle of `R_d R_eᵀ` over the tracking records, rad.
    pub fn max_error_orientation(&self) -> f64 {
        self.tracking_records().map(|r| r.error_orientation).fold(0.0, f64::max)
    }
    /// Largest `|q̇_i|` over the records (rad/s or m/s).
    pub fn max_joint_rate(&self) -> f64 {
        self.records.iter().flat_map(|r| r.rates.iter()).fold(0.0, |a: f64, v| a.max(v.abs()))
    }

    /// Every declared limit of `s` the records exceed (by more than [`LIMIT_TOLERANCE`]
    /// relative), one entry per limit and joint at its worst sample, in the order of
    /// [`LimitKind::ALL`]:
    /// - joint rate ([`TrackingScenario::rate_limit`]): `|q̇_i|` on every record;
    /// - joint acceleration (`declared.joint_accel`): the chord `|q̇_i(t_k) − q̇_i(t_{k−1})| /
    ///   (t_k − t_{k−1})` of every pair of consecutive records (the mean acceleration over the
    ///   interval, so a rate step between two records counts), at the later record;
    /// - base rate (`declared.base_rate`): the chord `∠(R0(t_{k−1}), R0(t_k)) / (t_k − t_{k−1})`;
    /// - excursion (`declared.excursion_m`, `excursion_rad`): the distance and angle of the
    ///   end-effector from the desired pose on the reconfiguration records (the desired pose
    ///   stays at the trigger's while the path time is paused).
    ///
    /// Revolute joints only: [`LimitViolation`] values are angular (prismatic rates are not
    /// reported). Joint ranges need no entry: a step that would leave one ends the run.
    pub fn limit_violations(
        &self,
        robot: &SpatialRobot,
        s: &TrackingScenario,
    ) -> Vec<LimitViolation> {
        let recs = &self.records;
        let mut out = Vec::new();
        let mut push =
            |limit: LimitKind, bound: f64, joint: Option<usize>, values: &[(usize, f64)]| {
                let samples =
                    values.iter().filter(|(_, v)| *v > bound * (1.0 + LIMIT_TOLERANCE)).count();
                let Some(&(k, worst)) = values.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
                    return;
                };
                if samples == 0 {
                    return;
                }
                let r = &recs[k];
                let reconfiguration = (r.phase == Phase::Reconfigure)
                    .then(|| {
                        self.reconfigurations.iter().position(|c| r.t > c.t_start && r.t <= c.t_end)
                    })
                    .flatten();
                out.push(LimitViolation {
                    limit,
                    bound,
                    worst,
                    t: r.t,
                    tau: r.tau,
                    joint,
                    phase: r.phase,
                    reconfiguration,
                    samples,
                });
            };
        // Consecutive record pairs (k − 1, k) with a positive time step.
        let chords = || (1..recs.len()).filter(|&k| recs[k].t > recs[k - 1].t);
        let revolute = (0..robot.dof()).filter(|&i| !robot.prismatic[i]);
        for i in revolute.clone() {
            if let Some(limit) = s.rate_limit(robot, i) {
                let v: Vec<_> =
                    recs.iter().enumerate().map(|(k, r)| (k, r.rates[i].abs())).collect();
                push(LimitKind::JointRate, limit, Some(i), &v);
            }
        }
        if let Some(limit) = s.declared.joint_accel {
            for i in revolute {
                let v: Vec<_> = chords()
                    .map(|k| {
                        let dt = recs[k].t - recs[k - 1].t;
                        (k, (recs[k].rates[i] - recs[k - 1].rates[i]).abs() / dt)
                    })
                    .collect();
                push(LimitKind::JointAccel, limit, Some(i), &v);
            }
        }
        if let Some(limit) = s.declared.base_rate {
            let v: Vec<_> = chords()
                .map(|k| {
                    let dt = recs[k].t - recs[k - 1].t;
                    (k, recs[k].base.rotation.angle_to(&recs[k - 1].base.rotation) / dt)
                })
                .collect();
            push(LimitKind::BaseRate, limit, None, &v);
        }
        let reconfiguring =
            || recs.iter().enumerate().filter(|(_, r)| r.phase == Phase::Reconfigure);
        if let Some(limit) = s.declared.excursion_m {
            let v: Vec<_> = reconfiguring().map(|(k, r)| (k, r.error_position)).collect();
            push(LimitKind::ExcursionPosition, limit, None, &v);
        }
        if let Some(limit) = s.declared.excursion_rad {
            let v: Vec<_> = reconfiguring().map(|(k, r)| (k, r.error_orientation)).collect();
            push(LimitKind::ExcursionAttitude, limit, None, &v);
        }
        out
    }
}

impl SpatialRobot {
    /// An upper bound on the distance of the end-effector from the system centre of mass
    /// (the inertial origin) over every configuration within the declared joint ranges, m.
    ///
    /// With `r_k` the centre of mass of body `k`, `l_i = r_i − r_{i−1} = R_{i−1} b_{i−1} +
    /// R_i c_i` (`b_k`: from body `k`'s CoM to joint `k`'s origin, or to the end-effector for
    /// `k = n`; `c_i`: from joint `i − 1`'s origin to body `i`'s CoM) and the CoM at the
    /// origin (`Σ m_k r_k = 0`), the end-effector is the virtual manipulator
    /// `p_e = Σ_{i=1}^{n} W_{i−1} l_i + R_n b_n` with `W_{i−1} = Σ_{k<i} m_k / M`. Grouped by
    /// body, `p_e = Σ_k R_k u_k` with the constant body vectors `u_0 = W_0 b_0`,
    /// `u_k = W_{k−1} c_k + W_k b_k` and `u_n = W_{n−1} c_n + b_n` (a prismatic joint adds
    /// `W_{i−1} q a` along its axis, bounded by its largest `|q|` from `limits`; without a
    /// declared range the bound is `+∞`). By the triangle inequality over any grouping of the
    /// bodies, `|p_e| ≤ Σ_groups max |group|`: a single body gives `|u_k|`; two bodies across
    /// a revolute joint with a declared range `[lo, hi]` narrower than a turn give, exactly,
    /// `max_{q∈[lo,hi]} |u_k + T_k Rz(q) u_{k+1}|` (in the axis-aligned frame of body `k`,
    /// `|·|² = |u|² + |w|² + 2 (P + A cos q + B sin q)`, a cosine on an interval). The
    /// grouping with the least sum is chosen (a dynamic programme over the chain), so the bound
    /// never exceeds `Σ_k |u_k|`, itself at most `Σ_i W_{i−1} (|b_{i−1}| + |c_i|) + |b_n|`,
    /// and is reached when every group lines up (e.g. a straight chain).
    pub fn reach_bound(&self, limits: &[JointLimits]) -> f64 {
        let n = self.n;
        let mut u = [Vector3::zeros(); MAX_BODIES];
        let mut slides = 0.0;
        let mut inboard = 0.0;
        let mut w_prev = 0.0;
        for k in 0..=n {
            inboard += self.mass[k];
            let w = if k == n { 1.0 } else { inboard / self.total_mass };
            let b = if k == n {
                self.ee_pos_aligned - self.com_aligned[n]
            } else {
                self.link_pos[k] - self.com_aligned[k]
            };
            let c = if k == 0 { Vector3::zeros() } else { self.com_aligned[k] };
            u[k] = c * w_prev + b * w;
            if k < n && self.prismatic[k] {
                match limits.get(k).and_then(|l| l.range) {
                    Some((lo, hi)) => slides += w * lo.abs().max(hi.abs()),
                    None => return f64::INFINITY,
                }
            }
            w_prev = w;
        }
        // best[k]: the least bound of bodies 0..k (exclusive).
        let mut best = [0.0; MAX_BODIES + 1];
        for k in 1..=n + 1 {
            best[k] = best[k - 1] + u[k - 1].norm();
            if k >= 2 {
                let joint = k - 2;
                let range = limits.get(joint).and_then(|l| l.range);
                if let Some((lo, hi)) =
                    range.filter(|(lo, hi)| !self.prismatic[joint] && hi - lo < TAU)
                {
                    let pair = pair_reach(&u[k - 2], &self.link_rot[joint], &u[k - 1], (lo, hi));
                    best[k] = best[k].min(best[k - 2] + pair);
                }
            }
        }
        best[n + 1] + slides
    }
}

/// `max_{q∈[lo,hi]} |u + T Rz(q) w|` exactly ([`SpatialRobot::reach_bound`]): with
/// `a = Tᵀ u`, `a · Rz(q) w = a_z w_z + A cos q + B sin q`, `A = a_x w_x + a_y w_y`,
/// `B = a_y w_x − a_x w_y`, whose largest value on the interval is at `q = atan2(B, A)` (any
/// turn) if inside, else at the nearer end.
fn pair_reach(u: &Vector3<f64>, t: &Matrix3<f64>, w: &Vector3<f64>, (lo, hi): (f64, f64)) -> f64 {
    let a = t.transpose() * u;
    let p = a.z * w.z;
    let (ca, cb) = (a.x * w.x + a.y * w.y, a.y * w.x - a.x * w.y);
    let f = |q: f64| p + ca * q.cos() + cb * q.sin();
    let peak = cb.atan2(ca);
    let inside = lo + (peak - lo).rem_euclid(TAU) <= hi;
    let dot = if inside { p + ca.hypot(cb) } else { f(lo).max(f(hi)) };
    (u.norm_squared() + w.norm_squared() + 2.0 * dot).max(0.0).sqrt()
}

/// Rates, base body angular velocity and diagnostics at one state, towards the desired
/// sample `desired`.
pub(super) struct Eval {
    pub(super) qd: [f64; MAX_JOINTS],
    pub(super) omega_base: Vector3<f64>,
    pub(super) kappa: f64,
    /// The signed `det J̃_g` (6 joints; κ otherwise).
    pub(super) det: f64,
    /// For a stepped state of an exact method, the pose error of the step before its
    /// projection onto the path (or after, if larger: the projection failed), m and rad —
    /// the step's local error; 0 otherwise.
    pub(super) step_error: f64,
    pub(super) damping: f64,
    pub(super) ee: Isometry3<f64>,
    pub(super) base: Isometry3<f64>,
    /// The desired path's sample the law was evaluated towards.
    pub(super) desired: PathSample,
}

impl Eval {
    pub(super) fn finite(&self, n: usize) -> bool {
        self.qd[..n].iter().all(|v| v.is_finite()) && self.omega_base.iter().all(|v| v.is_finite())
    }
    pub(super) fn max_rate(&self, n: usize) -> f64 {
        self.qd[..n].iter().fold(0.0, |a: f64, v| a.max(v.abs()))
    }
    /// Whether `det J̃_g` has the other sign at `next`: the step between the two states
    /// crossed the singular surface, which exact tracking cannot (`det J_g` keeps its sign
    /// along an exact motion, so the integration stepped over a singularity).
    pub(super) fn crossed(&self, next: &Eval) -> bool {
        self.det * next.det < 0.0
    }
    /// Whether the step to `next` is not resolved at its length: it crossed the singular
    /// surface ([`Eval::crossed`]) or its local error exceeds [`STEP_TOLERANCE`] — the
    /// joint motion within the step is too fast for the step (a singularity close by).
    pub(super) fn unresolved(&self, next: &Eval) -> bool {
        self.crossed(next) || next.step_error.is_nan() || next.step_error > STEP_TOLERANCE
    }
}

/// The record of the tracking state `e` (joints `q`) at global time `t` and path time `tau`,
/// and the stop it meets: `none`'s singular rule (`κ` below its floor, a rate above its
/// blow-up rate, or rates not finite), rates not finite ([`Stop::Diverged`]), the
/// end-effector off the path beyond the tolerance ([`Stop::TrackingLost`]).
pub(super) fn track_record(
    s: &TrackingScenario,
    t: f64,
    tau: f64,
    q: &[f64],
    e: &Eval,
) -> (TrackingRecord, Option<Stop>) {
    let n = q.len();
    let d = &e.desired;
    let rate = e.max_rate(n);
    let finite = e.finite(n);
    let record = TrackingRecord {
        t,
        tau,
        phase: Phase::Track,
        joints: q.to_vec(),
        rates: e.qd[..n].to_vec(),
        base: e.base,
        ee: e.ee,
        desired: d.pose,
        kappa: e.kappa,
        error_position: (d.pose.translation.vector - e.ee.translation.vector).norm(),
        error_orientation: d.pose.rotation.angle_to(&e.ee.rotation),
        damping: e.damping,
    };
    let stop = match s.method {
        TrackingMethod::None { kappa_floor, blowup_rate }
            if !(e.kappa >= kappa_floor && rate <= blowup_rate && finite) =>
        {
            Some(Stop::Singular {
                t,
                kappa: e.kappa,
                kappa_floor,
                max_rate: rate,
                blowup_rate,
                crossed: false,
                within_step: false,
            })
        }
        _ if !finite => Some(Stop::Diverged { t, max_rate: rate }),
        _ if !(record.error_position <= TRACKING_TOLERANCE_M
            && record.error_orientation <= TRACKING_TOLERANCE_RAD) =>
        {
            Some(Stop::TrackingLost {
                t,
                position: record.error_position,
                orientation: record.error_orientation,
                tolerance_m: TRACKING_TOLERANCE_M,
                tolerance_rad: TRACKING_TOLERANCE_RAD,
                kappa: e.kappa,
                beyond_reach: d.pose.translation.vector.norm() > e.ee.translation.vector.norm(),
            })
        }
        _ => None,
    };
    (record, stop)
}

/// The base and end-effector frames (world) of a filled core at base orientation `r0`.
pub(super) fn frames(
    robot: &SpatialRobot,
    core: &Core,
    r0: &UnitQuaternion<f64>,
) -> (Isometry3<f64>, Isometry3<f64>) {
    let base = core.base_pose(r0);
    let m = nalgebra::Rotation3::from_matrix_unchecked(core.ee_rot(robot));
    let ee = base
        * Isometry3::from_parts(
            Translation3::from(core.ee_pos),
            UnitQuaternion::from_rotation_matrix(&m),
        );
    (base, ee)
}

/// Pose error (m and rad) above which a tracking step of an exact method is projected back
/// onto the path (the tracker's Newton projection): a hundredth of the 1e-9 m and rad the exact
/// methods promise, so a step RK4 resolves to 1e-13 as usual is left as it is.
pub const PROJECTION_TOLERANCE: f64 = 1e-11;

/// Largest local error (m and rad) of a tracking step of an exact method that counts as
/// resolved (a step beyond it is unresolved). RK4 leaves 1e-13 at the examples' 1 ms, 1e-8 at a coarse
/// 10 ms on fast paths and up to 2e-6 beside a wrist singularity (κ ≈ 2e-5); a step that
/// jumps past a singularity leaves 1e-3 and more, where the projection may land on another
/// configuration of the pose.
pub const STEP_TOLERANCE: f64 = 1e-5;

/// Newton steps of one projection (each one squares the relative error; two suffice from the
/// 1e-6 an RK4 step near a singularity leaves).
const PROJECTION_ITERATIONS: usize = 4;

/// Iterations the SVD may take before its rates count as not finite (it converges in a few
/// dozen on any finite 6×n matrix; the bound keeps a degenerate input from spinning).
const SVD_MAX_ITERATIONS: usize = 1000;

/// The rates `q̇ = J_g⁺ V` of a filled core (its `κ = kappa`) at base orientation `r0` (`J_g`
/// in world axes): an LU solve when square and undamped, else the SVD, damped by `λ² = damping`. A singular
/// or non-finite `J_g` or command gives non-finite rates, which the callers report.
fn solve_rates(
    core: &Core,
    r0: &UnitQuaternion<f64>,
    n: usize,
    (cmd, kappa, damping): (&Vector6<f64>, f64, f64),
) -> [f64; MAX_JOINTS] {
    // J_g in world axes.
    let rot = r0.to_rotation_matrix().into_inner();
    let entry = |r: usize, i: usize| {
        let v = if r < 3 { rot * core.jw(i) } else { rot * core.jv(i) };
        v[r % 3]
    };
    let mut qd = [0.0; MAX_JOINTS];
    fn finite<'a>(v: impl IntoIterator<Item = &'a f64>) -> bool {
        v.into_iter().all(|x| x.is_finite())
    }
    if !(finite(cmd.iter()) && kappa.is_finite()) {
        // Nothing to solve: the caller reports the non-finite rates.
        qd[..n].fill(f64::NAN);
    } else if n == 6 && damping == 0.0 {
        // Square and undamped: J_g⁺ = J_g⁻¹, an LU solve (no allocation); a singular or
        // non-finite J_g gives non-finite rates, which the caller reports.
        let j = nalgebra::Matrix6::from_fn(entry);
        match j.lu().solve(cmd) {
            Some(x) if finite(j.iter()) => qd[..6].copy_from_slice(x.as_slice()),
            _ => qd[..6].fill(f64::INFINITY),
        }
    } else {
        let j = DMatrix::from_fn(6, n, entry);
        let svd = if finite(j.iter()) {
            j.try_svd(true, true, f64::EPSILON, SVD_MAX_ITERATIONS)
        } else {
            None
        };
        match svd {
            None => qd[..n].fill(f64::NAN),
            Some(svd) => {
                let (u, vt) = (svd.u.as_ref().expect("u"), svd.v_t.as_ref().expect("v_t"));
                let ut_cmd = u.transpose() * DVector::from_column_slice(cmd.as_slice());
                for (i, sigma) in svd.singular_values.iter().enumerate() {
                    let gain = if damping > 0.0 {
                        sigma / (sigma * sigma + damping)
                    } else if *sigma > 0.0 {
                        1.0 / sigma
                    } else {
                        f64::INFINITY
                    };
                    let c = gain * ut_cmd[i];
                    for m in 0..n {
                        qd[m] += c * vt[(i, m)];
                    }
                }
            }
        }
    }
    qd
}

/// A state of spatial tracking: the joints `q` (rad, m) and the base orientation `R0`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Config {
    pub(super) q: Vec<f64>,
    pub(super) r0: UnitQuaternion<f64>,
}

/// A step of the law that could not be taken.
enum StepFailed {
    /// A stage's rates or state are not finite.
    Blowup,
    /// The step changes a joint or the base attitude by `change` rad.
    Unresolved { change: f64 },
}

/// The spatial tracking law of a scenario (module docs), the engine's [`Tracker`] for the
/// URDF chain: `q̇ = J_g⁺ V` (or damped), the base turning at `B̃_ω q̇`; one step is RK4 on the
/// joints with RKMK4 on the base orientation (shared stages). The kinematics' workspace is
/// the tracker's own (one evaluation at a time).
pub(super) struct SpatialTracker<'a> {
    pub(super) robot: &'a SpatialRobot,
    pub(super) s: &'a TrackingScenario,
    core: RefCell<Core>,
}

impl<'a> SpatialTracker<'a> {
    pub(super) fn new(robot: &'a SpatialRobot, s: &'a TrackingScenario) -> SpatialTracker<'a> {
        SpatialTracker { robot, s, core: RefCell::new(Core::ZERO) }
    }

    /// The law at the state `(q, r0)`, path time `tau`: the commanded twist
    /// `V = [ω_d + K e_R; v_d + K e_p]` and `q̇ = J_g⁺ V` (an LU solve when square and
    /// undamped; else the SVD, damped with `λ² = λ²_m (1 + cos(π κ/κ0))/2` below `κ0`).
    pub(super) fn eval_at(
        &self,
        tau: f64,
        q: &[f64],
        r0: &UnitQuaternion<f64>,
    ) -> Result<Eval, Error> {
        let (robot, s) = (self.robot, self.s);
        let core = &mut *self.core.borrow_mut();
        let n = robot.dof();
        robot.fill(q, core)?;
        let det = core.det();
        let kappa = det.abs();
        let (base, ee) = frames(robot, core, r0);
        let d = s.path.sample(tau);
        let e_r = (d.pose.rotation * ee.rotation.inverse()).scaled_axis();
        let e_p = d.pose.translation.vector - ee.translation.vector;
        let k = s.feedback_gain;
        let cmd = Vector6::new(
            d.twist[0] + k * e_r.x,
            d.twist[1] + k * e_r.y,
            d.twist[2] + k * e_r.z,
            d.twist[3] + k * e_p.x,
            d.twist[4] + k * e_p.y,
            d.twist[5] + k * e_p.z,
        );
        let damping = match s.method {
            TrackingMethod::Dls { threshold, max_damping } if kappa < threshold => {
                max_damping * crate::numeric::damping_shape(kappa, threshold)
            }
            _ => 0.0,
        };
        let qd = solve_rates(core, r0, n, (&cmd, kappa, damping));
        let mut omega_base = Vector3::zeros();
        for i in 0..n {
            omega_base += core.bw(i) * qd[i];
        }
        Ok(Eval { qd, omega_base, kappa, det, step_error: 0.0, damping, ee, base, desired: d })
    }

    /// The law at `c`, path time `tau`.
    pub(super) fn eval(&self, c: &Config, tau: f64) -> Result<Eval, Error> {
        self.eval_at(tau, &c.q, &c.r0)
    }

    /// The tracked state at path time `tau1 ∈ (tau0, tau0 + h]` from the state `c` at `tau0`:
    /// one step of the law ([`SpatialTracker::step`], RK4 with RKMK4) projected onto the path
    /// ([`SpatialTracker::project`]) — a state between two samples of a tracking as exact as
    /// the samples themselves. `None` when the step is not finite.
    pub(super) fn state_at(&self, c: &Config, tau0: f64, tau1: f64) -> Option<Config> {
        let e = self.eval(c, tau0).ok()?;
        let next = self.step(c, (tau0, tau1), &e, false).ok()?.ok()?;
        let e = self.eval(&next, tau1).ok()?;
        Some(self.project(next, e, tau1).ok()?.0)
    }

    /// Newton projection of the stepped state `c` onto the desired pose `d` of its path time,
    /// for the exact methods (not `dls`, whose damping leaves the path on purpose): while the
    /// pose error `ε = max(|p_d − p_e|, ∠(R_d, R_e))` exceeds [`PROJECTION_TOLERANCE`],
    /// `Δq = J_g⁻¹ [e_R; e_p]` (world axes, `e_R = log(R_d R_eᵀ)`) with the base turning by
    /// `Θ = B̃_ω Δq` (`R0 ← R0 exp([Θ]ₓ)`, body axes: the momentum constraint to first order,
    /// the holonomy of a step of size `|Δq|` being `O(|Δq|²)`), at most
    /// [`PROJECTION_ITERATIONS`] steps, each kept only when it lowers `ε`. RK4's truncation
    /// error grows like `h⁴ |d⁵q/dt⁵|`, which near a singularity (where `q̇ ∝ 1/κ`) or on a
    /// fast path reaches 1e-9 m before the feedback `K e` removes it; the projection keeps
    /// every tracking record on the path to solver precision wherever `J_g` is invertible.
    /// `e` is the evaluation at `c`; returns the projected state and its evaluation (`c` and
    /// `e` themselves when the error is within the tolerance, the common case).
    pub(super) fn project(&self, c: Config, e: Eval, tau: f64) -> Result<(Config, Eval), Error> {
        let pose_error = |e: &Eval| {
            let d = &e.desired.pose;
            (d.translation.vector - e.ee.translation.vector)
                .norm()
                .max(d.rotation.angle_to(&e.ee.rotation))
        };
        let n = self.robot.dof();
        let (mut c, mut e) = (c, e);
        let mut err = pose_error(&e);
        let err0 = err;
        for _ in 0..PROJECTION_ITERATIONS {
            if err.is_nan() || err <= PROJECTION_TOLERANCE {
                break;
            }
            let (dq, turn) = {
                let core = &mut *self.core.borrow_mut();
                self.robot.fill(&c.q, core)?;
                let d = &e.desired.pose;
                let e_r = (d.rotation * e.ee.rotation.inverse()).scaled_axis();
                let e_p = d.translation.vector - e.ee.translation.vector;
                let v = Vector6::new(e_r.x, e_r.y, e_r.z, e_p.x, e_p.y, e_p.z);
                let dq = solve_rates(core, &c.r0, n, (&v, core.kappa(), 0.0));
                let turn = (0..n).fold(Vector3::zeros(), |a, i| a + core.bw(i) * dq[i]);
                (dq, turn)
            };
            if !(dq[..n].iter().all(|v| v.is_finite()) && turn.iter().all(|v| v.is_finite())) {
                break;
            }
            let q: Vec<f64> = c.q.iter().zip(&dq).map(|(a, b)| a + b).collect();
            let next = Config { q, r0: c.r0 * UnitQuaternion::from_scaled_axis(turn) };
            let en = self.eval(&next, tau)?;
            let en_err = pose_error(&en);
            if en_err.is_nan() || en_err >= err {
                break;
            }
            (c, e, err) = (next, en, en_err);
        }
        e.step_error = err0.max(err);
        Ok((c, e))
    }

    /// One RK4 step of the joints with RKMK4 on the base orientation (shared stages) from
    /// `c` at path time `tau` to `tau_next`, `e` the evaluation at the start: the next state,
    /// or why it is not taken — a stage's rates or state not finite, a change above
    /// [`MAX_STEP_CHANGE`](crate::planner::MAX_STEP_CHANGE) (joints, and the base turn `|Θ|`
    /// with `R0 ← R0 exp([Θ]ₓ)`, body axes) when `resolve`.
    fn step(
        &self,
        c: &Config,
        (tau, tau_next): (f64, f64),
        e: &Eval,
        resolve: bool,
    ) -> Result<Result<Config, StepFailed>, Error> {
        let (q, r0) = (&c.q, &c.r0);
        let n = self.robot.dof();
        let h = tau_next - tau;
        let mut qs = vec![0.0; n];
        let k1q = e.qd;
        let k1w = e.omega_base;
        let stage = |qs: &mut Vec<f64>, kq: &[f64; MAX_JOINTS], f: f64| {
            for i in 0..n {
                qs[i] = q[i] + f * kq[i];
            }
        };
        stage(&mut qs, &k1q, 0.5 * h);
        let th2 = k1w * (0.5 * h);
        let e2 = self.eval_at(tau + 0.5 * h, &qs, &(r0 * UnitQuaternion::from_scaled_axis(th2)))?;
        let k2w = dexp_inv_neg(&th2, &e2.omega_base);
        stage(&mut qs, &e2.qd, 0.5 * h);
        let th3 = k2w * (0.5 * h);
        let finite_stage =
            |v: &Vector3<f64>, qs: &[f64]| v.iter().chain(qs.iter()).all(|x| x.is_finite());
        if !(e2.finite(n) && finite_stage(&th3, &qs)) {
            return Ok(Err(StepFailed::Blowup));
        }
        let e3 = self.eval_at(tau + 0.5 * h, &qs, &(r0 * UnitQuaternion::from_scaled_axis(th3)))?;
        let k3w = dexp_inv_neg(&th3, &e3.omega_base);
        stage(&mut qs, &e3.qd, h);
        let th4 = k3w * h;
        if !(e3.finite(n) && finite_stage(&th4, &qs)) {
            return Ok(Err(StepFailed::Blowup));
        }
        let e4 = self.eval_at(tau_next, &qs, &(r0 * UnitQuaternion::from_scaled_axis(th4)))?;
        let k4w = dexp_inv_neg(&th4, &e4.omega_base);
        if !e4.finite(n) {
            return Ok(Err(StepFailed::Blowup));
        }
        let mut next = q.to_vec();
        for i in 0..n {
            next[i] += h / 6.0 * (k1q[i] + 2.0 * e2.qd[i] + 2.0 * e3.qd[i] + e4.qd[i]);
        }
        let turn = (k1w + (k2w + k3w) * 2.0 + k4w) * (h / 6.0);
        // The largest change of a joint or of the base attitude over the step (rad; a
        // prismatic joint's metres count as they are).
        let change = (0..n).fold(turn.norm(), |m: f64, i| m.max((next[i] - q[i]).abs()));
        if resolve && (change.is_nan() || change > crate::planner::MAX_STEP_CHANGE) {
            return Ok(Err(StepFailed::Unresolved { change }));
        }
        Ok(Ok(Config { q: next, r0: r0 * UnitQuaternion::from_scaled_axis(turn) }))
    }
}

impl Tracker for SpatialTracker<'_> {
    type Y = Config;
    type E = Eval;
    type Sample = PathSample;
    /// `(joint, value, (lower, upper))`.
    type Exit = (usize, f64, (f64, f64));
    type Fault = Error;

    /// [`SpatialTracker::step`] (RK4 with RKMK4 whatever `integrator`: the spatial chain has
    /// the one scheme), then the declared joint ranges, then the law at the step's end.
    fn advance(
        &self,
        _integrator: Integrator,
        y: &Config,
        taus: (f64, f64),
        e: &Eval,
        resolve: bool,
    ) -> Advance<Self> {
        let next = match self.step(y, taus, e, resolve) {
            Err(error) => return Advance::Fault(error),
            Ok(Err(StepFailed::Blowup)) => return Advance::Blowup,
            Ok(Err(StepFailed::Unresolved { change })) => return Advance::Unresolved { change },
            Ok(Ok(next)) => next,
        };
        let evaluated = self.eval(&next, taus.1).and_then(|e| match self.s.method {
            TrackingMethod::Dls { .. } => Ok((next, e)),
            _ => self.project(next, e, taus.1),
        });
        let (next, e) = match evaluated {
            Err(error) => return Advance::Fault(error),
            Ok(pair) => pair,
        };
        let range_exit = self.s.limits.iter().zip(&next.q).enumerate().find_map(|(i, (l, v))| {
            l.range.filter(|(lo, hi)| !(lo..=hi).contains(&v)).map(|r| (i, *v, r))
        });
        Advance::Moved { desired: e.desired, next, e, range_exit }
    }
}

/// What the spatial discrete keepers share ([`Discrete`], `qsm`'s tracking segments): the
/// run's records and stop (or the kinematics' error), global time `t = τ + offset` (the time
/// spent reconfiguring).
pub(super) struct Log {
    pub(super) out: Tracking,
    pub(super) fault: Option<Error>,
    pub(super) offset: f64,
}

impl Log {
    /// A log with room for `records` records.
    pub(super) fn new(records: usize) -> Log {
        Log {
            out: Tracking {
                records: Vec::with_capacity(records),
                stop: None,
                reconfigurations: Vec::new(),
            },
            fault: None,
            offset: 0.0,
        }
    }

    /// Records the point `at` and applies the stop rules at a state ([`track_record`]): a
    /// stopping state is recorded when its rates are finite.
    pub(super) fn point(&mut self, s: &TrackingScenario, at: &AtOf<SpatialTracker<'_>>) -> Flow {
        let (tau, q) = (at.tau, &at.y.q);
        let (record, stop) = track_record(s, tau + self.offset, tau, q, &at.e);
        if stop.is_some() {
            self.out.stop = stop;
            if at.e.finite(q.len()) {
                self.out.records.push(record);
            }
            return Flow::End;
        }
        self.out.records.push(record);
        Flow::Go
    }

    /// The step from `at` to `tau_next` was not taken: [`Stop::Diverged`] (a stage not
    /// finite), [`Stop::Unresolved`] (whether a smaller step helps from
    /// [`engine::finer_steps_resolve`] on `tracker`), or the kinematics' error.
    pub(super) fn failed(
        &mut self,
        tracker: &SpatialTracker<'_>,
        at: &AtOf<SpatialTracker<'_>>,
        tau_next: f64,
        why: Failed<Error>,
    ) {
        let t = at.tau + self.offset;
        self.out.stop = Some(match why {
            Failed::Blowup => Stop::Diverged { t, max_rate: f64::INFINITY },
            Failed::Unresolved { change } => Stop::Unresolved {
                t,
                tau_next,
                change,
                max_change: crate::planner::MAX_STEP_CHANGE,
                smaller_step_helps: engine::finer_steps_resolve(
                    tracker,
                    Integrator::Rk4,
                    at,
                    tau_next,
                    |_| true,
                ),
            },
            Failed::Fault(error) => {
                self.fault = Some(error);
                return;
            }
        });
    }

    /// The step from `at` would leave a declared joint range ([`Stop::UrdfJointRange`]).
    pub(super) fn range_exit(
        &mut self,
        robot: &SpatialRobot,
        at: &AtOf<SpatialTracker<'_>>,
        (joint, value, (lower, upper)): (usize, f64, (f64, f64)),
    ) {
        let t = at.tau + self.offset;
        let prismatic = robot.prismatic[joint];
        self.out.stop = Some(Stop::UrdfJointRange { t, joint, value, lower, upper, prismatic });
    }

    /// The run, or the kinematics' error.
    pub(super) fn finish(self) -> Result<Tracking, Error> {
        match self.fault {
            Some(error) => Err(error),
            None => Ok(self.out),
        }
    }
}

/// What a spatial method decides at a step the law took within the joint ranges: `none` and
/// `dls` take it (`()`), `qsm` and `lookahead` may reconfigure first ([`super::qsm`]).
pub(super) trait Triggers {
    /// The answer to `step` from `at` (the records and stops in `log`).
    fn moved(
        &mut self,
        log: &mut Log,
        at: &mut AtOf<SpatialTracker<'_>>,
        step: &Step<SpatialTracker<'_>>,
    ) -> After;
}

impl Triggers for () {
    fn moved(
        &mut self,
        _: &mut Log,
        _: &mut AtOf<SpatialTracker<'_>>,
        _: &Step<SpatialTracker<'_>>,
    ) -> After {
        After::Accept
    }
}

/// The keeper of a spatial run: one record per tracking step, the stop rules of a state, the
/// step's and the ranges', and the method's triggers.
pub(super) struct Discrete<'a, H> {
    pub(super) s: &'a TrackingScenario,
    pub(super) robot: &'a SpatialRobot,
    pub(super) log: Log,
    pub(super) triggers: H,
}

impl<'t, H: Triggers> Keeper<SpatialTracker<'t>> for Discrete<'_, H> {
    fn point(&mut self, at: &mut AtOf<SpatialTracker<'t>>) -> Flow {
        self.log.point(self.s, at)
    }
    fn end(&mut self, _: &AtOf<SpatialTracker<'t>>) {}
    // (A spatial walk has no workspace end: a path that leaves the reach bound is reported
    // before tracking, `SpatialRobot::first_unreachable`.)
    fn workspace(&mut self, _: &AtOf<SpatialTracker<'t>>, _: f64) {}
    fn failed(&mut self, at: &AtOf<SpatialTracker<'t>>, tau_next: f64, why: Failed<Error>) {
        self.log.failed(&SpatialTracker::new(self.robot, self.s), at, tau_next, why);
    }
    fn moved(
        &mut self,
        at: &mut AtOf<SpatialTracker<'t>>,
        step: &Step<SpatialTracker<'t>>,
    ) -> After {
        match step.range_exit {
            Some(exit) => {
                self.log.range_exit(self.robot, at, exit);
                After::End
            }
            None => match self.s.method {
                TrackingMethod::None { kappa_floor, blowup_rate } if at.e.unresolved(&step.e) => {
                    // The step would jump over the singular surface or is not resolved:
                    // `none` meets the singularity within it.
                    self.log.out.stop = Some(Stop::Singular {
                        t: at.tau + self.log.offset,
                        kappa: step.e.kappa,
                        kappa_floor,
                        max_rate: step.e.max_rate(self.robot.dof()),
                        blowup_rate,
                        crossed: at.e.crossed(&step.e),
                        within_step: !at.e.crossed(&step.e),
                    });
                    After::End
                }
                _ => self.triggers.moved(&mut self.log, at, step),
            },
        }
    }
}

impl SpatialRobot {
    /// The `workspace` stop at the first of the `steps + 1` uniform samples of the path whose
    /// desired position is beyond [`SpatialRobot::reach_bound`], if any.
    pub(super) fn first_unreachable(&self, s: &TrackingScenario, steps: usize) -> Option<Stop> {
        let duration = s.path.duration();
        let h = duration / steps as f64;
        let reach = self.reach_bound(&s.limits);
        (0..=steps).find_map(|k| {
            let tau = if k >= steps { duration } else { h * k as f64 };
            let p = s.path.sample(tau).pose.translation.vector;
            let distance = p.norm();
            (distance > reach * (1.0 + 1e-9)).then_some(Stop::OutOfReach {
                tau,
                position: [p.x, p.y, p.z],
                distance,
                reach,
            })
        })
    }

    /// The run of a path that leaves the workspace ([`SpatialRobot::first_unreachable`]):
    /// reported before any tracking or reconfiguration, with the start record only.
    pub(super) fn unreachable_run(
        &self,
        s: &TrackingScenario,
        stop: Stop,
    ) -> Result<Tracking, Error> {
        let e = SpatialTracker::new(self, s).eval_at(0.0, &s.joints, &s.base_orientation)?;
        let (record, _) = track_record(s, 0.0, 0.0, &s.joints, &e);
        Ok(Tracking { records: vec![record], stop: Some(stop), reconfigurations: Vec::new() })
    }

    /// The engine's walk of a spatial run of `steps` uniform steps over the path (RK4 with
    /// RKMK4, the step-size bound on; no workspace end: the path was checked before).
    pub(super) fn tracking_walk(s: &TrackingScenario, steps: usize) -> Walk {
        let duration = s.path.duration();
        let grid = Grid { tau0: 0.0, step: duration / steps as f64, n: steps, end: duration };
        Walk { grid, integrator: Integrator::Rk4, resolve: true, workspace_end: None }
    }

    /// Tracks `s.path` from the scenario's initial state with fixed steps; one record per
    /// step. Everything that sizes the run is checked first ([`TrackingScenario::validate`]);
    /// a run that cannot go on is a result with a typed [`Stop`], never an error:
    ///
    /// - a desired position beyond [`SpatialRobot::reach_bound`] anywhere on the path ends
    ///   the run before tracking, with the start record only ([`Stop::OutOfReach`] at the
    ///   first such sample, class `workspace`);
    /// - `none`: `κ` below its floor, a rate above its blow-up rate or not finite
    ///   ([`Stop::Singular`]);
    /// - `dls`: rates not finite ([`Stop::Diverged`]);
    /// - a step that moves a joint or the base by more than
    ///   [`MAX_STEP_CHANGE`](crate::planner::MAX_STEP_CHANGE) ([`Stop::Unresolved`]);
    /// - a record off the path by more than [`TRACKING_TOLERANCE_M`] or
    ///   [`TRACKING_TOLERANCE_RAD`] ([`Stop::TrackingLost`]);
    /// - a step that would leave a declared joint range ([`Stop::UrdfJointRange`]).
    ///
    /// The steps are the planning engine's loop (`planner::engine::walk`) on the spatial
    /// law (`SpatialTracker`). With a declared joint-acceleration limit the tracking
    /// segments run on a slowed path clock, from rest and to rest at every hand-over (module
    /// `spatial::clock`).
    pub fn track(&self, s: &TrackingScenario) -> Result<Tracking, Error> {
        if super::clock::applies(s) {
            return self.track_clocked(s);
        }
        self.track_geometric(s)
    }

    /// [`SpatialRobot::track`] with the path's own clock (`τ = t` but for the loops' pauses).
    pub(super) fn track_geometric(&self, s: &TrackingScenario) -> Result<Tracking, Error> {
        match s.method {
            TrackingMethod::Qsm(o) => return self.track_qsm(s, &o, false),
            TrackingMethod::Lookahead(o) => return self.track_qsm(s, &o, true),
            _ => {}
        }
        let steps = s.validate(self)?;
        if let Some(stop) = self.first_unreachable(s, steps) {
            return self.unreachable_run(s, stop);
        }
        let walk = SpatialRobot::tracking_walk(s, steps);
        let tracker = SpatialTracker::new(self, s);
        let y = Config { q: s.joints.clone(), r0: s.base_orientation };
        let e = tracker.eval(&y, 0.0)?;
        let mut keeper = Discrete { s, robot: self, log: Log::new(steps + 1), triggers: () };
        engine::walk(&tracker, &walk, At { k: 0, tau: 0.0, y, e }, &mut keeper);
        keeper.log.finish()
    }
}

#[cfg(test)]
mod screw_tests {
    use super::*;

    #[test]
    fn a_screw_path_stays_on_its_helix_and_its_twist_is_the_derivative() {
        let start = Isometry3::from_parts(
            Translation3::new(0.4, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5),
        );
        let axis = Vector3::new(0.2, -0.1, 1.0);
        let screw = Screw {
            axis_point: Vector3::new(0.1, 0.1, 0.0),
            axis,
            sweep: 3.0 * std::f64::consts::PI,
            advance: 0.15,
            rotate: true,
            duration: 6.0,
            ramp: 1.0,
        };
        let path = PosePath::screw(start, screw).unwrap();
        assert_eq!(path.duration(), 6.0);
        let a = axis.normalize();
        let arm = start.translation.vector - screw.axis_point;
        let radius = (arm - a * a.dot(&arm)).norm();
        let profile = crate::path::Trapezoid { rate: screw.sweep / 5.0, ramp: 1.0, duration: 6.0 };
        let h = 1e-6;
        // (Off the ramp joins at 1 s and 5 s, where the acceleration jumps.)
        for k in 0..=119 {
            let t = k as f64 * 0.05 + 0.013;
            let d = path.sample(t);
            let rel = d.pose.translation.vector - screw.axis_point;
            // On the helix: constant distance from the axis, axial progress lead·ψ.
            let off_axis = (rel - a * a.dot(&rel)).norm();
            assert!((off_axis - radius).abs() < 1e-12, "t {t}: {off_axis} vs {radius}");
            let axial = a.dot(&rel) - a.dot(&arm);
            let psi = profile.displacement(t);
            assert!((axial - 0.15 * psi / screw.sweep).abs() < 1e-12, "t {t}");
            // The twist is the derivative of the pose (central differences).
            if t > h && t < 6.0 - h {
                let (b, f) = (path.sample(t - h).pose, path.sample(t + h).pose);
                let v = (f.translation.vector - b.translation.vector) / (2.0 * h);
                let w = (f.rotation * b.rotation.inverse()).scaled_axis() / (2.0 * h);
                let tw = d.twist;
                assert!((v - Vector3::new(tw[3], tw[4], tw[5])).norm() < 1e-7, "v at {t}");
                assert!((w - Vector3::new(tw[0], tw[1], tw[2])).norm() < 1e-7, "ω at {t}");
            }
        }
        // Without `rotate` the orientation stays; the end is the start turned by the sweep
        // about the axis and moved by the advance.
        let still = PosePath::screw(start, Screw { rotate: false, ..screw }).unwrap();
        let end = still.sample(6.0).pose;
        assert_eq!(end.rotation, start.rotation);
        let want = screw.axis_point
            + UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), screw.sweep)
                * arm
            + a * 0.15;
        assert!((end.translation.vector - want).norm() < 1e-12);
        let e = PosePath::screw(start, Screw { axis: Vector3::zeros(), ..screw }).unwrap_err();
        assert!(e.to_string().starts_with("path.screw.axis must be a finite direction"), "{e}");
        let e = PosePath::screw(start, Screw { ramp: 4.0, ..screw }).unwrap_err();
        assert!(e.to_string().starts_with("path.screw.ramp must be in [0, duration/2]"), "{e}");
    }
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::UR5_SATELLITE;
    use std::f64::consts::PI;

    fn pose(p: [f64; 3], r: [f64; 3]) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        )
    }

    fn test_path() -> PosePath {
        let start = pose([0.4, 0.1, -0.3], [0.3, -0.2, 1.0]);
        let w = |t: f64, p: [f64; 3], r: [f64; 3]| {
            let q = pose(p, r);
            PoseWaypoint { time: t, position: q.translation.vector, orientation: q.rotation }
        };
        PosePath::new(
            start,
            &[
                w(1.0, [0.45, 0.2, -0.25], [0.5, 0.1, 1.4]),
                w(2.5, [0.35, 0.25, -0.1], [1.2, 0.4, 2.5]),
                w(3.0, [0.3, 0.2, -0.1], [1.0, 0.6, 2.9]),
            ],
        )
        .unwrap()
    }

    #[test]
    fn pose_path_hits_waypoints_rests_and_its_twist_is_its_derivative() {
        let p = test_path();
        // Knots and rest.
        let s0 = p.sample(0.0);
        assert!(s0.twist.norm() == 0.0);
        let k = p.sample(2.5);
        assert!((k.pose.translation.vector - Vector3::new(0.35, 0.25, -0.1)).norm() < 1e-14);
        assert!(
            k.pose.rotation.angle_to(&UnitQuaternion::from_euler_angles(1.2, 0.4, 2.5)) < 1e-14
        );
        assert_eq!(p.sample(5.0).twist, Vector6::zeros());
        // Twist against central differences of the pose (rotation: (R(t+h) R(t−h)ᵀ) / 2h).
        let h = 1e-5;
        for t in [0.01, 0.4, 0.999, 1.001, 1.7, 2.4999, 2.5001, 2.9, 2.999] {
            let (a, b, c) = (p.sample(t - h), p.sample(t + h), p.sample(t));
            let v = (b.pose.translation.vector - a.pose.translation.vector) / (2.0 * h);
            let w = (b.pose.rotation * a.pose.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert!(
                (v - c.twist.fixed_rows::<3>(3)).norm() < 1e-8,
                "t = {t}: v {v} vs {}",
                c.twist
            );
            assert!(
                (w - c.twist.fixed_rows::<3>(0)).norm() < 1e-8,
                "t = {t}: ω {w} vs {}",
                c.twist
            );
        }
        // C¹ at the knots: the twist is continuous.
        for t in [1.0, 2.5] {
            let (a, b) = (p.sample(t - 1e-9), p.sample(t + 1e-9));
            assert!((a.twist - b.twist).norm() < 1e-7, "t = {t}");
        }
        // Rest to rest: the twist tends to 0 at both ends.
        assert!(p.sample(1e-7).twist.norm() < 1e-5 && p.sample(3.0 - 1e-7).twist.norm() < 1e-5);
    }

    fn scenario(method: TrackingMethod, gain: f64) -> (SpatialRobot, TrackingScenario) {
        let robot = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
        let q: Vec<f64> =
            [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].iter().map(|d| d.to_radians()).collect();
        let r0 = UnitQuaternion::identity();
        let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let target = PoseWaypoint {
            time: 2.0,
            position: start.translation.vector + Vector3::new(0.05, -0.03, 0.04),
            orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.05, 0.08))
                * start.rotation,
        };
        let path = PosePath::new(start, &[target]).unwrap();
        (
            robot,
            TrackingScenario {
                base_orientation: r0,
                joints: q,
                path,
                method,
                step: 0.01,
                feedback_gain: gain,
                limits: Vec::new(),
                max_joint_rate: None,
                declared: Limits::none(),
            },
        )
    }

    #[test]
    fn tracking_follows_the_path_and_keeps_zero_momentum() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 100.0 }, 0.0);
        let out = robot.track(&s).unwrap();
        assert!(out.completed(), "{:?}", out.stop);
        // Open loop, RK4 at 10 ms: the pose error stays at the integration error.
        assert!(out.max_error_position() < 1e-7, "{}", out.max_error_position());
        assert!(out.max_error_orientation() < 1e-7, "{}", out.max_error_orientation());
        // Independent check of the base motion: re-integrate the base from the recorded joint
        // path alone (Hermite through the records) — the base orientation must agree.
        let times: Vec<f64> = out.records.iter().map(|r| r.t).collect();
        let q: Vec<Vec<f64>> = out.records.iter().map(|r| r.joints.clone()).collect();
        let qd: Vec<Vec<f64>> = out.records.iter().map(|r| r.rates.clone()).collect();
        let jp = crate::spatial::HermiteJointPath::new(times, q, qd).unwrap();
        let bm = robot.integrate_base_motion(&s.base_orientation, &jp, 0.01).unwrap();
        let last = out.records.last().unwrap();
        let err = bm.poses.last().unwrap().orientation.angle_to(&last.base.rotation);
        assert!(err < 1e-6, "{err}");
        let base_turn = last.base.rotation.angle();
        assert!(base_turn > 1e-3, "the base should turn: {base_turn}");
    }

    #[test]
    fn feedback_removes_an_initial_error_and_dls_damps_only_near_singularity() {
        let (robot, mut s) =
            scenario(TrackingMethod::Dls { threshold: 1e-9, max_damping: 1e-3 }, 10.0);
        // Start 1 cm / 0.02 rad off the path: the closed loop pulls the error down like e^{−Kt}.
        let off = s.path.sample(0.0).pose;
        let moved = Isometry3::from_parts(
            Translation3::from(off.translation.vector + Vector3::new(0.01, 0.0, 0.0)),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.02, 0.0)) * off.rotation,
        );
        s.path = PosePath::new(
            moved,
            &[PoseWaypoint {
                time: 2.0,
                position: moved.translation.vector,
                orientation: moved.rotation,
            }],
        )
        .unwrap();
        let out = robot.track(&s).unwrap();
        let first = &out.records[0];
        let last = out.records.last().unwrap();
        assert!(first.error_position > 0.009);
        assert!(
            last.error_position < 1e-9 && last.error_orientation < 1e-9,
            "{} {}",
            last.error_position,
            last.error_orientation
        );
        assert!(out.records.iter().all(|r| r.damping == 0.0), "κ stays above the tiny threshold");
        // A threshold above every κ damps all the way.
        let (robot, s) = scenario(TrackingMethod::Dls { threshold: 10.0, max_damping: 1e-4 }, 10.0);
        let out = robot.track(&s).unwrap();
        assert!(out.records.iter().all(|r| r.damping > 0.0));
        assert!(out.max_error_position() < 1e-3);
    }

    #[test]
    fn none_stops_at_the_kappa_floor() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1.0, blowup_rate: 100.0 }, 10.0);
        let out = robot.track(&s).unwrap();
        assert!(!out.completed() && out.singular_at() == Some(0.0));
        assert_eq!(out.stop_class(), Some(StopClass::Singular));
        assert!(out.stop_reason().unwrap().contains("singular"));
    }

    #[test]
    fn redundant_chain_tracks_with_the_pseudo_inverse() {
        // 7 joints: J_g⁺ by SVD (the minimum-norm rates), open loop.
        let text =
            crate::spatial::tests::random_urdf(&mut crate::spatial::tests::Rng::new(5), 7, false);
        let robot = robot_from_urdf(&text, Some("tool")).unwrap();
        let q = vec![0.3, -0.8, 1.1, 0.4, -0.6, 0.9, 0.2];
        let r0 = UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3);
        let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let target = PoseWaypoint {
            time: 1.0,
            position: start.translation.vector + Vector3::new(0.01, 0.02, -0.01),
            orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.02, 0.0, -0.03))
                * start.rotation,
        };
        let s = TrackingScenario {
            base_orientation: r0,
            joints: q,
            path: PosePath::new(start, &[target]).unwrap(),
            method: TrackingMethod::None { kappa_floor: 1e-9, blowup_rate: 100.0 },
            step: 0.01,
            feedback_gain: 0.0,
            limits: Vec::new(),
            max_joint_rate: None,
            declared: Limits::none(),
        };
        let out = robot.track(&s).unwrap();
        assert!(out.completed());
        assert!(
            out.max_error_position() < 1e-8 && out.max_error_orientation() < 1e-8,
            "{} {}",
            out.max_error_position(),
            out.max_error_orientation()
        );
    }

    fn field_of(e: Error) -> String {
        match e {
            Error::InvalidParameter { field, .. } => field,
            other => format!("{other}"),
        }
    }

    #[test]
    fn every_input_that_sizes_the_run_is_checked_up_front() {
        let none = TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 100.0 };
        let (robot, s) = scenario(none, 10.0);
        // The step budget: too fine, subnormal (steps + 1 would wrap), longer than the path.
        for step in [1e-7, 1e-300, 5e-324, 2.5, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = robot.track(&TrackingScenario { step, ..s.clone() }).unwrap_err();
            assert_eq!(field_of(e), "step", "step {step}");
        }
        for gain in [1e300, 1.000001e6, -1.0, f64::NAN] {
            let e =
                robot.track(&TrackingScenario { feedback_gain: gain, ..s.clone() }).unwrap_err();
            assert_eq!(field_of(e), "feedback_gain", "gain {gain}");
        }
        let ok = robot.track(&TrackingScenario { feedback_gain: 1e6, step: 0.5, ..s.clone() });
        assert!(ok.is_ok(), "the largest gain is accepted (and stops typed if it diverges)");
        let bad = TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 1e300 };
        assert_eq!(
            field_of(robot.track(&TrackingScenario { method: bad, ..s.clone() }).unwrap_err()),
            "method.blowup_rate_deg_s"
        );
        let bad = TrackingMethod::Dls { threshold: f64::INFINITY, max_damping: 1e-3 };
        assert_eq!(
            field_of(robot.track(&TrackingScenario { method: bad, ..s.clone() }).unwrap_err()),
            "method.threshold"
        );
        // A waypoint far in time: the step budget refuses it (not a 256 TB allocation).
        let start = s.path.sample(0.0).pose;
        let far = |time: f64, dp: f64| PoseWaypoint {
            time,
            position: start.translation.vector + Vector3::new(dp, 0.0, 0.0),
            orientation: start.rotation,
        };
        let path = PosePath::new(start, &[far(1e6, 0.0)]).unwrap();
        let e = robot.track(&TrackingScenario { path, ..s.clone() }).unwrap_err();
        assert_eq!(field_of(e), "step");
        for (time, dp) in [(1e9, 0.0), (1e300, 0.0), (1.0, 1e300), (1.0, 2e6), (f64::NAN, 0.0)] {
            let e = PosePath::new(start, &[far(time, dp)]).unwrap_err();
            assert!(e.to_string().contains("waypoint 1"), "{time} {dp}: {e}");
        }
        // Initial joints outside a declared range.
        let mut limits = vec![JointLimits::default(); 6];
        limits[2].range = Some((-0.1, 0.1));
        let e = robot.track(&TrackingScenario { limits, ..s.clone() }).unwrap_err();
        assert_eq!(field_of(e), "initial.joints_deg");
    }

    #[test]
    fn the_reach_bound_holds_everywhere_and_is_reached_by_a_straight_chain() {
        // Sound: no configuration of random chains reaches beyond it.
        for seed in 0..6u64 {
            let mut rng = crate::spatial::tests::Rng::new(seed + 900);
            let text = crate::spatial::tests::random_urdf(&mut rng, 6, false);
            let robot = robot_from_urdf(&text, Some("tool")).unwrap();
            let reach = robot.reach_bound(&[]);
            assert!(reach.is_finite() && reach > 0.0);
            let mut far: f64 = 0.0;
            for _ in 0..300 {
                let q: Vec<f64> = (0..6).map(|_| rng.range(-PI, PI)).collect();
                let k = robot.kinematics(&rng.quaternion(), &q).unwrap();
                far = far.max(k.ee_pose.translation.vector.norm());
            }
            assert!(far <= reach, "seed {seed}: {far} > {reach}");
        }
        // Tight: three links along x, every CoM on the x axis, joints about z: at q = 0 the
        // chain is straight and the end-effector is exactly at the bound. Independent value:
        // the CoM-frame position of the tool, Σ m_k x_k = 0 solved by hand.
        let link = |name: &str, m: f64, x: f64| {
            format!(
                "<link name=\"{name}\"><inertial><origin xyz=\"{x} 0 0\"/><mass value=\"{m}\"/>\
                 <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
            )
        };
        let joint = |name: &str, p: &str, c: &str, x: f64| {
            format!(
                "<joint name=\"{name}\" type=\"revolute\"><parent link=\"{p}\"/><child link=\"{c}\"/>\
                 <origin xyz=\"{x} 0 0\"/><axis xyz=\"0 0 1\"/>\
                 <limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>"
            )
        };
        let text = format!(
            "<robot name=\"line\">{}{}{}{}{}{}{}<link name=\"tool\"/>\
             <joint name=\"t\" type=\"fixed\"><parent link=\"l3\"/><child link=\"tool\"/>\
             <origin xyz=\"0.8 0 0\"/></joint></robot>",
            link("base", 100.0, 0.0),
            link("l1", 10.0, 0.5),
            link("l2", 8.0, 0.4),
            link("l3", 5.0, 0.3),
            joint("j1", "base", "l1", 1.0),
            joint("j2", "l1", "l2", 1.0),
            joint("j3", "l2", "l3", 0.9),
        );
        let robot = robot_from_urdf(&text, Some("tool")).unwrap();
        // Body CoMs along x in the base frame: 0, 1.5, 2.4, 3.2; tool at 3.7; the system CoM
        // at (10·1.5 + 8·2.4 + 5·3.2)/123.
        let com = (10.0 * 1.5 + 8.0 * 2.4 + 5.0 * 3.2) / 123.0;
        let want = 3.7 - com;
        let k = robot.kinematics(&UnitQuaternion::identity(), &[0.0; 3]).unwrap();
        assert!((k.ee_pose.translation.vector.norm() - want).abs() < 1e-12);
        assert!((robot.reach_bound(&[]) - want).abs() < 1e-12, "{}", robot.reach_bound(&[]));
    }

    #[test]
    fn the_reach_bound_within_joint_ranges_holds_and_tightens() {
        // Random six-joint chains with random revolute ranges: no configuration inside the
        // ranges reaches beyond the ranged bound; the ranged bound is at most the bound without
        // ranges, which is at most the per-vector sum Σ W_{i−1}(|b_{i−1}| + |c_i|) + |b_n|.
        let mut tighter = 0;
        for seed in 0..8u64 {
            let mut rng = crate::spatial::tests::Rng::new(seed + 2600);
            let text = crate::spatial::tests::random_urdf(&mut rng, 6, false);
            let robot = robot_from_urdf(&text, Some("tool")).unwrap();
            let n = robot.dof();
            let limits: Vec<JointLimits> = (0..n)
                .map(|_| {
                    let lo = rng.range(-2.0, 1.0);
                    let range = Some((lo, lo + rng.range(0.2, 2.5)));
                    JointLimits { range, ..JointLimits::default() }
                })
                .collect();
            let (ranged, free) = (robot.reach_bound(&limits), robot.reach_bound(&[]));
            let mut loose = 0.0;
            let mut inboard = 0.0;
            for i in 1..=n {
                inboard += robot.mass[i - 1];
                let b = (robot.link_pos[i - 1] - robot.com_aligned[i - 1]).norm();
                loose += inboard / robot.total_mass * (b + robot.com_aligned[i].norm());
            }
            loose += (robot.ee_pos_aligned - robot.com_aligned[n]).norm();
            assert!(ranged <= free + 1e-12 && free <= loose + 1e-12, "{ranged} {free} {loose}");
            if ranged < free * (1.0 - 1e-6) {
                tighter += 1;
            }
            let mut far: f64 = 0.0;
            for _ in 0..3000 {
                let q: Vec<f64> = limits
                    .iter()
                    .map(|l| {
                        let (lo, hi) = l.range.unwrap();
                        // The range's ends half of the time: the extremes often lie there.
                        match (rng.next() * 4.0) as u32 {
                            0 => lo,
                            1 => hi,
                            _ => rng.range(lo, hi),
                        }
                    })
                    .collect();
                let k = robot.kinematics(&rng.quaternion(), &q).unwrap();
                far = far.max(k.ee_pose.translation.vector.norm());
            }
            assert!(far <= ranged * (1.0 + 1e-12), "seed {seed}: {far} > {ranged}");
        }
        assert!(tighter >= 4, "the ranges tightened the bound on {tighter} of 8 robots");
        // One joint, exact: the pair's maximum over its range is attained (a fine scan).
        let text = "<robot name=\"one\"><link name=\"base\"><inertial><origin xyz=\"0.2 0 0\"/>\
            <mass value=\"50\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\
            </inertial></link><link name=\"arm\"><inertial><origin xyz=\"0.6 0.1 0\"/>\
            <mass value=\"10\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\
            </inertial></link><link name=\"tool\"/>\
            <joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>\
            <origin xyz=\"0.5 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"2\" effort=\"1\" velocity=\"1\"/></joint>\
            <joint name=\"t\" type=\"fixed\"><parent link=\"arm\"/><child link=\"tool\"/>\
            <origin xyz=\"1.2 0 0\"/></joint></robot>";
        let robot = robot_from_urdf(text, Some("tool")).unwrap();
        let limits = [JointLimits { range: Some((1.0, 2.0)), ..JointLimits::default() }];
        let bound = robot.reach_bound(&limits);
        let scan = (0..=10_000)
            .map(|i| {
                let q = 1.0 + i as f64 / 10_000.0;
                let k = robot.kinematics(&UnitQuaternion::identity(), &[q]).unwrap();
                k.ee_pose.translation.vector.norm()
            })
            .fold(0.0, f64::max);
        assert!(scan <= bound * (1.0 + 1e-12) && bound - scan < 1e-6, "{scan} vs {bound}");
        assert!(bound < robot.reach_bound(&[]) - 0.05, "{bound}");
    }

    #[test]
    fn an_unreachable_waypoint_is_a_workspace_stop_before_it() {
        let (robot, mut s) =
            scenario(TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-3 }, 10.0);
        let start = s.path.sample(0.0).pose;
        let reach = robot.reach_bound(&[]);
        // 100 m away in 2 s: the first samples are reachable, the rest are not.
        s.path = PosePath::new(
            start,
            &[PoseWaypoint {
                time: 2.0,
                position: Vector3::new(100.0, 0.0, 0.0),
                orientation: start.rotation,
            }],
        )
        .unwrap();
        // Reported before tracking, for every method: the start record only, the first
        // sample beyond the reach bound (the one before it within), its position in the text.
        let h = s.path.duration() / s.validate(&robot).unwrap() as f64;
        for method in [
            TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-3 },
            TrackingMethod::None { kappa_floor: 1e-9, blowup_rate: 1e4 },
        ] {
            let out = robot.track(&TrackingScenario { method, ..s.clone() }).unwrap();
            assert!(!out.completed());
            assert_eq!(out.stop_class(), Some(StopClass::Workspace), "{:?}", out.stop);
            assert_eq!(out.records.len(), 1);
            assert!(out.reconfigurations.is_empty());
            let Some(Stop::OutOfReach { tau, position, distance, reach: r }) = out.stop else {
                panic!("{:?}", out.stop)
            };
            assert_eq!(r, reach);
            let p = s.path.sample(tau).pose.translation.vector;
            assert_eq!(position, [p.x, p.y, p.z]);
            assert!(distance == p.norm() && distance > reach);
            assert!(s.path.sample(tau - h).pose.translation.vector.norm() <= reach);
            let text = out.stop_reason().unwrap();
            let at = format!("τ = {} s (x {:.4} m, y {:.4} m, z {:.4} m)", tau, p.x, p.y, p.z);
            assert!(text.contains(&at) && !text.contains("rad"), "{text} / {at}");
        }
    }

    #[test]
    fn a_diverging_gain_or_a_lost_path_stops_typed() {
        // K = 1e6 at a 10 ms step: explicit RK4 diverges at once.
        let (robot, s) = scenario(TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-3 }, 1e6);
        let out = robot.track(&s).unwrap();
        assert!(!out.completed());
        assert_eq!(out.stop_class(), Some(StopClass::Singular), "{:?}", out.stop);
        assert!(out.max_error_position() <= TRACKING_TOLERANCE_M);
        // Heavy damping everywhere on a fast path: the end-effector falls behind by more than
        // the tolerance; the run stops there instead of reporting metres of error.
        let (robot, mut s) =
            scenario(TrackingMethod::Dls { threshold: 10.0, max_damping: 10.0 }, 0.0);
        let start = s.path.sample(0.0).pose;
        s.path = PosePath::new(
            start,
            &[PoseWaypoint {
                time: 1.0,
                position: start.translation.vector + Vector3::new(0.2, 0.0, 0.0),
                orientation: start.rotation,
            }],
        )
        .unwrap();
        let out = robot.track(&s).unwrap();
        let Some(Stop::TrackingLost { position, t, .. }) = out.stop else {
            panic!("{:?}", out.stop)
        };
        assert!(position > TRACKING_TOLERANCE_M && t < 1.0);
        assert_eq!(out.records.last().unwrap().error_position, position);
    }

    /// A step too coarse for a fast but regular motion says a smaller step helps, and one
    /// sixteen times smaller indeed tracks the same path.
    #[test]
    fn an_unresolved_coarse_step_says_a_smaller_step_helps_where_it_does() {
        let (robot, mut s) =
            scenario(TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-3 }, 0.0);
        let start = s.path.sample(0.0).pose;
        // A 1.2 rad turn of the end-effector in 1 s, at one step.
        s.path = PosePath::new(
            start,
            &[PoseWaypoint {
                time: 1.0,
                position: start.translation.vector,
                orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 1.2))
                    * start.rotation,
            }],
        )
        .unwrap();
        s.step = 1.0;
        let out = robot.track(&s).unwrap();
        let Some(Stop::Unresolved { change, smaller_step_helps, .. }) = out.stop else {
            panic!("{:?}", out.stop)
        };
        assert!(change > crate::planner::MAX_STEP_CHANGE && smaller_step_helps, "{change}");
        s.step = 1.0 / 16.0;
        let fine = robot.track(&s).unwrap();
        assert!(fine.completed(), "{:?}", fine.stop);
        assert!(fine.max_error_orientation() <= 1e-3, "{}", fine.max_error_orientation());
    }

    #[test]
    fn joint_ranges_stop_and_rate_limits_are_reported() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 100.0 }, 10.0);
        let free = robot.track(&s).unwrap();
        assert!(free.completed());
        // Joint 1's range ends halfway along its free motion: the run stops at the step that
        // would leave it, with the last record inside.
        let q0 = s.joints[0];
        let q_end = free.records.last().unwrap().joints[0];
        let mid = 0.5 * (q0 + q_end);
        let mut limits = vec![JointLimits::default(); 6];
        limits[0].range = Some(if q_end > q0 { (-PI, mid) } else { (mid, PI) });
        let out = robot.track(&TrackingScenario { limits: limits.clone(), ..s.clone() }).unwrap();
        let Some(Stop::UrdfJointRange { joint: 0, value, .. }) = out.stop else {
            panic!("{:?}", out.stop)
        };
        assert_eq!(out.stop_class(), Some(StopClass::Limit));
        assert!((value - q0).abs() > (mid - q0).abs());
        assert!(out.records.iter().all(|r| (r.joints[0] - q0).abs() <= (mid - q0).abs()));
        // A rate limit below the largest rate: reported, not a stop (as planar none/dls).
        let peak = free.records.iter().map(|r| r.rates[1].abs()).fold(0.0, f64::max);
        let mut limits = vec![JointLimits::default(); 6];
        limits[1].velocity = Some(0.5 * peak);
        let s2 =
            TrackingScenario { limits, max_joint_rate: Some(1e3f64.to_radians()), ..s.clone() };
        let out = robot.track(&s2).unwrap();
        assert!(out.completed());
        let v = out.limit_violations(&robot, &s2);
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!((v[0].joint, v[0].limit), (Some(1), LimitKind::JointRate));
        assert!((v[0].worst - peak).abs() < 1e-12 && v[0].bound == 0.5 * peak);
        let want = out.records.iter().filter(|r| r.rates[1].abs() > 0.5 * peak).count();
        assert_eq!(v[0].samples, want);
        assert!(out.limit_violations(&robot, &s).is_empty());
    }

    #[test]
    fn declared_acceleration_and_base_rate_are_checked_on_the_records() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 100.0 }, 10.0);
        let free = robot.track(&s).unwrap();
        assert!(free.completed());
        let r = &free.records;
        // Independent of the rate records: the second differences of the recorded joints,
        // (q_{k+1} − 2q_k + q_{k−1})/h², and the base's rotation per step from its recorded
        // quaternions as a rotation vector.
        let h = s.step;
        let mut accel = [0.0f64; 6];
        for k in 1..r.len() - 1 {
            for (i, a) in accel.iter_mut().enumerate() {
                let d2 = (r[k + 1].joints[i] - 2.0 * r[k].joints[i] + r[k - 1].joints[i]) / (h * h);
                *a = a.max(d2.abs());
            }
        }
        let omega = r
            .windows(2)
            .map(|w| (w[0].base.rotation.inverse() * w[1].base.rotation).scaled_axis().norm() / h)
            .fold(0.0, f64::max);
        let (j, peak) =
            accel.iter().copied().enumerate().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        // Bounds at half the peaks: one entry per joint over it, the worst within O(h) of the
        // finite-difference peak.
        let declared = Limits {
            joint_accel: Some(0.5 * peak),
            base_rate: Some(0.5 * omega),
            ..Limits::none()
        };
        let s2 = TrackingScenario { declared, ..s.clone() };
        assert!(s2.validate(&robot).is_ok());
        let v = free.limit_violations(&robot, &s2);
        let a = v.iter().find(|v| v.limit == LimitKind::JointAccel && v.joint == Some(j)).unwrap();
        assert!((a.worst - peak).abs() <= 0.02 * peak, "{} vs {peak}", a.worst);
        assert!(a.samples >= 1 && a.bound == 0.5 * peak);
        let b = v.iter().find(|v| v.limit == LimitKind::BaseRate).unwrap();
        assert!((b.worst - omega).abs() <= 1e-9 * omega, "{} vs {omega}", b.worst);
        assert_eq!(b.joint, None);
        // Bounds above the peaks: nothing to report; no excursion without reconfigurations.
        let declared = Limits {
            joint_accel: Some(1.1 * peak),
            base_rate: Some(1.1 * omega),
            excursion_m: Some(1e-6),
            ..Limits::none()
        };
        assert!(
            free.limit_violations(&robot, &TrackingScenario { declared, ..s.clone() }).is_empty()
        );
        // Bounds are checked up front, naming the field.
        let bad = |declared: Limits| {
            TrackingScenario { declared, ..s.clone() }.validate(&robot).unwrap_err().to_string()
        };
        let e = bad(Limits { joint_accel: Some(-1.0), ..Limits::none() });
        assert!(e.contains("limits.joint_accel_deg_s2"), "{e}");
        let e = bad(Limits { joint_torque: Some([1.0; 3]), ..Limits::none() });
        assert!(e.contains("limits.joint_torque_nm"), "{e}");
    }
}
