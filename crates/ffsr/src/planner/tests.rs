use super::engine::step_count;
use super::fixedbase::jacobian as fixed_base_jacobian;
use super::*;
use crate::kinematics::{Pose, Trig3};
use crate::model::{Base, Link};
use crate::path::Trapezoid;
use std::f64::consts::{PI, TAU};

fn paper_path_of(duration: f64) -> DesiredPath {
    let robot = Robot::paper();
    let start = robot.pose(&Scenario::paper_initial_state());
    let mut p = DesiredPath::paper_profiles();
    for prof in &mut p {
        prof.duration = duration;
    }
    DesiredPath::trapezoid(start, p).unwrap()
}

fn run(path: &DesiredPath, method: &Method, options: PlanOptions) -> Plan {
    plan(&Robot::paper(), &Scenario::paper_initial_state(), path, method, &options).unwrap()
}

fn final_state(p: &Plan) -> [f64; 4] {
    let r = p.records.last().unwrap();
    [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]]
}

fn max_diff(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn rk4_is_fourth_order_and_euler_first_order() {
    // 2 s of the paper path (κ stays well above 0.05), open loop. Steps of 0.05/0.025/0.0125 s
    // put every ramp join (0.2, 0.25, 0.35, 1.65, 1.75, 1.8 s) on a step boundary, so the
    // right-hand side is smooth inside every step and the classical orders apply.
    let path = paper_path_of(2.0);
    let method = Method::paper("none").unwrap();
    let opts = |integrator, step| PlanOptions {
        integrator,
        step,
        feedback_gain: 0.0,
        ..PlanOptions::default()
    };
    let reference = final_state(&run(&path, &method, opts(Integrator::Rk4, 0.05 / 64.0)));
    let e: Vec<f64> = [0.05, 0.025, 0.0125]
        .iter()
        .map(|&h| {
            max_diff(&final_state(&run(&path, &method, opts(Integrator::Rk4, h))), &reference)
        })
        .collect();
    for w in e.windows(2) {
        let ratio = w[0] / w[1];
        assert!((12.0..20.0).contains(&ratio), "RK4 error ratio {ratio} ({e:?})");
    }
    let reference = final_state(&run(&path, &method, opts(Integrator::Rk4, 0.05 / 16.0)));
    let e: Vec<f64> = [0.01, 0.005, 0.0025]
        .iter()
        .map(|&h| {
            max_diff(&final_state(&run(&path, &method, opts(Integrator::Euler, h))), &reference)
        })
        .collect();
    for w in e.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.7..2.3).contains(&ratio), "Euler error ratio {ratio} ({e:?})");
    }
}

#[test]
fn records_agree_with_direct_kinematics_and_momentum() {
    let path = paper_path_of(2.0);
    let p = run(&path, &Method::paper("dls").unwrap(), PlanOptions::default());
    let robot = Robot::paper();
    assert_eq!(p.records.len(), 2001);
    for r in p.records.iter().step_by(97) {
        let s = r.state();
        // Direct kinematics (chain walk), independent of the VM pose the planner uses.
        let q = robot.pose(&s);
        assert!((q.attitude - r.pose.attitude).abs() < 1e-13);
        assert!((q.x - r.pose.x).abs() < 1e-12 && (q.y - r.pose.y).abs() < 1e-12);
        // φ̇0 from the momentum row, and zero angular momentum of the body sum (Eq. 9).
        let br = robot.base_rate(&s, &r.rates);
        assert!((br - r.base_rate).abs() < 1e-14, "{br} vs {}", r.base_rate);
        assert!(robot.angular_momentum(&s, r.base_rate, &r.rates).abs() < 1e-9);
        // κ from the public API.
        assert!((robot.kappa(&s).unwrap() - r.kappa).abs() < 1e-15);
        // J_g θ̇ = commanded velocity (no damping above κ0): check against the desired velocity
        // plus the feedback term.
        let v = path.velocity(r.tau);
        let j = robot.jacobian3(&s).unwrap();
        let got = j * nalgebra::Vector3::from_column_slice(&r.rates);
        let k = p.options.feedback_gain;
        for c in 0..3 {
            assert!((got[c] - (v[c] - k * r.error[c])).abs() < 1e-12);
        }
    }
}

