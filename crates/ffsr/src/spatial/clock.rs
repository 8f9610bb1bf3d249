//! C¹ spatial plans: tracking on a slowed path clock, rest-to-rest hand-overs.
//!
//! With a declared joint-acceleration limit (`[limits] joint_accel`, any method) — or a
//! base-rate limit, which only a slower clock can keep on an exactly tracked path — the plan
//! is made in two passes:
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
//!    over the whole plan. With a base-rate limit alone the segments' ends are free (rate
//!    steps at the hand-overs, as at clock 1).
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
use super::tracking::{
    Config, SpatialTracker, Tracking, TrackingMethod, TrackingRecord, TrackingScenario, frames,
};
use crate::error::Error;
use crate::numeric::hermite::Cubic;
use crate::planner::{Phase, Stop};
use crate::timelaw::segment::{self, Clocked, CoordLimit, Samples};
use crate::timelaw::{Boundary, POINTWISE_MARGIN, TimeLaw, sampled_bound};
use nalgebra::{UnitQuaternion, Vector3};

/// Whether a scenario is planned on the slowed clock: a joint-acceleration or a base-rate
/// limit is declared ([`crate::planner::Limits::clocked`]).
pub(super) fn applies(s: &TrackingScenario) -> bool {
    s.declared.clocked()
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

/// The base orientation at `σ` of interval `i`: RKMK4 from the sample `i` along the
/// interval's Hermite joint path, in `m = ⌈max_j |θ_j(σ) − θ_j(0)| / ORIENTATION_SUBSTEP⌉`
/// equal substeps (at most [`MAX_ORIENTATION_SUBSTEPS`]): RKMK4's error grows with the joint
/// motion of a step, which near a singularity is large even over one grid interval.
fn orientation(
    robot: &SpatialRobot,
    core: &mut Core,
    seg: &Seg,
    i: usize,
    sigma: f64,
) -> UnitQuaternion<f64> {
    let p = seg.cubics(i);
    let moved = p.iter().fold(0.0, |m: f64, c| m.max((c.value(sigma) - c.value(0.0)).abs()));
    let m = ((moved / ORIENTATION_SUBSTEP).ceil() as usize).clamp(1, MAX_ORIENTATION_SUBSTEPS);
    let d = sigma / m as f64;
    (0..m).fold(seg.0[i].r0, |r0, j| {
        let a = j as f64 * d;
        let w = [a, a + 0.5 * d, a + d].map(|s| base_slope(robot, core, &p, s));
        r0 * UnitQuaternion::from_scaled_axis(rkmk4_turn(w, d).0)
    })
}

/// Largest joint motion (rad) of one RKMK4 substep of [`orientation`].
const ORIENTATION_SUBSTEP: f64 = 0.01;

/// Substeps of [`orientation`] at most (a turn of joint motion at [`ORIENTATION_SUBSTEP`]).
const MAX_ORIENTATION_SUBSTEPS: usize = 64;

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
        let mut reports = g.reconfigurations.into_iter().peekable();
        let later = |c: super::SpatialReconfiguration, dt: f64| super::SpatialReconfiguration {
            t_start: c.t_start + dt,
            t_end: c.t_end + dt,
            ..c
        };
        // Without an acceleration limit (a base-rate limit alone) rate steps are allowed at the
        // hand-overs, as on the plan at clock 1: the segments' ends are free.
        let free = !s.declared.smooth();
        // Global time the clock has added so far.
        let mut shift = 0.0;
        let mut k = 0;
        while k < recs.len() {
            // The loops begun before this record: at the end of the segment before it (their
            // trigger record), so later by the time added up to there.
            while let Some(c) = reports.next_if(|c| c.t_start < recs[k].t) {
                out.reconfigurations.push(later(c, shift));
            }
            if recs[k].phase == Phase::Reconfigure {
                out.records.push(TrackingRecord { t: recs[k].t + shift, ..recs[k].clone() });
                k += 1;
                continue;
            }
            // The segment: tracking records with path time running (a loop too short for a
            // record of its own still separates two).
            let b = (k + 1..recs.len())
                .take_while(|&j| recs[j].phase == Phase::Track && recs[j].tau > recs[j - 1].tau)
                .last()
                .unwrap_or(k);
            let at_rest = |r: &TrackingRecord| r.rates.iter().all(|v| *v == 0.0);
            let start =
                if free || (k == 0 && at_rest(&recs[0])) { Boundary::Free } else { Boundary::Rest };
            let last_of_plan = b + 1 == recs.len();
            let end = if free || (last_of_plan && g.stop.is_none() && at_rest(&recs[b])) {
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
        out.reconfigurations.extend(reports.map(|c| later(c, shift)));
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
        Stop::check_records(t0, law.duration(), h, out.len())?;
        let damping = |kappa: f64| match s.method {
            TrackingMethod::Dls { threshold, max_damping } if kappa < threshold => {
                max_damping * crate::numeric::damping_shape(kappa, threshold)
            }
            _ => 0.0,
        };
        let tracker = SpatialTracker::new(self, s);
        segment::visit_clocked(&seg, &law, h, true, |at: Clocked| {
            let r0 = match at.knot {
                Some(k) => seg.0[k].r0,
                None => orientation(self, &mut core, &seg, at.interval.0, at.interval.1),
            };
            // Between samples the Hermite joints and the integrated base are off the path by
            // the interpolation error (O(h⁴) in the joints' fourth derivative, large near a
            // singularity): the exact methods take the tracked state there instead, one
            // step of the law from the sample before, projected onto the path.
            let (q, r0) = match (at.knot, s.method) {
                (Some(_), _) | (None, TrackingMethod::Dls { .. }) => (at.y.to_vec(), r0),
                (None, _) => {
                    let k = &seg.0[at.interval.0];
                    let from = Config { q: k.q.clone(), r0: k.r0 };
                    match tracker.state_at(&from, k.tau, at.tau) {
                        Some(c) => (c.q, c.r0),
                        None => (at.y.to_vec(), r0),
                    }
                }
            };
            self.fill(&q, &mut core).expect("joints of a record");
            let (base, ee) = frames(self, &core, &r0);
            let desired = s.path.sample(at.tau).pose;
            let kappa = core.kappa();
            out.push(TrackingRecord {
                t: t0 + at.t,
                tau: at.tau,
                phase: Phase::Track,
                joints: q,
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
    /// the acceleration limit of the revolute joints ([`segment::clock_problem`]), the
    /// base-rate limit (less [`POINTWISE_MARGIN`]) by the parabola bound of `|B̃_ω θ'|` at the
    /// ends and the midpoint of each interval, and with the acceleration limit the URDF
    /// efforts (less the margin) on `τ = A u + B x` at the same points
    /// ([`SpatialRobot::torque_rows`]).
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
        let efforts = s.kept_efforts();
        if !efforts.is_empty() {
            let n = self.dof();
            let (mut q, mut d, mut dd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for i in 0..seg.len() - 1 {
                let h = seg.tau(i + 1) - seg.tau(i);
                let p = seg.cubics(i);
                // One-sided curvatures: `P''` of this interval at its ends and midpoint (the
                // curvature jumps at a knot, so an end is not shared with the next interval).
                for (frac, sig) in [(0.0, 0.0), (0.5, 0.5 * h), (1.0, h)] {
                    for (c, cubic) in p.iter().enumerate() {
                        (q[c], d[c], dd[c]) =
                            (cubic.value(sig), cubic.slope(sig), cubic.curvature(sig));
                    }
                    let (a, b) = self.torque_rows(core, &q, &d, &dd)?;
                    problem.torques_at(i, frac, &a, &b, &efforts);
                }
            }
        }
        problem.solve(start, end)
    }
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::planner::Limits;
    use crate::spatial::tests::UR5_SATELLITE;
    use crate::spatial::{PosePath, PoseWaypoint, robot_from_urdf};
    use nalgebra::Vector3;

    #[test]
    fn a_one_interval_segment_between_rests_is_timed_through_its_midpoint() {
        let robot = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
        let q: Vec<f64> = [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].map(f64::to_radians).into();
        let r0 = UnitQuaternion::identity();
        let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let end = PoseWaypoint {
            time: 2.0,
            position: start.translation.vector + Vector3::new(0.05, -0.03, 0.04),
            orientation: start.rotation,
        };
        let alpha = 100f64.to_radians();
        let s = TrackingScenario {
            base_orientation: r0,
            joints: q,
            path: PosePath::new(start, &[end]).unwrap(),
            method: TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-3 },
            step: 0.01,
            feedback_gain: 10.0,
            limits: Vec::new(),
            max_joint_rate: Some(50f64.to_radians()),
            declared: Limits { joint_accel: Some(alpha), ..Limits::none() },
        };
        let g = robot.track_geometric(&s).unwrap();
        // Two moving samples of the geometric path after a (stand-in) loop record and before
        // a stop: one interval from rest to rest.
        let (a, b) = (g.records[100].clone(), g.records[101].clone());
        assert!(a.rates.iter().any(|v| v.abs() > 1e-3));
        let looped = TrackingRecord { phase: Phase::Reconfigure, t: a.t - s.step, ..a.clone() };
        let stop = Stop::Diverged { t: b.t, max_rate: 0.0 };
        let plan = Tracking {
            records: vec![looped, a.clone(), b.clone()],
            stop: Some(stop),
            reconfigurations: Vec::new(),
        };
        let out = robot.retime(&s, s.step, plan);
        let r = &out.records;
        assert!(r.len() > 3, "{}", r.len());
        let last = r.last().unwrap();
        assert_eq!((r[1].t, r[1].tau), (a.t, a.tau));
        assert_eq!((last.tau, &last.joints), (b.tau, &b.joints));
        for e in [&r[1], last] {
            assert!(e.rates.iter().all(|v| *v == 0.0));
        }
        for w in r[1..].windows(2) {
            let dt = w[1].t - w[0].t;
            assert!(w[1].tau > w[0].tau && w[1].tau - w[0].tau <= dt);
            for i in 0..6 {
                let chord = (w[1].rates[i] - w[0].rates[i]).abs() / dt;
                assert!(chord <= alpha * (1.0 + 1e-9), "{chord}");
            }
        }
        // On the geometric path: the interpolated records keep the samples' tracking error
        // (the end-effector recomputed from their joints and base).
        let worst = a.error_position.max(b.error_position);
        for e in &r[1..] {
            let ee = robot.kinematics(&e.base.rotation, &e.joints).unwrap().ee_pose;
            let d = s.path.sample(e.tau).pose;
            let err = (ee.translation.vector - d.translation.vector).norm();
            assert!(err <= worst + 1e-9, "τ {}: {err} vs {worst}", e.tau);
        }
        match out.stop {
            Some(Stop::Diverged { t, .. }) => assert_eq!(t, last.t),
            ref other => panic!("{other:?}"),
        }
    }
}
