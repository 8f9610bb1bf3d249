//! The reconfiguration loop of spatial quasi-self-motion: a closed joint path in the sine
//! basis that turns the free-floating base to a target orientation while the end-effector
//! leaves its pose and returns to it.
//!
//! **Path.** `θ(s) = θ_S + (θ* − θ_S) s + Σ_{k=1}^{K} a_k sin kπs`, `s ∈ [0, 1]`, so
//! `θ(0) = θ_S`, `θ(1) = θ*` for every coefficient set `a` (K vectors of n joints).
//!
//! **Base rotation.** `R0ᵀ dR0/ds = [B̃_ω(θ) θ'(s)]ₓ` (body axes), geometric: it does not
//! depend on the time law. Integrated by the 6th-order Magnus method with 3 Gauss points per
//! step (Blanes, Casas & Ros 2000): for `Y = R0ᵀ`, `Y' = A Y` with `A = −[ω]ₓ`, and with
//! `A_i = A(s + c_i h)`, `c = ½ ∓ √15/10, ½`:
//! `α1 = h A_2`, `α2 = (√15 h/3)(A_3 − A_1)`, `α3 = (10 h/3)(A_3 − 2A_2 + A_1)`,
//! `C1 = [α1, α2]`, `C2 = −[α1, 2α3 + C1]/60`,
//! `Ω = α1 + α3/12 + [−20α1 − α3 + C1, α2 + C2]/240`, `Y ← exp(Ω) Y`; in so(3) the
//! commutator is the cross product.
//!
//! **Constraint.** `c(a) = log(R0*ᵀ R0(1; a)) = 0` (3 equations, `nK` unknowns), solved by
//! Newton projection from `a = 0`: `a ← a − J⁺c` with `J = ∂c/∂a` by forward differences,
//! the step capped at [`NEWTON_MAX_STEP`] rad and halved while `|c|` does not decrease.
//!
//! **Duration.** With joint-rate limits `L_i`, the rate-optimal time law (`ṡ` as large as
//! every limit allows) takes `T(a) = ∫₀¹ max_i |θ'_i(s)|/L_i ds`. It is minimised over the
//! constraint manifold by projected gradient steps on the smooth bound
//! `T_p = ∫ (Σ_i (|θ'_i|/L_i)^p)^{1/p} ds` (`p` = [`DURATION_NORM`]), each step re-projected by
//! Newton and kept only when the exact `T` decreases.

use super::kinematics::Core;
use super::model::SpatialRobot;
use crate::error::Error;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

/// Largest Newton step on the coefficients, rad (max norm).
pub const NEWTON_MAX_STEP: f64 = 0.25;
/// Exponent `p` of the smooth duration bound.
pub const DURATION_NORM: f64 = 40.0;
/// Forward-difference increment of the constraint Jacobian, rad.
const FD_STEP: f64 = 1e-7;

/// A joint path in the sine basis (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopPath {
    /// `θ_S`, rad.
    pub start: Vec<f64>,
    /// `θ* − θ_S`, rad.
    pub delta: Vec<f64>,
    /// The coefficients: `a_k` of joint `i` (k = 1..K) at `coeffs[(k − 1) n + i]`, rad.
    pub coeffs: Vec<f64>,
}

