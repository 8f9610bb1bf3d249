//! The files of a planar plan, as `ffsr plan` writes them and the Python package reads and
//! writes them: the trajectory CSV, the summary JSON (with the plan's dynamics and declared
//! limits) and the figures like the paper's Figs. 7–9 ([`crate::render::plan`]).

use crate::output::violation_json;
use crate::output::{ensure_dir, json_text, write_atomic};
use anyhow::Result;
use ffsr::planner::{
    DlsOptions, Excursion, LookaheadOptions, Method, NoneOptions, Plan, QsmOptions, Scenario,
    TimeScaling, TimescaleOptions,
};
use serde_json::{Value, json};
use std::path::Path;

/// The singular surface drawn under a plan's joint trajectory
/// ([`crate::render::plan::joint_space_figure`]), at the default resolution; `None` if it
/// cannot be computed (e.g. for a robot without three links: the figure then shows the
/// trajectory alone).
pub fn plan_surface(robot: &ffsr::Robot) -> Option<ffsr::singularity::Surface> {
    let opts = ffsr::singularity::SurfaceOptions::default();
    ffsr::singularity::singular_surface(robot, &opts, None).ok()
}

/// Names of the files [`write_outputs`] writes (figures as PNG and SVG).
pub fn output_files(plan: &Plan) -> Vec<String> {
    let mut files = vec!["trajectory.csv".to_string(), "summary.json".to_string()];
    for stem in crate::render::plan::figure_stems(plan) {
        files.push(format!("{stem}.png"));
        files.push(format!("{stem}.svg"));
    }
    files
}

/// Writes `dir/trajectory.csv`, `dir/summary.json` and the figures into a folder (an
/// [`crate::output::OutputSet`]'s); returns the summary. Computes what the files need (the
/// plan's dynamics, the singular surface of the robot), renders the figures and writes them
/// ([`write_computed`]).
pub fn write_outputs(dir: &Path, label: &str, scenario: &Scenario, plan: &Plan) -> Result<Value> {
    let dynamics = plan_torques(scenario, plan)?;
    let surface = plan_surface(&scenario.robot);
    let figures = crate::render::plan::render(plan, surface.as_ref())?;
    write_computed(dir, label, scenario, plan, dynamics.as_ref(), &figures)
}

/// Writes the files of [`write_outputs`] from what was computed and rendered: the trajectory
/// CSV with the torques of `dynamics` ([`plan_torques`]), the `figures`
/// ([`crate::render::plan::render`]) and the summary; returns the summary.
pub fn write_computed(
    dir: &Path,
    label: &str,
    scenario: &Scenario,
    plan: &Plan,
    dynamics: Option<&ffsr::planner::PlanDynamics>,
    figures: &[crate::render::Rendered],
) -> Result<Value> {
    ensure_dir(dir)?;
    crate::output::write_atomic_with(&dir.join("trajectory.csv"), |w| {
        write_trajectory_csv(plan, dynamics.map(|d| d.torques.as_slice()), w)
    })?;
    crate::render::write_all(figures, dir)?;
    let summary = full_summary_json(label, scenario, plan, dynamics);
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
}

/// The free-floating inverse dynamics of a plan (torque columns and summary figures), or
/// `None` for a plan that stopped at its first record (it has no motion to take torques from)
/// and for a robot without three links (the plan's dynamics are the three-link ones): its
/// torque cells are then left empty and the summary has no dynamics figures
/// (`torques_skipped` says why).
pub fn plan_torques(
    scenario: &Scenario,
    plan: &Plan,
) -> Result<Option<ffsr::planner::PlanDynamics>> {
    if plan.records.len() >= 2 && scenario.robot.dof() == 3 {
        Ok(Some(ffsr::planner::plan_dynamics(&scenario.robot, plan)?))
    } else {
        Ok(None)
    }
}

/// summary.json as [`write_outputs`] writes it: [`summary_json`] plus, when the plan has
/// dynamics ([`plan_torques`]), [`add_dynamics_json`].
pub fn full_summary_json(
    label: &str,
    scenario: &Scenario,
    plan: &Plan,
    dynamics: Option<&ffsr::planner::PlanDynamics>,
) -> Value {
    let mut summary = summary_json(label, scenario, plan);
    if let Some(dynamics) = dynamics {
        add_dynamics_json(&mut summary, dynamics);
    } else if scenario.robot.dof() != 3 {
        summary["torques_skipped"] = json!(format!(
            "the plan's joint torques are computed for three-link robots; this robot has {} links",
            scenario.robot.dof()
        ));
    }
    add_limits_json(&mut summary, scenario, plan, dynamics);
    summary
}

