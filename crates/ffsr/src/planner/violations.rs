//! What a plan asks of the robot, and every declared limit it does not keep.
//!
//! [`plan_metrics`] measures a plan (any method): peak joint acceleration and torque, how far
//! the end-effector leaves its trigger pose during each reconfiguration, the base-attitude range
//! and the peak base rate. [`limit_violations`] checks every sample against every declared
//! limit — the joint-rate limit [`super::PlanOptions::max_joint_rate`], the [`super::Limits`]
//! and the robot's joint ranges — for every method, `none` and `dls` included (they do not
//! keep the limits; the check says where and by how much they exceed them).
//!
//! The measures are those of [`super::PlanDynamics`] where it has them: a joint
//! acceleration is a record's `θ̈_i` or a sample interval's chord `|Δθ̇_i|/Δt` (so a rate step
//! counts as `Δθ̇/h`), a joint torque a record's `τ_i` or the chord torque of a phase boundary.

use super::{Phase, Plan, Record};
use super::{PlanDynamics, plan_dynamics};
use crate::model::Robot;
use std::fmt;

/// Relative slack of every check: a value violates its bound `b` when it exceeds
/// `b · (1 + LIMIT_TOLERANCE)` (the rounding of a time law that runs exactly at a limit).
/// Joint ranges are checked exactly (closed intervals).
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// A declared limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LimitKind {
    /// `|θ̇_i| ≤ max_joint_rate`, rad/s.
    JointRate,
    /// `|θ̈_i| ≤ limits.joint_accel`, rad/s².
    JointAccel,
    /// `|τ_i| ≤ limits.joint_torque[i]`, N·m.
    JointTorque,
    /// `|φ̇0| ≤ limits.base_rate`, rad/s.
    BaseRate,
    /// `|r_e − r_e(trigger)| ≤ limits.excursion_m` during a reconfiguration, m.
    ExcursionPosition,
    /// `|φ_e − φ_e(trigger)| ≤ limits.excursion_rad` during a reconfiguration, rad.
    ExcursionAttitude,
    /// `min_j ≤ θ_j ≤ max_j` ([`Robot::joint_ranges`]), rad.
    JointRange,
}

impl LimitKind {
    /// Every kind, in the order of the checks.
    pub const ALL: [LimitKind; 7] = [
        LimitKind::JointRate,
        LimitKind::JointAccel,
        LimitKind::JointTorque,
        LimitKind::BaseRate,
        LimitKind::ExcursionPosition,
        LimitKind::ExcursionAttitude,
        LimitKind::JointRange,
    ];

    /// `joint_rate`, `joint_accel`, `joint_torque`, `base_rate`, `excursion_m`,
    /// `excursion_deg`, `joint_range` (the scenario's field names without units).
    pub fn name(self) -> &'static str {
        match self {
            LimitKind::JointRate => "joint_rate",
            LimitKind::JointAccel => "joint_accel",
            LimitKind::JointTorque => "joint_torque",
            LimitKind::BaseRate => "base_rate",
            LimitKind::ExcursionPosition => "excursion_m",
            LimitKind::ExcursionAttitude => "excursion_deg",
            LimitKind::JointRange => "joint_range",
        }
    }

    /// Whether the values are angles (rad, rad/s, rad/s²) that interfaces show in degrees.
    pub fn is_angular(self) -> bool {
        !matches!(self, LimitKind::JointTorque | LimitKind::ExcursionPosition)
    }

    /// The interface unit of the values: `deg_s`, `deg_s2`, `nm`, `m` or `deg`.
    pub fn unit(self) -> &'static str {
        match self {
            LimitKind::JointRate | LimitKind::BaseRate => "deg_s",
            LimitKind::JointAccel => "deg_s2",
            LimitKind::JointTorque => "nm",
            LimitKind::ExcursionPosition => "m",
            LimitKind::ExcursionAttitude | LimitKind::JointRange => "deg",
        }
    }
}

/// One declared limit that a plan does not keep, at its worst sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    /// Which limit.
    pub limit: LimitKind,
    /// The bound at the worst sample (library units, see [`LimitKind`]); for a joint range the
    /// end that was crossed.
    pub bound: f64,
    /// The worst value: the magnitude (`|θ̇_i|`, `|τ_i|`, a distance, …); for a joint range the
    /// angle itself.
    pub worst: f64,
    /// Global time of the worst sample, s.
    pub t: f64,
    /// Path time of the worst sample, s.
    pub tau: f64,
    /// The joint, 0-based (`None` for the base rate and the excursion).
    pub joint: Option<usize>,
    /// Whether the worst sample is tracking or reconfiguring.
    pub phase: Phase,
    /// Index into [`Plan::reconfigurations`] when the worst sample is in a reconfiguration.
    pub reconfiguration: Option<usize>,
    /// Number of samples (records, or sample intervals for chord accelerations) over the bound.
    pub samples: usize,
}

