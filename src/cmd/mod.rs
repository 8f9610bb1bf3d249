//! One module per subcommand.

pub mod base_motion;
pub mod best_attitude;
pub mod demo;
pub mod eval;
pub mod export;
pub mod feasible_attitudes;
pub mod ik;
pub mod no_qsm_region;
pub mod plan;
pub mod plan_spatial;
pub mod study;
pub mod surface;
pub mod tradeoff;
