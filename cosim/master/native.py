"""The native engine: the stepping loop of :mod:`cosim.master.algorithm` run by ``c/engine.c``.

Python keeps what is rare: opening, instantiating and initialising the FMUs, the values at t0
and the first row, the FMI status details and the error messages. The C loop calls each FMU's
own fmi2SetReal/Integer/Boolean, fmi2DoStep and fmi2Get* (addresses taken from the library fmpy
loaded) on the instance fmpy created, and returns in chunks: when its row buffer is full, after
about 0.25 s of wall time (the progress line), at the end, or when an FMI call fails.

It applies to Co-Simulation FMUs without String inputs or outputs; :func:`why_not` says why
not otherwise, and the Python engine runs.
"""

import ctypes
from ctypes import POINTER, c_double, c_int, c_long, c_uint, c_void_p

import numpy as np

from cosim.errors import FmuError, UnsupportedFmuError
from cosim.master.fmu import CoSimSlave
from cosim.master.native_build import engine_library

__all__ = ["why_not", "run_native", "BUDGET_S"]

#: wall time of one call into the engine (the progress line updates between calls)
BUDGET_S = 0.25
_TYPES = {"real": 0, "int": 1, "bool": 2}
_CALLS = ["fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2GetReal", "fmi2GetInteger",
          "fmi2GetBoolean", "fmi2DoStep", "fmi2GetString"]
RUN_DONE, RUN_ERROR, RUN_FULL, RUN_TIME, RUN_STOPPED, RUN_STRINGS = range(6)
STR_CAP = 65536  # as in engine.c


class _Group(ctypes.Structure):
    _fields_ = [("type", c_int), ("n", c_int), ("start", c_long), ("vrs", POINTER(c_uint))]


class _Comp(ctypes.Structure):
    _fields_ = [("c", c_void_p), ("set", c_void_p * 3), ("get", c_void_p * 3), ("do_step", c_void_p),
                ("every", c_long), ("fixed_h", c_double), ("n_in", c_int), ("in_src", POINTER(c_long)),
                ("in_val", POINTER(c_double)), ("scratch", POINTER(c_int)), ("n_in_groups", c_int),
                ("n_out_groups", c_int), ("in_groups", POINTER(_Group)), ("out_groups", POINTER(_Group)),
                ("time", c_double), ("get_string", c_void_p), ("n_str", c_int), ("str_vrs", POINTER(c_uint)),
                ("str_val", POINTER(ctypes.c_char_p)), ("str_cur", POINTER(ctypes.c_char)),
                ("str_prev", POINTER(ctypes.c_char)), ("str_cur_len", POINTER(c_int)),
                ("str_prev_len", POINTER(c_int))]


class _Table(ctypes.Structure):
    _fields_ = [("hold", c_int), ("cols", c_int), ("rows", c_long), ("bus", c_long),
                ("time", POINTER(c_double)), ("matrix", POINTER(c_double))]


class _Engine(ctypes.Structure):
    _fields_ = [("n_comp", c_int), ("n_tables", c_int), ("jacobi", c_int), ("n_bus", c_int),
                ("comps", POINTER(_Comp)), ("tables", POINTER(_Table)), ("t0", c_double), ("h", c_double),
                ("t_stop", c_double), ("n_steps", c_long), ("interval", c_long), ("bus", POINTER(c_double)),
                ("rows", POINTER(c_double)), ("cap", c_long), ("n_rows", c_long), ("k", c_long),
                ("pos", c_int), ("staged", c_int), ("resume_pull", c_int), ("stop_after", c_int),
                ("err_comp", c_int), ("err_call", c_int), ("err_status", c_int), ("err_t", c_double),
                ("err_h", c_double), ("strings_changed", c_int)]


def _replaced_in_python(slave):
    """True when the slave's stepping or an FMI call it makes was replaced from Python (an
    instrumented or simulated FMU answer), which only the Python engine would call."""
    if any(name in vars(slave) for name in ("step", "set_reals", "get_reals", "set_values", "get_values")):
        return True
    return any(not getattr(getattr(slave.fmu, f), "__module__", "fmpy").startswith("fmpy") for f in _CALLS)


