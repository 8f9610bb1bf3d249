//! The spatial scenario file (a URDF robot: 6-D end-effector path tracking with `none`, `dls`,
//! `qsm`, `lookahead`) and the files of its plan (trajectory CSV, summary JSON, the tracking
//! figure), as `ffsr plan` and the Python
//! package read and write them.
//!
//! Scenario file (TOML; unknown keys are errors; paths relative to the scenario file):
//! ```toml
//! robot = "ur5_on_satellite.urdf"   # a URDF file (this is what selects the spatial planner)
//! ee_frame = "tool0"                # [the chain's last link]
//! step = 0.001                      # s                     [0.001]
//! feedback_gain = 10.0              # 1/s, in [0, 1e6]      [10]
//! max_joint_rate_deg_s = 50         # revolute joints, °/s  [none; URDF <limit velocity> apply]
//!
//! [limits]                          # all optional (docs/src/spatial-qsm.md#declared-limits)
//! # joint_rate_deg_s = 50           # the same as max_joint_rate_deg_s (give one)
//! joint_accel_deg_s2 = 100          # revolute joints; qsm loops then run rest to rest
//! # base_rate_deg_s = 30            # |ω0|
//! # excursion_m = 1.0               # end-effector from its trigger pose while reconfiguring
//! # excursion_deg = 10
//!
//! [initial]
//! base_orientation_wxyz = [1.0, 0.0, 0.0, 0.0]   # [identity]
//! joints_deg = [10, -60, 80, -30, 45, 20]        # prismatic joints in metres
//!
//! [path]   # waypoints from the start pose (t = 0), rest to rest; or a screw:
//! # screw = { axis_point = [0.3, 0.1, 0.0], axis = [0, 0, 1], sweep_deg = 90, advance = 0.02,
//! #           rotate = false, duration = 5.0, ramp = 1.0 }
//! # or csv = "path.csv" (t,x,y,z,qw,qx,qy,qz; a t = 0 row must be the start pose)
//! waypoints = [
//!   { t = 5.0, displacement = [0.10, 0.0, 0.05], rotation_deg = [0, 0, 20] },  # relative
//!   { t = 10.0, position = [0.4, 0.1, -0.3], orientation_wxyz = [1, 0, 0, 0] }, # absolute
//! ]
//!
//! [method]
//! name = "dls"          # none | dls | qsm | lookahead
//! threshold = 0.002     # dls: κ0
//! max_damping = 1e-4    # dls: λ²_m
//! # none: kappa_floor = 1e-6, blowup_rate_deg_s = 1e4
//! # qsm, lookahead: threshold (κ0), margin, rate_trigger, max_reconfigurations, time_scaling,
//! #   target, harmonics, quadrature_steps, newton_iterations, time_iterations, directions,
//! #   radius_step_deg, max_rotation_deg, screen_dt, screened, loops (docs/src/spatial-qsm.md)
//! ```
//! `displacement` is added to the start position; `rotation_deg` is a rotation vector
//! (degrees, world axes) applied to the start orientation. Times up to 1e6 s, coordinates up to
//! ±1e6 m, angles up to ±1e6°; the step budget is the planar one (at most 200 000 steps, no
//! longer than the path). The URDF's `<limit lower upper velocity>` are the joint ranges and
//! rate limits (docs/src/spatial-plan.md).

