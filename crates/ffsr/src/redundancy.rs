//! Redundancy resolution by gradient projection: the joint rates of an arm with more joints
//! than task coordinates (`n > m`) that track the task and, in the null space of the task
//! Jacobian, climb the singularity measure κ.
//!
//! `θ̇ = J⁺ v + (I − J⁺ J) k ∇_θκ`, `v = ẋ_d + K e` (the commanded task velocity: the path's
//! rate plus the feedback `K (X_d − X_e)`, rad/s and m/s in the task coordinates),
//!
//! with `J` the task Jacobian ([`Robot::task_jacobian`], m×n), `J⁺ = Jᵀ(J Jᵀ)⁻¹` its
//! minimum-norm right inverse, `∇_θκ` the gradient of κ at fixed base attitude
//! ([`Robot::task_kappa_gradient`]) and `k` the gain ([`NullspaceOptions::gain`]).
//!
//! Why it works: `J (I − J⁺J) = 0`, so the second term changes no task velocity; and
//! `P = I − J⁺J` is a symmetric projector, so the rate of κ it causes is
//! `∇κᵀ P k ∇κ = k |P ∇κ|² ≥ 0`: the term can only raise κ (to first order), as fast as the
//! self-motion allows. κ does not depend on `φ0` (see [`crate::task`]), so the base rotation
//! the joints cause (Eq. 10) does not change this rate.
//!
//! A square or deficient task (`n ≤ m`) has no null space: the law is then `θ̇ = J⁻¹ v`
//! (square) or the least-squares `θ̇ = (JᵀJ)⁻¹Jᵀ v` (deficient), without a second term.

use crate::error::{Error, show_number};
use crate::kinematics::{Kappa, State};
use crate::model::Robot;
use crate::task::Task;
use nalgebra::{DMatrix, DVector};

/// Largest accepted gain `k` of [`NullspaceOptions`].
pub const MAX_NULLSPACE_GAIN: f64 = 1e6;

/// The options of the gradient-projection law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullspaceOptions {
    /// `k ≥ 0`: the null-space rate per unit gradient, rad/s per (κ per rad); for the planar
    /// pose task κ is in m², so `k` is in rad²/(s m²). 0 turns the term off (plain RMRC with
    /// the pseudo-inverse).
    pub gain: f64,
    /// κ0 > 0: the level κ is to be kept above. With [`NullspaceOptions::always`] false the
    /// null-space term acts only while `κ < κ0`.
    pub threshold: f64,
    /// Climb κ at every configuration (`true`, the default: κ is pushed up before it comes
    /// near κ0), or only while `κ < κ0` (`false`: the task's own motion is left alone above
    /// κ0; the rates then jump when κ crosses κ0).
    pub always: bool,
}

impl Default for NullspaceOptions {
    /// `k = 1 rad²/(s m²)`, κ0 = 0.05 m² (the paper's threshold of the three-link robot,
    /// Sec. 6), climbing always.
    fn default() -> NullspaceOptions {
        NullspaceOptions { gain: 1.0, threshold: 0.05, always: true }
    }
}

impl NullspaceOptions {
    /// Checks `0 ≤ gain ≤` [`MAX_NULLSPACE_GAIN`] and a finite `threshold > 0`; messages
    /// name the scenario fields `method.gain` and `method.threshold`.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.gain.is_finite() && (0.0..=MAX_NULLSPACE_GAIN).contains(&self.gain)) {
            return Err(Error::InvalidParameter {
                field: "method.gain".into(),
                message: format!(
                    "must be a number in [0, {MAX_NULLSPACE_GAIN:e}], got {}",
                    show_number(self.gain)
                ),
            });
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(Error::InvalidParameter {
                field: "method.threshold".into(),
                message: format!(
                    "must be a finite number > 0, got {}",
                    show_number(self.threshold)
                ),
            });
        }
        Ok(())
    }

    /// Whether the null-space term acts at κ.
    pub fn active(&self, kappa: f64) -> bool {
        self.gain > 0.0 && (self.always || kappa < self.threshold)
    }
}

/// The joint rates of the law and their two parts.
#[derive(Debug, Clone, PartialEq)]
pub struct NullspaceRates {
    /// `θ̇ = task + null`, rad/s.
    pub joint_rates: DVector<f64>,
    /// `J⁺ v`, rad/s: the minimum-norm rates of the commanded task velocity.
    pub task: DVector<f64>,
    /// `(I − J⁺J) k ∇κ`, rad/s (zero when inactive or without a null space).
    pub null: DVector<f64>,
    /// κ of the task Jacobian at the state.
    pub kappa: Kappa,
    /// Whether the null-space term acted ([`NullspaceOptions::active`]).
    pub active: bool,
}

