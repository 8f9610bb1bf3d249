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
//! # task = "position": no attitude profile, no waypoint attitude_deg (the attitude is free)
//!
//! [method]                   # [qsm; dls for robots other than three links on the pose task]
//! name = "qsm"               # none | dls | qsm | lookahead | timescale | fixedbase | nullspace
//!                            # (parameters default to the paper's; nullspace: gain, threshold,
//!                            # always)
//! threshold = 0.05
//! time_scaling = "rate_optimal"  # qsm reconfigurations: rate_optimal | uniform
//! ```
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
//! "#;
//! let scenario = ffsr_io::scenario_file::from_toml_str(text)?;
//! assert_eq!(scenario, Scenario::paper("qsm").unwrap());
//! let e = ffsr_io::scenario_file::from_toml_str(&text.replace("name = \"qsm\"", "name = \"dls\"\ngrid_step_deg = 1"));
//! assert!(e.unwrap_err().to_string().starts_with("method.grid_step_deg is not a parameter"));
//! # Ok::<(), ffsr::Error>(())
//! ```

use crate::robot_file::{PRESETS, RobotFile, preset};
use ffsr::error::{Error, show_number};
use ffsr::kinematics::{Pose, State};
use ffsr::model::Robot;
use ffsr::path::{DesiredPath, Interpolation, Trapezoid, Waypoint};
use ffsr::planner::{Integrator, Limits, Method, PlanOptions, Scenario, TimeScaling};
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
    gain: Option<f64>,
    always: Option<bool>,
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
    mut resolve_robot: impl FnMut(&str) -> Result<Robot, E>,
) -> Result<Scenario, E> {
    let file: ScenarioFile =
        toml::from_str(text).map_err(|e| Error::Parse { message: e.to_string() })?;
    let robot = match &file.robot {
        Some(toml::Value::String(name)) if preset(name).is_none() => resolve_robot(name)?,
        other => robot_of(other.as_ref())?,
    };
    Ok(build(&file, robot)?)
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
fn robot_of(value: Option<&toml::Value>) -> Result<Robot, Error> {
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
fn build(file: &ScenarioFile, robot: Robot) -> Result<Scenario, Error> {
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

    let path = parse_path(&file.path, robot.pose(&initial), task)?;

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
    // Without a `[method]` table: the paper's qsm, or for other robots and tasks (where qsm
    // does not apply) dls, which plans every robot.
    let default = if robot.dof() == 3 && task == Task::Pose { "qsm" } else { "dls" };
    let method = match &file.method {
        None => Method::paper(default).expect("a method name"),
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

/// The `[path]` table from the initial pose `start`. For [`Task::Position`] the attitude is
/// not prescribed: no `path.attitude`, no waypoint `attitude_deg`; the path keeps `start`'s
/// attitude (a constant the position task ignores).
fn parse_path(p: &PathFile, start: Pose, task: Task) -> Result<DesiredPath, Error> {
    let any_profile = p.attitude.is_some() || p.x.is_some() || p.y.is_some();
    let free_attitude = task == Task::Position;
    if free_attitude && p.attitude.is_some() {
        return Err(invalid(
            "path.attitude",
            "is not part of task = \"position\" (the end-effector attitude is free)".into(),
        ));
    }
    let missing = |field: &str| invalid(field, "is missing".into());
    match (&p.waypoints, any_profile) {
        (Some(_), true) => Err(Error::InvalidArgument {
            what: "path: give either trapezoid profiles (attitude, x, y) or waypoints, not both"
                .into(),
        }),
        (None, false) => Err(Error::InvalidArgument {
            what: "path: give trapezoid profiles (path.attitude, path.x, path.y) or path.waypoints"
                .into(),
        }),
        (None, true) => {
            if p.interpolation.is_some() {
                return Err(invalid("path.interpolation", "applies to waypoints only".into()));
            }
            let x = p.x.as_ref().ok_or_else(|| missing("path.x"))?;
            let y = p.y.as_ref().ok_or_else(|| missing("path.y"))?;
            let attitude = if free_attitude {
                // A still attitude over the position profiles' time.
                Trapezoid { rate: 0.0, ramp: 0.0, duration: x.duration.max(y.duration) }
            } else {
                let a = p.attitude.as_ref().ok_or_else(|| missing("path.attitude"))?;
                let rate = within(a.rate_deg_s, MAX_ANGLE_DEG, "°/s", "path.attitude.rate_deg_s")?;
                Trapezoid { rate: rate.to_radians(), ramp: a.ramp, duration: a.duration }
            };
            let speed = |v: f64, f: &str| within(v, MAX_POSITION_M, "m/s", f);
            let profiles = [
                attitude,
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
            DesiredPath::trapezoid(start, profiles)
        }
        (Some(w), false) => {
            let interp = match p.interpolation.as_deref() {
                None | Some("cubic") => Interpolation::Cubic,
                Some("linear") => Interpolation::Linear,
                Some(other) => {
                    return Err(Error::InvalidArgument {
                        what: format!(
                            "path.interpolation: unknown '{other}' (expected cubic or linear)"
                        ),
                    });
                }
            };
            let mut knots = Vec::with_capacity(w.len());
            for (i, k) in w.iter().enumerate() {
                let f = |name: &str| format!("path.waypoints[{}].{name}", i + 1);
                let attitude = match (k.attitude_deg, free_attitude) {
                    (Some(_), true) => {
                        return Err(invalid(
                            &f("attitude_deg"),
                            "is not part of task = \"position\" (the end-effector attitude is \
                             free)"
                                .into(),
                        ));
                    }
                    (None, true) => start.attitude,
                    (Some(v), false) => angle_deg(v, &f("attitude_deg"))?.to_radians(),
                    (None, false) => return Err(missing(&f("attitude_deg"))),
                };
                knots.push(Waypoint {
                    time: finite(k.t, &f("t"))?,
                    pose: Pose::new(
                        attitude,
                        within(k.x, MAX_POSITION_M, "m", &f("x"))?,
                        within(k.y, MAX_POSITION_M, "m", &f("y"))?,
                    ),
                });
            }
            DesiredPath::waypoints(start, &knots, interp)
        }
    }
}

/// The `[method]` table: the paper's method of that name with the given parameters, checked
/// by [`Method::validate`] with its messages naming the file's fields (`grid_step_deg` for the
/// library's `grid_step`: the file's angles are degrees).
fn parse_method(m: &MethodFile) -> Result<Method, Error> {
    let mut method = Method::paper(&m.name).ok_or_else(|| Error::InvalidArgument {
        what: format!(
            "method.name: unknown method '{}' (expected {})",
            m.name,
            Method::NAMES.join(", ")
        ),
    })?;
    // Parameters given but not used by this method are mistakes, not silently ignored.
    let given: [(&str, bool); 14] = [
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
        assert_eq!(from_toml_str(PAPER).unwrap(), Scenario::paper("qsm").unwrap());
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
        let e = terr(format!("{}{}{LINE}", rods(4), joints(4)));
        assert_eq!(e, "path.attitude is missing");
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
}
