//! The least time any reconfiguration can take under a joint-rate limit: a dynamic programme
//! over the states the joints can reach.
//!
//! A reconfiguration moves the joints with `|θ̇_i| ≤ ω` (the rate-optimal time law keeps one
//! joint at `ω`) and the base follows the zero-momentum constraint, `φ̇0 = F(θ)·θ̇` with
//! `F = −I_θ/I_ω` (Eq. 45). The base attitude reached is path-dependent (the nonholonomy the
//! Basis Algorithm exploits), so the question "how fast can `(φ0*, θ*)` be reached from
//! `(φ0ˢ, θˢ)`?" has no closed form. For the planar robot `F` depends on `θ` only, and for a
//! fixed joint end point the base attitudes reachable in time `t` form an interval (the joint
//! paths of duration `t` from `θˢ` to `θ` form a convex set under `|θ̇_i| ≤ ω`, and `φ0` varies
//! continuously over it). This module propagates that interval `[lo(θ), hi(θ)]` on a joint
//! lattice of spacing `h`: in each time step `dt = h/ω` every joint moves by `−h`, `0` or `+h`
//! (the 27 vertex velocities of the rate box, whose mixtures give every admissible rate), and
//! `φ0` changes by the trapezoid rule along the move, `h (F(θ) + F(θ + δh))·δ / 2`:
//!
//! `hi_{t+1}(θ) = max_δ hi_t(θ − δh) + ΔF(θ − δh → θ)`, and `lo` with `min`.
//!
//! A target is reached at the first step where its base attitude lies in the trilinear
//! interpolation of `[lo, hi]` at its joints. Every lattice walk is an admissible joint motion,
//! so apart from the quadrature along each move and the interpolation at the target the
//! lattice time is that of a real path: it approaches the minimum from above, to within a few
//! `dt`, converging as `h → 0` (fine joint zig-zags reproduce any path's base rotation, since
//! the holonomy between two nearby paths is the curl of `F` over the thin strip between
//! them). It is not a certified bound; its change with `h` shows how far from converged it is.
//! It answers what no single solver run can: whether a duration is out of reach for *every*
//! joint path.
//!
//! **Excursion bound** ([`MinTimeOptions::excursion`]). With zero momentum and the CoM at rest
//! every body turns with the base about the CoM: `r_e(φ0, θ) = R(φ0) p(θ)`, `p(θ) = r_e(0, θ)`,
//! and `φ_e = φ0 + Σθ`. So at a joint node the base attitudes that keep the end-effector
//! within `b_m` and `b_rad` of its start pose are the arcs
//! `φ0 ∈ ∠r_e0 − ∠p ± acos((|p|² + |r_e0|² − b_m²) / (2|p||r_e0|)) + 2πk` intersected with
//! `φ_e0 − Σθ ± b_rad`, and each node's range is clipped to them after every step (a range the
//! clip would split in two is an error, not a guess). The bound is checked at the nodes only:
//! between two nodes the joints move by at most `h` each and the end-effector follows the
//! chord of its end points to second order in `h` (`(Σ_j L̂_j Δφ_j²)/8`, Δφ_j the change of
//! body `j`'s attitude along the move), inside the convex set `|r − r_e0| ≤ b_m`,
//! `|φ − φ_e0| ≤ b_rad` whenever both ends are, up to that `O(h²)` — the order of the
//! lattice's other errors, so the refinement that shows convergence covers it too.
//!
//! **Wrapped joints** ([`MinTimeOptions::wrap_joints`]). Revolute joints without ranges: the
//! lattice is the torus of `2π/h` cells a joint, for any horizon. Walks that reach one cell
//! with different turns of the joints (lifts `θ + 2πk`) reach different base attitudes — the
//! base turns with every turn of a joint, `∮F_i dθ_i` — so a cell keeps one range per lift
//! (ranges that overlap are merged: their union is one interval, and it stays one as both
//! grow), at most [`MinTimeOptions::lift_ranges`]; more is an error. On a short horizon (no
//! walk can go round) the programme is the literal one.
//!
//! Figures (the example `reconfiguration_time_bound`, 50 °/s, on 4° / 3° / 2° lattices): on the
//! paper path, lookahead's preparatory reconfiguration needs ≈ 3.9 s to any start whose future
//! keeps `κ ≥ 0.07` (3.92 / 3.96 / 3.92 s); within the `paper-smooth` excursion bound (1 m,
//! 10°) ≈ 15.2 s (15.68 / 15.42 / 15.24 s). On the heavy servicer of `docs/src/qsm.md`, from
//! qsm's first trigger to any fiber configuration whose future keeps `κ ≥ 0.07`, joints
//! wrapped: ≈ 21.5 s (21.44 / 21.48 / 21.48 s).
//!
//! Work: `(2·⌈T ω/h⌉ + 1)³` lattice cells of 24 + 24 + 24 bytes (two range buffers and the
//! field; 16 more with a position bound), periodic `(2π/h)³` cells of `24·lift_ranges` bytes a
//! buffer (checked against [`MAX_LATTICE_CELLS`], [`MAX_LATTICE_RANGES`] and, cells times
//! steps, [`MAX_LATTICE_WORK`]) times 27 moves per step; parallel over lattice planes (rayon),
//! the same numbers for any number of threads.

use super::excursion::ExcursionBound;
use crate::angle::wrap_pi;
use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use crate::par::*;
use std::f64::consts::{PI, TAU};

/// Most lattice cells of one [`min_reconfiguration_time`] (≈ 560 MB, ≈ 720 MB with a position
/// excursion bound).
pub const MAX_LATTICE_CELLS: usize = 10_000_000;
/// Most cell updates (lattice cells times time steps) of one [`min_reconfiguration_time`]
/// (each takes the best of 27 moves: ≈ 10 minutes of one core at the limit).
pub const MAX_LATTICE_WORK: f64 = 6e9;
/// Accepted [`MinTimeOptions::lift_ranges`].
pub const LIFT_RANGES_RANGE: (usize, usize) = (1, 48);
/// Most ranges of a periodic lattice (cells times [`MinTimeOptions::lift_ranges`]; ≈ 2.9 GB).
pub const MAX_LATTICE_RANGES: usize = 60_000_000;
/// Accepted lattice spacings, rad (0.1° to 30°).
pub const LATTICE_STEP_RANGE: (f64, f64) =
    (0.1 * std::f64::consts::PI / 180.0, std::f64::consts::PI / 6.0);

/// Settings of [`min_reconfiguration_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinTimeOptions {
    /// Lattice spacing `h` of the joint angles, rad.
    pub grid_step: f64,
    /// Longest time searched, s: a target not reached by then gives `None`.
    pub max_time: f64,
    /// How far the end-effector may leave its pose at the start (position m, attitude rad),
    /// checked at every lattice node (module docs). Default: unbounded.
    pub excursion: ExcursionBound,
    /// Joints are revolute without ranges: angles that differ by 2π are the same
    /// configuration. The lattice is then periodic (`(2π/h)³` cells at most, for any
    /// `max_time`; `h` must divide 360°) and a target's joints match mod 2π; its base
    /// attitude is still matched literally. Default: false (joints taken literally).
    pub wrap_joints: bool,
    /// With `wrap_joints`: the disjoint ranges of base attitudes a cell keeps, each reached by
    /// walks of other turns of the joints (module docs). Default 8; more than this at one cell
    /// is an error.
    pub lift_ranges: usize,
}

