"""The exported MuJoCo model and the replay of plans in MuJoCo (python/examples)."""

import importlib.util
from pathlib import Path

import mujoco
import numpy as np
import pytest

import ffsr

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "replay_mujoco.py"
spec = importlib.util.spec_from_file_location("replay_mujoco", EXAMPLE)
replay = importlib.util.module_from_spec(spec)
spec.loader.exec_module(replay)


def test_model_has_the_robot_inertials():
    r = ffsr.Robot.paper()
    m = mujoco.MjModel.from_xml_string(ffsr.mjcf(r))
    assert m.nq == m.nv == 3 + r.dof
    assert m.opt.gravity.tolist() == [0.0, 0.0, 0.0]
    masses = [r.base["mass"]] + [l["mass"] for l in r.links]
    inertias = [r.base["inertia"]] + [l["inertia"] for l in r.links]
    assert m.body_mass[1:].tolist() == masses
    np.testing.assert_array_equal(m.body_inertia[1:, 2], inertias)
    # Centre-of-mass offsets along each link, joints at the previous body's tip.
    coms = [0.0] + [l["com"] * l["length"] for l in r.links]
    np.testing.assert_allclose(m.body_ipos[1:, 0], coms, rtol=1e-15)
    offsets = [r.base["joint_offset"]] + [l["length"] for l in r.links[:-1]]
    np.testing.assert_allclose(m.body_pos[2:, 0], offsets, rtol=1e-15)


def test_end_effector_site_matches_ffsr_pose():
    """With the system centre of mass at the origin, MuJoCo's site is ffsr's end-effector."""
    r = ffsr.Robot.paper()
    model = replay.Model(r)
    phi0, q = 18.0, [-35.0, 27.0, -5.0]
    qb = model.centred_base(np.radians(phi0), np.radians(q))
    model.forward(qb, np.zeros(3), np.radians(q), np.zeros(3))
    att, x, y = model.end_effector()
    p = r.eval(phi0, q).pose
    assert x == pytest.approx(p["x"], abs=1e-12) and y == pytest.approx(p["y"], abs=1e-12)
    assert np.degrees(att) == pytest.approx(p["attitude_deg"], abs=1e-10)


def test_prescribed_replay_of_the_paper_qsm_plan_agrees(paper_plan):
    dev = replay.replay_prescribed(paper_plan)["deviations"]
    assert max(dev.values()) <= replay.TOLERANCE, dev


def test_prescribed_replay_of_a_c1_plan_agrees(c1_plan):
    """The paper path with [limits] joint_accel_deg_s2 = 100: rates continuous, at rest at
    every phase switch (no impulse balance, no one-sided rates)."""
    assert replay.is_c1(c1_plan) and not replay.is_c1(ffsr.plan("paper", method="dls", step=0.01))
    s = replay.plan_samples(c1_plan)
    # Every interval's end rates are the recorded ones: no jumps to balance.
    np.testing.assert_array_equal(s.v_out[1:], s.v_in[:-1])
    dev = replay.replay_prescribed(c1_plan)["deviations"]
    assert max(dev.values()) <= replay.TOLERANCE, dev


def test_joint_ranges_are_mujoco_joint_limits():
    r = ffsr.Robot.paper().with_joint_ranges([[-120.0, -20.0], None, None])
    m = mujoco.MjModel.from_xml_string(ffsr.mjcf(r))
    # Joints: base_x, base_y, base_yaw, joint1..3.
    assert m.jnt_limited.tolist() == [0, 0, 0, 1, 0, 0]
    np.testing.assert_array_equal(m.jnt_range[3], np.radians([-120.0, -20.0]))


def test_replay_detects_a_different_robot():
    """The check can fail: a 1 % heavier last link in MuJoCo moves the base differently."""
    # A plan without singular blow-up or reconfiguration kinks, 2 ms steps (fast to replay).
    plan = ffsr.plan("paper", method="dls", step=0.002)
    ok = replay.replay_prescribed(plan)["deviations"]
    assert max(ok.values()) <= replay.TOLERANCE, ok
    r = ffsr.Robot.paper()
    links = r.links
    links[2]["mass"] *= 1.01
    other = ffsr.Robot(base=r.base, links=links)
    bad = replay.replay_prescribed(plan, model_robot=other)["deviations"]
    assert max(bad.values()) > 1e-6, bad


