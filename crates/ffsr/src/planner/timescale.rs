//! Time scaling of the path ([`Method::Timescale`](super::Method::Timescale)): RMRC on the C¹
//! path clock, which slows down where tracking at full speed would exceed a limit; it cannot
//! pass a singularity, where the clock stalls.

use super::engine::{Eval, Law, Policy, StateRule};
use super::{Stop, TimescaleOptions};

/// RMRC on the path clock with the stall rule.
pub(super) fn policy(o: &TimescaleOptions) -> Policy {
    Policy {
        law: Law::Rmrc,
        state_rule: Some(StateRule::Stall(*o)),
        reconfigures: None,
        resolve: true,
        clocked: true,
    }
}

/// The stalled clock at a tracking state `e` (global time `t`, path time `tau`): `κ` below the
/// floor, a rate that is not finite, or `det J_g` of the other sign than at the start
/// (`det_start`: the path crosses the singular surface). `clock_rate` is the largest `τ̇` the
/// joint-rate limit `max_joint_rate` allows there, `min(limit / max_i |θ'_i|, 1)`.
pub(super) fn stalled<D: AsRef<[f64]>, F>(
    o: &TimescaleOptions,
    e: &Eval<D, F>,
    det_start: f64,
    (t, tau): (f64, f64),
    max_joint_rate: f64,
) -> Option<Stop> {
    let crossed = e.det * det_start < 0.0;
    (e.kappa < o.kappa_floor || !e.finite() || crossed).then(|| Stop::ClockStalled {
        t,
        tau,
        kappa: e.kappa,
        kappa_floor: o.kappa_floor,
        clock_rate: (max_joint_rate / e.max_rate()).min(1.0),
        crossed,
    })
}
