//! The planner driven by arbitrary scenarios: robot, initial state, path, method and options
//! from the fuzzer's bytes (mostly inside the accepted ranges, sometimes anywhere). Every run
//! must end in a plan or an error — never a panic — and a plan must hold only finite numbers
//! within the record budget.
#![no_main]

use arbitrary::Arbitrary;
use ffsr::path::{DesiredPath, Interpolation, Trapezoid, Waypoint};
use ffsr::planner::{
    DlsOptions, Integrator, Limits, LookaheadOptions, Method, NoneOptions, PlanOptions, QsmOptions,
    Scenario, TimeScaling, TimescaleOptions,
};
use ffsr::{Base, Link, Pose, Robot, State};
use libfuzzer_sys::fuzz_target;

#[path = "num.rs"]
mod num;
use num::Num;

#[derive(Debug, Arbitrary)]
struct LinkIn {
    mass: Num,
    inertia: Num,
    length: Num,
    com: Num,
}

#[derive(Debug, Arbitrary)]
enum PathIn {
    Trapezoid([(Num, Num, Num); 3]),
    Waypoints(bool, Vec<(Num, Num, Num, Num)>),
}

#[derive(Debug, Arbitrary)]
enum MethodIn {
    None(Num, Num),
    Dls(Num, [Num; 3]),
    Qsm { threshold: Num, grid: Num, harmonics: Option<u8>, max: u8, rate: bool, uniform: bool },
    Lookahead { threshold: Num, margin: Num, screen: Num, max: u8 },
    Timescale(Num),
    FixedBase,
}

#[derive(Debug, Arbitrary)]
struct LimitsIn {
    accel: Option<Num>,
    torque: Option<Num>,
    base_rate: Option<Num>,
    excursion: Option<(Num, Num)>,
}

#[derive(Debug, Arbitrary)]
struct Input {
    base: (Num, Num, Num),
    links: [LinkIn; 3],
    initial: (Num, [Num; 3]),
    path: PathIn,
    method: MethodIn,
    limits: LimitsIn,
    euler: bool,
    step: Num,
    gain: Num,
    rate: Num,
}

/// At most this many steps per run, and in-range values chosen for cheap runs (steps ≥ 5 ms,
/// joint-rate limits ≥ 10 °/s, max-κ grids ≥ 1°, ≤ 1 reconfiguration of ≤ 5 harmonics,
/// inertias ≥ 1 kg m²: some thin-link robots make one reconfiguration solve take seconds), so
/// the fuzzer runs many scenarios per second; the work budgets themselves are tested in the
/// CLI and library tests, and `Num::Any` still reaches every value.
const STEPS_PER_RUN: f64 = 200.0;

