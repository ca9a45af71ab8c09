"""One sweep run as a self-contained task: plan, co-simulate, and return its row (never raise)."""

import math
import tempfile
import time
import traceback

from cosim.errors import CosimError

__all__ = ["run_task", "error_row", "row_columns"]


def _scalar_metrics(metrics):
    """Every scalar metric (numbers, booleans, None as NaN); nested entries are left out."""
    out = {}
    for key, value in metrics.items():
        if key in ("variants", "error", "complete"):
            continue
        if value is None:
            out[key] = math.nan
        elif isinstance(value, (bool, int, float)):
            out[key] = float(value) if not isinstance(value, bool) else value
    return out


def error_row(run, message):
    """The row of a run that produced no metrics."""
    return {"method": run.method, "run": run.index, **run.values, "complete": False, "error": message}


def run_task(run, fmu_dir):
    """Run one :class:`~cosim.sweep.spec.Run` and return its row.

    A run that raises becomes a row with ``complete = False`` and the error: the project's errors
    by their message, anything else with its type and the last line of its traceback. The row
    also holds the task's wall and CPU time (plan, co-simulation, metrics, files): its cost.
    """
    from cosim.runner import run_scenario

    wall, cpu = time.perf_counter(), time.process_time()
    row = _run(run, fmu_dir, run_scenario)
    row["task_wall_s"] = time.perf_counter() - wall
    row["task_cpu_s"] = time.process_time() - cpu
    return row


def _run(run, fmu_dir, run_scenario):
    try:
        with tempfile.TemporaryDirectory(prefix="cosim-sweep-") as results:
            metrics = run_scenario(run.scenario, results=results, fmu_dir=fmu_dir,
                                   overrides=run.overrides, model_error=run.model_error)
    except CosimError as exc:
        return error_row(run, f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # noqa: BLE001 - an unexpected failure must still be a row
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return error_row(run, f"unexpected {type(exc).__name__}: {exc} ({where.filename}:{where.lineno})")
    row = {"method": run.method, "run": run.index, **run.values, **_scalar_metrics(metrics)}
    if "T_end" in row:
        row["move_time"] = row["T_end"] - run.t0
    row["complete"] = bool(metrics.get("complete", True)) and "error" not in metrics
    row["error"] = metrics.get("error", "")
    return row


def row_columns(rows, varied):
    """Column order: method, run, the varied columns, the metrics (first seen), the task's cost,
    complete, error."""
    head, tail = ["method", "run", *varied], ["task_wall_s", "task_cpu_s", "complete", "error"]
    metrics = []
    for row in rows:
        metrics.extend(k for k in row if k not in head and k not in tail and k not in metrics)
    return head + metrics + tail
