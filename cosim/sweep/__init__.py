"""Parameter sweeps on dask.distributed (``cosim sweep``): spec (parsing), runs (points, keys),
task (one run, one row), engine (dask, CSV), plot."""

from cosim.sweep.engine import SweepResult, read_table, run_sweep, write_table
from cosim.sweep.runs import plan_runs, sample_points
from cosim.sweep.spec import SWEEP_DIR, load_sweep, spec_from_cli, sweep_names

__all__ = ["SweepResult", "run_sweep", "read_table", "write_table", "load_sweep", "spec_from_cli", "plan_runs", "sample_points",
           "sweep_names", "SWEEP_DIR"]
