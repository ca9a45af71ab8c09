"""Fixed-step co-simulation: Gauss-Seidel or Jacobi, multi-rate, drift-free grid, exact stop.

At every base step k (t_k = t0 + k h) each component due at k (k divisible by its ``every``)
gets its inputs from the latest outputs and table values, then steps to t_k + every h (clipped
at the stop time). Gauss-Seidel does this component by component in order, so later components
see what earlier ones produced in this step; Jacobi takes all inputs from the values before the
step. Rows are recorded at t0, after every ``output_interval``-th base step and at the stop time.

This is the reference implementation; :mod:`cosim.master.native` runs the same loop in C (the
default where it applies) and must give the same trace bit for bit.
"""

import sys
import time as wall
from dataclasses import dataclass, field

import numpy as np

from cosim.errors import CosimError, FmuError, SimulationTerminated, UnsupportedFmuError
from cosim.master.ports import Port
from cosim.master.native import run_native, why_not
from cosim.master.recording import Grid, Recorder, check_result_size

__all__ = ["simulate", "RunResult", "time_grid", "check_step_sizes", "ALGORITHMS", "ENGINES"]

ALGORITHMS = ("gauss-seidel", "jacobi")
ENGINES = ("native", "python")


@dataclass
class RunResult:
    """Recorded signals (structured array, ``time`` first), and how the run ended.

    ``strings`` is the change log of String outputs: (time, signal, value) at the first row and
    whenever the value changes. ``error`` says why a run is not ``complete`` (an FMU error, a
    discarded step, or an FMU's terminateSimulation with its time). ``data`` is None when the rows
    went to a sink. ``engine`` is the engine that ran ('native' or 'python'); ``engine_note`` says
    why the Python engine ran when native was asked for. ``loop_time_s``: the stepping loop alone
    (after initialization and the first row).
    """

    data: np.ndarray | None
    complete: bool
    error: str | None
    steps: int
    wall_time_s: float
    strings: list = field(default_factory=list)
    engine: str = "python"
    engine_note: str | None = None
    loop_time_s: float = 0.0
    rows: int = 0


def time_grid(t0, t_stop, h):
    """t_k = t0 + k h up to the stop time, which is always the last point (exact stop)."""
    if not h > 0 or not t_stop > t0:
        raise CosimError(f"time grid needs step > 0 and stop > start (step {h}, start {t0}, stop {t_stop})")
    n = int(np.floor((t_stop - t0) / h + 1e-9))
    grid = t0 + np.arange(n + 1) * h
    if t_stop - grid[-1] > 1e-9 * h:
        grid = np.append(grid, t_stop)
    else:
        grid[-1] = t_stop
    return grid


def _read_lists(system):
    """Per component: its outputs, the extra variables recorded, and any variable read by a connection."""
    reads = {}
    for name, comp in system.components.items():
        names = list(system.slaves[name].outputs())
        for extra in comp.record + [c.source_var for c in system.connections if c.source == name]:
            if extra not in names:
                names.append(extra)
        reads[name] = names
    return reads


def _ports(system):
    reads = _read_lists(system)
    ports = {name: Port(system.slaves[name], [c for c in system.connections if c.target == name], reads[name])
             for name in system.components}
    for port in ports.values():
        for c in port.connections:
            if c.source in system.tables:
                table = system.tables[c.source]
                port.sources.append((table.values, table.index(c.source_var)))
            else:
                port.sources.append((ports[c.source].outputs, ports[c.source].index(c.source_var)[1]))
        for c in port.string_connections:
            port.string_sources.append((ports[c.source], ports[c.source].index(c.source_var)[1]))
    return ports


def _recorder(system, ports, sink):
    """The Recorder of a run: time, every port's outputs, every table's columns."""
    names, parts = ["time"], []
    for name, port in ports.items():
        names += [f"{name}.{o}" for o in port.out_names]
        parts.append(port.outputs)
    for name, table in system.tables.items():
        names += [f"{name}.{c}" for c in table.columns]
        parts.append(table.values)
    string_ports = [(name, port) for name, port in ports.items() if port.string_names]
    return Recorder(names, parts, string_ports, sink)


