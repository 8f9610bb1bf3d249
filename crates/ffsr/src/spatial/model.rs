//! The spatial robot model: a free-flying base `B0` and a serial chain of rigid bodies
//! `B1..Bn`, each behind one revolute or prismatic joint.
//!
//! Frames: body `k` has a frame `F_k` (for the base: the URDF root link's frame). Joint `i`
//! sits at the constant transform `origin_i` from `F_{i−1}`; at `q_i = 0` the body frame `F_i`
//! equals the joint frame, and the joint moves it by `Rot(a_i, q_i)` (revolute, about the unit
//! axis `a_i` of the joint frame) or `Trans(a_i q_i)` (prismatic). Each body carries its mass,
//! its centre of mass `c_k` in `F_k` and its inertia tensor about that centre of mass in `F_k`
//! axes. The end-effector frame is a constant transform from the frame of the last body.
//!
//! Units: metres, kilograms, kg m², radians (prismatic coordinates in metres).

use crate::error::Error;
use crate::model::{MAX_BODIES, MAX_LINKS};
use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

/// Largest number of joints of a spatial chain (kinematics works on stack arrays).
pub const MAX_JOINTS: usize = MAX_LINKS;

/// Mass properties of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body-frame axes, kg m².
    pub inertia: Matrix3<f64>,
}

impl MassProperties {
    /// No mass (the neutral element of [`MassProperties::combine`]).
    pub fn zero() -> MassProperties {
        MassProperties { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() }
    }

    /// These properties expressed in a frame `F'` where this body's frame sits at `pose`
    /// (`x_F' = pose · x_F`): `c' = t + R c`, `I' = R I Rᵀ` (still about the centre of mass).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> MassProperties {
        let r = pose.rotation.to_rotation_matrix().into_inner();
        MassProperties {
            mass: self.mass,
            com: pose.translation.vector + r * self.com,
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// Two bodies in the same frame welded into one: `m = m1 + m2`,
    /// `c = (m1 c1 + m2 c2)/m`, `I = Σ_k I_k + m_k (|d_k|² E − d_k d_kᵀ)` with `d_k = c_k − c`
    /// (parallel-axis theorem). A massless result keeps a zero centre of mass.
    pub fn combine(&self, other: &MassProperties) -> MassProperties {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return MassProperties {
                mass,
                com: Vector3::zeros(),
                inertia: self.inertia + other.inertia,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |p: &MassProperties| {
            let d = p.com - com;
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
        };
        MassProperties { mass, com, inertia: shift(self) + shift(other) }
    }
}

/// Kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, coordinate in rad (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis, coordinate in m.
    Prismatic,
}

/// One moving joint `i` between body `i−1` and body `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (for messages and output).
    pub name: String,
    /// Revolute (coordinate in rad) or prismatic (coordinate in m).
    pub kind: JointKind,
    /// Joint frame in the frame of body `i−1` (at `q_i = 0` it is the frame of body `i`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
}

/// One rigid body of the chain (index 0 is the base).
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the URDF link whose frame is the body frame.
    pub name: String,
    /// Mass, centre of mass and inertia, in the body frame.
    pub mass: MassProperties,
}

