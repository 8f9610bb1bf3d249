"""Hostile input to the package: raised as Python exceptions (never a crash), the CLI's
output-folder rules for `Plan.write` and `Study.write`, the CLI's angle bound in `eval`, and
Ctrl-C during a long call."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import ffsr


def test_a_dict_that_contains_itself_raises():
    d = {"robot": "paper"}
    d["path"] = d
    with pytest.raises(ValueError, match="nested more than"):
        ffsr.plan(d)
    base = {"mass": 1.0}
    base["inertia"] = base
    with pytest.raises(ValueError, match="nested more than"):
        ffsr.Robot(base=base, links=[])
    links = []
    links.append(links)
    with pytest.raises(ValueError, match="nested more than"):
        ffsr.Robot(base={"mass": 1.0}, links=links)


@pytest.mark.parametrize("kind", ["dict", "list"])
def test_values_nested_20000_deep_raise(kind):
    deep = {} if kind == "dict" else []
    for _ in range(20_000):
        deep = {"a": deep} if kind == "dict" else [deep]
    with pytest.raises(ValueError, match="nested more than"):
        ffsr.plan({"path": deep})
    with pytest.raises(ValueError, match="nested more than"):
        ffsr.Robot(base={"mass": 1.0}, links=[deep])


def test_eval_refuses_angles_the_cli_refuses(cli_bin):
    r = ffsr.Robot.paper()
    with pytest.raises(ValueError, match="base_attitude_deg"):
        r.eval(1e300, [-35.0, 27.0, -5.0])
    with pytest.raises(ValueError, match=r"joints_deg\[2\]"):
        r.eval(18.0, [-35.0, 1e300, -5.0])
    with pytest.raises(ValueError, match="joints_deg"):
        r.eval_many(18.0, [[-35.0, 27.0, 1e300]])
    # The CLI refuses the same value, and both accept the bound itself.
    out = subprocess.run(
        [cli_bin, "eval", "--base-attitude", "1e300"], capture_output=True, text=True
    )
    assert out.returncode == 2 and "error:" in out.stderr
    assert r.eval(1e6, [-35.0, 27.0, -5.0]).kappa > 0


@pytest.fixture(scope="module")
def quick_plan():
    return ffsr.plan("paper", method="none", step=0.05)


def test_plan_write_refuses_a_foreign_folder_and_keeps_it(quick_plan, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "summary.json").write_text("my notes")
    with pytest.raises(ValueError, match="not written by ffsr"):
        quick_plan.write(mine)
    assert (mine / "summary.json").read_text() == "my notes"
    assert sorted(os.listdir(mine)) == ["summary.json"]


def test_plan_write_refuses_a_symlink_and_replaces_its_own_output_whole(quick_plan, tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    with pytest.raises(ValueError, match="symbolic link"):
        quick_plan.write(link)
    assert os.listdir(target) == []
    out = tmp_path / "out"
    quick_plan.write(out)
    assert (out / ".ffsr-output").is_file()
    (out / "stale.png").write_bytes(b"old")
    # Its own output is replaced whole: nothing of the earlier run stays.
    quick_plan.write(out)
    assert not (out / "stale.png").exists()
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".ffsr-")]


def test_study_write_follows_the_folder_rules(tmp_path):
    s = ffsr.study(cases=1, seed=3, methods="none", threads=1)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with pytest.raises(ValueError, match="not written by ffsr"):
        s.write(mine)
    assert sorted(os.listdir(mine)) == ["notes.txt"]
    out = tmp_path / "study"
    s.write(out)
    assert (out / ".ffsr-output").is_file() and (out / "summary.json").is_file()


def test_ctrl_c_interrupts_a_long_call():
    # A child interpreter starts one long call (a study of many cases: minutes of work);
    # SIGINT must raise KeyboardInterrupt promptly (the GIL is released while the library
    # works; signals are checked every 50 ms). numpy is imported and the package warmed up
    # first, so the signal lands inside the long call.
    code = textwrap.dedent(
        """
        import sys, time, numpy, ffsr
        ffsr.plan("paper", method="none", step=0.05)
        print("start", flush=True)
        t = time.monotonic()
        try:
            ffsr.study(cases=5000, seed=1, methods="none,dls,qsm", threads=1)
        except KeyboardInterrupt:
            print("interrupted %.3f" % (time.monotonic() - t), flush=True)
            sys.exit(0)
        print("finished", flush=True)
        sys.exit(1)
        """
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert child.stdout.readline().strip() == "start"
    time.sleep(1.0)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    try:
        out, err = child.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        child.kill()
        raise AssertionError("Ctrl-C was ignored for 30 s")
    assert child.returncode == 0, err
    assert out.startswith("interrupted"), out
    assert time.monotonic() - sent < 5.0