class _Progress:
    """A one-line progress indicator on an interactive terminal, for runs longer than 2 s."""

    def __init__(self, t0, t1, enabled):
        self.t0, self.t1, self.enabled = t0, t1, enabled and sys.stderr.isatty()
        self.start = self.last = wall.perf_counter()

    def update(self, t):
        if not self.enabled:
            return
        now = wall.perf_counter()
        if now - self.start > 2.0 and now - self.last > 0.25:
            self.last = now
            frac = (t - self.t0) / (self.t1 - self.t0)
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r[{bar:<30s}] {100 * frac:5.1f} %  t = {t:.4g} s")
            sys.stderr.flush()

    def close(self):
        if self.enabled and wall.perf_counter() - self.start > 2.0:
            sys.stderr.write("\n")


def _propagate(system, ports, t):
    """Inputs at t for every component in order, outputs refreshed (no stepping). Every output is
    read first, so a component early in the order sees the others' initial values, not zeros."""
    for table in system.tables.values():
        table.update(t)
    for port in ports.values():
        port.pull()
    for name in system.order:
        ports[name].push(ports[name].gather())
        ports[name].pull()


def _step(system, ports, k, t, t_next, grid_end, algorithm, fixed):
    """One base step from t; the tables already hold their values at t (set for the row at t).
    ``fixed``: per component, its constant step for an FMU that needs one (else None).

    Gauss-Seidel: a component's outputs are read right after its step, so those after it in the
    order (and the row at t_next) see them. Jacobi: every input comes from outputs published at
    or before t, and a component's outputs are published when its own step ends: at t_next for
    every = 1, at t + every * h for a slower one (its outputs are those of that time, so nobody
    sees them earlier; the rows in between show its previous outputs). This is the rule of
    libcosim's fixed-step algorithm too."""
    due = [n for n in system.order if k % system.components[n].every == 0]
    jacobi = algorithm == "jacobi"
    staged = {n: (ports[n].gather(), ports[n].gather_strings()) for n in due} if jacobi else None
    stop = None
    for name in due:
        port = ports[name]
        port.push(*(staged[name] if staged is not None else (port.gather(), None)))
        h = fixed[name] or min(t + system.components[name].every * (t_next - t), grid_end) - t
        try:
            port.slave.step(t, h)
        except FmuError as exc:
            if not getattr(exc, "step_completed", False):
                raise
            stop = exc  # the FMU reached t + h and asks to terminate: finish the step, then stop
        if not jacobi:
            port.pull()
    if jacobi:
        for name in system.order:  # publish the outputs of every step that ends at t_next
            if (k + 1) % system.components[name].every == 0 or t_next >= grid_end or stop is not None:
                ports[name].pull()
    return stop


def check_step_sizes(system, grid, step):
    """Refuse a plan that would give a Co-Simulation FMU without
    canHandleVariableCommunicationStepSize unequal steps (a clipped last step, or a rate that does
    not divide the run); returns its constant step per component (None for the others).

    Raises
    ------
    UnsupportedFmuError
    """
    n = len(grid) - 1
    clipped = abs((grid[-1] - grid[-2]) - step) > 1e-9 * step
    fixed = {}
    for name, comp in system.components.items():
        slave = system.slaves[name]
        fixed[name] = comp.every * step if getattr(slave, "fixed_step", False) else None
        if fixed[name] is None:
            continue
        why = None
        if clipped:
            why = (f"a last step of {grid[-1] - grid[-2]:.9g} s instead of {step:.9g} s (the stop time "
                   f"{grid[-1]:.9g} s is not on the grid)")
        elif n % comp.every:
            why = (f"every = {comp.every} over {n} base steps leaves a last step of {n % comp.every} "
                   "base step(s)")
        if why:
            raise UnsupportedFmuError(
                f"component '{name}' ({slave.path.name}) cannot handle a variable communication step "
                f"size (canHandleVariableCommunicationStepSize = false), but this run would give it "
                f"{why}; choose a stop time that is a whole number of its steps")
    return fixed


