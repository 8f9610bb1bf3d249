//! The figure of `ffsr tradeoff`: the first reconfiguration's duration against the
//! end-effector excursion bound ([`ffsr::planner::tradeoff::excursion_tradeoff`]).

use super::Rendered;
use crate::plot::{Figure, Panel, Series, Style};
use anyhow::Result;
use ffsr::planner::tradeoff::{Tradeoff, TradeoffPoint};

/// Stem of the figure.
pub const STEM: &str = "tradeoff";

/// The rendered figure ([`figure`]) of `rows` (the points of `t` by decreasing bound).
pub fn render(label: &str, t: &Tradeoff, rows: &[&TradeoffPoint]) -> Result<Rendered> {
    super::render(STEM, &figure(label, t, rows))
}

/// Duration against the bound (position bound in m, or the attitude bound in ° when only that
/// is declared); the unbounded duration as a reference line, missed bounds as marks at 0.
pub fn figure(label: &str, t: &Tradeoff, rows: &[&TradeoffPoint]) -> Figure {
    let by_position = rows.iter().any(|p| p.bound.position.is_some());
    let x = |p: &TradeoffPoint| {
        if by_position { p.bound.position } else { p.bound.attitude.map(f64::to_degrees) }
    };
    let mut met: Vec<(f64, f64)> =
        rows.iter().filter_map(|p| Some((x(p)?, p.found.as_ref()?.duration))).collect();
    met.sort_by(|a, b| a.0.total_cmp(&b.0));
    let missed: Vec<(f64, f64)> =
        rows.iter().filter(|p| p.found.is_none()).filter_map(|p| Some((x(p)?, 0.0))).collect();
    let free = t.points[0].found.as_ref().map_or(f64::NAN, |f| f.duration);
    // The unbounded loop at its own excursion.
    let free_at = t.points[0].found.as_ref().map(|f| {
        if by_position { f.excursion.position } else { f.excursion.attitude.to_degrees() }
    });
    let x_max = met.iter().chain(&missed).map(|p| p.0).chain(free_at).fold(0.0, f64::max) * 1.05;
    let mut dots = Series::points("", met.clone(), 0);
    dots.style = Style::Points(4);
    let mut miss = Series::points("no loop within the bound", missed, 5);
    miss.style = Style::Points(5);
    let mut series = vec![
        Series::line("within the bound", met, 0),
        dots,
        Series::thin(format!("unbounded: {free:.2} s"), vec![(0.0, free), (x_max, free)], 2),
    ];
    if let Some(x) = free_at {
        let mut p =
            Series::points(format!("unbounded loop at its excursion ({x:.2})"), vec![(x, free)], 2);
        p.style = Style::Points(5);
        series.push(p);
    }
    if !miss.points.is_empty() {
        series.push(miss);
    }
    let y_max = series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).fold(0.0, f64::max);
    Figure::single(Panel {
        title: format!(
            "{label}: reconfiguration at t = {:.3} s, duration against the excursion bound",
            t.first.t_start
        ),
        x_label: if by_position {
            "excursion bound (m; with the attitude bound in proportion)".into()
        } else {
            "excursion bound (°)".into()
        },
        y_label: "duration (s)".into(),
        series,
        x_range: Some((0.0, x_max)),
        y_range: Some((0.0, 1.15 * y_max)),
        ..Panel::default()
    })
}
