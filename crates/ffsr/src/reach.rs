//! The distances from the system centre of mass that a planar robot reaches within its joint
//! ranges, and the workspace check of a desired pose before tracking.
//!
//! The virtual manipulator (see [`crate::kinematics`]) puts the end-effector at
//! `r_e = Σ_{k=0}^{n} L̂_k u_k` from the system centre of mass (`L̂_0 = b̂0`, `u_0` the base
//! direction), `u_k` at the angle `Φ_k = φ0 + θ_1 + … + θ_k`. The base attitude `φ0` is free
//! along the fiber, so the distance of any such chain point `S = Σ_{k=0}^{m} ℓ_k u_k` depends on
//! the relative joint angles only:
//!
//! `|S(θ)| = |Σ_{k=0}^{m} ℓ_k e^{i(θ_1 + … + θ_k)}|`, `θ ∈ B = Π_j [min_j, max_j]`
//!
//! (a joint without a declared range spans the whole circle). `B` is connected and `|S|`
//! continuous, so the reached distances are one interval `[r_min, r_max]`, and turning `φ0`
//! sweeps the annulus `r_min ≤ |S| ≤ r_max` ([`distance_range`]). Without ranges this is the
//! free chain's `[max(0, 2 max ℓ − Σ ℓ), Σ ℓ]` of [`crate::no_qsm::task_reachable`]; with them
//! it can be much narrower (a joint that cannot fold keeps the arm from the centre).
//!
//! [`Workspace`] checks a desired pose against both: the free chain's annulus (exact, the
//! closed form) and, where ranges are declared, the ranged intervals of the end-effector
//! (`|r_e|`, all `n` joints) and, on the pose task, of the wrist point
//! `Ĵ_n = r_e − L̂_n u_e` (`n − 1` joints; the last link's direction is the desired attitude).
//! Both are necessary conditions, so a pose outside either is certainly unreachable within the
//! ranges (beyond [`RANGE_REACH_TOLERANCE`]).

use crate::error::Error;
use crate::kinematics::Pose;
use crate::model::{JointRange, Robot};
use crate::task::Task;
use std::f64::consts::{PI, TAU};

/// Widening of a ranged distance interval before a pose is judged outside it, relative to the
/// chain's length `Σ ℓ`: `[r_min − tol, r_max + tol]`, `tol = 1e-6 Σ ℓ`. The search's optimum
/// is a configuration inside the box, so it can only fall short of the true extreme; its
/// coordinate steps converge to `1e-15 (Σ ℓ)²` in `|S|²`, far inside this margin, so the
/// margin covers convergence and rounding many times over. (A missed basin is what the dense
/// starts guard against; the tests compare with brute-force sampling of random chains.)
pub const RANGE_REACH_TOLERANCE: f64 = 1e-6;

/// Most start points of the search over the joint box (the work budget of [`distance_range`]:
/// `O(starts · m)` to rank them, then coordinate sweeps from the best [`REFINED_STARTS`]).
pub const MAX_STARTS: usize = 4096;

/// Starts refined by coordinate sweeps, for each of the minimum and the maximum.
pub const REFINED_STARTS: usize = 64;

/// Most coordinate sweeps of one refinement.
const MAX_SWEEPS: usize = 500;

/// The distances a chain reaches within its joint box, with configurations attaining them.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceRange {
    /// The least distance found, m (attained at `argmin`).
    pub min: f64,
    /// The largest distance found, m (attained at `argmax`).
    pub max: f64,
    /// Relative joint angles `θ_1..θ_m` inside the box with `|S| = min`, rad.
    pub argmin: Vec<f64>,
    /// Relative joint angles `θ_1..θ_m` inside the box with `|S| = max`, rad.
    pub argmax: Vec<f64>,
    /// `Σ ℓ`, m.
    pub length: f64,
}

impl DistanceRange {
    /// The widening [`RANGE_REACH_TOLERANCE`]` · Σ ℓ`, m.
    pub fn tolerance(&self) -> f64 {
        RANGE_REACH_TOLERANCE * self.length
    }
    /// Whether distance `d` lies in `[min − tol, max + tol]`.
    pub fn contains(&self, d: f64) -> bool {
        d >= self.min - self.tolerance() && d <= self.max + self.tolerance()
    }
}

