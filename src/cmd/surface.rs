//! `ffsr surface`: the singular surface `M(θ1, θ2) = 0` × all `θ3` (paper Sec. 4, Fig. 2).

use crate::plot::{Figure, Panel, Series, Style};
use crate::robot_file::load_robot;
use crate::{Format, RobotArg};
use anyhow::Result;
use clap::Args;
use ffsr::singularity::{Surface, SurfaceOptions, singular_surface};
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
    let step = crate::args::step_deg(args.step, min, 180.0, "--step")?;
    let robot = load_robot(args.robot.robot.as_deref())?;
    robot.require_three_links()?;
    let set = crate::output::OutputSet::new(&args.out, "--out")?;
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
    let surface = singular_surface(&robot, &opts, Some(&report))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let files = write_outputs(&surface, set.path())?;
    let files: Vec<PathBuf> = files.iter().map(|f| set.final_path(f)).collect();
    set.commit()?;
    let c = surface.function.coefficients();
    crate::output::ensure_finite("the surface coefficients", c)?;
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
            o.push_str(&crate::output::json_text(&value));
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
    crate::output::emit(&o)
}

/// Writes `dir/surface.csv` and the figures `surface` (θ1–θ2 view) and `surface_3d`; returns
/// the files written. Reusable by other commands (e.g. a demo).
pub fn write_outputs(surface: &Surface, dir: &Path) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    let csv = dir.join("surface.csv");
    crate::output::write_atomic(&csv, surface_csv(surface).as_bytes())?;
    crate::plot::save(&surface_figure(surface), dir, "surface")?;
    crate::plot::save(&surface_3d_figure(surface), dir, "surface_3d")?;
    let mut files = vec![csv];
    for stem in ["surface", "surface_3d"] {
        files.push(dir.join(format!("{stem}.png")));
        files.push(dir.join(format!("{stem}.svg")));
    }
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

/// Roots drawn as dots only up to this many (beyond, they hide the traced lines).
const MAX_DOTS: usize = 2000;

/// The θ1–θ2 view (Fig. 2b): traced branches as lines, sweep roots as dots, degrees.
pub fn surface_figure(surface: &Surface) -> Figure {
    let deg = |p: &(f64, f64)| (p.0.to_degrees(), p.1.to_degrees());
    let mut series = Vec::new();
    // Dots first, so the traced lines stay visible on top of them.
    if surface.roots.len() <= MAX_DOTS {
        series.push(Series::points(
            format!("sweep roots ({}° step)", fmt_deg(surface.step)),
            surface.roots.iter().map(deg).collect(),
            1,
        ));
    }
    series.extend(surface.branches.iter().enumerate().map(|(i, b)| {
        let label = if i == 0 { "M(θ1, θ2) = 0, traced" } else { "" };
        Series::line(label, b.iter().map(deg).collect(), 0)
    }));
    let panel = Panel {
        title: "Singular surface in joint space, θ1–θ2 view (any θ3)".into(),
        x_label: "θ1 (deg)".into(),
        y_label: "θ2 (deg)".into(),
        series,
        x_range: Some((-180.0, 180.0)),
        y_range: Some((-180.0, 180.0)),
        ..Panel::default()
    };
    Figure { size: (760, 720), ..Figure::single(panel) }
}

