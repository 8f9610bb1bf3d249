//! The task a planar robot tracks: which rows of the end-effector pose `X_e = (φ_e, x, y)` a
//! path prescribes, and the task quantities that follow from [`Robot::jacobian`] — the task
//! Jacobian, the task error, κ and its gradient in the joint angles.
//!
//! - [`Task::Pose`]: rows `φ_e, x, y` (the paper's task; `J_g` itself, 3×n).
//! - [`Task::Position`]: rows `x, y` (the position of the end-effector, any attitude; 2×n,
//!   square for a two-link arm).
//!
//! κ of the task Jacobian `J` (m×n) follows [`KappaDefinition::of`]: `|det J|` when square,
//! `√det(J Jᵀ)` when redundant, `√det(Jᵀ J)` when deficient. For three links and the pose
//! task it is [`Robot::kappa`] (the paper's `|det J_g|`, Eq. 36), bit for bit.
//!
//! # Independence of the base attitude
//! `J_g(φ0, θ) = diag(1, R(φ0)) J_g(0, θ)`: the attitude row does not depend on `φ0` and the
//! position rows turn with the base (only angle differences enter `I_θ/I_ω`, Eq. 10). A rotation
//! changes no singular value, so κ of either task depends on `θ` alone, and its gradient
//! `∂κ/∂θ` at fixed `φ0` is also its rate along the zero-momentum motion.

use crate::error::Error;
use crate::kinematics::{Kappa, KappaDefinition, Pose, State, kappa_gradient_of, kappa_of};
use crate::model::Robot;
use nalgebra::{DMatrix, DVector};
use std::str::FromStr;

/// The rows of `X_e = (φ_e, x, y)` a planar robot tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Task {
    /// `(φ_e, x, y)`: attitude and position (needs at least three links to be tracked).
    #[default]
    Pose,
    /// `(x, y)`: position only (needs at least two links).
    Position,
}

impl Task {
    /// The names of the tasks as written in scenario files (`task = "position"`).
    pub const NAMES: &'static [&'static str] = &["pose", "position"];

    /// `pose` or `position`.
    pub fn name(self) -> &'static str {
        match self {
            Task::Pose => "pose",
            Task::Position => "position",
        }
    }

    /// The number of task coordinates `m` (3 or 2).
    pub fn dim(self) -> usize {
        self.rows().len()
    }

    /// The rows of `J_g` (and of `X_e`) the task keeps: `[0, 1, 2]` or `[1, 2]`.
    pub fn rows(self) -> &'static [usize] {
        match self {
            Task::Pose => &[0, 1, 2],
            Task::Position => &[1, 2],
        }
    }

    /// The task coordinates of a pose-shaped vector `(φ_e, x, y)` (a pose, a pose rate, a
    /// pose error): all three, or `(x, y)`.
    pub fn select(self, pose_vector: [f64; 3]) -> DVector<f64> {
        DVector::from_iterator(self.dim(), self.rows().iter().map(|&r| pose_vector[r]))
    }

    /// The task error `e = X_d − X_e` in the task coordinates (rad, m), as the planner feeds
    /// it back: `(φ_d − φ_e, x_d − x_e, y_d − y_e)` or `(x_d − x_e, y_d − y_e)`. The attitudes
    /// are the planner's continuous (unwrapped) angles, so no wrapping.
    pub fn error(self, desired: &Pose, actual: &Pose) -> DVector<f64> {
        self.select([
            desired.attitude - actual.attitude,
            desired.x - actual.x,
            desired.y - actual.y,
        ])
    }

    /// The rows of a 3×n matrix in the row order of `J_g` that the task keeps (m×n).
    pub fn select_rows(self, j: &nalgebra::Matrix3xX<f64>) -> DMatrix<f64> {
        let rows = self.rows();
        DMatrix::from_fn(rows.len(), j.ncols(), |r, c| j[(rows[r], c)])
    }

    /// The definition of κ that applies to a robot of `links` joints on this task.
    pub fn kappa_definition(self, links: usize) -> KappaDefinition {
        KappaDefinition::of(self.dim(), links)
    }

    /// Errors unless a robot of `links` joints can track this task (`n ≥ m`: otherwise its
    /// task Jacobian has rank below `m` everywhere and a general path cannot be followed).
    /// The message names the scenario field `task`.
    pub fn check_links(self, links: usize) -> Result<(), Error> {
        if links >= self.dim() {
            return Ok(());
        }
        let hint = match self {
            Task::Pose => " (a two-link arm tracks task = \"position\")",
            Task::Position => "",
        };
        Err(Error::InvalidParameter {
            field: "task".into(),
            message: format!(
                "'{}' has {} coordinates and needs at least {} links; this robot has {links}{hint}",
                self.name(),
                self.dim(),
                self.dim()
            ),
        })
    }
}

