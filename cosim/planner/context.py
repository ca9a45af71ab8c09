"""What a planner reads: the :class:`PlannerContext` the runner builds once per planned run.

A planner is a function ``plan(context) -> table`` (a structured array, ``time`` first) or
``-> Plan`` (the table and the start values it fixes on components). Its ``options`` attribute
declares its ``[planner]`` keys (a dict of :class:`~cosim.scenario_schema.Key`); the context holds
them checked, with the declared defaults filled in. Its ``hold_columns`` attribute names the
columns that are means over each hold (``("tau_d",)``): those must reach their inputs through a
table read with ``interpolation = "hold"`` when the planner is hold-aware (:func:`check_hold`).

Hold-aware or not: a mean over the hold is right only when the value is held over it, so a
hold-aware column read ``linear`` is refused. The reverse (``hold_aware = false`` with a ``hold``
table: point samples held, the plain zero-order hold with its O(h) error) is allowed; it is the
comparison the hold-aware tables improve on.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from cosim.errors import PlannerError, ScenarioError

__all__ = ["PlannerContext", "Grid", "TableSettings", "Options", "Plan", "Resolved", "build_context",
           "check_hold", "hold_aware_of", "origin_of", "read_only", "plain"]


def origin_of(name, path):
    """The scenario file, and its variant when ``name`` is ``scenario:variant``, for messages."""
    variant = str(name).partition(":")[2]
    return f"{path}" + (f" (variant '{variant}')" if variant else "")


def hold_aware_of(planner_settings, declared):
    """Whether a planner's table is hold-aware: its ``hold_aware`` key (its declared default when
    not set), and true for a planner that declares no such key."""
    if not (isinstance(declared, dict) and "hold_aware" in declared):
        return True
    value = planner_settings.get("hold_aware", declared["hold_aware"].default)
    return True if value is None else bool(value)


def plain(value):
    """The inverse of :func:`read_only`: dicts and lists again (for code that needs them)."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    return value


