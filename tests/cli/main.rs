//! The CLI's end-to-end tests, in one test binary: each module runs the `ffsr` binary on one
//! command or topic and checks its output against the library or an independent computation.
//! `common` holds what the modules share (running the binary, JSON and CSV readers, paths, the
//! short test scenario, the one full `ffsr demo` report of the binary).
//!
//! To add tests for a topic: write `tests/cli/<topic>.rs` with `use super::common::{…};` for
//! the helpers it needs (look there before writing one), and declare it below as
//! `mod <topic>;`. A self-contained `tests/cli_<topic>.rs` moves in the same way: `git mv` it
//! here, declare the module, and replace its own copies of the helpers by `common`'s. Tests stay
//! fast: use `common::short_scenario()` or a coarse step unless the assertion is about the
//! paper's numbers, and `common::demo_report()` instead of another full `ffsr demo`.
//!
//! Run one module: `cargo test --workspace --test cli plan::`.

mod common;

mod analysis;
mod browser;
mod demo;
mod docs;
mod dynamics;
mod eval;
mod export;
mod hardening;
mod hardening_urdf;
mod layout;
mod limits;
mod lookahead;
mod nlink;
mod nplan;
mod plan;
mod smooth;
mod spatial;
mod spatial_contract;
mod spatial_dynamics;
mod spatial_limits;
mod spatial_qsm;
mod spatial_sweep;
mod study;
mod study_family;
mod study_shards;
mod surface;
mod tradeoff;
mod urdf_commands;
mod user_scenario;
