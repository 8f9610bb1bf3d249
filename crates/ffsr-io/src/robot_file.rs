//! The robot file (TOML) of a planar robot, as the CLI and the Python package read it.
//!
//! ```toml
//! name = "smallsat-150"          # optional
//! [base]
//! mass = 150.0                   # kg
//! inertia = 25.0                 # kg m², about the base CoM
//! joint_offset = 0.5             # m, base CoM to joint 1
//! [[link]]                       # one table per link, base outwards
//! mass = 20.0                    # kg
//! inertia = 6.6667               # kg m², about the link CoM
//! length = 2.0                   # m, joint to next joint (or end-effector)
//! com = 0.5                      # CoM position as a fraction of the length
//! angle_range_deg = [-150, 150]  # optional range of θ_j, degrees
//! ```
//!
//! Unknown keys are errors (a misspelt `inertia` must not silently become a default), and every
//! value goes through [`Robot::new`]'s validation, so messages name the field (`link[2].mass`).

use ffsr::error::Error;
use ffsr::model::{Base, JointRange, Link, Robot};
use serde::{Deserialize, Serialize};

/// Names of the built-in robots ([`preset`]): `paper`, the paper's robot ([`Robot::paper`]).
pub const PRESETS: &[&str] = &["paper"];

/// A built-in robot by name (one of [`PRESETS`]).
pub fn preset(name: &str) -> Option<Robot> {
    match name {
        "paper" => Some(Robot::paper()),
        _ => None,
    }
}

/// The robot file, field for field.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Optional name shown in reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The base (satellite).
    pub base: BaseFile,
    /// The links, base outwards.
    #[serde(default)]
    pub link: Vec<LinkFile>,
}

/// The `[base]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Mass, kg.
    pub mass: f64,
    /// Moment of inertia about the base CoM, kg m².
    pub inertia: f64,
    /// Distance from the base CoM to joint 1, m.
    pub joint_offset: f64,
}

/// One `[[link]]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    /// Mass, kg.
    pub mass: f64,
    /// Moment of inertia about the link CoM, kg m².
    pub inertia: f64,
    /// Joint-to-joint length, m.
    pub length: f64,
    /// CoM position along the link as a fraction of `length`.
    pub com: f64,
    /// Optional range of the joint angle θ_j, `[min, max]` in degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle_range_deg: Option<[f64; 2]>,
}

impl RobotFile {
    /// The robot this file describes, validated (messages name the field, e.g. `link[2].mass`
    /// or `link[1].angle_range_deg`).
    pub fn into_robot(self) -> Result<Robot, Error> {
        let base = Base {
            mass: self.base.mass,
            inertia: self.base.inertia,
            joint_offset: self.base.joint_offset,
        };
        let links = self
            .link
            .iter()
            .map(|l| Link { mass: l.mass, inertia: l.inertia, length: l.length, com: l.com })
            .collect();
        let ranges: Vec<_> = self
            .link
            .iter()
            .map(|l| {
                l.angle_range_deg
                    .map(|[a, b]| JointRange { min: a.to_radians(), max: b.to_radians() })
            })
            .collect();
        let robot = Robot::new(self.name, base, links)?;
        if ranges.iter().any(Option::is_some) {
            return robot.with_joint_ranges(ranges);
        }
        Ok(robot)
    }
}

/// Reads a robot from the text of a robot file (the format above, as the CLI's `--robot`
/// reads it).
///
/// ```
/// let robot = ffsr_io::robot_file::from_toml_str(
///     "[base]\nmass = 150.0\ninertia = 25.0\njoint_offset = 0.5\n\
///      [[link]]\nmass = 20.0\ninertia = 6.6667\nlength = 2.0\ncom = 0.5\n",
/// )?;
/// assert_eq!(robot.dof(), 1);
/// # Ok::<(), ffsr::Error>(())
/// ```
///
/// Errors: [`Error::Parse`] for text that is not a robot file (TOML syntax, a missing or
/// unknown key, a wrong type), or the validation errors of [`Robot::new`] and
/// [`Robot::with_joint_ranges`].
pub fn from_toml_str(text: &str) -> Result<Robot, Error> {
    let file: RobotFile =
        toml::from_str(text).map_err(|e| Error::Parse { message: e.to_string() })?;
    file.into_robot()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The paper's robot written out by hand from notes.md's table (not from `Robot::paper`).
    pub(crate) const PAPER: &str = r#"
name = "paper"
[base]
mass = 500.0
inertia = 62.5
joint_offset = 0.5
[[link]]
mass = 100.0
inertia = 208.33333333333334
length = 5.0
com = 0.5
[[link]]
mass = 120.0
inertia = 360.0
length = 6.0
com = 0.5
[[link]]
mass = 150.0
inertia = 612.5
length = 7.0
com = 0.5
"#;

    #[test]
    fn paper_file_equals_preset() {
        let r = from_toml_str(PAPER).unwrap();
        assert_eq!(r.virtual_lengths(), Robot::paper().virtual_lengths());
        assert_eq!(r.name(), Some("paper"));
    }

    #[test]
    fn unknown_key_and_syntax_are_parse_errors() {
        let e = from_toml_str(&PAPER.replace(
            "com = 0.5\n[[link]]\nmass = 120",
            "com = 0.5\ncolour = 1\n[[link]]\nmass = 120",
        ))
        .unwrap_err();
        assert!(matches!(&e, Error::Parse { message } if message.contains("colour")), "{e}");
        let e = from_toml_str("[base\nmass = 1").unwrap_err();
        assert!(matches!(e, Error::Parse { .. }), "{e}");
    }

    #[test]
    fn values_are_validated_with_the_field_name() {
        let e = from_toml_str(&PAPER.replace("mass = 120.0", "mass = -1.0")).unwrap_err();
        assert_eq!(e.to_string(), "link[2].mass must be in [1e-9, 1e9] kg, got -1");
        let ranged = PAPER.replace(
            "length = 6.0\ncom = 0.5",
            "length = 6.0\ncom = 0.5\nangle_range_deg = [10.0, -10.0]",
        );
        let e = from_toml_str(&ranged).unwrap_err();
        assert!(e.to_string().contains("link[2].angle_range_deg must"), "{e}");
    }

    #[test]
    fn a_file_round_trips_through_serialization() {
        let file: RobotFile = toml::from_str(PAPER).unwrap();
        let again: RobotFile = toml::from_str(&toml::to_string(&file).unwrap()).unwrap();
        assert_eq!(file, again);
    }
}
