//! The constraint solver of a reconfiguration: the sine coefficients of least joint-path
//! energy that reach the target base attitude, `min E(a)` subject to `g(a) = ∫₀¹ F(θ)·θ' ds =
//! φ0* − φ0ˢ` (module docs of [`crate::reconfigure`]), with a growing basis, fallback
//! strategies and a converged quadrature.

use super::ReconfigOptions;
use super::harmonic::{energy_weights, harmonics_at, path_joints_rates};
use crate::error::Error;
use crate::kinematics::State;
use crate::model::{MAX_BODIES, Robot};
use crate::quadrature::for_each_node;
use std::f64::consts::PI;

/// Most harmonics a solve accepts (the Newton system has `n·K + 1` unknowns; the budget keeps
/// one reconfiguration within milliseconds).
pub const MAX_SOLVE_HARMONICS: usize = 64;

/// Subintervals of the 8-point rule for the constraint integral. The integrand is a smooth
/// trigonometric composition whose highest frequency grows with the harmonics; 4 + 2K
/// subintervals reach machine precision on the paper case (checked against 16× more in the
/// tests). Large loops raise the frequency further: every solution is checked against twice
/// the subintervals and re-solved on a finer rule when they disagree ([`solve_checked`]).
pub(super) fn solve_intervals(harmonics: usize) -> usize {
    4 + 2 * harmonics
}

/// Most subintervals the accuracy check may ask for (a bound on the work of one solve).
pub(super) const MAX_INTERVALS: usize = 512;

/// `g(a) = ∫₀¹ F(θ)·θ' ds` and its exact gradient with respect to the coefficients.
pub(super) fn constraint(
    robot: &Robot,
    start: &[f64],
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    intervals: usize,
    grad: &mut [f64],
) -> f64 {
    grad.iter_mut().for_each(|g| *g = 0.0);
    let mut g = 0.0;
    let shape = Shape { start, delta, harmonics };
    add_constraint(robot, &shape, a, (0.0, 1.0, intervals), (&mut g, grad));
    g
}

/// A reconfiguration path without its coefficients: `θ(s) = start + delta·s + Σ_{k ≤ harmonics}
/// a_k sin(kπs)`, `s ∈ [0, 1]` (rad).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape<'a> {
    /// `θ(0)`, rad.
    pub(crate) start: &'a [f64],
    /// `θ(1) − θ(0)`, rad.
    pub(crate) delta: &'a [f64],
    /// Number of sine harmonics per joint.
    pub(crate) harmonics: usize,
}

/// Adds `∫_lo^hi F(θ)·θ' ds` to `g` and its gradient with respect to the coefficients to
/// `grad`, by the composite 8-point rule with `intervals` subintervals of `[lo, hi]`:
/// `∂(F·θ')/∂a_{k,i} = sin(kπs) Σ_m ∂F_m/∂θ_i θ'_m + F_i kπ cos(kπs)`.
pub(crate) fn add_constraint(
    robot: &Robot,
    shape: &Shape,
    a: &[f64],
    (lo, hi, intervals): (f64, f64, usize),
    (g, grad): (&mut f64, &mut [f64]),
) {
    let Shape { start, delta, harmonics } = *shape;
    let n = start.len();
    let mut q = [0.0; MAX_BODIES];
    let mut d = [0.0; MAX_BODIES];
    let mut field = [0.0; MAX_BODIES];
    let mut df = [[0.0; MAX_BODIES]; MAX_BODIES];
    // The basis at each node once, by recurrence (the gradient needs every harmonic).
    let (mut sin, mut cos) = ([0.0; MAX_SOLVE_HARMONICS], [0.0; MAX_SOLVE_HARMONICS]);
    let stacked = harmonics.min(MAX_SOLVE_HARMONICS);
    for_each_node(lo, hi, intervals, |s, w| {
        path_joints_rates(start, delta, a, harmonics, s, &mut q[..n], &mut d[..n]);
        robot.attitude_field(&q[..n], &mut field, &mut df);
        let mut value = 0.0;
        for i in 0..n {
            value += field[i + 1] * d[i];
        }
        *g += w * value;
        let mut dfd = [0.0; MAX_BODIES];
        for i in 0..n {
            dfd[i] = (0..n).map(|m| df[m + 1][i + 1] * d[m]).sum();
        }
        harmonics_at(s, stacked, &mut sin, &mut cos);
        for k in 1..=harmonics {
            let kp = k as f64 * PI;
            let (sk, ck) = if k <= stacked { (sin[k - 1], cos[k - 1]) } else { (kp * s).sin_cos() };
            for i in 0..n {
                grad[(k - 1) * n + i] += w * (sk * dfd[i] + field[i + 1] * kp * ck);
            }
        }
    });
}

