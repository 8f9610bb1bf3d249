use super::generate::{MAX_DURATION, STEP};
use super::*;
use crate::no_qsm::{QsmClass, classify_pose, is_reachable};
use crate::planner::Phase;

#[test]
fn the_study_threshold_is_the_methods_threshold() {
    assert_eq!(Method::paper("dls").unwrap().threshold(), Some(THRESHOLD));
    assert_eq!(Method::paper("qsm").unwrap().threshold(), Some(THRESHOLD));
}

#[test]
fn cases_are_a_function_of_seed_and_index() {
    let a = generate(7, 6);
    assert_eq!(a, generate(7, 6));
    // Independent of how many cases are generated and in which order.
    assert_eq!(a[4], generate_case(7, 4));
    assert_eq!(&generate(7, 3)[..], &a[..3]);
    let b = generate(8, 6);
    assert!(a.iter().zip(&b).all(|(x, y)| x.robot() != y.robot()));
    for (i, c) in a.iter().enumerate() {
        assert_eq!(c.index(), i);
        assert_eq!(c.aim(), if i % 3 == 2 { Aim::Free } else { Aim::Singular });
        if i % 3 == 1 {
            assert_eq!(c.shape(), "line");
        }
        if i % 3 == 0 {
            assert_eq!(c.shape(), "waypoints");
        }
    }
}

#[test]
fn cases_meet_the_generator_contract() {
    let limit = PlanOptions::default().max_joint_rate;
    for c in generate(21, 12) {
        let r = c.robot();
        let b = r.base();
        assert!((50.0..=5000.0).contains(&b.mass), "{b:?}");
        assert!(b.inertia > 0.0 && b.joint_offset > 0.0);
        for l in r.links() {
            assert!((5.0..=300.0).contains(&l.mass), "{l:?}");
            assert!((0.5..=8.0).contains(&l.length), "{l:?}");
            assert!((0.3..=0.7).contains(&l.com), "{l:?}");
            let rod = l.mass * l.length * l.length / 12.0;
            assert!(l.inertia >= 0.49 * rod && l.inertia <= 1.51 * rod, "{l:?}");
        }
        // The start: κ ≥ 2κ0 with quasi-self-motion, and the state is exactly the degrees.
        let s = c.initial();
        assert_eq!(s.base_attitude, c.base_attitude_deg().to_radians());
        assert!(r.kappa(s).unwrap() >= 2.0 * THRESHOLD);
        assert_eq!(classify_pose(r, &r.pose(s)).unwrap().class, QsmClass::QuasiSelfMotion);
        // The path: starts at the start pose, ends at the last waypoint, within the workspace
        // at every step of the planner, 2–40 s.
        let p = c.path();
        assert_eq!(p.start(), r.pose(s));
        let last = c.waypoints().last().unwrap();
        assert_eq!(p.duration(), last.t);
        assert!((2.0..=MAX_DURATION).contains(&p.duration()));
        let n = (p.duration() / STEP).ceil() as usize;
        assert!(
            (0..=n).all(|k| is_reachable(r, &p.pose((k as f64 * STEP).min(p.duration()))).unwrap())
        );
        // Away from singularities (κ ≥ 2κ0) plain RMRC stays within the joint-rate limit.
        let plan = c.scenario("none").unwrap().run().unwrap();
        let fast = plan
            .records
            .iter()
            .filter(|rec| rec.phase == Phase::Track && rec.kappa >= 2.0 * THRESHOLD)
            .flat_map(|rec| rec.rates)
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(fast <= limit, "case {}: {} °/s at κ ≥ 2κ0", c.index(), fast.to_degrees());
        // Singular-aimed paths take plain RMRC below κ0.
        if c.aim() == Aim::Singular {
            assert!(plan.min_tracking_kappa() < THRESHOLD, "case {}", c.index());
        }
    }
}

#[test]
fn quantiles_interpolate_between_order_statistics() {
    assert_eq!(Quantiles::of(&[]), None);
    let q = Quantiles::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
    assert_eq!(q.median, 2.5);
    // 0.95·3 = 2.85: between the third (3) and fourth (4) value.
    assert!((q.p95 - 3.85).abs() < 1e-15);
    let q = Quantiles::of(&[5.0]).unwrap();
    assert_eq!((q.median, q.p95), (5.0, 5.0));
}

#[test]
fn summaries_count_classes_and_completed_cases() {
    let metrics = |added: f64| Metrics {
        went_below_threshold: added > 0.0,
        min_tracking_kappa: 0.1,
        max_tracking_error_position: 1e-12,
        max_tracking_error_attitude: 1e-13,
        reconfigurations: 1,
        pauses: usize::from(added > 0.0),
        added_time: added,
        total_time: 10.0 + added,
        max_joint_rate: 0.5,
        limit_violations: 0,
    };
    let done =
        |added| Outcome { method: "qsm", completed: true, stop: None, metrics: metrics(added) };
    let stopped = |stop| Outcome {
        method: "qsm",
        completed: false,
        stop: Some(StopRecord::from(&stop)),
        metrics: metrics(100.0),
    };
    let no_escape = Stop::NoEscape { t: 1.0, tau: 1.0, best_kappa: 0.01, threshold: THRESHOLD };
    let solver =
        Stop::Solver { t: 2.0, tau: 1.0, cause: Error::NoConvergence { what: "x".into() } };
    let all =
        [done(1.0), done(3.0), stopped(no_escape.clone()), stopped(solver), stopped(no_escape)];
    let s = summarize("qsm", &all.iter().collect::<Vec<_>>());
    assert_eq!((s.cases, s.completed), (5, 2));
    assert_eq!(s.completion_rate, 0.4);
    let count = |c: StopClass| s.stop_classes.iter().find(|x| x.0 == c).unwrap().1;
    assert_eq!(
        (count(StopClass::NoEscape), count(StopClass::Solver), count(StopClass::Singular)),
        (2, 1, 0)
    );
    assert_eq!(s.stop_classes.len(), StopClass::ALL.len());
    // Quantiles over the completed cases only.
    assert_eq!(s.added_time.unwrap().median, 2.0);
    assert_eq!(s.went_below_threshold, 5);
}
