//! The closed form of `M(θ1, θ2)` (Eq. 31) and its columns `θ1 = const` (the module docs of
//! [`crate::singularity`] derive it).

use super::grid::wrap;
use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use crate::numeric::{NewtonStop, newton_bracketed};
use std::f64::consts::PI;

/// A root is accepted when Newton's correction `|M/M'|` is at most this, rad.
pub const ROOT_TOLERANCE: f64 = 1e-12;

/// `I_ω(θ) · det J_g(θ)` straight from the kinematics (Eqs. 10, 15–19, 30), kg m⁴.
///
/// This is the *definition* of `M` at any state; it does not depend on `θ3` or `φ0`.
/// [`SingularFunction`] evaluates the same quantity from its closed form.
pub fn numerator(robot: &Robot, state: &State) -> Result<f64, Error> {
    robot.require_three_links()?;
    robot.check_state(state)?;
    let f = robot.frame(state.base_attitude, &state.joints);
    let (iw, _) = robot.momentum_terms(&f);
    Ok(iw * robot.jacobian3_frame(&f).determinant())
}

/// `M(θ1, θ2)` of Eq. 31 for one robot, as its five coefficients `c1..c5` (kg m⁴).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularFunction {
    c: [f64; 5],
}

/// `M` on one column `θ1 = const`: `α + β cos θ2 + γ sin θ2`, kg m⁴.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// The column, rad.
    pub theta1: f64,
    /// `α = c1 sin θ1`, kg m⁴.
    pub alpha: f64,
    /// `β = (c3 + c4) sin θ1 + c5 sin 2θ1`, kg m⁴.
    pub beta: f64,
    /// `γ = c2 + (c3 − c4) cos θ1 + c5 cos 2θ1`, kg m⁴.
    pub gamma: f64,
}

impl SingularFunction {
    /// The coefficients of Eq. 31 from the robot's mass distribution (see the module docs).
    pub fn new(robot: &Robot) -> Result<SingularFunction, Error> {
        robot.require_three_links()?;
        let w = &robot.w;
        let l = &robot.vm;
        let i = &robot.inertias;
        let a = [i[0] + w[0][0], i[1] + w[1][1], i[2] + w[2][2]];
        let (ca, cb, cc) = (l[1] * l[2], l[0] * l[2], l[0] * l[1]);
        let c = [
            cc * a[2] - 0.5 * (ca * w[0][2] + cb * w[1][2]),
            ca * a[0] - 0.5 * (cb * w[0][1] + cc * w[0][2]),
            0.5 * (ca * w[0][1] + cc * w[1][2]) - cb * a[1],
            0.5 * (cc * w[1][2] - ca * w[0][1]),
            0.5 * (cc * w[0][2] - cb * w[0][1]),
        ];
        Ok(SingularFunction { c })
    }

    /// `[c1, c2, c3, c4, c5]` of Eq. 31, kg m⁴.
    pub fn coefficients(&self) -> [f64; 5] {
        self.c
    }

    /// `Σ |c_i|`, an upper bound of `max |M|` (used to scale tolerances), kg m⁴.
    pub fn bound(&self) -> f64 {
        self.c.iter().map(|v| v.abs()).sum()
    }

    /// The column `θ1 = theta1` as a first harmonic in `θ2`.
    pub fn section(&self, theta1: f64) -> Section {
        let [c1, c2, c3, c4, c5] = self.c;
        let (s1, k1) = theta1.sin_cos();
        let (s2, k2) = (2.0 * theta1).sin_cos();
        // sin(θ1 ± θ2) = sin θ1 cos θ2 ± cos θ1 sin θ2, sin(2θ1 + θ2) likewise.
        Section {
            theta1,
            alpha: c1 * s1,
            beta: (c3 + c4) * s1 + c5 * s2,
            gamma: c2 + (c3 - c4) * k1 + c5 * k2,
        }
    }

    /// `M(θ1, θ2)`, kg m⁴.
    pub fn value(&self, theta1: f64, theta2: f64) -> f64 {
        self.section(theta1).value(theta2)
    }

    /// `∂M/∂θ1`, kg m⁴/rad.
    pub fn d_theta1(&self, theta1: f64, theta2: f64) -> f64 {
        let [c1, _, c3, c4, c5] = self.c;
        c1 * theta1.cos()
            + c3 * (theta1 + theta2).cos()
            + c4 * (theta1 - theta2).cos()
            + 2.0 * c5 * (2.0 * theta1 + theta2).cos()
    }

    /// `∂M/∂θ2`, kg m⁴/rad.
    pub fn d_theta2(&self, theta1: f64, theta2: f64) -> f64 {
        self.section(theta1).d_theta2(theta2)
    }

    /// `(∂M/∂θ1, ∂M/∂θ2)`.
    pub fn gradient(&self, theta1: f64, theta2: f64) -> (f64, f64) {
        (self.d_theta1(theta1, theta2), self.d_theta2(theta1, theta2))
    }
}

impl Section {
    /// `M(θ1, θ2)` on this column.
    pub fn value(&self, theta2: f64) -> f64 {
        let (s, c) = theta2.sin_cos();
        self.alpha + self.beta * c + self.gamma * s
    }

    /// `∂M/∂θ2 = −β sin θ2 + γ cos θ2`.
    pub fn d_theta2(&self, theta2: f64) -> f64 {
        let (s, c) = theta2.sin_cos();
        self.gamma * c - self.beta * s
    }

    /// The two stationary points in `θ2` (maximum `atan2(γ, β)`, minimum that `+ π`), in `[−π, π)`.
    pub fn stationary_points(&self) -> [f64; 2] {
        let d = self.gamma.atan2(self.beta);
        [wrap(d), wrap(d + PI)]
    }

    /// Bound of the rounding error of [`Section::value`]: values this small are zero.
    pub(super) fn noise(&self) -> f64 {
        4.0 * f64::EPSILON * (self.alpha.abs() + self.beta.abs() + self.gamma.abs())
    }

    /// The root in the monotone bracket `(a, b)` with `M(a)`, `M(b)` of opposite signs:
    /// Newton from the midpoint, falling back to bisection whenever a step would leave the
    /// current bracket (`numeric::newton_bracketed`). Converged when the Newton correction `|M/M'|` is `≤ ROOT_TOLERANCE`
    /// (the root is then within that of the returned point), or `M` is exactly zero.
    pub(super) fn refine(&self, a: f64, b: f64, fa: f64) -> f64 {
        let (neg, pos) = if fa < 0.0 { (a, b) } else { (b, a) };
        let stop = NewtonStop {
            value: 0.0,
            step: ROOT_TOLERANCE,
            width: ROOT_TOLERANCE, // bisection alone has shrunk the bracket to the tolerance
            max_iterations: 200,
        };
        newton_bracketed(|x| self.value(x), |x| self.d_theta2(x), neg, pos, 0.5 * (a + b), stop)
    }
}
