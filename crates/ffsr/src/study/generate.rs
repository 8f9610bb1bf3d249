//! The case generator of the study (feature `study`, the seeded ChaCha8 stream of `rand`): the
//! draws, robots, start states and paths described in the parent module's documentation.

use super::*;
use crate::kinematics::Pose;
use crate::model::{Base, Link};
use crate::no_qsm::{QsmClass, classify_pose, is_reachable};
use crate::nonholonomic::JointPath;
use crate::path::Waypoint;
use crate::singularity::{SingularFunction, section_roots};
use rand::rngs::ChaCha8Rng;
use rand::{Rng, SeedableRng};

/// The draws of one case: uniform numbers from the raw outputs of its ChaCha8 stream.
struct Draw(ChaCha8Rng);

impl Draw {
    fn new(seed: u64, index: usize) -> Draw {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index as u64);
        Draw(rng)
    }
    /// Uniform in `[0, 1)`: the top 53 bits of one output times `2⁻⁵³`.
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Log-uniform in `[lo, hi)` (`lo > 0`): every decade equally likely.
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
    /// Uniform integer in `lo..=hi`.
    fn integer(&mut self, lo: usize, hi: usize) -> usize {
        let n = hi - lo + 1;
        lo + ((self.unit() * n as f64) as usize).min(n - 1)
    }
    /// `±1` with equal probability.
    fn sign(&mut self) -> f64 {
        if self.unit() < 0.5 { -1.0 } else { 1.0 }
    }
}

/// `x` rounded to `decimals` decimal places (the nearest double to the decimal number, so it
/// prints as that short decimal).
fn round_dec(x: f64, decimals: i32) -> f64 {
    let s = 10f64.powi(decimals);
    (x * s).round() / s
}

/// A random robot of the ranges in the module doc.
fn random_robot(name: String, d: &mut Draw) -> Robot {
    let mass = round_dec(d.log_uniform(50.0, 5000.0), 1);
    let radius = d.log_uniform(0.3, 2.0);
    let inertia = round_dec(0.5 * mass * radius * radius * d.uniform(0.5, 1.5), 3).max(0.001);
    let joint_offset = round_dec(radius * d.uniform(0.5, 1.0), 3);
    let links = (0..3)
        .map(|_| {
            let mass = round_dec(d.log_uniform(5.0, 300.0), 1);
            let length = round_dec(d.log_uniform(0.5, 8.0), 3);
            let com = round_dec(d.uniform(0.3, 0.7), 3);
            let rod = mass * length * length / 12.0;
            let inertia = round_dec(rod * d.uniform(0.5, 1.5), 3);
            Link { mass, inertia, length, com }
        })
        .collect();
    Robot::new(Some(name), Base { mass, inertia, joint_offset }, links)
        .expect("the drawn parameters are within the validated ranges")
}

fn state_from_deg(base_deg: f64, joints_deg: [f64; 3]) -> State {
    State::new(base_deg.to_radians(), joints_deg.iter().map(|v| v.to_radians()).collect())
}

/// A random start in degrees (rounded to 0.01°) with `κ ≥ 2κ0` and quasi-self-motion.
fn random_start(robot: &Robot, d: &mut Draw) -> Option<(f64, [f64; 3])> {
    let base = round_dec(d.uniform(-180.0, 180.0), 2);
    let joints = [
        round_dec(d.uniform(-180.0, 180.0), 2),
        round_dec(d.sign() * d.uniform(15.0, 165.0), 2),
        round_dec(d.uniform(-180.0, 180.0), 2),
    ];
    let s = state_from_deg(base, joints);
    // (A robot of the user's may declare joint ranges: the start lies inside them.)
    robot.check_joint_ranges(&s, "initial.joints_deg").ok()?;
    let kappa = robot.kappa(&s).ok()?;
    let class = classify_pose(robot, &robot.pose(&s)).ok()?.class;
    (kappa >= 2.0 * THRESHOLD && class == QsmClass::QuasiSelfMotion).then_some((base, joints))
}

/// The straight joint motion `θ(s) = a + s·(b − a)`.
struct Segment {
    a: [f64; 3],
    delta: [f64; 3],
}

impl JointPath for Segment {
    fn joints(&self, s: f64, out: &mut [f64]) {
        for i in 0..3 {
            out[i] = self.a[i] + s * self.delta[i];
        }
    }
    fn rates(&self, _s: f64, out: &mut [f64]) {
        out[..3].copy_from_slice(&self.delta);
    }
}

