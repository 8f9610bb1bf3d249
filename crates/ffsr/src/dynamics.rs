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
use crate::kinematics::{Frame, State};
use crate::model::{MAX_BODIES, Robot};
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

/// The reduced inertia `H*(θ)`, its exact partial derivatives `∂H*/∂θ_m` and the velocity
/// terms at one joint configuration. Build with [`Robot::reduced_dynamics`].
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
            let dm = &self.inertia_derivatives[m];
            // Ḣ* θ̇ = Σ_m θ̇_m ∂_m H* θ̇ …
            c.axpy(rates[m], &(dm * &v), 1.0);
            // … minus ∂T*/∂θ_m = ½ θ̇ᵀ ∂_m H* θ̇.
            c[m] -= 0.5 * v.dot(&(dm * &v));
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
        // φ0 does not enter D, so the frame is taken at φ0 = 0.
        let f = self.frame(0.0, joints);
        let n = f.n;
        let nb = n + 1;
        let (d, e) = self.absolute_inertia(&f);
        let q = suffix_sums(&d, nb);
        // Reuse the momentum row of Eq. 10 for I_θ and I_ω (they equal Q[i][0] and Q[0][0]).
        let (iw, it) = self.momentum_terms(&f);
        let inertia = DMatrix::from_fn(n, n, |r, c| {
            let (i, k) = (r + 1, c + 1);
            q[i][k] - it[i] * it[k] / iw
        });
        let mut inertia_derivatives = Vec::with_capacity(n);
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
            inertia_derivatives.push(DMatrix::from_fn(n, n, |r, c| {
                let (i, k) = (r + 1, c + 1);
                qm[i][k] - (qm[i][0] * it[k] + it[i] * qm[k][0]) / iw
                    + it[i] * it[k] * iw_m / (iw * iw)
            }));
        }
        ReducedDynamics { inertia, inertia_derivatives }
    }

    /// The reduced joint-space inertia `H*(θ)` (n×n, kg m², symmetric positive definite):
    /// `T = ½ θ̇ᵀ H* θ̇` is the kinetic energy of the whole robot when its linear and angular
    /// momentum are zero. Independent of `φ0`. Panics unless `joints.len() == dof()`.
    pub fn reduced_inertia(&self, joints: &[f64]) -> DMatrix<f64> {
        self.reduced_dynamics(joints).inertia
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
    let dynamics = robot.reduced_dynamics(&state.joints);
    Ok(dynamics.torques(rates, accelerations).iter().copied().collect())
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
