//! `ffsr`: command-line front end of the ffsr library.

use clap::{Parser, Subcommand};
use ffsr_cli::cmd;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(
    name = "ffsr",
    version,
    about = "Singularity analysis and quasi-self-motion path planning for planar free-floating space robots",
    long_about = "Angles on the command line and in files are degrees; lengths metres. \
                  Without --robot, the paper's robot (Table 1, reconstructed) is used."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The paper's whole study in one command: surface, no-QSM region, the three planners,
    /// and an HTML report (DIR/index.html)
    Demo(cmd::demo::DemoArgs),
    /// Pose, momentum row, generalized Jacobian and κ of one configuration
    Eval(cmd::eval::EvalArgs),
    /// Joint angles of a pose at a given base attitude, both elbow branches (virtual manipulator;
    /// an unreachable pose prints no solutions and the reason, exit 0)
    Ik(cmd::ik::IkArgs),
    /// Base attitude and joints of a pose that maximise κ (the max-κ module)
    BestAttitude(cmd::best_attitude::BestAttitudeArgs),
    /// Poses without quasi-self-motion: figures and CSV, or the base attitudes of one pose
    NoQsmRegion(cmd::no_qsm_region::NoQsmRegionArgs),
    /// Singular surface M(θ1, θ2) = 0 (every θ3) as CSV and figures
    Surface(cmd::surface::SurfaceArgs),
    /// Plan a desired end-effector path with none / dls / qsm singularity handling
    Plan(cmd::plan::PlanArgs),
    /// The robot as a MuJoCo (MJCF) or URDF model: free planar base, exact inertials
    Export(cmd::export::ExportArgs),
}

fn main() -> ExitCode {
    // Behave like other Unix tools when the reader of stdout goes away (`ffsr … | head`):
    // end quietly on SIGPIPE instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Ik(a) => cmd::ik::run(a),
        Command::BestAttitude(a) => cmd::best_attitude::run(a),
        Command::NoQsmRegion(a) => cmd::no_qsm_region::run(a),
        Command::Surface(a) => cmd::surface::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Export(a) => cmd::export::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
