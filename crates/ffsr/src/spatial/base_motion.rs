//! The base pose along a joint path, integrated on SO(3) × R³.
//!
//! Zero momentum gives the base twist in base axes `ω̃0 = B̃_ω(q) q̇`, `ṗ̃0 = B̃_p(q) q̇`
//! ([`super::kinematics`]), a function of time only along a given path `q(t)`. The base moves by
//!
//! `Ṙ0 = R0 [ω̃0(t)]ₓ`, `ṗ0 = R0 ṽ0(t)`.
//!
//! The orientation is integrated by the Runge–Kutta–Munthe-Kaas method of order 4 (classic RK4
//! on the exponential coordinates `θ` of `R0(t) = R_n exp([θ]ₓ)`, whose equation is
//! `θ̇ = dexp⁻¹_{−θ}(ω̃0)`, `dexp⁻¹_{−θ}(v) = v + ½ θ × v + c(|θ|) θ × (θ × v)`,
//! `c(a) = (1 − (a/2) cot(a/2))/a²`), so `R0` stays a rotation exactly; the position by RK4
//! with the same stages. The position is integrated, not taken from the CoM constraint, so the
//! distance of the integrated `p0` from the constrained one (`−R0 ρ̃(q)`) is a check of the
//! whole integration. The error estimate is Richardson's: the steps halved, `|fine − coarse|/15`.

use super::kinematics::Workspace;
use super::model::{MAX_JOINTS, SpatialRobot};
use crate::error::Error;
use crate::nonholonomic::JointPath;
use crate::numeric::hermite::cubic_hermite;
use nalgebra::{UnitQuaternion, Vector3};

/// Most samples of a [`HermiteJointPath`] (100 000: the 15-column rows of `base-motion`'s
/// output CSV stay near 30 MB).
pub const MAX_JOINT_PATH_SAMPLES: usize = 100_000;

/// Most integration steps of [`SpatialRobot::integrate_base_motion`] over the whole path at
/// the given step (the work budget, checked before any work: the Richardson estimate runs
/// these steps and then twice as many, three twist evaluations each; about a second per
/// million steps for a 6-joint arm).
pub const MAX_BASE_MOTION_STEPS: usize = 1_000_000;

/// A joint path through samples `(t_k, q_k, q̇_k)`: the cubic Hermite interpolant (C¹; the
/// samples' rates are its slopes). Outside `[t_0, t_last]` it rests at the end samples.
#[derive(Debug, Clone, PartialEq)]
pub struct HermiteJointPath {
    times: Vec<f64>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
}

impl HermiteJointPath {
    /// Validates: at least two samples, strictly increasing finite times, `n` finite joint
    /// values and rates per sample (rad or m; rad/s or m/s). Errors name the sample (from 1).
    pub fn new(times: Vec<f64>, q: Vec<Vec<f64>>, qd: Vec<Vec<f64>>) -> Result<Self, Error> {
        let bad = |what: String| Err(Error::InvalidArgument { what });
        if times.len() < 2 {
            return bad(format!("a joint path needs at least 2 samples, got {}", times.len()));
        }
        if times.len() > MAX_JOINT_PATH_SAMPLES {
            return bad(format!(
                "a joint path has at most {MAX_JOINT_PATH_SAMPLES} samples (the work budget), got {}",
                times.len()
            ));
        }
        if q.len() != times.len() || qd.len() != times.len() {
            return bad("a joint path needs joints and rates at every sample".into());
        }
        let n = q[0].len();
        for k in 0..times.len() {
            let s = k + 1;
            if !times[k].is_finite() {
                return bad(format!("sample {s}: time must be a finite number"));
            }
            if k > 0 && times[k] <= times[k - 1] {
                return bad(format!(
                    "sample {s}: times must increase strictly ({} after {})",
                    times[k],
                    times[k - 1]
                ));
            }
            if q[k].len() != n || qd[k].len() != n {
                return bad(format!("sample {s}: expected {n} joint values and {n} rates"));
            }
            if !q[k].iter().chain(&qd[k]).all(|v| v.is_finite()) {
                return bad(format!("sample {s}: joint values and rates must be finite"));
            }
        }
        Ok(HermiteJointPath { times, q, qd })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q[0].len()
    }
    /// The sample times (the knots), s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// Joint values of sample `k`.
    pub fn sample_joints(&self, k: usize) -> &[f64] {
        &self.q[k]
    }

