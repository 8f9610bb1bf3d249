//! Figures of a plan, after the paper's Figs. 7–9: κ(t) with κ0, the θ1–θ2 joint trajectory
//! over the singular surface, joint rates, end-effector pose and pose errors, and for DLS the
//! damping factors (Fig. 8b).
//!
//! The singular surface drawn under the joint trajectory is an input ([`figures`]): it does
//! not depend on the plan, so a caller drawing several plans of one robot computes it once.

use super::Rendered;
use crate::plot::{Figure, Panel, Series};
use anyhow::Result;
use ffsr::planner::{Method, Phase, Plan, Record};
use ffsr::singularity::Surface;

/// Most points drawn per series: plenty for a 1 000-pixel-wide panel, and it keeps the SVGs
/// small. Phase boundaries and the last record are always kept.
const MAX_POINTS: usize = 4000;

/// Figure file stems written for this plan.
pub fn figure_stems(plan: &Plan) -> Vec<&'static str> {
    let mut s = vec!["kappa", "joints", "rates", "pose"];
    if matches!(plan.method, Method::Dls(_)) {
        s.push("damping");
    }
    s
}

/// All figures of a plan, with their file stems ([`figure_stems`]); `surface`: the singular
/// surface of the plan's robot for the joint-space figure ([`joint_space_figure`]).
pub fn figures(plan: &Plan, surface: Option<&Surface>) -> Vec<(&'static str, Figure)> {
    let mut out = vec![
        ("kappa", kappa_figure(plan)),
        ("joints", joint_space_figure(plan, surface)),
        ("rates", rates_figure(plan)),
        ("pose", pose_figure(plan)),
    ];
    if matches!(plan.method, Method::Dls(_)) {
        out.push(("damping", damping_figure(plan)));
    }
    out
}

/// The figures of a plan ([`figures`]) rendered, in the order of [`figure_stems`].
pub fn render(plan: &Plan, surface: Option<&Surface>) -> Result<Vec<Rendered>> {
    super::render_all(&figures(plan, surface))
}

/// Indices of the records to draw.
fn decimated(records: &[Record]) -> Vec<usize> {
    let n = records.len();
    let stride = n.div_ceil(MAX_POINTS).max(1);
    (0..n)
        .filter(|&i| {
            i % stride == 0
                || i + 1 == n
                || (i > 0 && records[i - 1].phase != records[i].phase)
                || (i + 1 < n && records[i + 1].phase != records[i].phase)
        })
        .collect()
}

/// Whether record `i` belongs to a drawn segment of `phase` (boundary records belong to both
/// neighbouring segments, so the segments join).
fn in_phase(records: &[Record], i: usize, phase: Phase) -> bool {
    records[i].phase == phase
        || (i > 0 && records[i - 1].phase == phase)
        || (i + 1 < records.len() && records[i + 1].phase == phase)
}

/// A y range over the finite values of `series` with room above the data for the legend.
fn with_headroom(series: &[Series]) -> (f64, f64) {
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).filter(|v| v.is_finite());
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = if hi - lo > 1e-300 { hi - lo } else { 1e-12_f64.max(hi.abs() * 1e-6) };
    (lo - 0.04 * span, hi + 0.3 * span)
}

/// One value per record split by phase: tracking and reconfiguration series (NaN gaps).
/// `labels` are the legend entries of the two phases.
fn by_phase(
    plan: &Plan,
    labels: [&str; 2],
    color: usize,
    f: impl Fn(&Record) -> (f64, f64),
) -> Vec<Series> {
    let r = &plan.records;
    let idx = decimated(r);
    let pts = |phase: Phase| -> Vec<(f64, f64)> {
        idx.iter()
            .map(|&i| if in_phase(r, i, phase) { f(&r[i]) } else { (f64::NAN, f64::NAN) })
            .collect()
    };
    let has_reconfig = r.iter().any(|x| x.phase == Phase::Reconfigure);
    let mut out =
        vec![Series::line(if has_reconfig { labels[0] } else { "" }, pts(Phase::Track), color)];
    if has_reconfig {
        out.push(Series::line(labels[1], pts(Phase::Reconfigure), 1));
    }
    out
}

fn line(plan: &Plan, label: &str, color: usize, f: impl Fn(&Record) -> (f64, f64)) -> Series {
    let r = &plan.records;
    Series::line(label, decimated(r).into_iter().map(|i| f(&r[i])).collect(), color)
}