/// The CSV header of a robot of `n` joints: time, phase, base attitude, the `n` joint angles
/// and rates, pose, desired pose, κ, base rate, errors, the three damping factors and the `n`
/// torques.
pub fn csv_header(n: usize) -> String {
    let mut cols: Vec<String> = vec!["t".into(), "tau".into(), "phase".into()];
    cols.push("base_attitude_deg".into());
    cols.extend((1..=n).map(|i| format!("theta{i}_deg")));
    cols.extend((1..=n).map(|i| format!("rate{i}_deg_s")));
    for c in [
        "pose_attitude_deg",
        "pose_x",
        "pose_y",
        "desired_attitude_deg",
        "desired_x",
        "desired_y",
        "kappa",
        "base_rate_deg_s",
        "error_attitude_deg",
        "error_x",
        "error_y",
    ] {
        cols.push(c.into());
    }
    // (The damping factors are per task row φ_e, x, y: three columns for any n.)
    cols.extend((1..=3).map(|i| format!("damping{i}")));
    cols.extend((1..=n).map(|i| format!("torque{i}_nm")));
    cols.join(",")
}

/// The trajectory CSV, one row per record, streamed to a writer (a long plan's CSV is never
/// held in memory); floats in Rust's shortest round-trip form (full precision).
/// `torques`: the joint torques of each record, N·m ([`ffsr::planner::plan_dynamics`]);
/// `None` leaves the torque cells empty.
pub fn write_trajectory_csv(
    plan: &Plan,
    torques: Option<&[[f64; 3]]>,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let n = plan.records.first().map_or(3, |r| r.joints.len());
    writeln!(out, "{}", csv_header(n))?;
    let mut numbers = Vec::new();
    for (i, r) in plan.records.iter().enumerate() {
        record_numbers(r, &mut numbers);
        // Columns t, tau, then the text column phase, then the rest.
        write!(out, "{:?},{:?},{}", numbers[0], numbers[1], r.phase.name())?;
        for v in &numbers[2..] {
            write!(out, ",{v:?}")?;
        }
        match torques {
            Some(t) => {
                for v in &t[i] {
                    write!(out, ",{v:?}")?;
                }
            }
            None => write!(out, "{}", ",".repeat(n))?,
        }
        writeln!(out)?;
    }
    Ok(())
}

/// The numeric cells of one trajectory row in the order of [`csv_header`], without the text
/// column `phase` (the third) and the torque columns (the last n, from the plan's dynamics):
/// `t`, `tau`, base attitude, … (angles in degrees). Replaces the contents of `out`.
pub fn record_numbers(r: &ffsr::planner::Record, out: &mut Vec<f64>) {
    let d = f64::to_degrees;
    out.clear();
    out.extend([r.t, r.tau, d(r.base_attitude)]);
    out.extend(r.joints.iter().map(|v| d(*v)));
    out.extend(r.rates.iter().map(|v| d(*v)));
    out.extend([d(r.pose.attitude), r.pose.x, r.pose.y]);
    out.extend([d(r.desired.attitude), r.desired.x, r.desired.y]);
    out.extend([r.kappa, d(r.base_rate), d(r.error[0]), r.error[1], r.error[2]]);
    out.extend(r.damping);
}