impl LoopPath {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.start.len()
    }
    /// Number of harmonics `K`.
    pub fn harmonics(&self) -> usize {
        self.coeffs.len() / self.dof().max(1)
    }
    /// `θ(s)` and `θ'(s)` into `q`, `qp`.
    pub fn eval(&self, s: f64, q: &mut [f64], qp: &mut [f64]) {
        let n = self.dof();
        for i in 0..n {
            q[i] = self.start[i] + self.delta[i] * s;
            qp[i] = self.delta[i];
        }
        for k in 1..=self.harmonics() {
            let w = k as f64 * std::f64::consts::PI;
            let (sn, cs) = (w * s).sin_cos();
            let a = &self.coeffs[(k - 1) * n..k * n];
            for i in 0..n {
                q[i] += a[i] * sn;
                qp[i] += a[i] * w * cs;
            }
        }
    }
    /// `θ''(s)` into `qpp`: `−Σ_k a_k (kπ)² sin kπs`.
    pub fn second_derivative(&self, s: f64, qpp: &mut [f64]) {
        let n = self.dof();
        qpp[..n].fill(0.0);
        for k in 1..=self.harmonics() {
            let w = k as f64 * std::f64::consts::PI;
            let sn = (w * s).sin();
            for (v, a) in qpp.iter_mut().zip(&self.coeffs[(k - 1) * n..k * n]) {
                *v -= a * w * w * sn;
            }
        }
    }
    /// `max_s |θ_i^{(m)}(s)| ≤ Σ_k |a_k,i| (kπ)^m` per joint, for `m ≥ 2` (the linear part
    /// drops out).
    pub fn derivative_bound(&self, m: i32) -> Vec<f64> {
        let n = self.dof();
        (0..n)
            .map(|i| {
                (1..=self.harmonics())
                    .map(|k| {
                        self.coeffs[(k - 1) * n + i].abs()
                            * (k as f64 * std::f64::consts::PI).powi(m)
                    })
                    .sum()
            })
            .collect()
    }
}

/// Intervals of `s` of the loop's time law under an acceleration or base-rate limit.
pub const LIMITED_LAW_GRID: usize = 4096;

