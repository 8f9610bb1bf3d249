//! Evaluate a robot of your own: pose, generalized Jacobian, κ and the momentum row.
//!
//! `cargo run -p ffsr --example custom_robot`

use ffsr::{Base, Link, Robot, State};

fn main() -> Result<(), ffsr::Error> {
    // A 150 kg servicer: links given by mass, inertia about their CoM, length, CoM fraction.
    let robot = Robot::new(
        Some("servicer".into()),
        Base { mass: 150.0, inertia: 25.0, joint_offset: 0.5 },
        vec![
            Link { mass: 20.0, inertia: 6.6667, length: 2.0, com: 0.5 },
            Link { mass: 15.0, inertia: 4.05, length: 1.8, com: 0.5 },
            Link { mass: 10.0, inertia: 0.8333, length: 1.0, com: 0.5 },
        ],
    )?;
    let deg = f64::to_radians;
    let state = State::new(0.0, vec![deg(80.0), deg(60.0), deg(-60.0)]);
    let pose = robot.pose(&state);
    println!(
        "end-effector: φ_e = {:.4}°, x = {:.4} m, y = {:.4} m",
        pose.attitude.to_degrees(),
        pose.x,
        pose.y
    );
    println!("J_g (rows φ_e, x, y) = {:.6}", robot.jacobian(&state));
    println!("κ = |det J_g| = {:.6}", robot.kappa(&state)?);
    let row = robot.momentum_row(&state);
    println!("momentum row: I_ω = {:.4} kg m², I_θ = {:?}", row.base, row.joints);
    // The base turns against the arm: φ̇0 = −(I_θ·θ̇)/I_ω (Eq. 10).
    let rates = [deg(10.0), 0.0, 0.0];
    println!(
        "θ̇1 = 10 °/s turns the base at {:.4} °/s",
        robot.base_rate(&state, &rates).to_degrees()
    );
    Ok(())
}
