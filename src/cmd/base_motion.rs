//! `ffsr base-motion`: the base pose of a URDF robot along a joint path (zero momentum),
//! integrated on SO(3) × R³.
//!
//! The joint path is a CSV of samples `t,q1..qn,qd1..qdn` (s; degrees or metres for
//! prismatic joints; degrees/s or m/s), optionally with a header line and `#` comments; the
//! path between samples is their cubic Hermite interpolant.

use crate::Format;
use anyhow::{Context, Result, bail};
use clap::Args;
use ffsr_io::output::{ensure_dir, json_text, write_atomic};
use ffsr_io::robot::read_input_file_within;
use ffsr_io::spatial::{load_urdf, parse_quaternion, wxyz};
use nalgebra::UnitQuaternion;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct BaseMotionArgs {
    /// Robot file (URDF)
    #[arg(long, value_name = "FILE.urdf")]
    pub robot: String,
    /// End-effector frame (a link name) [default: the chain's last link]
    #[arg(long, value_name = "NAME")]
    pub ee_frame: Option<String>,
    /// Joint path: CSV rows t,q1..qn,qd1..qdn (s, degrees or metres, degrees/s or m/s)
    #[arg(long, value_name = "FILE.csv")]
    pub joint_path: PathBuf,
    /// Base orientation at the first sample, unit quaternion W,X,Y,Z [default: 1,0,0,0]
    #[arg(long, allow_hyphen_values = true, value_name = "W,X,Y,Z")]
    pub base_orientation: Option<String>,
    /// Largest integration step, s (steps never straddle a sample)
    #[arg(long, default_value_t = 0.005, allow_hyphen_values = true, value_name = "S")]
    pub step: f64,
    /// Output folder for base_motion.csv (the base and end-effector pose at every sample)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

use ffsr_io::base_motion::{
    MAX_JOINT_PATH_BYTES, MOTION_COLUMNS, motion_json, motion_rows, parse_joint_path,
};

pub fn run(args: &BaseMotionArgs) -> Result<()> {
    if !ffsr_io::spatial::is_urdf(Some(&args.robot)) {
        bail!("base-motion needs a URDF robot (--robot FILE.urdf), got {}", args.robot);
    }
    if !(args.step.is_finite() && args.step > 0.0) {
        bail!("--step must be a number of seconds > 0, got {}", args.step);
    }
    let robot = load_urdf(&args.robot, args.ee_frame.as_deref())?;
    let origin = args.joint_path.display().to_string();
    let text = read_input_file_within(&args.joint_path, "joint path", MAX_JOINT_PATH_BYTES)?;
    let path = parse_joint_path(&text, &robot, &origin)?;
    path.step_count(args.step).context("--step")?;
    let start = match &args.base_orientation {
        Some(t) => parse_quaternion(t, "--base-orientation")?,
        None => UnitQuaternion::identity(),
    };
    let motion = robot.integrate_base_motion(&start, &path, args.step)?;

    let mut files = Vec::new();
    if let Some(dir) = &args.out {
        ensure_dir(dir)?;
        let mut csv = MOTION_COLUMNS.join(",");
        csv.push('\n');
        for row in motion_rows(&robot, &path, &motion)? {
            let cells: Vec<String> = row.iter().map(f64::to_string).collect();
            let _ = writeln!(csv, "{}", cells.join(","));
        }
        let file = dir.join("base_motion.csv");
        write_atomic(&file, csv.as_bytes())?;
        files.push(file.display().to_string());
    }

    let last = motion.poses.last().expect("at least two samples");
    let first = &motion.poses[0];
    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = motion_json(&robot, &path, &motion, &files);
            outln!(o, "{}", json_text(&value).trim_end());
        }
        Format::Text => {
            let f = |v: &[f64]| v.iter().map(|x| format!("{x:.9}")).collect::<Vec<_>>().join(", ");
            outln!(
                o,
                "robot: {} ({} joints), {} samples over {:.6} s",
                robot.name().unwrap_or("(unnamed)"),
                robot.dof(),
                path.times().len(),
                last.time - first.time
            );
            outln!(
                o,
                "final base pose: position [{}] m, orientation (w,x,y,z) [{}]",
                f(last.position.as_slice()),
                f(&wxyz(&last.orientation))
            );
            outln!(o, "net rotation {:.9}°", motion.net_rotation.to_degrees());
            outln!(
                o,
                "error estimate: {:.3e}° rotation, {:.3e} m position",
                motion.error_rotation.to_degrees(),
                motion.error_position
            );
            outln!(
                o,
                "momentum residual: {:.3e} kg m/s linear, {:.3e} kg m²/s angular; CoM drift {:.3e} m",
                motion.momentum_residual_linear,
                motion.momentum_residual_angular,
                motion.com_drift
            );
            for file in &files {
                outln!(o, "wrote {file}");
            }
        }
    }
    ffsr_io::output::emit(&o)
}
