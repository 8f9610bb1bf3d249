//! Least-time reshaping of a solved reconfiguration ([`ReconfigOptions::min_time_work`]).
//!
//! The Basis-Algorithm solve minimises the joint-path energy `∫|θ'|² ds`; under a joint-rate
//! limit `ω` the duration of a path on its rate-optimal time law is instead
//!
//! `T(a) = ∫₀¹ max_i |θ_i'(s)| ds / ω`, `θ'(s) = Δ + Σ_k a_k kπ cos(kπs)`,
//!
//! (one joint at the limit at every instant). The time-optimal motion is bang-bang (every joint
//! at `±ω`), which the energy's smooth loops are far from. From the energy solution the
//! coefficients (padded to at least [`MIN_TIME_HARMONICS`] harmonics) are moved down `T` on the
//! constraint surface `g(a) = φ0(1) − φ0* = 0`: the max is smoothed to the `p`-norm
//! `N_p(v) = (Σ_i |v_i|^p)^{1/p}` (`N_p ≥ max_i |v_i| ≥ N_p / n^{1/p}`), `p` raised through
//! [`P_SCHEDULE`]; each step is the gradient of `∫ N_p(θ') ds` projected on the tangent of the
//! constraint, with a backtracking line search, followed by Newton restoration of the
//! constraint along `∇g` (exact, from the solver's quadrature). The result replaces the energy
//! solution only when it meets the solver's tolerance with a converged quadrature (twice the
//! subintervals agree) and its rate-optimal duration is shorter.
//!
//! Under an acceleration limit `α` (a [`Timing`] from the plan) the nearly bang-bang optimum of
//! `T` pays for its sharp reversals on the limited law, so the objective becomes the time on
//! the maximum-velocity curve of both limits at constant `ṡ`,
//! `∫₀¹ max_i max(|θ_i'|/ω, √(|θ_i''|/α)) ds` (smoothed by the same p-norm over the `2n`
//! terms), with at least [`MIN_ACCEL_TIME_HARMONICS`] harmonics; and the energy solution and the
//! point each exponent's descent ends at are all timed on the plan's own law (rest to rest,
//! every declared limit), the shortest kept.
//!
//! That surrogate ignores the joint acceleration `θ' s̈` of the changing path speed (`θ̈ = θ' s̈ +
//! θ'' ṡ²`), which the rest-to-rest law spends most of its time in, so with a [`Timing`] the
//! reshaping ends with a descent of the law's own duration from the shortest of those points
//! ([`law_descent`]: quasi-Newton on the constraint surface, the gradient by forward
//! differences of the law on a coarser grid), within what is left of the work budget, kept
//! when the plan's law times it shorter.

use super::solver::{constraint, solve_intervals};
use super::timing::TIME_LAW_INTERVALS;
use super::{ReconfigOptions, Reconfiguration, TimeScaling};
use crate::model::Robot;
use crate::timelaw::TimeLaw;
use std::f64::consts::PI;

