//! How the planner treats singularities: [`Method`] and the options of each method, with
//! `Default` = the paper's values (Sec. 6) and their validation (one place: [`Method::validate`]).
//!
//! ```
//! use ffsr::planner::{Method, QsmOptions};
//! let qsm = Method::Qsm(QsmOptions { threshold: 0.04, ..Default::default() });
//! assert_eq!(qsm.threshold(), Some(0.04));
//! assert_eq!("qsm".parse::<Method>()?, Method::Qsm(QsmOptions::default()));
//! # Ok::<(), ffsr::Error>(())
//! ```

use super::MAX_RECONFIGURATIONS;
use crate::error::{Error, show_number};
use crate::reconfigure::TimeScaling;
pub use crate::redundancy::NullspaceOptions;
use std::fmt;

/// The paper's `κ0 = 0.05` (Sec. 6): the threshold of `dls`, `qsm` and `lookahead` by default,
/// and of the study.
pub const PAPER_KAPPA0: f64 = 0.05;
/// Largest blow-up rate of method `none`, °/s (the paper's is 1e4 °/s).
pub const MAX_BLOWUP_RATE_DEG_S: f64 = 1e8;
/// Accepted screening grid steps of `lookahead` over base attitudes, °.
pub const LOOKAHEAD_SCREEN_STEP_RANGE_DEG: (f64, f64) = (0.1, 10.0);
/// Accepted screening integration steps of `lookahead` and `feasible-attitudes`, s.
pub const SCREEN_DT_RANGE_S: (f64, f64) = (1e-4, 0.1);

/// How the planner treats singularities.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Plain RMRC (Eq. 20). Stops at the singular blow-up: `κ < kappa_floor` or any
    /// `|θ̇_i| > blowup_rate` (rad/s) or a non-finite rate; the plan is then incomplete with
    /// [`Plan::singular_at`](super::Plan::singular_at) set.
    None(NoneOptions),
    /// Damped least squares with the adaptive half-cosine damping of Eq. 40.
    Dls(DlsOptions),
    /// Quasi-self-motion (Sec. 5.3.2): when `κ < κ0` pause the path, move to a configuration of
    /// the current pose with more κ ([`QsmOptions::target`]: the paper's max-κ state, or the
    /// cheapest that keeps `κ ≥ κ0 + margin`) by a Basis-Algorithm reconfiguration, resume.
    Qsm(QsmOptions),
    /// Look-ahead quasi-self-motion: the motion along the given path is fixed by its start, so
    /// `κ` over the rest of the path is a function of the start on the fiber of `X_d(τ)` (base
    /// attitude and elbow branch). Before the motion starts the fiber of `X_d(0)` is screened by
    /// simulated tracking; if the current state's own future (at the plan's step) keeps
    /// `κ ≥ κ0` the path is just tracked, otherwise the robot reconfigures at `τ = 0` (a
    /// *preparatory* reconfiguration, [`Trigger::Preparatory`](super::Trigger::Preparatory)) to
    /// the cheapest start that clears the whole path (least reconfiguration time, then the
    /// largest margin). When no start clears it, the start that carries the path furthest is
    /// taken and every later trigger (the qsm triggers, with `κ < κ0` anticipated by one step)
    /// screens its own fiber the same way, so each pause goes as far as possible (see
    /// `planner/lookahead.rs`). The reconfigurations are qsm's (same solver, fallbacks, time
    /// laws). The plan returned is the better of this schedule and qsm's reactive one
    /// ([`super::reactive_alternative`], [`super::plan`]).
    Lookahead(LookaheadOptions),
    /// Exact tracking with the path clock slowed so that no joint rate exceeds the limit (the
    /// time-scaling strategy, the paper's refs. 27–28): the tracking law is integrated in path
    /// time `τ` and traversed by the fastest clock `τ̇ ≤ 1` under the declared limits (as the
    /// C¹ plans do, `planner/smooth.rs`). Near a singularity `|θ'(τ)| ~ 1/κ`, so the clock
    /// slows without bound and the added time grows; the plan stops with
    /// [`Stop::ClockStalled`](super::Stop::ClockStalled) where `κ < kappa_floor`.
    Timescale(TimescaleOptions),
    /// RMRC with the fixed-base manipulator Jacobian `J_m` in place of `J_g` (the paper's
    /// ref. 24): `θ̇ = J_m⁻¹ (Ẋ_d + K (X_d − X_e))` with `J_m = ∂X_e/∂θ` at fixed base
    /// (attitude row `1, 1, 1`; position rows `Σ_{i≥j} l_i (−sin φ_i, cos φ_i)` with the real
    /// link lengths `l_i`). The base still moves by the momentum constraint, so the end-effector
    /// leaves the path (tracking error; no guarantee), and `J_m` is singular where
    /// `det J_m = l1 l2 sin θ2 = 0` (the rates then diverge:
    /// [`Stop::Diverged`](super::Stop::Diverged)). It has no parameter.
    FixedBase,
    /// RMRC with the pseudo-inverse plus the null-space term that climbs κ (the gradient
    /// projection of [`crate::redundancy`]): `θ̇ = J⁺ v + (I − J⁺J) k ∇_θκ`, for a redundant
    /// arm (more joints than task coordinates). The term changes no task velocity and raises κ
    /// at the rate `k |(I − J⁺J) ∇_θκ|²`, so κ is pushed away from `κ0` while the path is
    /// tracked exactly. Without redundancy (three links on the pose task, two on the position
    /// task) it is plain RMRC.
    Nullspace(NullspaceOptions),
}