use crate::options::{IntegratorName, MethodName, PlanOverrides};
use crate::output::{ensure_dir, json_text, write_atomic};
use crate::scenario_file::{LimitsFile, MAX_ANGLE_DEG, parse_limits, within};
use crate::spatial::{joint_scales, load_urdf_with_limits, wxyz};
use anyhow::{Context, Result, anyhow, bail};
use ffsr::planner::{GENERAL_TARGET, Limits, Target, TimeScaling};
use ffsr::spatial::{
    JointKind, LoopOptions, MAX_WAYPOINT_POSITION_M, PosePath, PoseWaypoint, Screw,
    SpatialQsmOptions, SpatialRobot, Tracking, TrackingMethod, TrackingScenario,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpatialScenarioFile {
    robot: String,
    ee_frame: Option<String>,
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
struct InitialFile {
    base_orientation_wxyz: Option<[f64; 4]>,
    joints_deg: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    waypoints: Option<Vec<WaypointFile>>,
    screw: Option<ScrewFile>,
    csv: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScrewFile {
    axis_point: [f64; 3],
    axis: [f64; 3],
    sweep_deg: f64,
    #[serde(default)]
    advance: f64,
    #[serde(default)]
    rotate: bool,
    duration: f64,
    ramp: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointFile {
    t: f64,
    position: Option<[f64; 3]>,
    displacement: Option<[f64; 3]>,
    orientation_wxyz: Option<[f64; 4]>,
    rotation_deg: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MethodFile {
    name: String,
    threshold: Option<f64>,
    max_damping: Option<f64>,
    kappa_floor: Option<f64>,
    blowup_rate_deg_s: Option<f64>,
    // qsm and lookahead (docs/src/spatial-qsm.md).
    margin: Option<f64>,
    rate_trigger: Option<bool>,
    max_reconfigurations: Option<usize>,
    time_scaling: Option<String>,
    target: Option<String>,
    harmonics: Option<usize>,
    quadrature_steps: Option<usize>,
    newton_iterations: Option<usize>,
    time_iterations: Option<usize>,
    directions: Option<usize>,
    radius_step_deg: Option<f64>,
    max_rotation_deg: Option<f64>,
    screen_dt: Option<f64>,
    screened: Option<usize>,
    loops: Option<usize>,
}

impl MethodFile {
    /// The qsm-only fields that are set, by name.
    fn qsm_fields(&self) -> Vec<&'static str> {
        let set = [
            ("margin", self.margin.is_some()),
            ("rate_trigger", self.rate_trigger.is_some()),
            ("max_reconfigurations", self.max_reconfigurations.is_some()),
            ("time_scaling", self.time_scaling.is_some()),
            ("target", self.target.is_some()),
            ("harmonics", self.harmonics.is_some()),
            ("quadrature_steps", self.quadrature_steps.is_some()),
            ("newton_iterations", self.newton_iterations.is_some()),
            ("time_iterations", self.time_iterations.is_some()),
            ("directions", self.directions.is_some()),
            ("radius_step_deg", self.radius_step_deg.is_some()),
            ("max_rotation_deg", self.max_rotation_deg.is_some()),
            ("screen_dt", self.screen_dt.is_some()),
            ("screened", self.screened.is_some()),
            ("loops", self.loops.is_some()),
        ];
        set.into_iter().filter(|(_, on)| *on).map(|(k, _)| k).collect()
    }
}

/// The options of spatial `qsm` / `lookahead` from the `[method]` table (defaults:
/// [`SpatialQsmOptions::default`], the margin 2 % of the threshold). Ranges are checked by
/// [`SpatialQsmOptions::validate`] (errors name `method.<field>`).
fn qsm_options(f: Option<&MethodFile>, name: &str) -> Result<SpatialQsmOptions> {
    let d = SpatialQsmOptions::default();
    let Some(f) = f else {
        bail!(
            "method {name} needs its threshold κ0 in the scenario ([method] name = \"{name}\", \
             threshold = …)"
        )
    };
    if f.max_damping.is_some() || f.kappa_floor.is_some() || f.blowup_rate_deg_s.is_some() {
        bail!(
            "method.max_damping, method.kappa_floor and method.blowup_rate_deg_s do not belong to method {name}"
        );
    }
    let threshold = positive(
        f.threshold.ok_or_else(|| anyhow!("method.threshold (κ0) is required for {name}"))?,
        "method.threshold",
    )?;
    let time_scaling = match f.time_scaling.as_deref() {
        None | Some("rate_optimal") => TimeScaling::RateOptimal,
        Some("uniform") => TimeScaling::Uniform,
        Some(other) => {
            bail!("method.time_scaling: unknown '{other}' (expected uniform or rate_optimal)")
        }
    };
    let target = match f.target.as_deref() {
        None => GENERAL_TARGET,
        Some(t) => t.parse::<Target>().map_err(|_| {
            anyhow!("method.target must be one of {}, got '{t}'", Target::NAMES.join(", "))
        })?,
    };
    let solver = LoopOptions {
        harmonics: f.harmonics.unwrap_or(d.solver.harmonics),
        quadrature_steps: f.quadrature_steps.unwrap_or(d.solver.quadrature_steps),
        newton_iterations: f.newton_iterations.unwrap_or(d.solver.newton_iterations),
        time_iterations: f.time_iterations.unwrap_or(d.solver.time_iterations),
        ..d.solver
    };
    let o = SpatialQsmOptions {
        threshold,
        margin: f.margin.unwrap_or(0.02 * threshold),
        rate_trigger: f.rate_trigger.unwrap_or(d.rate_trigger),
        max_reconfigurations: f.max_reconfigurations.unwrap_or(d.max_reconfigurations),
        time_scaling,
        target,
        solver,
        directions: f.directions.unwrap_or(d.directions),
        radius_step: f.radius_step_deg.map_or(d.radius_step, f64::to_radians),
        max_rotation: f.max_rotation_deg.map_or(d.max_rotation, f64::to_radians),
        screen_dt: f.screen_dt.unwrap_or(d.screen_dt),
        screened: f.screened.unwrap_or(d.screened),
        loops: f.loops.unwrap_or(d.loops),
    };
    o.validate()?;
    Ok(o)
}

/// A loaded spatial scenario.
pub struct SpatialScenario {
    pub robot: SpatialRobot,
    /// The tracking, with the URDF `<limit>` of each joint in `tracking.limits` (the torque
    /// check uses the efforts).
    pub tracking: TrackingScenario,
}

/// Whether `--scenario ARG` is a scenario file whose `robot` is a URDF file.
pub fn is_spatial_scenario(arg: Option<&str>) -> bool {
    let Some(arg) = arg else { return false };
    // Only a small regular file is probed (a FIFO or device must not block or flood here; the
    // planar loader gives the error for those).
    let Ok(meta) = std::fs::metadata(arg) else { return false };
    if !meta.is_file() || meta.len() > 1 << 20 {
        return false;
    }
    let Ok(text) = std::fs::read_to_string(arg) else { return false };
    match toml::from_str::<toml::Value>(&text) {
        Ok(value) => value
            .get("robot")
            .and_then(|r| r.as_str())
            .is_some_and(|r| crate::spatial::is_urdf(Some(r))),
        // A file that does not parse: a top-level `robot = "….urdf"` line still makes it a
        // spatial scenario, so its TOML error comes from the spatial parser.
        Err(_) => text
            .lines()
            .take_while(|l| !l.trim_start().starts_with('['))
            .filter_map(|l| l.split_once('='))
            .filter(|(k, _)| k.trim() == "robot")
            .any(|(_, v)| {
                let v = v.split('#').next().unwrap_or("").trim().trim_matches(['"', '\'']);
                crate::spatial::is_urdf(Some(v))
            }),
    }
}

fn unit_quaternion(v: [f64; 4], field: &str) -> Result<UnitQuaternion<f64>> {
    if !v.iter().all(|x| x.is_finite()) {
        bail!("{field} must be finite numbers");
    }
    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
    if (q.norm() - 1.0).abs() > 1e-6 {
        bail!("{field} must be a unit quaternion [w, x, y, z] (norm 1), got norm {}", q.norm());
    }
    Ok(UnitQuaternion::from_quaternion(q))
}

fn positive(v: f64, field: &str) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{field} must be a finite number > 0, got {v}");
    }
    Ok(v)
}

fn is_qsm(name: &str) -> bool {
    name == "qsm" || name == "lookahead"
}

fn method(m: Option<MethodFile>, over: Option<MethodName>) -> Result<TrackingMethod> {
    let none_default = TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 1e4f64.to_radians() };
    let name = match (over, &m) {
        (Some(MethodName::None), _) => "none".to_string(),
        (Some(MethodName::Dls), _) => "dls".to_string(),
        (Some(MethodName::Qsm), _) => "qsm".to_string(),
        (Some(MethodName::Lookahead), _) => "lookahead".to_string(),
        (Some(m), _) => {
            bail!(
                "method {} is not available for URDF robots (none, dls, qsm, lookahead)",
                m.name()
            )
        }
        (None, Some(f)) => f.name.clone(),
        (None, None) => "none".to_string(),
    };
    // The file's parameters apply when it names the same method; qsm and lookahead share
    // theirs.
    let shares = |a: &str, b: &str| a == b || (is_qsm(a) && is_qsm(b));
    // `--method qsm|lookahead` over a file that names dls, or `--method dls` over one that
    // names qsm or lookahead: the threshold κ0 is the same quantity and applies (nothing else
    // of the other method's table does).
    let m = match m {
        Some(f) if (is_qsm(&name) && f.name == "dls") || (name == "dls" && is_qsm(&f.name)) => {
            Some(MethodFile { name: name.clone(), threshold: f.threshold, ..MethodFile::default() })
        }
        other => other,
    };
    let f = m.filter(|f| shares(&f.name, &name));
    if let Some(f) = &f
        && !is_qsm(&f.name)
        && let Some(field) = f.qsm_fields().first()
    {
        bail!("method.{field} belongs to methods qsm and lookahead");
    }
    match name.as_str() {
        "none" => {
            if let Some(f) = &f
                && (f.threshold.is_some() || f.max_damping.is_some())
            {
                bail!("method.threshold and method.max_damping belong to method dls");
            }
            let TrackingMethod::None { kappa_floor, blowup_rate } = none_default else {
                unreachable!()
            };
            Ok(TrackingMethod::None {
                kappa_floor: match f.as_ref().and_then(|f| f.kappa_floor) {
                    Some(v) => positive(v, "method.kappa_floor")?,
                    None => kappa_floor,
                },
                blowup_rate: match f.as_ref().and_then(|f| f.blowup_rate_deg_s) {
                    Some(v) => positive(v, "method.blowup_rate_deg_s")?.to_radians(),
                    None => blowup_rate,
                },
            })
        }
        "dls" => {
            let f = f.ok_or_else(|| {
                anyhow!("method dls needs its threshold κ0 in the scenario ([method] name = \"dls\", threshold = …)")
            })?;
            if f.kappa_floor.is_some() || f.blowup_rate_deg_s.is_some() {
                bail!("method.kappa_floor and method.blowup_rate_deg_s belong to method none");
            }
            let threshold = positive(
                f.threshold.ok_or_else(|| anyhow!("method.threshold (κ0) is required for dls"))?,
                "method.threshold",
            )?;
            let max_damping = positive(f.max_damping.unwrap_or(1e-4), "method.max_damping")?;
            Ok(TrackingMethod::Dls { threshold, max_damping })
        }
        "qsm" => Ok(TrackingMethod::Qsm(qsm_options(f.as_ref(), "qsm")?)),
        "lookahead" => Ok(TrackingMethod::Lookahead(qsm_options(f.as_ref(), "lookahead")?)),
        other => {
            bail!("method.name must be none, dls, qsm or lookahead for URDF robots, got '{other}'")
        }
    }
}

/// Parses a spatial scenario; relative paths are resolved against `base_dir`.
pub fn parse_spatial_scenario(
    text: &str,
    base_dir: &Path,
    over: Option<MethodName>,
) -> Result<SpatialScenario> {
    let file: SpatialScenarioFile = toml::from_str(text)?;
    let robot_path = base_dir.join(&file.robot);
    let (robot, limits) =
        load_urdf_with_limits(&robot_path.to_string_lossy(), file.ee_frame.as_deref())
            .context("robot")?;
    let n = robot.dof();
    if file.initial.joints_deg.len() != n {
        bail!(
            "initial.joints_deg needs {n} values for this robot ({}), got {}",
            crate::spatial::joint_names(&robot),
            file.initial.joints_deg.len()
        );
    }
    for (i, v) in file.initial.joints_deg.iter().enumerate() {
        within(*v, MAX_ANGLE_DEG, "degrees or m", &format!("initial.joints_deg[{}]", i + 1))?;
    }
    let joints: Vec<f64> =
        file.initial.joints_deg.iter().zip(joint_scales(&robot)).map(|(v, s)| v * s).collect();
    let base_orientation = match file.initial.base_orientation_wxyz {
        Some(v) => unit_quaternion(v, "initial.base_orientation_wxyz")?,
        None => UnitQuaternion::identity(),
    };
    let start = robot.kinematics(&base_orientation, &joints).context("initial")?.ee_pose;
    let path = match (&file.path.waypoints, &file.path.screw, &file.path.csv) {
        (Some(w), None, None) => PosePath::new(start, &waypoints_of(w, &start)?),
        (None, Some(sc), None) => PosePath::screw(
            start,
            Screw {
                axis_point: Vector3::from(sc.axis_point),
                axis: Vector3::from(sc.axis),
                sweep: within(sc.sweep_deg, MAX_ANGLE_DEG, "degrees", "path.screw.sweep_deg")?
                    .to_radians(),
                advance: sc.advance,
                rotate: sc.rotate,
                duration: sc.duration,
                ramp: sc.ramp,
            },
        ),
        (None, None, Some(name)) => {
            let resolved = base_dir.join(name);
            let budget = crate::scenario_file::MAX_PATH_CSV_BYTES as u64;
            let text = crate::robot::read_input_file_within(&resolved, "path CSV file", budget)
                .context("path.csv")?;
            PosePath::new(start, &pose_csv(&text, &start)?)
        }
        _ => bail!("path: give one of waypoints, screw or csv"),
    }
    .context("path")?;
    let step = file.step.unwrap_or(0.001);
    let feedback_gain = file.feedback_gain.unwrap_or(10.0);
    let method = method(file.method, over)?;
    let lf = file.limits.as_ref();
    let max_joint_rate = match (file.max_joint_rate_deg_s, lf.and_then(|l| l.joint_rate_deg_s)) {
        (Some(_), Some(_)) => bail!(
            "max_joint_rate_deg_s and limits.joint_rate_deg_s both give the joint-rate limit: \
             keep one"
        ),
        (a, b) => a.or(b).map(f64::to_radians),
    };
    let declared = match lf {
        None => Limits::none(),
        Some(l) if l.joint_torque_nm.is_some() => bail!(
            "limits.joint_torque_nm does not apply to a URDF robot: its torque limits are the \
             joints' <limit effort>"
        ),
        Some(l) => parse_limits(l, n)?,
    };
    let tracking = TrackingScenario {
        base_orientation,
        joints,
        path,
        method,
        step,
        feedback_gain,
        limits,
        max_joint_rate,
        declared,
    };
    // Everything that sizes the run, with the file's field names.
    tracking.validate(&robot)?;
    Ok(SpatialScenario { robot, tracking })
}

/// Applies a front end's overrides to a spatial scenario read with `over.method`
/// ([`parse_spatial_scenario`]) and validates the result: `ffsr plan --scenario` and the
/// Python package's `ffsr.plan` both call it, so a bad value gets one message, naming the CLI's
/// flag (`--feedback-gain`, `--step`) as the planar overrides do ([`PlanOverrides::apply`]).
pub fn apply_overrides(s: &mut SpatialScenario, over: &PlanOverrides) -> Result<()> {
    if over.integrator.is_some_and(|i| i != IntegratorName::Rk4) {
        bail!("URDF robots are integrated with rk4 (joints) and RKMK4 (base orientation) only");
    }
    if let Some(t) = over.target {
        match &mut s.tracking.method {
            TrackingMethod::Qsm(o) => o.target = t.target(),
            other => bail!("--target is an option of method qsm, not of '{}'", other.name()),
        }
    }
    if let Some(k) = over.feedback_gain {
        s.tracking.feedback_gain = k;
    }
    if let Some(h) = over.step {
        s.tracking.step = h;
    }
    // The overrides checked like the file's values, with the flag's name in the message.
    s.tracking.validate(&s.robot).map_err(|e| match e {
        ffsr::Error::InvalidParameter { field, message } if field == "feedback_gain" => {
            anyhow!("--feedback-gain {message}")
        }
        ffsr::Error::InvalidParameter { field, message } if field == "step" => {
            anyhow!("--step {message}")
        }
        e => e.into(),
    })?;
    Ok(())
}

/// The knots of a spatial path CSV file: the header `t,x,y,z,qw,qx,qy,qz` (position m, world
/// axes; orientation a unit quaternion), one row per knot, times increasing; a first row at
/// `t = 0` must be the start pose (within 1e-6 m and 1e-6 rad) and is skipped. Interpolated
/// as waypoints ([`PosePath::new`], C¹). The size and row budget are the planar CSV's;
/// errors name the line and column.
fn pose_csv(text: &str, start: &nalgebra::Isometry3<f64>) -> Result<Vec<PoseWaypoint>> {
    use crate::scenario_file::{CSV_START_TOLERANCE, MAX_PATH_CSV_ROWS};
    const HEADER: [&str; 8] = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    let rows = text.lines().count();
    if rows > MAX_PATH_CSV_ROWS + 1 {
        bail!(
            "path.csv has {rows} lines; at most {MAX_PATH_CSV_ROWS} rows and a header (the budget)"
        );
    }
    let mut lines = crate::scenario_file::csv_records(text);
    let header = lines.next().transpose()?.map(|(_, h)| h).unwrap_or_default();
    let header: Vec<&str> = header.iter().collect();
    if header != HEADER {
        bail!("path.csv must start with the header {}, got {}", HEADER.join(","), header.join(","));
    }
    let mut out: Vec<PoseWaypoint> = Vec::new();
    for rec in lines {
        let (line, row) = rec?;
        let cells: Vec<&str> = row.iter().collect();
        if cells.len() != HEADER.len() {
            bail!(
                "path.csv line {line} has {} values; the header has {}",
                cells.len(),
                HEADER.len()
            );
        }
        let mut v = [0.0; 8];
        for (k, (cell, name)) in cells.iter().zip(HEADER).enumerate() {
            v[k] = cell.parse().map_err(|_| {
                anyhow!("path.csv line {line}, column {name} must be a number, got '{cell}'")
            })?;
            within(
                v[k],
                MAX_WAYPOINT_POSITION_M,
                "m (s)",
                &format!("path.csv line {line}, column {name}"),
            )?;
        }
        let orientation =
            unit_quaternion([v[4], v[5], v[6], v[7]], &format!("path.csv line {line}, qw..qz"))?;
        let position = Vector3::new(v[1], v[2], v[3]);
        if v[0] == 0.0 && out.is_empty() {
            let off = (position - start.translation.vector).norm();
            let turn = orientation.angle_to(&start.rotation);
            if off > CSV_START_TOLERANCE || turn > CSV_START_TOLERANCE {
                bail!(
                    "path.csv line {line} at t = 0 must be the start pose (position {:?} m), off \
                     by {off:.3e} m, {turn:.3e} rad",
                    start.translation.vector.as_slice()
                );
            }
            continue;
        }
        out.push(PoseWaypoint { time: v[0], position, orientation });
    }
    Ok(out)
}

/// `path.waypoints` from the start pose.
fn waypoints_of(
    file: &[WaypointFile],
    start: &nalgebra::Isometry3<f64>,
) -> Result<Vec<PoseWaypoint>> {
    let mut waypoints = Vec::new();
    for (k, w) in file.iter().enumerate() {
        let field = format!("path.waypoints[{}]", k + 1);
        let position = match (w.position, w.displacement) {
            (Some(_), Some(_)) => bail!("{field}: give position or displacement, not both"),
            (Some(p), None) => Vector3::from(p),
            (None, d) => {
                let d = d.unwrap_or([0.0; 3]);
                for v in d {
                    within(v, MAX_WAYPOINT_POSITION_M, "m", &format!("{field}.displacement"))?;
                }
                start.translation.vector + Vector3::from(d)
            }
        };
        let orientation = match (w.orientation_wxyz, w.rotation_deg) {
            (Some(_), Some(_)) => bail!("{field}: give orientation_wxyz or rotation_deg, not both"),
            (Some(q), None) => unit_quaternion(q, &format!("{field}.orientation_wxyz"))?,
            (None, r) => {
                let r = r.unwrap_or([0.0; 3]);
                for v in r {
                    within(v, MAX_ANGLE_DEG, "degrees", &format!("{field}.rotation_deg"))?;
                }
                let r = Vector3::from(r).map(f64::to_radians);
                UnitQuaternion::from_scaled_axis(r) * start.rotation
            }
        };
        if !position.iter().all(|v| v.is_finite())
            || !orientation.coords.iter().all(|v| v.is_finite())
        {
            bail!("{field}: pose must be finite numbers");
        }
        waypoints.push(PoseWaypoint { time: w.t, position, orientation });
    }
    Ok(waypoints)
}

/// Column labels of one joint: `q{i}_deg`, `qd{i}_deg_s` (prismatic `q{i}_m`, `qd{i}_m_s`).
fn joint_columns(robot: &SpatialRobot) -> (Vec<String>, Vec<String>) {
    robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let k = i + 1;
            if j.kind == JointKind::Revolute {
                (format!("q{k}_deg"), format!("qd{k}_deg_s"))
            } else {
                (format!("q{k}_m"), format!("qd{k}_m_s"))
            }
        })
        .unzip()
}

