//! 6-D end-effector path tracking (resolved motion rate control with the generalized
//! Jacobian) for spatial free-floating robots.
//!
//! **Desired path.** Waypoints `(t_k, p_k, R_k)` from the start pose at `t = 0`, rest to
//! rest. Position: per coordinate a cubic Hermite interpolant with zero end velocities and
//! interior velocities from the neighbouring chords (`(p_{k+1} − p_{k−1})/(t_{k+1} − t_{k−1})`),
//! C¹. Orientation: on each segment `R(t) = R_k exp([ξ(u)]ₓ)`, `ξ` a cubic Hermite curve in
//! the tangent space of `R_k` with `ξ(0) = 0`, `ξ(1) = Δ_k = log(R_kᵀ R_{k+1})`, end slopes
//! from the knot angular velocities (zero at the ends; interior: the mean of the adjacent
//! chords' rates `Δ/h`) — so `R` is C¹ (the body angular velocity `dexp_{−ξ}(ξ̇)` is
//! continuous at knots), the rotational analogue of the position curve.
//!
//! **Control law.** With the pose error `e_p = p_d − p_e`, `e_R = log(R_d R_eᵀ)` (world
//! axes) and gain `K` (1/s), the commanded twist is `V = [ω_d + K e_R; v_d + K e_p]` and the
//! joint rates `q̇ = J_g⁺ V` (`none`: the plain (pseudo-)inverse) or
//! `q̇ = Σ_i σ_i/(σ_i² + λ²) v_i u_iᵀ V` (`dls`, SVD `J_g = Σ σ_i u_i v_iᵀ`), with
//! `λ² = λ²_m (1 + cos(π κ/κ0))/2` below the threshold `κ0` and 0 above (the planar Eq. 40
//! shape): the damping acts where `σ_i² ≲ λ²`, i.e. on the small singular values only.
//!
//! **Integration.** Joints by RK4, base orientation by RKMK4 with the same stages
//! (`Ṙ0 = R0 [B̃_ω q̇]ₓ`); the base position follows from the CoM constraint.

use super::base_motion::{cubic_hermite, dexp_inv_neg};
use super::kinematics::Core;
use super::model::{MAX_JOINTS, SpatialRobot};
use crate::error::Error;
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// `dexp_{−ξ}(v) = v − ((1 − cos a)/a²) ξ × v + ((a − sin a)/a³) ξ × (ξ × v)`: the body
/// angular velocity of `exp([ξ(t)]ₓ)` for `ξ̇ = v`.
fn dexp_neg(xi: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let a2 = xi.norm_squared();
    let (c1, c2) = if a2 < 1e-4 {
        // Series: 1/2 − a²/24 + a⁴/720, 1/6 − a²/120 + a⁴/5040 (next terms < 1e-15 here).
        (0.5 - a2 / 24.0 + a2 * a2 / 720.0, 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0)
    } else {
        let a = a2.sqrt();
        ((1.0 - a.cos()) / a2, (a - a.sin()) / (a2 * a))
    };
    let xv = xi.cross(v);
    v - xv * c1 + xi.cross(&xv) * c2
}

/// One waypoint of a 6-D path: the end-effector pose reached at time `time` (s, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseWaypoint {
    /// Time the pose is reached, s (after the previous waypoint; the start is at `t = 0`).
    pub time: f64,
    /// m, world axes.
    pub position: Vector3<f64>,
    /// End-effector orientation `R_k` (end-effector axes to world axes).
    pub orientation: UnitQuaternion<f64>,
}

/// A desired 6-D end-effector path through waypoints, from a start pose at `t = 0`, rest to
/// rest; after the last waypoint it rests there.
#[derive(Debug, Clone, PartialEq)]
pub struct PosePath {
    times: Vec<f64>,
    positions: Vec<Vector3<f64>>,
    velocities: Vec<Vector3<f64>>,
    orientations: Vec<UnitQuaternion<f64>>,
    /// `Δ_k = log(R_kᵀ R_{k+1})` per segment.
    deltas: Vec<Vector3<f64>>,
    /// Knot body angular velocities.
    omegas: Vec<Vector3<f64>>,
}

