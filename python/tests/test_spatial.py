"""The spatial (URDF) API: `SpatialRobot` and `ffsr.plan` on URDF scenarios, against the CLI's
JSON and files (`ffsr eval/base-motion/plan --robot X.urdf`) and independent checks."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ffsr

REPO = Path(__file__).resolve().parents[2]
UR5 = REPO / "tests" / "data" / "ur5_on_satellite.urdf"
JOINT_LOOP = REPO / "examples" / "ur5_joint_loop.csv"

# A second robot: revolute, prismatic, revolute on skew axes, with off-diagonal inertias and
# CoM offsets, and a fixed tool link (welded in).
RPR_URDF = """<robot name="rpr">
  <link name="base"><inertial><mass value="80"/><origin xyz="0.05 -0.02 0.01"/>
    <inertia ixx="6" ixy="0.2" ixz="-0.1" iyy="5" iyz="0.3" izz="7"/></inertial></link>
  <link name="l1"><inertial><mass value="6"/><origin xyz="0.1 0.02 0.3"/>
    <inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.25" iyz="-0.02" izz="0.1"/></inertial></link>
  <link name="l2"><inertial><mass value="4"/><origin xyz="0 0.2 0"/>
    <inertia ixx="0.08" ixy="0" ixz="0.01" iyy="0.02" iyz="0" izz="0.08"/></inertial></link>
  <link name="l3"><inertial><mass value="2"/><origin xyz="0.1 0 0.05"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0.001" izz="0.02"/></inertial></link>
  <link name="tool"><inertial><mass value="0.5"/><origin xyz="0 0 0.02"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.4 0 0.3" rpy="0.1 0.2 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0.5" rpy="0 0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
  <joint name="wrist" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.3 0" rpy="0 0 0.4"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="3"/></joint>
  <joint name="flange" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.15 0 0.05"/></joint>
