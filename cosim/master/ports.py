"""Batched typed access of one FMU for the stepping loop: its connected inputs and the outputs it
publishes, grouped by FMI type.

Numeric values (Real, Integer, Enumeration, Boolean) travel as float64 in one array per port
(:attr:`Port.outputs`), which connections and the recorder read; each type is read and written with
its own batched FMI call. An FMU whose connected inputs and outputs are all Real keeps the fast
path: one fmi2GetReal / fmi2SetReal straight into the array's buffer. String values travel as
Python str in :attr:`Port.strings`.
"""

import numpy as np

from cosim.master.values import group_of

__all__ = ["Port", "NUMERIC_ORDER"]

NUMERIC_ORDER = ("real", "int", "bool")


class _Group:
    """Value references and a ctypes buffer (with a numpy view) for one numeric type."""

    def __init__(self, slave, group, names, start):
        self.group, self.slice = group, slice(start, start + len(names))
        self.vrs = slave.vrs(names)
        self.buf = slave.buffer(group, len(names))
        self.view = np.ctypeslib.as_array(self.buf)[: len(names)]


def _groups(slave, names):
    """Names sorted by type (Real first, stable), and one _Group per type present."""
    ordered = sorted(names, key=lambda n: NUMERIC_ORDER.index(group_of(slave.lookup(n))))
    groups, start = [], 0
    for group in NUMERIC_ORDER:
        members = [n for n in ordered if group_of(slave.lookup(n)) == group]
        if members:
            groups.append(_Group(slave, group, members, start))
            start += len(members)
    return ordered, groups


def _array(groups, n):
    """The float64 array of a port side: the Real buffer itself when Real is all there is."""
    if len(groups) == 1 and groups[0].group == "real":
        return groups[0].view, True
    return np.zeros(n), False


class Port:
    """One FMU's connected inputs (with the sources feeding them) and its published outputs.

    Parameters
    ----------
    slave : Slave
    connections : list of Connection
        Those whose target is this FMU.
    out_names : list of str
        Variables read after every step (outputs, recorded extras, connection sources).
    """

    def __init__(self, slave, connections, out_names):
        self.slave = slave
        is_string = {c: group_of(slave.lookup(c.target_var)) == "string" for c in connections}
        by_target = {c.target_var: c for c in connections if not is_string[c]}
        in_names, self.in_groups = _groups(slave, list(by_target))
        self.connections = [by_target[n] for n in in_names]
        self.string_connections = [c for c in connections if is_string[c]]
        self.string_in_vrs = slave.vrs([c.target_var for c in self.string_connections])
        numeric = [n for n in out_names if group_of(slave.lookup(n)) != "string"]
        self.out_names, self.out_groups = _groups(slave, numeric)
        self.string_names = [n for n in out_names if group_of(slave.lookup(n)) == "string"]
        self.string_out_vrs = slave.vrs(self.string_names)
        self.inputs, self._fast_in = _array(self.in_groups, len(in_names))
        self.outputs, self._fast_out = _array(self.out_groups, len(self.out_names))
        self.strings = [""] * len(self.string_names)
        # the Real-only fast path: one fmi2SetReal / fmi2GetReal straight into the buffers
        self._in_vrs, self._in_buf = (self.in_groups[0].vrs, self.in_groups[0].buf) if self._fast_in else (None, None)
        self._out_vrs, self._out_buf = (self.out_groups[0].vrs, self.out_groups[0].buf) if self._fast_out else (None, None)
        self.sources = []  # (float array, index) per numeric input
        self.string_sources = []  # (Port, index) per String input

    def index(self, name):
        """Where ``name`` is published: ('numeric' | 'string', position)."""
        if name in self.string_names:
            return "string", self.string_names.index(name)
        return "numeric", self.out_names.index(name)

    def gather(self):
        """The current values of the sources feeding the numeric inputs."""
        return np.array([buf[i] for buf, i in self.sources])

    def gather_strings(self):
        return [port.strings[i] for port, i in self.string_sources]

    def push(self, values, strings=None):
        """Set the inputs to ``values`` (numeric, in :attr:`connections` order) and ``strings``."""
        if self._fast_in:
            self.inputs[:] = values
            self.slave.set_reals(self._in_vrs, self._in_buf)
        elif self.sources:
            self.inputs[:] = values
            for g in self.in_groups:
                g.view[:] = np.rint(values[g.slice]) if g.group != "real" else values[g.slice]
                self.slave.set_values(g.group, g.vrs, g.buf)
        if self.string_sources:
            self.slave.set_strings(self.string_in_vrs, self.gather_strings() if strings is None else strings)

    def pull(self):
        """Read every published output from the FMU."""
        if self._fast_out:
            self.slave.get_reals(self._out_vrs, self._out_buf)
        else:
            for g in self.out_groups:
                self.slave.get_values(g.group, g.vrs, g.buf)
                self.outputs[g.slice] = g.view
        if self.string_names:
            self.strings[:] = self.slave.get_strings(self.string_out_vrs)
