//! End-to-end tests of the inverse-dynamics outputs: `reduced_inertia` of `ffsr eval`, the
//! torque columns of trajectory.csv and the `max_joint_*` fields of summary.json, checked
//! against the written numbers themselves by independent routes (the work–energy identity on
//! the CSV, chords of the rate columns, a two-link closed form).

// Index loops mirror the matrix indices.
#![allow(clippy::needless_range_loop)]

use super::common::{ffsr, json, num};
use serde_json::Value;

#[test]
fn eval_reports_the_reduced_inertia() {
    let v = json(&["eval", "--format", "json"]);
    let h = v["reduced_inertia"].as_array().unwrap();
    assert_eq!(h.len(), 3);
    let robot = ffsr::Robot::paper();
    let s = ffsr::planner::Scenario::paper_initial_state();
    let lib = robot.reduced_inertia(&s.joints);
    for r in 0..3 {
        assert_eq!(h[r].as_array().unwrap().len(), 3);
        for c in 0..3 {
            let (a, b) = (num(&h[r][c]), lib[(r, c)]);
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "H*[{r},{c}]: {a} vs {b}");
            assert_eq!(num(&h[r][c]), num(&h[c][r]), "symmetric");
        }
    }
    let text = String::from_utf8(ffsr(&["eval"]).stdout).unwrap();
    assert!(text.contains("reduced inertia H* (kg m²"), "{text}");
}

#[test]
fn eval_reduced_inertia_of_a_two_link_robot_matches_the_closed_form() {
    // A base with J1 at its CoM (L0 = 0), point-mass links (I = 0) at the link ends (com = 1):
    // masses m0, m1, m2 at r0, r1 = r0 + L1 u1, r2 = r1 + L2 u2. With the CoM fixed and zero
    // angular momentum, the base rotates too; its inertia I0 enters H* only through the
    // reduction. Here H* = SᵀDS − I_θI_θᵀ/I_ω by hand for θ2 = 90° (cos = 0):
    // w11 = μ-weighted, worked out below from the two-body reduced masses.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("two.toml");
    std::fs::write(
        &p,
        "[base]\nmass = 2.0\ninertia = 3.0\njoint_offset = 0.0\n\
         [[link]]\nmass = 1.0\ninertia = 0.0\nlength = 1.0\ncom = 1.0\n\
         [[link]]\nmass = 1.0\ninertia = 0.0\nlength = 1.0\ncom = 1.0\n",
    )
    .unwrap();
    let v = json(&["eval", "--robot", p.to_str().unwrap(), "--joints", "0,90", "--format", "json"]);
    let h = v["reduced_inertia"].as_array().unwrap();
    assert_eq!(h.len(), 2);
    // Body positions relative to the base: 0, u1, u1 + u2 (M = 4). With CoM at the origin,
    // g = rel − mean: g0 = (−1/2, −1/4), g1 = (1/2, −1/4), g2 = (1/2, 3/4) as coefficients of
    // (u1, u2); w_ij = Σ m_k g_ki g_kj: w11 = 2/4 + 1/4 + 1/4 = 1, w22 = 2/16 + 1/16 + 9/16 =
    // 3/4, w12 = 2/8 − 1/8 + 3/8 = 1/2. With u1 ⟂ u2 (θ2 = 90°) the cross terms vanish:
    // T = ½ (I0 φ̇0² + w11 φ̇1² + w22 φ̇2²), φ̇1 = φ̇0 + θ̇1, φ̇2 = φ̇0 + θ̇1 + θ̇2.
    // Minimising over φ̇0 (zero angular momentum) gives the Schur complement of
    // [[3 + 1 + 3/4, 1 + 3/4, 3/4], [1 + 3/4, 1 + 3/4, 3/4], [3/4, 3/4, 3/4]] in (φ0, θ1, θ2).
    let m = [[4.75, 1.75, 0.75], [1.75, 1.75, 0.75], [0.75, 0.75, 0.75]];
    let expect = |r: usize, c: usize| m[r + 1][c + 1] - m[r + 1][0] * m[c + 1][0] / m[0][0];
    for r in 0..2 {
        for c in 0..2 {
            let got = num(&h[r][c]);
            assert!(
                (got - expect(r, c)).abs() < 1e-12,
                "H*[{r},{c}] = {got}, want {}",
                expect(r, c)
            );
        }
    }
}

