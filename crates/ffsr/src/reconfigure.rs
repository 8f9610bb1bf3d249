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
use crate::model::Robot;
use crate::quadrature::ChebIntegral;
use solver::{Solve, solve_growing, wanted_change};
use std::f64::consts::PI;

pub mod bound;
pub mod excursion;
mod harmonic;
mod min_time;
mod sampling;
mod solver;
mod timing;
pub use bound::{
    LATTICE_STEP_RANGE, LIFT_RANGES_RANGE, MAX_LATTICE_CELLS, MAX_LATTICE_RANGES, MAX_LATTICE_WORK,
    MinTime, MinTimeOptions, min_reconfiguration_time,
};
pub use excursion::{
    BoundedOptions, BoundedReconfiguration, Excursion, ExcursionBound, Unmet, minimise_excursion,
    path_excursion, plan_bounded,
};
pub use min_time::{MIN_ACCEL_TIME_HARMONICS, MIN_TIME_HARMONICS, Timing};
pub use sampling::{JointMotion, ReconfigSample};
pub use solver::{HARMONICS_SCHEDULE, MAX_SOLVE_HARMONICS, WORK_BUDGET};
pub use timing::{NEGLIGIBLE_PATH, TIME_LAW_INTERVALS};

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
    /// Reshape the solved path for the least duration under the rate limit (rate-optimal time
    /// scaling only) with at most this many quadrature subintervals (8 nodes each, as
    /// `work_budget`): the minimum-energy path is the start of a descent of
    /// `∫ max_i |θ_i'| ds / ω` on the constraint surface (`reconfigure/min_time.rs`), kept when
    /// shorter; with a time law to judge it ([`plan_reconfiguration_timed`]) the rest of this
    /// work goes to a descent of that law's own duration, each law evaluation counted as its
    /// cost in subintervals. Default 0: no reshaping (the paper's minimum-energy path).
    pub min_time_work: usize,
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
            min_time_work: 0,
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
    plan_reconfiguration_timed(robot, start, target, opts, None)
}

/// [`plan_reconfiguration`] whose least-time reshaping ([`ReconfigOptions::min_time_work`])
/// keeps, of the energy solution and the points its descent reaches, the one `timing` times
/// shortest (the duration on the plan's time law under an acceleration or torque limit, which
/// the rate-limited objective does not see); `None`: the descent's end when its rate-optimal
/// duration is shorter.
pub fn plan_reconfiguration_timed(
    robot: &Robot,
    start: &State,
    target: &State,
    opts: &ReconfigOptions,
    timing: Option<Timing>,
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
    if opts.min_time_work > 0 {
        plan.reshape_min_time(robot, wanted_change(start, target), opts, timing);
    }
    Ok(plan)
}

/// Subintervals (8 Gauss–Legendre nodes each) of [`straight_line_deficit`]'s quadrature.
const DEFICIT_INTERVALS: usize = 8;

