//! The library's integration tests, in one test binary (one link, one run): each module checks
//! one part of the public API against an independent computation; `common` holds the checks
//! they share.
//!
//! To add tests: put them in a new module file `tests/lib/<topic>.rs` (`use crate::common;` for
//! the shared checks) and declare it below. A module that needs the `serde` feature (the robot
//! and scenario files) goes behind `#[cfg(feature = "serde")]`, one that loads URDF files behind
//! `#[cfg(feature = "urdf")]`.
//!
//! Run one module: `cargo test --workspace --test lib limits::`.

mod common;

mod dynamics;
// The recorded plans are compared through serde_json (records serialize with `serde`).
#[cfg(feature = "serde")]
mod engine_regression;
mod excursion;
mod limits;
mod lookahead;
mod plan_dynamics;
mod planar_n_links;
mod properties;
mod reference;
mod servicer;
mod smooth;
#[cfg(feature = "urdf")]
mod spatial_clock;
#[cfg(feature = "urdf")]
mod spatial_qsm;
mod targets;
