"""Running a sweep on dask.distributed: one task per run, every run a row, the table as CSV.

By default a LocalCluster with one single-threaded worker process per core; or an existing
scheduler by address (its workers need this package installed and the FMU folder readable).
Tasks of a worker that dies are rescheduled by the scheduler on the remaining (or restarted)
workers; a task that kills its workers again and again (the scheduler's ``allowed_failures``)
becomes a row with its error, as does any run that raises.
"""

import contextlib
import csv
import logging
import math
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from cosim.errors import SweepError
from cosim.generated_text import format_cell
from cosim.sweep.runs import plan_runs
from cosim.sweep.task import error_row, row_columns, run_task
from cosim.traces.io import atomic_path

__all__ = ["SweepResult", "run_sweep", "write_table", "read_table", "local_client"]


@dataclass
class SweepResult:
    """Rows (in run order), the CSV and plot written, the wall time of the runs (from the first
    submission to the last row, the cluster already up) and the number of workers."""

    rows: list
    columns: list
    csv: Path | None
    plot: Path | None
    wall_time_s: float
    workers: int


@contextlib.contextmanager
def local_client(workers=None, scheduler=None):
    """A dask Client: on ``scheduler`` (an address) or on a new LocalCluster of ``workers``
    single-threaded processes (default: one per core). The cluster logs only critical messages: a
    failed run is a row, and a worker that dies is restarted by its nanny and its tasks rescheduled."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        with client:
            yield client
        return
    n = int(workers or os.cpu_count() or 1)
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        yield client


def _prepare(spec, fmu_dir):
    """Build missing or stale FMUs once, here, before the workers start (they would race for the
    same file): every component's, and those a planner resolves itself (a nominal plan per method;
    its failure is left to the runs, whose rows will say it)."""
    from cosim.errors import CosimError
    from cosim.fmus import fmu_path
    from cosim.runner import plan_scenario
    from cosim.sweep.runs import method_scenario

    for method in spec.methods:
        scenario, _ = method_scenario(method)
        for comp in scenario["components"].values():
            fmu_path(comp, fmu_dir)
        try:
            plan_scenario(scenario, fmu_dir)
        except CosimError:
            pass


def _collect(client, runs, fmu_dir, on_row):
    """Submit one task per run and gather the rows as they finish (a lost task is a row too)."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    futures = {client.submit(run_task, run, str(fmu_dir), key=f"cosim-run-{token}-{k}", pure=False): run
               for k, run in enumerate(runs)}
    rows = {}
    for future in as_completed(list(futures)):
        run = futures[future]
        try:
            row = future.result()
        except Exception as exc:  # noqa: BLE001 - KilledWorker, a lost scheduler: still a row
            row = error_row(run, f"task failed on the cluster: {type(exc).__name__}: {exc}")
        rows[(run.method, run.index)] = row
        if on_row is not None:
            on_row(row)
    return [rows[(r.method, r.index)] for r in runs]


def run_sweep(spec, out=None, fmu_dir=None, workers=None, scheduler=None, client=None, on_row=None, plot=True):
    """Run every run of ``spec``; write ``out/sweep.csv`` (and ``sweep.png``) when ``out`` is given.

    Parameters
    ----------
    spec : SweepSpec
    out : path-like, optional
        Output folder.
    workers : int, optional
        LocalCluster size (default one per core); ignored with ``scheduler`` or ``client``.
    scheduler : str, optional
        Address of a running dask scheduler.
    client : distributed.Client, optional
        Use this client (tests, benchmarks).
    on_row : callable, optional
        Called with each row as it arrives.

    Returns
    -------
    SweepResult
    """
    from cosim.fmus import FMUS

    fmu_dir = Path(fmu_dir or FMUS)
    runs = plan_runs(spec, fmu_dir)
    _prepare(spec, fmu_dir)
    with contextlib.nullcontext(client) if client is not None else local_client(workers, scheduler) as c:
        n_workers = len(c.scheduler_info().get("workers", {}))
        begin = time.perf_counter()
        rows = _collect(c, runs, fmu_dir, on_row)
    wall = time.perf_counter() - begin
    columns = row_columns(rows, [a.name for a in spec.axes])
    csv_path = plot_path = None
    if out is not None:
        csv_path = write_table(Path(out) / "sweep.csv", rows, columns)
        if plot and len(spec.axes) <= 2:
            from cosim.sweep.plot import plot_sweep

            plot_path = plot_sweep(rows, spec, Path(out) / "sweep.png")
    return SweepResult(rows, columns, csv_path, plot_path, wall, n_workers)


def write_table(path, rows, columns):
    """The sweep table as CSV (one row per run), written to a temporary file and renamed."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(columns)
            for row in rows:
                writer.writerow([format_cell(row.get(c, math.nan if c not in ("error",) else "")) for c in columns])
    return Path(path)


def read_table(path):
    """Rows of a sweep CSV: numbers as float, complete as bool, method and error as text."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = []
        for raw in reader:
            row = {}
            for key, text in raw.items():
                if key in ("method", "error"):
                    row[key] = text
                elif key == "complete":
                    row[key] = text == "true"
                else:
                    row[key] = float(text) if text not in ("",) else math.nan
            rows.append(row)
    return rows
