//! Time-optimal time laws along a geometric path (phase-plane parameterization, TOPP-RA).
//!
//! A geometric path `q(s)`, `s ∈ [s_0, s_N]`, is given on a grid `s_0 < s_1 < … < s_N`. A time
//! law `s(t)` with path speed `ṡ ≥ 0` turns it into a motion with
//!
//! `q̇ = q'(s) ṡ`,  `q̈ = q'(s) s̈ + q''(s) ṡ²`,
//!
//! so with the state `x = ṡ²` and the control `u = s̈` (`dx/ds = 2u`) every velocity limit is a
//! bound on `x` and every acceleration-level limit is linear in `(u, x)`:
//! - joint rate: `|q_j'| √x ≤ ω` ⇔ `x ≤ ω²/q_j'²`;
//! - base rate: `|φ0'| √x ≤ Ω` (the base rate of a zero-momentum motion is linear in the joint
//!   rates: `φ̇0 = φ0'(s) ṡ`);
//! - ceiling: `x ≤ x_max` (`1` for a path clock: never faster than the desired path);
//! - joint acceleration: `|q_j' u + q_j'' x| ≤ α`;
//! - joint torque: `|A_j u + B_j x| ≤ τ_j` with `A = H*(q) q'` and `B = H*(q) q'' + c*(q, q')`
//!   (`τ = H* q̈ + c*(q, q̇)` and the velocity terms `c*` are quadratic in the rates, so
//!   `c*(q, q' ṡ) = c*(q, q') x`; [`crate::dynamics`]).
//!
//! # Discretization
//! `u_i` is constant on `[s_i, s_{i+1}]`, so `x_{i+1} = x_i + 2 u_i Δ_i` (`Δ_i = s_{i+1} − s_i`)
//! exactly, and inside the interval `s(t) = s_i + √x_i t + ½ u_i t²`; the interval lasts
//! `Δt_i = 2 Δ_i / (√x_i + √x_{i+1})`. The motion between grid points is therefore known in
//! closed form and a limit can be kept *between* them, not only at them: every second-order
//! constraint `g(s) = p(s) u + r(s) x(s)` of an interval is imposed at both of its ends, with
//! `(u_i, x_i, x_{i+1})` (first-order interpolation of the constraints), plus an interior
//! allowance `E ≥ Δ²/8 · max |g''|` supplied by the caller (`|g| ≤ max(|g(s_i)|, |g(s_{i+1})|)
//! + Δ²/8 max|g''|` on the interval, the error bound of linear interpolation). A first-order
//! bound uses the largest `|q_j'|` over the interval. Where the caller cannot bound `g''` it may
//! impose the constraint at interior points as well ([`Problem::second_order_at`]).
//!
//! # Algorithm (Pham & Pham, "A new approach to time-optimal path parameterization based on
//! reachability analysis", IEEE T-RO 2018)
//! In the variables `(x, y) = (x_i, x_{i+1})` (so `u_i = (y − x)/(2Δ_i)`) every constraint of
//! interval `i` is a half-plane `α x + β y ≤ c`. The backward pass computes the *controllable
//! sets* `K_i = [lo_i, hi_i]` (the speeds at `s_i` from which the end set `K_N` can still be
//! reached): the projection onto `x` of the interval's polygon with `y ∈ K_{i+1}`, done
//! exactly by Fourier–Motzkin elimination of `y` (every pair of an upper and a lower bound on
//! `y` gives a bound on `x`). The forward pass starts at `x_0` and takes the largest admissible
//! `y ∈ K_{i+1}` at every step; that greedy choice is time-optimal for the discretized problem
//! (ibid., Theorem 2). Both passes cost `O(N m²)` for `m` constraints per interval.

use crate::error::Error;
use std::cmp::Ordering;

pub(crate) mod segment;

/// Relative margin on the torque and base-rate limits ([`Problem::second_order_at`] samples
/// them at points; between the points they vary smoothly). 1e-3 also covers the
/// second-order finite differences by which [`crate::planner::plan_dynamics`] recovers
/// accelerations from sampled rates (their error is below 1e-4 of the peak acceleration).
pub const POINTWISE_MARGIN: f64 = 1e-3;

