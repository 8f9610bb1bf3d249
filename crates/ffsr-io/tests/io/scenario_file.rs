//! The CLI's example scenario files read from Rust: the file-format reader
//! gives the built-in scenarios for the files that describe them, and every planar example
//! loads and validates with its robot file resolved beside it.

use ffsr::planner::{Method, Scenario};
use ffsr_io::robot_file;
use ffsr_io::scenario_file;
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Reads `examples/NAME` with robot files resolved relative to `examples/`.
fn load(name: &str) -> Result<Scenario, ffsr::Error> {
    let text = std::fs::read_to_string(examples().join(name)).unwrap();
    scenario_file::from_toml_str_with(&text, |robot: &str| {
        robot_file::from_toml_str(&std::fs::read_to_string(examples().join(robot)).unwrap())
    })
}

#[test]
fn the_paper_examples_are_the_built_in_scenarios() {
    assert_eq!(load("paper.toml").unwrap(), Scenario::paper("qsm").unwrap());
    assert_eq!(load("paper-smooth.toml").unwrap(), Scenario::paper_smooth("qsm").unwrap());
    // Without a robot file, the resolver-free reader gives the same.
    let text = std::fs::read_to_string(examples().join("paper.toml")).unwrap();
    assert_eq!(scenario_file::from_toml_str(&text).unwrap(), Scenario::paper("qsm").unwrap());
}

#[test]
fn every_planar_example_loads() {
    let ranged = load("paper-joint-range.toml").unwrap();
    assert!(ranged.robot.joint_ranges()[0].is_some());
    assert_eq!(ranged.initial, Scenario::paper_initial_state());
    let small = load("smallsat-paperpath.toml").unwrap();
    assert_eq!(small.robot.name(), Some("smallsat-150"));
    let file = robot_file::from_toml_str(
        &std::fs::read_to_string(examples().join("smallsat.toml")).unwrap(),
    )
    .unwrap();
    assert_eq!(small.robot, file);
    assert!(matches!(small.method, Method::Qsm(_) | Method::Lookahead(_) | Method::Dls(_)));
    // The resolver-free reader says what it cannot do.
    let text = std::fs::read_to_string(examples().join("smallsat-paperpath.toml")).unwrap();
    let e = scenario_file::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("'smallsat.toml' is not a built-in robot"), "{e}");
}