/// `|S(θ)|` for segment lengths `ℓ_0..ℓ_m` and relative angles `θ_1..θ_m`, m.
pub fn chain_distance(lengths: &[f64], angles: &[f64]) -> f64 {
    let (mut x, mut y, mut phi) = (lengths[0], 0.0, 0.0);
    for (l, a) in lengths[1..].iter().zip(angles) {
        phi += a;
        let (s, c) = phi.sin_cos();
        x += l * c;
        y += l * s;
    }
    x.hypot(y)
}

/// The interval `[r_min, r_max]` of `|S(θ)|` over the joint box (module doc): segment lengths
/// `ℓ_0..ℓ_m` (m) and one optional range per relative angle `θ_1..θ_m` (rad).
///
/// A box-constrained search: `|S|` at every point of a start grid (`g` values per joint, the
/// ends of a range included, `g^m ≤` [`MAX_STARTS`]; a Halton set of that many points when
/// `g` would drop below 4), plus the stretched and folded chains clamped into the box; then
/// exact coordinate steps from the best [`REFINED_STARTS`] for each end. One step turns the
/// tail `T_j = Σ_{k≥j} ℓ_k e^{iΦ_k}` about its joint with the head `H_j = S − T_j` fixed:
/// `|S|² = |H_j|² + |T_j|² + 2 |H_j||T_j| cos(δ + arg T_j − arg H_j)`, whose best `δ` on the
/// joint's interval is in closed form (the unconstrained optimum, or the end nearest to it on
/// the circle). The steps never worsen `|S|` and stop when a sweep gains less than
/// `1e-15 (Σ ℓ)²` in `|S|²`.
pub fn distance_range(
    lengths: &[f64],
    ranges: &[Option<JointRange>],
) -> Result<DistanceRange, Error> {
    if lengths.is_empty() || ranges.len() + 1 != lengths.len() {
        return Err(Error::InvalidArgument {
            what: format!(
                "a chain of {} segments needs {} joint ranges, got {}",
                lengths.len(),
                lengths.len().saturating_sub(1),
                ranges.len()
            ),
        });
    }
    if lengths.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
        return Err(Error::NotFinite { what: "chain segment lengths".into() });
    }
    let length: f64 = lengths.iter().sum();
    // Each joint's interval; a range of a full turn or more is the whole circle.
    let spans: Vec<(f64, f64)> = ranges
        .iter()
        .map(|r| match r {
            Some(r) if r.width() < TAU => (r.min, r.max),
            _ => (-PI, PI),
        })
        .collect();
    let free: Vec<bool> = ranges.iter().map(|r| r.is_none_or(|r| r.width() >= TAU)).collect();
    let starts = starts(&spans, &free);
    let value = |a: &[f64]| chain_distance(lengths, a);
    let mut ranked: Vec<(f64, usize)> =
        starts.iter().enumerate().map(|(i, a)| (value(a), i)).collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let refine = |maximise: bool| -> (f64, Vec<f64>) {
        let picks: Vec<usize> = if maximise {
            ranked.iter().rev().take(REFINED_STARTS).map(|p| p.1).collect()
        } else {
            ranked.iter().take(REFINED_STARTS).map(|p| p.1).collect()
        };
        let mut best: Option<(f64, Vec<f64>)> = None;
        for i in picks {
            let mut a = starts[i].clone();
            sweep(lengths, &spans, &free, &mut a, maximise);
            let v = value(&a);
            let better = best.as_ref().is_none_or(|(b, _)| if maximise { v > *b } else { v < *b });
            if better {
                best = Some((v, a));
            }
        }
        best.expect("at least one start")
    };
    let (max, argmax) = refine(true);
    let (min, argmin) = refine(false);
    Ok(DistanceRange { min, max, argmin, argmax, length })
}

