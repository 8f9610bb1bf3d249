//! Numeric helpers shared by the algorithms: golden-section search for a maximum, bisection
//! of a predicate's boundary, safeguarded (bracketed) Newton root finding, the 3×3 algebra
//! ([`linalg3`]), `√det` of a Gram matrix ([`sqrt_det_psd`]), the cubic Hermite interpolant
//! ([`hermite`]), the three-point derivative of sampled signals ([`sampled`]) and the damping
//! law of Eq. 40 ([`damping_factors`], its shape and slope). Each is written once here; the
//! callers choose tolerances and budgets.

pub(crate) mod hermite;
pub(crate) mod linalg3;
pub(crate) mod sampled;

/// The adaptive damping factors of Eq. 40:
/// `λ_i² = 0` for `κ ≥ κ0`, `λ_i² = (λ²_m,i / 2)(1 + cos(π κ/κ0))` for `κ < κ0`.
///
/// Smooth at `κ = κ0` (value and slope 0) and equal to `λ²_m,i` at `κ = 0`.
pub fn damping_factors(kappa: f64, threshold: f64, max_damping: [f64; 3]) -> [f64; 3] {
    if kappa >= threshold {
        return [0.0; 3];
    }
    let shape = damping_shape(kappa, threshold);
    max_damping.map(|m| m * shape)
}

/// The half-cosine shape of Eq. 40 below the threshold, `½(1 + cos(π κ/κ0))` (1 at `κ = 0`,
/// 0 with zero slope at `κ = κ0`); the caller applies it only for `κ < κ0`.
#[inline]
pub fn damping_shape(kappa: f64, threshold: f64) -> f64 {
    0.5 * (1.0 + (std::f64::consts::PI * kappa / threshold).cos())
}

/// `d/dκ` of [`damping_shape`], `−(π/2κ0) sin(π κ/κ0)` (for `κ < κ0`; 0 at both ends).
#[inline]
pub fn damping_shape_slope(kappa: f64, threshold: f64) -> f64 {
    -0.5 * std::f64::consts::PI / threshold * (std::f64::consts::PI * kappa / threshold).sin()
}

/// `√det G` of a symmetric positive semi-definite `m`×`m` matrix `G` (`m ≤ 6`, the leading
/// block of `g`) by Cholesky, `G = L Lᵀ`, `√det G = Π L_jj`. A pivot that rounding leaves
/// ≤ 0 means `G` is singular to working precision: 0.
pub(crate) fn sqrt_det_psd(g: &[[f64; 6]; 6], m: usize) -> f64 {
    let mut l = [[0.0; 6]; 6];
    let mut prod = 1.0;
    for j in 0..m {
        let d = g[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return 0.0;
        }
        let ljj = d.sqrt();
        prod *= ljj;
        for i in j + 1..m {
            l[i][j] = (g[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / ljj;
        }
    }
    prod
}

/// `(√5 − 1)/2`, the golden-section ratio: each step keeps this fraction of the bracket.
const GOLDEN: f64 = 0.618_033_988_749_894_9;

/// Golden-section search for a maximum of `f` on `[a, b]`, to a bracket of width `tol`.
///
/// Keeps the interior points `c = b − R(b − a)`, `d = a + R(b − a)` (`R = (√5 − 1)/2`) and
/// drops the part beyond the worse of them, so each step costs one evaluation and shrinks
/// the bracket by `R`; on a tie the left part is kept. Finds the maximum of a unimodal `f`;
/// on any other `f` some local maximum or an end. Returns `(x, f(x))` of the best point
/// evaluated, ends included (the first of equal values, ends before interior points).
/// At most 200 steps (a bracket shrunk by 1e-41): a guard for `tol` below the rounding.
pub(crate) fn golden_max(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    tol: f64,
) -> (f64, f64) {
    let (fa0, fb0) = (f(a), f(b));
    let mut best = if fa0 >= fb0 { (a, fa0) } else { (b, fb0) };
    let mut c = b - GOLDEN * (b - a);
    let mut d = a + GOLDEN * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if fc >= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - GOLDEN * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + GOLDEN * (b - a);
            fd = f(d);
        }
    }
    for (x, v) in [(c, fc), (d, fd)] {
        if v > best.1 {
            best = (x, v);
        }
    }
    best
}

/// The bracket left by [`bisect_boundary`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Boundary<T> {
    /// The last point where the test held (the starting `inside` if no midpoint passed).
    pub inside: f64,
    /// The last point where it did not.
    pub outside: f64,
    /// The test's value at `inside`, `None` if no midpoint passed.
    pub value: Option<T>,
}