pub(super) fn wanted_change(start: &State, target: &State) -> f64 {
    target.base_attitude - start.base_attitude
}

/// Finds the coefficients. Phase 1 iterates the minimum-energy correction of the linearised
/// constraint, `a ← μ W⁻¹∇g` (its fixed points are the KKT points), with backtracking on |r|:
/// robust, but only linearly convergent. Once its steps have settled, phase 2 runs Newton on
/// the KKT system `W a − μ∇g = 0, g = wanted` (Hessian of `g` by differences of the exact
/// gradient) for quadratic convergence. If Newton stalls — strong curvature with a large
/// multiplier, as for tiny reconfigurations whose base rotation must come from holonomy alone —
/// phase 1 resumes with a stricter settling test, and so on within the iteration budget.
fn solve_coefficients(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    warm: &[f64],
    opts: &ReconfigOptions,
) -> Result<Solve, Solve> {
    let m = w.len();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut a = warm.to_vec();
    let mut grad = vec![0.0; m];
    let mut trial_grad = vec![0.0; m];
    let mut r = eval(&a, &mut grad);
    let mut iterations = 0;
    let mut best = Solve { a: a.clone(), r, iterations: 0, optimal: false };
    let fail = |best: Solve, iterations: usize| Err(Solve { iterations, ..best });
    // Phase 1 hands over when |r| ≤ 1e-3 and its last step moved `a` by less than this
    // fraction; each failed Newton attempt divides it by 10.
    let mut settled = 0.05;

    loop {
        // Phase 1.
        loop {
            let stationary_enough = r.abs() <= 1e-3 || r.abs() <= opts.tolerance;
            if iterations >= opts.max_iterations {
                return fail(best, iterations);
            }
            let gwg: f64 = grad.iter().zip(w).map(|(g, wk)| g * g / wk).sum();
            if gwg.is_nan() || gwg <= 0.0 {
                // The base attitude does not respond to the joint path here.
                return fail(best, iterations);
            }
            let ga: f64 = grad.iter().zip(&a).map(|(g, x)| g * x).sum();
            let mu = (ga - r) / gwg;
            let step: Vec<f64> = (0..m).map(|i| mu * grad[i] / w[i] - a[i]).collect();
            if stationary_enough && norm(&step) <= settled * norm(&a).max(1e-12) {
                break;
            }
            iterations += 1;
            let mut lambda = 1.0;
            loop {
                let trial: Vec<f64> = a.iter().zip(&step).map(|(x, d)| x + lambda * d).collect();
                let rt = eval(&trial, &mut trial_grad);
                if rt.abs() < r.abs() || lambda < 1e-3 {
                    a = trial;
                    r = rt;
                    std::mem::swap(&mut grad, &mut trial_grad);
                    break;
                }
                lambda *= 0.5;
            }
            if !r.is_finite() {
                return fail(best, iterations);
            }
            if r.abs() < best.r.abs() {
                best = Solve { a: a.clone(), r, iterations, optimal: false };
            } else if iterations - best.iterations > STAGNATION {
                // Cycling without getting closer: let the other strategies take over.
                return fail(best, iterations);
            }
        }

        // Phase 2: Newton on the KKT system in z = (a, μ).
        let (a0, r0, grad0) = (a.clone(), r, grad.clone());
        match kkt_newton(eval, w, &mut a, &mut grad, &mut r, &mut iterations, opts) {
            Ok(()) => return Ok(Solve { a, r, iterations, optimal: true }),
            Err(()) => {
                if r.is_finite() && r.abs() < best.r.abs() {
                    best = Solve { a: a.clone(), r, iterations, optimal: false };
                }
                if iterations >= opts.max_iterations {
                    return fail(best, iterations);
                }
                // Back to the settled phase-1 iterate, with a stricter hand-over.
                (a, r, grad) = (a0, r0, grad0);
                settled *= 0.1;
            }
        }
    }
}

