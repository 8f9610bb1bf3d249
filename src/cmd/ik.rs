//! `ffsr ik`: virtual-manipulator position IK of a pose at a given base attitude, both elbow
//! branches (paper Eqs. 46–69).
//!
//! An unreachable pose is an answer, not an error: the command prints no solutions and the
//! reason, and exits with 0. Bad input exits with 2.

use crate::{Format, RobotArg};
use anyhow::Result;
use clap::Args;
use ffsr::Error;
use ffsr::ik::{Branch, position_ik};
use ffsr_io::args::{angle_deg, parse_pose};
use serde_json::json;

#[derive(Debug, Args)]
pub struct IkArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// End-effector pose: attitude (degrees), x, y (m)
    #[arg(long, allow_hyphen_values = true, value_name = "DEG,X,Y")]
    pub pose: String,
    /// Base attitude φ0, degrees
    #[arg(long, allow_hyphen_values = true, value_name = "DEG")]
    pub base_attitude: f64,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &IkArgs) -> Result<()> {
    let robot = crate::scope::planar_robot(
        "ik",
        args.robot.robot.as_deref(),
        "`ffsr eval --robot FILE.urdf` for the pose of joint angles, `ffsr plan --scenario FILE` to track a pose path",
    )?;
    robot.require_three_links()?;
    let pose = parse_pose(&args.pose)?;
    let phi0 = angle_deg(args.base_attitude, "--base-attitude")?.to_radians();

    let mut solutions = Vec::new();
    let mut reason = None;
    for branch in Branch::BOTH {
        match position_ik(&robot, &pose, phi0, branch) {
            Ok(state) => {
                let kappa = robot.kappa(&state)?;
                solutions.push((branch, state, kappa));
            }
            // Both branches share the reach condition, so one reason serves both.
            Err(Error::Unreachable { reason: r }) => reason = Some(r),
            Err(e) => return Err(e.into()),
        }
    }

    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "pose": ffsr_io::output::pose_json(&pose),
                "base_attitude_deg": args.base_attitude,
                "reachable": !solutions.is_empty(),
                "solutions": solutions.iter().map(|(b, s, k)| json!({
                    "branch": b.sign(),
                    "joints_deg": ffsr_io::output::degrees(&s.joints),
                    "kappa": k,
                })).collect::<Vec<_>>(),
                "reason": reason,
            });
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(
                o,
                "pose: attitude {:.6}°, x {:.6} m, y {:.6} m; base attitude {:.6}°",
                pose.attitude.to_degrees(),
                pose.x,
                pose.y,
                args.base_attitude
            );
            if let Some(r) = &reason {
                outln!(o, "no solution: {r}");
            }
            for (b, s, k) in &solutions {
                outln!(
                    o,
                    "branch {:+}: joints [{}]°, κ = {k:.9}",
                    b.sign(),
                    s.joints
                        .iter()
                        .map(|v| format!("{:.6}", v.to_degrees()))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }
    ffsr_io::output::emit(&o)
}
