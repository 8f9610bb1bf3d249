//! The max-κ module (paper Sec. 5.3.2): for a fixed end-effector pose, the base attitude and
//! elbow branch whose joint configuration is farthest from singular.
//!
//! For a fixed pose `X_e` the virtual-manipulator IK ([`crate::ik`]) gives `θ(φ0)` on each
//! elbow branch, so `κ(φ0) = |det J_g(θ(φ0))|` (Eq. 70, Eq. 36) is a function of one angle on
//! the reachable arcs ([`crate::no_qsm::reachable_base_attitudes`]). The module samples each arc
//! on a coarse grid, refines every sampled local maximum (interior or at an arc end) by
//! golden-section search, and compares them all.
//!
//! **Ties.** The two elbow branches reach the same maximum κ (`docs/paper-notes.md`: the mirror
//! configuration has the same `|M|` and `I_ω`); given the current configuration the module takes
//! the tied maximum with the smallest reconfiguration amplitude, as the paper's M1 does.

use crate::angle::{angle_diff, unwrap_near};
use crate::error::Error;
use crate::ik::{Branch, VmPose};
use crate::kinematics::{Pose, State};
use crate::model::Robot;
use crate::no_qsm::{Arc, QsmClass, classify_pose};
use crate::numeric::golden_max;
use std::f64::consts::{PI, TAU};

/// Settings of [`best_attitude`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxKappaOptions {
    /// Coarse grid spacing of `φ0`, rad (default 1°). Each arc is split evenly into pieces no
    /// longer than this. Must be in `(0, 45°]`.
    pub grid_step: f64,
    /// Bracket width at which the refinement of a maximum stops, rad (default 1e-9).
    pub tolerance: f64,
}

impl Default for MaxKappaOptions {
    fn default() -> Self {
        MaxKappaOptions { grid_step: 1f64.to_radians(), tolerance: 1e-9 }
    }
}

/// Two maxima tie when their κ differ by at most this fraction of the larger.
pub const TIE_RELATIVE: f64 = 1e-9;

/// A configuration of the current pose chosen by the module.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// The configuration `q* = (φ0*, θ*)`, rad. With a current configuration it is unwrapped
    /// towards it (see [`best_attitude`]).
    pub state: State,
    /// The elbow branch of the virtual arm that gives `θ*`.
    pub branch: Branch,
    /// `κ* = |det J_g(θ*)|`.
    pub kappa: f64,
    /// `max_i |θ*_i − θ_cur,i|`, rad, when a current configuration was given.
    pub amplitude: Option<f64>,
}

/// A refined local maximum of `κ(φ0)` on one branch.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalMaximum {
    /// The IK state at the maximum: `φ0 ∈ [−π, π)`, as [`crate::ik::position_ik`] returns it.
    pub state: State,
    /// The elbow branch the maximum lies on.
    pub branch: Branch,
    /// `κ = |det J_g|` at the maximum.
    pub kappa: f64,
}

/// One point of the curve `κ(φ0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KappaSample {
    /// `φ0`, rad.
    pub base_attitude: f64,
    /// The elbow branch the sample is computed on.
    pub branch: Branch,
    /// `κ`, or `None` where this base attitude does not reach the pose.
    pub kappa: Option<f64>,
}

/// `κ` and the joints at `phi0` on `branch`, or `None` if out of reach.
fn kappa_at(robot: &Robot, vm: &VmPose, phi0: f64, branch: Branch) -> Option<(f64, [f64; 3])> {
    let q = vm.joints(phi0, branch).ok()?;
    let f = robot.frame(phi0, &q);
    Some((robot.jacobian3_frame(&f).determinant().abs(), q))
}

/// Smallest accepted grid step (of [`MaxKappaOptions::grid_step`] and of [`kappa_curve`]),
/// rad: 0.001°, at most 360 000 base attitudes per branch (the work budget).
pub const MIN_GRID_STEP: f64 = 0.001 * PI / 180.0;

