//! Free-floating inverse dynamics (`ffsr::dynamics`) against independent routes:
//! (a) the full unreduced rigid-body model with the base as free coordinates `(x0, y0, φ0, θ)`,
//!     its mass matrix from body Jacobians of a chain walked here, Lagrange's equations with
//!     `∂M/∂q` by central differences and zero external base force/torque;
//! (b) the energy identity `dT/dt = τ·θ̇` along analytic joint motions;
//! (c) the kinetic energy as a body sum `Σ ½ m v² + ½ I ω²` with the base motion from the
//!     momentum constraint and the body velocities by differences of an independent chain;
//! (d) all of it over random robots (proptest), plus symmetry, positive definiteness and
//!     independence of `φ0`.
//! Finite differences appear only here, never in the library.

// Index loops mirror the sums of the equations.
#![allow(clippy::needless_range_loop)]

use crate::common::robot_strategy;
use ffsr::dynamics::joint_torques;
use ffsr::{Robot, State};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn masses(robot: &Robot) -> Vec<f64> {
    std::iter::once(robot.base().mass).chain(robot.links().iter().map(|l| l.mass)).collect()
}

fn inertias(robot: &Robot) -> Vec<f64> {
    std::iter::once(robot.base().inertia).chain(robot.links().iter().map(|l| l.inertia)).collect()
}

/// The unreduced model: generalized coordinates `q = (x0, y0, φ0, θ1..θn)`, the base CoM at
/// `(x0, y0)`. Returns the body CoMs, the absolute angles and the body Jacobians
/// `∂r_k/∂q` (2 × (n+3)), all from the chain geometry (no precomputed mass coefficients).
struct Chain {
    angles: Vec<f64>,
    /// `jac[k][p] = ∂r_k/∂q_p`.
    jac: Vec<Vec<[f64; 2]>>,
    /// `ang[k][p] = ∂φ_k/∂q_p` (0 or 1).
    ang: Vec<Vec<f64>>,
}

fn chain(robot: &Robot, q: &[f64]) -> Chain {
    let n = robot.dof();
    let nq = n + 3;
    let mut angles = vec![q[2]];
    for i in 0..n {
        angles.push(angles[i] + q[3 + i]);
    }
    // Position of body k relative to the base CoM: Σ_a coef[k][a] u_a.
    let mut coef = vec![vec![0.0; n + 1]; n + 1];
    for k in 1..=n {
        coef[k][0] = robot.base().joint_offset;
        for a in 1..k {
            coef[k][a] = robot.links()[a - 1].length;
        }
        let l = robot.links()[k - 1];
        coef[k][k] = l.com * l.length;
    }
    // ∂φ_a/∂q_p: every angle depends on φ0; φ_a on θ_i for i ≤ a.
    let dphi = |a: usize, p: usize| -> f64 {
        match p {
            0 | 1 => 0.0,
            2 => 1.0,
            _ if p - 2 <= a => 1.0,
            _ => 0.0,
        }
    };
    let mut jac = vec![vec![[0.0; 2]; nq]; n + 1];
    let mut ang = vec![vec![0.0; nq]; n + 1];
    for k in 0..=n {
        jac[k][0] = [1.0, 0.0];
        jac[k][1] = [0.0, 1.0];
        for p in 2..nq {
            let mut d = [0.0; 2];
            for a in 0..=n {
                let w = coef[k][a] * dphi(a, p);
                d[0] -= w * angles[a].sin();
                d[1] += w * angles[a].cos();
            }
            jac[k][p] = d;
            ang[k][p] = dphi(k, p);
        }
    }
    Chain { angles, jac, ang }
}

/// `M(q) = Σ_k m_k J_kᵀ J_k + I_k j_kᵀ j_k`, (n+3)×(n+3).
fn full_mass_matrix(robot: &Robot, q: &[f64]) -> DMatrix<f64> {
    let nq = robot.dof() + 3;
    let c = chain(robot, q);
    let (m, i) = (masses(robot), inertias(robot));
    DMatrix::from_fn(nq, nq, |a, b| {
        (0..=robot.dof())
            .map(|k| {
                let (ja, jb) = (c.jac[k][a], c.jac[k][b]);
                m[k] * (ja[0] * jb[0] + ja[1] * jb[1]) + i[k] * c.ang[k][a] * c.ang[k][b]
            })
            .sum()
    })
}

