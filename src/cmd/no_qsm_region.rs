//! `ffsr no-qsm-region`: the end-effector poses without quasi-self-motion (paper Sec. 5.3.3,
//! Fig. 5) and, for one pose, the base attitudes that reach it.
//!
//! Two forms:
//! - `--out DIR`: writes `DIR/no_qsm_region.csv` (the sampled surfaces) and
//!   `DIR/no_qsm_region.png` + `.svg` (an `x–y` slice and the `x–y`, `x–φ_e`, `y–φ_e` views, with
//!   the unreachable region shaded);
//! - `--pose DEG,X,Y`: whether the pose is reachable, has quasi-self-motion, and the ranges of
//!   base attitude it allows (degrees).

use crate::{Format, RobotArg};
use anyhow::{Result, bail};
use clap::Args;
use ffsr::Robot;
use ffsr::no_qsm::{
    MAX_SURFACE_SAMPLES, QsmClass, Surface, classify_pose, reachable_rho, sample_surfaces, surfaces,
};
use ffsr_io::args::{parse_pose, step_deg};
use serde_json::json;
use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct NoQsmRegionArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output folder for the CSV and the figures
    #[arg(long, value_name = "DIR", conflicts_with = "pose", required_unless_present = "pose")]
    pub out: Option<PathBuf>,
    /// Query one end-effector pose instead: attitude (degrees), x, y (m)
    #[arg(long, allow_hyphen_values = true, value_name = "DEG,X,Y")]
    pub pose: Option<String>,
    /// End-effector attitude step of the sampled surfaces, degrees
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true, value_name = "DEG")]
    pub attitude_step: f64,
    /// Angular step around each sampled circle, degrees
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true, value_name = "DEG")]
    pub circle_step: f64,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Smallest --attitude-step and --circle-step, degrees (with [`MAX_SURFACE_SAMPLES`], the
/// work budget).
const MIN_STEP_DEG: f64 = 0.01;

/// Degrees rounded to 1e-9 so grid values print as typed.
fn grid_deg(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

/// The sampled surfaces as CSV, one point a row.
pub fn region_csv(robot: &Robot, attitude_step: f64, circle_points: usize) -> Result<String> {
    let mut out = String::from("surface,end_effector_attitude_deg,circle_angle_deg,x,y\n");
    for c in sample_surfaces(robot, attitude_step, circle_points)? {
        for (k, p) in c.points.iter().enumerate() {
            let psi = -PI + TAU * k as f64 / circle_points as f64;
            out.push_str(&format!(
                "{},{},{},{},{}\n",
                c.surface.name(),
                grid_deg(c.attitude),
                grid_deg(psi),
                p[0],
                p[1]
            ));
        }
    }
    Ok(out)
}

/// What the region figure draws, computed once per robot: the virtual length `L̂3` (m), the
/// no-QSM surfaces with their radii `ρ` (m, [`surfaces`]) and the reachable range of `ρ` (m,
/// [`reachable_rho`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub l3: f64,
    pub surfaces: Vec<(Surface, f64)>,
    pub rho: (f64, f64),
}

impl Region {
    /// The region of a three-link robot.
    pub fn of(robot: &Robot) -> Result<Region> {
        robot.require_three_links()?;
        Ok(Region {
            l3: robot.virtual_lengths()[3],
            surfaces: surfaces(robot)?,
            rho: reachable_rho(robot)?,
        })
    }

    /// The figure `no_qsm_region` ([`ffsr_io::render::no_qsm::figure`]).
    pub fn render(&self) -> Result<ffsr_io::render::Rendered> {
        ffsr_io::render::no_qsm::render(self.l3, &self.surfaces, self.rho)
    }
}

pub fn run(args: &NoQsmRegionArgs) -> Result<()> {
    let robot = crate::scope::planar_robot(
        "no-qsm-region",
        args.robot.robot.as_deref(),
        "`ffsr eval --robot FILE.urdf` for J_g and κ of its configurations",
    )?;
    robot.require_three_links()?;
    if let Some(text) = &args.pose {
        return query(&robot, text, args.format);
    }
    let Some(dir) = &args.out else { bail!("give --out DIR or --pose DEG,X,Y") };
    let a_step = step_deg(args.attitude_step, MIN_STEP_DEG, 360.0, "--attitude-step")?;
    let c_step = step_deg(args.circle_step, MIN_STEP_DEG, 120.0, "--circle-step")?;
    let circle_points = (360.0 / c_step - 1e-9).ceil() as usize;
    let attitudes = (360.0 / a_step - 1e-9).ceil() as usize;
    if attitudes * circle_points > MAX_SURFACE_SAMPLES {
        bail!(
            "--attitude-step {a_step} and --circle-step {c_step} give {attitudes} × \
             {circle_points} points per surface; at most {MAX_SURFACE_SAMPLES} (the work budget): \
             use larger steps"
        );
    }
    let set = ffsr_io::output::OutputSet::new(dir, "--out")?;
    let csv = region_csv(&robot, a_step.to_radians(), circle_points)?;
    let csv_path = set.path().join("no_qsm_region.csv");
    ffsr_io::output::write_atomic(&csv_path, csv.as_bytes())?;
    let region = Region::of(&robot)?;
    let mut files = vec![csv_path];
    files.extend(region.render()?.write(set.path())?);
    let files: Vec<PathBuf> = files.iter().map(|f| set.final_path(f)).collect();
    set.commit()?;
    let (found, (rmin, rmax)) = (&region.surfaces, region.rho);
    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "surfaces": found.iter().map(|(s, r)| json!({
                    "surface": s.name(), "equation": s.equation(), "radius": r,
                })).collect::<Vec<_>>(),
                "reachable_rho": [rmin, rmax],
                "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
            });
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(o, "poses without quasi-self-motion: ρ = |r_e − L̂3 u_e| on");
            for (s, r) in found {
                outln!(o, "  {:<16} {}  (ρ = {r:.9} m)", s.name(), s.equation());
            }
            if found.is_empty() {
                outln!(o, "  (none: b̂0 = 0, the base attitude never moves Ĵ1)");
            }
            outln!(o, "reachable for ρ ∈ [{rmin:.9}, {rmax:.9}] m");
            for f in &files {
                outln!(o, "wrote {}", f.display());
            }
        }
    }
    ffsr_io::output::emit(&o)
}

