"""Speed of the Python interface (not a test: prints numbers; CPU time, best of several).

    python python/examples/bench.py

Goals (issue 12): robot.eval ≤ 2 µs per call; eval_many ≥ 1e6 states/s; ffsr.plan returns
numpy columns (no per-row Python objects), so a plan costs little beyond the Rust planner.
"""

import os
import time
import timeit

import numpy as np

import ffsr


# CPU time of this process (all its threads), so other work on a shared machine does not count;
# the machine's other load still slows caches and memory a little.
TIMER = time.process_time


def best_of(stmt, number, repeat=7):
    return min(timeit.repeat(stmt, number=number, repeat=repeat, timer=TIMER)) / number


robot = ffsr.Robot.paper()
q = [-35.0, 27.0, -5.0]
t_eval = best_of(lambda: robot.eval(18.0, q), 20000)
t_eval_kappa = best_of(lambda: robot.eval(18.0, q).kappa, 20000)
t_eval_jac = best_of(lambda: robot.eval(18.0, q).jacobian, 20000)
print(f"robot.eval(18, [..]):            {t_eval * 1e6:.2f} µs per call")
print(f"robot.eval(...).kappa:           {t_eval_kappa * 1e6:.2f} µs per call")
print(f"robot.eval(...).jacobian:        {t_eval_jac * 1e6:.2f} µs per call (numpy array)")
t_eval_h = best_of(lambda: robot.eval(18.0, q).reduced_inertia, 20000)
print(f"robot.eval(...).reduced_inertia: {t_eval_h * 1e6:.2f} µs per call (numpy array)")

rng = np.random.default_rng(0)
m = 1_000_000
Q = rng.uniform(-180, 180, size=(m, 3))
base = rng.uniform(-180, 180, size=m)
t_many = best_of(lambda: robot.eval_many(base, Q), 1, repeat=3)
wall = min(timeit.repeat(lambda: robot.eval_many(base, Q), number=1, repeat=3))
threads = os.environ.get("RAYON_NUM_THREADS", "all cores")
print(f"robot.eval_many, {m} states:    {t_many * 1e3:.1f} ms CPU = {m / t_many:.3g} states "
      f"per CPU-second; {wall * 1e3:.1f} ms wall = {m / wall:.3g} states/s "
      f"(threads: {threads}, {os.cpu_count()} cores)")
t_h = best_of(lambda: robot.eval_many(base, Q).reduced_inertia, 1, repeat=3) - t_many
print(f"  + reduced_inertia (m, 3, 3):    {t_h * 1e3:.1f} ms CPU more = {m / t_h:.3g} states "
      f"per CPU-second")

t_plan = best_of(lambda: ffsr.plan("paper"), 1, repeat=3)
p = ffsr.plan("paper")
print(f"ffsr.plan('paper') (qsm, {p.summary['records']} records, columns + summary): "
      f"{t_plan * 1e3:.1f} ms")
