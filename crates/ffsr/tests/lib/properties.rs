//! Property tests over random robots and configurations: each formula is checked against an
//! independent computation (finite differences of direct kinematics, the body-sum momentum,
//! a second kinematic chain), never against itself.

use crate::common::robot_strategy;
use ffsr::nonholonomic::JointPath;
use ffsr::{Robot, State};
use proptest::prelude::*;

fn angles(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-3.1..3.1f64, n)
}

/// CoM positions by walking the chain (independent of the precomputed mass coefficients):
/// base CoM = J1 − L0 u0, link k CoM = J_k + c_k (J_{k+1} − J_k).
fn chain_coms(robot: &Robot, s: &State) -> Vec<[f64; 2]> {
    let j = robot.joint_positions(s);
    let mut out = vec![[
        j[0][0] - robot.base().joint_offset * s.base_attitude.cos(),
        j[0][1] - robot.base().joint_offset * s.base_attitude.sin(),
    ]];
    for (k, l) in robot.links().iter().enumerate() {
        out.push([
            j[k][0] + l.com * (j[k + 1][0] - j[k][0]),
            j[k][1] + l.com * (j[k + 1][1] - j[k][1]),
        ]);
    }
    out
}

fn moved(s: &State, base_rate: f64, rates: &[f64], t: f64) -> State {
    State::new(
        s.base_attitude + base_rate * t,
        s.joints.iter().zip(rates).map(|(q, r)| q + r * t).collect(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Zero linear momentum: the system CoM stays at the origin in every configuration.
    #[test]
    fn centre_of_mass_is_fixed(robot in robot_strategy(3), phi in -3.1..3.1f64, q in angles(3)) {
        let s = State::new(phi, q);
        let coms = chain_coms(&robot, &s);
        let m: Vec<f64> = std::iter::once(robot.base().mass).chain(robot.links().iter().map(|l| l.mass)).collect();
        let cx: f64 = coms.iter().zip(&m).map(|(p, m)| p[0] * m).sum::<f64>() / robot.total_mass();
        let cy: f64 = coms.iter().zip(&m).map(|(p, m)| p[1] * m).sum::<f64>() / robot.total_mass();
        prop_assert!(cx.abs() < 1e-12 && cy.abs() < 1e-12);
        // The library's body positions agree with the chain walk.
        for (a, b) in robot.body_positions(&s).iter().zip(&coms) {
            prop_assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
    }

    /// The momentum row of Eq. 10 equals the body sum Σ I_k ω_k + m_k r_k × ṙ_k with ṙ_k by
    /// central finite differences of the chain positions, for arbitrary (unconstrained) rates.
    #[test]
    fn momentum_row_equals_body_sum(
        robot in robot_strategy(3), phi in -3.1..3.1f64, q in angles(3),
        w0 in -1.0..1.0f64, rates in proptest::collection::vec(-1.0..1.0f64, 3),
    ) {
        let s = State::new(phi, q);
        let h = 1e-6;
        let p = chain_coms(&robot, &moved(&s, w0, &rates, h));
        let m_ = chain_coms(&robot, &moved(&s, w0, &rates, -h));
        let r = chain_coms(&robot, &s);
        let bodies: Vec<(f64, f64)> = std::iter::once((robot.base().mass, robot.base().inertia))
            .chain(robot.links().iter().map(|l| (l.mass, l.inertia)))
            .collect();
        let mut omega = w0;
        let mut l_fd = 0.0;
        for (k, (mass, inertia)) in bodies.iter().enumerate() {
            if k > 0 { omega += rates[k - 1]; }
            let v = [(p[k][0] - m_[k][0]) / (2.0 * h), (p[k][1] - m_[k][1]) / (2.0 * h)];
            l_fd += inertia * omega + mass * (r[k][0] * v[1] - r[k][1] * v[0]);
        }
        let row = robot.momentum_row(&s);
        let l_row = row.base * w0 + row.joints.iter().zip(&rates).map(|(a, b)| a * b).sum::<f64>();
        let scale = row.base * (1.0 + w0.abs());
        prop_assert!((l_fd - l_row).abs() < 1e-7 * scale, "fd {l_fd} row {l_row}");
        // And the library's analytic body sum agrees too.
        let l_body = robot.angular_momentum(&s, w0, &rates);
        prop_assert!((l_body - l_row).abs() < 1e-10 * scale);
        // With the base rate of the constraint the momentum vanishes.
        let w = robot.base_rate(&s, &rates);
        prop_assert!(robot.angular_momentum(&s, w, &rates).abs() < 1e-10 * scale);
    }

    /// J_g equals the finite-difference Jacobian of the constrained motion: each joint moved
    /// alone by ±h, the base turning by the momentum constraint (midpoint rule, O(h³)), the
    /// pose by direct kinematics.
    #[test]
    fn jacobian_equals_finite_differences(robot in robot_strategy(3), phi in -3.1..3.1f64, q in angles(3)) {
        let s = State::new(phi, q);
        let j = robot.jacobian(&s);
        let h = 1e-5;
        for i in 0..3 {
            let mut e = vec![0.0; 3];
            e[i] = 1.0;
            let shifted = |sign: f64| {
                let mid = moved(&s, 0.0, &e, 0.5 * sign * h);
                let dphi = sign * h * robot.base_rate(&mid, &e);
                let mut end = moved(&s, 0.0, &e, sign * h);
                end.base_attitude += dphi;
                robot.pose(&end)
            };
            let (a, b) = (shifted(1.0), shifted(-1.0));
            let fd = [(a.attitude - b.attitude) / (2.0 * h), (a.x - b.x) / (2.0 * h), (a.y - b.y) / (2.0 * h)];
            let col_norm = (0..3).map(|r| j[(r, i)].abs()).fold(0.0, f64::max).max(1e-3);
            for r in 0..3 {
                prop_assert!((fd[r] - j[(r, i)]).abs() <= 1e-7 * col_norm,
                    "J[{r},{i}] = {} vs fd {}", j[(r, i)], fd[r]);
            }
        }
    }

    /// The virtual manipulator reproduces direct kinematics (Eq. 52), for any number of links.
    #[test]
    fn vm_equals_direct(
        (robot, q, phi) in (1usize..7).prop_flat_map(|n| (robot_strategy(n), angles(n), -3.1..3.1f64))
    ) {
        let s = State::new(phi, q);
        let (a, b) = (robot.pose(&s), robot.vm_pose(&s));
        prop_assert!((a.x - b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12);
        prop_assert!((a.attitude - b.attitude).abs() < 1e-15);
    }

    /// Property 1: det J_g does not depend on the base attitude.
    #[test]
    fn det_is_independent_of_base_attitude(robot in robot_strategy(3), q in angles(3), p1 in -3.1..3.1f64, p2 in -3.1..3.1f64) {
        let d1 = robot.jacobian_det(&State::new(p1, q.clone())).unwrap();
        let d2 = robot.jacobian_det(&State::new(p2, q)).unwrap();
        prop_assert!((d1 - d2).abs() <= 1e-12 * (1.0 + d1.abs()));
    }

    /// The paper's factorisation (Eq. 30): I_ω·det J_g depends on θ1, θ2 only, and is odd.
    #[test]
    fn numerator_depends_on_first_two_joints_and_is_odd(
        robot in robot_strategy(3), t1 in -3.1..3.1f64, t2 in -3.1..3.1f64,
        t3a in -3.1..3.1f64, t3b in -3.1..3.1f64, phi in -3.1..3.1f64,
    ) {
        let m = |a: f64, b: f64, c: f64, p: f64| {
            let s = State::new(p, vec![a, b, c]);
            robot.momentum_row(&s).base * robot.jacobian_det(&s).unwrap()
        };
        let base = m(t1, t2, t3a, 0.0);
        let scale = robot.momentum_row(&State::new(0.0, vec![t1, t2, t3a])).base;
        prop_assert!((m(t1, t2, t3b, phi) - base).abs() <= 1e-10 * scale);
        prop_assert!((m(-t1, -t2, t3b, 0.0) + base).abs() <= 1e-10 * scale);
    }

    /// Property 3: a closed joint loop changes the base attitude; the reversed loop undoes it.
    #[test]
    fn closed_joint_loop_rotates_the_base(robot in robot_strategy(3), q in angles(3), r in 0.3..0.8f64) {
        let fwd = Circle { centre: q.clone(), radius: r, sign: 1.0 };
        let back = Circle { centre: q, radius: r, sign: -1.0 };
        let a = robot.integrate_base_attitude(0.0, &fwd, 0.0, 1.0, 400).unwrap();
        let b = robot.integrate_base_attitude(a.base_attitude, &back, 0.0, 1.0, 400).unwrap();
        prop_assert!(a.base_attitude.abs() > 1e-9, "no holonomy: {}", a.base_attitude);
        prop_assert!(b.base_attitude.abs() < 1e-12, "reversal left {}", b.base_attitude);
        prop_assert!(a.error_estimate < 1e-9);
    }
}

/// A circle in the (θ1, θ2) plane through `centre` (θ3 fixed), traversed once for s ∈ [0, 1].
struct Circle {
    centre: Vec<f64>,
    radius: f64,
    sign: f64,
}

impl JointPath for Circle {
    fn joints(&self, s: f64, out: &mut [f64]) {
        let a = self.sign * std::f64::consts::TAU * s;
        out.copy_from_slice(&self.centre);
        out[0] += self.radius * (a.cos() - 1.0);
        out[1] += self.radius * a.sin();
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        let w = self.sign * std::f64::consts::TAU;
        let a = w * s;
        out.iter_mut().for_each(|v| *v = 0.0);
        out[0] = -self.radius * w * a.sin();
        out[1] = self.radius * w * a.cos();
    }
}

#[test]
fn attitude_integration_converges_at_fourth_order() {
    // An open arc (a closed periodic loop would converge spectrally and hide the order).
    let robot = Robot::paper();
    let path = Circle { centre: vec![-0.6, 0.5, -0.1], radius: 1.2, sign: 1.0 };
    let run = |steps| robot.integrate_base_attitude(0.0, &path, 0.0, 0.4, steps).unwrap();
    let exact = run(4096).base_attitude;
    let (r1, r2) = (run(2), run(4));
    let (e1, e2) = ((r1.base_attitude - exact).abs(), (r2.base_attitude - exact).abs());
    // Halving the step divides the error by ~2⁴ = 16.
    let ratio = e1 / e2;
    assert!(ratio > 10.0 && ratio < 22.0, "ratio {ratio} ({e1:e}, {e2:e})");
    // The Richardson estimate is of the right size.
    assert!(
        r1.error_estimate > 0.2 * e1 && r1.error_estimate < 5.0 * e1,
        "estimate {} vs {e1}",
        r1.error_estimate
    );
}