/// The joint target of an [`Aim::Singular`] case: beyond the nearest root of `M(θ1_t, ·)`,
/// with a sign change of `M` along the motion at `s ∈ [0.2, 0.85]`.
fn singular_target(m: &SingularFunction, start: &[f64; 3], d: &mut Draw) -> Option<[f64; 3]> {
    let t1 = start[0] + d.uniform(-30.0, 30.0).to_radians();
    let roots = section_roots(m, t1, 0.1).ok()?;
    // Nearest root, unwrapped next to θ2.
    let root = roots
        .iter()
        .map(|r| start[1] + crate::angle::angle_diff(*r, start[1]))
        .min_by(|a, b| (a - start[1]).abs().total_cmp(&(b - start[1]).abs()))?;
    let gap = root - start[1];
    if !(10f64.to_radians()..=110f64.to_radians()).contains(&gap.abs()) {
        return None;
    }
    let target =
        [t1, root + gap * d.uniform(0.25, 0.6), start[2] + d.uniform(-40.0, 40.0).to_radians()];
    // The first sign change of M along the motion.
    let value = |s: f64| {
        m.value(start[0] + s * (target[0] - start[0]), start[1] + s * (target[1] - start[1]))
    };
    let m0 = value(0.0);
    let first = (1..=200).map(|k| k as f64 / 200.0).find(|&s| value(s) * m0 < 0.0)?;
    (0.2..=0.85).contains(&first).then_some(target)
}

/// The planner's default step, s: the poses its validation asks for.
pub(super) const STEP: f64 = 1e-3;
/// Steps of the probe run that sets a path's duration.
const PROBE_STEPS: f64 = 1000.0;
/// Longest path drawn, s (a longer one is drawn again).
pub(super) const MAX_DURATION: f64 = 15.0;

/// The family of cases a study draws: the robot (one for every case, or a random one per
/// case) and the ranges of the path generator. The default is the study of the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// One three-link robot for every case (`ffsr study --robot`); `None`: a random robot per
    /// case (the ranges of the module doc).
    pub robot: Option<Robot>,
    /// Largest motion of each joint on a free path ([`Aim::Free`]), ±degrees, in (10, 180].
    pub joint_motion_deg: f64,
    /// Shortest and longest path, s, `2 ≤ lo < hi ≤ 60` (the duration that puts the peak joint
    /// rate at 25–50 % of the limit, at least `lo`; a path needing more than `hi` is drawn
    /// again).
    pub duration: (f64, f64),
}

impl Default for Family {
    fn default() -> Family {
        Family { robot: None, joint_motion_deg: 60.0, duration: (2.0, MAX_DURATION) }
    }
}

/// How many start states a study tries on a fixed robot ([`Family::robot`]) before it reports
/// that the family has no case for it.
pub const FIXED_ROBOT_ATTEMPTS: usize = 2000;

impl Family {
    /// Errors name the option: `--robot` (three links), `--joint-motion-deg`, `--duration`.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &str, message: String| {
            Err(Error::InvalidParameter { field: field.into(), message })
        };
        if let Some(r) = &self.robot
            && r.dof() != 3
        {
            return bad(
                "robot",
                format!("needs three links (the study's methods), got {}", r.dof()),
            );
        }
        let j = self.joint_motion_deg;
        if !(j.is_finite() && j > 10.0 && j <= 180.0) {
            return bad("joint_motion_deg", format!("must be in (10, 180]°, got {j}"));
        }
        let (lo, hi) = self.duration;
        if !(lo.is_finite() && hi.is_finite() && lo >= 2.0 && lo < hi && hi <= 60.0) {
            return bad(
                "duration",
                format!("must be LO,HI s with 2 ≤ LO < HI ≤ 60, got {lo},{hi}"),
            );
        }
        Ok(())
    }
}