fn title(plan: &Plan, what: &str) -> String {
    let m = match plan.method.name() {
        "none" => "plain RMRC",
        "dls" => "robust pseudo-inverse (DLS)",
        _ => "quasi-self-motion",
    };
    format!("{what} — {m}")
}

/// κ(t) with the threshold κ0 (Figs. 7a, 8a, 9a); reconfigurations in a second colour.
pub fn kappa_figure(plan: &Plan) -> Figure {
    let mut series = by_phase(plan, ["κ, tracking", "κ, reconfiguration"], 0, |r| (r.t, r.kappa));
    let t_end = plan.total_time();
    if let Some(k0) = plan.threshold() {
        series.push(Series::thin(format!("κ0 = {k0}"), vec![(0.0, k0), (t_end, k0)], 6));
    }
    if let Some(t) = plan.singular_at() {
        let k = plan.records.last().map(|r| r.kappa).unwrap_or(0.0);
        series.push(Series::points(format!("singular stop, t = {t:.3} s"), vec![(t, k)], 3));
    }
    let y_max = plan.records.iter().map(|r| r.kappa).fold(0.0, f64::max) * 1.3;
    Figure::single(Panel {
        title: title(plan, "Singularity measure κ(t)"),
        x_label: "t (s)".into(),
        y_label: "κ = |det J_g|".into(),
        series,
        x_range: Some((0.0, t_end.max(1e-9))),
        y_range: Some((0.0, y_max.max(1e-9))),
        ..Panel::default()
    })
}