fn query(robot: &Robot, text: &str, format: Format) -> Result<()> {
    let pose = parse_pose(text)?;
    let region = classify_pose(robot, &pose)?;
    let ranges: Vec<(f64, f64, f64)> = region
        .arcs
        .iter()
        .map(|a| (a.start.to_degrees(), a.end().to_degrees(), a.length.to_degrees()))
        .collect();
    let unique = (region.class == QsmClass::UniqueBaseAttitude).then(|| ranges[0].0);
    // How far the pose is from having a unique base attitude: ρ minus the nearest surface
    // radius (m; the classification counts |ρ − radius| ≤ REACH_TOLERANCE·(L̂1+L̂2) as on it).
    let nearest = surfaces(robot)?
        .into_iter()
        .map(|(s, r)| (s, region.rho - r))
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let mut o = String::new();
    match format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "pose": ffsr_io::output::pose_json(&pose),
                "reachable": region.class != QsmClass::Unreachable,
                "quasi_self_motion": region.class == QsmClass::QuasiSelfMotion,
                "class": region.class.name(),
                "surface": region.surface.map(Surface::name),
                "unique_base_attitude_deg": unique,
                "base_attitude_ranges_deg": ranges.iter().map(|r| json!({
                    "start_deg": r.0, "end_deg": r.1, "length_deg": r.2,
                })).collect::<Vec<_>>(),
                "nearest_surface": nearest.map(|(s, d)| json!({
                    "surface": s.name(), "rho_minus_radius": d,
                })),
                "rho": region.rho,
                "distance_range": [region.distance_range.0, region.distance_range.1],
                "arm_range": [region.arm_range.0, region.arm_range.1],
            });
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(
                o,
                "pose: attitude {:.6}°, x {:.6} m, y {:.6} m; ρ = |r_e − L̂3 u_e| = {:.9} m",
                pose.attitude.to_degrees(),
                pose.x,
                pose.y,
                region.rho
            );
            if let Some((s, d)) = nearest {
                outln!(o, "nearest no-QSM surface: {} (ρ − radius = {d:.9} m)", s.name());
            }
            match region.class {
                QsmClass::Unreachable => outln!(
                    o,
                    "unreachable: |Ĵ1Ĵ3| ranges over [{:.9}, {:.9}] m, the arm spans \
                     [{:.9}, {:.9}] m",
                    region.distance_range.0,
                    region.distance_range.1,
                    region.arm_range.0,
                    region.arm_range.1
                ),
                QsmClass::UniqueBaseAttitude => outln!(
                    o,
                    "no quasi-self-motion ({} surface): the only base attitude is {:.6}°",
                    region.surface.map_or("?", Surface::name),
                    ranges[0].0
                ),
                QsmClass::QuasiSelfMotion if region.arcs.iter().any(|a| a.is_full()) => {
                    outln!(o, "quasi-self-motion exists; every base attitude reaches the pose");
                }
                QsmClass::QuasiSelfMotion => {
                    outln!(
                        o,
                        "quasi-self-motion exists; base attitudes reaching the pose ({:.6}° in all):",
                        region.total_length().to_degrees()
                    );
                    for r in &ranges {
                        outln!(
                            o,
                            "  from {:.6}° to {:.6}° counter-clockwise ({:.6}°)",
                            r.0,
                            r.1,
                            r.2
                        );
                    }
                }
            }
        }
    }
    ffsr_io::output::emit(&o)
}
