//! The scenario file (TOML) of `ffsr plan` for planar robots, as the CLI and the Python package
//! read it: [`from_toml_str`] (robots inline or built in) and
//! [`from_toml_str_with`] (robot files resolved by the caller, e.g. relative to the
//! scenario's folder, as the CLI does). Angles are degrees and rates °/s in the file (the
//! field names say so), radians inside.
//!
//! ```toml
//! robot = "paper"            # preset, robot file (relative to this file), or a [robot] table
//! task = "pose"              # pose (φ_e, x, y) | position (x, y)  [pose]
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
//! # (waypoint velocities: rate_deg_s, vx, vy; interpolation cubic | hermite | linear)
//! # … or an arc of the position (an attitude profile beside it is optional):
//! # arc = { centre = [13.5, 0.5], sweep_deg = 90, speed = 0.05, ramp = 1.0 }
//! # arc = { centre = [13.5, 0.5], radius = 0.6, start_angle_deg = 30, end_angle_deg = -45,
//! #         duration = 10.0, ramp = 1.0 }   # turns end − start; starts at the initial pose
//! # arc = { via = [14.0, 1.0], end = [13.6, 1.4], duration = 10.0, ramp = 1.0 }
//! # … or a CSV file of knots (t,attitude_deg,x,y[,rate_deg_s,vx,vy]; relative to this file):
//! # csv = "path.csv"
//! # A coordinate without a trapezoid profile stays still.
//! # task = "position": no attitude profile, no waypoint attitude_deg (the attitude is free)
//!
//! [method]                   # [qsm; dls for robots other than three links on the pose task]
//! name = "qsm"               # none | dls | qsm | lookahead | timescale | fixedbase | nullspace
//!                            # (parameters default to the paper's; nullspace: gain, threshold,
//!                            # always)
//! threshold = 0.05
//! time_scaling = "rate_optimal"  # qsm reconfigurations: rate_optimal | uniform
//! target = "nearest"         # qsm: nearest | max_kappa (the paper's) | lookahead   [nearest]
//! margin = 0.02              # qsm nearest/lookahead: κ ≥ κ0 + margin                [0.02]
//! ```
//! A file's qsm defaults to `target = "nearest"` (the cheapest reconfiguration that keeps the
//! margin, [`ffsr::planner::Target`]); the built-in paper scenarios
//! ([`Scenario::paper`]) keep the paper's `max_kappa`, which a file asks for by name.
//! Robots of any length are read; the task needs at least as many links
//! as it has coordinates (`pose` 3, `position` 2), and torque limits are for three-link robots.
//! [`from_toml_str`] and [`from_toml_str_with`] read either task ([`Scenario::task`]); a method that does not apply to the robot (see
//! [`ffsr::planner::plan_task`]) is an error naming `method.name`.
//!
//! Unknown keys anywhere are errors; every value is checked (ranges, the work budget
//! [`MAX_STEPS`](ffsr::planner::MAX_STEPS)) and messages name the field as written in the file
//! (`initial.joints_deg[2]`, `method.grid_step_deg`, `robot.link[2].mass`).
//!
//! ```
//! use ffsr::planner::{Method, Scenario};
//! let text = r#"
//! robot = "paper"
//! [initial]
//! base_attitude_deg = 18.0
//! joints_deg = [-35.0, 27.0, -5.0]
//! [path]
//! attitude = { rate_deg_s = -0.07, ramp = 0.35, duration = 15.0 }
//! x = { rate = -0.05, ramp = 0.25, duration = 15.0 }
//! y = { rate = 0.04, ramp = 0.20, duration = 15.0 }
//! [method]
//! name = "qsm"
//! target = "max_kappa"
//! "#;
//! let scenario = ffsr_io::scenario_file::from_toml_str(text)?;
//! assert_eq!(scenario, Scenario::paper("qsm").unwrap());
//! let e = ffsr_io::scenario_file::from_toml_str(&text.replace("name = \"qsm\"", "name = \"dls\"\ngrid_step_deg = 1"));
//! assert!(e.unwrap_err().to_string().starts_with("method.grid_step_deg is not a parameter"));
//! # Ok::<(), ffsr::Error>(())
//! ```

use crate::robot_file::{PRESETS, RobotFile, preset};
use csv::StringRecord;
use ffsr::error::{Error, show_number};
use ffsr::kinematics::{Pose, State};
use ffsr::model::Robot;
use ffsr::path::{ArcPath, DesiredPath, Interpolation, Trapezoid, Waypoint};
use ffsr::planner::{
    GENERAL_TARGET, Integrator, Limits, Method, PlanOptions, Scenario, Target, TimeScaling,
};
use ffsr::task::Task;
use serde::Deserialize;

/// Largest accepted angle in scenario files (and on the CLI's command line), degrees (±1e6°,
/// about 2800 turns: far beyond any plan, and small enough that sines and sums stay accurate).
pub const MAX_ANGLE_DEG: f64 = 1e6;
/// Largest accepted position coordinate, m (the robot's reach is at most 12 × 1e4 m).
pub const MAX_POSITION_M: f64 = 1e6;

/// `v` if it is finite and within `±limit` (`unit` for the message), else an
/// [`Error::InvalidParameter`] naming `field`.
pub fn within(v: f64, limit: f64, unit: &str, field: &str) -> Result<f64, Error> {
    if !(v.is_finite() && v.abs() <= limit) {
        return Err(Error::InvalidParameter {
            field: field.into(),
            message: format!(
                "must be a number in [-{limit:e}, {limit:e}] {unit}, got {}",
                show_number(v)
            ),
        });
    }
    Ok(v)
}

/// An angle in degrees within `±`[`MAX_ANGLE_DEG`].
pub fn angle_deg(v: f64, field: &str) -> Result<f64, Error> {
    within(v, MAX_ANGLE_DEG, "degrees", field)
}

fn invalid(field: &str, message: String) -> Error {
    Error::InvalidParameter { field: field.into(), message }
}

fn finite(v: f64, field: &str) -> Result<f64, Error> {
    if !v.is_finite() {
        return Err(invalid(field, format!("must be a finite number, got {v}")));
    }
    Ok(v)
}

fn positive(v: f64, field: &str) -> Result<f64, Error> {
    if !(v.is_finite() && v > 0.0) {
        return Err(invalid(field, format!("must be a finite number > 0, got {v}")));
    }
    Ok(v)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    robot: Option<toml::Value>,
    task: Option<String>,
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
pub(crate) struct LimitsFile {
    pub(crate) joint_rate_deg_s: Option<f64>,
    joint_accel_deg_s2: Option<f64>,
    pub(crate) joint_torque_nm: Option<TorqueLimit>,
    base_rate_deg_s: Option<f64>,
    excursion_m: Option<f64>,
    excursion_deg: Option<f64>,
}

/// One torque limit for every joint, or one per joint.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum TorqueLimit {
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
    attitude_deg: Option<f64>,
    x: f64,
    y: f64,
    rate_deg_s: Option<f64>,
    vx: Option<f64>,
    vy: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArcFile {
    centre: Option<[f64; 2]>,
    sweep_deg: Option<f64>,
    radius: Option<f64>,
    via: Option<[f64; 2]>,
    end: Option<[f64; 2]>,
    start_angle_deg: Option<f64>,
    end_angle_deg: Option<f64>,
    duration: Option<f64>,
    speed: Option<f64>,
    ramp: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    attitude: Option<AttitudeProfile>,
    x: Option<LinearProfile>,
    y: Option<LinearProfile>,
    interpolation: Option<String>,
    waypoints: Option<Vec<WaypointFile>>,
    arc: Option<ArcFile>,
    csv: Option<String>,
}

/// Largest path CSV file (`path.csv`), bytes (16 MiB).
pub const MAX_PATH_CSV_BYTES: usize = 16 << 20;
/// Most data rows of a path CSV file (`path.csv`).
pub const MAX_PATH_CSV_ROWS: usize = 200_000;
/// How far the CSV's `t = 0` row may be from the initial end-effector pose: 1e-6 m in
/// position, 1e-6° in attitude (the path starts at the initial pose).
pub const CSV_START_TOLERANCE: f64 = 1e-6;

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
    gain: Option<f64>,
    always: Option<bool>,
    target: Option<String>,
}