#[test]
fn closed_loop_removes_an_initial_offset() {
    // Start the path 1 cm off the actual pose: with K = 10 1/s the error decays like e^{−Kt}.
    let robot = Robot::paper();
    let s = Scenario::paper_initial_state();
    let mut start = robot.pose(&s);
    start.x += 0.01;
    let mut prof = DesiredPath::paper_profiles();
    for p in &mut prof {
        p.duration = 2.0;
    }
    let path = DesiredPath::trapezoid(start, prof).unwrap();
    let opts = PlanOptions { feedback_gain: 10.0, ..PlanOptions::default() };
    let p = plan(&robot, &s, &path, &Method::paper("none").unwrap(), &opts).unwrap();
    let at = |t: f64| p.records.iter().find(|r| (r.t - t).abs() < 1e-9).unwrap();
    // The closed loop is linear in the error: e(t) = e(0)·exp(−K t) exactly (to O(h⁴)).
    for t in [0.1f64, 0.5, 1.0] {
        let expected = -0.01 * (-10.0 * t).exp();
        assert!((at(t).error[1] - expected).abs() < 1e-10, "t={t}");
    }
    assert!(p.final_error().iter().all(|e| e.abs() < 1e-9));
}

#[test]
fn validation_errors_name_the_cause() {
    let path = paper_path_of(2.0);
    let robot = Robot::paper();
    let s = Scenario::paper_initial_state();
    let m = Method::paper("dls").unwrap();
    let err =
        |opts: PlanOptions, m: &Method| plan(&robot, &s, &path, m, &opts).unwrap_err().to_string();
    let d = PlanOptions::default();
    assert!(err(PlanOptions { step: 0.0, ..d }, &m).starts_with("step must be a finite number"));
    assert!(err(PlanOptions { step: 3.0, ..d }, &m).contains("must not exceed the path length"));
    assert!(err(PlanOptions { feedback_gain: -1.0, ..d }, &m).starts_with("feedback_gain"));
    let bad = Method::Dls(DlsOptions { threshold: 0.0, max_damping: [0.0; 3] });
    assert!(err(d, &bad).starts_with("method.threshold must be a finite number > 0"));
    let bad = Method::Dls(DlsOptions { threshold: 0.05, max_damping: [0.0, -1.0, 0.0] });
    assert!(err(d, &bad).starts_with("method.max_damping[2]"));
    // Singular start: θ1 = θ2 = 0 is on the singular surface (M is odd, M(0, 0) = 0).
    let sing = State::new(0.0, vec![0.0, 0.0, 0.3]);
    let e = plan(&robot, &sing, &path, &m, &d).unwrap_err().to_string();
    assert!(e.contains("initial state is singular"), "{e}");
    // Unreachable: a path that runs 40 m away.
    let start = robot.pose(&s);
    let far = [
        Trapezoid { rate: 0.0, ramp: 0.0, duration: 2.0 },
        Trapezoid { rate: 20.0, ramp: 0.5, duration: 2.0 },
        Trapezoid { rate: 0.0, ramp: 0.0, duration: 2.0 },
    ];
    let p = DesiredPath::trapezoid(start, far).unwrap();
    // A path that leaves the workspace is a result, found before tracking: the start only,
    // the stop at the first unreachable sample (the one before it reachable).
    let out = plan(&robot, &s, &p, &m, &d).unwrap();
    assert!(!out.completed());
    let Some(Stop::Workspace { tau, pose }) = out.stop else { panic!("{:?}", out.stop) };
    assert_eq!(out.stop_class(), Some(StopClass::Workspace));
    assert!(!crate::no_qsm::is_reachable(&robot, &pose).unwrap());
    assert_eq!((out.records.len(), out.path_time()), (1, 0.0));
    assert!(crate::no_qsm::is_reachable(&robot, &p.pose(tau - 1e-3)).unwrap());
    assert!(out.stop_reason().unwrap().starts_with("the desired pose at τ ="));
}

#[test]
fn step_count_lands_on_the_end() {
    assert_eq!(step_count(15.0, 1e-3), 15000);
    assert_eq!(step_count(15.0, 0.01), 1500);
    assert_eq!(step_count(15.0, 0.007), 2143);
    assert_eq!(step_count(1.0, 1.0), 1);
}

#[test]
fn reachability_matches_the_workspace_boundary() {
    let robot = Robot::paper();
    let vm = robot.virtual_lengths();
    let reachable = |p: Pose| crate::no_qsm::is_reachable(&robot, &p).unwrap();
    // Fully stretched arm along x: reachable exactly at the outer radius, not beyond.
    let reach = vm.iter().sum::<f64>();
    assert!(reachable(Pose::new(0.0, reach - 1e-9, 0.0)));
    assert!(!reachable(Pose::new(0.0, reach + 1e-6, 0.0)));
    // Every pose of an actual configuration is reachable.
    for k in 0..50 {
        let a = k as f64 * 0.37;
        let s = State::new(a, vec![(2.0 * a).sin() * 3.0, (3.0 * a).cos() * 3.0, a]);
        assert!(reachable(robot.pose(&s)));
    }
}

