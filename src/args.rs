//! Parsing of the comma-separated numbers people type on the command line.

use anyhow::{Result, bail};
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

/// A single finite number.
pub fn finite(v: f64, what: &str) -> Result<f64> {
    if !v.is_finite() {
        bail!("{what} must be a finite number, got {v}");
    }
    Ok(v)
}

/// `DEG,X,Y` → pose (attitude converted to radians).
pub fn parse_pose(text: &str) -> Result<Pose> {
    let v = parse_list(text, 3, "--pose (attitude_deg,x_m,y_m)")?;
    Ok(Pose::new(v[0].to_radians(), v[1], v[2]))
}

/// Joint angles in degrees → radians.
pub fn parse_joints_deg(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    Ok(parse_list(text, n, what)?.into_iter().map(f64::to_radians).collect())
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
