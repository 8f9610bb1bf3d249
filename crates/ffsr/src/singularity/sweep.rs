//! The column sweep (Sec. 4, Steps 1–3): periodic grids, the monotone sub-grid of a column and
//! its roots, and [`singular_surface`] with its options and budget.

use super::closed_form::{Section, SingularFunction};
use super::grid::{grid_count, grid_point, wrap};
use super::tracer::Tracer;
use crate::error::Error;
use crate::model::Robot;
use crate::par::*;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The `θ2` sub-grid with its sines and cosines, shared by all columns.
pub(super) struct Subgrid {
    x: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Subgrid {
    pub(super) fn new(step: f64) -> Subgrid {
        let n = grid_count(step);
        let x: Vec<f64> = (0..n).map(|k| grid_point(k, n)).collect();
        let (sin, cos) = x.iter().map(|v| v.sin_cos()).unzip();
        Subgrid { x, sin, cos }
    }

    /// All roots of `M` on one column, sorted, in `[−π, π)`.
    pub(super) fn roots(&self, sec: &Section) -> Vec<f64> {
        let mut pts: Vec<(f64, f64)> = (0..self.x.len())
            .map(|k| (self.x[k], sec.alpha + sec.beta * self.cos[k] + sec.gamma * self.sin[k]))
            .collect();
        // Make every subinterval monotone.
        for s in sec.stationary_points() {
            if let Err(k) = pts.binary_search_by(|p| p.0.total_cmp(&s)) {
                pts.insert(k, (s, sec.value(s)));
            }
        }
        // A value within rounding of zero is an exact zero: a root on a grid point (such as
        // M(0, 0) = 0, or M(0, ±π), whose computed values at +π and −π differ in sign), or a
        // double root at a stationary point. Counted once, and never also bracketed.
        let noise = sec.noise();
        for p in &mut pts {
            if p.1.abs() <= noise {
                p.1 = 0.0;
            }
        }
        // Close the circle: θ2 = π is the first point again (one value, so no seam duplicates).
        pts.push((PI, pts[0].1));
        let mut roots = Vec::with_capacity(2);
        for w in pts.windows(2) {
            let ((a, fa), (b, fb)) = (w[0], w[1]);
            if fa == 0.0 {
                roots.push(a);
            } else if fb != 0.0 && (fa < 0.0) != (fb < 0.0) {
                roots.push(wrap(sec.refine(a, b, fa)));
            }
        }
        roots.sort_by(f64::total_cmp);
        roots
    }
}

/// Roots `θ2 ∈ [−π, π)` of `M(θ1, ·)` on one column, sorted (Sec. 4, Steps 2–3), with a
/// `θ2` sub-grid of spacing at most `subgrid_step` (rad, in `(0, π]`). See the module docs for
/// why no root is missed.
pub fn section_roots(
    m: &SingularFunction,
    theta1: f64,
    subgrid_step: f64,
) -> Result<Vec<f64>, Error> {
    if !theta1.is_finite() {
        return Err(Error::NotFinite { what: "θ1".into() });
    }
    check_step(subgrid_step, PI, "surface sub-grid step")?;
    Ok(Subgrid::new(subgrid_step).roots(&m.section(theta1)))
}

pub(super) fn check_step(v: f64, max: f64, what: &str) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(Error::InvalidArgument { what: format!("{what} must be in (0, {max}] rad, got {v}") })
    }
}

/// Smallest accepted steps of [`SurfaceOptions`], rad (0.01°: at most 36 000 columns or
/// sub-grid points per column, and tracing of ~1e6 points — the work budget of a sweep:
/// columns × sub-grid points ≤ [`MAX_SWEEP_EVALUATIONS`]).
pub const MIN_STEP: f64 = 0.01 * PI / 180.0;
/// Most evaluations of `M` on the sweep grid (columns × sub-grid points), a few seconds.
pub const MAX_SWEEP_EVALUATIONS: usize = 50_000_000;

pub(super) fn check_min(v: f64, what: &str) -> Result<(), Error> {
    if v < MIN_STEP * (1.0 - 1e-9) {
        return Err(Error::InvalidArgument {
            what: format!(
                "{what} must be at least {}° (the work budget), got {}°",
                MIN_STEP.to_degrees(),
                v.to_degrees()
            ),
        });
    }
    Ok(())
}

