//! Joint torques of a spatial plan in its files ([`ffsr::spatial::tracking_dynamics`]): the
//! `trajectory.csv` columns and the `summary.json` figures and torque-limit check.
//!
//! Columns `torque{i}_nm` (revolute) or `force{i}_n` (prismatic), one per joint after the
//! others. Summary keys as in the planar plan: `max_joint_accel_deg_s2` and
//! `max_joint_torque_nm` over the revolute joints (prismatic: `max_joint_accel_m_s2`,
//! `max_joint_force_n`; `null` without such a joint), the peaks per joint
//! `joint_torque_peaks` (N·m or N), `limit_violations` (the joints whose `|τ_i|` exceeds the
//! URDF `<limit effort>`) and `settings.limits.joint_torque` (the efforts, `null` where not
//! declared).

use anyhow::Result;
use ffsr::spatial::{JointKind, JointLimits, SpatialRobot, Tracking, TrackingDynamics};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The column labels of the joint torques.
pub fn columns(robot: &SpatialRobot) -> Vec<String> {
    robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| match j.kind {
            JointKind::Revolute => format!("torque{}_nm", i + 1),
            JointKind::Prismatic => format!("force{}_n", i + 1),
        })
        .collect()
}

/// The dynamics of the plan, `None` for a plan without motion (fewer than two records: its
/// torque cells stay empty and the summary has no dynamics figures).
pub fn plan_dynamics(
    robot: &SpatialRobot,
    plan: &Tracking,
    step: f64,
) -> Result<Option<TrackingDynamics>> {
    if plan.records.len() < 2 {
        return Ok(None);
    }
    Ok(Some(ffsr::spatial::tracking_dynamics(robot, plan, step)?))
}

/// `,τ_1,…,τ_n` of record `k` (empty cells without dynamics).
pub fn write_cells(out: &mut String, dynamics: Option<&TrackingDynamics>, k: usize, n: usize) {
    match dynamics {
        Some(d) => d.torques[k].iter().for_each(|v| {
            let _ = write!(out, ",{v:?}");
        }),
        None => out.push_str(&",".repeat(n)),
    }
}

/// Adds the torque figures and the torque-limit check to `summary` (see the module docs).
pub fn add_json(
    summary: &mut Value,
    robot: &SpatialRobot,
    plan: &Tracking,
    dynamics: Option<&TrackingDynamics>,
    limits: &[JointLimits],
) {
    let Some(map) = summary.as_object_mut() else { return };
    let kinds: Vec<JointKind> = robot.joints().iter().map(|j| j.kind).collect();
    let efforts: Vec<Option<f64>> = limits.iter().map(|l| l.effort).collect();
    if let Some(Value::Object(settings)) = map.get_mut("settings") {
        let entry = settings.entry("limits").or_insert_with(|| json!({}));
        if let Some(l) = entry.as_object_mut() {
            l.insert("joint_torque".into(), json!(efforts));
        }
    }
    let mut violations: Vec<Value> = match map.get("limit_violations") {
        Some(Value::Array(v)) => v.clone(),
        _ => Vec::new(),
    };
    if let Some(d) = dynamics {
        let peak_of = |values: &[f64], kind: JointKind, scale: f64| {
            let v: Vec<f64> = values
                .iter()
                .zip(&kinds)
                .filter(|(_, k)| **k == kind)
                .map(|(v, _)| v * scale)
                .collect();
            (!v.is_empty()).then(|| v.iter().fold(0.0, |m: f64, x| m.max(*x)))
        };
        let (acc, tau) = (d.peak_accelerations(), d.peak_torques());
        map.insert(
            "max_joint_accel_deg_s2".into(),
            json!(peak_of(&acc, JointKind::Revolute, 1f64.to_degrees())),
        );
        map.insert("max_joint_torque_nm".into(), json!(peak_of(&tau, JointKind::Revolute, 1.0)));
        map.insert("max_joint_accel_m_s2".into(), json!(peak_of(&acc, JointKind::Prismatic, 1.0)));
        map.insert("max_joint_force_n".into(), json!(peak_of(&tau, JointKind::Prismatic, 1.0)));
        map.insert("joint_torque_peaks".into(), json!(tau));
        let times: Vec<f64> = plan.records.iter().map(|r| r.t).collect();
        for v in d.torque_violations(&efforts, &times) {
            let unit = if kinds[v.joint] == JointKind::Revolute { "nm" } else { "n" };
            let name = &robot.joints()[v.joint].name;
            violations.push(json!({
                "limit": "joint_torque",
                "unit": unit,
                "bound": v.bound,
                "worst": v.worst,
                "t": v.t,
                "joint": v.joint + 1,
                "samples": v.samples,
                "text": format!(
                    "joint_torque: joint {} ({name}) reaches {:.6e} {} at t = {:.3} s, over its \
                     URDF effort limit {} ({} samples)",
                    v.joint + 1,
                    v.worst,
                    if unit == "nm" { "N·m" } else { "N" },
                    v.t,
                    v.bound,
                    v.samples
                ),
            }));
        }
    }
    map.insert("limit_violations".into(), Value::Array(violations));
}
