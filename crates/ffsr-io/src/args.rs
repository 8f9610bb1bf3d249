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

/// An integer flag as typed: any integer text parses — negative, or past the range of the
/// field — so the command's range check ([`TypedInt::within`]) answers with the flag's name and
/// limits instead of a generic parse error. Decimals and words are refused by the parser.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypedInt {
    /// The value, saturated at the ends of `i128` (the text says what was typed).
    value: i128,
    text: String,
}

impl std::str::FromStr for TypedInt {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<TypedInt, String> {
        let t = s.trim();
        let digits = t.strip_prefix(['-', '+']).unwrap_or(t);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!("'{s}' is not an integer"));
        }
        let value =
            t.parse::<i128>().unwrap_or(if t.starts_with('-') { i128::MIN } else { i128::MAX });
        Ok(TypedInt { value, text: t.to_string() })
    }
}

impl std::fmt::Display for TypedInt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl TypedInt {
    /// The value if it lies in `[lo, hi]`, else `{flag} must be in [lo, hi], got …`.
    pub fn within(&self, (lo, hi): (u64, u64), flag: &str) -> Result<u64> {
        if self.value < i128::from(lo) || self.value > i128::from(hi) {
            bail!("{flag} must be in [{lo}, {hi}], got {}", self.text);
        }
        Ok(self.value as u64)
    }
}

/// Largest accepted angle and position on the command line, as in scenario files (the
/// library's ranges).
pub use crate::scenario_file::{MAX_ANGLE_DEG, MAX_POSITION_M};

/// A number within `±limit` (`unit` for the message; the library's check).
pub fn within(v: f64, limit: f64, unit: &str, what: &str) -> Result<f64> {
    Ok(crate::scenario_file::within(v, limit, unit, what)?)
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
    fn typed_integers_parse_any_sign_and_size_then_check_the_range() {
        let t = |s: &str| s.parse::<TypedInt>();
        assert_eq!(t("12").unwrap().within((2, 40), "--points").unwrap(), 12);
        let e = t("-3").unwrap().within((2, 40), "--points").unwrap_err().to_string();
        assert_eq!(e, "--points must be in [2, 40], got -3");
        let huge = "9".repeat(60);
        let e = t(&huge).unwrap().within((1, 10), "--cases").unwrap_err().to_string();
        assert!(e.ends_with(&huge), "{e}");
        let e = t(&format!("-{huge}")).unwrap().within((0, u64::MAX), "--seed").unwrap_err();
        assert!(e.to_string().contains("must be in [0, 18446744073709551615]"), "{e}");
        assert_eq!(
            t("18446744073709551615").unwrap().within((0, u64::MAX), "s").unwrap(),
            u64::MAX
        );
        for bad in ["1.5", "1e3", "", "-", "ten", "0x10"] {
            assert!(t(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn lists() {
        assert_eq!(parse_list("-35, 27,-5", 3, "x").unwrap(), vec![-35.0, 27.0, -5.0]);
        assert!(parse_list("1,2", 3, "x").is_err());
        assert!(parse_list("1,a,2", 3, "x").is_err());
        assert!(parse_list("1,NaN,2", 3, "x").is_err());
    }
}
