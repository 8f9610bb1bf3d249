//! Desired end-effector paths `X_d(τ)`, `Ẋ_d(τ)` in path time `τ` (paper Sec. 6, Eqs. 85–90).
//!
//! Every path here is given by its velocity in closed form and its position by the *exact*
//! integral of that velocity, so a planner samples `X_d` and `Ẋ_d` at any `τ` without
//! accumulating steps. Coordinates are ordered like the rows of `J_g`: `(φ_e, x, y)`, in rad
//! and m (rates rad/s and m/s). Outside `[0, duration]` a path rests at its end points with zero
//! velocity. Attitudes are never wrapped: a path is a continuous curve in `φ_e`.

use crate::error::Error;
use crate::kinematics::Pose;
use crate::numeric::hermite::Cubic;

/// Names of the three pose coordinates, as used in error messages and scenario files.
pub const COORDINATES: [&str; 3] = ["attitude", "x", "y"];

/// The scenario file's names of the knot velocities `(φ̇_e, ẋ, ẏ)` of a waypoint.
pub const VELOCITY_FIELDS: [&str; 3] = ["rate_deg_s", "vx", "vy"];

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
    /// (rest-to-rest motion); a knot whose velocity is given keeps it (the spline is `C¹`
    /// there and `C²` at the other knots).
    Cubic,
    /// A `C¹` cubic Hermite curve per coordinate whose knot velocities are the three-point
    /// derivative of the knots, `s_i = (h_i δ_{i−1} + h_{i−1} δ_i)/(h_{i−1} + h_i)`
    /// (`h_i = t_{i+1} − t_i`, `δ_i` the chord slopes), zero at both ends unless given. Local:
    /// a knot moves the curve on its two neighbouring segments only (dense samples, e.g. a
    /// CSV path).
    Hermite,
}

impl Interpolation {
    /// The names of scenario files: `linear`, `cubic`, `hermite`.
    pub const NAMES: [&'static str; 3] = ["linear", "cubic", "hermite"];

    /// `linear`, `cubic` or `hermite`.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Cubic => "cubic",
            Interpolation::Hermite => "hermite",
        }
    }
}

impl std::str::FromStr for Interpolation {
    type Err = Error;
    fn from_str(s: &str) -> Result<Interpolation, Error> {
        match s {
            "linear" => Ok(Interpolation::Linear),
            "cubic" => Ok(Interpolation::Cubic),
            "hermite" => Ok(Interpolation::Hermite),
            other => Err(Error::InvalidArgument {
                what: format!(
                    "path.interpolation: unknown '{other}' (expected {})",
                    Interpolation::NAMES.join(", ")
                ),
            }),
        }
    }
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
    Arc(ArcMotion),
}

/// A circular arc of the end-effector position from the path's start point about `centre`,
/// turning by `sweep` (rad, counter-clockwise positive) with a trapezoidal profile of the
/// turned angle over `duration` with ramps `ramp` (s): the speed along the arc is
/// `r |ψ̇(τ)|`, a trapezoid of cruise speed `r |sweep|/(duration − ramp)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcPath {
    /// The circle's centre `(x, y)`, m.
    pub centre: [f64; 2],
    /// Turned angle, rad, `≠ 0` (counter-clockwise positive; beyond ±2π the arc winds on).
    pub sweep: f64,
    /// Motion time, s, `> 0`.
    pub duration: f64,
    /// Ramp time at each end, s, in `[0, duration/2]`.
    pub ramp: f64,
}

