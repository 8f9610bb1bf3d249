//! The time objective of a reconfiguration path ([`Objective::Time`]).
//!
//! Under a pure joint-rate bound `ω` the rate-optimal traversal of `θ(s)` (one joint at the
//! limit at every instant) takes
//!
//! `T(a) = (1/ω) ∫₀¹ max_i |θ_i'(s)| ds`.
//!
//! The minimum-energy path spends joint motion on every joint in proportion; the fastest one
//! only on the joint whose rate is the largest at each `s`, so the other joints have free path
//! length (up to `ωT` each) for the detours that produce the holonomy. `max` is not smooth, so
//! the coefficients minimise the surrogate
//!
//! `J_p(a) = ∫₀¹ ‖θ'(s)‖_{p,ε} ds`, `‖v‖_{p,ε} = (Σ_i (v_i² + ε²)^{p/2})^{1/p}`,
//!
//! with `max_i |v_i| ≤ ‖v‖_{p,ε} ≤ n^{1/p} max_i (v_i² + ε²)^{1/2}`, subject to the same
//! holonomy constraint `g(a) = φ0(1) − φ0* = 0` as the energy solve. `J_p` is a function of
//! `θ'`, which is linear in `a` (`θ_i' = Δ_i + Σ_k kπ cos(kπs) a_{k,i}`), so its gradient and
//! Hessian are exact quadratures:
//!
//! `∂‖v‖/∂v_i = ρ_i^{p−2} v_i / N`, `∂²‖v‖/∂v_i∂v_j = (1 − p) ∂_i ∂_j / N + δ_ij ρ_i^{p−2}
//! (1 + (p − 2) v_i²/u_i²) / N`, with `u_i = (v_i² + ε²)^{1/2}`, `N = ‖v‖_{p,ε}`, `ρ_i = u_i/N`.
//!
//! Sequential quadratic programming on `p = 16, 64` (each level warm-started from the
//! last, the first from the energy solution): the Lagrangian Hessian `∇²J − ν∇²g` (that of `g`
//! by differences of its exact gradient, as the energy solver's Newton phase) made positive
//! definite by taking the absolute values of its eigenvalues (floored), the KKT step of the
//! linearised constraint, a step cap, and backtracking on the exact-penalty merit
//! `J + ρ|g|`. The result is projected onto the constraint to the solver's tolerance with the
//! energy solver's quadrature check (`solve_checked`'s doubling), and it is kept by the caller
//! only if its duration beats the energy path's.

use super::*;

/// The `p` of the surrogate's continuation: `n^{1/p}` overestimates `max` by at most 1.7 % at
/// the last level for three joints, and far less where one joint dominates. (On the paper's
/// reconfigurations `4, 8, 16, 32, 64` reach the same path with three times the work.)
const P_LEVELS: [f64; 2] = [16.0, 64.0];
/// `ε` of the surrogate, rad per unit `s` (keeps `‖v‖` smooth where every rate is zero; far below
/// the rates of a real reconfiguration, ≈ 0.5–2 rad).
const EPS: f64 = 1e-4;
/// SQP iterations between refreshes of the constraint Hessian.
const HESSIAN_REFRESH: usize = 5;
/// SQP iterations per level of `p` at most.
const LEVEL_ITERATIONS: usize = 25;
/// Largest change of one coefficient per SQP step, rad (a trust region for the quadratic
/// model: the holonomy is far from quadratic over a radian).
const STEP_CAP: f64 = 0.25;
/// Floor of the convexified Hessian's eigenvalues, relative to the largest.
const EIGEN_FLOOR: f64 = 1e-4;

/// Subintervals of the 8-point rule for the surrogate: its integrand sharpens with `p` near the
/// switches of the fastest joint, and its frequency grows with the harmonics.
fn objective_intervals(harmonics: usize) -> usize {
    32 + 8 * harmonics
}

