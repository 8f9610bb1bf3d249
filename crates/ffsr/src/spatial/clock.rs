//! C¹ spatial plans: tracking on a slowed path clock, rest-to-rest hand-overs.
//!
//! With a declared joint-acceleration limit (`[limits] joint_accel`, any method) the plan is
//! made in two passes:
//!
//! 1. **The geometric path.** The tracker runs with the clock at 1 (`τ = t` but for the
//!    reconfigurations' pauses; [`SpatialRobot::track_geometric`]): its tracking records are
//!    the grid samples `τ_k` of the joint path `θ(τ)` with their slopes `θ'(τ_k)` (the rates
//!    at clock 1) and base orientations `R0(τ_k)`; its loops are already timed rest to rest
//!    under the declared limits ([`super::qsm_loop::limited_time_law`]). The joint-rate
//!    trigger of `qsm` and `lookahead` is off: the clock keeps the rate limits instead.
//! 2. **The clock.** Each tracking segment — from the plan's start or a resume to a trigger,
//!    a stop or the end — is traversed by the time-optimal law `τ(t)` under the joint-rate
//!    and acceleration limits (and the base-rate limit where declared) with `τ̇ ≤ 1`, never
//!    ahead of the desired path ([`crate::timelaw::segment`], the planar C¹ plan's). It
//!    starts at rest (at every resume, and at the plan's start unless the rates are zero
//!    there) and ends at rest (at every trigger and stop, and at the end unless the rates are
//!    zero there), where the loops start and end at rest too: the joint rates are continuous
//!    over the whole plan.
//!
//! Between grid samples the joints are the cubic Hermite interpolant of the samples and
//! slopes, and the base orientation is integrated from the sample before along it (one RKMK4
//! step of `R0ᵀ dR0/dτ = [B̃_ω(θ) θ']ₓ`, the momentum constraint per unit path time), so a
//! record at global time `t` is the state of the geometric path at `τ(t)`, with rates
//! `θ'(τ) τ̇`: tracking stays as exact as on the grid. `TrackingRecord::tau` is the slowed
//! clock; the time the clock adds is `t − τ` less the loops' durations.
//!
//! The acceleration bound between grid samples is the Hermite allowance of
//! [`crate::timelaw::segment`]; the base-rate bound samples `|B̃_ω θ'|` at each interval's ends
//! and midpoint (the parabola bound, less [`POINTWISE_MARGIN`]).

use super::base_motion::rkmk4_turn;
use super::kinematics::Core;
use super::model::SpatialRobot;
use super::tracking::{Tracking, TrackingMethod, TrackingRecord, TrackingScenario, frames};
use crate::error::Error;
use crate::numeric::hermite::Cubic;
use crate::planner::{MAX_RECORDS, Phase, Stop};
use crate::timelaw::segment::{self, Clocked, CoordLimit, Samples};
use crate::timelaw::{Boundary, POINTWISE_MARGIN, TimeLaw, sampled_bound};
use nalgebra::{UnitQuaternion, Vector3};

/// Whether a scenario is planned on the slowed clock: a joint-acceleration limit is declared.
pub(super) fn applies(s: &TrackingScenario) -> bool {
    s.declared.joint_accel.is_some()
}

/// One grid sample of the geometric path.
#[derive(Clone)]
struct Knot {
    tau: f64,
    q: Vec<f64>,
    slope: Vec<f64>,
    r0: UnitQuaternion<f64>,
}

/// A tracking segment's samples (coordinates: the joints).
struct Seg(Vec<Knot>);

impl Samples for Seg {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn coords(&self) -> usize {
        self.0[0].q.len()
    }
    fn tau(&self, k: usize) -> f64 {
        self.0[k].tau
    }
    fn value(&self, k: usize, c: usize) -> f64 {
        self.0[k].q[c]
    }
    fn slope(&self, k: usize, c: usize) -> f64 {
        self.0[k].slope[c]
    }
}

impl Seg {
    fn cubics(&self, i: usize) -> Vec<Cubic> {
        (0..self.coords()).map(|c| segment::cubic(self, i, c)).collect()
    }
}

/// The body angular velocity of the base per unit path time, `B̃_ω(θ) θ'`, at `σ` of the
/// interval whose cubics are `p`.
fn base_slope(robot: &SpatialRobot, core: &mut Core, p: &[Cubic], sigma: f64) -> Vector3<f64> {
    let q: Vec<f64> = p.iter().map(|c| c.value(sigma)).collect();
    // The joints are finite (a record's) and as many as the robot's.
    robot.fill(&q, core).expect("joints of a record");
    p.iter().enumerate().fold(Vector3::zeros(), |w, (i, c)| w + core.bw(i) * c.slope(sigma))
}

