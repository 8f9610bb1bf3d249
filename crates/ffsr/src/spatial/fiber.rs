//! The fiber of an end-effector pose of a 6-joint spatial free-floating robot: the
//! configurations `(R0, θ)` with that pose.
//!
//! **Virtual arm.** With the system centre of mass at the origin, the end-effector pose is
//! `R0 · f(θ)`, `f(θ) = (R̃_e(θ), p̃_e(θ) − ρ̃(θ))` in base axes; so for a given base
//! orientation `R0` the fiber is a fixed-base inverse kinematics problem
//! `f(θ) = R0ᵀ S`. Its Jacobian in base axes is `J_f = J̃_g − [B̃_ω; B̃_ω × f_p]` (column-wise:
//! the generalized Jacobian minus the end-effector motion that the base rotation carries).
//!
//! **Enumeration.** At the trigger attitude the roots are the Newton solutions from the
//! current joints and from flip seeds (for each interior joint `j`: `θ_j → −θ_j` alone, and
//! with `θ_{j±1} + π`, the wrist- and elbow-flip shapes); each root is continued along rays
//! of base rotation `R0 = exp([r d]ₓ) R0_S` (world axes), `d` on a Fibonacci sphere, by
//! warm-started Newton, a ray ending where Newton fails or jumps. Both signs of `det J_g`
//! appear (exact tracking never changes the sign: `κ` does not depend on `R0`, so
//! `det J_g = 0` is a fixed surface of joint space). Joint angles are taken modulo 2π
//! nearest the current ones.

use super::kinematics::Core;
use super::model::SpatialRobot;
use crate::robot::FreeFloating;
use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Newton iterations of one fiber IK solve.
pub const IK_ITERATIONS: usize = 25;
/// Largest Newton step of the IK, rad (max norm).
const IK_MAX_STEP: f64 = 0.3;
/// Residual an IK solution must reach (rad and m).
pub const IK_TOLERANCE: f64 = 1e-12;
/// Largest joint change between neighbouring points of a ray, rad (a larger jump left the
/// branch).
const RAY_MAX_JUMP: f64 = 0.5;

/// One point of the fiber.
#[derive(Debug, Clone, PartialEq)]
pub struct FiberPoint {
    /// Base rotation from the trigger attitude, rotation vector in world axes, rad.
    pub rotation: Vector3<f64>,
    /// Base orientation `exp([rotation]ₓ) R0_S`.
    pub base: UnitQuaternion<f64>,
    /// Joints (rad; revolute joints within π of the trigger's).
    pub joints: Vec<f64>,
    /// `κ = |det J_g|`.
    pub kappa: f64,
    /// Sign of `det J_g` (±1).
    pub sign: f64,
    /// Index of the root the point was continued from (0: the trigger's own configuration).
    pub root: usize,
}

/// The virtual-arm pose `(R̃_e, p̃_e − ρ̃)` of a filled core.
fn virtual_pose(robot: &SpatialRobot, core: &Core) -> (Matrix3<f64>, Vector3<f64>) {
    (core.ee_rot(robot), core.ee_pos - core.rho)
}

/// Signed `det J̃_g` of a filled core (6 joints).
pub(super) fn det_jg(core: &Core) -> f64 {
    Matrix6::from_fn(|r, i| core.column(i)[r]).determinant()
}

/// Newton on `f(θ) = (rot, pos)` (base axes) from `seed`; `None` when it does not reach
/// [`IK_TOLERANCE`].
pub(super) fn fiber_ik(
    robot: &SpatialRobot,
    core: &mut Core,
    rot: &Matrix3<f64>,
    pos: &Vector3<f64>,
    seed: &[f64],
) -> Option<Vec<f64>> {
    let mut q = seed.to_vec();
    for it in 0..=IK_ITERATIONS {
        robot.fill(&q, core).ok()?;
        let (f_r, f_p) = virtual_pose(robot, core);
        // Through the quaternion: `Rotation3::scaled_axis` of a matrix a rounding away from
        // orthonormal near the identity can be NaN (acos of a value above 1).
        let e_r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            rot * f_r.transpose(),
        ))
        .scaled_axis();
        let e_p = pos - f_p;
        let err = Vector6::new(e_r.x, e_r.y, e_r.z, e_p.x, e_p.y, e_p.z);
        if !err.iter().all(|v| v.is_finite()) {
            return None;
        }
        if err.amax() <= IK_TOLERANCE {
            return Some(q);
        }
        if it == IK_ITERATIONS {
            return None;
        }
        let j = Matrix6::from_fn(|r, i| {
            let b = core.bw(i);
            let v = if r < 3 { core.jw(i) - b } else { core.jv(i) - b.cross(&f_p) };
            v[r % 3]
        });
        let mut dq = j.lu().solve(&err)?;
        let big = dq.amax();
        if big > IK_MAX_STEP {
            dq *= IK_MAX_STEP / big;
        }
        for i in 0..6 {
            q[i] += dq[i];
        }
    }
    None
}

/// A configuration of the fiber of `pose` (world) at base orientation `r0`: Newton
/// ([`fiber_ik`]) on the virtual arm's pose `f(θ) = R0ᵀ S` from `seed`; `None` when it does
/// not reach [`IK_TOLERANCE`]. The spatial robot's fiber in the robot vocabulary
/// ([`crate::robot::FreeFloating::fiber`], 6 joints).
pub(crate) fn fiber_at(
    robot: &SpatialRobot,
    core: &mut Core,
    pose: &Isometry3<f64>,
    r0: &UnitQuaternion<f64>,
    seed: &[f64],
) -> Option<Vec<f64>> {
    let inv = r0.inverse();
    let rot = (inv * pose.rotation).to_rotation_matrix().into_inner();
    fiber_ik(robot, core, &rot, &(inv * pose.translation.vector), seed)
}

