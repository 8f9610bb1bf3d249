//! Poses without quasi-self-motion and the base attitudes that reach a pose (paper Sec. 5.3.3).
//!
//! Geometry of the virtual manipulator (see [`crate::ik`]): for a pose `X_e` the point
//! `Ĵ3 = r_e − L̂3 u_e` is fixed; write `ρ = |Ĵ3|` (the distance `|Ĵ3 C|` from the system centre
//! of mass `C`, at the origin) and `α` its direction. A base attitude `φ0` puts `Ĵ1 = b̂0 u0` on
//! the circle `S` of radius `b̂0` about `C`, and by the law of cosines in `Ĵ1 C Ĵ3` (Eq. 71)
//!
//! `|Ĵ1Ĵ3|² = ρ² + b̂0² − 2 ρ b̂0 cos(φ0 − α)`,
//!
//! which ranges over `[|ρ − b̂0|, ρ + b̂0]` as `φ0` turns (minimum at `φ0 = α`, maximum at
//! `φ0 = α + π`). The arm `L̂1, L̂2` spans exactly the distances `[|L̂1−L̂2|, L̂1+L̂2]` (Eq. 73),
//! so the reachable base attitudes are `{φ0 : cos(φ0 − α) ∈ [c_lo, c_hi]}`,
//! `c = (ρ² + b̂0² − ℓ²)/(2 ρ b̂0)` for `ℓ = L̂1+L̂2` and `ℓ = |L̂1−L̂2|`: up to two arcs symmetric
//! about `α` ([`reachable_base_attitudes`]).
//!
//! The base attitude is unique — no quasi-self-motion, no reconfiguration possible — exactly
//! when that set is one point, i.e. when the two distance intervals touch at an end:
//! - `ρ = b̂0 + L̂1 + L̂2` ([`Surface::Outer`], the paper's Eq. 84): `φ0 = α`, arm stretched;
//! - `ρ = b̂0 − (L̂1 + L̂2)`, possible only if `b̂0 > L̂1 + L̂2` ([`Surface::InnerStretched`]):
//!   `φ0 = α`, arm stretched back towards `C`;
//! - `ρ = |L̂1 − L̂2| − b̂0`, possible only if `|L̂1 − L̂2| > b̂0` ([`Surface::InnerFolded`]):
//!   `φ0 = α + π`, arm folded (`θ2 = π`). The paper dismisses the "−" case of Eq. 80, but for
//!   its own robot `|L̂1 − L̂2| = 1.39 m > b̂0 = 0.29 m`, so this inner surface exists.
//!
//! `ρ = 0` is degenerate: every `φ0` gives `|Ĵ1Ĵ3| = b̂0`, so either all base attitudes reach
//! the pose or none does; likewise for `b̂0 = 0`, where the base attitude does not move `Ĵ1`.
//! Neither gives a unique base attitude.
//!
//! The same intervals bound the reachable workspace: for each `φ_e`, `X_e` is reachable iff
//! `ρ ∈ [max(0, |L̂1−L̂2| − b̂0, b̂0 − L̂1 − L̂2), b̂0 + L̂1 + L̂2]`. With `b̂0 > 0` the no-QSM
//! surfaces are therefore exactly the boundary of the reachable region (circles of those radii
//! about `L̂3 u_e` in the `x–y` plane): the unique poses are the extreme ones.

use crate::angle::wrap_pi;
use crate::error::Error;
use crate::ik::{REACH_TOLERANCE, VmPose};
use crate::kinematics::Pose;
use crate::model::Robot;
use crate::task::Task;
use std::f64::consts::{PI, TAU};

/// An arc of base attitudes, counter-clockwise from `start` over `length`, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// First base attitude of the arc, in `[−π, π)`, rad.
    pub start: f64,
    /// Angular length, in `[0, 2π]`, rad (`2π`: every base attitude; `0`: a single one).
    pub length: f64,
}

