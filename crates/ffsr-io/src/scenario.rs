//! The scenario file (TOML) of `ffsr plan`, and the built-in `paper` and `paper-smooth`
//! scenarios. The format and its reader are [`crate::scenario_file`]'s, so a Rust user reads the same
//! files; this module adds the files themselves
//! (robot files relative to the scenario, the built-in names).

use crate::robot::{PRESETS, parse_robot, read_input_file, read_input_file_within};
use anyhow::{Context, Result};
use ffsr::Robot;
use ffsr::planner::{Integrator, Scenario};
use std::path::Path;

/// The built-in scenario names: `paper` (the paper's Section 6 study, its settings) and
/// `paper-smooth` (the same with `joint_accel_deg_s2 = 100`, `excursion_m = 1`,
/// `excursion_deg = 10`; examples/paper-smooth.toml).
pub const BUILT_IN: &[&str] = &["paper", "paper-smooth"];

/// A built-in scenario by name (qsm).
pub fn built_in(name: &str) -> Option<Scenario> {
    match name {
        "paper" => Scenario::paper("qsm"),
        "paper-smooth" => Scenario::paper_smooth("qsm"),
        _ => None,
    }
}

/// `--scenario` argument: a built-in name (exactly one of [`BUILT_IN`]; `paper` is also the
/// default) or else a file path. Built-in names win, so a stray file or folder called `paper`
/// in the working directory changes nothing; such a file is read as `./paper`.
///
/// A file is a planar robot of any length with its task ([`Scenario::task`], `task = "pose"`
/// or `"position"`); the built-in scenarios are the pose task.
pub fn load_scenario(arg: Option<&str>) -> Result<Scenario> {
    let arg = arg.unwrap_or("paper");
    if let Some(s) = built_in(arg) {
        return Ok(s);
    }
    let path = Path::new(arg);
    let text = read_input_file(path, "scenario file").with_context(|| {
        format!("--scenario takes a scenario file or a built-in name ({})", BUILT_IN.join(", "))
    })?;
    parse_scenario(&text, path.parent().unwrap_or(Path::new(".")))
        .with_context(|| format!("invalid scenario file {arg}"))
}

/// Parses scenario TOML with the file-format reader ([`crate::scenario_file::from_toml_str_with`]); a robot
/// file (a `robot` name that is not built in) is read relative to `base_dir` (the rule of
/// `--robot`, so a file called `paper` beside the scenario is `./paper`).
pub fn parse_scenario(text: &str, base_dir: &Path) -> Result<Scenario> {
    let read_csv = |name: &str| -> Result<String> {
        let p = Path::new(name);
        let resolved = if p.is_relative() { base_dir.join(p) } else { p.to_path_buf() };
        let budget = crate::scenario_file::MAX_PATH_CSV_BYTES as u64;
        read_input_file_within(&resolved, "path CSV file", budget).context("path.csv")
    };
    crate::scenario_file::from_toml_str_with_files(
        text,
        robot_resolver(base_dir, "scenario"),
        read_csv,
    )
}

/// Reads the robot file of a `file` (a scenario, a study family) relative to `base_dir`, its
/// folder.
pub(crate) fn robot_resolver<'a>(
    base_dir: &'a Path,
    file: &'a str,
) -> impl FnMut(&str) -> Result<Robot> + 'a {
    move |name: &str| -> Result<Robot> {
        let p = Path::new(name);
        let resolved = if p.is_relative() { base_dir.join(p) } else { p.to_path_buf() };
        let text = read_input_file(&resolved, "robot file").with_context(|| {
            format!(
                "robot: a robot file (relative to the {file}) or a built-in name ({})",
                PRESETS.join(", ")
            )
        })?;
        parse_robot(&text, &resolved.display().to_string())
    }
}