/// Phase-1 iterations without a new smallest residual after which it gives up.
const STAGNATION: usize = 40;

/// Coefficients of one solve and the residual `g(a) − wanted` they reach (rad); on failure,
/// the iterate with the smallest residual.
#[derive(Debug, Clone)]
pub(super) struct Solve {
    pub(super) a: Vec<f64>,
    pub(super) r: f64,
    pub(super) iterations: usize,
    /// A converged KKT point (minimum energy), not only a feasible point.
    pub(super) optimal: bool,
}

/// Newton's method for the underdetermined equation `g(a) = wanted`: each step is the
/// minimum-energy correction `Δa = −r W⁻¹∇g / (∇gᵀW⁻¹∇g)` of the linearised constraint (the
/// Gauss–Newton step in the energy metric), with backtracking on `|r|`. Quadratically
/// convergent wherever `∇g ≠ 0`; it does not minimise the energy, only moves as little as the
/// energy metric allows, so from a near-optimal iterate it lands on a near-optimal solution.
pub(super) fn project_feasible(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    from: Solve,
    tolerance: f64,
    max_iterations: usize,
) -> Result<Solve, Solve> {
    let m = w.len();
    let Solve { mut a, mut iterations, .. } = from;
    let optimal = false;
    let mut grad = vec![0.0; m];
    let mut trial_grad = vec![0.0; m];
    let mut r = eval(&a, &mut grad);
    for _ in 0..max_iterations {
        if r.abs() <= tolerance {
            return Ok(Solve { a, r, iterations, optimal });
        }
        let gwg: f64 = grad.iter().zip(w).map(|(g, wk)| g * g / wk).sum();
        if !(gwg.is_finite() && gwg > 0.0) {
            break;
        }
        iterations += 1;
        let mut lambda = 1.0;
        let mut moved = false;
        while lambda >= 1e-6 {
            let trial: Vec<f64> =
                (0..m).map(|i| a[i] - lambda * r * grad[i] / (w[i] * gwg)).collect();
            let rt = eval(&trial, &mut trial_grad);
            if rt.abs() < r.abs() {
                (a, r) = (trial, rt);
                std::mem::swap(&mut grad, &mut trial_grad);
                moved = true;
                break;
            }
            lambda *= 0.5;
        }
        if !moved {
            break;
        }
    }
    let out = Solve { a, r, iterations, optimal };
    if r.abs() <= tolerance { Ok(out) } else { Err(out) }
}