/// A sample of the desired path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// The desired end-effector pose `(p_d, R_d)` in the world frame (m).
    pub pose: Isometry3<f64>,
    /// `[ω; v]`, world axes (rad/s, m/s).
    pub twist: Vector6<f64>,
}

impl PosePath {
    /// Validates: at least one waypoint, strictly increasing finite times after 0, finite
    /// positions and orientations. Errors name the waypoint (from 1).
    pub fn new(start: Isometry3<f64>, waypoints: &[PoseWaypoint]) -> Result<PosePath, Error> {
        let bad = |what: String| Err(Error::InvalidArgument { what });
        if waypoints.is_empty() {
            return bad("a path needs at least one waypoint".into());
        }
        let mut times = vec![0.0];
        let mut positions = vec![start.translation.vector];
        let mut orientations = vec![start.rotation];
        for (k, w) in waypoints.iter().enumerate() {
            let prev = *times.last().unwrap();
            if !w.time.is_finite() || w.time <= prev {
                return bad(format!(
                    "waypoint {}: t must be finite and greater than {prev} (the previous time), got {}",
                    k + 1,
                    w.time
                ));
            }
            if !w.position.iter().chain(w.orientation.coords.iter()).all(|v| v.is_finite()) {
                return bad(format!("waypoint {}: pose must be finite", k + 1));
            }
            times.push(w.time);
            positions.push(w.position);
            orientations.push(w.orientation);
        }
        let m = times.len();
        let mut velocities = vec![Vector3::zeros(); m];
        for k in 1..m - 1 {
            velocities[k] = (positions[k + 1] - positions[k - 1]) / (times[k + 1] - times[k - 1]);
        }
        let deltas: Vec<Vector3<f64>> = (0..m - 1)
            .map(|k| (orientations[k].inverse() * orientations[k + 1]).scaled_axis())
            .collect();
        let mut omegas = vec![Vector3::zeros(); m];
        for k in 1..m - 1 {
            // The rotation vector of a segment is the same in the frames at both of its ends.
            omegas[k] = (deltas[k - 1] / (times[k] - times[k - 1])
                + deltas[k] / (times[k + 1] - times[k]))
                * 0.5;
        }
        Ok(PosePath { times, positions, velocities, orientations, deltas, omegas })
    }

    /// Time of the last waypoint, s.
    pub fn duration(&self) -> f64 {
        *self.times.last().unwrap()
    }

    /// The desired pose and twist at `t`.
    pub fn sample(&self, t: f64) -> PathSample {
        let last = self.times.len() - 1;
        if t <= 0.0 || t >= self.times[last] {
            let k = if t <= 0.0 { 0 } else { last };
            return PathSample {
                pose: Isometry3::from_parts(
                    Translation3::from(self.positions[k]),
                    self.orientations[k],
                ),
                twist: Vector6::zeros(),
            };
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        let u = (t - self.times[k]) / h;
        let (mut p, mut v) = (Vector3::zeros(), Vector3::zeros());
        for c in 0..3 {
            (p[c], v[c]) = cubic_hermite(
                self.positions[k][c],
                self.positions[k + 1][c],
                self.velocities[k][c],
                self.velocities[k + 1][c],
                h,
                u,
            );
        }
        // ξ: Hermite from 0 to Δ with slopes ξ̇(0) = ω_k, ξ̇(1) = dexp⁻¹_{−Δ}(ω_{k+1}).
        let delta = self.deltas[k];
        let m0 = self.omegas[k];
        let m1 = dexp_inv_neg(&delta, &self.omegas[k + 1]);
        let (mut xi, mut xid) = (Vector3::zeros(), Vector3::zeros());
        for c in 0..3 {
            (xi[c], xid[c]) = cubic_hermite(0.0, delta[c], m0[c], m1[c], h, u);
        }
        let r = self.orientations[k] * UnitQuaternion::from_scaled_axis(xi);
        let w = r * dexp_neg(&xi, &xid);
        PathSample {
            pose: Isometry3::from_parts(Translation3::from(p), r),
            twist: Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z),
        }
    }
}