/// Velocity terms of the full model, `C_i = Σ_jk (∂_k M_ij − ½ ∂_i M_jk) q̇_j q̇_k`, with
/// `∂M/∂q_k` by central differences.
fn full_velocity_terms(robot: &Robot, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let nq = q.len();
    let h = 1e-5;
    let dm: Vec<DMatrix<f64>> = (0..nq)
        .map(|k| {
            let mut up = q.to_vec();
            let mut down = q.to_vec();
            up[k] += h;
            down[k] -= h;
            (full_mass_matrix(robot, &up) - full_mass_matrix(robot, &down)) / (2.0 * h)
        })
        .collect();
    let v = DVector::from_column_slice(qd);
    let mut c = DVector::zeros(nq);
    for k in 0..nq {
        c += &dm[k] * &v * qd[k];
        c[k] -= 0.5 * v.dot(&(&dm[k] * &v));
    }
    c
}

/// Joint torques of the full model with zero base momentum and zero external base wrench:
/// base rates from `M_bb q̇_b = −M_bθ θ̇`, base accelerations from the base rows
/// `M_bb q̈_b + M_bθ θ̈ + C_b = 0`, then `τ = M_θb q̈_b + M_θθ θ̈ + C_θ`.
/// Returns `(τ, q̇_b)`.
fn full_model_torques(
    robot: &Robot,
    phi0: f64,
    joints: &[f64],
    rates: &[f64],
    acc: &[f64],
) -> (DVector<f64>, DVector<f64>) {
    let n = robot.dof();
    // Any base position: the CoM is where it is; only momentum matters.
    let mut q = vec![0.7, -1.3, phi0];
    q.extend_from_slice(joints);
    let m = full_mass_matrix(robot, &q);
    let mbb = m.view((0, 0), (3, 3)).into_owned();
    let mbt = m.view((0, 3), (3, n)).into_owned();
    let mtb = m.view((3, 0), (n, 3)).into_owned();
    let mtt = m.view((3, 3), (n, n)).into_owned();
    let th = DVector::from_column_slice(rates);
    let tha = DVector::from_column_slice(acc);
    let lu = mbb.clone().lu();
    let qb = lu.solve(&(-(&mbt * &th))).unwrap();
    let mut qd = qb.iter().copied().collect::<Vec<_>>();
    qd.extend_from_slice(rates);
    let c = full_velocity_terms(robot, &q, &qd);
    let cb = c.rows(0, 3).into_owned();
    let ct = c.rows(3, n).into_owned();
    let qbdd = lu.solve(&(-(&mbt * &tha + cb))).unwrap();
    (mtb * qbdd + mtt * tha + ct, qb)
}

/// CoM positions with the system CoM at the origin, walked along the chain here.
fn chain_coms(robot: &Robot, phi0: f64, joints: &[f64]) -> Vec<[f64; 2]> {
    let mut q = vec![0.0, 0.0, phi0];
    q.extend_from_slice(joints);
    let c = chain(robot, &q);
    let n = robot.dof();
    let mut rel = vec![[0.0; 2]; n + 1];
    let mut joint = [
        robot.base().joint_offset * c.angles[0].cos(),
        robot.base().joint_offset * c.angles[0].sin(),
    ];
    for k in 1..=n {
        let l = robot.links()[k - 1];
        let u = [c.angles[k].cos(), c.angles[k].sin()];
        rel[k] = [joint[0] + l.com * l.length * u[0], joint[1] + l.com * l.length * u[1]];
        joint = [joint[0] + l.length * u[0], joint[1] + l.length * u[1]];
    }
    let m = masses(robot);
    let mut com = [0.0; 2];
    for k in 0..=n {
        com[0] += m[k] * rel[k][0] / robot.total_mass();
        com[1] += m[k] * rel[k][1] / robot.total_mass();
    }
    rel.iter().map(|r| [r[0] - com[0], r[1] - com[1]]).collect()
}

/// `Σ ½ m_k |ṙ_k|² + ½ I_k ω_k²` with `φ̇0` from zero angular momentum ([`Robot::base_rate`])
/// and `ṙ_k` by central differences of [`chain_coms`].
fn body_sum_energy(robot: &Robot, state: &State, rates: &[f64]) -> f64 {
    let w0 = robot.base_rate(state, rates);
    let h = 1e-6;
    let at = |t: f64| {
        let q: Vec<f64> = state.joints.iter().zip(rates).map(|(q, r)| q + r * t).collect();
        chain_coms(robot, state.base_attitude + w0 * t, &q)
    };
    let (up, down) = (at(h), at(-h));
    let (m, i) = (masses(robot), inertias(robot));
    let mut omega = w0;
    let mut t = 0.0;
    for k in 0..=robot.dof() {
        if k > 0 {
            omega += rates[k - 1];
        }
        let v = [(up[k][0] - down[k][0]) / (2.0 * h), (up[k][1] - down[k][1]) / (2.0 * h)];
        t += 0.5 * m[k] * (v[0] * v[0] + v[1] * v[1]) + 0.5 * i[k] * omega * omega;
    }
    t
}

fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{what}: {a:?} vs {b:?} (tol {tol:e})");
    }
}

/// A scale for torque comparisons: `|H*|·(|θ̈| + |θ̇|²)`, N·m.
fn torque_scale(robot: &Robot, joints: &[f64], rates: &[f64], acc: &[f64]) -> f64 {
    let h = robot.reduced_inertia(joints).amax();
    let r = rates.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let a = acc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    h * (a + r * r) + 1e-300
}

#[test]
fn paper_robot_torques_equal_the_full_model() {
    let robot = Robot::paper();
    let joints = [-35f64.to_radians(), 27f64.to_radians(), -5f64.to_radians()];
    let rates = [0.4, -0.7, 0.9];
    let acc = [1.1, 0.3, -2.0];
    let state = State::new(18f64.to_radians(), joints.to_vec());
    let tau = joint_torques(&robot, &state, &rates, &acc).unwrap();
    let (full, base) = full_model_torques(&robot, state.base_attitude, &joints, &rates, &acc);
    let scale = torque_scale(&robot, &joints, &rates, &acc);
    assert_close(&tau, full.as_slice(), 1e-8 * scale, "τ reduced vs full");
    // The full model's base rate with zero momentum is Eq. 10's.
    let w0 = robot.base_rate(&state, &rates);
    assert!((base[2] - w0).abs() < 1e-12 * (1.0 + w0.abs()), "{} vs {w0}", base[2]);
    // Pure acceleration from rest: τ = H* θ̈ exactly (no velocity terms), also vs full.
    let (full0, _) = full_model_torques(&robot, 0.3, &joints, &[0.0; 3], &acc);
    let tau0 = joint_torques(&robot, &state, &[0.0; 3], &acc).unwrap();
    assert_close(&tau0, full0.as_slice(), 1e-9 * scale, "τ from rest");
    // Pure velocity: the velocity terms are nonzero and match.
    let (fullv, _) = full_model_torques(&robot, 0.3, &joints, &rates, &[0.0; 3]);
    let tauv = joint_torques(&robot, &state, &rates, &[0.0; 3]).unwrap();
    assert!(tauv.iter().any(|v| v.abs() > 1.0), "velocity terms {tauv:?}");
    assert_close(&tauv, fullv.as_slice(), 1e-8 * scale, "c*");
}

#[test]
fn energy_rate_equals_power_along_analytic_motions() {
    // θ_i(t) = a_i + b_i sin(ω_i t + c_i); dT*/dt by a 4th-order central difference.
    let robot = Robot::paper();
    let (a, b, w, c) = ([0.2, -0.9, 1.4], [0.8, 1.1, -0.6], [0.7, 1.3, 2.1], [0.1, 2.0, -1.0]);
    let motion = |t: f64| {
        let q: Vec<f64> = (0..3).map(|i| a[i] + b[i] * (w[i] * t + c[i]).sin()).collect();
        let qd: Vec<f64> = (0..3).map(|i| b[i] * w[i] * (w[i] * t + c[i]).cos()).collect();
        let qdd: Vec<f64> = (0..3).map(|i| -b[i] * w[i] * w[i] * (w[i] * t + c[i]).sin()).collect();
        (q, qd, qdd)
    };
    let energy = |t: f64| {
        let (q, qd, _) = motion(t);
        robot.reduced_dynamics(&q).kinetic_energy(&qd)
    };
    let h = 1e-3;
    for k in 0..40 {
        let t = 0.37 * k as f64;
        let de = (8.0 * (energy(t + h) - energy(t - h))
            - (energy(t + 2.0 * h) - energy(t - 2.0 * h)))
            / (12.0 * h);
        let (q, qd, qdd) = motion(t);
        let tau = joint_torques(&robot, &State::new(0.0, q.clone()), &qd, &qdd).unwrap();
        let power: f64 = tau.iter().zip(&qd).map(|(t, v)| t * v).sum();
        let scale = torque_scale(&robot, &q, &qd, &qdd) * qd.iter().map(|v| v.abs()).sum::<f64>();
        assert!((de - power).abs() < 1e-9 * scale, "t = {t}: dT/dt {de} vs τ·θ̇ {power}");
    }
}

