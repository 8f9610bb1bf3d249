//! The path clock of a tracking segment: a geometric path sampled on a grid, traversed by the
//! time-optimal law `τ(t)` with `τ̇ ≤ 1` (never ahead of the desired path).
//!
//! The geometric path `y(τ)` is given by grid samples `τ_k` with values `y_k` and slopes
//! `y'_k` (the rates of the tracking law at clock 1). Between samples it is the cubic Hermite
//! interpolant `P` of the interval ([`crate::numeric::hermite::Cubic`], error
//! `h⁴/384 · max|y''''|`). On a clock `τ(t)` a coordinate moves at `ẏ = P'(τ) τ̇` with
//! acceleration `g = P' u + P'' x` (`x = τ̇²`, `u = τ̈`), a quadratic in `τ` with
//! `g'' = 5 P''' u` on one interval (`P''' = 6 c3` is constant): the acceleration limit holds
//! between grid points with the interior allowance `5h²/8 |P'''| |u|`
//! ([`crate::timelaw::Problem::second_order`]), and the rate limit with the exact maximum of
//! the quadratic `|P'|` ([`Cubic::max_slope`]).
//!
//! Used by the planar C¹ plan ([`crate::planner`], `smooth`) and the spatial one
//! ([`crate::spatial`], `clock`); each adds its own robot's limits (torques, base rate) to the
//! problem before solving it.

use super::{Problem, TimeLaw};
use crate::error::Error;
use crate::numeric::hermite::Cubic;

/// Grid samples of a geometric path: `τ_k`, and per coordinate `c` the value `y_c(τ_k)` and
/// the slope `y_c'(τ_k)`.
pub(crate) trait Samples {
    /// Number of samples (at least one).
    fn len(&self) -> usize;
    /// Number of coordinates.
    fn coords(&self) -> usize;
    /// `τ_k`.
    fn tau(&self, k: usize) -> f64;
    /// `y_c(τ_k)`.
    fn value(&self, k: usize, c: usize) -> f64;
    /// `y_c'(τ_k)`.
    fn slope(&self, k: usize, c: usize) -> f64;
}

/// The Hermite cubic of coordinate `c` on interval `i` (`[τ_i, τ_{i+1}]`, local `σ = τ − τ_i`).
pub(crate) fn cubic(path: &impl Samples, i: usize, c: usize) -> Cubic {
    let h = path.tau(i + 1) - path.tau(i);
    Cubic::new(h, path.value(i, c), path.value(i + 1, c), path.slope(i, c), path.slope(i + 1, c))
}

/// The limits of one coordinate of the path: its rate limit (`f64::INFINITY`: none) and,
/// when given, its acceleration limit. Units of the coordinate per s and per s².
#[derive(Debug, Clone, Copy)]
pub(crate) struct CoordLimit {
    /// The coordinate.
    pub(crate) coord: usize,
    /// `|ẏ_c| ≤ rate`.
    pub(crate) rate: f64,
    /// `|ÿ_c| ≤ accel`.
    pub(crate) accel: Option<f64>,
}

/// The path-clock problem of `path` (ceiling `x ≤ 1`) with the rate and acceleration limits
/// of `limits` on every interval (module docs). The caller adds further limits and solves.
pub(crate) fn clock_problem(path: &impl Samples, limits: &[CoordLimit]) -> Result<Problem, Error> {
    let n = path.len();
    let mut problem = Problem::new((0..n).map(|k| path.tau(k)).collect(), 1.0)?;
    for i in 0..n.saturating_sub(1) {
        let h = path.tau(i + 1) - path.tau(i);
        for l in limits {
            let p = cubic(path, i, l.coord);
            problem.first_order(i, p.max_slope(h), l.rate);
            if let Some(alpha) = l.accel {
                let jerk = 6.0 * p.c3;
                problem.second_order(
                    i,
                    [p.slope(0.0), p.curvature(0.0)],
                    [p.slope(h), p.curvature(h)],
                    [5.0 * h * h / 8.0 * jerk.abs(), 0.0],
                    alpha,
                );
            }
        }
    }
    Ok(problem)
}

/// One state of the clocked path at a sample time of the law.
pub(crate) struct Clocked<'a> {
    /// Time from the segment's start, s.
    pub(crate) t: f64,
    /// Path time `τ(t)`.
    pub(crate) tau: f64,
    /// `y(τ)`, every coordinate.
    pub(crate) y: &'a [f64],
    /// `y'(τ)`.
    pub(crate) slope: &'a [f64],
    /// The clock rate `τ̇`.
    pub(crate) speed: f64,
    /// The interval of `τ` and the offset `σ = τ − τ_i` in it.
    pub(crate) interval: (usize, f64),
    /// `Some(k)` when the state is the sample `k` itself (the segment's last state, and its
    /// first): its values and slopes are the sample's.
    pub(crate) knot: Option<usize>,
}