fn check_options(opts: &MaxKappaOptions) -> Result<(), Error> {
    let g = opts.grid_step;
    if !(MIN_GRID_STEP * (1.0 - 1e-9)..=PI / 4.0).contains(&g) {
        return Err(Error::InvalidArgument {
            what: format!(
                "grid step must be in [{}°, 45°], got {}°",
                MIN_GRID_STEP.to_degrees(),
                g.to_degrees()
            ),
        });
    }
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0 && opts.tolerance < opts.grid_step) {
        return Err(Error::InvalidArgument {
            what: format!(
                "tolerance must be positive and below the grid step, got {} rad",
                opts.tolerance
            ),
        });
    }
    Ok(())
}

/// Samples of one arc: its ends and evenly spaced points no farther apart than `step`
/// (a full circle: `n` points from `−π`, periodic).
fn arc_samples(arc: &Arc, step: f64) -> (Vec<f64>, bool) {
    if arc.is_full() {
        let n = ((TAU / step) - 1e-9).ceil().max(3.0) as usize;
        ((0..n).map(|k| -PI + TAU * k as f64 / n as f64).collect(), true)
    } else if arc.length == 0.0 {
        (vec![arc.start], false)
    } else {
        let m = ((arc.length / step) - 1e-9).ceil().max(2.0) as usize;
        ((0..=m).map(|k| arc.start + arc.length * k as f64 / m as f64).collect(), false)
    }
}

/// Every local maximum of `κ(φ0)` over the reachable base attitudes of `pose`, on both
/// branches, refined to `opts.tolerance` in `φ0`; sorted by κ, largest first.
///
/// A maximum at the end of an arc (where the arm is fully stretched or folded) counts. Errors:
/// [`Error::Unreachable`] if no base attitude reaches the pose, [`Error::NeedsThreeLinks`],
/// [`Error::NotFinite`], [`Error::InvalidArgument`] for bad options.
pub fn local_maxima(
    robot: &Robot,
    pose: &Pose,
    opts: &MaxKappaOptions,
) -> Result<Vec<LocalMaximum>, Error> {
    check_options(opts)?;
    let vm = VmPose::new(robot, pose)?;
    let region = classify_pose(robot, pose)?;
    if region.class == QsmClass::Unreachable {
        return Err(Error::Unreachable {
            reason: format!(
                "no base attitude reaches the pose: |Ĵ1Ĵ3| ranges over [{:.9}, {:.9}] m, the arm \
                 spans [{:.9}, {:.9}] m",
                region.distance_range.0,
                region.distance_range.1,
                region.arm_range.0,
                region.arm_range.1
            ),
        });
    }
    let mut found: Vec<LocalMaximum> = Vec::new();
    let mut push = |phi0: f64, branch: Branch, kappa: f64, q: [f64; 3]| {
        let phi0 = crate::angle::wrap_pi(phi0);
        let phi0 = if phi0 == PI { -PI } else { phi0 };
        // Joints of the wrapped φ0: θ1, θ2 are unchanged, θ3 = φ_e − φ0 − θ1 − θ2.
        let q3 = pose.attitude - phi0 - q[0] - q[1];
        found.push(LocalMaximum { state: State::new(phi0, vec![q[0], q[1], q3]), branch, kappa });
    };
    for arc in &region.arcs {
        let (ts, periodic) = arc_samples(arc, opts.grid_step);
        for branch in Branch::BOTH {
            let mut eval = |phi0: f64| kappa_at(robot, &vm, phi0, branch).map_or(-1.0, |v| v.0);
            let vs: Vec<f64> = ts.iter().map(|&t| eval(t)).collect();
            let n = ts.len();
            if n == 1 {
                if let Some((k, q)) = kappa_at(robot, &vm, ts[0], branch) {
                    push(ts[0], branch, k, q);
                }
                continue;
            }
            for i in 0..n {
                // Neighbours (periodic on a full circle; missing at the ends of an arc).
                let (prev, next) = if periodic {
                    let p = (i + n - 1) % n;
                    let q = (i + 1) % n;
                    let tp = if i == 0 { ts[p] - TAU } else { ts[p] };
                    let tq = if i == n - 1 { ts[q] + TAU } else { ts[q] };
                    (Some((tp, vs[p])), Some((tq, vs[q])))
                } else {
                    (
                        (i > 0).then(|| (ts[i - 1], vs[i - 1])),
                        (i + 1 < n).then(|| (ts[i + 1], vs[i + 1])),
                    )
                };
                // Strict on the left, loose on the right: a plateau yields one maximum.
                let left_ok = prev.is_none_or(|p| vs[i] > p.1);
                let right_ok = next.is_none_or(|q| vs[i] >= q.1);
                if !(left_ok && right_ok) || vs[i] < 0.0 {
                    continue;
                }
                let a = prev.map_or(ts[i], |p| p.0);
                let b = next.map_or(ts[i], |q| q.0);
                let (mut x, mut v) = golden_max(&mut eval, a, b, opts.tolerance);
                if vs[i] > v {
                    (x, v) = (ts[i], vs[i]);
                }
                if let Some((k, q)) = kappa_at(robot, &vm, x, branch) {
                    debug_assert_eq!(k, v);
                    push(x, branch, k, q);
                }
            }
        }
    }
    // The same maximum can be reached from two neighbouring brackets; keep it once.
    found.sort_by(|a, b| {
        (a.branch.sign(), a.state.base_attitude)
            .partial_cmp(&(b.branch.sign(), b.state.base_attitude))
            .unwrap()
    });
    found.dedup_by(|a, b| {
        a.branch == b.branch
            && angle_diff(a.state.base_attitude, b.state.base_attitude).abs() < 1e3 * opts.tolerance
    });
    found.sort_by(|a, b| b.kappa.total_cmp(&a.kappa).then(b.branch.sign().cmp(&a.branch.sign())));
    Ok(found)
}

