//! The URDF reader (`ffsr::spatial::robot_from_urdf`) on arbitrary text: any bytes must give a
//! robot or an error — never a panic, a stack overflow, a hang or unbounded memory (the
//! budgets `MAX_URDF_*` hold before the XML parser runs) — and what validates must evaluate to
//! finite numbers. The first link named in the text is also tried as the end-effector frame.
#![no_main]

use ffsr::spatial::{SpatialRobot, robot_from_urdf};
use libfuzzer_sys::fuzz_target;
use nalgebra::{UnitQuaternion, Vector3};

/// A validated robot evaluates to finite numbers at a few configurations.
fn check_robot(r: &SpatialRobot) {
    assert!(r.dof() >= 1 && r.bodies().len() == r.dof() + 1);
    assert!(r.total_mass().is_finite() && r.total_mass() > 0.0);
    for k in 0..3 {
        let q: Vec<f64> = (0..r.dof()).map(|i| 0.3 * (i + k) as f64 - 0.5).collect();
        let o = UnitQuaternion::from_scaled_axis(Vector3::new(0.2 * k as f64, -0.4, 0.1));
        let Ok(kin) = r.kinematics(&o, &q) else { continue };
        assert!(kin.ee_pose.translation.vector.iter().all(|v| v.is_finite()), "{kin:?}");
        assert!(kin.base_pose.translation.vector.iter().all(|v| v.is_finite()), "{kin:?}");
        assert!(kin.jacobian.iter().all(|v| v.is_finite()), "{kin:?}");
        assert!(!kin.kappa.is_nan(), "{kin:?}");
    }
}

/// The value of the first `<link name="…">` in the text, if any.
fn first_link(text: &str) -> Option<&str> {
    let at = text.find("<link name=\"")? + "<link name=\"".len();
    let len = text[at..].find('"')?;
    Some(&text[at..at + len])
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(r) = robot_from_urdf(text, None) {
        check_robot(&r);
    }
    if let Some(name) = first_link(text)
        && let Ok(r) = robot_from_urdf(text, Some(name))
    {
        check_robot(&r);
    }
});