/// Singularity handling of the tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackingMethod {
    /// Plain (pseudo-)inverse; stops when `κ < kappa_floor` or a joint rate exceeds
    /// `blowup_rate` (rad/s or m/s) or is not finite.
    None {
        /// Smallest `κ` tracked through; below it the run stops.
        kappa_floor: f64,
        /// Largest `|q̇_i|` tracked through, rad/s (revolute) or m/s (prismatic).
        blowup_rate: f64,
    },
    /// Damped least squares: `λ² = max_damping · (1 + cos(π κ/κ0))/2` for `κ < threshold`.
    Dls {
        /// `κ0`: damping acts for `κ < κ0`.
        threshold: f64,
        /// `λ²_m`, the damping `λ²` at `κ = 0` (units of `σ²`).
        max_damping: f64,
    },
}

impl TrackingMethod {
    /// Short machine-readable name (`none`, `dls`), as in scenario files and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            TrackingMethod::None { .. } => "none",
            TrackingMethod::Dls { .. } => "dls",
        }
    }
}

/// Everything the tracker needs besides the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingScenario {
    /// Initial base orientation.
    pub base_orientation: UnitQuaternion<f64>,
    /// Initial joints (rad, m).
    pub joints: Vec<f64>,
    /// The desired end-effector path.
    pub path: PosePath,
    /// Singularity handling.
    pub method: TrackingMethod,
    /// Fixed step, s.
    pub step: f64,
    /// Closed-loop gain `K`, 1/s.
    pub feedback_gain: f64,
}

/// One record of a tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRecord {
    /// Time, s.
    pub t: f64,
    /// Joint coordinates `q` (rad, m).
    pub joints: Vec<f64>,
    /// Commanded joint rates `q̇` at this state (rad/s, m/s).
    pub rates: Vec<f64>,
    /// Base frame in the inertial frame (origin at the system CoM), m.
    pub base: Isometry3<f64>,
    /// End-effector frame `(p_e, R_e)` in the inertial frame, m.
    pub ee: Isometry3<f64>,
    /// Desired end-effector frame `(p_d, R_d)` at `t`, m.
    pub desired: Isometry3<f64>,
    /// `κ = |det J_g|` (n = 6) or `√det` of the Gram matrix of `J_g` (otherwise).
    pub kappa: f64,
    /// `|p_d − p_e|`, m.
    pub error_position: f64,
    /// Angle of `R_d R_eᵀ`, rad.
    pub error_orientation: f64,
    /// `λ²` applied at this record.
    pub damping: f64,
}

/// Result of a tracking run.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// One record per step from `t = 0`; after a singular stop the last is the stopping state
    /// (left out when its rates are not finite).
    pub records: Vec<TrackingRecord>,
    /// Whether the whole path was tracked.
    pub completed: bool,
    /// Time of a singular stop (`none`), s.
    pub singular_at: Option<f64>,
    /// Why a singular stop happened (`κ` and the largest rate against their limits).
    pub stop_reason: Option<String>,
}

impl Tracking {
    /// Smallest `κ` over the records (`+∞` without records).
    pub fn min_kappa(&self) -> f64 {
        self.records.iter().map(|r| r.kappa).fold(f64::INFINITY, f64::min)
    }
    /// Largest `|p_d − p_e|` over the records, m.
    pub fn max_error_position(&self) -> f64 {
        self.records.iter().map(|r| r.error_position).fold(0.0, f64::max)
    }
    /// Largest angle of `R_d R_eᵀ` over the records, rad.
    pub fn max_error_orientation(&self) -> f64 {
        self.records.iter().map(|r| r.error_orientation).fold(0.0, f64::max)
    }
    /// Largest `|q̇_i|` over the records (rad/s or m/s).
    pub fn max_joint_rate(&self) -> f64 {
        self.records.iter().flat_map(|r| r.rates.iter()).fold(0.0, |a: f64, v| a.max(v.abs()))
    }
}

/// Rates, base body angular velocity and diagnostics at one state.
struct Eval {
    qd: [f64; MAX_JOINTS],
    omega_base: Vector3<f64>,
    kappa: f64,
    damping: f64,
    ee: Isometry3<f64>,
    base: Isometry3<f64>,
}

