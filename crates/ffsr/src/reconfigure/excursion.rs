//! The end-effector excursion of a reconfiguration and a Basis-Algorithm solve that keeps it
//! small.
//!
//! During a reconfiguration the end-effector leaves its trigger pose `X0` and comes back. Its
//! excursion at path parameter `s` is `X(s) − X0` with `X(s)` the pose of `(φ0(s), θ(s))` by the
//! virtual manipulator (`r_e = Σ_j L̂_j u_j`, `φ_e = φ0 + Σθ`) and `φ0(s) = φ0ˢ + ∫₀ˢ F·θ'`.
//! [`Excursion`] measures it as the largest distance `|r_e − r_e0|` (m) and the largest
//! attitude change `|φ_e − φ_e0|` (rad).
//!
//! [`minimise_excursion`] re-solves a reconfiguration's coefficients for
//!
//! `Φ(a) = (1/S) Σ_{j=1..S} |W (X(s_j) − X0)|² + α Σ_k (kπ)²/2 |a_k|²`  s.t. `φ0(1) = φ0*`,
//!
//! `s_j = j/S`, `W = diag(1/b_rad, 1/b_m, 1/b_m)` (a missing bound weighs 0), by Gauss–Newton
//! with the linearised constraint: `[[JᵀJ + αD, ∇g], [∇gᵀ, 0]] (δ, ν) = (−JᵀR − αDa, −r)`,
//! with backtracking on `Φ + ρ r²`, then a projection onto the constraint (Newton in the
//! energy metric, [`project_feasible`]) to the solver tolerance. The residual Jacobian is
//! exact: `∂X(s)/∂a_{k,i} = ∂X/∂θ_i sin(kπs) + ∂X/∂φ0 ∂φ0(s)/∂a_{k,i}` with
//! `∂φ0(s)/∂a_{k,i} = ∫₀ˢ (sin(kπσ) Σ_m ∂F_m/∂θ_i θ'_m + F_i kπ cos(kπσ)) dσ` accumulated by the
//! same composite Gauss rule as the constraint, `∂r_e/∂φ0 = Σ_{j≥0} L̂_j u_j^⊥` and
//! `∂r_e/∂θ_i = Σ_{j≥i} L̂_j u_j^⊥`, `u^⊥ = (−sin, cos)`.

use super::*;
use crate::kinematics::Pose;

/// The largest end-effector excursion from a pose: distance (m) and attitude change (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Excursion {
    /// `max |r_e − r_e0|`, m.
    pub position: f64,
    /// `max |φ_e − φ_e0|`, rad (plain difference: the attitude is continuous along a plan).
    pub attitude: f64,
}

impl Excursion {
    /// The excursion of one pose from `origin`.
    pub fn between(origin: &Pose, pose: &Pose) -> Excursion {
        Excursion {
            position: (pose.x - origin.x).hypot(pose.y - origin.y),
            attitude: (pose.attitude - origin.attitude).abs(),
        }
    }

    /// The larger of two excursions, component by component (NaN propagates).
    pub fn max(self, other: Excursion) -> Excursion {
        let m = |a: f64, b: f64| if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) };
        Excursion {
            position: m(self.position, other.position),
            attitude: m(self.attitude, other.attitude),
        }
    }

    /// The largest excursion of `poses` from `origin`.
    pub fn of_poses<'a>(origin: &Pose, poses: impl IntoIterator<Item = &'a Pose>) -> Excursion {
        poses.into_iter().fold(Excursion::default(), |m, p| m.max(Excursion::between(origin, p)))
    }

    /// The largest excursion of `states` from `origin` (poses by the virtual manipulator).
    pub fn of_states<'a>(
        robot: &Robot,
        origin: &Pose,
        states: impl IntoIterator<Item = &'a State>,
    ) -> Excursion {
        states
            .into_iter()
            .fold(Excursion::default(), |m, s| m.max(Excursion::between(origin, &robot.vm_pose(s))))
    }

    /// `max(position/b_m, attitude/b_rad)` over the declared bounds (0 when none is); `≤ 1`
    /// means within the bound. NaN when the excursion is NaN.
    pub fn ratio(&self, bound: &ExcursionBound) -> f64 {
        let mut r: f64 = 0.0;
        if let Some(b) = bound.position {
            r = if self.position.is_nan() { f64::NAN } else { r.max(self.position / b) };
        }
        if let Some(b) = bound.attitude {
            r = if self.attitude.is_nan() || r.is_nan() { f64::NAN } else { r.max(self.attitude / b) };
        }
        r
    }

    /// Whether every declared bound holds (`ratio ≤ 1`; false for NaN).
    pub fn within(&self, bound: &ExcursionBound) -> bool {
        self.ratio(bound) <= 1.0
    }
}