def _zero_momentum_dynamics(model, phi0, q, v):
    """MuJoCo's mass matrix M and bias c at a state with zero linear and angular momentum
    (base velocities q̇_b = −M_bb⁻¹ M_bj θ̇, system centre of mass at the origin)."""
    qb = model.centred_base(phi0, q)
    M, _ = model.forward(qb, np.zeros(3), q, np.zeros(len(q)))
    vb = -np.linalg.solve(M[:3, :3], M[:3, 3:] @ v)
    M, bias = model.forward(qb, vb, q, v)
    return M.copy(), bias.copy()


def test_reduced_inertia_is_mujocos_schur_complement():
    """H* = M_jj − M_jb M_bb⁻¹ M_bj: the joint-space inertia with the base free and momentum
    zero, from MuJoCo's independent mass matrix."""
    for r in (ffsr.Robot.paper(), ffsr.Robot.from_toml(_FOUR)):
        model = replay.Model(r)
        rng = np.random.default_rng(7)
        for _ in range(5):
            q = rng.uniform(-180, 180, size=r.dof)
            M, _ = _zero_momentum_dynamics(model, 0.3, np.radians(q), np.zeros(r.dof))
            schur = M[3:, 3:] - M[3:, :3] @ np.linalg.solve(M[:3, :3], M[:3, 3:])
            h = r.eval(17.0, q).reduced_inertia
            np.testing.assert_allclose(h, schur, rtol=1e-10, atol=1e-9 * np.abs(schur).max())


def test_torque_columns_are_mujocos_inverse_dynamics():
    """The plan's torque columns against MuJoCo: τ = M_jb q̈_b + M_jj θ̈ + c_j with the base
    unforced (M_bb q̈_b = −(M_bj θ̈ + c_b)), θ̈ by the central difference of the recorded rates
    (the rule ffsr uses inside a phase, so the two agree to rounding)."""
    plan = ffsr.plan("paper", method="dls", step=0.002)
    t = plan.trajectory
    r = plan.robot
    model = replay.Model(r)
    q = np.radians(np.column_stack([t[f"theta{i}_deg"] for i in (1, 2, 3)]))
    v = np.radians(np.column_stack([t[f"rate{i}_deg_s"] for i in (1, 2, 3)]))
    tau = np.column_stack([t[f"torque{i}_nm"] for i in (1, 2, 3)])
    h = np.diff(t["t"])
    assert np.allclose(h, 0.002, rtol=1e-9)
    peak = np.abs(tau).max()
    assert peak > 1.0
    for k in np.linspace(1, len(h) - 1, 40).astype(int):
        a = (v[k + 1] - v[k - 1]) / (t["t"][k + 1] - t["t"][k - 1])
        M, c = _zero_momentum_dynamics(model, np.radians(t["base_attitude_deg"][k]), q[k], v[k])
        ab = -np.linalg.solve(M[:3, :3], M[:3, 3:] @ a + c[:3])
        ref = M[3:, :3] @ ab + M[3:, 3:] @ a + c[3:]
        np.testing.assert_allclose(tau[k], ref, rtol=1e-8, atol=1e-9 * peak, err_msg=f"row {k}")


_FOUR = """
[base]
mass = 400.0
inertia = 50.0
joint_offset = 0.4
[[link]]
mass = 80.0
inertia = 100.0
length = 3.0
com = 0.4
[[link]]
mass = 60.0
inertia = 90.0
length = 4.0
com = 0.5
[[link]]
mass = 40.0
inertia = 30.0
length = 2.5
com = 0.6
[[link]]
mass = 20.0
inertia = 5.0
length = 1.5
com = 0.5
"""
