//! The quasi-self-motion step of Sec. 5.3.2 (the step list at its end):
//! at a tracking state with `κ < κ0`, pause the path, find the max-κ configuration `q*` of the
//! current end-effector pose ([`crate::max_kappa::best_attitude`], ties broken by the smallest
//! amplitude, unwrapped towards the current state), move there with a Basis-Algorithm
//! reconfiguration ([`crate::reconfigure::plan_reconfiguration`], time-scaled to the joint-rate
//! limit), check that the end-effector came back to where it left the path, resume.

use super::{Method, Phase, PlanOptions, ReconfigReport, Record, Trigger};
use crate::error::Error;
use crate::max_kappa::{MaxKappaOptions, best_attitude};
use crate::model::Robot;
use crate::reconfigure::{ReconfigOptions, plan_reconfiguration};

/// Largest accepted `|X_e(after) − X_e(before)|_∞` of a reconfiguration (rad and m). The
/// reconfiguration meets its base-attitude target to ~1e-12 rad; with lever arms of ~15 m that
/// is ~1e-11 m, so 1e-9 only fails on a real defect.
pub const LOOP_CLOSURE_TOLERANCE: f64 = 1e-9;

pub(super) fn max_count(method: &Method) -> usize {
    match method {
        Method::Qsm { max_reconfigurations, .. } => *max_reconfigurations,
        _ => 0,
    }
}

#[allow(clippy::too_many_arguments)]
/// Runs one reconfiguration from the state of the last record (the trigger, global time `t`,
/// path time `tau`): relabels that record as the reconfiguration's first sample and appends
/// the others, the last one exactly at the reached state.
pub(super) fn reconfigure(
    robot: &Robot,
    method: &Method,
    options: &PlanOptions,
    records: &mut Vec<Record>,
    t: f64,
    tau: f64,
    trigger: Trigger,
) -> Result<ReconfigReport, Error> {
    let Method::Qsm { threshold, grid_step, harmonics, time_scaling, .. } = *method else {
        unreachable!("reconfigure is only called for qsm");
    };
    let at = *records.last().expect("the trigger record");
    let start = at.state();
    let before = at.pose;
    let mk = MaxKappaOptions { grid_step, ..MaxKappaOptions::default() };
    // Library errors get the time of the trigger, so a failing run says where it failed.
    let at_t = |e: Error| Error::InvalidArgument {
        what: format!("qsm: reconfiguration at t = {t:.3} s (τ = {tau:.3} s) failed: {e}"),
    };
    let best = best_attitude(robot, &before, Some(&start), &mk).map_err(at_t)?;
    if best.kappa <= threshold {
        return Err(Error::InvalidArgument {
            what: format!(
                "qsm: the threshold κ0 = {threshold} cannot be met at t = {t:.3} s (τ = {tau:.3} \
                 s): the largest κ at the current end-effector pose is {:.6}",
                best.kappa
            ),
        });
    }
    let mut ro = ReconfigOptions {
        max_joint_rate: options.max_joint_rate,
        time_scaling,
        ..Default::default()
    };
    if let Some(h) = harmonics {
        ro.harmonics = h;
    }
    let rec = plan_reconfiguration(robot, &start, &best.state, &ro).map_err(at_t)?;
    // The record budget, checked before sampling (a slow joint-rate limit makes long
    // reconfigurations).
    let count = rec.duration() / options.step;
    // (NaN counts as over the budget.)
    if (count + records.len() as f64).partial_cmp(&(super::MAX_RECORDS as f64))
        != Some(std::cmp::Ordering::Less)
    {
        return Err(Error::InvalidArgument {
            what: format!(
                "qsm: the reconfiguration at t = {t:.3} s takes {:.4e} s, {count:.4e} samples at \
                 the {} s step; with the {} records so far that exceeds the budget of {} records \
                 (raise the joint-rate limit or the step)",
                rec.duration(),
                options.step,
                records.len(),
                super::MAX_RECORDS
            ),
        });
    }
    let samples = rec.sample(robot, options.step);

    let desired = at.desired;
    let mut max_rate: f64 = 0.0;
    let first = records.len() - 1;
    for (i, s) in samples.iter().enumerate() {
        let rates = [s.joint_rates[0], s.joint_rates[1], s.joint_rates[2]];
        max_rate = rates.iter().fold(max_rate, |m, v| m.max(v.abs()));
        if i == 0 {
            // Sample 0 is the trigger state itself: it now starts the reconfiguration, and the
            // motion leaving it is the reconfiguration's.
            let r = &mut records[first];
            r.phase = Phase::Reconfigure;
            r.rates = rates;
            r.base_rate = robot.base_rate(&s.state, &s.joint_rates);
            continue;
        }
        let pose = robot.vm_pose(&s.state);
        let j = &s.state.joints;
        records.push(Record {
            t: t + s.t,
            tau,
            phase: Phase::Reconfigure,
            base_attitude: s.state.base_attitude,
            joints: [j[0], j[1], j[2]],
            rates,
            base_rate: robot.base_rate(&s.state, &s.joint_rates),
            pose,
            desired,
            error: [pose.attitude - desired.attitude, pose.x - desired.x, pose.y - desired.y],
            kappa: robot.kappa(&s.state)?,
            damping: [0.0; 3],
        });
    }
    let end = *records.last().expect("at least the trigger");
    let closure =
        [end.pose.attitude - before.attitude, end.pose.x - before.x, end.pose.y - before.y]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
    if closure.is_nan() || closure > LOOP_CLOSURE_TOLERANCE {
        return Err(Error::NoConvergence {
            what: format!(
                "qsm: the reconfiguration at t = {t:.3} s does not close the end-effector loop: \
                 the pose moved by {closure:e} (tolerance {LOOP_CLOSURE_TOLERANCE:e})"
            ),
        });
    }
    Ok(ReconfigReport {
        t_start: t,
        t_end: t + rec.duration(),
        duration: rec.duration(),
        tau,
        trigger,
        max_amplitude: rec.max_amplitude(),
        kappa_before: at.kappa,
        kappa_after: end.kappa,
        loop_closure_error: closure,
        max_joint_rate: max_rate,
        start,
        end: end.state(),
    })
}