</robot>
"""

UR5_STATES = [
    ([10.0, -70.0, 90.0, -110.0, 30.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
    ([0.0, -60.0, 80.0, -30.0, 45.0, 20.0], [0.5, 0.5, -0.5, 0.5]),
    ([-35.5, 12.0, 140.0, 3.0, -88.0, 170.0], [0.9, 0.3, 0.3, np.sqrt(1 - 0.81 - 0.18)]),
]
RPR_STATES = [
    ([20.0, 0.1, -35.0], [1.0, 0.0, 0.0, 0.0]),
    ([-75.0, -0.3, 120.0], [0.8, 0.0, 0.6, 0.0]),
]

TOL = 1e-15


@pytest.fixture(scope="module")
def ur5():
    return ffsr.SpatialRobot.from_urdf(UR5, ee_frame="tool0")


@pytest.fixture(scope="module")
def rpr_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("rpr") / "rpr.urdf"
    p.write_text(RPR_URDF)
    return p


@pytest.fixture(scope="module")
def rpr(rpr_file):
    return ffsr.SpatialRobot.from_urdf(str(rpr_file))


def close(a, b):
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=TOL, atol=TOL)


def cli_eval(cli, path, joints, wxyz, ee=None):
    args = ["eval", "--robot", str(path), "--joints", ",".join(repr(float(v)) for v in joints),
            "--base-orientation", ",".join(repr(float(v)) for v in wxyz)]
    if ee:
        args += ["--ee-frame", ee]
    return cli(*args)


def check_eval_against_cli(e, ref):
    close(e.pose["position"], ref["pose"]["position"])
    close(e.pose["orientation_wxyz"], ref["pose"]["orientation_wxyz"])
    close(e.base_pose["position"], ref["base_pose"]["position"])
    close(e.base_pose["orientation_wxyz"], ref["base_pose"]["orientation_wxyz"])
    close(e.jacobian, ref["jacobian"])
    close(e.jacobian_base, ref["jacobian_base"])
    close(e.base_velocity_map, ref["base_velocity_map"])
    close(e.kappa, ref["kappa"])
    close(e.com, ref["com"])
    close(e.joints_deg, [j["value"] for j in ref["joints"]])


# --- construction and properties ----------------------------------------------------------


def test_properties_equal_the_cli(ur5, rpr, cli, rpr_file):
    ref = cli_eval(cli, UR5, [0] * 6, [1, 0, 0, 0], ee="tool0")
    assert ur5.dof == 6
    assert ur5.joint_names == [j["name"] for j in ref["joints"]]
    assert ur5.joint_kinds == [j["kind"] for j in ref["joints"]]
    assert ur5.joint_units == [j["unit"] for j in ref["joints"]]
    assert ur5.ee_frame == ref["ee_frame"] == "tool0"
    assert ur5.name == ref["robot"]
    close(ur5.total_mass, ref["total_mass"])
    close(ur5.masses.sum(), ur5.total_mass)
    assert len(ur5.masses) == len(ur5.body_names) == 7
    ref2 = cli_eval(cli, rpr_file, [0] * 3, [1, 0, 0, 0])
    assert rpr.joint_kinds == ["revolute", "prismatic", "revolute"]
    assert rpr.joint_units == ["deg", "m", "deg"]
    assert rpr.ee_frame == ref2["ee_frame"]
    # The fixed tool is welded into the last body: 0.5 kg on l3's 2 kg.
    close(rpr.masses, [80.0, 6.0, 4.0, 2.5])
    close(rpr.total_mass, ref2["total_mass"])
    assert "SpatialRobot(name=" in repr(rpr)


def test_from_urdf_text_path_and_pathlike_agree(rpr_file):
    a = ffsr.SpatialRobot.from_urdf(RPR_URDF)
    b = ffsr.SpatialRobot.from_urdf(rpr_file)
    c = ffsr.SpatialRobot.from_urdf(str(rpr_file), ee_frame="tool")
    q = [20.0, 0.1, -35.0]
    close(a.eval(q).jacobian, b.eval(q).jacobian)
    # The default end effector is the last moving body; the fixed tool is 0.15 m further.
    assert c.ee_frame == "tool" and b.ee_frame == "l3"
    d = np.linalg.norm(c.eval(q).pose["position"] - b.eval(q).pose["position"])
    np.testing.assert_allclose(d, np.hypot(0.15, 0.05), rtol=1e-14)


def test_from_urdf_errors(tmp_path):
    with pytest.raises(ValueError, match=r"robot file .*nope\.urdf does not exist"):
        ffsr.SpatialRobot.from_urdf(str(tmp_path / "nope.urdf"))
    with pytest.raises(ValueError, match="is not a regular file"):
        ffsr.SpatialRobot.from_urdf(tmp_path)
    big = tmp_path / "big.urdf"
    # The CLI's URDF budget (4 MiB), for a file and for text alike.
    big.write_text(" " * ((4 << 20) + 1))
    with pytest.raises(ValueError, match="at most 4194304 are read"):
        ffsr.SpatialRobot.from_urdf(big)
    with pytest.raises(ValueError, match="has 4194312 bytes; at most 4194304 are read"):
        ffsr.SpatialRobot.from_urdf("<robot>" + " " * ((4 << 20) + 1))
    with pytest.raises(ValueError, match="invalid URDF text"):
        ffsr.SpatialRobot.from_urdf("<robot name='x'><link name='a'/>")
    with pytest.raises(ValueError, match="ee_frame|nosuch"):
        ffsr.SpatialRobot.from_urdf(RPR_URDF, ee_frame="nosuch")
    with pytest.raises(TypeError, match="path_or_text"):
        ffsr.SpatialRobot.from_urdf(3)


def test_from_urdf_file_error_equals_the_cli(tmp_path, cli_bin):
    bad = tmp_path / "bad.urdf"
    bad.write_text(RPR_URDF.replace('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>'))
    out = subprocess.run([cli_bin, "eval", "--robot", str(bad)], capture_output=True, text=True)
    assert out.returncode == 2
    message = out.stderr.strip().removeprefix("error: ")
    with pytest.raises(ValueError) as e:
        ffsr.SpatialRobot.from_urdf(bad)
    assert str(e.value) == message


# --- eval -----------------------------------------------------------------------------------


@pytest.mark.parametrize("joints,wxyz", UR5_STATES)
def test_eval_equals_cli_ur5(ur5, cli, joints, wxyz):
    wxyz = list(np.asarray(wxyz) / np.linalg.norm(wxyz))
    ref = cli_eval(cli, UR5, joints, wxyz, ee="tool0")
    check_eval_against_cli(ur5.eval(joints, base_orientation_wxyz=wxyz), ref)


@pytest.mark.parametrize("joints,wxyz", RPR_STATES)
def test_eval_equals_cli_prismatic_robot(rpr, rpr_file, cli, joints, wxyz):
    ref = cli_eval(cli, rpr_file, joints, wxyz)
    e = rpr.eval(np.array(joints), wxyz)
    check_eval_against_cli(e, ref)
    assert ref["joints"][1]["unit"] == "m"


def test_eval_default_orientation_and_arrays(ur5):
    q = UR5_STATES[0][0]
    a, b = ur5.eval(q), ur5.eval(q, base_orientation_wxyz=(1, 0, 0, 0))
    close(a.jacobian, b.jacobian)
    assert a.jacobian.shape == (6, 6) and a.base_velocity_map.shape == (6, 6)
    # Built once: the same read-only array on every access.
    assert a.jacobian is a.jacobian
    with pytest.raises(ValueError):
        a.jacobian[0, 0] = 1.0
    assert a.pose is a.pose
    with pytest.raises(ValueError):
        a.pose["position"][0] = 1.0
    # Base axes: J̃ = diag(R0ᵀ, R0ᵀ) J_g.
    w = np.array([0.5, 0.5, -0.5, 0.5])
    e = ur5.eval(q, w)
    r0 = quat_matrix(e.base_pose["orientation_wxyz"])
    rt = np.kron(np.eye(2), r0.T)
    np.testing.assert_allclose(rt @ e.jacobian, e.jacobian_base, atol=1e-14)
    # J̃ depends on q only.
    np.testing.assert_allclose(e.jacobian_base, a.jacobian_base, atol=1e-14)
    assert "SpatialEval(" in repr(e)


def quat_matrix(wxyz):
    w, x, y, z = wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotvec(r):
    """The rotation vector of a rotation matrix near the identity (small angles)."""
    return 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])


@pytest.mark.parametrize("robot_name", ["ur5", "rpr"])
def test_jacobian_from_finite_differences(robot_name, request):
    """Independent check of J_g and of B's linear rows from the poses: with the origin at the
    system CoM every position is R0·g(q), so at a held base orientation
    v_e = ω0 × p_e + ∂p_e/∂q q̇, ω_e = ω0 + (∂R_e/∂q R_eᵀ)^∨ q̇ and ṗ0 = ω0 × p0 + ∂p0/∂q q̇,
    with ω0 = B[:3] q̇; the central differences of eval's poses give the ∂/∂q terms."""
    robot = request.getfixturevalue(robot_name)
    q0 = np.array(UR5_STATES[2][0] if robot_name == "ur5" else RPR_STATES[0][0])
    w = np.array([0.8, 0.0, 0.6, 0.0])
    scale = np.array([np.pi / 180 if u == "deg" else 1.0 for u in robot.joint_units])
    e0 = robot.eval(q0, w)
    assert np.all(np.abs(e0.com) < 1e-12)
    h = 1e-6
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = h / scale[k]
        ep, em = robot.eval(q0 + dq, w), robot.eval(q0 - dq, w)
        omega0 = e0.base_velocity_map[:3, k]
        d_ee = (ep.pose["position"] - em.pose["position"]) / (2 * h)
        d_base = (ep.base_pose["position"] - em.base_pose["position"]) / (2 * h)
        rp, rm = quat_matrix(ep.pose["orientation_wxyz"]), quat_matrix(em.pose["orientation_wxyz"])
        d_rot = rotvec(rp @ rm.T) / (2 * h)
        np.testing.assert_allclose(
            e0.jacobian[3:, k], np.cross(omega0, e0.pose["position"]) + d_ee, atol=1e-7)
        np.testing.assert_allclose(e0.jacobian[:3, k], omega0 + d_rot, atol=1e-7)
        np.testing.assert_allclose(
            e0.base_velocity_map[3:, k], np.cross(omega0, e0.base_pose["position"]) + d_base,
            atol=1e-7)