/// Fewest sine harmonics per joint of a reshaped path (more allow a closer approach to the
/// bang-bang motion; the cost of each constraint evaluation grows with them).
pub const MIN_TIME_HARMONICS: usize = 8;
/// … under an acceleration limit (the rounded reversals of the joints need finer shapes; each
/// harmonic adds `n` coordinates to the forward differences of the law descent).
pub const MIN_ACCEL_TIME_HARMONICS: usize = 12;
/// Exponents of the smoothed maximum, in order (continuation from smooth to nearly the max).
const P_SCHEDULE: [f64; 5] = [8.0, 16.0, 32.0, 64.0, 128.0];
/// Midpoint samples of `s` in the duration's quadrature.
const SAMPLES: usize = 512;
/// Most accepted steps per exponent.
const STEPS_PER_P: usize = 200;
/// An exponent's descent ends when a step gains less than this fraction of the duration.
const SETTLED: f64 = 1e-6;
/// Newton restorations of the constraint per trial point.
const RESTORE_ITERATIONS: usize = 8;
/// Most quasi-Newton steps of the descent on the law's own duration ([`law_descent`]).
const LAW_STEPS: usize = 100;
/// Backtracks of its line search per step.
const LAW_BACKTRACKS: usize = 12;
/// Its first step's length in the energy's metric (as the surrogate's line search starts).
const LAW_FIRST_STEP: f64 = 1e-2;
/// Forward-difference step of its gradient, rad.
const LAW_DIFFERENCE_STEP: f64 = 1e-6;
/// Grid intervals of the law it descends (an eighth of [`TIME_LAW_INTERVALS`], at an eighth
/// of the cost; the point it reaches is judged on the plan's own law).
const SEARCH_LAW_INTERVALS: usize = TIME_LAW_INTERVALS / 8;
/// The work ([`ReconfigOptions::min_time_work`], quadrature subintervals) one law evaluation
/// on [`SEARCH_LAW_INTERVALS`] counts for: its cost in constraint subintervals (≈ 0.75 ms
/// against ≈ 3.6 µs for a subinterval of a three-joint, 12-harmonic path).
const LAW_EVALUATION_WORK: usize = 192;
/// Constraint residual a trial point must reach to be accepted, rad (then polished to the
/// solver's tolerance).
const TRIAL_RESIDUAL: f64 = 1e-10;

/// A constraint evaluation: `g(a) − wanted` and its gradient, `None` past the work budget.
type Eval<'a> = dyn FnMut(&[f64], &mut [f64]) -> Option<f64> + 'a;

/// The time law a reshaped path will run on when the plan declares limits beyond the joint
/// rate ([`crate::reconfigure::plan_reconfiguration_timed`]).
#[derive(Clone, Copy)]
pub struct Timing<'a> {
    /// The joint-acceleration limit of the law, rad/s²: the descent's objective weighs it.
    pub joint_accel: Option<f64>,
    /// The law of a path on a grid of the given number of intervals (`None` when it cannot be
    /// timed): its duration is the measure by which the reshaping chooses among the energy
    /// solution and the points of its descent, and the objective of the final descent.
    pub law: &'a dyn Fn(&Reconfiguration, usize) -> Option<TimeLaw>,
}

/// The path's samples: `rates[j][k − 1] = kπ cos(kπ s_j)` (`θ'` per coefficient) and, with an
/// acceleration term, `curv[j][k − 1] = −(kπ)² sin(kπ s_j)` (`θ''`), at the midpoints `s_j`.
struct Table {
    rates: Vec<Vec<f64>>,
    curv: Vec<Vec<f64>>,
    /// `c = ω²/α`: the acceleration term of joint `i` is `√(c |θ_i''|)` (rad, as `|θ_i'|`).
    accel_scale: Option<f64>,
}

