//! The singular surface of a three-link robot (paper Sec. 4, Eqs. 30–35, Properties 1–2).
//!
//! # The function `M`
//!
//! `det J_g = M(θ1, θ2) / N(θ)` with `N = I_ω > 0` (Eq. 30), so the surface is
//! `{M(θ1, θ2) = 0} × all θ3` (Eq. 35). We compute `M` from the model, not by fitting:
//!
//! The generalized Jacobian's columns are `E_i − (I_θi/I_ω) E_0` with `E_i = (1, P_i)` the columns
//! of the fixed-base virtual manipulator rooted at the system CoM (`P_i = Σ_{j≥i} L̂_j u_j^⊥`,
//! `L̂_0 = b̂0`). Multilinearity of the determinant gives the 4×4 form
//! `M = I_ω det J_g = det [[I_ω, I_θ1, I_θ2, I_θ3], [E_0, E_1, E_2, E_3]]`. Subtracting each
//! column from its left neighbour leaves `(H_j, 0, L̂_j u_j^⊥)` for `j < 3`
//! (`H_j = I_j + Σ_i w_ij cos(φ_i − φ_j)`, see [`crate::kinematics`]), and expanding along the
//! attitude row:
//!
//! `M = L̂1 L̂2 sin θ2 · H_0 − L̂0 L̂2 sin(θ1+θ2) · H_1 + L̂0 L̂1 sin θ1 · H_2`.
//!
//! The `θ3` terms of `H_j` drop out exactly because `w_3j = m3 c31 L3 L̂_j` for `j < 3` (the
//! cofactors above are a null vector of `(L̂_j u_j)`). With `a_j = I_j + w_jj`,
//! `A = L̂1 L̂2`, `B = L̂0 L̂2`, `C = L̂0 L̂1`, the products expand into Eq. 31,
//!
//! `M = c1 sin θ1 + c2 sin θ2 + c3 sin(θ1+θ2) + c4 sin(θ1−θ2) + c5 sin(2θ1+θ2)`,
//!
//! ```text
//! c1 = C a2 − (A w02 + B w12)/2      c2 = A a0 − (B w01 + C w02)/2
//! c3 = (A w01 + C w12)/2 − B a1      c4 = (C w12 − A w01)/2      c5 = (C w02 − B w01)/2
//! ```
//!
//! (a `sin(θ1+2θ2)` term has coefficient `L̂2 (L̂1 w02 − L̂0 w12)/2 = 0`, since also
//! `w_2j = (m2 c21 + m3) L2 L̂_j` for `j < 2`). Units: kg m⁴ (inertia × length², the units of
//! `I_ω det J_g`). `M` is odd, `M(−θ1, −θ2) = −M(θ1, θ2)` (Property 2), and for fixed `θ1` it is a
//! first harmonic in `θ2`: `M = α(θ1) + β(θ1) cos θ2 + γ(θ1) sin θ2`, with at most two roots.
//!
//! # The surface finder (Sec. 4, Steps 1–4, made exact)
//!
//! Sweep `θ1` on a grid of columns; on each column bracket the sign changes of `M` over
//! `θ2 ∈ [−π, π)` (a periodic grid) and refine each bracket by Newton's method with a bisection
//! safeguard. The paper asks for a `θ2` step "such that the curve is monotonic in each
//! subinterval"; a uniform grid can never promise that near a tangency (two roots arbitrarily
//! close). We insert the two stationary points of `M` in `θ2` (`θ2 = atan2(γ, β)` and that `+ π`)
//! into the sub-grid, so every subinterval *is* monotone and holds at most one root; a double
//! root sits at a stationary point itself. A breakpoint value within the rounding bound
//! `4ε(|α| + |β| + |γ|)` counts as an exact zero and is kept once, never also bracketed: that
//! covers double roots, roots on grid points (`M(0, 0) = 0`) and roots on the `±π` seam (where
//! the computed `M(θ1, π)` and `M(θ1, −π)` can differ in sign). So the uniform sub-grid only
//! shortens the brackets; completeness does not depend on it.
//!
//! Grids: `n = ⌈2π/step⌉` columns `θ1 = π·((2j − n)/n)` and likewise for the `θ2` sub-grid, a
//! form that is exactly symmetric (`θ → −θ` maps grid points onto grid points) and contains
//! `−π` (and `0` for even `n`), so Property 2 holds for the computed roots, not only for `M`.
//!
//! # Branches
//!
//! The zero set is a union of closed curves on the torus. Each is traced from a not yet visited
//! sweep root by predictor–corrector continuation (tangent predictor, Newton projection onto
//! `M = 0`, arclength step halved on a large correction or a sharp turn), marking the sweep
//! roots on the columns it crosses, until it returns to its seed; then it is cut at the `±π`
//! seams for drawing.