    /// Integration steps over the path with steps of at most `max_step` s that never straddle
    /// a sample, `Σ_k ⌈(t_{k+1} − t_k)/max_step⌉`, checked against [`MAX_BASE_MOTION_STEPS`]
    /// before anything is counted in integers.
    pub fn step_count(&self, max_step: f64) -> Result<usize, Error> {
        if !(max_step.is_finite() && max_step > 0.0) {
            return Err(Error::InvalidArgument {
                what: format!("the integration step must be a finite number > 0, got {max_step}"),
            });
        }
        let mut total = 0.0;
        for w in self.times.windows(2) {
            total += ((w[1] - w[0]) / max_step).ceil().max(1.0);
            if total > MAX_BASE_MOTION_STEPS as f64 {
                let duration = self.times[self.times.len() - 1] - self.times[0];
                return Err(Error::InvalidArgument {
                    what: format!(
                        "the integration step {max_step} s gives more than {MAX_BASE_MOTION_STEPS} \
                         steps over the {duration} s joint path (the work budget): use a step of \
                         at least {:e} s",
                        duration / (MAX_BASE_MOTION_STEPS - self.times.len()).max(1) as f64
                    ),
                });
            }
        }
        Ok(total as usize)
    }

    /// `q(t)` and `q̇(t)` into `q`, `qd`.
    pub fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64]) {
        let last = self.times.len() - 1;
        if t <= self.times[0] || t >= self.times[last] {
            let k = if t <= self.times[0] { 0 } else { last };
            q.copy_from_slice(&self.q[k]);
            // At a knot the interpolant's slope is the sample rate; outside it rests.
            if t == self.times[k] {
                qd.copy_from_slice(&self.qd[k]);
            } else {
                qd.fill(0.0);
            }
            return;
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        let u = (t - self.times[k]) / h;
        for i in 0..q.len() {
            (q[i], qd[i]) = cubic_hermite(
                self.q[k][i],
                self.q[k + 1][i],
                self.qd[k][i],
                self.qd[k + 1][i],
                h,
                u,
            );
        }
    }
}

impl JointPath for HermiteJointPath {
    fn joints(&self, s: f64, out: &mut [f64]) {
        let mut rates = [0.0; MAX_JOINTS];
        self.eval(s, out, &mut rates[..out.len()]);
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        let mut q = [0.0; MAX_JOINTS];
        self.eval(s, &mut q[..out.len()], out);
    }
}

/// The base pose at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    /// s.
    pub time: f64,
    /// Base orientation `R0` (base axes to inertial axes).
    pub orientation: UnitQuaternion<f64>,
    /// Origin of the base frame, m.
    pub position: Vector3<f64>,
}

/// Result of [`SpatialRobot::integrate_base_motion`].
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMotion {
    /// The base pose at every knot (the first is the start).
    pub poses: Vec<BasePose>,
    /// Angle of `R0(end) R0(start)ᵀ`, rad.
    pub net_rotation: f64,
    /// Richardson estimate of the orientation error at the end, rad.
    pub error_rotation: f64,
    /// Richardson estimate of the position error at the end, m.
    pub error_position: f64,
    /// Largest `|Σ m_k v_k|` at the knots (body sums with the integrated base pose and the
    /// base twist the integrator uses), kg m/s.
    pub momentum_residual_linear: f64,
    /// Largest `|Σ I_k ω_k + m_k r_k × v_k|` (about the origin) at the knots, kg m²/s.
    pub momentum_residual_angular: f64,
    /// Largest distance of the integrated base position from `−R0 ρ̃(q)` at the knots, m.
    pub com_drift: f64,
}

