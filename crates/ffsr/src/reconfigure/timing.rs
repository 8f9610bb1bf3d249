//! The time law of a reconfiguration: the rate-optimal time table `t(s)` (one joint at the
//! rate limit at every instant) and its inverse `s(t)`, the uniform duration, and the
//! phase-plane time-optimal law under rate, acceleration, torque and base-rate limits.

use super::{Reconfiguration, TimeScaling};
use crate::error::Error;
use crate::model::{MAX_BODIES, Robot};
use crate::nonholonomic::JointPath;
use crate::numeric::{NewtonStop, bisect_boundary, golden_max, newton_bracketed};
use crate::quadrature::ChebIntegral;
use crate::timelaw::{Boundary, Bounds, POINTWISE_MARGIN, Problem, TimeLaw, sampled_bound};

/// Uniform panels of the rate-optimal time table (kinks are added to them).
const TIME_PANELS: usize = 256;

/// A joint path on which every `|θ'_j(s)| < NEGLIGIBLE_PATH` (rad per unit `s`) has zero length
/// for [`Reconfiguration::time_optimal`]: its law would need `ṡ² ≈ ω²/|θ'|²` beyond f64's
/// range (from `|θ'| ≈ 1e-154`). Such a path moves no joint by a representable amount next to
/// angles of order 1, so it takes no time.
pub const NEGLIGIBLE_PATH: f64 = 1e-100;

impl Reconfiguration {
    pub(super) fn speed(&self, s: f64) -> f64 {
        let mut d = [0.0; MAX_BODIES];
        self.rates(s, &mut d[..self.n()]);
        d[..self.n()].iter().fold(0.0, |m: f64, v| m.max(v.abs()))
    }

    /// Index of the joint with the largest `|θ'_i(s)|`.
    pub(super) fn fastest_joint(&self, s: f64) -> usize {
        let mut d = [0.0; MAX_BODIES];
        self.rates(s, &mut d[..self.n()]);
        (0..self.n()).fold(0, |best, i| if d[i].abs() > d[best].abs() { i } else { best })
    }

    /// Pieces of the rate-optimal time law: a uniform grid plus the kinks of
    /// `max_i |θ'_i|` (located by bisection on `|θ'_i| − |θ'_j|` to 1e-15), each with the
    /// Chebyshev integral of `speed/ω_max`; returns the pieces and the duration.
    fn build_time_pieces(&self) -> (Vec<(f64, f64, ChebIntegral)>, f64) {
        let mut cuts: Vec<f64> = (0..=TIME_PANELS).map(|j| j as f64 / TIME_PANELS as f64).collect();
        let mut kinks = Vec::new();
        let mut d = [0.0; MAX_BODIES];
        for w in cuts.windows(2) {
            let (i, j) = (self.fastest_joint(w[0]), self.fastest_joint(w[1]));
            if i == j {
                continue;
            }
            // Joint i is the fastest at w[0], not at w[1].
            let faster = |s: f64| {
                self.rates(s, &mut d[..self.n()]);
                (d[i].abs() - d[j].abs() > 0.0).then_some(())
            };
            let kink = bisect_boundary(w[0], w[1], 1e-15, faster);
            kinks.push(0.5 * (kink.inside + kink.outside));
        }
        cuts.extend(kinks);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let w = self.max_joint_rate;
        let mut pieces = Vec::with_capacity(cuts.len());
        let mut t = 0.0;
        for c in cuts.windows(2) {
            let cheb = ChebIntegral::new(c[0], c[1], |x| self.speed(x) / w);
            pieces.push((c[0], t, cheb));
            t += cheb.integral_to(c[1]);
        }
        (pieces, t)
    }

    /// `t(s)` from the pieces (exact: no kink inside a piece).
    fn time_at(&self, s: f64) -> f64 {
        let j = self.time_pieces.partition_point(|p| p.0 <= s).clamp(1, self.time_pieces.len()) - 1;
        let (_, t0, cheb) = &self.time_pieces[j];
        t0 + cheb.integral_to(s)
    }