fn paper_qsm(threshold: f64, max_reconfigurations: usize, duration: f64) -> Result<Plan, Error> {
    let mut m = Method::paper("qsm").unwrap();
    if let Method::Qsm(QsmOptions { threshold: t, max_reconfigurations: r, .. }) = &mut m {
        *t = threshold;
        *r = max_reconfigurations;
    }
    let path = paper_path_of(duration);
    plan(&Robot::paper(), &Scenario::paper_initial_state(), &path, &m, &PlanOptions::default())
}

#[test]
fn qsm_reconfiguration_records_are_consistent() {
    // 4 s of the paper path: one reconfiguration at K1 ≈ 2.51 s.
    let p = paper_qsm(0.05, 20, 4.0).unwrap();
    assert!(p.completed());
    assert_eq!(p.reconfigurations.len(), 1);
    let r = &p.reconfigurations[0];
    let robot = Robot::paper();
    let first = p.records.iter().position(|x| x.phase == Phase::Reconfigure).unwrap();
    let last = p.records.iter().rposition(|x| x.phase == Phase::Reconfigure).unwrap();
    // The trigger state starts the reconfiguration; the path time stands still through it.
    assert_eq!(p.records[first].t, r.t_start);
    assert_eq!(p.records[first].state(), r.start);
    assert!(p.records[first].kappa < 0.05 && p.records[first - 1].kappa >= 0.05);
    assert!(p.records[first..=last].iter().all(|x| x.tau == r.tau));
    assert!((p.records[last].t - r.t_end).abs() < 1e-12);
    assert_eq!(p.records[last].state(), r.end);
    // Tracking resumes one step later from the reached state, at the paused path time.
    assert_eq!(p.records[last + 1].phase, Phase::Track);
    assert!((p.records[last + 1].tau - (r.tau + 1e-3)).abs() < 1e-12);
    // κ after = κ of the reached state, the max-κ state of the pose (checked against a scan).
    assert!((robot.kappa(&r.end).unwrap() - r.kappa_after).abs() < 1e-15);
    let pose = robot.pose(&r.start);
    let mut best: f64 = 0.0;
    for k in 0..3600 {
        let phi0 = (k as f64 * 0.1 - 180.0).to_radians();
        for b in crate::ik::Branch::BOTH {
            if let Ok(s) = crate::ik::position_ik(&robot, &pose, phi0, b) {
                best = best.max(robot.kappa(&s).unwrap());
            }
        }
    }
    assert!(r.kappa_after >= best - 1e-6, "{} vs scan {best}", r.kappa_after);
    // Same end-effector pose before and after (the quasi-self-motion closes the loop).
    let after = robot.pose(&r.end);
    assert!((after.x - pose.x).abs() < 1e-9 && (after.y - pose.y).abs() < 1e-9);
    assert!((after.attitude - pose.attitude).abs() < 1e-9);
    // Time stamps increase; the sampled joint motion respects the rate limit.
    for w in p.records.windows(2) {
        assert!(w[1].t > w[0].t);
        let dt = w[1].t - w[0].t;
        for j in 0..3 {
            let chord = (w[1].joints[j] - w[0].joints[j]).abs() / dt;
            assert!(chord <= 50f64.to_radians() * (1.0 + 1e-6), "{chord} at t = {}", w[0].t);
        }
    }
}

#[test]
fn qsm_failures_are_clear() {
    // κ0 above every reachable κ at the start pose: a result with the diagnosis.
    let p = paper_qsm(0.2, 20, 2.0).unwrap();
    assert!(!p.completed() && p.records.len() == 1);
    let Some(Stop::NoEscape { t, best_kappa, threshold, .. }) = p.stop else { panic!() };
    assert_eq!((t, threshold, p.stop_class()), (0.0, 0.2, Some(StopClass::NoEscape)));
    // κ* is the largest κ on the fiber of the start pose (an independent scan finds no more).
    let robot = Robot::paper();
    let pose = robot.pose(&Scenario::paper_initial_state());
    let mut scan: f64 = 0.0;
    for k in 0..3600 {
        let phi0 = (k as f64 * 0.1 - 180.0).to_radians();
        for b in crate::ik::Branch::BOTH {
            if let Ok(s) = crate::ik::position_ik(&robot, &pose, phi0, b) {
                scan = scan.max(robot.kappa(&s).unwrap());
            }
        }
    }
    assert!(best_kappa < 0.2 && (best_kappa - scan).abs() < 1e-6, "{best_kappa} vs {scan}");
    assert!(p.stop_reason().unwrap().contains("no escape at t = 0.000 s"));
    // The paper path needs three reconfigurations; allow one.
    let p = paper_qsm(0.05, 1, 15.0).unwrap();
    assert_eq!(p.reconfigurations.len(), 1);
    assert_eq!(p.stop_class(), Some(StopClass::ReconfigurationLimit));
    let e = p.stop_reason().unwrap();
    assert!(e.contains("after 1 reconfigurations (method.max_reconfigurations)"), "{e}");
    // It stopped at a trigger: the last record is a tracking record below κ0 or at the limit.
    assert_eq!(p.records.last().unwrap().phase, Phase::Track);
}