impl Default for MinTimeOptions {
    /// A 4° lattice, 5 s, no excursion bound, joints taken literally (8 lift ranges when
    /// wrapped).
    fn default() -> MinTimeOptions {
        MinTimeOptions {
            grid_step: 4f64.to_radians(),
            max_time: 5.0,
            excursion: ExcursionBound::default(),
            wrap_joints: false,
            lift_ranges: 8,
        }
    }
}

/// The result of [`min_reconfiguration_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinTime {
    /// The first lattice time at which a target is reachable, s.
    pub time: f64,
    /// Index of the first target reached (the lowest index among those reached together).
    pub target: usize,
    /// The time step of the lattice, `h/ω`, s: the resolution of `time`.
    pub dt: f64,
}

/// The least time in which joint motions with `|θ̇_i| ≤ max_joint_rate` take the robot from
/// `start` to any of `targets`, by the lattice programme of the module docs; `None` when no
/// target is reached within `options.max_time` (or, earlier, when the reachable sets stop
/// changing: then no target is reachable at any time). Targets are matched literally (joints
/// mod 2π with [`MinTimeOptions::wrap_joints`]; the base attitude always literally). Each
/// target should be a state of the same end-effector pose as `start` for the motion to be a
/// quasi-self-motion, but any state is accepted; with an excursion bound, a target outside it
/// is never reached.
///
/// Errors: [`Error::NeedsThreeLinks`]; an invalid `start` or target (joint count, non-finite
/// values; the message names `targets[i]`); a rate that is not finite and > 0; a `grid_step`
/// outside [`LATTICE_STEP_RANGE`] (or, with `wrap_joints`, not dividing 360°), a `max_time`
/// that is not finite and > 0, a lattice of more than [`MAX_LATTICE_CELLS`] cells or more than
/// [`MAX_LATTICE_WORK`] cell updates, an excursion bound that is not finite and > 0 (with
/// `wrap_joints` an attitude bound of 180° or more: the lattice no longer tells a turn of the
/// end-effector from none); errors name the field. And, should it arise, an excursion bound
/// that splits the base attitudes reached at one joint cell into two ranges (the lattice keeps
/// one range per cell): an error naming `excursion` rather than a wrong time.
pub fn min_reconfiguration_time(
    robot: &Robot,
    start: &State,
    targets: &[State],
    max_joint_rate: f64,
    options: &MinTimeOptions,
) -> Result<Option<MinTime>, Error> {
    robot.require_three_links()?;
    robot.check_state(start)?;
    for (i, t) in targets.iter().enumerate() {
        robot
            .check_state(t)
            .map_err(|e| Error::InvalidArgument { what: format!("targets[{i}]: {e}") })?;
    }
    let bad =
        |field: &str, message: String| Error::InvalidParameter { field: field.into(), message };
    if !(max_joint_rate.is_finite() && max_joint_rate > 0.0) {
        return Err(bad(
            "max_joint_rate",
            format!("must be finite and > 0 rad/s, got {max_joint_rate}"),
        ));
    }
    let h = options.grid_step;
    let (h_lo, h_hi) = LATTICE_STEP_RANGE;
    if !(h_lo..=h_hi).contains(&h) {
        return Err(bad(
            "grid_step",
            format!(
                "must be in [{}, {}]°, got {}°",
                h_lo.to_degrees(),
                h_hi.to_degrees(),
                h.to_degrees()
            ),
        ));
    }
    let period = TAU / h;
    let period_cells = period.round();
    if options.wrap_joints && (period - period_cells).abs() > 1e-9 * period {
        return Err(bad(
            "grid_step",
            format!(
                "must divide 360° when wrap_joints is set (the lattice closes on itself), got {}°",
                h.to_degrees()
            ),
        ));
    }
    if !(options.max_time.is_finite() && options.max_time > 0.0) {
        return Err(bad("max_time", format!("must be finite and > 0 s, got {}", options.max_time)));
    }
    let ExcursionBound { position, attitude } = options.excursion;
    if let Some(b) = position
        && !(b.is_finite() && b > 0.0)
    {
        return Err(bad("excursion.position", format!("must be finite and > 0 m, got {b}")));
    }
    if let Some(b) = attitude {
        if !(b.is_finite() && b > 0.0) {
            return Err(bad("excursion.attitude", format!("must be finite and > 0 rad, got {b}")));
        }
        if options.wrap_joints && b >= PI {
            return Err(bad(
                "excursion.attitude",
                format!("must be below 180° with wrap_joints, got {}°", b.to_degrees()),
            ));
        }
    }
    let dt = h / max_joint_rate;
    let steps_f = (options.max_time / dt).ceil();
    let span = 2.0 * steps_f + 1.0;
    let periodic = options.wrap_joints && span >= period_cells;
    let side = if periodic { period_cells } else { span };
    let cells_f = side.powi(3);
    let sizes = || format!("max_time ({} s) and grid_step ({}°)", options.max_time, h.to_degrees());
    if cells_f > MAX_LATTICE_CELLS as f64 {
        return Err(bad(
            "max_time",
            format!(
                "and grid_step size a lattice of {cells_f:.3e} cells, more than the \
                 {MAX_LATTICE_CELLS:.0e} allowed: shorten or coarsen {}",
                sizes()
            ),
        ));
    }
    let (r0, r1) = LIFT_RANGES_RANGE;
    if !(r0..=r1).contains(&options.lift_ranges) {
        return Err(bad(
            "lift_ranges",
            format!("must be in [{r0}, {r1}], got {}", options.lift_ranges),
        ));
    }
    let slots = if periodic { options.lift_ranges } else { 1 };
    if periodic && cells_f * slots as f64 > MAX_LATTICE_RANGES as f64 {
        return Err(bad(
            "grid_step",
            format!(
                "and lift_ranges size a periodic lattice of {:.3e} ranges, more than the \
                 {MAX_LATTICE_RANGES:.0e} allowed: coarsen grid_step ({}°) or lower lift_ranges ({})",
                cells_f * slots as f64,
                h.to_degrees(),
                options.lift_ranges
            ),
        ));
    }
    if cells_f * steps_f > MAX_LATTICE_WORK {
        return Err(bad(
            "max_time",
            format!(
                "and grid_step ask {:.3e} cell updates, more than the {MAX_LATTICE_WORK:.0e} \
                 allowed: shorten or coarsen {}",
                cells_f * steps_f,
                sizes()
            ),
        ));
    }
    let steps = steps_f as usize;
    let lattice = Lattice::new(robot, start, h, side as usize, slots, &options.excursion);
    let goals: Vec<Goal> = targets.iter().map(|t| lattice.goal(start, t, options)).collect();

    let slots = lattice.slots;
    let mut cur = vec![EMPTY; lattice.cells() * slots];
    let mut next = cur.clone();
    cur[lattice.origin() * slots] =
        Entry { lo: start.base_attitude, hi: start.base_attitude, lift: [0; 3] };
    next.copy_from_slice(&cur);
    for step in 1..=steps {
        let change = lattice.advance(&cur, &mut next, step);
        std::mem::swap(&mut cur, &mut next);
        let at = step as f64 * dt;
        if change.split {
            return Err(bad(
                "excursion",
                format!(
                    "splits the base attitudes reached at one joint cell into two ranges (at \
                     t = {at} s); the lattice keeps one range per cell and turn: not supported"
                ),
            ));
        }
        if change.overflow {
            return Err(bad(
                "wrap_joints",
                format!(
                    "gives more than lift_ranges = {slots} disjoint ranges of base attitudes at \
                     one joint cell (at t = {at} s): raise lift_ranges or shorten max_time"
                ),
            ));
        }
        let reached = goals.iter().position(|g| g.reached(&lattice, &cur));
        if let Some(target) = reached {
            return Ok(Some(MinTime { time: at, target, dt }));
        }
        if !change.changed {
            // A fixed point: every later step gives the same reachable sets.
            return Ok(None);
        }
    }
    Ok(None)
}

