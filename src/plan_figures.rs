//! Figures of a plan, after the paper's Figs. 7–9: κ(t) with κ0, the θ1–θ2 joint trajectory
//! (over the singular surface, once `ffsr::singularity` is available), joint rates, end-effector
//! pose and pose errors, and for DLS the damping factors (Fig. 8b).

use crate::plot::{Figure, Panel, Series};
use ffsr::Robot;
use ffsr::planner::{Phase, Plan, Record, Scenario};

/// Most points drawn per series: plenty for a 1 000-pixel-wide panel, and it keeps the SVGs
/// small. Phase boundaries and the last record are always kept.
const MAX_POINTS: usize = 4000;

/// Figure file stems written for this plan.
pub fn figure_stems(plan: &Plan) -> Vec<&'static str> {
    let mut s = vec!["kappa", "joints", "rates", "pose"];
    if plan.method == "dls" {
        s.push("damping");
    }
    s
}

/// All figures of a plan, with their file stems.
pub fn figures(scenario: &Scenario, plan: &Plan) -> Vec<(String, Figure)> {
    let mut out = vec![
        ("kappa".to_string(), kappa_figure(plan)),
        ("joints".to_string(), joint_space_figure(&scenario.robot, plan)),
        ("rates".to_string(), rates_figure(plan)),
        ("pose".to_string(), pose_figure(plan)),
    ];
    if plan.method == "dls" {
        out.push(("damping".to_string(), damping_figure(plan)));
    }
    out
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
    let m = match plan.method {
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
    if let Some(k0) = plan.threshold {
        series.push(Series::thin(format!("κ0 = {k0}"), vec![(0.0, k0), (t_end, k0)], 6));
    }
    if let Some(t) = plan.singular_at {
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
    })
}

/// Singular curves `M(θ1, θ2) = 0` in degrees over the given ranges.
///
/// HOOK: the singular-surface module `ffsr::singularity` (branch `surface`) is not merged into
/// this build yet, so this draws nothing and [`joint_space_figure`] shows the trajectory alone.
/// Once it lands, return its zero curves here as `Series::points(.., 6)`.
pub fn singular_surface_series(
    _robot: &Robot,
    _theta1_deg: (f64, f64),
    _theta2_deg: (f64, f64),
) -> Vec<Series> {
    Vec::new()
}

/// The joint trajectory in the θ1–θ2 plane (Figs. 7b, 8c, 9b), over the singular surface.
pub fn joint_space_figure(robot: &Robot, plan: &Plan) -> Figure {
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
    let (xr, yr) = (pad(x0, x1), pad(y0, y1));
    let mut series = singular_surface_series(robot, xr, yr);
    let has_surface = !series.is_empty();
    series.extend(by_phase(plan, ["tracking", "reconfiguration"], 0, |q| {
        (q.joints[0].to_degrees(), q.joints[1].to_degrees())
    }));
    let first = &r[0];
    let last = r.last().expect("records");
    series.push(Series::points(
        "start S",
        vec![(first.joints[0].to_degrees(), first.joints[1].to_degrees())],
        2,
    ));
    series.push(Series::points(
        "end",
        vec![(last.joints[0].to_degrees(), last.joints[1].to_degrees())],
        7,
    ));
    let what = if has_surface {
        "Joint trajectory over the singular surface"
    } else {
        "Joint trajectory (θ1, θ2)"
    };
    Figure::single(Panel {
        title: title(plan, what),
        x_label: "θ1 (°)".into(),
        y_label: "θ2 (°)".into(),
        series,
        x_range: Some(xr),
        y_range: Some(yr),
    })
}

/// Joint rate commands (Figs. 7c, 8d, 9d), with the joint-rate limit.
pub fn rates_figure(plan: &Plan) -> Figure {
    let mut series: Vec<Series> = (0..3)
        .map(|j| {
            line(plan, &format!("joint {}", j + 1), [0, 2, 4][j], |r| {
                (r.t, r.rates[j].to_degrees())
            })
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
    })
}
