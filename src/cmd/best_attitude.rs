//! `ffsr best-attitude`: the max-κ module (paper Sec. 5.3.2) for one end-effector pose.
//!
//! The current configuration (optional) breaks the tie between the two elbow branches (which
//! reach the same maximum) by the smallest reconfiguration amplitude, and the answer is
//! unwrapped towards it. Its rule:
//! - `--current-joints` and `--current-base-attitude`: that state; `--pose` may be left out
//!   (it is then the state's own pose) and, if given, must be the state's pose;
//! - `--current-joints` alone: the base attitude follows from the pose,
//!   `φ0 = φ_e − Σθ`, and the joints must then put the end-effector at the pose's position;
//! - a mismatch of more than 1e-6 m (relative to 1 + |r_e|) or 1e-6 rad is an error (exit 2):
//!   a reconfiguration keeps the pose, so the current state must already be at it.

use crate::{Format, RobotArg};
use anyhow::{Context, Result, bail};
use clap::Args;
use ffsr::ik::Branch;
use ffsr::max_kappa::{MaxKappaOptions, best_attitude, kappa_curve, local_maxima};
use ffsr::{Pose, State};
use ffsr_io::args::{angle_deg, parse_joints_deg, parse_pose, step_deg};
use ffsr_io::render::kappa_curve as kappa_figure;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct BestAttitudeArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// End-effector pose: attitude (degrees), x, y (m) [default: the pose of the current state]
    #[arg(long, allow_hyphen_values = true, value_name = "DEG,X,Y")]
    pub pose: Option<String>,
    /// Current joint angles θ1,θ2,θ3, degrees (breaks ties, unwraps the answer)
    #[arg(long, allow_hyphen_values = true, value_name = "DEG,DEG,DEG")]
    pub current_joints: Option<String>,
    /// Current base attitude φ0, degrees [default: φ_e − Σθ from --pose]
    #[arg(long, allow_hyphen_values = true, value_name = "DEG", requires = "current_joints")]
    pub current_base_attitude: Option<f64>,
    /// Coarse grid step of the base attitude, degrees
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_name = "DEG")]
    pub grid_step: f64,
    /// Write κ(φ0) of both branches to this CSV file, and its plot beside it (same name,
    /// .png and .svg)
    #[arg(long, value_name = "FILE.csv")]
    pub curve: Option<PathBuf>,
    /// Base-attitude step of the --curve file, degrees
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true, value_name = "DEG")]
    pub curve_step: f64,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn fmt_list(v: &[f64]) -> String {
    v.iter().map(|a| format!("{:.6}", a.to_degrees())).collect::<Vec<_>>().join(", ")
}

