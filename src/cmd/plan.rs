//! `ffsr plan`: plan a desired end-effector path with `none`, `dls` or `qsm` and write the
//! trajectory (CSV), a summary (JSON) and figures like the paper's Figs. 7–9.
//!
//! The pieces are public so other commands (e.g. a demo) can run plans and write the same
//! outputs without going through the process boundary: [`run_plan`], [`write_outputs`],
//! [`summary_json`], [`trajectory_csv`], [`text_summary`] and `crate::plan_figures`.

use crate::Format;
use crate::output::{ensure_dir, json_text, write_atomic};
use crate::scenario::load_scenario;
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use ffsr::planner::{Integrator, Method, Plan, Scenario, TimeScaling};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodName {
    /// Plain resolved motion rate control (stops at the singular blow-up)
    None,
    /// Damped least squares with adaptive half-cosine damping (Eq. 40)
    Dls,
    /// Quasi-self-motion: pause, reconfigure to max κ, resume (Sec. 5.3.2)
    Qsm,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorName {
    /// Classic 4th-order Runge–Kutta
    Rk4,
    /// Explicit Euler (with --step 0.01 it reproduces the paper's printed digits)
    Euler,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario file (TOML, see examples/paper.toml) or a built-in name [default: paper]
    #[arg(long, value_name = "FILE|paper")]
    pub scenario: Option<String>,
    /// Singularity handling; overrides the scenario's method (the scenario's parameters are
    /// kept when it names the same method, else the paper's values are used)
    #[arg(long, value_enum)]
    pub method: Option<MethodName>,
    /// Closed-loop correction gain K, 1/s (0 = the paper's open loop) [default: scenario's, 10]
    #[arg(long, allow_hyphen_values = true, value_name = "K")]
    pub feedback_gain: Option<f64>,
    /// Integrator [default: scenario's, rk4]
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorName>,
    /// Fixed integration step, s [default: scenario's, 0.001]
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    pub step: Option<f64>,
    /// Output folder for trajectory.csv, summary.json and the figures
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// The scenario of `args` with the command-line overrides applied.
pub fn scenario_from_args(args: &PlanArgs) -> Result<Scenario> {
    let mut s = load_scenario(args.scenario.as_deref())?;
    apply_overrides(&mut s, args)?;
    Ok(s)
}

/// Applies the command-line overrides of `args` (method, gain, integrator, step) to a scenario
/// (`args.scenario` and `args.out` are not used).
pub fn apply_overrides(s: &mut Scenario, args: &PlanArgs) -> Result<()> {
    if let Some(m) = args.method {
        let name = match m {
            MethodName::None => "none",
            MethodName::Dls => "dls",
            MethodName::Qsm => "qsm",
        };
        if s.method.name() != name {
            s.method = Method::paper(name).expect("a known method");
        }
    }
    if let Some(k) = args.feedback_gain {
        if !k.is_finite() {
            bail!("--feedback-gain must be a finite number, got {k}");
        }
        s.options.feedback_gain = k;
    }
    if let Some(i) = args.integrator {
        s.options.integrator = match i {
            IntegratorName::Rk4 => Integrator::Rk4,
            IntegratorName::Euler => Integrator::Euler,
        };
    }
    if let Some(h) = args.step {
        if !h.is_finite() {
            bail!("--step must be a finite number, got {h}");
        }
        s.options.step = h;
    }
    Ok(())
}

/// Runs the planner on a scenario (a singular stop of `none` is a result, not an error).
pub fn run_plan(scenario: &Scenario) -> Result<Plan> {
    Ok(scenario.run()?)
}

pub fn run(args: &PlanArgs) -> Result<()> {
    let scenario = scenario_from_args(args)?;
    let label = args.scenario.clone().unwrap_or_else(|| "paper".into());
    let plan = run_plan(&scenario)?;
    let summary = write_outputs(&args.out, &label, &scenario, &plan)?;
    let text = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(&label, &scenario, &plan, &args.out),
    };
    // A closed pipe (`| head`) is the reader's choice, not an error.
    match std::io::stdout().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// Names of the files [`write_outputs`] writes (figures as PNG and SVG).
pub fn output_files(plan: &Plan) -> Vec<String> {
    let mut files = vec!["trajectory.csv".to_string(), "summary.json".to_string()];
    for stem in crate::plan_figures::figure_stems(plan) {
        files.push(format!("{stem}.png"));
        files.push(format!("{stem}.svg"));
    }
    files
}

/// Writes `dir/trajectory.csv`, `dir/summary.json` and the figures; returns the summary.
pub fn write_outputs(dir: &Path, label: &str, scenario: &Scenario, plan: &Plan) -> Result<Value> {
    ensure_dir(dir)?;
    write_atomic(&dir.join("trajectory.csv"), trajectory_csv(plan).as_bytes())?;
    for (stem, fig) in crate::plan_figures::figures(scenario, plan) {
        crate::plot::save(&fig, dir, &stem)?;
    }
    let summary = summary_json(label, scenario, plan);
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
}

/// The CSV header: the columns of issue 4, then extras (base rate, errors, damping).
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
    cols.extend((1..=n).map(|i| format!("damping{i}")));
    cols.join(",")
}

/// One row per record; floats in Rust's shortest round-trip form (full precision).
pub fn trajectory_csv(plan: &Plan) -> String {
    let mut out = String::with_capacity(plan.records.len() * 400);
    out.push_str(&csv_header(3));
    out.push('\n');
    let mut numbers = Vec::new();
    for r in &plan.records {
        record_numbers(r, &mut numbers);
        // Columns t, tau, then the text column phase, then the rest.
        let _ = write!(out, "{:?},{:?},{}", numbers[0], numbers[1], r.phase.name());
        for v in &numbers[2..] {
            let _ = write!(out, ",{v:?}");
        }
        out.push('\n');
    }
    out
}

/// The numeric cells of one trajectory row in the order of [`csv_header`], without the text
/// column `phase` (the third): `t`, `tau`, base attitude, … (angles in degrees). Replaces the
/// contents of `out`.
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
        Method::None { kappa_floor, blowup_rate } => json!({
            "name": "none",
            "kappa_floor": kappa_floor,
            "blowup_rate_deg_s": blowup_rate.to_degrees(),
        }),
        Method::Dls { threshold, max_damping } => json!({
            "name": "dls",
            "threshold": threshold,
            "max_damping": max_damping,
        }),
        Method::Qsm {
            threshold,
            grid_step,
            harmonics,
            max_reconfigurations,
            rate_trigger,
            time_scaling,
        } => json!({
            "name": "qsm",
            "threshold": threshold,
            "grid_step_deg": grid_step.to_degrees(),
            "harmonics": harmonics.unwrap_or(ffsr::reconfigure::ReconfigOptions::default().harmonics),
            "max_reconfigurations": max_reconfigurations,
            "rate_trigger": rate_trigger,
            "time_scaling": match time_scaling {
                TimeScaling::Uniform => "uniform",
                TimeScaling::RateOptimal => "rate_optimal",
            },
        }),
    }
}