/// How far the end-effector may leave its trigger pose during a reconfiguration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExcursionBound {
    /// `|r_e − r_e0| ≤ position`, m.
    pub position: Option<f64>,
    /// `|φ_e − φ_e0| ≤ attitude`, rad.
    pub attitude: Option<f64>,
}

impl ExcursionBound {
    /// Whether any bound is declared.
    pub fn is_bounded(&self) -> bool {
        self.position.is_some() || self.attitude.is_some()
    }

    /// Both bounds multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> ExcursionBound {
        ExcursionBound {
            position: self.position.map(|b| b * factor),
            attitude: self.attitude.map(|b| b * factor),
        }
    }
}

/// Most Gauss–Newton iterations of [`minimise_excursion`] per round.
const MAX_GN_ITERATIONS: usize = 30;

/// Excursion residual points `S` per harmonic (at least 48): the residual must resolve the
/// highest frequency of the path.
fn residual_points(harmonics: usize) -> usize {
    48.max(12 * harmonics)
}

/// The weighted residuals `R_j = W (X(s_j) − X0) / √S` at `s_j = j/S`, their Jacobian with
/// respect to the coefficients (rows `3S`, columns `n·K`), and the constraint `g(a) − wanted`
/// with its gradient. Gauss rule: 8 points on each `[s_{j−1}, s_j]`, `sub` subintervals each.
#[allow(clippy::too_many_arguments)]
fn residuals(
    robot: &Robot,
    start: &State,
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    points: usize,
    sub: usize,
    origin: &Pose,
    weight: [f64; 3],
) -> (f64, Vec<f64>, Vec<f64>, nalgebra::DMatrix<f64>) {
    let n = start.joints.len();
    let m = a.len();
    let mut q = [0.0; MAX_BODIES];
    let mut d = [0.0; MAX_BODIES];
    let mut field = [0.0; MAX_BODIES];
    let mut df = [[0.0; MAX_BODIES]; MAX_BODIES];
    let mut g = 0.0;
    let mut grad = vec![0.0; m];
    let mut res = vec![0.0; 3 * points];
    let mut jac = nalgebra::DMatrix::<f64>::zeros(3 * points, m);
    let scale = 1.0 / (points as f64).sqrt();
    let vm = &robot.vm;
    for j in 0..points {
        let (lo, hi) = (j as f64 / points as f64, (j + 1) as f64 / points as f64);
        for_each_node(lo, hi, sub, |s, w| {
            path_joints_rates(&start.joints, delta, a, harmonics, s, &mut q[..n], &mut d[..n]);
            robot.attitude_field(&q[..n], &mut field, &mut df);
            let mut value = 0.0;
            for i in 0..n {
                value += field[i + 1] * d[i];
            }
            g += w * value;
            let mut dfd = [0.0; MAX_BODIES];
            for i in 0..n {
                dfd[i] = (0..n).map(|mm| df[mm + 1][i + 1] * d[mm]).sum();
            }
            for k in 1..=harmonics {
                let kp = k as f64 * PI;
                let (sk, ck) = (kp * s).sin_cos();
                for i in 0..n {
                    grad[(k - 1) * n + i] += w * (sk * dfd[i] + field[i + 1] * kp * ck);
                }
            }
        });
        // The pose at s = hi and its partial derivatives.
        let s = hi;
        path_joints_rates(&start.joints, delta, a, harmonics, s, &mut q[..n], &mut d[..n]);
        let phi0 = start.base_attitude + g;
        let f = robot.frame(phi0, &q[..n]);
        let (mut x, mut y) = (0.0, 0.0);
        // perp[j] = Σ_{l ≥ j} L̂_l u_l^⊥ (tail sums), j = 0..=n.
        let mut perp = [[0.0; 2]; MAX_BODIES];
        for l in 0..=n {
            x += vm[l] * f.c[l];
            y += vm[l] * f.s[l];
        }
        let mut acc = [0.0, 0.0];
        for l in (0..=n).rev() {
            acc[0] -= vm[l] * f.s[l];
            acc[1] += vm[l] * f.c[l];
            perp[l] = acc;
        }
        let att = phi0 + q[..n].iter().sum::<f64>();
        let row = 3 * j;
        res[row] = scale * weight[0] * (att - origin.attitude);
        res[row + 1] = scale * weight[1] * (x - origin.x);
        res[row + 2] = scale * weight[2] * (y - origin.y);
        for k in 1..=harmonics {
            let sk = (k as f64 * PI * s).sin();
            for i in 0..n {
                let c = (k - 1) * n + i;
                let dphi = grad[c];
                // ∂φ_e = ∂φ0 + ∂θ_i; ∂r = perp[0] ∂φ0 + perp[i+1] ∂θ_i.
                jac[(row, c)] = scale * weight[0] * (dphi + sk);
                jac[(row + 1, c)] = scale * weight[1] * (perp[0][0] * dphi + perp[i + 1][0] * sk);
                jac[(row + 2, c)] = scale * weight[2] * (perp[0][1] * dphi + perp[i + 1][1] * sk);
            }
        }
    }
    (g, grad, res, jac)
}