/// The time-optimal law of a loop under the joint-rate limits `rates` (rad/s) and the declared
/// joint-acceleration and base-rate limits ([`crate::timelaw`], TOPP-RA on
/// [`LIMITED_LAW_GRID`] intervals of `s`):
/// `|θ'_i| ṡ ≤ L_i`, `|θ'_i s̈ + θ''_i ṡ²| ≤ α`, `|B̃_ω θ'| ṡ ≤ Ω`. The acceleration is kept
/// between the grid points too: on an interval of width `Δ`, `g = θ' u + θ'' x` has
/// `|g''| ≤ 5 M3 |u| + M4 (x_i + x_{i+1})` (`M_m = Σ_k |a_k| (kπ)^m`), allowed for as
/// `Δ²/8 |g''|`; the rate uses `max(|θ'(s_i)|, |θ'(s_{i+1})|) + Δ²/8 M3`; the base rate is
/// the parabola bound through the ends and the midpoint, kept
/// [`POINTWISE_MARGIN`](crate::timelaw::POINTWISE_MARGIN) inside `Ω`; `efforts` (per joint,
/// N·m or N; empty for none) bound the torques `τ = A u + B x` at the ends and the midpoint
/// of every interval (`A = H* θ'`, `B = H* θ'' + c*(θ, θ')`), the same margin inside. Rest to rest
/// with an acceleration limit (a loop that starts at speed would need an infinite
/// acceleration), else from and to the fastest admissible speed.
pub fn limited_time_law(
    robot: &SpatialRobot,
    path: &LoopPath,
    rates: &[f64],
    declared: &crate::planner::Limits,
    efforts: &[Option<f64>],
) -> Result<crate::timelaw::TimeLaw, Error> {
    use crate::timelaw::{Boundary, POINTWISE_MARGIN, Problem, sampled_bound};
    let n = path.dof();
    let m = LIMITED_LAW_GRID;
    let grid: Vec<f64> = (0..=m).map(|k| k as f64 / m as f64).collect();
    let delta = 1.0 / m as f64;
    let e = delta * delta / 8.0;
    let (q3, q4) = (path.derivative_bound(3), path.derivative_bound(4));
    let mut problem = Problem::new(grid, f64::INFINITY)?;
    let mut core = Core::ZERO;
    let torques = efforts.iter().any(Option::is_some);
    // θ', θ'', |B̃_ω θ'| and the torque rows (A, B) at a point (the sine series is smooth:
    // an end is shared by the two intervals it bounds).
    let mut point = |s: f64| -> Result<_, Error> {
        let (mut q, mut d, mut dd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        path.eval(s, &mut q, &mut d);
        path.second_derivative(s, &mut dd);
        let w = if declared.base_rate.is_some() {
            base_rate(robot, &mut core, &q, &d).norm()
        } else {
            0.0
        };
        let rows =
            if torques { robot.torque_rows(&mut core, &q, &d, &dd)? } else { Default::default() };
        Ok((d, dd, w, rows))
    };
    let mut left = point(0.0)?;
    for i in 0..m {
        let s0 = problem.grid()[i];
        let s1 = problem.grid()[i + 1];
        let right = point(s1)?;
        for j in 0..n {
            let bound = left.0[j].abs().max(right.0[j].abs()) + e * q3[j];
            problem.first_order(i, bound, rates[j]);
            if let Some(alpha) = declared.joint_accel {
                problem.second_order(
                    i,
                    [left.0[j], left.1[j]],
                    [right.0[j], right.1[j]],
                    [5.0 * e * q3[j], e * q4[j]],
                    alpha,
                );
            }
        }
        if declared.base_rate.is_some() || torques {
            let mid = point(0.5 * (s0 + s1))?;
            if let Some(limit) = declared.base_rate {
                let b = sampled_bound(left.2, mid.2, right.2);
                problem.first_order(i, b, limit * (1.0 - POINTWISE_MARGIN));
            }
            if torques {
                for (frac, p) in [(0.0, &left), (0.5, &mid), (1.0, &right)] {
                    problem.torques_at(i, frac, &p.3.0, &p.3.1, efforts);
                }
            }
        }
        left = right;
    }
    let end = if declared.joint_accel.is_some() { Boundary::Rest } else { Boundary::Free };
    problem.solve(end, end)
}

/// Body angular velocity of the base per unit `s`, `B̃_ω(θ) θ'`.
fn base_rate(robot: &SpatialRobot, core: &mut Core, q: &[f64], qp: &[f64]) -> Vector3<f64> {
    // The caller's joints are finite (the path's coefficients are); `fill` only fails on a
    // wrong count, which the loop's construction excludes.
    if robot.fill(q, core).is_err() {
        return Vector3::repeat(f64::NAN);
    }
    let mut w = Vector3::zeros();
    for (i, v) in qp.iter().enumerate() {
        w += core.bw(i) * *v;
    }
    w
}

/// One Magnus-6 step of the base orientation over `[s0, s0 + h]`: returns `Θ` with
/// `R0(s0 + h) = R0(s0) exp([Θ]ₓ)`.
pub(super) fn magnus6_step(
    robot: &SpatialRobot,
    core: &mut Core,
    path: &LoopPath,
    s0: f64,
    h: f64,
) -> Vector3<f64> {
    let n = path.dof();
    let (mut q, mut qp) = ([0.0; super::model::MAX_JOINTS], [0.0; super::model::MAX_JOINTS]);
    let r = 15f64.sqrt() / 10.0;
    let mut a = [Vector3::zeros(); 3];
    for (j, c) in [0.5 - r, 0.5, 0.5 + r].into_iter().enumerate() {
        path.eval(s0 + c * h, &mut q[..n], &mut qp[..n]);
        a[j] = -base_rate(robot, core, &q[..n], &qp[..n]);
    }
    let a1 = a[1] * h;
    let a2 = (a[2] - a[0]) * (15f64.sqrt() * h / 3.0);
    let a3 = (a[2] - a[1] * 2.0 + a[0]) * (10.0 * h / 3.0);
    let c1 = a1.cross(&a2);
    let c2 = -a1.cross(&(a3 * 2.0 + c1)) / 60.0;
    let omega = a1 + a3 / 12.0 + (-a1 * 20.0 - a3 + c1).cross(&(a2 + c2)) / 240.0;
    // Y = R0ᵀ ← exp(Ω) Y, so R0 ← R0 exp(−Ω).
    -omega
}

/// `R0(0)ᵀ R0(1)` of `path` with `steps` uniform Magnus-6 steps.
pub fn loop_rotation(robot: &SpatialRobot, path: &LoopPath, steps: usize) -> UnitQuaternion<f64> {
    let mut core = Core::ZERO;
    let h = 1.0 / steps as f64;
    let mut r = UnitQuaternion::identity();
    for k in 0..steps {
        r *=
            UnitQuaternion::from_scaled_axis(magnus6_step(robot, &mut core, path, k as f64 * h, h));
    }
    r
}

/// Work of one loop solve (every field bounded by [`LoopOptions::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions {
    /// Sine harmonics `K` (1..=[`MAX_LOOP_HARMONICS`]).
    pub harmonics: usize,
    /// Magnus steps of the constraint (16..=[`MAX_QUADRATURE_STEPS`]); the Jacobian uses a
    /// quarter of them (at least 8).
    pub quadrature_steps: usize,
    /// Newton iterations of one projection (1..=[`MAX_NEWTON_ITERATIONS`]).
    pub newton_iterations: usize,
    /// Projected-gradient steps of the duration minimisation (0..=[`MAX_TIME_ITERATIONS`];
    /// 0 keeps the Newton point).
    pub time_iterations: usize,
    /// Constraint tolerance `|c|`, rad.
    pub tolerance: f64,
}

