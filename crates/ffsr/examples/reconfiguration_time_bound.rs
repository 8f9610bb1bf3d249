//! How fast can a reconfiguration be, for *every* joint path at ≤ 50 °/s? The least time to a
//! set of targets by the lattice programme of `ffsr::reconfigure::min_reconfiguration_time`,
//! for three questions:
//!
//! - `paper`: lookahead's preparatory reconfiguration on the paper path, from the paper's
//!   start S to any start of the path whose future keeps κ ≥ 0.07 (lookahead's screening at
//!   0.5°), beside the Basis Algorithm's loop to lookahead's start;
//! - `paper-smooth`: the same with the `paper-smooth` scenario's excursion bound (the
//!   end-effector within 1 m and 10° of S's pose at every lattice node; joints wrapped mod
//!   2π, rate limit only: the floor of the acceleration-limited time too);
//! - `heavy`: the smallsat arm on a 5000 kg, 15000 kg m² base (state 0°; 80°, 60°, −60°, the
//!   paper path from its pose), from qsm's first trigger state (`target = "max_kappa"`) to any
//!   configuration of the trigger pose's fiber (0.5° grid, both elbow branches) whose
//!   simulated future keeps κ ≥ κ0 + margin = 0.07 to the end of the path; joints wrapped.
//!
//! `cargo run --release -p ffsr --example reconfiguration_time_bound [-- CASE GRID_DEG MAX_TIME_S [LIFT_RANGES]]`
//! (defaults: `paper`, a 4° lattice, 5 s for `paper` and 25 s for the others; `heavy` keeps 32
//! lift ranges per cell).

use ffsr::angle::unwrap_near;
use ffsr::ik::position_ik;
use ffsr::model::{Base, Link, Robot};
use ffsr::planner::{
    FeasibleOptions, Method, QsmOptions, Scenario, Target, feasible_attitudes, fiber_futures,
};
use ffsr::reconfigure::{
    ExcursionBound, MinTimeOptions, ReconfigOptions, min_reconfiguration_time, plan_reconfiguration,
};
use ffsr::{Error, State};

/// κ the targets' futures keep: κ0 + margin of qsm's defaults (0.05 + 0.02).
const KAPPA_MIN: f64 = 0.07;
/// Screening grid of the targets, °.
const SCREEN_STEP_DEG: f64 = 0.5;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let case = args.first().map_or("paper", String::as_str);
    let number = |i: usize, what: &str| -> Option<f64> {
        args.get(i).map(|a| a.parse().unwrap_or_else(|_| panic!("{what}: a number, got {a}")))
    };
    let grid_deg = number(1, "GRID_DEG").unwrap_or(4.0);
    let max_time = number(2, "MAX_TIME_S").unwrap_or(if case == "paper" { 5.0 } else { 25.0 });
    let opts = MinTimeOptions { grid_step: grid_deg.to_radians(), max_time, ..Default::default() };
    match case {
        "paper" => paper(&Scenario::paper("lookahead").expect("built in"), opts),
        "paper-smooth" => {
            let s = Scenario::paper_smooth("lookahead").expect("built in");
            let l = s.options.limits;
            let excursion = ExcursionBound { position: l.excursion_m, attitude: l.excursion_rad };
            paper(&s, MinTimeOptions { excursion, wrap_joints: true, ..opts })
        }
        "heavy" => {
            let lift_ranges = number(3, "LIFT_RANGES").map_or(32, |v| v as usize);
            heavy(MinTimeOptions { wrap_joints: true, lift_ranges, ..opts })
        }
        other => panic!("CASE: paper, paper-smooth or heavy, got {other}"),
    }
}

/// The starts of the scenario's path that keep κ ≥ [`KAPPA_MIN`], from its initial state.
fn paper(scenario: &Scenario, opts: MinTimeOptions) -> Result<(), Error> {
    let (robot, start) = (&scenario.robot, &scenario.initial);
    let screen = FeasibleOptions { step: SCREEN_STEP_DEG.to_radians(), ..Default::default() };
    let feasible = feasible_attitudes(scenario, &screen)?;
    // As states whose joints are the representatives nearest S (literal joints: a joint
    // turned by 2π is the same arm, far away in time).
    let targets: Vec<(State, f64)> = feasible
        .samples
        .iter()
        .filter(|s| s.completes && s.min_kappa >= KAPPA_MIN)
        .map(|s| {
            let mut t = position_ik(robot, &feasible.pose, s.base_attitude, s.branch)?;
            for (q, q0) in t.joints.iter_mut().zip(&start.joints) {
                *q = unwrap_near(*q, *q0);
            }
            Ok((t, s.min_kappa))
        })
        .collect::<Result<_, Error>>()?;
    println!(
        "{} starts of the paper path keep κ ≥ {KAPPA_MIN} ({SCREEN_STEP_DEG}° screening grid)",
        targets.len()
    );
    report(robot, start, &targets, scenario.options.max_joint_rate, &opts)?;
    let chosen = &feasible.chosen.state;
    let basis = plan_reconfiguration(robot, start, chosen, &ReconfigOptions::default())?;
    println!(
        "the Basis Algorithm's minimum-energy loop to lookahead's start (φ0 = {:.2}°) takes {:.3} s",
        chosen.base_attitude.to_degrees(),
        basis.duration()
    );
    Ok(())
}

