//! `ffsr`: command-line front end of the ffsr library.

use clap::{Parser, Subcommand};
use ffsr_cli::cmd;
use ffsr_io::output;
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
    /// The paper's whole study in one command: surface, no-QSM region, the planners, the
    /// feasible start attitudes, and an HTML report (DIR/index.html)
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
    /// Plan a desired end-effector path with none / dls / qsm / lookahead / timescale /
    /// fixedbase singularity handling
    Plan(cmd::plan::PlanArgs),
    /// The start attitudes that keep a path clear of singularities: min κ and the first
    /// singular path time per start, the feasible ranges, a figure (DIR/feasible.csv,
    /// DIR/summary.json, DIR/feasible.png/.svg)
    FeasibleAttitudes(cmd::feasible_attitudes::FeasibleAttitudesArgs),
    /// The planners on random planar three-link cases: completion, stop classes, added time and tracking error
    /// per method (DIR/cases.csv, DIR/cases/NNNN.toml, DIR/summary.json, DIR/index.html)
    Study(Box<cmd::study::StudyArgs>),
    /// Duration of the scenario's first reconfiguration against the end-effector excursion
    /// bound, from unbounded to the smallest bound met (DIR/tradeoff.csv, DIR/tradeoff.png/.svg)
    Tradeoff(cmd::tradeoff::TradeoffArgs),
    /// URDF robots: the base pose along a joint path (zero momentum, SO(3) × R³ integration)
    BaseMotion(cmd::base_motion::BaseMotionArgs),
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
    output::install_interrupt_cleanup();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version go to stdout, usage errors to stderr; a failed write of either
        // is an error like any other.
        Err(e) => {
            return match e.print() {
                Err(io) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                    fail(&anyhow::anyhow!("cannot write to standard output: {io}"))
                }
                _ if e.use_stderr() => ExitCode::from(2),
                _ => ExitCode::SUCCESS,
            };
        }
    };
    let result = match &cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Ik(a) => cmd::ik::run(a),
        Command::BestAttitude(a) => cmd::best_attitude::run(a),
        Command::NoQsmRegion(a) => cmd::no_qsm_region::run(a),
        Command::Surface(a) => cmd::surface::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::FeasibleAttitudes(a) => cmd::feasible_attitudes::run(a),
        Command::Study(a) => cmd::study::run(a),
        Command::Tradeoff(a) => cmd::tradeoff::run(a),
        Command::BaseMotion(a) => cmd::base_motion::run(a),
        Command::Export(a) => cmd::export::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    }
}

/// `error: …` on stderr (a failing stderr cannot be reported anywhere), exit 2.
fn fail(e: &anyhow::Error) -> ExitCode {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "error: {e:#}");
    ExitCode::from(2)
}
