"""IK, max-κ attitude, pose classification, singular surface and export against the CLI."""

import subprocess

import numpy as np
import pytest

import ffsr
from test_kinematics import close

POSE = (5.0, 14.150878626185104, 0.5125293707562909)


def test_ik_matches_cli(cli):
    r = ffsr.Robot.paper()
    ref = cli("ik", "--pose", ",".join(map(str, POSE)), "--base-attitude", "18")
    got = ffsr.ik(r, POSE, 18.0)
    assert got["reachable"] is True and ref["reachable"] is True
    assert got["reason"] is None
    assert [s["branch"] for s in got["solutions"]] == [s["branch"] for s in ref["solutions"]]
    for a, b in zip(got["solutions"], ref["solutions"]):
        close(a["joints_deg"], b["joints_deg"])
        close(a["kappa"], b["kappa"])
    # Each solution puts the end-effector at the pose (an independent check through eval).
    for s in got["solutions"]:
        p = r.eval(18.0, s["joints_deg"]).pose
        np.testing.assert_allclose([p["attitude_deg"], p["x"], p["y"]], POSE, atol=1e-9)


def test_ik_unreachable_is_an_answer(cli):
    ref = cli("ik", "--pose", "0,40,0", "--base-attitude", "0")
    got = ffsr.ik(ffsr.Robot.paper(), {"attitude_deg": 0.0, "x": 40.0, "y": 0.0}, 0.0)
    assert got["reachable"] is False and got["solutions"] == []
    assert got["reason"] == ref["reason"]


def test_best_attitude_matches_cli(cli):
    r = ffsr.Robot.paper()
    ref = cli("best-attitude", "--pose", ",".join(map(str, POSE)))
    got = ffsr.best_attitude(r, POSE)
    close(got["base_attitude_deg"], ref["base_attitude_deg"])
    close(got["joints_deg"], ref["joints_deg"])
    assert got["branch"] == ref["branch"]
    close(got["kappa"], ref["kappa"])
    assert len(got["local_maxima"]) == len(ref["local_maxima"])
    # With the current configuration: tie-break and amplitude, as the CLI.
    ref = cli("best-attitude", "--current-joints", "-35,27,-5", "--current-base-attitude", "18")
    got = ffsr.best_attitude(r, current=(18.0, [-35.0, 27.0, -5.0]))
    close(got["joints_deg"], ref["joints_deg"])
    close(got["amplitude_deg"], ref["amplitude_deg"])
    # The optimum is at least as good as the current κ (independent: eval).
    assert got["kappa"] >= r.eval(18.0, [-35.0, 27.0, -5.0]).kappa
    assert r.eval(got["base_attitude_deg"], got["joints_deg"]).kappa == pytest.approx(got["kappa"], rel=1e-9)


def test_best_attitude_errors():
    r = ffsr.Robot.paper()
    with pytest.raises(ValueError, match="not the given pose"):
        ffsr.best_attitude(r, (0.0, 10.0, 0.0), current=(18.0, [-35.0, 27.0, -5.0]))
    with pytest.raises(ValueError, match="give a pose"):
        ffsr.best_attitude(r)
    with pytest.raises(ValueError, match="pose needs 3 numbers"):
        ffsr.best_attitude(r, (1.0, 2.0))


def test_classify_pose_matches_cli(cli):
    r = ffsr.Robot.paper()
    for pose in (POSE, (0.0, 40.0, 0.0), (30.0, 3.0, 2.0)):
        ref = cli("no-qsm-region", "--pose", ",".join(map(str, pose)))
        got = ffsr.classify_pose(r, pose)
        for key in ("reachable", "quasi_self_motion", "class", "surface"):
            assert got[key] == ref[key], key
        close(got["rho"], ref["rho"])
        assert len(got["base_attitude_ranges_deg"]) == len(ref["base_attitude_ranges_deg"])
        for a, b in zip(got["base_attitude_ranges_deg"], ref["base_attitude_ranges_deg"]):
            close([a["start_deg"], a["end_deg"]], [b["start_deg"], b["end_deg"]])


def test_singular_surface_matches_cli(cli, tmp_path):
    r = ffsr.Robot.paper()
    ref = cli("surface", "--step", "5", "--out", str(tmp_path))
    got = ffsr.singular_surface(r, 5.0)
    assert got["theta1_step_deg"] == pytest.approx(ref["theta1_step_deg"], rel=1e-15)
    assert got["roots"].shape == (ref["roots"], 2) and got["roots"].dtype == np.float64
    assert len(got["branches"]) == ref["branches"]
    close(got["coefficients"], ref["coefficients"])
    # The roots are singular configurations: κ ≈ 0 at any θ3 (independent: eval).
    q = np.column_stack([got["roots"], np.full(len(got["roots"]), 30.0)])
    assert np.max(r.eval_many(0.0, q).kappa) < 1e-9
    with pytest.raises(ValueError, match=r"\(0, 180\]"):
        ffsr.singular_surface(r, 0.0)


def test_export_matches_cli(cli_bin, tmp_path):
    r = ffsr.Robot.paper()
    for fmt, text in (("mjcf", ffsr.mjcf(r)), ("urdf", ffsr.urdf(r))):
        out = tmp_path / f"paper.{fmt}"
        subprocess.run([cli_bin, "export", "--format", fmt, "--out", str(out)], check=True)
        assert out.read_text() == text


def test_export_values_are_exact():
    import xml.etree.ElementTree as ET

    r = ffsr.Robot.paper()
    root = ET.fromstring(ffsr.urdf(r))
    masses = [float(l.find("inertial/mass").get("value")) for l in root.iter("link")
              if l.find("inertial") is not None]
    assert masses == [r.base["mass"]] + [l["mass"] for l in r.links]
    izz = [float(l.find("inertial/inertia").get("izz")) for l in root.iter("link")
           if l.find("inertial") is not None]
    assert izz == [r.base["inertia"]] + [l["inertia"] for l in r.links]
    assert root.find("joint[@name='base_planar']").get("type") == "planar"
