//! The one error type of the library.

use std::fmt;

/// Everything that can go wrong in the library, with a message that names the cause.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A robot parameter is out of its physical range. `field` is e.g. `link[2].mass`.
    InvalidParameter {
        /// The offending field, as written in the input (`link[2].mass`, `limits.excursion_m`).
        field: String,
        /// What is wrong, phrased to follow the field name (`must be in [1e-9, 1e9] kg, got -1`).
        message: String,
    },
    /// The input has the wrong number of joints for this robot.
    DimensionMismatch {
        /// The number of values the robot needs (its joint count).
        expected: usize,
        /// The number of values given.
        got: usize,
        /// Which input was wrong (`joint angles`, `joint rates`, …).
        what: String,
    },
    /// An input number is not finite.
    NotFinite {
        /// Which input holds the NaN or infinity (`base attitude`, `joint angles`, …).
        what: String,
    },
    /// The operation needs a robot with exactly three links.
    NeedsThreeLinks {
        /// The number of links of the robot that was given.
        links: usize,
    },
    /// The end-effector pose cannot be reached (for this base attitude, or at all).
    Unreachable {
        /// Why: the distance that misses, and the interval it must lie in.
        reason: String,
    },
    /// A configuration is (numerically) singular where a regular one is needed.
    Singular {
        /// Which matrix or state is singular, with κ when known.
        reason: String,
    },
    /// An iterative solver did not converge.
    NoConvergence {
        /// What did not converge or was not found, with the residual when known.
        what: String,
    },
    /// A planned reconfiguration path leaves a joint's range (`link[joint+1].angle_range_deg`).
    LeavesJointRange {
        /// The joint, 0-based.
        joint: usize,
        /// Its angle where the path leaves the range, rad.
        angle: f64,
        /// Time into the reconfiguration, s.
        t: f64,
    },
    /// Text that is not a valid input file (TOML syntax, a missing or unknown key, a wrong
    /// type); values that parse are checked by the model's own validation instead.
    Parse {
        /// The parser's message, with the line and key when it knows them.
        message: String,
    },
    /// Any other invalid argument.
    InvalidArgument {
        /// The whole message: the argument, its valid range and the value given.
        what: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { field, message } => write!(f, "{field} {message}"),
            Error::DimensionMismatch { expected, got, what } => {
                write!(f, "{what}: expected {expected} values, got {got}")
            }
            Error::NotFinite { what } => write!(f, "{what} must be a finite number"),
            Error::NeedsThreeLinks { links } => write!(
                f,
                "this analysis is defined for robots with exactly 3 links; this robot has {links}"
            ),
            Error::Unreachable { reason } => write!(f, "unreachable: {reason}"),
            Error::Singular { reason } => write!(f, "singular configuration: {reason}"),
            Error::NoConvergence { what } => write!(f, "no convergence: {what}"),
            Error::LeavesJointRange { joint, angle, t } => write!(
                f,
                "the reconfiguration path leaves link[{}].angle_range_deg (θ{} = {:.3}° at t = \
                 {t:.3} s of the reconfiguration)",
                joint + 1,
                joint + 1,
                angle.to_degrees()
            ),
            Error::Parse { message } => write!(f, "{message}"),
            Error::InvalidArgument { what } => write!(f, "{what}"),
        }
    }
}

impl std::error::Error for Error {}

/// A number for a message: as typed for ordinary magnitudes (`-1`, `0.05`), in exponent form
/// for the extremes (`1e308`, `1e-300`) instead of hundreds of digits.
pub fn show_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