def _check_plan(algorithm, engine, output_interval):
    if algorithm not in ALGORITHMS:
        raise CosimError(f"unknown algorithm '{algorithm}'; choose one of {', '.join(ALGORITHMS)}")
    if engine not in ENGINES:
        raise CosimError(f"unknown engine '{engine}'; choose one of {', '.join(ENGINES)}")
    if isinstance(output_interval, bool) or not isinstance(output_interval, int) or output_interval < 1:
        raise CosimError(f"output_interval must be a whole number of base steps >= 1 (got {output_interval!r})")


def _python_loop(system, ports, recorder, grid, fixed, algorithm, interval, bar):
    """Base steps 0 .. n-1 in Python (the reference implementation); returns the steps done."""
    n, k = grid.n_steps, 0
    try:
        for k in range(n):
            stop = _step(system, ports, k, grid[k], grid[k + 1], grid.t_stop, algorithm, fixed)
            t = grid[k + 1]
            for table in system.tables.values():
                table.update(t)
            if (k + 1) % interval == 0 or k + 1 == n or stop is not None:
                recorder.sample(t)
            bar.update(t)
            if stop is not None:
                stop.steps_done = k + 1
                raise stop
    except (FmuError, SimulationTerminated) as exc:
        if not hasattr(exc, "steps_done"):
            exc.steps_done = k
        raise
    return n


def simulate(system, start_time, stop_time, step, algorithm="gauss-seidel", progress=True, engine="native",
             output_interval=1, sink=None):
    """Run an opened :class:`~cosim.master.system.System`.

    Parameters
    ----------
    system : System
        Opened (``system.open()`` or ``with system:``).
    start_time, stop_time, step : float
        Base grid t_k = start_time + k step, ending exactly at stop_time.
    algorithm : {'gauss-seidel', 'jacobi'}
    progress : bool
        Show a progress line on an interactive terminal for runs longer than 2 s.
    engine : {'native', 'python'}
        'native': the C stepping loop (:mod:`cosim.master.native`) where it applies (Co-Simulation
        FMUs without String variables), else the Python loop, which the result says
        (``engine``, ``engine_note``). Both give the same trace bit for bit.
    output_interval : int
        Record the row at t0, every ``output_interval``-th base step and at the stop time.
    sink : object with ``start(names)`` and ``write(matrix)``, optional
        Receives the column names once the checks passed, then the rows in chunks while the run
        goes (``data`` is then None), e.g. :class:`cosim.traces.stream.ResultFiles`; without one
        the rows are kept in memory. Its ``in_memory`` and ``folder`` attributes, where present,
        say what the size check covers.

    Returns
    -------
    RunResult
        On an FMU error, a discarded step or an FMU's terminateSimulation: the rows recorded so
        far, ``complete=False`` and the reason.

    Raises
    ------
    UnsupportedFmuError
        Before anything runs: a fixed-step Co-Simulation FMU would get unequal steps.
    ResultTooLargeError
        Before anything runs: the recorded rows would not fit in memory (or on the sink's disk).
    """
    _check_plan(algorithm, engine, output_interval)
    grid = Grid(start_time, stop_time, step)
    fixed = check_step_sizes(system, grid, step)
    ports = _ports(system)
    recorder = _recorder(system, ports, sink)
    check_result_size(grid.n_steps, output_interval, len(recorder.names),
                      in_memory=sink is None or getattr(sink, "in_memory", False), folder=getattr(sink, "folder", None))
    if sink is not None:
        sink.start(recorder.names)
    note = why_not(system, ports) if engine == "native" else None
    engine = "python" if note else engine
    begin = wall.perf_counter()
    for name, comp in system.components.items():
        system.slaves[name].initialize(comp.start_values, start_time)
    bar = _Progress(start_time, stop_time, progress)
    error, k, loop_begin = None, 0, begin
    try:
        _propagate(system, ports, start_time)
        recorder.sample(start_time)
        loop_begin = wall.perf_counter()
        run = run_native if engine == "native" else _python_loop
        k = run(system, ports, recorder, grid, fixed, algorithm, output_interval, bar)
    except (FmuError, SimulationTerminated) as exc:
        error, k = str(exc), getattr(exc, "steps_done", k)
    finally:
        bar.close()
    end = wall.perf_counter()
    rows = recorder.total + recorder.n
    return RunResult(recorder.result(), error is None, error, k, end - begin, recorder.strings, engine, note,
                     end - loop_begin, rows)