/// A validated spatial free-floating robot with its constant derived quantities.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialRobot {
    name: Option<String>,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    ee_name: String,
    ee_offset: Isometry3<f64>,
    // Derived constants, stack arrays indexed by body / joint (hot path).
    pub(crate) n: usize,
    pub(crate) total_mass: f64,
    pub(crate) mass: [f64; MAX_BODIES],
    /// `M_k = Σ_{j≥k} m_j`, the mass outboard of joint `k − 1` (body `k` and beyond).
    pub(crate) suffix_mass: [f64; MAX_BODIES],
    /// Inertia tensors in the body frames (symmetrised).
    pub(crate) inertia: [Matrix3<f64>; MAX_BODIES],
    pub(crate) prismatic: [bool; MAX_JOINTS],
    // The kinematics works in *axis-aligned* body frames `F'_k = F_k P_k`, where the constant
    // rotation `P_k` (exact for coordinate axes, see `axis_frame`) takes `e_z` to the axis of
    // joint `k − 1` (`P_0 = E`). Then `Rot(a, q) P_k = P_k Rz(q)`, so a body frame is its
    // parent's times one constant matrix times `Rz(q)`, whose product costs two column
    // rotations, and the joint axis is the frame's third column.
    /// `P_k`.
    pub(crate) align: [Matrix3<f64>; MAX_BODIES],
    /// `T_i = P_iᵀ O_i P_{i+1}` (`O_i` the rotation of `origin_i`): `F'_{i+1} = F'_i T_i Rz(q_i)`.
    /// The free turn of each `P_k` about its axis is chosen so that every `T_i` but the first
    /// is `Rx(β_i) Rz(θ_i)` (the Denavit–Hartenberg form: a twist, then a turn about the
    /// joint axis).
    pub(crate) link_rot: [Matrix3<f64>; MAX_JOINTS],
    /// `[cos β_i, sin β_i, cos θ_i, sin θ_i]` of `T_i = Rx(β_i) Rz(θ_i)` (`i ≥ 1`).
    pub(crate) twist: [[f64; 4]; MAX_JOINTS],
    /// `P_iᵀ t_i` (`t_i` the translation of `origin_i`): the joint origin in `F'_i`.
    pub(crate) link_pos: [Vector3<f64>; MAX_JOINTS],
    /// `P_kᵀ c_k`: centre of mass in `F'_k`.
    pub(crate) com_aligned: [Vector3<f64>; MAX_BODIES],
    /// `P_kᵀ I_k P_k` in `F'_k`, upper triangle `[xx, xy, xz, yy, yz, zz]`.
    pub(crate) inertia_aligned: [[f64; 6]; MAX_BODIES],
    /// Whether `inertia_aligned[k]` is diagonal (off-diagonal entries exactly 0, as for the
    /// usual URDF principal-axes inertias with coordinate-axis joints): its rotation then
    /// needs half the multiplications.
    pub(crate) inertia_diagonal: [bool; MAX_BODIES],
    /// End-effector frame in `F'_n`: rotation `P_nᵀ R_ee`, position `P_nᵀ t_ee`.
    pub(crate) ee_rot_aligned: Matrix3<f64>,
    pub(crate) ee_pos_aligned: Vector3<f64>,
}

fn invalid(field: String, message: String) -> Error {
    Error::InvalidParameter { field, message }
}

fn all_finite<'a>(values: impl IntoIterator<Item = &'a f64>) -> bool {
    values.into_iter().all(|v| v.is_finite())
}

fn check_isometry(field: String, iso: &Isometry3<f64>) -> Result<(), Error> {
    let q = iso.rotation.coords;
    if !all_finite(iso.translation.vector.iter()) || !all_finite(q.iter()) {
        return Err(invalid(field, "must have finite numbers".into()));
    }
    Ok(())
}

/// A rotation `P = [u v a]` whose third column is the unit axis `a`: `u` is the coordinate
/// axis least aligned with `a`, made orthogonal to it (Gram–Schmidt), `v = a × u`. For an
/// axis along ±x, ±y or ±z every entry is 0 or ±1, so aligning adds no rounding.
pub(crate) fn axis_frame(a: &Unit<Vector3<f64>>) -> Matrix3<f64> {
    let a = a.into_inner();
    let m = a.abs();
    let e = if m.x <= m.y && m.x <= m.z {
        Vector3::x()
    } else if m.y <= m.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let u = (e - a * a.dot(&e)).normalize();
    let v = a.cross(&u);
    Matrix3::from_columns(&[u, v, a])
}

/// Smallest eigenvalue of a symmetric 3×3 matrix.
fn min_eigenvalue(m: &Matrix3<f64>) -> f64 {
    m.symmetric_eigenvalues().min()
}

