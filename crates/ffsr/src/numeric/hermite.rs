//! The cubic Hermite interpolant of one coordinate on an interval, from its end values and
//! slopes.

/// The cubic Hermite interpolant of one coordinate on `[τ_i, τ_i + h]`:
/// `P(σ) = y0 + d0 σ + c2 σ² + c3 σ³` with `P(0) = y0`, `P(h) = y1`, `P'(0) = d0`, `P'(h) = d1`.
#[derive(Clone, Copy)]
pub(crate) struct Cubic {
    pub(crate) y0: f64,
    pub(crate) d0: f64,
    pub(crate) c2: f64,
    pub(crate) c3: f64,
}

impl Cubic {
    pub(crate) fn new(h: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> Cubic {
        let m = (y1 - y0) / h;
        Cubic { y0, d0, c2: (3.0 * m - 2.0 * d0 - d1) / h, c3: (d0 + d1 - 2.0 * m) / (h * h) }
    }
    pub(crate) fn value(&self, s: f64) -> f64 {
        self.y0 + s * (self.d0 + s * (self.c2 + s * self.c3))
    }
    pub(crate) fn slope(&self, s: f64) -> f64 {
        self.d0 + s * (2.0 * self.c2 + 3.0 * s * self.c3)
    }
    pub(crate) fn curvature(&self, s: f64) -> f64 {
        2.0 * self.c2 + 6.0 * self.c3 * s
    }
    /// `max |P'|` on `[0, h]` (`P'` is a quadratic: its ends and its vertex).
    pub(crate) fn max_slope(&self, h: f64) -> f64 {
        let mut m = self.slope(0.0).abs().max(self.slope(h).abs());
        if self.c3 != 0.0 {
            let at = -self.c2 / (3.0 * self.c3);
            if at > 0.0 && at < h {
                m = m.max(self.slope(at).abs());
            }
        }
        m
    }
}

/// `(P(uh), P'(uh))` of the cubic Hermite interpolant on `[0, h]` with end values `y0, y1`
/// and end slopes `m0, m1`, at the fraction `u ∈ [0, 1]` of the interval ([`Cubic`]).
#[inline]
pub(crate) fn cubic_hermite(y0: f64, y1: f64, m0: f64, m1: f64, h: f64, u: f64) -> (f64, f64) {
    let c = Cubic::new(h, y0, y1, m0, m1);
    let s = u * h;
    (c.value(s), c.slope(s))
}

#[cfg(test)]
mod tests {
    use super::Cubic;

    #[test]
    fn hermite_cubic_matches_its_data_and_its_slope_bound_is_the_maximum() {
        let h = 1e-3;
        let (y0, y1, d0, d1) = (0.3, 0.3 + 1.2e-3, 0.5, 1.4);
        let c = Cubic::new(h, y0, y1, d0, d1);
        assert!((c.value(0.0) - y0).abs() < 1e-16);
        assert!((c.value(h) - y1).abs() < 1e-15);
        assert!((c.slope(0.0) - d0).abs() < 1e-12 && (c.slope(h) - d1).abs() < 1e-12);
        // Slope and curvature are the derivatives of the value (central differences).
        let e = 1e-7;
        for k in 1..10 {
            let s = h * k as f64 / 10.0;
            assert!(((c.value(s + e) - c.value(s - e)) / (2.0 * e) - c.slope(s)).abs() < 1e-6);
            let fd = (c.slope(s + e) - c.slope(s - e)) / (2.0 * e);
            assert!((fd - c.curvature(s)).abs() < 1e-3 * (1.0 + fd.abs()));
        }
        // max |P'| over a dense sample, with an interior maximum (slopes 0.5 → 1.4 under a
        // chord slope of 1.2: P' peaks at 1.46 at 0.8 h).
        let dense = (0..=10_000).map(|k| c.slope(h * k as f64 / 1e4).abs()).fold(0.0, f64::max);
        assert!(c.max_slope(h) >= dense && c.max_slope(h) <= dense * (1.0 + 1e-8));
        assert!(c.max_slope(h) > 1.4 + 1e-3);
        // `cubic_hermite` against the Hermite basis functions h00, h10, h01, h11.
        for k in 0..=8 {
            let u = k as f64 / 8.0;
            let (u2, u3) = (u * u, u * u * u);
            let basis = (2.0 * u3 - 3.0 * u2 + 1.0) * y0
                + (u3 - 2.0 * u2 + u) * h * d0
                + (-2.0 * u3 + 3.0 * u2) * y1
                + (u3 - u2) * h * d1;
            let dbasis = (6.0 * u2 - 6.0 * u) * (y0 - y1) / h
                + (3.0 * u2 - 4.0 * u + 1.0) * d0
                + (3.0 * u2 - 2.0 * u) * d1;
            let (v, s) = super::cubic_hermite(y0, y1, d0, d1, h, u);
            assert!((v - basis).abs() < 1e-15 && (s - dbasis).abs() < 1e-12, "u = {u}");
        }
    }
}
