//! Spatial quasi-self-motion (`qsm`, `lookahead`) on the UR5 example and an anthropomorphic
//! arm of our own: the done-when contract of exact tracking with reconfigurations.

use ffsr::planner::{Phase, Stop, StopClass, Target};
use ffsr::spatial::{
    LoopOptions, PosePath, PoseWaypoint, SpatialQsmOptions, SpatialRobot, Tracking, TrackingMethod,
    TrackingScenario, robot_from_urdf, urdf_joint_limits,
};
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::OnceLock;

const UR5: &str = include_str!("../../../../tests/data/ur5_on_satellite.urdf");
const ANTHRO: &str = include_str!("../../../../tests/data/anthro6_on_satellite.urdf");

/// The scenario of examples/ur5_satellite.toml with `method` at `step`.
pub(super) fn ur5_scenario(method: TrackingMethod, step: f64) -> (SpatialRobot, TrackingScenario) {
    let start = Setup {
        urdf: UR5,
        ee: "tool0",
        joints_deg: [10.0, -70.0, 90.0, -110.0, 30.0, 0.0],
        time: 10.0,
        displacement: Vector3::new(-0.04, 0.0, 0.0),
        rotation_deg: Vector3::new(0.0, 0.0, 60.0),
    };
    start.scenario(method, step)
}

/// The anthropomorphic arm of tests/data/anthro6_shoulder.toml: the wrist centre crosses the
/// shoulder axis (`none` diverges at 2.67 s).
pub(super) fn anthro_shoulder(
    method: TrackingMethod,
    step: f64,
) -> (SpatialRobot, TrackingScenario) {
    let start = Setup {
        urdf: ANTHRO,
        ee: "tool",
        joints_deg: [0.0, -60.0, 170.0, 0.0, 40.0, 0.0],
        time: 8.0,
        displacement: Vector3::new(-0.2, 0.0, 0.0),
        rotation_deg: Vector3::zeros(),
    };
    start.scenario(method, step)
}

/// The same arm stretching its tool 45 cm forward, through the elbow singularity at the edge
/// of its workspace and beyond it (`dls` loses the path there, a `workspace` stop).
fn anthro_stretch(method: TrackingMethod, step: f64) -> (SpatialRobot, TrackingScenario) {
    let start = Setup {
        urdf: ANTHRO,
        ee: "tool",
        joints_deg: [0.0, -20.0, 60.0, 0.0, 40.0, 0.0],
        time: 8.0,
        displacement: Vector3::new(0.45, 0.0, 0.0),
        rotation_deg: Vector3::zeros(),
    };
    start.scenario(method, step)
}

/// A scenario: a URDF robot at the identity base orientation, one waypoint (relative to the
/// start pose), 10 1/s of feedback, 50 °/s.
struct Setup {
    urdf: &'static str,
    ee: &'static str,
    joints_deg: [f64; 6],
    time: f64,
    displacement: Vector3<f64>,
    rotation_deg: Vector3<f64>,
}

impl Setup {
    fn scenario(&self, method: TrackingMethod, step: f64) -> (SpatialRobot, TrackingScenario) {
        let robot = robot_from_urdf(self.urdf, Some(self.ee)).unwrap();
        let limits = urdf_joint_limits(self.urdf, &robot).unwrap();
        let joints: Vec<f64> = self.joints_deg.iter().map(|v| v.to_radians()).collect();
        let r0 = UnitQuaternion::identity();
        let start = robot.kinematics(&r0, &joints).unwrap().ee_pose;
        let end = PoseWaypoint {
            time: self.time,
            position: start.translation.vector + self.displacement,
            orientation: UnitQuaternion::from_scaled_axis(self.rotation_deg.map(f64::to_radians))
                * start.rotation,
        };
        let s = TrackingScenario {
            base_orientation: r0,
            joints,
            path: PosePath::new(start, &[end]).unwrap(),
            method,
            step,
            feedback_gain: 10.0,
            limits,
            max_joint_rate: Some(50f64.to_radians()),
            declared: ffsr::planner::Limits::none(),
        };
        (robot, s)
    }
}

fn qsm() -> TrackingMethod {
    TrackingMethod::Qsm(options(3e-3))
}

