//! The figure of the feasible start attitudes of a path (`feasible`):
//! (a) the smallest κ over the path and (b) the first path time with κ < κ0, against the start
//! base attitude, both branches, with the current state and the look-ahead start marked.

use super::Rendered;
use crate::plot::{Figure, Panel, Series, Style};
use anyhow::Result;
use ffsr::ik::Branch;
use ffsr::planner::{FeasibleAttitudes, Scenario, StartChoice};

/// Stem of the figure.
pub const STEM: &str = "feasible";

/// The rendered figure ([`figure`]).
pub fn render(scenario: &Scenario, f: &FeasibleAttitudes) -> Result<Rendered> {
    super::render(STEM, &figure(scenario, f))
}

/// The figure: (a) the smallest κ over the path and (b) the first path time with κ < κ0
/// (drawn at the path's end where never), against the start attitude, both branches, the κ0
/// line, the current state and lookahead's chosen start marked.
pub fn figure(scenario: &Scenario, f: &FeasibleAttitudes) -> Figure {
    let duration = scenario.path.duration();
    let line = |b: Branch, y: &dyn Fn(&ffsr::planner::FeasibleSample) -> f64| {
        let mut pts = Vec::new();
        let mut prev: Option<f64> = None;
        for s in f.samples.iter().filter(|s| s.branch == b) {
            // A jump between arcs breaks the line.
            if prev.is_some_and(|p| s.base_attitude - p > 2.0 * f.step) {
                pts.push((f64::NAN, f64::NAN));
            }
            prev = Some(s.base_attitude);
            pts.push((s.base_attitude.to_degrees(), y(s)));
        }
        pts
    };
    let x_range = {
        let lo = f.arcs.iter().map(|a| a.start).fold(f64::INFINITY, f64::min);
        let hi = f.arcs.iter().map(|a| a.end()).fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi > lo { Some((lo.to_degrees(), hi.to_degrees())) } else { None }
    };
    let marks = |y: &dyn Fn(&StartChoice) -> f64| {
        let mut cur = Series::points(
            format!("current state (branch {:+})", f.current.branch.sign()),
            vec![(f.current.base_attitude.to_degrees(), y(&f.current))],
            7,
        );
        cur.style = Style::Points(5);
        let mut chosen = Series::points(
            format!(
                "lookahead start (branch {:+}, min κ {:.4})",
                f.chosen.branch.sign(),
                f.chosen.sample.min_kappa
            ),
            vec![(f.chosen.base_attitude.to_degrees(), y(&f.chosen))],
            2,
        );
        chosen.style = Style::Points(6);
        vec![cur, chosen]
    };
    let k_max = f.samples.iter().map(|s| s.min_kappa).fold(f.threshold, f64::max);
    let (x0, x1) = x_range.unwrap_or((-180.0, 180.0));
    let mut kappa = vec![
        Series::line("branch +1 (θ2 ≥ 0)", line(Branch::Positive, &|s| s.min_kappa), 0),
        Series::line("branch −1 (θ2 ≤ 0)", line(Branch::Negative, &|s| s.min_kappa), 1),
        Series::thin(
            format!("κ0 = {}", f.threshold),
            vec![(x0, f.threshold), (x1, f.threshold)],
            4,
        ),
    ];
    kappa.extend(marks(&|c| c.sample.min_kappa));
    let first = |s: &ffsr::planner::FeasibleSample| s.first_below.unwrap_or(duration);
    let mut tau = vec![
        Series::line("branch +1", line(Branch::Positive, &first), 0),
        Series::line("branch −1", line(Branch::Negative, &first), 1),
    ];
    tau.extend(marks(&|c| c.sample.first_below.unwrap_or(duration)));
    let p = &f.pose;
    let mut fig = Figure::grid(
        vec![
            Panel {
                title: format!(
                    "(a) smallest κ over the path vs the start at X_d(0) = ({:.3}°, {:.3} m, \
                     {:.3} m)",
                    p.attitude.to_degrees(),
                    p.x,
                    p.y
                ),
                x_label: "start base attitude φ0 (°)".into(),
                y_label: "min κ over the path".into(),
                series: kappa,
                x_range,
                y_range: Some((0.0, 1.3 * k_max)),
                ..Panel::default()
            },
            Panel {
                title: "(b) first path time with κ < κ0 (at the top: never)".into(),
                x_label: "start base attitude φ0 (°)".into(),
                y_label: "τ (s)".into(),
                series: tau,
                x_range,
                y_range: Some((0.0, 1.15 * duration)),
                ..Panel::default()
            },
        ],
        1,
    );
    fig.size = (1000, 840);
    fig
}
