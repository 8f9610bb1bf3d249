//! The spatial URDF chain ([`SpatialRobot`]) in the vocabulary of [`FreeFloating`]: the base
//! attitude `R0` in SO(3) as a unit quaternion (base to world), the end-effector pose an
//! isometry (end-effector to world), twists `[ω; v]` in world axes. The quantities are the
//! spatial kinematics' own ([`SpatialRobot::kinematics`], [`SpatialRobot::base_twist_base_axes`],
//! [`SpatialRobot::inverse_dynamics`]); the fiber of a 6-joint chain is the virtual-arm Newton
//! of [`super::fiber`], Newton on the pose error ([`fiber_newton`]) otherwise. (The
//! vocabulary's implementation lives with the chain: the vocabulary sits below the planners,
//! which the spatial tracking runs on.)

use super::fiber::fiber_at;
use super::kinematics::Core;
use super::model::SpatialRobot;
use crate::error::Error;
use crate::nonholonomic::JointPath;
use crate::robot::{FreeFloating, fiber_newton};
use nalgebra::{DMatrix, DVector, Isometry3, Quaternion, UnitQuaternion, Vector3};

impl SpatialRobot {
    /// `ω̃0 = B̃_ω(q) q̇`, the base's angular velocity in base axes, at the path's `s`.
    fn path_base_rate(&self, path: &dyn JointPath, s: f64) -> Result<Vector3<f64>, Error> {
        let n = self.dof();
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        path.joints(s, &mut q);
        path.rates(s, &mut qd);
        Ok(self.base_twist_base_axes(&q, &qd)?.0)
    }
}

/// `d/ds` of the base quaternion `r` (base to world) turning at `ω̃` in base axes:
/// `ṙ = ½ r ⊗ (0, ω̃)`.
fn quaternion_rate(r: &Quaternion<f64>, w: &Vector3<f64>) -> Quaternion<f64> {
    r * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
}

impl FreeFloating for SpatialRobot {
    type Attitude = UnitQuaternion<f64>;
    type Pose = Isometry3<f64>;

    fn dof(&self) -> usize {
        SpatialRobot::dof(self)
    }
    fn twist_dim(&self) -> usize {
        6
    }
    fn ee_pose(
        &self,
        attitude: &UnitQuaternion<f64>,
        joints: &[f64],
    ) -> Result<Isometry3<f64>, Error> {
        Ok(self.kinematics(attitude, joints)?.ee_pose)
    }
    /// `[log(R_d R_eᵀ); p_d − p_e]` (the rotation vector of the rotation from the actual to
    /// the desired orientation, world axes; the position difference, m).
    fn pose_error(&self, desired: &Isometry3<f64>, actual: &Isometry3<f64>) -> DVector<f64> {
        let w = (desired.rotation * actual.rotation.inverse()).scaled_axis();
        let p = desired.translation.vector - actual.translation.vector;
        DVector::from_column_slice(&[w.x, w.y, w.z, p.x, p.y, p.z])
    }
    fn jacobian(
        &self,
        attitude: &UnitQuaternion<f64>,
        joints: &[f64],
    ) -> Result<DMatrix<f64>, Error> {
        let j = self.kinematics(attitude, joints)?.jacobian;
        Ok(DMatrix::from_fn(6, j.ncols(), |r, c| j[(r, c)]))
    }
    /// `ω0 = R0 B̃_ω(q) q̇`, rad/s (world axes).
    fn base_angular_velocity(
        &self,
        attitude: &UnitQuaternion<f64>,
        joints: &[f64],
        rates: &[f64],
    ) -> Result<DVector<f64>, Error> {
        let w = attitude * self.base_twist_base_axes(joints, rates)?.0;
        Ok(DVector::from_column_slice(w.as_slice()))
    }
    /// Classic RK4 of `ṙ = ½ r ⊗ (0, ω̃0(s))` on the quaternion (normalised at the end; the
    /// norm drifts by the method's error only).
    fn base_motion(
        &self,
        start: &UnitQuaternion<f64>,
        path: &dyn JointPath,
        (s0, s1): (f64, f64),
        steps: usize,
    ) -> Result<UnitQuaternion<f64>, Error> {
        if steps == 0 {
            return Err(Error::InvalidArgument {
                what: "integration needs at least one step".into(),
            });
        }
        if !(s0.is_finite() && s1.is_finite()) {
            return Err(Error::NotFinite { what: "path parameter range".into() });
        }
        let h = (s1 - s0) / steps as f64;
        let mut r = *start.quaternion();
        for k in 0..steps {
            let s = s0 + k as f64 * h;
            let (w0, wm, w1) = (
                self.path_base_rate(path, s)?,
                self.path_base_rate(path, s + 0.5 * h)?,
                self.path_base_rate(path, s + h)?,
            );
            let k1 = quaternion_rate(&r, &w0);
            let k2 = quaternion_rate(&(r + k1 * (0.5 * h)), &wm);
            let k3 = quaternion_rate(&(r + k2 * (0.5 * h)), &wm);
            let k4 = quaternion_rate(&(r + k3 * h), &w1);
            r += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        if !r.coords.iter().all(|v| v.is_finite()) {
            return Err(Error::NotFinite { what: "the integrated base orientation".into() });
        }
        Ok(UnitQuaternion::from_quaternion(r))
    }
    /// Six joints: Newton on the virtual arm with its analytic fixed-attitude Jacobian
    /// (`spatial::fiber`, the kernels the spatial `qsm` samples its fibers with, to
    /// `IK_TOLERANCE` = 1e-12 in base axes); [`fiber_newton`] for other
    /// numbers of joints.
    fn fiber(
        &self,
        pose: &Isometry3<f64>,
        attitude: &UnitQuaternion<f64>,
        near: &[f64],
    ) -> Result<Vec<f64>, Error> {
        if SpatialRobot::dof(self) != 6 {
            return fiber_newton(self, pose, attitude, near);
        }
        self.check_joints(near)?;
        let mut core = Core::ZERO;
        fiber_at(self, &mut core, pose, attitude, near).ok_or_else(|| Error::NoConvergence {
            what: format!(
                "fiber: no configuration with the pose at this base orientation within {} \
                 Newton steps from the given joints",
                super::fiber::IK_ITERATIONS
            ),
        })
    }
    fn joint_torques(
        &self,
        joints: &[f64],
        rates: &[f64],
        accelerations: &[f64],
    ) -> Result<Vec<f64>, Error> {
        Ok(self.inverse_dynamics(joints, rates, accelerations)?.torques)
    }
}
