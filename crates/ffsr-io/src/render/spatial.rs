//! The figure of `ffsr plan` with a URDF robot: κ(t), the tracking errors, the base rotation
//! and the joint rates of a [`Tracking`]. With reconfigurations (`qsm`, `lookahead`) κ and
//! the base rotation are drawn in a second colour during each loop, the tracking error only
//! while tracking (a loop leaves the path on purpose), and every loop is marked by a band.

use super::Rendered;
use crate::plot::{Figure, Panel, Series};
use anyhow::Result;
use ffsr::planner::Phase;
use ffsr::spatial::{Tracking, TrackingRecord};
use nalgebra::UnitQuaternion;

/// Points of the records in `phase` (NaN gaps elsewhere, so each phase draws as its own
/// pieces).
fn in_phase(
    r: &[TrackingRecord],
    phase: Phase,
    f: &dyn Fn(&TrackingRecord) -> f64,
) -> Vec<(f64, f64)> {
    r.iter().map(|x| if x.phase == phase { (x.t, f(x)) } else { (f64::NAN, f64::NAN) }).collect()
}

/// The loops of `plan` as bands from `lo` to `hi` (one closed polygon each).
fn loop_bands(plan: &Tracking, lo: f64, hi: f64) -> Vec<Series> {
    plan.reconfigurations
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let band = vec![(c.t_start, lo), (c.t_end, lo), (c.t_end, hi), (c.t_start, hi)];
            Series::fill(if i == 0 { "reconfiguration" } else { "" }, band, 7)
        })
        .collect()
}

/// Stem of the figure.
pub const STEM: &str = "tracking";

/// The rendered figure ([`figure`]); `scales` divide each joint's rate for display (rad → °
/// for a revolute joint, 1 for a prismatic one).
pub fn render(plan: &Tracking, method: &str, scales: &[f64]) -> Result<Rendered> {
    super::render(STEM, &figure(plan, method, scales))
}

/// κ(t), the tracking errors and the base rotation, one panel each.
pub fn figure(plan: &Tracking, method: &str, scales: &[f64]) -> Figure {
    let r = &plan.records;
    let series = |f: &dyn Fn(&ffsr::spatial::TrackingRecord) -> f64| -> Vec<(f64, f64)> {
        r.iter().map(|x| (x.t, f(x))).collect()
    };
    let start = r.first().map(|x| x.base.rotation).unwrap_or_else(UnitQuaternion::identity);
    let panel = |title: &str, y: &str, s: Vec<Series>| Panel {
        title: format!("{title} ({method})"),
        x_label: "t (s)".into(),
        y_label: y.into(),
        series: s,
        ..Panel::default()
    };
    let loops = !plan.reconfigurations.is_empty();
    let top = |f: &dyn Fn(&TrackingRecord) -> f64| {
        r.iter().map(f).filter(|v| v.is_finite()).fold(0.0, f64::max)
    };
    let split = |label: &str, f: &dyn Fn(&TrackingRecord) -> f64, color: usize| -> Vec<Series> {
        if !loops {
            return vec![Series::line(label, series(f), color)];
        }
        let mut out = loop_bands(plan, 0.0, top(f));
        out.push(Series::line(format!("{label}, tracking"), in_phase(r, Phase::Track, f), color));
        out.push(Series::line(
            format!("{label}, reconfiguration"),
            in_phase(r, Phase::Reconfigure, f),
            1,
        ));
        out
    };
    let kappa: &dyn Fn(&TrackingRecord) -> f64 = &|x| x.kappa;
    let turn: &dyn Fn(&TrackingRecord) -> f64 = &|x| x.base.rotation.angle_to(&start).to_degrees();
    // Exact tracking errors are of order 1e-12: the unit follows the largest one.
    let worst = plan.max_error_position().max(plan.max_error_orientation());
    let (scale, unit_p, unit_r, y_label) = if worst < 1e-6 {
        (1e9, "position (nm)", "orientation (nrad)", "nm, nrad")
    } else {
        (1e3, "position (mm)", "orientation (mrad)", "mm, mrad")
    };
    let err_p = |x: &TrackingRecord| x.error_position * scale;
    let err_r = |x: &TrackingRecord| x.error_orientation * scale;
    // Only the tracking records (all of them without reconfigurations).
    let errors = vec![
        Series::line(unit_p, in_phase(r, Phase::Track, &err_p), 1),
        Series::line(unit_r, in_phase(r, Phase::Track, &err_r), 2),
    ];
    let peak =
        (0..scales.len()).map(|i| top(&|x| (x.rates[i] / scales[i]).abs())).fold(0.0, f64::max);
    let mut rates = loop_bands(plan, -peak, peak);
    rates.extend(
        (0..scales.len())
            .map(|i| Series::thin(format!("q{}", i + 1), series(&|x| x.rates[i] / scales[i]), i)),
    );
    Figure::grid(
        vec![
            panel("Singularity measure κ(t)", "κ", split("κ", kappa, 0)),
            panel(
                if loops { "Tracking error (tracking phases)" } else { "Tracking error" },
                y_label,
                errors,
            ),
            panel("Base rotation from its start", "deg", split("angle", turn, 3)),
            panel("Joint rates", "°/s (prismatic m/s)", rates),
        ],
        2,
    )
}
