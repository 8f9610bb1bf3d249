//! Kinematics with zero linear and angular momentum (paper Sec. 2).
//!
//! With the system centre of mass at the origin, the CoM of body `k` is
//! `r_k = Σ_j g_kj u_j`, `u_j = (cos φ_j, sin φ_j)`, with constants `g_kj` from [`Robot`].
//! Differentiating, `ṙ_k = Σ_j g_kj φ̇_j u_j^⊥` (`u^⊥ = (−sin φ, cos φ)`), so the angular
//! momentum about the origin (Eq. 9) is
//!
//! `L_z = Σ_j H_j φ̇_j`, `H_j = I_j + Σ_i w_ij cos(φ_i − φ_j)`, `w_ij = Σ_k m_k g_ki g_kj`.
//!
//! Substituting `φ̇_j = φ̇_0 + θ̇_1 + … + θ̇_j` gives Eq. 10, `L_z = I_ω φ̇_0 + I_θ·θ̇`, with
//! `I_ω = Σ_{j≥0} H_j` and `I_θi = Σ_{j≥i} H_j` (kg m²). Only angle *differences* appear, so
//! `I_ω` and `I_θ` depend on `θ` alone.

use crate::error::Error;
use crate::model::{MAX_BODIES, Robot};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX};

/// Configuration of the robot: base attitude `φ0` and joint angles `θ1..θn`, rad.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Base attitude `φ0`, rad.
    pub base_attitude: f64,
    /// Joint angles `θ1..θn`, rad.
    pub joints: Vec<f64>,
}

impl State {
    /// The state with base attitude `φ0` and joint angles `θ1..θn`, rad (not checked here;
    /// the robot's functions check the count and finiteness).
    pub fn new(base_attitude: f64, joints: Vec<f64>) -> State {
        State { base_attitude, joints }
    }
}

/// End-effector pose `X_e = (φ_e, x_e, y_e)` in the inertial frame (origin at the system CoM).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// End-effector attitude `φ_e = φ0 + Σ θ`, rad.
    pub attitude: f64,
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
}

impl Pose {
    /// The pose with attitude `φ_e` (rad) and position `(x, y)` (m, inertial frame).
    pub fn new(attitude: f64, x: f64, y: f64) -> Pose {
        Pose { attitude, x, y }
    }
    /// The pose as the vector `(φ_e, x, y)`, the row order of `J_g`.
    pub fn to_vector(self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.attitude, self.x, self.y)
    }
}

/// The angular-momentum row of Eq. 10: `L_z = base · φ̇0 + joints · θ̇`, kg m².
#[derive(Debug, Clone, PartialEq)]
pub struct MomentumRow {
    /// `I_ω`, always > 0.
    pub base: f64,
    /// `I_θ1..I_θn`.
    pub joints: Vec<f64>,
}

/// Sines and cosines of the absolute body angles `φ_0..φ_n` of one configuration.
#[derive(Clone, Copy)]
pub(crate) struct Frame {
    pub(crate) n: usize,
    pub(crate) c: [f64; MAX_BODIES],
    pub(crate) s: [f64; MAX_BODIES],
}

/// `(sin x, cos x − 1)` of a small angle (`|x| ≤` [`Trig3::MAX_ROTATION`]) by Taylor series:
/// `sin x = x − x³/3! + x⁵/5! − x⁷/7!`, `cos x − 1 = −x²/2! + x⁴/4! − x⁶/6! + x⁸/8!`, Horner in
/// `x²` with multiplications only (the hot loop must not divide here). The first dropped terms,
/// `x⁹/9!` and `x¹⁰/10!`, are below 1e-19 `|x|` there.
#[inline(always)]
pub(crate) fn small_sin_cm1(x: f64) -> (f64, f64) {
    const S3: f64 = -1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    const S7: f64 = -1.0 / 5040.0;
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = -1.0 / 720.0;
    const C8: f64 = 1.0 / 40320.0;
    let x2 = x * x;
    let sin = x + x * x2 * (S3 + x2 * (S5 + x2 * S7));
    let cm1 = x2 * (-0.5 + x2 * (C4 + x2 * (C6 + x2 * C8)));
    (sin, cm1)
}

/// Sines and cosines of the absolute angles `φ0..φ3` of a three-link robot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trig3 {
    pub(crate) c: [f64; 4],
    pub(crate) s: [f64; 4],
}

impl Trig3 {
    /// Largest angle increment [`Trig3::rotated`] accepts, rad: there the Taylor series below
    /// are exact to far below rounding (first dropped terms `Δ⁹/9!`, `Δ¹⁰/10!` < 1e-19 Δ).
    pub(crate) const MAX_ROTATION: f64 = 1.0 / 32.0;

    /// `φ_e` and the frame at `y = (φ0, θ1, θ2, θ3)` (`φ_j = φ0 + θ1 + … + θj`, summed as in
    /// [`Robot::frame`]).
    #[inline(always)]
    pub(crate) fn at(y: &[f64; 4]) -> (f64, Trig3) {
        let p1 = y[0] + y[1];
        let p2 = p1 + y[2];
        let p3 = p2 + y[3];
        let mut c = [0.0; 4];
        let mut s = [0.0; 4];
        (s[0], c[0]) = y[0].sin_cos();
        (s[1], c[1]) = p1.sin_cos();
        (s[2], c[2]) = p2.sin_cos();
        (s[3], c[3]) = p3.sin_cos();
        (p3, Trig3 { c, s })
    }