/// The start points: a grid of `g` values per joint (ends included; a free joint's `g` values
/// over `[−π, π)`) when `g ≥ 4` fits [`MAX_STARTS`], else a Halton set; plus the stretched
/// (every `θ = 0`) and folded (every `θ = π`) chains, each angle moved to the nearest point of
/// its interval.
fn starts(spans: &[(f64, f64)], free: &[bool]) -> Vec<Vec<f64>> {
    let m = spans.len();
    let mut out = Vec::new();
    if m == 0 {
        return vec![Vec::new()];
    }
    let g = (MAX_STARTS as f64).powf(1.0 / m as f64).floor() as usize;
    let at = |j: usize, u: f64| {
        let (lo, hi) = spans[j];
        if free[j] {
            lo + (hi - lo) * u * (1.0 - 1.0 / g.max(2) as f64)
        } else {
            lo + (hi - lo) * u
        }
    };
    if g >= 4 {
        let count = g.pow(m as u32);
        for idx in 0..count {
            let mut rest = idx;
            let a = (0..m)
                .map(|j| {
                    let i = rest % g;
                    rest /= g;
                    at(j, i as f64 / (g - 1) as f64)
                })
                .collect();
            out.push(a);
        }
    } else {
        const PRIMES: [u64; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
        for i in 0..MAX_STARTS as u64 {
            let a = (0..m)
                .map(|j| {
                    let (lo, hi) = spans[j];
                    lo + (hi - lo) * halton(i + 1, PRIMES[j % PRIMES.len()])
                })
                .collect();
            out.push(a);
        }
    }
    for target in [0.0, PI] {
        out.push((0..m).map(|j| nearest_in(spans[j], free[j], target)).collect());
    }
    out
}

/// The radical inverse of `i` in base `b`, in `[0, 1)`.
fn halton(mut i: u64, b: u64) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The point of the interval `span` nearest on the circle to the angle `target` (any turn):
/// `target` itself moved by whole turns if some copy lies inside, else the end at the smaller
/// circular distance. A free joint takes `target` as is.
fn nearest_in(span: (f64, f64), free: bool, target: f64) -> f64 {
    if free {
        return crate::angle::wrap_pi(target);
    }
    let (lo, hi) = span;
    let inside = lo + (target - lo).rem_euclid(TAU);
    if inside <= hi {
        return inside;
    }
    let circ = |a: f64| {
        let d = (a - target).rem_euclid(TAU);
        d.min(TAU - d)
    };
    if circ(lo) <= circ(hi) { lo } else { hi }
}

/// Coordinate sweeps from `a` (module doc of [`distance_range`]): each joint in turn set to its
/// best angle with the others fixed, until a sweep gains less than `1e-15 (Σ ℓ)²` in `|S|²`.
fn sweep(lengths: &[f64], spans: &[(f64, f64)], free: &[bool], a: &mut [f64], maximise: bool) {
    let m = a.len();
    let scale: f64 = lengths.iter().sum::<f64>().powi(2);
    let mut seg = vec![[0.0; 2]; m + 1];
    let squared = |seg: &[[f64; 2]]| {
        let (x, y) = seg.iter().fold((0.0, 0.0), |(x, y), s| (x + s[0], y + s[1]));
        x * x + y * y
    };
    let place = |a: &[f64], seg: &mut [[f64; 2]]| {
        let mut phi = 0.0;
        seg[0] = [lengths[0], 0.0];
        for k in 1..=m {
            phi += a[k - 1];
            let (s, c) = phi.sin_cos();
            seg[k] = [lengths[k] * c, lengths[k] * s];
        }
    };
    place(a, &mut seg);
    let mut current = squared(&seg);
    for _ in 0..MAX_SWEEPS {
        let before = current;
        for j in 1..=m {
            let (mut h, mut t) = ([0.0; 2], [0.0; 2]);
            for (k, s) in seg.iter().enumerate() {
                let into = if k < j { &mut h } else { &mut t };
                into[0] += s[0];
                into[1] += s[1];
            }
            let (nh, nt) = (h[0].hypot(h[1]), t[0].hypot(t[1]));
            if nh == 0.0 || nt == 0.0 {
                continue; // |S| does not depend on this joint here
            }
            // The turn δ of the tail that (anti-)aligns it with the head.
            let psi = t[1].atan2(t[0]) - h[1].atan2(h[0]);
            let want = if maximise { -psi } else { PI - psi };
            let theta = nearest_in(spans[j - 1], free[j - 1], a[j - 1] + want);
            let old = a[j - 1];
            a[j - 1] = theta;
            place(a, &mut seg);
            let v = squared(&seg);
            let worse = if maximise { v < current } else { v > current };
            if worse {
                // (Rounding only: the closed-form step is the 1-D optimum.)
                a[j - 1] = old;
                place(a, &mut seg);
            } else {
                current = v;
            }
        }
        if (current - before).abs() < 1e-15 * scale {
            break;
        }
    }
}

/// The workspace of a planar robot on a task, for checking desired poses before tracking: the
/// free chain's annulus and, with declared joint ranges, the ranged distance intervals (module
/// doc).
#[derive(Debug, Clone)]
pub struct Workspace {
    task: Task,
    /// `|r_e|`'s interval over all joints, when a range is declared.
    end_effector: Option<DistanceRange>,
    /// On the pose task: `|Ĵ_n|`'s interval over joints `1..n−1`, when one of them has a range.
    wrist: Option<DistanceRange>,
    /// The last virtual link's length `L̂_n`, m (the wrist point is `r_e − L̂_n u_e`).
    last_length: f64,
}

impl Workspace {
    /// The workspace of `robot` on `task` (the ranged intervals computed once here).
    pub fn of(robot: &Robot, task: Task) -> Result<Workspace, Error> {
        let n = robot.dof();
        let lengths = robot.virtual_lengths();
        let ranges = robot.joint_ranges();
        let bounded = |r: &[Option<JointRange>]| r.iter().flatten().any(|r| r.width() < TAU);
        let end_effector =
            if bounded(ranges) { Some(distance_range(&lengths, ranges)?) } else { None };
        let wrist = match task {
            Task::Pose if bounded(&ranges[..n - 1]) => {
                Some(distance_range(&lengths[..n], &ranges[..n - 1])?)
            }
            _ => None,
        };
        Ok(Workspace { task, end_effector, wrist, last_length: lengths[n] })
    }

    /// The ranged interval of the end-effector's distance, if the robot declares ranges.
    pub fn end_effector_range(&self) -> Option<&DistanceRange> {
        self.end_effector.as_ref()
    }

    /// The ranged interval of the wrist point's distance (pose task), if any.
    pub fn wrist_range(&self) -> Option<&DistanceRange> {
        self.wrist.as_ref()
    }

    /// `None` if `pose` may be reachable, else where it lies outside (the planner's
    /// `workspace` stops: [`crate::planner::Stop::Workspace`] outside the free chain's annulus,
    /// [`crate::planner::Stop::JointRangeReach`] inside it but beyond a ranged interval).
    pub fn check(&self, robot: &Robot, pose: &Pose) -> Result<Option<Outside>, Error> {
        if !crate::no_qsm::task_reachable(robot, self.task, pose)? {
            return Ok(Some(Outside::Annulus));
        }
        if self.end_effector.is_none() && self.wrist.is_none() {
            // No declared range: the annulus is the whole check (it runs at every step
            // sample of the path).
            return Ok(None);
        }
        let l_n = self.last_length;
        let (s, c) = pose.attitude.sin_cos();
        let points = [
            (self.end_effector.as_ref(), false, pose.x.hypot(pose.y)),
            (self.wrist.as_ref(), true, (pose.x - l_n * c).hypot(pose.y - l_n * s)),
        ];
        for (range, wrist, distance) in points {
            if let Some(r) = range
                && !r.contains(distance)
            {
                return Ok(Some(Outside::Ranges { distance, reach: (r.min, r.max), wrist }));
            }
        }
        Ok(None)
    }
}

/// Where a pose lies outside a [`Workspace`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outside {
    /// Outside the free chain's annulus (no configuration reaches it, ranges or not).
    Annulus,
    /// Inside the annulus, but a point's distance from the system centre of mass is outside
    /// the interval the joint ranges allow.
    Ranges {
        /// The point's distance, m.
        distance: f64,
        /// `[r_min, r_max]` within the ranges, m.
        reach: (f64, f64),
        /// Whether the point is the wrist point `r_e − L̂_n u_e` (pose task), else `r_e`.
        wrist: bool,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded uniform stream (splitmix64), so the test needs no feature-gated crate.
    struct Uniform(u64);
    impl Uniform {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn range(min_deg: f64, max_deg: f64) -> Option<JointRange> {
        Some(JointRange { min: min_deg.to_radians(), max: max_deg.to_radians() })
    }

    #[test]
    fn without_ranges_the_interval_is_the_free_chains_annulus() {
        for lengths in [vec![0.3, 2.0, 1.5, 0.7], vec![3.0, 1.0, 0.5], vec![1.0, 1.0]] {
            let r = distance_range(&lengths, &vec![None; lengths.len() - 1]).unwrap();
            let total: f64 = lengths.iter().sum();
            let longest = lengths.iter().copied().fold(0.0, f64::max);
            let inner = (2.0 * longest - total).max(0.0);
            assert!((r.max - total).abs() < 1e-12 * total, "{} vs {total}", r.max);
            assert!((r.min - inner).abs() < 1e-9 * total, "{} vs {inner}", r.min);
            for (arg, want) in [(&r.argmax, r.max), (&r.argmin, r.min)] {
                assert!((chain_distance(&lengths, arg) - want).abs() < 1e-12);
            }
        }
    }

    /// Projected gradient steps on `|S|` (central differences, halving steps) from `a`: an
    /// optimiser independent of the search's closed-form coordinate steps.
    fn gradient_polish(lengths: &[f64], spans: &[(f64, f64)], a: &mut [f64], maximise: bool) {
        let sign = if maximise { 1.0 } else { -1.0 };
        let f = |a: &[f64]| sign * chain_distance(lengths, a);
        let clamp = |a: &mut [f64]| {
            for (x, (lo, hi)) in a.iter_mut().zip(spans) {
                *x = x.clamp(*lo, *hi);
            }
        };
        let mut step = 0.1;
        for _ in 0..2000 {
            let g: Vec<f64> = (0..a.len())
                .map(|j| {
                    let (mut p, mut m) = (a.to_vec(), a.to_vec());
                    p[j] += 1e-7;
                    m[j] -= 1e-7;
                    (f(&p) - f(&m)) / 2e-7
                })
                .collect();
            let mut trial = a.to_vec();
            for (x, g) in trial.iter_mut().zip(&g) {
                *x += step * g;
            }
            clamp(&mut trial);
            if f(&trial) > f(a) {
                a.copy_from_slice(&trial);
                step *= 1.5;
            } else {
                step *= 0.5;
                if step < 1e-12 {
                    break;
                }
            }
        }
    }

    #[test]
    fn the_interval_contains_every_sampled_and_polished_configuration() {
        // Random chains and boxes: the ends are attained by configurations inside the box, and
        // no configuration found otherwise — 20 000 uniform samples, a dense grid for up to
        // two joints, and independent projected-gradient polishing from 40 random starts per
        // end — lies outside [min − tol, max + tol] (a missed basin would show here).
        let mut rng = Uniform(26);
        for case in 0..30 {
            let m = 1 + case % 5;
            let lengths: Vec<f64> = (0..=m).map(|_| rng.next(0.1, 3.0)).collect();
            let ranges: Vec<Option<JointRange>> = (0..m)
                .map(|_| {
                    if rng.next(0.0, 1.0) < 0.2 {
                        return None;
                    }
                    let lo = rng.next(-200.0, 150.0);
                    range(lo, lo + rng.next(10.0, 200.0))
                })
                .collect();
            let r = distance_range(&lengths, &ranges).unwrap();
            let inside =
                |a: &[f64]| a.iter().zip(&ranges).all(|(a, r)| r.is_none_or(|r| r.contains(*a)));
            assert!(inside(&r.argmax) && inside(&r.argmin), "case {case}");
            assert!((chain_distance(&lengths, &r.argmax) - r.max).abs() < 1e-12);
            assert!((chain_distance(&lengths, &r.argmin) - r.min).abs() < 1e-12);
            let spans: Vec<(f64, f64)> =
                ranges.iter().map(|r| r.map_or((-PI, PI), |r| (r.min, r.max))).collect();
            let check = |a: &[f64], how: &str| {
                let d = chain_distance(&lengths, a);
                assert!(r.contains(d), "case {case} ({how}): {d} outside [{}, {}]", r.min, r.max);
            };
            let random = |rng: &mut Uniform| -> Vec<f64> {
                spans.iter().map(|(lo, hi)| rng.next(*lo, *hi)).collect()
            };
            for _ in 0..20_000 {
                let a = random(&mut rng);
                check(&a, "sample");
            }
            if m <= 2 {
                let g: usize = if m == 1 { 20_000 } else { 400 };
                for i in 0..g.pow(m as u32) {
                    let a: Vec<f64> = (0..m)
                        .map(|j| {
                            let (lo, hi) = spans[j];
                            lo + (hi - lo) * ((i / g.pow(j as u32)) % g) as f64 / (g - 1) as f64
                        })
                        .collect();
                    check(&a, "grid");
                }
            }
            for maximise in [true, false] {
                for _ in 0..40 {
                    let mut a = random(&mut rng);
                    gradient_polish(&lengths, &spans, &mut a, maximise);
                    check(&a, "polished");
                }
            }
        }
    }

    #[test]
    fn a_joint_that_cannot_fold_keeps_the_arm_from_the_centre() {
        // Two equal links from a point base: folded back (θ = 180°) they reach the centre; a
        // range [−90°, 90°] keeps |S| = |1 + e^{iθ}| = 2 cos(θ/2) ≥ √2.
        let r = distance_range(&[0.0, 1.0, 1.0], &[None, range(-90.0, 90.0)]).unwrap();
        assert!((r.min - 2f64.sqrt()).abs() < 1e-12 && (r.max - 2.0).abs() < 1e-12, "{r:?}");
    }
}
