//! Gauss–Legendre quadrature (8 points), the workhorse for the smooth line integrals of the
//! base attitude. Eight points integrate polynomials of degree 15 exactly; on a subinterval
//! of length h the error of a smooth integrand is O(h¹⁶).

/// Nodes on [−1, 1] (positive half; the rule is symmetric).
const NODES: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const WEIGHTS: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// `∫_a^b f(s) ds` by one 8-point Gauss–Legendre rule.
pub(crate) fn gauss8(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut acc = 0.0;
    for (x, w) in NODES.iter().zip(WEIGHTS) {
        acc += w * (f(mid - half * x) + f(mid + half * x));
    }
    acc * half
}

/// `∫_a^b f(s) ds` by the 2-point Gauss–Legendre rule (exact to degree 3; error
/// `h⁵ f⁽⁴⁾/4320`), for the very short steps between time samples of a smooth integrand.
pub(crate) fn gauss2(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let x = half / 3f64.sqrt();
    (f(mid - x) + f(mid + x)) * half
}

/// `∫_a^b f(s) ds` by one 4-point Gauss–Legendre rule (exact to degree 7), for the short
/// steps between time samples.
pub(crate) fn gauss4(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    const X: [f64; 2] = [0.339_981_043_584_856_26, 0.861_136_311_594_052_6];
    const W: [f64; 2] = [0.652_145_154_862_546_1, 0.347_854_845_137_453_9];
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut acc = 0.0;
    for (x, w) in X.iter().zip(W) {
        acc += w * (f(mid - half * x) + f(mid + half * x));
    }
    acc * half
}

/// Calls `f(s, weight)` at the nodes of a composite 8-point rule with `intervals` equal
/// subintervals of [a, b]; the weighted sum of any integrand over these calls is its integral.
pub(crate) fn for_each_node(a: f64, b: f64, intervals: usize, mut f: impl FnMut(f64, f64)) {
    let h = (b - a) / intervals as f64;
    for k in 0..intervals {
        let lo = a + h * k as f64;
        let mid = lo + 0.5 * h;
        let half = 0.5 * h;
        for (x, w) in NODES.iter().zip(WEIGHTS) {
            f(mid - half * x, w * half);
            f(mid + half * x, w * half);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_degree_15_and_accurate_for_smooth() {
        // ∫_0^2 s^15 ds = 2^16/16.
        let v = gauss8(0.0, 2.0, |s| s.powi(15));
        assert!((v - 65536.0 / 16.0).abs() < 1e-9);
        let v = gauss2(0.0, 2.0, |s| s.powi(3) + s * s);
        assert!((v - (4.0 + 8.0 / 3.0)).abs() < 1e-14);
        let v = gauss4(0.0, 2.0, |s| s.powi(7));
        assert!((v - 256.0 / 8.0).abs() < 1e-12);
        let mut acc = 0.0;
        for_each_node(0.0, std::f64::consts::PI, 16, |s, w| acc += w * s.sin());
        assert!((acc - 2.0).abs() < 1e-15);
    }
}
