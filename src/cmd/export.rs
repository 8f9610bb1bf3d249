//! `ffsr export`: the robot as a MuJoCo (MJCF) or URDF model ([`ffsr_io::export`]; a URDF robot:
//! [`ffsr_io::export_spatial`]).

use crate::RobotArg;
use anyhow::{Result, bail};
use clap::Args;
use ffsr_io::export::{ExportFormat, export};
use ffsr_io::output::write_atomic;
use ffsr_io::robot::load_robot;
use ffsr_io::spatial::is_urdf;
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
            ffsr_io::spatial::load_urdf_with_limits(path, args.ee_frame.as_deref())?;
        ffsr_io::export_spatial::export(&robot, &limits, args.format)?
    } else {
        if args.ee_frame.is_some() {
            bail!("--ee-frame is for URDF robots (--robot FILE.urdf)");
        }
        export(&load_robot(path)?, args.format)?
    };
    if args.out.as_os_str() == "-" {
        return ffsr_io::output::emit(&text);
    }
    write_atomic(&args.out, text.as_bytes())
}