/// The method's parameters, in the units of the scenario file.
pub fn method_settings(m: &Method) -> Value {
    match m {
        Method::None(NoneOptions { kappa_floor, blowup_rate }) => json!({
            "name": "none",
            "kappa_floor": kappa_floor,
            "blowup_rate_deg_s": blowup_rate.to_degrees(),
        }),
        Method::Dls(DlsOptions { threshold, max_damping }) => json!({
            "name": "dls",
            "threshold": threshold,
            "max_damping": max_damping,
        }),
        Method::Qsm(QsmOptions {
            threshold,
            grid_step,
            harmonics,
            max_reconfigurations,
            rate_trigger,
            time_scaling,
            target,
            margin,
        }) => json!({
            "name": "qsm",
            "threshold": threshold,
            "grid_step_deg": grid_step.to_degrees(),
            "harmonics": harmonics.unwrap_or(ffsr::reconfigure::ReconfigOptions::default().harmonics),
            "max_reconfigurations": max_reconfigurations,
            "rate_trigger": rate_trigger,
            "time_scaling": time_scaling_name(*time_scaling),
            "target": target.name(),
            "margin": margin,
        }),
        Method::Lookahead(LookaheadOptions {
            threshold,
            margin,
            screen_step,
            screen_dt,
            harmonics,
            max_reconfigurations,
            time_scaling,
        }) => json!({
            "name": "lookahead",
            "threshold": threshold,
            "margin": margin,
            "screen_step_deg": screen_step.to_degrees(),
            "screen_dt": screen_dt,
            "harmonics": harmonics.unwrap_or(ffsr::reconfigure::ReconfigOptions::default().harmonics),
            "max_reconfigurations": max_reconfigurations,
            "time_scaling": time_scaling_name(*time_scaling),
        }),
        Method::Timescale(TimescaleOptions { kappa_floor }) => json!({
            "name": "timescale",
            "kappa_floor": kappa_floor,
        }),
        Method::FixedBase => json!({ "name": "fixedbase" }),
        Method::Nullspace(o) => json!({
            "name": "nullspace",
            "gain": o.gain,
            "threshold": o.threshold,
            "always": o.always,
        }),
    }
}

fn time_scaling_name(t: TimeScaling) -> &'static str {
    match t {
        TimeScaling::Uniform => "uniform",
        TimeScaling::RateOptimal => "rate_optimal",
    }
}

fn error_json(e: [f64; 3]) -> Value {
    json!({ "attitude_deg": e[0].to_degrees(), "x": e[1], "y": e[2] })
}

/// The plan's summary (`method`, `completed`, `singular_at`, `total_time`, `path_time`,
/// `min_kappa`, `max_joint_rate_deg_s`, `max_tracking_error`, `final_error`,
/// `reconfigurations`) plus the settings and a few diagnostics.
pub fn summary_json(label: &str, scenario: &Scenario, plan: &Plan) -> Value {
    let o = &plan.options;
    let first = plan.threshold().and_then(|k0| plan.first_below(k0));
    json!({
        "scenario": label,
        "method": plan.method.name(),
        "completed": plan.completed(),
        "singular_at": plan.singular_at(),
        "stop_class": plan.stop_class().map(|c| c.name()),
        "stop_reason": plan.stop_reason(),
        "total_time": plan.total_time(),
        "path_time": plan.path_time(),
        "path_duration": scenario.path.duration(),
        "min_kappa": plan.min_kappa(),
        "min_tracking_kappa": plan.min_tracking_kappa(),
        "threshold": plan.threshold(),
        "first_below_threshold": first.map(|r| json!({ "t": r.t, "tau": r.tau, "kappa": r.kappa })),
        "max_joint_rate_deg_s": plan.max_joint_rate().to_degrees(),
        "joint_rate_limit_deg_s": ffsr::angle::degrees_as_written(o.max_joint_rate),
        "max_tracking_error": error_json(plan.max_tracking_error()),
        "final_error": error_json(plan.final_error()),
        "reconfiguration_time": plan.reconfiguration_time(),
        "pauses": plan.pauses(),
        "preparatory_reconfiguration": plan.preparatory().map(|r| json!({
            "duration": r.duration,
            "max_amplitude_deg": r.max_amplitude.to_degrees(),
            "kappa_before": r.kappa_before,
            "kappa_after": r.kappa_after,
            "end": crate::output::state_json(&r.end),
        })),
        "reconfigurations": plan.reconfigurations.iter().map(|r| json!({
            "t_start": r.t_start,
            "t_end": r.t_end,
            "duration": r.duration,
            "tau": r.tau,
            "trigger": r.trigger.name(),
            "max_amplitude_deg": r.max_amplitude.to_degrees(),
            "kappa_before": r.kappa_before,
            "kappa_after": r.kappa_after,
            "loop_closure_error": r.loop_closure_error,
            "max_joint_rate_deg_s": r.max_joint_rate.to_degrees(),
            "harmonics": r.harmonics,
            "target_rank": r.target_rank,
            "pieces": r.pieces,
            "start": crate::output::state_json(&r.start),
            "end": crate::output::state_json(&r.end),
        })).collect::<Vec<_>>(),
        "settings": {
            "method": method_settings(&scenario.method),
            "integrator": o.integrator.name(),
            "step": o.step,
            "feedback_gain": o.feedback_gain,
            "initial": crate::output::state_json(&scenario.initial),
        },
        "records": plan.records.len(),
        "files": output_files(plan),
    })
}

