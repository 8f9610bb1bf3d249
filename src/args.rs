//! Parsing of the comma-separated numbers people type on the command line.

use anyhow::{Result, bail};
use ffsr::error::show_number;
use ffsr::{Pose, State};

/// Parses `a,b,c` into exactly `n` finite numbers; `what` names the flag in messages.
pub fn parse_list(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != n {
        bail!("{what} needs {n} comma-separated numbers, got {} in '{text}'", parts.len());
    }
    parts
        .iter()
        .map(|p| {
            let v: f64 = p.parse().map_err(|_| anyhow::anyhow!("{what}: '{p}' is not a number"))?;
            if !v.is_finite() {
                bail!("{what}: '{p}' is not a finite number");
            }
            Ok(v)
        })
        .collect()
}

/// Largest accepted angle and position on the command line, as in scenario files (the
/// library's ranges).
pub use ffsr::scenario_file::{MAX_ANGLE_DEG, MAX_POSITION_M};

/// A number within `±limit` (`unit` for the message; the library's check).
pub fn within(v: f64, limit: f64, unit: &str, what: &str) -> Result<f64> {
    Ok(ffsr::scenario_file::within(v, limit, unit, what)?)
}

/// An angle in degrees within `±MAX_ANGLE_DEG`.
pub fn angle_deg(v: f64, what: &str) -> Result<f64> {
    within(v, MAX_ANGLE_DEG, "degrees", what)
}

/// A step in degrees within `[min, max]`; the message names the flag and the budget.
pub fn step_deg(v: f64, min: f64, max: f64, what: &str) -> Result<f64> {
    if !(v.is_finite() && v >= min * (1.0 - 1e-9) && v <= max) {
        bail!(
            "{what} must be a number of degrees in [{min}, {max}] (the work budget), got {}",
            show_number(v)
        );
    }
    Ok(v)
}

/// `DEG,X,Y` → pose (attitude converted to radians); attitude within ±[`MAX_ANGLE_DEG`],
/// position within ±[`MAX_POSITION_M`].
pub fn parse_pose(text: &str) -> Result<Pose> {
    let what = "--pose (attitude_deg,x_m,y_m)";
    let v = parse_list(text, 3, what)?;
    angle_deg(v[0], &format!("{what}: the attitude"))?;
    within(v[1], MAX_POSITION_M, "m", &format!("{what}: x"))?;
    within(v[2], MAX_POSITION_M, "m", &format!("{what}: y"))?;
    Ok(Pose::new(v[0].to_radians(), v[1], v[2]))
}

/// Joint angles in degrees (each within ±[`MAX_ANGLE_DEG`]) → radians.
pub fn parse_joints_deg(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v = parse_list(text, n, what)?;
    for (i, a) in v.iter().enumerate() {
        angle_deg(*a, &format!("{what}: angle {}", i + 1))?;
    }
    Ok(v.into_iter().map(f64::to_radians).collect())
}

/// The paper's initial state S (Sec. 6): φ0 = 18°, θ = (−35°, 27°, −5°).
pub fn paper_initial_state() -> State {
    ffsr::planner::Scenario::paper_initial_state()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists() {
        assert_eq!(parse_list("-35, 27,-5", 3, "x").unwrap(), vec![-35.0, 27.0, -5.0]);
        assert!(parse_list("1,2", 3, "x").is_err());
        assert!(parse_list("1,a,2", 3, "x").is_err());
        assert!(parse_list("1,NaN,2", 3, "x").is_err());
    }
}