/// Most harmonics of a spatial loop (the Jacobian costs `6K + 1` integrations per Newton step).
pub const MAX_LOOP_HARMONICS: usize = 12;
/// Most Magnus steps of one constraint evaluation.
pub const MAX_QUADRATURE_STEPS: usize = 1000;
/// Most Newton iterations of one projection.
pub const MAX_NEWTON_ITERATIONS: usize = 50;
/// Most duration-minimisation steps.
pub const MAX_TIME_ITERATIONS: usize = 100;

impl Default for LoopOptions {
    fn default() -> LoopOptions {
        LoopOptions {
            harmonics: 3,
            quadrature_steps: 128,
            newton_iterations: 30,
            time_iterations: 30,
            tolerance: 1e-12,
        }
    }
}

impl LoopOptions {
    /// Checks every work-sizing field against its budget; errors name `method.<field>`.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |f: &str, m: String| {
            Err(Error::InvalidParameter { field: format!("method.{f}"), message: m })
        };
        if !(1..=MAX_LOOP_HARMONICS).contains(&self.harmonics) {
            return bad(
                "harmonics",
                format!("must be in [1, {MAX_LOOP_HARMONICS}], got {}", self.harmonics),
            );
        }
        if !(16..=MAX_QUADRATURE_STEPS).contains(&self.quadrature_steps) {
            return bad(
                "quadrature_steps",
                format!("must be in [16, {MAX_QUADRATURE_STEPS}], got {}", self.quadrature_steps),
            );
        }
        if !(1..=MAX_NEWTON_ITERATIONS).contains(&self.newton_iterations) {
            return bad(
                "newton_iterations",
                format!("must be in [1, {MAX_NEWTON_ITERATIONS}], got {}", self.newton_iterations),
            );
        }
        if self.time_iterations > MAX_TIME_ITERATIONS {
            return bad(
                "time_iterations",
                format!("must be in [0, {MAX_TIME_ITERATIONS}], got {}", self.time_iterations),
            );
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad(
                "tolerance",
                format!("must be a finite number > 0, got {}", self.tolerance),
            );
        }
        Ok(())
    }
}

/// The constraint `log(R0*ᵀ R0_S R0(0)ᵀR0(1))` (rad, body axes of `R0*`).
fn constraint(
    robot: &SpatialRobot,
    path: &LoopPath,
    steps: usize,
    need: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    (need.inverse() * loop_rotation(robot, path, steps)).scaled_axis()
}

/// `J = ∂c/∂a` (3 × nK) by forward differences at `steps` quadrature steps.
fn constraint_jacobian(
    robot: &SpatialRobot,
    path: &LoopPath,
    steps: usize,
    need: &UnitQuaternion<f64>,
) -> DMatrix<f64> {
    let m = path.coeffs.len();
    let c0 = constraint(robot, path, steps, need);
    let mut j = DMatrix::zeros(3, m);
    let mut p = path.clone();
    for col in 0..m {
        p.coeffs[col] += FD_STEP;
        let c = constraint(robot, &p, steps, need);
        p.coeffs[col] = path.coeffs[col];
        for r in 0..3 {
            j[(r, col)] = (c[r] - c0[r]) / FD_STEP;
        }
    }
    j
}

/// `J⁺ v = Jᵀ (J Jᵀ)⁻¹ v` (None when `J Jᵀ` is singular).
fn pinv_apply(j: &DMatrix<f64>, v: &DVector<f64>) -> Option<DVector<f64>> {
    let jjt = j * j.transpose();
    let y = jjt.lu().solve(v)?;
    Some(j.transpose() * y)
}

