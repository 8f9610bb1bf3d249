//! The nonholonomic base attitude: `φ0` integrated along a joint path (Eq. 45).
//!
//! Zero angular momentum gives `dφ0 = −(I_θ(θ)/I_ω(θ))·dθ`. The right-hand side does not
//! depend on `φ0`, so along a path `θ(s)` the base attitude is the line integral
//! `φ0(s1) = φ0(s0) + ∫ F(θ(s))·θ'(s) ds`, `F = −I_θ/I_ω` — a quadrature, which the classic
//! RK4 step evaluates exactly as Simpson's rule (fourth order).

use crate::error::Error;
use crate::kinematics::State;
use crate::model::{MAX_BODIES, Robot};

/// A joint path `θ(s)` with its derivative `θ'(s)`, parametrised on `[s0, s1]`.
pub trait JointPath {
    /// Writes `θ(s)` into `out` (rad).
    fn joints(&self, s: f64, out: &mut [f64]);
    /// Writes `dθ/ds` into `out` (rad per unit of `s`).
    fn rates(&self, s: f64, out: &mut [f64]);
}

/// Result of integrating the base attitude along a joint path.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeIntegral {
    /// `φ0` at the end of the path, rad.
    pub base_attitude: f64,
    /// Estimated integration error of `base_attitude` (RK4 at `steps` vs `2·steps`), rad.
    pub error_estimate: f64,
    /// Largest `|L_z|` of the body sum (Eq. 9) at the nodes with the integrator's `φ̇0`,
    /// kg m²/s per unit of `s` — a check that the reduced momentum row holds.
    pub momentum_residual: f64,
}

impl Robot {
    /// `dφ0/ds = −(I_θ·θ')/I_ω` at one point of a path.
    pub(crate) fn attitude_slope(&self, joints: &[f64], rates: &[f64]) -> f64 {
        // φ0 does not enter I_ω or I_θ, so any base attitude gives the same slope.
        let f = self.frame(0.0, joints);
        let (iw, it) = self.momentum_terms(&f);
        -(1..=f.n).map(|i| it[i] * rates[i - 1]).sum::<f64>() / iw
    }

    /// The attitude field `F(θ) = −I_θ(θ)/I_ω(θ)` (so `dφ0 = F·dθ`) and its Jacobian
    /// `∂F_i/∂θ_m`, exact: with `H_j = I_j + Σ_i w_ij cos(φ_i − φ_j)`,
    /// `∂H_j/∂θ_m = −Σ_i w_ij sin(φ_i − φ_j)([i ≥ m] − [j ≥ m])`, `I_θi = Σ_{j≥i} H_j`,
    /// `I_ω = Σ_j H_j`. Entries `1..=n` are used (index 0 is the base).
    pub(crate) fn attitude_field(
        &self,
        joints: &[f64],
        field: &mut [f64; MAX_BODIES],
        grad: &mut [[f64; MAX_BODIES]; MAX_BODIES],
    ) {
        let f = self.frame(0.0, joints);
        let n = f.n;
        let nb = n + 1;
        let (iw, it) = self.momentum_terms(&f);
        // dh[j][m] = ∂H_j/∂θ_m, m = 1..=n.
        let mut dh = [[0.0; MAX_BODIES]; MAX_BODIES];
        for j in 0..nb {
            for i in 0..nb {
                if i == j {
                    continue;
                }
                let sin_ij = f.s[i] * f.c[j] - f.c[i] * f.s[j];
                let wij = self.w[i][j] * sin_ij;
                // [i ≥ m] − [j ≥ m] is +1 for j < m ≤ i and −1 for i < m ≤ j.
                if i > j {
                    for m in (j + 1)..=i {
                        dh[j][m] -= wij;
                    }
                } else {
                    for m in (i + 1)..=j {
                        dh[j][m] += wij;
                    }
                }
            }
        }
        // Tail sums give ∂I_θi/∂θ_m; i = 0 gives ∂I_ω/∂θ_m.
        let mut dtail = [[0.0; MAX_BODIES]; MAX_BODIES];
        for m in 1..nb {
            let mut acc = 0.0;
            for j in (0..nb).rev() {
                acc += dh[j][m];
                dtail[j][m] = acc;
            }
        }
        for i in 1..nb {
            field[i] = -it[i] / iw;
            for m in 1..nb {
                grad[i][m] = -dtail[i][m] / iw + it[i] * dtail[0][m] / (iw * iw);
            }
        }
    }

