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
//! joint path. On the
//! paper path, lookahead's preparatory reconfiguration needs ≈ 3.9 s to any start whose future
//! keeps `κ ≥ 0.07` (3.92 / 3.96 / 3.92 s on 4° / 3° / 2° lattices; the example
//! `reconfiguration_time_bound`).
//!
//! Work: `(2·⌈T ω/h⌉ + 1)³` lattice cells of 56 bytes (checked against [`MAX_LATTICE_CELLS`])
//! times 27 moves per step; parallel over lattice planes (rayon), the same numbers for any
//! number of threads.

use crate::error::Error;
use crate::kinematics::State;
use crate::model::Robot;
use crate::par::*;

/// Most lattice cells of one [`min_reconfiguration_time`] (≈ 560 MB, a few minutes of 2
/// cores).
pub const MAX_LATTICE_CELLS: usize = 10_000_000;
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
}

impl Default for MinTimeOptions {
    /// A 4° lattice, 5 s.
    fn default() -> MinTimeOptions {
        MinTimeOptions { grid_step: 4f64.to_radians(), max_time: 5.0 }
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
/// `start` to any of `targets` (base attitude and joints, taken literally: not mod 2π), by the
/// lattice programme of the module docs; `None` when no target is reached within
/// `options.max_time`. Each target should be a state of the same end-effector pose as `start`
/// for the motion to be a quasi-self-motion, but any state is accepted.
///
/// Errors: [`Error::NeedsThreeLinks`]; an invalid `start` or target (joint count, non-finite
/// values; the message names `targets[i]`); a rate that is not finite and > 0; a `grid_step`
/// outside [`LATTICE_STEP_RANGE`], a `max_time` that is not finite and > 0, or a lattice of more
/// than [`MAX_LATTICE_CELLS`] cells (errors name the field).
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
    if !(options.max_time.is_finite() && options.max_time > 0.0) {
        return Err(bad("max_time", format!("must be finite and > 0 s, got {}", options.max_time)));
    }
    let dt = h / max_joint_rate;
    let steps_f = (options.max_time / dt).ceil();
    let cells_f = (2.0 * steps_f + 1.0).powi(3);
    if cells_f > MAX_LATTICE_CELLS as f64 {
        return Err(bad(
            "max_time",
            format!(
                "and grid_step size a lattice of {cells_f:.3e} cells, more than the {MAX_LATTICE_CELLS:.0e} \
                 allowed: shorten max_time ({} s) or coarsen grid_step ({}°)",
                options.max_time,
                h.to_degrees()
            ),
        ));
    }
    let steps = steps_f as usize;
    let lattice = Lattice::new(robot, start, h, steps);
    let goals: Vec<Goal> = targets.iter().map(|t| lattice.goal(start, t)).collect();

    const UNREACHED: [f64; 2] = [f64::INFINITY, f64::NEG_INFINITY];
    let mut cur = vec![UNREACHED; lattice.cells()];
    let mut next = cur.clone();
    cur[lattice.index([0, 0, 0])] = [start.base_attitude; 2];
    next.copy_from_slice(&cur);
    for step in 1..=steps {
        lattice.advance(&cur, &mut next, step as i64);
        std::mem::swap(&mut cur, &mut next);
        let reached = goals.iter().position(|g| g.reached(&lattice, &cur, step as i64));
        if let Some(target) = reached {
            return Ok(Some(MinTime { time: step as f64 * dt, target, dt }));
        }
    }
    Ok(None)
}

/// The joint lattice around the start: `θ = θˢ + h·(i, j, k)`, `|i|, |j|, |k| ≤ w`.
struct Lattice {
    h: f64,
    w: i64,
    n: usize,
    /// `F = −I_θ/I_ω` at every node, rad per rad.
    field: Vec<[f64; 3]>,
}

impl Lattice {
    fn new(robot: &Robot, start: &State, h: f64, w: usize) -> Lattice {
        let n = 2 * w + 1;
        let w = w as i64;
        let mut field = vec![[0.0; 3]; n * n * n];
        field.par_chunks_mut(n * n).enumerate().for_each(|(a, plane)| {
            for (b, cell) in plane.iter_mut().enumerate() {
                let c = [a as i64 - w, (b / n) as i64 - w, (b % n) as i64 - w];
                let joints = (0..3).map(|d| start.joints[d] + h * c[d] as f64).collect();
                let row = robot.momentum_row(&State::new(start.base_attitude, joints));
                *cell = std::array::from_fn(|d| -row.joints[d] / row.base);
            }
        });
        Lattice { h, w, n, field }
    }

