"""Replay an ffsr plan in MuJoCo, with the base free.

    python python/examples/replay_mujoco.py [--scenario paper] [--method qsm]
    python python/examples/replay_mujoco.py --scenario examples/ur5_satellite.toml --method dls

A scenario whose `robot` is a URDF file is a spatial plan: it is planned with the `ffsr` CLI
($FFSR_BIN, else target/{debug,release}/ffsr, else PATH) and replayed with the model of
`ffsr export --robot X.urdf --format mjcf` (prescribed replay (a) only; see `replay_spatial`).
Planar plans use the Python package (`import ffsr`).

ffsr plans joint motions θ(t) of a free-floating robot and predicts what the free base does
(its attitude φ0 from angular-momentum conservation) and where the end-effector goes. MuJoCo
knows nothing of that: it only gets the exported model (`ffsr.mjcf`), and its own mass matrix
and bias forces decide how the base moves. Two replays:

(a) Prescribed motion. The joints follow the plan exactly: θ(t) is the cubic Hermite
    interpolant of the plan's samples (θ and θ̇ at each record, so θ̈ comes from the plan too).
    The base accelerations follow from MuJoCo's equations of motion with zero base forces,
        M_bb q̈_b = −(M_bj θ̈ + c_b),
    and are integrated (RK4, one step per plan interval). Where the plan's joint rates jump
    (a reconfiguration starts or ends), the base velocity jumps by the impulse balance
    M_bb Δq̇_b = −M_bj Δθ̇. Deviations of φ0 and of the end-effector pose from ffsr's plan must
    stay ≤ 1e-9 (rad, m); the script exits with 1 otherwise.

(b) Stiff joint servos. Position and velocity actuators on the joints track the plan's θ(t),
    θ̇(t), and MuJoCo simulates the whole robot. This is what a controller would see: at each
    rate step the servo lags for a moment, the momentum exchanged with the base differs from
    the plan's and the base attitude keeps the difference — a drift that never comes back.
    That is why the flyable-plan limits (joint-rate limit, smooth reconfiguration starts)
    matter. A C¹ plan (a scenario with `[limits] joint_accel_deg_s2` or `joint_torque_nm`)
    has no rate steps: it is at rest at every phase switch, and the drift that is left comes
    from the servo's lag under the acceleration limit (smaller than the paper plan's;
    python/README.md has both on the paper path).

    python python/examples/replay_mujoco.py --scenario my-c1-scenario.toml
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np

TOLERANCE = 1e-9


@dataclass
class Samples:
    """The plan's joint samples in SI units (rad, rad/s)."""

    t: np.ndarray
    q: np.ndarray  # (N, n)
    # Joint rates leaving sample k (valid on [t_k, t_k+1]) and arriving at sample k+1.
    v_out: np.ndarray  # (N-1, n)
    v_in: np.ndarray  # (N-1, n)


def is_c1(plan: ffsr.Plan) -> bool:
    """Whether the plan moves C¹: an acceleration or a torque limit is declared (the
    library's rule; the joint rates are then continuous, at rest at every phase switch)."""
    limits = plan.summary["settings"]["limits"]
    return limits["joint_accel_deg_s2"] is not None or limits["joint_torque_nm"] is not None