impl Arc {
    fn new(start: f64, length: f64) -> Arc {
        let mut s = wrap_pi(start);
        if s == PI {
            s = -PI;
        }
        Arc { start: s, length: length.clamp(0.0, TAU) }
    }
    /// The whole circle, starting at `−π`.
    pub fn full() -> Arc {
        Arc { start: -PI, length: TAU }
    }
    /// End of the arc, `start + length` (may exceed `π`), rad.
    pub fn end(&self) -> f64 {
        self.start + self.length
    }
    /// Whether the arc is the whole circle.
    pub fn is_full(&self) -> bool {
        self.length >= TAU
    }
    /// Whether base attitude `phi0` (any turn) lies on the arc, `margin` rad inside its ends
    /// (a negative margin widens it).
    pub fn contains(&self, phi0: f64, margin: f64) -> bool {
        if self.is_full() {
            return true;
        }
        let offset = (phi0 - self.start).rem_euclid(TAU);
        let back = TAU - offset; // the same point seen as just before `start`
        (offset >= margin && offset <= self.length - margin) || (margin < 0.0 && back <= -margin)
    }
}

/// The surfaces of poses with a unique base attitude (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Surface {
    /// `ρ = b̂0 + L̂1 + L̂2` (Eq. 84), `φ0 = α`.
    Outer,
    /// `ρ = |L̂1 − L̂2| − b̂0` (when `|L̂1 − L̂2| > b̂0`), `φ0 = α + π`.
    InnerFolded,
    /// `ρ = b̂0 − (L̂1 + L̂2)` (when `b̂0 > L̂1 + L̂2`), `φ0 = α`.
    InnerStretched,
}

impl Surface {
    /// Short machine-readable name (CSV/JSON).
    pub fn name(self) -> &'static str {
        match self {
            Surface::Outer => "outer",
            Surface::InnerFolded => "inner_folded",
            Surface::InnerStretched => "inner_stretched",
        }
    }
    /// The defining equation, for people.
    pub fn equation(self) -> &'static str {
        match self {
            Surface::Outer => "|r_e − L̂3 u_e| = b̂0 + L̂1 + L̂2",
            Surface::InnerFolded => "|r_e − L̂3 u_e| = |L̂1 − L̂2| − b̂0",
            Surface::InnerStretched => "|r_e − L̂3 u_e| = b̂0 − (L̂1 + L̂2)",
        }
    }
    /// Angle from the direction `α` of `Ĵ3` to the unique base attitude, rad.
    fn offset(self) -> f64 {
        match self {
            Surface::Outer | Surface::InnerStretched => 0.0,
            Surface::InnerFolded => PI,
        }
    }
}

/// The no-QSM surfaces this robot has, with their radii `ρ` (m), in [`Surface`] order.
///
/// A surface exists when its radius is positive (beyond the reach tolerance) and `b̂0 > 0`.
pub fn surfaces(robot: &Robot) -> Result<Vec<(Surface, f64)>, Error> {
    robot.require_three_links()?;
    let v = &robot.vm;
    let (b0, lo, hi) = (v[0], (v[1] - v[2]).abs(), v[1] + v[2]);
    let tol = REACH_TOLERANCE * hi;
    if b0 <= 0.0 {
        return Ok(Vec::new());
    }
    Ok([
        (Surface::Outer, b0 + hi),
        (Surface::InnerFolded, lo - b0),
        (Surface::InnerStretched, b0 - hi),
    ]
    .into_iter()
    .filter(|&(_, r)| r > tol)
    .collect())
}

/// The range of `ρ = |r_e − L̂3 u_e|` that the robot reaches, m: `[max(0, |L̂1−L̂2| − b̂0,
/// b̂0 − L̂1 − L̂2), b̂0 + L̂1 + L̂2]` — the boundary of the reachable region, for every `φ_e`.
pub fn reachable_rho(robot: &Robot) -> Result<(f64, f64), Error> {
    robot.require_three_links()?;
    let v = &robot.vm;
    let (b0, lo, hi) = (v[0], (v[1] - v[2]).abs(), v[1] + v[2]);
    Ok(((lo - b0).max(b0 - hi).max(0.0), b0 + hi))
}