/// The base attitudes reached at a cell by walks of one lift (or of several whose ranges
/// overlap), rad: `[lo, hi]`, and the lift: the turns `k` of the joints, `θ = θ_cell + 2πk`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    lo: f64,
    hi: f64,
    lift: [i16; 3],
}

/// An unused entry (an unreached cell: the empty interval).
const EMPTY: Entry = Entry { lo: f64::INFINITY, hi: f64::NEG_INFINITY, lift: [0; 3] };

/// Most lifts gathered at one cell in one step.
const GATHERED: usize = 64;

/// The ranges gathered at one cell in one step, one per lift.
struct Ranges {
    ranges: [Entry; GATHERED],
    len: usize,
    overflow: bool,
}

impl Default for Ranges {
    fn default() -> Ranges {
        Ranges { ranges: [EMPTY; GATHERED], len: 0, overflow: false }
    }
}

impl Ranges {
    fn clear(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Widens the range of `lift` to hold `[lo, hi]`.
    fn add(&mut self, lift: [i16; 3], lo: f64, hi: f64) {
        for r in &mut self.ranges[..self.len] {
            if r.lift == lift {
                r.lo = r.lo.min(lo);
                r.hi = r.hi.max(hi);
                return;
            }
        }
        if self.len == GATHERED {
            self.overflow = true;
            return;
        }
        self.ranges[self.len] = Entry { lo, hi, lift };
        self.len += 1;
    }

    /// Writes the ranges to `out` by increasing `lo`, overlapping ones merged (their union is
    /// one range: the lowest lift names it), unused slots [`EMPTY`]; true when more disjoint
    /// ranges remain than `out` holds.
    fn merge_into(&mut self, out: &mut [Entry]) -> bool {
        let v = &mut self.ranges[..self.len];
        v.sort_unstable_by(|a, b| a.lo.total_cmp(&b.lo).then(a.lift.cmp(&b.lift)));
        let (mut m, mut overflow) = (0, false);
        for r in v.iter() {
            if r.hi == f64::NEG_INFINITY {
                continue;
            }
            if m > 0 && r.lo <= out[m - 1].hi {
                let last = &mut out[m - 1];
                last.hi = last.hi.max(r.hi);
                last.lift = last.lift.min(r.lift);
            } else if m < out.len() {
                out[m] = *r;
                m += 1;
            } else {
                overflow = true;
            }
        }
        for e in &mut out[m..] {
            *e = EMPTY;
        }
        overflow
    }
}

/// The joint lattice around the start: `θ = θˢ + h·(i, j, k)`. Literal: `|i|, |j|, |k| ≤ w`
/// (`side = 2w + 1` cells a joint). Periodic: `side = 2π/h` cells a joint, index `i mod side`.
struct Lattice {
    h: f64,
    side: usize,
    periodic: bool,
    /// The signed offset of each index from the start, in steps (periodic: the
    /// representative in `[−side/2, side/2)`).
    offset: Vec<i64>,
    /// The index one step below each index (`[i − 1, i, i + 1]` for moves `+1, 0, −1`), `None`
    /// off a literal lattice.
    back: Vec<[Option<usize>; 3]>,
    /// The change of lift of each move into each index (`back`'s order): ±1 where it crosses
    /// the seam of a periodic lattice (the jump of `offset`), else 0.
    seam: Vec<[i16; 3]>,
    /// Ranges kept per cell: 1 literal, [`MinTimeOptions::lift_ranges`] periodic.
    slots: usize,
    /// `F = −I_θ/I_ω` at every node, rad per rad.
    field: Vec<[f64; 3]>,
    /// The excursion bound as base-attitude sets, when one is declared.
    bound: Option<BaseBound>,
}

/// The base attitudes that keep the end-effector within the excursion bound at each node.
///
/// With zero momentum and the CoM at rest at the origin, every body turns with the base about
/// the origin: `r_e(φ0, θ) = R(φ0) p(θ)` with `p(θ) = r_e(0, θ)`, and `φ_e = φ0 + Σθ`. So
/// `|r_e − r_e0| ≤ b_m` ⇔ `cos(φ0 − (∠r_e0 − ∠p)) ≥ (|p|² + |r_e0|² − b_m²) / (2|p||r_e0|)`:
/// the arcs `φ0 ∈ ∠r_e0 − ∠p ± a + 2πk`, `a = acos(…)`; and `|φ_e − φ_e0| ≤ b_rad` ⇔
/// `φ0 ∈ φ_e0 − Σθ ± b_rad` (periodic lattice: `+ 2πk`, the same along any continuous motion
/// when `b_rad < π`).
struct BaseBound {
    /// Per node: centre and half-width of the position arcs, rad (`∞`: every attitude; `< 0`:
    /// none). Empty without a position bound.
    arcs: Vec<[f64; 2]>,
    /// `φ_e0 − Σθˢ`, and the attitude half-width `b_rad`, when declared.
    attitude: Option<(f64, f64)>,
}

/// What one step changed.
#[derive(Default)]
struct Change {
    /// Some cell's ranges changed.
    changed: bool,
    /// The bound split some cell's reached interval into two ranges.
    split: bool,
    /// Some cell has more disjoint ranges than it keeps.
    overflow: bool,
}

/// The result of clipping an interval to the bound's set.
enum Clip {
    Empty,
    One([f64; 2]),
    Split,
}

/// Calls `f` with every nonempty intersection of `[lo, hi]` with `[c − a + kP, c + a + kP]`
/// (every integer `k` when `period` is given, else `k = 0`); `a = ∞` is the whole line.
fn pieces(lo: f64, hi: f64, c: f64, a: f64, period: Option<f64>, mut f: impl FnMut(f64, f64)) {
    if a == f64::INFINITY || period.is_some_and(|p| 2.0 * a >= p) {
        f(lo, hi);
        return;
    }
    let (k0, k1) = match period {
        Some(p) => (((lo - c - a) / p).ceil() as i64, ((hi - c + a) / p).floor() as i64),
        None => (0, 0),
    };
    for k in k0..=k1 {
        let shift = period.map_or(0.0, |p| k as f64 * p);
        let (a0, b0) = (lo.max(c + shift - a), hi.min(c + shift + a));
        if a0 <= b0 {
            f(a0, b0);
        }
    }
}

impl Lattice {
    fn new(
        robot: &Robot,
        start: &State,
        h: f64,
        side: usize,
        slots: usize,
        excursion: &ExcursionBound,
    ) -> Lattice {
        // One range per cell: a literal lattice; more: periodic, one range per lift.
        let periodic = slots > 1;
        let half = side as i64 / 2;
        let offset: Vec<i64> = (0..side as i64)
            .map(|i| {
                if !periodic {
                    i - half
                } else if i < side as i64 - half {
                    i
                } else {
                    i - side as i64
                }
            })
            .collect();
        let back: Vec<[Option<usize>; 3]> = (0..side)
            .map(|i| {
                std::array::from_fn(|m| {
                    let p = i as i64 + m as i64 - 1;
                    if periodic {
                        Some(p.rem_euclid(side as i64) as usize)
                    } else {
                        (0..side as i64).contains(&p).then_some(p as usize)
                    }
                })
            })
            .collect();
        let seam = (0..side)
            .map(|i| {
                std::array::from_fn(|m| match back[i][m] {
                    // The literal index of `i` reached from `p` by the move `1 − m`.
                    Some(p) => ((offset[p] + 1 - m as i64 - offset[i]) / side as i64) as i16,
                    None => 0,
                })
            })
            .collect();
        let joints_at = |c: usize| -> Vec<f64> {
            let ijk = [c / (side * side), (c / side) % side, c % side];
            (0..3).map(|d| start.joints[d] + h * offset[ijk[d]] as f64).collect()
        };
        let cells = side * side * side;
        let mut field = vec![[0.0; 3]; cells];
        field.par_chunks_mut(side * side).enumerate().for_each(|(a, plane)| {
            for (b, cell) in plane.iter_mut().enumerate() {
                let row = robot
                    .momentum_row(&State::new(start.base_attitude, joints_at(a * side * side + b)));
                *cell = std::array::from_fn(|d| -row.joints[d] / row.base);
            }
        });
        let bound = excursion.is_bounded().then(|| {
            let origin = robot.vm_pose(start);
            let arcs = match excursion.position {
                None => Vec::new(),
                Some(b) => {
                    let r0 = origin.x.hypot(origin.y);
                    let angle0 = origin.y.atan2(origin.x);
                    let mut arcs = vec![[0.0; 2]; cells];
                    arcs.par_chunks_mut(side * side).enumerate().for_each(|(a, plane)| {
                        for (c, cell) in plane.iter_mut().enumerate() {
                            let p = robot.vm_pose(&State::new(0.0, joints_at(a * side * side + c)));
                            let rp = p.x.hypot(p.y);
                            let product = 2.0 * rp * r0;
                            let cos_min = (rp * rp + r0 * r0 - b * b) / product;
                            let half = if product == 0.0 {
                                // The distance does not depend on φ0.
                                if rp.max(r0) <= b { f64::INFINITY } else { -1.0 }
                            } else if cos_min <= -1.0 {
                                f64::INFINITY
                            } else if cos_min > 1.0 {
                                -1.0
                            } else {
                                cos_min.acos()
                            };
                            *cell = [angle0 - p.y.atan2(p.x), half];
                        }
                    });
                    arcs
                }
            };
            let sum0: f64 = start.joints.iter().sum();
            BaseBound { arcs, attitude: excursion.attitude.map(|b| (origin.attitude - sum0, b)) }
        });
        Lattice { h, side, periodic, offset, back, seam, slots, field, bound }
    }