def plan_samples(plan: ffsr.Plan) -> Samples:
    """θ and the one-sided joint rates of every plan interval.

    A record's rates are those of the motion at that state. In a plan with rate steps (the
    paper's settings) they belong to one side only at a phase switch: the first record of a
    reconfiguration carries the reconfiguration's rates (the motion leaving it), its last
    record the reconfiguration's rates too (the motion arriving). The tracking rate on the
    other side is not recorded; for that one interval the interpolant is the quadratic
    through both positions and the known end rate. In a C¹ plan (`is_c1`) every record's
    rates are those of both sides.
    """
    tr = plan.trajectory
    n = plan.robot.dof
    t = tr["t"]
    q = np.radians(np.column_stack([tr[f"theta{i + 1}_deg"] for i in range(n)]))
    rates = np.radians(np.column_stack([tr[f"rate{i + 1}_deg_s"] for i in range(n)]))
    phase = tr["phase"]
    v_out = rates[:-1].copy()
    v_in = rates[1:].copy()
    if is_c1(plan):
        return Samples(t, q, v_out, v_in)
    h = np.diff(t)[:, None]
    chord = (q[1:] - q[:-1]) / h
    # Tracking step into the first reconfiguration record: arrival rate unknown.
    into = (phase[:-1] == "track") & (phase[1:] == "reconfigure")
    # Tracking step out of the last reconfiguration record: departure rate unknown.
    out_of = (phase[:-1] == "reconfigure") & (phase[1:] == "track")
    # Quadratic with θ(0), θ(h) and one end slope: the other end slope is 2·chord − slope.
    v_in[into] = 2 * chord[into] - v_out[into]
    v_out[out_of] = 2 * chord[out_of] - v_in[out_of]
    return Samples(t, q, v_out, v_in)


def hermite(q0, q1, v0, v1, h, s):
    """Cubic Hermite θ, θ̇, θ̈ at s ∈ [0, h] on one interval."""
    u = s / h
    d = q1 - q0
    # θ(u) = q0 + h v0 u + (3d − h(2v0 + v1)) u² + (h(v0 + v1) − 2d) u³
    a2 = 3 * d - h * (2 * v0 + v1)
    a3 = h * (v0 + v1) - 2 * d
    q = q0 + h * v0 * u + a2 * u**2 + a3 * u**3
    v = v0 + (2 * a2 * u + 3 * a3 * u**2) / h
    a = (2 * a2 + 6 * a3 * u) / h**2
    return q, v, a


class Model:
    """MuJoCo model of the robot with helpers on qpos = (x0, y0, φ0, θ), qvel alike."""

    def __init__(self, robot: ffsr.Robot, xml: str | None = None):
        import mujoco

        import ffsr

        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(xml or ffsr.mjcf(robot))
        self.data = mujoco.MjData(self.model)
        self.nv = self.model.nv
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        self.M = np.zeros((self.nv, self.nv))

    def forward(self, qb, vb, q, v):
        d = self.data
        d.qpos[:3], d.qpos[3:] = qb, q
        d.qvel[:3], d.qvel[3:] = vb, v
        self.mj.mj_forward(self.model, d)
        self._full_mass_matrix()
        return self.M, d.qfrc_bias

    def _full_mass_matrix(self):
        try:  # MuJoCo ≥ 3.3: mj_fullM(m, d, dst)
            self.mj.mj_fullM(self.model, self.data, self.M)
        except TypeError:  # older: mj_fullM(m, dst, qM)
            self.mj.mj_fullM(self.model, self.M, self.data.qM)

    def base_acceleration(self, qb, vb, q, v, a):
        """q̈_b with no force on the base: M_bb q̈_b = −(M_bj θ̈ + c_b)."""
        M, bias = self.forward(qb, vb, q, v)
        return -np.linalg.solve(M[:3, :3], M[:3, 3:] @ a + bias[:3])

    def base_velocity_jump(self, qb, q, dv):
        """Δq̇_b of a joint-rate jump Δθ̇ (impulse balance of the unforced base rows)."""
        M, _ = self.forward(qb, np.zeros(3), q, np.zeros(len(q)))
        return -np.linalg.solve(M[:3, :3], M[:3, 3:] @ dv)

    def centred_base(self, phi0, q):
        """Base position that puts the system centre of mass at the origin (as ffsr does)."""
        self.forward(np.array([0.0, 0.0, phi0]), np.zeros(3), q, np.zeros(len(q)))
        com = self.data.subtree_com[0]
        return np.array([-com[0], -com[1], phi0])

    def end_effector(self):
        """(attitude, x, y) of the end-effector site after the last forward()."""
        xmat = self.data.site_xmat[self.site]
        x, y = self.data.site_xpos[self.site][:2]
        return np.arctan2(xmat[3], xmat[0]), x, y


