"""ffsr.study against `ffsr study`: the same cases, summary and files."""

import csv
import io
import json
import re
import subprocess

import pytest

import ffsr


@pytest.fixture(scope="module")
def small_study():
    return ffsr.study(cases=3, seed=5, methods=["none", "qsm"], threads=1)


def test_study_equals_the_cli(small_study, cli_bin, tmp_path):
    out = tmp_path / "study"
    subprocess.run([cli_bin, "study", "--cases", "3", "--seed", "5", "--methods", "none,qsm",
                    "--out", str(out), "--format", "json"], check=True, capture_output=True)
    assert small_study.summary == json.loads((out / "summary.json").read_text())
    assert small_study.cases_csv == (out / "cases.csv").read_text()
    for i in range(3):
        assert small_study.case_scenario(i) == (out / "cases" / f"{i:04}.toml").read_text()
    assert len(small_study) == 3 and small_study.methods == ["none", "qsm"]
    assert small_study.seed == 5
    # The folder written from Python is the CLI's, byte for byte (figures aside).
    mine = tmp_path / "mine"
    assert small_study.write(mine) == small_study.summary
    for name in ("summary.json", "cases.csv", "index.html", "cases/0002.toml"):
        assert (mine / name).read_bytes() == (out / name).read_bytes(), name


def test_case_scenario_replays_the_case(small_study):
    """A case file planned with ffsr.plan reproduces its row of cases.csv."""
    rows = list(csv.DictReader(io.StringIO(small_study.cases_csv)))
    row = next(r for r in rows if r["case"] == "1" and r["method"] == "qsm")
    p = ffsr.plan(small_study.case_scenario(1))
    assert str(p.completed).lower() == row["completed"]
    assert p.summary["total_time"] == float(row["total_time"])
    assert (p.stop_class or "") == row["stop_class"]
    assert len(p.reconfigurations) == int(row["reconfigurations"])


def test_the_same_cases_for_any_thread_count(small_study):
    other = ffsr.study(cases=3, seed=5, methods="none,qsm", threads=2)
    assert other.cases_csv == small_study.cases_csv


@pytest.mark.parametrize(
    "kwargs,error,message",
    [
        ({"cases": 0}, ValueError, "cases must be in [1, 10000], got 0"),
        ({"cases": 10001}, ValueError, "cases must be in [1, 10000], got 10001"),
        ({"threads": 0}, ValueError, "threads must be at least 1, got 0"),
        ({"methods": "qsm,magic"}, ValueError, "unknown method 'magic'"),
        ({"methods": ["qsm", "qsm"]}, ValueError, "listed twice"),
        ({"methods": 3}, TypeError, "methods must be a str"),
    ],
)
def test_bad_arguments(kwargs, error, message):
    with pytest.raises(error, match=re.escape(message)):
        ffsr.study(**kwargs)


def test_case_index_out_of_range(small_study):
    with pytest.raises(IndexError, match="case 3 out of range"):
        small_study.case_scenario(3)
