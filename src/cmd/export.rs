//! `ffsr export`: the robot as a MuJoCo (MJCF) or URDF model ([`crate::export`]; a URDF robot:
//! [`crate::export_spatial`]).

use crate::RobotArg;
use crate::export::{ExportFormat, export};
use crate::output::write_atomic;
use crate::robot_file::load_robot;
use crate::spatial_io::is_urdf;
use anyhow::{Result, bail};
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
    /// URDF robots: the end-effector link (MJCF site `end_effector`) [default: the chain's
    /// last link]
    #[arg(long, value_name = "LINK")]
    pub ee_frame: Option<String>,
}

pub fn run(args: &ExportArgs) -> Result<()> {
    let path = args.robot.robot.as_deref();
    let text = if is_urdf(path) {
        let path = path.expect("a URDF path");
        let (robot, limits) =
            crate::spatial_io::load_urdf_with_limits(path, args.ee_frame.as_deref())?;
        crate::export_spatial::export(&robot, &limits, args.format)?
    } else {
        if args.ee_frame.is_some() {
            bail!("--ee-frame is for URDF robots (--robot FILE.urdf)");
        }
        export(&load_robot(path)?, args.format)?
    };
    if args.out.as_os_str() == "-" {
        return crate::output::emit(&text);
    }
    write_atomic(&args.out, text.as_bytes())
}