/// Options of [`Method::None`], plain RMRC. `Default`: the paper's `κ < 1e-3` or
/// `|θ̇| > 1e4 °/s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoneOptions {
    /// `κ` below which the plan stops as singular.
    pub kappa_floor: f64,
    /// Joint rate above which the plan stops as singular, rad/s (at most
    /// [`MAX_BLOWUP_RATE_DEG_S`]).
    pub blowup_rate: f64,
}

impl Default for NoneOptions {
    fn default() -> NoneOptions {
        NoneOptions { kappa_floor: 1e-3, blowup_rate: 1e4f64.to_radians() }
    }
}

/// Options of [`Method::Dls`]: the damping of Eq. 40,
/// `λ²_i = λ²_m,i · ½(1 + cos(π κ/κ0))` for `κ < κ0` and 0 above. `Default`: the paper's
/// `κ0 = 0.05`, `λ²_m = (1e-4, 0.05, 0.08)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsOptions {
    /// `κ0`, below which damping starts.
    pub threshold: f64,
    /// `λ²_m,i` for the rows `φ_e, x, y` (units of `J_g J_gᵀ`: rad², m², m²).
    pub max_damping: [f64; 3],
}

impl Default for DlsOptions {
    fn default() -> DlsOptions {
        DlsOptions { threshold: PAPER_KAPPA0, max_damping: [1e-4, 0.05, 0.08] }
    }
}

/// Which configuration of the trigger pose's fiber a `qsm` reconfiguration goes to.
///
/// The paper's rule is the max-κ configuration; its loop can be very large when the base
/// rotation it needs must come from joint loops (a heavy base), while a configuration a few
/// degrees of base attitude away already has ample κ. The other two rules weigh the cost:
/// the reconfiguration time under the plan's limits (the rate-limited duration of the solved
/// loop, its time law under the declared limits).
///
/// The spatial `qsm` ([`crate::spatial::SpatialQsmOptions`]) takes the same rules on the fiber
/// in SO(3), where `MaxKappa` is the largest κ within its bounded base-rotation radius (the
/// global maximum of a 6-DOF arm's fiber is out of reach) and `Nearest` is its default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Target {
    /// The max-κ configuration of the pose (the paper's, Sec. 5.3.2), fallbacks nearest first.
    #[default]
    MaxKappa,
    /// The cheapest reconfiguration (solved and timed under the plan's limits) whose result
    /// keeps `κ ≥ κ0 + margin` over the rest of the path (simulated tracking from the
    /// candidate), among the configurations of least amplitude and least straight-line attitude
    /// deficit with `κ ≥ κ0 + margin` and the max-κ one; when none of them does, the screened
    /// rule of [`Target::Lookahead`] (a near target that only postpones the trigger would pause
    /// again at once). See `planner/nearest.rs`.
    Nearest,
    /// The screened rule of [`Method::Lookahead`] at each trigger: the candidates that carry the
    /// path furthest (clear it, when some do), the cheapest of those.
    Lookahead,
}

/// qsm's target outside the paper's preset (scenario files, studies, the `--method` switch of
/// the command line): [`Target::Nearest`]. The paper's preset keeps [`Target::MaxKappa`]
/// ([`QsmOptions::default`], [`Method::paper`]).
pub const GENERAL_TARGET: Target = Target::Nearest;

