"""Compiler scaling on the synthetic arm (``bench/synthetic_arm.py``): build time and step cost.

For each n: the whole build (front end, causalization, CasADi code generation, gcc, zip) of the
n-link model, in wall time and in CPU time (this process and its gcc children: what the build
costs whatever else runs on the machine), the size of its binary and generated sources, and the
CPU time of a Co-Simulation run of 1 s at 1 ms through fmpy (1000 communication steps, best of 5).
The growth exponent of the build time from n = 8 (or the smallest n) to the largest n is
log(t2 / t1) / log(n2 / n1). Goals (issue 19): n = 16 under 5 s, n = 24 under 10 s, growth from
8 to 24 no steeper than n^2.5.

Run alone: ``.venv/bin/python bench/scaling.py [n ...]`` (default 4 8 16 24).
"""

import math
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from fmpy import simulate_fmu

from cosim.compiler import NUMERIC_MIN, build
from synthetic_arm import class_name, write_synthetic_arm

__all__ = ["measure", "main", "SIZES"]

SIZES = (4, 8, 16, 24)


def _sizes(fmu):
    with zipfile.ZipFile(fmu) as zf:
        so = sum(i.file_size for i in zf.infolist() if i.filename.endswith(".so"))
        src = sum(i.file_size for i in zf.infolist() if i.filename.startswith("sources/"))
    return so, src


def _step_cost(fmu, repeat=5):
    """CPU time of this process (fmpy runs the FMU in-process) for 1000 CS steps, best of
    ``repeat``: CPU rather than wall time, so that other jobs on the machine count less."""
    best = math.inf
    for _ in range(repeat):
        start = time.process_time()
        simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, step_size=1e-3,
                     output_interval=1e-3, output=["q[1]"])
        best = min(best, time.process_time() - start)
    return best


def _cpu():
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def measure(sizes, out_dir, numeric_min=NUMERIC_MIN):
    """Rows (n, build wall s, build CPU s, .so bytes, sources bytes, CS 1000 steps CPU s)."""
    rows = []
    for n in sizes:
        root = write_synthetic_arm(Path(out_dir) / "src", n)
        start, cpu = time.perf_counter(), _cpu()
        (fmu,) = build([class_name(n)], out_dir=Path(out_dir) / "fmus", roots=[root],
                       numeric_min=numeric_min)
        t_build, c_build = time.perf_counter() - start, _cpu() - cpu
        rows.append((n, t_build, c_build, *_sizes(fmu), _step_cost(fmu)))
    return rows


def growth_exponent(rows, column, n_from=8):
    """log(t_last / t_first) / log(n_last / n_first) of a time column, from n = n_from if measured."""
    first = next((r for r in rows if r[0] == n_from), rows[0])
    (n1, t1), (n2, t2) = (first[0], first[column]), (rows[-1][0], rows[-1][column])
    return math.log(t2 / t1) / math.log(n2 / n1)


def main(sizes=SIZES):
    print(f"\ncompiler scaling, synthetic arm (dense n x n mass matrix, n elastic joints; "
          f"linear blocks of >= {NUMERIC_MIN} unknowns solved numerically):")
    print(f"{'n':>4s} {'build s':>9s} {'build CPU s':>12s} {'.so kB':>8s} {'sources kB':>11s} "
          f"{'CS 1000 steps CPU s':>20s}")
    with tempfile.TemporaryDirectory() as out:
        rows = measure(sizes, out)
    for n, t_build, c_build, so, src, t_cs in rows:
        print(f"{n:4d} {t_build:9.2f} {c_build:12.2f} {so / 1e3:8.0f} {src / 1e3:11.0f} {t_cs:20.4f}")
    if len(rows) > 1:
        first = 8 if 8 in sizes else rows[0][0]
        print(f"build-time growth n = {first} -> {rows[-1][0]}: wall n^{growth_exponent(rows, 1):.2f}, "
              f"CPU n^{growth_exponent(rows, 2):.2f} (goal <= n^2.5)")
    return rows


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or SIZES)
