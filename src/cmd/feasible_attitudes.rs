//! `ffsr feasible-attitudes`: which start attitudes keep a path clear of singularities
//! ([`ffsr::planner::feasible_attitudes`]): for every base attitude on the reachable arcs of
//! `X_d(0)` and both elbow branches, the smallest κ over the whole path, the first path time
//! with κ < κ0 and whether the path completes; the feasible ranges (ends refined to 1e-6°) in
//! `summary.json`, every sample in `feasible.csv`, and a figure (`feasible.png`/`.svg`).

use crate::Format;
use anyhow::Result;
use clap::Args;
use ffsr::ik::Branch;
use ffsr::planner::{
    FeasibleAttitudes, FeasibleOptions, Scenario, StartChoice, feasible_attitudes,
};
use ffsr_io::output::{json_text, write_atomic};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct FeasibleAttitudesArgs {
    /// Scenario file (TOML) or a built-in name [default: paper]
    #[arg(long, value_name = "FILE|paper")]
    pub scenario: Option<String>,
    /// Grid step over the base attitude, degrees
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true, value_name = "DEG")]
    pub step: f64,
    /// Integration step of the simulated tracking, s [default: the lookahead screening step,
    /// 0.01, or the scenario's step when coarser]
    #[arg(long, allow_negative_numbers = true, value_name = "S")]
    pub dt: Option<f64>,
    /// Output folder for feasible.csv, summary.json and the figure
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// The files written into the output folder.
pub const FILES: [&str; 4] = ["feasible.csv", "summary.json", "feasible.png", "feasible.svg"];

/// The CSV: `branch,base_attitude_deg,min_kappa,first_below_tau,completes` (branch ±1, an
/// empty `first_below_tau` when κ never goes below κ0), positive branch first.
pub fn feasible_csv(f: &FeasibleAttitudes) -> String {
    let mut out = String::from("branch,base_attitude_deg,min_kappa,first_below_tau,completes\n");
    for s in &f.samples {
        let _ = writeln!(
            out,
            "{},{},{:?},{},{}",
            s.branch.sign(),
            grid_deg(s.base_attitude),
            s.min_kappa,
            s.first_below.map_or(String::new(), |t| format!("{t:?}")),
            s.completes
        );
    }
    out
}

