//! Free-floating inverse dynamics of a spatial chain: joint torques of a joint motion
//! `(q, q̇, q̈)` with zero linear and angular momentum, no gravity and no force or torque on
//! the base (the base is unactuated).
//!
//! # Recursive Newton–Euler with a free base
//! Spatial vectors (Featherstone) in a frame that coincides with the base frame at the
//! instant of evaluation (the torques do not depend on where the whole system is nor how it
//! is turned: no gravity): a twist `v = [ω; v_O]` (`v_O` the velocity of the body point at
//! the origin), a wrench `f = [n_O; f]`. Body `k` has the spatial inertia
//!
//! `I_k = [[Ī_k + m_k [c_k]ₓ[c_k]ₓᵀ, m_k [c_k]ₓ], [m_k [c_k]ₓᵀ, m_k E]]`
//!
//! (`c_k` its centre of mass, `Ī_k` its inertia about it, both in base axes), joint `i` the
//! motion axis `S_i = [ẑ_i; õ_i × ẑ_i]` (revolute) or `[0; ẑ_i]` (prismatic).
//!
//! The base twist is the zero-momentum one, `v_0 = [B̃_ω q̇; B̃_p q̇]` ([`super::kinematics`]).
//! Outwards: `v_{i+1} = v_i + S_i q̇_i` and, with the base acceleration `a_0` left out,
//! `a'_0 = 0`, `a'_{i+1} = a'_i + v_{i+1} × S_i q̇_i + S_i q̈_i`; the bias wrenches
//! `f'_k = I_k a'_k + v_k ×* I_k v_k`. The true accelerations are `a_k = a'_k + a_0`, so the
//! wrench on the base is `Σ_k f'_k + (Σ_k I_k) a_0`; it is zero, hence
//!
//! `a_0 = −(Σ_k I_k)⁻¹ Σ_k f'_k`,
//!
//! and inwards the joint forces `τ_i = S_iᵀ (F'_{i+1} + C_{i+1} a_0)` with the suffix sums
//! `F'_k = Σ_{j≥k} f'_j`, `C_k = Σ_{j≥k} I_j` (the composite inertia outboard of joint
//! `k − 1`). O(n) per sample, on the one-pass kinematics of [`SpatialRobot`].
//!
//! Units: `τ_i` in N·m (revolute) or N (prismatic); `q̇` rad/s or m/s, `q̈` rad/s² or m/s².
//!
//! # Along a plan
//! [`tracking_dynamics`] differentiates the recorded joint rates of a [`Tracking`] by the
//! second-order three-point rule (central inside, one-sided at the ends: the rule of the
//! planar [`crate::planner::plan_dynamics`]) and takes the torques of each record.

use super::kinematics::{Core, skew};
use super::model::{MAX_JOINTS, SpatialRobot};
use super::tracking::Tracking;
use crate::error::Error;
use crate::model::MAX_BODIES;
use crate::numeric::sampled::{derivative_weights, stencil};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Torques and base motion of one instant ([`SpatialRobot::inverse_dynamics`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamics {
    /// `τ_i`, N·m (revolute) or N (prismatic).
    pub torques: Vec<f64>,
    /// The zero-momentum base twist in base axes, `[ω̃_0; ṗ̃_0]` (rad/s, m/s; `ṗ̃_0` the
    /// velocity of the base frame's origin).
    pub base_twist: Vector6<f64>,
    /// The base acceleration in base axes, `[R_0ᵀ ω̇_0; R_0ᵀ p̈_0]` (rad/s², m/s²; `p̈_0` the
    /// acceleration of the base frame's origin). In terms of the base-axes twist:
    /// `R_0ᵀ ω̇_0 = d ω̃_0/dt`, `R_0ᵀ p̈_0 = d ṗ̃_0/dt + ω̃_0 × ṗ̃_0`.
    pub base_acceleration: Vector6<f64>,
}

/// `v × m` of a twist `v` and a motion vector `m`.
fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (mw, mv) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
    let a = w.cross(&mw);
    let b = w.cross(&mv) + vo.cross(&mw);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// `v ×* f` of a twist `v` and a wrench `f = [n; f]`.
fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (n, ff) = (f.fixed_rows::<3>(0), f.fixed_rows::<3>(3));
    let a = w.cross(&n) + vo.cross(&ff);
    let b = w.cross(&ff);
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

fn six(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// The spatial inertia about the origin of a body of mass `m`, centre of mass `c` and inertia
/// `ic` about it (all in the same axes).
fn spatial_inertia(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(ic + cx * cx.transpose() * m));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx.transpose() * m));
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * m));
    out
}