/// trajectory.csv: one row per step, full precision; with `phases` (`qsm`, `lookahead`) the
/// path time `tau` and the `phase` (`track` / `reconfigure`) follow `t`.
pub fn trajectory_csv(
    robot: &SpatialRobot,
    plan: &Tracking,
    dynamics: Option<&ffsr::spatial::TrackingDynamics>,
    phases: bool,
) -> String {
    let (qc, qdc) = joint_columns(robot);
    let mut cols = vec!["t".to_string()];
    if phases {
        cols.extend(["tau".to_string(), "phase".to_string()]);
    }
    cols.extend(qc);
    cols.extend(qdc);
    for prefix in ["base", "ee", "desired"] {
        for c in ["x", "y", "z", "qw", "qx", "qy", "qz"] {
            cols.push(format!("{prefix}_{c}"));
        }
    }
    cols.extend(
        ["kappa", "error_position_m", "error_orientation_deg", "damping"].map(String::from),
    );
    cols.extend(crate::spatial_torques::columns(robot));
    let scales = joint_scales(robot);
    let mut out = cols.join(",");
    out.push('\n');
    for (k, r) in plan.records.iter().enumerate() {
        let _ = write!(out, "{:?}", r.t);
        if phases {
            let _ = write!(out, ",{:?},{}", r.tau, r.phase.name());
        }
        let mut num = |v: f64| {
            let _ = write!(out, ",{v:?}");
        };
        r.joints.iter().zip(&scales).for_each(|(v, s)| num(v / s));
        r.rates.iter().zip(&scales).for_each(|(v, s)| num(v / s));
        for f in [&r.base, &r.ee, &r.desired] {
            f.translation.vector.iter().for_each(|v| num(*v));
            wxyz(&f.rotation).iter().for_each(|v| num(*v));
        }
        num(r.kappa);
        num(r.error_position);
        num(r.error_orientation.to_degrees());
        num(r.damping);
        crate::spatial_torques::write_cells(&mut out, dynamics, k, robot.dof());
        out.push('\n');
    }
    out
}