    /// `s(t)`: a safeguarded Newton iteration on `t(s) − t = 0` (`dt/ds = speed/ω_max`)
    /// inside the table piece that holds `t`, started from `guess` (the previous sample's
    /// prediction). Newton converges quadratically, so once a correction is below 1e-8 the
    /// corrected value is exact to rounding and is returned without another evaluation.
    pub(super) fn path_parameter(&self, t: f64, guess: f64) -> f64 {
        if self.duration <= 0.0 {
            return 1.0;
        }
        if self.scaling == TimeScaling::Uniform {
            return (t / self.duration).clamp(0.0, 1.0);
        }
        let pieces = &self.time_pieces;
        let j = pieces.partition_point(|p| p.1 <= t).clamp(1, pieces.len()) - 1;
        let (lo, hi) = (pieces[j].0, pieces.get(j + 1).map_or(1.0, |p| p.0));
        let (t_lo, t_hi) = (pieces[j].1, pieces.get(j + 1).map_or(self.duration, |p| p.1));
        let w = self.max_joint_rate;
        let s = if guess > lo && guess < hi {
            guess
        } else {
            let frac = (t - t_lo) / (t_hi - t_lo).max(1e-300);
            lo + frac.clamp(0.0, 1.0) * (hi - lo)
        };
        let stop = NewtonStop { value: 1e-14, step: 1e-8, width: 1e-16, max_iterations: 60 };
        // t(s) increases: negative below the root, positive above.
        newton_bracketed(|s| self.time_at(s) - t, |s| self.speed(s) / w, lo, hi, s, stop)
    }

    /// Sets the time law of the solved path ([`TimeScaling`]): the rate-optimal time table
    /// and duration, or the uniform duration `max_s max_i |θ'_i| / ω_max`.
    pub(super) fn apply_time_scaling(&mut self) {
        match self.scaling {
            TimeScaling::RateOptimal => {
                let (pieces, duration) = self.build_time_pieces();
                self.time_pieces = pieces;
                self.duration = duration;
            }
            TimeScaling::Uniform => {
                // Dense scan, then golden-section refinement of the fastest cell.
                let m = 4096;
                let (mut best, mut at) = (0.0, 0usize);
                for j in 0..=m {
                    let v = self.speed(j as f64 / m as f64);
                    if v > best {
                        best = v;
                        at = j;
                    }
                }
                let (lo, hi) =
                    ((at.max(1) - 1) as f64 / m as f64, ((at + 1).min(m)) as f64 / m as f64);
                best = best.max(golden_max(|s| self.speed(s), lo, hi, 1e-15).1);
                self.duration = best / self.max_joint_rate;
            }
        }
    }
}

/// Uniform grid intervals of `s ∈ [0, 1]` of a reconfiguration's phase-plane time law
/// ([`Reconfiguration::time_optimal`]); a few times more than the samples of a typical
/// reconfiguration at 1 ms, so the law's grid costs ≲ 0.1 % of the duration.
pub const TIME_LAW_INTERVALS: usize = 4096;