def deviations(plan: ffsr.Plan, base, ee) -> dict:
    """Largest |MuJoCo − ffsr| of φ0 (rad) and of the end-effector pose (rad, m, m)."""
    tr = plan.trajectory
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    return {
        "base_attitude": np.max(np.abs(wrap(base - np.radians(tr["base_attitude_deg"])))),
        "ee_attitude": np.max(np.abs(wrap(ee[:, 0] - np.radians(tr["pose_attitude_deg"])))),
        "ee_x": np.max(np.abs(ee[:, 1] - tr["pose_x"])),
        "ee_y": np.max(np.abs(ee[:, 2] - tr["pose_y"])),
    }


def replay_prescribed(plan: ffsr.Plan, model_robot: ffsr.Robot | None = None) -> dict:
    """(a): joints prescribed, base from MuJoCo's dynamics. Returns the deviations and the
    base attitude and end-effector pose at every record. `model_robot` replaces the plan's
    robot in MuJoCo (to see that a different robot does not agree)."""
    s = plan_samples(plan)
    m = Model(model_robot or plan.robot)
    n_rec, n = s.q.shape
    qb = m.centred_base(np.radians(plan.trajectory["base_attitude_deg"][0]), s.q[0])
    vb = m.base_velocity_jump(qb, s.q[0], s.v_out[0])  # from rest: zero momentum
    base = np.empty(n_rec)
    ee = np.empty((n_rec, 3))

    def record(k, qb):
        m.forward(qb, np.zeros(3), s.q[k], np.zeros(n))
        base[k] = qb[2]
        ee[k] = m.end_effector()

    record(0, qb)
    substeps = rk4_substeps(s)
    for k in range(n_rec - 1):
        if k > 0:
            # Joint-rate jump between the previous interval's arrival and this departure.
            dv = s.v_out[k] - s.v_in[k - 1]
            if np.any(dv != 0.0):
                vb = vb + m.base_velocity_jump(qb, s.q[k], dv)
        h = s.t[k + 1] - s.t[k]
        q0, q1, v0, v1 = s.q[k], s.q[k + 1], s.v_out[k], s.v_in[k]

        def f(tau, x):
            q, v, a = hermite(q0, q1, v0, v1, h, tau)
            return np.concatenate([x[3:], m.base_acceleration(x[:3], x[3:], q, v, a)])

        x = np.concatenate([qb, vb])
        for j in range(substeps[k]):
            x = rk4_step(f, j * h / substeps[k], x, h / substeps[k])
        qb, vb = x[:3], x[3:]
        record(k + 1, qb)
    return {"deviations": deviations(plan, base, ee), "base": base, "ee": ee}


def rk4_step(f, t, x, h):
    """One classic RK4 step of x' = f(t, x)."""
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_substeps(s: Samples) -> np.ndarray:
    """RK4 steps per plan interval: 1, or 16 where the interpolant's jerk is large.

    A rate-optimal reconfiguration switches the joint at the rate limit at kinks of its time
    law; an interval containing one is the only place where the Hermite cubic bends hard
    (chord rate and mean end rate differ by ~3e-4 rad/s instead of ~1e-7), and one RK4 step
    there would change the momentum by ~1e-7 (it is conserved exactly by the dynamics).
    """
    h = np.diff(s.t)[:, None]
    residual = np.abs((s.q[1:] - s.q[:-1]) / h - 0.5 * (s.v_out + s.v_in)).max(axis=1)
    return np.where(residual > 1e-5, 16, 1)


