//! `ffsr plan` with a URDF robot: 6-D end-effector path tracking (`none`, `dls`). The scenario
//! file and the plan's CSV and JSON are the file-format crate's
//! ([`ffsr_io::spatial_scenario`]); this module runs the plan and writes its files and figures.

use crate::Format;
use anyhow::{Context, Result};
use ffsr::spatial::Tracking;
use ffsr_io::options::PlanOverrides;
use ffsr_io::output::{OutputSet, json_text};
use ffsr_io::spatial_scenario::{
    SpatialScenario, apply_overrides, parse_spatial_scenario, write_outputs,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `ffsr plan --scenario FILE` for a scenario whose robot is a URDF file.
/// `arg` is the scenario file, `over` the flags that override it, `out` the output folder.
pub fn run(arg: &str, over: &PlanOverrides, out: &Path, format: Format) -> Result<()> {
    let text = ffsr_io::robot::read_input_file(Path::new(arg), "scenario file")?;
    let mut s = parse_spatial_scenario(
        &text,
        Path::new(arg).parent().unwrap_or(Path::new(".")),
        over.method,
    )
    .with_context(|| format!("invalid scenario file {arg}"))?;
    apply_overrides(&mut s, over)?;
    // Checked before the work; the folder is swapped in only once every file is written.
    let set = OutputSet::new(out, "--out")?;
    let plan = s.robot.track(&s.tracking)?;
    let summary = write_outputs(set.path(), arg, &s, &plan)?;
    set.commit()?;
    let text = match format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(arg, &s, &plan, &summary, out),
    };
    ffsr_io::output::emit(&text)
}

fn text_summary(
    label: &str,
    s: &SpatialScenario,
    plan: &Tracking,
    summary: &serde_json::Value,
    dir: &Path,
) -> String {
    let mut out = String::new();
    let t = &s.tracking;
    let _ = writeln!(
        out,
        "scenario {label}: {} ({} joints), method {}, rk4 at {} s, feedback gain {} 1/s",
        s.robot.name().unwrap_or("(unnamed)"),
        s.robot.dof(),
        t.method.name(),
        t.step,
        t.feedback_gain
    );
    match (&plan.stop, plan.stop_class()) {
        (Some(stop), Some(class)) => {
            let _ = writeln!(out, "stopped ({class}): {stop}");
        }
        _ => {
            let _ = writeln!(out, "completed the {:.3} s path", t.path.duration());
        }
    }
    let _ = writeln!(
        out,
        "min κ {:.6e}; max tracking error {:.3e} m, {:.3e}°",
        plan.min_kappa(),
        plan.max_error_position(),
        plan.max_error_orientation().to_degrees()
    );
    // The summary's list: the plan's own checks and the URDF efforts against the torques of
    // the recorded motion (which the file-format crate computes with the files).
    let texts: Vec<String> = summary["limit_violations"]
        .as_array()
        .map(|v| v.iter().filter_map(|v| v["text"].as_str().map(str::to_string)).collect())
        .unwrap_or_default();
    crate::text::violation_lines(&mut out, &texts);
    let torque = summary["limit_violations"]
        .as_array()
        .is_some_and(|v| v.iter().any(|v| v["limit"] == "joint_torque"));
    if torque && t.declared.joint_accel.is_none() {
        let _ = writeln!(
            out,
            "  (the joint rates step at the hand-overs, impulsive torques: with \
             [limits] joint_accel_deg_s2 the plan is C¹ and keeps the URDF efforts)"
        );
    }
    let _ = writeln!(out, "wrote {}", PathBuf::from(dir).join("trajectory.csv").display());
    out
}
