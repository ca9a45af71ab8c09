"""Sweep definitions: what varies, how it is sampled, which methods run, and the runs they make.

A sweep is given on the command line (``cosim sweep SCENARIO --vary plant.K=0.8x:1.2x:21``) or
as a TOML file ``cosim/sweeps/<name>.toml``::

    description = "..."
    sampling = "grid"          # grid | random | lhs (Latin hypercube); random and lhs need samples
    samples = 100
    seed = 1
    [[vary]]
    key = "plant.K"            # component.parameter or planner.option
    values = "0.8x:1.2x:41"    # start:stop:count (grid), start:stop (random, lhs), a value, or a list
    [[vary]]
    name = "stiffness"         # a factor applied to several keys: nominal * factor ** exponent
    values = "0.8x:1.2x:41"
    scale = { "plant.omega" = 0.5 }
    [methods.paper]            # optional; default: the scenario alone
    scenario = "fl1_rest_to_rest"
    variant = "pd"             # optional: a [variants.<name>] of the scenario
    overrides = { "planner.shaper" = "zv" }   # optional dotted keys

Values are absolute, or relative to the nominal value with a trailing ``x`` ("0.8x"). A
component parameter goes to the plant only (the planner plans with the nominal model); a
planner option goes to the planner. Array parameters (``plant.K``) are scaled element-wise by a
relative value; their column then holds the factor.
"""

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from cosim.errors import SweepError

__all__ = ["Axis", "Method", "Run", "SweepSpec", "parse_values", "load_sweep", "sweep_names", "spec_from_cli",
           "is_sweep_file", "SWEEP_DIR", "SAMPLINGS"]

SWEEP_DIR = Path(__file__).resolve().parents[1] / "sweeps"
SAMPLINGS = ("grid", "random", "lhs")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VALUE = re.compile(rf"^\s*({_NUMBER})\s*(x?)\s*$")


@dataclass(frozen=True)
class Axis:
    """One varied quantity: its column ``name``, ``values`` (grid) or ``bounds`` (random, lhs),
    ``relative`` (values are factors of the nominal), and ``scale``: {dotted key: exponent}."""

    name: str
    relative: bool
    scale: dict
    values: tuple = ()
    bounds: tuple = ()


@dataclass(frozen=True)
class Method:
    """A way to do the move: a scenario, optionally a variant and dotted overrides."""

    name: str
    scenario: str
    variant: str | None = None
    overrides: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Run:
    """One task: method, index, the varied values (column -> value used), and the dotted keys."""

    method: str
    index: int
    values: dict
    overrides: dict
    model_error: dict
    scenario: str
    t0: float = 0.0


@dataclass
class SweepSpec:
    """A parsed sweep (see the module docstring)."""

    name: str
    axes: list
    methods: list
    sampling: str = "grid"
    samples: int | None = None
    seed: int | None = None
    source: str = "command line"


def parse_values(text, where, sampling="grid"):
    """``(values, bounds, relative)`` of a range string, one value or a list (see module doc)."""
    is_range = isinstance(text, str) and ":" in text
    items = text.split(":") if is_range else (list(text) if isinstance(text, list) else [text])
    if not items:
        raise SweepError(f"{where}: no values given")
    parsed = [_one_value(v, where, text) for v in (items[:2] if is_range else items)]
    relative = {r for _, r in parsed}
    if len(relative) != 1:
        raise SweepError(f"{where}: '{text}' mixes relative (x) and absolute values")
    numbers = [v for v, _ in parsed]
    if is_range:
        return (*_range(items, numbers, where, text, sampling), relative.pop())
    if sampling != "grid":
        raise SweepError(f"{where}: {sampling} sampling needs a range start:stop (got '{text}')")
    return tuple(numbers), (), relative.pop()


def _one_value(item, where, text):
    if isinstance(item, (int, float)) and not isinstance(item, bool):
        return float(item), False
    match = _VALUE.match(str(item))
    if not match:
        raise SweepError(f"{where}: malformed value '{item}' in '{text}' (a number, or a factor such as 0.8x)")
    return float(match.group(1)), bool(match.group(2))


def _range(items, numbers, where, text, sampling):
    if sampling == "grid":
        if len(items) != 3:
            raise SweepError(f"{where}: malformed range '{text}': start:stop:count for a grid")
        try:
            count = int(items[2])
        except ValueError:
            raise SweepError(f"{where}: malformed range '{text}': the count '{items[2]}' is not an integer") from None
        if count < 1 or (count == 1 and numbers[0] != numbers[1]):
            raise SweepError(f"{where}: malformed range '{text}': count must be >= 2 (or 1 with start = stop)")
        return tuple(np.linspace(numbers[0], numbers[1], count)), ()
    if len(items) != 2:
        raise SweepError(f"{where}: malformed range '{text}': start:stop for {sampling} sampling")
    if not numbers[0] < numbers[1]:
        raise SweepError(f"{where}: malformed range '{text}': start must be < stop")
    return (), tuple(numbers)