/// The default options at threshold `k0` with the CLI's default margin (2 %).
pub(super) fn options(k0: f64) -> SpatialQsmOptions {
    SpatialQsmOptions { threshold: k0, margin: 0.02 * k0, ..SpatialQsmOptions::default() }
}

type Planned = (SpatialRobot, TrackingScenario, Tracking);

/// The UR5 qsm plan at the example's 1 ms step, computed once for the tests that share it.
fn ur5_qsm() -> &'static Planned {
    static PLAN: OnceLock<Planned> = OnceLock::new();
    PLAN.get_or_init(|| {
        let (robot, s) = ur5_scenario(qsm(), STEP);
        let plan = robot.track(&s).unwrap();
        (robot, s, plan)
    })
}

/// The example's step (at 10 ms RK4 the tracking error after the loop reaches 1e-9 rad).
const STEP: f64 = 0.001;

/// The base orientation re-integrated from the recorded joints alone, by a computation of
/// our own: per record interval the chord rates `q̇ = Δq/Δt` at the midpoint joints, the
/// base body rate from the angular momentum `H̃_ω ω̃0 + H̃_q q̇ = 0` (the library's momentum
/// matrices at `R0 = I`, `ω̃0 = −H̃_ω⁻¹ H̃_q q̇`), and `R0 ← R0 exp([ω̃0 Δt]ₓ)`. Returns the
/// largest angle between it and the recorded base orientation.
pub(super) fn reintegrated_base_error(robot: &SpatialRobot, plan: &Tracking) -> f64 {
    let r = &plan.records;
    let mut r0 = r[0].base.rotation;
    let mut worst: f64 = 0.0;
    for w in r.windows(2) {
        let dt = w[1].t - w[0].t;
        let mid: Vec<f64> =
            w[0].joints.iter().zip(&w[1].joints).map(|(a, b)| 0.5 * (a + b)).collect();
        let qd: Vec<f64> =
            w[0].joints.iter().zip(&w[1].joints).map(|(a, b)| (b - a) / dt).collect();
        let k = robot.kinematics(&UnitQuaternion::identity(), &mid).unwrap();
        let hw = k.momentum_base.fixed_view::<3, 3>(3, 0).into_owned();
        let hq = k.momentum_joints.rows(3, 3).into_owned();
        let h = hq * nalgebra::DVector::from_column_slice(&qd);
        let omega = -(hw.try_inverse().unwrap() * Vector3::new(h[0], h[1], h[2]));
        r0 *= UnitQuaternion::from_scaled_axis(omega * dt);
        worst = worst.max(r0.angle_to(&w[1].base.rotation));
    }
    worst
}

/// The done-when contract of a completed plan with reconfigurations.
fn check_contract(robot: &SpatialRobot, s: &TrackingScenario, plan: &Tracking, threshold: f64) {
    assert!(plan.completed(), "{:?}", plan.stop);
    let track: Vec<_> = plan.tracking_records().collect();
    assert!(!track.is_empty());
    for r in &track {
        assert!(
            r.error_position <= 1e-9 && r.error_orientation <= 1e-9,
            "t {}: {} m {} rad",
            r.t,
            r.error_position,
            r.error_orientation
        );
        assert!(r.kappa >= threshold, "t {}: κ {}", r.t, r.kappa);
    }
    let limit = s.max_joint_rate.unwrap();
    assert!(
        plan.max_joint_rate() <= limit * (1.0 + 1e-9),
        "{}",
        plan.max_joint_rate().to_degrees()
    );
    for c in &plan.reconfigurations {
        assert!(c.closure_position <= 1e-9 && c.closure_orientation <= 1e-9, "{c:?}");
        assert!(c.residual <= 1e-12);
        // The recorded base reached the target orientation.
        assert!(
            c.base_end.angle_to(&c.base_target) < 1e-10,
            "{}",
            c.base_end.angle_to(&c.base_target)
        );
        assert!(c.kappa_after >= threshold);
    }
    // Records: uniform global time, the path time paused exactly over the loops.
    let h = s.step;
    for w in plan.records.windows(2) {
        assert!((w[1].t - w[0].t - h).abs() < 1e-9, "{} {}", w[0].t, w[1].t);
        if w[1].phase == Phase::Reconfigure {
            assert_eq!(w[1].tau, w[0].tau);
        }
    }
    let paused: f64 = plan.reconfigurations.iter().map(|c| c.duration).sum();
    let last = plan.records.last().unwrap();
    assert!((last.t - last.tau - paused).abs() < 1e-9);
    assert!((last.tau - s.path.duration()).abs() < 1e-12);
    let err = reintegrated_base_error(robot, plan);
    assert!(err < 1e-6, "re-integrated base orientation off by {err} rad");
}

