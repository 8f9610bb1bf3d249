//! Nonholonomic joint reconfiguration by the Basis Algorithm (Fernandes, Gurvits & Li 1994),
//! the motion that realises a quasi-self-motion (paper Sec. 5.3.2).
//!
//! Given a start state `(φ0ˢ, θˢ)` and a target `(φ0*, θ*)` with the same end-effector pose,
//! the joints follow
//!
//! `θ(s) = θˢ + (θ* − θˢ) s + Σ_{k=1..K} a_k sin(kπs)`, `s ∈ [0, 1]`,
//!
//! which fixes both end points for any coefficients `a_k ∈ ℝⁿ`. The base attitude is the line
//! integral `φ0(1) = φ0ˢ + ∫₀¹ F(θ)·θ' ds`, `F = −I_θ/I_ω` (Eq. 45), and the coefficients
//! minimise the joint-path energy `E = ∫₀¹ |θ'|² ds = |Δ|² + Σ_k (kπ)²/2 |a_k|²` subject to
//! `φ0(1) = φ0*`. The solver iterates the minimum-energy correction of the linearised
//! constraint, `a ← μ W⁻¹∇g` with `μ` chosen so `g + ∇g·(a_new − a) = 0`, whose fixed points
//! are exactly the KKT points `W a = μ ∇g, g = 0`. `∇g` is exact (analytic `∂F/∂θ`), the
//! integrals are composite Gauss–Legendre, so the constraint is met to ~1e-13 rad.
//!
//! When `φ0` reaches `φ0*` and `θ` reaches `θ*`, the end-effector is back where it started
//! (the target is an IK solution of the same pose): the end-effector motion is a closed loop.
//!
//! Time scaling: the geometric path is traversed as fast as the joint-rate limit allows,
//! `ds/dt = ω_max / max_i |θ_i'(s)|` (time-optimal for a pure rate bound: at every instant one
//! joint runs at the limit), or uniformly (`s = t/T`, `T = max_s max_i |θ'_i| / ω_max`).

use crate::error::Error;
use crate::kinematics::State;
use crate::model::{MAX_BODIES, Robot};
use crate::nonholonomic::JointPath;
use crate::numeric::{NewtonStop, bisect_boundary, golden_max, newton_bracketed};
use crate::quadrature::{ChebIntegral, for_each_node};
use crate::timelaw::{Boundary, Bounds, POINTWISE_MARGIN, Problem, TimeLaw, sampled_bound};
use std::f64::consts::PI;

pub mod excursion;
pub use excursion::{
    BoundedOptions, BoundedReconfiguration, Excursion, ExcursionBound, Unmet, minimise_excursion,
    path_excursion, plan_bounded,
};

/// How the geometric path is mapped to time under the joint-rate limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeScaling {
    /// One joint at the rate limit at every instant (shortest duration for this path).
    RateOptimal,
    /// Constant path speed; the fastest joint touches the limit once.
    Uniform,
}

/// Most sine harmonics per joint ([`ReconfigOptions::harmonics`]): the constraint solver's
/// work grows with the cube of `harmonics × joints`; 32 keeps one solve well below a second.
pub const HARMONICS_LIMIT: usize = 32;

/// Options of [`plan_reconfiguration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconfigOptions {
    /// Number of sine harmonics `K` per joint to start with.
    pub harmonics: usize,
    /// Grow the basis when the solve fails at `harmonics` (through [`HARMONICS_SCHEDULE`]);
    /// `false` keeps exactly `harmonics` (a user's override).
    pub grow_harmonics: bool,
    /// Joint-rate limit `ω_max`, rad/s (paper: 50°/s).
    pub max_joint_rate: f64,
    /// Tolerance on the reached base attitude `|φ0(1) − φ0*|`, rad.
    pub tolerance: f64,
    /// Iteration cap of each attempt of the constraint solver (one basis size, one strategy).
    pub max_iterations: usize,
    /// How the path is timed to the joint-rate limit.
    pub time_scaling: TimeScaling,
    /// Most quadrature subintervals (8 nodes each) all the attempts of this reconfiguration may
    /// evaluate (default [`WORK_BUDGET`]); past it the solve fails with the budget named.
    pub work_budget: usize,
}

impl Default for ReconfigOptions {
    fn default() -> Self {
        ReconfigOptions {
            harmonics: 3,
            grow_harmonics: true,
            max_joint_rate: 50f64.to_radians(),
            tolerance: 1e-12,
            // The minimum-energy iteration converges within ~100 iterations when it converges
            // at all (paper path: 30–120); past that it is cheaper to project (see
            // `solve_all_strategies`).
            max_iterations: 200,
            time_scaling: TimeScaling::RateOptimal,
            work_budget: WORK_BUDGET,
        }
    }
}

/// A planned reconfiguration: the joint path, its time scaling and diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct Reconfiguration {
    start: State,
    target: State,
    delta: Vec<f64>,
    /// `coeffs[(k − 1)·n + i]` = `a_k` of joint `i`.
    coeffs: Vec<f64>,
    harmonics: usize,
    max_joint_rate: f64,
    scaling: TimeScaling,
    /// Rate-optimal scaling: `t(s)` on pieces whose ends include every point where the
    /// fastest joint changes (the kinks of `max_i |θ'_i|`), so each piece is smooth and its
    /// Chebyshev integral exact to rounding: `(s_start, t_start, ∫ speed/ω_max)`.
    time_pieces: Vec<(f64, f64, ChebIntegral)>,
    duration: f64,
    attitude_error: f64,
    iterations: usize,
}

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
/// Uniform panels of the rate-optimal time table (kinks are added to them).
const TIME_PANELS: usize = 256;