/// Newton projection of `path` onto `c = 0` (in place); returns the final `|c|`.
fn project(
    robot: &SpatialRobot,
    path: &mut LoopPath,
    need: &UnitQuaternion<f64>,
    o: &LoopOptions,
) -> f64 {
    let steps = o.quadrature_steps;
    let jsteps = (steps / 4).max(8);
    let mut c = constraint(robot, path, steps, need);
    for _ in 0..o.newton_iterations {
        if c.norm() <= o.tolerance || c.norm().is_nan() {
            break;
        }
        let j = constraint_jacobian(robot, path, jsteps, need);
        let Some(mut da) = pinv_apply(&j, &DVector::from_column_slice(c.as_slice())) else {
            break;
        };
        da = -da;
        let big = da.amax();
        if big > NEWTON_MAX_STEP {
            da *= NEWTON_MAX_STEP / big;
        }
        let mut lambda = 1.0;
        let mut improved = false;
        for _ in 0..12 {
            let mut trial = path.clone();
            for (a, d) in trial.coeffs.iter_mut().zip(da.iter()) {
                *a += lambda * d;
            }
            let ct = constraint(robot, &trial, steps, need);
            if ct.norm() < c.norm() {
                *path = trial;
                c = ct;
                improved = true;
                break;
            }
            lambda *= 0.5;
        }
        if !improved {
            break;
        }
    }
    c.norm()
}

/// `g(s) = max_i |θ'_i(s)|/L_i`: the rate-optimal `dt/ds`.
pub(super) fn rate_demand(path: &LoopPath, limits: &[f64], s: f64) -> f64 {
    let n = path.dof();
    let (mut q, mut qp) = ([0.0; super::model::MAX_JOINTS], [0.0; super::model::MAX_JOINTS]);
    path.eval(s, &mut q[..n], &mut qp[..n]);
    (0..n).fold(0.0, |m: f64, i| m.max(qp[i].abs() / limits[i]))
}

/// Grid of the duration integrals (midpoint rule on the smooth bound, Simpson on the exact).
const DURATION_GRID: usize = 512;

/// The rate-optimal duration `∫ g ds`, s (Simpson on `DURATION_GRID` intervals).
pub fn rate_optimal_duration(path: &LoopPath, limits: &[f64]) -> f64 {
    let m = DURATION_GRID;
    let h = 1.0 / m as f64;
    (0..m)
        .map(|k| {
            let s = k as f64 * h;
            (rate_demand(path, limits, s)
                + 4.0 * rate_demand(path, limits, s + 0.5 * h)
                + rate_demand(path, limits, s + h))
                * h
                / 6.0
        })
        .sum()
}

/// Gradient of the smooth duration bound `T_p` over the coefficients.
fn duration_gradient(path: &LoopPath, limits: &[f64]) -> DVector<f64> {
    let n = path.dof();
    let kk = path.harmonics();
    let m = DURATION_GRID;
    let h = 1.0 / m as f64;
    let p = DURATION_NORM;
    let mut g = DVector::zeros(path.coeffs.len());
    let (mut q, mut qp) = ([0.0; super::model::MAX_JOINTS], [0.0; super::model::MAX_JOINTS]);
    for j in 0..m {
        let s = (j as f64 + 0.5) * h;
        path.eval(s, &mut q[..n], &mut qp[..n]);
        let u: Vec<f64> = (0..n).map(|i| qp[i].abs() / limits[i]).collect();
        let top = u.iter().fold(0.0, |a: f64, b| a.max(*b));
        if top == 0.0 {
            continue;
        }
        let norm = top * u.iter().map(|v| (v / top).powf(p)).sum::<f64>().powf(1.0 / p);
        for i in 0..n {
            // ∂‖u‖_p/∂u_i = (u_i/‖u‖_p)^{p−1}; ∂u_i/∂a_{k,i} = sign(θ'_i) kπ cos kπs / L_i.
            let w = (u[i] / norm).powf(p - 1.0) * qp[i].signum() / limits[i];
            for k in 1..=kk {
                let kp = k as f64 * std::f64::consts::PI;
                g[(k - 1) * n + i] += w * kp * (kp * s).cos() * h;
            }
        }
    }
    g
}