fn method_json(m: &TrackingMethod) -> Value {
    match m {
        TrackingMethod::None { kappa_floor, blowup_rate } => json!({
            "name": "none", "kappa_floor": kappa_floor, "blowup_rate_deg_s": blowup_rate.to_degrees(),
        }),
        TrackingMethod::Dls { threshold, max_damping } => json!({
            "name": "dls", "threshold": threshold, "max_damping": max_damping,
        }),
        TrackingMethod::Qsm(o) | TrackingMethod::Lookahead(o) => json!({
            "name": m.name(),
            "threshold": o.threshold,
            "margin": o.margin,
            "rate_trigger": o.rate_trigger,
            "max_reconfigurations": o.max_reconfigurations,
            "time_scaling": match o.time_scaling {
                TimeScaling::RateOptimal => "rate_optimal",
                TimeScaling::Uniform => "uniform",
            },
            "target": o.target.name(),
            "harmonics": o.solver.harmonics,
            "quadrature_steps": o.solver.quadrature_steps,
            "newton_iterations": o.solver.newton_iterations,
            "time_iterations": o.solver.time_iterations,
            "directions": o.directions,
            "radius_step_deg": o.radius_step.to_degrees(),
            "max_rotation_deg": o.max_rotation.to_degrees(),
            "screen_dt": o.screen_dt,
            "screened": o.screened,
            "loops": o.loops,
        }),
    }
}

