"""ffsr.plan against `ffsr plan`: the same columns, the same summary, the same errors."""

import csv
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ffsr
from conftest import c1_text

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "paper.toml"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_trajectory_columns_equal_the_cli_csv(paper_plan, paper_cli_dir):
    header, rows = read_csv(paper_cli_dir / "trajectory.csv")
    traj = paper_plan.trajectory
    assert list(traj) == header
    # The free-floating dynamics' columns are there (and filled: the plan has motion).
    assert header[-3:] == ["torque1_nm", "torque2_nm", "torque3_nm"]
    assert np.all(np.isfinite(traj["torque2_nm"]))
    n = len(rows)
    for j, name in enumerate(header):
        col = traj[name]
        assert col.shape == (n,), name
        if name == "phase":
            assert col.dtype.kind == "U"
            assert col.tolist() == [r[j] for r in rows]
        else:
            assert col.dtype == np.float64, name
            # The CSV holds shortest round-trip floats: parsing gives the exact numbers.
            # An empty cell (torques of a plan without motion) is NaN in the column.
            ref = np.array([float(r[j]) if r[j] else np.nan for r in rows])
            np.testing.assert_array_equal(col, ref, err_msg=name)


def test_summary_equals_summary_json(paper_plan, paper_cli_dir):
    ref = json.loads((paper_cli_dir / "summary.json").read_text())
    assert paper_plan.summary == ref
    # The dynamics figures of main's summary.json are part of it.
    assert {"max_joint_accel_deg_s2", "max_joint_torque_nm", "max_joint_impulse_nm_s"} <= set(ref)
    assert paper_plan.completed is True and paper_plan.stop_class is None
    assert paper_plan.reconfigurations == ref["reconfigurations"]
    assert len(paper_plan.reconfigurations) == 3


def test_write_is_byte_identical_to_the_cli(paper_plan, paper_cli_dir, tmp_path):
    summary = paper_plan.write(tmp_path)
    assert summary == paper_plan.summary
    for name in ("trajectory.csv", "summary.json"):
        assert (tmp_path / name).read_bytes() == (paper_cli_dir / name).read_bytes(), name


def test_trajectory_is_physically_consistent(paper_plan):
    """Independent of the planner's bookkeeping: the recorded poses are the robot's poses at
    the recorded states, and κ is |det J_g| there."""
    t = paper_plan.trajectory
    r = ffsr.Robot.paper()
    q = np.column_stack([t["theta1_deg"], t["theta2_deg"], t["theta3_deg"]])
    b = r.eval_many(t["base_attitude_deg"], q)
    np.testing.assert_allclose(b.pose["x"], t["pose_x"], atol=1e-9)
    np.testing.assert_allclose(b.pose["y"], t["pose_y"], atol=1e-9)
    np.testing.assert_allclose(b.kappa, t["kappa"], rtol=1e-9, atol=1e-12)
    assert np.all(np.diff(t["t"]) >= 0)


def scenario_dict():
    return {
        "robot": "paper",
        "integrator": "rk4",
        "step": 0.01,
        "initial": {"base_attitude_deg": 18.0, "joints_deg": [-35.0, 27.0, -5.0]},
        "path": {
            "attitude": {"rate_deg_s": -0.07, "ramp": 0.35, "duration": 15.0},
            "x": {"rate": -0.05, "ramp": 0.25, "duration": 15.0},
            "y": {"rate": 0.04, "ramp": 0.20, "duration": 15.0},
        },
        "method": {"name": "dls"},
    }


def test_scenario_forms_agree(cli_bin, tmp_path):
    """A dict, TOML text and a file give the same plan; the file equals the CLI's."""
    text = EXAMPLE.read_text()
    from_file = ffsr.plan(EXAMPLE, method="dls", step=0.01)
    from_text = ffsr.plan(text, method="dls", step=0.01)
    from_dict = ffsr.plan(scenario_dict())
    for p in (from_text, from_dict):
        a = {k: v for k, v in p.summary.items() if k != "scenario"}
        b = {k: v for k, v in from_file.summary.items() if k != "scenario"}
        assert a == b
        np.testing.assert_array_equal(p.trajectory["kappa"], from_file.trajectory["kappa"])
    subprocess.run([cli_bin, "plan", "--scenario", str(EXAMPLE), "--method", "dls", "--step",
                    "0.01", "--out", str(tmp_path)], check=True, capture_output=True)
    assert from_file.summary == json.loads((tmp_path / "summary.json").read_text())
    assert from_file.summary["method"] == "dls"