/// Largest allowed mismatch between the current configuration's pose and the given pose:
/// relative to `1 + |r_e|` on the position (m), absolute on the attitude (rad). A guard against
/// passing a state that is not at the pose, not a precision setting.
pub const CURRENT_POSE_TOLERANCE: f64 = 1e-6;

/// Unwraps `m` towards `current`: `φ0*`, `θ1*`, `θ2*` within π of the current values and
/// `θ3* = φ_e − φ0* − θ1* − θ2*` with `φ_e = current φ0 + Σ current θ`.
fn unwrap_towards(m: &LocalMaximum, current: &State) -> (State, f64) {
    let phi0 = unwrap_near(m.state.base_attitude, current.base_attitude);
    let t1 = unwrap_near(m.state.joints[0], current.joints[0]);
    let t2 = unwrap_near(m.state.joints[1], current.joints[1]);
    let phie = current.base_attitude + current.joints.iter().sum::<f64>();
    let t3 = phie - phi0 - t1 - t2;
    let joints = vec![t1, t2, t3];
    let amplitude =
        joints.iter().zip(&current.joints).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    (State::new(phi0, joints), amplitude)
}

/// Global maximum of `κ(φ0)` over reachable base attitudes and both branches for a fixed pose
/// (Sec. 5.3.2), from [`local_maxima`].
///
/// Without `current` the returned state is the IK state (`φ0 ∈ [−π, π)`), and of tied maxima
/// (κ within [`TIE_RELATIVE`]) the positive branch, then the smallest `φ0`, is taken.
///
/// With `current` (which must have the pose `pose`: positions within
/// [`CURRENT_POSE_TOLERANCE`]`·(1 + |r_e|)` m, attitude within [`CURRENT_POSE_TOLERANCE`] rad
/// mod 2π — else
/// [`Error::InvalidArgument`]): ties are broken by the smallest amplitude
/// `max_i |θ*_i − θ_cur,i|`, and the returned state is unwrapped towards the current one:
/// `φ0*` within π of the current `φ0`, `θ1*`, `θ2*` within π of the current `θ1`, `θ2`, and
/// `θ3* = φ_e − φ0* − θ1* − θ2*` with `φ_e = current φ0 + Σ current θ` (exactly the current
/// end-effector attitude, so a reconfiguration closes the loop without a 2π jump).
pub fn best_attitude(
    robot: &Robot,
    pose: &Pose,
    current: Option<&State>,
    opts: &MaxKappaOptions,
) -> Result<Optimum, Error> {
    if let Some(cur) = current {
        robot.require_three_links()?;
        robot.check_state(cur)?;
        let p = robot.pose(cur);
        let scale = 1.0 + pose.x.hypot(pose.y);
        let d_att = angle_diff(p.attitude, pose.attitude).abs();
        if (p.x - pose.x).abs() > CURRENT_POSE_TOLERANCE * scale
            || (p.y - pose.y).abs() > CURRENT_POSE_TOLERANCE * scale
            || d_att.is_nan()
            || d_att > CURRENT_POSE_TOLERANCE
        {
            return Err(Error::InvalidArgument {
                what: format!(
                    "the current configuration has the end-effector pose ({:.9}°, {:.9} m, \
                     {:.9} m), not the given pose ({:.9}°, {:.9} m, {:.9} m)",
                    p.attitude.to_degrees(),
                    p.x,
                    p.y,
                    pose.attitude.to_degrees(),
                    pose.x,
                    pose.y
                ),
            });
        }
    }
    let maxima = local_maxima(robot, pose, opts)?;
    let top = maxima.first().map(|m| m.kappa).ok_or_else(|| Error::NoConvergence {
        what: "no local maximum of κ found on the reachable base attitudes".into(),
    })?;
    let mut tied: Vec<&LocalMaximum> =
        maxima.iter().filter(|m| m.kappa >= top - TIE_RELATIVE * top).collect();
    tied.sort_by(|a, b| {
        b.branch
            .sign()
            .cmp(&a.branch.sign())
            .then(a.state.base_attitude.total_cmp(&b.state.base_attitude))
    });
    match current {
        None => {
            let m = tied[0];
            Ok(Optimum {
                state: m.state.clone(),
                branch: m.branch,
                kappa: m.kappa,
                amplitude: None,
            })
        }
        Some(cur) => {
            let mut best: Option<(State, f64, &LocalMaximum)> = None;
            for m in tied {
                let (s, amp) = unwrap_towards(m, cur);
                if best.as_ref().is_none_or(|b| amp < b.1) {
                    best = Some((s, amp, m));
                }
            }
            let (state, amp, m) = best.expect("at least one tied maximum");
            Ok(Optimum { state, branch: m.branch, kappa: m.kappa, amplitude: Some(amp) })
        }
    }
}