impl SpatialRobot {
    /// Validates the chain and precomputes the constants.
    ///
    /// Rules: 1 to [`MAX_JOINTS`] joints and one more body than joints; every body's mass
    /// finite and > 0; inertia tensors finite, symmetric and positive semi-definite, the base's
    /// positive definite (so the composite inertia of the system is invertible at every
    /// configuration); transforms finite. Field names in errors are the body/joint names.
    pub fn new(
        name: Option<String>,
        bodies: Vec<Body>,
        joints: Vec<Joint>,
        ee_name: String,
        ee_offset: Isometry3<f64>,
    ) -> Result<SpatialRobot, Error> {
        let n = joints.len();
        if n == 0 {
            return Err(invalid("joints".into(), "the chain has no moving joint".into()));
        }
        if n > MAX_JOINTS {
            return Err(invalid(
                "joints".into(),
                format!("the chain has {n} moving joints; at most {MAX_JOINTS} are supported"),
            ));
        }
        if bodies.len() != n + 1 {
            return Err(invalid(
                "bodies".into(),
                format!("need {} bodies for {n} joints, got {}", n + 1, bodies.len()),
            ));
        }
        for (k, b) in bodies.iter().enumerate() {
            let field = format!("link '{}'", b.name);
            let m = &b.mass;
            if !m.mass.is_finite() || !all_finite(m.com.iter()) || !all_finite(m.inertia.iter()) {
                return Err(invalid(
                    field,
                    "has a non-finite mass, centre of mass or inertia".into(),
                ));
            }
            if m.mass <= 0.0 {
                return Err(invalid(
                    field,
                    format!(
                        "has mass {} (with the links welded to it by fixed joints): every moving \
                         body needs an <inertial> with mass > 0",
                        m.mass
                    ),
                ));
            }
            let asym = (m.inertia - m.inertia.transpose()).abs().max();
            let scale = m.inertia.abs().max().max(f64::MIN_POSITIVE);
            if asym > 1e-12 * scale {
                return Err(invalid(field, "has a non-symmetric inertia tensor".into()));
            }
            let lmin = min_eigenvalue(&m.inertia);
            if k == 0 && lmin <= 0.0 {
                return Err(invalid(
                    field,
                    format!(
                        "is the free-flying base: its inertia tensor must be positive definite \
                         (smallest principal moment {lmin})"
                    ),
                ));
            }
            if lmin < -1e-12 * scale {
                return Err(invalid(
                    field,
                    format!(
                        "has an inertia tensor that is not positive semi-definite (principal moment {lmin})"
                    ),
                ));
            }
        }
        for j in &joints {
            check_isometry(format!("joint '{}' origin", j.name), &j.origin)?;
            if !all_finite(j.axis.iter()) {
                return Err(invalid(format!("joint '{}' axis", j.name), "must be finite".into()));
            }
        }
        check_isometry("end-effector frame".into(), &ee_offset)?;

        let mut mass = [0.0; MAX_BODIES];
        let mut inertia = [Matrix3::zeros(); MAX_BODIES];
        for (k, b) in bodies.iter().enumerate() {
            mass[k] = b.mass.mass;
            // Symmetrise exactly: the momentum matrices inherit the symmetry.
            inertia[k] = (b.mass.inertia + b.mass.inertia.transpose()) * 0.5;
        }
        let total_mass = mass[..=n].iter().sum();
        // Summed from the tip inwards, the order in which the composite sums accumulate.
        let mut suffix_mass = [0.0; MAX_BODIES];
        let mut m_sum = 0.0;
        for k in (0..=n).rev() {
            m_sum += mass[k];
            suffix_mass[k] = m_sum;
        }
        let mut align = [Matrix3::identity(); MAX_BODIES];
        let mut prismatic = [false; MAX_JOINTS];
        for (i, j) in joints.iter().enumerate() {
            align[i + 1] = axis_frame(&j.axis);
            prismatic[i] = j.kind == JointKind::Prismatic;
        }
        let origin_rot: Vec<Matrix3<f64>> =
            joints.iter().map(|j| j.origin.rotation.to_rotation_matrix().into_inner()).collect();
        // Turn P_k (k = 1..n−1) about its axis by α_k of T_k = Rz(α_k) Rx(β_k) Rz(γ_k): the
        // turn that brings the next axis, T_k e_z = (x, y, ·), into the y-z plane
        // (`(cos α, sin α) = (−y, x)/√(x² + y²)`; any α when the axes are parallel). Turning
        // P_k changes only T_{k−1} (on the right, where a Rz commutes with the joint's turn)
        // and T_k (on the left).
        for k in 1..n {
            let t = align[k].transpose() * origin_rot[k] * align[k + 1];
            let (x, y) = (t[(0, 2)], t[(1, 2)]);
            let r = x.hypot(y);
            if r > 0.0 {
                let (ca, sa) = (-y / r, x / r);
                let turn = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
                align[k] *= turn;
            }
        }
        let mut link_rot = [Matrix3::identity(); MAX_JOINTS];
        let mut twist = [[1.0, 0.0, 1.0, 0.0]; MAX_JOINTS];
        let mut link_pos = [Vector3::zeros(); MAX_JOINTS];
        for (i, j) in joints.iter().enumerate() {
            let t = align[i].transpose() * origin_rot[i] * align[i + 1];
            link_rot[i] = t;
            link_pos[i] = align[i].transpose() * j.origin.translation.vector;
            // Rx(β) Rz(θ) = [[cθ, −sθ, 0], [cβ sθ, cβ cθ, −sβ], [sβ sθ, sβ cθ, cβ]].
            let (cb, sb) = (t[(2, 2)], -t[(1, 2)]);
            let (ct, st) = (t[(0, 0)], -t[(0, 1)]);
            let (nb, nt) = (cb.hypot(sb), ct.hypot(st));
            twist[i] = [cb / nb, sb / nb, ct / nt, st / nt];
        }
        let mut com_aligned = [Vector3::zeros(); MAX_BODIES];
        let mut inertia_aligned = [[0.0; 6]; MAX_BODIES];
        for k in 0..=n {
            let p = &align[k];
            com_aligned[k] = p.transpose() * bodies[k].mass.com;
            let t = p.transpose() * inertia[k] * p;
            let t = (t + t.transpose()) * 0.5;
            inertia_aligned[k] = [t[(0, 0)], t[(0, 1)], t[(0, 2)], t[(1, 1)], t[(1, 2)], t[(2, 2)]];
        }
        let inertia_diagonal =
            std::array::from_fn(|k| [1, 2, 4].iter().all(|&j| inertia_aligned[k][j] == 0.0));
        let ee_rot = ee_offset.rotation.to_rotation_matrix().into_inner();
        Ok(SpatialRobot {
            name,
            n,
            total_mass,
            mass,
            suffix_mass,
            inertia,
            prismatic,
            ee_rot_aligned: align[n].transpose() * ee_rot,
            ee_pos_aligned: align[n].transpose() * ee_offset.translation.vector,
            align,
            link_rot,
            twist,
            link_pos,
            com_aligned,
            inertia_aligned,
            inertia_diagonal,
            bodies,
            joints,
            ee_name,
            ee_offset,
        })
    }

