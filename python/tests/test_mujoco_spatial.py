"""URDF robots in MuJoCo: the exported MJCF (`ffsr export --robot X.urdf --format mjcf`) against
the URDF itself, ffsr's generalized Jacobian (`ffsr eval`) against MuJoCo's Jacobians with the
free base eliminated by the momentum constraint, the torques of a spatial plan against MuJoCo's
inverse dynamics, and the prescribed-motion replay (python/examples/replay_mujoco.py).

Uses only the CLI binary (`FFSR_BIN`, else target/{debug,release}/ffsr), not the extension."""

import importlib.util
import json
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install mujoco)")

REPO = Path(__file__).resolve().parents[2]
UR5 = REPO / "tests" / "data" / "ur5_on_satellite.urdf"
# The verbatim UR5: its massless root link is `world` (MuJoCo's world body's name).
UR5_PLAIN = REPO / "tests" / "data" / "ur5_robot.urdf"
UR5_SCENARIO = REPO / "examples" / "ur5_satellite.toml"
EXAMPLE = REPO / "python" / "examples" / "replay_mujoco.py"
spec = importlib.util.spec_from_file_location("replay_mujoco", EXAMPLE)
replay = importlib.util.module_from_spec(spec)
spec.loader.exec_module(replay)

# A chain of our own: a prismatic joint, tilted axes, rotated inertial origins with full
# tensors, a fixed link welded mid-chain, a fixed side panel on the base and a fixed tool.
OWN = """<robot name="own &amp; odd">
  <link name="bus"><inertial><origin xyz="0.1 -0.05 0.2" rpy="0.3 -0.2 0.5"/><mass value="180"/>
    <inertia ixx="20" ixy="1.5" ixz="-0.7" iyy="25" iyz="0.9" izz="18"/></inertial></link>
  <link name="panel"><inertial><origin xyz="0 0.4 0" rpy="0.1 0 0"/><mass value="12"/>
    <inertia ixx="1.2" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="1.4"/></inertial></link>
  <joint name="panel_fix" type="fixed"><parent link="bus"/><child link="panel"/>
    <origin xyz="0 0.8 0.1" rpy="0 0 0.4"/></joint>
  <link name="a1"><inertial><origin xyz="0 0 0.2" rpy="0 0.2 0"/><mass value="8"/>
    <inertia ixx="0.12" ixy="0.01" ixz="0" iyy="0.11" iyz="0.02" izz="0.05"/></inertial></link>
  <joint name="q1" type="revolute"><parent link="bus"/><child link="a1"/>
    <origin xyz="0.6 0.1 0.3" rpy="0.2 0.1 -0.3"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/></joint>
  <link name="a2"><inertial><origin xyz="0.25 0 0" rpy="0.4 0 0.1"/><mass value="6"/>
    <inertia ixx="0.03" ixy="0" ixz="0.004" iyy="0.2" iyz="0" izz="0.19"/></inertial></link>
  <joint name="q2" type="continuous"><parent link="a1"/><child link="a2"/>
    <origin xyz="0 0 0.4" rpy="1.2 0 0"/><axis xyz="1 0 0"/></joint>
  <link name="slider"><inertial><origin xyz="0.1 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="a2"/><child link="slider"/>
    <origin xyz="0.5 0 0" rpy="0 0.3 0"/></joint>
  <link name="a3"><inertial><origin xyz="0.15 0.02 0" rpy="0 0 0.7"/><mass value="4"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.06" iyz="0" izz="0.07"/></inertial></link>
  <joint name="s3" type="prismatic"><parent link="slider"/><child link="a3"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0.2 0"/>
    <limit lower="-0.2" upper="0.3" effort="200" velocity="0.5"/></joint>
  <link name="a4"><inertial><origin xyz="0 0.1 0.05"/><mass value="3"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <joint name="q4" type="revolute"><parent link="a3"/><child link="a4"/>
    <origin xyz="0.3 0 0" rpy="0 -0.5 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="40" velocity="2"/></joint>
  <link name="a5"><inertial><origin xyz="0.05 0 0"/><mass value="2"/>
    <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.007"/></inertial></link>
  <joint name="q5" type="revolute"><parent link="a4"/><child link="a5"/>
    <origin xyz="0 0.2 0" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="2"/></joint>
  <link name="a6"><inertial><origin xyz="0 0 0.04"/><mass value="1"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
  <joint name="q6" type="revolute"><parent link="a5"/><child link="a6"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <link name="tool"/>
  <joint name="tool_fix" type="fixed"><parent link="a6"/><child link="tool"/>
    <origin xyz="0.12 0.01 0" rpy="0.1 0.2 0.3"/></joint>
</robot>
"""


