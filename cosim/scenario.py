"""Scenario files ``cosim/scenarios/<name>.toml``: the whole experiment in one place.

Keys: ``description``; ``[simulation]`` start, stop, step, algorithm, order, engine ('native' |
'python'), output_interval (record every m-th base step); ``[components.<name>]``
model (Modelica class) or fmu (path), kind ('cs' | 'me'), every (rate multiple), parameters,
record; ``[tables.<name>]`` csv or planner = true, interpolation; ``connections`` (list of
'a.x -> b.y'); ``[planner]`` kind and options; ``[metrics]`` y, y_d, deformation, torque, T_end;
``[compare]`` signals and the tube tolerances atolx, atoly, rtolx, rtoly; ``[variants.<name>]``
dotted keys overriding the above (e.g. ``"planner.feedforward" = false``) for comparison runs.

Every table has a declared set of keys (:data:`SCHEMA`); an unknown key anywhere, variants
included, is a :class:`~cosim.errors.ScenarioError` naming the key, its table and the close names.
``parameters`` are the FMU's variables (checked against its model description when the system
opens); ``[planner]`` keys are checked against the keys the planner declares (its ``options``
attribute, see :func:`check_keys`). Paths (``fmu``, ``csv``) are relative to the scenario file's
folder; a missing file is an error naming it.
"""

import copy
import difflib
import tomllib
from dataclasses import dataclass
from pathlib import Path

from cosim.errors import ScenarioError
from cosim.scenario_schema import TABLES, check_table, cross_check

__all__ = ["Scenario", "load_scenario", "scenario_names", "check_keys", "validate", "SCHEMA",
           "SCENARIO_DIR", "REPO"]

REPO = Path(__file__).resolve().parents[1]
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"

#: allowed keys per table; "components.*" is every [components.<name>] (types: scenario_schema.TABLES)
SCHEMA = {pattern: tuple(spec) for pattern, spec in TABLES.items()}
_PATH_KEYS = (("components", "fmu"), ("tables", "csv"))


def check_keys(table, allowed, where, origin):
    """Refuse a key of ``table`` not in ``allowed``.

    Parameters
    ----------
    table : dict
    allowed : iterable of str
    where : str
        The table, as the user writes it: ``[simulation]``, ``[components.plant]``.
    origin : str
        The file (and variant) for the message.

    Raises
    ------
    ScenarioError
        ``<file>: unknown key 'stpo' in [simulation]; close names: stop, step``.
    """
    allowed = list(allowed)
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=3, cutoff=0.5)
            hint = f"; close names: {', '.join(close)}" if close else f"; allowed: {', '.join(allowed)}"
            raise ScenarioError(f"{origin}: unknown key '{key}' in {where}{hint}")


def _table(settings, key, origin):
    value = settings.get(key, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"{origin}: '{key}' must be a table ([{key}]), not {type(value).__name__}")
    return value


def validate(settings, origin):
    """Check every key and value of ``settings`` (except [planner] and parameters' names) against
    the schema (:data:`cosim.scenario_schema.TABLES`), then the cross-checks."""
    check_keys(settings, SCHEMA[""], "the top level", origin)
    check_table(settings, TABLES[""], "", origin)
    for section in ("simulation", "metrics", "compare"):
        table = _table(settings, section, origin)
        check_keys(table, SCHEMA[section], f"[{section}]", origin)
        if section == "simulation":
            _check_simulation(table, origin)  # the engine's keys, with their own messages
        if section in settings:
            check_table(table, TABLES[section], f"[{section}]", origin)
    for section in ("components", "tables"):
        for name, table in _table(settings, section, origin).items():
            if not isinstance(table, dict):
                raise ScenarioError(f"{origin}: [{section}.{name}] must be a table")
            check_keys(table, SCHEMA[f"{section}.*"], f"[{section}.{name}]", origin)
            check_table(table, TABLES[f"{section}.*"], f"[{section}.{name}]", origin)
    cross_check(settings, origin)


def _check_simulation(sim, origin):
    """``engine`` is 'native' or 'python'; ``output_interval`` a whole number >= 1."""
    if sim.get("engine", "native") not in ("native", "python"):
        raise ScenarioError(f"{origin}: [simulation] engine = {sim['engine']!r}: use 'native' (the C "
                            "stepping loop) or 'python'")
    m = sim.get("output_interval", 1)
    if isinstance(m, bool) or not isinstance(m, int) or m < 1:
        raise ScenarioError(f"{origin}: [simulation] output_interval = {m!r}: give a whole number of base "
                            "steps >= 1 (every m-th base step is recorded)")


def _resolve_paths(settings, folder, origin):
    """``fmu`` and ``csv`` made absolute against the scenario's folder; a missing file is named."""
    for section, key in _PATH_KEYS:
        for name, table in settings.get(section, {}).items():
            if key not in table:
                continue
            path = Path(table[key])
            path = path if path.is_absolute() else (Path(folder) / path).resolve()
            if not path.is_file():
                raise ScenarioError(f"{origin}: [{section}.{name}] {key} = '{table[key]}': no such file "
                                    f"{path} (paths are relative to the scenario's folder)")
            table[key] = str(path)


@dataclass
class Scenario:
    """A parsed scenario: its name, source file and the raw (validated) settings."""

    name: str
    path: Path
    settings: dict

    def __getitem__(self, key):
        return self.settings[key]

    def get(self, key, default=None):
        return self.settings.get(key, default)

    def variant(self, name):
        """A copy with the overrides of ``[variants.<name>]`` applied."""
        overrides = self.settings.get("variants", {}).get(name)
        if overrides is None:
            raise ScenarioError(f"{self.path}: no variant '{name}'")
        settings = copy.deepcopy(self.settings)
        settings.pop("variants", None)
        return Scenario(f"{self.name}:{name}", self.path,
                        _overridden(settings, overrides, self.path, f"{self.path} (variant '{name}')"))

    def with_overrides(self, overrides, what="command line"):
        """A copy with dotted keys (``{"simulation.stop": 3.0}``) set, checked like the file."""
        settings = _overridden(copy.deepcopy(self.settings), overrides, self.path, f"{self.path} ({what})")
        scenario = Scenario(self.name, self.path, settings)
        for name in settings.get("variants", {}):
            scenario.variant(name)
        return scenario


def _overridden(settings, overrides, path, origin):
    """``settings`` with the dotted keys of ``overrides`` set, validated, paths resolved."""
    for dotted, value in overrides.items():
        node = settings
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ScenarioError(f"{origin}: '{dotted}': {key} is not a table")
        node[leaf] = value
    validate(settings, origin)
    _resolve_paths(settings, path.parent, origin)
    return settings


def scenario_names(directory=SCENARIO_DIR):
    """Names of the scenarios shipped (file stems), sorted."""
    return sorted(p.stem for p in Path(directory).glob("*.toml"))


def load_scenario(name_or_path, directory=SCENARIO_DIR):
    """Read and check a scenario by name (``ej1_tracking``) or path.

    Raises
    ------
    ScenarioError
        Unknown name (listing the known ones), TOML syntax error (file and line), missing keys,
        an unknown key (in any table or variant), a missing fmu or csv file.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = Path(directory) / f"{name_or_path}.toml"
    if not path.is_file():
        raise ScenarioError(f"unknown scenario '{name_or_path}'; scenarios: {', '.join(scenario_names(directory))}")
    try:
        settings = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    validate(settings, path)
    _resolve_paths(settings, path.parent, path)
    scenario = Scenario(path.stem, path, settings)
    for name in settings.get("variants", {}):
        scenario.variant(name)  # every variant checked now, before anything runs
    return scenario
