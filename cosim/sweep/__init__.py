"""Parameter sweeps on dask.distributed (``cosim sweep``): spec, tasks, engine, plot."""

from cosim.sweep.engine import SweepResult, read_table, run_sweep, write_table
from cosim.sweep.spec import SWEEP_DIR, load_sweep, plan_runs, spec_from_cli, sweep_names

__all__ = ["SweepResult", "run_sweep", "read_table", "write_table", "load_sweep", "spec_from_cli", "plan_runs",
           "sweep_names", "SWEEP_DIR"]