/// Whether the plan records phases or a path clock of its own (`qsm`, `lookahead`, or any
/// method under a declared acceleration limit, whose tracking runs on a slowed clock): its
/// trajectory.csv has the `tau` and `phase` columns.
pub fn has_phases(s: &TrackingScenario) -> bool {
    matches!(s.method, TrackingMethod::Qsm(_) | TrackingMethod::Lookahead(_))
        || s.declared.joint_accel.is_some()
}

/// The reconfigurations of a plan, as in the planar summary (angles in degrees).
fn reconfigurations_json(robot: &SpatialRobot, plan: &Tracking) -> Vec<Value> {
    let scales = joint_scales(robot);
    let deg = |q: &[f64]| q.iter().zip(&scales).map(|(v, s)| v / s).collect::<Vec<_>>();
    plan.reconfigurations
        .iter()
        .map(|r| {
            json!({
                "t_start": r.t_start,
                "t_end": r.t_end,
                "duration": r.duration,
                "tau": r.tau,
                "trigger": r.trigger.name(),
                "target_rotation_deg": r.rotation.map(f64::to_degrees).as_slice(),
                "target_base_orientation_wxyz": wxyz(&r.base_target),
                "reached_base_orientation_wxyz": wxyz(&r.base_end),
                "start_base_orientation_wxyz": wxyz(&r.base_start),
                "joints_start": deg(&r.joints_start),
                "joints_end": deg(&r.joints_end),
                "kappa_before": r.kappa_before,
                "kappa_after": r.kappa_after,
                "sheet_change": r.sheet_change,
                "loop_closure_error": {
                    "position_m": r.closure_position,
                    "orientation_deg": r.closure_orientation.to_degrees(),
                },
                "constraint_residual_rad": r.residual,
                "max_joint_rate_deg_s": r.max_joint_rate.to_degrees(),
                "max_excursion": {
                    "m": r.max_excursion.0,
                    "deg": r.max_excursion.1.to_degrees(),
                },
                "deficit_deg": r.deficit.to_degrees(),
                "harmonics": r.harmonics,
                "fiber_points": r.fiber_points,
                "candidates": r.candidates,
                "screened": r.screened,
                "clear": r.clear,
                "future_clear": r.future_clear,
            })
        })
        .collect()
}

