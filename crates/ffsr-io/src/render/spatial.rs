//! The figure of `ffsr plan` with a URDF robot: κ(t), the tracking errors, the base rotation
//! and the joint rates of a [`Tracking`].

use super::Rendered;
use crate::plot::{Figure, Panel, Series};
use anyhow::Result;
use ffsr::spatial::Tracking;
use nalgebra::UnitQuaternion;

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
    Figure::grid(
        vec![
            panel(
                "Singularity measure κ(t)",
                "κ",
                vec![Series::line("κ", series(&|x| x.kappa), 0)],
            ),
            panel(
                "Tracking error",
                "mm, mrad",
                vec![
                    Series::line("position (mm)", series(&|x| x.error_position * 1e3), 1),
                    Series::line("orientation (mrad)", series(&|x| x.error_orientation * 1e3), 2),
                ],
            ),
            panel(
                "Base rotation from its start",
                "deg",
                vec![Series::line(
                    "angle",
                    series(&|x| x.base.rotation.angle_to(&start).to_degrees()),
                    3,
                )],
            ),
            panel(
                "Joint rates",
                "°/s (prismatic m/s)",
                (0..scales.len())
                    .map(|i| {
                        Series::thin(format!("q{}", i + 1), series(&|x| x.rates[i] / scales[i]), i)
                    })
                    .collect(),
            ),
        ],
        2,
    )
}
