//! Quadrature for the smooth line integrals of the base attitude: composite 8-point
//! Gauss–Legendre (the solver's constraint; eight points integrate polynomials of degree 15
//! exactly, error O(h¹⁶) on a subinterval of length h) and Chebyshev integrals (dense sampling).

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

/// Chebyshev interpolation points per [`ChebIntegral`].
pub(crate) const CHEB_NODES: usize = 12;

/// Chebyshev points `cos(π(k + ½)/N)` and the transform matrix `cos(πj(k + ½)/N)`,
/// computed once.
struct ChebTable {
    nodes: [f64; CHEB_NODES],
    cos: [[f64; CHEB_NODES]; CHEB_NODES],
}

fn cheb_table() -> &'static ChebTable {
    static TABLE: std::sync::OnceLock<ChebTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = CHEB_NODES as f64;
        let mut t = ChebTable { nodes: [0.0; CHEB_NODES], cos: [[0.0; CHEB_NODES]; CHEB_NODES] };
        for k in 0..CHEB_NODES {
            t.nodes[k] = (std::f64::consts::PI * (k as f64 + 0.5) / n).cos();
            for j in 0..CHEB_NODES {
                t.cos[j][k] = (std::f64::consts::PI * j as f64 * (k as f64 + 0.5) / n).cos();
            }
        }
        t
    })
}

/// `∫_a^s f` for `s ∈ [a, b]` from the Chebyshev interpolant of `f` at [`CHEB_NODES`] points
/// (Clenshaw–Curtis accuracy for smooth `f`: spectral in the number of points), evaluated by
/// the Clenshaw recurrence. Built with `CHEB_NODES` evaluations of `f`; each query is a few
/// dozen flops, so dense sampling of an integral costs almost nothing per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChebIntegral {
    a: f64,
    b: f64,
    /// Chebyshev coefficients of the antiderivative (vanishing at `a`).
    c: [f64; CHEB_NODES],
}

impl ChebIntegral {
    pub(crate) fn new(a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> ChebIntegral {
        const N: usize = CHEB_NODES;
        let (half, mid) = (0.5 * (b - a), 0.5 * (b + a));
        let table = cheb_table();
        let mut fx = [0.0; N];
        for (k, v) in fx.iter_mut().enumerate() {
            *v = f(table.nodes[k] * half + mid);
        }
        // Coefficients of f (convention f ≈ Σ c_j T_j − c_0/2).
        let mut cf = [0.0; N];
        for (j, c) in cf.iter_mut().enumerate() {
            let sum: f64 = (0..N).map(|k| fx[k] * table.cos[j][k]).sum();
            *c = 2.0 * sum / N as f64;
        }
        // Antiderivative: C_j = (b − a)/4 · (c_{j−1} − c_{j+1})/j, C_0 so that F(a) = 0.
        let con = 0.25 * (b - a);
        let mut c = [0.0; N];
        let (mut sum, mut fac) = (0.0, 1.0);
        for j in 1..N - 1 {
            c[j] = con * (cf[j - 1] - cf[j + 1]) / j as f64;
            sum += fac * c[j];
            fac = -fac;
        }
        c[N - 1] = con * cf[N - 2] / (N - 1) as f64;
        sum += fac * c[N - 1];
        c[0] = 2.0 * sum;
        ChebIntegral { a, b, c }
    }

    /// `∫_a^s f`.
    pub(crate) fn integral_to(&self, s: f64) -> f64 {
        let y = (2.0 * s - self.a - self.b) / (self.b - self.a);
        let y2 = 2.0 * y;
        let (mut d, mut dd) = (0.0, 0.0);
        for j in (1..CHEB_NODES).rev() {
            let sv = d;
            d = y2 * d - dd + self.c[j];
            dd = sv;
        }
        y * d - dd + 0.5 * self.c[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_integral_of_smooth_functions() {
        // Spectral accuracy: on a panel where cos(3s) turns by 0.6 rad, rounding level.
        let c = ChebIntegral::new(0.2, 0.4, |s| (3.0 * s).cos() + s * s);
        for s in [0.2f64, 0.25, 0.31, 0.4] {
            let exact = ((3.0 * s).sin() - (0.6f64).sin()) / 3.0 + (s * s * s - 0.008) / 3.0;
            assert!((c.integral_to(s) - exact).abs() < 1e-15, "{s}: {}", c.integral_to(s) - exact);
        }
    }

    #[test]
    fn composite_gauss_legendre_is_accurate_for_smooth() {
        let mut acc = 0.0;
        for_each_node(0.0, std::f64::consts::PI, 16, |s, w| acc += w * s.sin());
        assert!((acc - 2.0).abs() < 1e-15);
    }
}