/// summary.json: the keys of the planar plan that apply here.
pub fn summary_json(label: &str, s: &SpatialScenario, plan: &Tracking) -> Value {
    let t = &s.tracking;
    let last = plan.records.last();
    let total = last.map_or(0.0, |r| r.t);
    // Joint rates in interface units: the largest over revolute joints in °/s.
    let scales = joint_scales(&s.robot);
    let max_rate_deg = plan
        .records
        .iter()
        .flat_map(|r| {
            r.rates.iter().zip(&scales).filter(|(_, s)| **s != 1.0).map(|(v, s)| (v / s).abs())
        })
        .fold(0.0, f64::max);
    let violations = plan.limit_violations(&s.robot, t);
    let ranges: Vec<Value> = t
        .limits
        .iter()
        .zip(&scales)
        .map(|(l, k)| l.range.map_or(Value::Null, |(lo, hi)| json!([lo / k, hi / k])))
        .collect();
    let rate_limits: Vec<Value> = (0..s.robot.dof())
        .map(|i| t.rate_limit(&s.robot, i).map_or(Value::Null, |r| json!(r / scales[i])))
        .collect();
    json!({
        "scenario": label,
        "robot": s.robot.name(),
        "ee_frame": s.robot.ee_name(),
        "method": t.method.name(),
        "completed": plan.completed(),
        "singular_at": plan.singular_at(),
        "stop_class": plan.stop_class().map(|c| c.name()),
        "stop_reason": plan.stop_reason(),
        "total_time": total,
        "path_time": last.map_or(0.0, |r| r.tau),
        "path_duration": t.path.duration(),
        "min_kappa": plan.min_kappa(),
        "threshold": match t.method {
            TrackingMethod::Dls { threshold, .. } => Some(threshold),
            TrackingMethod::Qsm(o) | TrackingMethod::Lookahead(o) => Some(o.threshold),
            _ => None,
        },
        "min_kappa_tracking": plan.min_kappa_tracking(),
        "reconfiguration_time": plan.reconfigurations.iter().map(|r| r.duration).sum::<f64>(),
        "pauses": plan.reconfigurations.iter().filter(|r| r.tau > 0.0).count(),
        "reconfigurations": reconfigurations_json(&s.robot, plan),
        "max_joint_rate_deg_s": max_rate_deg,
        "max_tracking_error": {
            "position_m": plan.max_error_position(),
            "orientation_deg": plan.max_error_orientation().to_degrees(),
        },
        "final_error": {
            "position_m": last.map_or(0.0, |r| r.error_position),
            "orientation_deg": last.map_or(0.0, |r| r.error_orientation.to_degrees()),
        },
        "final_base_pose": last.map(|r| crate::spatial::frame_json(&r.base)),
        "reach_bound_m": s.robot.reach_bound(&t.limits),
        "limit_violations":
            violations.iter().map(crate::output::violation_json).collect::<Vec<_>>(),
        "settings": {
            "method": method_json(&t.method),
            "integrator": "rk4",
            "step": t.step,
            "feedback_gain": t.feedback_gain,
            "limits": {
                "joint_rate_deg_s": t.max_joint_rate.map(ffsr::angle::degrees_as_written),
                "joint_rates": rate_limits,
                "joint_ranges": ranges,
                "joint_accel_deg_s2": t.declared.joint_accel.map(f64::to_degrees),
                "base_rate_deg_s": t.declared.base_rate.map(f64::to_degrees),
                "excursion_m": t.declared.excursion_m,
                "excursion_deg": t.declared.excursion_rad.map(f64::to_degrees),
            },
            "initial": {
                "base_orientation_wxyz": wxyz(&t.base_orientation),
                "joints": t.joints.iter().zip(&scales).map(|(v, s)| v / s).collect::<Vec<_>>(),
            },
        },
        "records": plan.records.len(),
        "files": ["trajectory.csv", "summary.json", "tracking.png", "tracking.svg"],
    })
}

