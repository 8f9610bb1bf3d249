//! Checks shared by the integration tests.

use ffsr::planner::Record;
use ffsr::{Base, Link, Pose, Robot};
use proptest::collection::SizeRange;
use proptest::prelude::*;

/// Random planar robots with `links` links (a count or a range of counts): base mass 50–2000 kg,
/// inertia 5–500 kg·m², joint offset 0–2 m; links of 1–300 kg, 0–800 kg·m², 0.2–8 m, CoM
/// fraction 0–1.
pub fn robot_strategy(links: impl Into<SizeRange>) -> impl Strategy<Value = Robot> {
    let base = (50.0..2000.0f64, 5.0..500.0f64, 0.0..2.0f64);
    let link = (1.0..300.0f64, 0.0..800.0f64, 0.2..8.0f64, 0.0..=1.0f64);
    (base, proptest::collection::vec(link, links)).prop_map(|((m0, i0, l0), links)| {
        Robot::new(
            None,
            Base { mass: m0, inertia: i0, joint_offset: l0 },
            links
                .into_iter()
                .map(|(mass, inertia, length, com)| Link { mass, inertia, length, com })
                .collect(),
        )
        .unwrap()
    })
}

/// The largest end-effector excursion (distance m, attitude change rad) of `records` from
/// `origin`, between the records too: the distance `d` and attitude change `a` of each record
/// by the direct kinematics (joint positions) and the end-effector speed `v = |J_g θ̇|` (`J_g`
/// the generalized Jacobian, `θ̇` the recorded rates); on `[t_a, t_b]` a function with
/// `|f'| ≤ L` stays below `(f_a + f_b + L Δt)/2`, with `L` the larger end speed plus 10 %
/// (the speed changes by far less within 1 ms).
pub fn dense_excursion(robot: &Robot, origin: &Pose, records: &[&Record]) -> (f64, f64) {
    let at = |r: &Record| {
        let s = r.state();
        let p = robot.pose(&s);
        let v = robot.jacobian(&s) * nalgebra::Vector3::from_column_slice(&r.rates);
        (
            (p.x - origin.x).hypot(p.y - origin.y),
            (p.attitude - origin.attitude).abs(),
            v[1].hypot(v[2]),
            v[0].abs(),
        )
    };
    let mut prev = at(records[0]);
    let (mut m, mut a) = (prev.0, prev.1);
    for w in records.windows(2) {
        let next = at(w[1]);
        let dt = w[1].t - w[0].t;
        m = m.max(next.0).max(0.5 * (prev.0 + next.0 + 1.1 * prev.2.max(next.2) * dt));
        a = a.max(next.1).max(0.5 * (prev.1 + next.1 + 1.1 * prev.3.max(next.3) * dt));
        prev = next;
    }
    (m, a)
}

/// The small servicer of issue 8 (150 kg base, 4.8 m arm; `examples/smallsat.toml`).
pub fn servicer() -> Robot {
    Robot::new(
        Some("smallsat-150".into()),
        Base { mass: 150.0, inertia: 25.0, joint_offset: 0.5 },
        vec![
            Link { mass: 20.0, inertia: 6.6667, length: 2.0, com: 0.5 },
            Link { mass: 15.0, inertia: 4.05, length: 1.8, com: 0.5 },
            Link { mass: 10.0, inertia: 0.8333, length: 1.0, com: 0.5 },
        ],
    )
    .unwrap()
}