impl Table {
    fn new(harmonics: usize, accel_scale: Option<f64>) -> Table {
        let s = |j: usize| (j as f64 + 0.5) / SAMPLES as f64;
        let rates = (0..SAMPLES)
            .map(|j| {
                (1..=harmonics).map(|h| h as f64 * PI * (h as f64 * PI * s(j)).cos()).collect()
            })
            .collect();
        let curv = if accel_scale.is_some() {
            (0..SAMPLES)
                .map(|j| {
                    (1..=harmonics)
                        .map(|h| -(h as f64 * PI).powi(2) * (h as f64 * PI * s(j)).sin())
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        Table { rates, curv, accel_scale }
    }
}

/// The smoothed duration `∫ N_p(θ'(s)) ds` (in units of rad, i.e. `ω T`) and its gradient in
/// the coefficients, on the fixed midpoint samples of `table`. With an acceleration term the
/// norm is over `(|θ_i'|, √(c |θ_i''|))`: `1/ṡ` on the maximum-velocity curve of a rate limit
/// `ω` and an acceleration limit `α` at constant `ṡ` is `max_i max(|θ_i'|/ω, √(|θ_i''|/α))`.
fn smoothed_duration(
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    table: &Table,
    p: f64,
    grad: &mut [f64],
) -> f64 {
    let n = delta.len();
    grad.iter_mut().for_each(|g| *g = 0.0);
    let w = 1.0 / table.rates.len() as f64;
    let mut total = 0.0;
    let mut v = vec![0.0; n];
    let mut c = vec![0.0; n];
    for (j, row) in table.rates.iter().enumerate() {
        v.copy_from_slice(delta);
        for k in 0..harmonics {
            for i in 0..n {
                v[i] += a[k * n + i] * row[k];
            }
        }
        let mut m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if let Some(scale) = table.accel_scale {
            let crow = &table.curv[j];
            c.iter_mut().for_each(|x| *x = 0.0);
            for k in 0..harmonics {
                for i in 0..n {
                    c[i] += a[k * n + i] * crow[k];
                }
            }
            c.iter_mut().for_each(|x| *x = (scale * x.abs()).sqrt() * x.signum());
            m = c.iter().fold(m, |m, x| m.max(x.abs()));
        }
        if m == 0.0 {
            continue;
        }
        let mut sum: f64 = v.iter().map(|x| (x.abs() / m).powf(p)).sum();
        if table.accel_scale.is_some() {
            sum += c.iter().map(|x| (x.abs() / m).powf(p)).sum::<f64>();
        }
        let norm = m * sum.powf(1.0 / p);
        total += w * norm;
        for i in 0..n {
            // ∂N_p/∂v_i = (|v_i|/N_p)^{p−1} sign(v_i).
            let d = (v[i].abs() / norm).powf(p - 1.0) * v[i].signum();
            for k in 0..harmonics {
                grad[k * n + i] += w * d * row[k];
            }
        }
        if let Some(scale) = table.accel_scale {
            let crow = &table.curv[j];
            for i in 0..n {
                // u = √(c|x|) sign x: ∂N_p/∂x = (|u|/N_p)^{p−1} sign(u) · c / (2|u|).
                if c[i] == 0.0 {
                    continue;
                }
                let d =
                    (c[i].abs() / norm).powf(p - 1.0) * c[i].signum() * scale / (2.0 * c[i].abs());
                for k in 0..harmonics {
                    grad[k * n + i] += w * d * crow[k];
                }
            }
        }
    }
    total
}

/// Newton on `g` along `∇g` (the least-norm correction), from `x`: the residual reached when
/// it is within `tol`.
fn restore(x: &mut [f64], eval: &mut Eval, tol: f64) -> Option<f64> {
    let mut gg = vec![0.0; x.len()];
    let mut r = eval(x, &mut gg)?;
    for _ in 0..RESTORE_ITERATIONS {
        if !r.is_finite() {
            return None;
        }
        if r.abs() <= tol {
            return Some(r);
        }
        let norm2: f64 = gg.iter().map(|g| g * g).sum();
        if norm2 == 0.0 {
            return None;
        }
        x.iter_mut().zip(&gg).for_each(|(xi, gi)| *xi -= r * gi / norm2);
        r = eval(x, &mut gg)?;
    }
    (r.abs() <= tol).then_some(r)
}

/// The projected descent of the smoothed duration on the constraint surface.
struct Descent<'a> {
    delta: &'a [f64],
    harmonics: usize,
    /// `W⁻¹ = diag((kπ)⁻²)`, per coefficient.
    inv_w: Vec<f64>,
    /// The line search's current step (kept from one exponent to the next).
    step: f64,
}

impl Descent<'_> {
    /// Descends from `a` for each exponent of `schedule` in turn; pushes the point reached at
    /// the end of each exponent but the first onto `snapshots` (and always the last point).
    /// `false` when the work budget ran out (`exhausted`).
    fn run(
        &mut self,
        table: &Table,
        schedule: &[f64],
        a: &mut Vec<f64>,
        eval: &mut Eval,
        exhausted: &dyn Fn() -> bool,
        snapshots: &mut Vec<Vec<f64>>,
    ) -> bool {
        let (k, m) = (self.harmonics, a.len());
        let mut gt = vec![0.0; m];
        let mut gg = vec![0.0; m];
        let mut scratch = vec![0.0; m];
        let mut alive = true;
        'schedule: for (e, &p) in schedule.iter().enumerate() {
            if e > 0 {
                snapshots.push(a.clone());
            }
            let mut t = smoothed_duration(self.delta, a, k, table, p, &mut gt);
            for _ in 0..STEPS_PER_P {
                if eval(a, &mut gg).is_none() {
                    alive = false;
                    break 'schedule;
                }
                // The steepest descent in the energy's metric `W = diag((kπ)²)` (the harmonics
                // weighted as in `∫|θ'|² ds`, so the high ones do not take over the step)
                // projected on the constraint's tangent: `d = −W⁻¹(∇T − λ∇g)`, `∇g·d = 0`.
                let inv_w = &self.inv_w;
                let norm2: f64 = gg.iter().zip(inv_w).map(|(g, w)| g * g * w).sum();
                if norm2.is_nan() || norm2 <= 0.0 {
                    break 'schedule;
                }
                let along: f64 =
                    gt.iter().zip(&gg).zip(inv_w).map(|((x, y), w)| x * y * w).sum::<f64>() / norm2;
                let d: Vec<f64> =
                    gt.iter().zip(&gg).zip(inv_w).map(|((x, y), w)| -(x - along * y) * w).collect();
                let slope: f64 = d.iter().zip(&gt).map(|(x, y)| -x * y).sum();
                if slope.sqrt() < 1e-9 {
                    break;
                }
                let mut accepted = false;
                for _ in 0..20 {
                    let mut trial: Vec<f64> =
                        a.iter().zip(&d).map(|(x, y)| x + self.step * y).collect();
                    if restore(&mut trial, eval, TRIAL_RESIDUAL).is_some() {
                        let tt = smoothed_duration(self.delta, &trial, k, table, p, &mut scratch);
                        if tt < t - 1e-4 * self.step * slope {
                            let gain = t - tt;
                            *a = trial;
                            t = tt;
                            std::mem::swap(&mut gt, &mut scratch);
                            if gain < SETTLED * t {
                                // Settled at this exponent (the next one sharpens the max).
                                break;
                            }
                            accepted = true;
                            self.step *= 2.0;
                            break;
                        }
                    } else if exhausted() {
                        alive = false;
                        break 'schedule;
                    }
                    self.step *= 0.5;
                }
                if !accepted {
                    break;
                }
            }
        }
        snapshots.push(a.clone());
        alive
    }
}

