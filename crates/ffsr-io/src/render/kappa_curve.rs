//! The figure of `ffsr best-attitude --curve`: κ(φ0) at one pose, both elbow branches, the
//! optimum and (if given) the current configuration.

use super::Rendered;
use crate::plot::{Figure, Panel, Series, Style};
use anyhow::Result;
use ffsr::ik::Branch;
use ffsr::max_kappa::{KappaSample, Optimum};
use ffsr::{Pose, State};

/// Finest base-attitude step of the figure, degrees: the figure's cost is bounded by its
/// pixels, not by `--curve-step` (at most 3600 samples for a 900-pixel-wide figure).
pub const FIGURE_STEP_DEG: f64 = 0.1;

/// The rendered figure ([`figure`]) as `stem.png` / `stem.svg`.
pub fn render(
    stem: &str,
    pose: &Pose,
    samples: &[KappaSample],
    best: &Optimum,
    current: Option<(&State, f64)>,
) -> Result<Rendered> {
    super::render(stem, &figure(pose, samples, best, current))
}

/// κ(φ0) from `samples` ([`ffsr::max_kappa::kappa_curve`]) at `pose`, gaps where a branch does
/// not reach; the optimum `best` and the current configuration with its κ marked.
pub fn figure(
    pose: &Pose,
    samples: &[KappaSample],
    best: &Optimum,
    current: Option<(&State, f64)>,
) -> Figure {
    let branch_line = |b: Branch| -> Vec<(f64, f64)> {
        samples
            .iter()
            .filter(|s| s.branch == b)
            .map(|s| (s.base_attitude.to_degrees(), s.kappa.unwrap_or(f64::NAN)))
            .collect()
    };
    let wrap_deg = |rad: f64| ffsr::angle::wrap_pi(rad).to_degrees();
    let mut series = vec![
        Series::line("branch +1 (θ2 ≥ 0)", branch_line(Branch::Positive), 0),
        Series::line("branch −1 (θ2 ≤ 0)", branch_line(Branch::Negative), 1),
    ];
    if let Some((c, kappa)) = current {
        series.push(Series::points(
            "current configuration",
            vec![(wrap_deg(c.base_attitude), kappa)],
            7,
        ));
    }
    let mut star = Series::points(
        format!("max κ = {:.4} (branch {:+})", best.kappa, best.branch.sign()),
        vec![(wrap_deg(best.state.base_attitude), best.kappa)],
        2,
    );
    star.style = Style::Points(5);
    series.push(star);
    Figure::single(Panel {
        title: format!(
            "κ(φ0) at the pose ({:.3}°, {:.3} m, {:.3} m); gaps: unreachable",
            pose.attitude.to_degrees(),
            pose.x,
            pose.y
        ),
        x_label: "base attitude φ0 (°)".into(),
        y_label: "κ = |det J_g|".into(),
        series,
        x_range: Some((-180.0, 180.0)),
        // Head room for the legend above the maximum.
        y_range: Some((0.0, 1.3 * best.kappa)),
        ..Panel::default()
    })
}
