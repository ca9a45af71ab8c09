"""Cross-check against rumoca, an independent Modelica compiler (PyPI ``rumoca``).

For a library class the check writes one small Modelica model that instantiates the class and
drives each of its inputs with a smooth signal (rumoca 0.10 takes no time-varying inputs) and
simulates it with rumoca for 1 s; our FMU of the class runs in Model Exchange under scipy's
DOP853 with the same signals evaluated exactly (rtol 1e-12). It reports the largest difference
over the compared signals (the states and outputs) on a 0.01 s grid, or why rumoca could not
load or simulate the model.

Run ``python -m cosim.compiler.crosscheck [CLASS ...]`` for the table over the library.
"""

import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.compiler.frontend import flatten_class
from cosim.compiler.library import DEFAULT_LIBRARY, list_models, parse_library

__all__ = ["CrossCheck", "wrapper_source", "crosscheck", "crosscheck_all", "TOLERANCE", "FALLBACK_TOLERANCE",
           "STOP_TIME"]

TOLERANCE = 1e-12  # both solvers (rumoca at 1e-10 is ~2e-8 off its own 1e-12 result on OneLink)
FALLBACK_TOLERANCE = 1e-10
STOP_TIME = 1.0
GRID = 0.01
PACKAGE = "RumocaCheck"


@dataclass
class CrossCheck:
    """The outcome for one class: ``max_difference`` (scaled by 1 + the signal's largest magnitude)
    is None when rumoca could not run it, and ``reason`` says why (or notes a fallback)."""

    class_name: str
    compared: int = 0
    max_difference: float | None = None
    reason: str = ""


def _signal(k):
    return f"0.05 + 0.1*sin({2 * np.pi * (k + 1)!r}*time)"


def wrapper_source(class_name, inputs):
    """Modelica text of ``RumocaCheck.Check``: an instance ``m`` of the class, inputs driven
    (an array input as a whole: ``m.tau = {...}``)."""
    groups = {}
    for k, name in enumerate(inputs):
        groups.setdefault(name.split("[")[0], []).append(_signal(k))
    lines = [f"    m.{base} = {{{', '.join(sig)}}};" if any("[" in n and n.startswith(base + "[") for n in inputs)
             else f"    m.{base} = {sig[0]};" for base, sig in groups.items()]
    body = "\n  equation\n" + "\n".join(lines) if lines else ""
    return (f'package {PACKAGE}\n  model Check "{class_name} with smooth input signals"\n'
            f"    {class_name} m;{body}\n  end Check;\nend {PACKAGE};\n")


def _input_values(n, t):
    return np.array([0.05 + 0.1 * np.sin(2 * np.pi * (k + 1) * t) for k in range(n)])


def _ours(fmu):
    """Our FMU of the class itself, in Model Exchange, integrated by scipy (DOP853) with the
    inputs evaluated exactly at every derivative call: the signals of the instance on the grid."""
    import ctypes

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model
    from scipy.integrate import solve_ivp

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    u_vr = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    names = [v.name for v in md.modelVariables if v.causality == "output"] + \
        [d.variable.derivative.name for d in md.derivatives]
    names = list(dict.fromkeys(names))
    unzipped = extract(str(fmu))
    model = FMU2Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName="crosscheck")
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    nx = md.numberOfContinuousStates
    x0, dx = np.zeros(nx), np.zeros(nx)
    ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    model.getContinuousStates(ptr(x0), nx)

    def at(t, x):
        model.setTime(t)
        if u_vr:
            model.setReal(u_vr, list(_input_values(len(u_vr), t)))
        if nx:
            xc = np.ascontiguousarray(x, dtype=float)
            model.setContinuousStates(ptr(xc), nx)

    def rhs(t, x):
        at(t, x)
        model.getDerivatives(ptr(dx), nx)
        return dx.copy()

    grid = np.linspace(0.0, STOP_TIME, round(STOP_TIME / GRID) + 1)
    xs = (solve_ivp(rhs, (0.0, STOP_TIME), x0, method="DOP853", rtol=TOLERANCE, atol=TOLERANCE,
                    t_eval=grid).y if nx else np.zeros((0, grid.size)))
    rows = []
    for k, t in enumerate(grid):
        at(t, xs[:, k])
        rows.append(model.getReal([vr[n] for n in names]))
    model.terminate()
    model.freeInstance()
    values = np.array(rows)
    return grid, {f"m.{n}": values[:, j] for j, n in enumerate(names)}


def _theirs(source, check):
    """rumoca's run; at 1e-12 its own consistency check can fail (Cylindric): then 1e-10, noted."""
    import rumoca as rm

    session = rm.Session(roots=[str(DEFAULT_LIBRARY)])
    model = session.loads(source, model=f"{PACKAGE}.Check", filename=f"{PACKAGE}.mo")
    for rtol in (TOLERANCE, FALLBACK_TOLERANCE):
        try:
            result = model.simulate(t=(0.0, STOP_TIME), dt=GRID, config=rm.SimConfig(rtol=rtol, atol=rtol))
            break
        except rm.SimulationError as exc:
            if rtol == FALLBACK_TOLERANCE or "sampler state" not in str(exc):
                raise
            check.reason = f"rumoca at rtol {rtol:g} failed its own check ({str(exc)[:60]}...): run at {FALLBACK_TOLERANCE:g}"
    return np.asarray(result.time), {n: np.asarray(result[n]) for n in result.names}


def crosscheck(class_name, tree=None):
    """Compare rumoca with our FMU for one class; a :class:`CrossCheck`."""
    tree = tree or parse_library()
    inputs = [v.name for v in flatten_class(tree, class_name).inputs]
    source = wrapper_source(class_name, inputs)
    check = CrossCheck(class_name)
    try:
        t_r, theirs = _theirs(source, check)
    except Exception as exc:  # rumoca's own error types; the reason is the report
        check.reason = f"rumoca: {type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''}"
        return check
    with tempfile.TemporaryDirectory(prefix="cosim_rumoca_") as tmp:
        from cosim.compiler.package import build_embedded
        t_o, ours = _ours(build_embedded(class_name, Path(tmp), tree))
    common = [n for n in ours if n in theirs]
    if not common:
        check.reason = "no signal in common between the two results"
        return check
    # difference scaled by the signal's size (1 + max |ours|): angles, velocities and torques alike
    diffs = [np.max(np.abs(np.interp(t_o, t_r, theirs[n]) - ours[n])) / (1.0 + np.max(np.abs(ours[n])))
             for n in common]
    check.compared, check.max_difference = len(common), float(np.max(diffs))
    return check


def crosscheck_all(names=None):
    """One :class:`CrossCheck` per class (default: every model of the library)."""
    tree = parse_library()
    return [crosscheck(name, tree) for name in (names or list_models(tree))]


def main(argv):
    for c in crosscheck_all(argv or None):
        result = (f"{c.max_difference:.3g} over {c.compared} signals {c.reason}" if c.max_difference is not None
                  else c.reason)
        print(f"{c.class_name:48s} {result}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