impl Target {
    /// The spellings of the targets, as in scenario files and on the command line.
    pub const NAMES: [&'static str; 3] = ["max_kappa", "nearest", "lookahead"];

    /// `max_kappa`, `nearest` or `lookahead`.
    pub fn name(self) -> &'static str {
        match self {
            Target::MaxKappa => "max_kappa",
            Target::Nearest => "nearest",
            Target::Lookahead => "lookahead",
        }
    }
}

impl std::str::FromStr for Target {
    type Err = Error;

    /// A target by its name ([`Target::NAMES`]); the error names the bad value and the choices.
    fn from_str(name: &str) -> Result<Target, Error> {
        match name {
            "max_kappa" => Ok(Target::MaxKappa),
            "nearest" => Ok(Target::Nearest),
            "lookahead" => Ok(Target::Lookahead),
            other => Err(bad(
                "target",
                format!("must be one of {}, got '{other}'", Target::NAMES.join(", ")),
            )),
        }
    }
}

impl fmt::Display for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Margin above `κ0` of qsm's `nearest` and `lookahead` targets by default (as
/// [`LookaheadOptions::margin`]).
pub const QSM_TARGET_MARGIN: f64 = 0.02;

/// Options of [`Method::Qsm`]. `Default`: the paper's `κ0 = 0.05` and 1° max-κ grid, the
/// module's harmonics, at most 20 reconfigurations, the rate trigger on, rate-optimal time
/// scaling, the max-κ target ([`Target::MaxKappa`]; margin 0.02 for the other targets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QsmOptions {
    /// `κ0`: a reconfiguration starts when `κ < κ0`.
    pub threshold: f64,
    /// Grid step of the max-κ search over base attitudes, rad (from
    /// [`MIN_GRID_STEP`](crate::max_kappa::MIN_GRID_STEP) to π/4, the work budget).
    pub grid_step: f64,
    /// Number of sine harmonics of the reconfiguration path (`None`: the module default; at
    /// most [`HARMONICS_LIMIT`](crate::reconfigure::HARMONICS_LIMIT)).
    pub harmonics: Option<usize>,
    /// Upper bound on the number of reconfigurations (guards endless re-triggering; at most
    /// [`MAX_RECONFIGURATIONS`]).
    pub max_reconfigurations: usize,
    /// Also reconfigure when the next tracking step would take a joint rate above the
    /// joint-rate limit ([`PlanOptions::max_joint_rate`](super::PlanOptions::max_joint_rate))
    /// while `κ ≥ κ0`. The paper triggers on `κ` only; near `κ0` the RMRC rates grow like
    /// `1/κ` and on the paper path reach ≈ 51.4 °/s just before the third trigger, so with this
    /// on the limit holds on every phase.
    pub rate_trigger: bool,
    /// Time scaling of the reconfiguration path to the joint-rate limit. Default
    /// [`TimeScaling::RateOptimal`]: one joint at the limit throughout (7.9 s instead of
    /// 10.4 s of reconfiguration in total on the paper path with `Uniform`); both keep every
    /// sample interval's chord rate `|Δθ|/Δt` within the limit.
    pub time_scaling: TimeScaling,
    /// Which configuration of the pose a reconfiguration goes to ([`Target`]).
    pub target: Target,
    /// Margin above `κ0` that a [`Target::Nearest`] or [`Target::Lookahead`] target keeps
    /// (unused by [`Target::MaxKappa`]).
    pub margin: f64,
}

impl Default for QsmOptions {
    fn default() -> QsmOptions {
        QsmOptions {
            threshold: PAPER_KAPPA0,
            grid_step: 1f64.to_radians(),
            harmonics: None,
            max_reconfigurations: 20,
            rate_trigger: true,
            time_scaling: TimeScaling::RateOptimal,
            target: Target::MaxKappa,
            margin: QSM_TARGET_MARGIN,
        }
    }
}