/// Runs `ffsr plan --method M --out DIR --format json`; returns (summary, CSV header, rows).
fn plan(method: &str) -> (Value, Vec<String>, Vec<Vec<f64>>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap().to_string();
    let s = json(&["plan", "--method", method, "--out", &out, "--format", "json"]);
    let text = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let phase = header.iter().position(|h| h == "phase").unwrap();
    let mut phases = Vec::new();
    let rows = lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .map(|(i, x)| {
                    if i == phase {
                        phases.push(x.to_string());
                        0.0
                    } else {
                        x.parse().unwrap()
                    }
                })
                .collect()
        })
        .collect();
    (s, header, rows, phases)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn dls_torques_do_the_work_of_the_kinetic_energy() {
    let (s, header, rows, _) = plan("dls");
    let robot = ffsr::Robot::paper();
    let [t, th, rate, tq] =
        ["t", "theta1_deg", "rate1_deg_s", "torque1_nm"].map(|n| col(&header, n));
    assert_eq!(col(&header, "torque3_nm"), tq + 2);
    assert_eq!(tq + 3, header.len(), "torque columns are the last ones");
    let d = f64::to_radians;
    let rates = |r: &Vec<f64>| [0, 1, 2].map(|i| d(r[rate + i]));
    let energy = |r: &Vec<f64>| {
        let q: Vec<f64> = (0..3).map(|i| d(r[th + i])).collect();
        let v = rates(r);
        let h = robot.reduced_inertia(&q);
        0.5 * (0..3).map(|i| (0..3).map(|k| v[i] * h[(i, k)] * v[k]).sum::<f64>()).sum::<f64>()
    };
    let power = |r: &Vec<f64>| (0..3).map(|i| r[tq + i] * rates(r)[i]).sum::<f64>();
    // ∫ τ·θ̇ dt (trapezoid) = T(end) − T(start) over the whole (single-phase) DLS plan, and
    // over its first half.
    for end in [rows.len() / 2, rows.len() - 1] {
        let (mut work, mut abs) = (0.0, 0.0);
        for k in 1..=end {
            let dw = 0.5 * (power(&rows[k - 1]) + power(&rows[k])) * (rows[k][t] - rows[k - 1][t]);
            work += dw;
            abs += dw.abs();
        }
        let de = energy(&rows[end]) - energy(&rows[0]);
        assert!((work - de).abs() < 1e-5 * abs, "to row {end}: work {work} J vs ΔT {de} J");
    }
    // No phase boundary in DLS: the peak torque is the largest torque column.
    let peak = rows.iter().flat_map(|r| r[tq..tq + 3].iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(num(&s["max_joint_torque_nm"]), peak);
    assert_eq!(num(&s["max_joint_impulse_nm_s"]), 0.0);
    // The independent replay: ≈ 302 N·m for the whole DLS tracking.
    assert!((250.0..350.0).contains(&peak), "{peak}");
}

#[test]
fn qsm_rate_steps_show_in_the_peaks() {
    let (s, header, rows, phases) = plan("qsm");
    let [t, rate] = ["t", "rate1_deg_s"].map(|n| col(&header, n));
    // Largest chord |Δrate|/Δt of the rate columns, °/s², and its place.
    let (mut chord, mut at) = (0.0f64, 0);
    for k in 1..rows.len() {
        for i in 0..3 {
            let c =
                (rows[k][rate + i] - rows[k - 1][rate + i]).abs() / (rows[k][t] - rows[k - 1][t]);
            if c > chord {
                (chord, at) = (c, k);
            }
        }
    }
    let reported = num(&s["max_joint_accel_deg_s2"]);
    assert!((reported - chord).abs() <= 1e-9 * chord, "{reported} vs chord {chord}");
    // It is a rate step at a trigger or resume, and it is huge (issue 9: ≈ 83,000 °/s²).
    assert_ne!(phases[at], phases[at - 1], "largest chord at row {at} is not a phase boundary");
    assert!(chord > 1e4, "{chord}");
    assert!(num(&s["max_joint_impulse_nm_s"]) > 100.0);
    assert!(num(&s["max_joint_torque_nm"]) > 1e5);
}
