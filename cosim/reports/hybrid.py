"""The ``hybrid_linearizing`` numbers: tracking, decoupling, v pulse, and linearizing vs motor PD + feedforward.

``python -m cosim.reports.hybrid`` runs the scenario (all variants) and prints them. Every error is
a tracking error of :mod:`cosim.traces.metrics` (against the recorded y_d or a closed form).
"""

from pathlib import Path

import numpy as np

from cosim.traces.io import read_csv
from cosim.traces.metrics import max_tracking_error

__all__ = ["SCENARIO", "four_integrators", "pulse_errors", "decoupling", "comparison_table", "summary", "mismatch_table", "main",
           "report"]

SCENARIO = "hybrid_linearizing"


def four_integrators(t, amplitude, t0, t1):
    """Closed form of y'''' = amplitude on [t0, t1), 0 elsewhere, from rest at 0."""
    ramp = lambda s: np.where(s > 0, s, 0.0) ** 4 / 24
    return amplitude * (ramp(t - t0) - ramp(t - t1))


def pulse_errors(folder, planner):
    """Max |y1 - closed form| and max |y2| of the v_pulse variant run in ``folder``."""
    d = read_csv(folder / "result.csv")
    ref = four_integrators(d["time"], planner["amplitude"], planner["t0"], planner["t1"])
    return (max_tracking_error(d, ["plant.y[1]"], [ref]), max_tracking_error(d, ["plant.y[2]"], [0.0]),
            float(np.max(np.abs(ref))))


def decoupling(folder):
    """Max |y2 - y2_d| and the final y1 of the step_y1 variant (y2_d = 0 throughout)."""
    d = read_csv(folder / "result.csv")
    return max_tracking_error(d, ["plant.y[2]"], ["reference.y_d[2]"]), float(d["plant.y[1]"][-1])


def comparison_table(metrics):
    """Text table: max tracking error and peak torque, linearizing controller vs motor PD + FF."""
    rows = [("dynamic linearizing (steps 1-3)", metrics), ("motor PD (23) + feedforward", metrics["variants"]["motor_pd"])]
    out = [f"{'controller':34s} {'max error [rad]':>16s} {'rms error [rad]':>16s} {'peak torque [N m]':>18s}"]
    out += [f"{name:34s} {m['max_tracking_error']:16.3e} {m['rms_tracking_error']:16.3e} {m['peak_torque']:18.4f}"
            for name, m in rows]
    return "\n".join(out)


def summary(results):
    """The printed numbers of the last run under ``results`` (metrics.json and variant folders)."""
    import json

    from cosim.scenario import load_scenario

    folder = Path(results) / SCENARIO
    metrics = json.loads((folder / "metrics.json").read_text())
    pulse = load_scenario(SCENARIO).variant("v_pulse")["planner"]
    e1, y2p, peak = pulse_errors(folder / "v_pulse", pulse)
    y2s, y1f = decoupling(folder / "step_y1")
    return "\n".join([
        f"hybrid_linearizing, tracking (exact model): max |y - y_d| = {metrics['max_tracking_error']:.3e} rad, "
        f"complete = {metrics['complete']}",
        f"decoupling (step_y1: y1 0 -> {y1f:.4f} rad, y2_d = 0): max |y2| = {y2s:.3e} rad",
        f"v pulse (v_pulse, gains 0): max |y1 - closed form| = {e1:.3e} rad (peak {peak:.4f} rad), "
        f"max |y2| = {y2p:.3e} rad",
        comparison_table(metrics)])


def mismatch_table(results, plant_parameters=None):
    """Both controllers with the nominal model (controller, feedforward) on a mismatched plant."""
    from cosim.runner import run_scenario
    from cosim.scenario import load_scenario

    plant_parameters = plant_parameters or {"K": 21.0}
    base = {"variants": {}, "components.plant.parameters": plant_parameters, "planner.model": "nominal"}
    lin = run_scenario(SCENARIO, results=Path(results) / "mismatch", overrides=base)
    pd = run_scenario(SCENARIO, results=Path(results) / "mismatch_pd",
                      overrides={**load_scenario(SCENARIO).settings["variants"]["motor_pd"], **base})
    return f"plant {plant_parameters}, controller and feedforward nominal:\n" + \
        comparison_table({**lin, "variants": {"motor_pd": pd}})


def main(results=None, mismatch=None):
    """Run the scenario with its variants and print every number the issue asks for.

    Parameters
    ----------
    results : path, optional
        The results folder (default: the project's ``results/``).
    mismatch : path, optional
        Where the two mismatched-plant runs go (default: ``hybrid_linearizing_mismatch`` in
        ``results``, beside the scenario's own folder).
    """
    from cosim.runner import RESULTS, run_scenario

    results = Path(results or RESULTS)
    metrics = run_scenario(SCENARIO, results=results)
    print(summary(results))
    print(mismatch_table(Path(mismatch) if mismatch else results / f"{SCENARIO}_mismatch"))
    return metrics


def report(results=None):
    """For ``cosim report``: Table 1 (recomputed) and the numbers of the last hybrid_linearizing run."""
    from cosim.analysis.table1 import main as table1_main
    from cosim.runner import RESULTS

    status = table1_main()
    folder = Path(results or RESULTS)
    if (folder / SCENARIO / "metrics.json").is_file():
        print()
        print(summary(folder))
    else:
        print(f"(no {SCENARIO} run under {folder}: cosim run {SCENARIO})")
    return status


if __name__ == "__main__":
    main()
