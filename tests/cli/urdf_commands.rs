//! Every command of `ffsr --help` given a URDF robot (tests/data/ur5_on_satellite.urdf, or the
//! scenario examples/ur5_satellite.toml for the commands that read a scenario): a result, or
//! a refusal that says the command is for planar three-link robots and names the command to
//! use instead — never a TOML parse error about a file that is not TOML.

use super::common::{BIN, data, example, ffsr_within};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// The subcommands `ffsr --help` lists (without `help`).
fn listed_commands() -> Vec<String> {
    let o = Command::new(BIN).arg("--help").output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let section = text.split("Commands:").nth(1).expect("a Commands section");
    let section = section.split("\n\n").next().unwrap();
    section
        .lines()
        .filter(|l| l.starts_with("  ") && !l.starts_with("   "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// How the command takes a URDF robot: the arguments besides the robot or scenario, and
/// whether it answers with a result. `None`: a command this test does not know yet (it fails,
/// so a new command is added here with its outcome).
fn case(command: &str, out: &Path) -> Option<(Vec<String>, Outcome)> {
    let out = |name: &str| out.join(name).to_string_lossy().into_owned();
    let robot = ["--robot".to_string(), data("ur5_on_satellite.urdf")];
    let scenario = ["--scenario".to_string(), example("ur5_satellite.toml")];
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let (mut args, extra, outcome) = match command {
        "eval" => (robot.to_vec(), vec![], Outcome::Result),
        "base-motion" => {
            (robot.to_vec(), s(&["--joint-path", &example("ur5_joint_loop.csv")]), Outcome::Result)
        }
        "export" => {
            (robot.to_vec(), s(&["--format", "mjcf", "--out", &out("x.xml")]), Outcome::Result)
        }
        "plan" => {
            (scenario.to_vec(), s(&["--step", "0.05", "--out", &out("plan")]), Outcome::Result)
        }
        "ik" => (robot.to_vec(), s(&["--pose", "0,1,1", "--base-attitude", "0"]), Outcome::Refusal),
        "best-attitude" => (robot.to_vec(), s(&["--pose", "0,1,1"]), Outcome::Refusal),
        "surface" => (robot.to_vec(), s(&["--out", &out("surface")]), Outcome::Refusal),
        "no-qsm-region" => (robot.to_vec(), s(&["--out", &out("region")]), Outcome::Refusal),
        "feasible-attitudes" => (scenario.to_vec(), s(&["--out", &out("f")]), Outcome::Refusal),
        "tradeoff" => (scenario.to_vec(), s(&["--out", &out("t")]), Outcome::Refusal),
        "demo" => (scenario.to_vec(), s(&["--out", &out("demo")]), Outcome::Refusal),
        // No robot input: it plans its own random planar three-link cases.
        "study" => (vec![], vec![], Outcome::NoRobotInput),
        _ => return None,
    };
    args.extend(extra);
    args.insert(0, command.to_string());
    Some((args, outcome))
}

/// The `--out` value of a command line.
fn out_arg(args: &[String]) -> Option<&String> {
    args.iter().position(|a| a == "--out").map(|i| &args[i + 1])
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Outcome {
    Result,
    Refusal,
    NoRobotInput,
}

#[test]
fn every_command_answers_a_urdf_robot_with_a_result_or_its_scope() {
    let dir = tempfile::tempdir().unwrap();
    let commands = listed_commands();
    assert!(commands.len() >= 12, "{commands:?}");
    for command in &commands {
        let (args, outcome) = case(command, dir.path())
            .unwrap_or_else(|| panic!("ffsr {command}: no URDF case in this test"));
        if outcome == Outcome::NoRobotInput {
            let o = Command::new(BIN).args([command.as_str(), "--help"]).output().unwrap();
            let help = String::from_utf8(o.stdout).unwrap();
            assert!(!help.contains("--robot") && !help.contains("--scenario"), "{help}");
            assert!(help.contains("planar three-link"), "ffsr {command} --help: {help}");
            continue;
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = ffsr_within(&refs, None, None, Duration::from_secs(120));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("TOML parse error"), "ffsr {refs:?}: {err}");
        assert!(!err.contains("panicked"), "ffsr {refs:?}: {err}");
        match outcome {
            Outcome::Result => {
                assert!(o.status.success(), "ffsr {refs:?}: {err}");
                let wrote = out_arg(&args).is_some_and(|p| Path::new(p).exists());
                assert!(!o.stdout.is_empty() || wrote, "ffsr {refs:?}: no result");
            }
            Outcome::Refusal => {
                assert_eq!(o.status.code(), Some(2), "ffsr {refs:?}: {err}");
                assert!(
                    err.starts_with(&format!(
                        "error: ffsr {command} is for planar three-link robots, and "
                    )),
                    "ffsr {refs:?}: {err}"
                );
                assert!(err.contains("URDF robot: use `ffsr "), "ffsr {refs:?}: {err}");
                // The refusal comes before any output is written.
                assert!(out_arg(&args).is_none_or(|p| !Path::new(p).exists()), "ffsr {refs:?}");
            }
            Outcome::NoRobotInput => unreachable!(),
        }
    }
}