def why_not(system, ports):
    """Why the native engine cannot run this system (None when it can)."""
    for name in system.order:
        slave = system.slaves[name]
        if not isinstance(slave, CoSimSlave):
            return f"component '{name}' is {getattr(slave, 'kind', '?').upper()} (Model Exchange is stepped in Python)"
        port = ports[name]
        if port.string_connections:
            return f"component '{name}' has String inputs fed by connections"
        if _replaced_in_python(slave):
            return f"component '{name}' has its stepping or FMI calls replaced in Python"
    return None


def _ptr(array, ctype):
    return array.ctypes.data_as(POINTER(ctype))


def _groups(groups, base, keep):
    arr = (_Group * max(len(groups), 1))()
    for j, g in enumerate(groups):
        arr[j] = _Group(_TYPES[g.group], len(g.vrs), base + g.slice.start, ctypes.cast(g.vrs, POINTER(c_uint)))
    keep.append(arr)
    return arr


def _function(dll, name):
    return ctypes.cast(getattr(dll, name), c_void_p).value


def _comp(name, system, port, offsets, fixed, keep):
    """The C view of one component: its FMI functions, instance, inputs' sources, groups."""
    slave, dll = system.slaves[name], system.slaves[name].fmu.dll
    src = np.array([offsets[id(arr)] + i for arr, i in port.sources], dtype=np.int_)
    in_val = np.zeros(max(len(src), 1))
    sizes = [len(g.vrs) for g in port.in_groups + port.out_groups]
    scratch = np.zeros(max(sizes + [1]), dtype=np.intc)
    keep += [src, in_val, scratch]
    comp = _Comp(c=slave.fmu.component, do_step=_function(dll, "fmi2DoStep"),
                 every=system.components[name].every, fixed_h=fixed[name] or 0.0, n_in=len(src),
                 in_src=_ptr(src, c_long), in_val=_ptr(in_val, c_double), scratch=_ptr(scratch, c_int),
                 n_in_groups=len(port.in_groups), n_out_groups=len(port.out_groups),
                 in_groups=_groups(port.in_groups, 0, keep),
                 out_groups=_groups(port.out_groups, offsets[id(port.outputs)], keep), time=slave.time)
    for j, suffix in enumerate(("Real", "Integer", "Boolean")):
        comp.set[j] = _function(dll, f"fmi2Set{suffix}")
        comp.get[j] = _function(dll, f"fmi2Get{suffix}")
    if port.string_names:
        _strings(comp, port, dll, keep)
    return comp


def _too_long(slave, var, size, t):
    return (f"component '{slave.name}' ({slave.path.name}): the String output {var} is {size} bytes at "
            f"t = {t:.9g}, more than the native engine keeps ({STR_CAP - 1}); run with [simulation] "
            "engine = \"python\" (cosim run --engine python)")


def _strings(comp, port, dll, keep):
    """The String outputs' buffers, holding the values Python read at t0."""
    n = len(port.string_names)
    values = [v.encode("utf-8") for v in port.strings]
    for var, v in zip(port.string_names, values):
        if len(v) >= STR_CAP:
            raise UnsupportedFmuError(_too_long(port.slave, var, len(v), port.slave.time))
    cur, prev = ctypes.create_string_buffer(n * STR_CAP), ctypes.create_string_buffer(n * STR_CAP)
    for j, v in enumerate(values):
        ctypes.memmove(ctypes.addressof(cur) + j * STR_CAP, v, len(v))
    cur_len, prev_len = (c_int * n)(*[len(v) for v in values]), (c_int * n)(*[-1] * n)
    val = (ctypes.c_char_p * n)()
    keep += [cur, prev, cur_len, prev_len, val]
    comp.get_string, comp.n_str = _function(dll, "fmi2GetString"), n
    comp.str_vrs = ctypes.cast(port.string_out_vrs, POINTER(c_uint))
    comp.str_val = ctypes.cast(val, POINTER(ctypes.c_char_p))
    comp.str_cur, comp.str_prev = (ctypes.cast(b, POINTER(ctypes.c_char)) for b in (cur, prev))
    comp.str_cur_len, comp.str_prev_len = (ctypes.cast(b, POINTER(c_int)) for b in (cur_len, prev_len))


def _table(table, bus, keep):
    time = np.ascontiguousarray(table.time, dtype=float)
    matrix = np.ascontiguousarray(table.matrix, dtype=float)
    keep += [time, matrix]
    return _Table(hold=int(table.interpolation == "hold"), cols=len(table.columns), rows=len(time), bus=bus,
                  time=_ptr(time, c_double), matrix=_ptr(matrix, c_double))


