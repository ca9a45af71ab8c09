"""Compiler scaling on the synthetic arm (``bench/synthetic_arm.py``): build time and step cost.

For each n: the whole build (front end, causalization, CasADi code generation, gcc, zip) of the
n-link model, the size of its binary and generated sources, and the wall time of a Co-Simulation
run of 1 s at 1 ms through fmpy (1000 communication steps, best of 3). The growth exponent of
the build time between the smallest and the largest n of the run is log(t2 / t1) / log(n2 / n1).

Run alone: ``.venv/bin/python bench/scaling.py [n ...]`` (default 4 8 16 24).
"""

import math
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from fmpy import simulate_fmu

from cosim.compiler import build
from synthetic_arm import class_name, write_synthetic_arm

__all__ = ["measure", "main", "SIZES"]

SIZES = (4, 8, 16, 24)


def _sizes(fmu):
    with zipfile.ZipFile(fmu) as zf:
        so = sum(i.file_size for i in zf.infolist() if i.filename.endswith(".so"))
        src = sum(i.file_size for i in zf.infolist() if i.filename.startswith("sources/"))
    return so, src


def _step_cost(fmu, repeat=3):
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, step_size=1e-3,
                     output_interval=1e-3, output=["q[1]"])
        best = min(best, time.perf_counter() - start)
    return best


def measure(sizes, out_dir):
    """Rows (n, build s, .so bytes, sources bytes, CS 1000 steps s) for each n."""
    rows = []
    for n in sizes:
        root = write_synthetic_arm(Path(out_dir) / "src", n)
        start = time.perf_counter()
        (fmu,) = build([class_name(n)], out_dir=Path(out_dir) / "fmus", roots=[root])
        t_build = time.perf_counter() - start
        rows.append((n, t_build, *_sizes(fmu), _step_cost(fmu)))
    return rows


def growth_exponent(rows):
    """log(t_last / t_first) / log(n_last / n_first) of the build times."""
    (n1, t1, *_), (n2, t2, *_) = rows[0], rows[-1]
    return math.log(t2 / t1) / math.log(n2 / n1)


def main(sizes=SIZES):
    print("compiler scaling, synthetic arm (dense n x n mass matrix, n elastic joints):")
    print(f"{'n':>4s} {'build s':>9s} {'.so kB':>8s} {'sources kB':>11s} {'CS 1000 steps s':>16s}")
    with tempfile.TemporaryDirectory() as out:
        rows = measure(sizes, out)
    for n, t_build, so, src, t_cs in rows:
        print(f"{n:4d} {t_build:9.2f} {so / 1e3:8.0f} {src / 1e3:11.0f} {t_cs:16.4f}")
    if len(rows) > 1:
        print(f"build-time growth n = {rows[0][0]} -> {rows[-1][0]}: n^{growth_exponent(rows):.2f}")
    return rows


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or SIZES)
