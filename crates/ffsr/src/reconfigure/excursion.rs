//! The end-effector excursion of a reconfiguration, a Basis-Algorithm solve that keeps it
//! small, and reconfigurations that keep it within a bound.
//!
//! During a reconfiguration the end-effector leaves its trigger pose `X0` and comes back. Its
//! excursion at path parameter `s` is `X(s) − X0` with `X(s)` the pose of `(φ0(s), θ(s))` by the
//! virtual manipulator (`r_e = Σ_j L̂_j u_j`, `φ_e = φ0 + Σθ`) and `φ0(s) = φ0ˢ + ∫₀ˢ F·θ'`.
//! [`Excursion`] measures it as the largest distance `|r_e − r_e0|` (m) and the largest
//! attitude change `|φ_e − φ_e0|` (rad). The path is geometric — the zero-momentum constraint
//! is Pfaffian, so every time law of the same `θ(s)` traces the same end-effector loop — and
//! [`path_excursion`] bounds the excursion over the whole path, between its check points too.
//!
//! [`minimise_excursion`] re-solves a reconfiguration's coefficients for
//!
//! `Φ(a) = Σ_j μ h_j(a)² + E(a)/E0`  s.t. `φ0(1) = φ0*`,
//!
//! `E = Σ_k (kπ)²/2 |a_k|²` the joint-path energy of the Basis Algorithm (`E0` the start
//! path's, with `|Δ|²`), with hinge residuals `h_j = max(0, |e_j| − ℓ)` of the excursion
//! `e_j = W (X(s_j) − X0)` in units of the bound (`W = diag(1/b_rad, 1/b_m, 1/b_m)`, attitude
//! and distance separately) at `s_j = j/S`. Levenberg–Marquardt steps of the linearised KKT
//! system `[[JᵀJ + D, ∇g], [∇gᵀ, 0]] (δ, ν) = (−Jᵀh − Da, 0)` (`D = diag(w/E0)`, the diagonal
//! raised until `Φ` decreases), each trial projected back onto the constraint (minimum-norm
//! Newton corrections). A homotopy lowers the level `ℓ` from the start path's excursion to the
//! one asked for in geometric stages, the penalty weight `μ` rising in the last. The residual
//! Jacobian is exact:
//! `∂X(s)/∂a_{k,i} = ∂X/∂θ_i sin(kπs) + ∂X/∂φ0 ∂φ0(s)/∂a_{k,i}` with
//! `∂φ0(s)/∂a_{k,i} = ∫₀ˢ (sin(kπσ) Σ_m ∂F_m/∂θ_i θ'_m + F_i kπ cos(kπσ)) dσ` accumulated by the
//! same composite Gauss rule as the constraint, `∂r_e/∂φ0 = Σ_{j≥0} L̂_j u_j^⊥` and
//! `∂r_e/∂θ_i = Σ_{j≥i} L̂_j u_j^⊥`, `u^⊥ = (−sin, cos)`.
//!
//! The energy is a stand-in for the duration (a time-optimal loop is not an energy-optimal
//! one: an independent estimate of a time-optimal loop for the paper's first reconfiguration
//! has 1 m / 10° in 7.25 s at 50 °/s; the qsm plan with that bound takes 8.32 s, reaching
//! 0.989 m / 9.86°), and the problem has many local minima; [`plan_bounded`] therefore keeps
//! the fastest of several continuations.
//!
//! [`plan_bounded`] uses it on one loop and, when one loop cannot stay within the bound, on
//! chains of smaller loops through configurations of the same pose.

