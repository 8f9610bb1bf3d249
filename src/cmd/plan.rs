//! `ffsr plan`: plan a desired end-effector path with any method (`none`, `dls`, `qsm`,
//! `lookahead`, `timescale`, `fixedbase`) and write the
//! trajectory (CSV), a summary (JSON) and figures like the paper's Figs. 7–9.
//!
//! The pieces are public so other commands (e.g. a demo) can run plans and write the same
//! outputs without going through the process boundary: [`run_plan`], [`text_summary`] and the
//! files of [`ffsr_io::plan_files`] ([`write_outputs`], or from what the caller computed,
//! [`write_computed`]).

use crate::Format;
use anyhow::Result;
use clap::Args;
use ffsr::planner::{Plan, Scenario};
use ffsr_io::options::PlanOverrides;
use ffsr_io::output::json_text;
use ffsr_io::plan_files::{output_files, write_outputs};
use ffsr_io::scenario::load_scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ffsr_io::options::{IntegratorName, MethodName, TargetName};

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario file (TOML, see examples/paper.toml) or a built-in name (paper,
    /// paper-smooth) [default: paper]
    #[arg(long, value_name = "FILE|paper|paper-smooth")]
    pub scenario: Option<String>,
    /// Singularity handling; overrides the scenario's method (the scenario's parameters are
    /// kept when it names the same method, else the paper's values with qsm's target nearest)
    #[arg(long, value_enum)]
    pub method: Option<MethodName>,
    /// qsm's reconfiguration target [default: the scenario's; max_kappa in the built-in
    /// scenarios, nearest in scenario files]
    #[arg(long, value_enum)]
    pub target: Option<TargetName>,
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

impl PlanArgs {
    /// The flags that override the scenario (method, target, gain, integrator, step).
    pub fn overrides(&self) -> PlanOverrides {
        PlanOverrides {
            method: self.method,
            feedback_gain: self.feedback_gain,
            integrator: self.integrator,
            step: self.step,
            target: self.target,
        }
    }
}

/// Applies the command-line overrides of `args` (method, gain, integrator, step) to a scenario
/// and validates the result (`args.scenario` and `args.out` are not used).
pub fn apply_overrides(s: &mut Scenario, args: &PlanArgs) -> Result<()> {
    args.overrides().apply(s)
}

/// The number of tracking steps of a scenario (for the progress message).
fn scenario_steps(s: &Scenario) -> usize {
    ffsr::planner::step_budget(s.path.duration(), s.options.step).unwrap_or(0)
}

/// Runs the planner on a scenario (a singular stop of `none` is a result, not an error).
pub fn run_plan(scenario: &Scenario) -> Result<Plan> {
    crate::counts::count(crate::counts::Work::Plan);
    Ok(scenario.run()?)
}

pub fn run(args: &PlanArgs) -> Result<()> {
    // A scenario whose robot is a URDF file: the spatial (6-D) planner.
    if let Some(arg) = args.scenario.as_deref()
        && ffsr_io::spatial_scenario::is_spatial_scenario(Some(arg))
    {
        return super::plan_spatial::run(arg, &args.overrides(), &args.out, args.format);
    }
    let scenario = scenario_from_args(args)?;
    let label = args.scenario.clone().unwrap_or_else(|| "paper".into());
    // Checked before planning; the folder is swapped in only once every file is written.
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    // Progress on a terminal: a long (legal) plan shows that it is running.
    let spinner = std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
            bar.set_style(style);
        }
        bar.set_message(format!("planning {} steps, then writing", scenario_steps(&scenario)));
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    });
    let plan = run_plan(&scenario);
    let summary = plan.and_then(|plan| {
        let summary = write_outputs(set.path(), &label, &scenario, &plan)?;
        Ok((plan, summary))
    });
    if let Some(bar) = spinner {
        bar.finish_and_clear();
    }
    let (plan, summary) = summary?;
    set.commit()?;
    let text = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(&label, &scenario, &plan, &args.out),
    };
    ffsr_io::output::emit(&text)
}

/// [`plan_torques`](ffsr_io::plan_files::plan_torques), counted (in unit tests) when computed.
pub fn plan_torques(
    scenario: &Scenario,
    plan: &Plan,
) -> Result<Option<ffsr::planner::PlanDynamics>> {
    let dynamics = ffsr_io::plan_files::plan_torques(scenario, plan)?;
    if dynamics.is_some() {
        crate::counts::count(crate::counts::Work::Dynamics);
    }
    Ok(dynamics)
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
    if plan.completed() {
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
    if let Some(reason) = plan.stop_reason() {
        let _ = writeln!(out, "{reason}");
    }
    match plan.threshold() {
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
            "reconfigurations: {} (total {:.3} s); pauses during tracking: {}{}",
            plan.reconfigurations.len(),
            plan.reconfiguration_time(),
            plan.pauses(),
            if plan.preparatory().is_some() { ", one before the motion (τ = 0)" } else { "" }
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
    crate::text::violations_text(
        &mut out,
        &ffsr::planner::limit_violations(&scenario.robot, plan, None),
    );
    let _ = writeln!(out, "wrote {} files to {}", output_files(plan).len(), dir.display());
    out
}