#[test]
fn methods_and_integrators_parse_by_name() {
    for name in Method::NAMES {
        let m: Method = name.parse().unwrap();
        assert_eq!(m.name(), name);
        assert_eq!(Some(m), Method::paper(name));
    }
    let e = "qsn".parse::<Method>().unwrap_err().to_string();
    assert!(e.contains("unknown method 'qsn'") && e.contains("qsm"), "{e}");
    for i in [Integrator::Rk4, Integrator::Euler] {
        assert_eq!(i.name().parse::<Integrator>().unwrap(), i);
    }
    let e = "rk5".parse::<Integrator>().unwrap_err().to_string();
    assert_eq!(e, "unknown integrator 'rk5' (expected rk4 or euler)");
}

/// `J_m` against central differences of the real chain from joint 1 to the end-effector
/// (`joint_positions`, base held fixed: the chain relative to `J1` does not involve the CoM),
/// and `det J_m = l1 l2 sin θ2`.
#[test]
fn fixed_base_jacobian_is_the_derivative_of_the_chain() {
    let robot = Robot::paper();
    let l = robot.links();
    let lengths = [l[0].length, l[1].length, l[2].length];
    let chain = |y: &[f64; 4]| {
        let p = robot.joint_positions(&State::new(y[0], y[1..].to_vec()));
        let (j1, e) = (p[0], p[3]);
        [y[0] + y[1] + y[2] + y[3], e[0] - j1[0], e[1] - j1[1]]
    };
    for y in [[0.3, -0.6, 0.47, -0.09], [1.2, 2.0, -0.3, 0.8], [-2.0, 0.1, 2.9, -1.5]] {
        let (_, trig) = Trig3::at(&y);
        let jm = fixed_base_jacobian(&trig, lengths);
        let h = 1e-6;
        for c in 0..3 {
            let (mut a, mut b) = (y, y);
            a[c + 1] += h;
            b[c + 1] -= h;
            let (pa, pb) = (chain(&a), chain(&b));
            for r in 0..3 {
                let fd = (pa[r] - pb[r]) / (2.0 * h);
                assert!((jm[r][c] - fd).abs() < 1e-7 * (1.0 + fd.abs()), "J_m[{r}][{c}]");
            }
        }
        let det = dls::det3(&jm);
        let expect = lengths[0] * lengths[1] * y[2].sin();
        assert!((det - expect).abs() < 1e-12 * (1.0 + expect.abs()), "{det} vs {expect}");
    }
}

/// fixedbase's rates solve `J_m θ̇ = Ẋ_d + K (X_d − X_e)` (not `J_g`).
#[test]
fn fixedbase_rates_solve_the_fixed_base_jacobian() {
    let path = paper_path_of(2.0);
    let p = run(&path, &Method::FixedBase, PlanOptions::default());
    assert!(p.completed());
    let robot = Robot::paper();
    let l = robot.links();
    let lengths = [l[0].length, l[1].length, l[2].length];
    for r in p.records.iter().step_by(250) {
        let y = [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]];
        let (_, trig) = Trig3::at(&y);
        let jm = fixed_base_jacobian(&trig, lengths);
        let (xd, vd) = path.sample(r.tau);
        let pose = robot.pose(&r.state());
        let k = PlanOptions::default().feedback_gain;
        let v = [
            vd[0] + k * (xd.attitude - pose.attitude),
            vd[1] + k * (xd.x - pose.x),
            vd[2] + k * (xd.y - pose.y),
        ];
        for (row, want) in jm.iter().zip(v) {
            let got: f64 = row.iter().zip(&r.rates).map(|(a, b)| a * b).sum();
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
    }
}

