//! The declared limits of a plan beyond the joint-rate limit ([`super::PlanOptions::max_joint_rate`]):
//! joint accelerations and torques, the base rate, and how far the end-effector may leave its
//! trigger pose during a reconfiguration. All optional (`None` = not declared); radians inside.

use crate::error::{Error, show_number};

/// Optional limits of a plan (scenario table `[limits]`). Units: rad/s², N·m, rad/s, m, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// `|θ̈_i| ≤ joint_accel`, rad/s². When set, the plan's joint rates are continuous (C¹
    /// motion: pauses and resumes by the path clock, rest-to-rest reconfigurations).
    pub joint_accel: Option<f64>,
    /// `|τ_i| ≤ joint_torque[i]`, N·m (free-floating inverse dynamics, [`crate::dynamics`]).
    pub joint_torque: Option<[f64; 3]>,
    /// `|φ̇0| ≤ base_rate`, rad/s.
    pub base_rate: Option<f64>,
    /// During a reconfiguration the end-effector stays within this distance of its trigger
    /// position, m.
    pub excursion_m: Option<f64>,
    /// … and within this angle of its trigger attitude, rad.
    pub excursion_rad: Option<f64>,
}

/// Accepted joint-acceleration limits, °/s².
pub const JOINT_ACCEL_LIMIT_RANGE_DEG_S2: (f64, f64) = (1e-3, 1e7);
/// Accepted joint-torque limits, N·m.
pub const JOINT_TORQUE_LIMIT_RANGE_NM: (f64, f64) = (1e-6, 1e12);
/// Accepted base-rate limits, °/s.
pub const BASE_RATE_LIMIT_RANGE_DEG_S: (f64, f64) = (1e-3, 1e6);
/// Accepted end-effector position excursion bounds, m.
pub const EXCURSION_M_RANGE: (f64, f64) = (1e-6, 1e6);
/// Accepted end-effector attitude excursion bounds, °.
pub const EXCURSION_DEG_RANGE: (f64, f64) = (1e-6, 360.0);

impl Limits {
    /// No limit declared.
    pub fn none() -> Limits {
        Limits::default()
    }

    /// The limits of the built-in `paper-smooth` scenario: `joint_accel = 100 °/s²`,
    /// `excursion_m = 1 m`, `excursion_rad = 10°`.
    pub fn paper_smooth() -> Limits {
        Limits {
            joint_accel: Some(100f64.to_radians()),
            excursion_m: Some(1.0),
            excursion_rad: Some(10f64.to_radians()),
            ..Limits::none()
        }
    }

    /// Checks every declared limit against its range (messages name the field in the
    /// scenario's units: `limits.joint_accel_deg_s2`, …).
    pub fn validate(&self) -> Result<(), Error> {
        let check = |field: &str, v: Option<f64>, (lo, hi): (f64, f64), scale: f64, unit: &str| {
            let Some(v) = v else { return Ok(()) };
            let shown = v * scale;
            // A relative slack so range ends typed in degrees pass the round trip.
            if shown.is_finite() && shown >= lo * (1.0 - 1e-12) && shown <= hi * (1.0 + 1e-12) {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    field: format!("limits.{field}"),
                    message: format!(
                        "must be in [{lo:e}, {hi:e}] {unit}, got {}",
                        show_number(shown)
                    ),
                })
            }
        };
        let deg = 1f64.to_degrees();
        check("joint_accel_deg_s2", self.joint_accel, JOINT_ACCEL_LIMIT_RANGE_DEG_S2, deg, "°/s²")?;
        if let Some(t) = self.joint_torque {
            for (i, v) in t.iter().enumerate() {
                check(
                    &format!("joint_torque_nm[{}]", i + 1),
                    Some(*v),
                    JOINT_TORQUE_LIMIT_RANGE_NM,
                    1.0,
                    "N·m",
                )?;
            }
        }
        check("base_rate_deg_s", self.base_rate, BASE_RATE_LIMIT_RANGE_DEG_S, deg, "°/s")?;
        check("excursion_m", self.excursion_m, EXCURSION_M_RANGE, 1.0, "m")?;
        check("excursion_deg", self.excursion_rad, EXCURSION_DEG_RANGE, deg, "°")?;
        Ok(())
    }

    /// Whether the plan moves C¹ (an acceleration or torque limit is declared: a rate step
    /// would need an infinite acceleration, an impulsive torque). Then tracking runs on a
    /// slowed path clock and reconfigurations are rest to rest.
    pub fn smooth(&self) -> bool {
        self.joint_accel.is_some() || self.joint_torque.is_some()
    }

    /// Whether tracking runs on a slowed path clock: when the motion is C¹ ([`Self::smooth`])
    /// or a base-rate limit is declared (the base rate `φ̇0 = J_φ(θ) θ̇` of exact tracking
    /// is set by the path; only a slower clock lowers it). With a base-rate limit alone the
    /// clock's ends are free (rate steps allowed, as for the discrete plan).
    pub fn clocked(&self) -> bool {
        self.smooth() || self.base_rate.is_some()
    }

    /// These limits and the joint-rate limit `joint_rate` (rad/s) for a time law.
    pub fn time_law_bounds(&self, joint_rate: f64) -> crate::timelaw::Bounds {
        crate::timelaw::Bounds {
            joint_rate,
            joint_accel: self.joint_accel,
            joint_torque: self.joint_torque.map(|t| t.to_vec()),
            base_rate: self.base_rate,
        }
    }

    /// Whether an excursion bound is declared.
    pub fn bounds_excursion(&self) -> bool {
        self.excursion_m.is_some() || self.excursion_rad.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_name_the_field() {
        assert!(Limits::none().validate().is_ok());
        let l = Limits { joint_accel: Some(100f64.to_radians()), ..Limits::none() };
        assert!(l.validate().is_ok());
        let l = Limits { joint_accel: Some(-1.0), ..Limits::none() };
        let e = l.validate().unwrap_err().to_string();
        assert!(e.contains("limits.joint_accel_deg_s2"), "{e}");
        let l = Limits { joint_torque: Some([1.0, f64::NAN, 1.0]), ..Limits::none() };
        let e = l.validate().unwrap_err().to_string();
        assert!(e.contains("limits.joint_torque_nm[2]"), "{e}");
        let l = Limits { excursion_rad: Some(7.0), ..Limits::none() };
        let e = l.validate().unwrap_err().to_string();
        assert!(e.contains("limits.excursion_deg"), "{e}");
        let l = Limits { excursion_m: Some(0.0), ..Limits::none() };
        assert!(l.validate().unwrap_err().to_string().contains("limits.excursion_m"));
    }
}