/// `dexp⁻¹_{−θ}(v) = v + ½ θ × v + c(|θ|) θ × (θ × v)`, `c(a) = (1 − (a/2)cot(a/2))/a²`.
pub(crate) fn dexp_inv_neg(theta: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let a2 = theta.norm_squared();
    let c = if a2 < 1e-4 {
        // Series 1/12 + a²/720 + a⁴/30240: the next term (a⁶/1209600) is below 1e-18 here.
        1.0 / 12.0 + a2 * (1.0 / 720.0 + a2 / 30240.0)
    } else {
        let a = a2.sqrt();
        (1.0 - 0.5 * a / (0.5 * a).tan()) / a2
    };
    let tv = theta.cross(v);
    v + tv * 0.5 + theta.cross(&tv) * c
}

/// One RKMK4 step of an orientation over `h` from its body angular velocity at the step's
/// start, midpoint and end (`w = [ω(t), ω(t + h/2), ω(t + h)]`): the turn `Θ` with
/// `R(t + h) = R(t) exp([Θ]ₓ)`, and the stage turns `(Θ2, Θ3, Θ4)` (module docs).
pub(crate) fn rkmk4_turn(w: [Vector3<f64>; 3], h: f64) -> (Vector3<f64>, [Vector3<f64>; 3]) {
    let [w1, w2, w4] = w;
    let k1 = w1;
    let t2 = k1 * (0.5 * h);
    let k2 = dexp_inv_neg(&t2, &w2);
    let t3 = k2 * (0.5 * h);
    let k3 = dexp_inv_neg(&t3, &w2);
    let t4 = k3 * h;
    let k4 = dexp_inv_neg(&t4, &w4);
    ((k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), [t2, t3, t4])
}

struct Stepper<'a> {
    robot: &'a SpatialRobot,
    path: &'a dyn JointPath,
    q: Vec<f64>,
    qd: Vec<f64>,
    ws: Workspace,
}

impl Stepper<'_> {
    fn twist(&mut self, t: f64) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
        self.path.joints(t, &mut self.q);
        self.path.rates(t, &mut self.qd);
        self.robot.base_twist_base_axes_with(&mut self.ws, &self.q, &self.qd)
    }

    /// One RKMK4 step of length `h` from `(r, p)` at `t`; `end` is `t + h`, passed so the
    /// last stage of a segment lands exactly on its knot (a rounded `t + h` past the last
    /// sample would see the path at rest).
    fn step(
        &mut self,
        t: f64,
        h: f64,
        end: f64,
        r: &UnitQuaternion<f64>,
        p: &Vector3<f64>,
    ) -> Result<(UnitQuaternion<f64>, Vector3<f64>), Error> {
        let at = |theta: Vector3<f64>| r * UnitQuaternion::from_scaled_axis(theta);
        let (w1, v1) = self.twist(t)?;
        let (w2, v2) = self.twist(t + 0.5 * h)?;
        let (w4, v4) = self.twist(end)?;
        let (theta, [t2, t3, t4]) = rkmk4_turn([w1, w2, w4], h);
        let dp = r * v1 + (at(t2) * v2 + at(t3) * v2) * 2.0 + at(t4) * v4;
        Ok((at(theta), p + dp * (h / 6.0)))
    }

    /// The pose at every knot with `refine` × the minimal number of steps per segment.
    fn run(
        &mut self,
        start: &BasePose,
        knots: &[f64],
        max_step: f64,
        refine: usize,
    ) -> Result<Vec<BasePose>, Error> {
        let mut out = vec![*start];
        let (mut r, mut p) = (start.orientation, start.position);
        for w in knots.windows(2) {
            let span = w[1] - w[0];
            let steps = (span / max_step).ceil().max(1.0) as usize * refine;
            let h = span / steps as f64;
            for s in 0..steps {
                let t = w[0] + h * s as f64;
                let end = if s + 1 == steps { w[1] } else { t + h };
                (r, p) = self.step(t, h, end, &r, &p)?;
            }
            // Renormalise once per segment against rounding drift of the quaternion.
            r = UnitQuaternion::new_normalize(r.into_inner());
            out.push(BasePose { time: w[1], orientation: r, position: p });
        }
        Ok(out)
    }
}