/// Options of [`Method::Lookahead`]. `Default`: `κ0 = 0.05`, margin 0.02, a 1° screening grid
/// integrated at 10 ms, the module's harmonics, at most 20 reconfigurations, rate-optimal time
/// scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LookaheadOptions {
    /// `κ0`.
    pub threshold: f64,
    /// Margin above `κ0` that a screened start's whole future must keep to count as
    /// clearing the path (`min(margin, ½(best − κ0))` when no start keeps the full margin;
    /// the current state, simulated at the plan's own step, needs none).
    pub margin: f64,
    /// Grid step of the screening over base attitudes (both branches), rad (within
    /// [`LOOKAHEAD_SCREEN_STEP_RANGE_DEG`]).
    pub screen_step: f64,
    /// Integration step of the screening simulations, s (the plan's step when coarser; the
    /// plan itself runs at its own step; within [`SCREEN_DT_RANGE_S`]).
    pub screen_dt: f64,
    /// As [`QsmOptions::harmonics`].
    pub harmonics: Option<usize>,
    /// Upper bound on the number of reconfigurations, the preparatory one included.
    pub max_reconfigurations: usize,
    /// As [`QsmOptions::time_scaling`].
    pub time_scaling: TimeScaling,
}

impl Default for LookaheadOptions {
    fn default() -> LookaheadOptions {
        LookaheadOptions {
            threshold: PAPER_KAPPA0,
            margin: 0.02,
            screen_step: 1f64.to_radians(),
            screen_dt: 0.01,
            harmonics: None,
            max_reconfigurations: 20,
            time_scaling: TimeScaling::RateOptimal,
        }
    }
}

/// Options of [`Method::Timescale`]. `Default`: the clock stalls at `κ < 1e-3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimescaleOptions {
    /// `κ` below which the clock is taken to have stalled (the singularity).
    pub kappa_floor: f64,
}

impl Default for TimescaleOptions {
    fn default() -> TimescaleOptions {
        TimescaleOptions { kappa_floor: 1e-3 }
    }
}

impl std::str::FromStr for Method {
    type Err = Error;

    /// A method by name with the paper's parameters ([`Method::paper`]).
    fn from_str(name: &str) -> Result<Method, Error> {
        Method::paper(name).ok_or_else(|| Error::InvalidArgument {
            what: format!("unknown method '{name}' (expected {})", Method::NAMES.join(", ")),
        })
    }
}

/// The method's name ([`Method::name`]).
impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An [`Error::InvalidParameter`] for `method.{field}`.
fn bad(field: &str, message: String) -> Error {
    Error::InvalidParameter { field: format!("method.{field}"), message }
}

fn positive(field: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, format!("must be a finite number > 0, got {}", show_number(v))))
    }
}

fn harmonics(h: Option<usize>) -> Result<(), Error> {
    let max_h = crate::reconfigure::HARMONICS_LIMIT;
    match h {
        Some(h) if !(1..=max_h).contains(&h) => {
            Err(bad("harmonics", format!("must be in [1, {max_h}], got {h}")))
        }
        _ => Ok(()),
    }
}

fn max_reconfigurations(n: usize) -> Result<(), Error> {
    if (1..=MAX_RECONFIGURATIONS).contains(&n) {
        Ok(())
    } else {
        Err(bad("max_reconfigurations", format!("must be in [1, {MAX_RECONFIGURATIONS}], got {n}")))
    }
}

impl NoneOptions {
    /// Checks the ranges: both numbers finite and > 0, the blow-up rate at most
    /// [`MAX_BLOWUP_RATE_DEG_S`] (so a step moves the joints by a finite amount). Errors name
    /// `method.kappa_floor` / `method.blowup_rate` (the rate in °/s).
    pub fn validate(&self) -> Result<(), Error> {
        positive("kappa_floor", self.kappa_floor)?;
        let deg = self.blowup_rate.to_degrees();
        if !(deg.is_finite() && deg > 0.0) {
            return Err(bad(
                "blowup_rate",
                format!("must be a finite number > 0 °/s, got {} °/s", show_number(deg)),
            ));
        }
        if deg > MAX_BLOWUP_RATE_DEG_S {
            return Err(bad(
                "blowup_rate",
                format!(
                    "must be at most {MAX_BLOWUP_RATE_DEG_S:e} °/s, got {} °/s",
                    show_number(deg)
                ),
            ));
        }
        Ok(())
    }
}

impl DlsOptions {
    /// Checks `κ0 > 0` and every `λ²_m,i ≥ 0` finite (errors name `method.threshold`,
    /// `method.max_damping[i]`, 1-based).
    pub fn validate(&self) -> Result<(), Error> {
        positive("threshold", self.threshold)?;
        for (i, d) in self.max_damping.iter().enumerate() {
            if !(d.is_finite() && *d >= 0.0) {
                return Err(bad(
                    &format!("max_damping[{}]", i + 1),
                    format!("must be a finite number >= 0, got {}", show_number(*d)),
                ));
            }
        }
        Ok(())
    }
}