    fn cells(&self) -> usize {
        self.side * self.side * self.side
    }

    fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        (i * self.side + j) * self.side + k
    }

    /// The start's cell.
    fn origin(&self) -> usize {
        let o = self.offset.iter().position(|&x| x == 0).expect("the start is on the lattice");
        self.index([o; 3])
    }

    /// Whether index `i` is within `radius` steps of the start (the cells a walk of `radius`
    /// steps can reach).
    fn within(&self, i: usize, radius: usize) -> bool {
        self.offset[i].unsigned_abs() as usize <= radius
    }

    /// `[lo, hi]` at cell `c = (i, j, k)` clipped to the bound's base attitudes.
    fn clip(&self, bound: &BaseBound, c: usize, ijk: [usize; 3], lo: f64, hi: f64) -> Clip {
        let period = self.periodic.then_some(TAU);
        let (mut count, mut out) = (0, [0.0; 2]);
        let mut keep = |a: f64, b: f64| {
            count += 1;
            out = [a, b];
        };
        let mut by_attitude = |a: f64, b: f64| match bound.attitude {
            None => keep(a, b),
            Some((centre0, half)) => {
                let turn: i64 = ijk.iter().map(|&x| self.offset[x]).sum();
                pieces(a, b, centre0 - self.h * turn as f64, half, period, &mut keep)
            }
        };
        match bound.arcs.get(c) {
            None => by_attitude(lo, hi),
            Some(&[centre, half]) => pieces(lo, hi, centre, half, Some(TAU), &mut by_attitude),
        }
        match count {
            0 => Clip::Empty,
            1 => Clip::One(out),
            _ => Clip::Split,
        }
    }

    /// One time step: every cell within `radius` of the start takes the best of staying and
    /// of the 26 moves into it (the module's recursion), for each lift apart, clipped to the
    /// excursion bound; ranges that overlap are merged. Cells further out stay unreached.
    fn advance(&self, cur: &[Entry], next: &mut [Entry], radius: usize) -> Change {
        let (n, half_h, slots) = (self.side, 0.5 * self.h, self.slots);
        let active: Vec<usize> = (0..n).filter(|&i| self.within(i, radius)).collect();
        let changes: Vec<Change> = next
            .par_chunks_mut(n * n * slots)
            .enumerate()
            .map(|(i, plane)| {
                let mut change = Change::default();
                if !self.within(i, radius) {
                    return change;
                }
                let mut acc = Ranges::default();
                for &j in &active {
                    for &k in &active {
                        let c = self.index([i, j, k]);
                        if let Some(b) = &self.bound
                            && b.arcs.get(c).is_some_and(|a| a[1] < 0.0)
                        {
                            continue;
                        }
                        let fc = self.field[c];
                        acc.clear();
                        for e in &cur[c * slots..(c + 1) * slots] {
                            if e.hi != f64::NEG_INFINITY {
                                acc.add(e.lift, e.lo, e.hi);
                            }
                        }
                        for (di, pi) in self.back[i].iter().enumerate() {
                            let Some(pi) = *pi else { continue };
                            for (dj, pj) in self.back[j].iter().enumerate() {
                                let Some(pj) = *pj else { continue };
                                for (dk, pk) in self.back[k].iter().enumerate() {
                                    let Some(pk) = *pk else { continue };
                                    if (di, dj, dk) == (1, 1, 1) {
                                        continue;
                                    }
                                    let p = self.index([pi, pj, pk]);
                                    let from = &cur[p * slots..(p + 1) * slots];
                                    if from[0].hi == f64::NEG_INFINITY {
                                        continue;
                                    }
                                    let fp = self.field[p];
                                    let dphi = half_h
                                        * ((fp[0] + fc[0]) * (1 - di as i64) as f64
                                            + (fp[1] + fc[1]) * (1 - dj as i64) as f64
                                            + (fp[2] + fc[2]) * (1 - dk as i64) as f64);
                                    let seam =
                                        [self.seam[i][di], self.seam[j][dj], self.seam[k][dk]];
                                    for e in from {
                                        if e.hi == f64::NEG_INFINITY {
                                            break;
                                        }
                                        let lift = std::array::from_fn(|d| e.lift[d] + seam[d]);
                                        acc.add(lift, e.lo + dphi, e.hi + dphi);
                                    }
                                }
                            }
                        }
                        change.overflow |= acc.overflow;
                        if let Some(b) = &self.bound {
                            for r in &mut acc.ranges[..acc.len] {
                                match self.clip(b, c, [i, j, k], r.lo, r.hi) {
                                    Clip::Empty => *r = EMPTY,
                                    Clip::One([lo, hi]) => (r.lo, r.hi) = (lo, hi),
                                    Clip::Split => change.split = true,
                                }
                            }
                        }
                        let out = &mut plane[(j * n + k) * slots..(j * n + k + 1) * slots];
                        change.overflow |= acc.merge_into(out);
                        change.changed |= out != &cur[c * slots..(c + 1) * slots];
                    }
                }
                change
            })
            .collect();
        changes.iter().fold(Change::default(), |a, c| Change {
            changed: a.changed || c.changed,
            split: a.split || c.split,
            overflow: a.overflow || c.overflow,
        })
    }

