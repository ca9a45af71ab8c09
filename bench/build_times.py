"""Build time of every library model (issue 19: each under 2 s on an idle 2-core machine).

For each model of ``cosim.compiler.default_models()``: the front end (flatten), causalization,
and the whole build (parse, flatten, causalize, CasADi code generation, gcc, zip) into a fresh
temporary folder, best of ``REPEAT``; the build in wall time and in CPU time (this process and
its gcc children: what the build costs whatever else runs on the machine). Then every model
built in sequence, one ``build`` call, as ``make fmus`` does. The machine's load average is
printed with the figures: on a shared machine the wall times are upper bounds.

Run alone: ``.venv/bin/python bench/build_times.py [class name ...]``.
"""

import os
import sys
import tempfile
import time

from cosim.compiler import build, default_models
from cosim.compiler.causalize import causalize
from cosim.compiler.frontend import flatten_class
from cosim.compiler.library import parse_library

__all__ = ["measure", "main", "GOAL_S", "REPEAT"]

GOAL_S = 2.0
REPEAT = 3


def _cpu():
    """CPU time of this process and its finished children (gcc)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _timed(fun, *args, **kwargs):
    """(result, wall s, CPU s) of one call."""
    start, cpu = time.perf_counter(), _cpu()
    result = fun(*args, **kwargs)
    return result, time.perf_counter() - start, _cpu() - cpu


def measure(names, repeat=REPEAT):
    """Rows (name, flatten s, causalize s, build wall s, build CPU s), each the best of ``repeat``."""
    tree = parse_library()
    rows = []
    for name in names:
        best = [float("inf")] * 4
        for _ in range(repeat):
            flat, t_flat, _ = _timed(flatten_class, tree, name)
            _, t_caus, _ = _timed(causalize, flat)
            with tempfile.TemporaryDirectory() as out:
                _, t_build, c_build = _timed(build, [name], out_dir=out)
            best = [min(b, v) for b, v in zip(best, (t_flat, t_caus, t_build, c_build))]
        rows.append((name, *best))
    return rows


def main(names=None):
    names = names or default_models()
    print(f"\nbuild time of each library model, best of {REPEAT} (goal: build < {GOAL_S:g} s on an idle "
          f"2-core machine; load average now {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores):")
    print(f"{'model':45s} {'flatten s':>10s} {'causalize s':>12s} {'build s':>9s} {'build CPU s':>12s}")
    rows = measure(names)
    for name, t_flat, t_caus, t_build, c_build in rows:
        mark = "" if t_build < GOAL_S else f"  over {GOAL_S:g} s"
        print(f"{name:45s} {t_flat:10.3f} {t_caus:12.3f} {t_build:9.3f} {c_build:12.3f}{mark}")
    slowest = max(rows, key=lambda r: r[3])
    print(f"slowest: {slowest[0]} {slowest[3]:.3f} s (goal < {GOAL_S:g} s)")
    with tempfile.TemporaryDirectory() as out:
        _, t_all, c_all = _timed(build, names, out_dir=out)
    print(f"all {len(names)} models in sequence (one build call): {t_all:.2f} s, CPU {c_all:.2f} s "
          f"(load average {os.getloadavg()[0]:.1f})")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:] or None)
