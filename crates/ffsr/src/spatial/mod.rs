//! Spatial (3-D) free-floating robots: a free-flying base and a serial chain of revolute and
//! prismatic joints, with zero linear and angular momentum and the system centre of mass at
//! the inertial origin.
//!
//! - [`model`]: the typed chain ([`SpatialRobot`]), mass properties and fixed-joint welding;
//! - [`urdf`]: a [`SpatialRobot`] from URDF text (feature `urdf`; the caller reads the file:
//!   the library does no I/O);
//! - [`kinematics`]: base and body poses, momentum matrices, the base-velocity map `B`, the
//!   generalized Jacobian `J_g` (world and base axes) and κ, all from one O(n) pass;
//! - [`base_motion`]: the base pose along a joint path (Lie-group RK4 on SO(3) × R³);
//! - [`dynamics`]: joint torques of a joint motion (free-floating Newton–Euler, zero
//!   momentum, unforced base) and along a tracking run;
//! - [`limits`]: the URDF `<limit>` of each moving joint (range, effort, velocity);
//! - [`tracking`]: 6-D end-effector path tracking (waypoints, `none` / `dls` / `qsm` /
//!   `lookahead`);
//! - [`fiber`]: the configurations of an end-effector pose (base orientation and joints);
//! - [`qsm`]: quasi-self-motion in 3-D (triggers, targets, screening, recording);
//! - [`qsm_loop`]: the reconfiguration loop (sine basis, Magnus-6, Newton projection,
//!   duration minimisation);
//! - `clock`: under a declared acceleration limit, tracking on a slowed path clock, at rest
//!   at every hand-over.
//!
//! Orientations are unit quaternions (base to world); angles rad, lengths m, masses kg,
//! inertias kg m². Conversion to degrees belongs to front ends.

pub mod base_motion;
mod clock;
pub mod dynamics;
pub mod fiber;
pub mod kinematics;
mod lanes;
pub mod limits;
pub mod model;
pub mod qsm;
pub mod qsm_loop;
mod sincos;
pub mod tracking;
#[cfg(feature = "urdf")]
pub mod urdf;

#[cfg(all(test, feature = "urdf"))]
pub(crate) mod tests;

pub use base_motion::{BaseMotion, BasePose, HermiteJointPath};
pub use dynamics::{InverseDynamics, TrackingDynamics, tracking_dynamics};
pub use kinematics::{SpatialKinematics, Workspace};
pub use limits::JointLimits;
#[cfg(feature = "urdf")]
pub use limits::urdf_joint_limits;
pub use model::{Body, Joint, JointKind, MassProperties, SpatialRobot};
pub use qsm::{SpatialQsmOptions, SpatialReconfiguration};
pub use qsm_loop::LoopOptions;
pub use tracking::{
    MAX_WAYPOINT_POSITION_M, MAX_WAYPOINT_TIME, PosePath, PoseWaypoint, Screw,
    TRACKING_TOLERANCE_M, TRACKING_TOLERANCE_RAD, Tracking, TrackingMethod, TrackingRecord,
    TrackingScenario,
};
#[cfg(feature = "urdf")]
pub use urdf::robot_from_urdf;
