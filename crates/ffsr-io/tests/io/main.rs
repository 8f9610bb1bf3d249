//! The file-format crate's integration tests, in one test binary: the example scenario files
//! read from Rust (`scenario_file`) and the planar robots of other lengths than three planned
//! from them (`nplan`).
//!
//! Run one module: `cargo test --workspace --test io nplan::`.

mod nplan;
mod path_forms;
mod scenario_file;