/// Per-body quantities of one Newton–Euler pass (base axes).
struct Pass {
    inertia: [Matrix6<f64>; MAX_BODIES],
    twist: [Vector6<f64>; MAX_BODIES],
    axis: [Vector6<f64>; MAX_JOINTS],
}

impl SpatialRobot {
    /// Spatial inertias, zero-momentum twists and joint motion axes at `q`, `q̇` (the caller
    /// checked both), from the kinematics in `c`.
    fn newton_euler_pass(&self, c: &mut Core, q: &[f64], qd: &[f64]) -> Result<Pass, Error> {
        self.fill(q, c)?;
        let n = self.n;
        let mut pass = Pass {
            inertia: [Matrix6::zeros(); MAX_BODIES],
            twist: [Vector6::zeros(); MAX_BODIES],
            axis: [Vector6::zeros(); MAX_JOINTS],
        };
        for k in 0..=n {
            let r = c.body_rot(self, k);
            pass.inertia[k] =
                spatial_inertia(self.mass[k], &c.s(k), &(r * self.inertia[k] * r.transpose()));
        }
        let (mut w, mut v) = (Vector3::zeros(), Vector3::zeros());
        for i in 0..n {
            w += c.bw(i) * qd[i];
            v += c.bp(self, i) * qd[i];
        }
        pass.twist[0] = six(&w, &v);
        for i in 0..n {
            let z = c.z(i);
            pass.axis[i] = if self.prismatic[i] {
                six(&Vector3::zeros(), &z)
            } else {
                six(&z, &c.o(i).cross(&z))
            };
            pass.twist[i + 1] = pass.twist[i] + pass.axis[i] * qd[i];
        }
        Ok(pass)
    }

    fn check_motion(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), Error> {
        self.check_joints(q)?;
        for (what, v) in [("joint rates", qd), ("joint accelerations", qdd)] {
            if v.len() != self.n {
                return Err(Error::DimensionMismatch {
                    expected: self.n,
                    got: v.len(),
                    what: what.into(),
                });
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(Error::NotFinite { what: what.into() });
            }
        }
        Ok(())
    }

    /// Joint torques of the joint motion `(q, q̇, q̈)` (rad or m, per second, per second²) of
    /// the free-floating robot with zero momentum, no gravity and an unforced base, by the
    /// recursive Newton–Euler pass of the module docs. O(n).
    ///
    /// Errors: wrong lengths or non-finite numbers (naming the input), a singular composite
    /// inertia.
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<InverseDynamics, Error> {
        self.check_motion(q, qd, qdd)?;
        let mut c = Core::ZERO;
        self.inverse_dynamics_with(&mut c, q, qd, qdd)
    }