/// What a pose allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QsmClass {
    /// No base attitude reaches the pose.
    Unreachable,
    /// Exactly one base attitude (and one joint configuration) reaches it: no quasi-self-motion.
    UniqueBaseAttitude,
    /// A continuum of base attitudes reaches it: quasi-self-motion exists.
    QuasiSelfMotion,
}

impl QsmClass {
    /// Short machine-readable name (JSON).
    pub fn name(self) -> &'static str {
        match self {
            QsmClass::Unreachable => "unreachable",
            QsmClass::UniqueBaseAttitude => "unique_base_attitude",
            QsmClass::QuasiSelfMotion => "quasi_self_motion",
        }
    }
}

/// The analysis of one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRegion {
    /// Whether the pose is unreachable, has a unique base attitude, or admits quasi-self-motion.
    pub class: QsmClass,
    /// Reachable base attitudes, sorted by start: empty when unreachable, one zero-length arc
    /// at the unique attitude when unique.
    pub arcs: Vec<Arc>,
    /// The surface the pose lies on, when the base attitude is unique.
    pub surface: Option<Surface>,
    /// `ρ = |r_e − L̂3 u_e|`, m.
    pub rho: f64,
    /// `[min, max]` of `|Ĵ1Ĵ3|` over all base attitudes, `[|ρ − b̂0|, ρ + b̂0]`, m.
    pub distance_range: (f64, f64),
    /// `[|L̂1 − L̂2|, L̂1 + L̂2]`, the distances the arm spans, m.
    pub arm_range: (f64, f64),
}

impl PoseRegion {
    /// Total angular length of the reachable base attitudes, rad.
    pub fn total_length(&self) -> f64 {
        self.arcs.iter().map(|a| a.length).sum()
    }
}

/// Arcs of `φ0` with `|Ĵ1Ĵ3| ∈ [lo, hi]` (the cosine condition of the module doc).
fn arcs_between(vm: &VmPose, lo: f64, hi: f64) -> Vec<Arc> {
    let rho = vm.rho();
    let b0 = vm.b0;
    // |Ĵ1Ĵ3| ranges over [|ρ − b̂0|, ρ + b̂0]: outside [lo, hi] nothing reaches. Decided first,
    // so a pose far away (ρ ~ 1e308, where ρ² overflows) is unreachable, not a NaN arc.
    if (rho - b0).abs() > hi + vm.tol || rho + b0 < lo - vm.tol || rho.is_nan() {
        return Vec::new();
    }
    if rho == 0.0 || b0 == 0.0 {
        // Concentric: every base attitude gives the same distance √(ρ² + b̂0²), so it is all
        // or nothing; judge it with the IK's reach tolerance so both agree on a boundary.
        let d = rho.hypot(b0);
        return if d >= lo - vm.tol && d <= hi + vm.tol { vec![Arc::full()] } else { Vec::new() };
    }
    let alpha = vm.j3[1].atan2(vm.j3[0]);
    let base = rho * rho + b0 * b0;
    let c_lo = (base - hi * hi) / (2.0 * rho * b0);
    let c_hi = (base - lo * lo) / (2.0 * rho * b0);
    if c_lo > 1.0 || c_hi < -1.0 || c_lo > c_hi {
        return Vec::new();
    }
    // |φ0 − α| ∈ [a1, a2] ⊂ [0, π].
    let a1 = c_hi.min(1.0).acos();
    let a2 = c_lo.max(-1.0).acos();
    let mut arcs = if a1 == 0.0 && a2 == PI {
        vec![Arc::full()]
    } else if a1 == 0.0 {
        vec![Arc::new(alpha - a2, 2.0 * a2)]
    } else if a2 == PI {
        vec![Arc::new(alpha + a1, TAU - 2.0 * a1)]
    } else {
        vec![Arc::new(alpha - a2, a2 - a1), Arc::new(alpha + a1, a2 - a1)]
    };
    arcs.sort_by(|a, b| a.start.total_cmp(&b.start));
    arcs
}