impl QsmOptions {
    /// Checks `κ0 > 0`, the grid step within `[MIN_GRID_STEP, 45°]` (the work budget), the
    /// harmonics within `[1, HARMONICS_LIMIT]` and the reconfigurations within
    /// `[1, MAX_RECONFIGURATIONS]` (errors name `method.threshold`, `method.grid_step`, …; the
    /// grid step in degrees).
    pub fn validate(&self) -> Result<(), Error> {
        positive("threshold", self.threshold)?;
        let min_grid = crate::max_kappa::MIN_GRID_STEP;
        let g = self.grid_step;
        if !(g.is_finite() && g >= min_grid * (1.0 - 1e-9) && g <= std::f64::consts::FRAC_PI_4) {
            return Err(bad(
                "grid_step",
                format!(
                    "must be in [{}°, 45°] (the work budget), got {}°",
                    min_grid.to_degrees(),
                    show_number(g.to_degrees())
                ),
            ));
        }
        let margin = self.margin;
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(bad(
                "margin",
                format!("must be a finite number >= 0, got {}", show_number(margin)),
            ));
        }
        harmonics(self.harmonics)?;
        max_reconfigurations(self.max_reconfigurations)
    }
}

impl LookaheadOptions {
    /// Checks `κ0 > 0`, `margin ≥ 0`, the screening step within
    /// [`LOOKAHEAD_SCREEN_STEP_RANGE_DEG`] and its integration step within
    /// [`SCREEN_DT_RANGE_S`] (the work budget), harmonics and reconfigurations as
    /// [`QsmOptions::validate`] (errors name `method.margin`, `method.screen_step` in degrees, …).
    pub fn validate(&self) -> Result<(), Error> {
        positive("threshold", self.threshold)?;
        let margin = self.margin;
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(bad(
                "margin",
                format!("must be a finite number >= 0, got {}", show_number(margin)),
            ));
        }
        let (s0, s1) = LOOKAHEAD_SCREEN_STEP_RANGE_DEG;
        let deg = self.screen_step.to_degrees();
        if !(deg.is_finite() && deg >= s0 * (1.0 - 1e-9) && deg <= s1 * (1.0 + 1e-9)) {
            return Err(bad(
                "screen_step",
                format!("must be in [{s0}°, {s1}°] (the work budget), got {}°", show_number(deg)),
            ));
        }
        let (d0, d1) = SCREEN_DT_RANGE_S;
        let dt = self.screen_dt;
        if !(dt.is_finite() && dt >= d0 && dt <= d1) {
            return Err(bad(
                "screen_dt",
                format!("must be in [{d0}, {d1}] s, got {}", show_number(dt)),
            ));
        }
        harmonics(self.harmonics)?;
        max_reconfigurations(self.max_reconfigurations)
    }
}

impl TimescaleOptions {
    /// Checks `kappa_floor > 0` (errors name `method.kappa_floor`).
    pub fn validate(&self) -> Result<(), Error> {
        positive("kappa_floor", self.kappa_floor)
    }
}