impl SpatialRobot {
    /// Integrates the base pose along `path` from the base orientation `start` at its first
    /// sample through every sample (steps never straddle a sample, where the interpolant is
    /// only C¹), with steps of at most `max_step` seconds, within the work budget
    /// [`MAX_BASE_MOTION_STEPS`] ([`HermiteJointPath::step_count`]). The start position follows from the
    /// CoM constraint at the first sample.
    pub fn integrate_base_motion(
        &self,
        start: &UnitQuaternion<f64>,
        path: &HermiteJointPath,
        max_step: f64,
    ) -> Result<BaseMotion, Error> {
        path.step_count(max_step)?;
        if path.dof() != self.dof() {
            return Err(Error::DimensionMismatch {
                expected: self.dof(),
                got: path.dof(),
                what: "joints per sample of the joint path".into(),
            });
        }
        if !start.coords.iter().all(|v| v.is_finite()) {
            return Err(Error::NotFinite { what: "the start orientation".into() });
        }
        let knots = path.times();
        let n = self.dof();
        let mut stepper =
            Stepper { robot: self, path, q: vec![0.0; n], qd: vec![0.0; n], ws: Workspace::new() };
        path.joints(knots[0], &mut stepper.q);
        let p_start = self.base_pose(start, &stepper.q)?.translation.vector;
        let first = BasePose { time: knots[0], orientation: *start, position: p_start };
        let coarse = stepper.run(&first, knots, max_step, 1)?;
        let fine = stepper.run(&first, knots, max_step, 2)?;
        let (c, f) = (coarse.last().unwrap(), fine.last().unwrap());
        let mut motion = BaseMotion {
            net_rotation: f.orientation.angle_to(start),
            error_rotation: f.orientation.angle_to(&c.orientation) / 15.0,
            error_position: (f.position - c.position).norm() / 15.0,
            momentum_residual_linear: 0.0,
            momentum_residual_angular: 0.0,
            com_drift: 0.0,
            poses: Vec::new(),
        };
        for pose in &fine {
            if !(pose.orientation.coords.iter().chain(pose.position.iter()).all(|v| v.is_finite()))
            {
                return Err(Error::NotFinite { what: "the integrated base pose".into() });
            }
            path.joints(pose.time, &mut stepper.q);
            path.rates(pose.time, &mut stepper.qd);
            let (w, v) = self.base_twist_base_axes(&stepper.q, &stepper.qd)?;
            let r0 = pose.orientation;
            let (lin, ang) = self.momentum_body_sum(
                &r0,
                &pose.position,
                &stepper.q,
                &stepper.qd,
                &(r0 * w),
                &(r0 * v),
            )?;
            motion.momentum_residual_linear = motion.momentum_residual_linear.max(lin.norm());
            motion.momentum_residual_angular = motion.momentum_residual_angular.max(ang.norm());
            let constrained = self.base_pose(&r0, &stepper.q)?.translation.vector;
            motion.com_drift = motion.com_drift.max((constrained - pose.position).norm());
        }
        motion.poses = fine;
        Ok(motion)
    }

    /// Linear and angular momentum (about the inertial origin, world axes) by body sums
    /// `Σ (m_k v_k, I_k ω_k + m_k r_k × v_k)`, for the base frame at `(orientation, position)`
    /// moving with the world-axes twist `(w0, v0)` (`v0` of the frame origin) and joint rates
    /// `qd`. Body velocities `ω_k = ω0 + R0 Σ_{i<k} ẑ_i q̇_i`,
    /// `v_k = v0 + ω0 × R0 s̃_k + R0 Σ_{i<k} ẑ_i × (s̃_k − õ_i) q̇_i` (prismatic: `ẑ_i q̇_i`). O(n²):
    /// a second derivation of the momentum, independent of the momentum matrices.
    pub fn momentum_body_sum(
        &self,
        orientation: &UnitQuaternion<f64>,
        position: &Vector3<f64>,
        q: &[f64],
        qd: &[f64],
        w0: &Vector3<f64>,
        v0: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
        self.check_joints(q)?;
        self.check_joints(qd)?;
        let mut c = super::kinematics::Core::ZERO;
        self.fill(q, &mut c)?;
        let r0 = orientation.to_rotation_matrix().into_inner();
        let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..=self.n {
            let (mut w_rel, mut v_rel) = (Vector3::zeros(), Vector3::zeros());
            for i in 0..k {
                if self.prismatic[i] {
                    v_rel += c.z(i) * qd[i];
                } else {
                    w_rel += c.z(i) * qd[i];
                    v_rel += c.z(i).cross(&(c.s(k) - c.o(i))) * qd[i];
                }
            }
            let sk = r0 * c.s(k);
            let wk = w0 + r0 * w_rel;
            let vk = v0 + w0.cross(&sk) + r0 * v_rel;
            let rk = position + sk;
            let rot = r0 * c.body_rot(self, k);
            let ik = rot * self.inertia[k] * rot.transpose();
            lin += vk * self.mass[k];
            ang += ik * wk + rk.cross(&vk) * self.mass[k];
        }
        Ok((lin, ang))
    }
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::{PAPER_URDF, Rng, UR5_SATELLITE, random_urdf};
    use crate::{Robot, State};

