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
//!
//! **Evaluation.** The pass runs in axis-aligned body frames `F'_k = F_k P_k` (constant `P_k`
//! with the joint axis as third column, turned about it so that each link after the first is
//! `Rx(β_i) Rz(θ_i)`): a body frame is its parent's with two column pairs turned (by `β_i`,
//! then by `θ_i + q_i`), the joint axis is its third column, and the inertias, centres of
//! mass and joint origins are stored in those frames at construction. Cost per joint: its
//! sine and cosine (all joints in one vectorised pass, `spatial::sincos`) and a few dozen
//! four-lane vector operations (`spatial::lanes`); no allocation.

#[cfg(target_arch = "x86_64")]
use super::lanes::Avx2;
use super::lanes::{Lanes, Portable, V4};
use super::model::{MAX_JOINTS, SpatialRobot};
use super::sincos::sin_cos_block;
use crate::error::Error;
use crate::model::MAX_BODIES;
use crate::numeric::sqrt_det_psd;
use nalgebra::{
    Isometry3, Matrix3, Matrix6, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3,
};

/// `[v]ₓ`, the cross-product matrix (`[v]ₓ w = v × w`).
pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `dispatch_avx2!(fast, portable)`: `fast` (an `unsafe fn` with `#[target_feature(enable =
/// "avx2")]`) when the CPU has AVX2, else `portable`. The hot evaluations are written once as
/// `#[inline(always)]` bodies and compiled twice: the AVX2 copy has three-operand (VEX)
/// instructions and wider vectors, about a quarter fewer instructions per call. It computes
/// the same numbers: Rust never contracts `a * b + c` into a fused multiply-add nor
/// reorders floating-point operations, whatever the target features.
macro_rules! dispatch_avx2 {
    ($fast:expr, $portable:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 was detected at run time.
                return unsafe { $fast };
            }
        }
        $portable
    }};
}

/// Determinant of a 6×6 matrix (rows) by Gaussian elimination with partial pivoting, on
/// four-lane vectors: each row as two of them (entries 0–3 and 4–5), so that subtracting a
/// multiple of the pivot row is a few vector operations (the entries left of the pivot
/// column are updated too, but never read again).
#[inline(always)]
fn det6_lanes<B: Lanes>(b: B, src: &[[f64; 6]; 6]) -> f64 {
    let mut a: [[B::V; 2]; 6] = std::array::from_fn(|r| {
        let x = &src[r];
        [b.load(&[x[0], x[1], x[2], x[3]]), b.load(&[x[4], x[5], 0.0, 0.0])]
    });
    let mut det = 1.0;
    let ok = eliminate6_lanes::<B, 0>(b, &mut a, &mut det)
        && eliminate6_lanes::<B, 1>(b, &mut a, &mut det)
        && eliminate6_lanes::<B, 2>(b, &mut a, &mut det)
        && eliminate6_lanes::<B, 3>(b, &mut a, &mut det)
        && eliminate6_lanes::<B, 4>(b, &mut a, &mut det)
        && eliminate6_lanes::<B, 5>(b, &mut a, &mut det);
    if ok { det } else { 0.0 }
}

/// Column `COL` of [`det6_lanes`]: partial pivoting, then the rows below lose their `COL`
/// entries. Returns false for a zero pivot column.
#[inline(always)]
fn eliminate6_lanes<B: Lanes, const COL: usize>(
    b: B,
    a: &mut [[B::V; 2]; 6],
    det: &mut f64,
) -> bool {
    let (half, lane) = (COL / 4, COL % 4);
    let entry = |row: &[B::V; 2]| b.get(row[half], lane);
    let (mut p, mut best) = (COL, entry(&a[COL]).abs());
    for r in COL + 1..6 {
        let v = entry(&a[r]).abs();
        if v > best {
            (p, best) = (r, v);
        }
    }
    if best == 0.0 {
        return false;
    }
    if p != COL {
        a.swap(p, COL);
        *det = -*det;
    }
    let prow = a[COL];
    let pivot = entry(&prow);
    *det *= pivot;
    let inv = 1.0 / pivot;
    for row in a.iter_mut().skip(COL + 1) {
        let f = b.splat(entry(row) * inv);
        if COL < 4 {
            row[0] = b.sub(row[0], b.mul(f, prow[0]));
        }
        row[1] = b.sub(row[1], b.mul(f, prow[1]));
    }
    true
}

