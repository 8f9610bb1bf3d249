"""``ffsr.study``: the random-case study, on a local thread pool or through any
``concurrent.futures.Executor`` (a process pool, Dask's ``Client.get_executor()``, ...).

With an executor, each task is :func:`_run_cases` on a few case indices: plain, picklable
arguments (seed, indices, method names, the family as text), and it returns each case's result as a text record
made by the extension's ``study_case`` -- the same per-case function as the ``ffsr study``
CLI's -- so the results equal the CLI's for the same seed whatever runs them. The tasks are
scheduled by the executor alone; this module only submits them and joins the records.
"""

import os
from concurrent.futures import Executor, as_completed
from typing import Callable, List, Optional, Sequence, Union

from . import _ffsr


def _run_cases(
    seed: int, indices: Sequence[int], methods: Sequence[str], family: Optional[str] = None
) -> List[str]:
    """The records of the cases ``indices`` of study ``seed`` of the family ``family`` (the text
    of ``_ffsr.study_family``; one executor task)."""
    return [_ffsr.study_case(seed, i, list(methods), family) for i in indices]


def study(
    cases: int = 100,
    seed: int = 1,
    methods: Union[None, str, Sequence[str]] = None,
    threads: Optional[int] = None,
    executor: Optional[Executor] = None,
    chunksize: int = 1,
    progress: Optional[Callable[[int, int], None]] = None,
    family: Union[None, dict, str, "os.PathLike[str]"] = None,
) -> "_ffsr.Study":
    """Runs the planners on ``cases`` random three-link cases of seed ``seed``, like
    ``ffsr study`` (the same cases and numbers, however they are run).

    ``methods``: a comma-separated string or a sequence of names (default: the CLI's).
    ``family``: the robot and the path ranges of the cases, as ``ffsr study --family FILE``:
    a dict of the family file's fields (``robot``: a robot file, a built-in name or a robot
    table; ``joint_motion_deg``; ``duration_s = [lo, hi]``), a family file's path or its TOML
    text (default: a random robot per case); ``Study.family`` and each case's scenario record
    the robot.
    Without ``executor`` the cases run on a local thread pool of ``threads`` workers (default:
    all cores). With ``executor`` (any ``concurrent.futures.Executor``: a
    ``ProcessPoolExecutor``, ``distributed.Client(...).get_executor()``, ...) each task runs
    ``chunksize`` consecutive cases; ``progress(done, total)`` is called with the number of
    cases finished as tasks complete. Raises ``ValueError`` for bad arguments; an exception of
    a task is raised here.
    """
    if executor is None:
        if progress is not None or chunksize != 1:
            raise ValueError("chunksize and progress apply to an executor run (executor=...)")
        return _ffsr.study(cases, seed, methods, threads, family)
    if threads is not None:
        raise ValueError("threads applies to the local pool; with an executor, size the executor")
    if not isinstance(chunksize, int) or chunksize < 1:
        raise ValueError(f"chunksize must be a whole number ≥ 1, got {chunksize!r}")
    names = _ffsr.study_methods(cases, methods)
    fam = _ffsr.study_family(family)
    chunks = [range(s, min(s + chunksize, cases)) for s in range(0, cases, chunksize)]
    futures = [executor.submit(_run_cases, seed, list(c), names, fam) for c in chunks]
    records: List[str] = []
    done = 0
    try:
        for f in as_completed(futures):
            part = f.result()
            records.extend(part)
            done += len(part)
            if progress is not None:
                progress(done, cases)
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return _ffsr.Study.from_records(seed, names, records, fam)
