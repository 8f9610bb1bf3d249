//! RMRC with the fixed-base Jacobian ([`Method::FixedBase`](super::Method::FixedBase)): the
//! rates solve `J_m` (base held fixed), the strategy that ignores the base's reaction; the
//! motion itself still obeys the momentum constraint, so the end-effector drifts off the path.

use super::engine::{Law, Policy};
use crate::kinematics::Trig3;
use crate::model::Robot;

/// `J_m` with the robot's real link lengths; no stop rule of its own.
pub(super) fn policy(robot: &Robot) -> Policy {
    let l = robot.links();
    Policy {
        law: Law::FixedBase { lengths: [l[0].length, l[1].length, l[2].length] },
        state_rule: None,
        reconfigures: None,
        resolve: true,
        clocked: false,
    }
}

/// The fixed-base manipulator Jacobian `J_m = ∂X_e/∂θ` (base attitude and position held
/// fixed) of a three-link arm with real link lengths `l`, rows `φ_e, x, y`: column `j` is
/// `(1, −Σ_{i≥j} l_i sin φ_i, Σ_{i≥j} l_i cos φ_i)` with the absolute link angles `φ_i` of
/// `trig`. `det J_m = l1 l2 sin θ2`.
#[inline(always)]
pub(super) fn jacobian(trig: &Trig3, l: [f64; 3]) -> [[f64; 3]; 3] {
    let (c, s) = (&trig.c, &trig.s);
    let px3 = -(l[2] * s[3]);
    let py3 = l[2] * c[3];
    let px2 = px3 - l[1] * s[2];
    let py2 = py3 + l[1] * c[2];
    let px1 = px2 - l[0] * s[1];
    let py1 = py2 + l[0] * c[1];
    [[1.0, 1.0, 1.0], [px1, px2, px3], [py1, py2, py3]]
}
