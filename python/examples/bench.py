"""Speed of the Python interface (not a test: prints numbers; CPU time, best of several).

    python python/examples/bench.py

Goals: robot.eval ≤ 2 µs per call; eval_many ≥ 1e6 states/s; ffsr.plan returns numpy
columns (no per-row Python objects), so a plan costs little beyond the Rust planner;
SpatialRobot.eval ≤ 3 µs per call for a 6-joint arm (the UR5 example).
"""

import os
from pathlib import Path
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

# The spatial API: a UR5 on a satellite (6 joints).
urdf = Path(__file__).resolve().parents[2] / "tests" / "data" / "ur5_on_satellite.urdf"
arm = ffsr.SpatialRobot.from_urdf(urdf, ee_frame="tool0")
qs = [10.0, -70.0, 90.0, -110.0, 30.0, 0.0]
w = (0.5, 0.5, -0.5, 0.5)
t_s = best_of(lambda: arm.eval(qs), 20000)
t_sw = best_of(lambda: arm.eval(qs, w), 20000)
t_sj = best_of(lambda: arm.eval(qs).jacobian, 20000)
print(f"SpatialRobot.eval(6 joints):     {t_s * 1e6:.2f} µs per call")
print(f"  with base_orientation_wxyz:    {t_sw * 1e6:.2f} µs per call")
print(f"  .jacobian (6, 6):              {t_sj * 1e6:.2f} µs per call (numpy array)")
ms = 100_000
Qs = rng.uniform(-170, 170, size=(ms, 6))
t_sm = best_of(lambda: arm.eval_many(Qs), 1, repeat=3)
print(f"SpatialRobot.eval_many, {ms} states: {t_sm * 1e3:.1f} ms CPU = {ms / t_sm:.3g} "
      f"states per CPU-second")