/// A solved loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedLoop {
    /// The path.
    pub path: LoopPath,
    /// Final `|c|`, rad.
    pub residual: f64,
    /// Rate-optimal duration, s.
    pub duration: f64,
}

/// Solves the loop from `start` to `target` with the base turning by `need = R0_Sᵀ R0*`
/// (body axes), then shortens it under the joint-rate limits `limits` (rad/s). `None` when
/// Newton does not reach `tolerance`.
pub fn solve_loop(
    robot: &SpatialRobot,
    start: &[f64],
    target: &[f64],
    need: &UnitQuaternion<f64>,
    limits: &[f64],
    o: &LoopOptions,
) -> Option<SolvedLoop> {
    let n = start.len();
    let mut path = LoopPath {
        start: start.to_vec(),
        delta: start.iter().zip(target).map(|(a, b)| b - a).collect(),
        coeffs: vec![0.0; n * o.harmonics],
    };
    let residual = project(robot, &mut path, need, o);
    if residual.is_nan() || residual > o.tolerance {
        return None;
    }
    let mut duration = rate_optimal_duration(&path, limits);
    let mut step = 0.05;
    let jsteps = (o.quadrature_steps / 4).max(8);
    for _ in 0..o.time_iterations {
        // Descent direction in the tangent space of the constraint: −(I − J⁺J)∇T_p.
        let g = duration_gradient(&path, limits);
        let j = constraint_jacobian(robot, &path, jsteps, need);
        let Some(corr) = pinv_apply(&j, &(&j * &g)) else { break };
        let mut d = -(g - corr);
        let big = d.amax();
        if big.is_nan() || big <= 0.0 {
            break;
        }
        d /= big;
        let mut accepted = false;
        while step > 1e-4 {
            let mut trial = path.clone();
            for (a, v) in trial.coeffs.iter_mut().zip(d.iter()) {
                *a += step * v;
            }
            let r = project(robot, &mut trial, need, o);
            let t = rate_optimal_duration(&trial, limits);
            if r <= o.tolerance && t < duration * (1.0 - 1e-6) {
                path = trial;
                duration = t;
                accepted = true;
                step *= 1.5;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let residual = constraint(robot, &path, o.quadrature_steps, need).norm();
    Some(SolvedLoop { path, residual, duration })
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::UR5_SATELLITE;

    fn ur5() -> SpatialRobot {
        robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap()
    }

    #[test]
    fn magnus6_agrees_with_the_rkmk4_base_integration() {
        // The same joint path sampled densely and integrated by the library's RKMK4 base
        // motion (an independent integrator) at a fine step.
        let robot = ur5();
        let path = LoopPath {
            start: vec![0.1, -1.2, 1.5, -1.8, 0.3, 0.0],
            delta: vec![0.2, 0.1, -0.3, 0.4, -0.2, 0.5],
            coeffs: vec![0.3, -0.2, 0.4, 0.1, 0.5, -0.3, -0.1, 0.2, 0.1, -0.4, 0.2, 0.3],
        };
        let coarse = loop_rotation(&robot, &path, 100);
        let fine = loop_rotation(&robot, &path, 200);
        assert!(coarse.angle_to(&fine) < 1e-11, "{}", coarse.angle_to(&fine));
        let m = 4000;
        let (mut q, mut qp) = (vec![0.0; 6], vec![0.0; 6]);
        let mut times = Vec::new();
        let (mut qs, mut qds) = (Vec::new(), Vec::new());
        for k in 0..=m {
            let s = k as f64 / m as f64;
            path.eval(s, &mut q, &mut qp);
            times.push(s);
            qs.push(q.clone());
            qds.push(qp.clone());
        }
        let jp = crate::spatial::HermiteJointPath::new(times, qs, qds).unwrap();
        let bm = robot.integrate_base_motion(&UnitQuaternion::identity(), &jp, 1e-4).unwrap();
        let rk = bm.poses.last().unwrap().orientation;
        assert!(rk.angle_to(&fine) < 1e-7, "{}", rk.angle_to(&fine));
        assert!(fine.angle() > 1e-2, "the base turns: {}", fine.angle());
    }

    #[test]
    fn newton_reaches_a_nearby_attitude_and_the_duration_falls() {
        let robot = ur5();
        let start = vec![0.16, -1.27, 1.56, -1.79, 0.15, -0.01];
        let target = vec![0.2, -1.2, 1.5, -1.7, 0.2, 0.05];
        let need = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, -0.07, -0.2));
        let limits = vec![50f64.to_radians(); 6];
        let o = LoopOptions { time_iterations: 0, ..LoopOptions::default() };
        let a = solve_loop(&robot, &start, &target, &need, &limits, &o).unwrap();
        assert!(a.residual < 1e-12, "{}", a.residual);
        let got = loop_rotation(&robot, &a.path, 400);
        assert!(got.angle_to(&need) < 1e-11);
        let o = LoopOptions { time_iterations: 10, ..LoopOptions::default() };
        let b = solve_loop(&robot, &start, &target, &need, &limits, &o).unwrap();
        assert!(b.residual < 1e-12 && b.duration <= a.duration, "{} {}", b.duration, a.duration);
    }

    #[test]
    fn the_limited_law_is_the_trapezoid_on_a_line_and_keeps_its_bounds_on_a_loop() {
        let robot = ur5();
        let (w, a) = (50f64.to_radians(), 100f64.to_radians());
        let rates = vec![w; 6];
        let declared = crate::planner::Limits { joint_accel: Some(a), ..Default::default() };
        // A straight line: every joint in proportion, the largest move `l` sets the time, the
        // rest-to-rest trapezoid `l/w + w/a` (cruise reached) or triangle `2√(l/a)`.
        for l in [1.2f64, 0.2] {
            let line = LoopPath {
                start: vec![0.1; 6],
                delta: vec![l, -0.5 * l, 0.3 * l, 0.0, 0.1 * l, -0.9 * l],
                coeffs: Vec::new(),
            };
            let law = limited_time_law(&robot, &line, &rates, &declared, &[]).unwrap();
            let exact = if l >= w * w / a { l / w + w / a } else { 2.0 * (l / a).sqrt() };
            let got = law.duration();
            assert!(got >= exact * (1.0 - 1e-12) && got - exact <= 1e-3 * exact, "{got} {exact}");
        }
        // A loop with harmonics: sampled 20× finer than its grid, the rates from q(s(t)) by
        // central differences and the accelerations by second differences keep the limits
        // between the grid points, and the loop starts and ends at rest.
        let mut coeffs = vec![0.0; 18];
        for (k, v) in coeffs.iter_mut().enumerate() {
            *v = 0.08 * ((k * 7 % 11) as f64 - 5.0) / 5.0;
        }
        let path =
            LoopPath { start: vec![0.2; 6], delta: vec![0.3, -0.2, 0.1, 0.0, 0.05, 0.4], coeffs };
        let law = limited_time_law(&robot, &path, &rates, &declared, &[]).unwrap();
        let steps = 20 * LIMITED_LAW_GRID;
        let dt = law.duration() / steps as f64;
        let q_at = |t: f64| {
            let (mut q, mut qp) = (vec![0.0; 6], vec![0.0; 6]);
            path.eval(law.at(t).s, &mut q, &mut qp);
            q
        };
        let qs: Vec<Vec<f64>> = (0..=steps).map(|k| q_at(k as f64 * dt)).collect();
        let (mut top_rate, mut top_accel) = (0.0f64, 0.0f64);
        for k in 1..steps {
            for j in 0..6 {
                top_rate = top_rate.max((qs[k + 1][j] - qs[k - 1][j]).abs() / (2.0 * dt));
                let d2 = qs[k + 1][j] - 2.0 * qs[k][j] + qs[k - 1][j];
                top_accel = top_accel.max(d2.abs() / (dt * dt));
            }
        }
        assert!(top_rate <= w * (1.0 + 1e-6), "{} °/s", top_rate.to_degrees());
        assert!(top_accel <= a * (1.0 + 1e-6), "{} °/s²", top_accel.to_degrees());
        // Tight: within 1 % of a limit somewhere (time-optimal).
        assert!(top_accel >= 0.99 * a || top_rate >= 0.99 * w);
        assert_eq!((law.at(0.0).speed, law.at(law.duration()).speed), (0.0, 0.0));
    }
}