/// Relative slack of the controllable sets for rounding (an empty set by less is a point).
const SET_SLACK: f64 = 1e-12;

/// The limits a time law keeps. Units: rad/s, rad/s², N·m, rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// `|q̇_j| ≤ joint_rate`.
    pub joint_rate: f64,
    /// `|q̈_j| ≤ joint_accel`.
    pub joint_accel: Option<f64>,
    /// `|τ_j| ≤ joint_torque[j]` (one per joint).
    pub joint_torque: Option<Vec<f64>>,
    /// `|φ̇0| ≤ base_rate`.
    pub base_rate: Option<f64>,
}

/// The largest `|p|` on `[0, 1]` of the parabola through `(0, f0)`, `(½, fm)`, `(1, f1)`: the
/// bound of a smooth function sampled at an interval's ends and midpoint (its error is
/// `O(Δ³ max|f‴|)`, which [`POINTWISE_MARGIN`] covers).
pub fn sampled_bound(f0: f64, fm: f64, f1: f64) -> f64 {
    let c = 2.0 * (f0 - 2.0 * fm + f1);
    let b = f1 - f0 - c;
    let mut m = f0.abs().max(f1.abs()).max(fm.abs());
    if c != 0.0 {
        let at = -b / (2.0 * c);
        if at > 0.0 && at < 1.0 {
            m = m.max((f0 + b * at + c * at * at).abs());
        }
    }
    m
}

/// The speed at an end of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// At rest: `ṡ = 0`.
    Rest,
    /// Any admissible speed: the largest one at the start (as fast as allowed), any at the end.
    Free,
}

/// One half-plane `α x + β y ≤ c` in `(x, y) = (x_i, x_{i+1})`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    alpha: f64,
    beta: f64,
    c: f64,
}

/// A time-law problem: the grid, the first-order bounds on `x` at the knots, and the
/// second-order constraints of each interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    s: Vec<f64>,
    x_upper: Vec<f64>,
    rows: Vec<Vec<Row>>,
}