/// Found by the `plan` fuzz target: a torque limit of 1 N m on a 687 kg, 8.5 m link admits no
/// time law for the first tracking segment. The plan stops, but with what it computed (the
/// initial record), not with no records at all, and the stop does not blame a reconfiguration
/// the fixed-base method never makes.
#[test]
fn a_tracking_segment_without_a_time_law_keeps_the_initial_record() {
    let robot = Robot::new(
        None,
        Base { mass: 2.2950085811539056, inertia: 10.27351191181393, joint_offset: 0.0 },
        vec![
            Link { mass: 1.0, inertia: 2.9427756422164277, length: 0.5, com: 0.0 },
            Link { mass: 1.0, inertia: 1.0, length: 0.5010753854908776, com: 0.09019607843137255 },
            Link {
                mass: 687.121671403634,
                inertia: 1.8646109714269565,
                length: 8.498167661959975,
                com: 0.09019607843137255,
            },
        ],
    )
    .unwrap();
    let initial = State::new(-2.622745098039216, vec![-2.622745098039216, -3.2, -3.2]);
    let start = robot.pose(&initial);
    let path = DesiredPath::trapezoid(
        start,
        [
            Trapezoid { rate: -0.049661249713893345, ramp: 0.0, duration: 0.16096680289085108 },
            Trapezoid { rate: -0.41015487907225145, ramp: 0.0045098039215686276, duration: 0.1 },
            Trapezoid { rate: -0.5, ramp: 3.937227962632577e-5, duration: 0.1612663965819537 },
        ],
    )
    .unwrap();
    let options = PlanOptions {
        integrator: Integrator::Rk4,
        step: 0.005,
        feedback_gain: 0.0,
        max_joint_rate: 10f64.to_radians(),
        limits: Limits { joint_torque: Some([1.0; 3]), ..Limits::default() },
    };
    let p = plan(&robot, &initial, &path, &Method::FixedBase, &options).unwrap();
    eprintln!("{} records, completed {}, stop {:?}", p.records.len(), p.completed(), p.stop);
    assert!(!p.records.is_empty());
    let r = &p.records[0];
    assert_eq!((r.t, r.tau), (0.0, 0.0));
    assert_eq!(
        [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]],
        [initial.base_attitude, initial.joints[0], initial.joints[1], initial.joints[2]]
    );
    if !p.completed() {
        let why = p.stop_reason().unwrap();
        assert!(!why.contains("reconfiguration"), "{why}");
    }
}

#[test]
fn a_path_that_leaves_the_workspace_stops_there_for_every_length_and_task() {
    // A four-link robot (pose task) and a two-link one (position task) driven straight out
    // along x: the plan stops at its start with a `workspace` stop whose pose is the first
    // one beyond the stretched chain (forward kinematics of the straight arm).
    let four = Robot::new(
        None,
        Base { mass: 300.0, inertia: 40.0, joint_offset: 0.5 },
        (0..4).map(|j| Link::slender_rod(20.0, 2.0 - 0.3 * j as f64)).collect(),
    )
    .unwrap();
    let two = Robot::new(
        None,
        Base { mass: 300.0, inertia: 40.0, joint_offset: 0.5 },
        vec![Link::slender_rod(20.0, 2.0), Link::slender_rod(15.0, 1.6)],
    )
    .unwrap();
    for (robot, task, joints) in
        [(&four, Task::Pose, vec![0.4, -0.5, 0.6, -0.3]), (&two, Task::Position, vec![0.5, -0.9])]
    {
        let s = State::new(0.0, joints);
        let start = robot.pose(&s);
        let total: f64 = robot.virtual_lengths().iter().sum();
        let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: 2.0 };
        let out = [still, Trapezoid { rate: total, ramp: 0.1, duration: 2.0 }, still];
        let path = DesiredPath::trapezoid(start, out).unwrap();
        let m = Method::paper("dls").unwrap();
        let opts = PlanOptions { step: 0.01, ..PlanOptions::default() };
        let p = plan_task(robot, task, &s, &path, &m, &opts).unwrap();
        assert_eq!(p.stop_class(), Some(StopClass::Workspace), "{task:?}: {:?}", p.stop);
        let Some(Stop::Workspace { tau, pose }) = p.stop else { unreachable!() };
        assert_eq!(pose, path.pose(tau));
        assert!(!crate::no_qsm::task_reachable(robot, task, &pose).unwrap());
        let before = path.pose(tau - 0.01);
        assert!(crate::no_qsm::task_reachable(robot, task, &before).unwrap());
        assert_eq!((p.records.len(), p.path_time()), (1, 0.0));
        // The first unreachable pose is at most one step of the path (≤ Σ L̂ · 0.01 s) beyond
        // the stretched chain's reach about the system centre of mass.
        if task == Task::Position {
            let r = pose.x.hypot(pose.y);
            assert!(r > total && r < total * 1.011, "{r} vs {total}");
        }
    }
}

