//! The robust pseudo-inverse (damped least squares) of Sec. 5.2 ([`Method::Dls`](super::Method::Dls))
//! and the small fixed-size linear algebra the planner's hot loop needs (no allocation).

use super::DlsOptions;
use super::engine::{Law, Policy};

/// The damped law; no stop rule of its own.
pub(super) fn policy(o: &DlsOptions) -> Policy {
    Policy {
        law: Law::Damped { threshold: o.threshold, max_damping: o.max_damping },
        state_rule: None,
        reconfigures: None,
        resolve: true,
        clocked: false,
    }
}

/// A 3×3 matrix as rows.
pub(crate) type Rows3 = [[f64; 3]; 3];

/// Solves `A x = b` for a 3×3 `A` by the adjugate (Cramer's rule); returns `(det A, x)`.
/// `x` is not finite when `det A = 0`; the caller checks.
#[inline(always)]
pub(crate) fn solve3(a: &Rows3, b: [f64; 3]) -> (f64, [f64; 3]) {
    let [[a00, a01, a02], [a10, a11, a12], [a20, a21, a22]] = *a;
    // Cofactors C_rc.
    let c00 = a11 * a22 - a12 * a21;
    let c01 = a12 * a20 - a10 * a22;
    let c02 = a10 * a21 - a11 * a20;
    let c10 = a02 * a21 - a01 * a22;
    let c11 = a00 * a22 - a02 * a20;
    let c12 = a01 * a20 - a00 * a21;
    let c20 = a01 * a12 - a02 * a11;
    let c21 = a02 * a10 - a00 * a12;
    let c22 = a00 * a11 - a01 * a10;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    // A⁻¹ = adj(A)/det, adj(A)_rc = C_cr.
    let x = [
        (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det,
        (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det,
        (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det,
    ];
    (det, x)
}

/// `det A` of a 3×3 `A`, expanded along the first row in the operation order of nalgebra's
/// `Matrix3::determinant` (so the planner's `κ` equals [`crate::model::Robot::kappa`] exactly).
#[inline(always)]
pub(crate) fn det3(a: &Rows3) -> f64 {
    let [[m11, m12, m13], [m21, m22, m23], [m31, m32, m33]] = *a;
    let minor_m12_m23 = m22 * m33 - m32 * m23;
    let minor_m11_m23 = m21 * m33 - m31 * m23;
    let minor_m11_m22 = m21 * m32 - m31 * m22;
    m11 * minor_m12_m23 - m12 * minor_m11_m23 + m13 * minor_m11_m22
}

/// The adaptive damping factors of Eq. 40:
/// `λ_i² = 0` for `κ ≥ κ0`, `λ_i² = (λ²_m,i / 2)(1 + cos(π κ/κ0))` for `κ < κ0`.
///
/// Smooth at `κ = κ0` (value and slope 0) and equal to `λ²_m,i` at `κ = 0`.
pub fn damping_factors(kappa: f64, threshold: f64, max_damping: [f64; 3]) -> [f64; 3] {
    if kappa >= threshold {
        return [0.0; 3];
    }
    let shape = 0.5 * (1.0 + (std::f64::consts::PI * kappa / threshold).cos());
    max_damping.map(|m| m * shape)
}

/// Damped least squares (Eq. 39): `θ̇ = J_gᵀ (J_g J_gᵀ + D)⁻¹ v`, `D = diag(λ²)`.
/// With `D = 0` this is `J_g⁻¹ v` (a square non-singular `J_g`), computed as such.
/// `A = J_g J_gᵀ + D` is symmetric, so six products and six cofactors suffice.
#[inline(always)]
pub(crate) fn damped_solve(j: &Rows3, v: [f64; 3], damping: [f64; 3]) -> [f64; 3] {
    if damping == [0.0; 3] {
        return solve3(j, v).1;
    }
    let dot = |p: &[f64; 3], q: &[f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let a00 = dot(&j[0], &j[0]) + damping[0];
    let a11 = dot(&j[1], &j[1]) + damping[1];
    let a22 = dot(&j[2], &j[2]) + damping[2];
    let a01 = dot(&j[0], &j[1]);
    let a02 = dot(&j[0], &j[2]);
    let a12 = dot(&j[1], &j[2]);
    // Symmetric cofactors (C_rc = C_cr).
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a12 * a02 - a01 * a22;
    let c02 = a01 * a12 - a11 * a02;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let c22 = a00 * a11 - a01 * a01;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    let w = [
        (c00 * v[0] + c01 * v[1] + c02 * v[2]) / det,
        (c01 * v[0] + c11 * v[1] + c12 * v[2]) / det,
        (c02 * v[0] + c12 * v[1] + c22 * v[2]) / det,
    ];
    // θ̇ = J_gᵀ w.
    [
        j[0][0] * w[0] + j[1][0] * w[1] + j[2][0] * w[2],
        j[0][1] * w[0] + j[1][1] * w[1] + j[2][1] * w[2],
        j[0][2] * w[0] + j[1][2] * w[1] + j[2][2] * w[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn damping_law_eq_40() {
        let m = [1e-4, 0.05, 0.08];
        let k0 = 0.05;
        assert_eq!(damping_factors(0.05, k0, m), [0.0; 3]);
        assert_eq!(damping_factors(0.3, k0, m), [0.0; 3]);
        let at0 = damping_factors(0.0, k0, m);
        for i in 0..3 {
            assert!((at0[i] - m[i]).abs() < 1e-18);
        }
        // Half way the half-cosine is exactly one half.
        let mid = damping_factors(0.025, k0, m);
        for i in 0..3 {
            assert!((mid[i] - m[i] / 2.0).abs() < 1e-15);
        }
        // Continuous at κ0 and monotonically decreasing in κ below it.
        let just_below = damping_factors(k0 * (1.0 - 1e-9), k0, m);
        assert!(just_below[2] < 1e-15);
        let mut last = f64::INFINITY;
        for k in 0..=100 {
            let v = damping_factors(k0 * k as f64 / 100.0, k0, m)[1];
            assert!(v <= last);
            last = v;
        }
        // One value against a hand computation: κ = 0.01, cos(π/5) = (1 + √5)/4.
        let v = damping_factors(0.01, k0, m)[2];
        let expected = 0.08 / 2.0 * (1.0 + (1.0 + 5f64.sqrt()) / 4.0);
        assert!((v - expected).abs() < 1e-15);
    }

    fn rows(a: &Matrix3<f64>) -> Rows3 {
        [0, 1, 2].map(|r| [a[(r, 0)], a[(r, 1)], a[(r, 2)]])
    }

    fn sample_matrix() -> Matrix3<f64> {
        Matrix3::new(0.03, 0.39, 0.78, 0.07, -1.03, -0.45, 0.22, 2.20, 3.31)
    }

    #[test]
    fn solve3_inverts() {
        let a = sample_matrix();
        let b = [0.3, -0.2, 0.9];
        let (det, x) = solve3(&rows(&a), b);
        assert!((det3(&rows(&a)) - a.determinant()).abs() < 1e-15);
        assert!((det - a.determinant()).abs() < 1e-15);
        let r = a * Vector3::from(x) - Vector3::from(b);
        assert!(r.norm() < 1e-12, "{r}");
    }

    #[test]
    fn damped_solution_is_the_regularised_least_squares_minimiser() {
        // Sec. 5.2: θ̇ minimises |θ̇|² + eᵀ D⁻¹ e with e = J θ̇ − v; its normal equations are
        // (I + Jᵀ D⁻¹ J) θ̇ = Jᵀ D⁻¹ v — a second derivation, independent of the push-through
        // form Jᵀ(JJᵀ + D)⁻¹ used by the planner.
        let j = sample_matrix();
        let v = [0.001, -0.05, 0.04];
        let d = [1e-4, 0.05, 0.08];
        let x = damped_solve(&rows(&j), v, d);
        let dinv = Matrix3::from_diagonal(&Vector3::new(1.0 / d[0], 1.0 / d[1], 1.0 / d[2]));
        let lhs = (Matrix3::identity() + j.transpose() * dinv * j) * Vector3::from(x);
        let rhs = j.transpose() * dinv * Vector3::from(v);
        assert!((lhs - rhs).norm() < 1e-12 * rhs.norm().max(1.0), "{lhs} vs {rhs}");
        // Zero damping is the plain inverse.
        let y = damped_solve(&rows(&j), v, [0.0; 3]);
        let r = j * Vector3::from(y) - Vector3::from(v);
        assert!(r.norm() < 1e-13);
    }
}