fn fmt_deg(rad: f64) -> String {
    let s = format!("{:.6}", rad.to_degrees());
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Orthographic view of the joint-space cube `[−180°, 180°]³`, azimuth `A`, elevation `E`.
struct View {
    a: (f64, f64),
    e: (f64, f64),
}

impl View {
    fn new() -> View {
        View { a: 35f64.to_radians().sin_cos(), e: 24f64.to_radians().sin_cos() }
    }
    /// Screen point of `(θ1, θ2, θ3)` in units of 180°.
    fn project(&self, p: [f64; 3]) -> (f64, f64) {
        let ((sa, ca), (se, ce)) = (self.a, self.e);
        (p[0] * ca - p[1] * sa, (p[0] * sa + p[1] * ca) * se + p[2] * ce)
    }
    /// Distance towards the viewer (larger is nearer).
    fn depth(&self, p: [f64; 3]) -> f64 {
        let ((sa, ca), (se, ce)) = (self.a, self.e);
        -p[0] * sa * ce - p[1] * ca * ce + p[2] * se
    }
    fn toward_viewer(&self) -> [f64; 3] {
        let ((sa, ca), (se, ce)) = (self.a, self.e);
        [-sa * ce, -ca * ce, se]
    }
}

/// A 3-D-like view (Fig. 2a): the curves `M = 0` extruded along θ3 over `[−180°, 180°]`, as
/// shaded quads sorted far to near, inside the wireframe of the joint-space cube.
pub fn surface_3d_figure(surface: &Surface) -> Figure {
    let v = View::new();
    let unit = |a: f64| a / std::f64::consts::PI; // rad → units of 180°
    let mut series: Vec<Series> = Vec::new();
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            let s = |b: usize| if i & b != 0 { 1.0 } else { -1.0 };
            [s(1), s(2), s(4)]
        })
        .collect();
    let edges: Vec<([f64; 3], [f64; 3])> = (0..8)
        .flat_map(|i| [1, 2, 4].map(|b| (i, i | b)))
        .filter(|&(i, j)| i != j)
        .map(|(i, j)| (corners[i], corners[j]))
        .collect();
    let far = corners.iter().copied().min_by(|p, q| v.depth(*p).total_cmp(&v.depth(*q)));
    let far = far.expect("eight corners");
    let edge = |(p, q): ([f64; 3], [f64; 3])| Series {
        label: String::new(),
        points: vec![v.project(p), v.project(q)],
        style: Style::Thin,
        color: 6,
    };
    // Back edges (through the farthest corner) behind the surface, the others in front.
    let (back, front): (Vec<_>, Vec<_>) =
        edges.into_iter().partition(|(p, q)| *p == far || *q == far);
    series.extend(back.into_iter().map(edge));

    // Quads between consecutive branch points about 2° apart, full θ3 height.
    let light = {
        let l = [-0.45f64, -0.75, 0.5];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        [l[0] / n, l[1] / n, l[2] / n]
    };
    let eye = v.toward_viewer();
    let mut quads: Vec<(f64, Series, [Series; 2])> = Vec::new();
    for b in &surface.branches {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for &(a, c) in b {
            let p = (unit(a), unit(c));
            if pts.last().is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) >= 2.0 / 180.0) {
                pts.push(p);
            }
        }
        if let Some(&last) = b.last() {
            let last = (unit(last.0), unit(last.1));
            if pts.last() != Some(&last) {
                pts.push(last);
            }
        }
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let len = dx.hypot(dy);
            if len == 0.0 {
                continue;
            }
            let mut n = [dy / len, -dx / len, 0.0];
            if n[0] * eye[0] + n[1] * eye[1] < 0.0 {
                n = [-n[0], -n[1], 0.0];
            }
            let lit = (n[0] * light[0] + n[1] * light[1]).max(0.0);
            let lightness = (15.0 + 60.0 * (1.0 - lit)).round() as u8;
            let pts3 = [[p.0, p.1, -1.0], [q.0, q.1, -1.0], [q.0, q.1, 1.0], [p.0, p.1, 1.0]];
            let depth = v.depth([0.5 * (p.0 + q.0), 0.5 * (p.1 + q.1), 0.0]);
            let quad = Series {
                label: String::new(),
                points: pts3.iter().map(|&r| v.project(r)).collect(),
                style: Style::Shaded(lightness),
                color: 0,
            };
            let rim = |z: f64| {
                Series::line("", vec![v.project([p.0, p.1, z]), v.project([q.0, q.1, z])], 0)
            };
            quads.push((depth, quad, [rim(-1.0), rim(1.0)]));
        }
    }
    quads.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, quad, rims) in quads {
        series.push(quad);
        series.extend(rims);
    }
    series.extend(front.into_iter().map(edge));

    // Axes: ticks along the three edges through the nearest-bottom and left corners.
    let text = |label: &str, p: [f64; 3], size: u32| Series {
        label: label.into(),
        points: vec![v.project(p)],
        style: Style::Text(size),
        color: 7,
    };
    let off = 0.16;
    for t in [-180.0, -90.0, 0.0, 90.0, 180.0] {
        let u = t / 180.0;
        let lbl = format!("{t}");
        series.push(text(&lbl, [u, -1.0 - off, -1.0 - off], 12));
        series.push(text(&lbl, [-1.0 - off, u, -1.0 - off], 12));
        series.push(text(&lbl, [-1.0 - 0.7 * off, 1.0 + 0.7 * off, u], 12));
    }
    series.push(text("θ1 (deg)", [0.2, -1.0 - 3.0 * off, -1.0 - 3.0 * off], 15));
    series.push(text("θ2 (deg)", [-1.0 - 3.0 * off, 0.2, -1.0 - 3.0 * off], 15));
    series.push(text("θ3 (deg)", [-1.0 - 2.2 * off, 1.0 + 2.2 * off, 1.18], 15));

    // Ranges enclosing the cube and labels, with the aspect of the drawing area.
    let (w, h) = (820u32, 760u32);
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = xs;
    for s in &series {
        for p in &s.points {
            xs = (xs.0.min(p.0), xs.1.max(p.0));
            ys = (ys.0.min(p.1), ys.1.max(p.1));
        }
    }
    let pad = 0.12;
    let (xs, ys) = ((xs.0 - pad, xs.1 + pad), (ys.0 - pad, ys.1 + pad));
    let (pw, ph) = (f64::from(w - 24), f64::from(h - 60));
    let scale = ((xs.1 - xs.0) / pw).max((ys.1 - ys.0) / ph);
    let (cx, cy) = (0.5 * (xs.0 + xs.1), 0.5 * (ys.0 + ys.1));
    let panel = Panel {
        title: "Singular surface in joint space, 3-D view (M(θ1, θ2) = 0 for every θ3)".into(),
        series,
        x_range: Some((cx - 0.5 * pw * scale, cx + 0.5 * pw * scale)),
        y_range: Some((cy - 0.5 * ph * scale, cy + 0.5 * ph * scale)),
        hide_axes: true,
        ..Panel::default()
    };
    Figure { size: (w, h), ..Figure::single(panel) }
}