    #[test]
    fn the_step_budget_and_the_sample_budget_refuse_just_past_the_limit() {
        let two = |t1: f64| {
            HermiteJointPath::new(vec![0.0, t1], vec![vec![0.0]; 2], vec![vec![0.0]; 2]).unwrap()
        };
        // 4 s at 4e-6 s is exactly the budget; a step a little shorter is past it, and
        // a sample at t = 1e12 or a step of 1e-300 is refused before any integer is formed.
        let p = two(4.0);
        assert_eq!(
            p.step_count(4.0 / MAX_BASE_MOTION_STEPS as f64).unwrap(),
            MAX_BASE_MOTION_STEPS
        );
        let e = p.step_count(3.99 / MAX_BASE_MOTION_STEPS as f64).unwrap_err().to_string();
        assert!(e.contains("more than 1000000 steps") && e.contains("work budget"), "{e}");
        assert!(two(1e12).step_count(0.005).is_err());
        assert!(p.step_count(1e-300).is_err());
        assert!(p.step_count(0.0).is_err() && p.step_count(f64::NAN).is_err());
        // The integrator refuses the same before it starts.
        let robot = robot_from_urdf(PAPER_URDF, Some("ee")).unwrap();
        let n = robot.dof();
        let p =
            HermiteJointPath::new(vec![0.0, 1e12], vec![vec![0.0; n]; 2], vec![vec![0.0; n]; 2])
                .unwrap();
        let e = robot.integrate_base_motion(&UnitQuaternion::identity(), &p, 0.005).unwrap_err();
        assert!(e.to_string().contains("work budget"), "{e}");
        // Samples.
        let k = MAX_JOINT_PATH_SAMPLES;
        let make = |k: usize| {
            HermiteJointPath::new(
                (0..k).map(|i| i as f64).collect(),
                vec![vec![0.0]; k],
                vec![vec![0.0]; k],
            )
        };
        assert!(make(k).is_ok());
        let e = make(k + 1).unwrap_err().to_string();
        assert!(e.contains("at most 100000 samples"), "{e}");
    }

    /// A smooth closed loop: joint i moves by `a_i (1 − cos ωt)` or `a_i sin ωt` (ω = 2π/T),
    /// sampled exactly at `k` knots.
    fn loop_path(q0: &[f64], amp: &[f64], period: f64, k: usize) -> HermiteJointPath {
        let w = std::f64::consts::TAU / period;
        let mut times = Vec::new();
        let (mut q, mut qd) = (Vec::new(), Vec::new());
        for j in 0..=k {
            let t = period * j as f64 / k as f64;
            times.push(t);
            let (s, c) = (w * t).sin_cos();
            q.push(
                (0..q0.len())
                    .map(|i| q0[i] + amp[i] * if i % 2 == 0 { 1.0 - c } else { s })
                    .collect(),
            );
            qd.push((0..q0.len()).map(|i| amp[i] * w * if i % 2 == 0 { s } else { c }).collect());
        }
        HermiteJointPath::new(times, q, qd).unwrap()
    }

