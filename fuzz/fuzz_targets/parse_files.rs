//! The robot and scenario parsers with their validation (the file-format crate's, as the CLI
//! reads them): any bytes must give a robot / scenario or an error, never a panic, a hang or an
//! overflowing number; what validates must evaluate to finite numbers.
#![no_main]

use ffsr::{Robot, State};
use ffsr_io::{robot as robot_file, scenario};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// A validated robot evaluates to finite numbers at a few states.
fn check_robot(r: &Robot) {
    for (k, phi0) in [0.0, 1.3, -2.9].into_iter().enumerate() {
        let joints: Vec<f64> = (0..r.dof()).map(|i| 0.4 * (i + k) as f64 - 0.7).collect();
        let s = State::new(phi0, joints);
        let p = r.pose(&s);
        assert!(p.x.is_finite() && p.y.is_finite() && p.attitude.is_finite(), "{p:?}");
        let j = r.jacobian(&s);
        assert!(j.iter().all(|v| v.is_finite()), "{j}");
        if r.dof() == 3 {
            assert!(r.kappa(&s).unwrap().is_finite());
            let m = ffsr::singularity::SingularFunction::new(r).unwrap();
            assert!(m.coefficients().iter().all(|c| c.is_finite()));
        }
    }
    assert!(r.virtual_lengths().iter().all(|v| v.is_finite()));
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(r) = robot_file::parse_robot(text, "fuzz") {
        check_robot(&r);
    }
    // Relative robot files resolve against a folder that does not exist.
    if let Ok(s) = scenario::parse_scenario(text, Path::new("/nonexistent-ffsr-fuzz")) {
        check_robot(&s.robot);
        let d = s.path.duration();
        assert!(d.is_finite() && d > 0.0);
        for k in 0..=8 {
            let (p, v) = s.path.sample(d * k as f64 / 8.0);
            assert!(p.x.is_finite() && p.y.is_finite() && p.attitude.is_finite());
            assert!(v.iter().all(|x| x.is_finite()));
        }
        assert!(ffsr::planner::step_budget(d, s.options.step).is_ok());
    }
});
