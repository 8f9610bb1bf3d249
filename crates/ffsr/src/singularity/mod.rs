//! The singular surface of a three-link robot (paper Sec. 4, Eqs. 30–35, Properties 1–2).
//!
//! # The function `M`
//!
//! `det J_g = M(θ1, θ2) / N(θ)` with `N = I_ω > 0` (Eq. 30), so the surface is
//! `{M(θ1, θ2) = 0} × all θ3` (Eq. 35). We compute `M` from the model, not by fitting:
//!
//! The generalized Jacobian's columns are `E_i − (I_θi/I_ω) E_0` with `E_i = (1, P_i)` the columns
//! of the fixed-base virtual manipulator rooted at the system CoM (`P_i = Σ_{j≥i} L̂_j u_j^⊥`,
//! `L̂_0 = b̂0`). Multilinearity of the determinant gives the 4×4 form
//! `M = I_ω det J_g = det [[I_ω, I_θ1, I_θ2, I_θ3], [E_0, E_1, E_2, E_3]]`. Subtracting each
//! column from its left neighbour leaves `(H_j, 0, L̂_j u_j^⊥)` for `j < 3`
//! (`H_j = I_j + Σ_i w_ij cos(φ_i − φ_j)`, see [`crate::kinematics`]), and expanding along the
//! attitude row:
//!
//! `M = L̂1 L̂2 sin θ2 · H_0 − L̂0 L̂2 sin(θ1+θ2) · H_1 + L̂0 L̂1 sin θ1 · H_2`.
//!
//! The `θ3` terms of `H_j` drop out exactly because `w_3j = m3 c31 L3 L̂_j` for `j < 3` (the
//! cofactors above are a null vector of `(L̂_j u_j)`). With `a_j = I_j + w_jj`,
//! `A = L̂1 L̂2`, `B = L̂0 L̂2`, `C = L̂0 L̂1`, the products expand into Eq. 31,
//!
//! `M = c1 sin θ1 + c2 sin θ2 + c3 sin(θ1+θ2) + c4 sin(θ1−θ2) + c5 sin(2θ1+θ2)`,
//!
//! ```text
//! c1 = C a2 − (A w02 + B w12)/2      c2 = A a0 − (B w01 + C w02)/2
//! c3 = (A w01 + C w12)/2 − B a1      c4 = (C w12 − A w01)/2      c5 = (C w02 − B w01)/2
//! ```
//!
//! (a `sin(θ1+2θ2)` term has coefficient `L̂2 (L̂1 w02 − L̂0 w12)/2 = 0`, since also
//! `w_2j = (m2 c21 + m3) L2 L̂_j` for `j < 2`). Units: kg m⁴ (inertia × length², the units of
//! `I_ω det J_g`). `M` is odd, `M(−θ1, −θ2) = −M(θ1, θ2)` (Property 2), and for fixed `θ1` it is a
//! first harmonic in `θ2`: `M = α(θ1) + β(θ1) cos θ2 + γ(θ1) sin θ2`, with at most two roots.
//!
//! # The surface finder (Sec. 4, Steps 1–4, made exact)
//!
//! Sweep `θ1` on a grid of columns; on each column bracket the sign changes of `M` over
//! `θ2 ∈ [−π, π)` (a periodic grid) and refine each bracket by Newton's method with a bisection
//! safeguard. The paper asks for a `θ2` step "such that the curve is monotonic in each
//! subinterval"; a uniform grid can never promise that near a tangency (two roots arbitrarily
//! close). We insert the two stationary points of `M` in `θ2` (`θ2 = atan2(γ, β)` and that `+ π`)
//! into the sub-grid, so every subinterval *is* monotone and holds at most one root; a double
//! root sits at a stationary point itself. A breakpoint value within the rounding bound
//! `4ε(|α| + |β| + |γ|)` counts as an exact zero and is kept once, never also bracketed: that
//! covers double roots, roots on grid points (`M(0, 0) = 0`) and roots on the `±π` seam (where
//! the computed `M(θ1, π)` and `M(θ1, −π)` can differ in sign). So the uniform sub-grid only
//! shortens the brackets; completeness does not depend on it.
//!
//! Grids: `n = ⌈2π/step⌉` columns `θ1 = π·((2j − n)/n)` and likewise for the `θ2` sub-grid, a
//! form that is exactly symmetric (`θ → −θ` maps grid points onto grid points) and contains
//! `−π` (and `0` for even `n`), so Property 2 holds for the computed roots, not only for `M`.
//!
//! # Branches
//!
//! The zero set is a union of closed curves on the torus. Each is traced from a not yet visited
//! sweep root by predictor–corrector continuation (tangent predictor, Newton projection onto
//! `M = 0`, arclength step halved on a large correction or a sharp turn), marking the sweep
//! roots on the columns it crosses, until it returns to its seed; then it is cut at the `±π`
//! seams for drawing.

