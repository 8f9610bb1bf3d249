//! The vocabulary of a free-floating robot ([`FreeFloating`]): what every planner may ask of
//! a robot, whatever its kind — the planar chain of any length ([`crate::Robot`], `planar.rs`)
//! or the spatial URDF chain ([`crate::spatial::SpatialRobot`], `spatial/vocabulary.rs`: the
//! chain's own module implements the vocabulary, which stays below the planners).
//!
//! A *configuration* is the base attitude (`Attitude`: an angle in SO(2), a unit quaternion
//! in SO(3)) and the joint coordinates `θ` (rad; m for a prismatic joint). With zero linear
//! and angular momentum the base position follows from the configuration (the centre of mass
//! stays at the origin) and the base attitude moves with the joints (the momentum
//! constraint), so the end-effector moves by the generalized Jacobian:
//!
//! - pose `X_e(attitude, θ)` ([`FreeFloating::ee_pose`]); its error `X_d ⊖ X_e`
//!   ([`FreeFloating::pose_error`]) is a twist-shaped vector (planar `(Δφ, Δx, Δy)`, spatial
//!   `[log(R_d R_eᵀ); p_d − p_e]`, world axes);
//! - twist `[ω_e; v_e] = J_g θ̇` ([`FreeFloating::jacobian`], `m × n`, the rows of the
//!   twist: planar `(φ̇_e, ẋ, ẏ)`, spatial `(ω, v)` in world axes);
//! - κ ([`FreeFloating::kappa`], one definition for every robot, [`crate::kinematics::kappa_of`]):
//!   `|det J_g|` when square, `√det(J_g J_gᵀ)` when redundant, `√det(J_gᵀ J_g)` when deficient;
//! - the base's angular velocity per joint rates ([`FreeFloating::base_angular_velocity`]) and
//!   its integral along a joint path ([`FreeFloating::base_motion`]);
//! - the *fiber* of a pose: a configuration with the same end-effector pose at another base
//!   attitude ([`FreeFloating::fiber`]; closed form for the paper's three-link robot, Newton
//!   iteration otherwise);
//! - the joint torques of a motion ([`FreeFloating::joint_torques`], inverse dynamics of the
//!   free-floating robot with zero momentum).
//!
//! The planners' hot loops keep their fast special cases (the three-link closed forms of
//! [`crate::kinematics`], the spatial kernels); these are the same quantities, and the tests
//! check them against each other and against finite differences of the constrained motion.

mod planar;

use crate::error::Error;
use crate::kinematics::{Kappa, kappa_of};
use crate::nonholonomic::JointPath;
use nalgebra::{DMatrix, DVector};

/// Most Newton iterations of [`fiber_newton`].
pub const MAX_FIBER_ITERATIONS: usize = 100;
/// The fiber's pose tolerance: `|X_d ⊖ X_e| ≤` this (rad, m).
pub const FIBER_TOLERANCE: f64 = 1e-11;
/// Largest joint change of one Newton step of [`fiber_newton`], rad (the step is scaled down
/// to it: Newton far from the fiber overshoots).
const FIBER_MAX_STEP: f64 = 0.3;
/// Central-difference step of the fixed-attitude Jacobian of [`fiber_newton`], rad.
const FIBER_FD_STEP: f64 = 1e-6;

/// A free-floating robot (zero momentum, no gravity, an unforced base): the quantities every
/// planner asks of it (module docs). Implemented by the planar chain ([`crate::Robot`], any
/// number of links) and the spatial URDF chain ([`crate::spatial::SpatialRobot`]).
pub trait FreeFloating {
    /// The base attitude: `f64` (rad, SO(2)) or a unit quaternion (base to world, SO(3)).
    type Attitude: Clone + std::fmt::Debug;
    /// The end-effector pose: [`crate::Pose`] or an isometry (end-effector to world).
    type Pose: Clone + std::fmt::Debug;