fn build(i: &Input) -> Option<Scenario> {
    let base = Base {
        mass: i.base.0.log(1.0, 1e4),
        inertia: i.base.1.log(10.0, 1e4),
        joint_offset: i.base.2.lin(0.0, 2.0),
    };
    let links = i
        .links
        .iter()
        .map(|l| Link {
            mass: l.mass.log(1.0, 1e3),
            inertia: l.inertia.log(1.0, 1e3),
            length: l.length.log(0.5, 10.0),
            com: l.com.lin(0.0, 1.0),
        })
        .collect();
    let robot = Robot::new(None, base, links).ok()?;
    let initial = State::new(
        i.initial.0.lin(-3.2, 3.2),
        i.initial.1.iter().map(|a| a.lin(-3.2, 3.2)).collect(),
    );
    robot.check_state(&initial).ok()?;
    let start = robot.pose(&initial);
    let path = match &i.path {
        PathIn::Trapezoid(p) => {
            let t = |(r, ramp, d): &(Num, Num, Num), scale: f64| {
                let d = d.log(0.1, 20.0);
                Trapezoid { rate: r.lin(-scale, scale), ramp: ramp.lin(0.0, 0.5) * d, duration: d }
            };
            DesiredPath::trapezoid(start, [t(&p[0], 0.05), t(&p[1], 0.5), t(&p[2], 0.5)]).ok()?
        }
        PathIn::Waypoints(cubic, w) => {
            let mut time = 0.0;
            let knots: Vec<Waypoint> = w
                .iter()
                .take(6)
                .map(|(dt, a, x, y)| {
                    time += dt.log(0.1, 5.0);
                    Waypoint {
                        time,
                        pose: Pose::new(
                            start.attitude + a.lin(-0.5, 0.5),
                            start.x + x.lin(-2.0, 2.0),
                            start.y + y.lin(-2.0, 2.0),
                        ),
                    }
                })
                .collect();
            let interp = if *cubic { Interpolation::Cubic } else { Interpolation::Linear };
            DesiredPath::waypoints(start, &knots, interp).ok()?
        }
    };
    let method = match &i.method {
        MethodIn::None(floor, blowup) => Method::None(NoneOptions {
            kappa_floor: floor.log(1e-6, 0.1),
            blowup_rate: blowup.log(1.0, 1e4),
        }),
        MethodIn::Dls(k0, d) => Method::Dls(DlsOptions {
            threshold: k0.log(1e-3, 1.0),
            max_damping: [d[0].log(1e-6, 1.0), d[1].log(1e-6, 1.0), d[2].log(1e-6, 1.0)],
        }),
        MethodIn::Qsm { threshold, grid, harmonics, max, rate, uniform } => {
            Method::Qsm(QsmOptions {
                threshold: threshold.log(1e-3, 1.0),
                grid_step: grid.log(1f64.to_radians(), 20f64.to_radians()),
                harmonics: harmonics.map(|h| usize::from(h % 6)),
                max_reconfigurations: usize::from(*max % 2),
                rate_trigger: *rate,
                time_scaling: if *uniform {
                    TimeScaling::Uniform
                } else {
                    TimeScaling::RateOptimal
                },
            })
        }
        // Coarse screening (≥ 10°, 50 ms) keeps a run cheap; `Num::Any` reaches the rest.
        MethodIn::Lookahead { threshold, margin, screen, max } => {
            Method::Lookahead(LookaheadOptions {
                threshold: threshold.log(1e-3, 1.0),
                margin: margin.lin(0.0, 0.1),
                screen_step: screen.log(10f64.to_radians(), 30f64.to_radians()),
                screen_dt: 0.05,
                max_reconfigurations: usize::from(*max % 2),
                ..LookaheadOptions::default()
            })
        }
        MethodIn::Timescale(floor) => {
            Method::Timescale(TimescaleOptions { kappa_floor: floor.log(1e-6, 0.1) })
        }
        MethodIn::FixedBase => Method::FixedBase,
    };
    let l = &i.limits;
    let limits = Limits {
        joint_accel: l.accel.as_ref().map(|a| a.log(20.0, 1e4).to_radians()),
        joint_torque: l.torque.as_ref().map(|t| [t.log(1.0, 1e5); 3]),
        base_rate: l.base_rate.as_ref().map(|b| b.log(1.0, 1e3).to_radians()),
        excursion_m: l.excursion.as_ref().map(|e| e.0.log(0.5, 20.0)),
        excursion_rad: l.excursion.as_ref().map(|e| e.1.log(5.0, 180.0).to_radians()),
    };
    let options = PlanOptions {
        integrator: if i.euler { Integrator::Euler } else { Integrator::Rk4 },
        step: i.step.log(5e-3, 1.0),
        feedback_gain: i.gain.lin(0.0, 50.0),
        max_joint_rate: i.rate.log(10.0, 500.0).to_radians(),
        limits,
    };
    Some(Scenario { robot, initial, path, method, options })
}

fuzz_target!(|input: Input| {
    let Some(s) = build(&input) else { return };
    if std::env::var_os("FFSR_FUZZ_PRINT").is_some() {
        // Reproducing a finding: the scenario as the library sees it.
        eprintln!("{s:#?}");
    }
    if s.validate().is_err() {
        assert!(s.run().is_err(), "validate and run disagree");
        return;
    }
    if s.path.duration() / s.options.step > STEPS_PER_RUN {
        return;
    }
    let Ok(plan) = s.run() else { return };
    assert!(!plan.records.is_empty() && plan.records.len() <= ffsr::planner::MAX_RECORDS);
    assert!(plan.completed() || plan.stop_reason().is_some(), "an early stop has a reason");
    for r in &plan.records {
        let nums = [r.t, r.tau, r.base_attitude, r.kappa, r.pose.x, r.pose.y, r.pose.attitude];
        assert!(nums.iter().all(|v| v.is_finite()), "{r:?}");
        assert!(r.joints.iter().chain(&r.rates).chain(&r.error).all(|v| v.is_finite()), "{r:?}");
    }
    for w in plan.records.windows(2) {
        assert!(w[1].t >= w[0].t, "time runs forward");
    }
});
