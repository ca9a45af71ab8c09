"""A system: FMU components, table sources, and connections ``component.variable -> component.variable``."""

import difflib
from dataclasses import dataclass, field

from cosim.errors import WiringError
from cosim.master.fmu import open_slave
from cosim.master.table import TableSource
from cosim.master.values import check_table_column, group_of

__all__ = ["Connection", "Component", "System", "parse_connection"]


@dataclass(frozen=True)
class Connection:
    """``source.source_var -> target.target_var``."""

    source: str
    source_var: str
    target: str
    target_var: str

    def __str__(self):
        return f"{self.source}.{self.source_var} -> {self.target}.{self.target_var}"


def parse_connection(text):
    """Parse ``'plant.theta -> controller.theta[1]'`` (component names hold no dot)."""
    if "->" not in text:
        raise WiringError(f"connection '{text}': expected 'component.variable -> component.variable'")
    left, right = (s.strip() for s in text.split("->", 1))
    ends = []
    for side in (left, right):
        comp, dot, var = side.partition(".")
        if not dot or not comp or not var:
            raise WiringError(f"connection '{text}': '{side}' is not 'component.variable'")
        ends += [comp, var]
    return Connection(*ends)


@dataclass
class Component:
    """An FMU in the system: path, kind ('cs' or 'me'), start values, and its rate
    (it steps every ``every`` base steps)."""

    name: str
    path: str
    kind: str = "cs"
    start_values: dict = field(default_factory=dict)
    every: int = 1
    tolerance: float | None = None
    record: list = field(default_factory=list)


class System:
    """Components, tables and connections, checked against the FMUs' model descriptions.

    Parameters
    ----------
    components : list of Component
    tables : list of TableSource
    connections : list of Connection or str
    order : list of str, optional
        Gauss-Seidel order; derived from the connections when omitted.
    """

    def __init__(self, components, tables=(), connections=(), order=None):
        self.components = {c.name: c for c in components}
        self.tables = {t.name: t for t in tables}
        clash = set(self.components) & set(self.tables)
        if clash:
            raise WiringError(f"names used by both a component and a table: {', '.join(sorted(clash))}")
        self.connections = [parse_connection(c) if isinstance(c, str) else c for c in connections]
        self.slaves = {}
        self._order = order

    def open(self):
        """Open every FMU (archive checked first) and check every connection; on an error every
        FMU opened so far is closed again."""
        try:
            return self._open()
        except BaseException:  # Ctrl-C included: no extracted FMU folder is left behind
            self.close()
            raise

    def _open(self):
        for comp in self.components.values():
            self.slaves[comp.name] = open_slave(comp.name, comp.path, comp.kind, comp.tolerance)
        for conn in self.connections:
            self._check(conn)
        for comp in self.components.values():
            for name, value in comp.start_values.items():
                self.slaves[comp.name].check_start_value(name, value)
        self.order = self._order or derive_order(self)
        unknown = set(self.order) ^ set(self.components)
        if unknown:
            raise WiringError(f"order {self.order} must name every component once: {', '.join(sorted(unknown))}")
        return self

    def close(self):
        for slave in self.slaves.values():
            slave.close()
        self.slaves = {}

    def _component_hint(self, name):
        known = list(self.components) + list(self.tables)
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.4)
        return f"; components: {', '.join(known)}" + (f" (did you mean {close[0]}?)" if close else "")

    def _check(self, conn):
        """Both ends exist, the target is an input or parameter, and the types agree."""
        if conn.target not in self.slaves:
            if conn.source not in self.tables and conn.source not in self.slaves:
                raise WiringError(f"connection '{conn}': unknown source component '{conn.source}'"
                                  + self._component_hint(conn.source))
            raise WiringError(f"connection '{conn}': unknown target component '{conn.target}'"
                              + self._component_hint(conn.target))
        if conn.source in self.tables:
            table = self.tables[conn.source]
            column = table.index(conn.source_var)
        elif conn.source in self.slaves:
            source = self.slaves[conn.source].lookup(conn.source_var)
        else:
            raise WiringError(f"connection '{conn}': unknown source component '{conn.source}'"
                              + self._component_hint(conn.source))
        var = self.slaves[conn.target].lookup(conn.target_var)
        if var.causality not in ("input", "parameter"):
            raise WiringError(f"connection '{conn}': {conn.target}.{conn.target_var} is not an input "
                              f"(causality {var.causality})")
        if conn.source in self.tables:
            where = f"connection '{conn}' ({table.origin})"
            if group_of(var) != "real" and table.interpolation != "hold":
                raise WiringError(f"{where}: the target is {var.type}; a table feeds it only with "
                                  f"interpolation = \"hold\" (this one is '{table.interpolation}')")
            check_table_column(var, table.matrix[:, column], where)
        elif _type_name(source) != _type_name(var):
            raise WiringError(f"connection '{conn}': {conn.source}.{conn.source_var} is {_type_name(source)}, "
                              f"{conn.target}.{conn.target_var} is {_type_name(var)}; connect variables of one "
                              "type (the master converts none)")

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()


def _type_name(var):
    """The FMI type, with the declared type of an Enumeration (two enumerations must agree)."""
    if var.type == "Enumeration" and getattr(var, "declaredType", None) is not None:
        return f"Enumeration {var.declaredType.name}"
    return var.type


def _feedthrough(slave):
    """True when some output of the FMU depends directly on one of its inputs."""
    inputs = set(slave.inputs())
    for unknown in slave.md.outputs:
        deps = unknown.dependencies
        if deps is None:
            return bool(inputs)
        if any(d.name in inputs for d in deps):
            return True
    return False


def derive_order(system):
    """Gauss-Seidel order: direct-feedthrough components first, sorted along their connections
    (so a sampled controller sees the plant state at t_k and the plant then steps with the
    controller's fresh output), then the others in declaration order."""
    through = [n for n in system.components if _feedthrough(system.slaves[n])]
    edges = {n: {c.target for c in system.connections if c.source == n and c.target in through}
             for n in through}
    ordered, visiting, done = [], set(), set()

    def visit(node, path):
        if node in done:
            return
        if node in visiting:
            raise WiringError(f"algebraic loop through direct-feedthrough components: {' -> '.join(path + [node])}")
        visiting.add(node)
        for nxt in sorted(edges[node]):
            visit(nxt, path + [node])
        visiting.discard(node)
        done.add(node)
        ordered.append(node)

    for name in through:
        visit(name, [])
    ordered.reverse()
    return ordered + [n for n in system.components if n not in through]