impl SpatialRobot {
    fn tracking_eval(
        &self,
        s: &TrackingScenario,
        t: f64,
        q: &[f64],
        r0: &UnitQuaternion<f64>,
        core: &mut Core,
    ) -> Result<(Eval, PathSample), Error> {
        let n = self.dof();
        self.fill(q, core)?;
        let kappa = core.kappa();
        let base = core.base_pose(r0);
        let ee = base
            * Isometry3::from_parts(Translation3::from(core.ee_pos), {
                let m = nalgebra::Rotation3::from_matrix_unchecked(core.ee_rot(self));
                UnitQuaternion::from_rotation_matrix(&m)
            });
        let d = s.path.sample(t);
        let e_r = (d.pose.rotation * ee.rotation.inverse()).scaled_axis();
        let e_p = d.pose.translation.vector - ee.translation.vector;
        let k = s.feedback_gain;
        let cmd = Vector6::new(
            d.twist[0] + k * e_r.x,
            d.twist[1] + k * e_r.y,
            d.twist[2] + k * e_r.z,
            d.twist[3] + k * e_p.x,
            d.twist[4] + k * e_p.y,
            d.twist[5] + k * e_p.z,
        );
        let damping = match s.method {
            TrackingMethod::Dls { threshold, max_damping } if kappa < threshold => {
                max_damping * 0.5 * (1.0 + (std::f64::consts::PI * kappa / threshold).cos())
            }
            _ => 0.0,
        };
        // J_g in world axes.
        let rot = r0.to_rotation_matrix().into_inner();
        let entry = |r: usize, i: usize| {
            let v = if r < 3 { rot * core.jw(i) } else { rot * core.jv(i) };
            v[r % 3]
        };
        let mut qd = [0.0; MAX_JOINTS];
        if n == 6 && damping == 0.0 {
            // Square and undamped: J_g⁺ = J_g⁻¹, an LU solve (no allocation); a singular
            // J_g gives non-finite rates, which the caller reports.
            let j = nalgebra::Matrix6::from_fn(entry);
            match j.lu().solve(&cmd) {
                Some(x) => qd[..6].copy_from_slice(x.as_slice()),
                None => qd[..6].fill(f64::INFINITY),
            }
        } else {
            let j = DMatrix::from_fn(6, n, entry);
            let svd = j.svd(true, true);
            let (u, vt) = (svd.u.as_ref().expect("u"), svd.v_t.as_ref().expect("v_t"));
            let ut_cmd = u.transpose() * DVector::from_column_slice(cmd.as_slice());
            for (i, sigma) in svd.singular_values.iter().enumerate() {
                let gain = if damping > 0.0 {
                    sigma / (sigma * sigma + damping)
                } else if *sigma > 0.0 {
                    1.0 / sigma
                } else {
                    f64::INFINITY
                };
                let c = gain * ut_cmd[i];
                for m in 0..n {
                    qd[m] += c * vt[(i, m)];
                }
            }
        }
        let mut omega_base = Vector3::zeros();
        for i in 0..n {
            omega_base += core.bw(i) * qd[i];
        }
        Ok((Eval { qd, omega_base, kappa, damping, ee, base }, d))
    }