use super::harmonic::{energy_weights, harmonics_at, path_joints_rates};
use super::solver::{
    MAX_INTERVALS, MAX_SOLVE_HARMONICS, Shape, Solve, add_constraint, constraint, project_feasible,
    solve_intervals, wanted_change,
};
use super::*;
use crate::kinematics::Pose;
use crate::model::MAX_BODIES;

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

    /// `max(position/b_m, attitude/b_rad)` over the declared bounds (0 when none is); `≤ 1`
    /// means within the bound. NaN when the excursion is NaN.
    pub fn ratio(&self, bound: &ExcursionBound) -> f64 {
        let mut r: f64 = 0.0;
        if let Some(b) = bound.position {
            r = if self.position.is_nan() { f64::NAN } else { r.max(self.position / b) };
        }
        if let Some(b) = bound.attitude {
            r = if self.attitude.is_nan() || r.is_nan() {
                f64::NAN
            } else {
                r.max(self.attitude / b)
            };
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

/// Check intervals of [`path_excursion`] for a path of `harmonics` sines: at least 4096, and
/// 128 per harmonic (so one interval spans less than 1/40 of the shortest half-wave).
fn dense_intervals(harmonics: usize) -> usize {
    4096.max(128 * harmonics)
}

/// Allowance on the node speeds in [`path_excursion`]: the speed of the end-effector changes
/// across one check interval by far less than 10 % (an interval is < 1/40 of a half-wave).
const SPEED_SLACK: f64 = 1.1;

/// An upper bound on the excursion of `rec`'s end-effector from `origin` over the whole
/// geometric path `s ∈ [0, 1]` (hence under any time law), m and rad.
///
/// At `M + 1` points `s_j = j/M` (`M = max(4096, 128 K)` for `K` harmonics) it evaluates the distance `d_j` and
/// the speed `v_j = |dX/ds|` (`dr_e/ds = Σ_l L̂_l φ_l' u_l^⊥`, `φ_l' = φ0' + Σ_{i≤l} θ_i'`,
/// `φ0' = F·θ'`; `dφ_e/ds = φ_e'`); on each interval a function with `|f'| ≤ L` that takes
/// `d_a`, `d_b` at the ends stays below `(d_a + d_b + L Δs)/2`, with
/// `L = 1.1 max(v_a, v_b)` (the speed changes by far less than 10 % across an interval, which
/// spans under 1/40 of the shortest half-wave). The base attitude is the accurate line integral
/// of [`Reconfiguration::sample`].
pub fn path_excursion(robot: &Robot, rec: &Reconfiguration, origin: &Pose) -> Excursion {
    let n = rec.n();
    let m = dense_intervals(rec.harmonics);
    let table = rec.attitude_table(robot);
    let vm = &robot.vm;
    let mut q = [0.0; MAX_BODIES];
    let mut d = [0.0; MAX_BODIES];
    // (position distance, attitude distance, position speed, attitude speed) at s.
    let mut node = |s: f64| {
        rec.joints_rates(s, &mut q[..n], &mut d[..n]);
        let phi0 = if s >= 1.0 { table.end } else { table.at(s) };
        let f = robot.frame(phi0, &q[..n]);
        let mut rate = robot.attitude_slope(&q[..n], &d[..n]);
        let (mut x, mut y, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
        for l in 0..=n {
            if l > 0 {
                rate += d[l - 1];
            }
            x += vm[l] * f.c[l];
            y += vm[l] * f.s[l];
            vx -= vm[l] * rate * f.s[l];
            vy += vm[l] * rate * f.c[l];
        }
        let attitude = phi0 + q[..n].iter().sum::<f64>();
        [
            (x - origin.x).hypot(y - origin.y),
            (attitude - origin.attitude).abs(),
            vx.hypot(vy),
            rate.abs(),
        ]
    };
    let h = 1.0 / m as f64;
    let mut prev = node(0.0);
    // NaN-propagating maxima: a NaN anywhere makes the bound NaN (never within a bound).
    let mut out = [0.0f64; 2];
    let raise =
        |o: &mut f64, v: f64| *o = if v.is_nan() || o.is_nan() { f64::NAN } else { o.max(v) };
    for (o, v) in out.iter_mut().zip(&prev[..2]) {
        raise(o, *v);
    }
    for j in 1..=m {
        let next = node(j as f64 * h);
        for c in 0..2 {
            let lip = SPEED_SLACK * prev[c + 2].max(next[c + 2]);
            raise(&mut out[c], next[c]);
            raise(&mut out[c], 0.5 * (prev[c] + next[c] + lip * h));
        }
        prev = next;
    }
    Excursion { position: out[0], attitude: out[1] }
}

/// Most Gauss–Newton iterations of [`minimise_excursion`] per penalty weight.
const MAX_GN_ITERATIONS: usize = 30;

/// Most Levenberg–Marquardt damping increases per Gauss–Newton step of
/// [`minimise_excursion`] (×4 each: up to 4⁸ ≈ 6.6e4 times the start).
const MAX_DAMPING_TRIES: usize = 8;

/// Excursion residual points `S` per harmonic (at least 48): the residual must resolve the
/// highest frequency of the path.
fn residual_points(harmonics: usize) -> usize {
    48.max(12 * harmonics)
}

/// Where the excursion residuals are taken: `points` path parameters `s_j = j/S`, measured from
/// the pose `origin` with the row weights `weight` (1/rad, 1/m, 1/m).
#[derive(Debug, Clone, Copy)]
struct ResidualGrid {
    points: usize,
    origin: Pose,
    weight: [f64; 3],
}

/// The weighted excursions `e_j = W (X(s_j) − X0)` at `s_j = j/S` (rows attitude, x, y), their
/// Jacobian with respect to the coefficients (rows `3S`, columns `n·K`), and the constraint
/// `g(a) = ∫₀¹ F·θ'` with its gradient, by one 8-point Gauss interval per `[s_{j−1}, s_j]`.
fn residuals(
    robot: &Robot,
    start: &State,
    shape: (&[f64], usize),
    a: &[f64],
    grid: &ResidualGrid,
) -> (f64, Vec<f64>, Vec<f64>, nalgebra::DMatrix<f64>) {
    let (delta, harmonics) = shape;
    let ResidualGrid { points, origin, weight } = *grid;
    let origin = &origin;
    let n = start.joints.len();
    let m = a.len();
    let mut q = [0.0; MAX_BODIES];
    let mut d = [0.0; MAX_BODIES];
    let (mut sin, mut cos) = ([0.0; MAX_SOLVE_HARMONICS], [0.0; MAX_SOLVE_HARMONICS]);
    let mut g = 0.0;
    let mut grad = vec![0.0; m];
    let mut res = vec![0.0; 3 * points];
    let mut jac = nalgebra::DMatrix::<f64>::zeros(3 * points, m);
    let vm = &robot.vm;
    for j in 0..points {
        let (lo, hi) = (j as f64 / points as f64, (j + 1) as f64 / points as f64);
        let shape = Shape { start: &start.joints, delta, harmonics };
        add_constraint(robot, &shape, a, (lo, hi, 1), (&mut g, &mut grad));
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
        res[row] = weight[0] * (att - origin.attitude);
        res[row + 1] = weight[1] * (x - origin.x);
        res[row + 2] = weight[2] * (y - origin.y);
        harmonics_at(s, harmonics, &mut sin, &mut cos);
        for k in 1..=harmonics {
            let sk = sin[k - 1];
            for i in 0..n {
                let c = (k - 1) * n + i;
                let dphi = grad[c];
                // ∂φ_e = ∂φ0 + ∂θ_i; ∂r = perp[0] ∂φ0 + perp[i+1] ∂θ_i.
                jac[(row, c)] = weight[0] * (dphi + sk);
                jac[(row + 1, c)] = weight[1] * (perp[0][0] * dphi + perp[i + 1][0] * sk);
                jac[(row + 2, c)] = weight[2] * (perp[0][1] * dphi + perp[i + 1][1] * sk);
            }
        }
    }
    (g, grad, res, jac)
}

/// Least-squares normal equations `N = Σ ∇r ∇rᵀ`, `b = Σ r ∇r` and `Σ r²` of some residuals.
struct Normal {
    m: usize,
    mat: Vec<f64>,
    rhs: Vec<f64>,
    sum: f64,
}

impl Normal {
    fn new(m: usize) -> Normal {
        Normal { m, mat: vec![0.0; m * m], rhs: vec![0.0; m], sum: 0.0 }
    }

    /// Adds the residual `r` with gradient `row`.
    fn add(&mut self, row: &[f64], r: f64) {
        let m = self.m;
        for i in 0..m {
            if row[i] == 0.0 {
                continue;
            }
            self.rhs[i] += r * row[i];
            for k in 0..m {
                self.mat[i * m + k] += row[i] * row[k];
            }
        }
        self.sum += r * r;
    }
}

/// Attitude tolerance of the projections between Gauss–Newton steps, rad (the result is
/// projected to [`ReconfigOptions::tolerance`] at the end).
const RESTORE_TOLERANCE: f64 = 1e-10;

/// Ratios of consecutive levels of [`minimise_excursion`]'s homotopy that [`plan_bounded`]
/// tries on each piece (∞: straight to the level). The loops a local solve finds depend on the
/// way there — on the paper path the three give durations up to 40 % apart, none always
/// the best — so each is tried and the fastest loop within the bound is kept.
pub const STAGE_RATIOS: [f64; 3] = [1.5, 2.0, f64::INFINITY];

/// Most homotopy stages of [`minimise_excursion`] (the work budget of one solve:
/// `MAX_STAGES + 2` penalty rounds of at most [`MAX_GN_ITERATIONS`] steps).
const MAX_STAGES: usize = 8;

/// Penalty weights `μ` of the hinge rows, in order (continuation from soft to hard).
const PENALTY_SCHEDULE: [f64; 3] = [1e1, 1e3, 1e5];

/// A re-solve of [`Reconfiguration`] `from` (same start, target and time scaling) in a basis
/// of `harmonics ≥ from.harmonics()` sines that keeps the excursion within `level` (a
/// fraction, ≤ 1) of `bound` at the residual points with the least joint-path energy, by the
/// penalty method of the module docs, with homotopy stages `stage_ratio` apart (`∞`: one
/// stage, straight to `level`); then projected onto the attitude constraint to
/// `opts.tolerance` with the solver's quadrature check. `None` when it does not converge, the
/// work budget `opts.work_budget` runs out, `stage_ratio ≤ 1`, or the bound declares nothing.
/// The excursion of the result is not guaranteed between the residual points: the caller
/// measures it ([`path_excursion`]).
pub fn minimise_excursion(
    robot: &Robot,
    from: &Reconfiguration,
    harmonics: usize,
    level: f64,
    bound: &ExcursionBound,
    stage_ratio: f64,
    opts: &ReconfigOptions,
) -> Option<Reconfiguration> {
    if !bound.is_bounded()
        || stage_ratio.is_nan()
        || stage_ratio <= 1.0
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
    // Every evaluation is counted against the work budget (in quadrature subintervals).
    let work = std::cell::Cell::new(0usize);
    let spend = |intervals: usize| {
        work.set(work.get() + intervals);
        work.get() <= opts.work_budget
    };
    // Hinge rows: per point `√μ max(0, |e_att| − level)` and `√μ max(0, |e_pos| − level)`,
    // their gradients where active (the others are zero), as normal equations.
    let hinge = |a: &[f64], mu: f64, level: f64| {
        if !spend(points) {
            return None;
        }
        let (g, grad, res, jac) = residuals(
            robot,
            start,
            (delta, harmonics),
            a,
            &ResidualGrid { points, origin, weight },
        );
        let sm = mu.sqrt();
        let mut normal = Normal::new(m);
        let mut row = vec![0.0; m];
        for j in 0..points {
            let (ea, ex, ey) = (res[3 * j], res[3 * j + 1], res[3 * j + 2]);
            if weight[0] > 0.0 && ea.abs() > level {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = sm * ea.signum() * jac[(3 * j, c)];
                }
                normal.add(&row, sm * (ea.abs() - level));
            }
            let ep = ex.hypot(ey);
            if weight[1] > 0.0 && ep > level {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = sm * (ex * jac[(3 * j + 1, c)] + ey * jac[(3 * j + 2, c)]) / ep;
                }
                normal.add(&row, sm * (ep - level));
            }
        }
        Some((g, grad, normal))
    };
    // Φ = Σ h² + E(a)/E0: the energy in units of the start path's (so the penalty weights
    // mean the same for small and large loops).
    let e0 = a.iter().zip(&w).map(|(x, wk)| wk * x * x).sum::<f64>()
        + delta.iter().map(|v| v * v).sum::<f64>();
    if !(e0.is_finite() && e0 > 0.0) {
        return None;
    }
    let ew: Vec<f64> = w.iter().map(|v| v / e0).collect();
    let energy = |a: &[f64]| a.iter().zip(&ew).map(|(x, w)| w * x * x).sum::<f64>();
    // Back onto `g = wanted` by the solver's own projection (minimum-energy corrections) on
    // the solver's rule: a few Newton steps from a nearby point.
    let rule = solve_intervals(harmonics);
    let eval = |x: &[f64], gr: &mut [f64]| {
        if !spend(rule) {
            gr.iter_mut().for_each(|v| *v = f64::NAN);
            return f64::NAN;
        }
        constraint(robot, &start.joints, delta, x, harmonics, rule, gr) - wanted
    };
    let unit = vec![1.0; m];
    let restore = |x: Vec<f64>| {
        let from = Solve { a: x, r: f64::NAN, iterations: 0, optimal: false };
        project_feasible(&eval, &unit, from, RESTORE_TOLERANCE, 8).ok().map(|s| s.a)
    };
    let mut a = restore(a)?;
    // Continuation in the penalty weight: each round starts from the last one's solution.
    // Homotopy in the level: from the start path's own excursion down to `level` in
    // geometric stages (each warm-started from the last), so the solution follows one
    // continuous family of loops instead of jumping into whichever basin a hard penalty
    // finds first; the last stage raises the penalty weight.
    let r0 = {
        let grid = ResidualGrid { points, origin, weight };
        let (_, _, res, _) = residuals(robot, start, (delta, harmonics), &a, &grid);
        (0..points)
            .fold(0.0f64, |m, j| m.max(res[3 * j].abs()).max(res[3 * j + 1].hypot(res[3 * j + 2])))
    };
    // (At most MAX_STAGES: a bound far below the start's excursion takes larger stages.)
    let stages = if r0 > level {
        ((r0 / level).ln() / stage_ratio.ln()).ceil().clamp(1.0, MAX_STAGES as f64) as usize
    } else {
        1
    };
    let schedule = (1..=stages).flat_map(|j| {
        let stage = level * (r0.max(level) / level).powf(1.0 - j as f64 / stages as f64);
        let mus: &[f64] = if j == stages { &PENALTY_SCHEDULE } else { &PENALTY_SCHEDULE[1..2] };
        mus.iter().map(move |mu| (*mu, stage))
    });
    for (mu, stage) in schedule {
        let (_, mut grad, mut h) = hinge(&a, mu, stage)?;
        let mut phi = h.sum + energy(&a);
        let mut damping = 1e-3;
        for _ in 0..MAX_GN_ITERATIONS {
            if !phi.is_finite() {
                return None;
            }
            // Gauss–Newton with the linearised constraint; each trial is projected back onto
            // the constraint (a feasible-point method: the merit is `Φ` alone).
            let mut accepted = None;
            // Levenberg–Marquardt: the diagonal is raised until the step lowers `Φ` (the
            // hinge rows switch on and off, so full Gauss–Newton steps often overshoot).
            for _ in 0..MAX_DAMPING_TRIES {
                let mut kkt = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
                let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
                for i in 0..m {
                    for k in 0..m {
                        kkt[(i, k)] = h.mat[i * m + k];
                    }
                    kkt[(i, i)] = (kkt[(i, i)] + ew[i]) * (1.0 + damping);
                    kkt[(i, m)] = grad[i];
                    kkt[(m, i)] = grad[i];
                    rhs[i] = -(h.rhs[i] + ew[i] * a[i]);
                }
                let Some(step) = kkt.lu().solve(&rhs) else { break };
                let trial: Vec<f64> = (0..m).map(|i| a[i] + step[i]).collect();
                if let Some(trial) = restore(trial) {
                    let e = hinge(&trial, mu, stage)?;
                    let pt = e.2.sum + energy(&trial);
                    if pt < phi {
                        accepted = Some((trial, e, pt));
                        damping = (damping / 3.0).max(1e-9);
                        break;
                    }
                }
                damping *= 4.0;
            }
            let Some((trial, e, pt)) = accepted else { break };
            let gain = phi - pt;
            a = trial;
            (grad, h) = (e.1, e.2);
            phi = pt;
            if gain <= 1e-7 * phi {
                break;
            }
        }
    }
    // Onto the constraint to the solver's tolerance, with the solver's own quadrature check:
    // the solution must give the same `g` on twice the subintervals.
    let mut intervals = solve_intervals(harmonics);
    let mut scratch = vec![0.0; m];
    loop {
        let eval = |x: &[f64], gr: &mut [f64]| {
            if !spend(intervals) {
                gr.iter_mut().for_each(|v| *v = f64::NAN);
                return f64::NAN;
            }
            constraint(robot, &start.joints, delta, x, harmonics, intervals, gr) - wanted
        };
        let from_solve = Solve { a: a.clone(), r: f64::NAN, iterations: 0, optimal: false };
        let solved = project_feasible(&eval, &w, from_solve, opts.tolerance, 60).ok()?;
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
    }
}

/// Settings of [`plan_bounded`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundedOptions {
    /// The excursion bound every piece keeps along its whole path.
    pub bound: ExcursionBound,
    /// Most pieces of a chain ([`MAX_PIECES`] by default).
    pub max_pieces: usize,
    /// Most excursion solves ([`MAX_PIECE_SOLVES`] by default): the work budget, with
    /// [`ReconfigOptions::work_budget`] per solve.
    pub max_solves: usize,
}

