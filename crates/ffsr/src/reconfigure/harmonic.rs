//! The sine-basis joint path of a reconfiguration (module docs of [`crate::reconfigure`]):
//! `θ(s) = θˢ + Δ s + Σ_{k=1..K} a_k sin(kπs)` with `Δ = θ* − θˢ`, its first and second
//! derivatives in `s`, the basis' energy weights and derivative bounds. The coefficients are
//! stored harmonic-major: `a[(k − 1)·n + i]` is `a_k` of joint `i`.

use super::Reconfiguration;
use crate::nonholonomic::JointPath;
use std::f64::consts::PI;

/// `sin(kπs)` and `cos(kπs)` for `k = 1..=K` from one `sin_cos` by the angle-addition
/// recurrence (K is small, so the rounding growth is negligible).
pub(super) fn harmonics_at(s: f64, harmonics: usize, sin: &mut [f64], cos: &mut [f64]) {
    let (s1, c1) = (PI * s).sin_cos();
    let (mut sk, mut ck) = (s1, c1);
    for k in 0..harmonics {
        sin[k] = sk;
        cos[k] = ck;
        (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
    }
}

/// Most harmonics evaluated on the stack (more fall back to the direct formula).
const MAX_HARMONICS: usize = 16;

pub(super) fn path_joints(
    start: &[f64],
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    s: f64,
    out: &mut [f64],
) {
    let n = start.len();
    for i in 0..n {
        out[i] = start[i] + delta[i] * s;
    }
    let (mut sin, mut cos) = ([0.0; MAX_HARMONICS], [0.0; MAX_HARMONICS]);
    let stacked = harmonics.min(MAX_HARMONICS);
    harmonics_at(s, stacked, &mut sin, &mut cos);
    for k in 1..=harmonics {
        let sk = if k <= stacked { sin[k - 1] } else { (k as f64 * PI * s).sin() };
        for i in 0..n {
            out[i] += a[(k - 1) * n + i] * sk;
        }
    }
}

/// `θ(s)` and `θ'(s)` together (one harmonic evaluation for both).
pub(super) fn path_joints_rates(
    start: &[f64],
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    s: f64,
    q: &mut [f64],
    d: &mut [f64],
) {
    if harmonics > MAX_HARMONICS {
        path_joints(start, delta, a, harmonics, s, q);
        path_rates(delta, a, harmonics, s, d);
        return;
    }
    let n = start.len();
    for i in 0..n {
        q[i] = start[i] + delta[i] * s;
        d[i] = delta[i];
    }
    let (mut sin, mut cos) = ([0.0; MAX_HARMONICS], [0.0; MAX_HARMONICS]);
    harmonics_at(s, harmonics, &mut sin, &mut cos);
    for k in 1..=harmonics {
        let w = k as f64 * PI;
        for i in 0..n {
            let c = a[(k - 1) * n + i];
            q[i] += c * sin[k - 1];
            d[i] += c * w * cos[k - 1];
        }
    }
}

pub(super) fn path_rates(delta: &[f64], a: &[f64], harmonics: usize, s: f64, out: &mut [f64]) {
    let n = delta.len();
    out[..n].copy_from_slice(delta);
    let (mut sin, mut cos) = ([0.0; MAX_HARMONICS], [0.0; MAX_HARMONICS]);
    let stacked = harmonics.min(MAX_HARMONICS);
    harmonics_at(s, stacked, &mut sin, &mut cos);
    for k in 1..=harmonics {
        let w = k as f64 * PI;
        let ck = w * if k <= stacked { cos[k - 1] } else { (w * s).cos() };
        for i in 0..n {
            out[i] += a[(k - 1) * n + i] * ck;
        }
    }
}

/// `θ''(s) = −Σ_k (kπ)² a_k sin(kπs)` (the linear part has no curvature).
fn path_curvature(delta: &[f64], a: &[f64], harmonics: usize, s: f64, out: &mut [f64]) {
    let n = delta.len();
    out[..n].fill(0.0);
    for k in 1..=harmonics {
        let w = k as f64 * PI;
        let sk = (w * s).sin();
        for i in 0..n {
            out[i] -= a[(k - 1) * n + i] * w * w * sk;
        }
    }
}

/// Energy weights `w_k = (kπ)²/2` per coefficient (`E = |Δ|² + Σ w_k a_k²`).
pub(super) fn energy_weights(harmonics: usize, n: usize) -> Vec<f64> {
    (0..harmonics * n).map(|idx| ((idx / n + 1) as f64 * PI).powi(2) / 2.0).collect()
}

impl JointPath for Reconfiguration {
    fn joints(&self, s: f64, out: &mut [f64]) {
        path_joints(&self.start.joints, &self.delta, &self.coeffs, self.harmonics, s, out);
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        path_rates(&self.delta, &self.coeffs, self.harmonics, s, out);
    }
}

impl Reconfiguration {
    /// `θ(s)` and `θ'(s)` of this path together ([`path_joints_rates`]).
    pub(super) fn joints_rates(&self, s: f64, q: &mut [f64], d: &mut [f64]) {
        path_joints_rates(&self.start.joints, &self.delta, &self.coeffs, self.harmonics, s, q, d);
    }

    /// `θ''(s)` of this path ([`path_curvature`]).
    pub(super) fn curvature(&self, s: f64, out: &mut [f64]) {
        path_curvature(&self.delta, &self.coeffs, self.harmonics, s, out);
    }

    /// `Σ_k (kπ)^p |a_kj|` per joint, a bound on `|θ_j^(p)(s)|` for `p ≥ 2` (the linear part
    /// has no derivative beyond the first).
    pub(super) fn derivative_bound(&self, p: i32) -> Vec<f64> {
        let n = self.n();
        (0..n)
            .map(|j| {
                (1..=self.harmonics)
                    .map(|k| (k as f64 * PI).powi(p) * self.coeffs[(k - 1) * n + j].abs())
                    .sum()
            })
            .collect()
    }
}