def servo_xml(robot: ffsr.Robot, kp, kv, timestep: float) -> str:
    """The exported model with a position and a velocity actuator on every joint."""
    import xml.etree.ElementTree as ET

    import ffsr

    root = ET.fromstring(ffsr.mjcf(robot))
    root.find("option").set("timestep", repr(float(timestep)))
    root.find("option").set("integrator", "implicitfast")
    act = ET.SubElement(root, "actuator")
    for j in range(robot.dof):
        ET.SubElement(act, "position", joint=f"joint{j + 1}", kp=repr(float(kp[j])))
        ET.SubElement(act, "velocity", joint=f"joint{j + 1}", kv=repr(float(kv[j])))
    return ET.tostring(root, encoding="unicode")


def simulate_servos(plan: ffsr.Plan, bandwidth_hz: float = 20.0, timestep: float = 1e-4) -> dict:
    """(b): critically damped joint servos of the given bandwidth track the plan; MuJoCo
    integrates everything. Returns the deviations and the base-attitude drift left by each
    joint-rate step (phase switch)."""
    robot = plan.robot
    s = plan_samples(plan)
    n = robot.dof
    probe = Model(robot)
    qb0 = probe.centred_base(np.radians(plan.trajectory["base_attitude_deg"][0]), s.q[0])
    M, _ = probe.forward(qb0, np.zeros(3), s.q[0], np.zeros(n))
    w = 2 * np.pi * bandwidth_hz
    inertia = np.diag(M)[3:]
    m = Model(robot, servo_xml(robot, inertia * w**2, 2 * inertia * w, timestep))
    d = m.data
    d.qpos[:3], d.qpos[3:] = qb0, s.q[0]
    vb0 = probe.base_velocity_jump(qb0, s.q[0], s.v_out[0])
    d.qvel[:3], d.qvel[3:] = vb0, s.v_out[0]
    m.mj.mj_forward(m.model, d)

    t_end = s.t[-1]
    steps = int(np.ceil(t_end / timestep))
    times = np.minimum(np.arange(steps + 1) * timestep, t_end)
    # References at every simulation step: the same Hermite interpolant as (a).
    idx = np.clip(np.searchsorted(s.t, times, side="right") - 1, 0, len(s.t) - 2)
    h = (s.t[idx + 1] - s.t[idx])[:, None]
    ref_q, ref_v, _ = hermite(s.q[idx], s.q[idx + 1], s.v_out[idx], s.v_in[idx], h,
                              (times - s.t[idx])[:, None])
    base = np.empty(steps + 1)
    base[0] = d.qpos[2]
    ee = np.empty((steps + 1, 3))
    ee[0] = m.end_effector()
    for k in range(steps):
        d.ctrl[0::2] = ref_q[k + 1]
        d.ctrl[1::2] = ref_v[k + 1]
        m.mj.mj_step(m.model, d)
        base[k + 1] = d.qpos[2]
        ee[k + 1] = m.end_effector()
    # Compare at the plan's records (nearest simulation step).
    at = np.clip(np.rint(s.t / timestep).astype(int), 0, steps)
    dev = deviations(plan, base[at], ee[at])
    error = base[at] - np.radians(plan.trajectory["base_attitude_deg"])
    phase = plan.trajectory["phase"]
    switches = np.nonzero(phase[1:] != phase[:-1])[0] + 1
    drift = []
    for i in switches:
        before = error[max(i - 1, 0)]
        after = error[min(i + int(0.5 / max(np.median(np.diff(s.t)), 1e-6)), len(error) - 1)]
        drift.append((s.t[i], str(phase[i]), after - before))
    return {"deviations": dev, "drift": drift, "final_base_error": error[-1]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="paper", help="built-in name or scenario file")
    ap.add_argument("--method", default=None, help="none | dls | qsm | lookahead | timescale | fixedbase (default: the scenario's)")
    ap.add_argument("--bandwidth", type=float, default=20.0, help="servo bandwidth, Hz")
    ap.add_argument("--no-servo", action="store_true", help="skip the servo simulation (b)")
    args = ap.parse_args(argv)

    spatial = spatial_scenario(args.scenario)
    if spatial is not None:
        return main_spatial(args.scenario, spatial, args.method)

    import ffsr

    plan = ffsr.plan(args.scenario, method=args.method)
    sm = plan.summary
    print(f"plan: {sm['scenario']}, method {sm['method']}, {sm['records']} records over "
          f"{sm['total_time']:.3f} s, {len(plan.reconfigurations)} reconfigurations")

    a = replay_prescribed(plan)["deviations"]
    print("(a) prescribed joint motion, base free in MuJoCo — largest |MuJoCo − ffsr|:")
    print(f"    base attitude {a['base_attitude']:.2e} rad; end-effector attitude "
          f"{a['ee_attitude']:.2e} rad, x {a['ee_x']:.2e} m, y {a['ee_y']:.2e} m")
    worst = max(a.values())
    ok = worst <= TOLERANCE
    print(f"    {'agrees' if ok else 'DISAGREES'} within {TOLERANCE:g} (worst {worst:.2e})")

    if not args.no_servo:
        b = simulate_servos(plan, bandwidth_hz=args.bandwidth)
        dv = b["deviations"]
        print(f"(b) stiff joint servos ({args.bandwidth:g} Hz, critically damped), MuJoCo "
              "simulates everything — largest |MuJoCo − ffsr|:")
        print(f"    base attitude {np.degrees(dv['base_attitude']):.4f}°; end-effector attitude "
              f"{np.degrees(dv['ee_attitude']):.4f}°, x {dv['ee_x'] * 1e3:.3f} mm, "
              f"y {dv['ee_y'] * 1e3:.3f} mm")
        # With rate steps (the paper's settings) each switch is a velocity step the servo
        # lags behind; a C¹ plan is at rest there, and what is left is the servo's lag under
        # the acceleration limit.
        switch = "switch at rest" if is_c1(plan) else "rate step"
        for t, phase, drift in b["drift"]:
            what = "a reconfiguration starts" if phase == "reconfigure" else "tracking resumes"
            print(f"    {switch} at t = {t:7.3f} s ({what:<24}): base-attitude drift "
                  f"{np.degrees(drift):+.5f}°")
        print(f"    base-attitude error at the end: {np.degrees(b['final_base_error']):+.5f}°")
    return 0 if ok else 1