/// One basis size, every strategy, from the warm start `warm` (coefficients of this basis):
/// (1) the minimum-energy KKT solve; (2) if it fails, Newton projection onto the constraint
/// from its best iterate; (3) if that fails too, continuation in the target — the attitude
/// change is raised from what the warm start gives to the wanted one in steps, each solved
/// by projection from the previous solution (halving the step when one fails), so a far
/// target is reached through near ones; then a last KKT solve from the feasible point for the
/// energy, kept only if it converges.
fn solve_all_strategies(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    warm: &[f64],
    opts: &ReconfigOptions,
) -> Result<Solve, Solve> {
    let best = match solve_coefficients(eval, w, warm, opts) {
        Ok(s) => return Ok(s),
        Err(best) => best,
    };
    let best = match project_feasible(eval, w, best, opts.tolerance, 60) {
        Ok(s) => return Ok(polish(eval, w, s, opts)),
        Err(best) => best,
    };
    // Continuation: g_λ = g(warm) + λ (wanted − g(warm)), i.e. a shifted residual.
    let mut scratch = vec![0.0; w.len()];
    let r0 = eval(warm, &mut scratch);
    if !r0.is_finite() {
        return Err(best);
    }
    let mut current =
        Solve { a: warm.to_vec(), r: r0, iterations: best.iterations, optimal: false };
    let (mut lambda, mut dl) = (0.0f64, 0.125f64);
    while lambda < 1.0 {
        let next = (lambda + dl).min(1.0);
        let shift = (1.0 - next) * r0;
        let shifted = |a: &[f64], g: &mut [f64]| eval(a, g) - shift;
        let tol = if next >= 1.0 { opts.tolerance } else { 1e-10 };
        match project_feasible(&shifted, w, current.clone(), tol, 40) {
            Ok(s) => {
                current = s;
                lambda = next;
                dl = (dl * 1.5).min(0.25);
            }
            Err(_) if dl > 1e-3 => dl *= 0.5,
            Err(_) => {
                let r = eval(&current.a, &mut scratch);
                let reached = Solve { r, ..current };
                return Err(if reached.r.abs() < best.r.abs() { reached } else { best });
            }
        }
    }
    Ok(polish(eval, w, current, opts))
}

/// From a feasible point, the minimum-energy KKT solve once more; its result is kept when it
/// converges with less energy, else the feasible point is.
fn polish(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    feasible: Solve,
    opts: &ReconfigOptions,
) -> Solve {
    let energy = |a: &[f64]| a.iter().zip(w).map(|(x, wk)| wk * x * x).sum::<f64>();
    let spent = feasible.iterations;
    let short = ReconfigOptions { max_iterations: opts.max_iterations.min(60), ..*opts };
    match solve_coefficients(eval, w, &feasible.a, &short) {
        Ok(s) if energy(&s.a) < energy(&feasible.a) => {
            Solve { iterations: spent + s.iterations, ..s }
        }
        Ok(s) => Solve { iterations: spent + s.iterations, ..feasible },
        Err(s) => Solve { iterations: spent + s.iterations, ..feasible },
    }
}

/// One reconfiguration solve: from `start` by `delta` (rad) to the base-attitude change
/// `wanted` (rad) under `opts`, with `work` the subintervals evaluated so far.
#[derive(Clone, Copy)]
struct Problem<'a> {
    robot: &'a Robot,
    start: &'a State,
    delta: &'a [f64],
    wanted: f64,
    opts: &'a ReconfigOptions,
    work: &'a std::cell::Cell<usize>,
}

/// [`solve_all_strategies`] with a converged quadrature: the solution is accepted only when
/// twice the subintervals give the same `g` within a tenth of the tolerance; otherwise the
/// rule is doubled and the solve continues from the last coefficients. `work` counts the
/// subintervals evaluated against [`ReconfigOptions::work_budget`].
fn solve_checked(problem: &Problem, harmonics: usize, warm: &[f64]) -> Result<Solve, Solve> {
    let Problem { robot, start, delta, wanted, opts, work } = *problem;
    let n = delta.len();
    let w = energy_weights(harmonics, n);
    let mut intervals = solve_intervals(harmonics);
    let mut warm = warm.to_vec();
    let mut scratch = vec![0.0; w.len()];
    let mut spent = 0;
    loop {
        let eval = |a: &[f64], grad: &mut [f64]| {
            // Past the work budget every evaluation is NaN, which ends each strategy at once.
            let spent = work.get() + intervals;
            work.set(spent);
            if spent > opts.work_budget {
                grad.iter_mut().for_each(|g| *g = f64::NAN);
                return f64::NAN;
            }
            constraint(robot, &start.joints, delta, a, harmonics, intervals, grad) - wanted
        };
        let solved = solve_all_strategies(&eval, &w, &warm, opts)
            .map(|s| Solve { iterations: spent + s.iterations, ..s })
            .map_err(|s| Solve { iterations: spent + s.iterations, ..s })?;
        spent = solved.iterations;
        let fine = 2 * intervals;
        let r_fine =
            constraint(robot, &start.joints, delta, &solved.a, harmonics, fine, &mut scratch)
                - wanted;
        if (r_fine - solved.r).abs() <= 0.1 * opts.tolerance {
            return Ok(solved);
        }
        if fine > MAX_INTERVALS {
            return Err(Solve { r: r_fine, ..solved });
        }
        intervals = fine;
        warm = solved.a;
    }
}

