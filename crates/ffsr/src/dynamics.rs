//! Free-floating inverse dynamics with zero linear and angular momentum.
//!
//! # The reduced Lagrangian
//! With the system CoM fixed at the origin ([`Robot`]), body `k` moves with
//! `ṙ_k = Σ_j g_kj φ̇_j u_j^⊥`, so the kinetic energy of the whole chain is a quadratic form in
//! the absolute body rates `φ̇ = (φ̇_0, …, φ̇_n)`:
//!
//! `T = ½ φ̇ᵀ D φ̇`, `D_jl = I_j δ_jl + w_jl cos(φ_j − φ_l)` (kg m²),
//!
//! with the model's coupling `w_jl = Σ_k m_k g_kj g_kl`. Only angle differences appear, so `D`
//! depends on `θ` alone. With `φ̇ = 1 φ̇_0 + S θ̇` (`S_ji = 1` for `i ≤ j`: `φ_j = φ_0 + θ_1 + … +
//! θ_j`) the base-attitude row of `SᵀD…` is the momentum row of Eq. 10: `1ᵀD1 = I_ω`,
//! `SᵀD1 = I_θ` ([`Robot::momentum_row`]). `φ_0` is cyclic; with its conjugate momentum (the
//! angular momentum `L_z`) zero, Routh's reduction leaves a Lagrangian system in `θ` alone with
//!
//! `T* = ½ θ̇ᵀ H*(θ) θ̇`, `H* = SᵀDS − I_θ I_θᵀ / I_ω` (n×n, kg m², symmetric positive definite),
//!
//! the Schur complement of the base in the joint-space mass matrix (zero linear momentum was
//! already used to put the CoM at the origin). The joint torques are Lagrange's equations of `T*`:
//!
//! `τ = H* θ̈ + c*`, `c*_i = Σ_m θ̇_m (∂H*/∂θ_m θ̇)_i − ½ θ̇ᵀ (∂H*/∂θ_i) θ̇` (N·m),
//!
//! i.e. `c*_i = Σ_jk Γ_ijk θ̇_j θ̇_k` with the Christoffel symbols of the first kind of `H*`.
//!
//! # Exact derivatives
//! `∂(φ_j − φ_l)/∂θ_m = [m ≤ j] − [m ≤ l]`, so with `E_jl = −w_jl sin(φ_j − φ_l)`
//! (antisymmetric), `∂D_jl/∂θ_m = E_jl ([m ≤ j] − [m ≤ l])` and
//!
//! `∂H*/∂θ_m = SᵀD_mS − (I_θ,m I_θᵀ + I_θ I_θ,mᵀ)/I_ω + I_θ I_θᵀ I_ω,m / I_ω²`,
//!
//! `I_θ,m = SᵀD_m1`, `I_ω,m = 1ᵀD_m1`. Every `SᵀXS` is a two-dimensional suffix sum
//! (`(SᵀXS)_ik = Σ_{j≥i, l≥k} X_jl`), so `H*`, all `∂H*/∂θ_m` and `c*` cost `O(n³)`.
//!
//! Everything is independent of the base attitude `φ_0` (Property 1 of the paper for `I_ω`,
//! `I_θ`): a state's `φ_0` is accepted and ignored.

use crate::error::Error;
use crate::kinematics::{Frame, Pose, State};
use crate::model::{MAX_BODIES, MAX_LINKS, Robot};
use nalgebra::{DMatrix, DVector};

type Square = [[f64; MAX_BODIES]; MAX_BODIES];

/// `Q_jl = Σ_{j'≥j, l'≥l} X_j'l'` for `j, l ∈ 0..nb` (two-dimensional suffix sum).
fn suffix_sums(x: &Square, nb: usize) -> Square {
    let mut q = [[0.0; MAX_BODIES]; MAX_BODIES];
    for j in (0..nb).rev() {
        let mut row = 0.0;
        for l in (0..nb).rev() {
            row += x[j][l];
            q[j][l] = row + if j + 1 < nb { q[j + 1][l] } else { 0.0 };
        }
    }
    q
}