impl LimitViolation {
    /// `worst / bound` (for a joint range: the overshoot in rad).
    pub fn excess(&self) -> f64 {
        match self.limit {
            LimitKind::JointRange => (self.worst - self.bound).abs(),
            _ => self.worst / self.bound,
        }
    }
}

impl fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |v: f64| if self.limit.is_angular() { v.to_degrees() } else { v };
        let unit = match self.limit.unit() {
            "deg_s" => "°/s",
            "deg_s2" => "°/s²",
            "nm" => "N·m",
            "m" => "m",
            _ => "°",
        };
        let who = match self.joint {
            Some(j) => format!(" of joint {}", j + 1),
            None => String::new(),
        };
        let phase = match self.reconfiguration {
            Some(i) => format!("reconfiguration {}", i + 1),
            None => self.phase.name().to_string(),
        };
        if self.limit == LimitKind::JointRange {
            write!(
                f,
                "joint_range: θ{} reaches {:.4}° beyond its range end {:.4}° at t = {:.3} s \
                 ({phase}; {} samples)",
                self.joint.map_or(0, |j| j + 1),
                show(self.worst),
                show(self.bound),
                self.t,
                self.samples
            )
        } else {
            write!(
                f,
                "{}{who}: {:.4} {unit} against the limit {:.4} {unit} ({:.2}×) at t = {:.3} s \
                 ({phase}; {} samples)",
                self.limit.name(),
                show(self.worst),
                show(self.bound),
                self.excess(),
                self.t,
                self.samples
            )
        }
    }
}

pub use crate::reconfigure::Excursion;

impl Excursion {
    /// The excursion of one record: its `pose − desired` (during a reconfiguration `desired`
    /// is the trigger pose, held while the path is paused).
    pub fn of(r: &Record) -> Excursion {
        Excursion { position: r.error[1].hypot(r.error[2]), attitude: r.error[0].abs() }
    }
}

/// The measures of a plan the declared limits bound. Library units (rad, rad/s, rad/s², N·m, m).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanMetrics {
    /// Peak `|θ̈_i|` ([`PlanDynamics::max_joint_accel`]); `None` for a plan without motion.
    pub max_joint_accel: Option<f64>,
    /// Peak `|τ_i|` ([`PlanDynamics::max_joint_torque`]); `None` for a plan without motion.
    pub max_joint_torque: Option<f64>,
    /// The largest excursion over all reconfigurations (0 without any), position and attitude
    /// maximised separately.
    pub max_excursion: Excursion,
    /// The largest excursion of each reconfiguration, in the order of
    /// [`Plan::reconfigurations`].
    pub reconfiguration_excursions: Vec<Excursion>,
    /// Smallest and largest base attitude `φ0` over the records, rad.
    pub base_attitude_range: (f64, f64),
    /// Peak `|φ̇0|`, rad/s.
    pub max_base_rate: f64,
}

/// The index of the reconfiguration each record belongs to (`None` while tracking): the
/// records of phase `Reconfigure` within its `[t_start, t_end]`.
fn reconfiguration_of(plan: &Plan) -> Vec<Option<usize>> {
    let slack = 1e-6 * plan.options.step;
    let mut next = 0;
    plan.records
        .iter()
        .map(|r| {
            if r.phase != Phase::Reconfigure {
                return None;
            }
            let rc = &plan.reconfigurations;
            while next < rc.len() && r.t > rc[next].t_end + slack {
                next += 1;
            }
            (next < rc.len() && r.t >= rc[next].t_start - slack).then_some(next)
        })
        .collect()
}

