//! `ffsr export`: the robot as a MuJoCo (MJCF) or URDF model ([`crate::export`]).

use crate::RobotArg;
use crate::export::{ExportFormat, export};
use crate::output::write_atomic;
use crate::robot_file::load_robot;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Model format
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// Output file (`-` for stdout)
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

pub fn run(args: &ExportArgs) -> Result<()> {
    let robot = load_robot(args.robot.robot.as_deref())?;
    let text = export(&robot, args.format)?;
    if args.out.as_os_str() == "-" {
        return crate::output::emit(&text);
    }
    write_atomic(&args.out, text.as_bytes())
}