def test_eval_errors(ur5, rpr):
    with pytest.raises(ValueError, match=r"joints_deg needs 6 values for this robot \(.*\), got 5"):
        ur5.eval([0.0] * 5)
    with pytest.raises(ValueError, match="joints_deg: 'NaN' is not a finite number"):
        ur5.eval([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"base_orientation_wxyz must be a unit quaternion .*norm 2"):
        ur5.eval([0.0] * 6, (2, 0, 0, 0))
    with pytest.raises(ValueError, match=r"base_orientation_wxyz needs 4 numbers"):
        ur5.eval([0.0] * 6, (1, 0, 0))
    with pytest.raises(ValueError, match="base_orientation_wxyz: 'inf' is not a finite number"):
        ur5.eval([0.0] * 6, (float("inf"), 0, 0, 0))
    with pytest.raises(TypeError, match=r"joints_deg\[2\] must be a number"):
        ur5.eval([0.0, "a", 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="slide"):
        rpr.eval([0.0, 0.0])


# --- eval_many ------------------------------------------------------------------------------


def test_eval_many_equals_a_loop_of_eval(ur5, rpr):
    rng = np.random.default_rng(3)
    for robot, lo, hi in [(ur5, -170, 170), (rpr, -0.4, 0.4)]:
        n = robot.dof
        q = rng.uniform(-170, 170, size=(25, n))
        if robot is rpr:
            q[:, 1] = rng.uniform(lo, hi, size=25)
        w = rng.normal(size=(25, 4))
        w /= np.linalg.norm(w, axis=1, keepdims=True)
        for orient in [None, w[0], w]:
            b = robot.eval_many(q, orient)
            assert len(b) == 25
            assert b.jacobian.shape == (25, 6, n) and b.com.shape == (25, 3)
            for i in range(25):
                o = None if orient is None else (orient if orient.ndim == 1 else orient[i])
                e = robot.eval(q[i], o)
                np.testing.assert_array_equal(b.jacobian[i], e.jacobian)
                np.testing.assert_array_equal(b.jacobian_base[i], e.jacobian_base)
                np.testing.assert_array_equal(b.base_velocity_map[i], e.base_velocity_map)
                assert b.kappa[i] == e.kappa
                np.testing.assert_array_equal(b.com[i], e.com)
                for key in ("position", "orientation_wxyz"):
                    np.testing.assert_array_equal(b.pose[key][i], e.pose[key])
                    np.testing.assert_array_equal(b.base_pose[key][i], e.base_pose[key])


def test_eval_many_errors(ur5):
    with pytest.raises(ValueError, match=r"joints_deg must have 6 columns .*got shape \(2, 5\)"):
        ur5.eval_many(np.zeros((2, 5)))
    q = np.zeros((3, 6))
    q[2, 4] = np.nan
    with pytest.raises(ValueError, match="joints_deg row 2: 'NaN' is not a finite number"):
        ur5.eval_many(q)
    with pytest.raises(ValueError, match=r"must have shape \(4,\) or \(2, 4\)"):
        ur5.eval_many(np.zeros((2, 6)), np.ones((3, 4)) / 2)
    w = np.array([[1.0, 0, 0, 0], [1.0, 1.0, 0, 0]])
    with pytest.raises(ValueError, match="base_orientation_wxyz row 1 must be a unit quaternion"):
        ur5.eval_many(np.zeros((2, 6)), w)
    assert len(ur5.eval_many(np.zeros((0, 6)))) == 0


# --- base_motion ----------------------------------------------------------------------------


def read_joint_loop():
    rows = np.loadtxt(JOINT_LOOP, delimiter=",", skiprows=1)
    return rows[:, 0], rows[:, 1:7], rows[:, 7:13]


def test_base_motion_equals_cli(ur5, cli_bin, tmp_path):
    wxyz = [0.5, 0.5, -0.5, 0.5]
    out = subprocess.run(
        [cli_bin, "base-motion", "--robot", str(UR5), "--ee-frame", "tool0", "--joint-path",
         str(JOINT_LOOP), "--base-orientation", "0.5,0.5,-0.5,0.5", "--step", "0.01",
         "--out", str(tmp_path), "--format", "json"],
        capture_output=True, text=True, check=True)
    ref = json.loads(out.stdout)
    t, q, qd = read_joint_loop()
    got = ur5.base_motion(t, q, qd, base_orientation_wxyz=wxyz, step=0.01)
    traj = got.pop("trajectory")
    ref.pop("files")
    assert got.keys() == ref.keys()
    flat = lambda d: json.dumps(d, sort_keys=True)  # noqa: E731
    assert flat(got) == flat(ref)
    csv = np.genfromtxt(tmp_path / "base_motion.csv", delimiter=",", names=True)
    assert list(traj) == list(csv.dtype.names)
    for name in traj:
        close(traj[name], csv[name])
    assert ref["momentum_residual"]["angular_kg_m2_s"] < 1e-9


def test_base_motion_errors(ur5):
    t, q, qd = read_joint_loop()
    with pytest.raises(ValueError, match=r"q must have shape \(41, 6\)"):
        ur5.base_motion(t, q[:, :5], qd)
    with pytest.raises(ValueError, match=r"qd must have shape \(41, 6\)"):
        ur5.base_motion(t, q, qd[:40])
    with pytest.raises(ValueError, match="step must be a number of seconds > 0, got 0"):
        ur5.base_motion(t, q, qd, step=0.0)
    bad = t.copy()
    bad[3] = bad[2]
    with pytest.raises(ValueError, match=r"joint path \(t, q, qd\): .*sample 4: times must increase"):
        ur5.base_motion(bad, q, qd)
    with pytest.raises(ValueError, match="at least 2 samples"):
        ur5.base_motion(t[:1], q[:1], qd[:1])
    with pytest.raises(ValueError, match="^step "):
        ur5.base_motion(np.array([0.0, 1e12]), q[:2], qd[:2], step=1e-3)
    with pytest.raises(ValueError, match="base_orientation_wxyz must be a unit quaternion"):
        ur5.base_motion(t, q, qd, base_orientation_wxyz=[1, 1, 0, 0])


# --- plan -----------------------------------------------------------------------------------

SCENARIO = f"""
robot = "{UR5}"
ee_frame = "tool0"
step = 0.01
feedback_gain = 10.0

[initial]
joints_deg = [10.0, -70.0, 90.0, -110.0, 30.0, 0.0]

[path]
waypoints = [{{ t = 0.5, displacement = [-0.01, 0.0, 0.0], rotation_deg = [0.0, 0.0, 5.0] }}]

[method]
name = "dls"
threshold = 0.003
max_damping = 1e-3
"""


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("scen") / "ur5.toml"
    p.write_text(SCENARIO)
    return p


def read_csv_columns(path):
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    cells = [l.split(",") for l in lines[1:]]
    return {n: np.array([float(r[i]) if r[i] else np.nan for r in cells])
            for i, n in enumerate(names)}


@pytest.mark.parametrize("method", ["dls", "none"])
def test_plan_equals_cli(cli_bin, scenario_file, tmp_path, method):
    out = subprocess.run(
        [cli_bin, "plan", "--scenario", str(scenario_file), "--method", method, "--out",
         str(tmp_path), "--format", "json"], capture_output=True, text=True, check=True)
    ref = json.loads(out.stdout)
    p = ffsr.plan(str(scenario_file), method)
    assert isinstance(p, ffsr.SpatialPlan)
    assert json.dumps(p.summary, sort_keys=True) == json.dumps(ref, sort_keys=True)
    csv = read_csv_columns(tmp_path / "trajectory.csv")
    assert list(p.trajectory) == list(csv)
    for name, col in csv.items():
        np.testing.assert_array_equal(p.trajectory[name], col)
    assert p.completed == ref["completed"]
    assert p.stop_reason == ref["stop_reason"]
    assert p.robot.dof == 6
    assert method in repr(p)


def test_plan_text_dict_and_write(scenario_file, tmp_path):
    a = ffsr.plan(scenario_file)
    b = ffsr.plan(SCENARIO)
    tomllib = pytest.importorskip("tomllib")
    c = ffsr.plan(tomllib.loads(SCENARIO))
    for p in (b, c):
        np.testing.assert_array_equal(p.trajectory["kappa"], a.trajectory["kappa"])
    assert b.summary["scenario"] == "text" and c.summary["scenario"] == "dict"
    summary = a.write(tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    got = read_csv_columns(tmp_path / "trajectory.csv")
    for name, col in got.items():
        np.testing.assert_array_equal(a.trajectory[name], col)
    # Overrides as the CLI's flags.
    d = ffsr.plan(scenario_file, step=0.02, feedback_gain=0.0)
    assert d.summary["settings"]["step"] == 0.02
    assert d.summary["settings"]["feedback_gain"] == 0.0
    # Planar scenarios still give a planar Plan.
    assert isinstance(ffsr.plan("paper", "none"), ffsr.Plan)


def test_plan_errors(scenario_file):
    with pytest.raises(ValueError, match="method timescale is not available for URDF robots"):
        ffsr.plan(scenario_file, "timescale")
    with pytest.raises(ValueError, match="method must be one of"):
        ffsr.plan(scenario_file, "bogus")
    with pytest.raises(ValueError, match="rk4"):
        ffsr.plan(scenario_file, integrator="euler")
    with pytest.raises(ValueError, match="--feedback-gain must be a number in"):
        ffsr.plan(scenario_file, feedback_gain=-1.0)
    with pytest.raises(ValueError, match="--step "):
        ffsr.plan(scenario_file, step=0.0)
    with pytest.raises(ValueError, match=r"invalid scenario file .*initial\.joints_deg needs 6"):
        bad = scenario_file.parent / "bad.toml"
        bad.write_text(SCENARIO.replace("-110.0, 30.0, 0.0]", "-110.0, 30.0]"))
        ffsr.plan(bad)
    with pytest.raises(ValueError, match=r"(?s)invalid scenario: .*unknown field `bogus`"):
        ffsr.plan(SCENARIO + "\nbogus = 1\n")


@pytest.mark.parametrize("python_kw, flags", [
    ({"feedback_gain": -1.0}, ["--feedback-gain", "-1"]),
    ({"feedback_gain": 2e6}, ["--feedback-gain", "2e6"]),
    ({"step": 0.0}, ["--step", "0"]),
    ({"step": 1e-7}, ["--step", "1e-7"]),
    ({"step": 11.0}, ["--step", "11"]),
    ({"integrator": "euler"}, ["--integrator", "euler"]),
])
def test_bad_spatial_overrides_have_the_clis_message(scenario_file, cli_bin, tmp_path, python_kw, flags):
    """One validation in ffsr-io for both front ends: the ValueError is the CLI's error line."""
    out = subprocess.run([cli_bin, "plan", "--scenario", str(scenario_file), *flags,
                          "--out", str(tmp_path / "o")], capture_output=True, text=True, check=False)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("error: "), out.stderr
    with pytest.raises(ValueError) as e:
        ffsr.plan(scenario_file, **python_kw)
    assert str(e.value) == out.stderr.strip()[len("error: "):]
    assert not (tmp_path / "o").exists()