    fn cells(&self) -> usize {
        self.n * self.n * self.n
    }

    fn index(&self, c: [i64; 3]) -> usize {
        let [i, j, k] = c.map(|x| (x + self.w) as usize);
        (i * self.n + j) * self.n + k
    }

    /// One time step: every cell within `radius` of the start takes the best of staying and
    /// of the 26 moves into it (the module's recursion). Cells further out stay unreached.
    fn advance(&self, cur: &[[f64; 2]], next: &mut [[f64; 2]], radius: i64) {
        let (n, w, half_h) = (self.n, self.w, 0.5 * self.h);
        let r = radius.min(w);
        next.par_chunks_mut(n * n).enumerate().for_each(|(a, plane)| {
            let i = a as i64 - w;
            if i.abs() > r {
                return;
            }
            for j in -r..=r {
                for k in -r..=r {
                    let c = self.index([i, j, k]);
                    let fc = self.field[c];
                    let [mut lo, mut hi] = cur[c];
                    for di in -1..=1i64 {
                        for dj in -1..=1i64 {
                            for dk in -1..=1i64 {
                                let p = [i - di, j - dj, k - dk];
                                if (di, dj, dk) == (0, 0, 0) || p.iter().any(|x| x.abs() > w) {
                                    continue;
                                }
                                let p = self.index(p);
                                let [plo, phi] = cur[p];
                                if phi == f64::NEG_INFINITY {
                                    continue;
                                }
                                let fp = self.field[p];
                                let dphi = half_h
                                    * ((fp[0] + fc[0]) * di as f64
                                        + (fp[1] + fc[1]) * dj as f64
                                        + (fp[2] + fc[2]) * dk as f64);
                                lo = lo.min(plo + dphi);
                                hi = hi.max(phi + dphi);
                            }
                        }
                    }
                    plane[(j + w) as usize * n + (k + w) as usize] = [lo, hi];
                }
            }
        });
    }

    fn goal(&self, start: &State, target: &State) -> Goal {
        let g: [f64; 3] = std::array::from_fn(|d| (target.joints[d] - start.joints[d]) / self.h);
        let corner = g.map(|x| x.floor());
        let frac = std::array::from_fn(|d| g[d] - corner[d]);
        // A target outside the lattice is out of reach within `max_time`: some joint must
        // travel further than `ω·max_time`.
        let inside = corner.iter().all(|&c| c >= -(self.w as f64) && c + 1.0 <= self.w as f64);
        Goal {
            corner: inside.then(|| corner.map(|c| c as i64)),
            frac,
            base_attitude: target.base_attitude,
        }
    }
}

/// A target on the lattice: the cell corner below its joints and the fractions beyond it.
struct Goal {
    corner: Option<[i64; 3]>,
    frac: [f64; 3],
    base_attitude: f64,
}

impl Goal {
    /// Whether the target's base attitude lies in the trilinear interpolation of the reachable
    /// interval at its joints (all eight surrounding nodes reached within `radius`).
    fn reached(&self, lattice: &Lattice, reach: &[[f64; 2]], radius: i64) -> bool {
        let Some(corner) = self.corner else { return false };
        if corner.iter().any(|&c| c < -radius || c + 1 > radius) {
            return false;
        }
        let (mut lo, mut hi) = (0.0, 0.0);
        for bits in 0..8usize {
            let o = [(bits >> 2) & 1, (bits >> 1) & 1, bits & 1];
            let weight: f64 =
                (0..3).map(|d| if o[d] == 1 { self.frac[d] } else { 1.0 - self.frac[d] }).product();
            let [l, u] = reach[lattice.index(std::array::from_fn(|d| corner[d] + o[d] as i64))];
            if u == f64::NEG_INFINITY {
                return false;
            }
            lo += weight * l;
            hi += weight * u;
        }
        (lo..=hi).contains(&self.base_attitude)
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
            let opts = MinTimeOptions { grid_step: 2f64.to_radians(), max_time: d / omega + 0.5 };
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
        let opts = MinTimeOptions { grid_step: 3f64.to_radians(), max_time: 4.0 };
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
        let opts = MinTimeOptions { grid_step: 3f64.to_radians(), max_time: plan.duration() + 0.5 };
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
            let o = MinTimeOptions { grid_step: grid_deg.to_radians(), max_time };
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
}
