//! Zero-momentum kinematics of a spatial free-floating chain.
//!
//! Notation (everything with a tilde is in **base axes** and depends on `q` only):
//! `R̃_k, p̃_k` body frame `k` in the base frame; `s̃_k = p̃_k + R̃_k c_k` its centre of mass;
//! `ẑ_i, õ_i` axis and origin of joint `i`; `ρ̃ = Σ m_k s̃_k / M` the system centre of mass.
//!
//! **Position.** With the base orientation `R0` and the system CoM at the inertial origin,
//! `Σ m_k r_k = 0` gives the base position `p0 = −R0 ρ̃` and `r_k = R0 g̃_k`, `g̃_k = s̃_k − ρ̃`.
//!
//! **Momentum.** With `J_{k,i} = ẑ_i × (s̃_k − õ_i)` (revolute, `ẑ_i` prismatic) for joints
//! inboard of body `k`, the world-axes momentum is
//!
//! `P = M ṗ0 + M [p0]ₓ ω0 + R0 J̃_T q̇`, `J̃_T = Σ_k m_k J_k`,
//! `L = R0 H̃_ω R0ᵀ ω0 + R0 H̃_q q̇`, `H̃_ω = Σ_k Ĩ_k − m_k [g̃_k]ₓ²`,
//! `H̃_q,i = Σ_{k≥i} Ĩ_k ẑ_i + m_k g̃_k × J_{k,i}` (`Ĩ_k = R̃_k I_k R̃_kᵀ`; `L` about the
//! origin = system CoM; the `ṗ0` term of `L` vanishes because `Σ m_k r_k = 0`).
//!
//! **Base-velocity map.** `L = 0` gives `ω̃0 = B̃_ω q̇`, `B̃_ω = −H̃_ω⁻¹ H̃_q`; `P = 0` gives
//! `ṗ̃0 = B̃_p q̇`, `B̃_p = [ρ̃]ₓ B̃_ω − J̃_T/M`; in world axes `B = diag(R0, R0) [B̃_ω; B̃_p]`.
//!
//! **Generalized Jacobian.** `ω_e = ω0 + R0 Σ ẑ_i q̇_i`, `v_e = ṗ0 + ω0 × R0 x̃_e + R0 J̃_e q̇`
//! (`J̃_e,i = ẑ_i × (x̃_e − õ_i)`, prismatic `ẑ_i`), so
//! `J̃_g = [Z̃ + B̃_ω ; J̃_e − J̃_T/M − [x̃_e − ρ̃]ₓ B̃_ω]` (rows ω then v) and
//! `J_g = diag(R0, R0) J̃_g`. Units: rad/s and m/s per unit joint rate (rad/s or m/s).
//!
//! **κ** = `|det J_g|` (n = 6), `√det(J_g J_gᵀ)` (n > 6), `√det(J_gᵀ J_g)` (n < 6); the
//! rotation `diag(R0, R0)` leaves it unchanged, so κ depends on `q` only.
//!
//! The sums over outboard bodies are suffix sums (composite inertia `C_i = Σ_{k≥i} Ĩ_k −
//! m_k[g̃_k]ₓ²`, first moment `G_i = Σ_{k≥i} m_k g̃_k`, mass `M_i`), so one evaluation is O(n):
//! `H̃_q,i = C_i ẑ_i + G_i × (d_i × ẑ_i)`, `J̃_T,i = ẑ_i × (G_i − M_i d_i)`, `d_i = õ_i − ρ̃`.

use super::model::{MAX_JOINTS, SpatialRobot};
use crate::error::Error;
use crate::model::MAX_BODIES;
use nalgebra::{
    DMatrix, Isometry3, Matrix3, Matrix6, Matrix6xX, Rotation3, Translation3, UnitQuaternion,
    Vector3,
};

/// `[v]ₓ`, the cross-product matrix (`[v]ₓ w = v × w`).
pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `−m [g]ₓ² = m (|g|² E − g gᵀ)`: the parallel-axis term of a point mass at `g`.
#[inline(always)]
fn point_inertia(m: f64, g: &Vector3<f64>) -> Matrix3<f64> {
    let (x, y, z) = (g.x, g.y, g.z);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    Matrix3::new(yy + zz, -x * y, -x * z, -x * y, xx + zz, -y * z, -x * z, -y * z, xx + yy) * m
}

