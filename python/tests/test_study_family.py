"""ffsr.study(family=...) against `ffsr study --family FILE`: the same study of the user's
robot, its cases recording the robot, and the family checked with field-named errors."""

import json
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

import ffsr

from conftest import REPO

FAMILY = {"robot": "arm.toml", "joint_motion_deg": 50.0, "duration_s": [2.0, 20.0]}


@pytest.fixture(scope="module")
def family_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("family")
    shutil.copy(REPO / "examples" / "smallsat.toml", d / "arm.toml")
    (d / "family.toml").write_text(
        'robot = "arm.toml"\njoint_motion_deg = 50.0\nduration_s = [2.0, 20.0]\n')
    return d


@pytest.fixture(scope="module")
def cli_family_study(cli_bin, family_dir):
    out = family_dir / "cli"
    subprocess.run([cli_bin, "study", "--cases", "2", "--methods", "dls", "--family",
                    str(family_dir / "family.toml"), "--out", str(out)],
                   check=True, capture_output=True)
    return out


def assert_same_study(s, out):
    assert s.summary == json.loads((out / "summary.json").read_text())
    assert s.cases_csv == (out / "cases.csv").read_text()
    for i in range(2):
        case = s.case_scenario(i)
        assert case == (out / "cases" / f"{i:04}.toml").read_text()
        # The case records the user's robot: its name, base mass and inertia.
        assert 'name = "smallsat-150"' in case and "mass = 150.0" in case and "inertia = 25.0" in case


def test_a_family_file_equals_the_clis(family_dir, cli_family_study):
    s = ffsr.study(cases=2, methods="dls", threads=1, family=family_dir / "family.toml")
    assert_same_study(s, cli_family_study)
    assert s.family["robot"]["name"] == "smallsat-150"
    assert s.family["joint_motion_deg"] == 50.0 and s.family["duration_s"] == [2.0, 20.0]
    assert s.family == s.summary["family"]


def test_a_family_dict_and_text_equal_the_file(family_dir, cli_family_study, monkeypatch):
    # A dict's or a text's robot file is relative to the working directory.
    monkeypatch.chdir(family_dir)
    assert_same_study(ffsr.study(cases=2, methods="dls", family=FAMILY), cli_family_study)
    text = (family_dir / "family.toml").read_text()
    assert_same_study(ffsr.study(cases=2, methods="dls", family=text), cli_family_study)


def test_a_family_through_an_executor_equals_the_local_study(family_dir, cli_family_study):
    with ThreadPoolExecutor(max_workers=2) as pool:
        s = ffsr.study(cases=2, methods="dls", executor=pool, family=family_dir / "family.toml")
    assert_same_study(s, cli_family_study)
    assert s.family["robot"]["name"] == "smallsat-150"


def test_the_default_family_is_random_robots():
    s = ffsr.study(cases=1, methods="none", threads=1)
    assert s.family["robot"] is None and s.family["duration_s"] == [2.0, 15.0]


@pytest.mark.parametrize("family, message", [
    ({"joint_motion_deg": 5.0}, "joint_motion_deg must be in (10, 180]°, got 5"),
    ({"duration_s": [1.0, 15.0]}, "duration_s must be [LO, HI] s with 2 ≤ LO < HI ≤ 60, got [1, 15]"),
    ({"joint_motion": 50.0}, "unknown field `joint_motion`"),
    ({"robot": "arm.urdf"}, "robot: arm.urdf is a URDF robot"),
    ({"robot": "nonexistent.toml"}, "robot: a robot file (relative to the family file)"),
])
def test_a_bad_family_names_its_field(family, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ffsr.study(cases=1, family=family)


def test_a_bad_family_file_has_the_clis_message(cli_bin, tmp_path):
    f = tmp_path / "f.toml"
    f.write_text("joint_motion_deg = 200.0\n")
    out = subprocess.run([cli_bin, "study", "--family", str(f), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, check=False)
    assert out.returncode == 2
    with pytest.raises(ValueError) as e:
        ffsr.study(cases=1, family=f)
    assert str(e.value) == out.stderr.strip()[len("error: "):]
    with pytest.raises(TypeError, match="family must be a dict"):
        ffsr.study(cases=1, family=3)