    /// Tracks `s.path` from the scenario's initial state with fixed steps; one record per
    /// step. A singular stop of `none` is a result (`completed = false`), not an error.
    pub fn track(&self, s: &TrackingScenario) -> Result<Tracking, Error> {
        let n = self.dof();
        self.check_joints(&s.joints)?;
        if !(s.step.is_finite() && s.step > 0.0) {
            return Err(Error::InvalidArgument {
                what: format!("step must be a finite number > 0, got {}", s.step),
            });
        }
        if !(s.feedback_gain.is_finite() && s.feedback_gain >= 0.0) {
            return Err(Error::InvalidArgument {
                what: format!(
                    "feedback_gain must be a finite number >= 0, got {}",
                    s.feedback_gain
                ),
            });
        }
        let duration = s.path.duration();
        let steps = (duration / s.step).round().max(1.0) as usize;
        let h = duration / steps as f64;
        let mut core = Core::ZERO;
        let mut q = s.joints.clone();
        let mut r0 = s.base_orientation;
        let mut out = Tracking {
            records: Vec::with_capacity(steps + 1),
            completed: true,
            singular_at: None,
            stop_reason: None,
        };
        let mut qs = vec![0.0; n];
        for step in 0..=steps {
            let t = h * step as f64;
            let (e, d) = self.tracking_eval(s, t, &q, &r0, &mut core)?;
            let rate = e.qd[..n].iter().fold(0.0, |a: f64, v| a.max(v.abs()));
            let finite = e.qd[..n].iter().all(|v| v.is_finite());
            let record = TrackingRecord {
                t,
                joints: q.clone(),
                rates: e.qd[..n].to_vec(),
                base: e.base,
                ee: e.ee,
                desired: d.pose,
                kappa: e.kappa,
                error_position: (d.pose.translation.vector - e.ee.translation.vector).norm(),
                error_orientation: d.pose.rotation.angle_to(&e.ee.rotation),
                damping: e.damping,
            };
            if let TrackingMethod::None { kappa_floor, blowup_rate } = s.method
                && (e.kappa < kappa_floor || rate > blowup_rate || !finite)
            {
                out.completed = false;
                out.singular_at = Some(t);
                out.stop_reason = Some(format!(
                    "singular at t = {t:.3} s: κ = {:.3e} (floor {kappa_floor:e}), largest joint \
                     rate {rate:.3e} rad/s or m/s (limit {blowup_rate:e})",
                    e.kappa
                ));
                if finite {
                    out.records.push(record);
                }
                return Ok(out);
            }
            if !finite {
                return Err(Error::NotFinite { what: format!("joint rates at t = {t}") });
            }
            out.records.push(record);
            if step == steps {
                break;
            }
            // RK4 on the joints, RKMK4 on the base orientation, with shared stages.
            let k1q = e.qd;
            let k1w = e.omega_base;
            let stage = |qs: &mut Vec<f64>, kq: &[f64; MAX_JOINTS], f: f64| {
                for i in 0..n {
                    qs[i] = q[i] + f * kq[i];
                }
            };
            stage(&mut qs, &k1q, 0.5 * h);
            let th2 = k1w * (0.5 * h);
            let (e2, _) = self.tracking_eval(
                s,
                t + 0.5 * h,
                &qs,
                &(r0 * UnitQuaternion::from_scaled_axis(th2)),
                &mut core,
            )?;
            let k2w = dexp_inv_neg(&th2, &e2.omega_base);
            stage(&mut qs, &e2.qd, 0.5 * h);
            let th3 = k2w * (0.5 * h);
            let (e3, _) = self.tracking_eval(
                s,
                t + 0.5 * h,
                &qs,
                &(r0 * UnitQuaternion::from_scaled_axis(th3)),
                &mut core,
            )?;
            let k3w = dexp_inv_neg(&th3, &e3.omega_base);
            stage(&mut qs, &e3.qd, h);
            let th4 = k3w * h;
            let t4 = if step + 1 == steps { duration } else { t + h };
            let (e4, _) = self.tracking_eval(
                s,
                t4,
                &qs,
                &(r0 * UnitQuaternion::from_scaled_axis(th4)),
                &mut core,
            )?;
            let k4w = dexp_inv_neg(&th4, &e4.omega_base);
            for i in 0..n {
                q[i] += h / 6.0 * (k1q[i] + 2.0 * e2.qd[i] + 2.0 * e3.qd[i] + e4.qd[i]);
            }
            r0 *= UnitQuaternion::from_scaled_axis((k1w + (k2w + k3w) * 2.0 + k4w) * (h / 6.0));
            if !q.iter().all(|v| v.is_finite()) {
                return Err(Error::NotFinite { what: format!("joints after t = {t}") });
            }
        }
        Ok(out)
    }
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::UR5_SATELLITE;

