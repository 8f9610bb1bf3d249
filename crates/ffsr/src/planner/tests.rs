use super::engine::step_count;
use super::fixedbase::jacobian as fixed_base_jacobian;
use super::*;
use crate::kinematics::{Pose, Trig3};
use crate::model::{Base, Link};
use crate::path::Trapezoid;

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
    // A path that leaves the workspace is a result: tracked up to the last reachable sample.
    let out = plan(&robot, &s, &p, &m, &d).unwrap();
    assert!(!out.completed());
    let Some(Stop::Workspace { tau, pose }) = out.stop else { panic!("{:?}", out.stop) };
    assert_eq!(out.stop_class(), Some(StopClass::Workspace));
    assert!(!crate::no_qsm::is_reachable(&robot, &pose).unwrap());
    assert!((out.path_time() - (tau - 1e-3)).abs() < 1e-12, "{} vs {tau}", out.path_time());
    assert!(crate::no_qsm::is_reachable(&robot, &p.pose(out.path_time())).unwrap());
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
    // along x: tracking stops at the last reachable sample with a `workspace` stop whose pose
    // is the first one beyond the stretched chain (forward kinematics of the straight arm).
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
        assert!((p.path_time() - (tau - 0.01)).abs() < 1e-12);
        // The first unreachable pose is at most one step of the path (≤ Σ L̂ · 0.01 s) beyond
        // the stretched chain's reach about the system centre of mass.
        if task == Task::Position {
            let r = pose.x.hypot(pose.y);
            assert!(r > total && r < total * 1.011, "{r} vs {total}");
        }
    }
}