    /// Number of joints `n`.
    fn dof(&self) -> usize;
    /// Number of twist coordinates `m` (3 planar, 6 spatial): the rows of [`Self::jacobian`].
    fn twist_dim(&self) -> usize;
    /// The end-effector pose at base attitude `attitude` and joints `joints`.
    fn ee_pose(&self, attitude: &Self::Attitude, joints: &[f64]) -> Result<Self::Pose, Error>;
    /// `X_d ⊖ X_e`: the twist-shaped error (`m` values, rad and m) that moves `actual` onto
    /// `desired` in unit time (planar: the plain differences of the continuous angles).
    fn pose_error(&self, desired: &Self::Pose, actual: &Self::Pose) -> DVector<f64>;
    /// The generalized Jacobian `J_g` (`m × n`): the end-effector twist per joint rates under
    /// the momentum constraint, in world axes.
    fn jacobian(&self, attitude: &Self::Attitude, joints: &[f64]) -> Result<DMatrix<f64>, Error>;
    /// κ of `J_g` (one definition for every robot, [`kappa_of`]).
    fn kappa(&self, attitude: &Self::Attitude, joints: &[f64]) -> Result<Kappa, Error> {
        Ok(kappa_of(&self.jacobian(attitude, joints)?))
    }
    /// The base's angular velocity for the joint rates `rates` (world axes: planar `φ̇0`, one
    /// value; spatial `ω0`, three), rad/s per unit joint rate.
    fn base_angular_velocity(
        &self,
        attitude: &Self::Attitude,
        joints: &[f64],
        rates: &[f64],
    ) -> Result<DVector<f64>, Error>;
    /// The base attitude at `s1` when the joints follow `path` over `span = (s0, s1)`, starting
    /// at `start` (RK4 with `steps` steps; the path's joints at `s0` are the start's).
    fn base_motion(
        &self,
        start: &Self::Attitude,
        path: &dyn JointPath,
        span: (f64, f64),
        steps: usize,
    ) -> Result<Self::Attitude, Error>;
    /// A configuration of the fiber of `pose` at base attitude `attitude`: joints with
    /// `ee_pose(attitude, joints) = pose` (to [`FIBER_TOLERANCE`]), the one Newton reaches from
    /// `near` (by default [`fiber_newton`]).
    fn fiber(
        &self,
        pose: &Self::Pose,
        attitude: &Self::Attitude,
        near: &[f64],
    ) -> Result<Vec<f64>, Error>
    where
        Self: Sized,
    {
        fiber_newton(self, pose, attitude, near)
    }
    /// The joint torques (N·m, N for a prismatic joint) of the motion `joints`, `rates`,
    /// `accelerations` of the free-floating robot with zero momentum.
    fn joint_torques(
        &self,
        joints: &[f64],
        rates: &[f64],
        accelerations: &[f64],
    ) -> Result<Vec<f64>, Error>;
}

/// The fiber of `pose` at base attitude `attitude` by Newton's method on the joints from
/// `near`: `Δθ = J_a⁺ (X_d ⊖ X_e)` with `J_a` the end-effector Jacobian at the fixed base
/// attitude (central differences), its least-squares (minimum-norm) solution by SVD, steps
/// scaled to at most 0.3 rad, until `|X_d ⊖ X_e| ≤` [`FIBER_TOLERANCE`].
///
/// Errors: [`Error::NoConvergence`] after [`MAX_FIBER_ITERATIONS`] (the pose out of reach at
/// this attitude, or a singular `J_a` on the way), or the robot's own errors.
pub fn fiber_newton<R: FreeFloating>(
    robot: &R,
    pose: &R::Pose,
    attitude: &R::Attitude,
    near: &[f64],
) -> Result<Vec<f64>, Error> {
    let (m, n) = (robot.twist_dim(), robot.dof());
    let mut q = near.to_vec();
    let mut residual = f64::INFINITY;
    for _ in 0..MAX_FIBER_ITERATIONS {
        let current = robot.ee_pose(attitude, &q)?;
        let e = robot.pose_error(pose, &current);
        residual = e.amax();
        if residual <= FIBER_TOLERANCE {
            return Ok(q);
        }
        let mut ja = DMatrix::zeros(m, n);
        for i in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += FIBER_FD_STEP;
            qm[i] -= FIBER_FD_STEP;
            let dp = robot.pose_error(&robot.ee_pose(attitude, &qp)?, &current);
            let dm = robot.pose_error(&robot.ee_pose(attitude, &qm)?, &current);
            ja.set_column(i, &((dp - dm) / (2.0 * FIBER_FD_STEP)));
        }
        let step = ja.svd(true, true).solve(&e, 1e-12).map_err(|why| Error::NoConvergence {
            what: format!("fiber: the fixed-attitude Jacobian has no solve ({why})"),
        })?;
        if !step.iter().all(|v| v.is_finite()) {
            break;
        }
        let scale = (FIBER_MAX_STEP / step.amax()).min(1.0);
        for (qi, d) in q.iter_mut().zip(step.iter()) {
            *qi += scale * d;
        }
    }
    Err(Error::NoConvergence {
        what: format!(
            "fiber: no configuration with the pose at this base attitude within \
             {MAX_FIBER_ITERATIONS} Newton steps (residual {residual:e})"
        ),
    })
}

#[cfg(test)]
mod tests;