/// `J_p(a)` with its gradient and (when asked) Hessian with respect to the coefficients.
fn surrogate(
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    p: f64,
    grad: &mut [f64],
    mut hess: Option<&mut nalgebra::DMatrix<f64>>,
) -> f64 {
    let n = delta.len();
    let m = harmonics * n;
    grad[..m].fill(0.0);
    if let Some(h) = hess.as_deref_mut() {
        h.fill(0.0);
    }
    let mut total = 0.0;
    let mut v = [0.0; MAX_BODIES];
    let mut c = vec![0.0; harmonics];
    let (mut sin, mut cos) = (vec![0.0; harmonics], vec![0.0; harmonics]);
    for_each_node(0.0, 1.0, objective_intervals(harmonics), |s, w| {
        harmonics_sin_cos(s, harmonics, &mut sin, &mut cos);
        v[..n].copy_from_slice(delta);
        for k in 0..harmonics {
            c[k] = (k + 1) as f64 * PI * cos[k];
            for i in 0..n {
                v[i] += a[k * n + i] * c[k];
            }
        }
        let mut u = [0.0; MAX_BODIES];
        let mut umax: f64 = 0.0;
        for i in 0..n {
            u[i] = (v[i] * v[i] + EPS * EPS).sqrt();
            umax = umax.max(u[i]);
        }
        let sum: f64 = (0..n).map(|i| (u[i] / umax).powf(p)).sum();
        let norm = umax * sum.powf(1.0 / p);
        total += w * norm;
        let mut d = [0.0; MAX_BODIES];
        let mut rp = [0.0; MAX_BODIES];
        for i in 0..n {
            rp[i] = (u[i] / norm).powf(p - 2.0);
            d[i] = rp[i] * v[i] / norm;
        }
        for k in 0..harmonics {
            for i in 0..n {
                grad[k * n + i] += w * d[i] * c[k];
            }
        }
        if let Some(h) = hess.as_deref_mut() {
            let mut hv = [[0.0; MAX_BODIES]; MAX_BODIES];
            for i in 0..n {
                for j in 0..n {
                    hv[i][j] = (1.0 - p) * d[i] * d[j] / norm;
                }
                hv[i][i] += rp[i] * (1.0 + (p - 2.0) * v[i] * v[i] / (u[i] * u[i])) / norm;
            }
            for k in 0..harmonics {
                for l in 0..harmonics {
                    let ckl = w * c[k] * c[l];
                    for i in 0..n {
                        for j in 0..n {
                            h[(k * n + i, l * n + j)] += ckl * hv[i][j];
                        }
                    }
                }
            }
        }
    });
    total
}