/// Visits the states of `path` on `law` at the times `0, step, 2·step, …` and at the law's
/// end ([`TimeLaw::sample_times`]), the first only with `include_first`. `path` has at least
/// two samples and `law` is its clock.
pub(crate) fn visit_clocked(
    path: &impl Samples,
    law: &TimeLaw,
    step: f64,
    include_first: bool,
    mut f: impl FnMut(Clocked<'_>),
) {
    let n = path.len();
    let dims = path.coords();
    let taus: Vec<f64> = (0..n).map(|k| path.tau(k)).collect();
    let (mut y, mut slope) = (vec![0.0; dims], vec![0.0; dims]);
    let times = law.sample_times(step);
    let last = times.len() - 1;
    for (j, &t) in times.iter().enumerate() {
        if j == 0 && !include_first {
            continue;
        }
        let at = law.at(t);
        let (interval, knot, tau) = if j == last {
            for c in 0..dims {
                (y[c], slope[c]) = (path.value(n - 1, c), path.slope(n - 1, c));
            }
            ((n - 2, taus[n - 1] - taus[n - 2]), Some(n - 1), taus[n - 1])
        } else {
            let i = (taus.partition_point(|&v| v <= at.s).max(1) - 1).min(n - 2);
            let sig = at.s - taus[i];
            for c in 0..dims {
                let p = cubic(path, i, c);
                (y[c], slope[c]) = (p.value(sig), p.slope(sig));
            }
            ((i, sig), (sig == 0.0).then_some(i), at.s)
        };
        f(Clocked { t, tau, y: &y, slope: &slope, speed: at.speed, interval, knot });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timelaw::Boundary;

    /// One coordinate `y = τ + a sin τ` sampled exactly on a grid of `n` intervals over `[0, l]`.
    struct Wave {
        n: usize,
        l: f64,
        a: f64,
    }

    impl Samples for Wave {
        fn len(&self) -> usize {
            self.n + 1
        }
        fn coords(&self) -> usize {
            1
        }
        fn tau(&self, k: usize) -> f64 {
            self.l * k as f64 / self.n as f64
        }
        fn value(&self, k: usize, _: usize) -> f64 {
            let t = self.tau(k);
            t + self.a * t.sin()
        }
        fn slope(&self, k: usize, _: usize) -> f64 {
            1.0 + self.a * self.tau(k).cos()
        }
    }

    #[test]
    fn a_straight_segment_is_the_clock_trapezoid_and_the_clocked_states_follow_the_path() {
        // y = τ: rest to rest under the ceiling τ̇ ≤ 1 and |ÿ| ≤ α is the trapezoid
        // l + 1/α (accelerating over 1/(2α) of path time at each end; switch points on knots).
        let (l, alpha) = (2.0, 4.0);
        let line = Wave { n: 400, l, a: 0.0 };
        let limit = CoordLimit { coord: 0, rate: 10.0, accel: Some(alpha) };
        let law = clock_problem(&line, &[limit]).unwrap().solve(Boundary::Rest, Boundary::Rest);
        let law = law.unwrap();
        assert!((law.duration() - (l + 1.0 / alpha)).abs() < 1e-12, "{}", law.duration());
        // A curved path: the states are the Hermite interpolant of the samples (within its
        // h⁴ error of the exact path), the rates within the limit and τ̇ ≤ 1; the last state
        // is the last sample.
        let wave = Wave { n: 200, l, a: 0.3 };
        let limit = CoordLimit { coord: 0, rate: 0.8, accel: Some(alpha) };
        let law = clock_problem(&wave, &[limit]).unwrap().solve(Boundary::Rest, Boundary::Rest);
        let law = law.unwrap();
        let (mut count, mut last) = (0, None);
        visit_clocked(&wave, &law, 1e-3, true, |at| {
            count += 1;
            assert!((at.y[0] - (at.tau + 0.3 * at.tau.sin())).abs() < 1e-10, "τ {}", at.tau);
            assert!((at.slope[0] - (1.0 + 0.3 * at.tau.cos())).abs() < 1e-6);
            assert!(at.speed <= 1.0 && (at.slope[0] * at.speed).abs() <= 0.8 * (1.0 + 1e-12));
            last = Some((at.tau, at.knot, at.speed));
        });
        assert_eq!(count, law.sample_times(1e-3).len());
        assert_eq!(last, Some((l, Some(200), 0.0)));
    }
}