impl ArcPath {
    /// The arc from `start` through `via` to `end` (`(x, y)`, m) on their circumcircle, in the
    /// turning sense that passes `via`. Errors when the three points are (nearly) collinear
    /// or two coincide: no circle, or one of a radius beyond [`MAX_ARC_RADIUS_M`].
    pub fn through(
        start: [f64; 2],
        via: [f64; 2],
        end: [f64; 2],
        duration: f64,
        ramp: f64,
    ) -> Result<ArcPath, Error> {
        // Circumcentre relative to `start`: solve 2 [b; c] X = [|b|²; |c|²], b = via − start,
        // c = end − start (Cramer's rule).
        let b = [via[0] - start[0], via[1] - start[1]];
        let c = [end[0] - start[0], end[1] - start[1]];
        let d = 2.0 * (b[0] * c[1] - b[1] * c[0]);
        let (bb, cc) = (b[0] * b[0] + b[1] * b[1], c[0] * c[0] + c[1] * c[1]);
        let x = (c[1] * bb - b[1] * cc) / d;
        let y = (b[0] * cc - c[0] * bb) / d;
        let radius = x.hypot(y);
        if !(radius.is_finite() && radius <= MAX_ARC_RADIUS_M && bb > 0.0 && cc > 0.0) {
            return Err(Error::InvalidParameter {
                field: "path.arc.via".into(),
                message: "the start, via and end points must be three distinct points off one \
                          line (no circle through them)"
                    .into(),
            });
        }
        let centre = [start[0] + x, start[1] + y];
        let angle = |p: [f64; 2]| (p[1] - centre[1]).atan2(p[0] - centre[0]);
        let (a0, av, ae) = (angle(start), angle(via), angle(end));
        let tau = std::f64::consts::TAU;
        // Counter-clockwise turns from the start to the via and end points, in [0, 2π).
        let ccw = |a: f64| (a - a0).rem_euclid(tau);
        let sweep = if ccw(av) < ccw(ae) { ccw(ae) } else { ccw(ae) - tau };
        Ok(ArcPath { centre, sweep, duration, ramp })
    }
}

/// Largest radius of an arc through three points, m (nearly collinear points give huge ones).
pub const MAX_ARC_RADIUS_M: f64 = 1e6;

/// The arc as sampled: radius, start angle and the angle's profile.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ArcMotion {
    centre: [f64; 2],
    radius: f64,
    angle0: f64,
    turn: Trapezoid,
    attitude: Trapezoid,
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