/// Bisection of the boundary of a test: `test(inside)` holds (is `Some`), `test(outside)`
/// does not (the two in either order on the line; neither is evaluated). Halves the bracket,
/// keeping one end where the test holds and one where it does not, until it is at most `tol`
/// wide (or cannot shrink in floating point). The boundary is within `tol` of both ends.
pub(crate) fn bisect_boundary<T>(
    mut inside: f64,
    mut outside: f64,
    tol: f64,
    mut test: impl FnMut(f64) -> Option<T>,
) -> Boundary<T> {
    let mut value = None;
    while (outside - inside).abs() > tol {
        let m = 0.5 * (inside + outside);
        if m == inside || m == outside {
            break; // adjacent floats: the bracket cannot shrink below `tol`
        }
        match test(m) {
            Some(v) => {
                inside = m;
                value = Some(v);
            }
            None => outside = m,
        }
    }
    Boundary { inside, outside, value }
}

/// Stopping rules of [`newton_bracketed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NewtonStop {
    /// `|f(x)| ≤ value`: `x` is returned as the root (0: only an exact zero).
    pub value: f64,
    /// A Newton correction `|f/f'| ≤ step`: converged, the corrected point is returned (or
    /// `x` when the correction rounds out of the bracket).
    pub step: f64,
    /// A step (Newton or bisection) of at most this: the bracket has shrunk to the
    /// tolerance, the new point is returned.
    pub width: f64,
    /// Most evaluations of `f`; the last point is returned when they run out.
    pub max_iterations: usize,
}