    /// The frame at the state `y + d` (`d` increments of `(φ0, θ1, θ2, θ3)`) by the angle-sum
    /// formulas from this frame (at `y`): `sin(φ+Δ) = s + (s (cos Δ − 1) + c sin Δ)`,
    /// `cos(φ+Δ) = c + (c (cos Δ − 1) − s sin Δ)` with short Taylor series for the small
    /// `Δ_j = d_0 + … + d_j` — within a couple of ulps of `sin_cos` and without a libm call.
    /// `None` when some `|Δ_j|` exceeds [`Trig3::MAX_ROTATION`] (or is not finite).
    #[inline(always)]
    pub(crate) fn rotated(&self, d: &[f64; 4]) -> Option<Trig3> {
        let a1 = d[0] + d[1];
        let a2 = a1 + d[2];
        let a3 = a2 + d[3];
        let delta = [d[0], a1, a2, a3];
        if !delta.iter().all(|v| v.abs() <= Self::MAX_ROTATION) {
            return None;
        }
        let mut c = [0.0; 4];
        let mut s = [0.0; 4];
        for k in 0..4 {
            let x = delta[k];
            let (sin, cm1) = small_sin_cm1(x);
            let (c0, s0) = (self.c[k], self.s[k]);
            c[k] = c0 + (c0 * cm1 - s0 * sin);
            s[k] = s0 + (s0 * cm1 + c0 * sin);
        }
        Some(Trig3 { c, s })
    }
}

/// `J_g` and pose of a three-link robot at one state ([`Robot::kin3`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kin3 {
    /// `J_g`, row-major (rows `φ_e, x, y`; columns joints).
    pub(crate) j: [[f64; 3]; 3],
    /// `X_e` (virtual manipulator).
    pub(crate) pose: Pose,
    /// The frame it was computed from.
    pub(crate) trig: Trig3,
}

impl Kin3 {
    /// Eq. 16: `J_0i − 1 = −I_θi/I_ω`, so `φ̇0 = Σ_i (J_0i − 1) θ̇_i` (Eq. 10), rad/s.
    #[inline(always)]
    pub(crate) fn base_rate(&self, joint_rates: &[f64; 3]) -> f64 {
        let a = &self.j[0];
        (a[0] - 1.0) * joint_rates[0]
            + (a[1] - 1.0) * joint_rates[1]
            + (a[2] - 1.0) * joint_rates[2]
    }
}

impl Robot {
    /// Errors unless every joint of `state` is inside its range; the message names
    /// `{what}[j]` (e.g. `initial.joints_deg[2]`) and the robot field.
    pub fn check_joint_ranges(&self, state: &State, what: &str) -> Result<(), Error> {
        match self.joint_range_exit(&state.joints) {
            None => Ok(()),
            Some((i, q, r)) => Err(Error::InvalidParameter {
                field: format!("{what}[{}]", i + 1),
                message: format!(
                    "is {}°, outside link[{}].angle_range_deg = [{}, {}]°",
                    crate::error::show_number(q.to_degrees()),
                    i + 1,
                    crate::error::show_number(r.min.to_degrees()),
                    crate::error::show_number(r.max.to_degrees())
                ),
            }),
        }
    }

    pub(crate) fn frame(&self, base_attitude: f64, joints: &[f64]) -> Frame {
        let n = self.dof();
        assert_eq!(
            joints.len(),
            n,
            "state has {} joint angles, robot has {n} joints",
            joints.len()
        );
        let mut c = [0.0; MAX_BODIES];
        let mut s = [0.0; MAX_BODIES];
        let mut phi = base_attitude;
        // φ0 = 0 is the common case of the φ0-free quantities (Property 1): skip its sin_cos.
        (s[0], c[0]) = if phi == 0.0 { (0.0, 1.0) } else { phi.sin_cos() };
        for j in 0..n {
            phi += joints[j];
            (s[j + 1], c[j + 1]) = phi.sin_cos();
        }
        Frame { n, c, s }
    }

