#![doc = include_str!("../README.md")]
//!
//! # The model and the modules
//!
//! A planar free-floating space robot is a chain of rigid bodies — a base `B0` and `n` revolute
//! links `B1..Bn` — with no external force or torque and zero linear and angular momentum. The
//! system centre of mass is fixed and put at the inertial origin.
//!
//! The crate follows the domain:
//! - [`model`]: the robot (masses, inertias, lengths) and its constant derived quantities;
//! - [`kinematics`]: poses, momentum constraint, generalized Jacobian, virtual manipulator, κ
//!   of a Jacobian of any shape ([`KappaDefinition`]);
//! - [`task`]: the tracked rows of the pose (`pose` or `position`), task Jacobian, error, κ and
//!   its gradient for any number of links;
//! - [`redundancy`]: the gradient-projection rate law of redundant arms (κ climbed in the null
//!   space of the task);
//! - [`dynamics`]: free-floating inverse dynamics with zero momentum (reduced inertia `H*`, torques);
//! - [`nonholonomic`]: base attitude integrated along a joint path (angular momentum);
//! - [`ik`]: virtual-manipulator position IK for a given base attitude (Eqs. 46–69);
//! - [`max_kappa`]: the base attitude that maximises κ for a fixed pose (Sec. 5.3.2);
//! - [`no_qsm`]: poses without quasi-self-motion and the reachable base attitudes (Sec. 5.3.3);
//! - [`reach`]: the distances a robot reaches within its joint ranges, and the workspace check
//!   of a desired path before tracking;
//! - [`reconfigure`]: the Basis-Algorithm joint reconfiguration behind a quasi-self-motion, and
//!   the least time any reconfiguration can take under a joint-rate limit (`reconfigure::bound`);
//! - [`timelaw`]: time-optimal time laws along a geometric path under rate / acceleration / torque limits;
//! - [`angle`]: wrapping and unwrapping of angles;
//! - [`singularity`]: the singular surface `M(θ1, θ2) = 0` of a three-link robot (Sec. 4);
//! - [`path`]: desired end-effector paths `X_d(τ)` (trapezoidal profiles, waypoints);
//! - [`planner`]: resolved motion rate control with none / DLS / quasi-self-motion;
//! - [`study`]: random planning cases and their outcomes (the benchmark of the methods);
//! - [`spatial`]: 3-D free-floating chains from URDF: zero-momentum kinematics, `J_g`, κ;
//!
//! Angles are radians, lengths metres, masses kilograms, inertias kg m², everywhere in the
//! library. Conversion to degrees belongs to front ends.
//!
//! # Features
//!
//! | feature | default | what it adds |
//! |---|---|---|
//! | `parallel` | yes | rayon for the grid scans (singular surface, feasible attitudes, look-ahead screening) and the reconfiguration-time lattice; without it the same loops run sequentially, with the same results |
//! | `study` | yes | the study's seeded case generator (`study::generate_case`, `study::generate`; rand's ChaCha8) |
//! | `urdf` | yes | spatial robots from URDF text (`spatial::robot_from_urdf`; urdf-rs) |
//! | `serde` | no | `serde::Serialize` of the plan's records (the file formats are the `ffsr-io` crate's) |
//!
//! `default-features = false` leaves nalgebra as the only dependency.

// Index loops mirror the sums of the equations (Σ_i w_ij …); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod angle;
pub mod dynamics;
pub mod error;
pub mod ik;
pub mod kinematics;
pub mod max_kappa;
pub mod model;
pub mod no_qsm;
pub mod nonholonomic;
mod numeric;
mod par;
pub mod path;
pub mod planner;
mod quadrature;
pub mod reach;
pub mod reconfigure;
pub mod redundancy;
pub mod robot;
pub mod singularity;
pub mod spatial;
pub mod study;
pub mod task;
pub mod timelaw;

pub use error::Error;
pub use kinematics::{Kappa, KappaDefinition, Pose, State};
pub use model::{Base, Link, Robot};
pub use task::Task;
