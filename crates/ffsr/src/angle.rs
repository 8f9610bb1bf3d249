//! Angle bookkeeping: wrapping to one turn and unwrapping towards a reference.

use std::f64::consts::{PI, TAU};

/// `a` wrapped to `(−π, π]`, rad.
pub fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU); // [0, 2π)
    if w > PI { w - TAU } else { w }
}

/// The angle equivalent to `a` (mod 2π) nearest to `reference`: in `(reference − π, reference + π]`.
pub fn unwrap_near(a: f64, reference: f64) -> f64 {
    reference + wrap_pi(a - reference)
}

/// Signed distance from `b` to `a` on the circle, in `(−π, π]`, rad.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_pi(a - b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_range_and_equivalence() {
        for k in -2000..2000 {
            let a = k as f64 * 0.0137 - 3.0;
            let w = wrap_pi(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-9, "{a} -> {w}");
        }
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert_eq!(wrap_pi(0.0), 0.0);
    }

    #[test]
    fn unwrap_is_near_reference() {
        let u = unwrap_near(-3.0, 3.0); // −3 ≡ 2π − 3 ≈ 3.283
        assert!((u - (TAU - 3.0)).abs() < 1e-15);
        assert!((unwrap_near(0.1, 20.0) - (0.1 + 3.0 * TAU)).abs() < 1e-12);
        assert!((angle_diff(0.1, -0.1) - 0.2).abs() < 1e-15);
        assert!((angle_diff(3.1, -3.1) - (6.2 - TAU)).abs() < 1e-15);
    }
}