def read_only(value):
    """A read-only view of nested settings: dicts become mappings proxies, lists tuples."""
    if isinstance(value, Mapping):
        return MappingProxyType({k: read_only(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(read_only(v) for v in value)
    return value


@dataclass(frozen=True)
class Grid:
    """The controller's sample grid t_k = start + k h, h = step x every, k = 0 .. n, from the
    scenario's ``[simulation]`` start, stop, step and the controller's ``every`` (1: none)."""

    start: float
    stop: float
    step: float
    every: int = 1

    @property
    def hold(self):
        """The controller's sample h = step x every (s): how long a command is held."""
        return self.step * self.every

    def times(self, base=False):
        """The sample times from start to stop; ``base``: every communication step instead."""
        h = self.step if base else self.hold
        n = int(round((self.stop - self.start) / h))
        return self.start + np.arange(n + 1) * h

    def sample_starts(self, t):
        """The start of the controller sample that holds each time of ``t``."""
        k = np.floor((np.asarray(t, float) - self.start) / self.hold + 1e-9)
        return self.start + k * self.hold


@dataclass(frozen=True)
class TableSettings:
    """A planner table as the master reads it: ``interpolation`` and the hold h (s; 0 when linear)."""

    name: str
    interpolation: str
    hold: float


@dataclass(frozen=True)
class Resolved:
    """A resolved FMU: its path and its model description (read once)."""

    fmu: Path
    model_description: object

    @property
    def class_name(self):
        """The Modelica class (the model description's modelName)."""
        return self.model_description.modelName

    def has_variable(self, name):
        return any(v.name == name for v in self.model_description.modelVariables)


@dataclass(frozen=True)
class Plan:
    """A planner's output: the table and ``{component: {parameter: value}}`` it fixes (e.g. a
    controller's hold, derived from the grid); the runner sets them, refusing a different value
    set by the user."""

    table: np.ndarray
    parameters: Mapping = field(default_factory=dict)


class Options(Mapping):
    """The planner's ``[planner]`` keys, checked, declared defaults filled in (``kind`` left out).

    Reading a declared key that is neither set nor defaulted gives None; reading an undeclared one
    is a :class:`~cosim.errors.PlannerError` (a planner bug, not the user's).
    """

    def __init__(self, values, declared=None, origin=""):
        self._values = dict(values)
        self._declared = None if declared is None else tuple(declared)
        self._origin = origin

    def _check(self, key):
        if self._declared is not None and key not in self._declared:
            raise PlannerError(f"{self._origin}: the planner reads [planner] {key}, which it does not declare")

    def __getitem__(self, key):
        self._check(key)
        return self._values.get(key)

    def get(self, key, default=None):
        self._check(key)
        return self._values.get(key, default)

    def __contains__(self, key):
        return key in self._values

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)


@dataclass(frozen=True)
class PlannerContext:
    """Everything a planner reads, built once by the runner (:func:`build_context`).

    Attributes
    ----------
    name, path : str, pathlib.Path
        The scenario (with its variant, ``name:variant``) and its file, for messages.
    settings : Mapping
        The scenario's settings, read-only (:func:`read_only`).
    options : Options
        The planner's checked ``[planner]`` keys.
    grid : Grid
        The controller's sample grid (``[planner] controller``; none: every step).
    tables : Mapping[str, TableSettings]
        The tables filled by the planner.
    hold_aware : bool
        ``[planner] hold_aware`` (true when the planner has no such option).
    """

    name: str
    path: Path
    settings: Mapping
    options: Options
    grid: Grid
    tables: Mapping
    hold_aware: bool
    fmu_dir: Path
    _resolved: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def origin(self):
        """The file (and variant) for messages."""
        return origin_of(self.name, self.path)

    def component_settings(self, name):
        """``[components.<name>]`` (read-only); a PlannerError when there is none."""
        components = self.settings["components"]
        if name not in components:
            raise PlannerError(f"{self.origin}: [planner] names component '{name}', which the scenario "
                               f"does not have ({', '.join(components)})")
        return components[name]

    def parameters(self, name):
        """The scenario's start values of component ``name`` (a plain dict, lists for arrays)."""
        return plain(self.component_settings(name).get("parameters", {}))

    def component(self, name):
        """The :class:`Resolved` FMU of component ``name`` (through :func:`cosim.fmus.fmu_path`)."""
        settings = self.component_settings(name)
        return self._resolve(("component", name), lambda fmu_path: fmu_path(dict(settings), self.fmu_dir))

    def model(self, class_name):
        """The :class:`Resolved` FMU of a Modelica class (:func:`cosim.fmus.model_fmu`), e.g. an
        inverse model that is no component."""
        return self._resolve(("model", class_name), lambda _: _model_fmu(class_name, self.fmu_dir))

    def _resolve(self, key, locate):
        if key not in self._resolved:
            from fmpy import read_model_description

            from cosim.fmus import fmu_path

            path = Path(locate(fmu_path))
            self._resolved[key] = Resolved(path, read_model_description(str(path)))
        return self._resolved[key]


def _model_fmu(class_name, fmu_dir):
    from cosim.fmus import model_fmu

    return model_fmu(class_name, fmu_dir)


def _options(planner, declared, origin):
    """The [planner] values with the declared defaults filled in (``kind`` left out)."""
    values = {k: v for k, v in planner.items() if k != "kind"}
    if isinstance(declared, dict):
        for name, key in declared.items():
            if name not in values and key.default is not None:
                values[name] = key.default
    return Options(read_only(values), None if declared is None else tuple(declared), origin)


def _grid(settings, options, origin):
    sim = settings["simulation"]
    every = 1
    controller = options.get("controller") if "controller" in options else None
    if controller is not None:
        if controller not in settings["components"]:
            given = "controller" in settings.get("planner", {})
            raise ScenarioError(f"{origin}: [planner] controller = '{controller}'"
                                f"{'' if given else ' (the default)'} is not a component "
                                f"({', '.join(settings['components'])}): set [planner] controller to the "
                                "component whose sample the table follows")
        every = int(settings["components"][controller].get("every", 1))
    return Grid(float(sim.get("start", 0.0)), float(sim["stop"]), float(sim["step"]), every)


def check_hold(settings, hold_columns, hold_aware, origin):
    """Refuse a hold-aware column (a mean over each hold) read through a ``linear`` planner table.

    Parameters
    ----------
    settings : Mapping
        The scenario's settings (its tables and connections).
    hold_columns : iterable of str
        The planner's hold-aware column names, without index (``tau_d`` for ``tau_d[1]``).
    hold_aware : bool
    origin : str
        The file (and variant) for the message.
    """
    if not hold_aware or not hold_columns:
        return
    tables = {n: t for n, t in settings.get("tables", {}).items() if t.get("planner")}
    for connection in settings.get("connections", []):
        source = connection.split("->")[0].strip()
        table, _, column = source.partition(".")
        if table in tables and column.split("[")[0] in hold_columns \
                and tables[table].get("interpolation", "linear") != "hold":
            raise ScenarioError(
                f"{origin}: [tables.{table}] interpolation = '{tables[table].get('interpolation', 'linear')}', "
                f"but '{connection}' reads the hold-aware column {column} (its mean over each controller "
                "sample, right only when held): set interpolation = 'hold', or [planner] hold_aware = false")


def build_context(scenario, fmu_dir, planner):
    """The :class:`PlannerContext` of ``scenario`` for the planner function ``planner``.

    The [planner] keys must have been checked against ``planner.options`` already, the hold-aware
    columns against the tables' interpolation included (the runner's ``check_planner_keys``, with
    :func:`check_hold`); here the defaults are filled in and the grid and tables derived.
    """
    settings = read_only(scenario.settings)
    origin = origin_of(scenario.name, scenario.path)
    declared = getattr(planner, "options", None)
    planner_settings = scenario.settings.get("planner", {})
    options = _options(planner_settings, declared, origin)
    grid = _grid(settings, options, origin)
    tables = {name: TableSettings(name, t.get("interpolation", "linear"),
                                  grid.hold if t.get("interpolation", "linear") == "hold" else 0.0)
              for name, t in settings.get("tables", {}).items() if t.get("planner")}
    return PlannerContext(scenario.name, Path(scenario.path), settings, options, grid,
                          MappingProxyType(tables), hold_aware_of(planner_settings, declared), Path(fmu_dir))