/// The desired path of a case from the start (degrees), or `None` to draw again.
fn random_path(
    robot: &Robot,
    m: &SingularFunction,
    start_deg: (f64, [f64; 3]),
    (aim, line): (Aim, bool),
    family: &Family,
    d: &mut Draw,
) -> Option<(Vec<WaypointDeg>, Interpolation, DesiredPath)> {
    let initial = state_from_deg(start_deg.0, start_deg.1);
    let a = [initial.joints[0], initial.joints[1], initial.joints[2]];
    let b = match aim {
        Aim::Singular => singular_target(m, &a, d)?,
        Aim::Free => {
            let j = family.joint_motion_deg;
            std::array::from_fn(|i| a[i] + d.uniform(-j, j).to_radians())
        }
    };
    let delta: [f64; 3] = std::array::from_fn(|i| b[i] - a[i]);
    let span = delta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if span < 10f64.to_radians() {
        return None;
    }
    let segments = if line { 1 } else { d.integer(3, 8) };
    let fraction = d.uniform(0.25, 0.5);
    let options = PlanOptions::default();
    let limit = options.max_joint_rate;

    // The knot poses of the joint motion (base attitude by the momentum integral).
    let seg = Segment { a, delta };
    let mut poses = Vec::with_capacity(segments);
    let mut phi0 = initial.base_attitude;
    for k in 1..=segments {
        let (s0, s1) = ((k - 1) as f64 / segments as f64, k as f64 / segments as f64);
        phi0 = robot.integrate_base_attitude(phi0, &seg, s0, s1, 32).ok()?.base_attitude;
        let mut q = [0.0; 3];
        seg.joints(s1, &mut q);
        poses.push(robot.pose(&State::new(phi0, q.to_vec())));
    }
    // Cubic also for the line: with one waypoint every coordinate follows the same
    // rest-to-rest time law, so the path is straight in pose space and starts and ends at
    // rest (a constant-velocity line would jump in velocity at τ = 0 and at the end).
    let interpolation = Interpolation::Cubic;
    let start_pose = robot.pose(&initial);
    let build = |duration: f64| -> Option<(Vec<WaypointDeg>, DesiredPath)> {
        let waypoints: Vec<WaypointDeg> = poses
            .iter()
            .enumerate()
            .map(|(k, p)| WaypointDeg {
                t: round_dec(duration * (k + 1) as f64 / segments as f64, 3),
                attitude_deg: p.attitude.to_degrees(),
                x: p.x,
                y: p.y,
            })
            .collect();
        let knots: Vec<Waypoint> = waypoints
            .iter()
            .map(|w| Waypoint { time: w.t, pose: Pose::new(w.attitude_deg.to_radians(), w.x, w.y) })
            .collect();
        let path = DesiredPath::waypoints(start_pose, &knots, interpolation).ok()?;
        Some((waypoints, path))
    };

    // Probe: plain RMRC on the path at a nominal duration. Its joint motion is the same curve
    // at any duration (open loop; the closed loop's error stays at rounding level), with the
    // rates scaled by 1/duration, so the probe's peak rate away from singularities (κ ≥ 2κ0)
    // sets the duration that puts that peak at `fraction` of the limit.
    let nominal = span / (0.4 * limit);
    let (_, probe_path) = build(nominal)?;
    let probe_options = PlanOptions { step: nominal / PROBE_STEPS, ..options };
    let probe = crate::planner::plan(
        robot,
        &initial,
        &probe_path,
        &Method::paper("none").expect("none is a method"),
        &probe_options,
    )
    .ok()?;
    if aim == Aim::Singular && probe.min_tracking_kappa() >= 0.5 * THRESHOLD {
        return None;
    }
    let peak = probe
        .records
        .iter()
        .filter(|r| r.kappa >= 2.0 * THRESHOLD)
        .flat_map(|r| r.rates.iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max);
    // Round up to 10 ms, at least 2 s.
    let (shortest, longest) = family.duration;
    let duration =
        ((nominal * peak / (fraction * limit)) * 100.0).ceil().max(shortest * 100.0) / 100.0;
    if !duration.is_finite() || duration > longest {
        return None;
    }
    let (waypoints, path) = build(duration)?;
    let n = (path.duration() / STEP).ceil() as usize;
    for k in 0..=n {
        let tau = (k as f64 * STEP).min(path.duration());
        if !is_reachable(robot, &path.pose(tau)).ok()? {
            return None;
        }
    }
    Some((waypoints, interpolation, path))
}

/// Case `index` of the study with `seed` (see the module doc). Pure and deterministic.
pub fn generate_case(seed: u64, index: usize) -> Case {
    generate_case_in(seed, index, &Family::default()).expect("random robots always give a case")
}

/// Case `index` of the study with `seed` in `family` (pure and deterministic; the default
/// family is [`generate_case`]'s). With a fixed robot, an error when
/// [`FIXED_ROBOT_ATTEMPTS`] start states give no case (no start with `κ ≥ 2κ0` and
/// quasi-self-motion, or no path from one within the workspace and the duration range).
pub fn generate_case_in(seed: u64, index: usize, family: &Family) -> Result<Case, Error> {
    family.validate()?;
    let mut d = Draw::new(seed, index);
    let aim = if index % 3 == 2 { Aim::Free } else { Aim::Singular };
    let mut attempts = 0;
    loop {
        let line = match index % 3 {
            0 => false,
            1 => true,
            _ => d.unit() < 0.5,
        };
        let robot = match &family.robot {
            Some(r) => {
                if attempts >= FIXED_ROBOT_ATTEMPTS {
                    return Err(Error::InvalidArgument {
                        what: format!(
                            "study case {index}: {FIXED_ROBOT_ATTEMPTS} start states of robot {} \
                             gave no case (a start with κ ≥ 2κ0 = {} and quasi-self-motion, and \
                             a path from it inside the workspace lasting {}–{} s): widen \
                             --duration or --joint-motion-deg",
                            r.name().unwrap_or("(unnamed)"),
                            2.0 * THRESHOLD,
                            family.duration.0,
                            family.duration.1
                        ),
                    });
                }
                r.clone()
            }
            None => random_robot(format!("study-{seed}-{index:04}"), &mut d),
        };
        let m = SingularFunction::new(&robot).expect("three links");
        for _ in 0..20 {
            attempts += 1;
            let Some(start) = random_start(&robot, &mut d) else { continue };
            for _ in 0..10 {
                if let Some((waypoints, interpolation, path)) =
                    random_path(&robot, &m, start, (aim, line), family, &mut d)
                {
                    return Ok(Case {
                        index,
                        initial: state_from_deg(start.0, start.1),
                        robot,
                        base_attitude_deg: start.0,
                        joints_deg: start.1,
                        interpolation,
                        waypoints,
                        aim,
                        path,
                    });
                }
            }
        }
    }
}

/// Cases `0..count` of the study with `seed`.
pub fn generate(seed: u64, count: usize) -> Vec<Case> {
    (0..count).map(|i| generate_case(seed, i)).collect()
}