/// The small servicer of `examples/smallsat.toml` (150 kg base, a 4.8 m three-link arm).
fn smallsat() -> Robot {
    let link = |mass: f64, inertia: f64, length: f64| Link { mass, inertia, length, com: 0.5 };
    Robot::new(
        None,
        Base { mass: 150.0, inertia: 25.0, joint_offset: 0.5 },
        vec![link(20.0, 6.6667, 2.0), link(15.0, 4.05, 1.8), link(10.0, 0.8333, 1.0)],
    )
    .unwrap()
}

#[test]
fn a_path_leaving_the_workspace_is_reported_at_once_by_every_method() {
    // A user's scenario near the workspace edge: the small servicer stretches its arm along x
    // at 0.4 m/s under a 30 °/s joint-rate limit; κ falls as the arm stretches, and the path
    // leaves the workspace at τ ≈ 2.28 s. Tracked, qsm reconfigures again and again before
    // the exit. Every method reports it at once: no tracking, no reconfiguration, the start
    // record, the first unreachable sample and its pose in the message.
    let robot = smallsat();
    let s = State::new(0.0, [60.0f64, 30.0, -20.0].map(f64::to_radians).to_vec());
    let start = robot.pose(&s);
    let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: 6.0 };
    let path = DesiredPath::trapezoid(
        start,
        [still, Trapezoid { rate: 0.4, ramp: 0.5, duration: 6.0 }, still],
    )
    .unwrap();
    let h = 0.01;
    let options = PlanOptions { step: h, max_joint_rate: 30f64.to_radians(), ..Default::default() };
    // The exit by hand: ρ = |r_e − L̂3 u_e| first above b̂0 + L̂1 + L̂2 on the step grid.
    let v = robot.virtual_lengths();
    let rho = |tau: f64| {
        let p = path.pose(tau);
        (p.x - v[3] * p.attitude.cos()).hypot(p.y - v[3] * p.attitude.sin())
    };
    let exit = (0..=600).map(|k| k as f64 * h).find(|&tau| rho(tau) > v[0] + v[1] + v[2]);
    let exit = exit.expect("the path leaves the workspace");
    assert!(exit > 2.0 && exit < 2.5, "{exit}");
    for name in ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase"] {
        let method = Method::paper(name).unwrap();
        let p = plan(&robot, &s, &path, &method, &options).unwrap();
        assert!(!p.completed(), "{name}");
        assert_eq!(p.stop_class(), Some(StopClass::Workspace), "{name}: {:?}", p.stop);
        assert!(p.reconfigurations.is_empty() && p.records.len() == 1, "{name}");
        assert_eq!(p.total_time(), 0.0, "{name}");
        let Some(Stop::Workspace { tau, pose }) = p.stop else { panic!("{name}: {:?}", p.stop) };
        assert!((tau - exit).abs() < 1e-9, "{name}: {tau} vs {exit}");
        assert_eq!(pose, path.pose(tau));
        let text = p.stop_reason().unwrap();
        let want = format!(
            "the desired pose at τ = {exit:.2} s (attitude {:.4}°, x {:.4} m, y {:.4} m) is outside",
            pose.attitude.to_degrees(),
            pose.x,
            pose.y
        );
        assert!(text.starts_with(&want) && !text.contains("rad"), "{name}: {text}");
    }
}