/// Base attitudes that reach `pose` (either elbow branch: both reach the same ones): the arcs
/// with `|Ĵ1Ĵ3| ∈ [|L̂1−L̂2|, L̂1+L̂2]` exactly (module doc; in the all-or-nothing cases `ρ = 0`
/// or `b̂0 = 0` with the IK's reach tolerance), sorted by start. Empty when the pose
/// is unreachable. A pose on a no-QSM surface may give an empty list or a hair-thin arc through
/// rounding; [`classify_pose`] handles that case.
pub fn reachable_base_attitudes(robot: &Robot, pose: &Pose) -> Result<Vec<Arc>, Error> {
    let vm = VmPose::new(robot, pose)?;
    Ok(arcs_between(&vm, vm.lo, vm.hi))
}

/// Whether some base attitude (and either elbow branch) reaches `pose`: the distances
/// `|Ĵ1Ĵ3| ∈ [|ρ − b̂0|, ρ + b̂0]` swept by the base meet the arm's `[|L̂1−L̂2|, L̂1+L̂2]`, with the
/// IK's reach tolerance. Cheap (one `sin_cos`, one `hypot`); agrees with [`classify_pose`].
pub fn is_reachable(robot: &Robot, pose: &Pose) -> Result<bool, Error> {
    let vm = VmPose::new(robot, pose)?;
    let rho = vm.rho();
    Ok((rho - vm.b0).abs() <= vm.hi + vm.tol && rho + vm.b0 >= vm.lo - vm.tol)
}

/// Whether a planar robot of any length reaches `pose` on `task` (ranges of the joints
/// ignored). The virtual manipulator puts the end-effector at `r_e = Σ_j L̂_j u_j` (`L̂_0 = b̂0`)
/// with every absolute direction `u_j` free (the base attitude and the joints), except that on
/// [`Task::Pose`] the last one is `u_e = (cos φ_e, sin φ_e)`. A chain of free segments `ℓ_k`
/// spans exactly the distances `[max(0, 2 max ℓ − Σ ℓ), Σ ℓ]` from its root, so the pose is
/// reachable iff `|Ĵ_n| = |r_e − L̂_n u_e|` lies in that annulus of `(b̂0, L̂1, …, L̂_{n−1})`
/// (pose task) or `|r_e|` in that of `(b̂0, L̂1, …, L̂_n)` (position task), within
/// [`REACH_TOLERANCE`] of the chain's length. For three links on the pose task this is
/// [`is_reachable`] (which it calls).
pub fn task_reachable(robot: &Robot, task: Task, pose: &Pose) -> Result<bool, Error> {
    let n = robot.dof();
    if n == 3 && task == Task::Pose {
        return is_reachable(robot, pose);
    }
    chain_reaches(robot, task, pose)
}

/// The annulus test of [`task_reachable`], for every length and task.
fn chain_reaches(robot: &Robot, task: Task, pose: &Pose) -> Result<bool, Error> {
    let n = robot.dof();
    if !(pose.attitude.is_finite() && pose.x.is_finite() && pose.y.is_finite()) {
        return Err(Error::NotFinite { what: "end-effector pose".into() });
    }
    let v = &robot.vm[..=n];
    let (point, chain) = match task {
        Task::Pose => {
            let (s, c) = pose.attitude.sin_cos();
            ([pose.x - v[n] * c, pose.y - v[n] * s], &v[..n])
        }
        Task::Position => ([pose.x, pose.y], v),
    };
    let total: f64 = chain.iter().sum();
    let longest = chain.iter().copied().fold(0.0, f64::max);
    let inner = (2.0 * longest - total).max(0.0);
    let tol = REACH_TOLERANCE * total;
    let rho = point[0].hypot(point[1]);
    Ok(rho <= total + tol && rho >= inner - tol)
}