impl Reconfiguration {
    fn n(&self) -> usize {
        self.start.joints.len()
    }
    /// Duration after time scaling to the rate limit, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// The state the reconfiguration starts from.
    pub fn start(&self) -> &State {
        &self.start
    }
    /// The state it reaches (the target configuration of the same end-effector pose).
    pub fn target(&self) -> &State {
        &self.target
    }
    /// The sine coefficients, `[k][joint]`, rad.
    pub fn coefficients(&self) -> Vec<Vec<f64>> {
        self.coeffs.chunks(self.n()).map(<[f64]>::to_vec).collect()
    }
    /// `max_i |θ*_i − θˢ_i|`, rad (the paper's "maximum joint angle amplitude").
    pub fn max_amplitude(&self) -> f64 {
        self.delta.iter().fold(0.0, |m, d| m.max(d.abs()))
    }
    /// `|φ0(1) − φ0*|` reached by the solver, rad.
    pub fn attitude_error(&self) -> f64 {
        self.attitude_error
    }
    /// Sine harmonics `K` of the solved path (the basis may have grown past the starting size).
    pub fn harmonics(&self) -> usize {
        self.harmonics
    }
    /// Solver iterations used.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Joint-path energy `∫₀¹ |θ'|² ds`, rad².
    pub fn energy(&self) -> f64 {
        let n = self.n();
        let mut e: f64 = self.delta.iter().map(|d| d * d).sum();
        for k in 1..=self.harmonics {
            let w = (k as f64 * PI).powi(2) / 2.0;
            e += w * self.coeffs[(k - 1) * n..k * n].iter().map(|a| a * a).sum::<f64>();
        }
        e
    }

    fn speed(&self, s: f64) -> f64 {
        let mut d = [0.0; MAX_BODIES];
        self.rates(s, &mut d[..self.n()]);
        d[..self.n()].iter().fold(0.0, |m: f64, v| m.max(v.abs()))
    }