def test_method_none_stops_at_the_singularity():
    p = ffsr.plan("paper", method="none")
    assert p.summary["completed"] is False and p.summary["singular_at"] is not None
    assert p.completed is False and p.stop_class == "singular" == p.summary["stop_class"]
    assert p.stop_reason == p.summary["stop_reason"] and p.stop_reason
    assert p.reconfigurations == []


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"scenario": "no-such-scenario"}, "scenario file no-such-scenario does not exist"),
        ({"scenario": "paper", "method": "magic"}, "method must be one of none, dls, qsm, lookahead, timescale, fixedbase"),
        ({"scenario": "paper", "integrator": "rk5"}, "integrator must be one of rk4, euler"),
        ({"scenario": "paper", "feedback_gain": float("nan")}, "--feedback-gain must be a number in [0, 1e6] 1/s, got NaN"),
        ({"scenario": "paper", "step": -1.0}, "step"),
    ],
)
def test_bad_input_raises_value_error(kwargs, message):
    with pytest.raises(ValueError) as err:
        ffsr.plan(**kwargs)
    assert message in str(err.value)


def test_bad_scenario_messages_match_the_cli(cli_bin, tmp_path):
    text = EXAMPLE.read_text().replace("threshold = 0.05", "threshold = 0.0")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = subprocess.run([cli_bin, "plan", "--scenario", str(path), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as err:
        ffsr.plan(path)
    assert out.stderr.strip() == "error: " + str(err.value)
    assert "method.threshold must be a finite number > 0" in str(err.value)
    with pytest.raises(ValueError, match="method.threshold must be a finite number > 0"):
        ffsr.plan(text)
    d = scenario_dict()
    d["method"] = {"name": "qsm", "colour": 1}
    with pytest.raises(ValueError, match="colour"):
        ffsr.plan(d)
    d["method"] = {"name": "qsm", "threshold": None}
    with pytest.raises(TypeError, match="method.threshold"):
        ffsr.plan(d)


def test_a_stopped_plan_is_a_result_like_the_cli(cli_bin, tmp_path):
    """Too many reconfigurations stop the plan (a typed stop, exit 0 in the CLI): the same
    summary as the CLI's; strict=True raises PlanError with the stop reason."""
    d = scenario_dict()
    # The paper's max-κ rule needs three reconfigurations on this path.
    d["method"] = {"name": "qsm", "max_reconfigurations": 1, "target": "max_kappa"}
    p = ffsr.plan(d)
    assert p.completed is False and p.stop_class == "reconfiguration_limit"
    path = tmp_path / "s.toml"
    text = EXAMPLE.read_text()
    assert text.count("max_reconfigurations = 20") == 1
    path.write_text(text.replace("max_reconfigurations = 20", "max_reconfigurations = 1"))
    from_file = ffsr.plan(path, step=0.01)
    out = subprocess.run([cli_bin, "plan", "--scenario", str(path), "--step", "0.01", "--out",
                          str(tmp_path / "o")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert from_file.summary == json.loads((tmp_path / "o" / "summary.json").read_text())
    assert from_file.stop_class == "reconfiguration_limit"
    with pytest.raises(ffsr.PlanError) as err:
        ffsr.plan(d, strict=True)
    assert str(err.value) == p.stop_reason
    assert issubclass(ffsr.PlanError, RuntimeError)


def test_target_overrides_qsm_like_the_cli():
    """The built-in scenario keeps the paper's max-κ target; target="nearest" reaches the
    cheapest configuration that keeps κ ≥ κ0 + margin (one pause instead of three on the
    paper path); the summary echoes the target; a bad name or another method is a ValueError."""
    paper = ffsr.plan(step=0.01)
    assert paper.summary["settings"]["method"]["target"] == "max_kappa"
    near = ffsr.plan(step=0.01, target="nearest")
    assert near.summary["settings"]["method"]["target"] == "nearest"
    assert near.completed and near.summary["pauses"] < paper.summary["pauses"]
    with pytest.raises(ValueError, match="target must be one of max_kappa, nearest, lookahead"):
        ffsr.plan(target="closest")
    with pytest.raises(ValueError, match="--target is an option of method qsm, not of 'dls'"):
        ffsr.plan(method="dls", target="nearest")


def test_singular_start_raises_plan_error():
    d = scenario_dict()
    # θ2 = 0 with θ3 = 0: the arm is stretched, J_g is singular.
    d["initial"] = {"base_attitude_deg": 0.0, "joints_deg": [0.0, 0.0, 0.0]}
    with pytest.raises(ffsr.PlanError, match="initial state"):
        ffsr.plan(d)


def cli_plan_dir(cli_bin, scenario_path, out, *extra):
    o = subprocess.run([cli_bin, "plan", "--scenario", str(scenario_path), *extra, "--out",
                        str(out), "--format", "json"], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    return json.loads((out / "summary.json").read_text())


LIMIT_FIELDS = {"max_excursion", "base_attitude_range_deg", "max_base_rate_deg_s", "limit_violations"}


def test_c1_plan_equals_the_cli_and_is_c1(c1_plan, cli_bin, tmp_path):
    path = tmp_path / "c1.toml"
    path.write_text(c1_text())
    ref = cli_plan_dir(cli_bin, path, tmp_path / "cli")
    from_file = ffsr.plan(path)
    assert from_file.summary == ref
    assert {k: v for k, v in c1_plan.summary.items() if k != "scenario"} == \
        {k: v for k, v in ref.items() if k != "scenario"}
    assert LIMIT_FIELDS <= set(ref)
    assert ref["settings"]["limits"]["joint_accel_deg_s2"] == pytest.approx(100.0, rel=1e-15)
    assert c1_plan.limit_violations == ref["limit_violations"]
    from_file.write(tmp_path / "py")
    for name in ("trajectory.csv", "summary.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # Independently of the summary: the rates are continuous, |Δθ̇| ≤ α·Δt on every record
    # interval (α = 100 °/s²) up to a relative 1e-5, and at rest at every phase switch.
    t = c1_plan.trajectory
    dt = np.diff(t["t"])
    assert c1_plan.completed and len(c1_plan.reconfigurations) == 3
    for i in (1, 2, 3):
        rate = t[f"rate{i}_deg_s"]
        assert np.all(np.abs(np.diff(rate)) <= 100.0 * dt * (1 + 1e-5)), i
        assert np.all(np.abs(rate) <= 50.0 * (1 + 1e-9)), i
        # The reconfiguration's first and last records are the rests.
        switch = np.nonzero(t["phase"][1:] != t["phase"][:-1])[0]
        assert len(switch) == 6
        rest = np.where(t["phase"][switch + 1] == "reconfigure", switch + 1, switch)
        assert np.all(rate[rest] == 0.0), i


def test_limit_fields_of_a_paper_plan_are_recomputed_from_the_columns(paper_plan):
    """The summary's new measures against the trajectory columns (every method carries them)."""
    s, t = paper_plan.summary, paper_plan.trajectory
    assert LIMIT_FIELDS <= set(s)
    lo, hi = s["base_attitude_range_deg"]
    assert lo == pytest.approx(t["base_attitude_deg"].min(), abs=1e-9)
    assert hi == pytest.approx(t["base_attitude_deg"].max(), abs=1e-9)
    assert s["settings"]["limits"]["joint_accel_deg_s2"] is None
    assert s["settings"]["limits"]["angle_range_deg"] == [None, None, None]
    for r in paper_plan.reconfigurations:
        assert set(r["max_excursion"]) == {"m", "deg"}


def test_violations_of_a_low_rate_limit_equal_the_cli(cli_bin, tmp_path):
    """dls over a 10 °/s limit: a completed plan with joint_rate violations, as the CLI's."""
    path = tmp_path / "low.toml"
    text = EXAMPLE.read_text()
    assert text.count("max_joint_rate_deg_s = 50.0") == 1
    path.write_text(text.replace("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 10.0"))
    ref = cli_plan_dir(cli_bin, path, tmp_path / "o", "--method", "dls", "--step", "0.01")
    p = ffsr.plan(path, method="dls", step=0.01)
    assert p.summary == ref
    assert p.completed
    assert p.limit_violations and {v["limit"] for v in p.limit_violations} == {"joint_rate"}
    worst = max(v["worst"] for v in p.limit_violations)
    rates = np.abs(np.column_stack([p.trajectory[f"rate{i}_deg_s"] for i in (1, 2, 3)]))
    assert worst == pytest.approx(rates.max(), rel=1e-12)
    assert worst > 10.0


def test_joint_range_scenario_equals_the_cli(cli_bin, tmp_path):
    """examples/paper-joint-range.toml: qsm reconfigures on joint_range triggers; dls stops."""
    path = REPO / "examples" / "paper-joint-range.toml"
    for method, extra in (("qsm", ()), ("dls", ("--method", "dls"))):
        ref = cli_plan_dir(cli_bin, path, tmp_path / method, "--step", "0.01", *extra)
        p = ffsr.plan(path, method=method, step=0.01)
        assert p.summary == ref, method
        # Degrees → radians → degrees: equal to rounding.
        assert p.robot.joint_ranges_deg[0] == pytest.approx([-120.0, -20.0], rel=1e-15)
        assert ref["settings"]["limits"]["angle_range_deg"][0] == p.robot.joint_ranges_deg[0]
        theta1 = p.trajectory["theta1_deg"]
        assert np.all((theta1 >= -120.0 - 1e-9) & (theta1 <= -20.0 + 1e-9)), method
    assert p.completed is False and p.stop_class == "limit"


@pytest.mark.parametrize(
    "line,limits,message",
    [
        ("joint_accel_deg_s2 = -1.0", {"joint_accel_deg_s2": -1.0}, "limits.joint_accel_deg_s2"),
        ("joint_torque_nm = [1.0, 2.0]", {"joint_torque_nm": [1.0, 2.0]},
         "limits.joint_torque_nm needs one value or 3 (one per joint), got 2"),
        ("colour = 1.0", {"colour": 1.0}, "colour"),
    ],
)
def test_bad_limits_raise_value_error_like_the_cli(cli_bin, tmp_path, line, limits, message):
    text = EXAMPLE.read_text()
    old = next(l for l in text.splitlines() if l.startswith("max_joint_rate_deg_s"))
    text = text.replace(old, f"[limits]\n{line}\n")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = subprocess.run([cli_bin, "plan", "--scenario", str(path), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as err:
        ffsr.plan(path)
    assert out.stderr.strip() == "error: " + str(err.value)
    assert message in str(err.value)
    d = scenario_dict()
    d["limits"] = limits
    with pytest.raises(ValueError) as err:
        ffsr.plan(d)
    assert message in str(err.value)


def test_limits_in_a_dict_equal_the_file():
    """A dict's "limits" key is the [limits] table (here: a C¹ dls plan at 10 ms)."""
    d = scenario_dict()
    d["limits"] = {"joint_rate_deg_s": 50.0, "joint_accel_deg_s2": 100.0}
    from_dict = ffsr.plan(d)
    from_text = ffsr.plan(c1_text(), method="dls", step=0.01)
    a = {k: v for k, v in from_dict.summary.items() if k != "scenario"}
    b = {k: v for k, v in from_text.summary.items() if k != "scenario"}
    assert a == b
    assert a["settings"]["limits"]["joint_accel_deg_s2"] == pytest.approx(100.0, rel=1e-15)
    np.testing.assert_array_equal(from_dict.trajectory["rate1_deg_s"], from_text.trajectory["rate1_deg_s"])
