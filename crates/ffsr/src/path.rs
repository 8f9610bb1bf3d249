//! Desired end-effector paths `X_d(τ)`, `Ẋ_d(τ)` in path time `τ` (paper Sec. 6, Eqs. 85–90).
//!
//! Every path here is given by its velocity in closed form and its position by the *exact*
//! integral of that velocity, so a planner samples `X_d` and `Ẋ_d` at any `τ` without
//! accumulating steps. Coordinates are ordered like the rows of `J_g`: `(φ_e, x, y)`, in rad
//! and m (rates rad/s and m/s). Outside `[0, duration]` a path rests at its end points with zero
//! velocity. Attitudes are never wrapped: a path is a continuous curve in `φ_e`.

use crate::error::Error;
use crate::kinematics::Pose;

/// Names of the three pose coordinates, as used in error messages and scenario files.
pub const COORDINATES: [&str; 3] = ["attitude", "x", "y"];

/// A symmetric trapezoidal velocity profile of one coordinate (Eqs. 85–87): the rate ramps
/// linearly from 0 to `rate` over `ramp` seconds, cruises, and ramps back to 0 over the last
/// `ramp` seconds of `duration`. `ramp = 0` is a rectangular profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    /// Cruise rate, rad/s (attitude) or m/s (position); any sign.
    pub rate: f64,
    /// Ramp time at each end, s, `0 ≤ ramp ≤ duration/2`.
    pub ramp: f64,
    /// Total motion time, s, `> 0`.
    pub duration: f64,
}

impl Trapezoid {
    /// Validates the profile; `field` prefixes the messages (e.g. `path.x`).
    pub fn new(rate: f64, ramp: f64, duration: f64, field: &str) -> Result<Trapezoid, Error> {
        let bad = |name: &str, message: String| Error::InvalidParameter {
            field: format!("{field}.{name}"),
            message,
        };
        for (name, v) in [("rate", rate), ("ramp", ramp), ("duration", duration)] {
            if !v.is_finite() {
                return Err(bad(name, format!("must be a finite number, got {v}")));
            }
        }
        if duration <= 0.0 {
            return Err(bad("duration", format!("must be > 0 s, got {duration}")));
        }
        if ramp < 0.0 || 2.0 * ramp > duration {
            return Err(bad(
                "ramp",
                format!("must be in [0, duration/2] = [0, {}] s, got {ramp}", duration / 2.0),
            ));
        }
        Ok(Trapezoid { rate, ramp, duration })
    }

    /// Velocity at path time `τ` (zero outside `[0, duration]`).
    pub fn velocity(&self, tau: f64) -> f64 {
        let Trapezoid { rate, ramp, duration } = *self;
        if !(0.0..=duration).contains(&tau) {
            0.0
        } else if tau < ramp {
            rate * tau / ramp
        } else if tau <= duration - ramp {
            rate
        } else {
            rate * (duration - tau) / ramp
        }
    }

    /// Displacement from `τ = 0`, the exact integral of [`Trapezoid::velocity`]:
    /// `r τ²/(2a)` on the first ramp, `r (τ − a/2)` cruising,
    /// `r (D − a) − r (D − τ)²/(2a)` on the last ramp, `r (D − a)` after the end.
    pub fn displacement(&self, tau: f64) -> f64 {
        let Trapezoid { rate, ramp, duration } = *self;
        if tau <= 0.0 {
            0.0
        } else if tau >= duration {
            rate * (duration - ramp)
        } else if tau < ramp {
            rate * tau * tau / (2.0 * ramp)
        } else if tau <= duration - ramp {
            rate * (tau - 0.5 * ramp)
        } else {
            let rest = duration - tau;
            rate * (duration - ramp) - rate * rest * rest / (2.0 * ramp)
        }
    }
}

/// How a waypoint path is interpolated between its knots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight segments at constant velocity (the velocity jumps at the knots).
    Linear,
    /// A `C²` cubic spline per coordinate, clamped to zero velocity at both ends
    /// (rest-to-rest motion).
    Cubic,
}

/// One knot of a waypoint path: pose reached at path time `time` (s, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Path time `τ` of the knot, s (after the previous knot; the start is at `τ = 0`).
    pub time: f64,
    /// The end-effector pose at the knot (rad, m).
    pub pose: Pose,
}