impl Method {
    /// The method names accepted by [`Method::paper`].
    pub const NAMES: [&'static str; 7] =
        ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase", "nullspace"];

    /// `none`, `dls`, `qsm`, `lookahead`, `timescale`, `fixedbase` or `nullspace`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::None(_) => "none",
            Method::Dls(_) => "dls",
            Method::Qsm(_) => "qsm",
            Method::Lookahead(_) => "lookahead",
            Method::Timescale(_) => "timescale",
            Method::FixedBase => "fixedbase",
            Method::Nullspace(_) => "nullspace",
        }
    }

    /// The method with the paper's parameters (Sec. 6), the `Default` of its options: `none`
    /// stops at κ < 1e-3 or |θ̇| > 1e4 °/s; `dls` κ0 = 0.05, λ²_m = (1e-4, 0.05, 0.08); `qsm`
    /// κ0 = 0.05, 1° grid, at most 20 reconfigurations; `lookahead` κ0 = 0.05, margin 0.02, a 1°
    /// screening grid integrated at 10 ms, at most 20 reconfigurations; `timescale` stalls at
    /// κ < 1e-3; `fixedbase` has no parameter; `nullspace` (not in the paper) gain 1,
    /// κ0 = 0.05, climbing always ([`NullspaceOptions::default`]).
    pub fn paper(name: &str) -> Option<Method> {
        match name {
            "none" => Some(Method::None(NoneOptions::default())),
            "dls" => Some(Method::Dls(DlsOptions::default())),
            "qsm" => Some(Method::Qsm(QsmOptions::default())),
            "lookahead" => Some(Method::Lookahead(LookaheadOptions::default())),
            "timescale" => Some(Method::Timescale(TimescaleOptions::default())),
            "fixedbase" => Some(Method::FixedBase),
            "nullspace" => Some(Method::Nullspace(NullspaceOptions::default())),
            _ => None,
        }
    }

    /// The method with the defaults for any scenario other than the paper's preset: the
    /// [`Method::paper`] parameters with qsm's target [`GENERAL_TARGET`] (`nearest`). Scenario
    /// files, study cases and the command line's method switch use it.
    pub fn general(name: &str) -> Option<Method> {
        let mut m = Method::paper(name)?;
        if let Method::Qsm(o) = &mut m {
            o.target = GENERAL_TARGET;
        }
        Some(m)
    }

    /// `κ0` of `dls`, `qsm`, `lookahead` and `nullspace`.
    pub fn threshold(&self) -> Option<f64> {
        match self {
            Method::None(_) | Method::Timescale(_) | Method::FixedBase => None,
            Method::Dls(o) => Some(o.threshold),
            Method::Qsm(o) => Some(o.threshold),
            Method::Lookahead(o) => Some(o.threshold),
            Method::Nullspace(o) => Some(o.threshold),
        }
    }

    /// Whether the method reconfigures (`qsm`, `lookahead`).
    pub fn reconfigures(&self) -> bool {
        matches!(self, Method::Qsm(_) | Method::Lookahead(_))
    }

    /// Checks the method's options (the `validate` of each options type); errors are
    /// [`Error::InvalidParameter`] naming `method.<field>`. [`Scenario::validate`](super::Scenario::validate)
    /// and [`plan`](super::plan) call it.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            Method::None(o) => o.validate(),
            Method::Dls(o) => o.validate(),
            Method::Qsm(o) => o.validate(),
            Method::Lookahead(o) => o.validate(),
            Method::Timescale(o) => o.validate(),
            Method::FixedBase => Ok(()),
            Method::Nullspace(o) => o.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_methods_by_name() {
        for name in Method::NAMES {
            let m: Method = name.parse().unwrap();
            assert_eq!(m.name(), name);
            assert_eq!(m.to_string(), name);
            m.validate().unwrap();
        }
        assert_eq!(Method::paper("dls"), Some(Method::Dls(DlsOptions::default())));
        let e = "magic".parse::<Method>().unwrap_err().to_string();
        assert!(e.contains("unknown method 'magic'") && e.contains("fixedbase"), "{e}");
    }

    #[test]
    fn validation_names_the_field() {
        let msg = |m: Method| m.validate().unwrap_err().to_string();
        let e = msg(Method::Qsm(QsmOptions { threshold: 0.0, ..Default::default() }));
        assert_eq!(e, "method.threshold must be a finite number > 0, got 0");
        let e = msg(Method::Qsm(QsmOptions { grid_step: 1e-9, ..Default::default() }));
        assert!(e.starts_with("method.grid_step must be in ["), "{e}");
        let e = msg(Method::Qsm(QsmOptions { harmonics: Some(0), ..Default::default() }));
        assert!(e.starts_with("method.harmonics must be in [1, "), "{e}");
        let e = msg(Method::Lookahead(LookaheadOptions {
            max_reconfigurations: MAX_RECONFIGURATIONS + 1,
            ..Default::default()
        }));
        assert!(e.starts_with("method.max_reconfigurations must be in [1, 1000]"), "{e}");
        let e = msg(Method::Lookahead(LookaheadOptions { margin: -1.0, ..Default::default() }));
        assert_eq!(e, "method.margin must be a finite number >= 0, got -1");
        let e = msg(Method::Dls(DlsOptions {
            max_damping: [0.0, f64::NAN, 0.0],
            ..Default::default()
        }));
        assert_eq!(e, "method.max_damping[2] must be a finite number >= 0, got NaN");
        let e = msg(Method::None(NoneOptions { blowup_rate: 1e12, ..Default::default() }));
        assert!(e.starts_with("method.blowup_rate must be at most 1e8 °/s"), "{e}");
        let e = msg(Method::Timescale(TimescaleOptions { kappa_floor: -1.0 }));
        assert_eq!(e, "method.kappa_floor must be a finite number > 0, got -1");
    }
}