/// The base orientation at `σ` of interval `i`: one RKMK4 step from the sample `i` along the
/// interval's Hermite joint path.
fn orientation(
    robot: &SpatialRobot,
    core: &mut Core,
    seg: &Seg,
    i: usize,
    sigma: f64,
) -> UnitQuaternion<f64> {
    let p = seg.cubics(i);
    let w = [0.0, 0.5 * sigma, sigma].map(|s| base_slope(robot, core, &p, s));
    seg.0[i].r0 * UnitQuaternion::from_scaled_axis(rkmk4_turn(w, sigma).0)
}

impl SpatialRobot {
    /// [`SpatialRobot::track`] with a declared acceleration limit: the geometric path
    /// ([`SpatialRobot::track_geometric`]) traversed on the slowed clock (module docs).
    pub(super) fn track_clocked(&self, s: &TrackingScenario) -> Result<Tracking, Error> {
        let steps = s.validate(self)?;
        let method = match s.method {
            TrackingMethod::Qsm(o) => {
                TrackingMethod::Qsm(super::SpatialQsmOptions { rate_trigger: false, ..o })
            }
            TrackingMethod::Lookahead(o) => {
                TrackingMethod::Lookahead(super::SpatialQsmOptions { rate_trigger: false, ..o })
            }
            m => m,
        };
        let geometric = self.track_geometric(&TrackingScenario { method, ..s.clone() })?;
        Ok(self.retime(s, s.path.duration() / steps as f64, geometric))
    }

    /// Retimes the tracking segments of the clock-1 plan `g` (records at step `h`).
    fn retime(&self, s: &TrackingScenario, h: f64, g: Tracking) -> Tracking {
        let recs = g.records;
        let mut out = Tracking {
            records: Vec::with_capacity(recs.len()),
            stop: None,
            reconfigurations: Vec::new(),
        };
        let mut reconfigurations = g.reconfigurations.into_iter().peekable();
        // Global time the clock has added so far.
        let mut shift = 0.0;
        let mut k = 0;
        while k < recs.len() {
            if recs[k].phase == Phase::Reconfigure {
                // A loop: its records as they are, later by the added time; its report too
                // (it ends before the first record after it).
                while let Some(c) = reconfigurations.next_if(|c| c.t_start < recs[k].t) {
                    out.reconfigurations.push(super::SpatialReconfiguration {
                        t_start: c.t_start + shift,
                        t_end: c.t_end + shift,
                        ..c
                    });
                }
                out.records.push(TrackingRecord { t: recs[k].t + shift, ..recs[k].clone() });
                k += 1;
                continue;
            }
            let b =
                (k..recs.len()).take_while(|&j| recs[j].phase == Phase::Track).last().expect("k");
            let at_rest = |r: &TrackingRecord| r.rates.iter().all(|v| *v == 0.0);
            let start = if k == 0 && at_rest(&recs[0]) { Boundary::Free } else { Boundary::Rest };
            let last_of_plan = b + 1 == recs.len();
            let end = if last_of_plan && g.stop.is_none() && at_rest(&recs[b]) {
                Boundary::Free
            } else {
                Boundary::Rest
            };
            let t0 = recs[k].t + shift;
            match self.traverse(s, h, &recs[k..=b], (start, end), t0, &mut out.records) {
                Ok(t1) => shift = t1 - recs[b].t,
                Err(stop) => {
                    out.stop = Some(stop);
                    return out;
                }
            }
            k = b + 1;
        }
        out.reconfigurations.extend(reconfigurations.map(|c| super::SpatialReconfiguration {
            t_start: c.t_start + shift,
            t_end: c.t_end + shift,
            ..c
        }));
        out.stop = g.stop.map(|mut stop| {
            stop.delay(shift);
            stop
        });
        out
    }

