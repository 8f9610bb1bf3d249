//! The front-end library of `ffsr`: the CLI's commands and the file formats (robot and scenario
//! TOML, trajectory CSV, summary JSON, figures), shared by the `ffsr` binary and the Python
//! package (`python/`), so both read and write exactly the same things.

/// `outln!(buf, …)`: a line of a command's stdout text into `buf` (a `String`); the text is
/// written by `output::emit`, which reports a failed write instead of panicking like
/// `println!`.
macro_rules! outln {
    ($o:expr, $($t:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($o, $($t)*);
    }};
}

pub mod args;
pub mod cmd;
mod counts;
pub mod export;
pub mod export_spatial;
pub mod output;
pub mod plot;
pub mod render;
pub mod report;
pub mod robot_file;
pub mod scenario;
pub mod spatial_io;
pub mod spatial_torques;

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
