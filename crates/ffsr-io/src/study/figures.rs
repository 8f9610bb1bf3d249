//! The figures of `ffsr study`: outcomes per method, the number of pauses per case, and the
//! distributions of added time, tracking error and the smallest tracking κ over the cases.

use super::{CaseResult, summaries};
use crate::plot::{Figure, Panel, Series};
use crate::render::Rendered;
use anyhow::Result;
use ffsr::planner::StopClass;
use ffsr::study::{Outcome, THRESHOLD};

/// Stems of the figures, in page order.
pub const STEMS: [&str; 3] = ["outcomes", "pauses", "distributions"];

/// The rendered figures, in the order of [`STEMS`].
pub fn render(results: &[CaseResult], methods: &[&'static str]) -> Result<Vec<Rendered>> {
    crate::render::render_all(&[
        (STEMS[0], outcome_figure(results, methods)),
        (STEMS[1], pause_figure(results, methods)),
        (STEMS[2], distribution_figure(results, methods)),
    ])
}

/// Most points drawn of one distribution function: a million-case study draws the order
/// statistics at evenly spaced ranks (the curve to within 1/`CDF_POINTS` in fraction) instead
/// of a million-point line.
const CDF_POINTS: usize = 2000;

/// Empirical CDF points `(value, fraction ≤ value)` of `values` (at most [`CDF_POINTS`]).
fn cdf(mut values: Vec<f64>) -> Vec<(f64, f64)> {
    values.retain(|v| v.is_finite());
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let point = |i: usize| (values[i], (i + 1) as f64 / n as f64);
    if n <= CDF_POINTS {
        return (0..n).map(point).collect();
    }
    (0..CDF_POINTS).map(|j| point(j * (n - 1) / (CDF_POINTS - 1))).collect()
}

/// A one-panel figure of the page's width and a modest height.
fn small(panel: Panel) -> Figure {
    Figure { size: (900, 400), ..Figure::single(panel) }
}

/// Stacked bars per method: completed, then each stop class; the completion rate above.
pub fn outcome_figure(results: &[CaseResult], methods: &[&'static str]) -> Figure {
    let sums = summaries(results, methods);
    let mut bars = Vec::new();
    let groups: Vec<&str> =
        std::iter::once("completed").chain(StopClass::ALL.iter().map(|c| c.name())).collect();
    for (g, name) in groups.iter().enumerate() {
        let mut pts = Vec::new();
        for (k, s) in sums.iter().enumerate() {
            let below: usize = if g == 0 {
                0
            } else {
                s.completed + s.stop_classes[..g - 1].iter().map(|c| c.1).sum::<usize>()
            };
            let n = if g == 0 { s.completed } else { s.stop_classes[g - 1].1 };
            if n == 0 {
                continue;
            }
            let (x0, x1) = (k as f64 - 0.35, k as f64 + 0.35);
            let (y0, y1) = (below as f64, (below + n) as f64);
            pts.extend([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (f64::NAN, f64::NAN)]);
        }
        if !pts.is_empty() {
            bars.push(Series::fill(*name, pts, g));
        }
    }
    // The method names and completion rates above their bars (the axis itself is numeric).
    for (k, s) in sums.iter().enumerate() {
        bars.push(Series {
            label: format!("{} {:.0} %", s.method, 100.0 * s.completion_rate),
            points: vec![(k as f64, results.len() as f64 * 1.03)],
            style: crate::plot::Style::Text(15),
            color: 7,
        });
    }
    small(Panel {
        title: "Outcomes per method".into(),
        x_label: "method".into(),
        y_label: "cases".into(),
        series: bars,
        x_range: Some((-0.6, methods.len() as f64 - 0.4 + 0.8)),
        y_range: Some((0.0, results.len().max(1) as f64 * 1.08)),
        ..Panel::default()
    })
}

/// Bins of the pause histogram: 0, 1, …, `PAUSE_BINS − 1` pauses, and one for more.
const PAUSE_BINS: usize = 8;

/// Side-by-side bars: per number of pauses, the fraction of each method's cases.
pub fn pause_figure(results: &[CaseResult], methods: &[&'static str]) -> Figure {
    let most = results.iter().flat_map(|r| r.outcomes.iter().map(|o| o.metrics.pauses)).max();
    let bins = most.unwrap_or(0).min(PAUSE_BINS) + 1;
    let width = 0.8 / methods.len().max(1) as f64;
    let n = results.len().max(1) as f64;
    let series = methods
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut count = vec![0usize; bins];
            for r in results {
                count[r.outcomes[k].metrics.pauses.min(bins - 1)] += 1;
            }
            let mut pts = Vec::new();
            for (b, c) in count.iter().enumerate() {
                if *c == 0 {
                    continue;
                }
                let x0 = b as f64 - 0.4 + k as f64 * width;
                let y = *c as f64 / n;
                pts.extend([(x0, 0.0), (x0 + width, 0.0), (x0 + width, y), (x0, y)]);
                pts.push((f64::NAN, f64::NAN));
            }
            Series::fill(*m, pts, k)
        })
        .collect();
    let last = if most.unwrap_or(0) > PAUSE_BINS {
        format!(" (last bin: ≥ {PAUSE_BINS})")
    } else {
        String::new()
    };
    small(Panel {
        title: format!("Pauses per case{last}"),
        x_label: "pauses (reconfigurations during tracking)".into(),
        y_label: "fraction of cases".into(),
        series,
        x_range: Some((-0.6, bins as f64 - 0.4)),
        y_range: Some((0.0, 1.05)),
        ..Panel::default()
    })
}

/// CDFs of added time and tracking error (completed cases) and of the smallest tracking κ.
pub fn distribution_figure(results: &[CaseResult], methods: &[&'static str]) -> Figure {
    let per_method = |pick: &dyn Fn(&Outcome) -> Option<f64>| -> Vec<Series> {
        methods
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let v = results.iter().filter_map(|r| pick(&r.outcomes[k])).collect();
                Series::line(*m, cdf(v), k)
            })
            .collect()
    };
    let done = |o: &Outcome| o.completed.then_some(o.metrics);
    let added = Panel {
        title: "Added time (completed cases)".into(),
        x_label: "added time (s)".into(),
        y_label: "fraction of completed cases".into(),
        series: per_method(&|o| done(o).map(|m| m.added_time)),
        y_range: Some((0.0, 1.02)),
        ..Panel::default()
    };
    let log = |v: f64| v.max(1e-16).log10();
    let error = Panel {
        title: "Max tracking error (completed cases)".into(),
        x_label: "log10 max position error (m)".into(),
        y_label: "fraction of completed cases".into(),
        series: per_method(&|o| done(o).map(|m| log(m.max_tracking_error_position))),
        y_range: Some((0.0, 1.02)),
        ..Panel::default()
    };
    let kappa = Panel {
        title: format!("Smallest tracking κ (all cases; κ0 = {THRESHOLD})"),
        x_label: "log10 min κ".into(),
        y_label: "fraction of cases".into(),
        series: {
            let mut s = per_method(&|o| Some(log(o.metrics.min_tracking_kappa)));
            s.push(Series::thin("κ0", vec![(THRESHOLD.log10(), 0.0), (THRESHOLD.log10(), 1.0)], 6));
            s
        },
        y_range: Some((0.0, 1.02)),
        ..Panel::default()
    };
    Figure { size: (1350, 450), ..Figure::grid(vec![added, kappa, error], 3) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdf_is_exact_when_small_and_sampled_when_large() {
        assert_eq!(
            cdf(vec![3.0, f64::NAN, 1.0, 2.0]),
            vec![(1.0, 1.0 / 3.0), (2.0, 2.0 / 3.0), (3.0, 1.0)]
        );
        let big: Vec<f64> = (0..100_000).rev().map(f64::from).collect();
        let c = cdf(big);
        assert_eq!(c.len(), CDF_POINTS);
        assert_eq!(c[0], (0.0, 1e-5));
        assert_eq!(*c.last().unwrap(), (99_999.0, 1.0));
        // Every drawn point is on the exact CDF: value v has fraction (v + 1)/n.
        assert!(c.iter().all(|(v, f)| (f - (v + 1.0) / 1e5).abs() < 1e-15));
        assert!(c.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