/// `J⁺` of a task Jacobian of full rank: `Jᵀ(J Jᵀ)⁻¹` (n > m), `J⁻¹` (square) or
/// `(JᵀJ)⁻¹Jᵀ` (n < m), by Cholesky of the Gram matrix (LU for the square case).
///
/// Errors: [`Error::Singular`] when `J` is rank deficient to working precision.
pub fn pseudo_inverse(j: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let (m, n) = j.shape();
    let singular = || Error::Singular {
        reason: format!("the {m}×{n} task Jacobian has not full rank: no (pseudo-)inverse"),
    };
    match n.cmp(&m) {
        std::cmp::Ordering::Equal => j.clone().try_inverse().ok_or_else(singular),
        std::cmp::Ordering::Greater => {
            let chol = (j * j.transpose()).cholesky().ok_or_else(singular)?;
            Ok(chol.solve(j).transpose())
        }
        std::cmp::Ordering::Less => {
            let chol = (j.transpose() * j).cholesky().ok_or_else(singular)?;
            Ok(chol.solve(&j.transpose()))
        }
    }
}

/// The pure law: `θ̇ = J⁺ v + (I − J⁺J) k g` for a task Jacobian `j` (m×n), a commanded task
/// velocity `v` (m) and a gradient `g` (n), returned as `(J⁺ v, (I − J⁺J) k g)`. The
/// projection is applied as `k (g − J⁺(J g))` (no n×n projector is formed); without a null
/// space (`n ≤ m`) the second part is exactly zero.
///
/// Errors: [`Error::Singular`] as [`pseudo_inverse`]; [`Error::DimensionMismatch`] for `v` or `g`
/// of the wrong length.
pub fn gradient_projection(
    j: &DMatrix<f64>,
    v: &DVector<f64>,
    g: &DVector<f64>,
    gain: f64,
) -> Result<(DVector<f64>, DVector<f64>), Error> {
    let (m, n) = j.shape();
    for (len, want, what) in [(v.len(), m, "task velocity"), (g.len(), n, "gradient")] {
        if len != want {
            return Err(Error::DimensionMismatch { expected: want, got: len, what: what.into() });
        }
    }
    let pinv = pseudo_inverse(j)?;
    let task = &pinv * v;
    let null = if n > m && gain != 0.0 {
        let kg = g * gain;
        let back = &pinv * (j * &kg);
        kg - back
    } else {
        DVector::zeros(n)
    };
    Ok((task, null))
}