    /// Index of the joint with the largest `|θ'_i(s)|`.
    fn fastest_joint(&self, s: f64) -> usize {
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
    fn path_parameter(&self, t: f64, guess: f64) -> f64 {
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
            let joints = if last { self.target.joints.clone() } else { q.clone() };
            out.push(ReconfigSample {
                t,
                state: State::new(phi, joints),
                joint_rates: d.iter().map(|v| v * ds_dt).collect(),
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
    fn attitude_table(&self, robot: &Robot) -> AttitudeTable {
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
        path_joints_rates(
            &self.start.joints,
            &self.delta,
            &self.coeffs,
            self.harmonics,
            s,
            &mut q[..n],
            &mut d[..n],
        );
        robot.attitude_slope(&q[..n], &d[..n])
    }
}

/// The base attitude along a reconfiguration path ([`Reconfiguration::attitude_table`]).
struct AttitudeTable {
    /// `(φ0 at the panel start, ∫ over the panel)` on uniform panels of `[0, 1]`.
    panels: Vec<(f64, ChebIntegral)>,
    /// `φ0(1)`.
    end: f64,
}

impl AttitudeTable {
    fn at(&self, s: f64) -> f64 {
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
        path_curvature(&self.delta, &self.coeffs, self.harmonics, s, &mut dd);
        let (ds, dds) = match self.scaling {
            _ if self.duration <= 0.0 => (0.0, 0.0),
            TimeScaling::Uniform => (1.0 / self.duration, 0.0),
            TimeScaling::RateOptimal => {
                let f = self.fastest_joint(s);
                let sigma = d[f].abs();
                if sigma > 0.0 {
                    let ds = self.max_joint_rate / sigma;
                    let dsigma = d[f].signum() * dd[f];
                    (ds, -ds * ds * dsigma / sigma)
                } else {
                    (0.0, 0.0)
                }
            }
        };
        JointMotion {
            s,
            rates: d.iter().map(|v| v * ds).collect(),
            accelerations: (0..n).map(|i| dd[i] * ds * ds + d[i] * dds).collect(),
            joints: q,
        }
    }
}

/// Uniform grid intervals of `s ∈ [0, 1]` of a reconfiguration's phase-plane time law
/// ([`Reconfiguration::time_optimal`]); a few times more than the samples of a typical
/// reconfiguration at 1 ms, so the law's grid costs ≲ 0.1 % of the duration.
pub const TIME_LAW_INTERVALS: usize = 4096;

impl Reconfiguration {
    /// `Σ_k (kπ)^p |a_kj|` per joint, a bound on `|θ_j^(p)(s)|` for `p ≥ 2` (the linear part
    /// has no derivative beyond the first).
    fn derivative_bound(&self, p: i32) -> Vec<f64> {
        let n = self.n();
        (0..n)
            .map(|j| {
                (1..=self.harmonics)
                    .map(|k| (k as f64 * PI).powi(p) * self.coeffs[(k - 1) * n + j].abs())
                    .sum()
            })
            .collect()
    }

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
    /// with `m` = [`crate::timelaw::POINTWISE_MARGIN`]. A path of zero length takes no time.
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
        if self.delta.iter().chain(&self.coeffs).all(|v| *v == 0.0) {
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
            path_joints_rates(
                &self.start.joints,
                &self.delta,
                &self.coeffs,
                self.harmonics,
                s,
                &mut q[..n],
                &mut d[..n],
            );
            path_curvature(&self.delta, &self.coeffs, self.harmonics, s, &mut dd[..n]);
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

impl JointPath for Reconfiguration {
    fn joints(&self, s: f64, out: &mut [f64]) {
        path_joints(&self.start.joints, &self.delta, &self.coeffs, self.harmonics, s, out);
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        path_rates(&self.delta, &self.coeffs, self.harmonics, s, out);
    }
}

/// `sin(kπs)` and `cos(kπs)` for `k = 1..=K` from one `sin_cos` by the angle-addition
/// recurrence (K is small, so the rounding growth is negligible).
fn harmonics_at(s: f64, harmonics: usize, sin: &mut [f64], cos: &mut [f64]) {
    let (s1, c1) = (PI * s).sin_cos();
    let (mut sk, mut ck) = (s1, c1);
    for k in 0..harmonics {
        sin[k] = sk;
        cos[k] = ck;
        (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
    }
}

/// Most harmonics a solve accepts (the Newton system has `n·K + 1` unknowns; the budget keeps
/// one reconfiguration within milliseconds).
pub const MAX_SOLVE_HARMONICS: usize = 64;

/// Most harmonics evaluated on the stack (more fall back to the direct formula).
const MAX_HARMONICS: usize = 16;

fn path_joints(start: &[f64], delta: &[f64], a: &[f64], harmonics: usize, s: f64, out: &mut [f64]) {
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
fn path_joints_rates(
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

fn path_rates(delta: &[f64], a: &[f64], harmonics: usize, s: f64, out: &mut [f64]) {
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

/// Subintervals of the 8-point rule for the constraint integral. The integrand is a smooth
/// trigonometric composition whose highest frequency grows with the harmonics; 4 + 2K
/// subintervals reach machine precision on the paper case (checked against 16× more in the
/// tests). Large loops raise the frequency further: every solution is checked against twice
/// the subintervals and re-solved on a finer rule when they disagree ([`solve_checked`]).
fn solve_intervals(harmonics: usize) -> usize {
    4 + 2 * harmonics
}

/// Most subintervals the accuracy check may ask for (a bound on the work of one solve).
const MAX_INTERVALS: usize = 512;

/// `g(a) = ∫₀¹ F(θ)·θ' ds` and its exact gradient with respect to the coefficients.
fn constraint(
    robot: &Robot,
    start: &[f64],
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    intervals: usize,
    grad: &mut [f64],
) -> f64 {
    grad.iter_mut().for_each(|g| *g = 0.0);
    let mut g = 0.0;
    add_constraint(robot, start, delta, a, harmonics, (0.0, 1.0, intervals), &mut g, grad);
    g
}

/// Adds `∫_lo^hi F(θ)·θ' ds` to `g` and its gradient with respect to the coefficients to
/// `grad`, by the composite 8-point rule with `intervals` subintervals of `[lo, hi]`:
/// `∂(F·θ')/∂a_{k,i} = sin(kπs) Σ_m ∂F_m/∂θ_i θ'_m + F_i kπ cos(kπs)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_constraint(
    robot: &Robot,
    start: &[f64],
    delta: &[f64],
    a: &[f64],
    harmonics: usize,
    (lo, hi, intervals): (f64, f64, usize),
    g: &mut f64,
    grad: &mut [f64],
) {
    let n = start.len();
    let mut q = [0.0; MAX_BODIES];
    let mut d = [0.0; MAX_BODIES];
    let mut field = [0.0; MAX_BODIES];
    let mut df = [[0.0; MAX_BODIES]; MAX_BODIES];
    // The basis at each node once, by recurrence (the gradient needs every harmonic).
    let (mut sin, mut cos) = ([0.0; MAX_SOLVE_HARMONICS], [0.0; MAX_SOLVE_HARMONICS]);
    let stacked = harmonics.min(MAX_SOLVE_HARMONICS);
    for_each_node(lo, hi, intervals, |s, w| {
        path_joints_rates(start, delta, a, harmonics, s, &mut q[..n], &mut d[..n]);
        robot.attitude_field(&q[..n], &mut field, &mut df);
        let mut value = 0.0;
        for i in 0..n {
            value += field[i + 1] * d[i];
        }
        *g += w * value;
        let mut dfd = [0.0; MAX_BODIES];
        for i in 0..n {
            dfd[i] = (0..n).map(|m| df[m + 1][i + 1] * d[m]).sum();
        }
        harmonics_at(s, stacked, &mut sin, &mut cos);
        for k in 1..=harmonics {
            let kp = k as f64 * PI;
            let (sk, ck) = if k <= stacked { (sin[k - 1], cos[k - 1]) } else { (kp * s).sin_cos() };
            for i in 0..n {
                grad[(k - 1) * n + i] += w * (sk * dfd[i] + field[i + 1] * kp * ck);
            }
        }
    });
}

fn wanted_change(start: &State, target: &State) -> f64 {
    target.base_attitude - start.base_attitude
}

/// Energy weights `w_k = (kπ)²/2` per coefficient (`E = |Δ|² + Σ w_k a_k²`).
fn energy_weights(harmonics: usize, n: usize) -> Vec<f64> {
    (0..harmonics * n).map(|idx| ((idx / n + 1) as f64 * PI).powi(2) / 2.0).collect()
}

/// Finds the coefficients. Phase 1 iterates the minimum-energy correction of the linearised
/// constraint, `a ← μ W⁻¹∇g` (its fixed points are the KKT points), with backtracking on |r|:
/// robust, but only linearly convergent. Once its steps have settled, phase 2 runs Newton on
/// the KKT system `W a − μ∇g = 0, g = wanted` (Hessian of `g` by differences of the exact
/// gradient) for quadratic convergence. If Newton stalls — strong curvature with a large
/// multiplier, as for tiny reconfigurations whose base rotation must come from holonomy alone —
/// phase 1 resumes with a stricter settling test, and so on within the iteration budget.
fn solve_coefficients(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    warm: &[f64],
    opts: &ReconfigOptions,
) -> Result<Solve, Solve> {
    let m = w.len();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut a = warm.to_vec();
    let mut grad = vec![0.0; m];
    let mut trial_grad = vec![0.0; m];
    let mut r = eval(&a, &mut grad);
    let mut iterations = 0;
    let mut best = Solve { a: a.clone(), r, iterations: 0, optimal: false };
    let fail = |best: Solve, iterations: usize| Err(Solve { iterations, ..best });
    // Phase 1 hands over when |r| ≤ 1e-3 and its last step moved `a` by less than this
    // fraction; each failed Newton attempt divides it by 10.
    let mut settled = 0.05;

    loop {
        // Phase 1.
        loop {
            let stationary_enough = r.abs() <= 1e-3 || r.abs() <= opts.tolerance;
            if iterations >= opts.max_iterations {
                return fail(best, iterations);
            }
            let gwg: f64 = grad.iter().zip(w).map(|(g, wk)| g * g / wk).sum();
            if gwg.is_nan() || gwg <= 0.0 {
                // The base attitude does not respond to the joint path here.
                return fail(best, iterations);
            }
            let ga: f64 = grad.iter().zip(&a).map(|(g, x)| g * x).sum();
            let mu = (ga - r) / gwg;
            let step: Vec<f64> = (0..m).map(|i| mu * grad[i] / w[i] - a[i]).collect();
            if stationary_enough && norm(&step) <= settled * norm(&a).max(1e-12) {
                break;
            }
            iterations += 1;
            let mut lambda = 1.0;
            loop {
                let trial: Vec<f64> = a.iter().zip(&step).map(|(x, d)| x + lambda * d).collect();
                let rt = eval(&trial, &mut trial_grad);
                if rt.abs() < r.abs() || lambda < 1e-3 {
                    a = trial;
                    r = rt;
                    std::mem::swap(&mut grad, &mut trial_grad);
                    break;
                }
                lambda *= 0.5;
            }
            if !r.is_finite() {
                return fail(best, iterations);
            }
            if r.abs() < best.r.abs() {
                best = Solve { a: a.clone(), r, iterations, optimal: false };
            } else if iterations - best.iterations > STAGNATION {
                // Cycling without getting closer: let the other strategies take over.
                return fail(best, iterations);
            }
        }

        // Phase 2: Newton on the KKT system in z = (a, μ).
        let (a0, r0, grad0) = (a.clone(), r, grad.clone());
        match kkt_newton(eval, w, &mut a, &mut grad, &mut r, &mut iterations, opts) {
            Ok(()) => return Ok(Solve { a, r, iterations, optimal: true }),
            Err(()) => {
                if r.is_finite() && r.abs() < best.r.abs() {
                    best = Solve { a: a.clone(), r, iterations, optimal: false };
                }
                if iterations >= opts.max_iterations {
                    return fail(best, iterations);
                }
                // Back to the settled phase-1 iterate, with a stricter hand-over.
                (a, r, grad) = (a0, r0, grad0);
                settled *= 0.1;
            }
        }
    }
}

/// Phase-1 iterations without a new smallest residual after which it gives up.
const STAGNATION: usize = 40;

/// Coefficients of one solve and the residual `g(a) − wanted` they reach (rad); on failure,
/// the iterate with the smallest residual.
#[derive(Debug, Clone)]
struct Solve {
    a: Vec<f64>,
    r: f64,
    iterations: usize,
    /// A converged KKT point (minimum energy), not only a feasible point.
    optimal: bool,
}

/// Newton's method for the underdetermined equation `g(a) = wanted`: each step is the
/// minimum-energy correction `Δa = −r W⁻¹∇g / (∇gᵀW⁻¹∇g)` of the linearised constraint (the
/// Gauss–Newton step in the energy metric), with backtracking on `|r|`. Quadratically
/// convergent wherever `∇g ≠ 0`; it does not minimise the energy, only moves as little as the
/// energy metric allows, so from a near-optimal iterate it lands on a near-optimal solution.
fn project_feasible(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    from: Solve,
    tolerance: f64,
    max_iterations: usize,
) -> Result<Solve, Solve> {
    let m = w.len();
    let Solve { mut a, mut iterations, .. } = from;
    let optimal = false;
    let mut grad = vec![0.0; m];
    let mut trial_grad = vec![0.0; m];
    let mut r = eval(&a, &mut grad);
    for _ in 0..max_iterations {
        if r.abs() <= tolerance {
            return Ok(Solve { a, r, iterations, optimal });
        }
        let gwg: f64 = grad.iter().zip(w).map(|(g, wk)| g * g / wk).sum();
        if !(gwg.is_finite() && gwg > 0.0) {
            break;
        }
        iterations += 1;
        let mut lambda = 1.0;
        let mut moved = false;
        while lambda >= 1e-6 {
            let trial: Vec<f64> =
                (0..m).map(|i| a[i] - lambda * r * grad[i] / (w[i] * gwg)).collect();
            let rt = eval(&trial, &mut trial_grad);
            if rt.abs() < r.abs() {
                (a, r) = (trial, rt);
                std::mem::swap(&mut grad, &mut trial_grad);
                moved = true;
                break;
            }
            lambda *= 0.5;
        }
        if !moved {
            break;
        }
    }
    let out = Solve { a, r, iterations, optimal };
    if r.abs() <= tolerance { Ok(out) } else { Err(out) }
}

/// One basis size, every strategy, from the warm start `warm` (coefficients of this basis):
/// (1) the minimum-energy KKT solve; (2) if it fails, Newton projection onto the constraint
/// from its best iterate; (3) if that fails too, continuation in the target — the attitude
/// change is raised from what the warm start gives to the wanted one in steps, each solved
/// by projection from the previous solution (halving the step when one fails), so a far
/// target is reached through near ones; then a last KKT solve from the feasible point for the
/// energy, kept only if it converges.
fn solve_all_strategies(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    warm: &[f64],
    opts: &ReconfigOptions,
) -> Result<Solve, Solve> {
    let best = match solve_coefficients(eval, w, warm, opts) {
        Ok(s) => return Ok(s),
        Err(best) => best,
    };
    let best = match project_feasible(eval, w, best, opts.tolerance, 60) {
        Ok(s) => return Ok(polish(eval, w, s, opts)),
        Err(best) => best,
    };
    // Continuation: g_λ = g(warm) + λ (wanted − g(warm)), i.e. a shifted residual.
    let mut scratch = vec![0.0; w.len()];
    let r0 = eval(warm, &mut scratch);
    if !r0.is_finite() {
        return Err(best);
    }
    let mut current =
        Solve { a: warm.to_vec(), r: r0, iterations: best.iterations, optimal: false };
    let (mut lambda, mut dl) = (0.0f64, 0.125f64);
    while lambda < 1.0 {
        let next = (lambda + dl).min(1.0);
        let shift = (1.0 - next) * r0;
        let shifted = |a: &[f64], g: &mut [f64]| eval(a, g) - shift;
        let tol = if next >= 1.0 { opts.tolerance } else { 1e-10 };
        match project_feasible(&shifted, w, current.clone(), tol, 40) {
            Ok(s) => {
                current = s;
                lambda = next;
                dl = (dl * 1.5).min(0.25);
            }
            Err(_) if dl > 1e-3 => dl *= 0.5,
            Err(_) => {
                let r = eval(&current.a, &mut scratch);
                let reached = Solve { r, ..current };
                return Err(if reached.r.abs() < best.r.abs() { reached } else { best });
            }
        }
    }
    Ok(polish(eval, w, current, opts))
}

/// From a feasible point, the minimum-energy KKT solve once more; its result is kept when it
/// converges with less energy, else the feasible point is.
fn polish(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    feasible: Solve,
    opts: &ReconfigOptions,
) -> Solve {
    let energy = |a: &[f64]| a.iter().zip(w).map(|(x, wk)| wk * x * x).sum::<f64>();
    let spent = feasible.iterations;
    let short = ReconfigOptions { max_iterations: opts.max_iterations.min(60), ..*opts };
    match solve_coefficients(eval, w, &feasible.a, &short) {
        Ok(s) if energy(&s.a) < energy(&feasible.a) => {
            Solve { iterations: spent + s.iterations, ..s }
        }
        Ok(s) => Solve { iterations: spent + s.iterations, ..feasible },
        Err(s) => Solve { iterations: spent + s.iterations, ..feasible },
    }
}

/// [`solve_all_strategies`] with a converged quadrature: the solution is accepted only when
/// twice the subintervals give the same `g` within a tenth of the tolerance; otherwise the
/// rule is doubled and the solve continues from the last coefficients. `work` counts the
/// subintervals evaluated against [`ReconfigOptions::work_budget`].
#[allow(clippy::too_many_arguments)]
fn solve_checked(
    robot: &Robot,
    start: &State,
    delta: &[f64],
    wanted: f64,
    harmonics: usize,
    warm: &[f64],
    opts: &ReconfigOptions,
    work: &std::cell::Cell<usize>,
) -> Result<Solve, Solve> {
    let n = delta.len();
    let w = energy_weights(harmonics, n);
    let mut intervals = solve_intervals(harmonics);
    let mut warm = warm.to_vec();
    let mut scratch = vec![0.0; w.len()];
    let mut spent = 0;
    loop {
        let eval = |a: &[f64], grad: &mut [f64]| {
            // Past the work budget every evaluation is NaN, which ends each strategy at once.
            let spent = work.get() + intervals;
            work.set(spent);
            if spent > opts.work_budget {
                grad.iter_mut().for_each(|g| *g = f64::NAN);
                return f64::NAN;
            }
            constraint(robot, &start.joints, delta, a, harmonics, intervals, grad) - wanted
        };
        let solved = solve_all_strategies(&eval, &w, &warm, opts)
            .map(|s| Solve { iterations: spent + s.iterations, ..s })
            .map_err(|s| Solve { iterations: spent + s.iterations, ..s })?;
        spent = solved.iterations;
        let fine = 2 * intervals;
        let r_fine =
            constraint(robot, &start.joints, delta, &solved.a, harmonics, fine, &mut scratch)
                - wanted;
        if (r_fine - solved.r).abs() <= 0.1 * opts.tolerance {
            return Ok(solved);
        }
        if fine > MAX_INTERVALS {
            return Err(Solve { r: r_fine, ..solved });
        }
        intervals = fine;
        warm = solved.a;
    }
}

/// The default [`ReconfigOptions::work_budget`]: most quadrature subintervals (8 nodes each)
/// all the attempts of one reconfiguration may evaluate, a bound on its work (≈ 1–2 s on one
/// core). The paper's reconfigurations use ≈ 1e3; a hard servicer case ≈ 1e5.
pub const WORK_BUDGET: usize = 2_000_000;

/// The basis sizes tried, in order, when [`ReconfigOptions::grow_harmonics`] is on (those
/// above the starting size): more harmonics allow the longer, multi-loop paths a large
/// holonomy needs.
pub const HARMONICS_SCHEDULE: [usize; 5] = [3, 5, 8, 12, 16];

/// Finds the coefficients: [`solve_checked`] at the starting basis size, then (when allowed)
/// at each larger size of [`HARMONICS_SCHEDULE`], warm-started from the best iterate of the
/// previous size (its coefficients padded with zero harmonics). Returns the coefficients, the
/// basis size, the residual and the iterations used.
fn solve_growing(
    robot: &Robot,
    start: &State,
    delta: &[f64],
    wanted: f64,
    opts: &ReconfigOptions,
) -> Result<(Solve, usize), Error> {
    let n = delta.len();
    let mut sizes = vec![opts.harmonics];
    if opts.grow_harmonics {
        sizes.extend(HARMONICS_SCHEDULE.iter().copied().filter(|&k| k > opts.harmonics));
    }
    let mut warm: Vec<f64> = vec![0.0; opts.harmonics * n];
    let mut total = 0;
    let mut last = f64::NAN;
    let work = std::cell::Cell::new(0usize);
    // A feasible but not optimal solution (found by projection or continuation): one larger
    // basis is tried too, and the lower-energy of the two is kept.
    let mut feasible: Option<(Solve, usize)> = None;
    let energy = |s: &Solve, k: usize| {
        s.a.iter().zip(energy_weights(k, n)).map(|(x, w)| w * x * x).sum::<f64>()
    };
    for &k in &sizes {
        if work.get() > opts.work_budget {
            break;
        }
        warm.resize(k * n, 0.0);
        match solve_checked(robot, start, delta, wanted, k, &warm, opts, &work) {
            Ok(s) => {
                total += s.iterations;
                let s = Solve { iterations: total, ..s };
                match feasible.take() {
                    Some((f, kf)) if energy(&f, kf) <= energy(&s, k) => {
                        return Ok((Solve { iterations: total, ..f }, kf));
                    }
                    Some(_) => return Ok((s, k)),
                    None if s.optimal => return Ok((s, k)),
                    None => {
                        // From rest again: the feasible point came from projection, and the
                        // minimum-energy iteration converges better from zero than from it.
                        warm.iter_mut().for_each(|x| *x = 0.0);
                        feasible = Some((s, k));
                    }
                }
            }
            Err(best) => {
                total += best.iterations;
                if best.r.is_finite() {
                    last = best.r;
                }
                warm = best.a.iter().map(|x| if x.is_finite() { *x } else { 0.0 }).collect();
                if let Some((f, kf)) = feasible.take() {
                    return Ok((Solve { iterations: total, ..f }, kf));
                }
            }
        }
    }
    if let Some((f, kf)) = feasible {
        return Ok((Solve { iterations: total, ..f }, kf));
    }
    Err(Error::NoConvergence {
        what: format!(
            "reconfiguration reached base attitude error {:.3e} rad after {total} iterations \
             (harmonics {}){}",
            last.abs(),
            sizes.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
            if work.get() > opts.work_budget {
                format!(
                    "; the work budget of {} quadrature subintervals was used up",
                    opts.work_budget
                )
            } else {
                String::new()
            }
        ),
    })
}

/// Newton on `W a − μ∇g = 0, g = wanted` from `a` (with the least-squares multiplier), with
/// backtracking on `|W a − μ∇g|² + r²`. `Err` when it stalls or runs out of iterations; the
/// arguments then hold wherever it stopped.
fn kkt_newton(
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    w: &[f64],
    a: &mut Vec<f64>,
    grad: &mut Vec<f64>,
    r: &mut f64,
    iterations: &mut usize,
    opts: &ReconfigOptions,
) -> Result<(), ()> {
    let m = a.len();
    let gg: f64 = grad.iter().map(|g| g * g).sum();
    let mut mu = grad.iter().zip(a.iter()).zip(w).map(|((g, x), wk)| g * wk * x).sum::<f64>() / gg;
    let kkt = |a: &[f64], mu: f64, grad: &[f64], r: f64| -> f64 {
        let stat: f64 = (0..m).map(|i| (w[i] * a[i] - mu * grad[i]).powi(2)).sum();
        stat + r * r
    };
    let mut merit = kkt(a, mu, grad, *r);
    let scale: f64 =
        w.iter().zip(a.iter()).map(|(wk, x)| (wk * x).powi(2)).sum::<f64>().sqrt().max(1e-12);
    let mut hess: Option<nalgebra::DMatrix<f64>> = None;
    let mut since_refresh = 0;
    let mut stalls = 0;
    let mut trial_grad = vec![0.0; m];
    for _ in 0..40 {
        let stationarity = (merit - *r * *r).max(0.0).sqrt();
        if r.abs() <= opts.tolerance && stationarity <= 1e-10 * scale {
            return Ok(());
        }
        if *iterations >= opts.max_iterations || !r.is_finite() {
            return Err(());
        }
        *iterations += 1;
        // The Hessian of g changes little near the solution: refresh it every few steps
        // (chord Newton), since each refresh costs one gradient per coefficient.
        if hess.is_none() || since_refresh >= 3 {
            hess = Some(constraint_hessian(a, grad, eval, m));
            since_refresh = 0;
        }
        since_refresh += 1;
        let hess = hess.as_ref().expect("set above");
        let mut jac = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
        for i in 0..m {
            for j in 0..m {
                jac[(i, j)] = -mu * hess[(i, j)];
            }
            jac[(i, i)] += w[i];
            jac[(i, m)] = -grad[i];
            jac[(m, i)] = grad[i];
            rhs[i] = -(w[i] * a[i] - mu * grad[i]);
        }
        rhs[m] = -*r;
        let step = jac.lu().solve(&rhs).ok_or(())?;
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = (0..m).map(|i| a[i] + lambda * step[i]).collect();
            let mu_t = mu + lambda * step[m];
            let rt = eval(&trial, &mut trial_grad);
            let mt = kkt(&trial, mu_t, &trial_grad, rt);
            if mt < merit || lambda < 1e-4 {
                if lambda < 1e-4 {
                    stalls += 1;
                }
                *a = trial;
                mu = mu_t;
                *r = rt;
                merit = mt;
                std::mem::swap(grad, &mut trial_grad);
                break;
            }
            lambda *= 0.5;
        }
        if stalls >= 2 {
            return Err(());
        }
    }
    Err(())
}

/// Hessian of the constraint by forward differences of its exact gradient, symmetrised.
fn constraint_hessian(
    a: &[f64],
    grad: &[f64],
    eval: &impl Fn(&[f64], &mut [f64]) -> f64,
    m: usize,
) -> nalgebra::DMatrix<f64> {
    let h = 1e-7;
    let mut hess = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut gp = vec![0.0; m];
    let mut ap = a.to_vec();
    for j in 0..m {
        ap[j] = a[j] + h;
        eval(&ap, &mut gp);
        ap[j] = a[j];
        for i in 0..m {
            hess[(i, j)] = (gp[i] - grad[i]) / h;
        }
    }
    (&hess + hess.transpose()) * 0.5
}

impl Reconfiguration {
    /// Sets the time law of the solved path ([`TimeScaling`]): the rate-optimal time table
    /// and duration, or the uniform duration `max_s max_i |θ'_i| / ω_max`.
    fn apply_time_scaling(&mut self) {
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

/// Plans the reconfiguration from `start` to `target` (Basis Algorithm, see module docs).
///
/// Errors: dimension or finiteness problems, fewer than two joints (a single joint has no
/// holonomy to exploit), bad options, or no convergence of the constraint solver.
pub fn plan_reconfiguration(
    robot: &Robot,
    start: &State,
    target: &State,
    opts: &ReconfigOptions,
) -> Result<Reconfiguration, Error> {
    robot.check_state(start)?;
    robot.check_state(target)?;
    let n = robot.dof();
    if n < 2 {
        return Err(Error::InvalidArgument {
            what: "a reconfiguration needs at least two joints".into(),
        });
    }
    if !(1..=HARMONICS_LIMIT).contains(&opts.harmonics) {
        return Err(Error::InvalidArgument {
            what: format!(
                "reconfiguration harmonics must be in [1, {HARMONICS_LIMIT}], got {}",
                opts.harmonics
            ),
        });
    }
    if !(opts.max_joint_rate.is_finite() && opts.max_joint_rate > 0.0) {
        return Err(Error::InvalidArgument {
            what: format!("joint-rate limit must be > 0, got {}", opts.max_joint_rate),
        });
    }
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
        return Err(Error::InvalidArgument {
            what: format!("reconfiguration tolerance must be > 0, got {}", opts.tolerance),
        });
    }
    if opts.harmonics > MAX_SOLVE_HARMONICS {
        return Err(Error::InvalidArgument {
            what: format!(
                "reconfiguration harmonics must be ≤ {MAX_SOLVE_HARMONICS}, got {}",
                opts.harmonics
            ),
        });
    }
    let delta: Vec<f64> = target.joints.iter().zip(&start.joints).map(|(b, a)| b - a).collect();
    let (Solve { a, r, iterations, .. }, k_max) =
        solve_growing(robot, start, &delta, wanted_change(start, target), opts)?;

    let mut plan = Reconfiguration {
        start: start.clone(),
        target: target.clone(),
        delta,
        coeffs: a,
        harmonics: k_max,
        max_joint_rate: opts.max_joint_rate,
        scaling: opts.time_scaling,
        time_pieces: Vec::new(),
        duration: 0.0,
        attitude_error: r.abs(),
        iterations,
    };
    plan.apply_time_scaling();
    Ok(plan)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;

    fn deg(v: f64) -> f64 {
        v.to_radians()
    }

    /// The K1 state of reference.json and the branch +1 maximum of κ at its pose.
    fn k1_to_m1() -> (Robot, State, State) {
        let robot = Robot::paper();
        let k1 = State::new(deg(-10.1), vec![deg(-9.6), deg(34.6), deg(-10.2)]);
        let m1 = State::new(
            deg(64.27800022640352),
            vec![deg(-80.63379286612823), deg(25.02030038504425), deg(-3.964507745319548)],
        );
        (robot, k1, m1)
    }

    fn pose_distance(a: Pose, b: Pose) -> f64 {
        (a.attitude - b.attitude).abs().max((a.x - b.x).abs()).max((a.y - b.y).abs())
    }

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

    #[test]
    fn paper_reconfiguration_closes_the_loop() {
        let (robot, k1, m1) = k1_to_m1();
        // The reference maximum is rounded to ~1e-9 rad: take the exact target pose from K1
        // by moving only θ3 so both states have the same end-effector attitude.
        let mut target = m1.clone();
        let phi_e: f64 = k1.base_attitude + k1.joints.iter().sum::<f64>();
        target.joints[2] = phi_e - target.base_attitude - target.joints[0] - target.joints[1];
        let plan = plan_reconfiguration(&robot, &k1, &target, &ReconfigOptions::default()).unwrap();
        assert!(plan.attitude_error() <= 1e-12, "{}", plan.attitude_error());

        // Independent check: the library's RK4/Simpson integrator along the same path.
        let check = robot.integrate_base_attitude(k1.base_attitude, &plan, 0.0, 1.0, 4000).unwrap();
        assert!(
            (check.base_attitude - target.base_attitude).abs() < 1e-11,
            "{:e}",
            check.base_attitude - target.base_attitude
        );
        assert!(check.momentum_residual < 1e-9 * 3e4);

        let samples = plan.sample(&robot, 1e-3);
        let last = samples.last().unwrap();
        assert_eq!(last.t, plan.duration());
        assert!(
            (last.state.base_attitude - target.base_attitude).abs() < 1e-12,
            "{:e}",
            last.state.base_attitude - target.base_attitude
        );
        // Loop closure: the pose after equals the pose before (both by direct kinematics).
        // The reference target is a rounded IK solution, so the closure is limited by how
        // well it reproduces the K1 pose; compare with that.
        let ik_mismatch = pose_distance(robot.pose(&target), robot.pose(&k1));
        let closure = pose_distance(robot.pose(&last.state), robot.pose(&k1));
        // A base-attitude error δ moves the end-effector by at most |r_e|·δ (|r_e| < 20 m).
        let attitude_miss = (last.state.base_attitude - target.base_attitude).abs();
        assert!(
            closure <= ik_mismatch + 20.0 * attitude_miss + 1e-13 && closure < 1e-10,
            "closure {closure:e}, ik {ik_mismatch:e}, attitude miss {attitude_miss:e}"
        );
        eprintln!(
            "K1→M1: duration {:.3} s, iterations {}, energy {:.4}, attitude error {:e}",
            plan.duration(),
            plan.iterations(),
            plan.energy(),
            plan.attitude_error()
        );
        // Rate limit respected everywhere, and reached (rate-optimal scaling).
        let limit = 50f64.to_radians();
        let peak =
            samples.iter().flat_map(|s| s.joint_rates.iter()).fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(peak <= limit * (1.0 + 1e-12) && peak >= limit * (1.0 - 1e-9), "peak {peak}");
        // The time law is exact: between any two samples (the last, partial interval too)
        // no joint moves faster on average than the limit allows.
        for w in samples.windows(2) {
            let dt = w[1].t - w[0].t;
            for (a, b) in w[0].state.joints.iter().zip(&w[1].state.joints) {
                assert!(
                    (b - a).abs() <= limit * dt * (1.0 + 1e-9),
                    "chord rate {} > limit",
                    (b - a).abs() / dt
                );
            }
        }
        // Uniform time steps, with the last one partial.
        for w in samples.windows(2).take(samples.len() - 2) {
            assert!((w[1].t - w[0].t - 1e-3).abs() < 1e-12);
        }
        // Duration: must beat the paper's 7.18 s for this reconfiguration.
        assert!(plan.duration() < 7.18, "duration {}", plan.duration());
        // Amplitude as the paper defines it (docs/paper-notes.md: 71.0° for RK4).
        assert!((plan.max_amplitude().to_degrees() - 71.03).abs() < 0.1);
    }

    #[test]
    fn solution_is_a_kkt_point_of_the_energy() {
        let (robot, k1, m1) = k1_to_m1();
        let plan = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
        // The constraint quadrature is converged: 16× more subintervals agree.
        let mut acc = 0.0;
        let (mut q, mut dq) = ([0.0; 3], [0.0; 3]);
        for_each_node(0.0, 1.0, 16 * solve_intervals(3), |s, w| {
            plan.joints(s, &mut q);
            plan.rates(s, &mut dq);
            acc += w * robot.attitude_slope(&q, &dq);
        });
        assert!((k1.base_attitude + acc - m1.base_attitude).abs() < 2e-12);
        // Gradient of g by central finite differences of the constraint itself.
        let n = 3;
        let a = plan.coeffs.clone();
        let mut scratch = vec![0.0; a.len()];
        let h = 1e-6;
        let fd: Vec<f64> = (0..a.len())
            .map(|i| {
                let (mut p, mut m) = (a.clone(), a.clone());
                p[i] += h;
                m[i] -= h;
                (constraint(
                    &robot,
                    &k1.joints,
                    &plan.delta,
                    &p,
                    3,
                    solve_intervals(3),
                    &mut scratch,
                ) - constraint(
                    &robot,
                    &k1.joints,
                    &plan.delta,
                    &m,
                    3,
                    solve_intervals(3),
                    &mut scratch,
                )) / (2.0 * h)
            })
            .collect();
        let mut exact = vec![0.0; a.len()];
        constraint(&robot, &k1.joints, &plan.delta, &a, 3, solve_intervals(3), &mut exact);
        for (x, y) in fd.iter().zip(&exact) {
            assert!((x - y).abs() < 1e-7, "gradient {x} vs {y}");
        }
        // KKT: W a ∥ ∇g (energy gradient parallel to the constraint gradient).
        let wa: Vec<f64> = (0..a.len()).map(|i| a[i] * ((i / n + 1) as f64 * PI).powi(2)).collect();
        let dot: f64 = wa.iter().zip(&fd).map(|(x, y)| x * y).sum();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cos = dot.abs() / (norm(&wa) * norm(&fd));
        assert!(cos > 1.0 - 1e-9, "cos = {cos}");
        // Any other path meeting the constraint costs more energy: perturb along the
        // constraint's tangent, then restore the constraint along ∇g.
        for i in 0..a.len() {
            let mut t = vec![0.0; a.len()];
            t[i] = 1.0;
            let proj: f64 = t.iter().zip(&fd).map(|(x, y)| x * y).sum::<f64>() / norm(&fd).powi(2);
            let mut b: Vec<f64> =
                t.iter().zip(&fd).zip(&a).map(|((x, y), z)| z + 0.05 * (x - proj * y)).collect();
            for _ in 0..30 {
                let mut gb = vec![0.0; a.len()];
                let r =
                    constraint(&robot, &k1.joints, &plan.delta, &b, 3, solve_intervals(3), &mut gb)
                        - (m1.base_attitude - k1.base_attitude);
                let gg: f64 = gb.iter().map(|x| x * x).sum();
                b.iter_mut().zip(&gb).for_each(|(x, g)| *x -= r * g / gg);
            }
            let other = Reconfiguration { coeffs: b, ..plan.clone() };
            assert!(other.energy() > plan.energy(), "perturbation {i} lowered the energy");
        }
    }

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
            path_curvature(&plan.delta, &plan.coeffs, plan.harmonics, st.s, &mut dd);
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

    #[test]
    fn trivial_and_bad_requests() {
        let (robot, k1, _) = k1_to_m1();
        let same = plan_reconfiguration(&robot, &k1, &k1, &ReconfigOptions::default()).unwrap();
        assert_eq!(same.duration(), 0.0);
        assert_eq!(same.sample(&robot, 1e-3).len(), 1);
        let bad = ReconfigOptions { max_joint_rate: 0.0, ..Default::default() };
        assert!(plan_reconfiguration(&robot, &k1, &k1, &bad).is_err());
        let short = State::new(0.0, vec![0.0, 0.0]);
        assert!(plan_reconfiguration(&robot, &k1, &short, &ReconfigOptions::default()).is_err());
    }
}
#[cfg(test)]
mod small_loop {
    use super::*;

    /// A tiny reconfiguration (1.5° of joint motion, 1.7° of base turn) met on a waypoint path:
    /// the base turn must come almost entirely from holonomy, which is second order in the
    /// coefficients, so Newton alone stalls; the solver must still converge.
    #[test]
    fn tiny_reconfiguration_converges() {
        let robot = Robot::paper();
        let start = State::new(
            1.0728030763104237,
            vec![-1.3944044594515521, 0.49673732216493716, -0.018086556681494944],
        );
        let target = State::new(
            1.1032471945699664,
            vec![-1.4202092115081824, 0.48808681860947023, -0.01407541932894052],
        );
        let plan =
            plan_reconfiguration(&robot, &start, &target, &ReconfigOptions::default()).unwrap();
        assert!(plan.attitude_error() <= 1e-12);
        let check =
            robot.integrate_base_attitude(start.base_attitude, &plan, 0.0, 1.0, 4000).unwrap();
        assert!((check.base_attitude - target.base_attitude).abs() < 1e-11);
    }
}