/// A re-solve of [`Reconfiguration`] `from` (same start, target and time scaling) in a basis
/// of `harmonics ≥ from.harmonics()` sines that keeps the excursion within `level` (a
/// fraction, ≤ 1) of `bound` at the residual points with the least joint-path energy, by the
/// penalty method of the module docs. Returns `None` when it does not converge to the
/// attitude tolerance or the bound declares nothing. The excursion of the result is not
/// guaranteed: the caller measures it on the samples.
pub fn minimise_excursion(
    robot: &Robot,
    from: &Reconfiguration,
    harmonics: usize,
    level: f64,
    bound: &ExcursionBound,
    opts: &ReconfigOptions,
) -> Option<Reconfiguration> {
    if !bound.is_bounded()
        || harmonics < from.harmonics
        || harmonics > MAX_SOLVE_HARMONICS
        || !(level.is_finite() && level > 0.0)
    {
        return None;
    }
    let n = from.n();
    let start = &from.start;
    let delta = &from.delta;
    let wanted = wanted_change(start, &from.target);
    let origin = robot.vm_pose(start);
    let weight = [
        bound.attitude.map_or(0.0, |b| 1.0 / b),
        bound.position.map_or(0.0, |b| 1.0 / b),
        bound.position.map_or(0.0, |b| 1.0 / b),
    ];
    let m = harmonics * n;
    let w = energy_weights(harmonics, n);
    let mut a = from.coeffs.clone();
    a.resize(m, 0.0);
    let points = residual_points(harmonics);
    let sub = 2;
    // Hinge rows: per point `√μ max(0, |e_att| − τ)` and `√μ max(0, |e_pos| − τ)`, with `e` the
    // excursion in units of the bound; their gradients where active, zero elsewhere.
    let hinge = |a: &[f64], mu: f64| {
        let (g, grad, res, jac) =
            residuals(robot, start, delta, a, harmonics, points, sub, &origin, weight);
        let unscale = (points as f64).sqrt();
        let sm = mu.sqrt();
        let mut h = vec![0.0; 2 * points];
        let mut hj = nalgebra::DMatrix::<f64>::zeros(2 * points, m);
        for j in 0..points {
            let (ea, ex, ey) = (res[3 * j] * unscale, res[3 * j + 1] * unscale, res[3 * j + 2] * unscale);
            if weight[0] > 0.0 && ea.abs() > level {
                h[2 * j] = sm * (ea.abs() - level);
                for c in 0..m {
                    hj[(2 * j, c)] = sm * ea.signum() * jac[(3 * j, c)] * unscale;
                }
            }
            let ep = ex.hypot(ey);
            if weight[1] > 0.0 && ep > level {
                h[2 * j + 1] = sm * (ep - level);
                for c in 0..m {
                    hj[(2 * j + 1, c)] = sm
                        * (ex * jac[(3 * j + 1, c)] + ey * jac[(3 * j + 2, c)])
                        * unscale
                        / ep;
                }
            }
        }
        (g, grad, h, hj)
    };
    let energy = |a: &[f64]| a.iter().zip(&w).map(|(x, wk)| wk * x * x).sum::<f64>();
    let objective = |a: &[f64], h: &[f64]| h.iter().map(|r| r * r).sum::<f64>() + energy(a);
    // Newton projection onto `g = wanted` (minimum-norm corrections, the quadrature of the
    // residuals): a few steps from a nearby point reach 1e-12 rad.
    let restore = |mut x: Vec<f64>| -> Option<Vec<f64>> {
        let mut gr = vec![0.0; m];
        for _ in 0..8 {
            let r = constraint(robot, &start.joints, delta, &x, harmonics, sub * points, &mut gr)
                - wanted;
            if !r.is_finite() {
                return None;
            }
            if r.abs() <= 1e-12 {
                return Some(x);
            }
            let gg: f64 = gr.iter().map(|v| v * v).sum();
            if !(gg > 0.0) {
                return None;
            }
            x.iter_mut().zip(&gr).for_each(|(v, g)| *v -= r * g / gg);
        }
        None
    };
    let mut r = f64::NAN;
    // Continuation in the penalty weight: each round starts from the last one's solution.
    for mu in PENALTY_SCHEDULE {
        let (_, mut grad, mut h, mut hj) = hinge(&a, mu);
        let mut phi = objective(&a, &h);
        for _ in 0..MAX_GN_ITERATIONS {
            if !phi.is_finite() {
                return None;
            }
            // Gauss–Newton with the linearised constraint; the trial is projected back onto
            // the constraint (a feasible-point method: the merit is `Φ` alone).
            let jtj = hj.transpose() * &hj;
            let jtr = hj.transpose() * nalgebra::DVector::from_column_slice(&h);
            let mut kkt = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
            let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
            for i in 0..m {
                for k in 0..m {
                    kkt[(i, k)] = jtj[(i, k)];
                }
                kkt[(i, i)] += w[i];
                kkt[(i, m)] = grad[i];
                kkt[(m, i)] = grad[i];
                rhs[i] = -(jtr[i] + w[i] * a[i]);
            }
            let Some(step) = kkt.lu().solve(&rhs) else { break };
            let mut lambda = 1.0;
            let mut accepted = None;
            while lambda >= 1e-3 {
                let trial: Vec<f64> = (0..m).map(|i| a[i] + lambda * step[i]).collect();
                if let Some(trial) = restore(trial) {
                    let e = hinge(&trial, mu);
                    let pt = objective(&trial, &e.2);
                    if pt < phi {
                        accepted = Some((trial, e, pt));
                        break;
                    }
                }
                lambda *= 0.5;
            }
            let Some((trial, e, pt)) = accepted else { break };
            let gain = phi - pt;
            a = trial;
            r = e.0 - wanted;
            (grad, h, hj) = (e.1, e.2, e.3);
            phi = pt;
            if gain <= 1e-9 * phi {
                break;
            }
        }
    }
    if !r.is_finite() {
        // No step was taken: nothing better than `from`.
        return None;
    }
    // Onto the constraint to the solver's tolerance, with the solver's own quadrature check.
    let work = std::cell::Cell::new(0usize);
    let mut intervals = solve_intervals(harmonics);
    loop {
        let constraint_eval = |x: &[f64], gr: &mut [f64]| {
            work.set(work.get() + intervals);
            if work.get() > WORK_BUDGET {
                gr.iter_mut().for_each(|v| *v = f64::NAN);
                return f64::NAN;
            }
            constraint(robot, &start.joints, delta, x, harmonics, intervals, gr) - wanted
        };
        let from_solve = Solve { a: a.clone(), r, iterations: 0, optimal: false };
        let solved = project_feasible(&constraint_eval, &w, from_solve, opts.tolerance, 60).ok()?;
        let mut scratch = vec![0.0; m];
        let fine = 2 * intervals;
        let r_fine =
            constraint(robot, &start.joints, delta, &solved.a, harmonics, fine, &mut scratch)
                - wanted;
        if (r_fine - solved.r).abs() <= 0.1 * opts.tolerance {
            let mut plan = Reconfiguration {
                coeffs: solved.a,
                harmonics,
                attitude_error: solved.r.abs(),
                iterations: from.iterations + solved.iterations,
                time_pieces: Vec::new(),
                duration: 0.0,
                ..from.clone()
            };
            plan.apply_time_scaling();
            return Some(plan);
        }
        if fine > MAX_INTERVALS {
            return None;
        }
        intervals = fine;
        a = solved.a;
        r = r_fine;
    }
}