/// Knot times and, per coordinate, knot values and knot slopes (Hermite form).
#[derive(Debug, Clone, PartialEq)]
struct Knots {
    times: Vec<f64>,
    values: [Vec<f64>; 3],
    /// Knot velocities; empty for linear interpolation.
    slopes: [Vec<f64>; 3],
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Trapezoid([Trapezoid; 3]),
    Waypoints(Interpolation, Knots),
}

/// A desired end-effector path `X_d(τ)` starting at a given pose at `τ = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesiredPath {
    start: Pose,
    kind: Kind,
    duration: f64,
}

fn pose_array(p: Pose) -> [f64; 3] {
    [p.attitude, p.x, p.y]
}

fn check_pose(p: Pose, what: &str) -> Result<(), Error> {
    if pose_array(p).iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NotFinite { what: what.into() })
    }
}

/// Slopes of the clamped cubic spline (zero end slopes) through `(t_i, y_i)`, from the `C²`
/// conditions at the interior knots (de Boor):
/// `h_i s_{i−1} + 2(h_{i−1} + h_i) s_i + h_{i−1} s_{i+1} = 3(h_i δ_{i−1} + h_{i−1} δ_i)`,
/// `h_i = t_{i+1} − t_i`, `δ_i = (y_{i+1} − y_i)/h_i`; a diagonally dominant tridiagonal system
/// solved by the Thomas algorithm.
fn clamped_spline_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut s = vec![0.0; n];
    if n < 3 {
        return s;
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // Unknowns s_1..s_{n−2}; s_0 = s_{n−1} = 0.
    let m = n - 2;
    let mut diag = vec![0.0; m];
    let mut rhs = vec![0.0; m];
    let mut lower = vec![0.0; m];
    let mut upper = vec![0.0; m];
    for k in 0..m {
        let i = k + 1;
        lower[k] = h[i];
        diag[k] = 2.0 * (h[i - 1] + h[i]);
        upper[k] = h[i - 1];
        rhs[k] = 3.0 * (h[i] * d[i - 1] + h[i - 1] * d[i]);
    }
    for k in 1..m {
        let w = lower[k] / diag[k - 1];
        diag[k] -= w * upper[k - 1];
        rhs[k] -= w * rhs[k - 1];
    }
    let mut x = vec![0.0; m];
    x[m - 1] = rhs[m - 1] / diag[m - 1];
    for k in (0..m - 1).rev() {
        x[k] = (rhs[k] - upper[k] * x[k + 1]) / diag[k];
    }
    s[1..n - 1].copy_from_slice(&x);
    s
}

impl DesiredPath {
    /// One trapezoidal velocity profile per coordinate `(φ_e, x, y)`, from `start`.
    /// The path lasts as long as the longest profile.
    pub fn trapezoid(start: Pose, profiles: [Trapezoid; 3]) -> Result<DesiredPath, Error> {
        check_pose(start, "path start pose")?;
        for (p, name) in profiles.iter().zip(COORDINATES) {
            Trapezoid::new(p.rate, p.ramp, p.duration, &format!("path.{name}"))?;
        }
        let duration = profiles.iter().map(|p| p.duration).fold(0.0, f64::max);
        Ok(DesiredPath { start, kind: Kind::Trapezoid(profiles), duration })
    }

    /// The paper's profiles (Eqs. 85–90 as corrected in docs/paper-notes.md: `v_y` = 0.04 m/s): 15 s,
    /// attitude −0.07 °/s with 0.35 s ramps, x −0.05 m/s with 0.25 s ramps, y +0.04 m/s with
    /// 0.20 s ramps (all ramps at 0.2 °/s² or 0.2 m/s²).
    pub fn paper_profiles() -> [Trapezoid; 3] {
        [
            Trapezoid { rate: (-0.07f64).to_radians(), ramp: 0.35, duration: 15.0 },
            Trapezoid { rate: -0.05, ramp: 0.25, duration: 15.0 },
            Trapezoid { rate: 0.04, ramp: 0.20, duration: 15.0 },
        ]
    }

    /// The paper's Section 6 path from `start` (the initial end-effector pose).
    pub fn paper(start: Pose) -> Result<DesiredPath, Error> {
        DesiredPath::trapezoid(start, DesiredPath::paper_profiles())
    }

