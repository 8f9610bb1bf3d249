//! Command-line side of the spatial (URDF) robots: reading the file, parsing orientations and
//! joint lists in interface units, and JSON of poses and matrices.
//!
//! Interface units: revolute joints in degrees (rates degrees/s), prismatic joints in metres
//! (m/s); quaternions `W,X,Y,Z`, base to world.

use crate::args::parse_list;
use crate::robot::read_input_file_within;
use anyhow::{Context, Result, bail};
use ffsr::spatial::urdf::MAX_URDF_BYTES;
use ffsr::spatial::{JointKind, SpatialRobot, robot_from_urdf};
use nalgebra::{Isometry3, Matrix6xX, Quaternion, UnitQuaternion, Vector3};
use serde_json::{Value, json};
use std::path::Path;

/// Whether a `--robot` argument names a URDF file (by its extension).
pub use crate::robot::is_urdf;

/// Reads and parses a URDF robot; `ee_frame` names the end-effector link. The file rules of
/// every input ([`read_input_file_within`]) with the URDF budget
/// ([`MAX_URDF_BYTES`](ffsr::spatial::urdf::MAX_URDF_BYTES)); errors name the file.
pub fn load_urdf(path: &str, ee_frame: Option<&str>) -> Result<SpatialRobot> {
    let text = read_input_file_within(Path::new(path), "robot file", MAX_URDF_BYTES as u64)?;
    robot_from_urdf(&text, ee_frame).with_context(|| format!("invalid robot file {path}"))
}

/// [`load_urdf`] and the `<limit>` of each moving joint.
pub fn load_urdf_with_limits(
    path: &str,
    ee_frame: Option<&str>,
) -> Result<(SpatialRobot, Vec<ffsr::spatial::JointLimits>)> {
    let text = read_input_file_within(Path::new(path), "robot file", MAX_URDF_BYTES as u64)?;
    let robot =
        robot_from_urdf(&text, ee_frame).with_context(|| format!("invalid robot file {path}"))?;
    let limits = ffsr::spatial::urdf_joint_limits(&text, &robot)
        .with_context(|| format!("invalid robot file {path}"))?;
    Ok((robot, limits))
}

/// `W,X,Y,Z` → unit quaternion. The norm must be 1 to 1e-6 (printed values round); it is
/// then normalised. Anything else is an error, not a silent normalisation.
pub fn parse_quaternion(text: &str, what: &str) -> Result<UnitQuaternion<f64>> {
    let v = parse_list(text, 4, what)?;
    unit_quaternion_wxyz([v[0], v[1], v[2], v[3]], what)
}

/// `[w, x, y, z]` → unit quaternion, with the rules of [`parse_quaternion`] (finite, norm 1
/// to 1e-6, then normalised).
pub fn unit_quaternion_wxyz(v: [f64; 4], what: &str) -> Result<UnitQuaternion<f64>> {
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        bail!("{what}: '{x}' is not a finite number");
    }
    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-6 {
        bail!("{what} must be a unit quaternion W,X,Y,Z (norm 1), got norm {norm}");
    }
    Ok(UnitQuaternion::from_quaternion(q))
}

/// Factor from interface units to SI per joint: π/180 for revolute, 1 for prismatic.
pub fn joint_scales(robot: &SpatialRobot) -> Vec<f64> {
    robot
        .joints()
        .iter()
        .map(|j| if j.kind == JointKind::Revolute { 1f64.to_radians() } else { 1.0 })
        .collect()
}

/// Joint coordinates in interface units (degrees / metres) → `(SI, as given)`; default zeros.
/// Angles within ±[`MAX_ANGLE_DEG`](crate::args::MAX_ANGLE_DEG), prismatic coordinates within
/// ±[`MAX_POSITION_M`](crate::args::MAX_POSITION_M), as on the planar command line.
pub fn parse_joints(
    robot: &SpatialRobot,
    text: Option<&str>,
    what: &str,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let Some(text) = text else { return Ok((vec![0.0; robot.dof()], vec![0.0; robot.dof()])) };
    let v = parse_list(text, robot.dof(), what)
        .with_context(|| format!("{what}: this robot's joints are {}", joint_names(robot)))?;
    for (j, x) in robot.joints().iter().zip(&v) {
        let what = format!("{what}: joint '{}'", j.name);
        match j.kind {
            JointKind::Revolute => crate::args::angle_deg(*x, &what)?,
            JointKind::Prismatic => {
                crate::args::within(*x, crate::args::MAX_POSITION_M, "m", &what)?
            }
        };
    }
    Ok((v.iter().zip(joint_scales(robot)).map(|(a, s)| a * s).collect(), v))
}

/// `name (unit), …` of the joints, for messages.
pub fn joint_names(robot: &SpatialRobot) -> String {
    robot
        .joints()
        .iter()
        .map(|j| {
            format!("{} ({})", j.name, if j.kind == JointKind::Revolute { "deg" } else { "m" })
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A quaternion as `[w, x, y, z]` with `w ≥ 0` (q and −q are one rotation; one is printed).
pub fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.quaternion();
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.w, s * c.i, s * c.j, s * c.k]
}

pub fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// `{position, orientation_wxyz}` of a frame.
pub fn frame_json(f: &Isometry3<f64>) -> Value {
    json!({ "position": vec3(&f.translation.vector), "orientation_wxyz": wxyz(&f.rotation) })
}

/// Rows of a 6×n matrix.
pub fn rows(m: &Matrix6xX<f64>) -> Vec<Vec<f64>> {
    (0..6).map(|r| m.row(r).iter().copied().collect()).collect()
}
