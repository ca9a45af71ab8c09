"""Cost of the time-domain stable inversion (Kwon and Book 1994) against the FFT method (Bayo),
measured side by side in one run on the same grids: N = 1 000 and N = 100 000 samples of the
Kwon-Book tip trajectory (0.8 s move, P = 0.2, window 0.3 s before and after) on the 2-mode model.
Also the rest tails (cosim.planner.rest_tails): one transfer of 1 000 and of 10 000 steps, whose
banded least-squares solve should grow about linearly (a dense KKT solve would grow x1000).

Run: .venv/bin/python bench/flexible_inversion.py
"""

import warnings

import numpy as np
from timing import best_time

from cosim.planner.kwon_book import AccelerationProfile, arm_matrices
from cosim.planner.stable_inversion import InverseSystem, invert_frequency_domain, invert_time_domain
from cosim.fmus import fmu_path

__all__ = ["main"]


def main():
    warnings.simplefilter("ignore")
    arm = arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm2"}))
    profile = AccelerationProfile(40 / 47, 0.8, 0.2)
    system = InverseSystem(arm["M"], arm["D"], arm["K"], arm["B"])
    rows = []
    for n in (1_000, 100_000):
        t = np.linspace(-0.3, 1.1, n)
        u = np.vstack([profile.derivative(t, k) for k in range(3)])
        repeat = 20 if n < 10_000 else 3
        td = best_time(lambda: invert_time_domain(system, t, u), repeat)
        fd = best_time(lambda: invert_frequency_domain(arm["M"], arm["D"], arm["K"], arm["B"], t, u[2], padding=1.0),
                   repeat)
        rows.append((n, td, fd))
        print(f"stable inversion N = {n:>7}: time domain {1e3 * td:8.2f} ms, FFT (Bayo, padding 1) "
              f"{1e3 * fd:8.2f} ms, ratio time/FFT = {td / fd:.2f}")
    (n1, t1, _), (n2, t2, _) = rows
    print(f"time-domain growth from N = {n1} to N = {n2}: x{t2 / t1:.1f} for x{n2 / n1:.0f} samples "
          f"(O(N): about x{n2 / n1:.0f} once the fixed cost is amortized)")
    _rest_tails(arm)
    return rows


def _rest_tails(arm):
    """Time of one rest transfer from a deflected state, n = 1 000 and 10 000 steps of 0.1 ms."""
    from cosim.planner.rest_tails import state_space, transfer_torque

    A, b = state_space(arm["M"], arm["D"], arm["K"], arm["B"])
    x0 = np.zeros(A.shape[0])
    x0[1] = 1e-3
    times = [best_time(lambda: transfer_torque(A, b, 1e-4, n, x0, np.zeros_like(x0), (0, 0, 0, 0)), 3)
             for n in (1_000, 10_000)]
    print(f"rest tail n = 1000: {1e3 * times[0]:.1f} ms, n = 10000: {1e3 * times[1]:.1f} ms, "
          f"growth x{times[1] / times[0]:.1f} for x10 steps")


if __name__ == "__main__":
    main()