/// `τ += Ḣ*θ̇ − ∂T*/∂θ` contribution of one `∂H*/∂θ_m` (index `m`, 0-based):
/// `τ_i += θ̇_m (∂_m H* θ̇)_i` and `τ_m −= ½ θ̇ᵀ ∂_m H* θ̇`.
fn add_velocity_terms(n: usize, m: usize, dm: &Square, rates: &[f64], tau: &mut [f64]) {
    let mut quad = 0.0;
    for i in 0..n {
        let dv: f64 = (0..n).map(|k| dm[i][k] * rates[k]).sum();
        quad += rates[i] * dv;
        tau[i] += rates[m] * dv;
    }
    tau[m] -= 0.5 * quad;
}

/// The reduced inertia `H*(θ)` and its exact partial derivatives `∂H*/∂θ_m` at one joint
/// configuration. Build with [`Robot::reduced_dynamics`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedDynamics {
    /// `H*` (n×n), kg m².
    pub inertia: DMatrix<f64>,
    /// `∂H*/∂θ_m`, `m = 1..n` (element `m − 1`), each n×n, kg m²/rad.
    pub inertia_derivatives: Vec<DMatrix<f64>>,
}

impl ReducedDynamics {
    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.inertia.nrows()
    }

    /// The velocity terms `c*(θ, θ̇)`, N·m: `c*_i = Σ_m θ̇_m (∂_m H* θ̇)_i − ½ θ̇ᵀ ∂_i H* θ̇`
    /// (Coriolis and centrifugal torques of the reduced system; `θ̇` in rad/s).
    ///
    /// Panics unless `rates.len() == dof()` (the checked entry point is [`joint_torques`]).
    pub fn velocity_terms(&self, rates: &[f64]) -> DVector<f64> {
        let n = self.dof();
        assert_eq!(rates.len(), n, "{} joint rates for {n} joints", rates.len());
        let v = DVector::from_column_slice(rates);
        let mut c = DVector::zeros(n);
        for m in 0..n {
            let dv = &self.inertia_derivatives[m] * &v;
            c.axpy(rates[m], &dv, 1.0);
            c[m] -= 0.5 * v.dot(&dv);
        }
        c
    }

    /// `τ = H* θ̈ + c*(θ, θ̇)`, N·m (rates rad/s, accelerations rad/s²).
    ///
    /// Panics on wrong lengths (the checked entry point is [`joint_torques`]).
    pub fn torques(&self, rates: &[f64], accelerations: &[f64]) -> DVector<f64> {
        let n = self.dof();
        assert_eq!(accelerations.len(), n, "{} accelerations for {n} joints", accelerations.len());
        &self.inertia * DVector::from_column_slice(accelerations) + self.velocity_terms(rates)
    }

    /// Kinetic energy `T* = ½ θ̇ᵀ H* θ̇` of the whole chain under zero momentum, J.
    pub fn kinetic_energy(&self, rates: &[f64]) -> f64 {
        let v = DVector::from_column_slice(rates);
        0.5 * v.dot(&(&self.inertia * &v))
    }
}

impl Robot {
    /// `H*`, `∂H*/∂θ` at the joint angles `joints` (rad). See the module docs for the formulas.
    ///
    /// Panics unless `joints.len() == dof()` (like the other unchecked kinematics entry points).
    pub fn reduced_dynamics(&self, joints: &[f64]) -> ReducedDynamics {
        let n = self.dof();
        let mut inertia_derivatives = Vec::with_capacity(n);
        let h = self.reduced_terms(joints, |_, dm| {
            inertia_derivatives.push(DMatrix::from_fn(n, n, |r, c| dm[r][c]));
        });
        ReducedDynamics { inertia: DMatrix::from_fn(n, n, |r, c| h[r][c]), inertia_derivatives }
    }

    /// The reduced joint-space inertia `H*(θ)` (n×n, kg m², symmetric positive definite):
    /// `T = ½ θ̇ᵀ H* θ̇` is the kinetic energy of the whole robot when its linear and angular
    /// momentum are zero. Independent of `φ0`. Panics unless `joints.len() == dof()`.
    pub fn reduced_inertia(&self, joints: &[f64]) -> DMatrix<f64> {
        self.reduced_dynamics(joints).inertia
    }

