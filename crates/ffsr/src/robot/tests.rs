//! The vocabulary against independent computations: `J_g` by central differences of the
//! momentum-constrained motion (the joints along a line, the base attitude integrated along
//! it), the base attitude re-integrated from the joint columns, κ against its definition,
//! the fiber (closed form against Newton), the torques against the power balance.

use super::{FIBER_TOLERANCE, FreeFloating, fiber_newton};
use crate::kinematics::KappaDefinition;
use crate::model::{Base, Link, Robot};
use crate::nonholonomic::JointPath;
use nalgebra::DMatrix;

/// The joint path `q(s) = q0 + s·d + s²·c`.
struct Curve {
    q0: Vec<f64>,
    d: Vec<f64>,
    c: Vec<f64>,
}

impl JointPath for Curve {
    fn joints(&self, s: f64, out: &mut [f64]) {
        for i in 0..out.len() {
            out[i] = self.q0[i] + s * self.d[i] + s * s * self.c[i];
        }
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        for i in 0..out.len() {
            out[i] = self.d[i] + 2.0 * s * self.c[i];
        }
    }
}

fn planar(n: usize) -> Robot {
    if n == 3 {
        return Robot::paper();
    }
    let links = (0..n).map(|i| Link::slender_rod(20.0 + 5.0 * i as f64, 1.5 + 0.3 * i as f64));
    Robot::new(None, Base { mass: 300.0, inertia: 40.0, joint_offset: 0.5 }, links.collect())
        .unwrap()
}

/// `J_g d` against `(X(+ε) ⊖ X(−ε)) / 2ε` along `q0 + s d`, the base attitude at `±ε` from
/// [`FreeFloating::base_motion`].
fn check_jacobian<R: FreeFloating>(robot: &R, attitude: &R::Attitude, q0: &[f64], d: &[f64]) {
    let path = Curve { q0: q0.to_vec(), d: d.to_vec(), c: vec![0.0; q0.len()] };
    let eps = 1e-4;
    let at = |s: f64| {
        let a = robot.base_motion(attitude, &path, (0.0, s), 16).unwrap();
        let mut q = vec![0.0; q0.len()];
        path.joints(s, &mut q);
        robot.ee_pose(&a, &q).unwrap()
    };
    let fd = robot.pose_error(&at(eps), &at(-eps)) / (2.0 * eps);
    let j = robot.jacobian(attitude, q0).unwrap();
    let twist = &j * nalgebra::DVector::from_column_slice(d);
    let err = (&fd - &twist).amax();
    assert!(err <= 1e-6 * (1.0 + twist.amax()), "J_g d {twist} vs differences {fd}: {err:e}");
}

/// κ of the trait against its definition, computed here from `J_g`.
fn check_kappa<R: FreeFloating>(robot: &R, attitude: &R::Attitude, q: &[f64]) -> KappaDefinition {
    let j: DMatrix<f64> = robot.jacobian(attitude, q).unwrap();
    let k = robot.kappa(attitude, q).unwrap();
    let (m, n) = j.shape();
    let expected = if m == n {
        assert_eq!(k.definition, KappaDefinition::Determinant);
        j.determinant().abs()
    } else if n > m {
        assert_eq!(k.definition, KappaDefinition::Redundant);
        (&j * j.transpose()).determinant().sqrt()
    } else {
        assert_eq!(k.definition, KappaDefinition::Deficient);
        (j.transpose() * &j).determinant().sqrt()
    };
    assert!((k.value - expected).abs() <= 1e-9 * expected.max(1e-12), "{} vs {expected}", k.value);
    k.definition
}

/// `dT/dt = τ · θ̇` along `q(t) = q0 + t v + ½ t² a` at `t = 0` (central differences of the
/// kinetic energy `kinetic(q, q̇)`).
fn check_power<R: FreeFloating>(
    robot: &R,
    q0: &[f64],
    v: &[f64],
    a: &[f64],
    kinetic: impl Fn(&[f64], &[f64]) -> f64,
) {
    let state = |t: f64| -> (Vec<f64>, Vec<f64>) {
        let q = (0..q0.len()).map(|i| q0[i] + t * v[i] + 0.5 * t * t * a[i]).collect();
        let qd = (0..q0.len()).map(|i| v[i] + t * a[i]).collect();
        (q, qd)
    };
    let h = 1e-5;
    let (qp, vp) = state(h);
    let (qm, vm) = state(-h);
    let d_energy = (kinetic(&qp, &vp) - kinetic(&qm, &vm)) / (2.0 * h);
    let tau = robot.joint_torques(q0, v, a).unwrap();
    let power: f64 = tau.iter().zip(v).map(|(t, w)| t * w).sum();
    assert!(
        (power - d_energy).abs() <= 1e-6 * (1.0 + power.abs()),
        "τ·θ̇ {power} vs dT/dt {d_energy}"
    );
}