mod closed_form;
mod grid;
mod sweep;
mod tracer;

pub use closed_form::{ROOT_TOLERANCE, Section, SingularFunction, numerator};
pub use sweep::{
    MAX_SWEEP_EVALUATIONS, MIN_STEP, Progress, Surface, SurfaceOptions, section_roots,
    singular_surface,
};

#[cfg(test)]
mod tests {
    use super::grid::{grid_count, grid_point, wrap};
    use super::sweep::Subgrid;
    use super::*;
    use crate::angle::angle_diff;
    use crate::error::Error;
    use crate::kinematics::State;
    use crate::model::Robot;
    use crate::model::{Base, Link};
    use proptest::prelude::*;
    use std::f64::consts::PI;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn state(t1: f64, t2: f64, t3: f64, phi0: f64) -> State {
        State::new(phi0, vec![t1, t2, t3])
    }

    /// `M` from the kinematics (the definition), at `θ3 = 0`, `φ0 = 0`.
    fn m_jac(robot: &Robot, t1: f64, t2: f64) -> f64 {
        numerator(robot, &state(t1, t2, 0.0, 0.0)).unwrap()
    }

    /// `max |M|` on a 2° grid from the definition (a lower bound of the true maximum, so
    /// tolerances scaled by it are conservative).
    fn max_abs_m(robot: &Robot) -> f64 {
        let mut best = 0.0f64;
        for i in 0..180 {
            for k in 0..180 {
                let g = |v: usize| (2.0 * v as f64 - 180.0).to_radians();
                let (a, b) = (g(i), g(k));
                best = best.max(m_jac(robot, a, b).abs());
            }
        }
        best
    }

    /// Roots of `α + β cos θ2 + γ sin θ2` in closed form, `θ2 = δ ± acos(−α/R)` (a second
    /// derivation, used as an oracle), when `|α| < R`.
    fn closed_form_roots(sec: &Section) -> Vec<f64> {
        let r = sec.beta.hypot(sec.gamma);
        if sec.alpha.abs() >= r {
            return vec![];
        }
        let d = sec.gamma.atan2(sec.beta);
        let a = (-sec.alpha / r).acos();
        let mut v = vec![wrap(d - a), wrap(d + a)];
        v.sort_by(f64::total_cmp);
        v
    }

    /// Every sign change of the *kinematic* `M` on a periodic `θ2` grid of `steps` points
    /// (the interval `[a, b]`, in `[−π, π]`).
    fn brute_sign_changes(robot: &Robot, t1: f64, steps: usize) -> Vec<(f64, f64)> {
        let x: Vec<f64> = (0..=steps).map(|k| -PI + 2.0 * PI * k as f64 / steps as f64).collect();
        let mut f: Vec<f64> = x.iter().map(|&t2| m_jac(robot, t1, t2)).collect();
        f[steps] = f[0];
        (0..steps).filter(|&k| (f[k] < 0.0) != (f[k + 1] < 0.0)).map(|k| (x[k], x[k + 1])).collect()
    }

    fn in_interval(r: f64, (a, b): (f64, f64)) -> bool {
        // Root at the seam may be reported as −π while the interval ends at +π.
        let r2 = if r < a { r + 2.0 * PI } else { r };
        r2 >= a - 1e-12 && r2 <= b + 1e-12
    }