/// Margin a reconfiguration target keeps from the ends of each declared joint range, rad
/// (5°, or a tenth of a narrower range): tracking resumes with room before the next
/// `joint_range` trigger.
pub const JOINT_RANGE_TARGET_MARGIN: f64 = 5.0 * PI / 180.0;

/// Whether every joint of `state` lies inside its declared range shrunk by
/// `min(`[`JOINT_RANGE_TARGET_MARGIN`]`, width/10)` at both ends (true without ranges).
pub fn within_joint_ranges(robot: &Robot, state: &State) -> bool {
    robot.joint_ranges().iter().zip(&state.joints).all(|(r, &q)| {
        r.is_none_or(|r| {
            let m = JOINT_RANGE_TARGET_MARGIN.min(0.1 * r.width());
            r.min + m <= q && q <= r.max - m
        })
    })
}

/// Reconfiguration targets on the fiber of `current`'s end-effector pose, best first: every
/// configuration with that pose and `κ ≥ min_kappa` is a valid target of a quasi-self-motion,
/// and when the max-κ one is hard to reach (a large base rotation must come from joint loops)
/// a nearer one may be easy.
///
/// The list starts with [`best_attitude`]'s answer, then the other local maxima of κ with
/// `κ ≥ min_kappa`, then the grid configurations (`opts.grid_step` over the reachable arcs,
/// both branches) with `κ ≥ min_kappa` in order of increasing amplitude
/// `max_i |θ_i − θ_cur,i|`, at most `count` entries in all, none within 8 grid steps of
/// an earlier one of the same branch (so the alternatives differ). Every state is unwrapped towards `current` as in
/// [`best_attitude`] (so a reconfiguration to it closes the end-effector loop exactly).
/// When the robot declares joint ranges only states inside them ([`within_joint_ranges`]) are
/// listed: the list then starts with [`best_attitude`]'s answer only if that one is inside,
/// and may be empty.
/// Errors as [`best_attitude`].
pub fn fiber_targets(
    robot: &Robot,
    current: &State,
    min_kappa: f64,
    count: usize,
    opts: &MaxKappaOptions,
) -> Result<Vec<Optimum>, Error> {
    robot.require_three_links()?;
    robot.check_state(current)?;
    let pose = robot.pose(current);
    let best = best_attitude(robot, &pose, Some(current), opts)?;
    let inside = |s: &State| within_joint_ranges(robot, s);
    let mut out = if inside(&best.state) { vec![best] } else { Vec::new() };
    let mut near: Vec<(f64, LocalMaximum)> = Vec::new();
    for m in local_maxima(robot, &pose, opts)? {
        if m.kappa >= min_kappa {
            near.push((-1.0, m));
        }
    }
    let vm = VmPose::new(robot, &pose)?;
    let mut grid: Vec<(f64, LocalMaximum)> = Vec::new();
    for arc in &classify_pose(robot, &pose)?.arcs {
        for &phi0 in &arc_samples(arc, opts.grid_step).0 {
            for branch in Branch::BOTH {
                if let Some((kappa, q)) = kappa_at(robot, &vm, phi0, branch)
                    && kappa >= min_kappa
                {
                    let q3 = pose.attitude - phi0 - q[0] - q[1];
                    let m = LocalMaximum {
                        state: State::new(phi0, vec![q[0], q[1], q3]),
                        branch,
                        kappa,
                    };
                    grid.push((unwrap_towards(&m, current).1, m));
                }
            }
        }
    }
    grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    near.extend(grid);
    for (_, m) in near {
        if out.len() >= count {
            break;
        }
        let (state, amplitude) = unwrap_towards(&m, current);
        if !inside(&state) {
            continue;
        }
        let close = out.iter().any(|o| {
            o.branch == m.branch
                && angle_diff(o.state.base_attitude, state.base_attitude).abs()
                    < 8.0 * opts.grid_step
        });
        if !close {
            out.push(Optimum {
                state,
                branch: m.branch,
                kappa: m.kappa,
                amplitude: Some(amplitude),
            });
        }
    }
    Ok(out)
}