def ffsr_bin() -> str:
    """The CLI as the replay example finds it ($FFSR_BIN, target/{debug,release}, PATH)."""
    return replay.find_cli()


def run(*args: str) -> str:
    out = subprocess.run([ffsr_bin(), *args], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def own_urdf(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("own") / "own.urdf"
    p.write_text(OWN)
    return p


# (URDF, end-effector link); None: the own chain (a file written per test module).
ROBOTS = [(UR5, "tool0"), (None, "tool")]


def _path(urdf, own):
    return urdf if urdf is not None else own


# ---------- URDF mass properties, welded here independently of ffsr ----------


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _floats(el, attr, default):
    """The numbers of attribute `attr` of `el` (`default` without the element or attribute)."""
    text = el.get(attr, default) if el is not None else default
    return np.array([float(v) for v in text.split()])


def welded_bodies(path: Path) -> dict:
    """{link name of each body: (mass, com, inertia about the com)} in the body frame, every
    link on a fixed joint merged into its parent body (parallel-axis theorem)."""
    root = ET.parse(path).getroot()
    links = {}
    for l in root.findall("link"):
        i = l.find("inertial")
        if i is None:
            links[l.get("name")] = (0.0, np.zeros(3), np.zeros((3, 3)))
            continue
        o = i.find("origin")
        xyz, rpy = _floats(o, "xyz", "0 0 0"), _floats(o, "rpy", "0 0 0")
        t = i.find("inertia")
        g = {k: float(t.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        it = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                       [g["ixz"], g["iyz"], g["izz"]]])
        r = rpy_matrix(rpy)
        links[l.get("name")] = (float(i.find("mass").get("value")), xyz, r @ it @ r.T)
    children = {}
    has_parent = set()
    for j in root.findall("joint"):
        o = j.find("origin")
        pose = (_floats(o, "xyz", "0 0 0"), rpy_matrix(_floats(o, "rpy", "0 0 0")))
        children.setdefault(j.find("parent").get("link"), []).append(
            (j.find("child").get("link"), j.get("type"), pose))
        has_parent.add(j.find("child").get("link"))
    (base,) = [l for l in links if l not in has_parent]
    bodies = {}

    def visit(link, body, p, r):
        m, c, i = links[link]
        if m > 0:
            bodies[body].append((m, p + r @ c, r @ i @ r.T))
        for child, kind, (t, rj) in children.get(link, []):
            if kind == "fixed":
                visit(child, body, p + r @ t, r @ rj)
            else:
                bodies[child] = []
                visit(child, child, np.zeros(3), np.eye(3))

    bodies[base] = []
    visit(base, base, np.zeros(3), np.eye(3))
    out = {}
    for name, parts in bodies.items():
        m = sum(p[0] for p in parts)
        c = sum(p[0] * p[1] for p in parts) / m
        i = sum(p[2] + p[0] * (np.dot(p[1] - c, p[1] - c) * np.eye(3) - np.outer(p[1] - c, p[1] - c))
                for p in parts)
        out[name] = (m, c, i)
    return out


def export_model(path: Path, ee: str):
    xml = run("export", "--robot", str(path), "--ee-frame", ee, "--format", "mjcf", "--out", "-")
    return mujoco.MjModel.from_xml_string(xml)


def quat_matrix(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("urdf,ee", ROBOTS + [(UR5_PLAIN, "tool0")])
def test_exported_model_has_the_urdf_mass_properties(urdf, ee, own_urdf):
    path = _path(urdf, own_urdf)
    m = export_model(path, ee)
    want = welded_bodies(path)
    assert m.nbody == len(want) + 1 and m.nq == len(want) - 1 + 7 and m.nv == len(want) - 1 + 6
    assert m.opt.gravity.tolist() == [0.0, 0.0, 0.0]
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    worst = 0.0
    for name, (mass, com, inertia) in want.items():
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "world_link" if name == "world" else name)
        assert b > 0, name
        r = quat_matrix(m.body_iquat[b])
        got = r @ np.diag(m.body_inertia[b]) @ r.T
        scale = np.abs(inertia).max()
        worst = max(worst, np.abs(got - inertia).max() / scale)
        assert m.body_mass[b] == pytest.approx(mass, rel=1e-12), name
        np.testing.assert_allclose(m.body_ipos[b], com, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(got, inertia, rtol=0, atol=1e-12 * scale, err_msg=name)
    print(f"{path.name}: inertia tensors agree to {worst:.1e} (relative to each body's largest entry)")
    # Joint ranges are MuJoCo joint limits (the continuous joint of the own robot: none).
    root = ET.parse(path).getroot()
    for j in root.findall("joint"):
        if j.get("type") in ("revolute", "prismatic"):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.get("name"))
            lim = j.find("limit")
            assert m.jnt_limited[jid] == 1
            assert m.jnt_range[jid].tolist() == [float(lim.get("lower")), float(lim.get("upper"))]
        elif j.get("type") == "continuous":
            assert m.jnt_limited[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.get("name"))] == 0


class Mj:
    """MuJoCo model and data with the zero-momentum helpers (base rows of the free joint:
    linear velocity in world axes, angular velocity in base axes)."""

    def __init__(self, model):
        self.m = model
        self.d = mujoco.MjData(model)
        self.M = np.zeros((model.nv, model.nv))
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")

    def forward(self, qpos, qvel):
        self.d.qpos[:], self.d.qvel[:] = qpos, qvel
        mujoco.mj_forward(self.m, self.d)
        try:
            mujoco.mj_fullM(self.m, self.d, self.M)
        except TypeError:
            mujoco.mj_fullM(self.m, self.M, self.d.qM)
        return self.M

    def base_velocity(self, qpos, qd):
        """q̇_b with zero generalized base momentum M_bb q̇_b + M_bj q̇ = 0 (⇔ P = L = 0)."""
        n = len(qd)
        M = self.forward(qpos, np.zeros(6 + n))
        return -np.linalg.solve(M[:6, :6], M[:6, 6:] @ qd)


def eval_json(path, ee, q_deg, wxyz):
    return json.loads(run("eval", "--robot", str(path), "--ee-frame", ee, "--joints",
                          ",".join(repr(float(v)) for v in q_deg), "--base-orientation",
                          ",".join(repr(float(v)) for v in wxyz), "--format", "json"))


@pytest.mark.parametrize("urdf,ee", ROBOTS)
def test_generalized_jacobian_is_mujocos_with_the_base_eliminated(urdf, ee, own_urdf):
    """J_g = J_j − J_b M_bb⁻¹ M_bj: MuJoCo's site Jacobians (free base) with the base rates of
    zero momentum, against `ffsr eval` (rows ω then v, world axes)."""
    path = _path(urdf, own_urdf)
    mj = Mj(export_model(path, ee))
    n = mj.m.nv - 6
    scales = np.array([1.0 if mj.m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE else np.pi / 180
                       for j in range(1, mj.m.njnt)])
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(4):
        q = rng.uniform(-120, 120, n)
        q[scales == 1.0] = rng.uniform(-0.15, 0.25, (scales == 1.0).sum())
        w = rng.normal(size=4)
        w /= np.linalg.norm(w)
        e = eval_json(path, ee, q, w)
        # The printed quaternion is the one MuJoCo gets (its norm is 1 to rounding).
        wxyz = np.array(e["base_pose"]["orientation_wxyz"])
        qpos = np.concatenate([e["base_pose"]["position"], wxyz, q * scales])
        mj.forward(qpos, np.zeros(6 + n))
        jacp, jacr = np.zeros((3, 6 + n)), np.zeros((3, 6 + n))
        mujoco.mj_jacSite(mj.m, mj.d, jacp, jacr, mj.site)
        M = mj.M
        eliminate = -np.linalg.solve(M[:6, :6], M[:6, 6:])
        jac = np.vstack([jacr, jacp])
        jg = (jac[:, 6:] + jac[:, :6] @ eliminate)
        want = np.array(e["jacobian"])
        # ffsr's columns are per unit interface rate (rad/s; m/s for prismatic joints).
        scale = np.abs(want).max()
        worst = max(worst, np.abs(jg - want).max() / scale)
        np.testing.assert_allclose(jg, want, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(mj.d.site_xpos[mj.site], e["pose"]["position"], rtol=0, atol=1e-12)
        # The system centre of mass is at the origin, as in ffsr.
        np.testing.assert_allclose(mj.d.subtree_com[0], 0.0, atol=1e-12)
    print(f"{path.name}: J_g agrees with MuJoCo to {worst:.1e} of its largest entry")


def read_csv(path: Path) -> dict:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {k: data[k] for k in data.dtype.names}


def spatial_plan(scenario: Path, out: Path, *extra: str) -> dict:
    run("plan", "--scenario", str(scenario), "--out", str(out), "--format", "json", *extra)
    return read_csv(out / "trajectory.csv")


def own_scenario(tmp: Path, own: Path) -> Path:
    s = tmp / "own.toml"
    s.write_text(f"""robot = "{own}"
ee_frame = "tool"
step = 0.01
[initial]
joints_deg = [20.0, 40.0, 0.05, -30.0, 50.0, 10.0]
[path]
waypoints = [{{ t = 2.0, displacement = [0.03, -0.02, 0.02], rotation_deg = [5.0, 0.0, 10.0] }}]
[method]
name = "dls"
threshold = 1e-4
""")
    return s


def torque_agreement(path, ee, tr):
    """Per record: max_i |τ_ffsr − τ_MuJoCo| / peak |τ|, with q̈ from the recorded rates by the
    second-order three-point rule (numpy.gradient) and the base acceleration that leaves the
    base unforced, checked by mj_inverse (its base rows ≈ 0)."""
    mj = Mj(export_model(path, ee))
    n = mj.m.nv - 6
    slide = [mj.m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE for j in range(1, mj.m.njnt)]
    unit = lambda i: (f"q{i}_m", f"qd{i}_m_s", f"force{i}_n") if slide[i - 1] else (  # noqa: E731
        f"q{i}_deg", f"qd{i}_deg_s", f"torque{i}_nm")
    scale = np.array([1.0 if s else np.pi / 180 for s in slide])
    q = np.column_stack([tr[unit(i)[0]] for i in range(1, n + 1)]) * scale
    qd = np.column_stack([tr[unit(i)[1]] for i in range(1, n + 1)]) * scale
    tau = np.column_stack([tr[unit(i)[2]] for i in range(1, n + 1)])
    qdd = np.gradient(qd, tr["t"], axis=0, edge_order=2)
    peak = np.abs(tau).max()
    err = np.empty(len(q))
    base_residual = 0.0
    for k in range(len(q)):
        qpos = np.concatenate([[tr[f"base_{c}"][k] for c in ("x", "y", "z", "qw", "qx", "qy", "qz")],
                               q[k]])
        vb = mj.base_velocity(qpos, qd[k])
        M = mj.forward(qpos, np.concatenate([vb, qd[k]]))
        bias = mj.d.qfrc_bias.copy()
        ab = -np.linalg.solve(M[:6, :6], M[:6, 6:] @ qdd[k] + bias[:6])
        mj.d.qacc[:] = np.concatenate([ab, qdd[k]])
        mujoco.mj_inverse(mj.m, mj.d)
        f = mj.d.qfrc_inverse
        base_residual = max(base_residual, np.abs(f[:6]).max() / peak)
        err[k] = np.abs(f[6:] - tau[k]).max() / peak
    return err, peak, base_residual


@pytest.mark.parametrize("urdf,ee", ROBOTS)
def test_plan_torques_are_mujocos_inverse_dynamics(urdf, ee, own_urdf, tmp_path):
    path = _path(urdf, own_urdf)
    if urdf is not None:
        tr = spatial_plan(UR5_SCENARIO, tmp_path / "ur5", "--method", "dls", "--step", "0.01")
    else:
        tr = spatial_plan(own_scenario(tmp_path, own_urdf), tmp_path / "own")
    err, peak, residual = torque_agreement(path, ee, tr)
    assert peak > 1e-3
    share = np.mean(err <= 1e-6)
    print(f"{path.name}: {len(err)} samples, peak |τ| {peak:.3e}; |Δτ|/peak max {err.max():.1e}, "
          f"median {np.median(err):.1e}; {100 * share:.1f} % within 1e-6; mj_inverse base "
          f"force {residual:.1e} of the peak")
    assert residual < 1e-9
    assert share >= 0.95 and err.max() <= 0.01


def test_torque_check_can_fail(tmp_path, own_urdf):
    """The comparison detects a different robot: 1 % more mass on the last body in MuJoCo."""
    tr = spatial_plan(own_scenario(tmp_path, own_urdf), tmp_path / "own")
    heavier = tmp_path / "heavier.urdf"
    heavier.write_text(OWN.replace('<mass value="1"/>', '<mass value="1.01"/>'))
    err, _, _ = torque_agreement(heavier, "tool", tr)
    assert err.max() > 1e-4


def test_prescribed_replay_of_the_ur5_dls_plan_agrees(tmp_path):
    """At the example's own step (1 ms): the replay integrates one RK4 step per interval."""
    run("plan", "--scenario", str(UR5_SCENARIO), "--method", "dls", "--out", str(tmp_path),
        "--format", "json")
    dev = replay.replay_spatial(tmp_path / "trajectory.csv", UR5, "tool0", ffsr_bin())["deviations"]
    print(f"ur5 dls replay: {dev}")
    assert max(dev.values()) <= replay.TOLERANCE, dev


def test_replay_detects_a_different_robot(tmp_path):
    """The replay can fail: a 1 % heavier forearm in MuJoCo moves the base differently."""
    run("plan", "--scenario", str(UR5_SCENARIO), "--method", "dls", "--step", "0.01",
        "--out", str(tmp_path), "--format", "json")
    text = UR5.read_text()
    assert text.count('<mass value="2.275"/>') == 1
    other = tmp_path / "heavier.urdf"
    other.write_text(text.replace('<mass value="2.275"/>', '<mass value="2.29775"/>'))
    xml = run("export", "--robot", str(other), "--ee-frame", "tool0", "--format", "mjcf",
              "--out", "-")
    bad = replay.replay_spatial(tmp_path / "trajectory.csv", UR5, "tool0", xml=xml)["deviations"]
    assert max(bad.values()) > 1e-6, bad


def test_prescribed_replay_of_the_own_chain_agrees(tmp_path, own_urdf):
    """A prismatic joint and welded fixed links in the replay too (10 ms steps)."""
    spatial_plan(own_scenario(tmp_path, own_urdf), tmp_path / "own")
    dev = replay.replay_spatial(tmp_path / "own" / "trajectory.csv", own_urdf, "tool",
                                ffsr_bin())["deviations"]
    print(f"own chain replay: {dev}")
    assert max(dev.values()) <= replay.TOLERANCE, dev
