//! The planar chain ([`Robot`], any number of links) in the vocabulary of [`FreeFloating`]:
//! the base attitude `φ0` in SO(2) as a continuous angle, the pose `(φ_e, x, y)`. The
//! quantities are the planar kinematics' own ([`Robot::pose`], [`Robot::jacobian`],
//! [`Robot::base_rate`], [`Robot::integrate_base_attitude`], [`Robot::reduced_dynamics`]);
//! the fiber of the three-link robot is the paper's closed form (the virtual manipulator's
//! position IK, both elbow branches), Newton iteration for other lengths.

use super::{FIBER_TOLERANCE, FreeFloating, fiber_newton};
use crate::angle::{angle_diff, unwrap_near};
use crate::error::Error;
use crate::ik::{Branch, VmPose};
use crate::kinematics::{Pose, State};
use crate::model::Robot;
use crate::nonholonomic::JointPath;
use crate::task::Task;
use nalgebra::{DMatrix, DVector};

impl Robot {
    fn state_checked(&self, attitude: f64, joints: &[f64]) -> Result<State, Error> {
        let s = State::new(attitude, joints.to_vec());
        self.check_state(&s)?;
        Ok(s)
    }
}

impl FreeFloating for Robot {
    type Attitude = f64;
    type Pose = Pose;

    fn dof(&self) -> usize {
        Robot::dof(self)
    }
    fn twist_dim(&self) -> usize {
        3
    }
    fn ee_pose(&self, attitude: &f64, joints: &[f64]) -> Result<Pose, Error> {
        Ok(self.pose(&self.state_checked(*attitude, joints)?))
    }
    /// `(φ_d − φ_e, x_d − x_e, y_d − y_e)` ([`Task::error`] of the pose task).
    fn pose_error(&self, desired: &Pose, actual: &Pose) -> DVector<f64> {
        Task::Pose.error(desired, actual)
    }
    fn jacobian(&self, attitude: &f64, joints: &[f64]) -> Result<DMatrix<f64>, Error> {
        let j = Robot::jacobian(self, &self.state_checked(*attitude, joints)?);
        Ok(DMatrix::from_fn(3, j.ncols(), |r, c| j[(r, c)]))
    }
    fn base_angular_velocity(
        &self,
        attitude: &f64,
        joints: &[f64],
        rates: &[f64],
    ) -> Result<DVector<f64>, Error> {
        let s = self.state_checked(*attitude, joints)?;
        if rates.len() != Robot::dof(self) {
            return Err(Error::DimensionMismatch {
                expected: Robot::dof(self),
                got: rates.len(),
                what: "joint rates".into(),
            });
        }
        Ok(DVector::from_element(1, self.base_rate(&s, rates)))
    }
    fn base_motion(
        &self,
        start: &f64,
        path: &dyn JointPath,
        (s0, s1): (f64, f64),
        steps: usize,
    ) -> Result<f64, Error> {
        Ok(self.integrate_base_attitude(*start, path, s0, s1, steps)?.base_attitude)
    }
    /// On the three-link robot the closed form: of the two elbow branches of the virtual
    /// manipulator (`ik`) the one nearer `near`, each angle unwrapped towards `near`
    /// and `θ3` closing the end-effector attitude; [`fiber_newton`] for other lengths.
    fn fiber(&self, pose: &Pose, attitude: &f64, near: &[f64]) -> Result<Vec<f64>, Error> {
        if Robot::dof(self) != 3 {
            return fiber_newton(self, pose, attitude, near);
        }
        let vm = VmPose::new(self, pose)?;
        let distance =
            |q: &[f64; 3]| (0..3).map(|i| angle_diff(q[i], near[i]).abs()).fold(0.0, f64::max);
        let best = Branch::BOTH
            .into_iter()
            .filter_map(|b| vm.joints(*attitude, b).ok())
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .ok_or_else(|| Error::Unreachable {
                reason: format!(
                    "the pose is out of reach at base attitude {}°",
                    attitude.to_degrees()
                ),
            })?;
        let (t1, t2) = (unwrap_near(best[0], near[0]), unwrap_near(best[1], near[1]));
        let q = vec![t1, t2, pose.attitude - attitude - t1 - t2];
        // (The closed form is exact to rounding; a miss here is a bug, not an input.)
        debug_assert!(
            self.pose_error(pose, &self.ee_pose(attitude, &q)?).amax() <= 1e3 * FIBER_TOLERANCE
        );
        Ok(q)
    }
    fn joint_torques(
        &self,
        joints: &[f64],
        rates: &[f64],
        accelerations: &[f64],
    ) -> Result<Vec<f64>, Error> {
        crate::dynamics::joint_torques(
            self,
            &State::new(0.0, joints.to_vec()),
            rates,
            accelerations,
        )
    }
}