# ---------------------------------------------------------------- spatial (URDF) plans


def find_cli() -> str:
    """The ffsr binary: $FFSR_BIN, else the repository's target/{debug,release}, else PATH."""
    import os
    import shutil
    from pathlib import Path

    env = os.environ.get("FFSR_BIN")
    if env:
        return env
    repo = Path(__file__).resolve().parents[2]
    for profile in ("debug", "release"):
        p = repo / "target" / profile / "ffsr"
        if p.exists():
            return str(p)
    found = shutil.which("ffsr")
    if found:
        return found
    raise RuntimeError("ffsr CLI not found: build it (cargo build --bin ffsr) or set FFSR_BIN")


def spatial_scenario(arg: str) -> dict | None:
    """The parsed scenario file if its `robot` is a URDF file, else None."""
    import tomllib
    from pathlib import Path

    p = Path(arg)
    if not p.is_file():
        return None
    try:
        text = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return None
    robot = text.get("robot")
    if isinstance(robot, str) and robot.lower().endswith(".urdf"):
        text["robot_path"] = str((p.parent / robot).resolve())
        return text
    return None


@dataclass
class SpatialSamples:
    """A spatial plan's trajectory.csv in SI units: joints (rad, m) and rates, base and
    end-effector poses (position, quaternion w x y z)."""

    t: np.ndarray
    q: np.ndarray  # (N, n)
    v: np.ndarray  # (N, n)
    base: np.ndarray  # (N, 7)
    ee: np.ndarray  # (N, 7)