use crate::angle::{angle_diff, wrap_pi};
use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A root is accepted when Newton's correction `|M/M'|` is at most this, rad.
pub const ROOT_TOLERANCE: f64 = 1e-12;

/// `I_ω(θ) · det J_g(θ)` straight from the kinematics (Eqs. 10, 15–19, 30), kg m⁴.
///
/// This is the *definition* of `M` at any state; it does not depend on `θ3` or `φ0`.
/// [`SingularFunction`] evaluates the same quantity from its closed form.
pub fn numerator(robot: &Robot, state: &State) -> Result<f64, Error> {
    robot.require_three_links()?;
    robot.check_state(state)?;
    let f = robot.frame(state.base_attitude, &state.joints);
    let (iw, _) = robot.momentum_terms(&f);
    Ok(iw * robot.jacobian3_frame(&f).determinant())
}

/// `M(θ1, θ2)` of Eq. 31 for one robot, as its five coefficients `c1..c5` (kg m⁴).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularFunction {
    c: [f64; 5],
}

/// `M` on one column `θ1 = const`: `α + β cos θ2 + γ sin θ2`, kg m⁴.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// The column, rad.
    pub theta1: f64,
    /// `α = c1 sin θ1`, kg m⁴.
    pub alpha: f64,
    /// `β = (c3 + c4) sin θ1 + c5 sin 2θ1`, kg m⁴.
    pub beta: f64,
    /// `γ = c2 + (c3 − c4) cos θ1 + c5 cos 2θ1`, kg m⁴.
    pub gamma: f64,
}

impl SingularFunction {
    /// The coefficients of Eq. 31 from the robot's mass distribution (see the module docs).
    pub fn new(robot: &Robot) -> Result<SingularFunction, Error> {
        robot.require_three_links()?;
        let w = &robot.w;
        let l = &robot.vm;
        let i = &robot.inertias;
        let a = [i[0] + w[0][0], i[1] + w[1][1], i[2] + w[2][2]];
        let (ca, cb, cc) = (l[1] * l[2], l[0] * l[2], l[0] * l[1]);
        let c = [
            cc * a[2] - 0.5 * (ca * w[0][2] + cb * w[1][2]),
            ca * a[0] - 0.5 * (cb * w[0][1] + cc * w[0][2]),
            0.5 * (ca * w[0][1] + cc * w[1][2]) - cb * a[1],
            0.5 * (cc * w[1][2] - ca * w[0][1]),
            0.5 * (cc * w[0][2] - cb * w[0][1]),
        ];
        Ok(SingularFunction { c })
    }

    /// `[c1, c2, c3, c4, c5]` of Eq. 31, kg m⁴.
    pub fn coefficients(&self) -> [f64; 5] {
        self.c
    }

    /// `Σ |c_i|`, an upper bound of `max |M|` (used to scale tolerances), kg m⁴.
    pub fn bound(&self) -> f64 {
        self.c.iter().map(|v| v.abs()).sum()
    }

    /// The column `θ1 = theta1` as a first harmonic in `θ2`.
    pub fn section(&self, theta1: f64) -> Section {
        let [c1, c2, c3, c4, c5] = self.c;
        let (s1, k1) = theta1.sin_cos();
        let (s2, k2) = (2.0 * theta1).sin_cos();
        // sin(θ1 ± θ2) = sin θ1 cos θ2 ± cos θ1 sin θ2, sin(2θ1 + θ2) likewise.
        Section {
            theta1,
            alpha: c1 * s1,
            beta: (c3 + c4) * s1 + c5 * s2,
            gamma: c2 + (c3 - c4) * k1 + c5 * k2,
        }
    }

    /// `M(θ1, θ2)`, kg m⁴.
    pub fn value(&self, theta1: f64, theta2: f64) -> f64 {
        self.section(theta1).value(theta2)
    }

    /// `∂M/∂θ1`, kg m⁴/rad.
    pub fn d_theta1(&self, theta1: f64, theta2: f64) -> f64 {
        let [c1, _, c3, c4, c5] = self.c;
        c1 * theta1.cos()
            + c3 * (theta1 + theta2).cos()
            + c4 * (theta1 - theta2).cos()
            + 2.0 * c5 * (2.0 * theta1 + theta2).cos()
    }

    /// `∂M/∂θ2`, kg m⁴/rad.
    pub fn d_theta2(&self, theta1: f64, theta2: f64) -> f64 {
        self.section(theta1).d_theta2(theta2)
    }

    /// `(∂M/∂θ1, ∂M/∂θ2)`.
    pub fn gradient(&self, theta1: f64, theta2: f64) -> (f64, f64) {
        (self.d_theta1(theta1, theta2), self.d_theta2(theta1, theta2))
    }
}

impl Section {
    /// `M(θ1, θ2)` on this column.
    pub fn value(&self, theta2: f64) -> f64 {
        let (s, c) = theta2.sin_cos();
        self.alpha + self.beta * c + self.gamma * s
    }

    /// `∂M/∂θ2 = −β sin θ2 + γ cos θ2`.
    pub fn d_theta2(&self, theta2: f64) -> f64 {
        let (s, c) = theta2.sin_cos();
        self.gamma * c - self.beta * s
    }

    /// The two stationary points in `θ2` (maximum `atan2(γ, β)`, minimum that `+ π`), in `[−π, π)`.
    pub fn stationary_points(&self) -> [f64; 2] {
        let d = self.gamma.atan2(self.beta);
        [wrap(d), wrap(d + PI)]
    }

    /// Bound of the rounding error of [`Section::value`]: values this small are zero.
    fn noise(&self) -> f64 {
        4.0 * f64::EPSILON * (self.alpha.abs() + self.beta.abs() + self.gamma.abs())
    }

    /// The root in the monotone bracket `(a, b)` with `M(a)`, `M(b)` of opposite signs:
    /// Newton from the midpoint, falling back to bisection whenever a step would leave the
    /// current bracket. Converged when the Newton correction `|M/M'|` is `≤ ROOT_TOLERANCE`
    /// (the root is then within that of the returned point), or `M` is exactly zero.
    fn refine(&self, a: f64, b: f64, fa: f64) -> f64 {
        let (mut neg, mut pos) = if fa < 0.0 { (a, b) } else { (b, a) };
        let mut x = 0.5 * (a + b);
        for _ in 0..200 {
            let f = self.value(x);
            if f == 0.0 {
                return x;
            }
            if f < 0.0 {
                neg = x;
            } else {
                pos = x;
            }
            let (lo, hi) = (neg.min(pos), neg.max(pos));
            // A zero derivative gives an infinite correction: bisection then.
            let dx = f / self.d_theta2(x);
            let newton = x - dx;
            if dx.abs() <= ROOT_TOLERANCE {
                // (The corrected point may round onto x or, near a bracket end, past it.)
                return if newton >= lo && newton <= hi { newton } else { x };
            }
            let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            let step = next - x;
            x = next;
            if step.abs() <= ROOT_TOLERANCE {
                break; // bisection alone has shrunk the bracket to the tolerance
            }
        }
        x
    }
}