/// [`summary_json`] with the joint torques of `dynamics`
/// ([`spatial_torques::plan_dynamics`](crate::spatial_torques::plan_dynamics)): the summary as
/// `summary.json` holds it.
pub fn full_summary_json(
    label: &str,
    s: &SpatialScenario,
    plan: &Tracking,
    dynamics: Option<&ffsr::spatial::TrackingDynamics>,
) -> Value {
    let mut summary = summary_json(label, s, plan);
    crate::spatial_torques::add_json(&mut summary, &s.robot, plan, dynamics, &s.tracking.limits);
    summary
}

/// Writes `dir/trajectory.csv`, `dir/summary.json` and the tracking figure; returns the
/// summary.
pub fn write_outputs(
    dir: &Path,
    label: &str,
    s: &SpatialScenario,
    plan: &Tracking,
) -> Result<Value> {
    ensure_dir(dir)?;
    let dynamics = crate::spatial_torques::plan_dynamics(&s.robot, plan, s.tracking.step)?;
    let csv = trajectory_csv(&s.robot, plan, dynamics.as_ref(), has_phases(&s.tracking));
    write_atomic(&dir.join("trajectory.csv"), csv.as_bytes())?;
    let scales = joint_scales(&s.robot);
    crate::render::spatial::render(plan, s.tracking.method.name(), &scales)?.write(dir)?;
    let summary = full_summary_json(label, s, plan, dynamics.as_ref());
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
}