/// Penalty weights `μ` of the hinge rows, in order (continuation from soft to hard).
const PENALTY_SCHEDULE: [f64; 3] = [1e1, 1e3, 1e5];

/// Settings of [`plan_bounded`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundedOptions {
    pub bound: ExcursionBound,
    /// Sample step at which the excursion is measured (the plan's step), s.
    pub sample_step: f64,
    /// Most pieces of a chain ([`MAX_PIECES`] by default).
    pub max_pieces: usize,
    /// Most excursion solves ([`MAX_PIECE_SOLVES`] by default): the work budget.
    pub max_solves: usize,
}

impl BoundedOptions {
    pub fn new(bound: ExcursionBound, sample_step: f64) -> BoundedOptions {
        BoundedOptions { bound, sample_step, max_pieces: MAX_PIECES, max_solves: MAX_PIECE_SOLVES }
    }
}

/// Most pieces of a bounded reconfiguration (the work budget: each piece is one Basis solve
/// and one excursion solve, ≈ 0.5–3 s).
pub const MAX_PIECES: usize = 6;
/// Most excursion solves (pieces of all candidate chains) of one [`plan_bounded`] call.
pub const MAX_PIECE_SOLVES: usize = 24;
/// A chain of one more piece that still fails and lowers the excursion ratio by less than this
/// factor ends the search (the bound is out of reach of more pieces).
const HOPELESS: f64 = 0.9;
/// Basis size of the excursion solve (at least the unbounded solve's).
pub const EXCURSION_HARMONICS: usize = 6;
/// The excursion solve aims at this fraction of the bound (the samples between its residual
/// points may peak a little higher); a piece whose samples still exceed the bound is solved
/// once more at a level lowered by the measured overshoot.
pub const EXCURSION_LEVEL: f64 = 0.97;

