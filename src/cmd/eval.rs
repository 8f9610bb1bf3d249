//! `ffsr eval`: pose, momentum row, generalized Jacobian and κ of one configuration.

use crate::{Format, RobotArg};
use anyhow::Result;
use clap::Args;
use ffsr::State;
use ffsr_io::args::{angle_deg, paper_initial_state, parse_joints_deg};
use ffsr_io::robot::load_robot;
use serde_json::{Value, json};

#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Base attitude φ0, degrees [default: the paper's initial state, 18]
    #[arg(long, allow_hyphen_values = true, value_name = "DEG")]
    pub base_attitude: Option<f64>,
    /// Joint angles θ1..θn, degrees, comma-separated [default: the paper's -35,27,-5; URDF
    /// robots: zeros, prismatic joints in metres]
    #[arg(long, allow_hyphen_values = true, value_name = "DEG,DEG,DEG")]
    pub joints: Option<String>,
    /// URDF robots: end-effector frame (a link name) [default: the chain's last link]
    #[arg(long, value_name = "NAME")]
    pub ee_frame: Option<String>,
    /// URDF robots: base orientation as a unit quaternion W,X,Y,Z [default: 1,0,0,0]
    #[arg(long, allow_hyphen_values = true, value_name = "W,X,Y,Z")]
    pub base_orientation: Option<String>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &EvalArgs) -> Result<()> {
    if ffsr_io::spatial::is_urdf(args.robot.robot.as_deref()) {
        return run_urdf(args);
    }
    if args.ee_frame.is_some() || args.base_orientation.is_some() {
        anyhow::bail!(
            "--ee-frame and --base-orientation are for URDF robots (--robot FILE.urdf); \
             planar robots take --base-attitude"
        );
    }
    let robot = load_robot(args.robot.robot.as_deref())?;
    let initial = paper_initial_state();
    let base_attitude = match args.base_attitude {
        Some(v) => angle_deg(v, "--base-attitude")?.to_radians(),
        None => initial.base_attitude,
    };
    let joints = match &args.joints {
        Some(text) => parse_joints_deg(text, robot.dof(), "--joints")?,
        None if robot.dof() == 3 => initial.joints.clone(),
        None => anyhow::bail!(
            "this robot has {} joints: give --joints with {} angles in degrees",
            robot.dof(),
            robot.dof()
        ),
    };
    let state = State::new(base_attitude, joints);
    robot.check_state(&state)?;

    let pose = robot.pose(&state);
    let jac = robot.jacobian(&state);
    let row = robot.momentum_row(&state);
    let det =
        if robot.dof() == 3 { Some(jac.fixed_view::<3, 3>(0, 0).determinant()) } else { None };
    // κ of J_g for every length: |det J_g|, √det(J_g J_gᵀ) or √det(J_gᵀ J_g).
    let kappa = robot.task_kappa(&state, ffsr::Task::Pose)?;
    let rows: Vec<Vec<f64>> =
        (0..3).map(|r| (0..robot.dof()).map(|c| jac[(r, c)]).collect()).collect();
    let vl = robot.virtual_lengths();
    let inertia = robot.reduced_inertia(&state.joints);
    let inertia_rows: Vec<Vec<f64>> =
        inertia.row_iter().map(|r| r.iter().copied().collect()).collect();
    // The robot's ranges keep these finite; never print an overflow as `null`.
    ffsr_io::output::ensure_finite(
        "the evaluation",
        [pose.attitude, pose.x, pose.y, row.base]
            .into_iter()
            .chain(rows.iter().flatten().copied())
            .chain(row.joints.iter().copied())
            .chain(vl.iter().copied())
            .chain(det)
            .chain([kappa.value])
            .chain(inertia.iter().copied()),
    )?;

    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "state": ffsr_io::output::state_json(&state),
                "pose": ffsr_io::output::pose_json(&pose),
                "jacobian": rows,
                "det": det,
                "kappa": kappa.value,
                "kappa_definition": kappa.definition.name(),
                "momentum_row": { "base": row.base, "joints": row.joints },
                "virtual_lengths": vl,
                "reduced_inertia": inertia_rows,
            });
            o.push_str(&ffsr_io::output::json_text(&value));
        }
        Format::Text => {
            outln!(o, "robot: {}", robot.name().unwrap_or("(unnamed)"));
            outln!(
                o,
                "state: base attitude {:.6}°, joints [{}]°",
                state.base_attitude.to_degrees(),
                state
                    .joints
                    .iter()
                    .map(|v| format!("{:.6}", v.to_degrees()))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            outln!(
                o,
                "end-effector pose: attitude {:.6}°, x {:.6} m, y {:.6} m",
                pose.attitude.to_degrees(),
                pose.x,
                pose.y
            );
            outln!(
                o,
                "generalized Jacobian J_g (rows φ_e [rad/s], x, y [m/s]; per rad/s of each joint):"
            );
            for (label, r) in ["φ_e", "x  ", "y  "].iter().zip(&rows) {
                outln!(
                    o,
                    "  {label} [{}]",
                    r.iter().map(|v| format!("{v:>12.6}")).collect::<Vec<_>>().join(" ")
                );
            }
            match det {
                Some(d) => outln!(o, "det J_g = {d:.9}, κ = |det J_g| = {:.9}", d.abs()),
                None => {
                    let formula = kappa.definition.formula().replace('J', "J_g");
                    outln!(
                        o,
                        "κ = {formula} = {:.9} ({}: {} joints, 3 task rows)",
                        kappa.value,
                        kappa.definition,
                        robot.dof()
                    )
                }
            }
            outln!(
                o,
                "momentum row (kg m²): I_ω = {:.6}, I_θ = [{}]",
                row.base,
                row.joints.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ")
            );
            outln!(
                o,
                "virtual lengths (m): b̂0 = {:.6}, L̂ = [{}]",
                vl[0],
                vl[1..].iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ")
            );
            outln!(
                o,
                "reduced inertia H* (kg m², zero momentum; τ = H* θ̈ + c*): [{}]",
                inertia_rows
                    .iter()
                    .map(|r| format!(
                        "[{}]",
                        r.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ")
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    ffsr_io::output::emit(&o)
}

/// `ffsr eval --robot FILE.urdf`: the spatial evaluation (world axes unless `_base`).
fn run_urdf(args: &EvalArgs) -> Result<()> {
    use ffsr_io::spatial::{frame_json, load_urdf, parse_joints, parse_quaternion, rows, vec3};
    let path = args.robot.robot.as_deref().expect("a URDF path");
    if args.base_attitude.is_some() {
        anyhow::bail!(
            "--base-attitude is for planar robots; URDF robots take --base-orientation W,X,Y,Z"
        );
    }
    let robot = load_urdf(path, args.ee_frame.as_deref())?;
    let orientation = match &args.base_orientation {
        Some(t) => parse_quaternion(t, "--base-orientation")?,
        None => nalgebra::UnitQuaternion::identity(),
    };
    let (q, given) = parse_joints(&robot, args.joints.as_deref(), "--joints")?;
    let k = robot.kinematics(&orientation, &q)?;
    let joints: Vec<Value> = robot
        .joints()
        .iter()
        .zip(&given)
        .map(|(j, v)| {
            let kind =
                if j.kind == ffsr::spatial::JointKind::Revolute { "revolute" } else { "prismatic" };
            let unit = if j.kind == ffsr::spatial::JointKind::Revolute { "deg" } else { "m" };
            json!({ "name": j.name, "kind": kind, "value": v, "unit": unit })
        })
        .collect();
    let mut o = String::new();
    match args.format {
        Format::Json => {
            let value = json!({
                "robot": robot.name(),
                "ee_frame": robot.ee_name(),
                "joints": joints,
                "pose": frame_json(&k.ee_pose),
                "base_pose": frame_json(&k.base_pose),
                "jacobian": rows(&k.jacobian),
                "jacobian_base": rows(&k.jacobian_base),
                "kappa": k.kappa,
                "base_velocity_map": rows(&k.base_velocity_map),
                "com": vec3(&k.com),
                "total_mass": robot.total_mass(),
            });
            outln!(o, "{}", ffsr_io::output::json_text(&value).trim_end());
        }
        Format::Text => {
            let fmt =
                |v: &[f64]| v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(", ");
            let frame = |f: &nalgebra::Isometry3<f64>| {
                format!(
                    "position [{}] m, orientation (w,x,y,z) [{}]",
                    fmt(&vec3(&f.translation.vector)),
                    fmt(&ffsr_io::spatial::wxyz(&f.rotation))
                )
            };
            outln!(
                o,
                "robot: {} ({} joints, {:.6} kg)",
                robot.name().unwrap_or("(unnamed)"),
                robot.dof(),
                robot.total_mass()
            );
            for j in &joints {
                let unit = if j["kind"] == "revolute" { "°" } else { " m" };
                outln!(
                    o,
                    "  {} = {:.6}{unit}",
                    j["name"].as_str().unwrap_or(""),
                    j["value"].as_f64().unwrap_or(f64::NAN)
                );
            }
            outln!(o, "end-effector '{}': {}", robot.ee_name(), frame(&k.ee_pose));
            outln!(o, "base: {}", frame(&k.base_pose));
            let matrix = |o: &mut String, title: &str, m: &nalgebra::Matrix6xX<f64>| {
                outln!(o, "{title}");
                for (label, r) in ["ω_x", "ω_y", "ω_z", "v_x", "v_y", "v_z"].iter().zip(rows(m))
                {
                    outln!(
                        o,
                        "  {label} [{}]",
                        r.iter().map(|v| format!("{v:>10.6}")).collect::<Vec<_>>().join(" ")
                    );
                }
            };
            matrix(
                &mut o,
                "generalized Jacobian J_g (world axes; rad/s, m/s per unit joint rate):",
                &k.jacobian,
            );
            matrix(&mut o, "J_g in base axes:", &k.jacobian_base);
            matrix(
                &mut o,
                "base-velocity map B ([ω0; ṗ0] = B q̇, world axes):",
                &k.base_velocity_map,
            );
            outln!(o, "κ = {:.9e}", k.kappa);
            outln!(o, "system centre of mass [{}] m", fmt(&vec3(&k.com)));
        }
    }
    ffsr_io::output::emit(&o)
}