impl BoundedOptions {
    /// `bound` with the default budgets.
    pub fn new(bound: ExcursionBound) -> BoundedOptions {
        BoundedOptions { bound, max_pieces: MAX_PIECES, max_solves: MAX_PIECE_SOLVES }
    }
}

/// Most pieces of a bounded reconfiguration (a bound on the work: each piece is one Basis
/// solve and up to two excursion solves).
pub const MAX_PIECES: usize = 6;
/// Most excursion solves ([`minimise_excursion`]) of one [`plan_bounded`] call.
pub const MAX_PIECE_SOLVES: usize = 24;
/// A chain of one more piece that still fails and lowers the excursion ratio by less than this
/// factor ends the search (the bound is out of reach of more pieces).
const HOPELESS: f64 = 0.9;
/// A piece whose path exceeds the bound by at most this factor is solved once more at a lower
/// level; one farther out is not (a lower level would not bring it in).
const RETRY_OVERSHOOT: f64 = 1.2;
/// Basis size of the excursion solve (at least the unbounded solve's).
pub const EXCURSION_HARMONICS: usize = 6;
/// The excursion solve aims at this fraction of the bound (the path between its residual
/// points may peak a little higher); a piece whose path still exceeds the bound is solved
/// once more at a level lowered by the measured overshoot.
pub const EXCURSION_LEVEL: f64 = 0.985;