impl Reconfiguration {
    /// The time-optimal law of this geometric path under `bounds` ([`crate::timelaw`]), on
    /// `intervals` uniform intervals of `s`, from `start` to `end`. The path is unchanged (the
    /// zero-momentum constraint is Pfaffian, so any time law of `θ(s)` reaches the same base
    /// attitude). Per joint `j` and interval `[s_i, s_i + Δ]`, with `Q_p = Σ_k (kπ)^p |a_kj|`:
    /// - rate: `x ≤ ω²/M²`, `M = max(|θ_j'(s_i)|, |θ_j'(s_i + Δ)|) + Δ²/8 · Q_3 ≥ max |θ_j'|`;
    /// - acceleration `g = θ_j' u + θ_j'' x`: `|g| ≤ α` at both ends with the interior allowance
    ///   `Δ²/8 (5 Q_3 |u| + Q_4 (x_i + x_{i+1})) ≥ Δ²/8 max|g''|` (`g'' = 5 θ_j''' u + θ_j'''' x`);
    /// - torque: `|A_j u + B_j x| ≤ τ_j (1 − m)` at both ends and the midpoint, `A = H* θ'`,
    ///   `B = H* θ'' + c*(θ, θ')` (from [`crate::dynamics`]: `τ(θ, 0, θ')` and `τ(θ, θ', θ'')`);
    /// - base rate: `|φ0'| √x ≤ Ω (1 − m)`, `φ0' = F(θ)·θ'`, bounded by the parabola through its
    ///   values at the ends and the midpoint;
    ///
    /// with `m` = [`crate::timelaw::POINTWISE_MARGIN`]. A path of zero length (every `|θ'_j|`
    /// below [`NEGLIGIBLE_PATH`]) takes no time.
    pub fn time_optimal(
        &self,
        robot: &Robot,
        bounds: &Bounds,
        intervals: usize,
        start: Boundary,
        end: Boundary,
    ) -> Result<TimeLaw, Error> {
        let n = self.n();
        if robot.dof() != n {
            return Err(Error::DimensionMismatch {
                expected: n,
                got: robot.dof(),
                what: "robot joints for the reconfiguration".into(),
            });
        }
        let q1 = self.derivative_bound(1);
        if self.delta.iter().zip(&q1).all(|(d, q)| d.abs() + q < NEGLIGIBLE_PATH) {
            return Ok(TimeLaw::instant(0.0, 1.0));
        }
        let m = intervals.max(1);
        let grid: Vec<f64> = (0..=m).map(|k| k as f64 / m as f64).collect();
        let mut problem = Problem::new(grid, f64::INFINITY)?;
        let delta = 1.0 / m as f64;
        let e = delta * delta / 8.0;
        let (q3, q4) = (self.derivative_bound(3), self.derivative_bound(4));
        let torque_limit: Option<Vec<f64>> = bounds
            .joint_torque
            .as_ref()
            .map(|t| t.iter().map(|v| v * (1.0 - POINTWISE_MARGIN)).collect());
        let base_limit = bounds.base_rate.map(|v| v * (1.0 - POINTWISE_MARGIN));
        // Path data at a point: θ', θ'', torque coefficients (A, B), φ0'.
        struct Point {
            d: [f64; MAX_BODIES],
            dd: [f64; MAX_BODIES],
            a: [f64; MAX_BODIES],
            b: [f64; MAX_BODIES],
            base: f64,
        }
        let zero = [0.0; MAX_BODIES];
        let point = |s: f64| {
            let (mut q, mut d, mut dd) = ([0.0; MAX_BODIES], [0.0; MAX_BODIES], [0.0; MAX_BODIES]);
            self.joints_rates(s, &mut q[..n], &mut d[..n]);
            self.curvature(s, &mut dd[..n]);
            let (mut a, mut b) = ([0.0; MAX_BODIES], [0.0; MAX_BODIES]);
            if torque_limit.is_some() {
                let ta = robot.torques_at(&q[..n], &zero[..n], &d[..n]);
                let tb = robot.torques_at(&q[..n], &d[..n], &dd[..n]);
                a[..n].copy_from_slice(&ta[..n]);
                b[..n].copy_from_slice(&tb[..n]);
            }
            let base =
                if base_limit.is_some() { robot.attitude_slope(&q[..n], &d[..n]) } else { 0.0 };
            Point { d, dd, a, b, base }
        };
        let mut left = point(0.0);
        for i in 0..m {
            let right = point(problem.grid()[i + 1]);
            let mid = (torque_limit.is_some() || base_limit.is_some())
                .then(|| point(0.5 * (problem.grid()[i] + problem.grid()[i + 1])));
            for j in 0..n {
                let bound = left.d[j].abs().max(right.d[j].abs()) + e * q3[j];
                problem.first_order(i, bound, bounds.joint_rate);
                if let Some(alpha) = bounds.joint_accel {
                    problem.second_order(
                        i,
                        [left.d[j], left.dd[j]],
                        [right.d[j], right.dd[j]],
                        [5.0 * e * q3[j], e * q4[j]],
                        alpha,
                    );
                }
                if let (Some(limit), Some(mid)) = (&torque_limit, &mid) {
                    for (frac, p) in [(0.0, &left), (0.5, mid), (1.0, &right)] {
                        problem.second_order_at(i, frac, [p.a[j], p.b[j]], limit[j]);
                    }
                }
            }
            if let (Some(limit), Some(mid)) = (base_limit, &mid) {
                problem.first_order(i, sampled_bound(left.base, mid.base, right.base), limit);
            }
            left = right;
        }
        problem.solve(start, end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::State;
    use crate::reconfigure::tests::k1_to_m1;
    use crate::reconfigure::{ReconfigOptions, plan_reconfiguration};

    #[test]
    fn uniform_scaling_is_slower_but_within_the_limit() {
        let (robot, k1, m1) = k1_to_m1();
        let fast = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
        let opts = ReconfigOptions { time_scaling: TimeScaling::Uniform, ..Default::default() };
        let uni = plan_reconfiguration(&robot, &k1, &m1, &opts).unwrap();
        assert!(uni.duration() >= fast.duration());
        let peak = uni
            .sample(&robot, 1e-3)
            .iter()
            .flat_map(|s| s.joint_rates.clone())
            .fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(peak <= opts.max_joint_rate * (1.0 + 1e-9));
    }

    #[test]
    fn phase_plane_law_keeps_every_limit_between_samples_and_is_rate_optimal_without_others() {
        use crate::timelaw::{Boundary, Bounds};
        let (robot, k1, m1) = k1_to_m1();
        let plan = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
        let w = 50f64.to_radians();
        // Only the rate limit, free ends: the fastest law is the rate-optimal one (one joint at
        // the limit throughout), up to the grid's conservatism.
        let only_rate =
            Bounds { joint_rate: w, joint_accel: None, joint_torque: None, base_rate: None };
        let law = plan
            .time_optimal(&robot, &only_rate, TIME_LAW_INTERVALS, Boundary::Free, Boundary::Free)
            .unwrap();
        let r = law.duration() / plan.duration();
        assert!((1.0..1.002).contains(&r), "{} vs {}", law.duration(), plan.duration());
        // Acceleration, torque and base-rate limits, rest to rest.
        let (alpha, torque, base) = (100f64.to_radians(), 2000.0, 40f64.to_radians());
        let bounds = Bounds {
            joint_rate: w,
            joint_accel: Some(alpha),
            joint_torque: Some(vec![torque; 3]),
            base_rate: Some(base),
        };
        let law = plan
            .time_optimal(&robot, &bounds, TIME_LAW_INTERVALS, Boundary::Rest, Boundary::Rest)
            .unwrap();
        assert!(law.duration() > plan.duration());
        let (mut q, mut d, mut dd) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        let mut peak = [0.0f64; 4];
        let mut slack = 0usize;
        let m = 200_000;
        for k in 0..=m {
            let st = law.at(law.duration() * k as f64 / m as f64);
            plan.joints(st.s, &mut q);
            plan.rates(st.s, &mut d);
            plan.curvature(st.s, &mut dd);
            let rates: Vec<f64> = d.iter().map(|v| v * st.speed).collect();
            let acc: Vec<f64> =
                (0..3).map(|i| d[i] * st.accel + dd[i] * st.speed * st.speed).collect();
            // Torques from the public inverse dynamics at the exact motion.
            let state = State::new(0.0, q.clone());
            let tau = crate::dynamics::joint_torques(&robot, &state, &rates, &acc).unwrap();
            let mut here = [0.0f64; 4];
            for i in 0..3 {
                here[0] = here[0].max(rates[i].abs() / w);
                here[1] = here[1].max(acc[i].abs() / alpha);
                here[2] = here[2].max(tau[i].abs() / torque);
            }
            here[3] = robot.base_rate(&state, &rates).abs() / base;
            for i in 0..4 {
                peak[i] = peak[i].max(here[i]);
            }
            if here.iter().all(|v| *v < 0.99) {
                slack += 1;
            }
        }
        eprintln!(
            "K1→M1 limited: {:.4} s (rate-optimal {:.4} s), peaks {peak:?}",
            law.duration(),
            plan.duration()
        );
        assert!(peak.iter().all(|p| *p <= 1.0 + 1e-12), "{peak:?}");
        // Time-optimal: some limit binds (within 1 %: the torque and base-rate margins are
        // 0.1 %) at almost every instant.
        assert!(slack < m / 100, "{slack} of {m} samples with every limit slack");
        // Rest to rest, and the samples end exactly at the target.
        assert_eq!(law.at(0.0).speed, 0.0);
        assert_eq!(law.at(law.duration()).speed, 0.0);
        let samples = plan.sample_law(&robot, &law, 1e-3);
        let last = samples.last().unwrap();
        assert_eq!(last.t, law.duration());
        assert!((last.state.base_attitude - m1.base_attitude).abs() < 1e-11);
        assert!(samples[0].joint_rates.iter().chain(&last.joint_rates).all(|v| *v == 0.0));
    }
}
