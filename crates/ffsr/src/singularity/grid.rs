//! The periodic grid over `[−π, π)` the singular-surface sweep and tracer share, and its angle
//! wrap.

use crate::angle::wrap_pi;
use std::f64::consts::PI;

/// Angle into `[−π, π)`, the sweep's range ([`crate::angle::wrap_pi`] gives `(−π, π]`); exact
/// for angles already in range, so mirrored grid columns stay bit-exact.
pub(super) fn wrap(a: f64) -> f64 {
    if (-PI..PI).contains(&a) { a } else { -wrap_pi(-a) }
}

/// Number of grid points of a periodic grid over `[−π, π)` with spacing at most `step`.
pub(super) fn grid_count(step: f64) -> usize {
    // The tolerance keeps 2π / (2° in rad) at 180, not 181.
    ((2.0 * PI / step) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// Point `k` of the periodic `n`-point grid: `π · ((2k − n)/n)`. This form is exactly
/// symmetric (`−x_k = x_{n−k}`), contains `−π` exactly, and `0` when `n` is even.
pub(super) fn grid_point(k: usize, n: usize) -> f64 {
    PI * ((2.0 * k as f64 - n as f64) / n as f64)
}