    /// Checks that a state fits this robot and holds finite numbers.
    pub fn check_state(&self, state: &State) -> Result<(), Error> {
        if state.joints.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                expected: self.dof(),
                got: state.joints.len(),
                what: "joint angles".into(),
            });
        }
        if !state.base_attitude.is_finite() {
            return Err(Error::NotFinite { what: "base attitude".into() });
        }
        if state.joints.iter().any(|v| !v.is_finite()) {
            return Err(Error::NotFinite { what: "joint angles".into() });
        }
        Ok(())
    }

    /// `H_j = I_j + Σ_i w_ij cos(φ_i − φ_j)`, the momentum coefficient of each absolute rate.
    fn absolute_momentum(&self, f: &Frame) -> [f64; MAX_BODIES] {
        let nb = f.n + 1;
        let mut h = [0.0; MAX_BODIES];
        for j in 0..nb {
            // cos(φ_i − φ_j) = c_i c_j + s_i s_j; w is symmetric, so row j is contiguous.
            let row = &self.w[j];
            let (mut wc, mut ws) = (0.0, 0.0);
            for i in 0..nb {
                wc += row[i] * f.c[i];
                ws += row[i] * f.s[i];
            }
            h[j] = self.inertias[j] + f.c[j] * wc + f.s[j] * ws;
        }
        h
    }

    /// Returns `(I_ω, [I_θ1..I_θn])` as stack arrays (`I_θ` at indices `1..=n`).
    pub(crate) fn momentum_terms(&self, f: &Frame) -> (f64, [f64; MAX_BODIES]) {
        let h = self.absolute_momentum(f);
        let mut tail = [0.0; MAX_BODIES];
        let mut acc = 0.0;
        for j in (0..=f.n).rev() {
            acc += h[j];
            tail[j] = acc;
        }
        (tail[0], tail)
    }

    /// The momentum row of Eq. 10, `(I_ω, I_θ)`, kg m².
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn momentum_row(&self, state: &State) -> MomentumRow {
        let f = self.frame(state.base_attitude, &state.joints);
        let (iw, it) = self.momentum_terms(&f);
        MomentumRow { base: iw, joints: it[1..=f.n].to_vec() }
    }

    /// Base angular rate forced by zero angular momentum: `φ̇0 = −(I_θ·θ̇)/I_ω`, rad/s.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn base_rate(&self, state: &State, joint_rates: &[f64]) -> f64 {
        let f = self.frame(state.base_attitude, &state.joints);
        let (iw, it) = self.momentum_terms(&f);
        -(1..=f.n).map(|i| it[i] * joint_rates[i - 1]).sum::<f64>() / iw
    }

    /// Angular momentum about the origin from the body sum of Eq. 9,
    /// `Σ_k I_k ω_k + m_k r_k × ṙ_k`, for the given base and joint rates, kg m²/s.
    ///
    /// Independent of the reduced row of Eq. 10; used to check it.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn angular_momentum(&self, state: &State, base_rate: f64, joint_rates: &[f64]) -> f64 {
        let f = self.frame(state.base_attitude, &state.joints);
        let nb = f.n + 1;
        let mut rates = [0.0; MAX_BODIES];
        rates[0] = base_rate;
        for j in 1..nb {
            rates[j] = rates[j - 1] + joint_rates[j - 1];
        }
        let mut total = 0.0;
        for k in 0..nb {
            let (mut rx, mut ry, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
            for j in 0..nb {
                let g = self.g[k][j];
                rx += g * f.c[j];
                ry += g * f.s[j];
                vx -= g * rates[j] * f.s[j];
                vy += g * rates[j] * f.c[j];
            }
            total += self.inertias[k] * rates[k] + self.masses[k] * (rx * vy - ry * vx);
        }
        total
    }

    /// Centres of mass of `B0..Bn` in the inertial frame, m.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn body_positions(&self, state: &State) -> Vec<[f64; 2]> {
        let f = self.frame(state.base_attitude, &state.joints);
        (0..=f.n)
            .map(|k| {
                let mut p = [0.0, 0.0];
                for j in 0..=f.n {
                    p[0] += self.g[k][j] * f.c[j];
                    p[1] += self.g[k][j] * f.s[j];
                }
                p
            })
            .collect()
    }

    /// Joint positions `J1..Jn` followed by the end-effector, m, by walking the chain from the
    /// base CoM `r0 = −Σ_k m_k (r_k − r0) / M` (direct kinematics, Eqs. 3 and 7).
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn joint_positions(&self, state: &State) -> Vec<[f64; 2]> {
        let f = self.frame(state.base_attitude, &state.joints);
        let links = self.links();
        let base = self.base();
        // Relative CoM positions along the chain, then shift by r0.
        let mut rel_sum = [0.0, 0.0];
        let mut joint = [base.joint_offset * f.c[0], base.joint_offset * f.s[0]];
        let mut joints_rel = Vec::with_capacity(f.n + 1);
        for (j, l) in links.iter().enumerate() {
            joints_rel.push(joint);
            let (c, s) = (f.c[j + 1], f.s[j + 1]);
            rel_sum[0] += l.mass * (joint[0] + l.com * l.length * c);
            rel_sum[1] += l.mass * (joint[1] + l.com * l.length * s);
            joint = [joint[0] + l.length * c, joint[1] + l.length * s];
        }
        joints_rel.push(joint);
        let r0 = [-rel_sum[0] / self.total_mass, -rel_sum[1] / self.total_mass];
        joints_rel.into_iter().map(|p| [p[0] + r0[0], p[1] + r0[1]]).collect()
    }

    /// End-effector pose by direct kinematics (Eqs. 5 and 7).
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn pose(&self, state: &State) -> Pose {
        let p = *self.joint_positions(state).last().expect("at least one link");
        Pose { attitude: state.base_attitude + state.joints.iter().sum::<f64>(), x: p[0], y: p[1] }
    }

    /// End-effector pose by the virtual manipulator (Eqs. 48 and 52):
    /// `r_e = r_g + b̂0 u_0 + Σ L̂_j u_j`, `r_g = 0`. Allocation-free.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn vm_pose(&self, state: &State) -> Pose {
        let f = self.frame(state.base_attitude, &state.joints);
        self.vm_pose_frame(state.base_attitude + state.joints.iter().sum::<f64>(), &f)
    }

    pub(crate) fn vm_pose_frame(&self, attitude: f64, f: &Frame) -> Pose {
        let (mut x, mut y) = (0.0, 0.0);
        for j in 0..=f.n {
            x += self.vm[j] * f.c[j];
            y += self.vm[j] * f.s[j];
        }
        Pose { attitude, x, y }
    }

    /// Fills `cols[i] = ∂X_e/∂θ_i` of the generalized Jacobian (Eqs. 15–19):
    /// attitude row `1 − I_θi/I_ω` (Eq. 16) and position rows `P_i − (I_θi/I_ω) P_0` with
    /// `P_i = Σ_{j≥i} b̂/L̂_j u_j^⊥` (the VM links outboard of joint `i`; `P_0 = r_e^⊥`).
    fn jacobian_columns(&self, f: &Frame, cols: &mut [[f64; 3]]) {
        let (iw, it) = self.momentum_terms(f);
        let mut px = [0.0; MAX_BODIES];
        let mut py = [0.0; MAX_BODIES];
        let (mut ax, mut ay) = (0.0, 0.0);
        for j in (0..=f.n).rev() {
            ax -= self.vm[j] * f.s[j];
            ay += self.vm[j] * f.c[j];
            px[j] = ax;
            py[j] = ay;
        }
        for i in 1..=f.n {
            let r = it[i] / iw;
            cols[i - 1] = [1.0 - r, px[i] - r * px[0], py[i] - r * py[0]];
        }
    }

    /// The generalized Jacobian `J_g` (3×n; rows `φ_e, x, y`; columns joints), so that
    /// `Ẋ_e = J_g θ̇` (Eq. 15). Units rad/s and m/s per rad/s.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn jacobian(&self, state: &State) -> Matrix3xX<f64> {
        let f = self.frame(state.base_attitude, &state.joints);
        let mut cols = vec![[0.0; 3]; f.n];
        self.jacobian_columns(&f, &mut cols);
        Matrix3xX::from_fn(f.n, |r, c| cols[c][r])
    }

    /// `J̇_g = dJ_g/dt` (3×n) along the zero-momentum motion with joint rates `θ̇` (rad/s; the
    /// base turns at `φ̇0` of Eq. 10), exact. With `r_i = I_θi/I_ω` and the columns of
    /// [`Robot::jacobian`], `(1 − r_i, P_i − r_i P_0)`:
    ///
    /// `ṙ_i = (İ_θi − r_i İ_ω)/I_ω`, `İ_θi = Σ_{j≥i} Ḣ_j`, `İ_ω = Σ_j Ḣ_j`,
    /// `Ḣ_j = −Σ_l w_jl sin(φ_j − φ_l)(φ̇_j − φ̇_l)`, `Ṗ_i = −Σ_{j≥i} b̂/L̂_j φ̇_j u_j`,
    ///
    /// so column `i` of `J̇_g` is `(−ṙ_i, Ṗ_i − ṙ_i P_0 − r_i Ṗ_0)` (1/s per rad/s).
    /// Panics unless `joint_rates.len() == dof()`.
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn jacobian_rate(&self, state: &State, joint_rates: &[f64]) -> Matrix3xX<f64> {
        let f = self.frame(state.base_attitude, &state.joints);
        let n = f.n;
        assert_eq!(joint_rates.len(), n, "{} joint rates for {n} joints", joint_rates.len());
        let (iw, it) = self.momentum_terms(&f);
        // Absolute rates φ̇_j, φ̇0 from zero angular momentum.
        let mut w = [0.0; MAX_BODIES];
        w[0] = -(1..=n).map(|i| it[i] * joint_rates[i - 1]).sum::<f64>() / iw;
        for j in 1..=n {
            w[j] = w[j - 1] + joint_rates[j - 1];
        }
        let mut dh = [0.0; MAX_BODIES];
        for j in 0..=n {
            for l in 0..=n {
                let sin = f.s[j] * f.c[l] - f.c[j] * f.s[l];
                dh[j] -= self.w[j][l] * sin * (w[j] - w[l]);
            }
        }
        // Suffix sums: İ_θi (index i), İ_ω (index 0); P_i, Ṗ_i likewise.
        let (mut dit, mut p, mut dp) =
            ([0.0; MAX_BODIES], [[0.0; 2]; MAX_BODIES], [[0.0; 2]; MAX_BODIES]);
        let (mut acc, mut pa, mut dpa) = (0.0, [0.0; 2], [0.0; 2]);
        for j in (0..=n).rev() {
            acc += dh[j];
            dit[j] = acc;
            pa = [pa[0] - self.vm[j] * f.s[j], pa[1] + self.vm[j] * f.c[j]];
            dpa = [dpa[0] - self.vm[j] * w[j] * f.c[j], dpa[1] - self.vm[j] * w[j] * f.s[j]];
            p[j] = pa;
            dp[j] = dpa;
        }
        Matrix3xX::from_fn(n, |row, col| {
            let i = col + 1;
            let r = it[i] / iw;
            let dr = (dit[i] - r * dit[0]) / iw;
            match row {
                0 => -dr,
                _ => {
                    let c = row - 1;
                    dp[i][c] - dr * p[0][c] - r * dp[0][c]
                }
            }
        })
    }

    /// `J_g` of a three-link robot as a fixed-size matrix (allocation-free).
    ///
    /// Errors: not three links, or `state` without three joint angles.
    pub fn jacobian3(&self, state: &State) -> Result<Matrix3<f64>, Error> {
        self.require_three_links()?;
        if state.joints.len() != 3 {
            return Err(Error::DimensionMismatch {
                expected: 3,
                got: state.joints.len(),
                what: "joint angles".into(),
            });
        }
        let f = self.frame(state.base_attitude, &state.joints);
        Ok(self.jacobian3_frame(&f))
    }

    pub(crate) fn jacobian3_frame(&self, f: &Frame) -> Matrix3<f64> {
        let mut cols = [[0.0; 3]; 3];
        self.jacobian_columns(f, &mut cols);
        Matrix3::new(
            cols[0][0], cols[1][0], cols[2][0], //
            cols[0][1], cols[1][1], cols[2][1], //
            cols[0][2], cols[1][2], cols[2][2],
        )
    }

    /// The three-link specialisation of [`Robot::frame`] + [`Robot::jacobian3_frame`] +
    /// [`Robot::vm_pose_frame`], for the planner's hot loop: one unrolled pass over four bodies
    /// at `y = (φ0, θ1, θ2, θ3)` on stack arrays of four. It performs the general path's
    /// floating-point operations in the same order, so `J_g` and the pose are bit-identical to
    /// it. The caller guarantees `dof() == 3`.
    #[inline(always)]
    pub(crate) fn kin3(&self, y: &[f64; 4]) -> Kin3 {
        let (attitude, trig) = Trig3::at(y);
        self.kin3_trig(attitude, trig)
    }

    /// [`Robot::kin3`] from the sines and cosines of the absolute angles `φ0..φ3` and
    /// `φ_e = φ3`.
    #[inline(always)]
    pub(crate) fn kin3_trig(&self, attitude: f64, trig: Trig3) -> Kin3 {
        debug_assert_eq!(self.dof(), 3);
        let Trig3 { c, s } = trig;
        // H_j = I_j + c_j Σ_i w_ji c_i + s_j Σ_i w_ji s_i ([`Robot::absolute_momentum`]).
        #[inline(always)]
        fn h(row: &[f64], inertia: f64, c: &[f64; 4], s: &[f64; 4], j: usize) -> f64 {
            let wc = row[0] * c[0] + row[1] * c[1] + row[2] * c[2] + row[3] * c[3];
            let ws = row[0] * s[0] + row[1] * s[1] + row[2] * s[2] + row[3] * s[3];
            inertia + c[j] * wc + s[j] * ws
        }
        let (w, i) = (&self.w, &self.inertias);
        let h0 = h(&w[0], i[0], &c, &s, 0);
        let h1 = h(&w[1], i[1], &c, &s, 1);
        let h2 = h(&w[2], i[2], &c, &s, 2);
        let h3 = h(&w[3], i[3], &c, &s, 3);
        // I_θi = Σ_{j≥i} H_j, I_ω = Σ_j H_j.
        let it3 = h3;
        let it2 = it3 + h2;
        let it1 = it2 + h1;
        let iw = it1 + h0;
        let (r1, r2, r3) = (it1 / iw, it2 / iw, it3 / iw);
        // P_i = Σ_{j≥i} vm_j u_j^⊥, outboard first.
        let vm = &self.vm;
        let px3 = -(vm[3] * s[3]);
        let py3 = vm[3] * c[3];
        let px2 = px3 - vm[2] * s[2];
        let py2 = py3 + vm[2] * c[2];
        let px1 = px2 - vm[1] * s[1];
        let py1 = py2 + vm[1] * c[1];
        let px0 = px1 - vm[0] * s[0];
        let py0 = py1 + vm[0] * c[0];
        let j = [
            [1.0 - r1, 1.0 - r2, 1.0 - r3],
            [px1 - r1 * px0, px2 - r2 * px0, px3 - r3 * px0],
            [py1 - r1 * py0, py2 - r2 * py0, py3 - r3 * py0],
        ];
        // r_e = Σ_j vm_j u_j, summed inboard first as in [`Robot::vm_pose_frame`].
        let x = vm[0] * c[0] + vm[1] * c[1] + vm[2] * c[2] + vm[3] * c[3];
        let y = vm[0] * s[0] + vm[1] * s[1] + vm[2] * s[2] + vm[3] * s[3];
        Kin3 { j, pose: Pose { attitude, x, y }, trig }
    }

    /// `det J_g` of a three-link robot (Eq. 30), with the row order `φ_e, x, y`.
    pub fn jacobian_det(&self, state: &State) -> Result<f64, Error> {
        Ok(self.jacobian3(state)?.determinant())
    }

    /// Singularity measure `κ = |det J_g|` (Eq. 36).
    pub fn kappa(&self, state: &State) -> Result<f64, Error> {
        Ok(self.jacobian_det(state)?.abs())
    }
}

