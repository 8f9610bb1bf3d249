//! `ffsr surface`: the singular surface `M(θ1, θ2) = 0` × all `θ3` (paper Sec. 4, Fig. 2).

use crate::{Format, RobotArg};
use anyhow::Result;
use clap::Args;
use ffsr::Robot;
use ffsr::singularity::{Progress, Surface, SurfaceOptions};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct SurfaceArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// θ1 column step of the sweep, degrees, in [0.01, 180]; rounded down to divide 360
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true, value_name = "DEG")]
    pub step: f64,
    /// Output folder for surface.csv, surface.png/.svg and surface_3d.png/.svg
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &SurfaceArgs) -> Result<()> {
    let min = ffsr::singularity::MIN_STEP.to_degrees();
    let step = ffsr_io::args::step_deg(args.step, min, 180.0, "--step")?;
    let robot = crate::scope::planar_robot(
        "surface",
        args.robot.robot.as_deref(),
        "`ffsr eval --robot FILE.urdf` for κ of its configurations",
    )?;
    robot.require_three_links()?;
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    let opts = SurfaceOptions { step: step.to_radians(), ..SurfaceOptions::default() };

    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(0);
        if let Ok(style) = ProgressStyle::with_template("surface {bar:40} {pos}/{len} columns") {
            bar.set_style(style);
        }
        bar
    });
    let report = |_done: usize, total: usize| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.inc(1);
        }
    };
    let surface = compute(&robot, &opts, Some(&report))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let figures = ffsr_io::render::surface::figures(&surface)?;
    let files = write_outputs(&surface, &figures, set.path())?;
    let files: Vec<PathBuf> = files.iter().map(|f| set.final_path(f)).collect();
    set.commit()?;
    let c = surface.function.coefficients();
    ffsr_io::output::ensure_finite("the surface coefficients", c)?;
    let columns = (2.0 * std::f64::consts::PI / surface.step).round() as usize;
    let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "theta1_step_deg": surface.step.to_degrees(),
                "columns": columns,
                "roots": surface.roots.len(),
                "branches": surface.branches.len(),
                "coefficients": c,
                "files": names,
            });
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(
                o,
                "singular surface of {}: M(θ1, θ2) = I_ω·det J_g = 0, for every θ3",
                robot.name().unwrap_or("(unnamed robot)")
            );
            outln!(
                o,
                "  M = c1 sin θ1 + c2 sin θ2 + c3 sin(θ1+θ2) + c4 sin(θ1−θ2) + c5 sin(2θ1+θ2), \
                 c = [{}] kg m⁴",
                c.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ")
            );
            outln!(
                o,
                "  θ1 step {}° ({columns} columns): {} roots, {} traced branch pieces",
                surface.step.to_degrees(),
                surface.roots.len(),
                surface.branches.len()
            );
            outln!(o, "wrote {}", names.join(", "));
        }
    }
    ffsr_io::output::emit(&o)
}

/// The singular surface of a robot ([`ffsr::singularity::singular_surface`]): the one place
/// the front end computes it (the demo computes it once and passes it to every figure that
/// draws it; counted in unit tests, `crate::counts`).
pub fn compute(
    robot: &Robot,
    opts: &SurfaceOptions,
    progress: Option<Progress<'_>>,
) -> Result<Surface> {
    crate::counts::count(crate::counts::Work::Surface);
    Ok(ffsr::singularity::singular_surface(robot, opts, progress)?)
}

/// Writes `dir/surface.csv` and the rendered figures of the surface
/// ([`ffsr_io::render::surface::figures`]); returns the files written (the CSV, then PNG and
/// SVG of each figure). Reusable by other commands (e.g. a demo).
pub fn write_outputs(
    surface: &Surface,
    figures: &[ffsr_io::render::Rendered],
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    ffsr_io::output::ensure_dir(dir)?;
    let csv = dir.join("surface.csv");
    ffsr_io::output::write_atomic(&csv, surface_csv(surface).as_bytes())?;
    let mut files = vec![csv];
    files.extend(ffsr_io::render::write_all(figures, dir)?);
    Ok(files)
}

/// `theta1_deg,theta2_deg`, one root a row, sorted by θ1 then θ2, shortest round-trip digits.
pub fn surface_csv(surface: &Surface) -> String {
    let mut rows: Vec<(f64, f64)> =
        surface.roots.iter().map(|&(a, b)| (a.to_degrees(), b.to_degrees())).collect();
    rows.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut s = String::from("theta1_deg,theta2_deg\n");
    for (a, b) in rows {
        s.push_str(&format!("{a},{b}\n"));
    }
    s
}