/// Quasi-Newton (BFGS) descent of the law's duration `T(a)` (`law`; `None`, past the work
/// budget or where the law fails, ends the descent) on the constraint surface, from `x` (on it): the gradient by forward differences
/// (step [`LAW_DIFFERENCE_STEP`]), the direction `d = −H(∇T − λ∇g)` with `λ` such that
/// `∇g·d = 0` (`H` the inverse-Hessian estimate, started at `γ W⁻¹` with `γ` from the first
/// step), a backtracking (Armijo) line search whose trial points are restored to the
/// constraint by Newton along `∇g`, and the BFGS update on the projected gradients (skipped
/// when `sᵀy ≤ 0`). The duration of a rest-to-rest law is only piecewise smooth in `a` (the
/// active limits switch along `s`), which quasi-Newton steps cross far better than steepest
/// descent. Returns the last accepted point.
fn law_descent(
    mut x: Vec<f64>,
    law: &dyn Fn(&[f64]) -> Option<f64>,
    eval: &mut Eval,
    inv_w: &[f64],
) -> Vec<f64> {
    let m = x.len();
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let hv = |h: &[f64], v: &[f64]| -> Vec<f64> {
        (0..m).map(|r| dot(&h[r * m..(r + 1) * m], v)).collect()
    };
    // `(∇T, ∇g)` at `x` of duration `t`.
    let gradients = |x: &[f64], t: f64, eval: &mut Eval| -> Option<(Vec<f64>, Vec<f64>)> {
        let mut gt = vec![0.0; m];
        let mut y = x.to_vec();
        for j in 0..m {
            y[j] = x[j] + LAW_DIFFERENCE_STEP;
            gt[j] = (law(&y)? - t) / LAW_DIFFERENCE_STEP;
            y[j] = x[j];
        }
        let mut gg = vec![0.0; m];
        eval(x, &mut gg)?;
        Some((gt, gg))
    };
    // The projected gradient `∇T − λ∇g` and the direction `−H(∇T − λ∇g)`.
    let project = |h: &[f64], gt: &[f64], gg: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let (hg, hn) = (hv(h, gt), hv(h, gg));
        let lambda = dot(gg, &hg) / dot(gg, &hn);
        let pg = gt.iter().zip(gg).map(|(g, n)| g - lambda * n).collect();
        let d = hg.iter().zip(&hn).map(|(a, b)| lambda * b - a).collect();
        (pg, d)
    };
    let Some(mut t) = law(&x) else { return x };
    let Some((mut gt, mut gg)) = gradients(&x, t, eval) else { return x };
    let mut h = vec![0.0; m * m];
    for j in 0..m {
        h[j * m + j] = LAW_FIRST_STEP * inv_w[j];
    }
    let mut scaled = false;
    for _ in 0..LAW_STEPS {
        let (pg, d) = project(&h, &gt, &gg);
        let slope = -dot(&d, &pg);
        if !(slope.is_finite() && slope > 0.0) {
            break;
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..LAW_BACKTRACKS {
            let mut trial: Vec<f64> = x.iter().zip(&d).map(|(x, y)| x + step * y).collect();
            if restore(&mut trial, eval, TRIAL_RESIDUAL).is_some() {
                match law(&trial) {
                    Some(tt) if tt < t - 1e-4 * step * slope => {
                        accepted = Some((trial, tt));
                        break;
                    }
                    Some(_) => {}
                    None => return x,
                }
            }
            step *= 0.5;
        }
        let Some((xn, tn)) = accepted else { break };
        let Some((gtn, ggn)) = gradients(&xn, tn, eval) else { return xn };
        let (pgn, _) = project(&h, &gtn, &ggn);
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = pgn.iter().zip(&pg).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&s, &s).sqrt() * dot(&y, &y).sqrt() {
            if !scaled {
                // γ = sᵀy / yᵀW⁻¹y: the first step's curvature sets the scale of H.
                let gamma = sy / y.iter().zip(inv_w).map(|(v, w)| v * v * w).sum::<f64>();
                h.iter_mut().for_each(|v| *v = 0.0);
                for j in 0..m {
                    h[j * m + j] = gamma * inv_w[j];
                }
                scaled = true;
            }
            // H ← (I − ρ s yᵀ) H (I − ρ y sᵀ) + ρ s sᵀ, ρ = 1/sᵀy.
            let hy = hv(&h, &y);
            let (rho, yhy) = (1.0 / sy, dot(&y, &hy));
            for r in 0..m {
                for c in 0..m {
                    h[r * m + c] +=
                        (rho * rho * yhy + rho) * s[r] * s[c] - rho * (hy[r] * s[c] + s[r] * hy[c]);
                }
            }
        }
        (x, t, gt, gg) = (xn, tn, gtn, ggn);
    }
    x
}

