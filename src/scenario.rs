//! The scenario file (TOML) of `ffsr plan`, and the built-in `paper` and `paper-smooth`
//! scenarios.
//!
//! ```toml
//! robot = "paper"            # preset, robot file (relative to this file), or a [robot] table
//! integrator = "rk4"         # rk4 | euler                       [rk4]
//! step = 0.001               # s                                 [0.001]
//! feedback_gain = 10.0       # 1/s, 0 = the paper's open loop    [10]
//! max_joint_rate_deg_s = 50  # joint-rate limit (or limits.joint_rate_deg_s) [50]
//!
//! [limits]                   # all optional; none declared = the paper's settings
//! joint_rate_deg_s = 50      # the joint-rate limit (not with max_joint_rate_deg_s)
//! joint_accel_deg_s2 = 100   # joint accelerations; set = C¹ motion
//! joint_torque_nm = 500      # one value, or one per joint: [500, 300, 100]
//! base_rate_deg_s = 10       # base rotation rate
//! excursion_m = 1.0          # end-effector distance from the trigger pose while reconfiguring
//! excursion_deg = 10         # end-effector rotation from the trigger pose while reconfiguring
//!
//! [initial]
//! base_attitude_deg = 18.0
//! joints_deg = [-35.0, 27.0, -5.0]
//!
//! [path]                     # a trapezoidal velocity profile per coordinate …
//! attitude = { rate_deg_s = -0.07, ramp = 0.35, duration = 15.0 }
//! x = { rate = -0.05, ramp = 0.25, duration = 15.0 }
//! y = { rate = 0.04, ramp = 0.20, duration = 15.0 }
//! # … or waypoints from the initial pose (τ = 0):
//! # interpolation = "cubic"  # cubic | linear
//! # waypoints = [{ t = 5.0, attitude_deg = 4.0, x = 14.0, y = 0.8 }, …]
//!
//! [method]
//! name = "qsm"               # none | dls | qsm | lookahead | timescale | fixedbase
//!                            # (parameters default to the paper's)
//! threshold = 0.05
//! time_scaling = "rate_optimal"  # qsm reconfigurations: rate_optimal | uniform
//! ```
//! Unknown keys anywhere are errors; messages name the field.

use crate::args::{MAX_ANGLE_DEG, MAX_POSITION_M, angle_deg, within};
use crate::robot_file::{PRESETS, RobotFile, parse_robot, preset, read_input_file};
use anyhow::{Context, Result, anyhow, bail};
use ffsr::State;
use ffsr::path::{DesiredPath, Interpolation, Trapezoid, Waypoint};
#[cfg(test)]
use ffsr::planner::DlsOptions;
use ffsr::planner::{Integrator, Limits, Method, PlanOptions, Scenario, TimeScaling};
use ffsr::{Pose, Robot};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    robot: Option<toml::Value>,
    integrator: Option<String>,
    step: Option<f64>,
    feedback_gain: Option<f64>,
    max_joint_rate_deg_s: Option<f64>,
    limits: Option<LimitsFile>,
    initial: InitialFile,
    path: PathFile,
    method: Option<MethodFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    joint_rate_deg_s: Option<f64>,
    joint_accel_deg_s2: Option<f64>,
    joint_torque_nm: Option<TorqueLimit>,
    base_rate_deg_s: Option<f64>,
    excursion_m: Option<f64>,
    excursion_deg: Option<f64>,
}

