//! Sampling a reconfiguration in time: the base attitude along the path from a table of
//! Chebyshev integrals, samples at a fixed step (under the rate-scaled law or a phase-plane
//! [`TimeLaw`]), and the exact joint motion at one instant.

use super::{Reconfiguration, TimeScaling};
use crate::kinematics::State;
use crate::model::{MAX_BODIES, Robot};
use crate::nonholonomic::JointPath;
use crate::quadrature::ChebIntegral;
use crate::timelaw::TimeLaw;

/// One time sample of a reconfiguration.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconfigSample {
    /// Time since the start of the reconfiguration, s.
    pub t: f64,
    /// The state `(φ0, θ)` at `t`.
    pub state: State,
    /// Joint rates, rad/s.
    pub joint_rates: Vec<f64>,
}

/// Uniform panels of the base-attitude integral when sampling, at least (more for larger
/// bases: the integrand's frequency grows with the harmonics, [`Reconfiguration::sample`]).
const ATTITUDE_PANELS: usize = 32;
/// How far the sampling table's `φ0(1)` may be from the attitude the solver reached before
/// its panels are refined ([`Reconfiguration::attitude_table`]), rad.
const ATTITUDE_TABLE_AGREEMENT: f64 = 1e-11;
/// Most panels of the sampling table (12 Chebyshev points each).
const MAX_ATTITUDE_PANELS: usize = 8192;

impl Reconfiguration {
    /// Samples at `t = 0, dt, 2dt, …` and exactly at `t = duration` (the last sample, which
    /// is the target joints). The base attitude comes from the accurate line integral between
    /// consecutive samples, so its error does not depend on `dt`.
    pub fn sample(&self, robot: &Robot, dt: f64) -> Vec<ReconfigSample> {
        let n = self.n();
        let mut out = Vec::with_capacity((self.duration / dt.max(1e-9)) as usize + 2);
        let mut q = vec![0.0; n];
        let mut d = vec![0.0; n];
        let table = self.attitude_table(robot);
        let phi0 = table.end;
        let attitude_at = |s: f64| table.at(s);
        let mut s_prev = 0.0;
        let mut ds_dt_prev = 0.0;
        let mut k = 0usize;
        let steps =
            if dt > 0.0 && dt.is_finite() { (self.duration / dt).ceil() as usize } else { 0 };
        loop {
            let t = k as f64 * dt;
            let last = k >= steps || t >= self.duration;
            let guess = s_prev + dt * ds_dt_prev;
            let (t, s) =
                if last { (self.duration, 1.0) } else { (t, self.path_parameter(t, guess)) };
            let phi = if last { phi0 } else { attitude_at(s) };
            self.joints(s, &mut q);
            self.rates(s, &mut d);
            let speed = d.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            let ds_dt = match self.scaling {
                _ if self.duration <= 0.0 => 0.0,
                TimeScaling::Uniform => 1.0 / self.duration,
                TimeScaling::RateOptimal if speed > 0.0 => self.max_joint_rate / speed,
                TimeScaling::RateOptimal => 0.0,
            };
            ds_dt_prev = ds_dt;
            // `θ'_i ṡ` as `(θ'_i/σ)·ω_max` (or `θ'_i/T`): `ṡ` alone overflows when the path
            // is shorter than ω_max·f64::MAX⁻¹ (subnormal speeds), the ratio never does.
            let rate = |v: f64| match self.scaling {
                _ if ds_dt == 0.0 => 0.0,
                TimeScaling::Uniform => v / self.duration,
                TimeScaling::RateOptimal => v / speed * self.max_joint_rate,
            };
            let joints = if last { self.target.joints.clone() } else { q.clone() };
            out.push(ReconfigSample {
                t,
                state: State::new(phi, joints),
                joint_rates: d.iter().map(|&v| rate(v)).collect(),
            });
            if last {
                break;
            }
            s_prev = s;
            k += 1;
        }
        out
    }