/// Root of `f` in the bracket between `neg` (`f < 0` there) and `pos` (`f > 0`) by Newton's
/// method from `x0`, safeguarded by bisection: each evaluation shrinks the bracket to the
/// side of `x` that keeps the sign change, and a Newton step that would leave the open
/// bracket (or is not finite, as when `f' = 0`) is replaced by its midpoint. Converges when
/// `f` is monotone in the bracket; quadratically near a simple root. `slope` is `f'`,
/// evaluated only when `f(x)` does not stop the iteration. See [`NewtonStop`] for the rules.
pub(crate) fn newton_bracketed(
    mut f: impl FnMut(f64) -> f64,
    mut slope: impl FnMut(f64) -> f64,
    mut neg: f64,
    mut pos: f64,
    x0: f64,
    stop: NewtonStop,
) -> f64 {
    let mut x = x0;
    for _ in 0..stop.max_iterations {
        let fx = f(x);
        if fx.abs() <= stop.value {
            return x;
        }
        if fx < 0.0 {
            neg = x;
        } else {
            pos = x;
        }
        let (lo, hi) = (neg.min(pos), neg.max(pos));
        // A zero derivative gives an infinite correction: bisection then.
        let dx = fx / slope(x);
        let newton = x - dx;
        if dx.abs() <= stop.step {
            // (The corrected point may round onto x or, near a bracket end, past it.)
            return if newton >= lo && newton <= hi { newton } else { x };
        }
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        let moved = next - x;
        x = next;
        if moved.abs() <= stop.width {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn golden_section_finds_a_smooth_maximum_to_the_tolerance() {
        // f = −(x − 0.3)² + 2: maximum 2 at 0.3 (to 1e-7: closer, f is flat to rounding).
        for tol in [1e-3, 1e-5, 1e-7] {
            let calls = Cell::new(0);
            let f = |x: f64| {
                calls.set(calls.get() + 1);
                2.0 - (x - 0.3).powi(2)
            };
            let (x, v) = golden_max(f, -1.0, 2.0, tol);
            assert!((x - 0.3).abs() <= tol, "tol {tol}: {x}");
            assert_eq!(v, 2.0 - (x - 0.3).powi(2));
            // One evaluation per step: 4 + ⌈log(3/tol)/log(1/R)⌉ at most.
            let steps = ((3.0 / tol).ln() / (1.0 / GOLDEN).ln()).ceil() as usize;
            assert!(calls.get() <= 4 + steps, "tol {tol}: {} calls", calls.get());
        }
        // A kink (|x − 1| peak) and a reversed bracket.
        let (x, _) = golden_max(|x: f64| -(x - 1.0).abs(), 4.0, -2.0, 1e-10);
        assert!((x - 1.0).abs() <= 1e-10, "{x}");
    }

    #[test]
    fn golden_section_returns_an_end_when_it_is_best() {
        // Increasing on the bracket: the right end, exactly, with its value.
        assert_eq!(golden_max(|x: f64| x.exp(), 0.0, 1.0, 1e-8), (1.0, 1f64.exp()));
        assert_eq!(golden_max(|x: f64| -x, 0.0, 1.0, 1e-8), (0.0, 0.0));
        // A bracket already within the tolerance: ends and the two interior points only.
        let calls = Cell::new(0);
        let f = |x: f64| {
            calls.set(calls.get() + 1);
            x
        };
        golden_max(f, 0.0, 1e-3, 1e-2);
        assert_eq!(calls.get(), 4);
    }

    #[test]
    fn bisection_keeps_the_boundary_between_its_ends() {
        // The test holds for x < √2; from either side, in either order.
        let b = bisect_boundary(0.0, 3.0, 1e-9, |x: f64| (x * x < 2.0).then_some(x * 10.0));
        assert!(b.inside < 2f64.sqrt() && b.outside >= 2f64.sqrt());
        assert!(b.outside - b.inside <= 1e-9);
        assert_eq!(b.value, Some(b.inside * 10.0));
        let b = bisect_boundary(3.0, 0.0, 1e-9, |x: f64| (x * x >= 2.0).then_some(()));
        assert!(b.inside >= 2f64.sqrt() && b.outside < 2f64.sqrt());
        assert!(b.inside - b.outside <= 1e-9);
        // No midpoint passes: `inside` is kept and no value.
        let b = bisect_boundary(1.0, 2.0, 1e-6, |_| None::<()>);
        assert_eq!((b.inside, b.value), (1.0, None));
        assert!(b.outside - 1.0 <= 1e-6);
        // Already within the tolerance: nothing evaluated.
        let b = bisect_boundary(1.0, 1.5, 1.0, |_| -> Option<()> { panic!("evaluated") });
        assert_eq!((b.inside, b.outside), (1.0, 1.5));
        // A tolerance below the rounding ends at adjacent floats instead of looping.
        let b = bisect_boundary(0.0, 3.0, 0.0, |x: f64| (x * x < 2.0).then_some(()));
        assert_eq!(b.outside, b.inside.next_up());
    }

    const STOP: NewtonStop =
        NewtonStop { value: 0.0, step: 1e-12, width: 1e-12, max_iterations: 200 };

    #[test]
    fn newton_finds_roots_to_the_step_tolerance() {
        // cos on (0, 3): π/2, from either orientation of the bracket (cos decreasing).
        let f = |x: f64| x.cos();
        let df = |x: f64| -x.sin();
        let x = newton_bracketed(f, df, 3.0, 0.0, 1.5, STOP);
        assert!((x - std::f64::consts::FRAC_PI_2).abs() <= 1e-12, "{x}");
        // x³ − 2 on (0, 4), increasing; started far from the root.
        let x = newton_bracketed(|x| x * x * x - 2.0, |x| 3.0 * x * x, 0.0, 4.0, 3.9, STOP);
        assert!((x - 2f64.cbrt()).abs() <= 1e-12, "{x}");
        // A looser step tolerance stops earlier but the last correction was within it.
        let stop = NewtonStop { step: 1e-3, ..STOP };
        let x = newton_bracketed(|x| x * x * x - 2.0, |x| 3.0 * x * x, 0.0, 4.0, 3.9, stop);
        assert!((x - 2f64.cbrt()).abs() <= 1e-5, "{x}");
    }

    #[test]
    fn newton_stays_in_the_bracket_where_it_alone_would_diverge() {
        // atan: plain Newton from 3 diverges (|x| grows); the bracket keeps it.
        let evaluated = std::cell::RefCell::new(Vec::new());
        let f = |x: f64| {
            evaluated.borrow_mut().push(x);
            x.atan()
        };
        let x = newton_bracketed(f, |x| 1.0 / (1.0 + x * x), -2.0, 3.0, 3.0, STOP);
        assert!(x.abs() <= 1e-12, "{x}");
        assert!(evaluated.borrow().iter().all(|x| (-2.0..=3.0).contains(x)));
        // A zero slope everywhere: pure bisection, to the width tolerance.
        let stop = NewtonStop { width: 1e-9, ..STOP };
        let x = newton_bracketed(|x| x - 0.7, |_| 0.0, 0.0, 1.0, 0.5, stop);
        assert!((x - 0.7).abs() <= 2e-9, "{x}");
    }

    #[test]
    fn newton_honours_the_value_tolerance_and_the_budget() {
        // |f| ≤ value at the start: x0 itself, one evaluation, no slope.
        let stop = NewtonStop { value: 0.1, ..STOP };
        let x = newton_bracketed(|x| x - 1.0, |_| panic!("slope"), 0.0, 2.0, 1.05, stop);
        assert_eq!(x, 1.05);
        // One evaluation allowed: one Newton step from x0.
        let stop = NewtonStop { max_iterations: 1, ..STOP };
        let x = newton_bracketed(|x| x * x - 2.0, |x| 2.0 * x, 0.0, 2.0, 1.0, stop);
        assert_eq!(x, 1.5);
    }
}
