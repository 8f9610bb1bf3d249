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
