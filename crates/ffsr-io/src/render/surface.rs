//! Figures of the singular surface `M(θ1, θ2) = 0` × all `θ3` (paper Fig. 2): the θ1–θ2 view
//! and a 3-D view of the joint-space cube.

use super::Rendered;
use crate::plot::{Figure, Panel, Series, Style};
use anyhow::Result;
use ffsr::singularity::Surface;

/// Stems of the figures [`figures`] draws.
pub const STEMS: [&str; 2] = ["surface", "surface_3d"];

/// The figures of a computed surface: `surface` (θ1–θ2 view, Fig. 2b) and `surface_3d`
/// (Fig. 2a).
pub fn figures(surface: &Surface) -> Result<Vec<Rendered>> {
    super::render_all(&[
        (STEMS[0], surface_figure(surface)),
        (STEMS[1], surface_3d_figure(surface)),
    ])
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