impl std::fmt::Display for Task {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Task {
    type Err = Error;
    fn from_str(s: &str) -> Result<Task, Error> {
        match s {
            "pose" => Ok(Task::Pose),
            "position" => Ok(Task::Position),
            other => Err(Error::InvalidParameter {
                field: "task".into(),
                message: format!("must be one of {}, got '{other}'", Task::NAMES.join(", ")),
            }),
        }
    }
}

impl Robot {
    /// The task Jacobian (m×n): the task's rows of [`Robot::jacobian`], so that the task
    /// velocity is `J θ̇` (rad/s, m/s per rad/s).
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn task_jacobian(&self, state: &State, task: Task) -> DMatrix<f64> {
        task.select_rows(&self.jacobian(state))
    }

    /// κ of the task Jacobian for any number of links ([`KappaDefinition`]). For three links
    /// and [`Task::Pose`] this is [`Robot::kappa`] (the same operations, the same bits).
    ///
    /// Errors: a state that does not fit the robot ([`Robot::check_state`]).
    pub fn task_kappa(&self, state: &State, task: Task) -> Result<Kappa, Error> {
        self.check_state(state)?;
        if task == Task::Pose && self.dof() == 3 {
            return Ok(Kappa {
                value: self.kappa(state)?,
                definition: KappaDefinition::Determinant,
            });
        }
        Ok(kappa_of(&self.task_jacobian(state, task)))
    }