/// A reconfiguration as a chain of pieces, each a closed end-effector loop between two
/// configurations of the trigger pose's fiber, run one after the other.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedReconfiguration {
    /// The pieces in the order they are run, each starting where the previous one ends.
    pub pieces: Vec<Reconfiguration>,
    /// The bound on the excursion from the trigger pose over every piece's whole path
    /// ([`path_excursion`]).
    pub excursion: Excursion,
    /// Total duration by the caller's timing of the pieces, s.
    pub duration: f64,
    /// Excursion solves spent (of [`BoundedOptions::max_solves`]).
    pub solves: usize,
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

/// `n + 1` configurations of the fiber of `start`'s pose from `start` to `target`: base
/// attitudes evenly spaced, joints from the virtual-manipulator IK on `start`'s elbow branch,
/// `θ1, θ2` unwrapped towards the previous configuration and `θ3 = φ_e − φ0 − θ1 − θ2` with
/// `start`'s exact end-effector attitude (so each piece closes its loop exactly); the last is
/// `target`. `None` when the fiber leaves the reach between them, the branches differ, or a
/// step between neighbours is larger than the whole move (the fiber is not one continuous arc
/// there). Three-joint robots only (`None` otherwise, for `n > 1`).
fn fiber_points(robot: &Robot, start: &State, target: &State, n: usize) -> Option<Vec<State>> {
    use crate::ik::{Branch, position_ik};
    if n <= 1 {
        return Some(vec![start.clone(), target.clone()]);
    }
    if robot.dof() != 3 {
        return None;
    }
    let branch = |s: &State| if s.joints[1] >= 0.0 { Branch::Positive } else { Branch::Negative };
    if branch(start) != branch(target) {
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
    let span = start
        .joints
        .iter()
        .zip(&target.joints)
        .map(|(a, b)| (a - b).abs())
        .fold(dphi.abs(), f64::max);
    let jump = out
        .windows(2)
        .any(|w| w[0].joints.iter().zip(&w[1].joints).any(|(a, b)| (a - b).abs() > span + 1e-9));
    if jump { None } else { Some(out) }
}

/// A reconfiguration from `start` to `target` (the same end-effector pose) whose end-effector
/// stays within `opts.bound` of the pose along the whole path ([`path_excursion`]), hence
/// under any time law; `duration` times a piece (the caller's time law, e.g. rest to rest
/// under acceleration limits, or [`Reconfiguration::duration`]).
///
/// First the unbounded reconfiguration ([`plan_reconfiguration`]): when its path is within
/// the bound it is the answer (one piece, unchanged). Otherwise chains of `n = 1, 2, …,
/// max_pieces` pieces through evenly spaced configurations of the fiber (base attitudes evenly
/// spaced, joints by the virtual-manipulator IK on the start's elbow branch):
/// the base-attitude change of a small loop is second order in its size while the excursion is
/// first order, so more pieces allow smaller loops. Each piece is solved unbounded, then, when
/// its path leaves the bound, by [`minimise_excursion`] with [`EXCURSION_HARMONICS`] sines at
/// [`EXCURSION_LEVEL`] (once more at a lower level after an overshoot); a chain is abandoned at
/// its first piece outside the bound. The first chain within the bound is the answer (the
/// fewest pieces: each piece adds its own start and stop). A piece just outside the bound
/// (≤ 1.2×) is solved once more at a level lowered by its overshoot. The search stops early
/// when one loop is more than `2√max_pieces` times outside the bound (`n` loops of the same
/// base rotation can each be about `1/√n` the size of one), when one more piece improves a
/// failing chain's excursion by less than 10 %, or after `opts.max_solves` excursion solves.
pub fn plan_bounded(
    robot: &Robot,
    start: &State,
    target: &State,
    ro: &ReconfigOptions,
    opts: &BoundedOptions,
    duration: &dyn Fn(&Reconfiguration) -> Result<f64, Error>,
) -> Result<BoundedReconfiguration, Unmet> {
    let bound = &opts.bound;
    let origin = robot.vm_pose(start);
    let fail = |cause: Error, smallest, solves| Unmet { smallest, cause: Some(cause), solves };
    let first = plan_reconfiguration(robot, start, target, ro).map_err(|e| fail(e, None, 0))?;
    let e0 = path_excursion(robot, &first, &origin);
    let timed = |pieces: Vec<Reconfiguration>, excursion, solves| {
        let mut total = 0.0;
        for p in &pieces {
            total += duration(p).map_err(|e| fail(e, Some(excursion), solves))?;
        }
        Ok(BoundedReconfiguration { pieces, excursion, duration: total, solves })
    };
    if !bound.is_bounded() || e0.within(bound) {
        return timed(vec![first], e0, 0);
    }
    let mut smallest = e0;
    let mut cause = None;
    let mut solves = 0;
    // The excursion ratio of the last infeasible chain (its failing piece).
    let mut previous_ratio: Option<f64> = None;
    let mut keep_smallest = |e: Excursion| {
        if e.ratio(bound) < smallest.ratio(bound) {
            smallest = e;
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
            let e_base = if n == 1 { e0 } else { path_excursion(robot, &base, &origin) };
            // The fastest piece within the bound (by `duration`), and the least excursion
            // reached by any try (for the failure report).
            let (mut piece, mut e) = (base.clone(), e_base);
            let mut fastest: Option<(Reconfiguration, Excursion, f64)> = None;
            if !e_base.within(bound) {
                for ratio in STAGE_RATIOS {
                    let mut level = EXCURSION_LEVEL;
                    for _ in 0..2 {
                        if solves >= opts.max_solves {
                            break 'count;
                        }
                        solves += 1;
                        let k = EXCURSION_HARMONICS.max(base.harmonics);
                        let Some(r) = minimise_excursion(robot, &base, k, level, bound, ratio, ro)
                        else {
                            break;
                        };
                        let er = path_excursion(robot, &r, &origin);
                        if er.within(bound) {
                            match duration(&r) {
                                Ok(d) if fastest.as_ref().is_none_or(|f| d < f.2) => {
                                    fastest = Some((r, er, d));
                                }
                                Ok(_) => {}
                                Err(err) => cause = Some(err),
                            }
                            break;
                        }
                        let over = er.ratio(bound);
                        if over < e.ratio(bound) {
                            (piece, e) = (r, er);
                        }
                        // (NaN counts as far outside.)
                        if over.is_nan() || over > RETRY_OVERSHOOT {
                            // Far outside: a lower level would not bring it in.
                            break;
                        }
                        // A second try lowers the level by the overshoot the path shows.
                        level *= 0.99 / over.max(1.0);
                    }
                }
                if let Some((r, er, _)) = fastest {
                    (piece, e) = (r, er);
                }
            }
            excursion = excursion.max(e);
            pieces.push(piece);
            if !e.within(bound) {
                // This chain already fails; the rest of its pieces would not help.
                keep_smallest(excursion);
                let ratio = e.ratio(bound);
                // n loops of the same total base rotation can each be about 1/√n the size of
                // one (the rotation of a loop is second order in its size): a single loop
                // this far outside the bound is out of reach of every chain.
                let reach = 2.0 * (opts.max_pieces.max(1) as f64).sqrt();
                if n == 1 && (ratio.is_nan() || ratio > reach) {
                    break 'count;
                }
                if previous_ratio.is_some_and(|p| ratio > HOPELESS * p) {
                    // More pieces no longer help either: the bound is out of reach.
                    break 'count;
                }
                previous_ratio = Some(ratio);
                continue 'count;
            }
        }
        return timed(pieces, excursion, solves);
    }
    Err(Unmet { smallest: Some(smallest), cause, solves })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nonholonomic::JointPath;

    /// The paper robot at a state near its first trigger and the max-κ configuration of the
    /// same pose (unbounded loop: a few metres of excursion).
    fn paper_case() -> (Robot, State, State) {
        let robot = Robot::paper();
        let start = State::new(0.2877, vec![-0.7395, 0.7104, -0.0935]);
        let pose = robot.vm_pose(&start);
        let best = crate::max_kappa::best_attitude(
            &robot,
            &pose,
            Some(&start),
            &crate::max_kappa::MaxKappaOptions::default(),
        )
        .unwrap();
        (robot, start, best.state)
    }

    /// The residual Jacobian against central differences of the residuals.
    #[test]
    fn residual_jacobian_matches_finite_differences() {
        let robot = Robot::paper();
        let start = State::new(-0.18, vec![-0.17, 0.6, -0.18]);
        let delta = vec![-1.2, -0.15, 0.1];
        let a = vec![0.3, -0.2, 0.1, -0.05, 0.12, 0.02];
        let origin = robot.vm_pose(&start);
        let wt = [3.0, 1.0, 1.0];
        let grid = ResidualGrid { points: 16, origin, weight: wt };
        let (_, _, _, jac) = residuals(&robot, &start, (&delta, 2), &a, &grid);
        let h = 1e-6;
        for c in 0..a.len() {
            let (mut p, mut mm) = (a.clone(), a.clone());
            p[c] += h;
            mm[c] -= h;
            let rp = residuals(&robot, &start, (&delta, 2), &p, &grid).2;
            let rm = residuals(&robot, &start, (&delta, 2), &mm, &grid).2;
            for row in 0..rp.len() {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                let an = jac[(row, c)];
                assert!((fd - an).abs() < 1e-7, "row {row} col {c}: {fd} vs {an}");
            }
        }
    }

    /// The dense bound against a brute-force maximum over 200 001 points of the sampled path
    /// (poses by the direct kinematics of the joint positions, not the virtual manipulator):
    /// never below it, and above it by less than 1 mm / 0.01°.
    #[test]
    fn path_excursion_bounds_a_brute_force_maximum() {
        let (robot, start, target) = paper_case();
        let rec =
            plan_reconfiguration(&robot, &start, &target, &ReconfigOptions::default()).unwrap();
        let origin = robot.pose(&start);
        let table = rec.attitude_table(&robot);
        let mut q = vec![0.0; 3];
        let (mut pm, mut am) = (0.0f64, 0.0f64);
        let count = 200_000;
        for j in 0..=count {
            let s = j as f64 / count as f64;
            rec.joints(s, &mut q);
            let p = robot.pose(&State::new(table.at(s), q.clone()));
            pm = pm.max((p.x - origin.x).hypot(p.y - origin.y));
            am = am.max((p.attitude - origin.attitude).abs());
        }
        let e = path_excursion(&robot, &rec, &origin);
        assert!(pm > 1.0, "the unbounded loop swings: {pm} m");
        assert!(e.position >= pm && e.position - pm < 1e-3, "{} vs {pm}", e.position);
        assert!(e.attitude >= am && e.attitude - am < 1e-4, "{} vs {am}", e.attitude);
    }

    /// The excursion solve keeps the loop's end points and its attitude target, and pulls the
    /// excursion in to about the level asked for.
    #[test]
    fn minimise_excursion_meets_the_constraint_and_shrinks_the_loop() {
        let (robot, start, target) = paper_case();
        let ro = ReconfigOptions::default();
        let free = plan_reconfiguration(&robot, &start, &target, &ro).unwrap();
        let origin = robot.vm_pose(&start);
        let e_free = path_excursion(&robot, &free, &origin);
        let bound = ExcursionBound { position: Some(1.5), attitude: Some(15f64.to_radians()) };
        assert!(!e_free.within(&bound), "{e_free:?}");
        let r = minimise_excursion(&robot, &free, 6, 0.97, &bound, 1.5, &ro).unwrap();
        assert!(r.attitude_error() <= 1e-12);
        assert_eq!(r.harmonics(), 6);
        // The reached base attitude by an independent integration of the joint path.
        let int = robot.integrate_base_attitude(start.base_attitude, &r, 0.0, 1.0, 4000).unwrap();
        assert!((int.base_attitude - target.base_attitude).abs() <= 1e-10 + int.error_estimate);
        let e = path_excursion(&robot, &r, &origin);
        assert!(e.ratio(&bound) < 1.0, "{e:?}");
        assert!(e.ratio(&bound) > 0.9, "the level is used, not undershot: {e:?}");
        // The samples end on the target.
        let last = r.sample(&robot, 1e-3).pop().unwrap();
        assert_eq!(last.state.joints, target.joints);
    }
}
