"""The elastic-joint comparison table (issue 5): what the planner's feedforward buys, measured on
the plant FMUs by the scenarios ej2_tracking and ej2full_tracking and their variants."""

import json
import sys
from pathlib import Path

from cosim.errors import CosimError
from cosim.traces.io import atomic_path

__all__ = ["comparison_rows", "format_table", "main"]

ROWS = [
    ("ej2_tracking", None, "reduced model: PD + feedforward (13)-(14)"),
    ("ej2_tracking", "open_loop", "reduced model: feedforward alone, open loop"),
    ("ej2_tracking", "offset_start", "reduced model: PD + feedforward, start 0.05 rad off"),
    ("ej2_tracking", "stiffness_off", "plant K +10 %: PD + feedforward"),
    ("ej2_tracking", "rigid_stiffness_off", "plant K +10 %: PD on the rigid-model command"),
    ("ej2full_tracking", None, "complete model: PD + feedforward (15)-(16)"),
    ("ej2full_tracking", "open_loop", "complete model: feedforward (15)-(16) alone, open loop"),
    ("ej2full_tracking", "reduced_open_loop", "complete model: reduced feedforward (13)-(14), open loop"),
]


def comparison_rows(results):
    """(label, max error over the motion, max error over the run, peak torque, T_end) per case run.

    Both errors are the run's metrics (:func:`cosim.traces.metrics.compute_metrics`): the motion
    ends at the scenario's ``[metrics] T_end``.
    """
    rows = []
    for scenario, variant, label in ROWS:
        metrics_file = Path(results) / scenario / (variant or "") / "metrics.json"
        if not metrics_file.is_file():
            continue
        m = json.loads(metrics_file.read_text())
        if "max_tracking_error_motion" not in m:
            raise CosimError(f"{metrics_file}: no max_tracking_error_motion (written by an older cosim): "
                         f"run {scenario} again (cosim run {scenario})")
        rows.append((label, m["max_tracking_error_motion"], m["max_tracking_error"], m["peak_torque"], m["T_end"]))
    return rows


def format_table(rows):
    head = f"{'case':58s} {'max |q - q_d| motion':>21s} {'max |q - q_d| run':>18s} {'peak torque':>12s}"
    lines = [head, "-" * len(head)]
    lines += [f"{label:58s} {m:19.3e} rad {r:14.3e} rad {tau:9.2f} N m" for label, m, r, tau, _ in rows]
    return "\n".join(lines)


def main(results=None):
    """Print the table and store it as results/elastic_joint_comparison.txt."""
    from cosim.runner import RESULTS

    results = Path(results or RESULTS)
    rows = comparison_rows(results)
    if not rows:
        print("elastic-joint comparison: run ej2_tracking and ej2full_tracking first (make cosim)")
        return 1
    ends = ", ".join(sorted({f"{t_end:g}" for *_, t_end in rows}))
    text = (f"Elastic-joint feedforward, measured on the plant FMUs (motion: t <= T_end = {ends} s)\n"
            + format_table(rows))
    print(text)
    with atomic_path(results / "elastic_joint_comparison.txt") as tmp:
        tmp.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