fn error_json(e: [f64; 3]) -> Value {
    json!({ "attitude_deg": e[0].to_degrees(), "x": e[1], "y": e[2] })
}

/// The summary of issue 4 (`method`, `completed`, `singular_at`, `total_time`, `path_time`,
/// `min_kappa`, `max_joint_rate_deg_s`, `max_tracking_error`, `final_error`,
/// `reconfigurations`) plus the settings and a few diagnostics.
pub fn summary_json(label: &str, scenario: &Scenario, plan: &Plan) -> Value {
    let o = &plan.options;
    let first = plan.threshold.and_then(|k0| plan.first_below(k0));
    json!({
        "scenario": label,
        "method": plan.method,
        "completed": plan.completed,
        "singular_at": plan.singular_at,
        "stop_reason": plan.stop_reason,
        "total_time": plan.total_time(),
        "path_time": plan.path_time(),
        "path_duration": scenario.path.duration(),
        "min_kappa": plan.min_kappa(),
        "min_tracking_kappa": plan.min_tracking_kappa(),
        "threshold": plan.threshold,
        "first_below_threshold": first.map(|r| json!({ "t": r.t, "tau": r.tau, "kappa": r.kappa })),
        "max_joint_rate_deg_s": plan.max_joint_rate().to_degrees(),
        "joint_rate_limit_deg_s": o.max_joint_rate.to_degrees(),
        "max_tracking_error": error_json(plan.max_tracking_error()),
        "final_error": error_json(plan.final_error()),
        "reconfiguration_time": plan.reconfiguration_time(),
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

/// The human-readable summary.
pub fn text_summary(label: &str, scenario: &Scenario, plan: &Plan, dir: &Path) -> String {
    let mut out = String::new();
    let o = &plan.options;
    let _ = writeln!(
        out,
        "scenario {label}: method {}, {} at {} s, feedback gain {} 1/s, joint-rate limit {} °/s",
        plan.method,
        o.integrator.name(),
        o.step,
        o.feedback_gain,
        o.max_joint_rate.to_degrees()
    );
    if plan.completed {
        let _ = writeln!(
            out,
            "completed the {:.3} s path in {:.3} s",
            scenario.path.duration(),
            plan.total_time()
        );
    } else {
        let _ = writeln!(
            out,
            "stopped at t = {:.3} s (path time {:.3} of {:.3} s)",
            plan.total_time(),
            plan.path_time(),
            scenario.path.duration()
        );
    }
    if let Some(reason) = &plan.stop_reason {
        let _ = writeln!(out, "{reason}");
    }
    match plan.threshold {
        Some(k0) => {
            let _ = write!(
                out,
                "κ: min {:.5} overall, {:.5} while tracking (κ0 = {k0})",
                plan.min_kappa(),
                plan.min_tracking_kappa()
            );
            match plan.first_below(k0) {
                Some(r) => {
                    let _ =
                        writeln!(out, "; first below κ0 at t = {:.3} s (κ = {:.5})", r.t, r.kappa);
                }
                None => {
                    let _ = writeln!(out, "; never below κ0");
                }
            }
        }
        None => {
            let _ = writeln!(out, "κ: min {:.5}", plan.min_kappa());
        }
    }
    let _ = writeln!(out, "largest joint rate: {:.3} °/s", plan.max_joint_rate().to_degrees());
    let m = plan.max_tracking_error();
    let f = plan.final_error();
    let _ = writeln!(
        out,
        "tracking error X_e − X_d, largest while tracking: {:.3e}°, {:.3e} m, {:.3e} m",
        m[0].to_degrees(),
        m[1],
        m[2]
    );
    let _ = writeln!(out, "final error: {:.6}°, {:.6} m, {:.6} m", f[0].to_degrees(), f[1], f[2]);
    if !plan.reconfigurations.is_empty() {
        let _ = writeln!(
            out,
            "reconfigurations: {} (total {:.3} s)",
            plan.reconfigurations.len(),
            plan.reconfiguration_time()
        );
        for (i, r) in plan.reconfigurations.iter().enumerate() {
            let _ = writeln!(
                out,
                "  {}. t {:.3} → {:.3} s ({:.3} s) at τ = {:.3} s, trigger {}, amplitude {:.2}°, \
                 κ {:.4} → {:.4}, loop closure {:.1e}",
                i + 1,
                r.t_start,
                r.t_end,
                r.duration,
                r.tau,
                r.trigger.name(),
                r.max_amplitude.to_degrees(),
                r.kappa_before,
                r.kappa_after,
                r.loop_closure_error
            );
        }
    }
    let _ = writeln!(out, "wrote {} files to {}", output_files(plan).len(), dir.display());
    out
}
