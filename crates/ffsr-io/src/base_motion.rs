//! The files of a base motion (`ffsr base-motion`, `SpatialRobot.base_motion` in Python): the
//! joint-path CSV read in interface units, and the base and end-effector poses along it as CSV
//! rows and JSON.
//!
//! The joint path is a CSV of samples `t,q1..qn,qd1..qdn` (s; degrees or metres for
//! prismatic joints; degrees/s or m/s), optionally with a header line and `#` comments; the
//! path between samples is their cubic Hermite interpolant.

use crate::spatial::{frame_json, joint_names, joint_scales, wxyz};
use anyhow::{Context, Result, bail};
use ffsr::spatial::base_motion::MAX_JOINT_PATH_SAMPLES;
use ffsr::spatial::{BaseMotion, HermiteJointPath, SpatialRobot};
use serde_json::{Value, json};

/// Largest joint-path CSV read, bytes (16 MiB: [`MAX_JOINT_PATH_SAMPLES`] rows of a 12-joint
/// arm at 6 significant digits are about 13 MB).
pub const MAX_JOINT_PATH_BYTES: u64 = 16 << 20;

/// Largest accepted sample time, |t| ≤ 1e9 s (about 30 years; the number of integration steps
/// is bounded separately, [`ffsr::spatial::base_motion::MAX_BASE_MOTION_STEPS`]).
pub const MAX_SAMPLE_TIME_S: f64 = 1e9;

/// Columns of base_motion.csv: time (s), base and end-effector position (m) and orientation
/// (unit quaternion w, x, y, z; base to world) at every sample.
pub const MOTION_COLUMNS: [&str; 15] = [
    "t", "base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz", "ee_x", "ee_y",
    "ee_z", "ee_qw", "ee_qx", "ee_qy", "ee_qz",
];

/// One row of [`MOTION_COLUMNS`] per sample of the integrated motion.
pub fn motion_rows(
    robot: &SpatialRobot,
    path: &HermiteJointPath,
    motion: &BaseMotion,
) -> Result<Vec<[f64; 15]>> {
    let mut out = Vec::with_capacity(motion.poses.len());
    for (k, pose) in motion.poses.iter().enumerate() {
        // The end effector from the integrated base pose: base frame ∘ chain at q(t_k).
        let chain = robot.kinematics(&pose.orientation, path.sample_joints(k))?;
        let ee_in_base = chain.base_pose.inverse() * chain.ee_pose;
        let base = nalgebra::Isometry3::from_parts(pose.position.into(), pose.orientation);
        let ee = base * ee_in_base;
        let (b, e) = (wxyz(&pose.orientation), wxyz(&ee.rotation));
        let (p, x) = (pose.position, ee.translation.vector);
        out.push([
            pose.time, p.x, p.y, p.z, b[0], b[1], b[2], b[3], x.x, x.y, x.z, e[0], e[1], e[2], e[3],
        ]);
    }
    Ok(out)
}

/// The JSON summary of `ffsr base-motion`: start and final base pose, net rotation, the
/// integrator's error estimate, momentum residuals and CoM drift; `files` written.
pub fn motion_json(
    robot: &SpatialRobot,
    path: &HermiteJointPath,
    motion: &BaseMotion,
    files: &[String],
) -> Value {
    let last = motion.poses.last().expect("at least two samples");
    let final_pose = nalgebra::Isometry3::from_parts(last.position.into(), last.orientation);
    let first = &motion.poses[0];
    let start_pose = nalgebra::Isometry3::from_parts(first.position.into(), first.orientation);
    json!({
        "robot": robot.name(),
        "ee_frame": robot.ee_name(),
        "samples": path.times().len(),
        "duration_s": last.time - first.time,
        "start_base_pose": frame_json(&start_pose),
        "final_base_pose": frame_json(&final_pose),
        "net_rotation_deg": motion.net_rotation.to_degrees(),
        "error_estimate": {
            "rotation_deg": motion.error_rotation.to_degrees(),
            "position_m": motion.error_position,
        },
        "momentum_residual": {
            "linear_kg_m_s": motion.momentum_residual_linear,
            "angular_kg_m2_s": motion.momentum_residual_angular,
        },
        "com_drift_m": motion.com_drift,
        "files": files,
    })
}

/// Parses the joint-path CSV (interface units) into a path in SI units.
///
/// The first line that is not blank or a `#` comment is a header if none of its fields is a
/// number (`t,q1,…`). Any other line is data, with the columns `t,q1..qn,qd1..qdn`:
/// every field a finite number, time within ±[`MAX_SAMPLE_TIME_S`], joint values and rates
/// within ±1e6 (degrees, degrees/s or m, m/s: the command line's ranges). At most
/// [`MAX_JOINT_PATH_SAMPLES`] samples.
pub fn parse_joint_path(
    text: &str,
    robot: &SpatialRobot,
    origin: &str,
) -> Result<HermiteJointPath> {
    let n = robot.dof();
    let columns = 1 + 2 * n;
    let (mut times, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
    let mut first = true;
    for (lineno, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = format!("{origin} line {}", lineno + 1);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let header = first && parsed.iter().all(Option::is_none);
        first = false;
        if header {
            continue;
        }
        if fields.len() != columns {
            bail!(
                "{at}: expected {columns} columns t,q1..q{n},qd1..qd{n} for the joints {}, got {}",
                joint_names(robot),
                fields.len(),
            );
        }
        if times.len() == MAX_JOINT_PATH_SAMPLES {
            bail!("{at}: more than {MAX_JOINT_PATH_SAMPLES} samples (the work budget)");
        }
        let mut row = Vec::with_capacity(columns);
        for (k, (f, v)) in fields.iter().zip(&parsed).enumerate() {
            let (limit, what) = if k == 0 {
                (MAX_SAMPLE_TIME_S, "s")
            } else {
                (crate::args::MAX_ANGLE_DEG, "(degrees, degrees/s, m or m/s)")
            };
            match v {
                Some(x) if x.is_finite() && x.abs() <= limit => row.push(*x),
                Some(x) if x.is_finite() => {
                    bail!("{at}: column {} is {f}; it must be within ±{limit:e} {what}", k + 1)
                }
                _ => bail!("{at}: column {} '{f}' is not a finite number", k + 1),
            }
        }
        times.push(row[0]);
        q.push(row[1..=n].to_vec());
        qd.push(row[1 + n..].to_vec());
    }
    joint_path(robot, times, q, qd, origin)
}

/// A joint path from samples in interface units (degrees or metres; degrees/s or m/s; one
/// row of n values per time), validated by [`HermiteJointPath::new`]; `origin` names it in
/// messages.
pub fn joint_path(
    robot: &SpatialRobot,
    times: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    origin: &str,
) -> Result<HermiteJointPath> {
    let scales = joint_scales(robot);
    let si = |rows: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        rows.into_iter().map(|r| r.iter().zip(&scales).map(|(v, s)| v * s).collect()).collect()
    };
    HermiteJointPath::new(times, si(q), si(qd)).with_context(|| format!("joint path {origin}"))
}
