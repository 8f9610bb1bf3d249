//! The desired end-effector path of a scenario (paper Fig. 6): velocity and displacement of
//! each pose coordinate over the path time.

use super::Rendered;
use crate::plot::{Figure, Panel, Series};
use anyhow::Result;
use ffsr::planner::Scenario;

/// Stem of the figure.
pub const STEM: &str = "desired_path";

/// The rendered figure ([`figure`]).
pub fn render(s: &Scenario) -> Result<Rendered> {
    super::render(STEM, &figure(s))
}

/// One sample of the desired path: path time, pose, velocity.
type PathSample = (f64, ffsr::Pose, [f64; 3]);

/// Fig. 6: desired velocity (a) and displacement (b) of each coordinate over path time.
pub fn figure(s: &Scenario) -> Figure {
    let duration = s.path.duration();
    let samples: Vec<PathSample> = (0..=600)
        .map(|k| {
            let tau = duration * k as f64 / 600.0;
            let (p, v) = s.path.sample(tau);
            (tau, p, v)
        })
        .collect();
    let panel = |title: &str, y: &str, f: &dyn Fn(&PathSample) -> f64, c: usize| Panel {
        title: title.into(),
        x_label: "path time τ (s)".into(),
        y_label: y.into(),
        series: vec![Series::line("", samples.iter().map(|x| (x.0, f(x))).collect(), c)],
        ..Panel::default()
    };
    Figure::grid(
        vec![
            panel("(a) attitude rate ω_e", "ω_e (°/s)", &|x| x.2[0].to_degrees(), 0),
            panel("(a) velocity v_x", "v_x (m/s)", &|x| x.2[1], 1),
            panel("(a) velocity v_y", "v_y (m/s)", &|x| x.2[2], 2),
            panel("(b) attitude φ_e", "φ_e (°)", &|x| x.1.attitude.to_degrees(), 0),
            panel("(b) position x_e", "x_e (m)", &|x| x.1.x, 1),
            panel("(b) position y_e", "y_e (m)", &|x| x.1.y, 2),
        ],
        3,
    )
}