#[cfg(all(test, feature = "urdf"))]
fn v4(v: &Vector3<f64>) -> V4 {
    [v.x, v.y, v.z, 0.0]
}
#[inline(always)]
fn v3(a: V4) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Everything of one configuration `q`, in base axes, in the caller's workspace. The
/// vectors are stored as [`V4`] (read them with the accessors of the same names).
#[derive(Clone)]
pub(crate) struct Core {
    pub(crate) n: usize,
    /// Columns of `R̃_k P_k` and `p̃_k`: the axis-aligned body frames (see
    /// [`SpatialRobot`]'s `align`) in the base frame; [`Core::body_rot`] gives `R̃_k`.
    pub(crate) frame: [[V4; 3]; MAX_BODIES],
    pub(crate) pos: [V4; MAX_BODIES],
    /// `s̃_k`: body centres of mass in the base frame.
    pub(crate) s: [V4; MAX_BODIES],
    /// `ẑ_i`, `õ_i`: joint axes and origins in the base frame.
    pub(crate) z: [V4; MAX_JOINTS],
    pub(crate) o: [V4; MAX_JOINTS],
    /// `ρ̃`: system centre of mass in the base frame.
    pub(crate) rho: Vector3<f64>,
    /// End-effector position in the base frame (the rotation: [`Core::ee_rot`]).
    pub(crate) ee_pos: Vector3<f64>,
    /// `H̃_ω`.
    pub(crate) hw: Matrix3<f64>,
    /// Columns of `H̃_q`, `B̃_ω`, and of `J̃_g` (`jw` rows ω, `jv` rows v); `J̃_T` and
    /// `B̃_p` from [`Core::jt`] and [`Core::bp`].
    pub(crate) hq: [V4; MAX_JOINTS],
    /// `w_i = G_i − M_i d_i` of a revolute joint, `J̃_T,i = ẑ_i × w_i`.
    pub(crate) lever: [V4; MAX_JOINTS],
    pub(crate) bw: [V4; MAX_JOINTS],
    pub(crate) jw: [V4; MAX_JOINTS],
    pub(crate) jv: [V4; MAX_JOINTS],
}

/// `R I Rᵀ` (columns) of the frame `f` (columns) and the symmetric `I` (upper triangle
/// `[xx, xy, xz, yy, yz, zz]`): `A = R I`, then column `q` of `A Rᵀ` is `Σ_j A_j R_qj`. A
/// diagonal `I` (`diagonal`, the off-diagonal entries exactly 0) takes `A_j = I_jj R_j`.
#[inline(always)]
fn rotated_inertia<B: Lanes>(b: B, f: &[B::V; 3], ik: &[f64; 6], diagonal: bool) -> [B::V; 3] {
    let a: [B::V; 3] = if diagonal {
        [b.scale(f[0], ik[0]), b.scale(f[1], ik[3]), b.scale(f[2], ik[5])]
    } else {
        let [xx, xy, xz, yy, yz, zz] = *ik;
        [b.mat_vec3(f, &[xx, xy, xz]), b.mat_vec3(f, &[xy, yy, yz]), b.mat_vec3(f, &[xz, yz, zz])]
    };
    // Column q of A Rᵀ: Σ_j A_j R_qj, R_qj lane q of column j.
    let col = |q: [B::V; 3]| b.add(b.add(b.mul(a[0], q[0]), b.mul(a[1], q[1])), b.mul(a[2], q[2]));
    [
        col([b.lane::<0>(f[0]), b.lane::<0>(f[1]), b.lane::<0>(f[2])]),
        col([b.lane::<1>(f[0]), b.lane::<1>(f[1]), b.lane::<1>(f[2])]),
        col([b.lane::<2>(f[0]), b.lane::<2>(f[1]), b.lane::<2>(f[2])]),
    ]
}

impl SpatialRobot {
    /// Fills `c` with the base-axes quantities of `q` (the caller checked `q`). Written into a
    /// caller's `Core` rather than returned: the struct is a few kB and moving it costs as much
    /// as a good part of the arithmetic.
    ///
    /// One forward pass (axis-aligned frames `F'_{i+1} = F'_i T_i Rz(q_i)`, joint axes and
    /// origins, body centres of mass), one backward pass (the suffix sums `C_i`, `G_i` with
    /// the precomputed `M_i`; `H̃_q`, `J̃_T`), and one pass over the joints for `B̃_ω` and
    /// `J̃_g` with the adjugate of the symmetric `H̃_ω`. No allocation; the joints' sines and
    /// cosines in one vectorised pass.
    ///
    /// On x86-64 with AVX2 (detected at run time) the same code runs on AVX2 lanes, else on
    /// plain arrays, with the same numbers bit for bit; see `dispatch_avx2!` and
    /// `spatial::lanes`.
    pub(crate) fn fill(&self, q: &[f64], c: &mut Core) -> Result<(), Error> {
        dispatch_avx2!(self.fill_avx2(q, c), self.fill_with(Portable, q, c))
    }