/// The default [`ReconfigOptions::work_budget`]: most quadrature subintervals (8 nodes each)
/// all the attempts of one reconfiguration may evaluate, a bound on its work (≈ 1–2 s on one
/// core). The paper's reconfigurations use ≈ 1e3; a hard servicer case ≈ 1e5.
///
/// Built for the libFuzzer targets of `fuzz/` (`cfg(fuzzing)`, set by `cargo fuzz`) the budget
/// is 2000 times smaller (≈ 1 paper reconfiguration): the fuzzer then spends its time on
/// many scenarios instead of a few hard solves (one full budget is ≈ 20 s under coverage
/// instrumentation), and the budget's end, handled the same way, is reached far more often.
pub const WORK_BUDGET: usize = if cfg!(fuzzing) { 1_000 } else { 2_000_000 };

/// The basis sizes tried, in order, when [`ReconfigOptions::grow_harmonics`] is on (those
/// above the starting size): more harmonics allow the longer, multi-loop paths a large
/// holonomy needs.
pub const HARMONICS_SCHEDULE: [usize; 5] = [3, 5, 8, 12, 16];

/// Finds the coefficients: [`solve_checked`] at the starting basis size, then (when allowed)
/// at each larger size of [`HARMONICS_SCHEDULE`], warm-started from the best iterate of the
/// previous size (its coefficients padded with zero harmonics). Returns the coefficients, the
/// basis size, the residual and the iterations used.
pub(super) fn solve_growing(
    robot: &Robot,
    start: &State,
    delta: &[f64],
    wanted: f64,
    opts: &ReconfigOptions,
) -> Result<(Solve, usize), Error> {
    let n = delta.len();
    let mut sizes = vec![opts.harmonics];
    if opts.grow_harmonics {
        sizes.extend(HARMONICS_SCHEDULE.iter().copied().filter(|&k| k > opts.harmonics));
    }
    let mut warm: Vec<f64> = vec![0.0; opts.harmonics * n];
    let mut total = 0;
    let mut last = f64::NAN;
    let work = std::cell::Cell::new(0usize);
    // A feasible but not optimal solution (found by projection or continuation): one larger
    // basis is tried too, and the lower-energy of the two is kept.
    let mut feasible: Option<(Solve, usize)> = None;
    let energy = |s: &Solve, k: usize| {
        s.a.iter().zip(energy_weights(k, n)).map(|(x, w)| w * x * x).sum::<f64>()
    };
    for &k in &sizes {
        if work.get() > opts.work_budget {
            break;
        }
        warm.resize(k * n, 0.0);
        let problem = Problem { robot, start, delta, wanted, opts, work: &work };
        match solve_checked(&problem, k, &warm) {
            Ok(s) => {
                total += s.iterations;
                let s = Solve { iterations: total, ..s };
                match feasible.take() {
                    Some((f, kf)) if energy(&f, kf) <= energy(&s, k) => {
                        return Ok((Solve { iterations: total, ..f }, kf));
                    }
                    Some(_) => return Ok((s, k)),
                    None if s.optimal => return Ok((s, k)),
                    None => {
                        // From rest again: the feasible point came from projection, and the
                        // minimum-energy iteration converges better from zero than from it.
                        warm.iter_mut().for_each(|x| *x = 0.0);
                        feasible = Some((s, k));
                    }
                }
            }
            Err(best) => {
                total += best.iterations;
                if best.r.is_finite() {
                    last = best.r;
                }
                warm = best.a.iter().map(|x| if x.is_finite() { *x } else { 0.0 }).collect();
                if let Some((f, kf)) = feasible.take() {
                    return Ok((Solve { iterations: total, ..f }, kf));
                }
            }
        }
    }
    if let Some((f, kf)) = feasible {
        return Ok((Solve { iterations: total, ..f }, kf));
    }
    Err(Error::NoConvergence {
        what: format!(
            "reconfiguration reached base attitude error {:.3e} rad after {total} iterations \
             (harmonics {}){}",
            last.abs(),
            sizes.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
            if work.get() > opts.work_budget {
                format!(
                    "; the work budget of {} quadrature subintervals was used up",
                    opts.work_budget
                )
            } else {
                String::new()
            }
        ),
    })
}