/// Classifies a pose: unreachable, unique base attitude (on a no-QSM [`Surface`], within the
/// IK reach tolerance `REACH_TOLERANCE·(L̂1+L̂2)` on `ρ`), or quasi-self-motion, with the
/// reachable base attitudes.
pub fn classify_pose(robot: &Robot, pose: &Pose) -> Result<PoseRegion, Error> {
    let vm = VmPose::new(robot, pose)?;
    let rho = vm.rho();
    let b0 = vm.b0;
    let mut region = PoseRegion {
        class: QsmClass::Unreachable,
        arcs: Vec::new(),
        surface: None,
        rho,
        distance_range: ((rho - b0).abs(), rho + b0),
        arm_range: (vm.lo, vm.hi),
    };
    for (surface, radius) in surfaces(robot)? {
        if (rho - radius).abs() <= vm.tol {
            let alpha = vm.j3[1].atan2(vm.j3[0]);
            region.class = QsmClass::UniqueBaseAttitude;
            region.surface = Some(surface);
            region.arcs = vec![Arc::new(alpha + surface.offset(), 0.0)];
            return Ok(region);
        }
    }
    region.arcs = arcs_between(&vm, vm.lo, vm.hi);
    region.class =
        if region.arcs.is_empty() { QsmClass::Unreachable } else { QsmClass::QuasiSelfMotion };
    Ok(region)
}

/// One sampled circle of a no-QSM surface: the poses with attitude `attitude` on `surface`
/// form the circle of radius `radius` about `centre = L̂3 u_e` in the `x–y` plane.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceCircle {
    /// The no-QSM surface the circle lies on.
    pub surface: Surface,
    /// `φ_e`, rad.
    pub attitude: f64,
    /// `L̂3 (cos φ_e, sin φ_e)`, m.
    pub centre: [f64; 2],
    /// m.
    pub radius: f64,
    /// `points[k] = centre + radius (cos ψ_k, sin ψ_k)`, `ψ_k = −π + 2πk/n`, m.
    pub points: Vec<[f64; 2]>,
}

/// Most points [`sample_surfaces`] returns per surface (attitudes × circle points; the work
/// and memory budget: ~50 MB of CSV for the three surfaces).
pub const MAX_SURFACE_SAMPLES: usize = 1_000_000;