/// The base rotation joint loops must add to reach `target` from `start`, rad: the wanted
/// change minus what the straight joint motion gives,
/// `D = (φ0* − φ0ˢ) − ∫₀¹ F(θˢ + sΔ)·Δ ds`, `Δ = θ* − θˢ`, `F = −I_θ/I_ω` (Eq. 45). A
/// reconfiguration with `D = 0` is the straight line itself; the larger `|D|`, the larger the
/// loops (their holonomy is the curl of `F` over the area they enclose). Composite
/// Gauss–Legendre, exact to ~1e-15 for the smooth integrand.
///
/// Errors: invalid states (joint count, non-finite values).
pub fn straight_line_deficit(robot: &Robot, start: &State, target: &State) -> Result<f64, Error> {
    robot.check_state(start)?;
    robot.check_state(target)?;
    let delta: Vec<f64> = target.joints.iter().zip(&start.joints).map(|(b, a)| b - a).collect();
    let mut q = start.joints.clone();
    let mut turn = 0.0;
    crate::quadrature::for_each_node(0.0, 1.0, DEFICIT_INTERVALS, |s, w| {
        for ((qi, a), d) in q.iter_mut().zip(&start.joints).zip(&delta) {
            *qi = a + s * d;
        }
        turn += w * robot.attitude_slope(&q, &delta);
    });
    Ok(wanted_change(start, target) - turn)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;

    pub(super) fn deg(v: f64) -> f64 {
        v.to_radians()
    }

    /// The K1 state of reference.json and the branch +1 maximum of κ at its pose.
    pub(super) fn k1_to_m1() -> (Robot, State, State) {
        let robot = Robot::paper();
        let k1 = State::new(deg(-10.1), vec![deg(-9.6), deg(34.6), deg(-10.2)]);
        let m1 = State::new(
            deg(64.27800022640352),
            vec![deg(-80.63379286612823), deg(25.02030038504425), deg(-3.964507745319548)],
        );
        (robot, k1, m1)
    }

    pub(super) fn pose_distance(a: Pose, b: Pose) -> f64 {
        (a.attitude - b.attitude).abs().max((a.x - b.x).abs()).max((a.y - b.y).abs())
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

    /// The least-time reshaping of K1 → M1: shorter than the minimum-energy path, the end
    /// attitude still met (re-integrated by the library's independent RK4/Simpson integrator),
    /// and the rate limit kept on every sample chord.
    #[test]
    fn least_time_reshaping_is_shorter_and_still_closes_the_loop() {
        let (robot, k1, m1) = k1_to_m1();
        let energy = plan_reconfiguration(&robot, &k1, &m1, &ReconfigOptions::default()).unwrap();
        let opts = ReconfigOptions { min_time_work: WORK_BUDGET / 8, ..Default::default() };
        let fast = plan_reconfiguration(&robot, &k1, &m1, &opts).unwrap();
        assert!(fast.harmonics() >= MIN_TIME_HARMONICS);
        assert!(
            fast.duration() < 0.95 * energy.duration(),
            "{} vs {}",
            fast.duration(),
            energy.duration()
        );
        // No path can beat the largest joint travel at the limit (θ1 moves 71°).
        assert!(fast.duration() > fast.max_amplitude() / opts.max_joint_rate);
        assert!(fast.attitude_error() <= 1e-12, "{:e}", fast.attitude_error());
        let check = robot.integrate_base_attitude(k1.base_attitude, &fast, 0.0, 1.0, 8000).unwrap();
        assert!(
            (check.base_attitude - m1.base_attitude).abs() < 1e-10,
            "{:e}",
            check.base_attitude - m1.base_attitude
        );
        let samples = fast.sample(&robot, 1e-3);
        let limit = opts.max_joint_rate;
        for w in samples.windows(2) {
            let dt = w[1].t - w[0].t;
            for (a, b) in w[0].state.joints.iter().zip(&w[1].state.joints) {
                assert!((b - a).abs() <= limit * dt * (1.0 + 1e-9));
            }
        }
        eprintln!(
            "K1→M1: energy path {:.3} s, least-time {:.3} s",
            energy.duration(),
            fast.duration()
        );
    }

    #[test]
    fn straight_line_deficit_matches_a_trapezoid_of_the_momentum_row() {
        let (robot, k1, m1) = k1_to_m1();
        let d = straight_line_deficit(&robot, &k1, &m1).unwrap();
        // Independently: F = −I_θ/I_ω from the momentum row, trapezoid rule on 20000 panels.
        let n = 20_000;
        let delta: Vec<f64> = m1.joints.iter().zip(&k1.joints).map(|(b, a)| b - a).collect();
        let slope = |s: f64| {
            let q = k1.joints.iter().zip(&delta).map(|(a, d)| a + s * d).collect();
            let row = robot.momentum_row(&State::new(0.0, q));
            -row.joints.iter().zip(&delta).map(|(j, d)| j * d).sum::<f64>() / row.base
        };
        let mut turn = 0.5 * (slope(0.0) + slope(1.0));
        for i in 1..n {
            turn += slope(i as f64 / n as f64);
        }
        turn /= n as f64;
        let expect = m1.base_attitude - k1.base_attitude - turn;
        assert!((d - expect).abs() < 1e-8, "{d} vs {expect}");
        // The reconfiguration-facts value: about 1° must come from loops (0.0174 rad).
        assert!((d.abs() - 0.0174).abs() < 2e-3, "{d}");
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

    /// A reconfiguration shorter than ω_max/f64::MAX (one subnormal joint step, as the plan
    /// fuzzer met at a trigger already at its best configuration): its path speed is
    /// subnormal, so `ṡ = ω_max/σ` overflows. Its samples and exact motion must still carry
    /// finite rates, the fastest joint at the limit, under both time scalings.
    #[test]
    fn a_reconfiguration_of_subnormal_length_has_finite_rates() {
        let robot = Robot::paper();
        let start = State::new(0.0, vec![-0.17, 0.6, 2.3031e-319]);
        let target = State::new(0.0, vec![-0.17, 0.6, 0.0]);
        for time_scaling in [TimeScaling::RateOptimal, TimeScaling::Uniform] {
            let opts = ReconfigOptions { time_scaling, ..ReconfigOptions::default() };
            let w = opts.max_joint_rate;
            let plan = plan_reconfiguration(&robot, &start, &target, &opts).unwrap();
            assert!(plan.duration() > 0.0 && plan.duration() < 1e-300, "{:e}", plan.duration());
            let samples = plan.sample(&robot, 1e-3);
            assert!(samples.len() >= 2);
            for s in &samples {
                assert!(s.joint_rates.iter().all(|v| v.is_finite()), "{time_scaling:?} {s:?}");
                let fastest = s.joint_rates.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!((fastest - w).abs() <= 1e-3 * w, "{time_scaling:?}: {fastest} vs {w}");
            }
            let m = plan.motion_at(0.0);
            assert!(m.rates.iter().all(|v| v.is_finite()), "{time_scaling:?} {m:?}");
            assert!(m.accelerations.iter().all(|a| !a.is_nan()), "{time_scaling:?} {m:?}");
        }
    }

    /// The phase-plane law of a path far shorter than one ulp of its angles: below
    /// [`NEGLIGIBLE_PATH`] it takes no time (`ṡ² ≈ ω²/|θ'|²` would overflow); just above it, a
    /// law of positive, finite duration. Either way the samples carry finite rates within the
    /// limit, under each declared limit alone and all together, free or resting ends.
    #[test]
    fn the_time_law_of_a_negligible_path_is_finite() {
        use crate::timelaw::{Boundary, Bounds};
        let robot = Robot::paper();
        let w = 50f64.to_radians();
        let all = Bounds {
            joint_rate: w,
            joint_accel: Some(100f64.to_radians()),
            joint_torque: Some(vec![10.0; 3]),
            base_rate: Some(40f64.to_radians()),
        };
        let only = |f: fn(&mut Bounds)| {
            let mut b = Bounds { joint_accel: None, joint_torque: None, base_rate: None, ..all };
            f(&mut b);
            b
        };
        let cases = [
            only(|b| b.joint_accel = Some(100f64.to_radians())),
            only(|b| b.joint_torque = Some(vec![10.0; 3])),
            only(|b| b.base_rate = Some(40f64.to_radians())),
            all.clone(),
        ];
        let target = State::new(0.0, vec![-0.17, 0.6, 0.0]);
        for step in [2.3031e-319, 1e-120, 1e-90] {
            let start = State::new(0.0, vec![-0.17, 0.6, step]);
            let opts = ReconfigOptions { max_joint_rate: w, ..ReconfigOptions::default() };
            let plan = plan_reconfiguration(&robot, &start, &target, &opts).unwrap();
            for bounds in &cases {
                for ends in [Boundary::Free, Boundary::Rest] {
                    let law = plan.time_optimal(&robot, bounds, 64, ends, ends).unwrap();
                    let d = law.duration();
                    assert!(
                        d.is_finite() && (d > 0.0) == (step > NEGLIGIBLE_PATH),
                        "{step:e}: {d:e}"
                    );
                    for s in plan.sample_law(&robot, &law, 1e-3) {
                        let ok = s.joint_rates.iter().all(|v| v.is_finite() && v.abs() <= w);
                        assert!(ok, "{step:e} {bounds:?} {ends:?}: {s:?}");
                    }
                }
            }
        }
    }
}