    /// Optional human-readable name.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
    /// Number of moving joints `n`.
    pub fn dof(&self) -> usize {
        self.n
    }
    /// The bodies, base first.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// The moving joints, from the base outwards.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Total mass `M`, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
    /// Name of the end-effector frame (a URDF link).
    pub fn ee_name(&self) -> &str {
        &self.ee_name
    }
    /// End-effector frame in the frame of the last body.
    pub fn ee_offset(&self) -> &Isometry3<f64> {
        &self.ee_offset
    }

    /// Errors unless `q` has `n` finite entries.
    pub fn check_joints(&self, q: &[f64]) -> Result<(), Error> {
        if q.len() != self.n {
            return Err(Error::DimensionMismatch {
                expected: self.n,
                got: q.len(),
                what: "joint coordinates".into(),
            });
        }
        if !all_finite(q) {
            return Err(Error::NotFinite { what: "every joint coordinate".into() });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn point(m: f64, x: f64, y: f64, z: f64) -> MassProperties {
        MassProperties { mass: m, com: Vector3::new(x, y, z), inertia: Matrix3::zeros() }
    }

    #[test]
    fn combine_matches_point_mass_sum() {
        // Independent route: the inertia of point masses about their common CoM,
        // Σ m (|r|² E − r rᵀ) with r measured from the CoM, summed directly.
        let pts =
            [point(2.0, 1.0, 0.0, 0.5), point(3.0, -0.5, 2.0, 0.0), point(1.5, 0.3, -1.0, 2.0)];
        let total = pts.iter().fold(MassProperties::zero(), |a, p| a.combine(p));
        let m: f64 = pts.iter().map(|p| p.mass).sum();
        let c: Vector3<f64> = pts.iter().map(|p| p.com * p.mass).sum::<Vector3<f64>>() / m;
        let mut i = Matrix3::zeros();
        for p in &pts {
            let r = p.com - c;
            i += (Matrix3::identity() * r.dot(&r) - r * r.transpose()) * p.mass;
        }
        assert!((total.mass - m).abs() < 1e-15);
        assert!((total.com - c).norm() < 1e-14);
        assert!((total.inertia - i).norm() < 1e-13, "{} vs {}", total.inertia, i);
    }

    #[test]
    fn transformed_rotates_the_tensor() {
        // A thin rod along x (I = diag(0, 1, 1)) turned 90° about z lies along y.
        let rod = MassProperties {
            mass: 1.0,
            com: Vector3::new(1.0, 0.0, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, 1.0, 1.0)),
        };
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 2.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let t = rod.transformed(&pose);
        assert!((t.com - Vector3::new(0.0, 1.0, 2.0)).norm() < 1e-15);
        let want = Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0));
        assert!((t.inertia - want).norm() < 1e-15);
    }

    #[test]
    #[cfg(feature = "urdf")]
    fn aligned_frames_carry_the_axes_and_the_links_are_twist_then_turn() {
        use crate::spatial::tests::{Rng, random_urdf};
        for seed in 0..8u64 {
            let mut rng = Rng::new(seed + 40);
            let text = random_urdf(&mut rng, 7, seed % 2 == 1);
            let r = crate::spatial::robot_from_urdf(&text, Some("tool")).unwrap();
            for (i, j) in r.joints().iter().enumerate() {
                let p = r.align[i + 1];
                assert!((p.transpose() * p - Matrix3::identity()).norm() < 1e-15);
                assert!((p.determinant() - 1.0).abs() < 1e-15);
                assert!((p.column(2) - j.axis.into_inner()).norm() < 1e-15);
                // T_i = P_iᵀ O_i P_{i+1} as built, and Rx(β) Rz(θ) from the stored twist.
                let o = j.origin.rotation.to_rotation_matrix().into_inner();
                let t = r.align[i].transpose() * o * p;
                assert!((t - r.link_rot[i]).norm() < 1e-15);
                if i > 0 {
                    let [cb, sb, ct, st] = r.twist[i];
                    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cb, -sb, 0.0, sb, cb);
                    let rz = Matrix3::new(ct, -st, 0.0, st, ct, 0.0, 0.0, 0.0, 1.0);
                    assert!((rx * rz - t).norm() < 1e-14, "joint {i}: {t} vs {}", rx * rz);
                }
            }
        }
        // Coordinate axes give frames of 0 and ±1 only.
        for a in [Vector3::x(), -Vector3::y(), Vector3::z(), -Vector3::z()] {
            let p = axis_frame(&Unit::new_normalize(a));
            assert!(p.iter().all(|v| *v == 0.0 || v.abs() == 1.0), "{p}");
        }
    }
}
