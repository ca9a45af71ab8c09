"""Sweep scaling on dask.distributed: the same sweep on a LocalCluster of 1 worker and of 2
workers, measured side by side in one run (goal: 2 workers >= 1.7 x faster), the cost per run,
and what a 10 000-run sweep would take on 64 cores at that cost.

The sweep: fl1_shaped (De Luca arm, ZVD-shaped rigid command, joint PD, 4 s at 1 ms) with the
flexible frequencies scaled over 40 stiffness values. The time is the runs' phase only (the
cluster and its workers are up and have imported the package); the start-up is printed apart.
On a shared machine the ratio reads low when other processes take the second core: the load
average is printed next to it.

Run: .venv/bin/python bench/sweep_scaling.py
"""

import logging
import os
import time

from cosim.sweep import run_sweep
from cosim.sweep.spec import Axis, Method, SweepSpec

__all__ = ["main"]

RUNS = 40


def _spec():
    axis = Axis("stiffness", True, {"plant.omega": 0.5}, tuple(0.8 + 0.4 * k / (RUNS - 1) for k in range(RUNS)))
    return SweepSpec("bench", [axis], [Method("zvd", "fl1_shaped", None, {"planner.shaper": "zvd"})])


def _timed_sweep(workers):
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("cosim.runner"))  # the imports are start-up, not runs
        up = time.perf_counter() - start
        result = run_sweep(_spec(), client=client)
    assert all(r["complete"] for r in result.rows), [r["error"] for r in result.rows]
    busy = sum(r["task_wall_s"] for r in result.rows) / result.wall_time_s
    cpu = sum(r["task_cpu_s"] for r in result.rows) / len(result.rows)
    return up, result.wall_time_s, busy, cpu


def main():
    print(f"sweep scaling: {RUNS} runs of fl1_shaped (ZVD), LocalCluster, one thread per worker")
    print(f"  load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    up1, t1, busy1, cpu1 = _timed_sweep(1)
    up2, t2, busy2, cpu2 = _timed_sweep(2)
    for n, t, up, busy in ((1, t1, up1, busy1), (2, t2, up2, busy2)):
        print(f"  {n} worker{'s' if n > 1 else ' '}: {t:7.2f} s for the runs (start-up {up:.1f} s), "
              f"tasks in flight on average {busy:.2f}")
    print(f"  ratio 1 worker / 2 workers: {t1 / t2:.2f} (goal >= 1.7)")
    print(f"  load average after: {os.getloadavg()[0]:.2f}")
    per_run = t1 / RUNS
    cpu = min(cpu1, cpu2)
    print(f"  cost per run: {per_run:.3f} s wall on 1 worker, {cpu:.3f} s CPU (the CPU time does not grow "
          f"with the load of other processes)")
    for label, cost in (("wall", per_run), ("CPU", cpu)):
        print(f"  10 000 runs on 64 cores at the {label} cost: {10_000 * cost / 64:.0f} s = "
              f"{10_000 * cost / 64 / 60:.1f} min (perfect scaling, no start-up)")


if __name__ == "__main__":
    main()