#[test]
fn planar_jacobian_is_the_constrained_motion_and_kappa_its_definition() {
    for (n, definition) in [
        (2, KappaDefinition::Deficient),
        (3, KappaDefinition::Determinant),
        (4, KappaDefinition::Redundant),
        (6, KappaDefinition::Redundant),
    ] {
        let robot = planar(n);
        let q: Vec<f64> = (0..n).map(|i| 0.4 - 0.35 * i as f64).collect();
        let d: Vec<f64> = (0..n).map(|i| 0.7 + 0.2 * (i as f64).cos()).collect();
        check_jacobian(&robot, &0.3, &q, &d);
        assert_eq!(check_kappa(&robot, &0.3, &q), definition, "n = {n}");
    }
    // The paper's fast path gives the same κ.
    let paper = Robot::paper();
    let s = crate::State::new(0.3, vec![-0.6, 0.5, -0.1]);
    let k = FreeFloating::kappa(&paper, &0.3, &s.joints).unwrap();
    let fast = paper.kappa(&s).unwrap();
    assert!((k.value - fast).abs() <= 1e-14 * fast, "{} vs {fast}", k.value);
}

#[test]
fn planar_base_attitude_is_the_integral_of_the_joint_columns() {
    // φ0(1) − φ0(0) = ∫ Σ_i (J_g[0, i] − 1) θ'_i ds (the attitude row of J_g less the joint's
    // own turn, Eq. 16), by composite Simpson, against the trait's RK4.
    for n in [2, 3, 5] {
        let robot = planar(n);
        let path = Curve {
            q0: (0..n).map(|i| 0.2 * i as f64 - 0.5).collect(),
            d: (0..n).map(|i| 0.9 - 0.4 * i as f64).collect(),
            c: (0..n).map(|i| 0.3 * (i as f64 + 1.0).sin()).collect(),
        };
        let integrand = |s: f64| {
            let (mut q, mut r) = (vec![0.0; n], vec![0.0; n]);
            path.joints(s, &mut q);
            path.rates(s, &mut r);
            // (J_g does not depend on φ0.)
            let j = FreeFloating::jacobian(&robot, &0.0, &q).unwrap();
            (0..n).map(|i| (j[(0, i)] - 1.0) * r[i]).sum::<f64>()
        };
        let m = 2000;
        let h = 1.0 / m as f64;
        let simpson: f64 = (0..m)
            .map(|k| {
                let s = k as f64 * h;
                h / 6.0 * (integrand(s) + 4.0 * integrand(s + 0.5 * h) + integrand(s + h))
            })
            .sum();
        let rk4 = robot.base_motion(&0.7, &path, (0.0, 1.0), 200).unwrap();
        assert!((rk4 - 0.7 - simpson).abs() < 1e-10, "n = {n}: {} vs {simpson}", rk4 - 0.7);
        // And the base angular velocity is the same columns.
        let (mut q, mut r) = (vec![0.0; n], vec![0.0; n]);
        path.joints(0.4, &mut q);
        path.rates(0.4, &mut r);
        let w = robot.base_angular_velocity(&0.7, &q, &r).unwrap();
        assert!((w[0] - integrand(0.4)).abs() < 1e-12);
    }
}

#[test]
fn planar_fiber_closed_form_is_newtons_and_keeps_the_pose() {
    let robot = Robot::paper();
    let q0 = [-0.6109, 0.4712, -0.0873];
    let pose = robot.ee_pose(&0.3142, &q0).unwrap();
    for phi0 in [0.3142, 0.2, -0.4, 1.1] {
        let closed = robot.fiber(&pose, &phi0, &q0).unwrap();
        let newton = fiber_newton(&robot, &pose, &phi0, &q0).unwrap();
        for (a, b) in closed.iter().zip(&newton) {
            assert!((a - b).abs() < 1e-8, "φ0 = {phi0}: {closed:?} vs {newton:?}");
        }
        let e = robot.pose_error(&pose, &robot.ee_pose(&phi0, &closed).unwrap());
        assert!(e.amax() < 1e-12, "{e}");
    }
    // At the start's own attitude the fiber is the start.
    let same = robot.fiber(&pose, &0.3142, &q0).unwrap();
    assert!(same.iter().zip(&q0).all(|(a, b)| (a - b).abs() < 1e-12), "{same:?}");
    // A redundant arm: Newton.
    let robot = planar(4);
    let q0 = [0.3, -0.5, 0.4, 0.2];
    let pose = robot.ee_pose(&0.0, &q0).unwrap();
    let q = robot.fiber(&pose, &0.15, &q0).unwrap();
    assert!(robot.pose_error(&pose, &robot.ee_pose(&0.15, &q).unwrap()).amax() <= FIBER_TOLERANCE);
}

#[test]
fn planar_torques_balance_the_power() {
    for n in [2, 3, 4] {
        let robot = planar(n);
        let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.4 * i as f64).collect();
        let v: Vec<f64> = (0..n).map(|i| 0.2 + 0.1 * i as f64).collect();
        let a: Vec<f64> = (0..n).map(|i| -0.3 + 0.25 * i as f64).collect();
        let kinetic = |q: &[f64], qd: &[f64]| robot.reduced_dynamics(q).kinetic_energy(qd);
        check_power(&robot, &q, &v, &a, kinetic);
    }
}

