"""Cost of the FLEXARM end-effector inversion (cosim.planner.end_effector, issue 13): the FFT
fixed point over the 4 s window of the flexarm_end_effector path (T = 2 s bang-bang, tolerance
1e-10, 5 iterations) at N = 4 000 (1 ms) and N = 64 000 (1/16 ms) samples, measured side by side
in one run. Each iteration is one FFT solve and one evaluation of N on the grid, so the cost
should grow about x16 (O(N log N)) once fixed costs are amortized.

Run: .venv/bin/python bench/end_effector.py
"""

import time

import numpy as np
from timing import best_time

from cosim.planner.end_effector import OutputPath, invert_periodic
from cosim.planner.flexible_arm import load_flexible_arm

__all__ = ["main"]


def main():
    start = time.perf_counter()
    arm = load_flexible_arm("FlexArms.FlexibleLink.TwoLinkFlexForearm", ["theta[1]", "y_tip"])
    print(f"end-effector inversion: model read and reduced in {time.perf_counter() - start:.2f} s")
    path = OutputPath([0.0, 0.0], [np.pi / 2, np.pi / 2], 2.0, 1.0)
    rows = []
    for n, repeat in ((4_000, 10), (64_000, 3)):
        iterations = len(invert_periodic(arm, path, (0.0, 4.0), n).history)
        t = best_time(lambda: invert_periodic(arm, path, (0.0, 4.0), n), repeat)
        rows.append((n, t))
        print(f"end-effector inversion N = {n:>6}: {1e3 * t:8.1f} ms ({iterations} iterations, best of {repeat})")
    (n1, t1), (n2, t2) = rows
    print(f"end-effector inversion growth from N = {n1} to N = {n2}: x{t2 / t1:.1f} for x{n2 / n1:.0f} samples")
    return rows


if __name__ == "__main__":
    main()