/// Samples every no-QSM surface: for `φ_e = −π + k·attitude_step` (k = 0, 1, … while < π), one
/// circle of `circle_points` points; at most [`MAX_SURFACE_SAMPLES`] points per surface.
pub fn sample_surfaces(
    robot: &Robot,
    attitude_step: f64,
    circle_points: usize,
) -> Result<Vec<SurfaceCircle>, Error> {
    if !(attitude_step.is_finite() && attitude_step > 0.0 && attitude_step <= TAU) {
        return Err(Error::InvalidArgument {
            what: format!(
                "attitude step must be in (0, 360°], got {}°",
                attitude_step.to_degrees()
            ),
        });
    }
    if circle_points < 3 {
        return Err(Error::InvalidArgument {
            what: format!("circle points must be at least 3, got {circle_points}"),
        });
    }
    let count = (TAU / attitude_step - 1e-9).ceil() as usize;
    if count.saturating_mul(circle_points) > MAX_SURFACE_SAMPLES {
        return Err(Error::InvalidArgument {
            what: format!(
                "{count} attitudes × {circle_points} circle points exceed the budget of \
                 {MAX_SURFACE_SAMPLES} samples per surface"
            ),
        });
    }
    let l3 = robot.vm[3];
    let found = surfaces(robot)?;
    let mut out = Vec::with_capacity(found.len() * count);
    for &(surface, radius) in &found {
        for k in 0..count {
            let attitude = -PI + k as f64 * attitude_step;
            let centre = [l3 * attitude.cos(), l3 * attitude.sin()];
            let points = (0..circle_points)
                .map(|i| {
                    let psi = -PI + TAU * i as f64 / circle_points as f64;
                    [centre[0] + radius * psi.cos(), centre[1] + radius * psi.sin()]
                })
                .collect();
            out.push(SurfaceCircle { surface, attitude, centre, radius, points });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::{Branch, position_ik};
    use crate::kinematics::State;
    use crate::model::{Base, Link};

    fn rods(n: usize) -> Robot {
        let links = (0..n).map(|j| Link::slender_rod(20.0 + 5.0 * j as f64, 2.0 - 0.3 * j as f64));
        let base = Base { mass: 300.0, inertia: 40.0, joint_offset: 0.5 };
        Robot::new(None, base, links.collect()).unwrap()
    }

    #[test]
    fn the_chain_annulus_is_the_three_link_workspace_and_holds_every_configuration() {
        // Three links on the pose task: the general annulus agrees with the closed form.
        let paper = Robot::paper();
        for k in 0..2000 {
            let a = k as f64 * 0.618;
            let pose = Pose::new(a.sin() * 3.0, 14.0 * (0.37 * a).cos(), 14.0 * (0.91 * a).sin());
            let closed = is_reachable(&paper, &pose).unwrap();
            assert_eq!(chain_reaches(&paper, Task::Pose, &pose).unwrap(), closed, "{pose:?}");
        }
        // Any length and task: the pose of every configuration is reachable, and the stretched
        // arm's end is the outer boundary (forward kinematics, not the annulus formula).
        for n in [2, 4, 6] {
            let robot = rods(n);
            for task in [Task::Pose, Task::Position] {
                if task == Task::Pose && n < 3 {
                    continue;
                }
                for k in 0..200 {
                    let a = k as f64 * 0.37;
                    let joints = (0..n).map(|j| (a * (j + 1) as f64).sin() * 2.5).collect();
                    let pose = robot.pose(&State::new(a, joints));
                    assert!(task_reachable(&robot, task, &pose).unwrap(), "n {n} {task:?}");
                }
                // Every joint at 0 with the base turned to cancel the joint offset's angle:
                // the virtual links line up, so |r_e| = Σ L̂ (position) — pushed 1e-6 m
                // further out, the pose is unreachable.
                let stretched = State::new(0.0, vec![0.0; n]);
                let p = robot.vm_pose(&stretched);
                let r = p.x.hypot(p.y);
                let total: f64 = robot.virtual_lengths().iter().sum();
                assert!((r - total).abs() < 1e-12, "the straight chain spans Σ L̂");
                let out = Pose::new(p.attitude, p.x * (1.0 + 1e-6 / r), p.y * (1.0 + 1e-6 / r));
                assert!(!task_reachable(&robot, task, &out).unwrap(), "n {n} {task:?}");
                assert!(task_reachable(&robot, task, &p).unwrap());
            }
        }
    }

    #[test]
    fn arc_contains() {
        let a = Arc::new(3.0, 0.5); // 3.0 .. 3.5 (wraps past π)
        assert!(a.contains(3.2, 0.0));
        assert!(a.contains(3.4 - TAU, 0.0));
        assert!(!a.contains(2.9, 0.0));
        assert!(a.contains(2.9, -0.2));
        assert!(!a.contains(3.01, 0.02));
        assert!(Arc::full().contains(123.0, 0.1));
    }

    /// The paper robot has the outer surface and the inner folded one (|L̂1−L̂2| > b̂0).
    #[test]
    fn paper_surfaces() {
        let r = Robot::paper();
        let v = r.virtual_lengths();
        assert!((v[1] - v[2]).abs() > v[0]);
        let s = surfaces(&r).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].0, Surface::Outer);
        assert!((s[0].1 - (v[0] + v[1] + v[2])).abs() < 1e-15);
        assert_eq!(s[1].0, Surface::InnerFolded);
        assert!((s[1].1 - ((v[2] - v[1]) - v[0])).abs() < 1e-15);
        assert_eq!(reachable_rho(&r).unwrap(), (s[1].1, s[0].1));
    }

    /// A robot with a long base offset: b̂0 > L̂1 + L̂2 gives the inner stretched surface.
    fn long_base() -> Robot {
        let rod = Link::slender_rod;
        Robot::new(
            None,
            Base { mass: 1000.0, inertia: 500.0, joint_offset: 6.0 },
            vec![rod(10.0, 1.0), rod(10.0, 1.2), rod(10.0, 2.0)],
        )
        .unwrap()
    }

    #[test]
    fn long_base_has_inner_stretched_surface() {
        let r = long_base();
        let v = r.virtual_lengths();
        assert!(v[0] > v[1] + v[2], "{v:?}");
        let s = surfaces(&r).unwrap();
        assert_eq!(
            s.iter().map(|x| x.0).collect::<Vec<_>>(),
            [Surface::Outer, Surface::InnerStretched]
        );
    }

    /// Reachability from the IK alone (both branches) on a φ0 scan.
    fn scan(robot: &Robot, pose: &Pose, n: usize) -> Vec<(f64, bool)> {
        (0..n)
            .map(|k| {
                let phi0 = -PI + TAU * (k as f64 + 0.37) / n as f64;
                let p = position_ik(robot, pose, phi0, Branch::Positive).is_ok();
                let m = position_ik(robot, pose, phi0, Branch::Negative).is_ok();
                assert_eq!(p, m, "branches disagree at φ0 = {phi0}");
                (phi0, p)
            })
            .collect()
    }

    /// Poses at and around every surface and elsewhere, for three robot shapes; the
    /// classification and the arcs must agree with the IK reachability scan.
    #[test]
    fn classification_agrees_with_ik_scan() {
        let inner_equal = Robot::new(
            None,
            Base { mass: 100.0, inertia: 10.0, joint_offset: 1.0 },
            vec![
                Link { mass: 5.0, inertia: 1.0, length: 2.0, com: 0.5 },
                Link { mass: 5.0, inertia: 1.0, length: 1.8, com: 0.5 },
                Link { mass: 5.0, inertia: 1.0, length: 1.0, com: 0.5 },
            ],
        )
        .unwrap();
        let robots = [Robot::paper(), long_base(), inner_equal];
        let mut seen = std::collections::HashSet::new();
        for robot in &robots {
            let v = robot.virtual_lengths();
            let (rmin, rmax) = reachable_rho(robot).unwrap();
            let mut radii: Vec<f64> = vec![0.0, 0.5 * (rmin + rmax), rmax + 1.0, 0.3 * rmin];
            for (_, r) in surfaces(robot).unwrap() {
                for eps in [0.0, 1e-3, -1e-3, 1e-2, -1e-2, 0.2, -0.2] {
                    radii.push(r + eps);
                }
            }
            for (i, &rho) in radii.iter().enumerate() {
                if rho < 0.0 {
                    continue;
                }
                let phie = -2.0 + 0.7 * i as f64;
                let psi = 0.3 + 1.1 * i as f64;
                let pose = Pose::new(
                    phie,
                    v[3] * phie.cos() + rho * psi.cos(),
                    v[3] * phie.sin() + rho * psi.sin(),
                );
                let region = classify_pose(robot, &pose).unwrap();
                seen.insert(region.class);
                assert_eq!(
                    is_reachable(robot, &pose).unwrap(),
                    region.class != QsmClass::Unreachable,
                    "ρ = {rho}"
                );
                let samples = scan(robot, &pose, 20000);
                let hits = samples.iter().filter(|s| s.1).count();
                match region.class {
                    QsmClass::Unreachable => {
                        assert_eq!(hits, 0, "ρ = {rho}: {region:?}");
                        assert!(region.arcs.is_empty());
                    }
                    QsmClass::UniqueBaseAttitude => {
                        let phi0 = region.arcs[0].start;
                        assert_eq!(region.arcs[0].length, 0.0);
                        for b in Branch::BOTH {
                            let s = position_ik(robot, &pose, phi0, b).unwrap();
                            let back = robot.pose(&s);
                            assert!((back.x - pose.x).abs() < 1e-10);
                            assert!((back.y - pose.y).abs() < 1e-10);
                            // A step away loses the pose.
                            assert!(position_ik(robot, &pose, phi0 + 1e-4, b).is_err());
                            assert!(position_ik(robot, &pose, phi0 - 1e-4, b).is_err());
                        }
                        assert!(hits <= 1, "unique but {hits} scan hits");
                    }
                    QsmClass::QuasiSelfMotion => {
                        assert!(region.total_length() > 0.0);
                        assert!(hits > 0 || region.total_length() < 1e-3, "{region:?}");
                        for &(phi0, ok) in &samples {
                            let inside = region.arcs.iter().any(|a| a.contains(phi0, 1e-7));
                            let outside = !region.arcs.iter().any(|a| a.contains(phi0, -1e-7));
                            assert!(!inside || ok, "φ0 {phi0} in {region:?} but IK fails");
                            assert!(!(outside && ok), "φ0 {phi0} outside {region:?} but IK ok");
                        }
                        // Mid-arc and just beyond each end (where the ends are not joined).
                        for a in &region.arcs {
                            let mid = a.start + 0.5 * a.length;
                            assert!(position_ik(robot, &pose, mid, Branch::Positive).is_ok());
                            if !a.is_full() {
                                for out in [a.start - 1e-6, a.end() + 1e-6] {
                                    if !region.arcs.iter().any(|b| b.contains(out, 0.0)) {
                                        assert!(
                                            position_ik(robot, &pose, out, Branch::Positive)
                                                .is_err(),
                                            "{region:?} at {out}"
                                        );
                                    }
                                }
                            }
                        }
                    }
                }
                // The classification follows the radius rule of the module doc.
                let on = surfaces(robot).unwrap().iter().any(|s| (s.1 - rho).abs() < 1e-9);
                let reach = rho >= rmin - 1e-9 && rho <= rmax + 1e-9;
                let expected = if on {
                    QsmClass::UniqueBaseAttitude
                } else if reach {
                    QsmClass::QuasiSelfMotion
                } else {
                    QsmClass::Unreachable
                };
                assert_eq!(region.class, expected, "ρ = {rho} {region:?}");
            }
        }
        assert_eq!(seen.len(), 3);
    }

    /// `L0 = 0`: the base attitude does not move `Ĵ1`, so a reachable pose is reached at every
    /// base attitude and no surface exists (the reachable region still has its boundary).
    #[test]
    fn zero_joint_offset_has_no_unique_poses() {
        let link = Link { mass: 5.0, inertia: 1.0, length: 1.0, com: 0.5 };
        let r = Robot::new(
            None,
            Base { mass: 50.0, inertia: 5.0, joint_offset: 0.0 },
            vec![link, Link { length: 1.5, ..link }, link],
        )
        .unwrap();
        assert!(surfaces(&r).unwrap().is_empty());
        let (lo, hi) = reachable_rho(&r).unwrap();
        assert!(lo > 0.0 && hi > lo);
        let v = r.virtual_lengths();
        for (rho, reachable) in [(0.5 * (lo + hi), true), (hi, true), (hi + 1e-6, false)] {
            let pose = Pose::new(0.2, v[3] * 0.2f64.cos() + rho, v[3] * 0.2f64.sin());
            let region = classify_pose(&r, &pose).unwrap();
            if reachable {
                assert_eq!(region.class, QsmClass::QuasiSelfMotion);
                assert_eq!(region.arcs, vec![Arc::full()]);
                for k in 0..12 {
                    let phi0 = -PI + k as f64 * TAU / 12.0;
                    assert!(position_ik(&r, &pose, phi0, Branch::Negative).is_ok());
                }
            } else {
                assert_eq!(region.class, QsmClass::Unreachable);
                assert!(position_ik(&r, &pose, 0.3, Branch::Positive).is_err());
            }
        }
    }

    #[test]
    fn sampled_circles_lie_on_their_surface() {
        let r = Robot::paper();
        let circles = sample_surfaces(&r, 10f64.to_radians(), 24).unwrap();
        assert_eq!(circles.len(), 2 * 36);
        for c in &circles {
            for p in &c.points {
                let region = classify_pose(&r, &Pose::new(c.attitude, p[0], p[1])).unwrap();
                assert_eq!(region.class, QsmClass::UniqueBaseAttitude, "{c:?}");
                assert_eq!(region.surface, Some(c.surface));
            }
        }
        assert!(sample_surfaces(&r, 0.0, 24).is_err());
        assert!(sample_surfaces(&r, 0.1, 2).is_err());
    }

    #[test]
    fn far_poses_are_unreachable_even_where_squares_overflow() {
        let r = Robot::paper();
        for (x, y) in [(1e308, 0.0), (1.7e308, 0.0), (-1.7e308, 1.7e308), (1e6, 0.0)] {
            let p = Pose::new(0.3, x, y);
            assert_eq!(classify_pose(&r, &p).unwrap().class, QsmClass::Unreachable, "{x}, {y}");
            assert!(!is_reachable(&r, &p).unwrap());
        }
    }
}