    /// A target on the lattice (its joints mod 2π nearest the start's with `wrap_joints`).
    fn goal(&self, start: &State, target: &State, options: &MinTimeOptions) -> Goal {
        let g: [f64; 3] = std::array::from_fn(|d| {
            let delta = target.joints[d] - start.joints[d];
            (if options.wrap_joints { wrap_pi(delta) } else { delta }) / self.h
        });
        let corner = g.map(|x| x.floor());
        let frac = std::array::from_fn(|d| g[d] - corner[d]);
        let (n, half) = (self.side as i64, self.side as i64 / 2);
        // A target outside the literal lattice is out of reach within `max_time`: some joint
        // must travel further than `ω·max_time`.
        let inside =
            self.periodic || corner.iter().all(|&c| c >= -(half as f64) && c + 1.0 <= half as f64);
        let to_index = |c: i64| (if self.periodic { c.rem_euclid(n) } else { c + half }) as usize;
        Goal {
            corner: inside.then(|| {
                corner.map(|c| {
                    let c = c as i64;
                    [to_index(c), to_index(c + 1)]
                })
            }),
            frac,
            base_attitude: target.base_attitude,
        }
    }
}

/// A target on the lattice: the indices of the cell corners around its joints (below,
/// above) and the fractions beyond the lower ones.
struct Goal {
    corner: Option<[[usize; 2]; 3]>,
    frac: [f64; 3],
    base_attitude: f64,
}