def read_spatial_csv(path) -> SpatialSamples:
    data = np.genfromtxt(path, delimiter=",", names=True)
    names = data.dtype.names
    n = sum(1 for c in names if c.startswith("qd") and c[2].isdigit())
    q, v = [], []
    for i in range(1, n + 1):
        if f"q{i}_deg" in names:
            q.append(np.radians(data[f"q{i}_deg"]))
            v.append(np.radians(data[f"qd{i}_deg_s"]))
        else:
            q.append(data[f"q{i}_m"])
            v.append(data[f"qd{i}_m_s"])
    pose = lambda p: np.column_stack(  # noqa: E731
        [data[f"{p}_{c}"] for c in ("x", "y", "z", "qw", "qx", "qy", "qz")])
    return SpatialSamples(np.atleast_1d(data["t"]), np.column_stack(q), np.column_stack(v),
                          pose("base"), pose("ee"))


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def quat_angle(a, b):
    """Angle of the rotation between two unit quaternions, rad: 2·atan2(|vec(a⁻¹ b)|,
    |scalar(a⁻¹ b)|), accurate for small angles too."""
    c = quat_mul(a * np.array([1, -1, -1, -1]), b)
    return float(2 * np.arctan2(np.linalg.norm(c[1:]), abs(c[0])))


class SpatialModel:
    """MuJoCo model of a URDF robot (the exported MJCF): qpos = (base position, base
    quaternion w x y z, joints), qvel = (base linear velocity in world axes, base angular
    velocity in base axes, joint rates)."""

    def __init__(self, xml: str):
        import mujoco

        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.nv = self.model.nv
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        self.M = np.zeros((self.nv, self.nv))

    def forward(self, base, vb, q, v):
        d = self.data
        d.qpos[:7], d.qpos[7:] = base, q
        d.qvel[:6], d.qvel[6:] = vb, v
        self.mj.mj_forward(self.model, d)
        try:  # MuJoCo ≥ 3.3: mj_fullM(m, d, dst)
            self.mj.mj_fullM(self.model, d, self.M)
        except TypeError:
            self.mj.mj_fullM(self.model, self.M, d.qM)
        return self.M, d.qfrc_bias

    def base_velocity(self, base, q, v):
        """Base velocities of zero momentum: M_bb q̇_b + M_bj θ̇ = 0 (the generalized momentum
        of the free joint is the system's linear and angular momentum)."""
        M, _ = self.forward(base, np.zeros(6), q, np.zeros(len(q)))
        return -np.linalg.solve(M[:6, :6], M[:6, 6:] @ v)

    def base_acceleration(self, base, vb, q, v, a):
        """q̈_b with no force on the base: M_bb q̈_b = −(M_bj θ̈ + c_b)."""
        M, bias = self.forward(base, vb, q, v)
        return -np.linalg.solve(M[:6, :6], M[:6, 6:] @ a + bias[:6])

    def end_effector(self):
        """(position, quaternion w x y z) of the site after the last forward()."""
        d = self.data
        quat = np.zeros(4)
        self.mj.mju_mat2Quat(quat, d.site_xmat[self.site])
        return d.site_xpos[self.site].copy(), quat