/// Which formula gives κ of an `m`×`n` Jacobian (`m` task rows, `n` joints). All three are
/// the product of the `min(m, n)` singular values of `J`, so they agree where two apply and
/// are unchanged by a rotation of the task axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KappaDefinition {
    /// Square (`n = m`): `κ = |det J|` (the paper's Eq. 36 for three links and the pose task).
    Determinant,
    /// Redundant (`n > m`): `κ = √det(J Jᵀ)`.
    Redundant,
    /// Deficient (`n < m`): `κ = √det(Jᵀ J)`.
    Deficient,
}

impl KappaDefinition {
    /// The definition for a Jacobian of `rows` task rows and `cols` joint columns.
    pub fn of(rows: usize, cols: usize) -> KappaDefinition {
        match cols.cmp(&rows) {
            std::cmp::Ordering::Equal => KappaDefinition::Determinant,
            std::cmp::Ordering::Greater => KappaDefinition::Redundant,
            std::cmp::Ordering::Less => KappaDefinition::Deficient,
        }
    }
    /// `determinant`, `redundant` or `deficient` (the name in the CLI's JSON).
    pub fn name(self) -> &'static str {
        match self {
            KappaDefinition::Determinant => "determinant",
            KappaDefinition::Redundant => "redundant",
            KappaDefinition::Deficient => "deficient",
        }
    }
    /// The formula, `|det J|`, `√det(J Jᵀ)` or `√det(Jᵀ J)`.
    pub fn formula(self) -> &'static str {
        match self {
            KappaDefinition::Determinant => "|det J|",
            KappaDefinition::Redundant => "√det(J Jᵀ)",
            KappaDefinition::Deficient => "√det(Jᵀ J)",
        }
    }
}

