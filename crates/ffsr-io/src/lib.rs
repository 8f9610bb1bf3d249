//! The file formats of `ffsr`, shared by the command line (`ffsr`) and the Python package, so
//! both read and write exactly the same things:
//!
//! - [`robot_file`]: the planar robot file (TOML) and the built-in robots; [`robot`]: reading
//!   a robot or any input file with the file rules and budgets (regular files, UTF-8, a size
//!   cap);
//! - [`spatial`]: spatial robots from URDF files, orientations and joint lists in interface
//!   units, JSON of poses and matrices;
//! - [`spatial_scenario`]: the spatial scenario file (a URDF robot) and its plan's trajectory
//!   CSV and summary JSON;
//! - [`scenario_file`]: the planar scenario file (TOML); [`scenario`]: scenario files and the
//!   built-in scenarios by name, robot files resolved beside the scenario;
//! - [`options`]: the method and integrator names and the overrides a front end sets on a
//!   scenario ([`options::PlanOverrides`]);
//! - [`args`]: values in interface units (degrees, comma-separated lists) with their ranges;
//! - [`output`]: output files and folders written atomically, JSON text, JSON of poses;
//! - [`export`], [`export_spatial`]: a robot as MJCF (MuJoCo) or URDF;
//! - [`spatial_torques`]: the joint-torque columns and summary figures of a spatial plan;
//! - [`study`]: a study's cases as scenario files and a case with its outcomes.
//!
//! The library (`ffsr`) holds no file format: this crate depends on it (with its `serde`
//! derives and its URDF reader), never the other way.

pub mod args;
pub mod export;
pub mod export_spatial;
pub mod options;
pub mod output;
pub mod robot;
pub mod robot_file;
pub mod scenario;
pub mod scenario_file;
pub mod spatial;
pub mod spatial_scenario;
pub mod spatial_torques;
pub mod study;