    /// `φ0(s) = φ0ˢ + ∫₀ˢ F·θ'` from Chebyshev integrals on uniform panels (the integrand
    /// is smooth everywhere), so each evaluation costs a polynomial evaluation.
    ///
    /// The panels start at `max(32, 8K)`. Large loops (many revolutions of a joint, as a heavy
    /// base needs to turn at all) raise the integrand's frequency past what they resolve, so
    /// when the table's end misses the attitude the solver reached (`φ0*` within
    /// [`Reconfiguration::attitude_error`], on its own converged rule) by more than
    /// [`ATTITUDE_TABLE_AGREEMENT`], the panels are doubled until two successive tables agree
    /// (at most [`MAX_ATTITUDE_PANELS`]). The sampled end then is the accurate integral, and a
    /// remaining miss is the solver's, which the planner's loop-closure check reports.
    pub(super) fn attitude_table(&self, robot: &Robot) -> AttitudeTable {
        let mut count = ATTITUDE_PANELS.max(8 * self.harmonics);
        let mut table = self.attitude_table_with(robot, count);
        let reached = self.target.base_attitude;
        let allowed = ATTITUDE_TABLE_AGREEMENT + self.attitude_error;
        if (table.end - reached).abs() <= allowed {
            return table;
        }
        while count < MAX_ATTITUDE_PANELS {
            count *= 2;
            let finer = self.attitude_table_with(robot, count);
            let settled = (finer.end - table.end).abs() <= 0.1 * ATTITUDE_TABLE_AGREEMENT;
            table = finer;
            if settled || (table.end - reached).abs() <= allowed {
                break;
            }
        }
        table
    }

    fn attitude_table_with(&self, robot: &Robot, count: usize) -> AttitudeTable {
        let mut panels = Vec::with_capacity(count);
        let mut phi0 = self.start.base_attitude;
        for j in 0..count {
            let (a, b) = (j as f64 / count as f64, (j + 1) as f64 / count as f64);
            let cheb = ChebIntegral::new(a, b, |x| self.attitude_integrand(robot, x));
            panels.push((phi0, cheb));
            phi0 += cheb.integral_to(b);
        }
        AttitudeTable { panels, end: phi0 }
    }

    fn attitude_integrand(&self, robot: &Robot, s: f64) -> f64 {
        let n = self.n();
        let mut q = [0.0; MAX_BODIES];
        let mut d = [0.0; MAX_BODIES];
        self.joints_rates(s, &mut q[..n], &mut d[..n]);
        robot.attitude_slope(&q[..n], &d[..n])
    }
}

/// The base attitude along a reconfiguration path ([`Reconfiguration::attitude_table`]).
pub(super) struct AttitudeTable {
    /// `(φ0 at the panel start, ∫ over the panel)` on uniform panels of `[0, 1]`.
    panels: Vec<(f64, ChebIntegral)>,
    /// `φ0(1)`.
    pub(super) end: f64,
}

impl AttitudeTable {
    pub(super) fn at(&self, s: f64) -> f64 {
        let count = self.panels.len();
        let j = ((s * count as f64) as usize).min(count - 1);
        self.panels[j].0 + self.panels[j].1.integral_to(s)
    }
}

/// The joint motion of a reconfiguration at one instant ([`Reconfiguration::motion_at`]).
#[derive(Debug, Clone, PartialEq)]
pub struct JointMotion {
    /// Path parameter `s ∈ [0, 1]`.
    pub s: f64,
    /// `θ(s)`, rad.
    pub joints: Vec<f64>,
    /// `θ̇ = θ'(s) ṡ`, rad/s.
    pub rates: Vec<f64>,
    /// `θ̈ = θ''(s) ṡ² + θ'(s) s̈`, rad/s².
    pub accelerations: Vec<f64>,
}

impl Reconfiguration {
    /// The exact joint motion at time `t` (s, since the start; clamped to `[0, duration]`):
    /// `s(t)` from the time law, `θ' = Δ + Σ_k kπ a_k cos(kπs)`, `θ'' = −Σ_k (kπ)² a_k sin(kπs)`,
    /// and the path speed
    /// - rate-optimal: `ṡ = ω_max/σ(s)`, `σ = max_i |θ'_i| = sgn(θ'_f) θ'_f` for the fastest
    ///   joint `f`, so `s̈ = (dṡ/ds) ṡ = −ṡ² σ'/σ` with `σ' = sgn(θ'_f) θ''_f` (at a switch of the
    ///   fastest joint `s̈` jumps; the value there is that of the joint found fastest at `s`);
    /// - uniform: `ṡ = 1/T`, `s̈ = 0`.
    ///
    /// The joint rates equal those of [`Reconfiguration::sample`] at the same time.
    pub fn motion_at(&self, t: f64) -> JointMotion {
        let n = self.n();
        let t = t.clamp(0.0, self.duration);
        let s = if t >= self.duration { 1.0 } else { self.path_parameter(t, f64::NAN) };
        let mut q = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut dd = vec![0.0; n];
        self.joints(s, &mut q);
        self.rates(s, &mut d);
        self.curvature(s, &mut dd);
        let w = self.max_joint_rate;
        // Ratios first (`θ'_i/σ`, bounded by 1), so a path shorter than ω_max·f64::MAX⁻¹
        // (subnormal speeds) gives finite rates; its accelerations (∝ 1/σ) may be ±∞.
        let (rates, accelerations): (Vec<f64>, Vec<f64>) = match self.scaling {
            _ if self.duration <= 0.0 => (vec![0.0; n], vec![0.0; n]),
            TimeScaling::Uniform => {
                let t = self.duration;
                (d.iter().map(|v| v / t).collect(), dd.iter().map(|a| a / t / t).collect())
            }
            TimeScaling::RateOptimal => {
                let f = self.fastest_joint(s);
                let sigma = d[f].abs();
                if sigma > 0.0 {
                    // θ̈_i = θ''_i ṡ² + θ'_i s̈ = ω²(θ''_i − (θ'_i/σ) σ')/σ².
                    let dsigma = d[f].signum() * dd[f];
                    (0..n)
                        .map(|i| {
                            let rho = d[i] / sigma;
                            (rho * w, w * w * ((dd[i] - rho * dsigma) / sigma / sigma))
                        })
                        .unzip()
                } else {
                    (vec![0.0; n], vec![0.0; n])
                }
            }
        };
        JointMotion { s, rates, accelerations, joints: q }
    }
}