/// Newton on `W a − μ∇g = 0, g = wanted` from `a` (with the least-squares multiplier), with
/// backtracking on `|W a − μ∇g|² + r²`. `Err` when it stalls or runs out of iterations; the
/// arguments then hold wherever it stopped.
fn kkt_newton(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    a: &mut Vec<f64>,
    grad: &mut Vec<f64>,
    r: &mut f64,
    iterations: &mut usize,
    opts: &ReconfigOptions,
) -> Result<(), ()> {
    let m = a.len();
    let gg: f64 = grad.iter().map(|g| g * g).sum();
    let mut mu = grad.iter().zip(a.iter()).zip(w).map(|((g, x), wk)| g * wk * x).sum::<f64>() / gg;
    let kkt = |a: &[f64], mu: f64, grad: &[f64], r: f64| -> f64 {
        let stat: f64 = (0..m).map(|i| (w[i] * a[i] - mu * grad[i]).powi(2)).sum();
        stat + r * r
    };
    let mut merit = kkt(a, mu, grad, *r);
    let scale: f64 =
        w.iter().zip(a.iter()).map(|(wk, x)| (wk * x).powi(2)).sum::<f64>().sqrt().max(1e-12);
    let mut hess: Option<nalgebra::DMatrix<f64>> = None;
    let mut since_refresh = 0;
    let mut stalls = 0;
    let mut trial_grad = vec![0.0; m];
    for _ in 0..40 {
        let stationarity = (merit - *r * *r).max(0.0).sqrt();
        if r.abs() <= opts.tolerance && stationarity <= 1e-10 * scale {
            return Ok(());
        }
        if *iterations >= opts.max_iterations || !r.is_finite() {
            return Err(());
        }
        *iterations += 1;
        // The Hessian of g changes little near the solution: refresh it every few steps
        // (chord Newton), since each refresh costs one gradient per coefficient.
        if hess.is_none() || since_refresh >= 3 {
            hess = Some(constraint_hessian(a, grad, eval, m));
            since_refresh = 0;
        }
        since_refresh += 1;
        let hess = hess.as_ref().expect("set above");
        let mut jac = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
        for i in 0..m {
            for j in 0..m {
                jac[(i, j)] = -mu * hess[(i, j)];
            }
            jac[(i, i)] += w[i];
            jac[(i, m)] = -grad[i];
            jac[(m, i)] = grad[i];
            rhs[i] = -(w[i] * a[i] - mu * grad[i]);
        }
        rhs[m] = -*r;
        let step = jac.lu().solve(&rhs).ok_or(())?;
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = (0..m).map(|i| a[i] + lambda * step[i]).collect();
            let mu_t = mu + lambda * step[m];
            let rt = eval(&trial, &mut trial_grad);
            let mt = kkt(&trial, mu_t, &trial_grad, rt);
            if mt < merit || lambda < 1e-4 {
                if lambda < 1e-4 {
                    stalls += 1;
                }
                *a = trial;
                mu = mu_t;
                *r = rt;
                merit = mt;
                std::mem::swap(grad, &mut trial_grad);
                break;
            }
            lambda *= 0.5;
        }
        if stalls >= 2 {
            return Err(());
        }
    }
    Err(())
}

