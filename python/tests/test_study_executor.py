"""ffsr.study through a concurrent.futures.Executor: the same study as the CLI's."""

import json
import os
import re
import subprocess
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

import ffsr


def cli_study(cli_bin, out, cases, seed, methods):
    subprocess.run(
        [cli_bin, "study", "--cases", str(cases), "--seed", str(seed), "--methods", methods,
         "--out", str(out), "--format", "json"],
        check=True, capture_output=True,
    )
    return json.loads((out / "summary.json").read_text()), (out / "cases.csv").read_text()


def test_process_pool_equals_the_cli(cli_bin, tmp_path):
    summary, csv = cli_study(cli_bin, tmp_path / "cli", 5, 5, "none,qsm")
    seen = []
    with ProcessPoolExecutor(max_workers=2) as pool:
        s = ffsr.study(5, 5, ["none", "qsm"], executor=pool, chunksize=3,
                       progress=lambda done, total: seen.append((done, total)))
    assert s.summary == summary
    assert s.cases_csv == csv
    # Two tasks (cases 0-2 and 3-4), counted as they finish, in either order.
    assert [d for d, _ in seen] in ([3, 5], [2, 5])
    assert all(t == 5 for _, t in seen)
    # The folder written from the records is the CLI's (the report and case files too).
    mine = tmp_path / "mine"
    s.write(mine)
    for name in ("summary.json", "cases.csv", "index.html", "cases/0004.toml"):
        assert (mine / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_records_are_the_thread_pool_results():
    local = ffsr.study(4, 9, "none,dls", threads=1)
    with ThreadPoolExecutor(max_workers=2) as pool:
        remote = ffsr.study(4, 9, "none,dls", executor=pool)
    assert remote.summary == local.summary
    assert remote.cases_csv == local.cases_csv
    assert remote.case_scenario(3) == local.case_scenario(3)


def test_a_case_is_its_own_task():
    """One task: plain arguments in, a text record out (what crosses to a worker and back)."""
    record = ffsr._ffsr.study_case(9, 2, ["none"])
    assert isinstance(record, str)
    v = json.loads(record)
    assert v["case"] == 2 and [o["method"] for o in v["outcomes"]] == ["none"]
    one = ffsr._ffsr.Study.from_records(9, "none", [ffsr._ffsr.study_case(9, 0, "none")])
    assert one.summary["cases"] == 1


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"cases": 0}, "cases must be in [1, 10000], got 0"),
        ({"cases": 10001}, "cases must be in [1, 10000], got 10001"),
        ({"methods": "magic"}, "unknown method 'magic'"),
        ({"threads": 2}, "threads applies to the local pool"),
        ({"chunksize": 0}, "chunksize must be a whole number"),
    ],
)
def test_bad_executor_arguments(kwargs, message):
    with ThreadPoolExecutor(max_workers=1) as pool:
        with pytest.raises(ValueError, match=re.escape(message)):
            ffsr.study(**{"cases": 2, **kwargs}, executor=pool)


def test_records_must_be_every_case_once():
    r0 = ffsr._ffsr.study_case(9, 0, "none")
    r2 = ffsr._ffsr.study_case(9, 2, "none")
    with pytest.raises(ValueError, match="case 1 is missing"):
        ffsr._ffsr.Study.from_records(9, "none", [r0, r2])
    with pytest.raises(ValueError, match="given twice"):
        ffsr._ffsr.Study.from_records(9, "none", [r0, r0])
    with pytest.raises(ValueError, match="methods"):
        ffsr._ffsr.Study.from_records(9, "none,dls", [r0])


def test_dask_cluster_equals_the_cli(cli_bin, tmp_path):
    """50 cases on a local Dask cluster of 2 worker processes == `ffsr study`, with qsm."""
    try:
        import distributed
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("dask.distributed is required in CI (python/ci.sh installs it)")
        pytest.skip("SKIPPED: dask.distributed is not installed (pip install dask distributed)")
    cases, seed, methods = 50, 7, "none,dls,qsm"
    started = time.perf_counter()
    summary, csv = cli_study(cli_bin, tmp_path / "cli", cases, seed, methods)
    cli_seconds = time.perf_counter() - started
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        started = time.perf_counter()
        s = ffsr.study(cases, seed, methods, executor=client.get_executor())
        dask_seconds = time.perf_counter() - started
        # Two worker processes, each with its own pid, none of them this one.
        pids = client.run(os.getpid)
        assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    print(f"\n50 cases: CLI {cli_seconds:.1f} s, Dask (2 workers) {dask_seconds:.1f} s")
    assert s.summary == summary
    assert s.cases_csv == csv