    fn robot_strategy() -> impl Strategy<Value = Robot> {
        let link = (1.0..300.0f64, 0.2..10.0f64, 0.0..=1.0f64, 0.0..2.0f64);
        (1.0..1000.0f64, 0.1..3.0f64, 0.0..2.0f64, [link.clone(), link.clone(), link]).prop_map(
            |(m0, r0, l0, links)| {
                let links = links
                    .iter()
                    .map(|&(m, l, com, k)| Link {
                        mass: m,
                        inertia: k * m * l * l / 12.0,
                        length: l,
                        com,
                    })
                    .collect();
                let base = Base { mass: m0, inertia: 0.5 * m0 * r0 * r0, joint_offset: l0 };
                Robot::new(None, base, links).unwrap()
            },
        )
    }

    #[test]
    fn closed_form_equals_kinematic_definition_and_ignores_theta3_and_base_attitude() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let scale = m.bound();
        for i in 0..40 {
            let a = -3.1 + 0.157 * i as f64;
            let b = 2.9 - 0.149 * i as f64;
            let reference = m_jac(&r, a, b);
            assert!((m.value(a, b) - reference).abs() <= 1e-12 * scale, "({a}, {b})");
            for (t3, phi0) in [(1.3, 0.0), (-2.7, 0.9), (3.1, -3.0), (0.4, 2.2)] {
                let v = numerator(&r, &state(a, b, t3, phi0)).unwrap();
                assert!((v - reference).abs() <= 1e-12 * scale, "θ3 {t3}, φ0 {phi0}");
            }
        }
    }

    #[test]
    fn m_times_n_is_det_jg() {
        // det J_g = M / I_ω (Eq. 30), with the existing det and momentum row.
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let s = state(-0.6, 0.47, -0.09, 0.31);
        let det = r.jacobian_det(&s).unwrap();
        let iw = r.momentum_row(&s).base;
        assert!((m.value(-0.6, 0.47) / iw - det).abs() <= 1e-13 * m.bound() / iw);
    }

    #[test]
    fn the_sin_theta1_plus_2theta2_term_vanishes() {
        // The coefficient L̂2 (L̂1 w02 − L̂0 w12)/2 the expansion drops (module docs).
        for r in [Robot::paper(), two_link_robot_with_three_links()] {
            let (l, w) = (&r.vm, &r.w);
            let c6 = 0.5 * l[2] * (l[1] * w[0][2] - l[0] * w[1][2]);
            let m = SingularFunction::new(&r).unwrap();
            assert!(c6.abs() <= 1e-13 * m.bound(), "c6 = {c6}");
        }
    }

    fn two_link_robot_with_three_links() -> Robot {
        Robot::new(
            None,
            Base { mass: 40.0, inertia: 3.0, joint_offset: 1.2 },
            vec![
                Link { mass: 10.0, inertia: 0.0, length: 2.0, com: 0.0 },
                Link { mass: 70.0, inertia: 9.0, length: 0.7, com: 1.0 },
                Link { mass: 3.0, inertia: 0.2, length: 4.0, com: 0.3 },
            ],
        )
        .unwrap()
    }

    #[test]
    fn derivatives_match_finite_differences_of_the_definition() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let h = 1e-5;
        for (a, b) in [(0.3, -1.2), (-2.5, 2.9), (1.7, 0.05), (-0.01, -3.1)] {
            let d1 = (m_jac(&r, a + h, b) - m_jac(&r, a - h, b)) / (2.0 * h);
            let d2 = (m_jac(&r, a, b + h) - m_jac(&r, a, b - h)) / (2.0 * h);
            assert!((m.d_theta1(a, b) - d1).abs() <= 1e-7 * m.bound(), "∂θ1 at ({a},{b})");
            assert!((m.d_theta2(a, b) - d2).abs() <= 1e-7 * m.bound(), "∂θ2 at ({a},{b})");
        }
    }

    #[test]
    fn m_is_odd_property_2() {
        let r = Robot::paper();
        let scale = SingularFunction::new(&r).unwrap().bound();
        for (a, b, t3) in [(0.3, -1.2, 0.5), (-2.5, 2.9, -1.0), (1.7, 0.05, 3.0)] {
            let plus = numerator(&r, &state(a, b, t3, 0.2)).unwrap();
            let minus = numerator(&r, &state(-a, -b, -0.7, 1.9)).unwrap();
            assert!((plus + minus).abs() <= 1e-12 * scale);
        }
    }

    #[test]
    fn grids_are_exact_and_symmetric() {
        assert_eq!(grid_count(2f64.to_radians()), 180);
        assert_eq!(grid_count(0.1f64.to_radians()), 3600);
        assert_eq!(grid_count(7f64.to_radians()), 52); // 360/7 = 51.4: step rounded down
        assert_eq!(grid_count(PI), 2);
        let n = 180;
        assert_eq!(grid_point(0, n), -PI);
        assert_eq!(grid_point(90, n), 0.0);
        for k in 1..n {
            assert_eq!(grid_point(n - k, n), -grid_point(k, n));
        }
        assert_eq!(wrap(PI), -PI);
        assert_eq!(wrap(-PI), -PI);
        assert!((wrap(3.0 * PI + 0.1) - (-PI + 0.1)).abs() < 1e-14);
    }

    #[test]
    fn paper_surface_roots_are_roots_of_the_kinematic_m_and_of_kappa() {
        let r = Robot::paper();
        let s = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        assert_eq!(s.step, 2f64.to_radians());
        let max_m = max_abs_m(&r);
        assert!(!s.roots.is_empty());
        // Random θ3 and base attitude for each root (Property 1: neither matters).
        let mut rng = 0x2545F4914F6CDD1Du64;
        let mut uniform = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            -PI + 2.0 * PI * (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for &(a, b) in &s.roots {
            assert!((-PI..PI).contains(&a) && (-PI..PI).contains(&b));
            let (t3, phi0) = (uniform(), uniform());
            let v = numerator(&r, &state(a, b, t3, phi0)).unwrap();
            assert!(v.abs() <= 1e-10 * max_m, "|M({a}, {b})| = {v}");
            // κ from the Jacobian alone, against κ's own maximum on a grid at the same θ3, φ0.
            let kappa = r.kappa(&state(a, b, t3, phi0)).unwrap();
            let kmax = (0..72)
                .flat_map(|i| (0..72).map(move |k| (i, k)))
                .map(|(i, k)| {
                    let g = |v: usize| -PI + 5f64.to_radians() * v as f64;
                    r.kappa(&state(g(i), g(k), t3, phi0)).unwrap()
                })
                .fold(0.0, f64::max);
            assert!(kappa <= 1e-10 * kmax, "κ({a}, {b}) = {kappa}, κ max {kmax}");
        }
        // Sorted, no duplicates (exact zeros such as M(0, 0) = 0 kept once).
        for w in s.roots.windows(2) {
            assert!(w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[1].1 - w[0].1 > 1e-9), "{w:?}");
        }
        let origin = s.roots.iter().filter(|p| p.0 == 0.0 && p.1.abs() < 1e-12).count();
        assert_eq!(origin, 1);
        let seam = s.roots.iter().filter(|p| p.0 == 0.0 && (p.1.abs() - PI).abs() < 1e-12).count();
        assert_eq!(seam, 1, "M(0, ±π) = 0 once");
    }

    #[test]
    fn no_sign_change_on_a_fine_grid_is_missed() {
        let r = Robot::paper();
        let m = SingularFunction::new(&r).unwrap();
        let sub = SurfaceOptions::default().subgrid_step;
        // Every 4th column of the default 2° grid (the ±180° and 0° columns among them), plus
        // off-grid columns.
        let mut cols: Vec<f64> = (0..180).step_by(4).map(|j| grid_point(j, 180)).collect();
        // (near ±π: off-grid columns just inside the seam)
        cols.extend([0.0123, -1.9876, 2.7, -PI + 2e-6, PI - 2e-6]);
        for t1 in cols {
            let roots = section_roots(&m, t1, sub).unwrap();
            let changes = brute_sign_changes(&r, t1, 36000); // 0.01°
            for iv in &changes {
                assert!(
                    roots.iter().any(|&x| in_interval(x, *iv)),
                    "θ1 = {t1}: sign change in {iv:?} has no root; roots {roots:?}"
                );
            }
            // And the other way round: the closed form has exactly these roots.
            let exact = closed_form_roots(&m.section(t1));
            assert_eq!(roots.len(), exact.len(), "θ1 = {t1}");
            for e in &exact {
                assert!(
                    roots.iter().any(|x| angle_diff(*x, *e).abs() <= 1e-12),
                    "θ1 = {t1}: exact root {e} not in {roots:?}"
                );
            }
        }
    }

    #[test]
    fn close_and_double_roots_are_found_for_any_subgrid() {
        // M = α + R cos(θ2 − 0.3): roots 0.3 ± acos(−α/R), 2.8e-5 rad apart for α = −R(1 − 1e-10),
        // far below any sub-grid step; a double root for α = −R.
        let (b, g) = (0.3f64.cos(), 0.3f64.sin());
        for sub in [1f64.to_radians(), 0.01f64.to_radians(), PI] {
            let grid = Subgrid::new(sub);
            let close = Section { theta1: 0.0, alpha: -(1.0 - 1e-10), beta: b, gamma: g };
            let roots = grid.roots(&close);
            let exact = closed_form_roots(&close);
            assert_eq!(roots.len(), 2, "{roots:?}");
            for (x, e) in roots.iter().zip(&exact) {
                assert!((x - e).abs() <= 1e-9, "{x} vs {e}"); // double-root conditioning
                assert!(close.value(*x).abs() <= 1e-15);
            }
            let double = Section { alpha: -1.0, ..close };
            let roots = grid.roots(&double);
            assert_eq!(roots.len(), 1, "{roots:?}");
            assert!((roots[0] - 0.3).abs() <= 1e-15);
            let none = Section { alpha: -(1.0 + 1e-9), ..close };
            assert!(grid.roots(&none).is_empty());
        }
    }

    #[test]
    fn property_2_symmetry_of_the_sweep() {
        for step in [2.0f64, 7.0, 15.0] {
            let opts = SurfaceOptions { step: step.to_radians(), ..SurfaceOptions::default() };
            let s = singular_surface(&Robot::paper(), &opts, None).unwrap();
            assert_symmetric(&s);
        }
    }

    fn assert_symmetric(s: &Surface) {
        for &(a, b) in &s.roots {
            let (ma, mb) = (wrap(-a), wrap(-b));
            // The grid is exactly symmetric, except that the column fl(−π) mirrors to fl(π),
            // 2.4e-16 away on the circle: the root moves by that times the slope dθ2/dθ1.
            let (g1, g2) = s.function.gradient(a, b);
            let tol = 1e-12 + 4e-16 * (g1 / g2).abs();
            assert!(
                s.roots.iter().any(|&(x, y)| x == ma && angle_diff(y, mb).abs() <= tol),
                "({a}, {b}) has no mirror root"
            );
        }
    }

    fn assert_branches_valid(robot: &Robot, s: &Surface, h0: f64) {
        let max_m = max_abs_m(robot);
        assert!(!s.branches.is_empty());
        for b in &s.branches {
            assert!(b.len() >= 2);
            for p in b {
                assert!(p.0.abs() <= PI + 1e-12 && p.1.abs() <= PI + 1e-12, "{p:?}");
                let v = m_jac(robot, p.0, p.1);
                assert!(v.abs() <= 1e-10 * max_m, "branch point {p:?}: M = {v}");
            }
            for w in b.windows(2) {
                let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
                assert!(d <= 1.5 * h0, "gap {d} between {:?} and {:?}", w[0], w[1]);
            }
            // Each piece is closed, or ends on the border of the square.
            let on_border =
                |p: &(f64, f64)| (p.0.abs() - PI).abs() < 1e-9 || (p.1.abs() - PI).abs() < 1e-9;
            let closed = (b[0].0 - b[b.len() - 1].0).hypot(b[0].1 - b[b.len() - 1].1) < 1e-9;
            assert!(
                closed || (on_border(&b[0]) && on_border(&b[b.len() - 1])),
                "open piece from {:?} to {:?}",
                b[0],
                b[b.len() - 1]
            );
        }
        // Every sweep root is on a traced curve (within a chord's sagitta of a vertex).
        for &(a, c) in &s.roots {
            let near = s
                .branches
                .iter()
                .flatten()
                .any(|p| angle_diff(p.0, a).abs().hypot(angle_diff(p.1, c).abs()) <= 0.75 * h0);
            assert!(near, "root ({a}, {c}) is on no branch");
        }
    }

    #[test]
    fn paper_branches_are_connected_curves_on_m_zero() {
        let r = Robot::paper();
        let opts = SurfaceOptions::default();
        let s = singular_surface(&r, &opts, None).unwrap();
        assert_branches_valid(&r, &s, opts.trace_step);
    }

    /// A short, high-inertia second link: the curves wind around θ2 near θ1 = 0 and θ1 = π,
    /// with turning points (vertical tangents) in θ1; most columns have no root.
    fn flywheel_robot() -> Robot {
        Robot::new(
            None,
            Base { mass: 100.0, inertia: 10.0, joint_offset: 3.0 },
            vec![
                Link { mass: 10.0, inertia: 0.1, length: 2.0, com: 0.5 },
                Link { mass: 10.0, inertia: 50.0, length: 0.3, com: 0.5 },
                Link { mass: 1.0, inertia: 0.01, length: 0.5, com: 0.5 },
            ],
        )
        .unwrap()
    }

    #[test]
    fn curves_with_turning_points() {
        let r = flywheel_robot();
        let opts = SurfaceOptions::default();
        let s = singular_surface(&r, &opts, None).unwrap();
        let columns_with_roots =
            s.roots.iter().map(|p| p.0.to_bits()).collect::<std::collections::BTreeSet<_>>();
        assert!(columns_with_roots.len() < 30, "{}", columns_with_roots.len());
        assert_branches_valid(&r, &s, opts.trace_step);
        assert_symmetric(&s);
        // The turning point θ1* (|α| = R, a double root) by bisection; just inside it the two
        // roots are 6.5e-4 rad (1e-8 from θ1*) or 6.5e-6 rad (1e-12) apart, and both are found.
        let m = s.function;
        let excess = |t1: f64| {
            let sec = m.section(t1);
            sec.alpha.abs() - sec.beta.hypot(sec.gamma)
        };
        let (mut lo, mut hi) = (0.0, 0.5);
        assert!(excess(lo) < 0.0 && excess(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) < 0.0 { lo = mid } else { hi = mid }
        }
        for t1 in [lo - 1e-12, lo - 1e-8, -(lo - 1e-8)] {
            let roots = section_roots(&m, t1, opts.subgrid_step).unwrap();
            let exact = closed_form_roots(&m.section(t1));
            assert_eq!(roots.len(), 2, "θ1 = {t1}: {roots:?}");
            // Both roots in one sub-grid interval: a sign test on the grid alone misses them.
            assert!(angle_diff(roots[1], roots[0]).abs() < 0.1 * opts.subgrid_step);
            for e in &exact {
                assert!(roots.iter().any(|x| angle_diff(*x, *e).abs() <= 1e-9), "θ1 = {t1}");
            }
            for iv in brute_sign_changes(&r, t1, 36000) {
                assert!(roots.iter().any(|&x| in_interval(x, iv)), "θ1 = {t1}: missed {iv:?}");
            }
        }
        assert!(section_roots(&m, hi + 1e-8, opts.subgrid_step).unwrap().is_empty());
        assert!(section_roots(&m, 0.1, 0.0).is_err());
        assert!(section_roots(&m, f64::NAN, 0.1).is_err());
    }

    #[test]
    fn progress_is_reported_for_every_column() {
        let calls = AtomicUsize::new(0);
        let last = AtomicUsize::new(0);
        let cb = |done: usize, total: usize| {
            assert_eq!(total, 36);
            calls.fetch_add(1, Ordering::Relaxed);
            last.fetch_max(done, Ordering::Relaxed);
        };
        let opts = SurfaceOptions { step: 10f64.to_radians(), ..SurfaceOptions::default() };
        singular_surface(&Robot::paper(), &opts, Some(&cb)).unwrap();
        assert_eq!(calls.load(Ordering::Relaxed), 36);
        assert_eq!(last.load(Ordering::Relaxed), 36);
    }

    #[test]
    fn bad_input_is_an_error() {
        let r = Robot::paper();
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY, 3.2] {
            let opts = SurfaceOptions { step, ..SurfaceOptions::default() };
            let e = singular_surface(&r, &opts, None).unwrap_err();
            assert!(e.to_string().contains("surface step"), "{e}");
        }
        let opts = SurfaceOptions { subgrid_step: 0.0, ..SurfaceOptions::default() };
        assert!(singular_surface(&r, &opts, None).is_err());
        let opts = SurfaceOptions { trace_step: 0.5, ..SurfaceOptions::default() };
        assert!(singular_surface(&r, &opts, None).is_err());
        let two = Robot::new(None, *r.base(), r.links()[..2].to_vec()).unwrap();
        assert_eq!(
            singular_surface(&two, &SurfaceOptions::default(), None).unwrap_err(),
            Error::NeedsThreeLinks { links: 2 }
        );
        assert!(numerator(&two, &State::new(0.0, vec![0.0, 0.0])).is_err());
    }

    #[test]
    fn deterministic() {
        let r = Robot::paper();
        let a = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        let b = singular_surface(&r, &SurfaceOptions::default(), None).unwrap();
        assert_eq!(a, b);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        #[test]
        fn random_robots_closed_form_matches_definition(
            robot in robot_strategy(),
            a in -PI..PI, b in -PI..PI, t3 in -PI..PI, phi0 in -PI..PI,
        ) {
            let m = SingularFunction::new(&robot).unwrap();
            let scale = m.bound();
            let v = numerator(&robot, &state(a, b, t3, phi0)).unwrap();
            prop_assert!((m.value(a, b) - v).abs() <= 1e-11 * scale);
            prop_assert!((m_jac(&robot, a, b) - v).abs() <= 1e-12 * scale, "θ3 dependence");
            let mirrored = numerator(&robot, &state(-a, -b, -t3, 0.3)).unwrap();
            prop_assert!((v + mirrored).abs() <= 1e-12 * scale, "M not odd");
        }

        #[test]
        fn random_robots_surface(robot in robot_strategy()) {
            let opts = SurfaceOptions { step: 12f64.to_radians(), ..SurfaceOptions::default() };
            let s = singular_surface(&robot, &opts, None).unwrap();
            let m = s.function;
            let max_m = max_abs_m(&robot);
            for &(a, b) in &s.roots {
                let v = m_jac(&robot, a, b);
                prop_assert!(v.abs() <= 1e-10 * max_m, "|M({}, {})| = {}", a, b, v);
            }
            assert_symmetric(&s);
            assert_branches_valid(&robot, &s, opts.trace_step);
            // Every sweep column against the closed form and a 0.05° brute grid.
            let n = grid_count(opts.step);
            for j in 0..n {
                let t1 = grid_point(j, n);
                let col: Vec<f64> = s.roots.iter().filter(|p| p.0 == t1).map(|p| p.1).collect();
                for iv in brute_sign_changes(&robot, t1, 7200) {
                    prop_assert!(col.iter().any(|&x| in_interval(x, iv)), "missed {:?}", iv);
                }
                let exact = closed_form_roots(&m.section(t1));
                prop_assert_eq!(col.len(), exact.len());
            }
        }
    }

    #[test]
    fn extreme_robots_in_range_stay_finite() {
        // Corners of the accepted ranges: the surface coefficients and the Jacobian are
        // finite (the ranges are chosen for this).
        use crate::model::{Base, INERTIA_RANGE, LENGTH_RANGE, Link, MASS_RANGE};
        let (m0, m1) = MASS_RANGE;
        let (l0, l1) = LENGTH_RANGE;
        for (mb, ib, ml, il, len) in [
            (m1, INERTIA_RANGE.0, m1, INERTIA_RANGE.1, l1),
            (m0, INERTIA_RANGE.1, m1, 0.0, l1),
            (m1, INERTIA_RANGE.0, m0, 0.0, l0),
        ] {
            let link = Link { mass: ml, inertia: il, length: len, com: 0.5 };
            let r =
                Robot::new(None, Base { mass: mb, inertia: ib, joint_offset: len }, vec![link; 3])
                    .unwrap();
            let m = SingularFunction::new(&r).unwrap();
            assert!(m.coefficients().iter().all(|c| c.is_finite()), "{:?}", m.coefficients());
            let s = State::new(0.3, vec![0.1, 0.7, -0.4]);
            let j = r.jacobian(&s);
            assert!(j.iter().all(|v| v.is_finite()), "{j}");
            assert!(r.kappa(&s).unwrap().is_finite());
        }
    }
}