/// `R I Rᵀ` of a symmetric `I`: `A = R I`, then the six distinct entries of `A Rᵀ`.
#[inline(always)]
fn similarity(r: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    let a = r * i;
    let e =
        |p: usize, q: usize| a[(p, 0)] * r[(q, 0)] + a[(p, 1)] * r[(q, 1)] + a[(p, 2)] * r[(q, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// Determinant of a 6×6 matrix (rows) by Gaussian elimination with partial pivoting.
#[inline(always)]
fn det6(mut a: [[f64; 6]; 6]) -> f64 {
    let mut det = 1.0;
    for col in 0..6 {
        let mut p = col;
        for r in col + 1..6 {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
        }
        if a[p][col] == 0.0 {
            return 0.0;
        }
        if p != col {
            a.swap(p, col);
            det = -det;
        }
        let pivot = a[col][col];
        det *= pivot;
        let inv = 1.0 / pivot;
        for r in col + 1..6 {
            let f = a[r][col] * inv;
            for k in col + 1..6 {
                a[r][k] -= f * a[col][k];
            }
        }
    }
    det
}

/// Rotation by `angle` about the unit `axis` (Rodrigues): `R = cos θ E + sin θ [a]ₓ +
/// (1 − cos θ) a aᵀ`.
#[inline(always)]
fn axis_rotation(a: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    Matrix3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// Everything of one configuration `q`, in base axes, on the stack.
#[derive(Clone)]
pub(crate) struct Core {
    pub(crate) n: usize,
    /// `R̃_k`, `p̃_k`: body frames in the base frame.
    pub(crate) rot: [Matrix3<f64>; MAX_BODIES],
    pub(crate) pos: [Vector3<f64>; MAX_BODIES],
    /// `s̃_k`: body centres of mass in the base frame.
    pub(crate) s: [Vector3<f64>; MAX_BODIES],
    /// `ẑ_i`, `õ_i`: joint axes and origins in the base frame.
    pub(crate) z: [Vector3<f64>; MAX_JOINTS],
    pub(crate) o: [Vector3<f64>; MAX_JOINTS],
    /// `ρ̃`: system centre of mass in the base frame.
    pub(crate) rho: Vector3<f64>,
    /// End-effector frame in the base frame.
    pub(crate) ee_rot: Matrix3<f64>,
    pub(crate) ee_pos: Vector3<f64>,
    /// `H̃_ω`.
    pub(crate) hw: Matrix3<f64>,
    /// Columns of `H̃_q`, `J̃_T`, `B̃_ω`, `B̃_p`, and of `J̃_g` (`jw` rows ω, `jv` rows v).
    pub(crate) hq: [Vector3<f64>; MAX_JOINTS],
    pub(crate) jt: [Vector3<f64>; MAX_JOINTS],
    pub(crate) bw: [Vector3<f64>; MAX_JOINTS],
    pub(crate) bp: [Vector3<f64>; MAX_JOINTS],
    pub(crate) jw: [Vector3<f64>; MAX_JOINTS],
    pub(crate) jv: [Vector3<f64>; MAX_JOINTS],
}

impl SpatialRobot {
    /// Fills `c` with the base-axes quantities of `q` (the caller checked `q`). Written into a
    /// caller's `Core` rather than returned: the struct is a few kB and moving it costs as much
    /// as a good part of the arithmetic.
    pub(crate) fn fill(&self, q: &[f64], c: &mut Core) -> Result<(), Error> {
        let n = self.n;
        c.n = n;
        c.rot[0] = Matrix3::identity();
        c.pos[0] = Vector3::zeros();
        for i in 0..n {
            let (rp, pp) = (c.rot[i], c.pos[i]);
            let rj = rp * self.joint_rot[i];
            c.o[i] = pp + rp * self.joint_pos[i];
            c.z[i] = rp * self.joint_axis_parent[i];
            if self.prismatic[i] {
                c.rot[i + 1] = rj;
                c.pos[i + 1] = c.o[i] + c.z[i] * q[i];
            } else {
                c.rot[i + 1] = rj * axis_rotation(&self.joint_axis[i], q[i]);
                c.pos[i + 1] = c.o[i];
            }
        }
        let mut first = Vector3::zeros();
        for k in 0..=n {
            c.s[k] = c.pos[k] + c.rot[k] * self.com[k];
            first += c.s[k] * self.mass[k];
        }
        let rho = first / self.total_mass;
        c.rho = rho;
        c.ee_rot = c.rot[n] * self.ee_rot;
        c.ee_pos = c.pos[n] + c.rot[n] * self.ee_pos;

        // Suffix sums over the bodies outboard of each joint (joint i moves bodies i+1..n).
        let mut comp = Matrix3::zeros();
        let mut g_sum = Vector3::zeros();
        let mut m_sum = 0.0;
        for k in (0..=n).rev() {
            let g = c.s[k] - rho;
            comp += similarity(&c.rot[k], &self.inertia[k]) + point_inertia(self.mass[k], &g);
            g_sum += g * self.mass[k];
            m_sum += self.mass[k];
            if k == 0 {
                break;
            }
            let i = k - 1;
            let z = c.z[i];
            if self.prismatic[i] {
                c.hq[i] = g_sum.cross(&z);
                c.jt[i] = z * m_sum;
            } else {
                let d = c.o[i] - rho;
                c.hq[i] = comp * z + g_sum.cross(&d.cross(&z));
                c.jt[i] = z.cross(&(g_sum - d * m_sum));
            }
        }
        c.hw = comp;
        let hw_inv = comp.try_inverse().ok_or_else(|| Error::Singular {
            reason: "the composite inertia of the system is not invertible".into(),
        })?;
        let inv_m = 1.0 / self.total_mass;
        let re = c.ee_pos - rho;
        for i in 0..n {
            let bw = -(hw_inv * c.hq[i]);
            c.bw[i] = bw;
            c.bp[i] = rho.cross(&bw) - c.jt[i] * inv_m;
            let z = c.z[i];
            let (zi, je) = if self.prismatic[i] {
                (Vector3::zeros(), z)
            } else {
                (z, z.cross(&(c.ee_pos - c.o[i])))
            };
            c.jw[i] = zi + bw;
            c.jv[i] = je - c.jt[i] * inv_m - re.cross(&bw);
        }
        Ok(())
    }

    /// [`SpatialRobot::fill`] after checking `q`.
    pub(crate) fn checked_fill(&self, q: &[f64], c: &mut Core) -> Result<(), Error> {
        self.check_joints(q)?;
        self.fill(q, c)
    }

    /// Generalized Jacobian in base axes `J̃_g` (6×n, rows ω then v), a function of `q` only.
    pub fn jacobian_base(&self, q: &[f64]) -> Result<Matrix6xX<f64>, Error> {
        let mut c = Core::ZERO;
        self.checked_fill(q, &mut c)?;
        Ok(c.jacobian_base())
    }

    /// Singularity measure κ of `J_g` (see the module docs); depends on `q` only.
    pub fn kappa(&self, q: &[f64]) -> Result<f64, Error> {
        let mut c = Core::ZERO;
        self.checked_fill(q, &mut c)?;
        Ok(c.kappa())
    }

    /// `J̃_g` and κ without allocation into `cols` (column `i` = `[ω; v]` per unit `q̇_i`),
    /// using the caller's workspace (hot loops keep one: setting up its few kB costs as much as
    /// a good part of the arithmetic). `cols` must hold at least `n` entries. Returns κ.
    pub fn jacobian_base_kappa_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        cols: &mut [[f64; 6]],
    ) -> Result<f64, Error> {
        if cols.len() < self.n {
            return Err(Error::InvalidArgument {
                what: format!("need room for {} Jacobian columns, got {}", self.n, cols.len()),
            });
        }
        let c = &mut ws.core;
        self.checked_fill(q, c)?;
        for i in 0..self.n {
            cols[i] = [c.jw[i].x, c.jw[i].y, c.jw[i].z, c.jv[i].x, c.jv[i].y, c.jv[i].z];
        }
        Ok(c.kappa())
    }

    /// [`SpatialRobot::base_twist_base_axes`] in the caller's workspace.
    pub fn base_twist_base_axes_with(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
        self.check_joints(qd).map_err(|_| Error::InvalidArgument {
            what: format!("joint rates: need {} finite values, got {}", self.n, qd.len()),
        })?;
        let c = &mut ws.core;
        self.checked_fill(q, c)?;
        let (mut w, mut v) = (Vector3::zeros(), Vector3::zeros());
        for i in 0..self.n {
            w += c.bw[i] * qd[i];
            v += c.bp[i] * qd[i];
        }
        Ok((w, v))
    }

    /// The base twist in base axes of the joint rates `qd`: `(ω̃0, ṗ̃0) = (B̃_ω q̇, B̃_p q̇)`
    /// (rad/s, m/s). Rotate by the base orientation for world axes.
    pub fn base_twist_base_axes(
        &self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
        self.base_twist_base_axes_with(&mut Workspace::new(), q, qd)
    }

    /// Pose of the base frame in the inertial frame (`p0 = −R0 ρ̃(q)`) for the base
    /// orientation `orientation`.
    pub fn base_pose(
        &self,
        orientation: &UnitQuaternion<f64>,
        q: &[f64],
    ) -> Result<Isometry3<f64>, Error> {
        let mut c = Core::ZERO;
        self.checked_fill(q, &mut c)?;
        Ok(c.base_pose(orientation))
    }

    /// Full evaluation at base orientation `orientation` (unit quaternion, base to world) and
    /// joint coordinates `q` (rad, prismatic m).
    pub fn kinematics(
        &self,
        orientation: &UnitQuaternion<f64>,
        q: &[f64],
    ) -> Result<SpatialKinematics, Error> {
        if !orientation.coords.iter().all(|v| v.is_finite()) {
            return Err(Error::NotFinite { what: "the base orientation".into() });
        }
        let mut c = Core::ZERO;
        self.checked_fill(q, &mut c)?;
        let n = self.n;
        let r0 = orientation.to_rotation_matrix().into_inner();
        let base_pose = c.base_pose(orientation);
        let p0 = base_pose.translation.vector;
        let to_world = |rot: &Matrix3<f64>, pos: &Vector3<f64>| {
            let r = Rotation3::from_matrix_unchecked(r0 * rot);
            Isometry3::from_parts(
                Translation3::from(p0 + r0 * pos),
                UnitQuaternion::from_rotation_matrix(&r),
            )
        };
        let ee_pose = to_world(&c.ee_rot, &c.ee_pos);
        let body_poses: Vec<_> = (0..=n).map(|k| to_world(&c.rot[k], &c.pos[k])).collect();
        let body_coms: Vec<_> = (0..=n).map(|k| p0 + r0 * c.s[k]).collect();
        let com = body_coms.iter().zip(&self.mass).map(|(r, m)| r * *m).sum::<Vector3<f64>>()
            / self.total_mass;
        let col6 = |a: &Vector3<f64>, b: &Vector3<f64>| {
            let (a, b) = (r0 * a, r0 * b);
            [a.x, a.y, a.z, b.x, b.y, b.z]
        };
        let mat = |cols: &dyn Fn(usize) -> [f64; 6]| Matrix6xX::from_fn(n, |r, i| cols(i)[r]);
        let base_velocity_map = mat(&|i| col6(&c.bw[i], &c.bp[i]));
        let jacobian = mat(&|i| col6(&c.jw[i], &c.jv[i]));
        let jacobian_base = c.jacobian_base();
        let momentum_joints = mat(&|i| col6(&c.jt[i], &c.hq[i]));
        let mut momentum_base = Matrix6::zeros();
        let m = self.total_mass;
        momentum_base.fixed_view_mut::<3, 3>(0, 0).copy_from(&(skew(&p0) * m));
        momentum_base.fixed_view_mut::<3, 3>(0, 3).copy_from(&(Matrix3::identity() * m));
        momentum_base.fixed_view_mut::<3, 3>(3, 0).copy_from(&(r0 * c.hw * r0.transpose()));
        Ok(SpatialKinematics {
            base_pose,
            ee_pose,
            body_poses,
            body_coms,
            com,
            base_velocity_map,
            jacobian,
            kappa: c.kappa(),
            jacobian_base,
            momentum_base,
            momentum_joints,
        })
    }
}

impl Core {
    pub(crate) const ZERO: Core = {
        let v = Vector3::new(0.0, 0.0, 0.0);
        let m = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        Core {
            n: 0,
            rot: [m; MAX_BODIES],
            pos: [v; MAX_BODIES],
            s: [v; MAX_BODIES],
            z: [v; MAX_JOINTS],
            o: [v; MAX_JOINTS],
            rho: v,
            ee_rot: m,
            ee_pos: v,
            hw: m,
            hq: [v; MAX_JOINTS],
            jt: [v; MAX_JOINTS],
            bw: [v; MAX_JOINTS],
            bp: [v; MAX_JOINTS],
            jw: [v; MAX_JOINTS],
            jv: [v; MAX_JOINTS],
        }
    };

    pub(crate) fn base_pose(&self, orientation: &UnitQuaternion<f64>) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(-(orientation * self.rho)), *orientation)
    }

    pub(crate) fn jacobian_base(&self) -> Matrix6xX<f64> {
        Matrix6xX::from_fn(self.n, |r, i| if r < 3 { self.jw[i][r] } else { self.jv[i][r - 3] })
    }

    /// κ of `J̃_g` (the world-axes rotation does not change it).
    pub(crate) fn kappa(&self) -> f64 {
        let n = self.n;
        if n == 6 {
            let mut a = [[0.0; 6]; 6];
            for i in 0..6 {
                for r in 0..3 {
                    a[r][i] = self.jw[i][r];
                    a[r + 3][i] = self.jv[i][r];
                }
            }
            return det6(a).abs();
        }
        let j = self.jacobian_base();
        let gram: DMatrix<f64> = if n > 6 {
            DMatrix::from_fn(6, 6, |a, b| j.row(a).dot(&j.row(b)))
        } else {
            DMatrix::from_fn(n, n, |a, b| j.column(a).dot(&j.column(b)))
        };
        // A Gram matrix is positive semi-definite; rounding can make a singular one's
        // determinant slightly negative, which is κ = 0.
        gram.determinant().max(0.0).sqrt()
    }
}

/// Scratch space of one evaluation (a few kB), for loops that evaluate many configurations.
#[derive(Clone)]
pub struct Workspace {
    pub(crate) core: Core,
}

impl Workspace {
    /// Zeroed scratch space; reuse one per thread across evaluations.
    pub fn new() -> Workspace {
        Workspace { core: Core::ZERO }
    }
}

impl Default for Workspace {
    fn default() -> Workspace {
        Workspace::new()
    }
}

/// All quantities of one configuration, in world axes unless named `_base`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialKinematics {
    /// Base frame in the inertial frame (origin at the system CoM).
    pub base_pose: Isometry3<f64>,
    /// End-effector frame in the inertial frame.
    pub ee_pose: Isometry3<f64>,
    /// Frames of the bodies `B0..Bn`.
    pub body_poses: Vec<Isometry3<f64>>,
    /// Centres of mass of the bodies, m.
    pub body_coms: Vec<Vector3<f64>>,
    /// System centre of mass `Σ m_k r_k / M` (zero up to rounding), m.
    pub com: Vector3<f64>,
    /// `B` (6×n): `[ω0; ṗ0] = B q̇` with `ṗ0` the velocity of the base frame's origin.
    pub base_velocity_map: Matrix6xX<f64>,
    /// `J_g` (6×n): `[ω_e; v_e] = J_g q̇`.
    pub jacobian: Matrix6xX<f64>,
    /// `J̃_g = diag(R0ᵀ, R0ᵀ) J_g`, a function of `q` only.
    pub jacobian_base: Matrix6xX<f64>,
    /// Singularity measure κ.
    pub kappa: f64,
    /// Momentum matrices: `[P; L] = momentum_base [ω0; ṗ0] + momentum_joints q̇`
    /// (kg m/s and kg m²/s, `L` about the inertial origin).
    pub momentum_base: Matrix6<f64>,
    /// The 6×n joint part of the momentum map (see `momentum_base`).
    pub momentum_joints: Matrix6xX<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn det6_and_similarity_match_nalgebra() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut u = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..50 {
            let a: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| u()));
            let m = nalgebra::Matrix6::from_fn(|r, c| a[r][c]);
            let (d, want) = (det6(a), m.determinant());
            assert!((d - want).abs() < 1e-13 * (1.0 + want.abs()), "{d} vs {want}");
            let r = nalgebra::Rotation3::from_scaled_axis(Vector3::new(u(), u(), u())).into_inner();
            let s = Matrix3::new(u(), u(), u(), 0.0, u(), u(), 0.0, 0.0, u());
            let i = s + s.transpose();
            assert!((similarity(&r, &i) - r * i * r.transpose()).norm() < 1e-14);
        }
        // A singular matrix (two equal rows) has determinant 0 up to rounding.
        let mut a: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| u()));
        a[4] = a[1];
        assert!(det6(a).abs() < 1e-14);
    }
}