impl Reconfiguration {
    /// Reshapes the solved path for least rate-limited duration (module docs); keeps it as it
    /// is when the reshaped one is not shorter or does not meet the tolerance. `wanted`: the
    /// base-attitude change, rad.
    pub(super) fn reshape_min_time(
        &mut self,
        robot: &Robot,
        wanted: f64,
        opts: &ReconfigOptions,
        timing: Option<Timing>,
    ) {
        if self.scaling != TimeScaling::RateOptimal || self.duration <= 0.0 {
            return;
        }
        let n = self.n();
        let accel = timing.and_then(|t| t.joint_accel);
        let fewest = if accel.is_some() { MIN_ACCEL_TIME_HARMONICS } else { MIN_TIME_HARMONICS };
        let k = self.harmonics.max(fewest);
        let m = k * n;
        let mut a = self.coeffs.clone();
        a.resize(m, 0.0);
        let intervals = solve_intervals(k);
        let start = self.start.joints.clone();
        let delta = self.delta.clone();
        // Subintervals evaluated, against the work budget (past it every evaluation fails).
        let work = std::cell::Cell::new(0usize);
        // Past the budget the best feasible point so far is kept.
        let budget = opts.min_time_work;
        let mut eval = |a: &[f64], grad: &mut [f64]| -> Option<f64> {
            work.set(work.get() + intervals);
            (work.get() <= budget)
                .then(|| constraint(robot, &start, &delta, a, k, intervals, grad) - wanted)
        };
        let exhausted = || work.get() > budget;
        let table = Table::new(k, accel.map(|alpha| self.max_joint_rate.powi(2) / alpha));
        let mut descent = Descent {
            delta: &delta,
            harmonics: k,
            inv_w: (0..m).map(|j| ((j / n + 1) as f64 * PI).powi(-2)).collect(),
            step: 1e-2,
        };
        // The points reached at the end of each exponent's descent (the candidates of `timing`).
        let mut snapshots: Vec<Vec<f64>> = Vec::new();
        let alive = descent.run(&table, &P_SCHEDULE, &mut a, &mut eval, &exhausted, &mut snapshots);
        let Some(timing) = timing else {
            let last = snapshots.pop().expect("the descent's end");
            if let Some(shaped) = self.polished(robot, wanted, opts, last)
                && shaped.duration < self.duration
            {
                *self = shaped;
            }
            return;
        };
        let timed = |r: &Reconfiguration| {
            (timing.law)(r, TIME_LAW_INTERVALS).map(|law| law.duration()).filter(|d| d.is_finite())
        };
        // The energy solution and the descent's points, each polished and timed on the law.
        let mut best = timed(self).unwrap_or(f64::INFINITY);
        for a in snapshots {
            let Some(shaped) = self.polished(robot, wanted, opts, a) else { continue };
            let Some(d) = timed(&shaped) else { continue };
            if d < best {
                best = d;
                *self = shaped;
            }
        }
        if !alive {
            return;
        }
        // Then the law's own duration, from the best of them.
        let base = self.clone();
        let law_of = |c: &[f64]| -> Option<f64> {
            work.set(work.get() + LAW_EVALUATION_WORK);
            if work.get() > budget {
                return None;
            }
            let r = Reconfiguration { coeffs: c.to_vec(), harmonics: k, ..base.clone() };
            (timing.law)(&r, SEARCH_LAW_INTERVALS).map(|l| l.duration()).filter(|d| d.is_finite())
        };
        let mut x = self.coeffs.clone();
        x.resize(m, 0.0);
        let x = law_descent(x, &law_of, &mut eval, &descent.inv_w);
        if let Some(shaped) = self.polished(robot, wanted, opts, x)
            && timed(&shaped).is_some_and(|d| d < best)
        {
            *self = shaped;
        }
    }