impl std::fmt::Display for KappaDefinition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The singularity measure κ with the definition that gave it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kappa {
    /// κ ≥ 0, in the units of the product of `min(m, n)` singular values of `J` (for the
    /// planar pose task with three links m², as `det J_g`).
    pub value: f64,
    /// Which formula applied.
    pub definition: KappaDefinition,
}

/// The Gram matrix of `j`: `J Jᵀ` (`m`×`m`) when `n ≥ m`, else `Jᵀ J` (`n`×`n`).
fn gram(j: &DMatrix<f64>) -> DMatrix<f64> {
    if j.ncols() >= j.nrows() { j * j.transpose() } else { j.transpose() * j }
}

/// κ of a task Jacobian `j` (`m`×`n`, `m` ≤ 6) by [`KappaDefinition::of`]: `|det J|` by
/// LU (nalgebra's closed forms for `m ≤ 3`), else `√det G` of the Gram matrix by Cholesky
/// (`√det G = Π L_jj`; a Gram matrix singular to working precision gives 0).
pub fn kappa_of(j: &DMatrix<f64>) -> Kappa {
    let (m, n) = j.shape();
    assert!(m <= 6, "kappa_of: {m} task rows (at most 6)");
    let definition = KappaDefinition::of(m, n);
    let value = match definition {
        KappaDefinition::Determinant => j.determinant().abs(),
        _ => {
            let g = gram(j);
            let p = g.nrows();
            let mut a = [[0.0; 6]; 6];
            for r in 0..p {
                for c in 0..p {
                    a[r][c] = g[(r, c)];
                }
            }
            crate::numeric::sqrt_det_psd(&a, p)
        }
    };
    Kappa { value, definition }
}

