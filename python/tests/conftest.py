"""Shared fixtures: the `ffsr` CLI (the reference the package is checked against) and plans."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

import ffsr

REPO = Path(__file__).resolve().parents[2]


def _find_cli() -> str:
    """The ffsr binary: $FFSR_BIN, else the workspace's target/{debug,release}, else PATH."""
    env = os.environ.get("FFSR_BIN")
    if env:
        return env
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "ffsr"
        if p.exists():
            return str(p)
    found = shutil.which("ffsr")
    if found:
        return found
    raise RuntimeError("ffsr CLI not found: build it (cargo build --bin ffsr) or set FFSR_BIN")


@pytest.fixture(scope="session")
def cli_bin() -> str:
    return _find_cli()


@pytest.fixture(scope="session")
def cli(cli_bin):
    """Runs `ffsr ARGS --format json` and returns the parsed output."""

    def run(*args: str):
        out = subprocess.run(
            [cli_bin, *args, "--format", "json"], capture_output=True, text=True, check=False
        )
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    return run


def c1_text() -> str:
    """examples/paper.toml with an acceleration limit, `[limits] joint_rate_deg_s = 50,
    joint_accel_deg_s2 = 100`: a C¹ plan (docs/src/limits.md, "C¹ motion")."""
    text = (REPO / "examples" / "paper.toml").read_text()
    line = next(l for l in text.splitlines() if l.startswith("max_joint_rate_deg_s"))
    return text.replace(line, "[limits]\njoint_rate_deg_s = 50\njoint_accel_deg_s2 = 100\n")


@pytest.fixture(scope="session")
def c1_plan():
    return ffsr.plan(c1_text())


@pytest.fixture(scope="session")
def paper_plan():
    return ffsr.plan("paper")


@pytest.fixture(scope="session")
def paper_cli_dir(cli_bin, tmp_path_factory):
    """`ffsr plan --scenario paper --out DIR`: the CLI's trajectory.csv and summary.json."""
    d = tmp_path_factory.mktemp("cli_plan")
    subprocess.run(
        [cli_bin, "plan", "--scenario", "paper", "--out", str(d), "--format", "json"],
        check=True,
        capture_output=True,
    )
    return d