/// The law at a state of `robot`: `θ̇ = J⁺ v + (I − J⁺J) k ∇κ` with `J`, κ and `∇κ` of
/// `task` ([`Robot::task_jacobian`], [`Robot::task_kappa`], [`Robot::task_kappa_gradient`]),
/// the term active per [`NullspaceOptions::active`]. `v` is the commanded task velocity
/// `ẋ_d + K e` in the task coordinates (build it with [`Task::select`] and [`Task::error`]).
///
/// Errors: a state that does not fit the robot, invalid options, [`Error::Singular`] where
/// `J` loses rank (the gradient is needed only when the term is active).
pub fn nullspace_rates(
    robot: &Robot,
    state: &State,
    task: Task,
    v: &DVector<f64>,
    options: &NullspaceOptions,
) -> Result<NullspaceRates, Error> {
    options.validate()?;
    let kappa = robot.task_kappa(state, task)?;
    let j = robot.task_jacobian(state, task);
    let redundant = robot.dof() > task.dim();
    let active = redundant && options.active(kappa.value);
    let g =
        if active { robot.task_kappa_gradient(state, task)? } else { DVector::zeros(robot.dof()) };
    let gain = if active { options.gain } else { 0.0 };
    let (task_part, null) = gradient_projection(&j, v, &g, gain)?;
    Ok(NullspaceRates { joint_rates: &task_part + &null, task: task_part, null, kappa, active })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Base, Link};
    use crate::task::tests::{Rng, random_robot};

    #[test]
    fn the_null_space_term_keeps_the_task_velocity_and_raises_kappa() {
        let mut rng = Rng::new(0x5eed_1234_9876_abcd);
        let options = NullspaceOptions { gain: 0.7, ..NullspaceOptions::default() };
        let mut checked = 0;
        for n in 1..=7 {
            let robot = random_robot(&mut rng, n);
            for task in [Task::Pose, Task::Position] {
                if n < task.dim() {
                    continue;
                }
                for _ in 0..10 {
                    let state = State::new(
                        rng.uniform(-3.0, 3.0),
                        (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect(),
                    );
                    let v = DVector::from_fn(task.dim(), |_, _| rng.uniform(-0.5, 0.5));
                    let r = nullspace_rates(&robot, &state, task, &v, &options).unwrap();
                    let j = robot.task_jacobian(&state, task);
                    // The task velocity is the commanded one, with or without the term.
                    let scale = j.amax() * r.null.amax().max(r.task.amax());
                    assert!((&j * &r.joint_rates - &v).amax() <= 1e-12 * scale.max(1.0));
                    assert!((&j * &r.null).amax() <= 1e-12 * scale.max(1e-300), "J·null");
                    assert_eq!(r.active, n > task.dim());
                    if !r.active {
                        assert!(r.null.iter().all(|v| *v == 0.0));
                        continue;
                    }
                    // dκ/dt of the term alone: ∇κ·θ̇_null = k |P∇κ|² ≥ 0 …
                    let g = robot.task_kappa_gradient(&state, task).unwrap();
                    let rate = g.dot(&r.null);
                    assert!(rate >= 0.0, "n {n} {task}: dκ/dt = {rate}");
                    assert!(
                        (rate - r.null.norm_squared() / options.gain).abs()
                            <= 1e-9 * rate.max(1e-12)
                    );
                    // … and κ itself rises along it (a small step of the joints alone; κ does
                    // not depend on φ0), by the first-order amount.
                    let h = 1e-5 / r.null.amax().max(1e-12);
                    let moved: Vec<f64> =
                        state.joints.iter().zip(r.null.iter()).map(|(a, b)| a + h * b).collect();
                    let after = robot
                        .task_kappa(&State::new(state.base_attitude, moved), task)
                        .unwrap()
                        .value;
                    let gain = after - r.kappa.value;
                    assert!(gain > 0.0, "n {n} {task}: κ {} → {after}", r.kappa.value);
                    assert!((gain - h * rate).abs() <= 1e-3 * h * rate, "{gain} vs {}", h * rate);
                    checked += 1;
                }
            }
        }
        assert!(checked >= 90, "{checked} redundant cases");
    }

    #[test]
    fn below_threshold_only_and_validation() {
        let robot = Robot::new(
            None,
            Base { mass: 400.0, inertia: 60.0, joint_offset: 0.5 },
            (0..4).map(|_| Link::slender_rod(40.0, 2.0)).collect(),
        )
        .unwrap();
        let state = State::new(0.2, vec![0.3, 0.6, -0.4, 0.9]);
        let v = DVector::from_vec(vec![0.01, 0.02, -0.03]);
        let k = robot.task_kappa(&state, Task::Pose).unwrap().value;
        let low = NullspaceOptions { threshold: 0.5 * k, always: false, ..Default::default() };
        let r = nullspace_rates(&robot, &state, Task::Pose, &v, &low).unwrap();
        assert!(!r.active && r.null.iter().all(|v| *v == 0.0));
        let high = NullspaceOptions { threshold: 2.0 * k, always: false, ..Default::default() };
        assert!(nullspace_rates(&robot, &state, Task::Pose, &v, &high).unwrap().active);
        let e = NullspaceOptions { gain: -1.0, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.to_string(), "method.gain must be a number in [0, 1e6], got -1");
        let e = NullspaceOptions { threshold: 0.0, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.to_string(), "method.threshold must be a finite number > 0, got 0");
        let e = gradient_projection(
            &DMatrix::identity(2, 3),
            &DVector::zeros(3),
            &DVector::zeros(3),
            1.0,
        )
        .unwrap_err();
        assert!(matches!(e, Error::DimensionMismatch { expected: 2, got: 3, .. }), "{e}");
    }

    #[test]
    fn the_pseudo_inverse_is_a_right_or_left_inverse() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.5, -0.3, 1.0, 2.0]);
        let p = pseudo_inverse(&j).unwrap();
        assert!((&j * &p - DMatrix::identity(2, 2)).amax() < 1e-14);
        let jt = j.transpose();
        let q = pseudo_inverse(&jt).unwrap();
        assert!((&q * &jt - DMatrix::identity(2, 2)).amax() < 1e-14);
        // Against nalgebra's SVD pseudo-inverse (an independent computation).
        let svd = j.clone().pseudo_inverse(1e-14).unwrap();
        assert!((&p - &svd).amax() < 1e-13);
        let rank1 = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]);
        assert!(matches!(pseudo_inverse(&rank1), Err(Error::Singular { .. })));
    }
}
