//! The front-end library of `ffsr`: the CLI's commands and figures, shared by the `ffsr` binary
//! and the Python package (`python/`). The file formats (robot and scenario files, URDF,
//! output files, robot export) are the `ffsr-io` crate's, re-exported here under the
//! modules' names in the CLI.

/// `outln!(buf, …)`: a line of a command's stdout text into `buf` (a `String`); the text is
/// written by `output::emit`, which reports a failed write instead of panicking like
/// `println!`.
macro_rules! outln {
    ($o:expr, $($t:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($o, $($t)*);
    }};
}

pub mod cmd;
mod counts;
pub mod plot;
pub mod render;
pub mod report;
pub mod scope;
pub mod text;

pub use ffsr_io::robot as robot_file;
pub use ffsr_io::spatial as spatial_io;
pub use ffsr_io::{args, export, export_spatial, output, scenario, spatial_torques};

use clap::ValueEnum;

/// `--robot FILE`, shared by every command that works on a robot.
#[derive(Debug, Clone, clap::Args)]
pub struct RobotArg {
    /// Robot file (TOML; `eval` also takes a URDF file, FILE.urdf) or a built-in preset name
    /// [default: paper]
    #[arg(long, value_name = "FILE")]
    pub robot: Option<String>,
}

/// Output format of commands that print results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// For people
    Text,
    /// One JSON object on stdout
    Json,
}
