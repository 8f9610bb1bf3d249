"""Robot construction and kinematics against the CLI (`ffsr eval`) and independent checks."""

import numpy as np
import pytest

import ffsr

STATES = [
    (18.0, [-35.0, 27.0, -5.0]),
    (0.0, [10.0, 80.0, -120.0]),
    (-140.5, [170.0, -3.25, 45.0]),
    (33.0, [0.0, 0.0, 0.0]),
]

ROBOT_4 = """
name = "four"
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


def close(a, b, ulps=8):
    """Equal within a few ulps (separately compiled binaries may differ in libm's last bit)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    np.testing.assert_allclose(a, b, rtol=ulps * 2.2e-16, atol=1e-13)


@pytest.mark.parametrize("phi0,q", STATES)
def test_eval_matches_cli(cli, phi0, q):
    ref = cli("eval", "--base-attitude", str(phi0), "--joints", ",".join(map(str, q)))
    e = ffsr.Robot.paper().eval(phi0, q)
    assert set(e.pose) == {"attitude_deg", "x", "y"}
    close([e.pose[k] for k in ("attitude_deg", "x", "y")],
          [ref["pose"][k] for k in ("attitude_deg", "x", "y")])
    close(e.jacobian, ref["jacobian"])
    close(e.det, ref["det"])
    close(e.kappa, ref["kappa"])
    close(e.momentum_row["base"], ref["momentum_row"]["base"])
    close(e.momentum_row["joints"], ref["momentum_row"]["joints"])
    close(e.virtual_lengths, ref["virtual_lengths"])
    close(e.reduced_inertia, ref["reduced_inertia"])
    assert e.reduced_inertia.shape == (3, 3) and e.reduced_inertia.dtype == np.float64
    assert e.base_attitude_deg == phi0
    close(e.joints_deg, q)


def test_four_link_robot_matches_cli(cli, tmp_path):
    path = tmp_path / "four.toml"
    path.write_text(ROBOT_4)
    r = ffsr.Robot.from_toml(path)
    assert r.name == "four" and r.dof == 4
    assert r.links[3] == {"mass": 20.0, "inertia": 5.0, "length": 1.5, "com": 0.5}
    q = [10.0, -20.0, 30.0, 40.0]
    ref = cli("eval", "--robot", str(path), "--base-attitude", "5", "--joints", "10,-20,30,40")
    e = r.eval(5.0, q)
    assert e.jacobian.shape == (3, 4)
    close(e.jacobian, ref["jacobian"])
    assert e.det is None and e.kappa is None and ref["det"] is None
    close(e.momentum_row["joints"], ref["momentum_row"]["joints"])
    close(e.reduced_inertia, ref["reduced_inertia"])
    # The same robot from text and from keyword arguments.
    r2 = ffsr.Robot.from_toml(ROBOT_4)
    r3 = ffsr.Robot(base=r.base, links=r.links, name="four")
    for other in (r2, r3):
        np.testing.assert_array_equal(other.eval(5.0, q).jacobian, e.jacobian)


def test_jacobian_against_finite_differences():
    """Column i of J_g is dX_e/dθ_i with the base turning as momentum conservation demands:
    dφ0 = −(I_θi/I_ω) dθ_i (independent of how the library assembles J_g)."""
    r = ffsr.Robot.paper()
    phi0, q = 18.0, np.array([-35.0, 27.0, -5.0])
    e = r.eval(phi0, q)
    iw, it = e.momentum_row["base"], e.momentum_row["joints"]
    h = 1e-5  # degrees
    for i in range(3):
        def pose(s):
            dq = np.zeros(3)
            dq[i] = s * h
            p = r.eval(phi0 - s * h * it[i] / iw, q + dq).pose
            return np.array([np.radians(p["attitude_deg"]), p["x"], p["y"]])
        col = (pose(1) - pose(-1)) / (2 * np.radians(h))
        np.testing.assert_allclose(col, e.jacobian[:, i], rtol=1e-7, atol=1e-8)
    # κ = |det J_g|, the determinant of the returned matrix.
    assert e.kappa == pytest.approx(abs(np.linalg.det(e.jacobian)), rel=1e-12)


def test_eval_many_equals_eval_row_by_row():
    r = ffsr.Robot.paper()
    rng = np.random.default_rng(1)
    q = rng.uniform(-180, 180, size=(257, 3))
    base = rng.uniform(-180, 180, size=257)
    b = r.eval_many(base, q)
    assert len(b) == 257
    assert b.jacobian.shape == (257, 3, 3) and b.jacobian.dtype == np.float64
    assert b.kappa.shape == (257,) and b.det.shape == (257,)
    assert b.momentum_row["joints"].shape == (257, 3) and b.momentum_row["base"].shape == (257,)
    for k in ("attitude_deg", "x", "y"):
        assert b.pose[k].shape == (257,) and b.pose[k].dtype == np.float64
    for i in (0, 100, 256):
        e = r.eval(base[i], q[i])
        np.testing.assert_array_equal(b.jacobian[i], e.jacobian)
        assert b.det[i] == e.det and b.kappa[i] == e.kappa
        assert b.pose["x"][i] == e.pose["x"] and b.pose["attitude_deg"][i] == e.pose["attitude_deg"]
        np.testing.assert_array_equal(b.momentum_row["joints"][i], e.momentum_row["joints"])
        np.testing.assert_array_equal(b.reduced_inertia[i], e.reduced_inertia)
    assert b.reduced_inertia.shape == (257, 3, 3) and b.reduced_inertia is b.reduced_inertia
    # A scalar base attitude broadcasts; lists and integer arrays are accepted.
    b2 = r.eval_many(18, [[-35, 27, -5], [0, 0, 0]])
    assert b2.kappa[0] == r.eval(18.0, [-35.0, 27.0, -5.0]).kappa
    # Empty input gives empty arrays of the right shape.
    assert r.eval_many(0.0, np.zeros((0, 3))).jacobian.shape == (0, 3, 3)


def test_shapes_and_dtypes_of_eval():
    e = ffsr.Robot.paper().eval(18.0, np.array([-35.0, 27.0, -5.0]))
    assert isinstance(e.jacobian, np.ndarray) and e.jacobian.dtype == np.float64
    assert e.jacobian.shape == (3, 3)
    assert e.virtual_lengths.shape == (4,)
    assert isinstance(e.det, float) and isinstance(e.kappa, float)
    assert isinstance(e.momentum_row["base"], float)
    assert e.momentum_row["joints"].shape == (3,)


PAPER_BASE = {"mass": 500.0, "inertia": 62.5, "joint_offset": 0.5}
PAPER_LINK = {"mass": 100.0, "inertia": 208.33333333333334, "length": 5.0, "com": 0.5}


@pytest.mark.parametrize(
    "base,links,message",
    [
        ({**PAPER_BASE, "mass": -1.0}, [PAPER_LINK], "base.mass must be in [1e-9, 1e9] kg, got -1"),
        (PAPER_BASE, [PAPER_LINK, {**PAPER_LINK, "com": 1.5}], "link[2].com must be in [0, 1], got 1.5"),
        (PAPER_BASE, [{**PAPER_LINK, "colour": 1}], "colour"),
        (PAPER_BASE, [{"mass": 1.0}], "missing field"),
        (PAPER_BASE, [], "link must list at least one link"),
        ({**PAPER_BASE, "inertia": float("nan")}, [PAPER_LINK], "base.inertia must be a finite number"),
    ],
)
def test_invalid_robot_raises_value_error(base, links, message):
    with pytest.raises(ValueError) as err:
        ffsr.Robot(base=base, links=links)
    assert message in str(err.value)


def test_robot_file_errors_match_the_cli(cli_bin, tmp_path):
    import subprocess

    bad = ROBOT_4.replace("mass = 60.0", "mass = -60.0")
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    out = subprocess.run([cli_bin, "eval", "--robot", str(path), "--joints", "1,2,3,4"],
                         capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as err:
        ffsr.Robot.from_toml(str(path))
    # The same message as the CLI's, after its "error: " prefix.
    assert out.stderr.strip() == "error: " + str(err.value)
    with pytest.raises(ValueError, match=r"link\[2\]\.mass must be in \[1e-9, 1e9\] kg, got -60"):
        ffsr.Robot.from_toml(bad)
    with pytest.raises(ValueError, match="does not exist"):
        ffsr.Robot.from_toml("no-such-robot.toml")


def test_eval_input_errors():
    r = ffsr.Robot.paper()
    with pytest.raises(ValueError, match="joint angles: expected 3 values, got 2"):
        r.eval(0.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="joint angles must be a finite number"):
        r.eval(0.0, [1.0, float("nan"), 2.0])
    with pytest.raises(ValueError, match="base attitude must be a finite number"):
        r.eval(float("inf"), [1.0, 2.0, 3.0])
    with pytest.raises(TypeError):
        r.eval(0.0, "1,2,3")
    with pytest.raises(ValueError, match="3 columns"):
        r.eval_many(0.0, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="row 2: joint angles must be a finite number"):
        r.eval_many(0.0, [[0, 0, 0], [1, 1, 1], [0, np.nan, 0]])
    with pytest.raises(ValueError, match="2 values for 3 joint rows"):
        r.eval_many([1.0, 2.0], np.zeros((3, 3)))


RANGED = ROBOT_4.replace("length = 4.0\ncom = 0.5", "length = 4.0\ncom = 0.5\nangle_range_deg = [-150.0, 150.0]")


def test_joint_ranges_from_every_constructor():
    assert RANGED != ROBOT_4
    r = ffsr.Robot.from_toml(RANGED)
    assert r.joint_ranges_deg == [None, [-150.0, 150.0], None, None]
    assert "angle_range_deg" not in r.links[0] and r.links[1]["angle_range_deg"] == [-150.0, 150.0]
    # The links' dicts are the robot file's fields: they rebuild the same robot.
    again = ffsr.Robot(base=r.base, links=r.links)
    assert again.joint_ranges_deg == r.joint_ranges_deg
    plain = ffsr.Robot.from_toml(ROBOT_4)
    assert plain.joint_ranges_deg == [None] * 4
    ranged = plain.with_joint_ranges([None, (-150, 150), None, None])
    assert ranged.joint_ranges_deg == r.joint_ranges_deg
    # with_joint_ranges replaces the ranges; the original robot is unchanged.
    assert r.with_joint_ranges([None] * 4).joint_ranges_deg == [None] * 4
    assert plain.joint_ranges_deg == [None] * 4
    # A range changes no kinematics.
    a, b = r.eval(10.0, [1, 2, 3, 4]), plain.eval(10.0, [1, 2, 3, 4])
    np.testing.assert_array_equal(a.jacobian, b.jacobian)


@pytest.mark.parametrize(
    "range_line,message",
    [
        ("[10.0, -10.0]", "link[2].angle_range_deg must have min < max, got [10, -10]"),
        ("[0.0, 400.0]", "link[2].angle_range_deg must lie within [-360, 360]°, got [0, 400]"),
        ("[0.0, nan]", "link[2].angle_range_deg must be two finite numbers [min, max] in °"),
    ],
)
def test_joint_range_errors_match_the_cli(cli_bin, tmp_path, range_line, message):
    import subprocess

    text = RANGED.replace("[-150.0, 150.0]", range_line)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = subprocess.run([cli_bin, "eval", "--robot", str(path), "--joints", "1,2,3,4"],
                         capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as err:
        ffsr.Robot.from_toml(path)
    assert out.stderr.strip() == "error: " + str(err.value)
    assert message in str(err.value)
    # The same check from a dict and from with_joint_ranges (the library's message).
    lo, hi = (float(v) for v in range_line.strip("[]").split(","))
    links = ffsr.Robot.from_toml(ROBOT_4).links
    links[1]["angle_range_deg"] = [lo, hi]
    with pytest.raises(ValueError) as err:
        ffsr.Robot(base=ffsr.Robot.from_toml(ROBOT_4).base, links=links)
    assert message in str(err.value)
    with pytest.raises(ValueError) as err:
        ffsr.Robot.from_toml(ROBOT_4).with_joint_ranges([None, [lo, hi], None, None])
    assert str(err.value).startswith(message)


def test_with_joint_ranges_input_errors():
    r = ffsr.Robot.paper()
    with pytest.raises(ValueError, match="joint ranges: expected 3 values, got 2"):
        r.with_joint_ranges([None, None])
    with pytest.raises(ValueError, match=r"ranges_deg\[2\] must be None or \[min, max\] in degrees, got 3 values"):
        r.with_joint_ranges([None, [1, 2, 3], None])
    with pytest.raises(TypeError, match=r"ranges_deg\[1\]\[2\] must be a number"):
        r.with_joint_ranges([[1, "x"], None, None])
    with pytest.raises(TypeError, match="not str"):
        r.with_joint_ranges("none")
    with pytest.raises(ValueError, match=r"invalid length 1, expected an array of length 2\nin `link.angle_range_deg`$"):
        ffsr.Robot(base=r.base, links=[{**r.links[0], "angle_range_deg": [1.0]}])