def sweep_names(directory=SWEEP_DIR):
    """Names of the shipped sweeps (file stems), sorted."""
    return sorted(p.stem for p in Path(directory).glob("*.toml"))


def is_sweep_file(path):
    """True for a readable .toml file with [[vary]] (a sweep, not a scenario)."""
    path = Path(path)
    if path.suffix != ".toml" or not path.is_file():
        return False
    try:
        return "vary" in tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError:
        return False


def load_sweep(name_or_path, directory=SWEEP_DIR):
    """Read a sweep TOML (by name under cosim/sweeps/ or by path); raise SweepError naming the file."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = Path(directory) / f"{name_or_path}.toml"
    if not path.is_file():
        raise SweepError(f"unknown sweep '{name_or_path}'; sweeps: {', '.join(sweep_names(directory)) or 'none'}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: {exc}") from None
    unknown = set(data) - {"description", "sampling", "samples", "seed", "vary", "methods", "scenario"}
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    methods = [_method(path, n, m) for n, m in data.get("methods", {}).items()]
    if not methods:
        if "scenario" not in data:
            raise SweepError(f"{path}: needs 'scenario' or [methods.<name>] tables")
        methods = [Method(data["scenario"], data["scenario"])]
    vary = data.get("vary", [])
    if not isinstance(vary, list) or not vary:
        raise SweepError(f"{path}: needs at least one [[vary]] table")
    spec = SweepSpec(path.stem, [], methods, data.get("sampling", "grid"), data.get("samples"), data.get("seed"),
                     str(path))
    spec.axes = [_axis(f"{path}: [[vary]] {i + 1}", v, spec.sampling) for i, v in enumerate(vary)]
    return _checked(spec)


def _method(path, name, table):
    unknown = set(table) - {"scenario", "variant", "overrides"}
    if unknown or "scenario" not in table:
        raise SweepError(f"{path}: [methods.{name}] needs 'scenario' (and optionally variant, overrides); "
                         f"unknown: {', '.join(sorted(unknown)) or 'none'}")
    return Method(name, table["scenario"], table.get("variant"), dict(table.get("overrides", {})))


def _axis(where, table, sampling):
    unknown = set(table) - {"key", "name", "values", "scale"}
    if unknown:
        raise SweepError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    if "values" not in table or ("key" in table) == ("scale" in table):
        raise SweepError(f"{where}: needs 'values' and either 'key' or 'scale'")
    values, bounds, relative = parse_values(table["values"], where, sampling)
    if "scale" in table:
        if not relative:
            raise SweepError(f"{where}: a 'scale' axis takes factors (values such as 0.8x)")
        return Axis(table.get("name", "scale"), True, dict(table["scale"]), values, bounds)
    return Axis(table.get("name", table["key"]), relative, {table["key"]: 1.0}, values, bounds)


def spec_from_cli(scenario, vary, samples=None, seed=None, sampling=None):
    """The sweep of ``cosim sweep SCENARIO --vary KEY=VALUES ...``."""
    sampling = sampling or ("grid" if samples is None else "random")
    axes = []
    for item in vary:
        key, sep, values = item.partition("=")
        if not sep or not key.strip():
            raise SweepError(f"--vary '{item}': expected KEY=VALUES, e.g. plant.K=0.8x:1.2x:21")
        values_, bounds, relative = parse_values(values, f"--vary {key.strip()}", sampling)
        axes.append(Axis(key.strip(), relative, {key.strip(): 1.0}, values_, bounds))
    if not axes:
        raise SweepError("cosim sweep: give at least one --vary KEY=VALUES")
    name = Path(scenario).stem
    return _checked(SweepSpec(name, axes, [Method(name, scenario)], sampling, samples, seed))


def _checked(spec):
    if spec.sampling not in SAMPLINGS:
        raise SweepError(f"{spec.source}: sampling = '{spec.sampling}': one of {', '.join(SAMPLINGS)}")
    if spec.sampling != "grid" and not (isinstance(spec.samples, int) and spec.samples >= 1):
        raise SweepError(f"{spec.source}: {spec.sampling} sampling needs samples >= 1 (got {spec.samples})")
    names = [a.name for a in spec.axes]
    if len(set(names)) != len(names):
        raise SweepError(f"{spec.source}: a column is varied twice ({', '.join(names)})")
    return spec