    /// `∇_θ κ = (∂κ/∂θ_1, …, ∂κ/∂θ_n)` of the task's κ at fixed base attitude ([`kappa_gradient_of`]
    /// with the task's rows of [`Robot::jacobian_partials`]); κ's units per rad. κ does not
    /// depend on `φ0` (module docs), so this is also `dκ/dt = ∇_θκ · θ̇` along the
    /// zero-momentum motion.
    ///
    /// Errors: a state that does not fit the robot; [`Error::Singular`] where κ = 0.
    pub fn task_kappa_gradient(&self, state: &State, task: Task) -> Result<DVector<f64>, Error> {
        self.check_state(state)?;
        let j = self.task_jacobian(state, task);
        let partials: Vec<DMatrix<f64>> =
            self.jacobian_partials(state).iter().map(|d| task.select_rows(d)).collect();
        kappa_gradient_of(&j, &partials)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::{Base, Link};

    /// xorshift64 uniform numbers in `[lo, hi)`, deterministic.
    pub(crate) struct Rng(u64);
    impl Rng {
        pub(crate) fn new(seed: u64) -> Rng {
            Rng(seed | 1)
        }
        pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A random robot of `n` links (masses 5–500 kg, lengths 0.5–5 m, any CoM fraction).
    pub(crate) fn random_robot(rng: &mut Rng, n: usize) -> Robot {
        let base = Base {
            mass: rng.uniform(100.0, 1000.0),
            inertia: rng.uniform(10.0, 200.0),
            joint_offset: rng.uniform(0.0, 1.5),
        };
        let links = (0..n)
            .map(|_| Link {
                mass: rng.uniform(5.0, 500.0),
                inertia: rng.uniform(0.0, 100.0),
                length: rng.uniform(0.5, 5.0),
                com: rng.uniform(0.0, 1.0),
            })
            .collect();
        Robot::new(None, base, links).unwrap()
    }

    fn random_state(rng: &mut Rng, n: usize) -> State {
        State::new(rng.uniform(-3.0, 3.0), (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect())
    }

    #[test]
    fn three_link_pose_kappa_is_robot_kappa_bit_for_bit() {
        let mut rng = Rng::new(7);
        for robot in [Robot::paper(), random_robot(&mut rng, 3)] {
            for _ in 0..200 {
                let s = random_state(&mut rng, 3);
                let k = robot.task_kappa(&s, Task::Pose).unwrap();
                assert_eq!(k.definition, KappaDefinition::Determinant);
                assert_eq!(k.value.to_bits(), robot.kappa(&s).unwrap().to_bits());
            }
        }
    }

    #[test]
    fn kappa_is_the_product_of_singular_values_for_every_length() {
        // An independent computation: nalgebra's SVD of the task Jacobian.
        let mut rng = Rng::new(11);
        for n in 1..=7 {
            let robot = random_robot(&mut rng, n);
            for task in [Task::Pose, Task::Position] {
                for _ in 0..20 {
                    let s = random_state(&mut rng, n);
                    let j = robot.task_jacobian(&s, task);
                    let want: f64 = j.clone().svd(false, false).singular_values.iter().product();
                    let k = robot.task_kappa(&s, task).unwrap();
                    assert_eq!(k.definition, KappaDefinition::of(task.dim(), n));
                    assert!(
                        (k.value - want).abs() <= 1e-10 * want.max(1e-3),
                        "n {n} {task}: κ {} vs Π σ {want}",
                        k.value
                    );
                }
            }
        }
    }

    #[test]
    fn kappa_does_not_depend_on_the_base_attitude() {
        let mut rng = Rng::new(13);
        for n in 1..=6 {
            let robot = random_robot(&mut rng, n);
            for task in [Task::Pose, Task::Position] {
                let s = random_state(&mut rng, n);
                let k0 = robot.task_kappa(&s, task).unwrap().value;
                let g0 = robot.task_kappa_gradient(&s, task).unwrap();
                for phi0 in [-2.5, -0.4, 0.0, 1.1, 3.0] {
                    let t = State::new(phi0, s.joints.clone());
                    let k = robot.task_kappa(&t, task).unwrap().value;
                    assert!((k - k0).abs() <= 1e-12 * k0.max(1.0), "n {n} {task}: {k} vs {k0}");
                    let g = robot.task_kappa_gradient(&t, task).unwrap();
                    assert!((&g - &g0).amax() <= 1e-10 * g0.amax().max(1.0), "n {n} {task}");
                }
            }
        }
    }

    #[test]
    fn kappa_gradient_equals_central_differences() {
        let mut rng = Rng::new(17);
        let h = 1e-6;
        for n in 1..=6 {
            for _ in 0..4 {
                let robot = random_robot(&mut rng, n);
                for task in [Task::Pose, Task::Position] {
                    let s = random_state(&mut rng, n);
                    let g = robot.task_kappa_gradient(&s, task).unwrap();
                    let kappa = |joints: Vec<f64>| {
                        robot.task_kappa(&State::new(s.base_attitude, joints), task).unwrap().value
                    };
                    for k in 0..n {
                        let (mut up, mut down) = (s.joints.clone(), s.joints.clone());
                        up[k] += h;
                        down[k] -= h;
                        let fd = (kappa(up) - kappa(down)) / (2.0 * h);
                        let scale = g.amax().max(kappa(s.joints.clone()));
                        assert!(
                            (g[k] - fd).abs() <= 1e-7 * scale,
                            "n {n} {task} joint {k}: {} vs central difference {fd}",
                            g[k]
                        );
                    }
                    // The base attitude's partial is zero (κ is rotation invariant).
                    let (mut a, mut b) = (s.clone(), s.clone());
                    a.base_attitude += h;
                    b.base_attitude -= h;
                    let d0 = (robot.task_kappa(&a, task).unwrap().value
                        - robot.task_kappa(&b, task).unwrap().value)
                        / (2.0 * h);
                    assert!(d0.abs() <= 1e-7 * g.amax().max(1.0), "n {n} {task}: ∂κ/∂φ0 = {d0}");
                }
            }
        }
    }

    #[test]
    fn jacobian_partials_equal_central_differences() {
        let mut rng = Rng::new(19);
        let h = 1e-6;
        for n in 1..=6 {
            let robot = random_robot(&mut rng, n);
            let s = random_state(&mut rng, n);
            let parts = robot.jacobian_partials(&s);
            for k in 0..n {
                let (mut up, mut down) = (s.clone(), s.clone());
                up.joints[k] += h;
                down.joints[k] -= h;
                let fd = (robot.jacobian(&up) - robot.jacobian(&down)) / (2.0 * h);
                let err = (&parts[k] - &fd).amax();
                assert!(err <= 1e-7 * fd.amax().max(1.0), "n {n} joint {k}: {err}");
            }
        }
    }

    #[test]
    fn the_gradient_where_kappa_is_zero_is_an_error() {
        let dj = [DMatrix::identity(2, 2), DMatrix::identity(2, 2)];
        // Square and redundant matrices of rank 1.
        for j in [
            DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]),
            DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0]),
        ] {
            assert_eq!(kappa_of(&j).value, 0.0);
            let dj: Vec<_> =
                (0..j.ncols()).map(|_| DMatrix::from_element(2, j.ncols(), 0.5)).collect();
            let e = kappa_gradient_of(&j, &dj).unwrap_err();
            assert!(matches!(e, Error::Singular { .. }), "{e}");
        }
        assert!(kappa_gradient_of(&DMatrix::identity(2, 2), &dj).is_ok());
    }

    #[test]
    fn task_names_parse_and_links_are_checked() {
        assert_eq!("pose".parse::<Task>().unwrap(), Task::Pose);
        assert_eq!("position".parse::<Task>().unwrap(), Task::Position);
        let e = "orientation".parse::<Task>().unwrap_err().to_string();
        assert_eq!(e, "task must be one of pose, position, got 'orientation'");
        assert!(Task::Pose.check_links(3).is_ok() && Task::Position.check_links(2).is_ok());
        let e = Task::Pose.check_links(2).unwrap_err().to_string();
        assert!(e.starts_with("task 'pose' has 3 coordinates and needs at least 3 links"), "{e}");
        assert!(Task::Position.check_links(1).is_err());
        let p = Pose::new(0.3, 1.0, 2.0);
        let q = Pose::new(0.1, 0.5, 2.5);
        assert_eq!(Task::Position.error(&p, &q).as_slice(), &[0.5, -0.5]);
        assert_eq!(Task::Pose.error(&p, &q).len(), 3);
    }
}