#[test]
fn a_path_the_joint_ranges_keep_out_of_reach_is_reported_at_once() {
    // The paper robot with θ2 in [−100°, 100°]: the arm cannot fold, so its wrist point
    // Ĵ3 = r_e − L̂3 u_e stays farther from the system centre of mass than the free chain's
    // annulus allows. A path that draws the wrist straight towards the centre leaves the ranged
    // workspace while staying inside the free one: a `workspace` stop at once, naming the ranges.
    let range = crate::model::JointRange { min: (-100f64).to_radians(), max: 100f64.to_radians() };
    let robot = Robot::paper().with_joint_ranges(vec![None, Some(range), None]).unwrap();
    let v = robot.virtual_lengths();
    let s = Scenario::paper_initial_state();
    let start = robot.pose(&s);
    let (c, sn) = (start.attitude.cos(), start.attitude.sin());
    let wrist = |p: &Pose| [p.x - v[3] * c, p.y - v[3] * sn];
    let w0 = wrist(&start);
    let r0 = w0[0].hypot(w0[1]);
    // The ranged minimum of |b̂0 + L̂1 e^{iθ1} + L̂2 e^{i(θ1+θ2)}| by brute force on a grid
    // (θ1 free, θ2 in its range), against the search's.
    let g = 720;
    let brute = (0..g * g)
        .map(|i| {
            let t1 = -PI + TAU * (i % g) as f64 / g as f64;
            let t2 = range.min + range.width() * (i / g) as f64 / (g - 1) as f64;
            crate::reach::chain_distance(&v[..3], &[t1, t2])
        })
        .fold(f64::INFINITY, f64::min);
    let ws = crate::reach::Workspace::of(&robot, Task::Pose).unwrap();
    let r_min = ws.wrist_range().unwrap().min;
    assert!(r_min <= brute + 1e-12 && brute - r_min < 0.01, "{r_min} vs {brute}");
    let free_min = ((v[1] - v[2]).abs() - v[0]).max(v[0] - v[1] - v[2]).max(0.0);
    assert!(free_min + 1.0 < r_min && r_min + 1.0 < r0, "{free_min} {r_min} {r0}");
    // Straight in by r0 − free_min − 0.5 m over 4 s, the attitude still.
    let travel = r0 - free_min - 0.5;
    let rate = |u: f64| Trapezoid { rate: -travel * u / r0 / 3.5, ramp: 0.5, duration: 4.0 };
    let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: 4.0 };
    let path = DesiredPath::trapezoid(start, [still, rate(w0[0]), rate(w0[1])]).unwrap();
    let h = 0.01;
    let tol = crate::reach::RANGE_REACH_TOLERANCE * v[..3].iter().sum::<f64>();
    let dist = |tau: f64| {
        let w = wrist(&path.pose(tau));
        w[0].hypot(w[1])
    };
    let exit = (0..=400).map(|k| k as f64 * h).find(|&tau| dist(tau) < r_min - tol).unwrap();
    let options = PlanOptions { step: h, ..Default::default() };
    for name in ["dls", "qsm"] {
        let p = plan(&robot, &s, &path, &Method::paper(name).unwrap(), &options).unwrap();
        assert_eq!(p.stop_class(), Some(StopClass::Workspace), "{name}: {:?}", p.stop);
        assert!(p.records.len() == 1 && p.reconfigurations.is_empty(), "{name}");
        let Some(Stop::JointRangeReach { tau, pose, distance, reach, wrist: true }) = p.stop else {
            panic!("{name}: {:?}", p.stop)
        };
        assert!((tau - exit).abs() < 1e-9 && (distance - dist(tau)).abs() < 1e-12, "{tau}");
        assert_eq!(reach.0, r_min);
        // Inside the free chain's workspace: the ranges are the cause, and the text says so.
        assert!(crate::no_qsm::is_reachable(&robot, &pose).unwrap());
        let text = p.stop_reason().unwrap();
        assert!(text.contains("joint ranges (link[j].angle_range_deg) allow"), "{text}");
        assert!(text.contains("wrist point") && !text.contains("rad"), "{text}");
    }
}

