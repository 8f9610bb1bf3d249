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

/// `rad` in degrees as a person wrote it: rounded to 12 significant digits, so a value typed in
/// degrees and kept in radians reads back as typed (`60`, not `59.99999999999999`). For
/// echoing settings; computed results keep [`f64::to_degrees`].
pub fn degrees_as_written(rad: f64) -> f64 {
    let d = rad.to_degrees();
    if !d.is_finite() || d == 0.0 {
        return d;
    }
    format!("{d:.11e}").parse().unwrap_or(d)
}

#[cfg(test)]
mod as_written_tests {
    use super::degrees_as_written;

    #[test]
    fn degrees_read_back_as_typed() {
        for typed in [60.0, 20.0, 0.1, 0.07, 50.0, 1e-3, 123.456, -35.0, 1e6] {
            let rad = f64::to_radians(typed);
            assert_eq!(degrees_as_written(rad), typed, "{typed}");
        }
        assert_ne!(60f64.to_radians().to_degrees(), 60.0, "the round trip this repairs");
        assert_eq!(format!("{}", degrees_as_written(60f64.to_radians())), "60");
    }
}