def replay_spatial(csv, urdf, ee_frame: str | None, cli: str | None = None, xml: str | None = None):
    """(a) for a spatial plan: the joints follow the cubic Hermite interpolant of the recorded
    (q, q̇); the base starts at the plan's first pose with the zero-momentum velocity and
    moves by MuJoCo's dynamics with zero base forces (RK4 on position, quaternion and
    velocity, one step per plan interval, the quaternion renormalised after each). Returns the
    largest deviations from the plan's base and end-effector poses (rad, m) and the replayed
    poses. `xml` replaces the exported model (to see that a different robot does not agree)."""
    import subprocess

    if xml is None:
        cmd = [cli or find_cli(), "export", "--robot", str(urdf), "--format", "mjcf", "--out", "-"]
        if ee_frame:
            cmd += ["--ee-frame", ee_frame]
        xml = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    s = read_spatial_csv(csv)
    m = SpatialModel(xml)
    n_rec = len(s.t)
    base = s.base[0].copy()
    vb = m.base_velocity(base, s.q[0], s.v[0])
    out_base = np.empty((n_rec, 7))
    out_ee = np.empty((n_rec, 7))

    def record(k, base):
        m.forward(base, np.zeros(6), s.q[k], np.zeros(s.q.shape[1]))
        p, quat = m.end_effector()
        out_base[k] = base
        out_ee[k, :3], out_ee[k, 3:] = p, quat

    def deriv(x, q, v, a):
        pos, quat, vel = x[:7], x[7:11], x[11:]
        full = np.concatenate([pos[:3], quat / np.linalg.norm(quat)])
        acc = m.base_acceleration(full, vel, q, v, a)
        # ṗ = v (world), q̇uat = ½ quat ⊗ (0, ω_base).
        dq = 0.5 * quat_mul(quat, np.concatenate([[0.0], vel[3:]]))
        return np.concatenate([vel[:3], [0.0] * 4, dq, acc])

    record(0, base)
    for k in range(n_rec - 1):
        h = s.t[k + 1] - s.t[k]
        q0, q1, v0, v1 = s.q[k], s.q[k + 1], s.v[k], s.v[k + 1]

        def f(tau, x):
            q, v, a = hermite(q0, q1, v0, v1, h, tau)
            return deriv(x, q, v, a)

        # State: position (3), 4 unused slots, quaternion (4), velocity (6).
        x = np.concatenate([base[:3], np.zeros(4), base[3:], vb])
        x = rk4_step(f, 0.0, x, h)
        quat = x[7:11] / np.linalg.norm(x[7:11])
        base = np.concatenate([x[:3], quat])
        vb = x[11:]
        record(k + 1, base)
    dev = {
        "base_position": np.max(np.linalg.norm(out_base[:, :3] - s.base[:, :3], axis=1)),
        "base_orientation": max(quat_angle(a, b) for a, b in zip(out_base[:, 3:], s.base[:, 3:])),
        "ee_position": np.max(np.linalg.norm(out_ee[:, :3] - s.ee[:, :3], axis=1)),
        "ee_orientation": max(quat_angle(a, b) for a, b in zip(out_ee[:, 3:], s.ee[:, 3:])),
    }
    return {"deviations": dev, "base": out_base, "ee": out_ee}


def main_spatial(scenario: str, text: dict, method: str | None) -> int:
    import subprocess
    import tempfile
    from pathlib import Path

    cli = find_cli()
    with tempfile.TemporaryDirectory() as out:
        cmd = [cli, "plan", "--scenario", scenario, "--out", out, "--format", "json"]
        if method:
            cmd += ["--method", method]
        import json

        sm = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        print(f"plan: {sm['scenario']} ({sm['robot']}), method {sm['method']}, {sm['records']} "
              f"records over {sm['total_time']:.3f} s, completed {sm['completed']}")
        a = replay_spatial(Path(out) / "trajectory.csv", text["robot_path"], text.get("ee_frame"),
                           cli)["deviations"]
    print("(a) prescribed joint motion, base free in MuJoCo — largest |MuJoCo − ffsr|:")
    print(f"    base orientation {a['base_orientation']:.2e} rad, position "
          f"{a['base_position']:.2e} m; end-effector orientation {a['ee_orientation']:.2e} rad, "
          f"position {a['ee_position']:.2e} m")
    worst = max(a.values())
    ok = worst <= TOLERANCE
    print(f"    {'agrees' if ok else 'DISAGREES'} within {TOLERANCE:g} (worst {worst:.2e})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
