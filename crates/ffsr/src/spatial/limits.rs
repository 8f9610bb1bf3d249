//! The `<limit>` of each moving joint of a URDF chain: position range, effort (the joint's
//! torque or force bound) and velocity. The kinematics and the planner do not use them; the
//! model exports (MuJoCo joint ranges) and the torque check of a plan do.
//!
//! URDF gives `lower`, `upper`, `effort` and `velocity` in SI units (rad or m; N·m or N;
//! rad/s or m/s). A `continuous` joint has no range; a range with `lower ≥ upper` (the
//! defaults of an absent `<limit>`: all zero) and an effort or velocity ≤ 0 count as not
//! declared.

#[cfg(feature = "urdf")]
use super::model::SpatialRobot;
#[cfg(feature = "urdf")]
use crate::error::Error;

/// Declared limits of one moving joint (`None`: not declared).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLimits {
    /// `(lower, upper)`, rad (revolute) or m (prismatic).
    pub range: Option<(f64, f64)>,
    /// `|τ| ≤ effort`, N·m (revolute) or N (prismatic).
    pub effort: Option<f64>,
    /// `|q̇| ≤ velocity`, rad/s or m/s.
    pub velocity: Option<f64>,
}

#[cfg(feature = "urdf")]
/// The limits of `robot`'s moving joints (in chain order) from the URDF text it was built
/// from, matched by joint name. Errors: text that is not URDF, a joint of the robot missing
/// from the text, non-finite numbers.
pub fn urdf_joint_limits(text: &str, robot: &SpatialRobot) -> Result<Vec<JointLimits>, Error> {
    let bad = |what: String| Error::InvalidArgument { what };
    let urdf = urdf_rs::read_from_string(text).map_err(|e| bad(format!("invalid URDF: {e}")))?;
    robot
        .joints()
        .iter()
        .map(|j| {
            let u = urdf
                .joints
                .iter()
                .find(|u| u.name == j.name)
                .ok_or_else(|| bad(format!("joint '{}' is not in the URDF text", j.name)))?;
            let l = &u.limit;
            if ![l.lower, l.upper, l.effort, l.velocity].iter().all(|v| v.is_finite()) {
                return Err(bad(format!("joint '{}': <limit> has non-finite numbers", j.name)));
            }
            let ranged = matches!(
                u.joint_type,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
            );
            Ok(JointLimits {
                range: (ranged && l.lower < l.upper).then_some((l.lower, l.upper)),
                effort: (l.effort > 0.0).then_some(l.effort),
                velocity: (l.velocity > 0.0).then_some(l.velocity),
            })
        })
        .collect()
}

#[cfg(all(test, feature = "urdf"))]
mod tests {
    use super::*;
    use crate::spatial::robot_from_urdf;
    use crate::spatial::tests::UR5_SATELLITE;

    #[test]
    // The URDF's own literal (±6.28318530718), not an approximation of 2π written here.
    #[allow(clippy::approx_constant)]
    fn ur5_limits_are_read_by_joint_name() {
        let r = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
        let l = urdf_joint_limits(UR5_SATELLITE, &r).unwrap();
        assert_eq!(l.len(), 6);
        // ur5_robot.urdf: shoulder_pan ±6.28318530718 rad, effort 150 N·m, velocity 3.15 rad/s; wrist 28 N·m.
        assert_eq!(l[0].range, Some((-6.28318530718, 6.28318530718)));
        assert_eq!(l[0].effort, Some(150.0));
        assert_eq!(l[5].effort, Some(28.0));
        assert_eq!(l[0].velocity, Some(3.15));
        let no_limit = r#"<robot name="a"><link name="b"><inertial><mass value="5"/>
            <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
            <link name="c"><inertial><mass value="1"/>
            <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
            <joint name="q" type="continuous"><parent link="b"/><child link="c"/></joint></robot>"#;
        let r = robot_from_urdf(no_limit, None).unwrap();
        assert_eq!(urdf_joint_limits(no_limit, &r).unwrap(), vec![JointLimits::default()]);
    }
}