impl Problem {
    /// A problem on the grid `s` (strictly increasing, at least two points) with the ceiling
    /// `x ≤ ceiling` (`f64::INFINITY`: none).
    pub fn new(s: Vec<f64>, ceiling: f64) -> Result<Problem, Error> {
        if s.len() < 2
            || s.windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(Ordering::Greater))
            || s.iter().any(|v| !v.is_finite())
        {
            return Err(Error::InvalidArgument {
                what: "a time-law grid needs at least two finite, strictly increasing points"
                    .into(),
            });
        }
        if ceiling.partial_cmp(&0.0) != Some(Ordering::Greater) {
            return Err(Error::InvalidArgument {
                what: format!("the time-law speed ceiling must be > 0, got {ceiling}"),
            });
        }
        let n = s.len();
        Ok(Problem { x_upper: vec![ceiling; n], rows: vec![Vec::new(); n - 1], s })
    }

    /// Number of grid intervals `N`.
    pub fn intervals(&self) -> usize {
        self.s.len() - 1
    }

    /// The grid.
    pub fn grid(&self) -> &[f64] {
        &self.s
    }

    /// A first-order limit on interval `i`: `|v(s)| √x(s) ≤ limit` where `|v| ≤ bound` on the
    /// whole interval (e.g. `v = q_j'`). As `x` is linear in `s` there, it holds when both
    /// `x_i` and `x_{i+1}` are at most `(limit/bound)²`.
    pub fn first_order(&mut self, i: usize, bound: f64, limit: f64) {
        if bound > 0.0 {
            let cap = (limit / bound).powi(2);
            for k in [i, i + 1] {
                self.x_upper[k] = self.x_upper[k].min(cap);
            }
        }
    }

    /// A second-order limit on interval `i`: `|g(s)| ≤ limit` for `g = p(s) u + r(s) x(s)`,
    /// with `(p, r)` given at both ends (`left` at `s_i`, `right` at `s_{i+1}`; one-sided values
    /// where the path's curvature jumps at a knot) and the interior allowance `E = k_u |u| +
    /// k_x (x_i + x_{i+1}) ≥ Δ²/8 max|g''|` (`allowance = [k_u, k_x]`).
    pub fn second_order(
        &mut self,
        i: usize,
        left: [f64; 2],
        right: [f64; 2],
        allowance: [f64; 2],
        limit: f64,
    ) {
        self.push(i, 0.0, left, allowance, limit);
        self.push(i, 1.0, right, allowance, limit);
    }

    /// `|p u + r x(s)| ≤ limit` at the single point `s = s_i + frac·Δ_i` of interval `i`
    /// (`x(s) = x_i + frac (x_{i+1} − x_i)`), without interior allowance.
    pub fn second_order_at(&mut self, i: usize, frac: f64, pr: [f64; 2], limit: f64) {
        self.push(i, frac, pr, [0.0; 2], limit);
    }

    /// Torque limits at the single point `s = s_i + frac·Δ_i` of interval `i`:
    /// `|A_j u + B_j x(s)| ≤ τ_j (1 − POINTWISE_MARGIN)` for every joint `j` with a limit
    /// `limits[j] = Some(τ_j)` (N·m or N), where `τ = A u + B x` is the inverse dynamics on the
    /// path, `A = H* q'`, `B = H* q'' + c*(q, q')` ([`Self::second_order_at`]).
    pub fn torques_at(
        &mut self,
        i: usize,
        frac: f64,
        a: &[f64],
        b: &[f64],
        limits: &[Option<f64>],
    ) {
        for (j, limit) in limits.iter().enumerate() {
            if let Some(limit) = limit {
                self.second_order_at(i, frac, [a[j], b[j]], limit * (1.0 - POINTWISE_MARGIN));
            }
        }
    }

    /// `|α x + β y| + γ |y − x| + κ (x + y) ≤ limit` as four half-planes, with
    /// `u = (y − x)/(2Δ)`, `x(s) = x + frac (y − x)`.
    fn push(&mut self, i: usize, frac: f64, [p, r]: [f64; 2], [ku, kx]: [f64; 2], limit: f64) {
        let d2 = 2.0 * (self.s[i + 1] - self.s[i]);
        let alpha = -p / d2 + r * (1.0 - frac);
        let beta = p / d2 + r * frac;
        let gamma = ku / d2;
        let rows = &mut self.rows[i];
        for sign in [1.0, -1.0] {
            for side in [1.0, -1.0] {
                if gamma == 0.0 && side < 0.0 {
                    continue;
                }
                rows.push(Row {
                    alpha: sign * alpha - side * gamma + kx,
                    beta: sign * beta + side * gamma + kx,
                    c: limit,
                });
            }
        }
    }

    /// The time-optimal law from `start` to `end` (see the module docs).
    ///
    /// Errors: no admissible law (the end speed cannot be reached from the start speed), or
    /// a speed of zero inside the path (it would take forever).
    pub fn solve(&self, start: Boundary, end: Boundary) -> Result<TimeLaw, Error> {
        let n = self.intervals();
        let infeasible = |at: usize| Error::NoConvergence {
            what: format!(
                "no admissible time law: the limits cannot be kept at s = {} (grid point {at} \
                 of {n})",
                self.s[at]
            ),
        };
        let mut lo = vec![0.0; n + 1];
        let mut hi = vec![0.0; n + 1];
        hi[n] = match end {
            Boundary::Rest => 0.0,
            Boundary::Free => self.x_upper[n],
        };
        let mut upper = Vec::new();
        let mut lower = Vec::new();
        for i in (0..n).rev() {
            let (mut a, mut b) = (0.0f64, self.x_upper[i]);
            upper.clear();
            lower.clear();
            upper.push(Row { alpha: 0.0, beta: 1.0, c: hi[i + 1] });
            lower.push(Row { alpha: 0.0, beta: -1.0, c: -lo[i + 1] });
            for r in &self.rows[i] {
                if r.beta > 0.0 {
                    upper.push(*r);
                } else if r.beta < 0.0 {
                    lower.push(*r);
                } else {
                    bound_x(r.alpha, r.c, &mut a, &mut b);
                }
            }
            // Fourier–Motzkin: a lower bound (k) below an upper bound (j) on y, for the same x.
            for j in &upper {
                for k in &lower {
                    bound_x(
                        j.beta * k.alpha - k.beta * j.alpha,
                        j.beta * k.c - k.beta * j.c,
                        &mut a,
                        &mut b,
                    );
                }
            }
            if a > b {
                if a - b <= SET_SLACK * (1.0 + b.abs()) {
                    a = b;
                } else {
                    return Err(infeasible(i));
                }
            }
            lo[i] = a.max(0.0);
            hi[i] = b;
        }
        let mut x = vec![0.0; n + 1];
        x[0] = match start {
            Boundary::Rest if lo[0] > 0.0 => return Err(infeasible(0)),
            Boundary::Rest => 0.0,
            Boundary::Free => hi[0],
        };
        for i in 0..n {
            let (mut y_lo, mut y_hi) = (lo[i + 1], hi[i + 1]);
            for r in &self.rows[i] {
                let v = (r.c - r.alpha * x[i]) / r.beta;
                if r.beta > 0.0 {
                    y_hi = y_hi.min(v);
                } else if r.beta < 0.0 {
                    y_lo = y_lo.max(v);
                }
            }
            if y_hi < y_lo - SET_SLACK * (1.0 + y_lo.abs()) {
                return Err(infeasible(i));
            }
            // Greedy: the fastest admissible speed at the next knot (x_i ∈ K_i, so the range
            // is empty by rounding at most).
            // The controllable set is kept exactly (a rest end stays exactly at rest: √x would
            // turn a rounding residue of 1e-16 into a speed of 1e-8).
            x[i + 1] = y_hi.max(lo[i + 1]);
        }
        let mut t = vec![0.0; n + 1];
        for i in 0..n {
            let v = x[i].sqrt() + x[i + 1].sqrt();
            if v.partial_cmp(&0.0) != Some(Ordering::Greater) {
                return Err(Error::NoConvergence {
                    what: format!(
                        "no admissible time law: the path speed is zero at s = {} inside the \
                         path",
                        self.s[i]
                    ),
                });
            }
            t[i + 1] = t[i] + 2.0 * (self.s[i + 1] - self.s[i]) / v;
        }
        Ok(TimeLaw { s: self.s.clone(), x, t })
    }
}