/// `rk4` or `euler`.
pub fn parse_integrator(name: &str) -> Result<Integrator> {
    Ok(name.parse()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ffsr::Task;
    use ffsr::planner::{DlsOptions, Method};

    /// Every planar example file loads through the CLI (files read from disk, robot files
    /// relative to the scenario) exactly as through the library's reader with a resolver of
    /// its own.
    #[test]
    fn example_files_load_identically_through_the_library() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        for name in ["paper", "paper-smooth", "paper-joint-range", "smallsat-paperpath"] {
            let path = dir.join(format!("{name}.toml"));
            let cli = load_scenario(Some(path.to_str().unwrap())).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            let lib = crate::scenario_file::from_toml_str_with(&text, |robot: &str| {
                crate::robot_file::from_toml_str(&std::fs::read_to_string(dir.join(robot)).unwrap())
            })
            .unwrap();
            assert_eq!(cli, lib, "{name}");
        }
    }

    /// The planar examples of other lengths load through the CLI as through the library,
    /// with their tasks.
    #[test]
    fn examples_of_other_lengths_load_with_their_task() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        for (name, links, task) in
            [("planar4_line", 4, Task::Pose), ("planar2_position", 2, Task::Position)]
        {
            let path = dir.join(format!("{name}.toml"));
            let cli = load_scenario(Some(path.to_str().unwrap())).unwrap();
            assert_eq!((cli.robot.dof(), cli.task), (links, task), "{name}");
            let text = std::fs::read_to_string(&path).unwrap();
            let lib = crate::scenario_file::from_toml_str_with(&text, |robot: &str| {
                crate::robot_file::from_toml_str(&std::fs::read_to_string(dir.join(robot)).unwrap())
            })
            .unwrap();
            assert_eq!(cli, lib, "{name}");
        }
        let s = load_scenario(Some(dir.join("planar2_position.toml").to_str().unwrap())).unwrap();
        assert_eq!(s.task, Task::Position);
    }

    const EXAMPLE: &str = include_str!("../../../examples/paper.toml");

    #[test]
    fn example_file_equals_the_built_in_paper_scenario() {
        let s = parse_scenario(EXAMPLE, Path::new(".")).unwrap();
        assert_eq!(s, Scenario::paper("qsm").unwrap());
        assert_eq!(load_scenario(Some("paper")).unwrap(), s);
    }

    #[test]
    fn example_file_equals_the_built_in_paper_smooth_scenario() {
        let text = include_str!("../../../examples/paper-smooth.toml");
        let s = parse_scenario(text, Path::new(".")).unwrap();
        assert_eq!(s, Scenario::paper_smooth("qsm").unwrap());
        assert_eq!(load_scenario(Some("paper-smooth")).unwrap(), s);
        // The paper's settings with three limits added, nothing else.
        let mut paper = Scenario::paper("qsm").unwrap();
        assert_ne!(paper, s);
        paper.options.limits = s.options.limits;
        assert_eq!(paper, s);
    }

    fn err(text: &str) -> String {
        format!("{:#}", parse_scenario(text, Path::new(".")).unwrap_err())
    }

    #[test]
    fn bad_scenarios_name_the_field() {
        let with = |from: &str, to: &str| {
            assert!(EXAMPLE.contains(from), "{from}");
            EXAMPLE.replacen(from, to, 1)
        };
        let e = err(&with("name = \"qsm\"", "name = \"magic\""));
        assert!(e.contains("unknown method 'magic'"), "{e}");
        let e = err(&with("threshold = 0.05", "threshold = 0.0"));
        assert!(e.contains("method.threshold must be a finite number > 0"), "{e}");
        let e = err(&with("threshold = 0.05", "threshold = 0.05\ncolour = 1"));
        assert!(e.contains("colour"), "{e}");
        let e = err(&with("name = \"qsm\"", "name = \"none\""));
        assert!(e.contains("method.threshold is not a parameter of method 'none'"), "{e}");
        let e = err(&with("joints_deg = [-35.0, 27.0, -5.0]", "joints_deg = [-35.0, 27.0]"));
        assert!(e.contains("initial.joints_deg needs 3 values"), "{e}");
        let e = err(&with("integrator = \"rk4\"", "integrator = \"rk5\""));
        assert!(e.contains("unknown integrator 'rk5'"), "{e}");
        let e = err(&with("ramp = 0.25", "ramp = 9.0"));
        assert!(e.contains("path.x.ramp must be in [0, duration/2]"), "{e}");
        let e = err(&with("robot = \"paper\"", "robot = \"no-such-robot\""));
        assert!(e.contains("no-such-robot"), "{e}");
        let e = err(&with("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = -5.0"));
        assert!(e.contains("max_joint_rate_deg_s must be a finite number > 0"), "{e}");
    }

    #[test]
    fn limits_table() {
        let with = |limits: &str| {
            EXAMPLE.replacen("max_joint_rate_deg_s = 50.0", "", 1).replacen(
                "[initial]",
                &format!("[limits]\n{limits}\n\n[initial]"),
                1,
            )
        };
        let s = parse_scenario(
            &with(
                "joint_rate_deg_s = 40\njoint_accel_deg_s2 = 100\njoint_torque_nm = [5, 6, 7]\n\
                 base_rate_deg_s = 10\nexcursion_m = 1.0\nexcursion_deg = 10",
            ),
            Path::new("."),
        )
        .unwrap();
        let l = s.options.limits;
        assert!((s.options.max_joint_rate - 40f64.to_radians()).abs() < 1e-15);
        assert!((l.joint_accel.unwrap() - 100f64.to_radians()).abs() < 1e-15);
        assert_eq!(l.joint_torque, Some([5.0, 6.0, 7.0]));
        assert!((l.base_rate.unwrap() - 10f64.to_radians()).abs() < 1e-15);
        assert_eq!(l.excursion_m, Some(1.0));
        assert!((l.excursion_rad.unwrap() - 10f64.to_radians()).abs() < 1e-15);
        let s = parse_scenario(&with("joint_torque_nm = 9"), Path::new(".")).unwrap();
        assert_eq!(s.options.limits.joint_torque, Some([9.0; 3]));
        let e = err(&with("joint_torque_nm = [1, 2]"));
        assert!(e.contains("limits.joint_torque_nm needs one value or 3"), "{e}");
        let e = err(&with("joint_accel_deg_s2 = -1"));
        assert!(e.contains("limits.joint_accel_deg_s2 must be in"), "{e}");
        let e = err(&with("excursion_deg = 400"));
        assert!(e.contains("limits.excursion_deg must be in"), "{e}");
        let e = err(&with("jerk = 1"));
        assert!(e.contains("jerk"), "{e}");
        let e =
            err(&EXAMPLE.replacen("[initial]", "[limits]\njoint_rate_deg_s = 3\n\n[initial]", 1));
        assert!(e.contains("keep one"), "{e}");
    }

    #[test]
    fn robot_file_is_relative_to_the_scenario() {
        let dir = tempfile::tempdir().unwrap();
        let robot = "[base]\nmass = 500.0\ninertia = 62.5\njoint_offset = 0.5\n\
            [[link]]\nmass = 100.0\ninertia = 200.0\nlength = 5.0\ncom = 0.5\n\
            [[link]]\nmass = 120.0\ninertia = 360.0\nlength = 6.0\ncom = 0.5\n\
            [[link]]\nmass = 150.0\ninertia = 612.5\nlength = 7.0\ncom = 0.5\n";
        std::fs::write(dir.path().join("arm.toml"), robot).unwrap();
        let text = EXAMPLE.replace("robot = \"paper\"", "robot = \"arm.toml\"");
        let s = parse_scenario(&text, dir.path()).unwrap();
        assert_eq!(s.robot.links()[0].inertia, 200.0);
        // Relative to the scenario's folder, not the working directory.
        assert!(parse_scenario(&text, Path::new("/nonexistent")).is_err());
    }

    #[test]
    fn inline_robot_and_waypoints() {
        let text = r#"
integrator = "euler"
step = 0.01
[robot]
[robot.base]
mass = 500.0
inertia = 62.5
joint_offset = 0.5
[[robot.link]]
mass = 100.0
inertia = 208.33333333333334
length = 5.0
com = 0.5
[[robot.link]]
mass = 120.0
inertia = 360.0
length = 6.0
com = 0.5
[[robot.link]]
mass = 150.0
inertia = 612.5
length = 7.0
com = 0.5
[initial]
base_attitude_deg = 18.0
joints_deg = [-35.0, 27.0, -5.0]
[path]
interpolation = "linear"
waypoints = [{ t = 2.0, attitude_deg = 4.9, x = 14.1, y = 0.55 }]
[method]
name = "dls"
max_damping = [0.0, 0.01, 0.01]
"#;
        let s = parse_scenario(text, Path::new(".")).unwrap();
        assert_eq!(s.robot.virtual_lengths(), Robot::paper().virtual_lengths());
        assert_eq!(s.options.integrator, Integrator::Euler);
        assert_eq!(s.path.duration(), 2.0);
        assert_eq!(
            s.method,
            Method::Dls(DlsOptions { max_damping: [0.0, 0.01, 0.01], ..Default::default() })
        );
        let e = err(&text.replace("mass = 120.0", "mass = -120.0"));
        assert!(e.contains("link[2].mass must be in [1e-9, 1e9] kg"), "{e}");
        let e = err(&text.replace("t = 2.0", "t = -2.0"));
        assert!(e.contains("path.waypoints[1].t must be finite and greater"), "{e}");
    }
}
