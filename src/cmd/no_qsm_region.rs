//! `ffsr no-qsm-region`: the end-effector poses without quasi-self-motion (paper Sec. 5.3.3,
//! Fig. 5) and, for one pose, the base attitudes that reach it.
//!
//! Two forms:
//! - `--out DIR`: writes `DIR/no_qsm_region.csv` (the sampled surfaces) and
//!   `DIR/no_qsm_region.png` + `.svg` (an `x–y` slice and the `x–y`, `x–φ_e`, `y–φ_e` views, with
//!   the unreachable region shaded);
//! - `--pose DEG,X,Y`: whether the pose is reachable, has quasi-self-motion, and the ranges of
//!   base attitude it allows (degrees).

use crate::args::{parse_pose, step_deg};
use crate::plot::{Figure, Panel, Series, save};
use crate::robot_file::load_robot;
use crate::{Format, RobotArg};
use anyhow::{Result, bail};
use clap::Args;
use ffsr::Robot;
use ffsr::no_qsm::{
    MAX_SURFACE_SAMPLES, QsmClass, Surface, classify_pose, reachable_rho, sample_surfaces, surfaces,
};
use serde_json::json;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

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

fn surface_color(s: Surface) -> usize {
    match s {
        Surface::Outer => 0,
        Surface::InnerFolded => 1,
        Surface::InnerStretched => 2,
    }
}

fn surface_label(s: Surface, radius: f64) -> String {
    match s {
        // Plain letters: the embedded font does not draw combining hats.
        Surface::Outer => format!("no QSM, outer: ρ = b0+L1+L2 = {radius:.3} m (Eq. 84)"),
        Surface::InnerFolded => format!("no QSM, inner: ρ = |L1−L2|−b0 = {radius:.3} m"),
        Surface::InnerStretched => format!("no QSM, inner: ρ = b0−L1−L2 = {radius:.3} m"),
    }
}

const UNREACHABLE: usize = 6;
const UNREACHABLE_LABEL: &str = "unreachable";

fn circle(c: (f64, f64), r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| {
            let t = TAU * k as f64 / n as f64;
            (c.0 + r * t.cos(), c.1 + r * t.sin())
        })
        .collect()
}

/// Half-plane pieces of "inside the box, outside the circle", each a simple polygon, separated
/// by NaN (the fill style draws each piece).
fn outside_circle(c: (f64, f64), r: f64, x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    let n = 180;
    let mut pts = Vec::new();
    for upper in [true, false] {
        let (edge, sign) = if upper { (y.1, 1.0) } else { (y.0, -1.0) };
        pts.push((x.0, c.1));
        pts.push((x.0, edge));
        pts.push((x.1, edge));
        pts.push((x.1, c.1));
        // Along the half circle from angle 0 to ±π.
        for k in 0..=n {
            let t = sign * PI * k as f64 / n as f64;
            pts.push((c.0 + r * t.cos(), c.1 + r * t.sin()));
        }
        pts.push((f64::NAN, f64::NAN));
    }
    pts
}

/// Expands the ranges so one unit has the same length on both axes for a plot area of the
/// given width/height ratio.
fn equal_aspect(x: (f64, f64), y: (f64, f64), ratio: f64) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (x.1 - x.0, y.1 - y.0);
    if w / h < ratio {
        let extra = 0.5 * (h * ratio - w);
        ((x.0 - extra, x.1 + extra), y)
    } else {
        let extra = 0.5 * (w / ratio - h);
        (x, (y.0 - extra, y.1 + extra))
    }
}

/// Width/height of a panel's plotting area in the 2×2 figure below (pixels, approximate).
const PANEL_RATIO: f64 = 606.0 / 455.0;