    fn pose(p: [f64; 3], r: [f64; 3]) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        )
    }

    fn test_path() -> PosePath {
        let start = pose([0.4, 0.1, -0.3], [0.3, -0.2, 1.0]);
        let w = |t: f64, p: [f64; 3], r: [f64; 3]| {
            let q = pose(p, r);
            PoseWaypoint { time: t, position: q.translation.vector, orientation: q.rotation }
        };
        PosePath::new(
            start,
            &[
                w(1.0, [0.45, 0.2, -0.25], [0.5, 0.1, 1.4]),
                w(2.5, [0.35, 0.25, -0.1], [1.2, 0.4, 2.5]),
                w(3.0, [0.3, 0.2, -0.1], [1.0, 0.6, 2.9]),
            ],
        )
        .unwrap()
    }

    #[test]
    fn pose_path_hits_waypoints_rests_and_its_twist_is_its_derivative() {
        let p = test_path();
        // Knots and rest.
        let s0 = p.sample(0.0);
        assert!(s0.twist.norm() == 0.0);
        let k = p.sample(2.5);
        assert!((k.pose.translation.vector - Vector3::new(0.35, 0.25, -0.1)).norm() < 1e-14);
        assert!(
            k.pose.rotation.angle_to(&UnitQuaternion::from_euler_angles(1.2, 0.4, 2.5)) < 1e-14
        );
        assert_eq!(p.sample(5.0).twist, Vector6::zeros());
        // Twist against central differences of the pose (rotation: (R(t+h) R(t−h)ᵀ) / 2h).
        let h = 1e-5;
        for t in [0.01, 0.4, 0.999, 1.001, 1.7, 2.4999, 2.5001, 2.9, 2.999] {
            let (a, b, c) = (p.sample(t - h), p.sample(t + h), p.sample(t));
            let v = (b.pose.translation.vector - a.pose.translation.vector) / (2.0 * h);
            let w = (b.pose.rotation * a.pose.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert!(
                (v - c.twist.fixed_rows::<3>(3)).norm() < 1e-8,
                "t = {t}: v {v} vs {}",
                c.twist
            );
            assert!(
                (w - c.twist.fixed_rows::<3>(0)).norm() < 1e-8,
                "t = {t}: ω {w} vs {}",
                c.twist
            );
        }
        // C¹ at the knots: the twist is continuous.
        for t in [1.0, 2.5] {
            let (a, b) = (p.sample(t - 1e-9), p.sample(t + 1e-9));
            assert!((a.twist - b.twist).norm() < 1e-7, "t = {t}");
        }
        // Rest to rest: the twist tends to 0 at both ends.
        assert!(p.sample(1e-7).twist.norm() < 1e-5 && p.sample(3.0 - 1e-7).twist.norm() < 1e-5);
    }

    fn scenario(method: TrackingMethod, gain: f64) -> (SpatialRobot, TrackingScenario) {
        let robot = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
        let q: Vec<f64> =
            [10.0f64, -60.0, 80.0, -30.0, 45.0, 20.0].iter().map(|d| d.to_radians()).collect();
        let r0 = UnitQuaternion::identity();
        let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let target = PoseWaypoint {
            time: 2.0,
            position: start.translation.vector + Vector3::new(0.05, -0.03, 0.04),
            orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.05, 0.08))
                * start.rotation,
        };
        let path = PosePath::new(start, &[target]).unwrap();
        (
            robot,
            TrackingScenario {
                base_orientation: r0,
                joints: q,
                path,
                method,
                step: 0.01,
                feedback_gain: gain,
            },
        )
    }

    #[test]
    fn tracking_follows_the_path_and_keeps_zero_momentum() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 100.0 }, 0.0);
        let out = robot.track(&s).unwrap();
        assert!(out.completed, "{:?}", out.stop_reason);
        // Open loop, RK4 at 10 ms: the pose error stays at the integration error.
        assert!(out.max_error_position() < 1e-7, "{}", out.max_error_position());
        assert!(out.max_error_orientation() < 1e-7, "{}", out.max_error_orientation());
        // Independent check of the base motion: re-integrate the base from the recorded joint
        // path alone (Hermite through the records) — the base orientation must agree.
        let times: Vec<f64> = out.records.iter().map(|r| r.t).collect();
        let q: Vec<Vec<f64>> = out.records.iter().map(|r| r.joints.clone()).collect();
        let qd: Vec<Vec<f64>> = out.records.iter().map(|r| r.rates.clone()).collect();
        let jp = crate::spatial::HermiteJointPath::new(times, q, qd).unwrap();
        let bm = robot.integrate_base_motion(&s.base_orientation, &jp, 0.01).unwrap();
        let last = out.records.last().unwrap();
        let err = bm.poses.last().unwrap().orientation.angle_to(&last.base.rotation);
        assert!(err < 1e-6, "{err}");
        let base_turn = last.base.rotation.angle();
        assert!(base_turn > 1e-3, "the base should turn: {base_turn}");
    }

    #[test]
    fn feedback_removes_an_initial_error_and_dls_damps_only_near_singularity() {
        let (robot, mut s) =
            scenario(TrackingMethod::Dls { threshold: 1e-9, max_damping: 1e-3 }, 10.0);
        // Start 1 cm / 0.02 rad off the path: the closed loop pulls the error down like e^{−Kt}.
        let off = s.path.sample(0.0).pose;
        let moved = Isometry3::from_parts(
            Translation3::from(off.translation.vector + Vector3::new(0.01, 0.0, 0.0)),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.02, 0.0)) * off.rotation,
        );
        s.path = PosePath::new(
            moved,
            &[PoseWaypoint {
                time: 2.0,
                position: moved.translation.vector,
                orientation: moved.rotation,
            }],
        )
        .unwrap();
        let out = robot.track(&s).unwrap();
        let first = &out.records[0];
        let last = out.records.last().unwrap();
        assert!(first.error_position > 0.009);
        assert!(
            last.error_position < 1e-9 && last.error_orientation < 1e-9,
            "{} {}",
            last.error_position,
            last.error_orientation
        );
        assert!(out.records.iter().all(|r| r.damping == 0.0), "κ stays above the tiny threshold");
        // A threshold above every κ damps all the way.
        let (robot, s) = scenario(TrackingMethod::Dls { threshold: 10.0, max_damping: 1e-4 }, 10.0);
        let out = robot.track(&s).unwrap();
        assert!(out.records.iter().all(|r| r.damping > 0.0));
        assert!(out.max_error_position() < 1e-3);
    }

    #[test]
    fn none_stops_at_the_kappa_floor() {
        let (robot, s) =
            scenario(TrackingMethod::None { kappa_floor: 1.0, blowup_rate: 100.0 }, 10.0);
        let out = robot.track(&s).unwrap();
        assert!(!out.completed && out.singular_at == Some(0.0));
        assert!(out.stop_reason.unwrap().contains("singular"));
    }

    #[test]
    fn redundant_chain_tracks_with_the_pseudo_inverse() {
        // 7 joints: J_g⁺ by SVD (the minimum-norm rates), open loop.
        let text =
            crate::spatial::tests::random_urdf(&mut crate::spatial::tests::Rng::new(5), 7, false);
        let robot = robot_from_urdf(&text, Some("tool")).unwrap();
        let q = vec![0.3, -0.8, 1.1, 0.4, -0.6, 0.9, 0.2];
        let r0 = UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3);
        let start = robot.kinematics(&r0, &q).unwrap().ee_pose;
        let target = PoseWaypoint {
            time: 1.0,
            position: start.translation.vector + Vector3::new(0.01, 0.02, -0.01),
            orientation: UnitQuaternion::from_scaled_axis(Vector3::new(0.02, 0.0, -0.03))
                * start.rotation,
        };
        let s = TrackingScenario {
            base_orientation: r0,
            joints: q,
            path: PosePath::new(start, &[target]).unwrap(),
            method: TrackingMethod::None { kappa_floor: 1e-9, blowup_rate: 100.0 },
            step: 0.01,
            feedback_gain: 0.0,
        };
        let out = robot.track(&s).unwrap();
        assert!(out.completed);
        assert!(
            out.max_error_position() < 1e-8 && out.max_error_orientation() < 1e-8,
            "{} {}",
            out.max_error_position(),
            out.max_error_orientation()
        );
    }
}