/// `v` moved by a multiple of 2π to within π of `near` (revolute joints only).
pub(super) fn wrap_near(robot: &SpatialRobot, q: &[f64], near: &[f64]) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    q.iter()
        .zip(near)
        .zip(&robot.prismatic)
        .map(|((v, c), p)| if *p { *v } else { c + (v - c - tau * ((v - c) / tau).round()) })
        .collect()
}

/// `count` unit vectors on a Fibonacci sphere (deterministic, nearly uniform).
pub(super) fn sphere_directions(count: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * k as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// How the fiber is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberSampling {
    /// Ray directions.
    pub directions: usize,
    /// Continuation step along a ray, rad.
    pub radius_step: f64,
    /// Largest base rotation, rad.
    pub max_rotation: f64,
}

/// Fiber points of the end-effector pose `pose` (world) around the trigger state
/// `(r0_s, q_s)` (module docs). The trigger state itself is not included.
pub fn fiber_points(
    robot: &SpatialRobot,
    pose: &Isometry3<f64>,
    r0_s: &UnitQuaternion<f64>,
    q_s: &[f64],
    sampling: &FiberSampling,
) -> Vec<FiberPoint> {
    let mut core = Core::ZERO;
    let n = q_s.len();
    // The robot's fiber at a base orientation (the vocabulary's, [`fiber_at`]).
    let fiber = |base: &UnitQuaternion<f64>, seed: &[f64]| robot.fiber(pose, base, seed).ok();
    // Roots at the trigger attitude.
    let pi = std::f64::consts::PI;
    let mut seeds = vec![q_s.to_vec()];
    for j in 0..n {
        let mut a = q_s.to_vec();
        a[j] = -a[j];
        seeds.push(a.clone());
        if j > 0 && j + 1 < n {
            a[j - 1] += pi;
            a[j + 1] += pi;
            seeds.push(a);
        }
    }
    let mut roots: Vec<Vec<f64>> = Vec::new();
    for seed in &seeds {
        if let Some(q) = fiber(r0_s, seed) {
            let q = wrap_near(robot, &q, q_s);
            let fresh = roots.iter().all(|r| r.iter().zip(&q).any(|(a, b)| (a - b).abs() > 1e-6));
            if fresh {
                roots.push(q);
            }
        }
    }
    let mut out = Vec::new();
    let mut push = |core: &mut Core, rotation: Vector3<f64>, base, q: &[f64], root| {
        if robot.fill(q, core).is_ok() {
            let det = det_jg(core);
            out.push(FiberPoint {
                rotation,
                base,
                joints: wrap_near(robot, q, q_s),
                kappa: det.abs(),
                sign: det.signum(),
                root,
            });
        }
    };
    for (b, root) in roots.iter().enumerate() {
        if b > 0 {
            push(&mut core, Vector3::zeros(), *r0_s, root, b);
        }
        let rays = (sampling.max_rotation / sampling.radius_step).floor() as usize;
        for d in sphere_directions(sampling.directions) {
            let mut prev = root.clone();
            for k in 1..=rays {
                let rotation = d * (k as f64 * sampling.radius_step);
                let base = UnitQuaternion::from_scaled_axis(rotation) * r0_s;
                let Some(q) = fiber(&base, &prev) else { break };
                if q.iter().zip(&prev).any(|(a, c)| (a - c).abs() > RAY_MAX_JUMP) {
                    break;
                }
                push(&mut core, rotation, base, &q, b);
                prev = q;
            }
        }
    }
    out
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::UR5_SATELLITE;

    #[test]
    fn every_fiber_point_has_the_pose_and_both_signs_appear() {
        let robot = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
        let q: Vec<f64> = [9.07, -72.67, 89.33, -102.83, 8.36, -0.84]
            .iter()
            .map(|v: &f64| v.to_radians())
            .collect();
        let r0 = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.05);
        let pose = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let s = FiberSampling {
            directions: 12,
            radius_step: 2f64.to_radians(),
            max_rotation: 10f64.to_radians(),
        };
        let points = fiber_points(&robot, &pose, &r0, &q, &s);
        assert!(points.len() > 50, "{}", points.len());
        let own = robot.kinematics(&r0, &q).unwrap();
        let own_sign = own.jacobian_base.fixed_view::<6, 6>(0, 0).determinant().signum();
        assert!(points.iter().any(|p| p.sign != own_sign), "the other sheet");
        for p in &points {
            // Independent: the public kinematics at the point's base orientation and joints.
            let k = robot.kinematics(&p.base, &p.joints).unwrap();
            let dp = (k.ee_pose.translation.vector - pose.translation.vector).norm();
            let dr = k.ee_pose.rotation.angle_to(&pose.rotation);
            assert!(dp < 1e-11 && dr < 1e-11, "{dp} {dr}");
            assert!((k.kappa - p.kappa).abs() < 1e-12);
            assert!(
                p.joints.iter().zip(&q).all(|(a, b)| (a - b).abs() <= std::f64::consts::PI + 1e-12)
            );
        }
    }
}