/// Tightens `[a, b]` by `d·x ≤ e`.
fn bound_x(d: f64, e: f64, a: &mut f64, b: &mut f64) {
    if d > 0.0 {
        *b = b.min(e / d);
    } else if d < 0.0 {
        *a = a.max(e / d);
    } else if e < 0.0 {
        // 0 ≤ e is false for every x.
        *a = f64::INFINITY;
    }
}

/// The path parameter, speed and acceleration at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathState {
    /// `s`.
    pub s: f64,
    /// `ṡ`, 1/s in units of `s`.
    pub speed: f64,
    /// `s̈` (the interval's constant control).
    pub accel: f64,
}

/// A solved time law: `x = ṡ²` and the time at every grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeLaw {
    s: Vec<f64>,
    x: Vec<f64>,
    t: Vec<f64>,
}

impl TimeLaw {
    /// A law of zero duration from `s0` to `s1` (a path of zero length).
    pub fn instant(s0: f64, s1: f64) -> TimeLaw {
        TimeLaw { s: vec![s0, s1], x: vec![0.0; 2], t: vec![0.0; 2] }
    }

    /// Total time, s.
    pub fn duration(&self) -> f64 {
        *self.t.last().expect("a grid has two points")
    }

    /// `(s_k, ṡ_k², t_k)` at the grid points.
    pub fn knots(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        (0..self.s.len()).map(|k| (self.s[k], self.x[k], self.t[k]))
    }

    /// `s(t)`, `ṡ(t)`, `s̈(t)` in closed form (`t` clamped to `[0, duration]`).
    pub fn at(&self, t: f64) -> PathState {
        let n = self.s.len() - 1;
        if t >= self.duration() {
            let u = (self.x[n] - self.x[n - 1]) / (2.0 * (self.s[n] - self.s[n - 1]));
            return PathState { s: self.s[n], speed: self.x[n].sqrt(), accel: u };
        }
        let t = t.max(0.0);
        let i = (self.t.partition_point(|&v| v <= t).max(1) - 1).min(n - 1);
        let u = (self.x[i + 1] - self.x[i]) / (2.0 * (self.s[i + 1] - self.s[i]));
        let dt = t - self.t[i];
        let v0 = self.x[i].sqrt();
        let s = (self.s[i] + v0 * dt + 0.5 * u * dt * dt).min(self.s[i + 1]);
        PathState { s, speed: (v0 + u * dt).max(0.0), accel: u }
    }