    /// The path of coefficients `a` (of [`MIN_TIME_HARMONICS`] or more harmonics) polished to
    /// the solver's tolerance, with its rate-optimal time law; `None` when the polish fails or
    /// the quadrature is not converged there (twice the subintervals disagree).
    fn polished(
        &self,
        robot: &Robot,
        wanted: f64,
        opts: &ReconfigOptions,
        mut a: Vec<f64>,
    ) -> Option<Reconfiguration> {
        let n = self.n();
        let k = a.len() / n;
        let intervals = solve_intervals(k);
        let start = &self.start.joints;
        let delta = &self.delta;
        let mut gg = vec![0.0; a.len()];
        // A few Newton steps from a point within 1e-10 rad, outside the budget of the descent.
        let mut r = constraint(robot, start, delta, &a, k, intervals, &mut gg) - wanted;
        for _ in 0..RESTORE_ITERATIONS {
            if !r.is_finite() || r.abs() <= opts.tolerance {
                break;
            }
            let norm2: f64 = gg.iter().map(|g| g * g).sum();
            if norm2 == 0.0 {
                return None;
            }
            a.iter_mut().zip(&gg).for_each(|(x, g)| *x -= r * g / norm2);
            r = constraint(robot, start, delta, &a, k, intervals, &mut gg) - wanted;
        }
        if r.is_nan() || r.abs() > opts.tolerance {
            return None;
        }
        let r_fine = constraint(robot, start, delta, &a, k, 2 * intervals, &mut gg) - wanted;
        if (r_fine - r).is_nan() || (r_fine - r).abs() > 0.1 * opts.tolerance {
            return None;
        }
        let mut shaped = Reconfiguration {
            coeffs: a,
            harmonics: k,
            attitude_error: r.abs(),
            time_pieces: Vec::new(),
            ..self.clone()
        };
        shaped.apply_time_scaling();
        Some(shaped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reconfigure::tests::k1_to_m1;
    use crate::reconfigure::{TIME_LAW_INTERVALS, WORK_BUDGET, plan_reconfiguration_timed};
    use crate::timelaw::{Boundary, Bounds};

    /// The smoothed duration's gradient, with and without the acceleration term, against
    /// central differences.
    #[test]
    fn smoothed_duration_gradient_matches_finite_differences() {
        let (n, k) = (3, 4);
        let delta = [0.7, -0.4, 0.2];
        let a: Vec<f64> = (0..n * k).map(|j| 0.05 * ((j as f64 * 1.7).sin() + 0.3)).collect();
        for scale in [None, Some(0.4)] {
            let table = Table::new(k, scale);
            let mut grad = vec![0.0; n * k];
            let mut scratch = vec![0.0; n * k];
            smoothed_duration(&delta, &a, k, &table, 16.0, &mut grad);
            for j in 0..n * k {
                let h = 1e-6;
                let (mut up, mut down) = (a.clone(), a.clone());
                up[j] += h;
                down[j] -= h;
                let fd = (smoothed_duration(&delta, &up, k, &table, 16.0, &mut scratch)
                    - smoothed_duration(&delta, &down, k, &table, 16.0, &mut scratch))
                    / (2.0 * h);
                assert!(
                    (fd - grad[j]).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "{scale:?} {j}: {fd} vs {}",
                    grad[j]
                );
            }
        }
    }

    /// Under an acceleration limit the reshaping judged on the limited law (rest to rest) is
    /// shorter on that law than the rate-only reshaping and than the energy solution, and still
    /// reaches the target attitude.
    #[test]
    fn reshaping_judged_on_the_accel_limited_law_is_shorter_there() {
        let (robot, k1, m1) = k1_to_m1();
        let bounds = Bounds {
            joint_rate: 50f64.to_radians(),
            joint_accel: Some(100f64.to_radians()),
            joint_torque: None,
            base_rate: None,
        };
        let timed = |r: &Reconfiguration, intervals: usize| {
            r.time_optimal(&robot, &bounds, intervals, Boundary::Rest, Boundary::Rest).ok()
        };
        let law = |r: &Reconfiguration| timed(r, TIME_LAW_INTERVALS).map(|l| l.duration());
        let energy =
            plan_reconfiguration_timed(&robot, &k1, &m1, &ReconfigOptions::default(), None)
                .unwrap();
        let opts = ReconfigOptions { min_time_work: WORK_BUDGET / 8, ..Default::default() };
        let rate_only = plan_reconfiguration_timed(&robot, &k1, &m1, &opts, None).unwrap();
        let timing = Timing { joint_accel: bounds.joint_accel, law: &timed };
        let timed = plan_reconfiguration_timed(&robot, &k1, &m1, &opts, Some(timing)).unwrap();
        let (te, tr, tt) = (law(&energy).unwrap(), law(&rate_only).unwrap(), law(&timed).unwrap());
        eprintln!(
            "K1→M1 at 100 °/s²: energy {te:.4} s, rate-only reshaping {tr:.4} s, timed {tt:.4} s"
        );
        assert!(tt < tr && tt < te, "{tt} vs {tr}, {te}");
        // With the descent of the law's own duration: 3.330 s.
        assert!(tt <= 3.34, "{tt}");
        assert!(timed.harmonics() >= MIN_ACCEL_TIME_HARMONICS);
        assert!(timed.attitude_error() <= 1e-12);
        let end = robot.integrate_base_attitude(k1.base_attitude, &timed, 0.0, 1.0, 4000).unwrap();
        assert!((end.base_attitude - m1.base_attitude).abs() < 1e-10);
    }
}