    /// Returns `H*` (indices `0..n`) and hands each `∂H*/∂θ_m` to `visit(m − 1, ·)` in turn
    /// (one matrix at a time on the stack: the torques need no more).
    pub(crate) fn reduced_terms(
        &self,
        joints: &[f64],
        mut visit: impl FnMut(usize, &Square),
    ) -> Square {
        // φ0 does not enter D, so the frame is taken at φ0 = 0.
        let f = self.frame(0.0, joints);
        let n = f.n;
        let nb = n + 1;
        let (d, e) = self.absolute_inertia(&f);
        let q = suffix_sums(&d, nb);
        // Reuse the momentum row of Eq. 10 for I_θ and I_ω (they equal Q[i][0] and Q[0][0]).
        let (iw, it) = self.momentum_terms(&f);
        let mut h = [[0.0; MAX_BODIES]; MAX_BODIES];
        // Upper triangle, mirrored: H* is symmetric to the last bit.
        for i in 1..=n {
            for k in i..=n {
                h[i - 1][k - 1] = q[i][k] - it[i] * it[k] / iw;
                h[k - 1][i - 1] = h[i - 1][k - 1];
            }
        }
        let mut dh = [[0.0; MAX_BODIES]; MAX_BODIES];
        let mut dm = [[0.0; MAX_BODIES]; MAX_BODIES];
        for m in 1..=n {
            // ∂D_jl/∂θ_m = E_jl ([m ≤ j] − [m ≤ l]): nonzero only across the cut at m.
            for j in 0..nb {
                for l in 0..nb {
                    dm[j][l] = match (m <= j, m <= l) {
                        (true, false) => e[j][l],
                        (false, true) => -e[j][l],
                        _ => 0.0,
                    };
                }
            }
            let qm = suffix_sums(&dm, nb);
            let iw_m = qm[0][0];
            for i in 1..=n {
                for k in i..=n {
                    dh[i - 1][k - 1] = qm[i][k] - (qm[i][0] * it[k] + it[i] * qm[k][0]) / iw
                        + it[i] * it[k] * iw_m / (iw * iw);
                    dh[k - 1][i - 1] = dh[i - 1][k - 1];
                }
            }
            visit(m - 1, &dh);
        }
        h
    }

    /// `τ = H* θ̈ + c*(θ, θ̇)` on the stack (entries `0..n`).
    pub(crate) fn torques_at(
        &self,
        joints: &[f64],
        rates: &[f64],
        acc: &[f64],
    ) -> [f64; MAX_LINKS] {
        let n = self.dof();
        let mut tau = [0.0; MAX_LINKS];
        let h = self.reduced_terms(joints, |m, dm| add_velocity_terms(n, m, dm, rates, &mut tau));
        for i in 0..n {
            tau[i] += (0..n).map(|k| h[i][k] * acc[k]).sum::<f64>();
        }
        tau
    }

    /// `D_jl = I_j δ_jl + w_jl cos(φ_j − φ_l)` and `E_jl = −w_jl sin(φ_j − φ_l)` over the
    /// bodies `0..=n`.
    fn absolute_inertia(&self, f: &Frame) -> (Square, Square) {
        let nb = f.n + 1;
        let mut d = [[0.0; MAX_BODIES]; MAX_BODIES];
        let mut e = [[0.0; MAX_BODIES]; MAX_BODIES];
        for j in 0..nb {
            for l in 0..nb {
                let cos = f.c[j] * f.c[l] + f.s[j] * f.s[l];
                let sin = f.s[j] * f.c[l] - f.c[j] * f.s[l];
                d[j][l] = self.w[j][l] * cos;
                e[j][l] = -self.w[j][l] * sin;
            }
            d[j][j] += self.inertias[j];
        }
        (d, e)
    }
}

/// Joint torques `τ = H*(θ) θ̈ + c*(θ, θ̇)`, N·m, of the free-floating robot at `state`
/// (`φ0` ignored) moving with joint rates `rates` (rad/s) and accelerations `accelerations`
/// (rad/s²), with zero linear and angular momentum (the base moves as Eq. 10 dictates and
/// receives no external force or torque).
///
/// Errors name the input with the wrong length or a non-finite number.
pub fn joint_torques(
    robot: &Robot,
    state: &State,
    rates: &[f64],
    accelerations: &[f64],
) -> Result<Vec<f64>, Error> {
    robot.check_state(state)?;
    for (what, v) in [("joint rates", rates), ("joint accelerations", accelerations)] {
        if v.len() != robot.dof() {
            return Err(Error::DimensionMismatch {
                expected: robot.dof(),
                got: v.len(),
                what: what.into(),
            });
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::NotFinite { what: what.into() });
        }
    }
    let tau = robot.torques_at(&state.joints, rates, accelerations);
    Ok(tau[..robot.dof()].to_vec())
}