#[test]
fn an_unresolved_step_says_use_a_smaller_step_only_where_one_helps() {
    // fixedbase on the paper path with explicit Euler at 0.5 s: the step is too coarse for a
    // bounded motion. The stop says so, and a 16 times smaller step indeed completes the path.
    let robot = Robot::paper();
    let s = Scenario::paper_initial_state();
    let path = paper_path_of(15.0);
    let coarse = PlanOptions { step: 0.5, integrator: Integrator::Euler, ..Default::default() };
    let p = plan(&robot, &s, &path, &Method::FixedBase, &coarse).unwrap();
    let Some(Stop::Unresolved { smaller_step_helps: true, .. }) = p.stop else {
        panic!("{:?}", p.stop)
    };
    let text = p.stop_reason().unwrap();
    assert!(text.ends_with("use a smaller step") && !text.contains("rad"), "{text}");
    let fine = PlanOptions { step: 0.5 / 16.0, ..coarse };
    assert!(plan(&robot, &s, &path, &Method::FixedBase, &fine).unwrap().completed());
    // The same on the C¹ clock of a declared acceleration limit.
    let limits = Limits { joint_accel: Some(100f64.to_radians()), ..Limits::default() };
    let p = plan(&robot, &s, &path, &Method::FixedBase, &PlanOptions { limits, ..coarse }).unwrap();
    assert!(
        matches!(p.stop, Some(Stop::Unresolved { smaller_step_helps: true, .. })),
        "{:?}",
        p.stop
    );
    // fixedbase driving the small servicer's arm through θ2 = 0, where det J_m = l1 l2 sin θ2
    // vanishes and its rates diverge: no step gets it through. The stop names the cause and
    // does not suggest a smaller step; smaller steps stop too, short of the path's end.
    let robot = smallsat();
    let s = State::new(0.0, [60.0f64, 30.0, -20.0].map(f64::to_radians).to_vec());
    let still = Trapezoid { rate: 0.0, ramp: 0.0, duration: 6.0 };
    let inward = Trapezoid { rate: -0.2, ramp: 0.5, duration: 6.0 };
    let path = DesiredPath::trapezoid(robot.pose(&s), [still, inward, still]).unwrap();
    // (The last case on the C¹ clock of a declared acceleration limit: the same rule.)
    let smooth = Limits { joint_accel: Some(100f64.to_radians()), ..Limits::default() };
    for (h, limits) in [
        (0.01, Limits::default()),
        (0.001, Limits::default()),
        (0.0002, Limits::default()),
        (0.01, smooth),
    ] {
        let options = PlanOptions { step: h, limits, ..Default::default() };
        let p = plan(&robot, &s, &path, &Method::FixedBase, &options).unwrap();
        let Some(Stop::Unresolved { smaller_step_helps: false, .. }) = p.stop else {
            panic!("h {h}: {:?}", p.stop)
        };
        assert!(p.path_time() < 3.0, "h {h}: {}", p.path_time());
        let theta2 = p.records.last().unwrap().joints[1];
        assert!(theta2.sin().abs() < 0.1, "h {h}: θ2 = {}°", theta2.to_degrees());
        let text = p.stop_reason().unwrap();
        assert!(!text.contains("smaller step") && text.contains("does not avoid"), "{text}");
    }
}

#[test]
fn a_rate_limit_stop_names_the_joint_ranges_when_they_exclude_the_best_target() {
    // The paper robot with θ1 within ±60° and θ3 within ±5° of state S, on the paper path at
    // twice its rates under a 10 °/s limit: right after a reconfiguration tracking still needs
    // a joint rate above the limit, and the max-κ configuration of that pose (a brute-force
    // scan of its fiber, ranges ignored) lies outside the ranges. The stop says so, not that
    // the path is too fast.
    let s = Scenario::paper_initial_state();
    let widths = [Some(60f64), None, Some(5.0)];
    let ranges = s
        .joints
        .iter()
        .zip(widths)
        .map(|(&q, w)| {
            w.map(|w| crate::model::JointRange { min: q - w.to_radians(), max: q + w.to_radians() })
        })
        .collect();
    let robot = Robot::paper().with_joint_ranges(ranges).unwrap();
    let mut profiles = DesiredPath::paper_profiles();
    for p in &mut profiles {
        p.rate *= 2.0;
    }
    let path = DesiredPath::trapezoid(robot.pose(&s), profiles).unwrap();
    let options =
        PlanOptions { step: 0.01, max_joint_rate: 10f64.to_radians(), ..Default::default() };
    let p = plan(&robot, &s, &path, &Method::paper("qsm").unwrap(), &options).unwrap();
    let Some(Stop::JointRateLimit { excluded_by_ranges: true, .. }) = p.stop else {
        panic!("{:?}", p.stop)
    };
    let text = p.stop_reason().unwrap();
    assert!(text.contains("joint ranges (link[j].angle_range_deg) exclude"), "{text}");
    assert!(!text.contains("too fast") && !text.contains("rad"), "{text}");
    let last = p.records.last().unwrap();
    let mut best: Option<(f64, State)> = None;
    for k in 0..36_000 {
        let phi0 = (k as f64 * 0.01 - 180.0).to_radians();
        for b in crate::ik::Branch::BOTH {
            if let Ok(st) = crate::ik::position_ik(&robot, &last.pose, phi0, b) {
                let kappa = robot.kappa(&st).unwrap();
                if best.as_ref().is_none_or(|(k0, _)| kappa > *k0) {
                    best = Some((kappa, st));
                }
            }
        }
    }
    let (_, best) = best.unwrap();
    // (Angles of the scan are wrapped; a range holds the configuration in any turn.)
    let outside = best
        .joints
        .iter()
        .zip(robot.joint_ranges())
        .any(|(&q, r)| r.is_some_and(|r| (-2..=2).all(|t| !r.contains(q + t as f64 * TAU))));
    assert!(outside, "the max-κ configuration {:?} is inside the ranges", best.joints);
}