/// `sin(kπs)`, `cos(kπs)` for `k = 1..=K`, any `K` (the stack version stops at
/// `MAX_HARMONICS`).
fn harmonics_sin_cos(s: f64, harmonics: usize, sin: &mut [f64], cos: &mut [f64]) {
    let (s1, c1) = (PI * s).sin_cos();
    let (mut sk, mut ck) = (s1, c1);
    for k in 0..harmonics {
        sin[k] = sk;
        cos[k] = ck;
        (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
    }
}

/// The symmetric `h` with the absolute values of its eigenvalues, floored at
/// [`EIGEN_FLOOR`] times the largest (a positive definite model of an indefinite Lagrangian).
fn convexified(h: nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let eig = nalgebra::SymmetricEigen::new(h);
    let top = eig.eigenvalues.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    let floor = (EIGEN_FLOOR * top).max(1e-12);
    let lam = eig.eigenvalues.map(|l| l.abs().max(floor));
    &eig.eigenvectors * nalgebra::DMatrix::from_diagonal(&lam) * eig.eigenvectors.transpose()
}

/// Minimises the time surrogate over the coefficients of a `harmonics`-term basis from `warm`
/// (a feasible or near-feasible point of that basis) subject to `eval(a) = 0` (the constraint
/// residual with its exact gradient). Returns the last accepted iterate (not yet projected to
/// the final tolerance) and the SQP iterations; `None` when an evaluation fails (NaN: the work
/// budget is used up).
pub(super) fn minimise_surrogate(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    delta: &[f64],
    harmonics: usize,
    warm: &[f64],
) -> Option<(Vec<f64>, usize)> {
    let m = warm.len();
    let refresh = HESSIAN_REFRESH;
    let mut a = warm.to_vec();
    let mut gg = vec![0.0; m];
    let mut trial_gg = vec![0.0; m];
    let mut gj = vec![0.0; m];
    let mut trial_gj = vec![0.0; m];
    let mut hj = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut r = eval(&a, &mut gg);
    if !r.is_finite() {
        return None;
    }
    let mut iterations = 0;
    let mut nu = 0.0f64;
    let mut penalty = 0.0f64;
    let mut hg = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut since = usize::MAX;
    for p in P_LEVELS {
        let mut j = surrogate(delta, &a, harmonics, p, &mut gj, Some(&mut hj));
        for _ in 0..LEVEL_ITERATIONS {
            iterations += 1;
            // The constraint's Hessian costs one gradient per coefficient and changes slowly
            // between steps: refreshed every few (chord steps between).
            if since >= refresh {
                hg = constraint_hessian(&a, &gg, eval, m);
                if hg.iter().any(|x| !x.is_finite()) {
                    return None;
                }
                since = 0;
            }
            since += 1;
            let h = convexified(&hj - &hg * nu);
            // KKT of the quadratic model: H d − ν∇g = −∇J, ∇g·d = −r.
            let mut kkt = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
            let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
            for i in 0..m {
                for l in 0..m {
                    kkt[(i, l)] = h[(i, l)];
                }
                kkt[(i, m)] = -gg[i];
                kkt[(m, i)] = gg[i];
                rhs[i] = -gj[i];
            }
            rhs[m] = -r;
            let Some(sol) = kkt.lu().solve(&rhs) else { break };
            let mut d: Vec<f64> = (0..m).map(|i| sol[i]).collect();
            let nu_new = sol[m];
            let big = d.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            if big > STEP_CAP {
                d.iter_mut().for_each(|v| *v *= STEP_CAP / big);
            }
            penalty = penalty.max(2.0 * nu_new.abs() + 1e-6);
            let merit = j + penalty * r.abs();
            let slope: f64 = gj.iter().zip(&d).map(|(g, x)| g * x).sum::<f64>() - penalty * r.abs();
            let mut lambda = 1.0;
            let mut accepted = false;
            while lambda >= 1e-4 {
                let trial: Vec<f64> = (0..m).map(|i| a[i] + lambda * d[i]).collect();
                let rt = eval(&trial, &mut trial_gg);
                if !rt.is_finite() {
                    return None;
                }
                let jt = surrogate(delta, &trial, harmonics, p, &mut trial_gj, None);
                if jt + penalty * rt.abs() <= merit + 1e-4 * lambda * slope.min(0.0) {
                    a = trial;
                    r = rt;
                    std::mem::swap(&mut gg, &mut trial_gg);
                    accepted = true;
                    break;
                }
                lambda *= 0.5;
            }
            nu = nu_new;
            if !accepted {
                break;
            }
            let j_new = surrogate(delta, &a, harmonics, p, &mut gj, Some(&mut hj));
            let moved = lambda * d.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            let gain = j - j_new;
            j = j_new;
            if moved < 1e-7 || (gain.abs() < 1e-9 * j && r.abs() < 1e-9) {
                break;
            }
        }
    }
    Some((a, iterations))
}

/// The time-objective coefficients for a basis of `harmonics` terms, warm-started from
/// `warm` (padded with zeros): [`minimise_surrogate`], then Newton projection onto the
/// constraint to `opts.tolerance` on a quadrature checked against twice its subintervals (the
/// energy solver's [`solve_checked`] rule). `None` when any step fails.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve_time(
    robot: &Robot,
    start: &State,
    delta: &[f64],
    wanted: f64,
    harmonics: usize,
    warm: &[f64],
    opts: &ReconfigOptions,
    work: &std::cell::Cell<usize>,
) -> Option<Solve> {
    let n = delta.len();
    let w = energy_weights(harmonics, n);
    let mut intervals = solve_intervals(harmonics);
    let mut a = warm.to_vec();
    a.resize(harmonics * n, 0.0);
    let mut scratch = vec![0.0; a.len()];
    let mut iterations = 0;
    let mut optimised = false;
    loop {
        let eval = |a: &[f64], grad: &mut [f64]| {
            let spent = work.get() + intervals;
            work.set(spent);
            if spent > opts.work_budget {
                grad.iter_mut().for_each(|g| *g = f64::NAN);
                return f64::NAN;
            }
            constraint(robot, &start.joints, delta, a, harmonics, intervals, grad) - wanted
        };
        if !optimised {
            let (b, it) = minimise_surrogate(&eval, delta, harmonics, &a)?;
            a = b;
            iterations += it;
            optimised = true;
        }
        let from = Solve { a: a.clone(), r: f64::NAN, iterations, optimal: false };
        let s = project_feasible(&eval, &w, from, opts.tolerance, 60).ok()?;
        iterations = s.iterations;
        let r_fine =
            constraint(robot, &start.joints, delta, &s.a, harmonics, 2 * intervals, &mut scratch)
                - wanted;
        if (r_fine - s.r).abs() <= 0.1 * opts.tolerance {
            return Some(s);
        }
        if 2 * intervals > MAX_INTERVALS {
            return None;
        }
        intervals *= 2;
        a = s.a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surrogate_gradient_and_hessian_match_finite_differences() {
        let delta = [0.7, -0.3, 0.2];
        let k = 3;
        let a: Vec<f64> = (0..9).map(|i| 0.05 * (i as f64 - 4.0) + 0.01 * (i * i) as f64).collect();
        for p in [4.0, 16.0] {
            let mut g = vec![0.0; 9];
            let mut h = nalgebra::DMatrix::zeros(9, 9);
            surrogate(&delta, &a, k, p, &mut g, Some(&mut h));
            let step = 1e-6;
            let mut gp = vec![0.0; 9];
            let mut gm = vec![0.0; 9];
            for i in 0..9 {
                let (mut ap, mut am) = (a.clone(), a.clone());
                ap[i] += step;
                am[i] -= step;
                let jp = surrogate(&delta, &ap, k, p, &mut gp, None);
                let jm = surrogate(&delta, &am, k, p, &mut gm, None);
                let fd = (jp - jm) / (2.0 * step);
                assert!((fd - g[i]).abs() < 1e-7, "p {p} dJ/da{i}: {fd} vs {}", g[i]);
                for l in 0..9 {
                    let fd = (gp[l] - gm[l]) / (2.0 * step);
                    assert!(
                        (fd - h[(l, i)]).abs() < 1e-5 * (1.0 + h[(l, i)].abs()),
                        "p {p} H[{l},{i}]: {fd} vs {}",
                        h[(l, i)]
                    );
                }
            }
        }
    }

    #[test]
    fn surrogate_bounds_the_max_rate_integral() {
        // J_p ≥ ∫ max|θ'| and J_p ≤ n^{1/p} ∫ max (v² + ε²)^{1/2}, by a fine midpoint rule.
        let delta = [0.7, -0.3, 0.2];
        let a = [0.1, 0.2, -0.1, 0.0, -0.05, 0.02, 0.01, 0.0, 0.03];
        let mut g = vec![0.0; 9];
        let m = 200_000;
        let mut max_int = 0.0;
        let mut d = [0.0; 3];
        for j in 0..m {
            let s = (j as f64 + 0.5) / m as f64;
            path_rates(&delta, &a, 3, s, &mut d);
            max_int += d.iter().fold(0.0f64, |x, v| x.max(v.abs())) / m as f64;
        }
        for p in P_LEVELS {
            let jp = surrogate(&delta, &a, 3, p, &mut g, None);
            assert!(jp >= max_int - 1e-9, "p {p}: {jp} < {max_int}");
            assert!(jp <= 3f64.powf(1.0 / p) * (max_int + EPS) + 1e-9, "p {p}: {jp}");
        }
    }
}

#[cfg(test)]
mod paper_cases {
    use super::*;

    fn deg(v: f64) -> f64 {
        v.to_radians()
    }

    /// The paper's first reconfiguration (K1 to the max-κ state, θ3 adjusted to the K1 pose)
    /// and lookahead's preparatory one on the paper path (S to φ0 = 60.394°, branch −1).
    fn cases() -> Vec<(&'static str, State, State)> {
        let k1 = State::new(deg(-10.1), vec![deg(-9.6), deg(34.6), deg(-10.2)]);
        let mut m1 = State::new(
            deg(64.27800022640352),
            vec![deg(-80.63379286612823), deg(25.02030038504425), deg(-3.964507745319548)],
        );
        let phi_e: f64 = k1.base_attitude + k1.joints.iter().sum::<f64>();
        m1.joints[2] = phi_e - m1.base_attitude - m1.joints[0] - m1.joints[1];
        let s = State::new(deg(18.0), vec![deg(-35.0), deg(27.0), deg(-5.0)]);
        let start = State::new(
            deg(60.394372995426515),
            vec![deg(-53.308607465256316), deg(-15.737700481048263), deg(13.651934950878065)],
        );
        vec![("K1 to M1", k1, m1), ("S to the lookahead start", s, start)]
    }

    #[test]
    fn time_objective_paths_are_exact_and_faster_than_the_energy_paths() {
        let robot = Robot::paper();
        let w = 50f64.to_radians();
        for (name, start, target) in cases() {
            let energy =
                plan_reconfiguration(&robot, &start, &target, &ReconfigOptions::default()).unwrap();
            let opts = ReconfigOptions { objective: Objective::Time, ..Default::default() };
            let fast = plan_reconfiguration(&robot, &start, &target, &opts).unwrap();
            eprintln!(
                "{name}: energy path {:.3} s (K {}), time path {:.3} s (K {}), {} iterations",
                energy.duration(),
                energy.harmonics(),
                fast.duration(),
                fast.harmonics(),
                fast.iterations()
            );
            assert_eq!(fast.objective(), Objective::Time, "{name}");
            // Faster by more than the surrogate's slack (a real improvement, not rounding).
            assert!(fast.duration() < 0.9 * energy.duration(), "{name}");
            // The constraint to the solver's tolerance, and independently: the momentum
            // constraint integrated along the path by the library's RK4/Simpson integrator.
            assert!(fast.attitude_error() <= 1e-12, "{name}: {:e}", fast.attitude_error());
            let check =
                robot.integrate_base_attitude(start.base_attitude, &fast, 0.0, 1.0, 8000).unwrap();
            let miss = check.base_attitude - target.base_attitude;
            assert!(miss.abs() < 1e-11, "{name}: integrated base attitude misses by {miss:e}");
            // The body-sum angular momentum along the path stays zero (kg m²/s, |H| ~ 3e4).
            assert!(check.momentum_residual < 1e-9 * 3e4, "{name}: {:e}", check.momentum_residual);
            // The duration is ∫ max_i |θ_i'| ds / ω, by an independent midpoint rule.
            let m = 400_000;
            let mut d = [0.0; 3];
            let mut t = 0.0;
            for j in 0..m {
                fast.rates((j as f64 + 0.5) / m as f64, &mut d);
                t += d.iter().fold(0.0f64, |x, v| x.max(v.abs())) / (w * m as f64);
            }
            assert!((t - fast.duration()).abs() < 1e-6 * t, "{name}: {t} vs {}", fast.duration());
            // Sampled: the last sample is the target at the reached attitude, the base attitude
            // of every sample agrees with the RK4 integral to that sample's s, no joint rate or
            // chord exceeds the limit.
            let samples = fast.sample(&robot, 1e-3);
            let last = samples.last().unwrap();
            assert_eq!(last.t, fast.duration());
            assert!((last.state.base_attitude - target.base_attitude).abs() < 1e-12, "{name}");
            for pair in samples.windows(2) {
                let dt = pair[1].t - pair[0].t;
                for i in 0..3 {
                    assert!(pair[1].joint_rates[i].abs() <= w * (1.0 + 1e-12), "{name}");
                    let chord = (pair[1].state.joints[i] - pair[0].state.joints[i]).abs();
                    assert!(chord <= w * dt * (1.0 + 1e-9), "{name}: chord rate");
                }
            }
            let mid = &samples[samples.len() / 2];
            let s_mid = fast.motion_at(mid.t).s;
            let part = robot
                .integrate_base_attitude(start.base_attitude, &fast, 0.0, s_mid, 8000)
                .unwrap();
            assert!((part.base_attitude - mid.state.base_attitude).abs() < 1e-10, "{name}");
        }
    }

    #[test]
    fn uniform_scaling_and_a_fixed_basis_are_respected() {
        let robot = Robot::paper();
        let (_, start, target) = cases().swap_remove(0);
        let fixed = ReconfigOptions {
            objective: Objective::Time,
            harmonics: 4,
            grow_harmonics: false,
            ..Default::default()
        };
        let p = plan_reconfiguration(&robot, &start, &target, &fixed).unwrap();
        assert_eq!(p.harmonics(), 4);
        assert!(p.attitude_error() <= 1e-12);
        // Uniform scaling: the time path is kept only when its uniform duration is shorter.
        let uni = ReconfigOptions { time_scaling: TimeScaling::Uniform, ..Default::default() };
        let e = plan_reconfiguration(&robot, &start, &target, &uni).unwrap();
        let t = plan_reconfiguration(
            &robot,
            &start,
            &target,
            &ReconfigOptions { objective: Objective::Time, ..uni },
        )
        .unwrap();
        assert!(t.duration() <= e.duration());
        assert!(t.attitude_error() <= 1e-12);
    }
}