#[test]
fn ur5_qsm_reconfigures_once_across_the_wrist_singularity_and_tracks_exactly() {
    let (robot, s, plan) = ur5_qsm();
    check_contract(robot, s, plan, 3e-3);
    assert_eq!(plan.reconfigurations.len(), 1);
    let c = &plan.reconfigurations[0];
    assert!(c.duration <= 2.7, "stretch goal: {}", c.duration);
    let total = plan.records.last().unwrap().t;
    assert!(total <= 12.7, "stretch goal: {total}");
    // The trigger is where exact tracking would first fall below κ0 (4.05 s at 1 ms).
    assert!((c.tau - 4.05).abs() < 0.02, "{}", c.tau);
    // The loop crosses det J_g = 0 (exact tracking never can) and the base turns.
    assert!(c.sheet_change);
    assert!(c.rotation.norm() > 1f64.to_radians());
    assert!(c.future_clear && c.screened >= 1 && c.clear >= 1);
    // The reconfiguration records: path paused, end-effector away from the path and back.
    let loop_records: Vec<_> =
        plan.records.iter().filter(|r| r.phase == Phase::Reconfigure).collect();
    assert_eq!(loop_records.len() as f64, (c.duration / s.step).round() - 1.0);
    assert!(loop_records.iter().all(|r| r.tau == c.tau));
    assert!(loop_records.iter().any(|r| r.error_position > 0.05));
    // The joint rates of the loop are the finite differences of its joints (the time law
    // and its inversion agree): central differences against the recorded rates.
    let r = &plan.records;
    for k in 1..r.len() - 1 {
        if r[k - 1].phase == Phase::Reconfigure
            && r[k].phase == Phase::Reconfigure
            && r[k + 1].phase == Phase::Reconfigure
        {
            for i in 0..6 {
                let fd = (r[k + 1].joints[i] - r[k - 1].joints[i]) / (2.0 * s.step);
                assert!(
                    (fd - r[k].rates[i]).abs() < 2e-2,
                    "t {} joint {i}: {fd} vs {}",
                    r[k].t,
                    r[k].rates[i]
                );
            }
        }
    }
}

#[test]
fn ur5_lookahead_reconfigures_before_the_motion_and_never_pauses() {
    let method = TrackingMethod::Lookahead(SpatialQsmOptions {
        threshold: 3e-3,
        ..SpatialQsmOptions::default()
    });
    let (robot, s) = ur5_scenario(method, STEP);
    let plan = robot.track(&s).unwrap();
    check_contract(&robot, &s, &plan, 3e-3);
    assert_eq!(plan.reconfigurations.len(), 1, "{:?}", plan.reconfigurations);
    let c = &plan.reconfigurations[0];
    assert_eq!((c.tau, c.t_start), (0.0, 0.0));
    assert_eq!(c.trigger, ffsr::planner::Trigger::Preparatory);
    assert!(c.future_clear);
    assert!(c.duration <= 3.7, "{}", c.duration);
    let total = plan.records.last().unwrap().t;
    assert!(total <= 13.7, "{total}");
    // The first records are the loop; tracking starts at its end and never pauses again.
    assert_eq!(plan.records[0].phase, Phase::Reconfigure);
    let first_track = plan.records.iter().position(|r| r.phase == Phase::Track).unwrap();
    assert!(plan.records[first_track..].iter().all(|r| r.phase == Phase::Track));
}