/// The measures of `plan`; `dynamics` from [`plan_dynamics`] of the same plan (computed here
/// when `None`; a plan without two records at distinct times has no accelerations and torques).
pub fn plan_metrics(robot: &Robot, plan: &Plan, dynamics: Option<&PlanDynamics>) -> PlanMetrics {
    let owned;
    let dynamics = match dynamics {
        Some(d) => Some(d),
        None => {
            owned = plan_dynamics(robot, plan).ok();
            owned.as_ref()
        }
    };
    let mut per = vec![Excursion::default(); plan.reconfigurations.len()];
    for (r, which) in plan.records.iter().zip(reconfiguration_of(plan)) {
        if let Some(i) = which {
            per[i] = per[i].max(Excursion::of(r));
        }
    }
    let max_excursion = per.iter().fold(Excursion::default(), |m, e| m.max(*e));
    let (lo, hi) = plan.records.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
        (lo.min(r.base_attitude), hi.max(r.base_attitude))
    });
    PlanMetrics {
        max_joint_accel: dynamics.map(PlanDynamics::max_joint_accel),
        max_joint_torque: dynamics.map(PlanDynamics::max_joint_torque),
        max_excursion,
        reconfiguration_excursions: per,
        base_attitude_range: (lo, hi),
        max_base_rate: plan.records.iter().map(|r| r.base_rate.abs()).fold(0.0, f64::max),
    }
}

/// The worst sample of one limit, accumulated over the samples.
struct Worst {
    limit: LimitKind,
    found: Option<LimitViolation>,
    samples: usize,
}

impl Worst {
    fn new(limit: LimitKind) -> Worst {
        Worst { limit, found: None, samples: 0 }
    }

    /// Counts `value` (a magnitude) against `bound` at record `r`.
    fn check(
        &mut self,
        value: f64,
        bound: f64,
        r: &Record,
        joint: Option<usize>,
        rc: Option<usize>,
    ) {
        // NaN counts as over the bound: an undefined motion keeps no limit.
        if value <= bound * (1.0 + LIMIT_TOLERANCE) {
            return;
        }
        self.samples += 1;
        let excess = if value.is_nan() { f64::INFINITY } else { value / bound };
        self.offer(excess, value, bound, r, joint, rc);
    }

    fn offer(
        &mut self,
        excess: f64,
        worst: f64,
        bound: f64,
        r: &Record,
        joint: Option<usize>,
        rc: Option<usize>,
    ) {
        let better = self.found.as_ref().is_none_or(|f| {
            let old = if f.worst.is_nan() { f64::INFINITY } else { f.excess() };
            excess > old
        });
        if better {
            self.found = Some(LimitViolation {
                limit: self.limit,
                bound,
                worst,
                t: r.t,
                tau: r.tau,
                joint,
                phase: r.phase,
                reconfiguration: rc,
                samples: 0,
            });
        }
    }

    fn finish(self) -> Option<LimitViolation> {
        self.found.map(|f| LimitViolation { samples: self.samples, ..f })
    }
}