/// Reads a scenario from the text of a scenario file (the format above, as the CLI's
/// `ffsr plan --scenario` reads it) whose robot is inline (a `[robot]` table), a built-in
/// name ([`PRESETS`]) or absent (the paper's robot). A robot *file* needs
/// [`from_toml_str_with`], which lets the caller read it.
///
/// Errors: [`Error::Parse`] for text that is not a scenario file (TOML syntax, a missing or
/// unknown key, a wrong type), else the error of the first invalid value, naming its field.
pub fn from_toml_str(text: &str) -> Result<Scenario, Error> {
    from_toml_str_with(text, |name: &str| Err(not_built_in(name)))
}

/// [`from_toml_str`] with robot files: a `robot = "NAME"` that is not a built-in
/// name ([`PRESETS`]: built-in names win, so a file called `paper` must be written
/// `./paper`) is given to `resolve_robot`, which returns the robot (typically by reading
/// the file relative to the scenario's folder and calling [`robot_file::from_toml_str`](crate::robot_file::from_toml_str)). Its
/// error type is the result's, so a caller keeps its own errors (with `anyhow`, its
/// context); every other error is a library [`Error`] converted by `From`.
///
/// ```
/// let robot = "[base]\nmass = 500.0\ninertia = 62.5\njoint_offset = 0.5\n\
///     [[link]]\nmass = 100.0\ninertia = 200.0\nlength = 5.0\ncom = 0.5\n\
///     [[link]]\nmass = 120.0\ninertia = 360.0\nlength = 6.0\ncom = 0.5\n\
///     [[link]]\nmass = 150.0\ninertia = 612.5\nlength = 7.0\ncom = 0.5\n";
/// let text = "robot = \"arm.toml\"\n[initial]\nbase_attitude_deg = 18.0\n\
///     joints_deg = [-35.0, 27.0, -5.0]\n[path]\n\
///     attitude = { rate_deg_s = -0.07, ramp = 0.35, duration = 15.0 }\n\
///     x = { rate = -0.05, ramp = 0.25, duration = 15.0 }\n\
///     y = { rate = 0.04, ramp = 0.20, duration = 15.0 }\n";
/// let s = ffsr_io::scenario_file::from_toml_str_with(text, |name| {
///     assert_eq!(name, "arm.toml");
///     ffsr_io::robot_file::from_toml_str(robot)
/// })?;
/// assert_eq!(s.robot.links()[0].inertia, 200.0);
/// # Ok::<(), ffsr::Error>(())
/// ```
///
/// Reads either task ([`Scenario::task`], the file's `task` key) for a planar robot of any
/// length; the result is validated by [`Scenario::validate`] (which also refuses a method
/// that does not apply to the robot and task).
///
/// ```
/// use ffsr::Task;
/// let text = "task = \"position\"\n\
///     [robot]\nbase = { mass = 200.0, inertia = 30.0, joint_offset = 0.4 }\n\
///     link = [{ mass = 20.0, inertia = 6.7, length = 2.0, com = 0.5 },\
///             { mass = 15.0, inertia = 3.2, length = 1.6, com = 0.5 }]\n\
///     [initial]\nbase_attitude_deg = 0.0\njoints_deg = [30.0, -60.0]\n\
///     [path]\nx = { rate = -0.05, ramp = 0.5, duration = 5.0 }\n\
///     y = { rate = 0.02, ramp = 0.5, duration = 5.0 }\n[method]\nname = \"dls\"\n";
/// let s = ffsr_io::scenario_file::from_toml_str(text)?;
/// assert_eq!((s.task, s.robot.dof()), (Task::Position, 2));
/// # Ok::<(), ffsr::Error>(())
/// ```
pub fn from_toml_str_with<E: From<Error>>(
    text: &str,
    resolve_robot: impl FnMut(&str) -> Result<Robot, E>,
) -> Result<Scenario, E> {
    let no_csv = |name: &str| -> Result<String, E> {
        Err(invalid(
            "path.csv",
            format!("'{name}': a path CSV file needs from_toml_str_with_files to read it"),
        )
        .into())
    };
    from_toml_str_with_files(text, resolve_robot, no_csv)
}

/// [`from_toml_str_with`] with a path CSV file (`path.csv = "NAME"`), whose text `read_csv`
/// returns (the CLI reads it relative to the scenario's folder). The text is checked against
/// [`MAX_PATH_CSV_BYTES`] and [`MAX_PATH_CSV_ROWS`] before it is parsed.
pub fn from_toml_str_with_files<E: From<Error>>(
    text: &str,
    mut resolve_robot: impl FnMut(&str) -> Result<Robot, E>,
    mut read_csv: impl FnMut(&str) -> Result<String, E>,
) -> Result<Scenario, E> {
    let file: ScenarioFile =
        toml::from_str(text).map_err(|e| Error::Parse { message: e.to_string() })?;
    let robot = match &file.robot {
        Some(toml::Value::String(name)) if preset(name).is_none() => resolve_robot(name)?,
        other => robot_of(other.as_ref())?,
    };
    let csv = match &file.path.csv {
        Some(name) => Some(read_csv(name)?),
        None => None,
    };
    Ok(build(&file, robot, csv.as_deref())?)
}

fn not_built_in(name: &str) -> Error {
    invalid(
        "robot",
        format!(
            "'{name}' is not a built-in robot ({}); a robot file needs \
             scenario_file::from_toml_str_with to read it",
            PRESETS.join(", ")
        ),
    )
}

/// The robot of the file's `robot` key, except a file name: absent (the paper's), a built-in
/// name or a table.
pub(crate) fn robot_of(value: Option<&toml::Value>) -> Result<Robot, Error> {
    match value {
        None => Ok(Robot::paper()),
        Some(toml::Value::String(name)) => {
            Ok(preset(name).expect("files are resolved by the caller"))
        }
        Some(v @ toml::Value::Table(_)) => {
            let rf = RobotFile::deserialize(v.clone())
                .map_err(|e| Error::Parse { message: format!("robot: {e}") })?;
            // The robot's own field names are the table's keys: `robot.link[2].mass`.
            rf.into_robot().map_err(|e| match e {
                Error::InvalidParameter { field, message } => {
                    Error::InvalidParameter { field: format!("robot.{field}"), message }
                }
                e => Error::InvalidArgument { what: format!("robot: {e}") },
            })
        }
        Some(other) => Err(invalid(
            "robot",
            format!(
                "must be a preset name, a robot file path or a table, got {}",
                other.type_str()
            ),
        )),
    }
}