#[test]
fn dls_on_the_same_path_leaves_a_tracking_error_that_qsm_does_not() {
    // The comparison that motivates qsm: dls through the wrist singularity.
    let (robot, s) = ur5_scenario(TrackingMethod::Dls { threshold: 3e-3, max_damping: 1e-3 }, STEP);
    let dls = robot.track(&s).unwrap();
    assert!(dls.completed());
    assert!(dls.max_error_position() > 1e-3, "{}", dls.max_error_position());
    let (_, _, plan) = ur5_qsm();
    assert!(plan.max_error_position() < 1e-9);
}

#[test]
fn anthropomorphic_arm_passes_its_shoulder_singularity_with_qsm_and_lookahead() {
    let (robot, s) =
        anthro_shoulder(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 10.0 }, 0.005);
    let none = robot.track(&s).unwrap();
    assert!(!none.completed(), "the path does cross the singularity");
    for (method, prep) in [
        (TrackingMethod::Qsm(options(1e-3)), false),
        (TrackingMethod::Lookahead(options(1e-3)), true),
    ] {
        // 2 ms: the re-integration check is second order in the step (7.9e-7 rad at 5 ms).
        let (robot, s) = anthro_shoulder(method, 0.002);
        let plan = robot.track(&s).unwrap();
        check_contract(&robot, &s, &plan, 1e-3);
        assert_eq!(plan.reconfigurations.len(), 1, "{}", method.name());
        let c = &plan.reconfigurations[0];
        assert_eq!(c.tau == 0.0, prep, "{}: τ {}", method.name(), c.tau);
        assert!(c.future_clear);
        // A few degrees of base rotation move the wrist centre off the shoulder axis's path.
        assert!(c.rotation.norm() > 1f64.to_radians() && c.rotation.norm() < 24f64.to_radians());
    }
}

#[test]
fn where_no_target_keeps_the_path_clear_the_plan_stops_typed() {
    // Stretching out of the workspace: independent evidence first, dls loses the path with
    // the desired pose beyond the arm's reach.
    let dls = TrackingMethod::Dls { threshold: 1e-3, max_damping: 1e-4 };
    let (robot, s) = anthro_stretch(dls, 0.01);
    assert_eq!(robot.track(&s).unwrap().stop_class(), Some(StopClass::Workspace));
    // No sampled configuration of the pose keeps the rest of the path clear: target
    // `lookahead` stops at the first trigger.
    let o = SpatialQsmOptions { target: Target::Lookahead, ..options(1e-3) };
    let (robot, s) = anthro_stretch(TrackingMethod::Qsm(o), 0.01);
    let plan = robot.track(&s).unwrap();
    assert!(!plan.completed());
    assert_eq!(plan.stop_class(), Some(StopClass::NoEscape), "{:?}", plan.stop);
    let Some(Stop::NoClearTarget { screened, candidates, .. }) = plan.stop else {
        panic!("{:?}", plan.stop)
    };
    assert!(screened > 0 && screened <= candidates);
    assert!(plan.reconfigurations.is_empty());
    // The partial plan up to the stop tracked exactly, above κ0.
    assert!(plan.max_error_position() < 1e-8 && plan.min_kappa_tracking() >= 1e-3);
    // The default `nearest` reconfigures without a clear future and keeps re-triggering:
    // it ends at its reconfiguration limit, typed too.
    let o = SpatialQsmOptions { max_reconfigurations: 2, ..options(1e-3) };
    let (robot, s) = anthro_stretch(TrackingMethod::Qsm(o), 0.01);
    let plan = robot.track(&s).unwrap();
    assert_eq!(plan.stop_class(), Some(StopClass::ReconfigurationLimit), "{:?}", plan.stop);
    assert_eq!(plan.reconfigurations.len(), 2);
    assert!(plan.reconfigurations.iter().all(|c| !c.future_clear));
    for c in &plan.reconfigurations {
        assert!(c.closure_position <= 1e-9 && c.closure_orientation <= 1e-9);
    }
    // κ0 above every configuration within the sampled base rotations: no escape at all.
    let (robot, s) = ur5_scenario(TrackingMethod::Qsm(options(0.05)), 0.01);
    let plan = robot.track(&s).unwrap();
    let Some(Stop::NoEscape { best_kappa, tau, .. }) = plan.stop else { panic!("{:?}", plan.stop) };
    assert!(best_kappa < 0.05 && tau == 0.0);
}

