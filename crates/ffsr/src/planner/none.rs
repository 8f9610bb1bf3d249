//! Plain RMRC ([`Method::None`](super::Method::None), Eq. 20): `θ̇ = J_g⁻¹ v`, stopped at the
//! singular blow-up.

use super::NoneOptions;
use super::Stop;
use super::engine::{Eval, Law, Policy, StateRule};

/// RMRC with the blow-up rule; its steps are bounded by the rule itself (no step-size bound).
pub(super) fn policy(o: &NoneOptions) -> Policy {
    Policy {
        law: Law::Rmrc,
        state_rule: Some(StateRule::Blowup(*o)),
        reconfigures: None,
        resolve: false,
        clocked: false,
    }
}

/// The singular blow-up at a tracking state `e` (global time `t`): `κ < kappa_floor`, a joint
/// rate above `blowup_rate`, a rate that is not finite, or `det J_g` of the other sign than at
/// the start (`det_start`: a coarse explicit step can jump over the singular surface without
/// ever landing below the floor).
pub(super) fn blowup<D: AsRef<[f64]>, F>(
    o: &NoneOptions,
    e: &Eval<D, F>,
    det_start: f64,
    t: f64,
) -> Option<Stop> {
    let rate = e.max_rate();
    let crossed = e.det * det_start < 0.0;
    (e.kappa < o.kappa_floor || rate > o.blowup_rate || !e.finite() || crossed).then_some(
        Stop::Singular {
            t,
            kappa: e.kappa,
            kappa_floor: o.kappa_floor,
            max_rate: rate,
            blowup_rate: o.blowup_rate,
            crossed,
            within_step: false,
        },
    )
}

/// The singular stop when the rates blow up within the step from state `e` at time `t`.
pub(super) fn within_step<D: AsRef<[f64]>, F>(o: &NoneOptions, e: &Eval<D, F>, t: f64) -> Stop {
    Stop::Singular {
        t,
        kappa: e.kappa,
        kappa_floor: o.kappa_floor,
        max_rate: e.max_rate(),
        blowup_rate: o.blowup_rate,
        crossed: false,
        within_step: true,
    }
}
