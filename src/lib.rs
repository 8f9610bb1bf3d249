//! The command line of `ffsr`: the commands' flags, progress and text for people. What the
//! commands read and write (robot and scenario files, URDF, the plans' and studies' files and
//! figures, robot export) is the `ffsr-io` crate's, which the Python package shares; the
//! commands import its modules by their own paths (`ffsr_io::robot`, `ffsr_io::scenario`, …).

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
pub mod scope;
pub mod text;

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