    /// The sample times `0, dt, 2dt, …` and exactly `duration` (the last interval may be
    /// shorter), as in [`crate::reconfigure::Reconfiguration::sample`].
    pub fn sample_times(&self, dt: f64) -> Vec<f64> {
        let d = self.duration();
        let steps = if dt > 0.0 && dt.is_finite() { (d / dt).ceil() as usize } else { 0 };
        let mut out: Vec<f64> = (0..steps).map(|k| k as f64 * dt).take_while(|&t| t < d).collect();
        out.push(d);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<f64> {
        (0..=n).map(|k| k as f64 / n as f64).collect()
    }

    /// A single joint `q(s) = q0 + L·shape(s)` with rate limit `w` and acceleration `a`.
    fn line(n: usize, l: f64, w: f64, a: f64) -> Problem {
        let mut p = Problem::new(grid(n), f64::INFINITY).unwrap();
        for i in 0..n {
            p.first_order(i, l, w);
            p.second_order(i, [l, 0.0], [l, 0.0], [0.0; 2], a);
        }
        p
    }

    /// Rest-to-rest time of a joint moving `l` under `|q̇| ≤ w`, `|q̈| ≤ a`: trapezoid
    /// `l/w + w/a` when the cruise is reached (`l ≥ w²/a`), triangle `2√(l/a)` otherwise.
    fn bang_bang(l: f64, w: f64, a: f64) -> f64 {
        if l >= w * w / a { l / w + w / a } else { 2.0 * (l / a).sqrt() }
    }

    #[test]
    fn straight_line_is_the_trapezoid_and_the_triangle() {
        // Switch points on grid points (accelerating over 1/4 of the path): exact.
        let law = line(400, 1.0, 1.0, 2.0).solve(Boundary::Rest, Boundary::Rest).unwrap();
        assert!((law.duration() - 1.5).abs() < 1e-12, "{}", law.duration());
        let law = line(400, 1.0, 10.0, 4.0).solve(Boundary::Rest, Boundary::Rest).unwrap();
        assert!((law.duration() - 1.0).abs() < 1e-12, "{}", law.duration());
        // Anywhere else the grid costs at most one interval's worth of time, never less
        // than the optimum.
        for (l, w, a) in [(0.7, 0.9, 1.3), (2.0, 0.3, 5.0), (0.01, 1.0, 0.2)] {
            let exact = bang_bang(l, w, a);
            for n in [50, 200, 1000] {
                let law = line(n, l, w, a).solve(Boundary::Rest, Boundary::Rest).unwrap();
                let got = law.duration();
                assert!(got >= exact * (1.0 - 1e-12), "{got} < optimum {exact}");
                assert!(got - exact <= 4.0 * exact / n as f64, "n {n}: {got} vs {exact}");
            }
        }
    }

    /// `q(s) = s + 0.3 sin(πs)` is monotone (`q' = 1 + 0.3π cos πs > 0`), so its rest-to-rest
    /// optimum under rate and acceleration limits is the straight-line trapezoid over
    /// `L = q(1) − q(0) = 1`, whatever the shape in `s`.
    #[test]
    fn curved_monotone_path_meets_the_one_dimensional_optimum() {
        let (w, a) = (0.8, 1.5);
        let q1 = |s: f64| 1.0 + 0.3 * std::f64::consts::PI * (std::f64::consts::PI * s).cos();
        let q2 = |s: f64| -0.3 * std::f64::consts::PI.powi(2) * (std::f64::consts::PI * s).sin();
        let q3max = 0.3 * std::f64::consts::PI.powi(3);
        let q4max = 0.3 * std::f64::consts::PI.powi(4);
        let exact = bang_bang(1.0, w, a);
        for n in [200, 2000] {
            let s = grid(n);
            let mut p = Problem::new(s.clone(), f64::INFINITY).unwrap();
            for i in 0..n {
                let d = s[i + 1] - s[i];
                let bound = q1(s[i]).abs().max(q1(s[i + 1]).abs()) + d * d / 8.0 * q3max;
                p.first_order(i, bound, w);
                let e = d * d / 8.0;
                p.second_order(
                    i,
                    [q1(s[i]), q2(s[i])],
                    [q1(s[i + 1]), q2(s[i + 1])],
                    [5.0 * e * q3max, e * q4max],
                    a,
                );
            }
            let law = p.solve(Boundary::Rest, Boundary::Rest).unwrap();
            let got = law.duration();
            assert!(got >= exact * (1.0 - 1e-12), "{got} < optimum {exact}");
            assert!(got - exact <= 2.0 * exact / n as f64, "n {n}: {got} vs {exact}");
            // Dense check of the limits on the closed-form motion (between grid points too).
            let m = 20 * n;
            let (mut peak_rate, mut peak_acc) = (0.0f64, 0.0f64);
            for k in 0..=m {
                let st = law.at(got * k as f64 / m as f64);
                peak_rate = peak_rate.max((q1(st.s) * st.speed).abs());
                let acc = q1(st.s) * st.accel + q2(st.s) * st.speed * st.speed;
                peak_acc = peak_acc.max(acc.abs());
            }
            assert!(peak_rate <= w * (1.0 + 1e-12), "rate {peak_rate}");
            assert!(peak_acc <= a * (1.0 + 1e-12), "accel {peak_acc}");
            // Both limits are reached (the law is not slack). The rate bound of an interval is
            // its larger end's |q'| (plus Δ²/8·max|q'''|): conservative by about Δ·|q''/q'|
            // where the rate limit binds (|q'| > 1 there).
            let d = 1.0 / n as f64;
            let slack = d * 0.3 * std::f64::consts::PI.powi(2) + d * d * q3max;
            assert!(peak_rate >= w * (1.0 - slack), "{peak_rate}");
            assert!(peak_acc >= a * (1.0 - 1e-2), "{peak_acc}");
            // Rest to rest.
            assert_eq!(law.at(0.0).speed, 0.0);
            assert!(law.at(got).speed == 0.0);
        }
    }

    #[test]
    fn closed_form_motion_is_continuous_and_consistent() {
        let law = line(100, 1.0, 1.0, 2.0).solve(Boundary::Rest, Boundary::Rest).unwrap();
        // ṡ is the derivative of s(t) and s̈ that of ṡ (central differences).
        let h = 1e-6;
        for k in 1..200 {
            let t = law.duration() * k as f64 / 200.0 + 0.37e-3;
            let (a, b, c) = (law.at(t - h), law.at(t), law.at(t + h));
            assert!(((c.s - a.s) / (2.0 * h) - b.speed).abs() < 1e-6);
            assert!(((c.speed - a.speed) / (2.0 * h) - b.accel).abs() < 1e-3 + 1e-6);
        }
        assert_eq!(law.at(law.duration()).s, 1.0);
        let times = law.sample_times(0.01);
        assert_eq!(*times.last().unwrap(), law.duration());
        assert!(times.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn ceiling_and_free_ends() {
        // A path clock (x ≤ 1) free at both ends runs at the ceiling throughout.
        let mut p = Problem::new(grid(10), 1.0).unwrap();
        for i in 0..10 {
            p.first_order(i, 0.5, 1.0);
        }
        let law = p.solve(Boundary::Free, Boundary::Free).unwrap();
        assert!((law.duration() - 1.0).abs() < 1e-15);
        // From rest with unbounded acceleration the first interval is the only slow one.
        let law = p.solve(Boundary::Rest, Boundary::Free).unwrap();
        assert!((law.duration() - 1.1).abs() < 1e-12, "{}", law.duration());
    }

    #[test]
    fn impossible_laws_are_errors() {
        // A point of the path where no speed but zero is allowed: it would take forever.
        let mut p = Problem::new(grid(10), f64::INFINITY).unwrap();
        p.first_order(5, 1.0, 0.0);
        let e = p.solve(Boundary::Rest, Boundary::Rest).unwrap_err().to_string();
        assert!(e.contains("speed is zero"), "{e}");
        assert!(Problem::new(vec![0.0], 1.0).is_err());
        assert!(Problem::new(vec![0.0, 0.0], 1.0).is_err());
        assert!(Problem::new(vec![0.0, 1.0], 0.0).is_err());
    }
}