impl Reconfiguration {
    /// Samples of the motion under `law` (a law of this path's `s ∈ [0, 1]`, e.g.
    /// [`Reconfiguration::time_optimal`]) at [`TimeLaw::sample_times`]: joints and base attitude
    /// at `s(t)`, rates `θ'(s) ṡ`. The last sample is exactly the target joints at the accurate
    /// end attitude, as in [`Reconfiguration::sample`].
    pub fn sample_law(&self, robot: &Robot, law: &TimeLaw, dt: f64) -> Vec<ReconfigSample> {
        let n = self.n();
        let table = self.attitude_table(robot);
        let times = law.sample_times(dt);
        let last = times.len() - 1;
        let mut q = vec![0.0; n];
        let mut d = vec![0.0; n];
        times
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let at = law.at(t);
                let s = if k == last { 1.0 } else { at.s };
                self.joints(s, &mut q);
                self.rates(s, &mut d);
                let (phi, joints) = if k == last {
                    (table.end, self.target.joints.clone())
                } else {
                    (table.at(s), q.clone())
                };
                ReconfigSample {
                    t,
                    state: State::new(phi, joints),
                    joint_rates: d.iter().map(|v| v * at.speed).collect(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reconfigure::tests::k1_to_m1;
    use crate::reconfigure::{ReconfigOptions, plan_reconfiguration};

    /// A path with large loops (a joint swinging through many revolutions, as a heavy base
    /// needs to turn at all): the sampling table refines its panels until its end is the
    /// accurate integral (found in study case 688 of seed 1, where 32 panels missed the solved
    /// attitude by ~1e-5 rad and the loop failed to close).
    #[test]
    fn sampling_table_resolves_large_loops() {
        let (robot, k1, m1) = k1_to_m1();
        let mut target = m1.clone();
        let phi_e: f64 = k1.base_attitude + k1.joints.iter().sum::<f64>();
        target.joints[2] = phi_e - target.base_attitude - target.joints[0] - target.joints[1];
        let mut plan =
            plan_reconfiguration(&robot, &k1, &target, &ReconfigOptions::default()).unwrap();
        // Loops of 40 and 25 rad on joints 2 and 3 in the highest harmonic.
        let (n, k) = (plan.n(), plan.harmonics);
        plan.coeffs[(k - 1) * n + 1] += 40.0;
        plan.coeffs[(k - 1) * n + 2] -= 25.0;
        // The attitude this path reaches, by the independent RK4/Simpson integrator.
        let fine = robot.integrate_base_attitude(k1.base_attitude, &plan, 0.0, 1.0, 200_000);
        let fine = fine.unwrap();
        assert!(fine.error_estimate < 1e-12, "{:e}", fine.error_estimate);
        plan.target.base_attitude = fine.base_attitude;
        plan.attitude_error = 0.0;
        let coarse = plan.attitude_table_with(&robot, ATTITUDE_PANELS.max(8 * k));
        assert!(
            (coarse.end - fine.base_attitude).abs() > 1e-9,
            "the test needs a path the first panels do not resolve: {:e}",
            coarse.end - fine.base_attitude
        );
        let table = plan.attitude_table(&robot);
        assert!(
            (table.end - fine.base_attitude).abs() < 1e-11,
            "{:e}",
            table.end - fine.base_attitude
        );
    }
}