impl Goal {
    /// Whether the target's base attitude lies in the trilinear interpolation of the reachable
    /// ranges at its joints (every surrounding node of nonzero weight reached). With several
    /// ranges at a node (other lifts), each range at the node of largest weight is
    /// interpolated with the nearest range at each of the others.
    fn reached(&self, lattice: &Lattice, reach: &[Entry]) -> bool {
        let Some(corner) = self.corner else { return false };
        let slots = lattice.slots;
        let nodes: [(f64, &[Entry]); 8] = std::array::from_fn(|bits| {
            let o = [(bits >> 2) & 1, (bits >> 1) & 1, bits & 1];
            let weight: f64 =
                (0..3).map(|d| if o[d] == 1 { self.frac[d] } else { 1.0 - self.frac[d] }).product();
            let c = lattice.index(std::array::from_fn(|d| corner[d][o[d]]));
            let here = &reach[c * slots..(c + 1) * slots];
            let used = here.iter().take_while(|e| e.hi != f64::NEG_INFINITY).count();
            (weight, &here[..used])
        });
        let reference = (0..8).max_by(|&a, &b| nodes[a].0.total_cmp(&nodes[b].0).then(b.cmp(&a)));
        let reference = reference.expect("eight nodes");
        'range: for e0 in nodes[reference].1 {
            let gap = |e: &&Entry| (e.lo - e0.hi).max(e0.lo - e.hi).max(0.0);
            let (mut lo, mut hi) = (0.0, 0.0);
            for &(weight, here) in &nodes {
                if weight == 0.0 {
                    continue;
                }
                let Some(e) = here.iter().min_by(|a, b| gap(a).total_cmp(&gap(b))) else {
                    continue 'range;
                };
                lo += weight * e.lo;
                hi += weight * e.hi;
            }
            if (lo..=hi).contains(&self.base_attitude) {
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reconfigure::{ReconfigOptions, plan_reconfiguration};

    fn paper_start() -> State {
        // The paper's initial state S (Sec. 6).
        let d = f64::to_radians;
        State::new(d(18.0), vec![d(-35.0), d(27.0), d(-5.0)])
    }

    /// The base attitude at the end of the straight joint line from `s` by `delta`, by
    /// composite Simpson over `Robot::base_rate` (an independent route to the line integral).
    fn straight_line_attitude(robot: &Robot, s: &State, delta: [f64; 3]) -> f64 {
        let m = 2000;
        let rate = |u: f64| {
            let q = (0..3).map(|d| s.joints[d] + u * delta[d]).collect();
            robot.base_rate(&State::new(0.0, q), &delta)
        };
        let hs = 1.0 / m as f64;
        let mut sum = rate(0.0) + rate(1.0);
        for k in 1..m {
            sum += rate(k as f64 * hs) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s.base_attitude + sum * hs / 3.0
    }

    #[test]
    fn a_straight_diagonal_move_takes_its_travel_time() {
        // Every joint moves 24° at once: no path is faster than 24° / ω, and the lattice
        // walks the diagonal exactly, arriving with the straight line's base attitude. On the
        // paper robot at 50 °/s and on a light base with a heavy arm at 20 °/s.
        use crate::model::{Base, Link};
        let light_base = Robot::new(
            None,
            Base { mass: 60.0, inertia: 25.0, joint_offset: 0.4 },
            vec![
                Link { mass: 40.0, inertia: 8.0, length: 1.6, com: 0.5 },
                Link { mass: 30.0, inertia: 5.0, length: 1.3, com: 0.4 },
                Link { mass: 15.0, inertia: 1.5, length: 0.8, com: 0.6 },
            ],
        )
        .unwrap();
        let light_start = State::new(0.3, vec![0.4, 1.1, -0.7]);
        for (robot, s, rate_deg) in
            [(Robot::paper(), paper_start(), 50.0), (light_base, light_start, 20.0f64)]
        {
            let omega = rate_deg.to_radians();
            let d = 24f64.to_radians();
            let delta = [d, -d, d];
            let target = State::new(
                straight_line_attitude(&robot, &s, delta),
                (0..3).map(|i| s.joints[i] + delta[i]).collect(),
            );
            let opts = MinTimeOptions {
                grid_step: 2f64.to_radians(),
                max_time: d / omega + 0.5,
                ..Default::default()
            };
            let t = min_reconfiguration_time(&robot, &s, &[target], omega, &opts).unwrap().unwrap();
            let travel = d / omega;
            assert!(
                t.time >= travel - 1e-12 && t.time <= travel + t.dt + 1e-12,
                "{t:?} vs {travel}"
            );
        }
    }

    #[test]
    fn a_base_attitude_off_the_straight_line_costs_time_and_more_costs_more() {
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let delta = [20f64.to_radians(), -20f64.to_radians(), 0.0];
        let joints: Vec<f64> = (0..3).map(|i| s.joints[i] + delta[i]).collect();
        let line = straight_line_attitude(&robot, &s, delta);
        let opts =
            MinTimeOptions { grid_step: 3f64.to_radians(), max_time: 4.0, ..Default::default() };
        let time = |offset_deg: f64| {
            let t = State::new(line + offset_deg.to_radians(), joints.clone());
            min_reconfiguration_time(&robot, &s, &[t], omega, &opts).unwrap().unwrap().time
        };
        let (t0, t1, t2) = (time(0.0), time(0.5), time(1.0));
        assert!(t0 < 0.45, "{t0}");
        assert!(t1 > t0 + 0.2 && t2 > t1 + 0.1, "{t0} {t1} {t2}");
    }

    #[test]
    fn no_basis_algorithm_reconfiguration_beats_the_lattice_minimum() {
        // The first reconfiguration of the paper path (K1 to its max-κ target, the design
        // facts' numbers): the Basis-Algorithm loop, timed by the rate-optimal law, can be no
        // faster than the minimum over all paths (less the lattice's resolution), and no
        // path beats θ1's travel of 70.9° at 50 °/s.
        let robot = Robot::paper();
        let s = State::new(
            -9.862f64.to_radians(),
            [-9.720f64, 34.586, -10.167].iter().map(|a| a.to_radians()).collect(),
        );
        let pose = robot.pose(&s);
        let target = crate::ik::position_ik(
            &robot,
            &pose,
            64.400f64.to_radians(),
            crate::ik::Branch::Positive,
        )
        .unwrap();
        let mut target = target;
        for d in 0..3 {
            target.joints[d] = crate::angle::unwrap_near(target.joints[d], s.joints[d]);
        }
        let omega = 50f64.to_radians();
        let plan = plan_reconfiguration(&robot, &s, &target, &ReconfigOptions::default()).unwrap();
        let opts = MinTimeOptions {
            grid_step: 3f64.to_radians(),
            max_time: plan.duration() + 0.5,
            ..Default::default()
        };
        let targets = std::slice::from_ref(&target);
        let t = min_reconfiguration_time(&robot, &s, targets, omega, &opts).unwrap().unwrap();
        let floor = (target_travel(&s, &target) / omega).max(0.0);
        assert!(t.time >= floor - t.dt, "{t:?} below the travel floor {floor}");
        assert!(
            t.time <= plan.duration() + t.dt,
            "{t:?} vs the Basis Algorithm's {}",
            plan.duration()
        );
    }

    fn target_travel(s: &State, t: &State) -> f64 {
        (0..3).map(|d| (t.joints[d] - s.joints[d]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn work_sizing_inputs_are_checked_up_front() {
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let run = |grid_deg: f64, max_time: f64, rate: f64| {
            let o =
                MinTimeOptions { grid_step: grid_deg.to_radians(), max_time, ..Default::default() };
            min_reconfiguration_time(&robot, &s, std::slice::from_ref(&s), rate, &o)
        };
        let msg = |r: Result<Option<MinTime>, Error>| r.unwrap_err().to_string();
        assert!(msg(run(0.01, 1.0, omega)).contains("grid_step"));
        assert!(msg(run(0.5, 60.0, omega)).contains("max_time"));
        assert!(msg(run(4.0, f64::NAN, omega)).contains("max_time"));
        assert!(msg(run(4.0, 1.0, 0.0)).contains("max_joint_rate"));
        let bad = State::new(0.0, vec![0.0, f64::NAN, 0.0]);
        let o = MinTimeOptions::default();
        let e = min_reconfiguration_time(&robot, &s, &[s.clone(), bad], omega, &o).unwrap_err();
        assert!(e.to_string().contains("targets[1]"), "{e}");
        // The start itself is reached at the first step (staying still is a move).
        let t = run(4.0, 1.0, omega).unwrap().unwrap();
        assert_eq!(t.target, 0);
        assert!((t.time - t.dt).abs() < 1e-15);
    }

    /// Whether `(φ0, θ)` keeps the end-effector within `bound` of `origin`, by direct
    /// kinematics (`Robot::pose`, the chain walked from the base); with `wrap` the attitude
    /// change is taken mod 2π.
    fn within_by_pose(
        robot: &Robot,
        origin: &crate::kinematics::Pose,
        phi0: f64,
        joints: &[f64],
        bound: &ExcursionBound,
        wrap: bool,
    ) -> bool {
        let pose = robot.pose(&State::new(phi0, joints.to_vec()));
        let mut e = crate::reconfigure::Excursion::between(origin, &pose);
        if wrap {
            e.attitude = wrap_pi(pose.attitude - origin.attitude).abs();
        }
        e.within(bound)
    }

    #[test]
    fn the_base_attitudes_within_the_bound_match_direct_kinematics() {
        // The closed-form arcs and windows of every node of a coarse lattice against the
        // bound checked by `Robot::pose` on a dense sweep of base attitudes (points within
        // 1e-9 of the bound's edge skipped), literal and periodic.
        let robot = Robot::paper();
        let s = paper_start();
        let origin = robot.pose(&s);
        let h = 20f64.to_radians();
        for (bound, periodic, side) in [
            (ExcursionBound { position: Some(0.8), attitude: Some(0.3) }, false, 7),
            (ExcursionBound { position: Some(2.5), attitude: None }, false, 7),
            (ExcursionBound { position: None, attitude: Some(0.5) }, true, 18),
            (ExcursionBound { position: Some(1.5), attitude: Some(0.2) }, true, 18),
        ] {
            let lattice = Lattice::new(&robot, &s, h, side, if periodic { 2 } else { 1 }, &bound);
            let b = lattice.bound.as_ref().unwrap();
            let (mut inside, mut outside) = (0, 0);
            for c in (0..lattice.cells()).step_by(5) {
                let ijk = [c / (side * side), (c / side) % side, c % side];
                let joints: Vec<f64> =
                    (0..3).map(|d| s.joints[d] + h * lattice.offset[ijk[d]] as f64).collect();
                for m in 0..720 {
                    let phi = s.base_attitude - 2.0 * PI + m as f64 * (4.0 * PI / 720.0);
                    let near_edge = [-1e-9, 1e-9].iter().any(|e| {
                        within_by_pose(&robot, &origin, phi + e, &joints, &bound, periodic)
                            != within_by_pose(&robot, &origin, phi, &joints, &bound, periodic)
                    });
                    if near_edge {
                        continue;
                    }
                    let by_pose = within_by_pose(&robot, &origin, phi, &joints, &bound, periodic);
                    let blocked = b.arcs.get(c).is_some_and(|a| a[1] < 0.0);
                    let by_lattice =
                        !blocked && matches!(lattice.clip(b, c, ijk, phi, phi), Clip::One(_));
                    assert_eq!(by_lattice, by_pose, "{bound:?} cell {ijk:?} φ0 {phi}");
                    if by_pose {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                }
            }
            assert!(inside > 100 && outside > 100, "{bound:?}: {inside} in, {outside} out");
        }
    }

    /// The base attitudes of every walk of exactly `steps` lattice moves (staying still
    /// counts) from `s` whose nodes all keep the end-effector within `bound` (checked by
    /// direct kinematics), by the end cell's offsets: a brute force of what the programme
    /// propagates.
    fn walks(
        robot: &Robot,
        s: &State,
        h: f64,
        steps: usize,
        bound: &ExcursionBound,
    ) -> std::collections::BTreeMap<[i64; 3], Vec<f64>> {
        let origin = robot.pose(s);
        let joints =
            |o: [i64; 3]| -> Vec<f64> { (0..3).map(|d| s.joints[d] + h * o[d] as f64).collect() };
        let field = |o: [i64; 3]| {
            let row = robot.momentum_row(&State::new(s.base_attitude, joints(o)));
            [0, 1, 2].map(|d| -row.joints[d] / row.base)
        };
        let mut out = std::collections::BTreeMap::new();
        let mut stack = vec![([0i64; 3], s.base_attitude, 0usize)];
        while let Some((o, phi, t)) = stack.pop() {
            if t == steps {
                out.entry(o).or_insert_with(Vec::new).push(phi);
                continue;
            }
            let fo = field(o);
            for m in 0..27i64 {
                let delta = [m / 9 - 1, (m / 3) % 3 - 1, m % 3 - 1];
                let q = [0, 1, 2].map(|d| o[d] + delta[d]);
                let fq = field(q);
                let dphi = 0.5
                    * h
                    * ((fo[0] + fq[0]) * delta[0] as f64
                        + (fo[1] + fq[1]) * delta[1] as f64
                        + (fo[2] + fq[2]) * delta[2] as f64);
                let next = if delta == [0; 3] { phi } else { phi + dphi };
                if within_by_pose(robot, &origin, next, &joints(q), bound, false) {
                    stack.push((q, next, t + 1));
                }
            }
        }
        out
    }

    #[test]
    fn the_programme_keeps_the_extremes_of_every_walk_within_the_bound() {
        // On a tiny lattice (three steps of 10°), every cell's interval against a brute force
        // over all 27³ walks: unbounded, its ends are the extreme walks exactly; bounded (the
        // bound cuts some cells away and clips others), every walk within the bound lies
        // inside the interval, the cells reached are the same, and each end is an extreme
        // walk or the edge of the bound's base attitudes there.
        let robot = Robot::paper();
        let s = paper_start();
        let h = 10f64.to_radians();
        let steps = 3;
        let origin = robot.pose(&s);
        // The bounds cut through the widest spread of walks at one cell: the distance or the
        // attitude change midway between the cell's extreme walks.
        let free = walks(&robot, &s, h, steps, &ExcursionBound::default());
        let widest = |measure: &dyn Fn(f64, &[f64]) -> f64| {
            let mut best = (0.0, 0.0);
            for (o, w) in &free {
                let joints: Vec<f64> = (0..3).map(|d| s.joints[d] + h * o[d] as f64).collect();
                let (a, b) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    let m = measure(x, &joints);
                    (a.min(m), b.max(m))
                });
                if b - a > best.0 {
                    best = (b - a, 0.5 * (a + b));
                }
            }
            best.1
        };
        let distance = |phi: f64, joints: &[f64]| {
            let p = robot.pose(&State::new(phi, joints.to_vec()));
            (p.x - origin.x).hypot(p.y - origin.y)
        };
        let turn =
            |phi: f64, joints: &[f64]| (phi + joints.iter().sum::<f64>() - origin.attitude).abs();
        let (b_m, b_rad) = (widest(&distance), widest(&turn));
        for bound in [
            ExcursionBound::default(),
            ExcursionBound { position: Some(b_m), attitude: None },
            ExcursionBound { position: None, attitude: Some(b_rad) },
            ExcursionBound { position: Some(b_m), attitude: Some(b_rad) },
        ] {
            let side = 2 * steps + 1;
            let lattice = Lattice::new(&robot, &s, h, side, 1, &bound);
            let mut cur = vec![EMPTY; lattice.cells()];
            let mut next = cur.clone();
            cur[lattice.origin()] =
                Entry { lo: s.base_attitude, hi: s.base_attitude, lift: [0; 3] };
            next.copy_from_slice(&cur);
            for step in 1..=steps {
                assert!(!lattice.advance(&cur, &mut next, step).split);
                std::mem::swap(&mut cur, &mut next);
            }
            let brute =
                if bound.is_bounded() { walks(&robot, &s, h, steps, &bound) } else { free.clone() };
            let (mut clipped, mut cut) = (0, 0);
            for c in 0..lattice.cells() {
                let ijk = [c / (side * side), (c / side) % side, c % side];
                let o = ijk.map(|x| lattice.offset[x]);
                let joints: Vec<f64> = (0..3).map(|d| s.joints[d] + h * o[d] as f64).collect();
                let Entry { lo, hi, .. } = cur[c];
                let Some(w) = brute.get(&o) else {
                    assert_eq!(hi, f64::NEG_INFINITY, "{bound:?} {o:?}: reached by no walk");
                    cut += 1;
                    continue;
                };
                let (wmin, wmax) = w
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                assert!(lo <= wmin + 1e-12 && wmax <= hi + 1e-12, "{bound:?} {o:?}");
                let edge = |phi: f64, dir: f64| {
                    !within_by_pose(&robot, &origin, phi + dir * 1e-9, &joints, &bound, false)
                };
                for (end, extreme, dir) in [(hi, wmax, 1.0), (lo, wmin, -1.0)] {
                    if (end - extreme).abs() > 1e-12 {
                        assert!(bound.is_bounded() && edge(end, dir), "{bound:?} {o:?} {end}");
                        clipped += 1;
                    }
                }
            }
            if bound.is_bounded() {
                assert!(clipped > 0 && cut > 0, "{bound:?}: {clipped} clipped, {cut} cut");
            } else {
                assert_eq!((clipped, cut), (0, 0));
            }
        }
    }

    /// A target one straight move of 24° in every joint away (the base attitude of that
    /// line): reachable in its travel time without a bound.
    fn diagonal_target(robot: &Robot, s: &State) -> State {
        let d = 24f64.to_radians();
        let delta = [d, -d, d];
        State::new(
            straight_line_attitude(robot, s, delta),
            (0..3).map(|i| s.joints[i] + delta[i]).collect(),
        )
    }

    #[test]
    fn a_bound_that_never_binds_changes_nothing_and_a_tight_one_reaches_nothing() {
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let target = diagonal_target(&robot, &s);
        let loose = ExcursionBound { position: Some(1e3), attitude: Some(3.0 * TAU) };
        let tight = ExcursionBound { position: Some(1e-6), attitude: None };
        let run = |excursion| {
            let o = MinTimeOptions {
                grid_step: 3f64.to_radians(),
                max_time: 2.0,
                excursion,
                ..Default::default()
            };
            min_reconfiguration_time(&robot, &s, std::slice::from_ref(&target), omega, &o).unwrap()
        };
        let free = run(ExcursionBound::default());
        assert!(free.is_some());
        assert_eq!(run(loose), free);
        assert_eq!(run(tight), None);
    }

    #[test]
    fn a_tighter_bound_never_costs_less_time() {
        // Off the straight line (the base attitude 0.5° beyond it) the unbounded minimum
        // swings a loop: nested bounds (each within the one before) give times that never
        // decrease, and the tightest, 1 m / 0.2 rad, costs more than a second over the
        // unbounded time.
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let delta = [20f64.to_radians(), -20f64.to_radians(), 0.0];
        let joints: Vec<f64> = (0..3).map(|i| s.joints[i] + delta[i]).collect();
        let target =
            State::new(straight_line_attitude(&robot, &s, delta) + 0.5f64.to_radians(), joints);
        let time = |excursion| {
            let o = MinTimeOptions {
                grid_step: 4f64.to_radians(),
                max_time: 4.0,
                excursion,
                ..Default::default()
            };
            min_reconfiguration_time(&robot, &s, std::slice::from_ref(&target), omega, &o)
                .unwrap()
                .expect("reachable within 4 s")
                .time
        };
        let free = time(ExcursionBound::default());
        let mut last = free;
        for (m, a) in [(3.0, 0.6), (2.0, 0.4), (1.5, 0.3), (1.0, 0.2)] {
            let t = time(ExcursionBound { position: Some(m), attitude: Some(a) });
            assert!(t >= last, "{m} m / {a} rad: {t} s after {last} s");
            last = t;
        }
        assert!(last > free + 1.0, "{last} vs {free}");
    }

    #[test]
    fn wrapped_joints_agree_with_literal_ones_until_a_walk_could_go_round() {
        // A periodic 10° lattice (36 cells a joint, a horizon of 50 steps) against the literal
        // one: a target reached within 18 steps has the same time (no walk can meet itself
        // round the circle before), bounded or not; the same target with θ1 turned by 2π is
        // the same arm wrapped, out of reach literally.
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let h = 10f64.to_radians();
        let mut target = s.clone();
        target.joints[0] += 3.0 * h;
        target.joints[1] -= 2.0 * h;
        target.base_attitude = straight_line_attitude(&robot, &s, [3.0 * h, -2.0 * h, 0.0]) + 0.01;
        let mut turned = target.clone();
        turned.joints[0] += TAU;
        for excursion in
            [ExcursionBound::default(), ExcursionBound { position: Some(2.0), attitude: Some(0.6) }]
        {
            let run = |t: &State, wrap_joints: bool| {
                let o = MinTimeOptions {
                    grid_step: h,
                    max_time: 50.0 * h / omega,
                    excursion,
                    wrap_joints,
                    ..Default::default()
                };
                min_reconfiguration_time(&robot, &s, std::slice::from_ref(t), omega, &o).unwrap()
            };
            let literal = run(&target, false).expect("reached");
            assert!(literal.time < 18.0 * literal.dt, "{literal:?}");
            assert_eq!(run(&target, true), Some(literal));
            assert_eq!(run(&turned, true), Some(literal));
            assert_eq!(run(&turned, false), None);
        }
    }

    #[test]
    fn a_periodic_lattice_keeps_the_turns_of_the_joints_apart() {
        // Joint 1 half a turn away: walks round either side arrive with base attitudes far
        // apart (the base turns with the arm). On a periodic 30° lattice the least time to
        // each base attitude equals the least over the two literal targets (θ1 ± 180°) on a
        // literal lattice of the same horizon; a hull across the two turns would reach the
        // attitudes between them at once.
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let h = 30f64.to_radians();
        let line = |sign: f64| straight_line_attitude(&robot, &s, [sign * PI, 0.0, 0.0]);
        let (up, down) = (line(1.0), line(-1.0));
        let o = |wrap_joints| MinTimeOptions {
            grid_step: h,
            max_time: 14.0 * h / omega,
            wrap_joints,
            lift_ranges: 24,
            ..Default::default()
        };
        let time = |t: &[State], wrap| {
            min_reconfiguration_time(&robot, &s, t, omega, &o(wrap)).unwrap().map(|m| m.time)
        };
        // Every literal target within the horizon of 14 steps: θ1 ± 180°, θ2 and θ3 turned
        // by −360°, 0 or 360°.
        let lifts = |phi0: f64| -> Vec<State> {
            let mut out = Vec::new();
            for k1 in [-1.0, 1.0] {
                for k2 in [-1.0, 0.0, 1.0] {
                    for k3 in [-1.0, 0.0, 1.0] {
                        let mut t = s.clone();
                        t.joints[0] += k1 * PI;
                        t.joints[1] += k2 * TAU;
                        t.joints[2] += k3 * TAU;
                        t.base_attitude = phi0;
                        out.push(t);
                    }
                }
            }
            out
        };
        let mut reached = 0;
        // (Not exactly on a straight line, whose walk ends on the edge of its range.)
        for phi0 in [up - 0.01, up + 0.02, down + 0.01, down - 0.02, 0.5 * (up + down)] {
            let literal = time(&lifts(phi0), false);
            assert_eq!(time(&lifts(phi0)[..1], true), literal, "φ0 = {phi0}");
            reached += literal.is_some() as usize;
        }
        assert!(reached >= 3, "{reached}");
        assert!((up - down).abs() > 1.0, "{up} {down}");
    }

    #[test]
    fn the_new_options_are_checked_up_front() {
        let robot = Robot::paper();
        let s = paper_start();
        let omega = 50f64.to_radians();
        let msg = |o: MinTimeOptions| {
            min_reconfiguration_time(&robot, &s, std::slice::from_ref(&s), omega, &o)
                .unwrap_err()
                .to_string()
        };
        let with = |position, attitude, wrap_joints| MinTimeOptions {
            excursion: ExcursionBound { position, attitude },
            wrap_joints,
            ..Default::default()
        };
        assert!(msg(with(Some(0.0), None, false)).contains("excursion.position"));
        assert!(msg(with(Some(f64::NAN), None, false)).contains("excursion.position"));
        assert!(msg(with(None, Some(-1.0), false)).contains("excursion.attitude"));
        assert!(msg(with(None, Some(3.2), true)).contains("excursion.attitude"));
        let o = MinTimeOptions {
            grid_step: 7f64.to_radians(),
            wrap_joints: true,
            ..Default::default()
        };
        assert!(msg(o).contains("grid_step"));
        // A periodic lattice's size does not grow with the horizon, its work does.
        let o = MinTimeOptions { max_time: 1e4, wrap_joints: true, ..Default::default() };
        assert!(msg(o).contains("max_time"));
        let o = MinTimeOptions { max_time: 60.0, wrap_joints: true, ..Default::default() };
        assert!(min_reconfiguration_time(&robot, &s, std::slice::from_ref(&s), omega, &o).is_ok());
    }
}
