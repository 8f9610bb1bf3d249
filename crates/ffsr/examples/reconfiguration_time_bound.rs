//! How fast can the look-ahead method's preparatory reconfiguration be on the paper path? The
//! least time any joint motion at ≤ 50 °/s needs from the paper's start S to a start of the
//! path whose future keeps κ ≥ κ_min, by the lattice programme of
//! `ffsr::reconfigure::min_reconfiguration_time`, beside what the Basis Algorithm takes.
//!
//! `cargo run --release -p ffsr --example reconfiguration_time_bound [-- GRID_DEG KAPPA_MIN]`
//! (default: a 4° lattice, κ_min = 0.07; finer lattices converge: 3° and 2° give the same
//! ≈ 3.9 s on the paper path).

use ffsr::angle::unwrap_near;
use ffsr::ik::position_ik;
use ffsr::planner::{FeasibleOptions, Scenario, feasible_attitudes};
use ffsr::reconfigure::{
    MinTimeOptions, ReconfigOptions, min_reconfiguration_time, plan_reconfiguration,
};

fn main() -> Result<(), ffsr::Error> {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<f64>());
    let grid_deg = args.next().transpose().expect("GRID_DEG: a number").unwrap_or(4.0);
    let kappa_min = args.next().transpose().expect("KAPPA_MIN: a number").unwrap_or(0.07);

    let scenario = Scenario::paper("lookahead").expect("the built-in paper scenario");
    let (robot, start) = (&scenario.robot, &scenario.initial);
    let screen = FeasibleOptions { step: 0.5f64.to_radians(), ..FeasibleOptions::default() };
    let feasible = feasible_attitudes(&scenario, &screen)?;
    // Every screened start that completes the path with κ ≥ κ_min, as a state whose joints are
    // the representatives nearest S (a joint turned by 2π is the same arm, far away in time).
    let targets: Vec<_> = feasible
        .samples
        .iter()
        .filter(|s| s.completes && s.min_kappa >= kappa_min)
        .map(|s| {
            let mut t = position_ik(robot, &feasible.pose, s.base_attitude, s.branch)?;
            for (q, q0) in t.joints.iter_mut().zip(&start.joints) {
                *q = unwrap_near(*q, *q0);
            }
            Ok((t, s.min_kappa))
        })
        .collect::<Result<_, ffsr::Error>>()?;
    println!(
        "{} starts of the paper path keep κ ≥ {kappa_min} (0.5° screening grid)",
        targets.len()
    );
    let states: Vec<_> = targets.iter().map(|(t, _)| t.clone()).collect();
    let opts = MinTimeOptions { grid_step: grid_deg.to_radians(), max_time: 5.0 };
    let rate = scenario.options.max_joint_rate;
    match min_reconfiguration_time(robot, start, &states, rate, &opts)? {
        Some(best) => {
            let (t, k) = &targets[best.target];
            println!(
                "least reconfiguration time at {:.0} °/s on a {grid_deg}° lattice: {:.2} s \
                 (resolution {:.2} s), first to φ0 = {:.2}° (min κ {k:.4})",
                rate.to_degrees(),
                best.time,
                best.dt,
                t.base_attitude.to_degrees()
            );
        }
        None => println!("no such start is reachable within {} s", opts.max_time),
    }
    let chosen = &feasible.chosen.state;
    let basis = plan_reconfiguration(robot, start, chosen, &ReconfigOptions::default())?;
    println!(
        "the Basis Algorithm's loop to lookahead's start (φ0 = {:.2}°) takes {:.3} s",
        chosen.base_attitude.to_degrees(),
        basis.duration()
    );
    Ok(())
}