/// `∂κ/∂p_k` of κ ([`kappa_of`]) from `J` and its partial derivatives `dj[k] = ∂J/∂p_k`:
///
/// `∂κ/∂p_k = κ · tr(J⁺ ∂J/∂p_k)`,
///
/// with `J⁺ = J⁻¹` (square), `Jᵀ(J Jᵀ)⁻¹` (redundant) or `(Jᵀ J)⁻¹Jᵀ` (deficient): from
/// `d|det J| = |det J| tr(J⁻¹ dJ)` and `d√det G = ½ √det G tr(G⁻¹ dG)` with `dG` the two
/// symmetric halves `dJ Jᵀ + J dJᵀ` (or `dJᵀ J + Jᵀ dJ`). Units: κ's per unit of `p`.
///
/// Errors: [`Error::Singular`] where κ is 0 to working precision (κ is not differentiable
/// there: `|det|` has a kink and `√det G` an infinite slope).
pub fn kappa_gradient_of(j: &DMatrix<f64>, dj: &[DMatrix<f64>]) -> Result<DVector<f64>, Error> {
    let kappa = kappa_of(j);
    let singular = || Error::Singular {
        reason: format!("κ = {:e}: the gradient of κ is not defined where κ = 0", kappa.value),
    };
    if !(kappa.value > 0.0 && kappa.value.is_finite()) {
        return Err(singular());
    }
    let mut grad = DVector::zeros(dj.len());
    match kappa.definition {
        KappaDefinition::Determinant => {
            let lu = j.clone().lu();
            for (k, d) in dj.iter().enumerate() {
                let x = lu.solve(d).ok_or_else(singular)?;
                grad[k] = kappa.value * x.trace();
            }
        }
        KappaDefinition::Redundant => {
            // tr(Jᵀ G⁻¹ dJ) = tr(G⁻¹ dJ Jᵀ), G = J Jᵀ.
            let chol = gram(j).cholesky().ok_or_else(singular)?;
            let jt = j.transpose();
            for (k, d) in dj.iter().enumerate() {
                grad[k] = kappa.value * chol.solve(&(d * &jt)).trace();
            }
        }
        KappaDefinition::Deficient => {
            // tr(G⁻¹ Jᵀ dJ), G = Jᵀ J.
            let chol = gram(j).cholesky().ok_or_else(singular)?;
            let jt = j.transpose();
            for (k, d) in dj.iter().enumerate() {
                grad[k] = kappa.value * chol.solve(&(&jt * d)).trace();
            }
        }
    }
    Ok(grad)
}