/// The parts of a polyline inside the box `xr × yr`, separated by NaN points (plotters clamps
/// points outside the chart to its edges instead of clipping, so we clip: Liang–Barsky).
fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut pen_at: Option<(f64, f64)> = None;
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut inside = true;
        for (p, q) in [(-dx, x0 - xr.0), (dx, xr.1 - x0), (-dy, y0 - yr.0), (dy, yr.1 - y0)] {
            if p == 0.0 {
                if q < 0.0 {
                    inside = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !inside || t0 > t1 {
            pen_at = None;
            continue;
        }
        let a = (x0 + t0 * dx, y0 + t0 * dy);
        let b = (x0 + t1 * dx, y0 + t1 * dy);
        if pen_at != Some(a) {
            if !out.is_empty() {
                out.push((f64::NAN, f64::NAN));
            }
            out.push(a);
        }
        out.push(b);
        pen_at = if t1 < 1.0 { None } else { Some(b) };
    }
    out
}

/// Most 360° × 360° copies of the singular surface drawn in one panel. The cost of the figure
/// is then bounded by its size, not by the range of the data (a diverging trajectory may span
/// 1e17°; one copy is then a dot, so more would only cost time and memory).
pub const MAX_SURFACE_TILES: usize = 36;

/// Singular curves `M(θ1, θ2) = 0` (any θ3; [`ffsr::singularity`]) in degrees inside the box
/// `θ1 ∈ theta1_deg`, `θ2 ∈ theta2_deg`, repeated by multiples of 360° (the surface is
/// 2π-periodic and a trajectory need not stay in [−180°, 180°]) — at most
/// [`MAX_SURFACE_TILES`] copies; a wider box gets the copy at the origin only.
pub fn singular_surface_series(
    surface: &Surface,
    theta1_deg: (f64, f64),
    theta2_deg: (f64, f64),
) -> Vec<Series> {
    // Periods k with [−180 + 360k, 180 + 360k] meeting the range (in f64: the range may be
    // huge; `as i64` saturates).
    let periods = |(lo, hi): (f64, f64)| {
        let first = ((lo - 180.0) / 360.0).ceil();
        let last = ((hi + 180.0) / 360.0).floor();
        (first, last)
    };
    let ((a1, b1), (a2, b2)) = (periods(theta1_deg), periods(theta2_deg));
    let tiles = (b1 - a1 + 1.0).max(0.0) * (b2 - a2 + 1.0).max(0.0);
    let (r1, r2) = if tiles.is_finite() && tiles <= MAX_SURFACE_TILES as f64 {
        (a1 as i64..=b1 as i64, a2 as i64..=b2 as i64)
    } else {
        (0..=0, 0..=0)
    };
    let mut out = Vec::new();
    for k1 in r1 {
        for k2 in r2.clone() {
            let (o1, o2) = (360.0 * k1 as f64, 360.0 * k2 as f64);
            for b in &surface.branches {
                let pts: Vec<(f64, f64)> =
                    b.iter().map(|p| (p.0.to_degrees() + o1, p.1.to_degrees() + o2)).collect();
                let clipped = clip_polyline(&pts, theta1_deg, theta2_deg);
                if !clipped.is_empty() {
                    let label = if out.is_empty() { "singular surface M = 0" } else { "" };
                    out.push(Series::line(label, clipped, 6));
                }
            }
        }
    }
    out
}

/// One θ1–θ2 panel: surface, trajectory by phase, start and end.
/// The view is `xr × yr`; the surface is drawn inside `clip` (a part of the view).
fn joint_panel(
    plan: &Plan,
    surface: Option<&Surface>,
    (xr, yr): ((f64, f64), (f64, f64)),
    clip: ((f64, f64), (f64, f64)),
    title: String,
) -> Panel {
    let r = &plan.records;
    let mut series =
        surface.map(|s| singular_surface_series(s, clip.0, clip.1)).unwrap_or_default();
    let mut traj = by_phase(plan, ["tracking", "reconfiguration"], 0, |q| {
        (q.joints[0].to_degrees(), q.joints[1].to_degrees())
    });
    if traj.len() == 1 {
        traj[0].label = "trajectory".into();
    }
    series.extend(traj);
    let deg = |q: &Record| (q.joints[0].to_degrees(), q.joints[1].to_degrees());
    series.push(Series::points("start S", vec![deg(&r[0])], 2));
    series.push(Series::points("end", vec![deg(r.last().expect("records"))], 7));
    Panel {
        title,
        x_label: "θ1 (°)".into(),
        y_label: "θ2 (°)".into(),
        series,
        x_range: Some(xr),
        y_range: Some(yr),
        ..Panel::default()
    }
}

/// The joint trajectory in the θ1–θ2 plane over the singular surface (Figs. 7b, 8c, 9b–c):
/// the whole torus [−180°, 180°]² (widened if the trajectory leaves it) and a close-up.
/// `surface`: the singular surface of the plan's robot (`None`: the trajectory alone, e.g.
/// when the surface could not be computed).
pub fn joint_space_figure(plan: &Plan, surface: Option<&Surface>) -> Figure {
    let r = &plan.records;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for rec in r {
        let (a, b) = (rec.joints[0].to_degrees(), rec.joints[1].to_degrees());
        x0 = x0.min(a);
        x1 = x1.max(a);
        y0 = y0.min(b);
        y1 = y1.max(b);
    }
    let pad = |lo: f64, hi: f64| {
        let p = 0.08 * (hi - lo).max(1.0);
        (lo - p, hi + p)
    };
    let (xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    // Room above the trajectory for the legend.
    yr.1 += 0.3 * (yr.1 - yr.0);
    // The torus [−180°, 180°]² (or wider if the trajectory leaves it), with room on top for
    // the legend; the surface is drawn on the torus part only.
    let full = ((x0.min(-180.0), x1.max(180.0)), (y0.min(-180.0), y1.max(180.0)));
    let full_view = (full.0, (full.1.0, full.1.1 + 0.3 * (full.1.1 - full.1.0)));
    let what = if surface.is_some() { "over the singular surface" } else { "(θ1, θ2)" };
    let panels = vec![
        joint_panel(
            plan,
            surface,
            full_view,
            full,
            title(plan, &format!("Joint trajectory {what}")),
        ),
        joint_panel(plan, surface, (xr, yr), (xr, yr), "Close-up".into()),
    ];
    let mut fig = Figure::grid(panels, 2);
    fig.size = (1600, 680);
    fig
}

/// Joint rate commands (Figs. 7c, 8d, 9d), with the joint-rate limit.
pub fn rates_figure(plan: &Plan) -> Figure {
    let n = plan.records.first().map_or(0, |r| r.rates.len());
    let mut series: Vec<Series> = (0..n)
        .map(|j| {
            // (The first three joints keep the paper figures' colours.)
            let colour = [0, 2, 4, 1, 3, 5, 6, 7][j % 8];
            line(plan, &format!("joint {}", j + 1), colour, |r| (r.t, r.rates[j].to_degrees()))
        })
        .collect();
    let t_end = plan.total_time();
    let lim = plan.options.max_joint_rate.to_degrees();
    let peak = plan.max_joint_rate().to_degrees();
    // The limit lines only where they fit the scale of the data (a blow-up of thousands of °/s
    // would flatten everything else).
    if peak < 4.0 * lim {
        series.push(Series::thin(format!("±{lim} °/s limit"), vec![(0.0, lim), (t_end, lim)], 6));
        series.push(Series::thin("", vec![(0.0, -lim), (t_end, -lim)], 6));
    }
    let y_range = Some(with_headroom(&series));
    Figure::single(Panel {
        title: title(plan, "Joint angular velocity commands"),
        x_label: "t (s)".into(),
        y_label: "joint rate (°/s)".into(),
        series,
        x_range: Some((0.0, t_end.max(1e-9))),
        y_range,
        ..Panel::default()
    })
}

/// Actual value, desired value and error of one pose coordinate of a record.
type Coordinate = fn(&Record) -> (f64, f64, f64);

/// End-effector pose, actual vs desired, and its errors (Figs. 8e–f, 9e–f).
pub fn pose_figure(plan: &Plan) -> Figure {
    let t_end = plan.total_time().max(1e-9);
    let coords: [(&str, &str, Coordinate); 3] = [
        ("φ_e", "°", |r| {
            (r.pose.attitude.to_degrees(), r.desired.attitude.to_degrees(), r.error[0].to_degrees())
        }),
        ("x_e", "m", |r| (r.pose.x, r.desired.x, r.error[1])),
        ("y_e", "m", |r| (r.pose.y, r.desired.y, r.error[2])),
    ];
    let mut panels = Vec::new();
    for (name, unit, f) in coords {
        let series = vec![
            line(plan, "desired", 6, |r| (r.t, f(r).1)),
            line(plan, "actual", 0, |r| (r.t, f(r).0)),
        ];
        panels.push(Panel {
            title: format!("{name}: actual and desired"),
            x_label: "t (s)".into(),
            y_label: format!("{name} ({unit})"),
            y_range: Some(with_headroom(&series)),
            series,
            x_range: Some((0.0, t_end)),
            ..Panel::default()
        });
    }
    for (name, unit, f) in coords {
        let series = by_phase(plan, ["tracking", "reconfiguration"], 0, |r| (r.t, f(r).2));
        panels.push(Panel {
            title: format!("{name} error (actual − desired)"),
            x_label: "t (s)".into(),
            y_label: format!("error ({unit})"),
            y_range: Some(with_headroom(&series)),
            series,
            x_range: Some((0.0, t_end)),
            ..Panel::default()
        });
    }
    let mut fig = Figure::grid(panels, 3);
    fig.size = (1680, 860);
    fig
}

/// DLS damping factors `λ_i²(t)` (Fig. 8b).
pub fn damping_figure(plan: &Plan) -> Figure {
    let names = ["λ1² (φ_e)", "λ2² (x)", "λ3² (y)"];
    let series: Vec<Series> =
        (0..3).map(|i| line(plan, names[i], [0, 2, 4][i], |r| (r.t, r.damping[i]))).collect();
    Figure::single(Panel {
        title: title(plan, "Damping factors (Eq. 40)"),
        x_label: "t (s)".into(),
        y_label: "λ² (rad², m²)".into(),
        y_range: Some(with_headroom(&series)),
        series,
        x_range: Some((0.0, plan.total_time().max(1e-9))),
        ..Panel::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_copies_are_bounded_by_the_figure_not_the_data_range() {
        let opts = ffsr::singularity::SurfaceOptions::default();
        let surface = ffsr::singularity::singular_surface(&ffsr::Robot::paper(), &opts, None)
            .expect("the paper robot has three links");
        let points = |series: &[Series]| series.iter().map(|s| s.points.len()).sum::<usize>();
        let one = points(&singular_surface_series(&surface, (-180.0, 180.0), (-180.0, 180.0)));
        assert!(one > 0);
        // Three periods per axis: nine copies.
        let nine = points(&singular_surface_series(&surface, (-540.0, 540.0), (-540.0, 540.0)));
        assert!(nine > 5 * one && nine < 12 * one, "{one} {nine}");
        // A diverged trajectory spanning 1e17°: one copy, not 1e29.
        let huge = singular_surface_series(&surface, (-1e17, 1e17), (-1e17, 1e17));
        assert!(points(&huge) <= one + 16, "{} points", points(&huge));
    }
}