    /// The same path backwards in time.
    fn reversed(p: &HermiteJointPath) -> HermiteJointPath {
        let end = *p.times.last().unwrap();
        let times = p.times.iter().rev().map(|t| end - t).collect();
        let q = p.q.iter().rev().cloned().collect();
        let qd = p.qd.iter().rev().map(|v| v.iter().map(|x| -x).collect()).collect();
        HermiteJointPath::new(times, q, qd).unwrap()
    }

    #[test]
    fn hermite_interpolates_samples_and_slopes() {
        let p = HermiteJointPath::new(
            vec![0.0, 1.0, 3.0],
            vec![vec![0.0], vec![1.0], vec![-1.0]],
            vec![vec![2.0], vec![0.5], vec![0.0]],
        )
        .unwrap();
        let (mut q, mut qd) = ([0.0], [0.0]);
        for (t, want_q, want_qd) in [(0.0, 0.0, 2.0), (1.0, 1.0, 0.5), (3.0, -1.0, 0.0)] {
            p.eval(t, &mut q, &mut qd);
            assert!((q[0] - want_q).abs() < 1e-15 && (qd[0] - want_qd).abs() < 1e-15, "t = {t}");
        }
        // The derivative is the derivative of the value (central difference inside a segment).
        let h = 1e-6;
        for t in [0.3, 1.7, 2.9] {
            let (mut a, mut b) = ([0.0], [0.0]);
            p.eval(t + h, &mut a, &mut [0.0]);
            p.eval(t - h, &mut b, &mut [0.0]);
            p.eval(t, &mut q, &mut qd);
            assert!(((a[0] - b[0]) / (2.0 * h) - qd[0]).abs() < 1e-8);
        }
        assert!(
            HermiteJointPath::new(vec![0.0, 0.0], vec![vec![0.0]; 2], vec![vec![0.0]; 2]).is_err()
        );
        assert!(HermiteJointPath::new(vec![0.0], vec![vec![0.0]], vec![vec![0.0]]).is_err());
    }