    /// A path from `start` (at `τ = 0`) through `waypoints` (times strictly increasing, > 0).
    pub fn waypoints(
        start: Pose,
        waypoints: &[Waypoint],
        interpolation: Interpolation,
    ) -> Result<DesiredPath, Error> {
        check_pose(start, "path start pose")?;
        if waypoints.is_empty() {
            return Err(Error::InvalidParameter {
                field: "path.waypoints".into(),
                message: "must list at least one waypoint".into(),
            });
        }
        let mut times = vec![0.0];
        let mut values: [Vec<f64>; 3] = Default::default();
        for (c, v) in values.iter_mut().enumerate() {
            v.push(pose_array(start)[c]);
        }
        for (i, w) in waypoints.iter().enumerate() {
            let field = format!("path.waypoints[{}]", i + 1);
            let prev = *times.last().expect("starts with τ = 0");
            if !w.time.is_finite() || w.time <= prev {
                return Err(Error::InvalidParameter {
                    field: format!("{field}.t"),
                    message: format!(
                        "must be finite and greater than the previous knot time {prev} s \
                         (the path starts at the initial pose at τ = 0), got {}",
                        w.time
                    ),
                });
            }
            check_pose(w.pose, &field)?;
            times.push(w.time);
            for (c, v) in values.iter_mut().enumerate() {
                v.push(pose_array(w.pose)[c]);
            }
        }
        let slopes: [Vec<f64>; 3] = match interpolation {
            Interpolation::Linear => Default::default(),
            Interpolation::Cubic => {
                std::array::from_fn(|c| clamped_spline_slopes(&times, &values[c]))
            }
        };
        let duration = *times.last().expect("non-empty");
        Ok(DesiredPath {
            start,
            kind: Kind::Waypoints(interpolation, Knots { times, values, slopes }),
            duration,
        })
    }

    /// Path length in path time, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The pose at `τ = 0`.
    pub fn start(&self) -> Pose {
        self.start
    }

    /// `X_d(τ)` and `Ẋ_d(τ)` (rad, m; rad/s, m/s).
    #[allow(clippy::needless_range_loop)] // c indexes several parallel per-coordinate arrays
    pub fn sample(&self, tau: f64) -> (Pose, [f64; 3]) {
        let s = pose_array(self.start);
        let mut pos = [0.0; 3];
        let mut vel = [0.0; 3];
        match &self.kind {
            Kind::Trapezoid(p) => {
                for c in 0..3 {
                    pos[c] = s[c] + p[c].displacement(tau);
                    vel[c] = p[c].velocity(tau);
                }
            }
            Kind::Waypoints(interp, k) => {
                let t = &k.times;
                let last = t.len() - 1;
                if tau <= 0.0 || tau >= t[last] {
                    let i = if tau <= 0.0 { 0 } else { last };
                    for c in 0..3 {
                        pos[c] = k.values[c][i];
                    }
                } else {
                    // Segment i with t_i ≤ τ < t_{i+1}.
                    let i = t.partition_point(|&x| x <= tau) - 1;
                    let h = t[i + 1] - t[i];
                    let u = (tau - t[i]) / h;
                    for c in 0..3 {
                        let (y0, y1) = (k.values[c][i], k.values[c][i + 1]);
                        match interp {
                            Interpolation::Linear => {
                                pos[c] = y0 + (y1 - y0) * u;
                                vel[c] = (y1 - y0) / h;
                            }
                            Interpolation::Cubic => {
                                let (m0, m1) = (k.slopes[c][i], k.slopes[c][i + 1]);
                                // Cubic Hermite basis on [0, 1].
                                let u2 = u * u;
                                let u3 = u2 * u;
                                pos[c] = (2.0 * u3 - 3.0 * u2 + 1.0) * y0
                                    + (u3 - 2.0 * u2 + u) * h * m0
                                    + (-2.0 * u3 + 3.0 * u2) * y1
                                    + (u3 - u2) * h * m1;
                                vel[c] = ((6.0 * u2 - 6.0 * u) * (y0 - y1)) / h
                                    + (3.0 * u2 - 4.0 * u + 1.0) * m0
                                    + (3.0 * u2 - 2.0 * u) * m1;
                            }
                        }
                    }
                }
            }
        }
        (Pose::new(pos[0], pos[1], pos[2]), vel)
    }