/// The end-effector motion wanted at one instant, as derivatives in global time `t`:
/// `X_d` (rad, m), `Ẋ_d` (rad/s, m/s), `Ẍ_d` (rad/s², m/s²), rows `(φ_e, x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredMotion {
    /// `X_d`: the desired pose (rad, m).
    pub pose: Pose,
    /// `Ẋ_d = (φ̇_e, ẋ, ẏ)`, rad/s and m/s.
    pub velocity: [f64; 3],
    /// `Ẍ_d = (φ̈_e, ẍ, ÿ)`, rad/s² and m/s².
    pub acceleration: [f64; 3],
}

/// Joint rates and their exact time derivative under the planner's tracking law
/// (three links), `(θ̇, θ̈)` in rad/s and rad/s².
///
/// Undamped (`damping = None`, or `κ ≥ κ0`): `θ̇ = J_g⁻¹ v`, `v = Ẋ_d + K (X_d − X_e)`, so
/// `θ̈ = J_g⁻¹ (v̇ − J̇_g θ̇)`, `v̇ = Ẍ_d + K (Ẋ_d − J_g θ̇)`, with `J̇_g` exact
/// ([`Robot::jacobian_rate`]).
///
/// Damped least squares (`damping = Some((κ0, λ²_m))`, Eqs. 39–40): `θ̇ = J_gᵀ w`,
/// `A w = v`, `A = J_g J_gᵀ + Λ(κ)`, so `θ̈ = J̇_gᵀ w + J_gᵀ A⁻¹ (v̇ − Ȧ w)`,
/// `Ȧ = J̇_g J_gᵀ + J_g J̇_gᵀ + Λ'(κ) κ̇`, `κ̇ = sgn(det J_g) tr(adj(J_g) J̇_g)`,
/// `Λ'_i = −(λ²_m,i π / 2κ0) sin(π κ/κ0)` for `κ < κ0`.
///
/// The pose `X_e` is the virtual manipulator's ([`Robot::vm_pose`]), as in the planner. Errors:
/// not three links, an invalid state, a singular `J_g` (undamped) or a non-finite result.
pub fn tracking_motion(
    robot: &Robot,
    state: &State,
    desired: &DesiredMotion,
    gain: f64,
    damping: Option<(f64, [f64; 3])>,
) -> Result<([f64; 3], [f64; 3]), Error> {
    use nalgebra::{Matrix3, Vector3};
    robot.require_three_links()?;
    robot.check_state(state)?;
    let j = robot.jacobian3(state)?;
    let pose = robot.vm_pose(state);
    let xd = desired.pose;
    let v = Vector3::from(desired.velocity)
        + gain * Vector3::new(xd.attitude - pose.attitude, xd.x - pose.x, xd.y - pose.y);
    let det = j.determinant();
    let kappa = det.abs();
    let lambda = match damping {
        Some((k0, max)) => crate::numeric::damping_factors(kappa, k0, max),
        None => [0.0; 3],
    };
    let singular = || Error::Singular {
        reason: format!("J_g is singular (κ = {kappa:e}); the tracking law has no rates here"),
    };
    let (rates, w, a_inv) = if lambda == [0.0; 3] {
        let inv = j.try_inverse().ok_or_else(singular)?;
        (inv * v, None, None)
    } else {
        let a = j * j.transpose() + Matrix3::from_diagonal(&Vector3::from(lambda));
        let a_inv = a.try_inverse().ok_or_else(singular)?;
        let w = a_inv * v;
        (j.transpose() * w, Some(w), Some(a_inv))
    };
    let rates_arr = [rates[0], rates[1], rates[2]];
    let jd = robot.jacobian_rate(state, &rates_arr).fixed_view::<3, 3>(0, 0).into_owned();
    let vd =
        Vector3::from(desired.acceleration) + gain * (Vector3::from(desired.velocity) - j * rates);
    let acc = match (w, a_inv) {
        (Some(w), Some(a_inv)) => {
            let (k0, max) = damping.expect("damped branch");
            // d det/dt = tr(adj(J) J̇) = det · tr(J⁻¹ J̇) without inverting a near-singular J.
            let rows = |m: &Matrix3<f64>| [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]);
            let adj = crate::numeric::linalg3::adjugate3(&rows(&j));
            let adj = Matrix3::from_fn(|r, c| adj[r][c]);
            let ddet = (adj * jd).trace();
            let dkappa = det.signum() * ddet;
            let shape_rate =
                if kappa < k0 { crate::numeric::damping_shape_slope(kappa, k0) } else { 0.0 };
            let dlambda = Vector3::from(max.map(|m| m * shape_rate * dkappa));
            let da = jd * j.transpose() + j * jd.transpose() + Matrix3::from_diagonal(&dlambda);
            jd.transpose() * w + j.transpose() * (a_inv * (vd - da * w))
        }
        _ => {
            let inv = j.try_inverse().ok_or_else(singular)?;
            inv * (vd - jd * rates)
        }
    };
    let acc = [acc[0], acc[1], acc[2]];
    if !(rates_arr.iter().chain(&acc).all(|x| x.is_finite())) {
        return Err(Error::NotFinite { what: "tracking joint rates or accelerations".into() });
    }
    Ok((rates_arr, acc))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffix_sums_match_direct_sums() {
        let mut x = [[0.0; MAX_BODIES]; MAX_BODIES];
        for j in 0..4 {
            for l in 0..4 {
                x[j][l] = (j * 7 + l * 3) as f64 - 5.0;
            }
        }
        let q = suffix_sums(&x, 4);
        for j in 0..4 {
            for l in 0..4 {
                let direct: f64 =
                    (j..4).flat_map(|a| (l..4).map(move |b| (a, b))).map(|(a, b)| x[a][b]).sum();
                assert_eq!(q[j][l], direct);
            }
        }
    }

    #[test]
    fn momentum_row_is_the_base_row_of_d() {
        // I_θ and I_ω reused from kinematics must be SᵀD1 and 1ᵀD1 of the same D.
        let r = Robot::paper();
        let q = [0.4, -1.3, 2.2];
        let f = r.frame(0.0, &q);
        let (d, _) = r.absolute_inertia(&f);
        let s = suffix_sums(&d, 4);
        let (iw, it) = r.momentum_terms(&f);
        assert!((s[0][0] - iw).abs() < 1e-12 * iw);
        for i in 1..=3 {
            assert!((s[i][0] - it[i]).abs() < 1e-12 * iw);
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let r = Robot::paper();
        let q = vec![0.3, -0.8, 1.9];
        let dynamics = r.reduced_dynamics(&q);
        let h = 1e-6;
        for m in 0..3 {
            let mut up = q.clone();
            let mut down = q.clone();
            up[m] += h;
            down[m] -= h;
            let fd = (r.reduced_inertia(&up) - r.reduced_inertia(&down)) / (2.0 * h);
            let err = (&fd - &dynamics.inertia_derivatives[m]).amax();
            assert!(err < 1e-6 * (1.0 + fd.amax()), "m = {m}: {err}");
        }
    }

    #[test]
    fn matrix_form_equals_stack_form() {
        // The public DMatrix form and the allocation-free form behind joint_torques.
        let r = Robot::paper();
        let s = State::new(0.2, vec![1.1, -0.4, 2.5]);
        let (v, a) = ([0.3, -0.9, 0.5], [1.5, 0.2, -0.7]);
        let m = r.reduced_dynamics(&s.joints).torques(&v, &a);
        let t = joint_torques(&r, &s, &v, &a).unwrap();
        for i in 0..3 {
            assert!((m[i] - t[i]).abs() < 1e-9 * (1.0 + t[i].abs()), "{m} vs {t:?}");
        }
    }

    #[test]
    fn checked_entry_point_names_the_input() {
        let r = Robot::paper();
        let s = State::new(0.0, vec![0.1, 0.2, 0.3]);
        let e = joint_torques(&r, &s, &[0.0; 2], &[0.0; 3]).unwrap_err();
        assert_eq!(e.to_string(), "joint rates: expected 3 values, got 2");
        let e = joint_torques(&r, &s, &[0.0; 3], &[0.0, f64::NAN, 0.0]).unwrap_err();
        assert_eq!(e.to_string(), "joint accelerations must be a finite number");
        let bad = State::new(0.0, vec![0.1, f64::INFINITY, 0.3]);
        assert!(joint_torques(&r, &bad, &[0.0; 3], &[0.0; 3]).is_err());
    }
}