    fn inverse_dynamics_with(
        &self,
        c: &mut Core,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<InverseDynamics, Error> {
        let n = self.n;
        let pass = self.newton_euler_pass(c, q, qd)?;
        // Bias accelerations (base acceleration left out) and wrenches.
        let mut acc = Vector6::zeros();
        let mut bias = [Vector6::zeros(); MAX_BODIES];
        for k in 0..=n {
            if k > 0 {
                let i = k - 1;
                acc +=
                    cross_motion(&pass.twist[k], &(pass.axis[i] * qd[i])) + pass.axis[i] * qdd[i];
            }
            let (ik, vk) = (&pass.inertia[k], &pass.twist[k]);
            bias[k] = ik * acc + cross_force(vk, &(ik * vk));
        }
        // Suffix sums F'_k, C_k.
        let mut force = [Vector6::zeros(); MAX_BODIES];
        let mut comp = [Matrix6::zeros(); MAX_BODIES];
        let (mut f_sum, mut c_sum) = (Vector6::zeros(), Matrix6::zeros());
        for k in (0..=n).rev() {
            f_sum += bias[k];
            c_sum += pass.inertia[k];
            force[k] = f_sum;
            comp[k] = c_sum;
        }
        let a0 =
            comp[0].cholesky().map(|ch| -ch.solve(&force[0])).ok_or_else(|| Error::Singular {
                reason: "the composite inertia of the system is not invertible".into(),
            })?;
        let torques: Vec<f64> =
            (0..n).map(|i| pass.axis[i].dot(&(force[i + 1] + comp[i + 1] * a0))).collect();
        if !torques.iter().all(|t| t.is_finite()) {
            return Err(Error::NotFinite { what: "joint torques".into() });
        }
        // Spatial to classical: p̈_0 = a_0,lin + ω_0 × ṗ_0 (the base origin is at the origin).
        let v0 = pass.twist[0];
        let (w0, p0) = (v0.fixed_rows::<3>(0).into_owned(), v0.fixed_rows::<3>(3).into_owned());
        let lin = a0.fixed_rows::<3>(3) + w0.cross(&p0);
        let ang = a0.fixed_rows::<3>(0).into_owned();
        Ok(InverseDynamics { torques, base_twist: v0, base_acceleration: six(&ang, &lin) })
    }

    /// The torques of a geometric joint path `θ(s)` at one point, as the two rows of a time
    /// law's torque constraint: on a clock `s(t)` (`x = ṡ²`, `u = s̈`) the joints move at
    /// `θ̇ = θ' ṡ`, `θ̈ = θ' u + θ'' x`, and with zero gravity and zero momentum the inverse
    /// dynamics is `H*(θ) θ̈ + c*(θ, θ̇)` with `c*` quadratic in `θ̇`, so
    /// `τ = A u + B x`, `A = ID(θ, 0, θ')` (= `H* θ'`), `B = ID(θ, θ', θ'')`
    /// (= `H* θ'' + c*(θ, θ')`). `core` is scratch.
    pub(crate) fn torque_rows(
        &self,
        core: &mut Core,
        q: &[f64],
        d: &[f64],
        dd: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), Error> {
        let zero = [0.0; MAX_JOINTS];
        let a = self.inverse_dynamics_with(core, q, &zero[..q.len()], d)?.torques;
        let b = self.inverse_dynamics_with(core, q, d, dd)?.torques;
        Ok((a, b))
    }

    /// Kinetic energy `T = ½ Σ_k v_kᵀ I_k v_k` of the whole robot moving with joint rates
    /// `q̇` and zero momentum, J.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> Result<f64, Error> {
        self.check_motion(q, qd, &vec![0.0; self.n])?;
        let mut c = Core::ZERO;
        let pass = self.newton_euler_pass(&mut c, q, qd)?;
        Ok((0..=self.n).map(|k| 0.5 * pass.twist[k].dot(&(pass.inertia[k] * pass.twist[k]))).sum())
    }

    /// Total spatial momentum `Σ_k I_k v_k` `[L; P]` (kg m²/s about the base frame's origin,
    /// kg m/s; base axes) of the joint rates `q̇` with the base twist of the momentum
    /// constraint: zero up to rounding.
    pub fn momentum_base_axes(&self, q: &[f64], qd: &[f64]) -> Result<Vector6<f64>, Error> {
        self.check_motion(q, qd, &vec![0.0; self.n])?;
        let mut c = Core::ZERO;
        let pass = self.newton_euler_pass(&mut c, q, qd)?;
        Ok((0..=self.n).map(|k| pass.inertia[k] * pass.twist[k]).sum())
    }
}

/// Joint accelerations and torques along a tracking run ([`tracking_dynamics`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingDynamics {
    /// `q̈` per record, rad/s² or m/s².
    pub accelerations: Vec<Vec<f64>>,
    /// `τ` per record, N·m (revolute) or N (prismatic).
    pub torques: Vec<Vec<f64>>,
    /// Per record: its `q̈` is the one-sided rule (first and last records).
    pub extrapolated: Vec<bool>,
}

/// A joint-torque (force) limit that a tracking run does not keep, at its worst record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueViolation {
    /// The joint, 0-based.
    pub joint: usize,
    /// The bound, N·m (revolute) or N (prismatic).
    pub bound: f64,
    /// The worst `|τ_i|`.
    pub worst: f64,
    /// Time of the worst record, s.
    pub t: f64,
    /// Number of records over the bound.
    pub samples: usize,
}

impl TrackingDynamics {
    /// Peak `|τ_i|` per joint.
    pub fn peak_torques(&self) -> Vec<f64> {
        peaks(&self.torques)
    }