    /// `X_d(τ)`.
    pub fn pose(&self, tau: f64) -> Pose {
        self.sample(tau).0
    }

    /// `Ẋ_d(τ)`.
    pub fn velocity(&self, tau: f64) -> [f64; 3] {
        self.sample(tau).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> Pose {
        Pose::new(5f64.to_radians(), 14.151, 0.513)
    }

    /// Composite Gauss–Legendre (3 points) of the velocity over `[a, b]` in `n` pieces: exact
    /// for the piecewise-polynomial velocities here when the pieces do not straddle a join, and
    /// accurate to the rounding level otherwise with many pieces.
    fn integral(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let g = [(-(0.6f64).sqrt(), 5.0 / 9.0), (0.0, 8.0 / 9.0), ((0.6f64).sqrt(), 5.0 / 9.0)];
        let h = (b - a) / n as f64;
        (0..n)
            .map(|k| {
                let m = a + h * (k as f64 + 0.5);
                g.iter().map(|(x, w)| w * f(m + 0.5 * h * x)).sum::<f64>() * 0.5 * h
            })
            .sum()
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn trapezoid_position_is_the_integral_of_velocity() {
        let path = DesiredPath::paper(start()).unwrap();
        for tau in [0.1, 0.2, 0.25, 0.3, 0.35, 1.0, 7.3, 14.7, 14.8, 14.9, 15.0, 16.0] {
            let p = pose_array(path.pose(tau));
            for c in 0..3 {
                // Pieces of 0.05 s put every ramp join (0.2, 0.25, 0.35, 14.65, 14.75, 14.8)
                // on a piece boundary, so the quadrature is exact up to rounding.
                let n = ((tau.min(15.0) / 0.05).round() as usize).max(1);
                let span = tau.min(15.0);
                let i = integral(|s| path.velocity(s)[c], 0.0, span, n);
                assert!((p[c] - pose_array(start())[c] - i).abs() < 1e-13, "τ={tau} c={c}");
            }
        }
    }

    #[test]
    fn trapezoid_is_continuous_at_the_ramp_joins() {
        let path = DesiredPath::paper(start()).unwrap();
        for (c, prof) in DesiredPath::paper_profiles().iter().enumerate() {
            for join in [0.0, prof.ramp, prof.duration - prof.ramp, prof.duration] {
                let eps = 1e-9;
                let (a, va) = path.sample(join - eps);
                let (b, vb) = path.sample(join + eps);
                // Across the join the position moves by 2ε·v (+ O(ε²)); a jump would show.
                let v = path.velocity(join)[c];
                let d = (pose_array(b)[c] - pose_array(a)[c] - 2.0 * eps * v).abs();
                assert!(d < 1e-14, "position jump {d} at {join}");
                // The velocity is continuous; its slope is 0.2 units/s², so 2 ns change it by
                // ≈ 4e-10.
                assert!((va[c] - vb[c]).abs() < 1e-9, "velocity jump at {join}");
            }
        }
    }

    #[test]
    fn paper_end_values_match_eqs_88_to_90() {
        let s = start();
        let path = DesiredPath::paper(s).unwrap();
        let end = path.pose(15.0);
        // Analytic: each coordinate moves rate·(D − ramp).
        let d_att = (-0.07f64).to_radians() * (15.0 - 0.35);
        assert!((end.attitude - (s.attitude + d_att)).abs() < 1e-15);
        assert!((end.x - (s.x - 0.05 * 14.75)).abs() < 1e-14);
        assert!((end.y - (s.y + 0.04 * 14.8)).abs() < 1e-14);
        // Printed values (rounded): 3.987 − 0.07·0.35 + 0.1·0.35² ≈ 3.975°, 13.42 − 0.05·0.25
        // + 0.1·0.25² ≈ 13.414 m, 1.101 + 0.042·0.2 − 0.1·0.2² ≈ 1.105 m.
        assert!((end.attitude.to_degrees() - 3.9745).abs() < 1e-3);
        assert!((end.x - 13.4135).abs() < 1e-3);
        assert!((end.y - 1.105).abs() < 1e-3);
        // Printed intermediate value φ_e(0.35) = 4.988°.
        assert!((path.pose(0.35).attitude.to_degrees() - 4.98775).abs() < 1e-12);
        assert_eq!(path.velocity(15.0), [0.0; 3]);
        assert_eq!(path.velocity(-1.0), [0.0; 3]);
        assert_eq!(path.pose(20.0), end);
    }

    #[test]
    fn trapezoid_validation_names_the_field() {
        let e = Trapezoid::new(1.0, 3.0, 5.0, "path.x").unwrap_err();
        assert!(e.to_string().starts_with("path.x.ramp must be in [0, duration/2]"), "{e}");
        let e = Trapezoid::new(1.0, 0.0, 0.0, "path.y").unwrap_err();
        assert!(e.to_string().starts_with("path.y.duration must be > 0"), "{e}");
        let e = Trapezoid::new(f64::NAN, 0.0, 1.0, "path.y").unwrap_err();
        assert!(e.to_string().contains("path.y.rate must be a finite number"), "{e}");
        // Rectangular profile: position still exact.
        let t = Trapezoid::new(2.0, 0.0, 1.0, "p").unwrap();
        assert_eq!(t.displacement(0.5), 1.0);
        assert_eq!(t.displacement(3.0), 2.0);
    }

    fn wps() -> Vec<Waypoint> {
        vec![
            Waypoint { time: 1.0, pose: Pose::new(0.2, 14.0, 1.0) },
            Waypoint { time: 2.5, pose: Pose::new(0.1, 13.5, 1.2) },
            Waypoint { time: 4.0, pose: Pose::new(0.15, 13.8, 0.6) },
        ]
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn waypoint_paths_pass_through_the_knots_and_integrate_exactly() {
        for interp in [Interpolation::Linear, Interpolation::Cubic] {
            let path = DesiredPath::waypoints(start(), &wps(), interp).unwrap();
            assert_eq!(path.duration(), 4.0);
            assert_eq!(path.pose(0.0), start());
            for w in wps() {
                let p = pose_array(path.pose(w.time));
                for c in 0..3 {
                    assert!((p[c] - pose_array(w.pose)[c]).abs() < 1e-14);
                }
            }
            // Position = start + ∫ velocity; pieces of 0.25 s keep knots on boundaries.
            for tau in [0.5, 1.0, 2.0, 2.5, 3.25, 4.0] {
                let p = pose_array(path.pose(tau));
                for c in 0..3 {
                    let n = (tau / 0.25f64).round() as usize;
                    let i = integral(|s| path.velocity(s)[c], 0.0, tau, n);
                    assert!((p[c] - pose_array(start())[c] - i).abs() < 1e-13, "{interp:?}");
                }
            }
        }
    }

    #[test]
    fn cubic_spline_is_c2_and_rests_at_both_ends() {
        let path = DesiredPath::waypoints(start(), &wps(), Interpolation::Cubic).unwrap();
        assert_eq!(path.velocity(0.0), [0.0; 3]);
        let v_end = path.velocity(4.0 - 1e-12);
        assert!(v_end.iter().all(|v| v.abs() < 1e-10));
        // Acceleration by central differences of the (exact) velocity on both sides of each
        // interior knot: equal when the spline is C².
        for knot in [1.0, 2.5] {
            let h = 1e-5;
            for c in 0..3 {
                let left = (path.velocity(knot - h)[c] - path.velocity(knot - 2.0 * h)[c]) / h;
                let right = (path.velocity(knot + 2.0 * h)[c] - path.velocity(knot + h)[c]) / h;
                // One-sided differences are O(h) off the knot value each; the third derivative
                // is O(1), so the sides agree to ~1e-4 only when the second derivative is
                // continuous (a C¹ spline would jump by O(1)).
                assert!((left - right).abs() < 1e-3, "knot {knot} c {c}: {left} vs {right}");
                // Velocity continuity.
                assert!((path.velocity(knot - 1e-12)[c] - path.velocity(knot)[c]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn waypoint_validation() {
        let mut w = wps();
        w[1].time = 1.0;
        let e = DesiredPath::waypoints(start(), &w, Interpolation::Linear).unwrap_err();
        assert!(e.to_string().starts_with("path.waypoints[2].t must be finite and greater"));
        let e = DesiredPath::waypoints(start(), &[], Interpolation::Cubic).unwrap_err();
        assert!(e.to_string().contains("at least one waypoint"));
        let w0 = [Waypoint { time: 0.0, pose: start() }];
        assert!(DesiredPath::waypoints(start(), &w0, Interpolation::Cubic).is_err());
    }
}
