//! The base attitude that maximises κ for a fixed end-effector pose (the max-κ module of
//! Sec. 5.3.2), and κ along the pose's fiber.
//!
//! `cargo run -p ffsr --example best_attitude`

use ffsr::max_kappa::{MaxKappaOptions, best_attitude, kappa_curve};
use ffsr::planner::Scenario;
use ffsr::{Pose, Robot};

fn main() -> Result<(), ffsr::Error> {
    let robot = Robot::paper();
    // The pose of the paper's first trigger K1 (φ_e = 4.8°, x = 14.031 m, y = 0.609 m).
    let pose = Pose::new(4.8f64.to_radians(), 14.031, 0.609);
    let opts = MaxKappaOptions::default();
    let best = best_attitude(&robot, &pose, None, &opts)?;
    let j: Vec<String> =
        best.state.joints.iter().map(|v| format!("{:.2}", v.to_degrees())).collect();
    println!(
        "max κ = {:.4} at φ0 = {:.2}°, θ = ({})°",
        best.kappa,
        best.state.base_attitude.to_degrees(),
        j.join(", ")
    );
    // From the paper's start state S: the nearest of the tied maxima (smallest amplitude).
    let start = Scenario::paper_initial_state();
    let here = robot.pose(&start);
    let near = best_attitude(&robot, &here, Some(&start), &opts)?;
    println!(
        "from S: κ {:.4} → {:.4}, amplitude {:.1}°",
        robot.kappa(&start)?,
        near.kappa,
        near.amplitude.unwrap_or(0.0).to_degrees()
    );
    let curve = kappa_curve(&robot, &pose, 10f64.to_radians());
    println!("κ along the fiber of K1, every 10° of base attitude: {} samples", curve.len());
    Ok(())
}