#[cfg(feature = "urdf")]
mod spatial {
    use super::*;
    use crate::spatial::HermiteJointPath;
    use crate::spatial::model::SpatialRobot;
    use crate::spatial::tests::{Rng, UR5_SATELLITE, random_urdf};
    use nalgebra::{UnitQuaternion, Vector3};

    fn robots() -> Vec<SpatialRobot> {
        let mut out = vec![crate::spatial::robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap()];
        for (seed, n) in [(31u64, 3usize), (32, 7)] {
            let text = random_urdf(&mut Rng::new(seed), n, false);
            out.push(crate::spatial::robot_from_urdf(&text, Some("tool")).unwrap());
        }
        out
    }

    fn attitude() -> UnitQuaternion<f64> {
        UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.5))
    }

    #[test]
    fn spatial_jacobian_is_the_constrained_motion_and_kappa_its_definition() {
        let definitions =
            [KappaDefinition::Determinant, KappaDefinition::Deficient, KappaDefinition::Redundant];
        for (robot, definition) in robots().iter().zip(definitions) {
            let n = FreeFloating::dof(robot);
            let q: Vec<f64> = (0..n).map(|i| 0.5 - 0.3 * i as f64).collect();
            let d: Vec<f64> = (0..n).map(|i| 0.6 + 0.15 * (i as f64).sin()).collect();
            check_jacobian(robot, &attitude(), &q, &d);
            assert_eq!(check_kappa(robot, &attitude(), &q), definition, "n = {n}");
            // The spatial kernel's κ is the same definition.
            let k = FreeFloating::kappa(robot, &attitude(), &q).unwrap().value;
            let kernel = robot.kappa(&q).unwrap();
            assert!((k - kernel).abs() <= 1e-9 * kernel, "n = {n}: {k} vs {kernel}");
        }
    }

    #[test]
    fn spatial_base_attitude_matches_the_base_motion_integrator() {
        // The trait's RK4 on the quaternion against `integrate_base_motion` (RKMK4 on the
        // joints' Hermite interpolant), on the same Hermite path.
        let robot = &robots()[0];
        let n = FreeFloating::dof(robot);
        let times: Vec<f64> = (0..=10).map(|k| 0.2 * k as f64).collect();
        let q =
            times.iter().map(|t| (0..n).map(|i| 0.3 * (t + i as f64).sin()).collect()).collect();
        let qd =
            times.iter().map(|t| (0..n).map(|i| 0.3 * (t + i as f64).cos()).collect()).collect();
        let path = HermiteJointPath::new(times.clone(), q, qd).unwrap();
        let motion = robot.integrate_base_motion(&attitude(), &path, 1e-3).unwrap();
        let end = motion.poses.last().unwrap().orientation;
        // Steps that never straddle a knot (the interpolant is only C¹ there).
        let mut r = attitude();
        for w in times.windows(2) {
            r = robot.base_motion(&r, &path, (w[0], w[1]), 200).unwrap();
        }
        assert!(r.angle_to(&end) < 1e-9, "{:e}", r.angle_to(&end));
        assert!(end.angle_to(&attitude()) > 1e-2, "the base turns");
        // The base angular velocity is the base motion's: R0 ω̃0.
        let (qs, rs) = (path.sample_joints(3).to_vec(), vec![0.1; n]);
        let w = robot.base_angular_velocity(&attitude(), &qs, &rs).unwrap();
        let wb = robot.base_twist_base_axes(&qs, &rs).unwrap().0;
        assert!((Vector3::new(w[0], w[1], w[2]) - attitude() * wb).amax() < 1e-15);
    }

    #[test]
    fn spatial_fiber_keeps_the_pose_and_torques_balance_the_power() {
        let robot = &robots()[0];
        let q0 = [0.3, -1.1, 1.4, -0.6, 0.9, 0.2];
        let pose = robot.ee_pose(&attitude(), &q0).unwrap();
        let other = UnitQuaternion::from_scaled_axis(Vector3::new(0.32, -0.18, 0.47));
        let q = robot.fiber(&pose, &other, &q0).unwrap();
        let e = robot.pose_error(&pose, &robot.ee_pose(&other, &q).unwrap());
        assert!(e.amax() <= FIBER_TOLERANCE, "{e}");
        assert!(q.iter().zip(&q0).any(|(a, b)| (a - b).abs() > 1e-3), "another configuration");
        let v = [0.2, -0.1, 0.3, 0.05, -0.2, 0.1];
        let a = [-0.3, 0.2, 0.1, -0.05, 0.15, 0.4];
        let kinetic = |q: &[f64], qd: &[f64]| robot.kinetic_energy(q, qd).unwrap();
        check_power(robot, &q0, &v, &a, kinetic);
    }
}
