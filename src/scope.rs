//! The robots a command is for. The analyses of the paper (singular surface, no-QSM region,
//! max-κ attitude, virtual-manipulator IK, feasible start attitudes, reconfiguration trade-off,
//! the demo) are closed forms of the planar three-link robot; given a URDF robot they refuse
//! with their scope and the command that answers it, before any file is parsed as TOML.

use anyhow::{Result, bail};
use ffsr::Robot;
use ffsr::planner::Scenario;
use ffsr_io::robot::load_robot;
use ffsr_io::scenario::load_scenario;
use ffsr_io::spatial::is_urdf;
use ffsr_io::spatial_scenario::is_spatial_scenario;

/// The planar robot of `--robot ARG` for `ffsr COMMAND`, or the refusal of a URDF robot:
/// `instead` names the command that answers the question for a URDF robot.
pub fn planar_robot(command: &str, arg: Option<&str>, instead: &str) -> Result<Robot> {
    if let Some(path) = arg
        && is_urdf(arg)
    {
        bail!(
            "ffsr {command} is for planar three-link robots, and {path} is a URDF robot: \
             use {instead}"
        );
    }
    load_robot(arg)
}

/// The planar scenario of `--scenario ARG` for `ffsr COMMAND`, or the refusal of a scenario
/// whose robot is a URDF file (see [`planar_robot`]).
pub fn planar_scenario(command: &str, arg: Option<&str>, instead: &str) -> Result<Scenario> {
    if let Some(path) = arg
        && is_spatial_scenario(arg)
    {
        bail!(
            "ffsr {command} is for planar three-link robots, and {path} has a URDF robot: \
             use {instead}"
        );
    }
    load_scenario(arg)
}