/// The curve `κ(φ0)` for plots: `φ0 = −π + k·step` for `k = 0, 1, …` while `φ0 < π`, each
/// with both branches (positive first). Empty for a robot without three links, a non-finite
/// pose, or a step outside `[MIN_GRID_STEP, 2π]` (the work budget).
pub fn kappa_curve(robot: &Robot, pose: &Pose, step: f64) -> Vec<KappaSample> {
    let Ok(vm) = VmPose::new(robot, pose) else { return Vec::new() };
    if !(MIN_GRID_STEP * (1.0 - 1e-9)..=TAU).contains(&step) {
        return Vec::new();
    }
    let n = ((TAU / step) - 1e-9).ceil() as usize;
    let mut out = Vec::with_capacity(2 * n);
    for k in 0..n {
        let phi0 = -PI + k as f64 * step;
        for branch in Branch::BOTH {
            out.push(KappaSample {
                base_attitude: phi0,
                branch,
                kappa: kappa_at(robot, &vm, phi0, branch).map(|v| v.0),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::position_ik;
    use crate::model::{Base, Link};

    fn deg(v: f64) -> f64 {
        v.to_radians()
    }

    fn k1() -> State {
        State::new(deg(-10.1), vec![deg(-9.6), deg(34.6), deg(-10.2)])
    }

    /// Brute force with `kappa_curve` plus the arc ends found by bisection on IK reachability
    /// (not from the analytic arcs): per branch, the largest κ and where.
    fn brute(robot: &Robot, pose: &Pose, step: f64) -> Vec<(Branch, f64, f64)> {
        let curve = kappa_curve(robot, pose, step);
        let mut out = Vec::new();
        for branch in Branch::BOTH {
            let pts: Vec<&KappaSample> = curve.iter().filter(|s| s.branch == branch).collect();
            let mut best = (f64::NAN, -1.0);
            for (i, s) in pts.iter().enumerate() {
                if let Some(k) = s.kappa.filter(|&k| k > best.1) {
                    best = (s.base_attitude, k);
                }
                // Reachability changes between two samples: bisect to the arc end.
                let next = pts[(i + 1) % pts.len()];
                if s.kappa.is_some() != next.kappa.is_some() {
                    let (mut a, mut b) = (s.base_attitude, next.base_attitude);
                    if b < a {
                        b += TAU;
                    }
                    let a_ok = s.kappa.is_some();
                    for _ in 0..80 {
                        let m = 0.5 * (a + b);
                        if position_ik(robot, pose, m, branch).is_ok() == a_ok {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    let end = if a_ok { a } else { b };
                    let st = position_ik(robot, pose, end, branch).unwrap();
                    let k = robot.kappa(&st).unwrap();
                    if k > best.1 {
                        best = (end, k);
                    }
                }
            }
            // Near an arc end κ can peak sharply (θ2 moves like a square root there), so a
            // uniform scan alone is only good to ~1e-8: rescan ±1 step 2000 times finer.
            let centre = best.0;
            for k in -1000..=1000 {
                let phi0 = centre + step * k as f64 / 1000.0;
                if let Ok(st) = position_ik(robot, pose, phi0, branch) {
                    let kappa = robot.kappa(&st).unwrap();
                    if kappa > best.1 {
                        best = (phi0, kappa);
                    }
                }
            }
            out.push((branch, best.0, best.1));
        }
        out
    }

    #[test]
    fn agrees_with_brute_scan() {
        let r = Robot::paper();
        let step = deg(0.001);
        let mut poses = vec![r.pose(&k1())];
        for (phi0, q) in [
            (18.0, [-35.0, 27.0, -5.0]),
            (40.0, [60.0, -100.0, 20.0]),
            (-150.0, [10.0, 170.0, 80.0]),
            (0.0, [5.0, 2.0, -3.0]), // near the outer boundary
            (90.0, [-120.0, 150.0, 0.0]),
        ] {
            poses.push(r.pose(&State::new(deg(phi0), q.iter().map(|v| deg(*v)).collect())));
        }
        for pose in &poses {
            let maxima = local_maxima(&r, pose, &MaxKappaOptions::default()).unwrap();
            let best = best_attitude(&r, pose, None, &MaxKappaOptions::default()).unwrap();
            let b = brute(&r, pose, step);
            let global = b.iter().map(|x| x.2).fold(0.0, f64::max);
            assert!(best.kappa >= global * (1.0 - 1e-9), "{pose:?}: {} < {global}", best.kappa);
            assert!(best.kappa <= global * (1.0 + 1e-9), "{pose:?}: {} > {global}", best.kappa);
            // Recompute κ of the returned state from scratch.
            assert!((r.kappa(&best.state).unwrap() - best.kappa).abs() < 1e-12 * best.kappa);
            let back = r.pose(&best.state);
            assert!((back.x - pose.x).abs() < 1e-11 && (back.y - pose.y).abs() < 1e-11);
            for &(branch, phi, k) in &b {
                let m = maxima.iter().find(|m| m.branch == branch).unwrap();
                assert!(
                    (m.kappa - k).abs() <= 1e-9 * k,
                    "{branch:?}: {} vs {k} at {}° (module {:?})\n{pose:?}",
                    m.kappa,
                    phi.to_degrees(),
                    m
                );
                // The per-branch argmax: within the scan resolution unless another maximum of
                // the branch ties with it.
                let near = maxima.iter().filter(|x| x.branch == branch).any(|x| {
                    angle_diff(x.state.base_attitude, phi).abs() <= 2.0 * step
                        && x.kappa >= k * (1.0 - 1e-9)
                });
                assert!(near, "{branch:?}: brute argmax {}° not found", phi.to_degrees());
            }
            // Mirror symmetry: the branches tie (docs/paper-notes.md).
            assert!((b[0].2 - b[1].2).abs() <= 1e-9 * b[0].2, "{b:?}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

        /// Random robots and poses: the module against a 0.01° scan (plus local rescan), and
        /// the branch tie of docs/paper-notes.md, which must hold beyond the paper robot too.
        #[test]
        fn random_robots_agree_with_brute_scan(
            masses in proptest::collection::vec(1.0..500.0f64, 4),
            lengths in proptest::collection::vec(0.3..6.0f64, 4),
            coms in proptest::collection::vec(0.0..1.0f64, 3),
            base_inertia in 1.0..200.0f64,
            q in proptest::collection::vec(-PI..PI, 4),
        ) {
            let links = (0..3)
                .map(|j| Link {
                    mass: masses[j + 1],
                    inertia: masses[j + 1] * lengths[j + 1].powi(2) / 12.0,
                    length: lengths[j + 1],
                    com: coms[j],
                })
                .collect();
            let base = Base { mass: masses[0], inertia: base_inertia, joint_offset: lengths[0] };
            let r = Robot::new(None, base, links).unwrap();
            let pose = r.pose(&State::new(q[0], q[1..].to_vec()));
            let step = deg(0.01);
            let best = best_attitude(&r, &pose, None, &MaxKappaOptions::default()).unwrap();
            let b = brute(&r, &pose, step);
            let global = b.iter().map(|x| x.2).fold(0.0, f64::max);
            proptest::prop_assert!(
                (best.kappa - global).abs() <= 1e-9 * global,
                "module {} vs brute {global}", best.kappa
            );
            proptest::prop_assert!(
                (b[0].2 - b[1].2).abs() <= 1e-9 * global,
                "branch maxima {} vs {}", b[0].2, b[1].2
            );
        }
    }

    #[test]
    fn reference_k1_pose() {
        let r = Robot::paper();
        let reference: serde_json::Value =
            serde_json::from_str(include_str!("../tests/data/reference.json")).unwrap();
        let ba = &reference["best_attitude_at_K1_pose"];
        let p = &ba["pose"];
        let pose = Pose::new(
            deg(p["attitude_deg"].as_f64().unwrap()),
            p["x"].as_f64().unwrap(),
            p["y"].as_f64().unwrap(),
        );
        let state_k1 =
            reference["states"].as_array().unwrap().iter().find(|s| s["name"] == "K1").unwrap();
        let current = State::new(
            deg(state_k1["base_attitude_deg"].as_f64().unwrap()),
            state_k1["joints_deg"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| deg(v.as_f64().unwrap()))
                .collect(),
        );
        let maxima: Vec<&serde_json::Value> = ba["maxima"].as_array().unwrap().iter().collect();
        let check = |o: &Optimum, m: &serde_json::Value| {
            assert_eq!(o.branch.sign() as i64, m["branch"].as_i64().unwrap());
            let phi = m["base_attitude_deg"].as_f64().unwrap();
            assert!(
                (o.state.base_attitude.to_degrees() - phi).abs() < 1e-4,
                "{} vs {phi}",
                o.state.base_attitude.to_degrees()
            );
            for (a, b) in o.state.joints.iter().zip(m["joints_deg"].as_array().unwrap()) {
                assert!((a.to_degrees() - b.as_f64().unwrap()).abs() < 1e-4, "{a} vs {b}");
            }
            assert!((o.kappa - m["kappa"].as_f64().unwrap()).abs() < 1e-9);
        };
        let with = best_attitude(&r, &pose, Some(&current), &MaxKappaOptions::default()).unwrap();
        check(&with, maxima.iter().find(|m| m["branch"] == 1).unwrap());
        // amplitude = |θ1* − θ1,K1| ≈ 71°, the paper's first reconfiguration.
        let amp = with.amplitude.unwrap().to_degrees();
        assert!((amp - (80.63379286612823 - 9.6)).abs() < 1e-4, "{amp}");
        let without = best_attitude(&r, &pose, None, &MaxKappaOptions::default()).unwrap();
        assert!(without.amplitude.is_none());
        let m = maxima.iter().find(|m| m["branch"] == without.branch.sign()).unwrap();
        check(&without, m);
        // A current configuration on the other branch prefers the other tied maximum.
        let mirror = position_ik(&r, &pose, current.base_attitude, Branch::Negative).unwrap();
        let other = best_attitude(&r, &pose, Some(&mirror), &MaxKappaOptions::default()).unwrap();
        assert_eq!(other.branch, Branch::Negative);
    }

    #[test]
    fn unwrapping_keeps_the_current_turns() {
        let r = Robot::paper();
        // The K1 configuration with every angle moved by whole turns.
        let k = k1();
        let cur = State::new(
            k.base_attitude + TAU,
            vec![k.joints[0] - TAU, k.joints[1] + 2.0 * TAU, k.joints[2]],
        );
        let pose = r.pose(&cur);
        let o = best_attitude(&r, &pose, Some(&cur), &MaxKappaOptions::default()).unwrap();
        assert!((o.state.base_attitude - cur.base_attitude).abs() <= PI);
        for i in 0..2 {
            assert!((o.state.joints[i] - cur.joints[i]).abs() <= PI);
        }
        let phie_cur = cur.base_attitude + cur.joints.iter().sum::<f64>();
        let phie = o.state.base_attitude + o.state.joints.iter().sum::<f64>();
        assert!((phie - phie_cur).abs() < 1e-12);
        let amp = (0..3).map(|i| (o.state.joints[i] - cur.joints[i]).abs()).fold(0.0, f64::max);
        assert_eq!(o.amplitude, Some(amp));
        // Same optimum as from the plain K1 configuration, up to whole turns.
        let plain = best_attitude(&r, &pose, Some(&k), &MaxKappaOptions::default()).unwrap();
        assert!((plain.amplitude.unwrap() - amp).abs() < 1e-9);
        assert!(angle_diff(plain.state.base_attitude, o.state.base_attitude).abs() < 1e-12);
    }

    #[test]
    fn errors() {
        let r = Robot::paper();
        let pose = r.pose(&k1());
        let wrong = State::new(0.0, vec![0.0, 0.0, 0.0]);
        let e = best_attitude(&r, &pose, Some(&wrong), &MaxKappaOptions::default()).unwrap_err();
        assert!(e.to_string().contains("current configuration"), "{e}");
        let far = Pose::new(0.0, 100.0, 0.0);
        let e = best_attitude(&r, &far, None, &MaxKappaOptions::default()).unwrap_err();
        assert!(matches!(e, Error::Unreachable { .. }), "{e}");
        for bad in [
            MaxKappaOptions { grid_step: 0.0, ..Default::default() },
            MaxKappaOptions { grid_step: 1.0, ..Default::default() },
            MaxKappaOptions { tolerance: f64::NAN, ..Default::default() },
        ] {
            assert!(matches!(
                best_attitude(&r, &pose, None, &bad),
                Err(Error::InvalidArgument { .. })
            ));
        }
        let two = Robot::new(
            None,
            Base { mass: 10.0, inertia: 1.0, joint_offset: 0.5 },
            vec![Link { mass: 1.0, inertia: 0.1, length: 1.0, com: 0.5 }; 2],
        )
        .unwrap();
        assert!(matches!(
            best_attitude(&two, &pose, None, &MaxKappaOptions::default()),
            Err(Error::NeedsThreeLinks { links: 2 })
        ));
        assert!(kappa_curve(&two, &pose, 0.1).is_empty());
    }

    #[test]
    fn unique_pose_gives_its_only_configuration() {
        let r = Robot::paper();
        let v = r.virtual_lengths();
        // On the outer surface: φ0 = α, arm stretched.
        let rho = v[0] + v[1] + v[2];
        let pose = Pose::new(0.5, v[3] * 0.5f64.cos() + rho, v[3] * 0.5f64.sin());
        let o = best_attitude(&r, &pose, None, &MaxKappaOptions::default()).unwrap();
        assert!(o.state.base_attitude.abs() < 1e-12, "{o:?}");
        assert!(o.state.joints[1].abs() < 1e-6, "{o:?}");
    }
}