/// The scenario of a parsed file and its robot, validated ([`Scenario::validate`]).
fn build(file: &ScenarioFile, robot: Robot, csv: Option<&str>) -> Result<Scenario, Error> {
    let task = match file.task.as_deref() {
        None => Task::Pose,
        Some(name) => name.parse::<Task>()?,
    };
    task.check_links(robot.dof())?;
    let ini = &file.initial;
    angle_deg(ini.base_attitude_deg, "initial.base_attitude_deg")?;
    if ini.joints_deg.len() != robot.dof() {
        return Err(invalid(
            "initial.joints_deg",
            format!("needs {} values for this robot, got {}", robot.dof(), ini.joints_deg.len()),
        ));
    }
    for (i, v) in ini.joints_deg.iter().enumerate() {
        angle_deg(*v, &format!("initial.joints_deg[{}]", i + 1))?;
    }
    let initial = State::new(
        ini.base_attitude_deg.to_radians(),
        ini.joints_deg.iter().map(|v| v.to_radians()).collect(),
    );
    robot.check_state(&initial)?;
    robot.check_joint_ranges(&initial, "initial.joints_deg")?;

    let path = parse_path(&file.path, robot.pose(&initial), task, csv)?;

    let defaults = PlanOptions::default();
    let integrator = match file.integrator.as_deref() {
        None => defaults.integrator,
        Some(name) => name
            .parse::<Integrator>()
            .map_err(|e| Error::InvalidArgument { what: format!("integrator: {e}") })?,
    };
    let lf = file.limits.as_ref();
    let rate = match (file.max_joint_rate_deg_s, lf.and_then(|l| l.joint_rate_deg_s)) {
        (Some(_), Some(_)) => {
            return Err(Error::InvalidArgument {
                what: "max_joint_rate_deg_s and limits.joint_rate_deg_s both give the joint-rate \
                       limit: keep one"
                    .into(),
            });
        }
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
    // Without a `[method]` table: qsm (with the general target, `nearest`), or for other robots
    // and tasks (where qsm does not apply) dls, which plans every robot.
    let default = if robot.dof() == 3 && task == Task::Pose { "qsm" } else { "dls" };
    let method = match &file.method {
        None => Method::general(default).expect("a method name"),
        Some(m) => parse_method(m)?,
    };
    let scenario = Scenario { robot, task, initial, path, method, options };
    // Ranges, the work budget and whether the method applies to the robot, up front, so no
    // caller starts work on a bad scenario.
    scenario.validate()?;
    Ok(scenario)
}

/// The `[limits]` table in the library's units (ranges are checked by
/// [`Limits::validate`], through [`Scenario::validate`]).
pub(crate) fn parse_limits(l: &LimitsFile, dof: usize) -> Result<Limits, Error> {
    let rad = |v: Option<f64>| v.map(f64::to_radians);
    if l.joint_torque_nm.is_some() && dof != 3 {
        return Err(invalid(
            "limits.joint_torque_nm",
            format!(
                "applies to three-link robots (the torques of Sec. 7); this robot has {dof} links"
            ),
        ));
    }
    let joint_torque = match &l.joint_torque_nm {
        None => None,
        Some(TorqueLimit::All(v)) => Some([*v; 3]),
        Some(TorqueLimit::PerJoint(v)) => {
            if v.len() != dof {
                return Err(invalid(
                    "limits.joint_torque_nm",
                    format!("needs one value or {dof} (one per joint), got {}", v.len()),
                ));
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

/// The `[path]` table from the initial pose `start`: trapezoid profiles (a coordinate not
/// given stays still), waypoints (optional knot velocities), an arc (with an optional
/// attitude profile) or a CSV file (`csv`, its text). For [`Task::Position`] the attitude
/// is not prescribed: no `path.attitude`, no waypoint `attitude_deg`; the path keeps
/// `start`'s attitude (a constant the position task ignores).
fn parse_path(
    p: &PathFile,
    start: Pose,
    task: Task,
    csv: Option<&str>,
) -> Result<DesiredPath, Error> {
    let free_attitude = task == Task::Position;
    if free_attitude && p.attitude.is_some() {
        return Err(invalid(
            "path.attitude",
            "is not part of task = \"position\" (the end-effector attitude is free)".into(),
        ));
    }
    let forms = [
        ("trapezoid profiles (attitude, x, y)", p.x.is_some() || p.y.is_some()),
        ("waypoints", p.waypoints.is_some()),
        ("arc", p.arc.is_some()),
        ("csv", p.csv.is_some()),
    ];
    let given: Vec<&str> = forms.iter().filter(|f| f.1).map(|f| f.0).collect();
    if given.len() > 1 {
        return Err(Error::InvalidArgument {
            what: format!("path: give one of {}, not several", given.join(", ")),
        });
    }
    let only_attitude = given.is_empty() && p.attitude.is_some();
    if given.is_empty() && !only_attitude {
        return Err(Error::InvalidArgument {
            what: "path: give trapezoid profiles (path.attitude, path.x, path.y; a coordinate \
                   not given stays still), path.waypoints, path.arc or path.csv"
                .into(),
        });
    }
    let interpolation = match p.interpolation.as_deref() {
        None => Interpolation::Cubic,
        Some(name) => name.parse::<Interpolation>()?,
    };
    if p.interpolation.is_some() && p.waypoints.is_none() && p.csv.is_none() {
        return Err(invalid("path.interpolation", "applies to waypoints and csv only".into()));
    }
    let attitude_profile = |duration: f64| -> Result<Trapezoid, Error> {
        Ok(match &p.attitude {
            None => Trapezoid { rate: 0.0, ramp: 0.0, duration },
            Some(a) => {
                let rate = within(a.rate_deg_s, MAX_ANGLE_DEG, "°/s", "path.attitude.rate_deg_s")?;
                Trapezoid { rate: rate.to_radians(), ramp: a.ramp, duration: a.duration }
            }
        })
    };
    if let Some(a) = &p.arc {
        return parse_arc(a, start, &attitude_profile);
    }
    if p.attitude.is_some() && (p.waypoints.is_some() || p.csv.is_some()) {
        return Err(Error::InvalidArgument {
            what: "path.attitude: give the attitude in the waypoints or the CSV, not as a \
                   profile beside them"
                .into(),
        });
    }
    if let Some(text) = csv {
        let (knots, velocities) = parse_path_csv(text, start, task)?;
        return DesiredPath::waypoints_with_velocities(start, &knots, &velocities, interpolation);
    }
    if let Some(w) = &p.waypoints {
        return parse_waypoints(w, start, free_attitude, interpolation);
    }
    // Trapezoid profiles: the coordinates not given stay still over the longest profile.
    let speed = |v: f64, f: &str| within(v, MAX_POSITION_M, "m/s", f);
    let linear = |l: &Option<LinearProfile>, name: &str| -> Result<Option<Trapezoid>, Error> {
        l.as_ref()
            .map(|l| {
                Ok(Trapezoid {
                    rate: speed(l.rate, &format!("path.{name}.rate"))?,
                    ramp: l.ramp,
                    duration: l.duration,
                })
            })
            .transpose()
    };
    let (x, y) = (linear(&p.x, "x")?, linear(&p.y, "y")?);
    let attitude = p.attitude.as_ref().map(|_| attitude_profile(0.0)).transpose()?;
    let longest = [attitude, x, y].iter().flatten().map(|t| t.duration).fold(0.0, f64::max);
    let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: longest };
    let profiles = [attitude.unwrap_or(still), x.unwrap_or(still), y.unwrap_or(still)];
    DesiredPath::trapezoid(start, profiles)
}

/// `path.arc`: about `centre` by `sweep_deg` (radius and start angle from the start point;
/// `radius`, if given, must agree), about `centre` with `radius` from `start_angle_deg` to
/// `end_angle_deg` (the turn `end − start`, counter-clockwise when positive; the start point
/// `centre + radius·(cos, sin)(start_angle_deg)` must be the initial end-effector position), or
/// through `via` to `end`; over `duration` or at the cruise `speed` (m/s), with `ramp` (s) at
/// each end.
fn parse_arc(
    a: &ArcFile,
    start: Pose,
    attitude_profile: &dyn Fn(f64) -> Result<Trapezoid, Error>,
) -> Result<DesiredPath, Error> {
    let point = |v: [f64; 2], f: &str| -> Result<[f64; 2], Error> {
        Ok([within(v[0], MAX_POSITION_M, "m", f)?, within(v[1], MAX_POSITION_M, "m", f)?])
    };
    let from = [start.x, start.y];
    // Within 1e-6 m (relative beyond 1 m) of the initial end-effector position: the rule of
    // every form that restates the start (a CSV's t = 0 row, an arc's radius).
    let near = |d: f64, scale: f64| d < CSV_START_TOLERANCE * scale.max(1.0);
    let angles = (a.start_angle_deg, a.end_angle_deg);
    // The arc's geometry first (duration filled in below).
    let mut arc = match (a.centre, a.sweep_deg, a.via, a.end, angles) {
        (Some(c), Some(sweep), None, None, (None, None)) => {
            let centre = point(c, "path.arc.centre")?;
            let sweep = angle_deg(sweep, "path.arc.sweep_deg")?.to_radians();
            ArcPath { centre, sweep, duration: 1.0, ramp: 0.0 }
        }
        (Some(c), None, None, None, (Some(a0), Some(a1))) => {
            let centre = point(c, "path.arc.centre")?;
            let Some(r) = a.radius else {
                return Err(invalid(
                    "path.arc.radius",
                    "is missing (start_angle_deg and end_angle_deg need centre and radius)".into(),
                ));
            };
            let r =
                positive(within(r, MAX_POSITION_M, "m", "path.arc.radius")?, "path.arc.radius")?;
            let a0 = angle_deg(a0, "path.arc.start_angle_deg")?;
            let a1 = angle_deg(a1, "path.arc.end_angle_deg")?;
            if a1 == a0 {
                return Err(invalid(
                    "path.arc.end_angle_deg",
                    format!(
                        "must differ from start_angle_deg ({}°): the arc turns by end − start",
                        show_number(a0)
                    ),
                ));
            }
            let (s, c) = a0.to_radians().sin_cos();
            let at = [centre[0] + r * c, centre[1] + r * s];
            let off = (at[0] - from[0]).hypot(at[1] - from[1]);
            if !near(off, r) {
                return Err(invalid(
                    "path.arc.start_angle_deg",
                    format!(
                        "puts the arc's start at ({}, {}) m, {off:.3e} m from the initial \
                         end-effector position ({}, {}) m (the arc starts there)",
                        show_number(at[0]),
                        show_number(at[1]),
                        show_number(from[0]),
                        show_number(from[1])
                    ),
                ));
            }
            ArcPath { centre, sweep: (a1 - a0).to_radians(), duration: 1.0, ramp: 0.0 }
        }
        (None, None, Some(via), Some(end), (None, None)) => {
            if a.radius.is_some() {
                return Err(invalid(
                    "path.arc.radius",
                    "applies with centre and sweep_deg or the start and end angles".into(),
                ));
            }
            let (via, end) = (point(via, "path.arc.via")?, point(end, "path.arc.end")?);
            ArcPath::through(from, via, end, 1.0, 0.0)?
        }
        (_, _, _, _, (Some(_), None)) => {
            return Err(invalid(
                "path.arc.end_angle_deg",
                "is missing (given start_angle_deg)".into(),
            ));
        }
        (_, _, _, _, (None, Some(_))) => {
            return Err(invalid(
                "path.arc.start_angle_deg",
                "is missing (given end_angle_deg)".into(),
            ));
        }
        _ => {
            return Err(Error::InvalidArgument {
                what: "path.arc: give centre and sweep_deg, centre, radius, start_angle_deg and \
                       end_angle_deg, or via and end (the arc starts at the initial end-effector \
                       position)"
                    .into(),
            });
        }
    };
    let radius = (from[0] - arc.centre[0]).hypot(from[1] - arc.centre[1]);
    if let Some(r) = a.radius
        && !near((r - radius).abs(), radius)
    {
        return Err(invalid(
            "path.arc.radius",
            format!(
                "must be the distance of the initial end-effector position ({}, {}) m from the \
                 centre, {} m; got {}",
                show_number(from[0]),
                show_number(from[1]),
                show_number(radius),
                show_number(r)
            ),
        ));
    }
    let ramp = finite(a.ramp, "path.arc.ramp")?;
    arc.ramp = ramp;
    arc.duration = match (a.duration, a.speed) {
        (Some(d), None) => positive(d, "path.arc.duration")?,
        (None, Some(v)) => ramp + radius * arc.sweep.abs() / positive(v, "path.arc.speed")?,
        _ => {
            return Err(Error::InvalidArgument {
                what: "path.arc: give duration (s) or speed (m/s, the cruise speed), one of them"
                    .into(),
            });
        }
    };
    DesiredPath::arc(start, arc, attitude_profile(arc.duration)?)
}

/// `path.waypoints`, with their optional knot velocities.
fn parse_waypoints(
    w: &[WaypointFile],
    start: Pose,
    free_attitude: bool,
    interpolation: Interpolation,
) -> Result<DesiredPath, Error> {
    let missing = |field: &str| invalid(field, "is missing".into());
    let mut knots = Vec::with_capacity(w.len());
    let mut velocities = Vec::with_capacity(w.len());
    for (i, k) in w.iter().enumerate() {
        let f = |name: &str| format!("path.waypoints[{}].{name}", i + 1);
        let not_in_position = |name: &str| {
            invalid(
                &f(name),
                "is not part of task = \"position\" (the end-effector attitude is free)".into(),
            )
        };
        let attitude = match (k.attitude_deg, free_attitude) {
            (Some(_), true) => return Err(not_in_position("attitude_deg")),
            (None, true) => start.attitude,
            (Some(v), false) => angle_deg(v, &f("attitude_deg"))?.to_radians(),
            (None, false) => return Err(missing(&f("attitude_deg"))),
        };
        if free_attitude && k.rate_deg_s.is_some() {
            return Err(not_in_position("rate_deg_s"));
        }
        let rate = k
            .rate_deg_s
            .map(|v| within(v, MAX_ANGLE_DEG, "°/s", &f("rate_deg_s")).map(f64::to_radians))
            .transpose()?;
        let speed = |v: Option<f64>, name: &str| {
            v.map(|v| within(v, MAX_POSITION_M, "m/s", &f(name))).transpose()
        };
        velocities.push([rate, speed(k.vx, "vx")?, speed(k.vy, "vy")?]);
        knots.push(Waypoint {
            time: finite(k.t, &f("t"))?,
            pose: Pose::new(
                attitude,
                within(k.x, MAX_POSITION_M, "m", &f("x"))?,
                within(k.y, MAX_POSITION_M, "m", &f("y"))?,
            ),
        });
    }
    DesiredPath::waypoints_with_velocities(start, &knots, &velocities, interpolation)
}

/// The records of a path CSV file (planar or spatial) with their line numbers: each line's
/// fields split and unquoted by the `csv` crate (RFC 4180 quoting), whitespace around fields
/// trimmed; blank lines and comment lines (`#` first, after any indentation) skipped. A record
/// is one line (the files hold numbers: no line breaks inside quotes), so the line numbers of
/// errors are the file's own.
pub(crate) fn csv_records(
    text: &str,
) -> impl Iterator<Item = Result<(usize, StringRecord), Error>> {
    let mut builder = csv::ReaderBuilder::new();
    builder.has_headers(false).flexible(true).trim(csv::Trim::All);
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| {
            let l = l.trim();
            !l.is_empty() && !l.starts_with('#')
        })
        .map(move |(line, l)| {
            let bad = |what: String| invalid(&format!("path.csv line {line}"), what);
            let mut reader = builder.from_reader(l.as_bytes());
            let mut record = StringRecord::new();
            match reader.read_record(&mut record) {
                Ok(true) => {}
                Ok(false) => return Err(bad("holds no record".into())),
                Err(e) => return Err(bad(format!("is not CSV: {e}"))),
            }
            if reader.read_record(&mut StringRecord::new()).is_ok_and(|more| more) {
                return Err(bad("holds more than one record (a carriage return inside it)".into()));
            }
            Ok((line, record))
        })
}

/// The knots of a path CSV file and their optional velocities `(φ̇_e, ẋ, ẏ)`.
pub type CsvKnots = (Vec<Waypoint>, Vec<[Option<f64>; 3]>);

/// The knots of a path CSV file: a header naming the columns — `t,attitude_deg,x,y` for the
/// pose task, `t,x,y` for the position task, each optionally followed by the knot velocities
/// `rate_deg_s,vx,vy` (pose) or `vx,vy` (position) — then one row per knot, times
/// increasing. A first row at `t = 0` must be the initial pose (within
/// [`CSV_START_TOLERANCE`]) and is the path's start; every other row is a knot. Blank lines
/// and lines starting with `#` are skipped. Errors name the row (the file's line number) and
/// the column.
pub fn parse_path_csv(text: &str, start: Pose, task: Task) -> Result<CsvKnots, Error> {
    let field = |line: usize, column: &str| format!("path.csv line {line}, column {column}");
    if text.len() > MAX_PATH_CSV_BYTES {
        return Err(invalid(
            "path.csv",
            format!("is {} bytes; at most {MAX_PATH_CSV_BYTES} (the budget)", text.len()),
        ));
    }
    let rows = text.lines().count();
    if rows > MAX_PATH_CSV_ROWS + 1 {
        return Err(invalid(
            "path.csv",
            format!("has {rows} lines; at most {MAX_PATH_CSV_ROWS} rows and a header (the budget)"),
        ));
    }
    let mut lines = csv_records(text);
    let (pose_cols, velocity_cols): (&[&str], &[&str]) = match task {
        Task::Pose => (&["t", "attitude_deg", "x", "y"], &["rate_deg_s", "vx", "vy"]),
        Task::Position => (&["t", "x", "y"], &["vx", "vy"]),
    };
    let Some(header) = lines.next().transpose()?.map(|(_, h)| h) else {
        return Err(invalid("path.csv", "is empty (it needs a header and rows)".into()));
    };
    let names: Vec<&str> = header.iter().collect();
    let with_velocities: Vec<&str> = pose_cols.iter().chain(velocity_cols).copied().collect();
    let has_velocities = if names == pose_cols {
        false
    } else if names == with_velocities {
        true
    } else {
        return Err(invalid(
            "path.csv",
            format!(
                "line 1 must be the header {} (optionally followed by {}) for task = \"{task}\", \
                 got {}",
                pose_cols.join(","),
                velocity_cols.join(","),
                names.join(",")
            ),
        ));
    };
    let mut knots = Vec::new();
    let mut velocities = Vec::new();
    for rec in lines {
        let (line, row) = rec?;
        let cells: Vec<&str> = row.iter().collect();
        if cells.len() != names.len() {
            return Err(invalid(
                &format!("path.csv line {line}"),
                format!("has {} values; the header has {}", cells.len(), names.len()),
            ));
        }
        let mut v = Vec::with_capacity(cells.len());
        for (cell, name) in cells.iter().zip(&names) {
            let x: f64 = cell.parse().map_err(|_| {
                invalid(&field(line, name), format!("must be a number, got '{cell}'"))
            })?;
            let limit = if name.ends_with("_deg") || name.ends_with("_deg_s") {
                MAX_ANGLE_DEG
            } else {
                MAX_POSITION_M
            };
            let unit = if limit == MAX_ANGLE_DEG { "° (°/s)" } else { "m (s, m/s)" };
            v.push(within(x, limit, unit, &field(line, name))?);
        }
        let (t, pose) = match task {
            Task::Pose => (v[0], Pose::new(v[1].to_radians(), v[2], v[3])),
            Task::Position => (v[0], Pose::new(start.attitude, v[1], v[2])),
        };
        let k = pose_cols.len();
        let rates: [Option<f64>; 3] = match (task, has_velocities) {
            (_, false) => [None; 3],
            (Task::Pose, true) => [Some(v[k].to_radians()), Some(v[k + 1]), Some(v[k + 2])],
            (Task::Position, true) => [None, Some(v[k]), Some(v[k + 1])],
        };
        if t == 0.0 && knots.is_empty() {
            let off = (pose.x - start.x).hypot(pose.y - start.y);
            let turn = (pose.attitude - start.attitude).abs().to_degrees();
            if off > CSV_START_TOLERANCE || turn > CSV_START_TOLERANCE {
                return Err(invalid(
                    &format!("path.csv line {line}"),
                    format!(
                        "at t = 0 must be the initial end-effector pose (attitude {}°, x {} m, \
                         y {} m), off by {off:.3e} m, {turn:.3e}°",
                        show_number(start.attitude.to_degrees()),
                        show_number(start.x),
                        show_number(start.y)
                    ),
                ));
            }
            continue;
        }
        let prev = knots.last().map_or(0.0, |w: &Waypoint| w.time);
        if t.partial_cmp(&prev) != Some(std::cmp::Ordering::Greater) {
            return Err(invalid(
                &field(line, "t"),
                format!("must be greater than the previous row's {prev} s, got {t}"),
            ));
        }
        knots.push(Waypoint { time: t, pose });
        velocities.push(rates);
    }
    if knots.is_empty() {
        return Err(invalid("path.csv", "has no row after t = 0 (no motion)".into()));
    }
    Ok((knots, velocities))
}

/// The `[method]` table: the paper's method of that name with the given parameters, checked
/// by [`Method::validate`] with its messages naming the file's fields (`grid_step_deg` for the
/// library's `grid_step`: the file's angles are degrees).
fn parse_method(m: &MethodFile) -> Result<Method, Error> {
    let mut method = Method::general(&m.name).ok_or_else(|| Error::InvalidArgument {
        what: format!(
            "method.name: unknown method '{}' (expected {})",
            m.name,
            Method::NAMES.join(", ")
        ),
    })?;
    // Parameters given but not used by this method are mistakes, not silently ignored.
    let given: [(&str, bool); 15] = [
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
        ("gain", m.gain.is_some()),
        ("always", m.always.is_some()),
        ("target", m.target.is_some()),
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
            "target",
            "margin",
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
        Method::Nullspace(_) => &["gain", "threshold", "always"],
    };
    for (key, present) in given {
        if present && !allowed.contains(&key) {
            let list = if allowed.is_empty() { "none".to_string() } else { allowed.join(", ") };
            return Err(invalid(
                &format!("method.{key}"),
                format!("is not a parameter of method '{}' (its parameters: {list})", m.name),
            ));
        }
    }
    let scaling = |v: &str| -> Result<TimeScaling, Error> {
        match v {
            "uniform" => Ok(TimeScaling::Uniform),
            "rate_optimal" => Ok(TimeScaling::RateOptimal),
            other => Err(Error::InvalidArgument {
                what: format!(
                    "method.time_scaling: unknown '{other}' (expected uniform or rate_optimal)"
                ),
            }),
        }
    };
    // TOML integers are i64; the range itself is the library's to check.
    let count = |v: i64, field: &str| -> Result<usize, Error> {
        usize::try_from(v).map_err(|_| {
            invalid(&format!("method.{field}"), format!("must be a whole number >= 0, got {v}"))
        })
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
                    invalid(
                        "method.max_damping",
                        format!("needs 3 values (λ²_m for φ_e, x, y), got {}", v.len()),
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
            // A file's qsm weighs the cost of its targets unless it asks for the paper's rule.
            o.target = match &m.target {
                None => GENERAL_TARGET,
                Some(v) => v.parse::<Target>()?,
            };
            if let Some(v) = m.margin {
                o.margin = v;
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
        Method::Nullspace(o) => {
            if let Some(v) = m.gain {
                o.gain = v;
            }
            if let Some(v) = m.threshold {
                o.threshold = v;
            }
            if let Some(v) = m.always {
                o.always = v;
            }
        }
    }
    // The library reports these angles in degrees already; only the names differ.
    method.validate().map_err(|e| match e {
        Error::InvalidParameter { field, message } => {
            let field = match field.as_str() {
                "method.blowup_rate" => "method.blowup_rate_deg_s".into(),
                "method.grid_step" => "method.grid_step_deg".into(),
                "method.screen_step" => "method.screen_step_deg".into(),
                _ => field,
            };
            Error::InvalidParameter { field, message }
        }
        e => e,
    })?;
    Ok(method)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = "[initial]\nbase_attitude_deg = 18.0\njoints_deg = [-35.0, 27.0, -5.0]\n\
        [path]\nattitude = { rate_deg_s = -0.07, ramp = 0.35, duration = 15.0 }\n\
        x = { rate = -0.05, ramp = 0.25, duration = 15.0 }\n\
        y = { rate = 0.04, ramp = 0.20, duration = 15.0 }\n";

    fn err(text: &str) -> String {
        from_toml_str(text).unwrap_err().to_string()
    }

    #[test]
    fn defaults_are_the_paper_scenario() {
        // A file's qsm targets the cheapest configuration that keeps the margin; asked for
        // by name, the paper's max-κ target gives the built-in scenario exactly.
        let mut paper = Scenario::paper("qsm").unwrap();
        let Method::Qsm(o) = &mut paper.method else { unreachable!() };
        assert_eq!(o.target, Target::MaxKappa);
        o.target = Target::Nearest;
        assert_eq!(from_toml_str(PAPER).unwrap(), paper);
        let named = format!("{PAPER}[method]\nname = \"qsm\"\ntarget = \"max_kappa\"\n");
        assert_eq!(from_toml_str(&named).unwrap(), Scenario::paper("qsm").unwrap());
        let ahead = format!("{PAPER}[method]\nname = \"qsm\"\ntarget = \"lookahead\"\n");
        let Method::Qsm(o) = from_toml_str(&ahead).unwrap().method else { unreachable!() };
        assert_eq!((o.target, o.margin), (Target::Lookahead, 0.02));
    }

    #[test]
    fn target_errors_name_the_field_and_value() {
        let e = err(&format!("{PAPER}[method]\nname = \"qsm\"\ntarget = \"closest\"\n"));
        assert_eq!(e, "method.target must be one of max_kappa, nearest, lookahead, got 'closest'");
        let e = err(&format!("{PAPER}[method]\nname = \"dls\"\ntarget = \"nearest\"\n"));
        assert!(e.starts_with("method.target is not a parameter of method 'dls'"), "{e}");
        let e = err(&format!("{PAPER}[method]\nname = \"qsm\"\nmargin = -0.1\n"));
        assert_eq!(e, "method.margin must be a finite number >= 0, got -0.1");
    }

    #[test]
    fn method_errors_name_the_file_field() {
        let with = |method: &str| format!("{PAPER}[method]\n{method}\n");
        let e = err(&with("name = \"qsm\"\ngrid_step_deg = 90"));
        assert!(e.starts_with("method.grid_step_deg must be in ["), "{e}");
        assert!(e.ends_with("got 90°"), "{e}");
        let e = err(&with("name = \"lookahead\"\nscreen_step_deg = 0.0"));
        assert!(e.starts_with("method.screen_step_deg must be in [0.1°, 10°]"), "{e}");
        let e = err(&with("name = \"none\"\nblowup_rate_deg_s = 1e9"));
        assert!(e.starts_with("method.blowup_rate_deg_s must be at most 1e8 °/s"), "{e}");
        let e = err(&with("name = \"qsm\"\nharmonics = -3"));
        assert_eq!(e, "method.harmonics must be a whole number >= 0, got -3");
        let e = err(&with("name = \"qsm\"\nharmonics = 0"));
        assert!(e.starts_with("method.harmonics must be in [1, "), "{e}");
        let e = err(&with("name = \"dls\"\nmax_damping = [1, 2]"));
        assert!(e.starts_with("method.max_damping needs 3 values"), "{e}");
        let e = err(&with("name = \"fixedbase\"\nthreshold = 1"));
        assert!(e.contains("its parameters: none"), "{e}");
    }

    /// A robot table of `n` slender rods (inline, so no file is read).
    fn rods(n: usize) -> String {
        let mut t =
            "[robot]\nbase = { mass = 300.0, inertia = 40.0, joint_offset = 0.5 }\n".to_string();
        t += "link = [";
        for j in 0..n {
            let l = 2.0 - 0.2 * j as f64;
            t += &format!(
                "{{ mass = 20.0, inertia = {}, length = {l}, com = 0.5 }},",
                20.0 * l * l / 12.0
            );
        }
        t + "]\n"
    }

    fn joints(n: usize) -> String {
        let v: Vec<String> = (0..n).map(|j| format!("{}", 20.0 + 10.0 * j as f64)).collect();
        format!("[initial]\nbase_attitude_deg = 0.0\njoints_deg = [{}]\n", v.join(", "))
    }

    const LINE: &str = "[path]\nx = { rate = -0.05, ramp = 0.5, duration = 4.0 }\n\
        y = { rate = 0.02, ramp = 0.5, duration = 4.0 }\n";
    const TURN: &str = "attitude = { rate_deg_s = 1.0, ramp = 0.5, duration = 4.0 }\n";

    #[test]
    fn robots_of_any_length_are_read_per_task() {
        for n in [3, 4, 6] {
            let text = format!("{}{}{LINE}{TURN}[method]\nname = \"dls\"\n", rods(n), joints(n));
            let read = from_toml_str(&text).unwrap();
            assert_eq!((read.task, read.robot.dof()), (Task::Pose, n));
            let p = read.path.pose(4.0);
            let start = read.path.start();
            assert!((p.attitude - start.attitude - 3.5f64.to_radians()).abs() < 1e-12);
        }
        // The position task for two or more links: the attitude stays at the start's.
        for n in [2, 3, 5] {
            let text = format!("task = \"position\"\n{}{}{LINE}", rods(n), joints(n));
            let read = from_toml_str(&text).unwrap();
            assert_eq!(read.task, Task::Position);
            let path = &read.path;
            assert_eq!(path.duration(), 4.0);
            assert_eq!(path.pose(3.0).attitude, path.start().attitude);
            assert!((path.pose(4.0).x - path.start().x + 0.05 * 3.5).abs() < 1e-12);
        }
        let wp = "[path]\nwaypoints = [{ t = 2.0, x = 3.0, y = 1.0 }]\n";
        let text = format!("task = \"position\"\n{}{}{wp}", rods(2), joints(2));
        let read = from_toml_str(&text).unwrap();
        assert_eq!(read.path.pose(2.0).x, 3.0);
    }

    #[test]
    fn task_errors_name_the_field() {
        let terr = |text: String| from_toml_str(&text).unwrap_err().to_string();
        let e = terr(format!("{}{}{LINE}{TURN}", rods(2), joints(2)));
        assert!(
            e.starts_with(
                "task 'pose' has 3 coordinates and needs at least 3 links; this robot has 2"
            ),
            "{e}"
        );
        let e = terr(format!("task = \"position\"\n{}{}{LINE}", rods(1), joints(1)));
        assert!(
            e.starts_with("task 'position' has 2 coordinates and needs at least 2 links"),
            "{e}"
        );
        let e = terr(format!("task = \"twist\"\n{}{}{LINE}", rods(2), joints(2)));
        assert_eq!(e, "task must be one of pose, position, got 'twist'");
        let e = terr(format!("task = \"position\"\n{}{}{LINE}{TURN}", rods(2), joints(2)));
        assert!(e.starts_with("path.attitude is not part of task = \"position\""), "{e}");
        let wp = "[path]\nwaypoints = [{ t = 2.0, attitude_deg = 5.0, x = 3.0, y = 1.0 }]\n";
        let e = terr(format!("task = \"position\"\n{}{}{wp}", rods(2), joints(2)));
        assert!(e.starts_with("path.waypoints[1].attitude_deg is not part of task"), "{e}");
        let wp = "[path]\nwaypoints = [{ t = 2.0, x = 3.0, y = 1.0 }]\n";
        let e = terr(format!("{}{}{wp}", rods(4), joints(4)));
        assert_eq!(e, "path.waypoints[1].attitude_deg is missing");
        // Only the moving coordinates are given: the attitude stays still.
        let read = from_toml_str(&format!("{}{}{LINE}", rods(4), joints(4))).unwrap();
        let path = &read.path;
        assert_eq!(path.pose(4.0).attitude, path.start().attitude);
        let limits = "[limits]\njoint_torque_nm = 100\n";
        let e = terr(format!("{}{}{LINE}{TURN}{limits}", rods(4), joints(4)));
        assert!(e.starts_with("limits.joint_torque_nm applies to three-link robots"), "{e}");
        // The options' ranges and the step budget hold for every length.
        let e = terr(format!("step = 1e-6\n{}{}{LINE}{TURN}", rods(4), joints(4)));
        assert!(e.starts_with("step gives 4.0000e6 steps"), "{e}");
        let e = terr(format!("feedback_gain = -1.0\n{}{}{LINE}{TURN}", rods(4), joints(4)));
        assert!(e.starts_with("feedback_gain must be a number in [0, 1e6] 1/s"), "{e}");
        let e = terr(format!("max_joint_rate_deg_s = 1e9\n{}{}{LINE}{TURN}", rods(4), joints(4)));
        assert!(e.starts_with("max_joint_rate must be in [0.001, 1e6] °/s"), "{e}");
        let e = terr(format!(
            "{}{}{LINE}{TURN}[limits]\njoint_accel_deg_s2 = -1\n",
            rods(4),
            joints(4)
        ));
        assert!(e.starts_with("limits.joint_accel_deg_s2"), "{e}");
        let e = terr(format!("{}{}{LINE}{TURN}", rods(4), joints(3)));
        assert_eq!(e, "initial.joints_deg needs 4 values for this robot, got 3");
    }

    #[test]
    fn robots_inline_built_in_or_resolved() {
        let e = err(&format!("robot = \"arm.toml\"\n{PAPER}"));
        assert!(e.starts_with("robot 'arm.toml' is not a built-in robot"), "{e}");
        let e = err(&format!("robot = 3\n{PAPER}"));
        assert_eq!(e, "robot must be a preset name, a robot file path or a table, got integer");
        // A resolver's own error type comes back unchanged.
        #[derive(Debug, PartialEq)]
        enum Mine {
            NoFile(String),
            Lib(Error),
        }
        impl From<Error> for Mine {
            fn from(e: Error) -> Mine {
                Mine::Lib(e)
            }
        }
        let r = from_toml_str_with(&format!("robot = \"x.toml\"\n{PAPER}"), |n| {
            Err::<Robot, _>(Mine::NoFile(n.into()))
        });
        assert_eq!(r.unwrap_err(), Mine::NoFile("x.toml".into()));
        // Built-in names never reach the resolver.
        let r = from_toml_str_with(&format!("robot = \"paper\"\n{PAPER}"), |_| {
            Err::<Robot, _>(Mine::NoFile("called".into()))
        });
        assert!(r.is_ok());
        let r = from_toml_str_with(&format!("robot = \"paper\"\n{PAPER}x = 1\n"), |_| {
            Err::<Robot, _>(Mine::NoFile("called".into()))
        });
        assert!(matches!(r, Err(Mine::Lib(Error::Parse { .. }))), "{r:?}");
    }

    fn read_with_csv(text: &str, csv: &str) -> Result<Scenario, Error> {
        from_toml_str_with_files(
            text,
            |n: &str| Err(not_built_in(n)),
            |name| {
                assert_eq!(name, "path.csv");
                Ok(csv.to_string())
            },
        )
    }

    #[test]
    fn arcs_trapezoids_of_the_moving_coordinates_and_knot_velocities() {
        let head = "[initial]\nbase_attitude_deg = 18.0\njoints_deg = [-35.0, 27.0, -5.0]\n";
        let start = Scenario::paper("qsm").unwrap().path.start();
        // An arc about a centre, at a cruise speed: the duration is ramp + r·|sweep|/speed.
        let c = [start.x - 0.5, start.y + 0.2];
        let r = 0.5f64.hypot(0.2);
        let arc = format!(
            "{head}[path]\narc = {{ centre = [{}, {}], sweep_deg = -60, speed = 0.02, ramp = 1.0 }}\n",
            c[0], c[1]
        );
        let s = from_toml_str(&arc).unwrap();
        let d = 1.0 + r * 60f64.to_radians() / 0.02;
        assert!((s.path.duration() - d).abs() < 1e-12, "{}", s.path.duration());
        let mid = s.path.sample(d / 2.0);
        assert!((mid.1[1].hypot(mid.1[2]) - 0.02).abs() < 1e-14, "cruise speed");
        assert!(((mid.0.x - c[0]).hypot(mid.0.y - c[1]) - r).abs() < 1e-12);
        assert_eq!(mid.0.attitude, start.attitude);
        // A radius that is not the start's distance names it.
        let e = err(&arc.replace("speed = 0.02", "speed = 0.02, radius = 0.6"));
        assert!(e.starts_with("path.arc.radius must be the distance"), "{e}");
        let e = err(&arc.replace("speed = 0.02, ", "speed = 0.02, duration = 5, "));
        assert!(e.contains("give duration (s) or speed"), "{e}");
        // Three points, with a turning attitude beside the arc.
        let three = format!(
            "{head}[path]\narc = {{ via = [{}, {}], end = [{}, {}], duration = 6.0, ramp = 1.0 }}\n\
             attitude = {{ rate_deg_s = 1.0, ramp = 0.5, duration = 4.0 }}\n",
            start.x - 0.3,
            start.y + 0.4,
            start.x - 0.8,
            start.y + 0.1
        );
        let s = from_toml_str(&three).unwrap();
        let end = s.path.pose(6.0);
        assert!((end.x - (start.x - 0.8)).abs() < 1e-12 && (end.y - (start.y + 0.1)).abs() < 1e-12);
        assert!((end.attitude - start.attitude - 3.5f64.to_radians()).abs() < 1e-12);
        // Only x given: y and the attitude stay still.
        let s = from_toml_str(&format!(
            "{head}[path]\nx = {{ rate = -0.05, ramp = 0.5, duration = 4.0 }}\n"
        ))
        .unwrap();
        let p = s.path.pose(4.0);
        assert_eq!((p.y, p.attitude), (start.y, start.attitude));
        assert!((p.x - start.x + 0.05 * 3.5).abs() < 1e-12);
        // Waypoint velocities (°/s, m/s) are the path's at the knot.
        let s = from_toml_str(&format!(
            "{head}[path]\nwaypoints = [{{ t = 2.0, attitude_deg = 5.0, x = 14.0, y = 0.6, \
             rate_deg_s = 0.5, vx = -0.02 }}, {{ t = 4.0, attitude_deg = 4.0, x = 13.8, y = 0.7 }}]\n"
        ))
        .unwrap();
        let v = s.path.velocity(2.0);
        assert!((v[0] - 0.5f64.to_radians()).abs() < 1e-15 && (v[1] + 0.02).abs() < 1e-15);
        let e = err(&format!(
            "{head}[path]\ninterpolation = \"linear\"\nwaypoints = [{{ t = 2.0, attitude_deg = 5.0, \
             x = 14.0, y = 0.6, vx = 0.1 }}]\n"
        ));
        assert!(e.starts_with("path.waypoints[1].vx applies to cubic"), "{e}");
        let e = err(&format!("{three}x = {{ rate = -0.05, ramp = 0.5, duration = 4.0 }}\n"));
        assert!(e.contains("not several"), "{e}");
    }

    #[test]
    fn a_csv_path_is_read_with_its_budget_and_errors_name_line_and_column() {
        let head = "[initial]\nbase_attitude_deg = 18.0\njoints_deg = [-35.0, 27.0, -5.0]\n";
        let start = Scenario::paper("qsm").unwrap().path.start();
        let text = format!("{head}[path]\ncsv = \"path.csv\"\ninterpolation = \"hermite\"\n");
        let row = |t: f64| {
            format!(
                "{t},{},{},{}",
                start.attitude.to_degrees() - 0.1 * t,
                start.x - 0.05 * t,
                start.y + 0.02 * t * t
            )
        };
        let rows: Vec<String> = (0..=40).map(|k| row(k as f64 * 0.1)).collect();
        let csv = format!("# a comment\nt,attitude_deg,x,y\n{}\n", rows.join("\n"));
        let read = read_with_csv(&text, &csv).unwrap();
        let path = &read.path;
        assert_eq!(path.duration(), 4.0);
        // The knots are passed; between them a C¹ cubic is within O(h³) of y = 0.02 t².
        let p = path.pose(2.0);
        assert!((p.y - (start.y + 0.08)).abs() < 1e-12 && (p.x - (start.x - 0.1)).abs() < 1e-12);
        let q = path.pose(2.05);
        assert!((q.y - (start.y + 0.02 * 2.05 * 2.05)).abs() < 1e-6);
        // The velocities come from the curve: the three-point derivative of 0.02 t² is exact.
        assert!((path.velocity(2.0)[2] - 0.08).abs() < 1e-12);
        // Errors name the line and the column.
        let bad =
            csv.replace(&rows[3], &rows[3].replacen(',', ",abc,", 1).replacen(",abc,", ",x", 1));
        let e = read_with_csv(&text, &bad).unwrap_err().to_string();
        assert!(e.starts_with("path.csv line 6, column attitude_deg must be a number"), "{e}");
        let e = read_with_csv(&text, &csv.replace("t,attitude_deg", "t,phi")).unwrap_err();
        assert!(e.to_string().contains("must be the header t,attitude_deg,x,y"), "{e}");
        let shifted = csv.replace(&rows[0], &row(0.0).replacen(',', ",1", 1));
        let e = read_with_csv(&text, &shifted).unwrap_err().to_string();
        assert!(
            e.starts_with("path.csv line 3 at t = 0 must be the initial end-effector pose"),
            "{e}"
        );
        let back = csv.replace(&rows[5], &rows[5].replacen("0.5", "0.25", 1));
        let e = read_with_csv(&text, &back).unwrap_err().to_string();
        assert!(e.starts_with("path.csv line 8, column t must be greater"), "{e}");
        // The budget is checked before the rows are parsed.
        let huge = "t,attitude_deg,x,y\n".to_string() + &"1,2,3,4\n".repeat(MAX_PATH_CSV_ROWS + 1);
        let e = read_with_csv(&text, &huge).unwrap_err().to_string();
        assert!(e.contains("at most 200000 rows"), "{e}");
        // Without a reader the CSV is an error naming the field.
        let e = from_toml_str(&text).unwrap_err().to_string();
        assert!(e.starts_with("path.csv 'path.csv': a path CSV file needs"), "{e}");
    }
}
