//! The robust pseudo-inverse (damped least squares) of Sec. 5.2 and the small fixed-size linear
//! algebra the planner's hot loop needs (no allocation).

use nalgebra::Matrix3;

/// Solves `A x = b` for a 3×3 `A` by the adjugate (Cramer's rule); returns `(det A, x)`.
/// `x` is not finite when `det A = 0`; the caller checks.
pub(crate) fn solve3(a: &Matrix3<f64>, b: [f64; 3]) -> (f64, [f64; 3]) {
    let m = |r: usize, c: usize| a[(r, c)];
    // Cofactors C_rc.
    let c00 = m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
    let c01 = m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2);
    let c02 = m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0);
    let c10 = m(0, 2) * m(2, 1) - m(0, 1) * m(2, 2);
    let c11 = m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0);
    let c12 = m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1);
    let c20 = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
    let c21 = m(0, 2) * m(1, 0) - m(0, 0) * m(1, 2);
    let c22 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    let det = m(0, 0) * c00 + m(0, 1) * c01 + m(0, 2) * c02;
    // A⁻¹ = adj(A)/det, adj(A)_rc = C_cr.
    let x = [
        (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det,
        (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det,
        (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det,
    ];
    (det, x)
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
pub(crate) fn damped_solve(j: &Matrix3<f64>, v: [f64; 3], damping: [f64; 3]) -> [f64; 3] {
    if damping == [0.0; 3] {
        return solve3(j, v).1;
    }
    let mut a = j * j.transpose();
    for i in 0..3 {
        a[(i, i)] += damping[i];
    }
    let (_, w) = solve3(&a, v);
    let t = j.transpose();
    [
        t[(0, 0)] * w[0] + t[(0, 1)] * w[1] + t[(0, 2)] * w[2],
        t[(1, 0)] * w[0] + t[(1, 1)] * w[1] + t[(1, 2)] * w[2],
        t[(2, 0)] * w[0] + t[(2, 1)] * w[1] + t[(2, 2)] * w[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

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

    fn sample_matrix() -> Matrix3<f64> {
        Matrix3::new(0.03, 0.39, 0.78, 0.07, -1.03, -0.45, 0.22, 2.20, 3.31)
    }

    #[test]
    fn solve3_inverts() {
        let a = sample_matrix();
        let b = [0.3, -0.2, 0.9];
        let (det, x) = solve3(&a, b);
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
        let x = damped_solve(&j, v, d);
        let dinv = Matrix3::from_diagonal(&Vector3::new(1.0 / d[0], 1.0 / d[1], 1.0 / d[2]));
        let lhs = (Matrix3::identity() + j.transpose() * dinv * j) * Vector3::from(x);
        let rhs = j.transpose() * dinv * Vector3::from(v);
        assert!((lhs - rhs).norm() < 1e-12 * rhs.norm().max(1.0), "{lhs} vs {rhs}");
        // Zero damping is the plain inverse.
        let y = damped_solve(&j, v, [0.0; 3]);
        let r = j * Vector3::from(y) - Vector3::from(v);
        assert!(r.norm() < 1e-13);
    }
}