#[test]
fn every_work_sizing_option_is_checked_up_front() {
    let field = |o: SpatialQsmOptions| {
        let (robot, s) = ur5_scenario(TrackingMethod::Qsm(o), 0.01);
        match robot.track(&s) {
            Err(ffsr::Error::InvalidParameter { field, .. }) => field,
            other => panic!("{other:?}"),
        }
    };
    let d = options(3e-3);
    let solver = d.solver;
    assert_eq!(field(SpatialQsmOptions { threshold: -1.0, ..d }), "method.threshold");
    assert_eq!(field(SpatialQsmOptions { margin: f64::NAN, ..d }), "method.margin");
    assert_eq!(
        field(SpatialQsmOptions { max_reconfigurations: 0, ..d }),
        "method.max_reconfigurations"
    );
    assert_eq!(field(SpatialQsmOptions { directions: 100_000, ..d }), "method.directions");
    assert_eq!(field(SpatialQsmOptions { radius_step: 0.0, ..d }), "method.radius_step_deg");
    assert_eq!(field(SpatialQsmOptions { max_rotation: 3.0, ..d }), "method.max_rotation_deg");
    assert_eq!(field(SpatialQsmOptions { screen_dt: 1.0, ..d }), "method.screen_dt");
    assert_eq!(field(SpatialQsmOptions { screened: 1 << 40, ..d }), "method.screened");
    assert_eq!(field(SpatialQsmOptions { loops: 0, ..d }), "method.loops");
    // Directions × rays × roots: the fiber budget.
    let fine = SpatialQsmOptions { directions: 200, radius_step: 0.1f64.to_radians(), ..d };
    assert_eq!(field(fine), "method.directions");
    let s = |solver| SpatialQsmOptions { solver, ..d };
    assert_eq!(field(s(LoopOptions { harmonics: 13, ..solver })), "method.harmonics");
    assert_eq!(field(s(LoopOptions { quadrature_steps: 8, ..solver })), "method.quadrature_steps");
    assert_eq!(
        field(s(LoopOptions { newton_iterations: 51, ..solver })),
        "method.newton_iterations"
    );
    assert_eq!(field(s(LoopOptions { time_iterations: 101, ..solver })), "method.time_iterations");
    // Without a rate limit the loops cannot be timed.
    let (robot, mut sc) = ur5_scenario(TrackingMethod::Qsm(d), 0.01);
    sc.max_joint_rate = None;
    sc.limits.clear();
    match robot.track(&sc) {
        Err(ffsr::Error::InvalidParameter { field, .. }) => {
            assert_eq!(field, "max_joint_rate_deg_s")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn projected_steps_beside_a_wrist_singularity_keep_the_path_and_the_momentum() {
    // The PUMA-like arm turning q5 from 12° to −12° at a coarse 5 ms: RK4 alone leaves up to
    // 1e-6 rad beside the singularity (κ ≈ 2e-5); each step is projected onto the path.
    let start = Setup {
        urdf: include_str!("../../../../tests/data/puma560_on_satellite.urdf"),
        ee: "tool",
        joints_deg: [10.0, -40.0, 20.0, 30.0, 12.0, 10.0],
        time: 10.0,
        displacement: Vector3::new(0.0369359, -0.0145991, 0.0123166),
        rotation_deg: Vector3::new(-7.49579, -22.427, -4.10424),
    };
    let (robot, s) =
        start.scenario(TrackingMethod::None { kappa_floor: 1e-6, blowup_rate: 1e4 }, 0.005);
    let plan = robot.track(&s).unwrap();
    assert!(plan.completed(), "{:?}", plan.stop);
    assert!(plan.min_kappa() < 1e-4, "{}", plan.min_kappa());
    assert!(plan.max_error_position() <= 1e-9 && plan.max_error_orientation() <= 1e-9);
    // The projection turns the base by the momentum map of its joint correction: the base
    // re-integrated from the recorded joints alone agrees (to the check's own O(h²) error).
    let err = reintegrated_base_error(&robot, &plan);
    assert!(err < 1e-5, "re-integrated base orientation off by {err} rad");
}
