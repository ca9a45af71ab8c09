"""Run an SSP 1.0 file with FMU components through the master: ours, or one written by hand.

The step size is libcosim's ``FixedStepAlgorithm baseStepSize`` annotation (or ``step=``); a
component's ``StepSizeHint`` that is a whole multiple of the step makes it step at that rate.
Without our own annotation the algorithm is Jacobi (every input from the outputs before the step,
as libcosim's fixed-step algorithm does); with it, the scenario's algorithm, order, kinds,
tolerances and recorded variables, so an exported scenario runs as the scenario itself.
Results go to ``results/ssp/<ssp name>/{result.csv, result.mat, metrics.json}`` (and
``strings.csv`` for String outputs), apart from the scenarios' own results, which an SSP of the
same name would otherwise overwrite.
"""

import json
import tempfile
from pathlib import Path

from cosim.errors import ExchangeError
from cosim.exchange.ssp import read_ssp, unpack_ssp
from cosim.fmus import REPO
from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.traces.dymola_mat import write_dymola_mat
from cosim.traces.io import atomic_path, write_csv, write_strings

__all__ = ["simulate_ssp", "run_ssp", "RESULTS"]

RESULTS = REPO / "results" / "ssp"


def _every(comp, step):
    if comp.every is not None:
        return comp.every
    if comp.step_hint is None:
        return 1
    ratio = comp.step_hint / step
    every = round(ratio)
    if every < 1 or abs(ratio - every) > 1e-9 * ratio:
        raise ExchangeError(f"component '{comp.name}': StepSizeHint {comp.step_hint!r} s is not a whole "
                            f"multiple of the step {step!r} s")
    return every


def _components(ssp, root, step):
    out = []
    for comp in ssp.components:
        path = Path(root) / comp.source
        if not path.is_file():
            raise ExchangeError(f"component '{comp.name}': {comp.source} is not in the SSP")
        out.append(Component(name=comp.name, path=str(path), kind=comp.kind, start_values=dict(comp.parameters),
                             every=_every(comp, step), tolerance=comp.tolerance, record=list(comp.record)))
    return out


def simulate_ssp(path, step=None, progress=True, algorithm=None, stop=None):
    """Run the SSP at ``path`` (.ssp, SSP folder or .ssd) and return the master's RunResult.

    Parameters
    ----------
    path : path-like
    step : float, optional
        The base step; by default the SSD's FixedStepAlgorithm baseStepSize.
    algorithm : {'gauss-seidel', 'jacobi'}, optional
        By default our annotation's, else Jacobi.
    stop : float, optional
        By default the DefaultExperiment's stopTime.
    progress : bool
        Show a progress line for long runs on a terminal.
    """
    ssp = read_ssp(path)
    step = step or ssp.step
    if not step:
        raise ExchangeError(f"{path}: no step size (no com.opensimulationplatform FixedStepAlgorithm "
                            "baseStepSize annotation): give one")
    stop = stop or ssp.stop
    if stop is None:
        raise ExchangeError(f"{path}: the DefaultExperiment gives no stopTime")
    with tempfile.TemporaryDirectory(prefix="cosim_ssp_run_") as tmp:
        root = unpack_ssp(path, tmp)
        components = _components(ssp, root, step)
        order = None
        if ssp.order:
            order = ssp.order + [c.name for c in components if c.name not in ssp.order]
        with System(components, (), ssp.connections, order) as system:
            return simulate(system, ssp.start, stop, step, algorithm or ssp.algorithm, progress=progress)


def run_ssp(path, results=None, step=None):
    """Run an SSP and write ``<results>/<name>/`` (default ``results/ssp/``).

    Returns
    -------
    dict
        ``complete``, ``steps``, ``wall_time_s`` and, when the run stopped early, ``error``.
    """
    path = Path(path)
    results = results or RESULTS
    run = simulate_ssp(path, step)
    metrics = {"complete": run.complete, "steps": run.steps, "wall_time_s": run.wall_time_s}
    if run.error:
        metrics["error"] = run.error
    folder = Path(results) / (path.stem if path.suffix in (".ssp", ".ssd") else path.name)
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(folder / "result.csv", run.data)
    write_dymola_mat(folder / "result.mat", run.data)
    if run.strings:
        write_strings(folder / "strings.csv", run.strings)
    with atomic_path(folder / "metrics.json") as tmp:
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics
