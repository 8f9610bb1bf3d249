//! # ffsr — free-floating space robots, singularities and quasi-self-motion
//!
//! A planar free-floating space robot is a chain of rigid bodies — a base `B0` and `n` revolute
//! links `B1..Bn` — with no external force or torque and zero linear and angular momentum. The
//! system centre of mass is fixed and put at the inertial origin.
//!
//! The crate follows the domain:
//! - [`model`]: the robot (masses, inertias, lengths) and its constant derived quantities;
//! - [`kinematics`]: poses, momentum constraint, generalized Jacobian, virtual manipulator;
//! - [`nonholonomic`]: base attitude integrated along a joint path (angular momentum);
//! - [`singularity`]: the singular surface `M(θ1, θ2) = 0` of a three-link robot (Sec. 4);
//!
//! Angles are radians, lengths metres, masses kilograms, inertias kg m², everywhere in the
//! library. Conversion to degrees belongs to front ends.

pub mod error;
pub mod kinematics;
pub mod model;
pub mod nonholonomic;
pub mod singularity;

pub use error::Error;
pub use kinematics::{Pose, State};
pub use model::{Base, Link, Robot};