    /// [`SpatialRobot::fill_with`] compiled with AVX2 enabled, on AVX2 lanes.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_avx2(&self, q: &[f64], c: &mut Core) -> Result<(), Error> {
        // SAFETY: the caller promises AVX2.
        self.fill_with(unsafe { Avx2::new() }, q, c)
    }

    #[inline(always)]
    fn fill_with<B: Lanes>(&self, b: B, q: &[f64], c: &mut Core) -> Result<(), Error> {
        let n = self.n;
        let q = &q[..n];
        c.n = n;
        let [e0, e1, e2] = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];
        c.frame[0] = [e0, e1, e2];
        c.pos[0] = [0.0; 4];
        let mut r = [b.load(&e0), b.load(&e1), b.load(&e2)];
        let mut p = b.splat(0.0);
        let s0 = b.mat_vec3(&r, &self.com_aligned[0].into());
        c.s[0] = b.store(s0);
        let mut first = b.scale(s0, self.mass[0]);
        // sin q_i, cos q_i of all joints in one vectorised pass (prismatic ones unused).
        let (mut sin_q, mut cos_q) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
        sin_cos_block(q, &mut sin_q, &mut cos_q);
        for i in 0..n {
            let o = b.add(p, b.mat_vec3(&r, &self.link_pos[i].into()));
            // M = F'_i T_i: the constant T_0 for the first joint (F'_0 = E), else
            // F'_i Rx(β_i) (two columns turn by β_i) before the turn by θ_i (+ q_i).
            let [cb, sb, ct, st] = self.twist[i];
            let m = if i == 0 {
                let t = &self.link_rot[0];
                [0, 1, 2].map(|col| b.load(&[t[(0, col)], t[(1, col)], t[(2, col)], 0.0]))
            } else {
                let m1 = b.add(b.scale(r[1], cb), b.scale(r[2], sb));
                let m2 = b.sub(b.scale(r[2], cb), b.scale(r[1], sb));
                [r[0], m1, m2]
            };
            let z = m[2];
            let (cs, sn, p_next) = if self.prismatic[i] {
                let (cs, sn) = if i == 0 { (1.0, 0.0) } else { (ct, st) };
                (cs, sn, b.add(o, b.scale(z, q[i])))
            } else if i == 0 {
                (cos_q[0], sin_q[0], o)
            } else {
                // cos, sin of θ_i + q_i by the angle sum (exact for θ_i = 0).
                let (sq, cq) = (sin_q[i], cos_q[i]);
                (ct * cq - st * sq, st * cq + ct * sq, o)
            };
            // F'_{i+1} = M Rz: the first two columns turn, the third (the axis) stays.
            let f0 = b.add(b.scale(m[0], cs), b.scale(m[1], sn));
            let f1 = b.sub(b.scale(m[1], cs), b.scale(m[0], sn));
            r = [f0, f1, z];
            p = p_next;
            let s_next = b.add(p_next, b.mat_vec3(&r, &self.com_aligned[i + 1].into()));
            first = b.add(first, b.scale(s_next, self.mass[i + 1]));
            c.o[i] = b.store(o);
            c.z[i] = b.store(z);
            c.frame[i + 1] = r.map(|col| b.store(col));
            c.pos[i + 1] = b.store(p_next);
            c.s[i + 1] = b.store(s_next);
        }
        let rho = b.div(first, b.splat(self.total_mass));
        let ee = b.add(p, b.mat_vec3(&r, &self.ee_pos_aligned.into()));

        // Suffix sums over the bodies outboard of each joint (joint i moves bodies i+1..n):
        // `comp` the columns of C_i, `g_sum` = G_i.
        let zero = b.sub(rho, rho);
        let mut comp = [zero; 3];
        let mut g_sum = zero;
        for k in (0..=n).rev() {
            let f = c.frame[k].map(|col| b.load(&col));
            let ri = rotated_inertia(b, &f, &self.inertia_aligned[k], self.inertia_diagonal[k]);
            let g = b.sub(b.load(&c.s[k]), rho);
            // −m [g]ₓ² = m (|g|² E − g gᵀ): off the diagonal −w g_q (w = m g), on it the
            // sum of the two other squares.
            let wv = b.scale(g, self.mass[k]);
            let wg = b.mul(wv, g);
            let diag = b.add(b.yzx(wg), b.zxy(wg));
            let point = |u: B::V| b.neg(b.mul(wv, u));
            let u0 = b.with_lane::<0>(point(b.lane::<0>(g)), diag);
            let u1 = b.with_lane::<1>(point(b.lane::<1>(g)), diag);
            let u2 = b.with_lane::<2>(point(b.lane::<2>(g)), diag);
            comp[0] = b.add(b.add(comp[0], ri[0]), u0);
            comp[1] = b.add(b.add(comp[1], ri[1]), u1);
            comp[2] = b.add(b.add(comp[2], ri[2]), u2);
            g_sum = b.add(g_sum, wv);
            if k == 0 {
                break;
            }
            let i = k - 1;
            let z = b.load(&c.z[i]);
            if self.prismatic[i] {
                c.hq[i] = b.store(b.cross(g_sum, z));
                c.lever[i] = [0.0; 4];
            } else {
                let d = b.sub(b.load(&c.o[i]), rho);
                c.hq[i] = b.store(b.add(b.mat_vec(&comp, z), b.cross(g_sum, b.cross(d, z))));
                c.lever[i] = b.store(b.sub(g_sum, b.scale(d, self.suffix_mass[k])));
            }
        }
        // H̃_ω from the upper triangle (the lower one can differ by rounding).
        let comp = comp.map(|col| b.store(col));
        let (a, bb, cc, d, e, f) =
            (comp[0][0], comp[1][0], comp[2][0], comp[1][1], comp[2][1], comp[2][2]);
        c.hw = Matrix3::new(a, bb, cc, bb, d, e, cc, e, f);
        // H̃_ω⁻¹ = adj(H̃_ω)/det, the adjugate symmetric like H̃_ω.
        let adj = [
            d * f - e * e,
            cc * e - bb * f,
            bb * e - cc * d,
            a * f - cc * cc,
            bb * cc - a * e,
            a * d - bb * bb,
        ];
        let det = a * adj[0] + bb * adj[1] + cc * adj[2];
        if det == 0.0 || !det.is_finite() {
            return Err(Error::Singular {
                reason: "the composite inertia of the system is not invertible".into(),
            });
        }
        let adj_cols = [
            b.load(&[adj[0], adj[1], adj[2], 0.0]),
            b.load(&[adj[1], adj[3], adj[4], 0.0]),
            b.load(&[adj[2], adj[4], adj[5], 0.0]),
        ];
        let neg_inv_det = -1.0 / det;
        let inv_m = 1.0 / self.total_mass;
        let re = b.sub(ee, rho);
        for i in 0..n {
            let bw = b.scale(b.mat_vec(&adj_cols, b.load(&c.hq[i])), neg_inv_det);
            c.bw[i] = b.store(bw);
            let z = b.load(&c.z[i]);
            // J̃_e,i − J̃_T,i/M in one product: ẑ × (x̃_e − õ_i − w_i/M) (prismatic:
            // ẑ (1 − M_{i+1}/M)).
            let (zi, je) = if self.prismatic[i] {
                (zero, b.scale(z, 1.0 - self.suffix_mass[i + 1] * inv_m))
            } else {
                let arm = b.sub(b.sub(ee, b.load(&c.o[i])), b.scale(b.load(&c.lever[i]), inv_m));
                (z, b.cross(z, arm))
            };
            c.jw[i] = b.store(b.add(zi, bw));
            c.jv[i] = b.store(b.sub(je, b.cross(re, bw)));
        }
        c.rho = v3(b.store(rho));
        c.ee_pos = v3(b.store(ee));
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
        let cols = &mut cols[..self.n];
        for (i, col) in cols.iter_mut().enumerate() {
            *col = c.column(i);
        }
        // κ from the columns just written rather than a second copy out of the core.
        Ok(det_of_columns(cols).abs())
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
            w += c.bw(i) * qd[i];
            v += c.bp(self, i) * qd[i];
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
        let ee_pose = to_world(&c.ee_rot(self), &c.ee_pos);
        let body_poses: Vec<_> =
            (0..=n).map(|k| to_world(&c.body_rot(self, k), &c.pos(k))).collect();
        let body_coms: Vec<_> = (0..=n).map(|k| p0 + r0 * c.s(k)).collect();
        let com = body_coms.iter().zip(&self.mass).map(|(r, m)| r * *m).sum::<Vector3<f64>>()
            / self.total_mass;
        let col6 = |a: &Vector3<f64>, b: &Vector3<f64>| {
            let (a, b) = (r0 * a, r0 * b);
            [a.x, a.y, a.z, b.x, b.y, b.z]
        };
        let mat = |cols: &dyn Fn(usize) -> [f64; 6]| Matrix6xX::from_fn(n, |r, i| cols(i)[r]);
        let base_velocity_map = mat(&|i| col6(&c.bw(i), &c.bp(self, i)));
        let jacobian = mat(&|i| col6(&c.jw(i), &c.jv(i)));
        let jacobian_base = c.jacobian_base();
        let momentum_joints = mat(&|i| col6(&c.jt(self, i), &c.hq(i)));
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
        let v = [0.0; 4];
        let m = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        Core {
            n: 0,
            frame: [[v; 3]; MAX_BODIES],
            pos: [v; MAX_BODIES],
            s: [v; MAX_BODIES],
            z: [v; MAX_JOINTS],
            o: [v; MAX_JOINTS],
            rho: Vector3::new(0.0, 0.0, 0.0),
            ee_pos: Vector3::new(0.0, 0.0, 0.0),
            hw: m,
            hq: [v; MAX_JOINTS],
            lever: [v; MAX_JOINTS],
            bw: [v; MAX_JOINTS],
            jw: [v; MAX_JOINTS],
            jv: [v; MAX_JOINTS],
        }
    };

    /// `R̃_k P_k`, the axis-aligned frame of body `k` in the base frame.
    pub(crate) fn frame(&self, k: usize) -> Matrix3<f64> {
        let f = &self.frame[k];
        Matrix3::from_columns(&[v3(f[0]), v3(f[1]), v3(f[2])])
    }
    /// `p̃_k`.
    pub(crate) fn pos(&self, k: usize) -> Vector3<f64> {
        v3(self.pos[k])
    }
    /// `s̃_k`.
    pub(crate) fn s(&self, k: usize) -> Vector3<f64> {
        v3(self.s[k])
    }
    /// `ẑ_i`.
    pub(crate) fn z(&self, i: usize) -> Vector3<f64> {
        v3(self.z[i])
    }
    /// `õ_i`.
    pub(crate) fn o(&self, i: usize) -> Vector3<f64> {
        v3(self.o[i])
    }
    /// Column `i` of `H̃_q`.
    pub(crate) fn hq(&self, i: usize) -> Vector3<f64> {
        v3(self.hq[i])
    }
    /// Column `i` of `B̃_ω`.
    pub(crate) fn bw(&self, i: usize) -> Vector3<f64> {
        v3(self.bw[i])
    }
    /// Rows ω and v of column `i` of `J̃_g`.
    pub(crate) fn jw(&self, i: usize) -> Vector3<f64> {
        v3(self.jw[i])
    }
    pub(crate) fn jv(&self, i: usize) -> Vector3<f64> {
        v3(self.jv[i])
    }

    /// `R̃_k`, body frame `k`'s rotation in the base frame (`F'_k P_kᵀ`).
    pub(crate) fn body_rot(&self, robot: &SpatialRobot, k: usize) -> Matrix3<f64> {
        self.frame(k) * robot.align[k].transpose()
    }

    /// The end-effector rotation in the base frame.
    pub(crate) fn ee_rot(&self, robot: &SpatialRobot) -> Matrix3<f64> {
        self.frame(self.n) * robot.ee_rot_aligned
    }

    /// Column `i` of `J̃_T = Σ_k m_k J_k`: `ẑ_i × w_i`, prismatic `M_{i+1} ẑ_i`.
    pub(crate) fn jt(&self, robot: &SpatialRobot, i: usize) -> Vector3<f64> {
        if robot.prismatic[i] {
            self.z(i) * robot.suffix_mass[i + 1]
        } else {
            self.z(i).cross(&v3(self.lever[i]))
        }
    }

    /// Column `i` of `B̃_p = [ρ̃]ₓ B̃_ω − J̃_T/M`.
    pub(crate) fn bp(&self, robot: &SpatialRobot, i: usize) -> Vector3<f64> {
        self.rho.cross(&self.bw(i)) - self.jt(robot, i) * (1.0 / robot.total_mass)
    }

    pub(crate) fn base_pose(&self, orientation: &UnitQuaternion<f64>) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(-(orientation * self.rho)), *orientation)
    }

    pub(crate) fn jacobian_base(&self) -> Matrix6xX<f64> {
        Matrix6xX::from_fn(self.n, |r, i| if r < 3 { self.jw[i][r] } else { self.jv[i][r - 3] })
    }

    /// Column `i` of `J̃_g`, `[ω; v]` per unit `q̇_i`.
    #[inline(always)]
    pub(crate) fn column(&self, i: usize) -> [f64; 6] {
        let (w, v) = (&self.jw[i], &self.jv[i]);
        [w[0], w[1], w[2], v[0], v[1], v[2]]
    }

    /// κ of `J̃_g` (the world-axes rotation does not change it): `|`[`Core::det`]`|`.
    pub(crate) fn kappa(&self) -> f64 {
        self.det().abs()
    }

    /// The signed `det J̃_g` for 6 joints (its sign is the sheet of the configuration: exact
    /// tracking never changes it), κ otherwise; see [`det_of_columns`].
    pub(crate) fn det(&self) -> f64 {
        let n = self.n;
        let cols: [[f64; 6]; MAX_JOINTS] =
            std::array::from_fn(|i| if i < n { self.column(i) } else { [0.0; 6] });
        det_of_columns(&cols[..n])
    }
}