/// Every declared limit `plan` does not keep, one [`LimitViolation`] per limit at its worst
/// sample (empty when every declared limit held), in the order of [`LimitKind::ALL`].
///
/// Checked on every record (for the joint acceleration: on every sample interval's chord
/// `|Δθ̇_i|/Δt` and the records' interpolated `θ̈`, see [`PlanDynamics::max_joint_accel`];
/// for the torque, also on the chord torques of phase boundaries): the joint
/// rates against [`super::PlanOptions::max_joint_rate`], the declared [`super::Limits`]
/// (joint acceleration and torque, base rate; the excursion on the records of each
/// reconfiguration, from the trigger pose the record holds as `desired`) and the robot's joint
/// ranges. `dynamics`: [`plan_dynamics`] of the same plan, computed here when `None` and an
/// acceleration or torque limit is declared.
pub fn limit_violations(
    robot: &Robot,
    plan: &Plan,
    dynamics: Option<&PlanDynamics>,
) -> Vec<LimitViolation> {
    let limits = plan.options.limits;
    let recs = &plan.records;
    let rc = reconfiguration_of(plan);
    let mut out = Vec::new();

    let mut w = Worst::new(LimitKind::JointRate);
    for (r, c) in recs.iter().zip(&rc) {
        for (i, v) in r.rates.iter().enumerate() {
            w.check(v.abs(), plan.options.max_joint_rate, r, Some(i), *c);
        }
    }
    out.extend(w.finish());

    let needs_dynamics = limits.joint_accel.is_some() || limits.joint_torque.is_some();
    let owned;
    let dynamics = match dynamics {
        Some(d) => Some(d),
        None if needs_dynamics => {
            // Errors only for a plan without motion (fewer than two distinct times), which has
            // no acceleration or torque to exceed.
            owned = plan_dynamics(robot, plan).ok();
            owned.as_ref()
        }
        None => None,
    };
    if let (Some(a), Some(d)) = (limits.joint_accel, dynamics) {
        let mut w = Worst::new(LimitKind::JointAccel);
        // A phase end's one-sided `θ̈` extrapolates past its chord (checked below), as in
        // `PlanDynamics::max_joint_accel`.
        for (((r, c), acc), _) in
            recs.iter().zip(&rc).zip(&d.accelerations).zip(&d.extrapolated).filter(|(_, e)| !**e)
        {
            for (i, v) in acc.iter().enumerate() {
                w.check(v.abs(), a, r, Some(i), *c);
            }
        }
        // The chord over each sample interval, as in `PlanDynamics::max_joint_accel`, reported
        // at the interval's end.
        let gap = 1e-3 * plan.options.step;
        for k in 1..recs.len() {
            let (p, r) = (&recs[k - 1], &recs[k]);
            let dt = (r.t - p.t).max(gap);
            for i in 0..3 {
                w.check(((r.rates[i] - p.rates[i]) / dt).abs(), a, r, Some(i), rc[k]);
            }
        }
        out.extend(w.finish());
    }
    if let (Some(tau), Some(d)) = (limits.joint_torque, dynamics) {
        let mut w = Worst::new(LimitKind::JointTorque);
        for ((r, c), t) in recs.iter().zip(&rc).zip(&d.torques) {
            for i in 0..3 {
                w.check(t[i].abs(), tau[i], r, Some(i), *c);
            }
        }
        for s in &d.steps {
            for i in 0..3 {
                w.check(s.chord_torques[i].abs(), tau[i], &recs[s.record], Some(i), rc[s.record]);
            }
        }
        out.extend(w.finish());
    }
    if let Some(b) = limits.base_rate {
        let mut w = Worst::new(LimitKind::BaseRate);
        for (r, c) in recs.iter().zip(&rc) {
            w.check(r.base_rate.abs(), b, r, None, *c);
        }
        out.extend(w.finish());
    }
    for (kind, bound) in [
        (LimitKind::ExcursionPosition, limits.excursion_m),
        (LimitKind::ExcursionAttitude, limits.excursion_rad),
    ] {
        let Some(bound) = bound else { continue };
        let mut w = Worst::new(kind);
        for (r, c) in recs.iter().zip(&rc) {
            if c.is_some() {
                let e = Excursion::of(r);
                let v = if kind == LimitKind::ExcursionPosition { e.position } else { e.attitude };
                w.check(v, bound, r, None, *c);
            }
        }
        out.extend(w.finish());
    }
    if robot.has_joint_ranges() {
        let mut w = Worst::new(LimitKind::JointRange);
        for (r, c) in recs.iter().zip(&rc) {
            for (i, (range, &q)) in robot.joint_ranges().iter().zip(r.joints.iter()).enumerate() {
                if let Some(range) = range
                    && !range.contains(q)
                {
                    w.samples += 1;
                    w.offer(range.overshoot(q), q, range.nearest_end(q), r, Some(i), *c);
                }
            }
        }
        out.extend(w.finish());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{Limits, PlanOptions, ReconfigReport, Trigger};
    use super::*;
    use crate::kinematics::{Pose, State};
    use crate::model::JointRange;

    /// A record at `t` with the given joints and rates, at rest elsewhere, tracking its pose.
    fn rec(t: f64, joints: [f64; 3], rates: [f64; 3]) -> Record {
        let pose = Pose { attitude: 0.0, x: 1.0, y: 2.0 };
        Record {
            t,
            tau: t,
            phase: Phase::Track,
            base_attitude: 0.0,
            joints: joints.into(),
            rates: rates.into(),
            base_rate: 0.0,
            pose,
            desired: pose,
            error: [0.0; 3],
            kappa: 1.0,
            damping: [0.0; 3],
        }
    }

    fn plan_of(records: Vec<Record>, limits: Limits, rate: f64) -> Plan {
        Plan {
            method: super::super::Method::paper("dls").unwrap(),
            records,
            stop: None,
            reconfigurations: Vec::new(),
            options: PlanOptions {
                step: 0.1,
                max_joint_rate: rate,
                limits,
                ..PlanOptions::default()
            },
        }
    }

    fn report(t_start: f64, t_end: f64) -> ReconfigReport {
        let s = State::new(0.0, vec![0.0; 3]);
        ReconfigReport {
            t_start,
            t_end,
            duration: t_end - t_start,
            tau: t_start,
            trigger: Trigger::Kappa,
            max_amplitude: 0.0,
            kappa_before: 1.0,
            kappa_after: 1.0,
            loop_closure_error: 0.0,
            max_joint_rate: 0.0,
            start: s.clone(),
            end: s,
            harmonics: 1,
            target_rank: 0,
            pieces: 1,
        }
    }

    #[test]
    fn joint_rate_worst_sample_and_count() {
        // Limit 1 rad/s: 1.2 at t = 0.1 (joint 3), 1.5 at t = 0.2 (joint 2), 1.0 at t = 0.3
        // exactly at the limit (kept).
        let recs = vec![
            rec(0.0, [0.0; 3], [0.5, -0.9, 0.0]),
            rec(0.1, [0.0; 3], [0.5, 0.9, -1.2]),
            rec(0.2, [0.0; 3], [0.5, -1.5, 0.0]),
            rec(0.3, [0.0; 3], [-1.0, 0.0, 0.0]),
        ];
        let p = plan_of(recs, Limits::none(), 1.0);
        let v = limit_violations(&Robot::paper(), &p, None);
        assert_eq!(v.len(), 1, "{v:?}");
        let v = v[0];
        assert_eq!(v.limit, LimitKind::JointRate);
        assert_eq!((v.worst, v.bound, v.t, v.joint, v.samples), (1.5, 1.0, 0.2, Some(1), 2));
        assert_eq!(v.phase, Phase::Track);
        assert_eq!(v.reconfiguration, None);
        assert!(v.to_string().contains("1.50×"), "{v}");
        // A rate 1e-10 above the limit is rounding, not a violation.
        let p = plan_of(vec![rec(0.0, [0.0; 3], [1.0 + 1e-10, 0.0, 0.0])], Limits::none(), 1.0);
        assert!(limit_violations(&Robot::paper(), &p, None).is_empty());
        // NaN keeps no limit.
        let p = plan_of(vec![rec(0.0, [0.0; 3], [f64::NAN, 0.0, 0.0])], Limits::none(), 1.0);
        assert_eq!(limit_violations(&Robot::paper(), &p, None).len(), 1);
    }

    #[test]
    fn chord_acceleration_and_base_rate() {
        // Joint 1 steps from 0 to 0.3 rad/s between t = 0.1 and 0.2 (chord 3 rad/s²); the
        // three-point rule puts 1.5 rad/s² at the records beside the step.
        let mut recs: Vec<Record> = (0..5)
            .map(|k| {
                let w = if k >= 2 { 0.3 } else { 0.0 };
                rec(0.1 * k as f64, [0.01 * k as f64, 0.0, 0.0], [w, 0.0, 0.0])
            })
            .collect();
        recs[3].base_rate = -0.7;
        let limits = Limits { joint_accel: Some(2.0), base_rate: Some(0.5), ..Limits::none() };
        let p = plan_of(recs, limits, 10.0);
        let v = limit_violations(&Robot::paper(), &p, None);
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!(v[0].limit, LimitKind::JointAccel);
        assert!((v[0].worst - 3.0).abs() < 1e-12, "{v:?}");
        assert!((v[0].t - 0.2).abs() < 1e-15);
        assert_eq!((v[0].joint, v[0].samples), (Some(0), 1));
        assert_eq!(v[1].limit, LimitKind::BaseRate);
        assert_eq!((v[1].worst, v[1].bound, v[1].joint, v[1].samples), (0.7, 0.5, None, 1));
        // The metrics agree: the chord is the peak acceleration.
        let m = plan_metrics(&Robot::paper(), &p, None);
        assert!((m.max_joint_accel.unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(m.max_base_rate, 0.7);
        // A limit above the chord holds.
        let p = Plan {
            options: PlanOptions {
                limits: Limits { joint_accel: Some(3.1), ..limits },
                ..p.options
            },
            ..p
        };
        assert_eq!(limit_violations(&Robot::paper(), &p, None).len(), 1);
    }

    #[test]
    fn torque_at_rest_is_zero_and_a_start_from_rest_is_h_times_accel() {
        // From rest with θ̈ = (a, 0, 0): at t = 0 the velocity terms vanish, τ = H* (a, 0, 0)
        // (the reduced inertia checked against the full rigid-body equations in dynamics).
        let robot = Robot::paper();
        let q = [0.3, -0.8, 1.9];
        let a = 0.2;
        let recs: Vec<Record> =
            (0..4).map(|k| rec(0.1 * k as f64, q, [a * 0.1 * k as f64, 0.0, 0.0])).collect();
        let h = robot.reduced_inertia(&q);
        let tau0 = [h[(0, 0)] * a, h[(1, 0)] * a, h[(2, 0)] * a];
        let big = tau0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let lim = [0.5 * tau0[0].abs(), 1e9, 1e9];
        let p = plan_of(recs, Limits { joint_torque: Some(lim), ..Limits::none() }, 10.0);
        let v = limit_violations(&robot, &p, None);
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!((v[0].limit, v[0].joint), (LimitKind::JointTorque, Some(0)));
        // The worst is at the last record (largest rate, centrifugal terms add): at least τ0.
        assert!(v[0].worst >= tau0[0].abs() * (1.0 - 1e-9), "{v:?} vs {tau0:?}");
        assert!((plan_metrics(&robot, &p, None).max_joint_torque.unwrap()) >= big);
        // At rest nothing is needed.
        let rest: Vec<Record> = (0..4).map(|k| rec(0.1 * k as f64, q, [0.0; 3])).collect();
        let p = plan_of(rest, Limits { joint_torque: Some([1e-6; 3]), ..Limits::none() }, 10.0);
        assert!(limit_violations(&robot, &p, None).is_empty());
    }

    #[test]
    fn excursion_only_counts_reconfigurations() {
        // Records 1..=3 are a reconfiguration from t = 0.1 to 0.3; the end-effector leaves the
        // held trigger pose by (3, 4) m and 0.2 rad at t = 0.2. A tracking record far off the
        // path (record 4) is a tracking error, not an excursion.
        let mut recs: Vec<Record> =
            (0..5).map(|k| rec(0.1 * k as f64, [0.0; 3], [0.0; 3])).collect();
        for r in &mut recs[1..=3] {
            r.phase = Phase::Reconfigure;
        }
        recs[2].error = [-0.2, 3.0, 4.0];
        recs[3].error = [0.05, 0.3, 0.0];
        recs[4].error = [1.0, 30.0, 0.0];
        let limits = Limits { excursion_m: Some(1.0), excursion_rad: Some(0.1), ..Limits::none() };
        let mut p = plan_of(recs, limits, 10.0);
        p.reconfigurations.push(report(0.1, 0.3));
        let v = limit_violations(&Robot::paper(), &p, None);
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!(v[0].limit, LimitKind::ExcursionPosition);
        assert_eq!((v[0].worst, v[0].samples, v[0].reconfiguration), (5.0, 1, Some(0)));
        assert_eq!(v[0].phase, Phase::Reconfigure);
        assert_eq!(v[1].limit, LimitKind::ExcursionAttitude);
        assert_eq!((v[1].worst, v[1].t), (0.2, 0.2));
        let m = plan_metrics(&Robot::paper(), &p, None);
        assert_eq!(m.max_excursion, Excursion { position: 5.0, attitude: 0.2 });
        assert_eq!(m.reconfiguration_excursions, vec![Excursion { position: 5.0, attitude: 0.2 }]);
    }

    #[test]
    fn joint_ranges_are_checked_on_every_record() {
        let robot = Robot::paper()
            .with_joint_ranges(vec![None, Some(JointRange { min: -1.0, max: 1.0 }), None])
            .unwrap();
        let recs = vec![
            rec(0.0, [5.0, 1.0, 0.0], [0.0; 3]),
            rec(0.1, [5.0, 1.25, 0.0], [0.0; 3]),
            rec(0.2, [5.0, -1.5, 0.0], [0.0; 3]),
            rec(0.3, [5.0, -1.0, 0.0], [0.0; 3]),
        ];
        let mut p = plan_of(recs, Limits::none(), 10.0);
        p.records[3].base_attitude = -0.4;
        let v = limit_violations(&robot, &p, None);
        assert_eq!(v.len(), 1, "{v:?}");
        let v = v[0];
        assert_eq!((v.limit, v.joint, v.samples), (LimitKind::JointRange, Some(1), 2));
        assert_eq!((v.worst, v.bound, v.t), (-1.5, -1.0, 0.2));
        assert!((v.excess() - 0.5).abs() < 1e-15);
        assert!(limit_violations(&Robot::paper(), &p, None).is_empty());
        assert_eq!(plan_metrics(&robot, &p, None).base_attitude_range, (-0.4, 0.0));
    }
}