/// Degrees rounded to 1e-9 so the grid prints as typed.
fn grid_deg(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

fn start_json(c: &StartChoice) -> Value {
    json!({
        "branch": c.branch.sign(),
        "base_attitude_deg": c.state.base_attitude.to_degrees(),
        "joints_deg": ffsr_io::output::degrees(&c.state.joints),
        "min_kappa": c.sample.min_kappa,
        "first_below_tau": c.sample.first_below,
        "completes": c.sample.completes,
        "feasible": c.sample.feasible(),
        "reconfigure": c.reconfigure,
    })
}

/// `summary.json`: the settings, the reachable arcs, the feasible intervals per branch, the
/// current state and lookahead's choice.
pub fn summary_json(label: &str, scenario: &Scenario, f: &FeasibleAttitudes) -> Value {
    json!({
        "scenario": label,
        "threshold": f.threshold,
        "step_deg": f.step.to_degrees(),
        "dt": f.dt,
        "integrator": scenario.options.integrator.name(),
        "tolerance_deg": f.tolerance.to_degrees(),
        "path_duration": scenario.path.duration(),
        "pose": ffsr_io::output::pose_json(&f.pose),
        "arcs": f.arcs.iter().map(|a| json!({
            "start_deg": a.start.to_degrees(),
            "length_deg": a.length.to_degrees(),
        })).collect::<Vec<_>>(),
        "samples": f.samples.len(),
        "feasible_samples": f.samples.iter().filter(|s| s.feasible()).count(),
        "intervals": f.intervals.iter().map(|i| json!({
            "branch": i.branch.sign(),
            "start_deg": i.start.to_degrees(),
            "end_deg": i.end.to_degrees(),
            "width_deg": (i.end - i.start).to_degrees(),
            "start_refined": i.start_refined,
            "end_refined": i.end_refined,
            "best_attitude_deg": i.best_attitude.to_degrees(),
            "best_min_kappa": i.best_min_kappa,
        })).collect::<Vec<_>>(),
        "feasible_length_deg": {
            "positive": f.feasible_length(Branch::Positive).to_degrees(),
            "negative": f.feasible_length(Branch::Negative).to_degrees(),
        },
        "current": start_json(&f.current),
        "chosen": start_json(&f.chosen),
        "files": FILES,
    })
}

/// Writes the CSV, the summary and the rendered figure ([`ffsr_io::render::feasible::render`])
/// into `dir`; returns the summary.
pub fn write_outputs(
    dir: &Path,
    label: &str,
    scenario: &Scenario,
    f: &FeasibleAttitudes,
    figure: &ffsr_io::render::Rendered,
) -> Result<Value> {
    ffsr_io::output::ensure_dir(dir)?;
    write_atomic(&dir.join("feasible.csv"), feasible_csv(f).as_bytes())?;
    figure.write(dir)?;
    let summary = summary_json(label, scenario, f);
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
}

fn text(label: &str, f: &FeasibleAttitudes, dir: &Path) -> String {
    let mut o = String::new();
    outln!(
        o,
        "scenario {label}: {} starts at X_d(0) (grid {}°, both branches), κ0 = {}, simulated at {} s",
        f.samples.len(),
        f.step.to_degrees(),
        f.threshold,
        f.dt
    );
    if f.intervals.is_empty() {
        outln!(o, "no start keeps κ ≥ κ0 over the whole path");
    }
    for i in &f.intervals {
        outln!(
            o,
            "feasible, branch {:+}: φ0 ∈ [{:.6}°, {:.6}°] ({:.3}° wide), best min κ {:.5} at {:.2}°",
            i.branch.sign(),
            i.start.to_degrees(),
            i.end.to_degrees(),
            (i.end - i.start).to_degrees(),
            i.best_min_kappa,
            i.best_attitude.to_degrees()
        );
    }
    let show = |what: &str, c: &StartChoice, o: &mut String| {
        outln!(
            o,
            "{what}: φ0 {:.4}°, branch {:+}, min κ {:.5}, {}",
            c.state.base_attitude.to_degrees(),
            c.branch.sign(),
            c.sample.min_kappa,
            match c.sample.first_below {
                Some(t) => format!("κ < κ0 first at τ = {t:.3} s"),
                None => "never below κ0".into(),
            }
        );
    };
    show("current state", &f.current, &mut o);
    show(
        if f.chosen.reconfigure {
            "lookahead start (reconfigure at τ = 0)"
        } else {
            "lookahead keeps the current state"
        },
        &f.chosen,
        &mut o,
    );
    outln!(o, "wrote {} files to {}", FILES.len(), dir.display());
    o
}

pub fn run(args: &FeasibleAttitudesArgs) -> Result<()> {
    let scenario = crate::scope::planar_scenario(
        "feasible-attitudes",
        args.scenario.as_deref(),
        "`ffsr plan --scenario FILE` to plan its path",
    )?;
    scenario.robot.require_three_links()?;
    let label = args.scenario.clone().unwrap_or_else(|| "paper".into());
    let (s0, s1) = ffsr::planner::FEASIBLE_STEP_RANGE_DEG;
    let step = ffsr_io::args::step_deg(args.step, s0, s1, "--step")?;
    if let Some(dt) = args.dt {
        let (d0, d1) = ffsr::planner::SCREEN_DT_RANGE_S;
        if !(dt.is_finite() && (d0..=d1).contains(&dt)) {
            anyhow::bail!(
                "--dt must be a number of seconds in [{d0}, {d1}], got {}",
                ffsr::error::show_number(dt)
            );
        }
    }
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    let opts =
        FeasibleOptions { step: step.to_radians(), dt: args.dt, ..FeasibleOptions::default() };
    let f = match feasible_attitudes(&scenario, &opts) {
        Ok(f) => f,
        // The work budget, with the flags' names.
        Err(ffsr::Error::InvalidParameter { field, message })
            if field == "step" || field == "dt" =>
        {
            anyhow::bail!("--{field} {message}")
        }
        Err(e) => return Err(e.into()),
    };
    let figure = ffsr_io::render::feasible::render(&scenario, &f)?;
    let summary = write_outputs(set.path(), &label, &scenario, &f, &figure)?;
    set.commit()?;
    let out = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text(&label, &f, &args.out),
    };
    ffsr_io::output::emit(&out)
}