/// One torque limit for every joint, or one per joint.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum TorqueLimit {
    All(f64),
    PerJoint(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialFile {
    base_attitude_deg: f64,
    joints_deg: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AttitudeProfile {
    rate_deg_s: f64,
    ramp: f64,
    duration: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearProfile {
    rate: f64,
    ramp: f64,
    duration: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointFile {
    t: f64,
    attitude_deg: f64,
    x: f64,
    y: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    attitude: Option<AttitudeProfile>,
    x: Option<LinearProfile>,
    y: Option<LinearProfile>,
    interpolation: Option<String>,
    waypoints: Option<Vec<WaypointFile>>,
}

/// Every parameter of every method; which ones apply is checked per method.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MethodFile {
    name: String,
    threshold: Option<f64>,
    kappa_floor: Option<f64>,
    blowup_rate_deg_s: Option<f64>,
    max_damping: Option<Vec<f64>>,
    grid_step_deg: Option<f64>,
    harmonics: Option<i64>,
    max_reconfigurations: Option<i64>,
    rate_trigger: Option<bool>,
    time_scaling: Option<String>,
    margin: Option<f64>,
    screen_step_deg: Option<f64>,
    screen_dt: Option<f64>,
}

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

fn finite(v: f64, field: &str) -> Result<f64> {
    if !v.is_finite() {
        bail!("{field} must be a finite number, got {v}");
    }
    Ok(v)
}

fn positive(v: f64, field: &str) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{field} must be a finite number > 0, got {v}");
    }
    Ok(v)
}

/// Parses scenario TOML; relative robot file paths are resolved against `base_dir`.
pub fn parse_scenario(text: &str, base_dir: &Path) -> Result<Scenario> {
    let file: ScenarioFile = toml::from_str(text)?;
    let robot = match file.robot {
        None => Robot::paper(),
        // A built-in name, else a file relative to the scenario's folder (the rule of
        // `--robot`, so a file called `paper` beside the scenario is `./paper`).
        Some(toml::Value::String(name)) => match preset(&name) {
            Some(r) => r,
            None => {
                let p = Path::new(&name);
                let resolved = if p.is_relative() { base_dir.join(p) } else { p.to_path_buf() };
                let text = read_input_file(&resolved, "robot file").with_context(|| {
                    format!(
                        "robot: a robot file (relative to the scenario) or a built-in name ({})",
                        PRESETS.join(", ")
                    )
                })?;
                parse_robot(&text, &resolved.display().to_string())?
            }
        },
        Some(v @ toml::Value::Table(_)) => {
            let rf = RobotFile::deserialize(v).map_err(|e| anyhow!("robot: {e}"))?;
            rf.into_robot().context("robot")?
        }
        Some(other) => bail!(
            "robot must be a preset name, a robot file path or a table, got {}",
            other.type_str()
        ),
    };

    let ini = &file.initial;
    angle_deg(ini.base_attitude_deg, "initial.base_attitude_deg")?;
    if ini.joints_deg.len() != robot.dof() {
        bail!(
            "initial.joints_deg needs {} values for this robot, got {}",
            robot.dof(),
            ini.joints_deg.len()
        );
    }
    for (i, v) in ini.joints_deg.iter().enumerate() {
        angle_deg(*v, &format!("initial.joints_deg[{}]", i + 1))?;
    }
    let initial = State::new(
        ini.base_attitude_deg.to_radians(),
        ini.joints_deg.iter().map(|v| v.to_radians()).collect(),
    );
    robot.check_state(&initial).context("initial")?;
    robot.check_joint_ranges(&initial, "initial.joints_deg")?;

    let path = parse_path(&file.path, robot.pose(&initial))?;

    let defaults = PlanOptions::default();
    let integrator = match file.integrator.as_deref() {
        None => defaults.integrator,
        Some(name) => parse_integrator(name).map_err(|e| anyhow!("integrator: {e}"))?,
    };
    let lf = file.limits.as_ref();
    let rate = match (file.max_joint_rate_deg_s, lf.and_then(|l| l.joint_rate_deg_s)) {
        (Some(_), Some(_)) => bail!(
            "max_joint_rate_deg_s and limits.joint_rate_deg_s both give the joint-rate limit: \
             keep one"
        ),
        (Some(v), None) => Some(positive(v, "max_joint_rate_deg_s")?),
        (None, Some(v)) => Some(positive(v, "limits.joint_rate_deg_s")?),
        (None, None) => None,
    };
    let options = PlanOptions {
        integrator,
        step: file.step.unwrap_or(defaults.step),
        feedback_gain: file.feedback_gain.unwrap_or(defaults.feedback_gain),
        max_joint_rate: rate.map_or(defaults.max_joint_rate, f64::to_radians),
        limits: match lf {
            None => Limits::none(),
            Some(l) => parse_limits(l, robot.dof())?,
        },
    };
    let method = match file.method {
        None => Method::paper("qsm").expect("qsm is a method"),
        Some(m) => parse_method(&m)?,
    };
    let scenario = Scenario { robot, initial, path, method, options };
    // Ranges and the work budget up front, so no command starts work on a bad scenario.
    scenario.validate()?;
    Ok(scenario)
}

/// The `[limits]` table in the library's units (ranges are checked by
/// [`Limits::validate`], through [`Scenario::validate`]).
fn parse_limits(l: &LimitsFile, dof: usize) -> Result<Limits> {
    let rad = |v: Option<f64>| v.map(f64::to_radians);
    let joint_torque = match &l.joint_torque_nm {
        None => None,
        Some(TorqueLimit::All(v)) => Some([*v; 3]),
        Some(TorqueLimit::PerJoint(v)) => {
            if v.len() != dof {
                bail!(
                    "limits.joint_torque_nm needs one value or {dof} (one per joint), got {}",
                    v.len()
                );
            }
            let mut t = [f64::NAN; 3];
            for (t, v) in t.iter_mut().zip(v) {
                *t = *v;
            }
            Some(t)
        }
    };
    Ok(Limits {
        joint_accel: rad(l.joint_accel_deg_s2),
        joint_torque,
        base_rate: rad(l.base_rate_deg_s),
        excursion_m: l.excursion_m,
        excursion_rad: rad(l.excursion_deg),
    })
}

/// `rk4` or `euler`.
pub fn parse_integrator(name: &str) -> Result<Integrator> {
    Ok(name.parse()?)
}

fn parse_path(p: &PathFile, start: Pose) -> Result<DesiredPath> {
    let any_profile = p.attitude.is_some() || p.x.is_some() || p.y.is_some();
    match (&p.waypoints, any_profile) {
        (Some(_), true) => {
            bail!("path: give either trapezoid profiles (attitude, x, y) or waypoints, not both")
        }
        (None, false) => {
            bail!("path: give trapezoid profiles (path.attitude, path.x, path.y) or path.waypoints")
        }
        (None, true) => {
            if p.interpolation.is_some() {
                bail!("path.interpolation applies to waypoints only");
            }
            let a = p.attitude.as_ref().ok_or_else(|| anyhow!("path.attitude is missing"))?;
            let x = p.x.as_ref().ok_or_else(|| anyhow!("path.x is missing"))?;
            let y = p.y.as_ref().ok_or_else(|| anyhow!("path.y is missing"))?;
            let rate = within(a.rate_deg_s, MAX_ANGLE_DEG, "°/s", "path.attitude.rate_deg_s")?;
            let speed = |v: f64, f: &str| within(v, MAX_POSITION_M, "m/s", f);
            let profiles = [
                Trapezoid { rate: rate.to_radians(), ramp: a.ramp, duration: a.duration },
                Trapezoid {
                    rate: speed(x.rate, "path.x.rate")?,
                    ramp: x.ramp,
                    duration: x.duration,
                },
                Trapezoid {
                    rate: speed(y.rate, "path.y.rate")?,
                    ramp: y.ramp,
                    duration: y.duration,
                },
            ];
            Ok(DesiredPath::trapezoid(start, profiles)?)
        }
        (Some(w), false) => {
            let interp = match p.interpolation.as_deref() {
                None | Some("cubic") => Interpolation::Cubic,
                Some("linear") => Interpolation::Linear,
                Some(other) => {
                    bail!("path.interpolation: unknown '{other}' (expected cubic or linear)")
                }
            };
            let mut knots = Vec::with_capacity(w.len());
            for (i, k) in w.iter().enumerate() {
                let f = |name: &str| format!("path.waypoints[{}].{name}", i + 1);
                knots.push(Waypoint {
                    time: finite(k.t, &f("t"))?,
                    pose: Pose::new(
                        angle_deg(k.attitude_deg, &f("attitude_deg"))?.to_radians(),
                        within(k.x, MAX_POSITION_M, "m", &f("x"))?,
                        within(k.y, MAX_POSITION_M, "m", &f("y"))?,
                    ),
                });
            }
            Ok(DesiredPath::waypoints(start, &knots, interp)?)
        }
    }
}

fn parse_method(m: &MethodFile) -> Result<Method> {
    let mut method = Method::paper(&m.name).ok_or_else(|| {
        anyhow!("method.name: unknown method '{}' (expected {})", m.name, Method::NAMES.join(", "))
    })?;
    // Parameters given but not used by this method are mistakes, not silently ignored.
    let given: [(&str, bool); 12] = [
        ("threshold", m.threshold.is_some()),
        ("kappa_floor", m.kappa_floor.is_some()),
        ("blowup_rate_deg_s", m.blowup_rate_deg_s.is_some()),
        ("max_damping", m.max_damping.is_some()),
        ("grid_step_deg", m.grid_step_deg.is_some()),
        ("harmonics", m.harmonics.is_some()),
        ("max_reconfigurations", m.max_reconfigurations.is_some()),
        ("rate_trigger", m.rate_trigger.is_some()),
        ("time_scaling", m.time_scaling.is_some()),
        ("margin", m.margin.is_some()),
        ("screen_step_deg", m.screen_step_deg.is_some()),
        ("screen_dt", m.screen_dt.is_some()),
    ];
    let allowed: &[&str] = match &method {
        Method::None(_) => &["kappa_floor", "blowup_rate_deg_s"],
        Method::Dls(_) => &["threshold", "max_damping"],
        Method::Qsm(_) => &[
            "threshold",
            "grid_step_deg",
            "harmonics",
            "max_reconfigurations",
            "rate_trigger",
            "time_scaling",
        ],
        Method::Lookahead(_) => &[
            "threshold",
            "margin",
            "screen_step_deg",
            "screen_dt",
            "harmonics",
            "max_reconfigurations",
            "time_scaling",
        ],
        Method::Timescale(_) => &["kappa_floor"],
        Method::FixedBase => &[],
    };
    for (key, present) in given {
        if present && !allowed.contains(&key) {
            let list = if allowed.is_empty() { "none".to_string() } else { allowed.join(", ") };
            bail!(
                "method.{key} is not a parameter of method '{}' (its parameters: {list})",
                m.name,
            );
        }
    }
    let scaling = |v: &str| -> Result<TimeScaling> {
        match v {
            "uniform" => Ok(TimeScaling::Uniform),
            "rate_optimal" => Ok(TimeScaling::RateOptimal),
            other => {
                bail!("method.time_scaling: unknown '{other}' (expected uniform or rate_optimal)")
            }
        }
    };
    // TOML integers are i64; the range itself is the library's to check.
    let count = |v: i64, field: &str| -> Result<usize> {
        usize::try_from(v)
            .map_err(|_| anyhow!("method.{field} must be a whole number >= 0, got {v}"))
    };
    match &mut method {
        Method::None(o) => {
            if let Some(v) = m.kappa_floor {
                o.kappa_floor = v;
            }
            if let Some(v) = m.blowup_rate_deg_s {
                o.blowup_rate = v.to_radians();
            }
        }
        Method::Dls(o) => {
            if let Some(v) = m.threshold {
                o.threshold = v;
            }
            if let Some(v) = &m.max_damping {
                o.max_damping = v.as_slice().try_into().map_err(|_| {
                    anyhow!(
                        "method.max_damping needs 3 values (λ²_m for φ_e, x, y), got {}",
                        v.len()
                    )
                })?;
            }
        }
        Method::Qsm(o) => {
            if let Some(v) = m.threshold {
                o.threshold = v;
            }
            if let Some(v) = m.grid_step_deg {
                o.grid_step = v.to_radians();
            }
            if let Some(v) = m.harmonics {
                o.harmonics = Some(count(v, "harmonics")?);
            }
            if let Some(v) = m.max_reconfigurations {
                o.max_reconfigurations = count(v, "max_reconfigurations")?;
            }
            if let Some(v) = m.rate_trigger {
                o.rate_trigger = v;
            }
            if let Some(v) = &m.time_scaling {
                o.time_scaling = scaling(v)?;
            }
        }
        Method::Lookahead(o) => {
            if let Some(v) = m.threshold {
                o.threshold = v;
            }
            if let Some(v) = m.margin {
                o.margin = v;
            }
            if let Some(v) = m.screen_step_deg {
                o.screen_step = v.to_radians();
            }
            if let Some(v) = m.screen_dt {
                o.screen_dt = v;
            }
            if let Some(v) = m.harmonics {
                o.harmonics = Some(count(v, "harmonics")?);
            }
            if let Some(v) = m.max_reconfigurations {
                o.max_reconfigurations = count(v, "max_reconfigurations")?;
            }
            if let Some(v) = &m.time_scaling {
                o.time_scaling = scaling(v)?;
            }
        }
        Method::Timescale(o) => {
            if let Some(v) = m.kappa_floor {
                o.kappa_floor = v;
            }
        }
        Method::FixedBase => {}
    }
    // The library's validation (one place), its messages naming the file's fields: the
    // library's angles are radians, the file's degrees (the library reports them in degrees).
    method.validate().map_err(|e| match e {
        ffsr::Error::InvalidParameter { field, message } => {
            let key = field.strip_prefix("method.").unwrap_or(&field);
            let key = match key {
                "blowup_rate" => "blowup_rate_deg_s",
                "grid_step" => "grid_step_deg",
                "screen_step" => "screen_step_deg",
                k => k,
            };
            anyhow!("method.{key} {message}")
        }
        e => e.into(),
    })?;
    Ok(method)
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../examples/paper.toml");

    #[test]
    fn example_file_equals_the_built_in_paper_scenario() {
        let s = parse_scenario(EXAMPLE, Path::new(".")).unwrap();
        assert_eq!(s, Scenario::paper("qsm").unwrap());
        assert_eq!(load_scenario(Some("paper")).unwrap(), s);
    }

    #[test]
    fn example_file_equals_the_built_in_paper_smooth_scenario() {
        let text = include_str!("../examples/paper-smooth.toml");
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