/// A reconfiguration as a chain of pieces, each a closed end-effector loop between two
/// configurations of the trigger pose's fiber, run one after the other.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedReconfiguration {
    pub pieces: Vec<Reconfiguration>,
    /// The largest excursion from the trigger pose over the samples of every piece.
    pub excursion: Excursion,
    /// Excursion solves spent (of [`MAX_PIECE_SOLVES`]).
    pub solves: usize,
}

impl BoundedReconfiguration {
    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.pieces.iter().map(Reconfiguration::duration).sum()
    }
}

/// Why [`plan_bounded`] found no chain within the bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Unmet {
    /// The smallest excursion reached by any candidate (of a chain whose pieces all solved).
    pub smallest: Option<Excursion>,
    /// The last solver failure, if any.
    pub cause: Option<Error>,
    /// Excursion solves spent.
    pub solves: usize,
}

/// The largest excursion from `origin` over the samples of `rec` at `step`.
pub fn sampled_excursion(robot: &Robot, rec: &Reconfiguration, origin: &Pose, step: f64) -> Excursion {
    let samples = rec.sample(robot, step);
    Excursion::of_states(robot, origin, samples.iter().map(|s| &s.state))
}

/// `n + 1` configurations of the fiber of `start`'s pose from `start` to `target`: base
/// attitudes evenly spaced, joints from the virtual-manipulator IK on `start`'s elbow branch,
/// `θ1, θ2` unwrapped towards the previous configuration and `θ3 = φ_e − φ0 − θ1 − θ2` with
/// `start`'s exact end-effector attitude (so each piece closes its loop exactly); the last is
/// `target`. `None` when the fiber leaves the reach between them, the branches differ, or a
/// step between neighbours is not small (the fiber is not one continuous arc there).
fn fiber_points(robot: &Robot, start: &State, target: &State, n: usize) -> Option<Vec<State>> {
    use crate::ik::{Branch, position_ik};
    let branch = |s: &State| if s.joints[1] >= 0.0 { Branch::Positive } else { Branch::Negative };
    if n > 1 && branch(start) != branch(target) {
        return None;
    }
    let pose = robot.vm_pose(start);
    let phie = start.base_attitude + start.joints.iter().sum::<f64>();
    let dphi = target.base_attitude - start.base_attitude;
    let mut out = vec![start.clone()];
    for k in 1..n {
        let phi0 = start.base_attitude + dphi * k as f64 / n as f64;
        let mut s = position_ik(robot, &pose, phi0, branch(start)).ok()?;
        let prev = out.last().expect("start");
        for j in 0..2 {
            s.joints[j] = crate::angle::unwrap_near(s.joints[j], prev.joints[j]);
        }
        s.joints[2] = phie - phi0 - s.joints[0] - s.joints[1];
        out.push(s);
    }
    out.push(target.clone());
    // Neighbours no farther apart than the whole move: no jump to another arc.
    let span = start
        .joints
        .iter()
        .zip(&target.joints)
        .map(|(a, b)| (a - b).abs())
        .fold(dphi.abs(), f64::max);
    let jump = out.windows(2).any(|w| {
        w[0].joints.iter().zip(&w[1].joints).any(|(a, b)| (a - b).abs() > span + 1e-9)
    });
    if jump { None } else { Some(out) }
}