    /// Peak `|q̈_i|` per joint over the records whose `q̈` is central (the one-sided end
    /// values extrapolate).
    pub fn peak_accelerations(&self) -> Vec<f64> {
        let central: Vec<Vec<f64>> = self
            .accelerations
            .iter()
            .zip(&self.extrapolated)
            .filter(|(_, e)| !**e)
            .map(|(a, _)| a.clone())
            .collect();
        if central.is_empty() { peaks(&self.accelerations) } else { peaks(&central) }
    }

    /// The joints whose `|τ_i|` exceeds `bounds[i]` (`None`: no limit) by more than the
    /// relative slack [`crate::planner::LIMIT_TOLERANCE`], one entry per joint at its worst
    /// record; `times` are the records' times.
    pub fn torque_violations(&self, bounds: &[Option<f64>], times: &[f64]) -> Vec<TorqueViolation> {
        let tol = 1.0 + crate::planner::LIMIT_TOLERANCE;
        let mut out = Vec::new();
        for (i, bound) in bounds.iter().enumerate() {
            let Some(bound) = *bound else { continue };
            let mut worst: Option<TorqueViolation> = None;
            for (r, t) in self.torques.iter().zip(times) {
                let v = r[i].abs();
                if v > bound * tol {
                    let w = worst.get_or_insert(TorqueViolation {
                        joint: i,
                        bound,
                        worst: v,
                        t: *t,
                        samples: 0,
                    });
                    w.samples += 1;
                    if v > w.worst {
                        (w.worst, w.t) = (v, *t);
                    }
                }
            }
            out.extend(worst);
        }
        out
    }
}

fn peaks(rows: &[Vec<f64>]) -> Vec<f64> {
    let n = rows.first().map_or(0, Vec::len);
    (0..n).map(|i| rows.iter().fold(0.0, |m: f64, r| m.max(r[i].abs()))).collect()
}

