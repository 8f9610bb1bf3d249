//! The files of `ffsr` — what it reads and what it writes — shared by the command line
//! (`ffsr`) and the Python package, so both read and write exactly the same bytes:
//!
//! - [`robot_file`]: the planar robot file (TOML) and the built-in robots; [`robot`]: reading
//!   a robot or any input file with the file rules and budgets (regular files, UTF-8, a size
//!   cap);
//! - [`spatial`]: spatial robots from URDF files, orientations and joint lists in interface
//!   units, JSON of poses and matrices;
//! - [`spatial_scenario`]: the spatial scenario file (a URDF robot) and its plan's trajectory
//!   CSV, summary JSON and figure;
//! - [`scenario_file`]: the planar scenario file (TOML); [`scenario`]: scenario files and the
//!   built-in scenarios by name, robot files resolved beside the scenario;
//! - [`plan_files`]: a planar plan's trajectory CSV, summary JSON and figures;
//! - [`options`]: the method and integrator names and the overrides a front end sets on a
//!   scenario ([`options::PlanOverrides`]);
//! - [`base_motion`]: the joint-path CSV and the base motion's CSV rows and JSON;
//! - [`args`]: values in interface units (degrees, comma-separated lists) with their ranges;
//! - [`output`]: output files and folders written atomically, JSON text, JSON of poses;
//! - [`export`], [`export_spatial`]: a robot as MJCF (MuJoCo) or URDF;
//! - [`plot`], [`render`]: the figures (PNG and SVG) of the commands; [`report`]: the HTML
//!   pages' pieces (escaping, inline SVG, the embedded font);
//! - [`spatial_torques`]: the joint-torque columns and summary figures of a spatial plan;
//! - [`study`]: the study of random planar three-link cases: its runner, its cases as scenario
//!   files, `cases.csv`, `summary.json`, figures, `index.html` and shard manifests.
//!
//! The library (`ffsr`) holds no file format: this crate depends on it (with its `serde`
//! derives and its URDF reader), never the other way.

pub mod args;
pub mod base_motion;
pub mod export;
pub mod export_spatial;
pub mod options;
pub mod output;
pub mod plan_files;
pub mod plot;
pub mod render;
pub mod report;
pub mod robot;
pub mod robot_file;
pub mod scenario;
pub mod scenario_file;
pub mod spatial;
pub mod spatial_scenario;
pub mod spatial_torques;
pub mod study;