/// Knot slopes of a cubic spline through `(t_i, y_i)` with the slopes `fixed[i]` where given
/// and zero at the ends where not (clamped, rest to rest): at every other knot the `C²`
/// condition (de Boor)
/// `h_i s_{i−1} + 2(h_{i−1} + h_i) s_i + h_{i−1} s_{i+1} = 3(h_i δ_{i−1} + h_{i−1} δ_i)`,
/// `h_i = t_{i+1} − t_i`, `δ_i = (y_{i+1} − y_i)/h_i`, with the known slopes moved to the right
/// side: a diagonally dominant tridiagonal system solved by the Thomas algorithm.
fn spline_slopes(t: &[f64], y: &[f64], fixed: &[Option<f64>]) -> Vec<f64> {
    let n = t.len();
    let mut s: Vec<f64> = fixed.iter().map(|v| v.unwrap_or(0.0)).collect();
    if n < 3 {
        return s;
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // The unknowns: interior knots without a given slope. Each run of them between known
    // slopes is its own tridiagonal system.
    let free: Vec<bool> = (0..n).map(|i| i > 0 && i < n - 1 && fixed[i].is_none()).collect();
    let mut i = 1;
    while i < n - 1 {
        if !free[i] {
            i += 1;
            continue;
        }
        let first = i;
        while i < n - 1 && free[i] {
            i += 1;
        }
        let run = first..i;
        let m = run.len();
        let (mut diag, mut rhs) = (vec![0.0; m], vec![0.0; m]);
        let (mut lower, mut upper) = (vec![0.0; m], vec![0.0; m]);
        for (k, i) in run.clone().enumerate() {
            lower[k] = h[i];
            diag[k] = 2.0 * (h[i - 1] + h[i]);
            upper[k] = h[i - 1];
            rhs[k] = 3.0 * (h[i] * d[i - 1] + h[i - 1] * d[i]);
        }
        // The known neighbours of the run.
        rhs[0] -= lower[0] * s[first - 1];
        rhs[m - 1] -= upper[m - 1] * s[first + m];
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
        s[run].copy_from_slice(&x);
    }
    s
}

/// Knot slopes of the `C¹` Hermite curve ([`Interpolation::Hermite`]): given ones kept, the
/// three-point derivative at the other interior knots, zero at the ends.
fn hermite_slopes(t: &[f64], y: &[f64], fixed: &[Option<f64>]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            fixed[i].unwrap_or_else(|| {
                if i == 0 || i == n - 1 {
                    return 0.0;
                }
                let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                let (d0, d1) = ((y[i] - y[i - 1]) / h0, (y[i + 1] - y[i]) / h1);
                (h1 * d0 + h0 * d1) / (h0 + h1)
            })
        })
        .collect()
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
        let none = vec![[None; 3]; waypoints.len()];
        DesiredPath::waypoints_with_velocities(start, waypoints, &none, interpolation)
    }

    /// [`DesiredPath::waypoints`] with optional knot velocities `(φ̇_e, ẋ, ẏ)` (rad/s, m/s),
    /// one entry per waypoint (`None`: from the interpolation; a given one is kept, which makes
    /// a cubic spline `C¹` at that knot). Linear interpolation takes none.
    pub fn waypoints_with_velocities(
        start: Pose,
        waypoints: &[Waypoint],
        velocities: &[[Option<f64>; 3]],
        interpolation: Interpolation,
    ) -> Result<DesiredPath, Error> {
        check_pose(start, "path start pose")?;
        if velocities.len() != waypoints.len() {
            return Err(Error::DimensionMismatch {
                expected: waypoints.len(),
                got: velocities.len(),
                what: "waypoint velocities".into(),
            });
        }
        for (i, v) in velocities.iter().enumerate() {
            for (c, v) in v.iter().enumerate() {
                let Some(v) = v else { continue };
                let field = format!("path.waypoints[{}].{}", i + 1, VELOCITY_FIELDS[c]);
                if interpolation == Interpolation::Linear {
                    return Err(Error::InvalidParameter {
                        field,
                        message: "applies to cubic and hermite interpolation (linear segments \
                                  have the chord's velocity)"
                            .into(),
                    });
                }
                if !v.is_finite() {
                    return Err(Error::InvalidParameter {
                        field,
                        message: format!("must be a finite number, got {v}"),
                    });
                }
            }
        }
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
        // Knot 0 is the start, at rest.
        let given = |c: usize| -> Vec<Option<f64>> {
            std::iter::once(None).chain(velocities.iter().map(|v| v[c])).collect()
        };
        let slopes: [Vec<f64>; 3] = match interpolation {
            Interpolation::Linear => Default::default(),
            Interpolation::Cubic => {
                std::array::from_fn(|c| spline_slopes(&times, &values[c], &given(c)))
            }
            Interpolation::Hermite => {
                std::array::from_fn(|c| hermite_slopes(&times, &values[c], &given(c)))
            }
        };
        let duration = *times.last().expect("non-empty");
        Ok(DesiredPath {
            start,
            kind: Kind::Waypoints(interpolation, Knots { times, values, slopes }),
            duration,
        })
    }

    /// The end-effector position on the arc `arc` from `start`'s point (radius
    /// `r = |start − centre|`), `r_e(τ) = c + r (cos ψ, sin ψ)`, `ψ = ψ0 + Ψ(τ)` with `Ψ` the
    /// trapezoid of `arc.sweep` over `arc.duration` (ramps `arc.ramp`), and velocity
    /// `r Ψ̇(τ) (−sin ψ, cos ψ)`: on the circle to rounding, with exactly that speed profile.
    /// The attitude follows `attitude` from `start`'s (a still one: rate 0). The path lasts
    /// the longer of the two.
    pub fn arc(start: Pose, arc: ArcPath, attitude: Trapezoid) -> Result<DesiredPath, Error> {
        check_pose(start, "path start pose")?;
        let bad = |name: &str, message: String| {
            Err(Error::InvalidParameter { field: format!("path.arc.{name}"), message })
        };
        if !arc.centre.iter().all(|v| v.is_finite()) {
            return bad("centre", "must be finite numbers".into());
        }
        if !(arc.sweep.is_finite() && arc.sweep != 0.0) {
            return bad("sweep_deg", format!("must be a finite angle ≠ 0, got {}", arc.sweep));
        }
        let radius = (start.x - arc.centre[0]).hypot(start.y - arc.centre[1]);
        if radius.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return bad("centre", "must differ from the start position (radius 0)".into());
        }
        let rate = arc.sweep / (arc.duration - arc.ramp);
        let turn = Trapezoid::new(rate, arc.ramp, arc.duration, "path.arc")?;
        Trapezoid::new(attitude.rate, attitude.ramp, attitude.duration, "path.attitude")?;
        let angle0 = (start.y - arc.centre[1]).atan2(start.x - arc.centre[0]);
        let duration = arc.duration.max(attitude.duration);
        let motion = ArcMotion { centre: arc.centre, radius, angle0, turn, attitude };
        Ok(DesiredPath { start, kind: Kind::Arc(motion), duration })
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
                            Interpolation::Cubic | Interpolation::Hermite => {
                                let (m0, m1) = (k.slopes[c][i], k.slopes[c][i + 1]);
                                let cubic = Cubic::new(h, y0, y1, m0, m1);
                                let sigma = tau - t[i];
                                pos[c] = cubic.value(sigma);
                                vel[c] = cubic.slope(sigma);
                            }
                        }
                    }
                }
            }
            Kind::Arc(a) => {
                let psi = a.angle0 + a.turn.displacement(tau);
                let (sin, cos) = psi.sin_cos();
                let speed = a.radius * a.turn.velocity(tau);
                pos = [
                    s[0] + a.attitude.displacement(tau),
                    a.centre[0] + a.radius * cos,
                    a.centre[1] + a.radius * sin,
                ];
                vel = [a.attitude.velocity(tau), -speed * sin, speed * cos];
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

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn an_arc_stays_on_its_circle_with_the_trapezoid_speed() {
        let s0 = start();
        let centre = [13.4, 0.9];
        let r = (s0.x - centre[0]).hypot(s0.y - centre[1]);
        let arc = ArcPath { centre, sweep: 100f64.to_radians(), duration: 8.0, ramp: 1.5 };
        let turn = Trapezoid { rate: 2f64.to_radians(), ramp: 0.5, duration: 6.0 };
        let path = DesiredPath::arc(s0, arc, turn).unwrap();
        assert_eq!(path.duration(), 8.0);
        // Cruise speed r·sweep/(D − ramp), ramps linear: the same trapezoid on arc length.
        let cruise = r * arc.sweep / (8.0 - 1.5);
        let speed_law = Trapezoid { rate: cruise, ramp: 1.5, duration: 8.0 };
        for k in 0..=900 {
            let tau = k as f64 * 0.01;
            let (p, v) = path.sample(tau);
            let on = (p.x - centre[0]).hypot(p.y - centre[1]);
            assert!((on - r).abs() < 1e-12 * r, "off the circle by {} at {tau}", on - r);
            let speed = v[1].hypot(v[2]);
            assert!((speed - speed_law.velocity(tau)).abs() < 1e-12, "speed at {tau}");
            // The velocity is tangent: orthogonal to the radius.
            assert!(((p.x - centre[0]) * v[1] + (p.y - centre[1]) * v[2]).abs() < 1e-12);
            assert!((p.attitude - s0.attitude - turn.displacement(tau)).abs() < 1e-15);
        }
        // Position = start + ∫ velocity (pieces of 0.25 s keep the joins on boundaries), and
        // the end point is the start turned by the sweep about the centre.
        for tau in [0.5, 1.5, 3.0, 6.5, 8.0] {
            let p = pose_array(path.pose(tau));
            let n = (tau / 0.25f64).round() as usize;
            for c in 1..3 {
                let i = integral(|t| path.velocity(t)[c], 0.0, tau, n * 8);
                assert!((p[c] - pose_array(s0)[c] - i).abs() < 1e-11, "τ {tau} c {c}");
            }
        }
        let (sa, ca) = arc.sweep.sin_cos();
        let (dx, dy) = (s0.x - centre[0], s0.y - centre[1]);
        let end = path.pose(8.0);
        assert!((end.x - (centre[0] + ca * dx - sa * dy)).abs() < 1e-12);
        assert!((end.y - (centre[1] + sa * dx + ca * dy)).abs() < 1e-12);
        let e = DesiredPath::arc(s0, ArcPath { centre: [s0.x, s0.y], ..arc }, turn);
        assert!(e.unwrap_err().to_string().starts_with("path.arc.centre must differ"));
        let e = DesiredPath::arc(s0, ArcPath { ramp: 5.0, ..arc }, turn).unwrap_err();
        assert!(e.to_string().starts_with("path.arc.ramp must be in [0, duration/2]"), "{e}");
    }

    #[test]
    fn an_arc_through_three_points_passes_them_in_order() {
        let s0 = start();
        let a = [s0.x, s0.y];
        // Points on the circle of radius 0.7 about (13.6, 0.4), clockwise and counter-clockwise.
        let c = [13.6, 0.4];
        let r = (a[0] - c[0]).hypot(a[1] - c[1]);
        let a0 = (a[1] - c[1]).atan2(a[0] - c[0]);
        let at = |d: f64| [c[0] + r * (a0 + d).cos(), c[1] + r * (a0 + d).sin()];
        for (via, end, sweep) in [(0.6, 1.9, 1.9), (-0.6, -2.5, -2.5), (2.0, 4.0, 4.0)] {
            let arc = ArcPath::through(a, at(via), at(end), 5.0, 1.0).unwrap();
            assert!((arc.centre[0] - c[0]).abs() < 1e-12 && (arc.centre[1] - c[1]).abs() < 1e-12);
            assert!((arc.sweep - sweep).abs() < 1e-12, "{} vs {sweep}", arc.sweep);
            let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: 5.0 };
            let path = DesiredPath::arc(s0, arc, still).unwrap();
            let p = path.pose(5.0);
            assert!((p.x - at(end)[0]).abs() < 1e-12 && (p.y - at(end)[1]).abs() < 1e-12);
        }
        let e = ArcPath::through(a, [a[0] + 1.0, a[1]], [a[0] + 2.0, a[1]], 5.0, 1.0);
        assert!(e.unwrap_err().to_string().contains("three distinct points off one line"));
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn given_knot_velocities_are_kept_and_the_spline_is_c2_at_the_others() {
        let w = wps();
        let v = [[None, Some(-0.3), None], [None; 3], [Some(0.05), None, Some(0.2)]];
        let path =
            DesiredPath::waypoints_with_velocities(start(), &w, &v, Interpolation::Cubic).unwrap();
        assert!((path.velocity(1.0)[1] + 0.3).abs() < 1e-14);
        // The last knot's given velocities hold just before it (the path rests after it).
        let end = path.velocity(4.0 - 1e-12);
        assert!((end[0] - 0.05).abs() < 1e-9 && (end[2] - 0.2).abs() < 1e-9 && end[1].abs() < 1e-9);
        // C² where no velocity is given (the knot at 2.5 s for every coordinate, at 1 s for
        // attitude and y): one-sided second differences agree.
        let h = 1e-5;
        for (knot, coords) in [(2.5, vec![0, 1, 2]), (1.0, vec![0, 2])] {
            for c in coords {
                let left = (path.velocity(knot - h)[c] - path.velocity(knot - 2.0 * h)[c]) / h;
                let right = (path.velocity(knot + 2.0 * h)[c] - path.velocity(knot + h)[c]) / h;
                assert!((left - right).abs() < 1e-3, "knot {knot} c {c}: {left} vs {right}");
            }
        }
        // Position stays the exact integral of the velocity.
        for tau in [1.0, 2.5, 4.0] {
            let p = pose_array(path.pose(tau));
            for c in 0..3 {
                let n = (tau / 0.25f64).round() as usize;
                let i = integral(|s| path.velocity(s)[c], 0.0, tau, n);
                assert!((p[c] - pose_array(start())[c] - i).abs() < 1e-13);
            }
        }
        let e = DesiredPath::waypoints_with_velocities(start(), &w, &v, Interpolation::Linear);
        assert!(e.unwrap_err().to_string().starts_with("path.waypoints[1].vx applies to cubic"));
    }

    #[test]
    fn hermite_slopes_are_the_three_point_derivative() {
        let w = wps();
        let path = DesiredPath::waypoints(start(), &w, Interpolation::Hermite).unwrap();
        // Knot 2 (t = 2.5) between t = 1 and t = 4: the weighted mean of the chord slopes.
        let (x0, x1, x2) = (w[0].pose.x, w[1].pose.x, w[2].pose.x);
        let (d0, d1) = ((x1 - x0) / 1.5, (x2 - x1) / 1.5);
        assert!((path.velocity(2.5)[1] - 0.5 * (d0 + d1)).abs() < 1e-14);
        // Velocity continuous at the knots, zero at the ends; the knots are passed.
        for knot in [1.0, 2.5] {
            let (a, b) = (path.velocity(knot - 1e-12), path.velocity(knot));
            assert!(a.iter().zip(b).all(|(a, b)| (a - b).abs() < 1e-9));
        }
        assert_eq!(path.velocity(0.0), [0.0; 3]);
        assert_eq!(path.pose(2.5), w[1].pose);
    }
}
