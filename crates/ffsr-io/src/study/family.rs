//! The family file of a study (`ffsr study --family FILE.toml`, `ffsr.study(family=...)`):
//! the robot and the path generator's ranges of [`Family`] as a TOML table, the fields named
//! as in the study's `summary.json` (`family`):
//!
//! ```toml
//! robot = "smallsat.toml"    # a robot file (relative to this file), a built-in name or a
//!                            # [robot] table; absent: a random robot per case
//! joint_motion_deg = 60      # largest motion of each joint on a free path, ±°, in (10, 180]
//! duration_s = [2.0, 15.0]   # shortest path drawn and longest kept, s (2 ≤ LO < HI ≤ 60)
//! ```
//!
//! A field not given keeps the default family's value ([`Family::default`]); the values are
//! checked by [`Family::validate`] (the options' ranges), errors naming the field.

use crate::robot_file::preset;
use anyhow::{Context, Result, bail};
use ffsr::Error;
use ffsr::study::Family;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FamilyFile {
    robot: Option<toml::Value>,
    joint_motion_deg: Option<f64>,
    duration_s: Option<[f64; 2]>,
}

/// The family of a family file's text; a `robot` that names a file (not a built-in name) is
/// given to `resolve_robot`, as in a scenario file
/// ([`from_toml_str_with`](crate::scenario_file::from_toml_str_with)).
///
/// Errors: [`Error::Parse`] for text that is not a family file (TOML syntax, an unknown key, a
/// wrong type), else the first invalid value, naming its field (`joint_motion_deg`,
/// `duration_s`, `robot`).
///
/// ```
/// let f = ffsr_io::study::family::from_toml_str_with(
///     "robot = \"paper\"\nduration_s = [3.0, 20.0]\n",
///     |_: &str| -> Result<ffsr::Robot, ffsr::Error> { unreachable!("a built-in robot") },
/// )?;
/// assert_eq!((f.joint_motion_deg, f.duration), (60.0, (3.0, 20.0)));
/// assert_eq!(f.robot, Some(ffsr::Robot::paper()));
/// # Ok::<(), ffsr::Error>(())
/// ```
pub fn from_toml_str_with<E: From<Error>>(
    text: &str,
    mut resolve_robot: impl FnMut(&str) -> Result<ffsr::Robot, E>,
) -> Result<Family, E> {
    let file: FamilyFile =
        toml::from_str(text).map_err(|e| Error::Parse { message: e.to_string() })?;
    let robot = match &file.robot {
        None => None,
        Some(toml::Value::String(name)) if preset(name).is_none() => Some(resolve_robot(name)?),
        other => Some(crate::scenario_file::robot_of(other.as_ref())?),
    };
    let default = Family::default();
    let family = Family {
        robot,
        joint_motion_deg: file.joint_motion_deg.unwrap_or(default.joint_motion_deg),
        duration: file.duration_s.map_or(default.duration, |[lo, hi]| (lo, hi)),
    };
    family.validate().map_err(|e| match e {
        // The rule of `--duration LO,HI`, in the file's syntax.
        Error::InvalidParameter { field, .. } if field == "duration" => {
            let (lo, hi) = family.duration;
            Error::InvalidParameter {
                field: "duration_s".into(),
                message: format!("must be [LO, HI] s with 2 ≤ LO < HI ≤ 60, got [{lo}, {hi}]"),
            }
        }
        e => e,
    })?;
    Ok(family)
}

/// The family of a family file's text whose robot file is read relative to `base_dir` (a
/// URDF robot is refused: the study's robots are planar three-link robots).
pub fn parse_family(text: &str, base_dir: &Path) -> Result<Family> {
    let mut read = crate::scenario::robot_resolver(base_dir, "family file");
    from_toml_str_with(text, |name: &str| {
        if crate::spatial::is_urdf(Some(name)) {
            bail!(
                "robot: {name} is a URDF robot; a study's robot is a planar three-link robot \
                 (a TOML robot file or a built-in name)"
            );
        }
        read(name)
    })
}

/// `ffsr study --family FILE`: the family file read under the input-file rules and budget of
/// every TOML input ([`read_input_file`](crate::robot::read_input_file)), its robot file
/// relative to it; errors name the file.
pub fn load_family(path: &Path) -> Result<Family> {
    let text = crate::robot::read_input_file(path, "family file")?;
    parse_family(&text, path.parent().unwrap_or(Path::new(".")))
        .with_context(|| format!("invalid family file {}", path.display()))
}
