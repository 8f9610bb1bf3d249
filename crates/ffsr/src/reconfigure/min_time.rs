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

use super::solver::{constraint, solve_intervals};
use super::{ReconfigOptions, Reconfiguration, TimeScaling};
use crate::model::Robot;
use std::f64::consts::PI;

/// Fewest sine harmonics per joint of a reshaped path (more allow a closer approach to the
/// bang-bang motion; the cost of each constraint evaluation grows with them).
pub const MIN_TIME_HARMONICS: usize = 8;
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
/// Constraint residual a trial point must reach to be accepted, rad (then polished to the
/// solver's tolerance).
const TRIAL_RESIDUAL: f64 = 1e-10;

/// A constraint evaluation: `g(a) − wanted` and its gradient, `None` past the work budget.
type Eval<'a> = dyn FnMut(&[f64], &mut [f64]) -> Option<f64> + 'a;

/// The smoothed duration `∫ N_p(θ'(s)) ds` (in units of rad, i.e. `ω T`) and its gradient in
/// the coefficients, on the fixed midpoint samples `cos_table[j][k − 1] = kπ cos(kπ s_j)`.
fn smoothed_duration(
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    cos_table: &[Vec<f64>],
    p: f64,
    grad: &mut [f64],
) -> f64 {
    let n = delta.len();
    grad.iter_mut().for_each(|g| *g = 0.0);
    let w = 1.0 / cos_table.len() as f64;
    let mut total = 0.0;
    let mut v = vec![0.0; n];
    for row in cos_table {
        v.copy_from_slice(delta);
        for k in 0..harmonics {
            for i in 0..n {
                v[i] += a[k * n + i] * row[k];
            }
        }
        let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if m == 0.0 {
            continue;
        }
        let sum: f64 = v.iter().map(|x| (x.abs() / m).powf(p)).sum();
        let norm = m * sum.powf(1.0 / p);
        total += w * norm;
        for i in 0..n {
            // ∂N_p/∂v_i = (|v_i|/N_p)^{p−1} sign(v_i).
            let d = (v[i].abs() / norm).powf(p - 1.0) * v[i].signum();
            for k in 0..harmonics {
                grad[k * n + i] += w * d * row[k];
            }
        }
    }
    total
}

impl Reconfiguration {
    /// Reshapes the solved path for least rate-limited duration (module docs); keeps it as it
    /// is when the reshaped one is not shorter or does not meet the tolerance. `wanted`: the
    /// base-attitude change, rad.
    pub(super) fn reshape_min_time(&mut self, robot: &Robot, wanted: f64, opts: &ReconfigOptions) {
        if self.scaling != TimeScaling::RateOptimal || self.duration <= 0.0 {
            return;
        }
        let n = self.n();
        let k = self.harmonics.max(MIN_TIME_HARMONICS);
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
        let cos_table: Vec<Vec<f64>> = (0..SAMPLES)
            .map(|j| {
                let s = (j as f64 + 0.5) / SAMPLES as f64;
                (1..=k).map(|h| h as f64 * PI * (h as f64 * PI * s).cos()).collect()
            })
            .collect();
        // Newton on g along ∇g (the least-norm correction), from `x`; the residual reached.
        let restore = |x: &mut Vec<f64>, eval: &mut Eval, tol: f64| -> Option<f64> {
            let mut gg = vec![0.0; m];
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
        };
        let inv_w: Vec<f64> = (0..m).map(|j| ((j / n + 1) as f64 * PI).powi(-2)).collect();
        let mut gt = vec![0.0; m];
        let mut gg = vec![0.0; m];
        let mut scratch = vec![0.0; m];
        let mut step = 1e-2;
        'schedule: for &p in &P_SCHEDULE {
            let mut t = smoothed_duration(&delta, &a, k, &cos_table, p, &mut gt);
            for _ in 0..STEPS_PER_P {
                if eval(&a, &mut gg).is_none() {
                    break 'schedule;
                }
                // The steepest descent in the energy's metric `W = diag((kπ)²)` (the harmonics
                // weighted as in `∫|θ'|² ds`, so the high ones do not take over the step) projected
                // on the constraint's tangent: `d = −W⁻¹(∇T − λ∇g)`, `∇g·d = 0`.
                let norm2: f64 = gg.iter().zip(&inv_w).map(|(g, w)| g * g * w).sum();
                if norm2.is_nan() || norm2 <= 0.0 {
                    break 'schedule;
                }
                let along: f64 =
                    gt.iter().zip(&gg).zip(&inv_w).map(|((x, y), w)| x * y * w).sum::<f64>()
                        / norm2;
                let d: Vec<f64> = gt
                    .iter()
                    .zip(&gg)
                    .zip(&inv_w)
                    .map(|((x, y), w)| -(x - along * y) * w)
                    .collect();
                let slope: f64 = d.iter().zip(&gt).map(|(x, y)| -x * y).sum();
                if slope.sqrt() < 1e-9 {
                    break;
                }
                let mut accepted = false;
                for _ in 0..20 {
                    let mut trial: Vec<f64> = a.iter().zip(&d).map(|(x, y)| x + step * y).collect();
                    if restore(&mut trial, &mut eval, TRIAL_RESIDUAL).is_some() {
                        let tt = smoothed_duration(&delta, &trial, k, &cos_table, p, &mut scratch);
                        if tt < t - 1e-4 * step * slope {
                            let gain = t - tt;
                            a = trial;
                            t = tt;
                            if gain < SETTLED * t {
                                // Settled at this exponent (the next one sharpens the max).
                                std::mem::swap(&mut gt, &mut scratch);
                                break;
                            }
                            std::mem::swap(&mut gt, &mut scratch);
                            accepted = true;
                            step *= 2.0;
                            break;
                        }
                    } else if work.get() > budget {
                        break 'schedule;
                    }
                    step *= 0.5;
                }
                if !accepted {
                    break;
                }
            }
        }
        // Polish to the solver's tolerance (a few Newton steps from a point within 1e-10 rad,
        // outside the budget of the descent); the quadrature must be converged there.
        let mut exact = |a: &[f64], grad: &mut [f64]| {
            Some(constraint(robot, &start, &delta, a, k, intervals, grad) - wanted)
        };
        let Some(r) = restore(&mut a, &mut exact, opts.tolerance) else { return };
        let r_fine = constraint(robot, &start, &delta, &a, k, 2 * intervals, &mut gg) - wanted;
        if (r_fine - r).abs().is_nan() || (r_fine - r).abs() > 0.1 * opts.tolerance {
            return;
        }
        let mut shaped = Reconfiguration {
            coeffs: a,
            harmonics: k,
            attitude_error: r.abs(),
            time_pieces: Vec::new(),
            ..self.clone()
        };
        shaped.apply_time_scaling();
        if shaped.duration < self.duration {
            *self = shaped;
        }
    }
}
