//! Duration against excursion bound for one reconfiguration ([`excursion_tradeoff`]).
//!
//! A tighter bound on the end-effector's excursion (how far it may leave its trigger pose
//! while the joints reconfigure) makes the loop smaller, and a smaller loop turns the base less
//! per unit of joint motion, so the reconfiguration takes longer — until no loop, or chain of
//! loops, within the bound is found ([`crate::reconfigure::plan_bounded`]). The tradeoff is
//! measured on the scenario's first qsm reconfiguration: its trigger state and target (the
//! max-κ configuration, or the fallback the unbounded plan reached), timed by the time law the
//! plan would use (the scenario's joint-rate, acceleration, torque and base-rate limits).

use super::{Method, QsmOptions, ReconfigReport, Scenario, qsm};
use crate::error::Error;
use crate::reconfigure::{
    BoundedOptions, Excursion, ExcursionBound, ReconfigOptions, Reconfiguration, plan_bounded,
};

/// Accepted [`TradeoffOptions::points`] (the bounded solves are the work: each is up to
/// [`crate::reconfigure::excursion::MAX_PIECE_SOLVES`] excursion solves).
pub const TRADEOFF_POINTS_RANGE: (usize, usize) = (2, 40);
/// Accepted [`TradeoffOptions::refine`] (bisection steps below the last bound met).
pub const TRADEOFF_REFINE_RANGE: (usize, usize) = (0, 8);

/// Settings of [`excursion_tradeoff`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradeoffOptions {
    /// Most bounds tried on the geometric sequence, unbounded excluded.
    pub points: usize,
    /// Ratio of consecutive bounds of the sequence, in (0, 1).
    pub ratio: f64,
    /// Bisection steps (in the logarithm of the bound) between the last bound met and the
    /// first one missed.
    pub refine: usize,
}

impl Default for TradeoffOptions {
    /// 16 bounds, each 0.8 of the last, 3 bisection steps.
    fn default() -> TradeoffOptions {
        TradeoffOptions { points: 16, ratio: 0.8, refine: 3 }
    }
}

/// One bound of the tradeoff.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffPoint {
    /// The bound (both `None`: the unbounded reconfiguration).
    pub bound: ExcursionBound,
    /// The reconfiguration within the bound, if one was found.
    pub found: Option<TradeoffFound>,
}

/// A reconfiguration within a [`TradeoffPoint`]'s bound.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffFound {
    /// Under the scenario's time law, s.
    pub duration: f64,
    /// Over the whole path ([`crate::reconfigure::path_excursion`]), m and rad.
    pub excursion: Excursion,
    /// Loops of the chain.
    pub pieces: usize,
}

/// The tradeoff of one reconfiguration.
#[derive(Debug, Clone, PartialEq)]
pub struct Tradeoff {
    /// The scenario's first reconfiguration, planned without an excursion bound.
    pub first: ReconfigReport,
    /// The unbounded point first, then decreasing bounds; the bisection points in the order
    /// they were tried.
    pub points: Vec<TradeoffPoint>,
}

impl Tradeoff {
    /// The smallest bound met (the unbounded point if none was).
    pub fn smallest_met(&self) -> &TradeoffPoint {
        self.points
            .iter()
            .filter(|p| p.found.is_some() && p.bound.is_bounded())
            .min_by(|a, b| scale_of(&a.bound).total_cmp(&scale_of(&b.bound)))
            .unwrap_or(&self.points[0])
    }
}

/// A bound's size for ordering: its position bound, else its attitude bound.
fn scale_of(b: &ExcursionBound) -> f64 {
    b.position.or(b.attitude).unwrap_or(f64::INFINITY)
}