    fn attitude_rk4(&self, path: &dyn JointPath, s0: f64, s1: f64, steps: usize) -> f64 {
        let n = self.dof();
        let mut q = [0.0; MAX_BODIES];
        let mut dq = [0.0; MAX_BODIES];
        let mut slope = |s: f64| {
            path.joints(s, &mut q[..n]);
            path.rates(s, &mut dq[..n]);
            self.attitude_slope(&q[..n], &dq[..n])
        };
        let h = (s1 - s0) / steps as f64;
        let mut acc = 0.0;
        let mut left = slope(s0);
        for k in 0..steps {
            let a = s0 + h * k as f64;
            let mid = slope(a + 0.5 * h);
            let right = slope(if k + 1 == steps { s1 } else { a + h });
            // RK4 with a state-independent slope: k2 = k3 = mid.
            acc += h / 6.0 * (left + 4.0 * mid + right);
            left = right;
        }
        acc
    }

    /// Integrates the base attitude from `start.base_attitude` along `path` over `[s0, s1]`
    /// with `steps` RK4 steps; the path must start at `start.joints` (not checked).
    pub fn integrate_base_attitude(
        &self,
        start_attitude: f64,
        path: &dyn JointPath,
        s0: f64,
        s1: f64,
        steps: usize,
    ) -> Result<AttitudeIntegral, Error> {
        if steps == 0 {
            return Err(Error::InvalidArgument {
                what: "integration needs at least one step".into(),
            });
        }
        if !(s0.is_finite() && s1.is_finite()) {
            return Err(Error::NotFinite { what: "path parameter range".into() });
        }
        let coarse = self.attitude_rk4(path, s0, s1, steps);
        let fine = self.attitude_rk4(path, s0, s1, 2 * steps);
        let n = self.dof();
        let mut residual: f64 = 0.0;
        let mut q = vec![0.0; n];
        let mut dq = vec![0.0; n];
        for k in 0..=steps {
            let s = s0 + (s1 - s0) * k as f64 / steps as f64;
            path.joints(s, &mut q);
            path.rates(s, &mut dq);
            let rate = self.attitude_slope(&q, &dq);
            let state = State::new(0.0, q.clone());
            residual = residual.max(self.angular_momentum(&state, rate, &dq).abs());
        }
        let base_attitude = start_attitude + fine;
        if !base_attitude.is_finite() {
            return Err(Error::NotFinite { what: "integrated base attitude".into() });
        }
        Ok(AttitudeIntegral {
            base_attitude,
            // Richardson: the error of the fine (4th-order) result is ≈ (fine − coarse)/15.
            error_estimate: (fine - coarse).abs() / 15.0,
            momentum_residual: residual,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Base, Link};

    fn odd_robot() -> Robot {
        Robot::new(
            None,
            Base { mass: 300.0, inertia: 40.0, joint_offset: 0.7 },
            vec![
                Link { mass: 30.0, inertia: 20.0, length: 2.0, com: 0.3 },
                Link { mass: 50.0, inertia: 9.0, length: 3.5, com: 0.8 },
                Link { mass: 12.0, inertia: 1.0, length: 1.5, com: 0.5 },
                Link { mass: 7.0, inertia: 0.5, length: 1.0, com: 0.1 },
            ],
        )
        .unwrap()
    }

    #[test]
    fn attitude_field_gradient_matches_finite_differences() {
        let robot = odd_robot();
        let q = [0.4, -1.3, 2.2, 0.9];
        let mut f0 = [0.0; MAX_BODIES];
        let mut g0 = [[0.0; MAX_BODIES]; MAX_BODIES];
        robot.attitude_field(&q, &mut f0, &mut g0);
        let h = 1e-6;
        for m in 1..=4 {
            let (mut qp, mut qm) = (q, q);
            qp[m - 1] += h;
            qm[m - 1] -= h;
            let (mut fp, mut fm) = ([0.0; MAX_BODIES], [0.0; MAX_BODIES]);
            let mut g = [[0.0; MAX_BODIES]; MAX_BODIES];
            robot.attitude_field(&qp, &mut fp, &mut g);
            robot.attitude_field(&qm, &mut fm, &mut g);
            for i in 1..=4 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!((fd - g0[i][m]).abs() < 1e-8, "dF{i}/dθ{m}: {fd} vs {}", g0[i][m]);
            }
        }
        // The field itself is the momentum row: F = −I_θ/I_ω.
        let row = robot.momentum_row(&State::new(0.0, q.to_vec()));
        for i in 1..=4 {
            assert!((f0[i] + row.joints[i - 1] / row.base).abs() < 1e-15);
        }
    }
}
