//! Derivatives of sampled signals on uneven times: the three-point rule and its stencil.

/// `d/dt` at `x` of the quadratic through `(t_a, t_b, t_c)`: Lagrange weights.
pub(crate) fn derivative_weights(t: [f64; 3], x: f64) -> [f64; 3] {
    let [a, b, c] = t;
    [
        ((x - b) + (x - c)) / ((a - b) * (a - c)),
        ((x - a) + (x - c)) / ((b - a) * (b - c)),
        ((x - a) + (x - b)) / ((c - a) * (c - b)),
    ]
}

/// The stencil for record `k` inside `lo..hi`: neighbours at least `gap` apart in time
/// (closer ones are the same instant to rounding). Central if possible, else one-sided; two
/// points give the chord. `None` with fewer than two distinct times.
pub(crate) fn stencil(t: &[f64], k: usize, lo: usize, hi: usize, gap: f64) -> Option<Vec<usize>> {
    let before = |from: usize, at: f64| (lo..from).rev().find(|&j| at - t[j] >= gap);
    let after = |from: usize, at: f64| (from + 1..hi).find(|&j| t[j] - at >= gap);
    match (before(k, t[k]), after(k, t[k])) {
        (Some(a), Some(b)) => Some(vec![a, k, b]),
        (None, Some(b)) => Some(match after(b, t[b]) {
            Some(c) => vec![k, b, c],
            None => vec![k, b],
        }),
        (Some(a), None) => Some(match before(a, t[a]) {
            Some(z) => vec![z, a, k],
            None => vec![a, k],
        }),
        (None, None) => None,
    }
}