/// The tradeoff for `scenario`'s first qsm reconfiguration (the scenario's method when it is
/// qsm, else the paper's qsm on the same scenario).
///
/// The first reconfiguration comes from the scenario's plan without its excursion bound (and
/// at most one reconfiguration). The bounds shrink from the unbounded excursion `E0` by
/// `ratio` per point: `b_k = c · ratio^k` with `c` the scenario's declared bound direction
/// (`(excursion_m, excursion_rad)` scaled so its larger component ratio to `E0` is 1, or `E0`
/// itself when the scenario declares no bound; only the declared components when it declares
/// one), until the first bound no loop meets, then `refine` bisections between it and the last
/// bound met. Each bound is [`plan_bounded`] from the trigger state to the same target.
///
/// Errors: options out of their ranges, a plan that fails before its first reconfiguration or
/// has none (the error names it).
pub fn excursion_tradeoff(scenario: &Scenario, opts: &TradeoffOptions) -> Result<Tradeoff, Error> {
    let (lo, hi) = TRADEOFF_POINTS_RANGE;
    if !(lo..=hi).contains(&opts.points) {
        return Err(Error::InvalidParameter {
            field: "points".into(),
            message: format!("must be in [{lo}, {hi}], got {}", opts.points),
        });
    }
    let (lo, hi) = TRADEOFF_REFINE_RANGE;
    if !(lo..=hi).contains(&opts.refine) {
        return Err(Error::InvalidParameter {
            field: "refine".into(),
            message: format!("must be in [{lo}, {hi}], got {}", opts.refine),
        });
    }
    if !(opts.ratio > 0.0 && opts.ratio < 1.0) {
        return Err(Error::InvalidParameter {
            field: "ratio".into(),
            message: format!("must be in (0, 1), got {}", opts.ratio),
        });
    }
    let mut s = scenario.clone();
    if s.method.name() != "qsm" {
        s.method = Method::paper("qsm").expect("qsm is a method");
    }
    let declared = ExcursionBound {
        position: s.options.limits.excursion_m,
        attitude: s.options.limits.excursion_rad,
    };
    s.options.limits.excursion_m = None;
    s.options.limits.excursion_rad = None;
    let Method::Qsm(QsmOptions { ref mut max_reconfigurations, harmonics, time_scaling, .. }) =
        s.method
    else {
        unreachable!("qsm")
    };
    *max_reconfigurations = 1;
    let plan = s.run()?;
    let Some(first) = plan.reconfigurations.first().cloned() else {
        return Err(Error::InvalidArgument {
            what: match plan.stop_reason() {
                Some(why) => format!("the qsm plan stops before any reconfiguration: {why}"),
                None => "the qsm plan needs no reconfiguration: there is no tradeoff".into(),
            },
        });
    };
    let robot = &s.robot;
    let mut ro = ReconfigOptions {
        max_joint_rate: s.options.max_joint_rate,
        time_scaling,
        ..ReconfigOptions::default()
    };
    if let Some(h) = harmonics {
        ro.harmonics = h;
        ro.grow_harmonics = false;
    }
    let timing = |rec: &Reconfiguration| {
        Ok(qsm::time_law(robot, &s.options, rec)?.map_or(rec.duration(), |l| l.duration()))
    };
    let solve = |bound: ExcursionBound| -> Result<TradeoffPoint, Error> {
        let found = match plan_bounded(
            robot,
            &first.start,
            &first.end,
            &ro,
            &BoundedOptions::new(bound),
            &timing,
        ) {
            Ok(chain) => Some(TradeoffFound {
                duration: chain.duration,
                excursion: chain.excursion,
                pieces: chain.pieces.len(),
            }),
            // The unbounded path itself failing is a solver failure, not a bound missed.
            Err(u) if !bound.is_bounded() => {
                return Err(u.cause.unwrap_or(Error::NoConvergence {
                    what: "the unbounded reconfiguration".into(),
                }));
            }
            Err(_) => None,
        };
        Ok(TradeoffPoint { bound, found })
    };
    let free = solve(ExcursionBound::default())?;
    let e0 = free.found.as_ref().map(|f| f.excursion).expect("the unbounded point is found");
    // The direction of the bounds, scaled to the unbounded excursion.
    let direction = if declared.is_bounded() {
        let r = Excursion {
            position: declared.position.map_or(0.0, |b| e0.position / b),
            attitude: declared.attitude.map_or(0.0, |b| e0.attitude / b),
        };
        declared.scaled(r.position.max(r.attitude))
    } else {
        ExcursionBound { position: Some(e0.position), attitude: Some(e0.attitude) }
    };
    let mut points = vec![free];
    let (mut met, mut missed) = (0.0f64, None);
    for k in 1..=opts.points {
        let f = opts.ratio.powi(k as i32);
        let p = solve(direction.scaled(f))?;
        let ok = p.found.is_some();
        points.push(p);
        if ok {
            met = f;
        } else {
            missed = Some(f);
            break;
        }
    }
    if let Some(mut miss) = missed {
        // Bisection in log(f) between the last factor met and the first missed.
        let mut hit = if met > 0.0 { met } else { 1.0 };
        for _ in 0..opts.refine {
            let f = (hit * miss).sqrt();
            let p = solve(direction.scaled(f))?;
            if p.found.is_some() {
                hit = f;
            } else {
                miss = f;
            }
            points.push(p);
        }
    }
    Ok(Tradeoff { first, points })
}