/// The heavy servicer: qsm's first trigger (max-κ target) to the fiber configurations whose
/// future clears the rest of the path.
fn heavy(opts: MinTimeOptions) -> Result<(), Error> {
    let link = |mass, inertia, length| Link { mass, inertia, length, com: 0.5 };
    let robot = Robot::new(
        Some("smallsat arm, 5000 kg base".into()),
        Base { mass: 5000.0, inertia: 15000.0, joint_offset: 1.0 },
        vec![link(20.0, 6.6667, 2.0), link(15.0, 4.05, 1.8), link(10.0, 0.8333, 1.0)],
    )?;
    let mut s = Scenario::paper("qsm").expect("built in");
    s.initial = State::new(0.0, [80f64, 60.0, -60.0].map(f64::to_radians).to_vec());
    s.path = ffsr::path::DesiredPath::paper(robot.pose(&s.initial))?;
    s.robot = robot;
    s.method = Method::Qsm(QsmOptions { target: Target::MaxKappa, ..QsmOptions::default() });
    let plan = s.run()?;
    let Some(first) = plan.reconfigurations.first() else {
        println!("qsm does not reconfigure on this path");
        return Ok(());
    };
    println!(
        "qsm (max_kappa) triggers at τ = {:.3} s (κ = {:.4}); its loop takes {:.1} s, a tenth {:.2} s",
        first.tau,
        first.kappa_before,
        first.duration,
        first.duration / 10.0
    );
    let screen = FeasibleOptions { step: SCREEN_STEP_DEG.to_radians(), ..Default::default() };
    let futures = fiber_futures(&s, first.tau, &first.start, &screen)?;
    let targets: Vec<(State, f64)> = futures
        .iter()
        .filter(|f| f.sample.completes && f.sample.min_kappa >= KAPPA_MIN)
        .map(|f| (f.state.clone(), f.sample.min_kappa))
        .collect();
    let nearest = targets
        .iter()
        .map(|(t, _)| (t.base_attitude - first.start.base_attitude).abs())
        .fold(f64::INFINITY, f64::min);
    println!(
        "{} of {} fiber configurations ({SCREEN_STEP_DEG}° grid, both branches) keep κ ≥ \
         {KAPPA_MIN} to the end of the path; the nearest is {:.2}° of base attitude away",
        targets.len(),
        futures.len(),
        nearest.to_degrees()
    );
    report(&s.robot, &first.start, &targets, s.options.max_joint_rate, &opts)
}

/// Runs the lattice programme and prints its answer.
fn report(
    robot: &Robot,
    start: &State,
    targets: &[(State, f64)],
    rate: f64,
    opts: &MinTimeOptions,
) -> Result<(), Error> {
    let states: Vec<State> = targets.iter().map(|(t, _)| t.clone()).collect();
    let bound = match (opts.excursion.position, opts.excursion.attitude) {
        (Some(m), Some(a)) => format!(", the end-effector within {m} m and {:.1}°", a.to_degrees()),
        (Some(m), None) => format!(", the end-effector within {m} m"),
        (None, Some(a)) => format!(", the end-effector within {:.1}°", a.to_degrees()),
        (None, None) => String::new(),
    };
    let joints = if opts.wrap_joints { "joints mod 360°" } else { "joints literal" };
    let lattice = format!("a {:.2}° lattice ({joints}{bound})", opts.grid_step.to_degrees());
    match min_reconfiguration_time(robot, start, &states, rate, opts)? {
        Some(best) => {
            let (t, k) = &targets[best.target];
            println!(
                "least reconfiguration time at {:.0} °/s on {lattice}: {:.2} s (resolution \
                 {:.2} s), first to φ0 = {:.2}° (min κ {k:.4})",
                rate.to_degrees(),
                best.time,
                best.dt,
                t.base_attitude.to_degrees()
            );
        }
        None => println!(
            "on {lattice}, no target is reachable within {} s at {:.0} °/s",
            opts.max_time,
            rate.to_degrees()
        ),
    }
    Ok(())
}