#[test]
fn reduced_energy_equals_body_sum_on_the_paper_robot() {
    let robot = Robot::paper();
    let state = State::new(0.9, vec![0.5, -2.1, 1.2]);
    let rates = [0.3, 0.8, -1.1];
    let t = robot.reduced_dynamics(&state.joints).kinetic_energy(&rates);
    let body = body_sum_energy(&robot, &state, &rates);
    assert!((t - body).abs() < 1e-8 * body, "{t} vs {body}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// (a) reduced torques = full unreduced Lagrange equations with zero momentum.
    #[test]
    fn torques_equal_the_full_model(
        robot in robot_strategy(1..=5),
        phi in -3.1..3.1f64,
        seed in proptest::collection::vec(-1.0..1.0f64, 15),
    ) {
        let n = robot.dof();
        let joints: Vec<f64> = seed[..n].iter().map(|v| 3.1 * v).collect();
        let rates: Vec<f64> = seed[5..5 + n].to_vec();
        let acc: Vec<f64> = seed[10..10 + n].iter().map(|v| 2.0 * v).collect();
        let state = State::new(phi, joints.clone());
        let tau = joint_torques(&robot, &state, &rates, &acc).unwrap();
        let (full, _) = full_model_torques(&robot, phi, &joints, &rates, &acc);
        let scale = torque_scale(&robot, &joints, &rates, &acc);
        for (a, b) in tau.iter().zip(full.iter()) {
            prop_assert!((a - b).abs() <= 1e-7 * scale, "{tau:?} vs {full:?}");
        }
    }

    /// (c) ½ θ̇ᵀH*θ̇ = Σ ½ m v² + ½ I ω², and H* is symmetric positive definite and independent
    /// of φ0.
    #[test]
    fn reduced_energy_equals_body_sum(
        robot in robot_strategy(1..=5),
        phi in -3.1..3.1f64,
        seed in proptest::collection::vec(-1.0..1.0f64, 10),
    ) {
        let n = robot.dof();
        let joints: Vec<f64> = seed[..n].iter().map(|v| 3.1 * v).collect();
        let rates: Vec<f64> = seed[5..5 + n].to_vec();
        let state = State::new(phi, joints.clone());
        let d = robot.reduced_dynamics(&joints);
        let t = d.kinetic_energy(&rates);
        let body = body_sum_energy(&robot, &state, &rates);
        prop_assert!((t - body).abs() <= 1e-7 * body.max(1e-300) + 1e-12 * d.inertia.amax(),
            "{t} vs {body}");
        let h = &d.inertia;
        prop_assert!(h == &h.transpose(), "H* must be exactly symmetric");
        prop_assert!(h.clone().cholesky().is_some(), "H* not positive definite: {h}");
        // φ0 only enters through the state; the torques must not see it.
        let acc = vec![0.5; n];
        let a = joint_torques(&robot, &state, &rates, &acc).unwrap();
        let b = joint_torques(&robot, &State::new(phi + 1.0, joints.clone()), &rates, &acc).unwrap();
        prop_assert_eq!(a, b);
    }

    /// (b) dT*/dt = τ·θ̇ along θ(t) = θ0 + v t + ½ a t², over random robots.
    #[test]
    fn energy_rate_equals_power(
        robot in robot_strategy(1..=5),
        seed in proptest::collection::vec(-1.0..1.0f64, 15),
    ) {
        let n = robot.dof();
        let at = |t: f64| -> (Vec<f64>, Vec<f64>) {
            let q = (0..n).map(|i| 3.1 * seed[i] + seed[5 + i] * t + seed[10 + i] * t * t).collect();
            let qd = (0..n).map(|i| seed[5 + i] + 2.0 * seed[10 + i] * t).collect();
            (q, qd)
        };
        let energy = |t: f64| {
            let (q, qd) = at(t);
            robot.reduced_dynamics(&q).kinetic_energy(&qd)
        };
        let h = 1e-3;
        let de = (8.0 * (energy(h) - energy(-h)) - (energy(2.0 * h) - energy(-2.0 * h))) / (12.0 * h);
        let (q, qd) = at(0.0);
        let qdd: Vec<f64> = (0..n).map(|i| 2.0 * seed[10 + i]).collect();
        let tau = joint_torques(&robot, &State::new(0.0, q.clone()), &qd, &qdd).unwrap();
        let power: f64 = tau.iter().zip(&qd).map(|(t, v)| t * v).sum();
        let scale = torque_scale(&robot, &q, &qd, &qdd) * qd.iter().map(|v| v.abs()).sum::<f64>();
        prop_assert!((de - power).abs() <= 1e-8 * scale, "dT/dt {de} vs τ·θ̇ {power}");
    }
}