/// Settings of [`singular_surface`]. All angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceOptions {
    /// `θ1` column step (Step 1), in `[MIN_STEP, π]`; rounded down so that it divides `2π`
    /// (`n = ⌈2π/step⌉` columns at `θ1 = π (2j − n)/n`). Default 2° (the paper's).
    pub step: f64,
    /// `θ2` sub-grid step (Step 2), in `[MIN_STEP, π]`. Completeness does not depend on it (module
    /// docs); it only shortens the Newton brackets. Default 1°.
    pub subgrid_step: f64,
    /// Arclength step of the branch tracing (predictor–corrector), in `[MIN_STEP, 5°]`. Default 0.5°.
    pub trace_step: f64,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        SurfaceOptions {
            step: 2f64.to_radians(),
            subgrid_step: 1f64.to_radians(),
            trace_step: 0.5f64.to_radians(),
        }
    }
}

impl SurfaceOptions {
    pub(super) fn validate(&self) -> Result<(), Error> {
        check_step(self.step, PI, "surface step")?;
        check_step(self.subgrid_step, PI, "surface sub-grid step")?;
        check_step(self.trace_step, 5f64.to_radians(), "surface trace step")?;
        check_min(self.step, "surface step")?;
        check_min(self.subgrid_step, "surface sub-grid step")?;
        check_min(self.trace_step, "surface trace step")?;
        let evaluations = grid_count(self.step).saturating_mul(grid_count(self.subgrid_step));
        if evaluations > MAX_SWEEP_EVALUATIONS {
            return Err(Error::InvalidArgument {
                what: format!(
                    "surface step and sub-grid step give {evaluations} evaluations; at most \
                     {MAX_SWEEP_EVALUATIONS} (the work budget)"
                ),
            });
        }
        Ok(())
    }
}

/// The singular surface `{M(θ1, θ2) = 0}` (every `θ3`), rad.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// The coefficients `c1..c5` of Eq. 31 used.
    pub function: SingularFunction,
    /// The `θ1` column step actually used (divides `2π`), rad.
    pub step: f64,
    /// Roots `(θ1, θ2)` found by the sweep, `θ1` on the column grid, `θ2 ∈ [−π, π)`, sorted by
    /// `θ1` then `θ2`, each once. Each is within `ROOT_TOLERANCE` of the exact root (a last
    /// Newton correction that small), and the closed form gives `|M| ≲ 1e-15 · Σ|c_i|` there
    /// (the kinematic `I_ω det J_g` ≲ 1e-13 · Σ|c_i|, its own rounding).
    pub roots: Vec<(f64, f64)>,
    /// Connected polylines along `M = 0` traced by continuation, in `[−π, π]²`. A closed curve
    /// of the torus is cut where it crosses `θ1 = ±π` or `θ2 = ±π` (the cut points lie on the
    /// boundary and on the curve), so each polyline draws without jumps.
    pub branches: Vec<Vec<(f64, f64)>>,
}

/// Progress callback: `(columns done, columns total)`; called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Finds the singular surface of a three-link robot (paper Sec. 4): the column sweep over
/// `θ1 ∈ [−π, π)` (parallel over columns), then branch tracing through every root found.
pub fn singular_surface(
    robot: &Robot,
    opts: &SurfaceOptions,
    progress: Option<Progress<'_>>,
) -> Result<Surface, Error> {
    opts.validate()?;
    let m = SingularFunction::new(robot)?;
    let n = grid_count(opts.step);
    let grid = Subgrid::new(opts.subgrid_step);
    let done = AtomicUsize::new(0);
    let columns: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|j| {
            let r = grid.roots(&m.section(grid_point(j, n)));
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(k, n);
            }
            r
        })
        .collect();
    let roots = columns
        .iter()
        .enumerate()
        .flat_map(|(j, r)| r.iter().map(move |&t2| (grid_point(j, n), t2)))
        .collect();
    let branches = Tracer { m: &m, n, columns: &columns, h0: opts.trace_step }.trace_all();
    Ok(Surface { function: m, step: 2.0 * PI / n as f64, roots, branches })
}