    /// Times the tracking segment `recs` (consecutive tracking records of the clock-1 plan)
    /// from global time `t0` and appends its records at `t0 + j·h` and at its end; returns
    /// the end's time.
    fn traverse(
        &self,
        s: &TrackingScenario,
        h: f64,
        recs: &[TrackingRecord],
        (start, end): (Boundary, Boundary),
        t0: f64,
        out: &mut Vec<TrackingRecord>,
    ) -> Result<f64, Stop> {
        let first = &recs[0];
        if recs.len() == 1 {
            // Nothing to traverse: the sample itself, at rest unless free.
            let rest = start == Boundary::Rest || end == Boundary::Rest;
            let rates = first.rates.iter().map(|v| if rest { 0.0 } else { *v }).collect();
            out.push(TrackingRecord { t: t0, rates, ..first.clone() });
            return Ok(t0);
        }
        let mut seg = Seg(recs
            .iter()
            .map(|r| Knot {
                tau: r.tau,
                q: r.joints.clone(),
                slope: r.rates.clone(),
                r0: r.base.rotation,
            })
            .collect());
        let mut core = Core::ZERO;
        if seg.len() == 2 && start == Boundary::Rest && end == Boundary::Rest {
            // One interval has no law from rest to rest on its grid (zero speed at both
            // knots): its midpoint is a knot too (the Hermite cubic is its own interpolant).
            let sigma = 0.5 * (seg.0[1].tau - seg.0[0].tau);
            let p = seg.cubics(0);
            let mid = Knot {
                tau: seg.0[0].tau + sigma,
                q: p.iter().map(|c| c.value(sigma)).collect(),
                slope: p.iter().map(|c| c.slope(sigma)).collect(),
                r0: orientation(self, &mut core, &seg, 0, sigma),
            };
            seg.0.insert(1, mid);
        }
        let infeasible = |cause: Error| Stop::TimeLaw { t: t0, tau: first.tau, cause };
        let law = self.clock_law(s, &seg, &mut core, (start, end)).map_err(infeasible)?;
        let count = law.duration() / h;
        if (count + out.len() as f64).partial_cmp(&(MAX_RECORDS as f64))
            != Some(std::cmp::Ordering::Less)
        {
            return Err(Stop::RecordBudget {
                t: t0,
                duration: law.duration(),
                records: out.len(),
                budget: MAX_RECORDS,
            });
        }
        let damping = |kappa: f64| match s.method {
            TrackingMethod::Dls { threshold, max_damping } if kappa < threshold => {
                max_damping * crate::numeric::damping_shape(kappa, threshold)
            }
            _ => 0.0,
        };
        segment::visit_clocked(&seg, &law, h, true, |at: Clocked| {
            let r0 = match at.knot {
                Some(k) => seg.0[k].r0,
                None => orientation(self, &mut core, &seg, at.interval.0, at.interval.1),
            };
            self.fill(at.y, &mut core).expect("joints of a record");
            let (base, ee) = frames(self, &core, &r0);
            let desired = s.path.sample(at.tau).pose;
            let kappa = core.kappa();
            out.push(TrackingRecord {
                t: t0 + at.t,
                tau: at.tau,
                phase: Phase::Track,
                joints: at.y.to_vec(),
                rates: at.slope.iter().map(|v| v * at.speed).collect(),
                base,
                ee,
                desired,
                kappa,
                error_position: (desired.translation.vector - ee.translation.vector).norm(),
                error_orientation: desired.rotation.angle_to(&ee.rotation),
                damping: damping(kappa),
            });
        });
        Ok(t0 + law.duration())
    }

    /// The time-optimal clock of a segment: the rate limits of every joint that has one and
    /// the acceleration limit of the revolute joints ([`segment::clock_problem`]), and the
    /// base-rate limit (less [`POINTWISE_MARGIN`]) by the parabola bound of `|B̃_ω θ'|` at the
    /// ends and the midpoint of each interval.
    fn clock_law(
        &self,
        s: &TrackingScenario,
        seg: &Seg,
        core: &mut Core,
        (start, end): (Boundary, Boundary),
    ) -> Result<TimeLaw, Error> {
        let limits: Vec<CoordLimit> = (0..self.dof())
            .map(|coord| CoordLimit {
                coord,
                rate: s.rate_limit(self, coord).unwrap_or(f64::INFINITY),
                accel: s.declared.joint_accel.filter(|_| !self.prismatic[coord]),
            })
            .collect();
        let mut problem = segment::clock_problem(seg, &limits)?;
        if let Some(limit) = s.declared.base_rate {
            for i in 0..seg.len() - 1 {
                let h = seg.tau(i + 1) - seg.tau(i);
                let p = seg.cubics(i);
                let f = [0.0, 0.5 * h, h].map(|sig| base_slope(self, core, &p, sig).norm());
                problem.first_order(
                    i,
                    sampled_bound(f[0], f[1], f[2]),
                    limit * (1.0 - POINTWISE_MARGIN),
                );
            }
        }
        problem.solve(start, end)
    }
}