/// A reconfiguration from `start` to `target` (the same end-effector pose) whose end-effector
/// stays within `opts.bound` of the pose at every sample (measured at `opts.sample_step` on
/// [`Reconfiguration::sample`], the samples a plan records), with the shortest total duration
/// found.
///
/// First the unbounded reconfiguration ([`plan_reconfiguration`]): when its samples are within
/// the bound it is the answer (one piece, unchanged). Otherwise chains of `n = 1, 2, …,
/// max_pieces` pieces through evenly spaced configurations of the fiber ([`fiber_points`]):
/// the base-attitude change of a small loop is second order in its size while the excursion is
/// first order, so more pieces allow smaller loops. Each piece is solved unbounded, then, when
/// its samples leave the bound, by [`minimise_excursion`] at [`EXCURSION_LEVEL`] (once more at
/// a lower level after an overshoot); a chain is abandoned at its first piece outside the
/// bound. The search stops when a chain is feasible and the next `n` is slower or infeasible,
/// when one more piece improves a failing chain's excursion by less than 10 %, or after
/// `opts.max_solves` excursion solves.
pub fn plan_bounded(
    robot: &Robot,
    start: &State,
    target: &State,
    ro: &ReconfigOptions,
    opts: &BoundedOptions,
) -> Result<BoundedReconfiguration, Unmet> {
    let bound = &opts.bound;
    let origin = robot.vm_pose(start);
    let step = opts.sample_step;
    let first = plan_reconfiguration(robot, start, target, ro)
        .map_err(|e| Unmet { smallest: None, cause: Some(e), solves: 0 })?;
    let e0 = sampled_excursion(robot, &first, &origin, step);
    if !bound.is_bounded() || e0.within(bound) {
        return Ok(BoundedReconfiguration { pieces: vec![first], excursion: e0, solves: 0 });
    }
    let mut smallest = Some(e0);
    let mut cause = None;
    let mut best: Option<BoundedReconfiguration> = None;
    let mut solves = 0;
    // The excursion ratio of the last infeasible chain (its failing piece).
    let mut previous_ratio: Option<f64> = None;
    let keep_smallest = |smallest: &mut Option<Excursion>, e: Excursion| {
        if smallest.is_none_or(|s: Excursion| e.ratio(bound) < s.ratio(bound)) {
            *smallest = Some(e);
        }
    };
    'count: for n in 1..=opts.max_pieces.max(1) {
        let Some(points) = fiber_points(robot, start, target, n) else { continue };
        let mut pieces = Vec::with_capacity(n);
        let mut excursion = Excursion::default();
        for w in points.windows(2) {
            let base = if n == 1 {
                first.clone()
            } else {
                match plan_reconfiguration(robot, &w[0], &w[1], ro) {
                    Ok(r) => r,
                    Err(e) => {
                        cause = Some(e);
                        continue 'count;
                    }
                }
            };
            let mut e = if n == 1 { e0 } else { sampled_excursion(robot, &base, &origin, step) };
            let mut piece = base.clone();
            let mut level = EXCURSION_LEVEL;
            for _ in 0..2 {
                if e.within(bound) {
                    break;
                }
                if solves >= opts.max_solves {
                    break 'count;
                }
                solves += 1;
                let k = EXCURSION_HARMONICS.max(base.harmonics);
                let Some(r) = minimise_excursion(robot, &base, k, level, bound, ro) else { break };
                let er = sampled_excursion(robot, &r, &origin, step);
                if er.ratio(bound) < e.ratio(bound) {
                    (piece, e) = (r, er);
                }
                // A second try lowers the level by the overshoot the samples show.
                level *= 0.99 / er.ratio(bound).max(1.0);
            }
            excursion = excursion.max(e);
            pieces.push(piece);
            if !e.within(bound) {
                // This chain already fails; the rest of its pieces would not help.
                keep_smallest(&mut smallest, excursion);
                if previous_ratio.is_some_and(|p| e.ratio(bound) > HOPELESS * p) {
                    // More pieces no longer help either: the bound is out of reach.
                    break 'count;
                }
                previous_ratio = Some(e.ratio(bound));
                continue 'count;
            }
        }
        keep_smallest(&mut smallest, excursion);
        let chain = BoundedReconfiguration { pieces, excursion, solves };
        let feasible = excursion.within(bound);
        match &best {
            Some(b) if !feasible || chain.duration() >= b.duration() => break,
            _ if feasible => best = Some(chain),
            _ => {}
        }
    }
    match best {
        Some(b) => Ok(BoundedReconfiguration { solves, ..b }),
        None => Err(Unmet { smallest, cause, solves }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The residual Jacobian against central differences of the residuals.
    #[test]
    fn residual_jacobian_matches_finite_differences() {
        let robot = Robot::paper();
        let start = State::new(-0.18, vec![-0.17, 0.6, -0.18]);
        let delta = vec![-1.2, -0.15, 0.1];
        let a = vec![0.3, -0.2, 0.1, -0.05, 0.12, 0.02];
        let origin = robot.vm_pose(&start);
        let wt = [3.0, 1.0, 1.0];
        let (_, _, _, jac) = residuals(&robot, &start, &delta, &a, 2, 16, 2, &origin, wt);
        let h = 1e-6;
        for c in 0..a.len() {
            let (mut p, mut mm) = (a.clone(), a.clone());
            p[c] += h;
            mm[c] -= h;
            let rp = residuals(&robot, &start, &delta, &p, 2, 16, 2, &origin, wt).2;
            let rm = residuals(&robot, &start, &delta, &mm, 2, 16, 2, &origin, wt).2;
            for row in 0..rp.len() {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                assert!((fd - jac[(row, c)]).abs() < 1e-7, "row {row} col {c}: {fd} vs {}", jac[(row, c)]);
            }
        }
    }
}