impl Robot {
    /// The partial derivatives `∂J_g/∂θ_k` at fixed base attitude (3×n each, per rad), from
    /// [`Robot::jacobian_rate`] along `θ̇ = e_k`, which also turns the base at
    /// `φ̇0 = J_0k − 1` (Eq. 16): `∂J_g/∂θ_k = J̇_g(e_k) − (J_0k − 1) ∂J_g/∂φ0`, where
    /// `∂J_g/∂φ0` has a zero attitude row and position rows `(−J_y, J_x)` (the whole arm
    /// turns with the base).
    ///
    /// # Panics
    /// When `state` has not [`Robot::dof`] joint angles (check with [`Robot::check_state`]).
    pub fn jacobian_partials(&self, state: &State) -> Vec<Matrix3xX<f64>> {
        let n = self.dof();
        let j = self.jacobian(state);
        let mut e = vec![0.0; n];
        (0..n)
            .map(|k| {
                e.fill(0.0);
                e[k] = 1.0;
                let mut d = self.jacobian_rate(state, &e);
                let base_rate = j[(0, k)] - 1.0;
                for c in 0..n {
                    d[(1, c)] += base_rate * j[(2, c)];
                    d[(2, c)] -= base_rate * j[(1, c)];
                }
                d
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Base, Link};

    fn deg(v: f64) -> f64 {
        v.to_radians()
    }

    #[test]
    fn kappa_of_a_state_with_the_wrong_joint_count_is_an_error() {
        let r = Robot::paper();
        for joints in [vec![0.1, 0.2], vec![0.1, 0.2, 0.3, 0.4], vec![]] {
            let n = joints.len();
            let e = r.kappa(&State::new(0.0, joints)).unwrap_err();
            assert!(
                matches!(e, Error::DimensionMismatch { expected: 3, got, .. } if got == n),
                "{e}"
            );
        }
    }

    #[test]
    fn paper_start_pose_matches_notes() {
        let r = Robot::paper();
        let s = State::new(deg(18.0), vec![deg(-35.0), deg(27.0), deg(-5.0)]);
        let p = r.pose(&s);
        assert!((p.attitude.to_degrees() - 5.0).abs() < 1e-12);
        assert!((p.x - 14.151).abs() < 1e-3, "x = {}", p.x);
        assert!((p.y - 0.513).abs() < 1e-3, "y = {}", p.y);
    }

    #[test]
    fn kin3_fast_path_equals_general_path() {
        // Random states (xorshift, deterministic) on the paper robot and an asymmetric one.
        let odd = Robot::new(
            None,
            Base { mass: 320.0, inertia: 41.0, joint_offset: 0.8 },
            vec![
                Link { mass: 40.0, inertia: 9.0, length: 3.5, com: 0.3 },
                Link { mass: 75.0, inertia: 31.0, length: 4.2, com: 0.7 },
                Link { mass: 20.0, inertia: 2.5, length: 2.0, com: 0.45 },
            ],
        )
        .unwrap();
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for robot in [Robot::paper(), odd] {
            for _ in 0..2000 {
                let y = [0; 4].map(|_| uniform(-7.0, 7.0));
                let state = State::new(y[0], y[1..].to_vec());
                let fast = robot.kin3(&y);
                let j = robot.jacobian3(&state).unwrap();
                for r in 0..3 {
                    for c in 0..3 {
                        let (a, b) = (fast.j[r][c], j[(r, c)]);
                        assert!((a - b).abs() < 1e-13 * (1.0 + b.abs()), "J[{r}{c}] {a} vs {b}");
                    }
                }
                let det = j.determinant();
                let fast_det = crate::numeric::linalg3::det3(&fast.j);
                assert!((fast_det - det).abs() < 1e-13 * (1.0 + det.abs()), "{fast_det} vs {det}");
                let p = robot.vm_pose(&state);
                assert!((fast.pose.attitude - p.attitude).abs() < 1e-13 * (1.0 + p.attitude.abs()));
                assert!((fast.pose.x - p.x).abs() < 1e-13 * (1.0 + p.x.abs()));
                assert!((fast.pose.y - p.y).abs() < 1e-13 * (1.0 + p.y.abs()));
                let rates = [0; 3].map(|_| uniform(-2.0, 2.0));
                let (a, b) = (fast.base_rate(&rates), robot.base_rate(&state, &rates));
                assert!((a - b).abs() < 1e-13 * (1.0 + b.abs()), "base rate {a} vs {b}");
            }
        }
    }

    #[test]
    fn rotated_frame_equals_sin_cos() {
        // The angle-sum update against libm at the rotated state, over the whole accepted range.
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // Dyadic angles (multiples of 2^-20) and increments (of 2^-40) so that every angle sum
        // is exact and libm sees the very angle the rotation represents.
        let dyadic = |v: f64, bits: i32| (v * 2f64.powi(bits)).round() / 2f64.powi(bits);
        let m = Trig3::MAX_ROTATION / 4.0;
        for _ in 0..20000 {
            let y = [0; 4].map(|_| dyadic(uniform(-7.0, 7.0), 20));
            let d = [0; 4].map(|_| dyadic(uniform(-m, m), 40));
            let (_, base) = Trig3::at(&y);
            let rotated = base.rotated(&d).expect("within the accepted range");
            let (_, direct) = Trig3::at(&[0, 1, 2, 3].map(|i| y[i] + d[i]));
            for k in 0..4 {
                // A few ulps of a value of at most 1.
                assert!((rotated.c[k] - direct.c[k]).abs() < 5e-16, "{k}: {rotated:?} {direct:?}");
                assert!((rotated.s[k] - direct.s[k]).abs() < 5e-16, "{k}: {rotated:?} {direct:?}");
            }
        }
        let (_, base) = Trig3::at(&[0.1, 0.2, 0.3, 0.4]);
        assert!(base.rotated(&[0.0, 0.0, 0.0, 1.5 * Trig3::MAX_ROTATION]).is_none());
        assert!(base.rotated(&[f64::NAN, 0.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn vm_pose_equals_direct_pose() {
        let r = Robot::paper();
        let s = State::new(0.3, vec![-1.1, 2.0, 0.7]);
        let a = r.pose(&s);
        let b = r.vm_pose(&s);
        assert!((a.x - b.x).abs() < 1e-13 && (a.y - b.y).abs() < 1e-13);
    }

    #[test]
    fn joint_ranges_are_validated_and_checked() {
        let d = f64::to_radians;
        let range = |a: f64, b: f64| Some(crate::model::JointRange { min: d(a), max: d(b) });
        let r = Robot::paper();
        assert!(!r.has_joint_ranges());
        assert_eq!(r.joint_ranges(), &[None, None, None]);
        let r = Robot::paper().with_joint_ranges(vec![None, range(-150.0, 150.0), None]).unwrap();
        assert!(r.has_joint_ranges());
        let inside = State::new(0.0, vec![d(400.0), d(150.0), d(-720.0)]);
        assert!(r.check_joint_ranges(&inside, "initial.joints_deg").is_ok());
        let outside = State::new(0.0, vec![0.0, d(151.0), 0.0]);
        let e = r.check_joint_ranges(&outside, "initial.joints_deg").unwrap_err().to_string();
        assert!(e.starts_with("initial.joints_deg[2] is 151"), "{e}");
        assert!(e.contains("link[2].angle_range_deg = [-150, 150]"), "{e}");
        let (j, q, _) = r.joint_range_exit(&outside.joints).unwrap();
        assert_eq!(j, 1);
        assert_eq!(q, d(151.0));
        for (bad, why) in [
            (range(10.0, 10.0), "min < max"),
            (range(20.0, 10.0), "min < max"),
            (range(-361.0, 0.0), "within [-360, 360]"),
            (range(0.0, f64::INFINITY), "finite"),
            (range(f64::NAN, 1.0), "finite"),
        ] {
            let e = Robot::paper().with_joint_ranges(vec![None, None, bad]).unwrap_err();
            let e = e.to_string();
            assert!(e.starts_with("link[3].angle_range_deg must"), "{e}");
            assert!(e.contains(why), "{e}");
        }
        assert!(Robot::paper().with_joint_ranges(vec![range(-360.0, 360.0); 3]).is_ok());
        assert!(Robot::paper().with_joint_ranges(vec![None; 2]).is_err());
        let jr = crate::model::JointRange { min: -1.0, max: 2.0 };
        assert_eq!(jr.overshoot(3.5), 1.5);
        assert_eq!(jr.overshoot(-1.25), 0.25);
        assert_eq!(jr.overshoot(0.0), 0.0);
        assert_eq!(jr.nearest_end(3.0), 2.0);
        assert!(!jr.contains(f64::NAN));
    }
}