def _engine(system, ports, recorder, grid, fixed, algorithm, interval, keep):
    """The engine's configuration; ``keep`` holds every buffer it points into."""
    offsets, at = {}, 1
    for part in recorder.parts:  # the bus is the recorded row: time, ports' outputs, tables' values
        offsets[id(part)] = at
        at += len(part)
    bus = np.concatenate([[grid[0]], *recorder.parts]) if recorder.parts else np.array([grid[0]])
    comps = (_Comp * len(system.order))(*[_comp(n, system, ports[n], offsets, fixed, keep) for n in system.order])
    tables = list(system.tables.values())
    ctab = (_Table * max(len(tables), 1))(*[_table(t, offsets[id(t.values)], keep) for t in tables])
    keep += [bus, comps, ctab]
    return _Engine(n_comp=len(system.order), n_tables=len(tables), jacobi=int(algorithm == "jacobi"),
                   n_bus=len(bus), comps=comps, tables=ctab, t0=grid.t0, h=grid.h, t_stop=grid.t_stop,
                   n_steps=grid.n_steps, interval=interval, bus=_ptr(bus, c_double),
                   rows=_ptr(recorder.rows, c_double), cap=len(recorder.rows), n_rows=recorder.n, k=0)


def _failure(engine, system, ports):
    """The FmuError of the failed call, as the Python engine raises it; True when the FMU
    completed the step and asks to terminate (the step is finished, then the run stops)."""
    name = system.order[engine.err_comp]
    slave = system.slaves[name]
    for i, n in enumerate(system.order):
        system.slaves[n].time = engine.comps[i].time
    if engine.err_call == len(_CALLS):
        var = ports[name].string_names[engine.err_status]
        raise UnsupportedFmuError(_too_long(slave, var, int(engine.err_h), engine.err_t))
    call, status = _CALLS[engine.err_call], engine.err_status
    if call != "fmi2DoStep":
        return FmuError(name, engine.err_t, status, call), False
    t, h = engine.err_t, engine.err_h
    detail, completed = slave._step_detail(status, t + h)
    error = FmuError(name, t, status, "fmi2DoStep", detail)
    error.step_completed = completed
    if completed:
        slave.time = engine.comps[engine.err_comp].time = t + h
    return error, completed


def _log_strings(engine, system, ports, recorder, grid):
    """The String outputs as the engine last read them, into the recorder's change log."""
    for i, name in enumerate(system.order):
        port, comp = ports[name], engine.comps[i]
        base = ctypes.addressof(comp.str_cur.contents)
        for j in range(comp.n_str):
            port.strings[j] = ctypes.string_at(base + j * STR_CAP, comp.str_cur_len[j]).decode("utf-8")
    recorder.log_strings(grid[engine.k])


def run_native(system, ports, recorder, grid, fixed, algorithm, interval, bar):
    """Run the base steps 0 .. n-1 natively after the first row is recorded.

    Returns
    -------
    int
        The steps done (the ``steps`` of the RunResult).

    Raises
    ------
    FmuError
        As the Python engine would, with ``steps_done`` set to the steps done.
    """
    lib, keep = engine_library(), []
    engine = _engine(system, ports, recorder, grid, fixed, algorithm, interval, keep)
    stop = None
    while True:
        code = lib.engine_run(ctypes.byref(engine), c_double(BUDGET_S))
        recorder.n = engine.n_rows
        if code == RUN_ERROR:
            error, completed = _failure(engine, system, ports)
            if not completed:
                error.steps_done = engine.k
                raise error
            stop, engine.resume_pull, engine.stop_after = error, 1, 1
            continue
        if recorder.n == len(recorder.rows):
            recorder.flush()
            engine.n_rows = 0
        if code == RUN_STRINGS or (code == RUN_STOPPED and any(p.string_names for p in ports.values())):
            _log_strings(engine, system, ports, recorder, grid)
        if code == RUN_STOPPED:
            stop.steps_done = engine.k
            raise stop
        bar.update(grid[engine.k])
        if code == RUN_DONE:
            for i, n in enumerate(system.order):
                system.slaves[n].time = engine.comps[i].time
            return engine.k