/// Hessian of the constraint by forward differences of its exact gradient, symmetrised.
fn constraint_hessian(
    a: &[f64],
    grad: &[f64],
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    m: usize,
) -> nalgebra::DMatrix<f64> {
    let h = 1e-7;
    let mut hess = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut gp = vec![0.0; m];
    let mut ap = a.to_vec();
    for j in 0..m {
        ap[j] = a[j] + h;
        eval(&ap, &mut gp);
        ap[j] = a[j];
        for i in 0..m {
            hess[(i, j)] = (gp[i] - grad[i]) / h;
        }
    }
    (&hess + hess.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nonholonomic::JointPath;
    use crate::reconfigure::tests::k1_to_m1;
    use crate::reconfigure::{ReconfigOptions, Reconfiguration, plan_reconfiguration};

    #[test]
    fn solution_is_a_kkt_point_of_the_energy() {
        let (robot, k1, m1) = k1_to_m1();
        let plan = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
        // The constraint quadrature is converged: 16× more subintervals agree.
        let mut acc = 0.0;
        let (mut q, mut dq) = ([0.0; 3], [0.0; 3]);
        for_each_node(0.0, 1.0, 16 * solve_intervals(3), |s, w| {
            plan.joints(s, &mut q);
            plan.rates(s, &mut dq);
            acc += w * robot.attitude_slope(&q, &dq);
        });
        assert!((k1.base_attitude + acc - m1.base_attitude).abs() < 2e-12);
        // Gradient of g by central finite differences of the constraint itself.
        let n = 3;
        let a = plan.coeffs.clone();
        let mut scratch = vec![0.0; a.len()];
        let h = 1e-6;
        let fd: Vec<f64> = (0..a.len())
            .map(|i| {
                let (mut p, mut m) = (a.clone(), a.clone());
                p[i] += h;
                m[i] -= h;
                (constraint(
                    &robot,
                    &k1.joints,
                    &plan.delta,
                    &p,
                    3,
                    solve_intervals(3),
                    &mut scratch,
                ) - constraint(
                    &robot,
                    &k1.joints,
                    &plan.delta,
                    &m,
                    3,
                    solve_intervals(3),
                    &mut scratch,
                )) / (2.0 * h)
            })
            .collect();
        let mut exact = vec![0.0; a.len()];
        constraint(&robot, &k1.joints, &plan.delta, &a, 3, solve_intervals(3), &mut exact);
        for (x, y) in fd.iter().zip(&exact) {
            assert!((x - y).abs() < 1e-7, "gradient {x} vs {y}");
        }
        // KKT: W a ∥ ∇g (energy gradient parallel to the constraint gradient).
        let wa: Vec<f64> = (0..a.len()).map(|i| a[i] * ((i / n + 1) as f64 * PI).powi(2)).collect();
        let dot: f64 = wa.iter().zip(&fd).map(|(x, y)| x * y).sum();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cos = dot.abs() / (norm(&wa) * norm(&fd));
        assert!(cos > 1.0 - 1e-9, "cos = {cos}");
        // Any other path meeting the constraint costs more energy: perturb along the
        // constraint's tangent, then restore the constraint along ∇g.
        for i in 0..a.len() {
            let mut t = vec![0.0; a.len()];
            t[i] = 1.0;
            let proj: f64 = t.iter().zip(&fd).map(|(x, y)| x * y).sum::<f64>() / norm(&fd).powi(2);
            let mut b: Vec<f64> =
                t.iter().zip(&fd).zip(&a).map(|((x, y), z)| z + 0.05 * (x - proj * y)).collect();
            for _ in 0..30 {
                let mut gb = vec![0.0; a.len()];
                let r =
                    constraint(&robot, &k1.joints, &plan.delta, &b, 3, solve_intervals(3), &mut gb)
                        - (m1.base_attitude - k1.base_attitude);
                let gg: f64 = gb.iter().map(|x| x * x).sum();
                b.iter_mut().zip(&gb).for_each(|(x, g)| *x -= r * g / gg);
            }
            let other = Reconfiguration { coeffs: b, ..plan.clone() };
            assert!(other.energy() > plan.energy(), "perturbation {i} lowered the energy");
        }
    }
}