/// Joint accelerations and torques for every record of `tracking` (`step`: the run's step,
/// s; records closer than `1e-3 · step` are one instant). Accelerations from the recorded
/// joint rates by the three-point rule on the sample times (see the module docs), torques by
/// [`SpatialRobot::inverse_dynamics`] at each record.
///
/// Errors: fewer than two records at distinct times, non-finite rates.
pub fn tracking_dynamics(
    robot: &SpatialRobot,
    tracking: &Tracking,
    step: f64,
) -> Result<TrackingDynamics, Error> {
    let recs = &tracking.records;
    let n = robot.dof();
    let t: Vec<f64> = recs.iter().map(|r| r.t).collect();
    let gap = 1e-3 * step;
    let mut c = Core::ZERO;
    let mut out = TrackingDynamics {
        accelerations: Vec::with_capacity(recs.len()),
        torques: Vec::with_capacity(recs.len()),
        extrapolated: Vec::with_capacity(recs.len()),
    };
    for (k, r) in recs.iter().enumerate() {
        let idx = stencil(&t, k, 0, recs.len(), gap).ok_or_else(|| Error::InvalidArgument {
            what: "plan dynamics need at least two records at distinct times".into(),
        })?;
        let acc: Vec<f64> = if idx.len() == 2 {
            let (a, b) = (idx[0], idx[1]);
            (0..n).map(|i| (recs[b].rates[i] - recs[a].rates[i]) / (t[b] - t[a])).collect()
        } else {
            let w = derivative_weights([t[idx[0]], t[idx[1]], t[idx[2]]], t[k]);
            (0..n).map(|i| (0..3).map(|p| w[p] * recs[idx[p]].rates[i]).sum()).collect()
        };
        robot.check_motion(&r.joints, &r.rates, &acc)?;
        let id = robot.inverse_dynamics_with(&mut c, &r.joints, &r.rates, &acc)?;
        out.extrapolated.push(idx.len() == 3 && idx[1] != k);
        out.accelerations.push(acc);
        out.torques.push(id.torques);
    }
    Ok(out)
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::{PAPER_URDF, Rng, UR5_SATELLITE, random_urdf};
    use nalgebra::DMatrix;

    fn robots() -> Vec<SpatialRobot> {
        let mut out = vec![robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap()];
        for (seed, n, prismatic) in [(31u64, 3usize, true), (32, 6, true), (33, 7, false)] {
            let mut rng = Rng::new(seed);
            out.push(robot_from_urdf(&random_urdf(&mut rng, n, prismatic), Some("tool")).unwrap());
        }
        out
    }

    /// A smooth joint motion `q(t) = q0 + A sin(ω t + φ)` with its exact derivatives.
    struct Motion {
        q0: Vec<f64>,
        amp: Vec<f64>,
        freq: Vec<f64>,
        phase: Vec<f64>,
    }

    impl Motion {
        fn random(rng: &mut Rng, n: usize) -> Motion {
            Motion {
                q0: (0..n).map(|_| rng.range(-2.0, 2.0)).collect(),
                amp: (0..n).map(|_| rng.range(0.2, 0.8)).collect(),
                freq: (0..n).map(|_| rng.range(0.5, 2.0)).collect(),
                phase: (0..n).map(|_| rng.range(-3.0, 3.0)).collect(),
            }
        }
        fn at(&self, t: f64) -> [Vec<f64>; 3] {
            let n = self.q0.len();
            let arg = |i: usize| self.freq[i] * t + self.phase[i];
            [
                (0..n).map(|i| self.q0[i] + self.amp[i] * arg(i).sin()).collect(),
                (0..n).map(|i| self.amp[i] * self.freq[i] * arg(i).cos()).collect(),
                (0..n).map(|i| -self.amp[i] * self.freq[i].powi(2) * arg(i).sin()).collect(),
            ]
        }
    }

    #[test]
    fn power_balance_torque_times_rate_is_the_energy_rate() {
        // τ·q̇ = dT/dt: the joint forces do all the work (no base wrench, no gravity).
        let mut rng = Rng::new(5);
        for robot in robots() {
            let m = Motion::random(&mut rng, robot.dof());
            for _ in 0..5 {
                let t = rng.range(0.0, 5.0);
                let [q, qd, qdd] = m.at(t);
                let tau = robot.inverse_dynamics(&q, &qd, &qdd).unwrap().torques;
                let power: f64 = tau.iter().zip(&qd).map(|(a, b)| a * b).sum();
                let h = 1e-5;
                let energy = |t: f64| {
                    let [q, qd, _] = m.at(t);
                    robot.kinetic_energy(&q, &qd).unwrap()
                };
                let rate = (energy(t + h) - energy(t - h)) / (2.0 * h);
                let scale = tau.iter().zip(&qd).map(|(a, b)| (a * b).abs()).sum::<f64>();
                assert!((power - rate).abs() < 1e-7 * scale, "{power} vs {rate} (scale {scale})");
            }
        }
    }

    /// `H*` from the kinetic energy (a quadratic form in q̇): `H*_ij = T(e_i + e_j) − T(e_i)
    /// − T(e_j)` (polarisation), `H*_ii = 2 T(e_i)`.
    fn reduced_inertia(robot: &SpatialRobot, q: &[f64]) -> DMatrix<f64> {
        let n = robot.dof();
        let t = |i: usize, j: Option<usize>| {
            let mut v = vec![0.0; n];
            v[i] = 1.0;
            if let Some(j) = j {
                v[j] = 1.0;
            }
            robot.kinetic_energy(q, &v).unwrap()
        };
        let single: Vec<f64> = (0..n).map(|i| t(i, None)).collect();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j { 2.0 * single[i] } else { t(i, Some(j)) - single[i] - single[j] }
        })
    }

    #[test]
    fn torques_are_lagranges_equations_of_the_reduced_energy() {
        // Routh reduction at zero momentum: τ = d/dt(H* q̇) − ∂T*/∂q = H* q̈ + Ḣ* q̇ − ½ q̇ᵀ ∂H*/∂q q̇,
        // with H* from the energy and its derivatives by central differences.
        let mut rng = Rng::new(6);
        for robot in robots() {
            let n = robot.dof();
            for _ in 0..3 {
                let q: Vec<f64> = (0..n).map(|_| rng.range(-2.5, 2.5)).collect();
                let qd: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
                let qdd: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
                let h = 1e-5;
                let dh: Vec<DMatrix<f64>> = (0..n)
                    .map(|m| {
                        let (mut a, mut b) = (q.clone(), q.clone());
                        a[m] += h;
                        b[m] -= h;
                        (reduced_inertia(&robot, &a) - reduced_inertia(&robot, &b)) / (2.0 * h)
                    })
                    .collect();
                let hs = reduced_inertia(&robot, &q);
                let v = nalgebra::DVector::from_column_slice(&qd);
                let mut want = &hs * nalgebra::DVector::from_column_slice(&qdd);
                for m in 0..n {
                    let dv = &dh[m] * &v;
                    want += &dv * qd[m];
                    want[m] -= 0.5 * v.dot(&dv);
                }
                let got = robot.inverse_dynamics(&q, &qd, &qdd).unwrap().torques;
                let scale = want.amax().max(hs.amax());
                for i in 0..n {
                    assert!(
                        (got[i] - want[i]).abs() < 1e-6 * scale,
                        "joint {i}: {} vs {} (scale {scale})",
                        got[i],
                        want[i]
                    );
                }
            }
        }
    }

    #[test]
    fn base_acceleration_keeps_the_momentum_zero() {
        // The unforced base's acceleration is the time derivative of the zero-momentum base
        // twist B̃(q) q̇ (base axes: ω̃̇, and ṗ̃̇ + ω̃ × ṗ̃ for the origin's acceleration), and the
        // momentum of that twist is zero.
        let mut rng = Rng::new(7);
        for robot in robots() {
            let m = Motion::random(&mut rng, robot.dof());
            let t = rng.range(0.0, 5.0);
            let [q, qd, qdd] = m.at(t);
            let id = robot.inverse_dynamics(&q, &qd, &qdd).unwrap();
            let twist = |t: f64| {
                let [q, qd, _] = m.at(t);
                let (w, v) = robot.base_twist_base_axes(&q, &qd).unwrap();
                six(&w, &v)
            };
            let h = 1e-5;
            let d = (twist(t + h) - twist(t - h)) / (2.0 * h);
            let v0 = twist(t);
            let (w0, p0) = (v0.fixed_rows::<3>(0), v0.fixed_rows::<3>(3));
            let lin = d.fixed_rows::<3>(3) + w0.cross(&p0);
            let want = six(&d.fixed_rows::<3>(0).into_owned(), &lin);
            let scale = want.amax().max(1e-3);
            assert!(
                (id.base_acceleration - want).amax() < 1e-7 * scale,
                "{} vs {want}",
                id.base_acceleration
            );
            assert!((id.base_twist - v0).amax() < 1e-14 * v0.amax().max(1.0));
            let mom = robot.momentum_base_axes(&q, &qd).unwrap();
            let mscale = robot.total_mass() * v0.amax().max(1.0);
            assert!(mom.amax() < 1e-12 * mscale, "momentum {mom}");
        }
    }

    #[test]
    fn paper_robot_in_urdf_reproduces_the_planar_torques() {
        let spatial = robot_from_urdf(PAPER_URDF, Some("ee")).unwrap();
        let planar = crate::Robot::paper();
        let mut rng = Rng::new(9);
        for _ in 0..20 {
            let q: Vec<f64> = (0..3).map(|_| rng.range(-3.0, 3.0)).collect();
            let qd: Vec<f64> = (0..3).map(|_| rng.range(-0.5, 0.5)).collect();
            let qdd: Vec<f64> = (0..3).map(|_| rng.range(-0.5, 0.5)).collect();
            let state = crate::State::new(rng.range(-3.0, 3.0), q.clone());
            let want = crate::dynamics::joint_torques(&planar, &state, &qd, &qdd).unwrap();
            let got = spatial.inverse_dynamics(&q, &qd, &qdd).unwrap().torques;
            for i in 0..3 {
                assert!((got[i] - want[i]).abs() < 1e-9, "joint {i}: {} vs {}", got[i], want[i]);
            }
        }
    }

    #[test]
    fn bad_motion_is_named() {
        let robot = robots().remove(0);
        let z = vec![0.0; 6];
        let e = robot.inverse_dynamics(&z, &z[..5], &z).unwrap_err();
        assert!(e.to_string().contains("joint rates"), "{e}");
        let mut nan = z.clone();
        nan[2] = f64::NAN;
        let e = robot.inverse_dynamics(&z, &z, &nan).unwrap_err();
        assert!(e.to_string().contains("joint accelerations"), "{e}");
    }
}
