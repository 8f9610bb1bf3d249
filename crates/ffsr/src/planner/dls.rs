//! The robust pseudo-inverse (damped least squares) of Sec. 5.2 ([`Method::Dls`](super::Method::Dls))
//! as the planner's policy; the damping law ([`crate::planner::damping_factors`]) and the 3×3
//! algebra it solves with live in the crate's numeric helpers.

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

pub use crate::numeric::damping_factors;
pub(crate) use crate::numeric::linalg3::{damped_solve, det3, solve3};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::linalg3::Rows3;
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
        // The shape's slope against central differences of the shape.
        use crate::numeric::{damping_shape, damping_shape_slope};
        for k in 1..20 {
            let kappa = k0 * k as f64 / 20.0;
            let h = 1e-7 * k0;
            let fd = (damping_shape(kappa + h, k0) - damping_shape(kappa - h, k0)) / (2.0 * h);
            let slope = damping_shape_slope(kappa, k0);
            assert!((fd - slope).abs() < 1e-6 * (1.0 + slope.abs()), "κ = {kappa}: {fd} {slope}");
        }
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