/// The 6×n matrix with columns `cols`: its signed `det` by partial-pivot elimination for
/// n = 6 (κ is its magnitude), else κ, the square root of the Gram determinant by Cholesky
/// (AVX2 copy as for `fill`).
fn det_of_columns(cols: &[[f64; 6]]) -> f64 {
    dispatch_avx2!(det_of_columns_avx2(cols), det_of_columns_with(Portable, cols))
}

/// [`det_of_columns_with`] compiled with AVX2 enabled, on AVX2 lanes.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn det_of_columns_avx2(cols: &[[f64; 6]]) -> f64 {
    // SAFETY: the caller promises AVX2.
    det_of_columns_with(unsafe { Avx2::new() }, cols)
}

#[inline(always)]
fn det_of_columns_with<B: Lanes>(b: B, cols: &[[f64; 6]]) -> f64 {
    let n = cols.len();
    if let Ok(square) = <&[[f64; 6]; 6]>::try_from(cols) {
        // det J = det Jᵀ: eliminate the columns as rows.
        return det6_lanes(b, square);
    }
    let mut gram = [[0.0; 6]; 6];
    let m = n.min(6);
    for a in 0..m {
        for b in 0..=a {
            let g = if n > 6 {
                // J Jᵀ (6×6): rows of J.
                cols.iter().map(|c| c[a] * c[b]).sum()
            } else {
                // Jᵀ J (n×n): columns of J.
                (0..6).map(|r| cols[a][r] * cols[b][r]).sum()
            };
            gram[a][b] = g;
            gram[b][a] = g;
        }
    }
    sqrt_det_psd(&gram, m)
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

// The tests build their robots from URDF text.
#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::JointKind;

    #[test]
    fn det6_and_rotated_inertia_match_nalgebra() {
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
            let (d, want) = (det6_lanes(Portable, &a), m.determinant());
            assert!((d - want).abs() < 1e-13 * (1.0 + want.abs()), "{d} vs {want}");
            let r = nalgebra::Rotation3::from_scaled_axis(Vector3::new(u(), u(), u())).into_inner();
            let cols: [V4; 3] = std::array::from_fn(|j| v4(&r.column(j).into_owned()));
            let as_matrix = |c: [V4; 3]| Matrix3::from_columns(&[v3(c[0]), v3(c[1]), v3(c[2])]);
            let s = Matrix3::new(u(), u(), u(), 0.0, u(), u(), 0.0, 0.0, u());
            let i = s + s.transpose();
            let upper = [i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]];
            let got = as_matrix(rotated_inertia(Portable, &cols, &upper, false));
            assert!((got - r * i * r.transpose()).norm() < 1e-14);
            let d = Vector3::new(u(), u(), u()).abs();
            let got =
                as_matrix(rotated_inertia(Portable, &cols, &[d.x, 0.0, 0.0, d.y, 0.0, d.z], true));
            let want = r * Matrix3::from_diagonal(&d) * r.transpose();
            assert!((got - want).norm() < 1e-14, "{got} vs {want}");
        }
        // A singular matrix (two equal rows) has determinant 0 up to rounding.
        let mut a: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| u()));
        a[4] = a[1];
        assert!(det6_lanes(Portable, &a).abs() < 1e-14);
    }

    /// `−m [g]ₓ² = m (|g|² E − g gᵀ)`: the parallel-axis term of a point mass at `g`.
    fn point_inertia(m: f64, g: &Vector3<f64>) -> Matrix3<f64> {
        let (x, y, z) = (g.x, g.y, g.z);
        let (xx, yy, zz) = (x * x, y * y, z * z);
        Matrix3::new(yy + zz, -x * y, -x * z, -x * y, xx + zz, -y * z, -x * z, -y * z, xx + yy) * m
    }

    /// Rotation by `angle` about the unit `axis` (Rodrigues): `R = cos θ E + sin θ [a]ₓ +
    /// (1 − cos θ) a aᵀ`.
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

    /// The outputs of the evaluation before the aligned frames (kept as the reference).
    struct Previous {
        rot: Vec<Matrix3<f64>>,
        pos: Vec<Vector3<f64>>,
        rho: Vector3<f64>,
        ee_rot: Matrix3<f64>,
        ee_pos: Vector3<f64>,
        hw: Matrix3<f64>,
        hq: Vec<Vector3<f64>>,
        jt: Vec<Vector3<f64>>,
        bw: Vec<Vector3<f64>>,
        bp: Vec<Vector3<f64>>,
        jw: Vec<Vector3<f64>>,
        jv: Vec<Vector3<f64>>,
        kappa: f64,
    }

    /// The previous evaluation, from the robot's public joints and bodies: Rodrigues
    /// rotations in the URDF body frames, full 3×3 composite sums, `try_inverse`, and κ by
    /// nalgebra's LU determinant (of the Gram matrix for n ≠ 6).
    fn previous(robot: &SpatialRobot, q: &[f64]) -> Previous {
        let n = robot.dof();
        let (joints, bodies) = (robot.joints(), robot.bodies());
        let mass: Vec<f64> = bodies.iter().map(|b| b.mass.mass).collect();
        let total: f64 = mass.iter().sum();
        let inertia: Vec<Matrix3<f64>> =
            bodies.iter().map(|b| (b.mass.inertia + b.mass.inertia.transpose()) * 0.5).collect();
        let mut rot = vec![Matrix3::identity()];
        let mut pos = vec![Vector3::zeros()];
        let (mut z, mut o) = (vec![], vec![]);
        for (i, j) in joints.iter().enumerate() {
            let (rp, pp) = (rot[i], pos[i]);
            let jr = j.origin.rotation.to_rotation_matrix().into_inner();
            let rj = rp * jr;
            o.push(pp + rp * j.origin.translation.vector);
            z.push(rp * (jr * j.axis.into_inner()));
            if j.kind == JointKind::Prismatic {
                rot.push(rj);
                pos.push(o[i] + z[i] * q[i]);
            } else {
                rot.push(rj * axis_rotation(&j.axis, q[i]));
                pos.push(o[i]);
            }
        }
        let s: Vec<Vector3<f64>> = (0..=n).map(|k| pos[k] + rot[k] * bodies[k].mass.com).collect();
        let rho = (0..=n).map(|k| s[k] * mass[k]).sum::<Vector3<f64>>() / total;
        let ee = robot.ee_offset();
        let ee_rot = rot[n] * ee.rotation.to_rotation_matrix().into_inner();
        let ee_pos = pos[n] + rot[n] * ee.translation.vector;
        let (mut hq, mut jt) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
        let mut comp = Matrix3::zeros();
        let mut g_sum = Vector3::zeros();
        let mut m_sum = 0.0;
        for k in (0..=n).rev() {
            let g = s[k] - rho;
            comp += rot[k] * inertia[k] * rot[k].transpose() + point_inertia(mass[k], &g);
            g_sum += g * mass[k];
            m_sum += mass[k];
            if k == 0 {
                break;
            }
            let i = k - 1;
            if joints[i].kind == JointKind::Prismatic {
                hq[i] = g_sum.cross(&z[i]);
                jt[i] = z[i] * m_sum;
            } else {
                let d = o[i] - rho;
                hq[i] = comp * z[i] + g_sum.cross(&d.cross(&z[i]));
                jt[i] = z[i].cross(&(g_sum - d * m_sum));
            }
        }
        let hw_inv = comp.try_inverse().unwrap();
        let re = ee_pos - rho;
        let (mut bw, mut bp, mut jw, mut jv) = (vec![], vec![], vec![], vec![]);
        for i in 0..n {
            bw.push(-(hw_inv * hq[i]));
            bp.push(rho.cross(&bw[i]) - jt[i] / total);
            let (zi, je) = if joints[i].kind == JointKind::Prismatic {
                (Vector3::zeros(), z[i])
            } else {
                (z[i], z[i].cross(&(ee_pos - o[i])))
            };
            jw.push(zi + bw[i]);
            jv.push(je - jt[i] / total - re.cross(&bw[i]));
        }
        let j = Matrix6xX::from_fn(n, |r, i| if r < 3 { jw[i][r] } else { jv[i][r - 3] });
        let kappa = if n == 6 {
            nalgebra::Matrix6::from_fn(|r, c| j[(r, c)]).determinant().abs()
        } else if n > 6 {
            (&j * j.transpose()).determinant().max(0.0).sqrt()
        } else {
            (j.transpose() * &j).determinant().max(0.0).sqrt()
        };
        Previous { rot, pos, rho, ee_rot, ee_pos, hw: comp, hq, jt, bw, bp, jw, jv, kappa }
    }

    /// The AVX2 copy of the evaluation computes bit for bit what the portable one does.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn avx2_copy_is_bitwise_the_portable_one() {
        use crate::spatial::tests::{Rng, UR5_SATELLITE, random_urdf};
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut robots =
            vec![crate::spatial::robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap()];
        for (seed, n) in [(21u64, 3usize), (22, 6), (23, 7), (24, 9)] {
            let mut rng = Rng::new(seed);
            let text = random_urdf(&mut rng, n, seed % 2 == 0);
            robots.push(crate::spatial::robot_from_urdf(&text, Some("tool")).unwrap());
        }
        let mut rng = Rng::new(78);
        let (mut a, mut b) = (Core::ZERO, Core::ZERO);
        for robot in &robots {
            for _ in 0..20 {
                let q: Vec<f64> = (0..robot.dof()).map(|_| rng.range(-3.0, 3.0)).collect();
                robot.fill_with(Portable, &q, &mut a).unwrap();
                // SAFETY: AVX2 was detected above.
                unsafe { robot.fill_avx2(&q, &mut b).unwrap() };
                let bits = |c: &Core| {
                    let mut v: Vec<u64> = vec![];
                    for i in 0..c.n {
                        v.extend(c.column(i).iter().chain(c.hq[i].iter()).map(|x| x.to_bits()));
                    }
                    v.extend(c.hw.iter().chain(c.rho.iter()).map(|x| x.to_bits()));
                    v
                };
                assert_eq!(bits(&a), bits(&b));
                let cols: Vec<[f64; 6]> = (0..a.n).map(|i| a.column(i)).collect();
                // SAFETY: as above.
                let fast = unsafe { det_of_columns_avx2(&cols) };
                assert_eq!(fast.to_bits(), det_of_columns_with(Portable, &cols).to_bits());
            }
        }
    }

    #[test]
    fn aligned_evaluation_equals_the_previous_one_on_random_chains() {
        use crate::spatial::tests::{Rng, UR5_SATELLITE, random_urdf};
        let mut robots =
            vec![crate::spatial::robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap()];
        for (seed, n) in [
            (11u64, 1usize),
            (12, 2),
            (13, 3),
            (14, 5),
            (15, 6),
            (16, 6),
            (17, 7),
            (18, 9),
            (19, 12),
        ] {
            let mut rng = Rng::new(seed);
            let text = random_urdf(&mut rng, n, seed % 2 == 0);
            robots.push(crate::spatial::robot_from_urdf(&text, Some("tool")).unwrap());
        }
        let mut rng = Rng::new(77);
        let mut ws = Workspace::new();
        for robot in &robots {
            let n = robot.dof();
            for _ in 0..20 {
                let q: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
                let want = previous(robot, &q);
                robot.checked_fill(&q, &mut ws.core).unwrap();
                let c = &ws.core;
                // Scales: lengths by the largest body position, J̃_g columns by their norms.
                let len = want.pos.iter().map(|p| p.norm()).fold(1.0, f64::max);
                let close = |a: &Vector3<f64>, b: &Vector3<f64>, scale: f64, what: &str| {
                    assert!((a - b).norm() <= 1e-12 * scale, "{what}: {a} vs {b} (scale {scale})");
                };
                for k in 0..=n {
                    let r = c.body_rot(robot, k);
                    assert!((r - want.rot[k]).norm() < 1e-13, "body {k} rotation");
                    close(&c.pos(k), &want.pos[k], len, "body position");
                }
                close(&c.rho, &want.rho, len, "rho");
                close(&c.ee_pos, &want.ee_pos, len, "ee position");
                assert!((c.ee_rot(robot) - want.ee_rot).norm() < 1e-13, "ee rotation");
                assert!((c.hw - want.hw).norm() <= 1e-12 * want.hw.norm(), "H_w");
                let mut col_norms = 1.0;
                for i in 0..n {
                    let hq_scale = want.hq[i].norm() + want.hw.norm();
                    close(&c.hq(i), &want.hq[i], hq_scale, "H_q");
                    close(&c.jt(robot, i), &want.jt[i], robot.total_mass() * len, "J_T");
                    // |B̃_ω| ≤ |H̃_ω⁻¹| |H̃_q|.
                    let bw_scale = want.hw.try_inverse().unwrap().norm() * hq_scale;
                    close(&c.bw(i), &want.bw[i], bw_scale, "B_w");
                    let bp_scale = len * bw_scale + want.jt[i].norm() / robot.total_mass();
                    close(&c.bp(robot, i), &want.bp[i], bp_scale, "B_p");
                    let norm = (want.jw[i].norm_squared() + want.jv[i].norm_squared()).sqrt();
                    close(&c.jw(i), &want.jw[i], norm, "J_g rows ω");
                    close(&c.jv(i), &want.jv[i], norm, "J_g rows v");
                    col_norms *= norm;
                }
                // κ relative to its Hadamard bound Π |column| (≥ κ for every n).
                let k = c.kappa();
                assert!((k - want.kappa).abs() <= 1e-12 * col_norms, "κ {k} vs {}", want.kappa);
            }
        }
    }
}
