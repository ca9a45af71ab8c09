"""Test helpers: run the Modelica Association's ``fmusim`` on an FMU and read what it wrote; integrate
an ME FMU independently of fmusim (scipy DOP853, or explicit Euler written out) through fmpy."""

import csv
import ctypes
import os
import re
import shutil
import subprocess

import numpy as np

__all__ = ["FMUSIM", "FmusimRun", "run_fmusim", "write_input", "interp_like_fmusim", "MeReference"]

FMUSIM = os.environ.get("FMUSIM") or shutil.which("fmusim")


class FmusimRun:
    """What one fmusim run left: ``data`` (structured array, one field per recorded variable),
    ``calls`` (the lines of its FMI call log), ``log`` (what the FMU logged), ``stdout`` (with
    stderr) and ``returncode``."""

    def __init__(self, data, calls, log, stdout):
        self.data, self.calls, self.log, self.stdout = data, calls, log, stdout

    def refused_calls(self):
        """FMI calls whose status was not OK (fmusim writes ``-> STATUS`` after each call)."""
        return [line for line in self.calls if not line.rstrip().endswith("-> OK")]

    def problems(self):
        """The FMU's log lines above OK and the calls not answered OK: empty for a clean run."""
        flagged = [ln for ln in self.log.splitlines() if re.match(r"\[(Warning|Discard|Error|Fatal|Pending)\]", ln)]
        return flagged + self.refused_calls()


def write_input(path, columns):
    """Write fmusim's input CSV: ``columns`` maps names to arrays, ``time`` first; 17 digits, so
    fmusim reads back the very doubles the reference uses."""
    names = list(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*(columns[n] for n in names)):
            w.writerow([repr(float(v)) for v in row])


def _read_output(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, values = rows[0], np.array(rows[1:], dtype=float)
    data = np.zeros(len(values), dtype=[(n, float) for n in names])
    for i, n in enumerate(names):
        data[n] = values[:, i]
    return data


def run_fmusim(fmu, folder, interface, stop, interval, tolerance=None, solver=None, inputs=None,
               start_values=None, extra=(), check=True):
    """Run fmusim on ``fmu`` with its FMI calls and the FMU's log recorded.

    Parameters
    ----------
    fmu : path-like
    folder : pathlib.Path
        Where the input, output and logs go.
    interface : {'cs', 'me'}
    stop, interval : float
        Stop time and output interval (for CS also the communication step).
    tolerance : float, optional
        Relative tolerance passed to the FMU (fmi2SetupExperiment) and, for ME, to CVode.
    solver : {'euler', 'cvode'}, optional
        ME only.
    inputs : dict of str to numpy.ndarray, optional
        ``time`` and one column per input variable (linearly interpolated by fmusim).
    start_values : dict, optional
    extra : sequence of str
        Further arguments.
    check : bool
        Raise AssertionError (with fmusim's output) if fmusim exits with a non-zero status.

    Returns
    -------
    FmusimRun
        With ``returncode``; ``data`` is None where fmusim wrote no output file.
    """
    out, calls, log = folder / "out.csv", folder / "calls.log", folder / "fmu.log"
    args = [FMUSIM, "--interface-type", interface, "--stop-time", repr(stop), "--output-interval",
            repr(interval), "--output-file", str(out), "--logging-on", "--log-level", "ok",
            "--log-file", str(log), "--log-fmi-calls", "--fmi-log-file", str(calls)]
    if tolerance is not None:
        args += ["--tolerance", repr(tolerance)]
    if solver is not None:
        args += ["--solver", solver]
    if inputs is not None:
        write_input(folder / "in.csv", inputs)
        args += ["--input-file", str(folder / "in.csv")]
    for name, value in (start_values or {}).items():
        args += ["--start-value", name, repr(value)]
    proc = subprocess.run(args + list(extra) + [str(fmu)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 or not check, f"fmusim failed ({proc.returncode}): {proc.stdout}{proc.stderr}"
    run = FmusimRun(_read_output(out) if out.exists() and proc.returncode == 0 else None,
                    calls.read_text().splitlines() if calls.exists() else [],
                    log.read_text() if log.exists() else "", proc.stdout + proc.stderr)
    run.returncode = proc.returncode
    return run


def interp_like_fmusim(table_t, table_x, t):
    """fmusim's linear interpolation of a continuous input, x0 + (t - t0) (x1 - x0) / (t1 - t0),
    in its order of operations; held at the ends."""
    if t <= table_t[0]:
        return float(table_x[0])
    if t >= table_t[-1]:
        return float(table_x[-1])
    row = int(np.searchsorted(table_t, t, side="right")) - 1
    t0, t1, x0, x1 = table_t[row], table_t[row + 1], table_x[row], table_x[row + 1]
    return float(x0 + (t - t0) * (x1 - x0) / (t1 - t0))


class MeReference:
    """An ME instance driven from Python: the FMU's own right-hand side, integrated by scipy (the
    input held between given break points) or by explicit Euler (fmusim's rule: the input at the
    start of each step)."""

    def __init__(self, path, folder, input_name, u):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        self.nx, self.u, self.input_vr = md.numberOfContinuousStates, u, self.vr[input_name]
        self.fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(folder)),
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName="reference")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.setReal([self.input_vr], [u(0.0)])
        self.fmu.exitInitializationMode()
        self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()
        self.x0 = self._states()

    def _states(self):
        x = np.zeros(self.nx)
        self.fmu.getContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), self.nx)
        return x

    def _set(self, t, x, u=None):
        self.fmu.setTime(t)
        self.fmu.setReal([self.input_vr], [self.u(t) if u is None else u])
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), self.nx)

    def rhs(self, t, x, u):
        """dx/dt at (t, x) with the input at ``u``."""
        self._set(t, x, u)
        dx = np.zeros(self.nx)
        self.fmu.getDerivatives(dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), self.nx)
        return dx

    def outputs_at(self, times, states):
        """The output variables at each (t, x): a dict of arrays."""
        rows = []
        for t, x in zip(times, states):
            self._set(t, x)
            rows.append(self.fmu.getReal([self.vr[n] for n in self.outputs]))
        rows = np.array(rows)
        return {n: rows[:, i] for i, n in enumerate(self.outputs)}

    def scipy(self, times, breaks, rtol=1e-12):
        """States at ``times`` by DOP853 at rtol (atol = rtol times 1e-2), one solve per interval
        between ``breaks`` (the input's jumps), with the input at its value at the interval's start."""
        from scipy.integrate import solve_ivp

        times, x, states = np.asarray(times), self.x0, []
        for t0, t1 in zip(breaks[:-1], breaks[1:]):
            inside = np.unique(times[(times >= t0) & (times <= t1)])
            sol = solve_ivp(self.rhs, (t0, t1), x, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                            args=(self.u(t0),), t_eval=inside, dense_output=True)
            assert sol.success, sol.message
            x = sol.sol(t1)
            states += [(t, xt) for t, xt in zip(inside, sol.y.T)]
        # an output point on a break comes twice (before and after the jump): the states are continuous
        first = {}
        for t, xt in states:
            first.setdefault(float(t), xt)
        return np.array([first[float(t)] for t in times])

    def euler(self, times):
        """x_k+1 = x_k + (t_k+1 - t_k) f(t_k, x_k, u(t_k)), fmusim's Euler (``times`` strictly
        increasing)."""
        states = [self.x0]
        for t0, t1 in zip(times[:-1], times[1:]):
            states.append(states[-1] + (t1 - t0) * self.rhs(t0, states[-1], self.u(t0)))
        return np.array(states)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