/// Degrees rounded to 1e-9 so the grid prints as typed (−179.9, not −179.89999999999998).
fn grid_deg(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

/// The κ(φ0) CSV: one row per base attitude, an empty cell where a branch does not reach.
pub fn curve_csv(robot: &ffsr::Robot, pose: &Pose, step: f64) -> String {
    let mut out = String::from("base_attitude_deg,kappa_branch_pos,kappa_branch_neg\n");
    let samples = kappa_curve(robot, pose, step);
    for pair in samples.chunks(2) {
        let cell = |b: Branch| {
            pair.iter()
                .find(|s| s.branch == b)
                .and_then(|s| s.kappa)
                .map_or(String::new(), |k| k.to_string())
        };
        out.push_str(&format!(
            "{},{},{}\n",
            grid_deg(pair[0].base_attitude),
            cell(Branch::Positive),
            cell(Branch::Negative)
        ));
    }
    out
}

/// Folder and stem of the plot beside the `--curve` CSV (`FILE.png`, `FILE.svg`).
fn curve_files(csv: &Path) -> Result<(PathBuf, String)> {
    let dir = csv.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = csv.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if stem.is_empty() {
        bail!("--curve needs a file name, got {}", csv.display());
    }
    Ok((dir.to_path_buf(), stem))
}

/// Checks up front that the `--curve` CSV and its plots may be written: each absent or a
/// regular file (never a device such as `/dev/null`, a FIFO, a folder or a symbolic link).
fn check_curve_targets(csv: &Path) -> Result<()> {
    let (dir, stem) = curve_files(csv)?;
    let targets =
        [csv.to_path_buf(), dir.join(format!("{stem}.png")), dir.join(format!("{stem}.svg"))];
    for t in &targets {
        ffsr_io::output::check_file_target(t).context("--curve")?;
    }
    if targets[0] == targets[1] || targets[0] == targets[2] {
        bail!(
            "--curve {}: the CSV would be overwritten by its plot; use a .csv name",
            csv.display()
        );
    }
    Ok(())
}

pub fn run(args: &BestAttitudeArgs) -> Result<()> {
    let robot = crate::scope::planar_robot(
        "best-attitude",
        args.robot.robot.as_deref(),
        "`ffsr eval --robot FILE.urdf --base-orientation W,X,Y,Z` for κ at a base orientation",
    )?;
    robot.require_three_links()?;
    let given = args.pose.as_deref().map(parse_pose).transpose()?;
    let joints = args.current_joints.as_deref().map(|t| parse_joints_deg(t, 3, "--current-joints"));
    let current = match (joints.transpose()?, args.current_base_attitude) {
        (None, _) => None,
        (Some(q), Some(phi0)) => {
            Some(State::new(angle_deg(phi0, "--current-base-attitude")?.to_radians(), q))
        }
        (Some(q), None) => {
            let Some(p) = given else {
                bail!("--current-joints needs --pose or --current-base-attitude");
            };
            Some(State::new(p.attitude - q.iter().sum::<f64>(), q))
        }
    };
    let pose = match (given, &current) {
        (Some(p), _) => p,
        (None, Some(c)) => robot.pose(c),
        (None, None) => bail!("give --pose DEG,X,Y (or a full current state)"),
    };
    if let Some(path) = &args.curve {
        check_curve_targets(path)?;
    }
    let min = ffsr::max_kappa::MIN_GRID_STEP.to_degrees();
    let step = step_deg(args.grid_step, min, 45.0, "--grid-step")?.to_radians();
    let opts = MaxKappaOptions { grid_step: step, ..MaxKappaOptions::default() };
    let best = best_attitude(&robot, &pose, current.as_ref(), &opts)?;
    let maxima = local_maxima(&robot, &pose, &opts)?;

    if let Some(path) = &args.curve {
        let cs = step_deg(args.curve_step, min, 360.0, "--curve-step")?;
        ffsr_io::output::write_atomic(path, curve_csv(&robot, &pose, cs.to_radians()).as_bytes())?;
        let fine = cs.to_radians().max(kappa_figure::FIGURE_STEP_DEG.to_radians());
        let samples = kappa_curve(&robot, &pose, fine);
        let marked = current.as_ref().map(|c| robot.kappa(c).map(|k| (c, k))).transpose()?;
        let (dir, stem) = curve_files(path)?;
        kappa_figure::render(&stem, &pose, &samples, &best, marked)?.write(&dir)?;
    }

    let mut o = String::new();
    match args.format {
        Format::Json => {
            let mut value = json!({
                "robot": robot.name(),
                "pose": ffsr_io::output::pose_json(&pose),
                "base_attitude_deg": best.state.base_attitude.to_degrees(),
                "joints_deg": ffsr_io::output::degrees(&best.state.joints),
                "branch": best.branch.sign(),
                "kappa": best.kappa,
            });
            if let (Some(c), Some(a)) = (&current, best.amplitude) {
                value["amplitude_deg"] = json!(a.to_degrees());
                value["current"] = json!({
                    "base_attitude_deg": c.base_attitude.to_degrees(),
                    "joints_deg": ffsr_io::output::degrees(&c.joints),
                    "kappa": robot.kappa(c)?,
                });
            }
            value["local_maxima"] = maxima
                .iter()
                .map(|m| {
                    json!({
                        "branch": m.branch.sign(),
                        "base_attitude_deg": m.state.base_attitude.to_degrees(),
                        "joints_deg": ffsr_io::output::degrees(&m.state.joints),
                        "kappa": m.kappa,
                    })
                })
                .collect();
            if let Some(p) = &args.curve {
                value["curve_file"] = json!(p.display().to_string());
            }
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(
                o,
                "pose: attitude {:.6}°, x {:.6} m, y {:.6} m",
                pose.attitude.to_degrees(),
                pose.x,
                pose.y
            );
            if let Some(c) = &current {
                outln!(
                    o,
                    "current: base attitude {:.6}°, joints [{}]°, κ = {:.9}",
                    c.base_attitude.to_degrees(),
                    fmt_list(&c.joints),
                    robot.kappa(c)?
                );
            }
            outln!(
                o,
                "best: base attitude {:.6}°, joints [{}]°, branch {:+}, κ = {:.9}",
                best.state.base_attitude.to_degrees(),
                fmt_list(&best.state.joints),
                best.branch.sign(),
                best.kappa
            );
            if let Some(a) = best.amplitude {
                outln!(o, "reconfiguration amplitude max|Δθ| = {:.6}°", a.to_degrees());
            }
            outln!(o, "local maxima of κ(φ0):");
            for m in &maxima {
                outln!(
                    o,
                    "  branch {:+}: base attitude {:>11.6}°, joints [{}]°, κ = {:.9}",
                    m.branch.sign(),
                    m.state.base_attitude.to_degrees(),
                    fmt_list(&m.state.joints),
                    m.kappa
                );
            }
            if let Some(p) = &args.curve {
                outln!(o, "κ(φ0) written to {}", p.display());
            }
        }
    }
    ffsr_io::output::emit(&o)
}