/// Writes `dir/no_qsm_region.png` and `.svg`: like the paper's Fig. 5, the no-QSM surfaces
/// (a) in the `x–y` slice `φ_e = 0`, (b) projected on `x–y`, (c) on `x–φ_e`, (d) on `y–φ_e`,
/// with the unreachable region shaded. Returns the files written.
pub fn region_figures(robot: &Robot, dir: &Path) -> Result<Vec<PathBuf>> {
    robot.require_three_links()?;
    let l3 = robot.virtual_lengths()[3];
    let found = surfaces(robot)?;
    let (rmin, rmax) = reachable_rho(robot)?;
    let mut panels = Vec::new();

    // (a) slice φ_e = 0: centre L̂3 u_e = (L̂3, 0).
    {
        let c = (l3, 0.0);
        let pad = 0.08 * rmax;
        // Head room above the circle for the legend.
        let (x, y) = equal_aspect(
            (c.0 - rmax - pad, c.0 + rmax + pad),
            (c.1 - rmax - pad, c.1 + rmax + 0.55 * rmax),
            PANEL_RATIO,
        );
        let mut series =
            vec![Series::fill(UNREACHABLE_LABEL, outside_circle(c, rmax, x, y), UNREACHABLE)];
        if rmin > 0.0 {
            series.push(Series::fill("", circle(c, rmin, 180), UNREACHABLE));
        }
        for &(s, r) in &found {
            series.push(Series::line(surface_label(s, r), circle(c, r, 360), surface_color(s)));
        }
        series.push(Series::points("system CoM (origin)", vec![(0.0, 0.0)], 7));
        series.push(Series::points("r_e = L3·u_e (ρ = 0)", vec![c], 3));
        panels.push(Panel {
            title: "(a) x–y slice at φ_e = 0° (ρ = |r_e − L3·u_e|, virtual lengths)".into(),
            x_label: "x_e (m)".into(),
            y_label: "y_e (m)".into(),
            series,
            x_range: Some(x),
            y_range: Some(y),
            ..Panel::default()
        });
    }

    // (b) x–y projection of the surfaces over every φ_e: one circle per 15°.
    {
        let outer = l3 + rmax;
        let pad = 0.06 * outer;
        let (x, y) =
            equal_aspect((-outer - pad, outer + pad), (-outer - pad, outer + pad), PANEL_RATIO);
        let mut series = vec![Series::fill(
            UNREACHABLE_LABEL,
            outside_circle((0.0, 0.0), outer, x, y),
            UNREACHABLE,
        )];
        // Positions never reached at any attitude inside: |r| < L̂3 − ρmax or |r| < ρmin − L̂3.
        let hole = (l3 - rmax).max(rmin - l3);
        if hole > 0.0 {
            series.push(Series::fill("", circle((0.0, 0.0), hole, 180), UNREACHABLE));
        }
        for &(s, r) in &found {
            for k in 0..24 {
                let a = -PI + TAU * k as f64 / 24.0;
                let label = if k == 0 {
                    format!("{} surface, one circle per 15° of φ_e", s.name())
                } else {
                    String::new()
                };
                let centre = (l3 * a.cos(), l3 * a.sin());
                series.push(Series::thin(label, circle(centre, r, 180), surface_color(s)));
            }
        }
        panels.push(Panel {
            title: "(b) x–y view (surfaces projected over all φ_e)".into(),
            x_label: "x_e (m)".into(),
            y_label: "y_e (m)".into(),
            series,
            x_range: Some(x),
            y_range: Some(y),
            ..Panel::default()
        });
    }

    // (c), (d): a coordinate against φ_e. For each φ_e a surface covers the segment
    // L̂3·cos φ_e ± ρ (resp. sin); the curves of fixed circle angle ψ fill that band, the
    // envelopes ψ = 0, π bound it. A position coordinate outside L̂3·cos φ_e ± ρmax is never
    // reached at that attitude.
    for (title, label, trig) in [
        ("(c) x–φ_e view", "x_e (m)", f64::cos as fn(f64) -> f64),
        ("(d) y–φ_e view", "y_e (m)", f64::sin as fn(f64) -> f64),
    ] {
        let n = 361;
        let phis: Vec<f64> = (0..n).map(|k| -PI + TAU * k as f64 / (n - 1) as f64).collect();
        let extent = l3 + rmax;
        let pad = 0.06 * extent;
        let x = (-extent - pad, extent + pad);
        let y = (-180.0, 180.0);
        let mut shade = Vec::new();
        for side in [-1.0, 1.0] {
            let edge = if side < 0.0 { x.0 } else { x.1 };
            shade.push((edge, -180.0));
            for &p in &phis {
                shade.push((l3 * trig(p) + side * rmax, p.to_degrees()));
            }
            shade.push((edge, 180.0));
            shade.push((f64::NAN, f64::NAN));
        }
        let mut series = vec![Series::fill(UNREACHABLE_LABEL, shade, UNREACHABLE)];
        for &(s, r) in &found {
            // The band of the surface: envelopes (bold) and interior curves of fixed ψ (thin).
            for k in 0..12 {
                let psi = TAU * k as f64 / 12.0;
                // x = L̂3 cos φ_e + ρ cos ψ, y = L̂3 sin φ_e + ρ sin ψ; on a 30° grid of ψ the
                // offsets ρ·sin ψ are the same set as ρ·cos ψ, so one set serves both views.
                let offset = r * psi.cos();
                let pts: Vec<(f64, f64)> =
                    phis.iter().map(|&p| (l3 * trig(p) + offset, p.to_degrees())).collect();
                let envelope = k == 0 || k == 6;
                let label = if k == 0 {
                    format!("{} surface (band: all ψ)", s.name())
                } else {
                    String::new()
                };
                series.push(if envelope {
                    Series::line(label, pts, surface_color(s))
                } else {
                    Series::thin(label, pts, surface_color(s))
                });
            }
        }
        panels.push(Panel {
            title: title.into(),
            x_label: label.into(),
            y_label: "φ_e (°)".into(),
            series,
            x_range: Some(x),
            y_range: Some(y),
            ..Panel::default()
        });
    }

    let mut fig = Figure::grid(panels, 2);
    fig.size = (1400, 1100); // larger than the default cells: four dense panels
    save(&fig, dir, "no_qsm_region")?;
    Ok(vec![dir.join("no_qsm_region.png"), dir.join("no_qsm_region.svg")])
}

pub fn run(args: &NoQsmRegionArgs) -> Result<()> {
    let robot = load_robot(args.robot.robot.as_deref())?;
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
    let set = crate::output::OutputSet::new(dir, "--out")?;
    let csv = region_csv(&robot, a_step.to_radians(), circle_points)?;
    let csv_path = set.path().join("no_qsm_region.csv");
    crate::output::write_atomic(&csv_path, csv.as_bytes())?;
    let mut files = vec![csv_path];
    files.extend(region_figures(&robot, set.path())?);
    let files: Vec<PathBuf> = files.iter().map(|f| set.final_path(f)).collect();
    set.commit()?;
    let found = surfaces(&robot)?;
    let (rmin, rmax) = reachable_rho(&robot)?;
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
            o.push_str(&crate::output::json_text(&value));
        }
        Format::Text => {
            outln!(o, "poses without quasi-self-motion: ρ = |r_e − L̂3 u_e| on");
            for (s, r) in &found {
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
    crate::output::emit(&o)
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
                "pose": crate::output::pose_json(&pose),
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
            o.push_str(&crate::output::json_text(&value));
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
    crate::output::emit(&o)
}