/// Adds the free-floating inverse dynamics of the plan to its summary:
/// `max_joint_accel_deg_s2` (records and every sample interval's chord `|Δθ̇|/Δt`, so a rate
/// step counts as `Δθ̇/h`), `max_joint_torque_nm` (records and the chord torques of phase
/// boundaries) and `max_joint_impulse_nm_s` (`|H* Δθ̇|` at phase boundaries; 0 for C¹ motion).
pub fn add_dynamics_json(summary: &mut Value, dynamics: &ffsr::planner::PlanDynamics) {
    if let Some(map) = summary.as_object_mut() {
        map.insert("max_joint_accel_deg_s2".into(), json!(dynamics.max_joint_accel().to_degrees()));
        map.insert("max_joint_torque_nm".into(), json!(dynamics.max_joint_torque()));
        map.insert("max_joint_impulse_nm_s".into(), json!(dynamics.max_impulse()));
    }
}

/// A violation for the JSON summary: the limit, its interface unit, the bound and the worst
/// value in that unit, where (`t`, `tau`, `joint` from 1, `phase`, `reconfiguration` from 1)
/// and how many samples exceed the bound.
fn excursion_json(e: &Excursion) -> Value {
    json!({ "m": e.position, "deg": e.attitude.to_degrees() })
}

/// The declared limits in the scenario's units (`null` where not declared).
pub fn limits_json(scenario: &Scenario) -> Value {
    let l = &scenario.options.limits;
    let deg = |v: Option<f64>| v.map(f64::to_degrees);
    let ranges: Vec<Value> = scenario
        .robot
        .joint_ranges()
        .iter()
        .map(|r| r.map_or(Value::Null, |r| json!([r.min.to_degrees(), r.max.to_degrees()])))
        .collect();
    json!({
        "joint_rate_deg_s": ffsr::angle::degrees_as_written(scenario.options.max_joint_rate),
        "joint_accel_deg_s2": deg(l.joint_accel),
        "joint_torque_nm": l.joint_torque,
        "base_rate_deg_s": deg(l.base_rate),
        "excursion_m": l.excursion_m,
        "excursion_deg": deg(l.excursion_rad),
        "angle_range_deg": ranges,
    })
}

/// Adds what the declared limits bound and every limit the plan does not keep
/// ([`ffsr::planner::plan_metrics`], [`ffsr::planner::limit_violations`]):
/// `max_excursion` {`m`, `deg`} (overall and in each `reconfigurations[i]`),
/// `base_attitude_range_deg` [min, max], `max_base_rate_deg_s`, `limit_violations` (a list,
/// empty when every declared limit held) and `settings.limits`.
pub fn add_limits_json(
    summary: &mut Value,
    scenario: &Scenario,
    plan: &Plan,
    dynamics: Option<&ffsr::planner::PlanDynamics>,
) {
    let robot = &scenario.robot;
    let m = ffsr::planner::plan_metrics(robot, plan, dynamics);
    let violations = ffsr::planner::limit_violations(robot, plan, dynamics);
    let Some(map) = summary.as_object_mut() else { return };
    map.insert("max_excursion".into(), excursion_json(&m.max_excursion));
    let (lo, hi) = m.base_attitude_range;
    map.insert("base_attitude_range_deg".into(), json!([lo.to_degrees(), hi.to_degrees()]));
    map.insert("max_base_rate_deg_s".into(), json!(m.max_base_rate.to_degrees()));
    map.insert(
        "limit_violations".into(),
        Value::Array(violations.iter().map(violation_json).collect()),
    );
    if let Some(Value::Array(list)) = map.get_mut("reconfigurations") {
        for (r, e) in list.iter_mut().zip(&m.reconfiguration_excursions) {
            if let Some(r) = r.as_object_mut() {
                r.insert("max_excursion".into(), excursion_json(e));
            }
        }
    }
    if let Some(Value::Object(settings)) = map.get_mut("settings") {
        settings.insert("limits".into(), limits_json(scenario));
    }
}
