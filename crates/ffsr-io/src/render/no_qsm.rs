//! The figure of the end-effector poses without quasi-self-motion (paper Sec. 5.3.3, Fig. 5).

use super::Rendered;
use crate::plot::{Figure, Panel, Series};
use anyhow::Result;
use ffsr::no_qsm::Surface;
use std::f64::consts::{PI, TAU};

/// Stem of the figure.
pub const STEM: &str = "no_qsm_region";

/// The rendered figure ([`figure`]).
pub fn render(l3: f64, found: &[(Surface, f64)], rho: (f64, f64)) -> Result<Rendered> {
    super::render(STEM, &figure(l3, found, rho))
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

/// Like the paper's Fig. 5, the no-QSM surfaces (a) in the `x–y` slice `φ_e = 0`, (b)
/// projected on `x–y`, (c) on `x–φ_e`, (d) on `y–φ_e`, with the unreachable region shaded.
/// `l3` is the virtual length `L̂3` (m), `found` the surfaces with their radii `ρ` (m)
/// ([`ffsr::no_qsm::surfaces`]), `rho` the reachable range of `ρ` (m,
/// [`ffsr::no_qsm::reachable_rho`]).
pub fn figure(l3: f64, found: &[(Surface, f64)], (rmin, rmax): (f64, f64)) -> Figure {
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
        for &(s, r) in found {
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
        for &(s, r) in found {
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
        for &(s, r) in found {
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
    fig
}
