"""A study on a Dask cluster, with a progress counter, written like `ffsr study --out`.

    # a local cluster of 2 worker processes (no setup):
    python study_dask.py --cases 200 --seed 1 --out study-200
    # a real cluster: start `dask scheduler` on one machine and `dask worker tcp://HOST:8786`
    # on each worker machine (every one with ffsr installed), then
    python study_dask.py --scheduler tcp://HOST:8786 --cases 100000 --chunksize 20 --out big

The cases are the CLI's (`ffsr study --cases N --seed S`): the same files come out, whoever
runs them. Dask schedules the tasks; ffsr only submits them (ffsr.study(..., executor=...)).
"""

import argparse
import contextlib
import sys
import time

import ffsr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786); "
                    "default: start a local cluster")
    ap.add_argument("--workers", type=int, default=2, help="workers of the local cluster")
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--methods", default="none,dls,qsm")
    ap.add_argument("--chunksize", type=int, default=1, help="cases per task")
    ap.add_argument("--out", required=True, help="output folder (like ffsr study --out)")
    args = ap.parse_args()

    from distributed import Client, LocalCluster  # pip install dask distributed

    if args.scheduler:
        cluster = contextlib.nullcontext(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    started = time.perf_counter()

    def progress(done: int, total: int) -> None:
        width = 30
        filled = width * done // total
        elapsed = time.perf_counter() - started
        bar = "=" * filled + " " * (width - filled)
        print(f"\rstudy [{bar}] {done}/{total} cases, {elapsed:.0f} s", end="", file=sys.stderr)

    with cluster as c, Client(c) as client:
        print(f"dask: {len(client.scheduler_info()['workers'])} workers", file=sys.stderr)
        try:
            study = ffsr.study(args.cases, args.seed, args.methods,
                               executor=client.get_executor(), chunksize=args.chunksize,
                               progress=progress)
        finally:
            print(file=sys.stderr)
    summary = study.write(args.out)
    for method, r in summary["results"].items():
        print(f"{method:<10} completed {r['completed']}/{r['cases']} "
              f"({100 * r['completion_rate']:.1f} %)")
    print(f"wrote {args.out}/ (index.html, cases.csv, summary.json, cases/) in "
          f"{time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
