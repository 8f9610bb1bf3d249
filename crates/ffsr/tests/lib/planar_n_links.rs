//! Planar robots of any length: `J_g` and the base attitude against the momentum-constrained
//! motion itself, for n = 1..6 links. The reference motion takes its base rate from the body
//! sum of the angular momentum (`Robot::angular_momentum`, Eq. 9) and its poses from direct
//! kinematics (`Robot::pose`, the joint chain), not from the reduced row or the virtual
//! manipulator that `J_g` is built from.

use ffsr::model::{Base, Link};
use ffsr::{Robot, State};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_robot(rng: &mut Rng, n: usize) -> Robot {
    let base = Base {
        mass: rng.uniform(100.0, 1000.0),
        inertia: rng.uniform(10.0, 200.0),
        joint_offset: rng.uniform(0.0, 1.5),
    };
    let links = (0..n)
        .map(|_| Link {
            mass: rng.uniform(5.0, 500.0),
            inertia: rng.uniform(0.0, 100.0),
            length: rng.uniform(0.5, 5.0),
            com: rng.uniform(0.0, 1.0),
        })
        .collect();
    Robot::new(None, base, links).unwrap()
}

/// The base rate that makes the body-sum angular momentum zero. `L` is linear in the rates,
/// `L(φ̇0, θ̇) = φ̇0 L(1, 0) + L(0, θ̇)`, so `φ̇0 = −L(0, θ̇) / L(1, 0)`.
fn momentum_base_rate(robot: &Robot, state: &State, joint_rates: &[f64]) -> f64 {
    let zeros = vec![0.0; joint_rates.len()];
    -robot.angular_momentum(state, 0.0, joint_rates) / robot.angular_momentum(state, 1.0, &zeros)
}

/// `φ0` at `t` when the joints move as `θ(t)` (rates `θ̇(t)`) from `(φ0, θ(0))` at 0: RK4 of
/// the momentum constraint with `steps` steps.
fn integrate_base(
    robot: &Robot,
    phi0: f64,
    theta: &dyn Fn(f64) -> Vec<f64>,
    rates: &dyn Fn(f64) -> Vec<f64>,
    t: f64,
    steps: usize,
) -> f64 {
    let h = t / steps as f64;
    let f = |t: f64, phi: f64| momentum_base_rate(robot, &State::new(phi, theta(t)), &rates(t));
    let mut phi = phi0;
    for k in 0..steps {
        let t0 = k as f64 * h;
        let k1 = f(t0, phi);
        let k2 = f(t0 + 0.5 * h, phi + 0.5 * h * k1);
        let k3 = f(t0 + 0.5 * h, phi + 0.5 * h * k2);
        let k4 = f(t0 + h, phi + h * k3);
        phi += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    phi
}

#[test]
fn jacobian_equals_finite_differences_of_the_momentum_constrained_motion() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let dt = 1e-4;
    for n in 1..=6 {
        for _ in 0..5 {
            let robot = random_robot(&mut rng, n);
            let state = State::new(
                rng.uniform(-3.0, 3.0),
                (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect(),
            );
            let rates: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            // The joints move at constant rates through the state at t = 0, both ways.
            let theta = |t: f64| -> Vec<f64> {
                state.joints.iter().zip(&rates).map(|(q, r)| q + r * t).collect()
            };
            let constant = |_: f64| rates.clone();
            let pose_at = |t: f64| {
                let phi = integrate_base(&robot, state.base_attitude, &theta, &constant, t, 4);
                robot.pose(&State::new(phi, theta(t)))
            };
            let (up, down) = (pose_at(dt), pose_at(-dt));
            let fd = [
                (up.attitude - down.attitude) / (2.0 * dt),
                (up.x - down.x) / (2.0 * dt),
                (up.y - down.y) / (2.0 * dt),
            ];
            let j = robot.jacobian(&state);
            let scale = j.amax() * rates.iter().fold(0.0f64, |a, r| a.max(r.abs()));
            for r in 0..3 {
                let exact: f64 = (0..n).map(|c| j[(r, c)] * rates[c]).sum();
                assert!(
                    (exact - fd[r]).abs() <= 1e-7 * scale.max(1.0),
                    "n {n} row {r}: J_g θ̇ = {exact}, finite difference {}",
                    fd[r]
                );
            }
            // The base rate of the reduced row (Eq. 10) is the body sum's.
            let a = robot.base_rate(&state, &rates);
            let b = momentum_base_rate(&robot, &state, &rates);
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "n {n}: φ̇0 {a} vs {b}");
        }
    }
}

#[test]
fn base_attitude_and_pose_reintegrated_from_the_joint_columns() {
    // Along a finite joint motion, integrate (φ0, x_e, y_e) with the columns of J_g
    // (φ̇0 = Σ (J_0i − 1) θ̇_i, Eq. 16; ṙ_e = J_pos θ̇) and compare with φ0 from the body-sum
    // momentum and the end pose from direct kinematics.
    let mut rng = Rng(0x0fed_cba9_8765_4321);
    let (duration, steps) = (2.0, 400);
    for n in 1..=6 {
        let robot = random_robot(&mut rng, n);
        let start =
            State::new(rng.uniform(-3.0, 3.0), (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect());
        let amp: Vec<f64> = (0..n).map(|_| rng.uniform(-0.8, 0.8)).collect();
        let freq: Vec<f64> = (0..n).map(|_| rng.uniform(0.5, 2.0)).collect();
        let theta = |t: f64| -> Vec<f64> {
            (0..n).map(|i| start.joints[i] + amp[i] * (freq[i] * t).sin()).collect()
        };
        let rates = |t: f64| -> Vec<f64> {
            (0..n).map(|i| amp[i] * freq[i] * (freq[i] * t).cos()).collect()
        };
        // y = (φ0, x_e, y_e), ẏ from J_g at (φ0, θ(t)).
        let f = |t: f64, y: [f64; 3]| -> [f64; 3] {
            let s = State::new(y[0], theta(t));
            let j = robot.jacobian(&s);
            let qd = rates(t);
            let mut d = [0.0; 3];
            for c in 0..n {
                d[0] += (j[(0, c)] - 1.0) * qd[c];
                d[1] += j[(1, c)] * qd[c];
                d[2] += j[(2, c)] * qd[c];
            }
            d
        };
        let p0 = robot.pose(&start);
        let mut y = [start.base_attitude, p0.x, p0.y];
        let h = duration / steps as f64;
        let add =
            |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
        for k in 0..steps {
            let t = k as f64 * h;
            let k1 = f(t, y);
            let k2 = f(t + 0.5 * h, add(y, k1, 0.5 * h));
            let k3 = f(t + 0.5 * h, add(y, k2, 0.5 * h));
            let k4 = f(t + h, add(y, k3, h));
            for i in 0..3 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let phi = integrate_base(&robot, start.base_attitude, &theta, &rates, duration, steps);
        let end = robot.pose(&State::new(phi, theta(duration)));
        let turned = (phi - start.base_attitude).abs();
        assert!((y[0] - phi).abs() <= 1e-9, "n {n}: φ0 {} vs {phi} (turned {turned})", y[0]);
        let reach: f64 = robot.virtual_lengths().iter().sum();
        assert!((y[1] - end.x).abs() <= 1e-9 * reach, "n {n}: x {} vs {}", y[1], end.x);
        assert!((y[2] - end.y).abs() <= 1e-9 * reach, "n {n}: y {} vs {}", y[2], end.y);
        // The motion is not trivial: the base turned and the end-effector moved.
        assert!(turned > 1e-4, "n {n}: the base turned only {turned} rad");
    }
}