    #[test]
    fn closed_loop_turns_the_base_and_its_reverse_undoes_it() {
        for (text, ee) in [
            (UR5_SATELLITE.to_string(), None),
            (random_urdf(&mut Rng::new(3), 5, true), Some("tool")),
        ] {
            let robot = robot_from_urdf(&text, ee).unwrap();
            let n = robot.dof();
            let q0: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64) - 0.7).collect();
            let amp: Vec<f64> = (0..n).map(|i| 0.6 + 0.1 * i as f64).collect();
            let path = loop_path(&q0, &amp, 4.0, 40);
            let start = UnitQuaternion::from_euler_angles(0.2, -0.4, 1.1);
            let fwd = robot.integrate_base_motion(&start, &path, 0.01).unwrap();
            let end = fwd.poses.last().unwrap();
            assert!(fwd.net_rotation > 1e-3, "the loop should turn the base: {}", fwd.net_rotation);
            let back =
                robot.integrate_base_motion(&end.orientation, &reversed(&path), 0.01).unwrap();
            let home = back.poses.last().unwrap();
            assert!(
                home.orientation.angle_to(&start) < 1e-9,
                "{}",
                home.orientation.angle_to(&start)
            );
            let p_start = fwd.poses[0].position;
            assert!(
                (home.position - p_start).norm() < 1e-9,
                "{}",
                (home.position - p_start).norm()
            );
            // The integrated position stays on the CoM constraint; momentum stays zero.
            assert!(fwd.com_drift < 1e-9, "drift {}", fwd.com_drift);
            assert!(fwd.momentum_residual_linear < 1e-12 * robot.total_mass());
            assert!(fwd.momentum_residual_angular < 1e-11 * robot.total_mass());
            assert!(fwd.error_rotation < 1e-9 && fwd.error_position < 1e-9);
        }
    }

    #[test]
    fn planar_paper_urdf_base_turns_like_the_planar_integral() {
        // Independent route: the planar module's quadrature of dφ0 = −(I_θ/I_ω)·dθ.
        let spatial = robot_from_urdf(PAPER_URDF, Some("ee")).unwrap();
        let planar = Robot::paper();
        let path = loop_path(&[-0.6, 0.47, -0.09], &[0.5, -0.8, 0.7], 10.0, 50);
        let phi0 = 0.31;
        let start = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi0);
        let m = spatial.integrate_base_motion(&start, &path, 0.01).unwrap();
        // The planar integral over each knot segment (the Hermite path is C¹ only at knots).
        let mut phi = phi0;
        for w in path.times().windows(2) {
            phi = planar.integrate_base_attitude(phi, &path, w[0], w[1], 40).unwrap().base_attitude;
        }
        let end = m.poses.last().unwrap();
        let (roll, pitch, yaw) = end.orientation.euler_angles();
        assert!(roll.abs() < 1e-13 && pitch.abs() < 1e-13);
        assert!(crate::angle::wrap_pi(yaw - phi).abs() < 1e-10, "{yaw} vs {phi}");
        // Base position: the planar base CoM (its frame origin here) from the planar model.
        let mut q = [0.0; 3];
        path.joints(10.0, &mut q);
        let planar_pos = planar.body_positions(&State::new(phi, q.to_vec()))[0];
        assert!(
            (end.position.x - planar_pos[0]).abs() < 1e-9
                && (end.position.y - planar_pos[1]).abs() < 1e-9
        );
        assert!(end.position.z.abs() < 1e-12);
    }

    #[test]
    fn rkmk_matches_an_independent_quaternion_integrator() {
        // Reference: RK4 on the quaternion ODE q̇ = ½ q ⊗ (0, ω̃0) in R⁴ with tiny steps.
        let robot = robot_from_urdf(UR5_SATELLITE, None).unwrap();
        let path = loop_path(
            &[0.1, -1.2, 1.4, -0.5, 0.8, 0.3],
            &[1.0, 0.5, -0.7, 0.9, -1.1, 0.4],
            3.0,
            12,
        );
        let start = UnitQuaternion::from_euler_angles(-0.5, 0.3, 2.0);
        let m = robot.integrate_base_motion(&start, &path, 0.02).unwrap();
        let f = |t: f64, q: &nalgebra::Quaternion<f64>| {
            let (mut a, mut b) = (vec![0.0; 6], vec![0.0; 6]);
            path.eval(t, &mut a, &mut b);
            let (w, _) = robot.base_twist_base_axes(&a, &b).unwrap();
            q * nalgebra::Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
        };
        let mut q = *start.quaternion();
        for w in path.times().windows(2) {
            let (a, b) = (w[0], w[1]);
            let steps = 200;
            let h = (b - a) / steps as f64;
            for i in 0..steps {
                // Stage times inside [a, b] (past the last sample the path rests).
                let t = a + h * i as f64;
                let end = if i + 1 == steps { b } else { t + h };
                let k1 = f(t, &q);
                let k2 = f(t + h / 2.0, &(q + k1 * (h / 2.0)));
                let k3 = f(t + h / 2.0, &(q + k2 * (h / 2.0)));
                let k4 = f(end, &(q + k3 * h));
                q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
        }
        let reference = UnitQuaternion::from_quaternion(q);
        let got = m.poses.last().unwrap().orientation;
        let err = got.angle_to(&reference);
        assert!(err < 1e-10, "{err}");
        // The Richardson estimate is of the right size: not far below the true error.
        assert!(
            m.error_rotation < 1e-8 && err < 20.0 * m.error_rotation + 1e-12,
            "{err} vs {}",
            m.error_rotation
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        let robot = robot_from_urdf(UR5_SATELLITE, None).unwrap();
        let path = loop_path(&[0.0; 6], &[0.1; 6], 1.0, 4);
        let id = UnitQuaternion::identity();
        assert!(robot.integrate_base_motion(&id, &path, 0.0).is_err());
        assert!(robot.integrate_base_motion(&id, &path, f64::NAN).is_err());
        let short = loop_path(&[0.0; 3], &[0.1; 3], 1.0, 4);
        let e = robot.integrate_base_motion(&id, &short, 0.01).unwrap_err();
        assert!(e.to_string().contains("expected 6 values, got 3"), "{e}");
    }
}