/// Angle into `[−π, π)`, the sweep's range ([`crate::angle::wrap_pi`] gives `(−π, π]`); exact
/// for angles already in range, so mirrored grid columns stay bit-exact.
fn wrap(a: f64) -> f64 {
    if (-PI..PI).contains(&a) { a } else { -wrap_pi(-a) }
}

/// Number of grid points of a periodic grid over `[−π, π)` with spacing at most `step`.
fn grid_count(step: f64) -> usize {
    // The tolerance keeps 2π / (2° in rad) at 180, not 181.
    ((2.0 * PI / step) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// Point `k` of the periodic `n`-point grid: `π · ((2k − n)/n)`. This form is exactly
/// symmetric (`−x_k = x_{n−k}`), contains `−π` exactly, and `0` when `n` is even.
fn grid_point(k: usize, n: usize) -> f64 {
    PI * ((2.0 * k as f64 - n as f64) / n as f64)
}

/// The `θ2` sub-grid with its sines and cosines, shared by all columns.
struct Subgrid {
    x: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Subgrid {
    fn new(step: f64) -> Subgrid {
        let n = grid_count(step);
        let x: Vec<f64> = (0..n).map(|k| grid_point(k, n)).collect();
        let (sin, cos) = x.iter().map(|v| v.sin_cos()).unzip();
        Subgrid { x, sin, cos }
    }

    /// All roots of `M` on one column, sorted, in `[−π, π)`.
    fn roots(&self, sec: &Section) -> Vec<f64> {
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

fn check_step(v: f64, max: f64, what: &str) -> Result<(), Error> {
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

fn check_min(v: f64, what: &str) -> Result<(), Error> {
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
    fn validate(&self) -> Result<(), Error> {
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

/// Predictor–corrector continuation along `M = 0`, seeded by the sweep roots.
struct Tracer<'a> {
    m: &'a SingularFunction,
    n: usize,
    columns: &'a [Vec<f64>],
    h0: f64,
}

type P = (f64, f64);

impl Tracer<'_> {
    /// Unit tangent `(−∂M/∂θ2, ∂M/∂θ1)/|∇M|` (a consistent orientation along each curve).
    fn tangent(&self, p: P) -> Option<P> {
        let (g1, g2) = self.m.gradient(p.0, p.1);
        let norm = g1.hypot(g2);
        (norm > 0.0 && norm.is_finite()).then(|| (-g2 / norm, g1 / norm))
    }

    /// Newton projection onto `M = 0` (minimum-norm steps `−M ∇M/|∇M|²`).
    fn correct(&self, mut p: P) -> Option<P> {
        for _ in 0..16 {
            let f = self.m.value(p.0, p.1);
            let (g1, g2) = self.m.gradient(p.0, p.1);
            let g = g1 * g1 + g2 * g2;
            if g == 0.0 || !g.is_finite() {
                return None;
            }
            let d = (f * g1 / g, f * g2 / g);
            p = (p.0 - d.0, p.1 - d.1);
            if d.0.hypot(d.1) <= 1e-13 {
                return Some(p);
            }
        }
        None
    }

    /// Traces one closed curve from `seed` (unwrapped coordinates), marking the sweep roots it
    /// passes through. Stops when it comes back to the seed (returns `true`), or after a length
    /// no closed curve of a first-harmonic `M` reaches (then the polyline is left open).
    fn trace(&self, seed: P, visited: &mut [Vec<bool>]) -> (Vec<P>, bool) {
        let h0 = self.h0;
        let max_length = 64.0 * PI;
        let Some(t_seed) = self.tangent(seed) else { return (vec![seed], false) };
        let mut pts = vec![seed];
        let (mut x, mut t, mut h, mut length) = (seed, t_seed, h0, 0.0);
        while length < max_length {
            let pred = (x.0 + h * t.0, x.1 + h * t.1);
            let next = self.correct(pred).and_then(|y| {
                let ty = self.tangent(y)?;
                let moved = (y.0 - x.0).hypot(y.1 - x.1);
                let drift = (y.0 - pred.0).hypot(y.1 - pred.1);
                // Reject jumps onto another branch: small correction, tangent turned < 30°.
                (drift <= 0.3 * h && moved >= 0.5 * h && ty.0 * t.0 + ty.1 * t.1 >= 0.866)
                    .then_some((y, ty))
            });
            let Some((y, ty)) = next else {
                h *= 0.5;
                if h < 1e-9 * h0 {
                    break;
                }
                continue;
            };
            // Back at the seed (modulo 2π in both angles, same direction)?
            if length >= 3.0 * h0 {
                let s = (
                    seed.0 + 2.0 * PI * ((y.0 - seed.0) / (2.0 * PI)).round(),
                    seed.1 + 2.0 * PI * ((y.1 - seed.1) / (2.0 * PI)).round(),
                );
                let v = (y.0 - x.0, y.1 - x.1);
                let w = (s.0 - x.0, s.1 - x.1);
                let vv = v.0 * v.0 + v.1 * v.1;
                let tau = (w.0 * v.0 + w.1 * v.1) / vv;
                let perp = (w.0 - tau * v.0).hypot(w.1 - tau * v.1);
                if (0.0..=1.0).contains(&tau)
                    && perp <= 0.25 * h0
                    && v.0 * t_seed.0 + v.1 * t_seed.1 > 0.0
                {
                    self.mark(x, s, visited);
                    pts.push(s);
                    return (pts, true);
                }
            }
            self.mark(x, y, visited);
            length += (y.0 - x.0).hypot(y.1 - x.1);
            pts.push(y);
            (x, t) = (y, ty);
            h = (2.0 * h).min(h0);
        }
        (pts, false)
    }

    /// Marks the sweep roots on the columns crossed by the chord `p → q`.
    fn mark(&self, p: P, q: P, visited: &mut [Vec<bool>]) {
        let n = self.n as f64;
        // Column j sits at u = j (mod n), u = (θ1 + π) n / 2π.
        let u = |t: f64| (t + PI) * n / (2.0 * PI);
        let (ua, ub) = (u(p.0), u(q.0));
        let (lo, hi) = (ua.min(ub), ua.max(ub));
        let mut k = lo.floor() as i64 + 1;
        while (k as f64) <= hi {
            let j = k.rem_euclid(self.n as i64) as usize;
            let t1 = grid_point(j, self.n);
            let tau = if ub != ua { (k as f64 - ua) / (ub - ua) } else { 0.0 };
            let sec = self.m.section(t1);
            let mut t2 = p.1 + tau * (q.1 - p.1);
            for _ in 0..8 {
                let d = sec.d_theta2(t2);
                if d == 0.0 {
                    break;
                }
                t2 -= sec.value(t2) / d;
            }
            let t2 = wrap(t2);
            let col = &self.columns[j];
            if let Some((i, _)) = col
                .iter()
                .enumerate()
                .map(|(i, &r)| (i, angle_diff(r, t2).abs()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|&(_, d)| d <= 1e-6)
            {
                visited[j][i] = true;
            }
            k += 1;
        }
    }

    fn trace_all(&self) -> Vec<Vec<P>> {
        let mut visited: Vec<Vec<bool>> =
            self.columns.iter().map(|c| vec![false; c.len()]).collect();
        let mut out = Vec::new();
        for j in 0..self.n {
            for i in 0..self.columns[j].len() {
                if visited[j][i] {
                    continue;
                }
                visited[j][i] = true;
                let (curve, closed) =
                    self.trace((grid_point(j, self.n), self.columns[j][i]), &mut visited);
                out.extend(self.split_at_seams(&curve, closed));
            }
        }
        out
    }

    /// Cuts an unwrapped polyline into pieces inside `[−π, π]²`, adding the exact boundary
    /// points where it crosses `θ1 = ±π` or `θ2 = ±π`. For a `closed` curve the pieces before
    /// the first and after the last crossing are one piece (through the seed).
    fn split_at_seams(&self, curve: &[P], closed: bool) -> Vec<Vec<P>> {
        let cell = |t: f64| ((t + PI) / (2.0 * PI)).floor();
        let mut pieces = Vec::new();
        let Some(&first) = curve.first() else { return pieces };
        let mut c = (cell(first.0), cell(first.1));
        // Clamped to the square: a boundary point found by Newton next to a corner can land
        // a rounding step (~1e-12) outside it.
        let shift = |p: P, c: (f64, f64)| {
            ((p.0 - 2.0 * PI * c.0).clamp(-PI, PI), (p.1 - 2.0 * PI * c.1).clamp(-PI, PI))
        };
        let mut piece = vec![shift(first, c)];
        for w in curve.windows(2) {
            let (p, q) = (w[0], w[1]);
            loop {
                let cq = (cell(q.0), cell(q.1));
                if cq == c {
                    break;
                }
                // The first boundary the chord crosses, as a fraction of the chord.
                let cross = |a: f64, b: f64, ca: f64, cb: f64| {
                    if ca == cb {
                        return None;
                    }
                    let bound = -PI + 2.0 * PI * ca.max(cb);
                    Some(((bound - a) / (b - a), bound))
                };
                let x1 = cross(p.0, q.0, c.0, cq.0);
                let x2 = cross(p.1, q.1, c.1, cq.1);
                let (on_theta1, tau, bound) = match (x1, x2) {
                    (Some(a), Some(b)) if b.0 < a.0 => (false, b.0, b.1),
                    (Some(a), _) => (true, a.0, a.1),
                    (None, Some(b)) => (false, b.0, b.1),
                    (None, None) => unreachable!("the cells differ"),
                };
                let point = self.boundary_point(p, q, tau, on_theta1, bound);
                piece.push(shift(point, c));
                let dir = |a: f64, b: f64| if b > a { 1.0 } else { -1.0 };
                if on_theta1 {
                    c.0 += dir(p.0, q.0);
                } else {
                    c.1 += dir(p.1, q.1);
                }
                if piece.len() >= 2 {
                    pieces.push(std::mem::take(&mut piece));
                } else {
                    piece.clear();
                }
                piece.push(shift(point, c));
            }
            let s = shift(q, c);
            if piece.last() != Some(&s) {
                piece.push(s);
            }
        }
        if closed && !pieces.is_empty() {
            // The open end runs into the seed, where the first piece starts.
            let first = pieces.remove(0);
            piece.extend_from_slice(&first[1..]);
        }
        if piece.len() >= 2 {
            pieces.push(piece);
        }
        // Every corner of the square is a root (M(±π, ±π) = 0), so curves run through corners,
        // where the two seams are crossed at once; rounding decides which first and can leave
        // two consecutive points on opposite sides of the square. Cut pieces there.
        let mut cut = Vec::with_capacity(pieces.len());
        for pc in pieces {
            let mut cur: Vec<P> = Vec::with_capacity(pc.len());
            for p in pc {
                if let Some(&q) = cur.last()
                    && ((p.0 - q.0).abs() > PI || (p.1 - q.1).abs() > PI)
                {
                    if cur.len() >= 2 {
                        cut.push(std::mem::take(&mut cur));
                    } else {
                        cur.clear();
                    }
                }
                cur.push(p);
            }
            if cur.len() >= 2 {
                cut.push(cur);
            }
        }
        let mut pieces = cut;
        // A curve through a corner of the square, or starting on a seam, leaves pieces of
        // zero extent: nothing to draw.
        pieces.retain(|pc| pc.iter().any(|q| (q.0 - pc[0].0).hypot(q.1 - pc[0].1) > 1e-9));
        pieces
    }

    /// The point of `M = 0` on the boundary line (`θ1 = bound` or `θ2 = bound`) near the chord
    /// point at `tau`: Newton along the line, kept only if it stays near the chord.
    fn boundary_point(&self, p: P, q: P, tau: f64, on_theta1: bool, bound: f64) -> P {
        let lerp = |a: f64, b: f64| a + tau * (b - a);
        let (mut x, lo, hi) = if on_theta1 {
            (lerp(p.1, q.1), p.1.min(q.1), p.1.max(q.1))
        } else {
            (lerp(p.0, q.0), p.0.min(q.0), p.0.max(q.0))
        };
        let guess = x;
        let at = |x: f64| if on_theta1 { (bound, x) } else { (x, bound) };
        for _ in 0..20 {
            let pt = at(x);
            let f = self.m.value(pt.0, pt.1);
            let d =
                if on_theta1 { self.m.d_theta2(pt.0, pt.1) } else { self.m.d_theta1(pt.0, pt.1) };
            if f == 0.0 || d == 0.0 {
                break;
            }
            let step = f / d;
            x -= step;
            if step.abs() <= ROOT_TOLERANCE {
                break;
            }
        }
        let slack = self.h0;
        if x.is_finite() && x >= lo - slack && x <= hi + slack { at(x) } else { at(guess) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Base, Link};
    use proptest::prelude::*;

    fn state(t1: f64, t2: f64, t3: f64, phi0: f64) -> State {
        State::new(phi0, vec![t1, t2, t3])
    }

    /// `M` from the kinematics (the definition), at `θ3 = 0`, `φ0 = 0`.
    fn m_jac(robot: &Robot, t1: f64, t2: f64) -> f64 {
        numerator(robot, &state(t1, t2, 0.0, 0.0)).unwrap()
    }

    /// `max |M|` on a 2° grid from the definition (a lower bound of the true maximum, so
    /// tolerances scaled by it are conservative).
    fn max_abs_m(robot: &Robot) -> f64 {
        let mut best = 0.0f64;
        for i in 0..180 {
            for k in 0..180 {
                let g = |v: usize| (2.0 * v as f64 - 180.0).to_radians();
                let (a, b) = (g(i), g(k));
                best = best.max(m_jac(robot, a, b).abs());
            }
        }
        best
    }

    /// Roots of `α + β cos θ2 + γ sin θ2` in closed form, `θ2 = δ ± acos(−α/R)` (a second
    /// derivation, used as an oracle), when `|α| < R`.
    fn closed_form_roots(sec: &Section) -> Vec<f64> {
        let r = sec.beta.hypot(sec.gamma);
        if sec.alpha.abs() >= r {
            return vec![];
        }
        let d = sec.gamma.atan2(sec.beta);
        let a = (-sec.alpha / r).acos();
        let mut v = vec![wrap(d - a), wrap(d + a)];
        v.sort_by(f64::total_cmp);
        v
    }

    /// Every sign change of the *kinematic* `M` on a periodic `θ2` grid of `steps` points
    /// (the interval `[a, b]`, in `[−π, π]`).
    fn brute_sign_changes(robot: &Robot, t1: f64, steps: usize) -> Vec<(f64, f64)> {
        let x: Vec<f64> = (0..=steps).map(|k| -PI + 2.0 * PI * k as f64 / steps as f64).collect();
        let mut f: Vec<f64> = x.iter().map(|&t2| m_jac(robot, t1, t2)).collect();
        f[steps] = f[0];
        (0..steps).filter(|&k| (f[k] < 0.0) != (f[k + 1] < 0.0)).map(|k| (x[k], x[k + 1])).collect()
    }

    fn in_interval(r: f64, (a, b): (f64, f64)) -> bool {
        // Root at the seam may be reported as −π while the interval ends at +π.
        let r2 = if r < a { r + 2.0 * PI } else { r };
        r2 >= a - 1e-12 && r2 <= b + 1e-12
    }

    fn robot_strategy() -> impl Strategy<Value = Robot> {
        let link = (1.0..300.0f64, 0.2..10.0f64, 0.0..=1.0f64, 0.0..2.0f64);
        (1.0..1000.0f64, 0.1..3.0f64, 0.0..2.0f64, [link.clone(), link.clone(), link]).prop_map(
            |(m0, r0, l0, links)| {
                let links = links
                    .iter()
                    .map(|&(m, l, com, k)| Link {
                        mass: m,
                        inertia: k * m * l * l / 12.0,
                        length: l,
                        com,
                    })
                    .collect();
                let base = Base { mass: m0, inertia: 0.5 * m0 * r0 * r0, joint_offset: l0 };
                Robot::new(None, base, links).unwrap()
            },
        )
    }

    #[test]
    fn closed_form_equals_kinematic_definition_and_ignores_theta3_and_base_attitude() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let scale = m.bound();
        for i in 0..40 {
            let a = -3.1 + 0.157 * i as f64;
            let b = 2.9 - 0.149 * i as f64;
            let reference = m_jac(&r, a, b);
            assert!((m.value(a, b) - reference).abs() <= 1e-12 * scale, "({a}, {b})");
            for (t3, phi0) in [(1.3, 0.0), (-2.7, 0.9), (3.1, -3.0), (0.4, 2.2)] {
                let v = numerator(&r, &state(a, b, t3, phi0)).unwrap();
                assert!((v - reference).abs() <= 1e-12 * scale, "θ3 {t3}, φ0 {phi0}");
            }
        }
    }

    #[test]
    fn m_times_n_is_det_jg() {
        // det J_g = M / I_ω (Eq. 30), with the existing det and momentum row.
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let s = state(-0.6, 0.47, -0.09, 0.31);
        let det = r.jacobian_det(&s).unwrap();
        let iw = r.momentum_row(&s).base;
        assert!((m.value(-0.6, 0.47) / iw - det).abs() <= 1e-13 * m.bound() / iw);
    }

    #[test]
    fn the_sin_theta1_plus_2theta2_term_vanishes() {
        // The coefficient L̂2 (L̂1 w02 − L̂0 w12)/2 the expansion drops (module docs).
        for r in [Robot::paper(), two_link_robot_with_three_links()] {
            let (l, w) = (&r.vm, &r.w);
            let c6 = 0.5 * l[2] * (l[1] * w[0][2] - l[0] * w[1][2]);
            let m = SingularFunction::new(&r).unwrap();
            assert!(c6.abs() <= 1e-13 * m.bound(), "c6 = {c6}");
        }
    }

    fn two_link_robot_with_three_links() -> Robot {
        Robot::new(
            None,
            Base { mass: 40.0, inertia: 3.0, joint_offset: 1.2 },
            vec![
                Link { mass: 10.0, inertia: 0.0, length: 2.0, com: 0.0 },
                Link { mass: 70.0, inertia: 9.0, length: 0.7, com: 1.0 },
                Link { mass: 3.0, inertia: 0.2, length: 4.0, com: 0.3 },
            ],
        )
        .unwrap()
    }

    #[test]
    fn derivatives_match_finite_differences_of_the_definition() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let h = 1e-5;
        for (a, b) in [(0.3, -1.2), (-2.5, 2.9), (1.7, 0.05), (-0.01, -3.1)] {
            let d1 = (m_jac(&r, a + h, b) - m_jac(&r, a - h, b)) / (2.0 * h);
            let d2 = (m_jac(&r, a, b + h) - m_jac(&r, a, b - h)) / (2.0 * h);
            assert!((m.d_theta1(a, b) - d1).abs() <= 1e-7 * m.bound(), "∂θ1 at ({a},{b})");
            assert!((m.d_theta2(a, b) - d2).abs() <= 1e-7 * m.bound(), "∂θ2 at ({a},{b})");
        }
    }

    #[test]
    fn m_is_odd_property_2() {
        let r = Robot::paper();
        let scale = SingularFunction::new(&r).unwrap().bound();
        for (a, b, t3) in [(0.3, -1.2, 0.5), (-2.5, 2.9, -1.0), (1.7, 0.05, 3.0)] {
            let plus = numerator(&r, &state(a, b, t3, 0.2)).unwrap();
            let minus = numerator(&r, &state(-a, -b, -0.7, 1.9)).unwrap();
            assert!((plus + minus).abs() <= 1e-12 * scale);
        }
    }

    #[test]
    fn grids_are_exact_and_symmetric() {
        assert_eq!(grid_count(2f64.to_radians()), 180);
        assert_eq!(grid_count(0.1f64.to_radians()), 3600);
        assert_eq!(grid_count(7f64.to_radians()), 52); // 360/7 = 51.4: step rounded down
        assert_eq!(grid_count(PI), 2);
        let n = 180;
        assert_eq!(grid_point(0, n), -PI);
        assert_eq!(grid_point(90, n), 0.0);
        for k in 1..n {
            assert_eq!(grid_point(n - k, n), -grid_point(k, n));
        }
        assert_eq!(wrap(PI), -PI);
        assert_eq!(wrap(-PI), -PI);
        assert!((wrap(3.0 * PI + 0.1) - (-PI + 0.1)).abs() < 1e-14);
    }

    #[test]
    fn paper_surface_roots_are_roots_of_the_kinematic_m_and_of_kappa() {
        let r = Robot::paper();
        let s = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        assert_eq!(s.step, 2f64.to_radians());
        let max_m = max_abs_m(&r);
        assert!(!s.roots.is_empty());
        // Random θ3 and base attitude for each root (Property 1: neither matters).
        let mut rng = 0x2545F4914F6CDD1Du64;
        let mut uniform = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            -PI + 2.0 * PI * (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for &(a, b) in &s.roots {
            assert!((-PI..PI).contains(&a) && (-PI..PI).contains(&b));
            let (t3, phi0) = (uniform(), uniform());
            let v = numerator(&r, &state(a, b, t3, phi0)).unwrap();
            assert!(v.abs() <= 1e-10 * max_m, "|M({a}, {b})| = {v}");
            // κ from the Jacobian alone, against κ's own maximum on a grid at the same θ3, φ0.
            let kappa = r.kappa(&state(a, b, t3, phi0)).unwrap();
            let kmax = (0..72)
                .flat_map(|i| (0..72).map(move |k| (i, k)))
                .map(|(i, k)| {
                    let g = |v: usize| -PI + 5f64.to_radians() * v as f64;
                    r.kappa(&state(g(i), g(k), t3, phi0)).unwrap()
                })
                .fold(0.0, f64::max);
            assert!(kappa <= 1e-10 * kmax, "κ({a}, {b}) = {kappa}, κ max {kmax}");
        }
        // Sorted, no duplicates (exact zeros such as M(0, 0) = 0 kept once).
        for w in s.roots.windows(2) {
            assert!(w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[1].1 - w[0].1 > 1e-9), "{w:?}");
        }
        let origin = s.roots.iter().filter(|p| p.0 == 0.0 && p.1.abs() < 1e-12).count();
        assert_eq!(origin, 1);
        let seam = s.roots.iter().filter(|p| p.0 == 0.0 && (p.1.abs() - PI).abs() < 1e-12).count();
        assert_eq!(seam, 1, "M(0, ±π) = 0 once");
    }

    #[test]
    fn no_sign_change_on_a_fine_grid_is_missed() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let sub = SurfaceOptions::default().subgrid_step;
        // Every 4th column of the default 2° grid (the ±180° and 0° columns among them), plus
        // off-grid columns.
        let mut cols: Vec<f64> = (0..180).step_by(4).map(|j| grid_point(j, 180)).collect();
        // (near ±π: off-grid columns just inside the seam)
        cols.extend([0.0123, -1.9876, 2.7, -PI + 2e-6, PI - 2e-6]);
        for t1 in cols {
            let roots = section_roots(&m, t1, sub).unwrap();
            let changes = brute_sign_changes(&r, t1, 36000); // 0.01°
            for iv in &changes {
                assert!(
                    roots.iter().any(|&x| in_interval(x, *iv)),
                    "θ1 = {t1}: sign change in {iv:?} has no root; roots {roots:?}"
                );
            }
            // And the other way round: the closed form has exactly these roots.
            let exact = closed_form_roots(&m.section(t1));
            assert_eq!(roots.len(), exact.len(), "θ1 = {t1}");
            for e in &exact {
                assert!(
                    roots.iter().any(|x| angle_diff(*x, *e).abs() <= 1e-12),
                    "θ1 = {t1}: exact root {e} not in {roots:?}"
                );
            }
        }
    }

    #[test]
    fn close_and_double_roots_are_found_for_any_subgrid() {
        // M = α + R cos(θ2 − 0.3): roots 0.3 ± acos(−α/R), 2.8e-5 rad apart for α = −R(1 − 1e-10),
        // far below any sub-grid step; a double root for α = −R.
        let (b, g) = (0.3f64.cos(), 0.3f64.sin());
        for sub in [1f64.to_radians(), 0.01f64.to_radians(), PI] {
            let grid = Subgrid::new(sub);
            let close = Section { theta1: 0.0, alpha: -(1.0 - 1e-10), beta: b, gamma: g };
            let roots = grid.roots(&close);
            let exact = closed_form_roots(&close);
            assert_eq!(roots.len(), 2, "{roots:?}");
            for (x, e) in roots.iter().zip(&exact) {
                assert!((x - e).abs() <= 1e-9, "{x} vs {e}"); // double-root conditioning
                assert!(close.value(*x).abs() <= 1e-15);
            }
            let double = Section { alpha: -1.0, ..close };
            let roots = grid.roots(&double);
            assert_eq!(roots.len(), 1, "{roots:?}");
            assert!((roots[0] - 0.3).abs() <= 1e-15);
            let none = Section { alpha: -(1.0 + 1e-9), ..close };
            assert!(grid.roots(&none).is_empty());
        }
    }

    #[test]
    fn property_2_symmetry_of_the_sweep() {
        for step in [2.0f64, 7.0, 15.0] {
            let opts = SurfaceOptions { step: step.to_radians(), ..SurfaceOptions::default() };
            let s = singular_surface(&Robot::paper(), &opts, None).unwrap();
            assert_symmetric(&s);
        }
    }

    fn assert_symmetric(s: &Surface) {
        for &(a, b) in &s.roots {
            let (ma, mb) = (wrap(-a), wrap(-b));
            // The grid is exactly symmetric, except that the column fl(−π) mirrors to fl(π),
            // 2.4e-16 away on the circle: the root moves by that times the slope dθ2/dθ1.
            let (g1, g2) = s.function.gradient(a, b);
            let tol = 1e-12 + 4e-16 * (g1 / g2).abs();
            assert!(
                s.roots.iter().any(|&(x, y)| x == ma && angle_diff(y, mb).abs() <= tol),
                "({a}, {b}) has no mirror root"
            );
        }
    }

    fn assert_branches_valid(robot: &Robot, s: &Surface, h0: f64) {
        let max_m = max_abs_m(robot);
        assert!(!s.branches.is_empty());
        for b in &s.branches {
            assert!(b.len() >= 2);
            for p in b {
                assert!(p.0.abs() <= PI + 1e-12 && p.1.abs() <= PI + 1e-12, "{p:?}");
                let v = m_jac(robot, p.0, p.1);
                assert!(v.abs() <= 1e-10 * max_m, "branch point {p:?}: M = {v}");
            }
            for w in b.windows(2) {
                let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
                assert!(d <= 1.5 * h0, "gap {d} between {:?} and {:?}", w[0], w[1]);
            }
            // Each piece is closed, or ends on the border of the square.
            let on_border =
                |p: &(f64, f64)| (p.0.abs() - PI).abs() < 1e-9 || (p.1.abs() - PI).abs() < 1e-9;
            let closed = (b[0].0 - b[b.len() - 1].0).hypot(b[0].1 - b[b.len() - 1].1) < 1e-9;
            assert!(
                closed || (on_border(&b[0]) && on_border(&b[b.len() - 1])),
                "open piece from {:?} to {:?}",
                b[0],
                b[b.len() - 1]
            );
        }
        // Every sweep root is on a traced curve (within a chord's sagitta of a vertex).
        for &(a, c) in &s.roots {
            let near = s
                .branches
                .iter()
                .flatten()
                .any(|p| angle_diff(p.0, a).abs().hypot(angle_diff(p.1, c).abs()) <= 0.75 * h0);
            assert!(near, "root ({a}, {c}) is on no branch");
        }
    }

    #[test]
    fn paper_branches_are_connected_curves_on_m_zero() {
        let r = Robot::paper();
        let opts = SurfaceOptions::default();
        let s = singular_surface(&r, &opts, None).unwrap();
        assert_branches_valid(&r, &s, opts.trace_step);
    }

    /// A short, high-inertia second link: the curves wind around θ2 near θ1 = 0 and θ1 = π,
    /// with turning points (vertical tangents) in θ1; most columns have no root.
    fn flywheel_robot() -> Robot {
        Robot::new(
            None,
            Base { mass: 100.0, inertia: 10.0, joint_offset: 3.0 },
            vec![
                Link { mass: 10.0, inertia: 0.1, length: 2.0, com: 0.5 },
                Link { mass: 10.0, inertia: 50.0, length: 0.3, com: 0.5 },
                Link { mass: 1.0, inertia: 0.01, length: 0.5, com: 0.5 },
            ],
        )
        .unwrap()
    }

    #[test]
    fn curves_with_turning_points() {
        let r = flywheel_robot();
        let opts = SurfaceOptions::default();
        let s = singular_surface(&r, &opts, None).unwrap();
        let columns_with_roots =
            s.roots.iter().map(|p| p.0.to_bits()).collect::<std::collections::BTreeSet<_>>();
        assert!(columns_with_roots.len() < 30, "{}", columns_with_roots.len());
        assert_branches_valid(&r, &s, opts.trace_step);
        assert_symmetric(&s);
        // The turning point θ1* (|α| = R, a double root) by bisection; just inside it the two
        // roots are 6.5e-4 rad (1e-8 from θ1*) or 6.5e-6 rad (1e-12) apart, and both are found.
        let m = s.function;
        let excess = |t1: f64| {
            let sec = m.section(t1);
            sec.alpha.abs() - sec.beta.hypot(sec.gamma)
        };
        let (mut lo, mut hi) = (0.0, 0.5);
        assert!(excess(lo) < 0.0 && excess(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) < 0.0 { lo = mid } else { hi = mid }
        }
        for t1 in [lo - 1e-12, lo - 1e-8, -(lo - 1e-8)] {
            let roots = section_roots(&m, t1, opts.subgrid_step).unwrap();
            let exact = closed_form_roots(&m.section(t1));
            assert_eq!(roots.len(), 2, "θ1 = {t1}: {roots:?}");
            // Both roots in one sub-grid interval: a sign test on the grid alone misses them.
            assert!(angle_diff(roots[1], roots[0]).abs() < 0.1 * opts.subgrid_step);
            for e in &exact {
                assert!(roots.iter().any(|x| angle_diff(*x, *e).abs() <= 1e-9), "θ1 = {t1}");
            }
            for iv in brute_sign_changes(&r, t1, 36000) {
                assert!(roots.iter().any(|&x| in_interval(x, iv)), "θ1 = {t1}: missed {iv:?}");
            }
        }
        assert!(section_roots(&m, hi + 1e-8, opts.subgrid_step).unwrap().is_empty());
        assert!(section_roots(&m, 0.1, 0.0).is_err());
        assert!(section_roots(&m, f64::NAN, 0.1).is_err());
    }

    #[test]
    fn progress_is_reported_for_every_column() {
        let calls = AtomicUsize::new(0);
        let last = AtomicUsize::new(0);
        let cb = |done: usize, total: usize| {
            assert_eq!(total, 36);
            calls.fetch_add(1, Ordering::Relaxed);
            last.fetch_max(done, Ordering::Relaxed);
        };
        let opts = SurfaceOptions { step: 10f64.to_radians(), ..SurfaceOptions::default() };
        singular_surface(&Robot::paper(), &opts, Some(&cb)).unwrap();
        assert_eq!(calls.load(Ordering::Relaxed), 36);
        assert_eq!(last.load(Ordering::Relaxed), 36);
    }

    #[test]
    fn bad_input_is_an_error() {
        let r = Robot::paper();
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY, 3.2] {
            let opts = SurfaceOptions { step, ..SurfaceOptions::default() };
            let e = singular_surface(&r, &opts, None).unwrap_err();
            assert!(e.to_string().contains("surface step"), "{e}");
        }
        let opts = SurfaceOptions { subgrid_step: 0.0, ..SurfaceOptions::default() };
        assert!(singular_surface(&r, &opts, None).is_err());
        let opts = SurfaceOptions { trace_step: 0.5, ..SurfaceOptions::default() };
        assert!(singular_surface(&r, &opts, None).is_err());
        let two = Robot::new(None, *r.base(), r.links()[..2].to_vec()).unwrap();
        assert_eq!(
            singular_surface(&two, &SurfaceOptions::default(), None).unwrap_err(),
            Error::NeedsThreeLinks { links: 2 }
        );
        assert!(numerator(&two, &State::new(0.0, vec![0.0, 0.0])).is_err());
    }

    #[test]
    fn deterministic() {
        let r = Robot::paper();
        let a = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        let b = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        assert_eq!(a, b);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        #[test]
        fn random_robots_closed_form_matches_definition(
            robot in robot_strategy(),
            a in -PI..PI, b in -PI..PI, t3 in -PI..PI, phi0 in -PI..PI,
        ) {
            let m = SingularFunction::new(&robot).unwrap();
            let scale = m.bound();
            let v = numerator(&robot, &state(a, b, t3, phi0)).unwrap();
            prop_assert!((m.value(a, b) - v).abs() <= 1e-11 * scale);
            prop_assert!((m_jac(&robot, a, b) - v).abs() <= 1e-12 * scale, "θ3 dependence");
            let mirrored = numerator(&robot, &state(-a, -b, -t3, 0.3)).unwrap();
            prop_assert!((v + mirrored).abs() <= 1e-12 * scale, "M not odd");
        }

        #[test]
        fn random_robots_surface(robot in robot_strategy()) {
            let opts = SurfaceOptions { step: 12f64.to_radians(), ..SurfaceOptions::default() };
            let s = singular_surface(&robot, &opts, None).unwrap();
            let m = s.function;
            let max_m = max_abs_m(&robot);
            for &(a, b) in &s.roots {
                let v = m_jac(&robot, a, b);
                prop_assert!(v.abs() <= 1e-10 * max_m, "|M({}, {})| = {}", a, b, v);
            }
            assert_symmetric(&s);
            assert_branches_valid(&robot, &s, opts.trace_step);
            // Every sweep column against the closed form and a 0.05° brute grid.
            let n = grid_count(opts.step);
            for j in 0..n {
                let t1 = grid_point(j, n);
                let col: Vec<f64> = s.roots.iter().filter(|p| p.0 == t1).map(|p| p.1).collect();
                for iv in brute_sign_changes(&robot, t1, 7200) {
                    prop_assert!(col.iter().any(|&x| in_interval(x, iv)), "missed {:?}", iv);
                }
                let exact = closed_form_roots(&m.section(t1));
                prop_assert_eq!(col.len(), exact.len());
            }
        }
    }
}
