"""The scenario schema: every key of every table, with its type, range, allowed values and meaning.

One :class:`Key` per key; :data:`TABLES` lists the tables of a scenario file. :func:`check_table`
refuses a missing required key, a value of the wrong type, out of range or not among the allowed
values, naming the file, the table and the key (``ej1.toml: [simulation] step = '1ms': a number
(s), not a string``). :func:`cross_check` checks what one key cannot say alone (start < stop, a
step within the run). Planners declare their ``[planner]`` keys the same way (their ``options``:
a dict of :class:`Key`); :func:`check_planner_times` holds a planner's motion within the run.
:func:`reference_markdown` writes the scenario reference (docs/scenarios.md) from all of it.
"""

import difflib
import math
from dataclasses import dataclass

from cosim.errors import ScenarioError

__all__ = ["Key", "TABLES", "TYPES", "check_table", "check_value", "cross_check", "check_planner_times",
           "reference_markdown", "ALGORITHMS", "INTERPOLATIONS", "KINDS"]

ALGORITHMS = ("gauss-seidel", "jacobi")   # cosim.master.algorithm.ALGORITHMS (a test checks they agree)
INTERPOLATIONS = ("linear", "hold")      # cosim.master.table.INTERPOLATIONS
KINDS = ("cs", "me")


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _numbers(v):
    return _number(v) or (isinstance(v, list) and len(v) > 0 and all(_number(x) for x in v))


def _strings(v):
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


def _pairs(v):
    return isinstance(v, list) and all(_strings(x) and len(x) == 2 for x in v)


def _deformations(v):
    return isinstance(v, list) and all(isinstance(x, str) or (_strings(x) and len(x) == 2) for x in v)


def _scalar(v):
    return isinstance(v, (str, bool, int, float)) or (isinstance(v, list) and all(_scalar(x) for x in v))


#: type name -> (test, what the message calls it)
TYPES = {
    "number": (_number, "a finite number"),
    "integer": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "string": (lambda v: isinstance(v, str), "a string"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "numbers": (_numbers, "a number or a list of numbers"),
    "integers": (lambda v: isinstance(v, list) and len(v) > 0 and all(isinstance(x, int) and not isinstance(x, bool)
                                                                     for x in v), "a list of integers"),
    "strings": (_strings, "a list of strings"),
    "deformations": (_deformations, "a list of signal names or [a, b] pairs of names (a - b)"),
    "end_time": (lambda v: (_number(v) and v >= 0) or v == "torque_end", "a time >= 0 (s) or 'torque_end'"),
    "table": (lambda v: isinstance(v, dict), "a table"),
    "values": (lambda v: isinstance(v, dict) and all(_scalar(x) for x in v.values()),
               "a table of numbers, booleans or strings"),
    "any": (lambda v: True, "any value"),
}


@dataclass(frozen=True)
class Key:
    """One key of a table.

    Parameters
    ----------
    type : str
        One of :data:`TYPES`.
    doc : str
        What it means (one line, for the reference), unit included.
    required : bool
    minimum : float, optional
        Smallest allowed value (of a number, or of each number of a list).
    above : bool
        ``minimum`` itself excluded (``step > 0``).
    maximum : float, optional
    choices : tuple of str, optional
        The allowed values.
    default : object, optional
        Shown in the reference only.
    """

    type: str
    doc: str
    required: bool = False
    minimum: float = None
    above: bool = False
    maximum: float = None
    choices: tuple = None
    default: object = None

    def describe(self):
        """Type and constraints in words, for the reference."""
        text = TYPES[self.type][1]
        if self.minimum is not None:
            text += f", {'>' if self.above else '>='} {self.minimum:g}"
        if self.maximum is not None:
            text += f", <= {self.maximum:g}"
        if self.choices:
            text += ": " + ", ".join(f"`{c}`" for c in self.choices)
        return text


_TIME = dict(minimum=0.0)
#: table pattern -> {key: Key}; "components.*" is every [components.<name>]
TABLES = {
    "": {
        "description": Key("string", "what the scenario shows"),
        "simulation": Key("table", "the run", required=True),
        "components": Key("table", "the FMUs, one table each", required=True),
        "tables": Key("table", "tabulated inputs (CSV or the planner's table)"),
        "connections": Key("strings", "`'a.x -> b.y'`: output x of a drives input y of b", required=True),
        "planner": Key("table", "the offline feedforward planner (its keys: below)"),
        "metrics": Key("table", "the numbers metrics.json reports"),
        "compare": Key("table", "the signals compared with the stored reference, and the tube"),
        "variants": Key("table", "`[variants.<name>]`: dotted keys overriding the above, one more run each"),
    },
    "simulation": {
        "start": Key("number", "start time (s)", default=0.0),
        "stop": Key("number", "stop time (s), > start", required=True),
        "step": Key("number", "communication step (s), at most stop - start", required=True, minimum=0.0,
                    above=True),
        "algorithm": Key("string", "coupling of the components", choices=ALGORITHMS, default="gauss-seidel"),
        "order": Key("strings", "Gauss-Seidel order of the components (default: from the connections)"),
        "engine": Key("string", "the stepping loop: native (C) or python", choices=("native", "python"),
                      default="native"),
        "output_interval": Key("integer", "record every m-th base step", minimum=1, default=1),
    },
    "components.*": {
        "model": Key("string", "Modelica class (built into fmus/ when missing); `model` or `fmu`"),
        "fmu": Key("string", "path of an FMU, relative to the scenario file; `model` or `fmu`"),
        "kind": Key("string", "cs: Co-Simulation, me: Model Exchange", choices=KINDS, default="cs"),
        "every": Key("integer", "steps of its own: once every `every` communication steps", minimum=1,
                     default=1),
        "parameters": Key("values", "start values of the FMU's variables (checked against its types)"),
        "record": Key("strings", "variables recorded besides the connected ones"),
        "tolerance": Key("number", "relative tolerance of the ME integrator", minimum=0.0, above=True),
    },
    "tables.*": {
        "csv": Key("string", "CSV file (header, time first), relative to the scenario file"),
        "planner": Key("bool", "the table is the planner's output"),
        "interpolation": Key("string", "between rows", choices=INTERPOLATIONS, default="linear"),
    },
    "metrics": {
        "y": Key("strings", "the outputs tracked", required=True),
        "y_d": Key("strings", "their desired values, one per y", required=True),
        "deformation": Key("deformations", "deformation coordinates: a signal, or [theta, q] for theta - q"),
        "torque": Key("strings", "torques whose peak is reported"),
        "T_end": Key("end_time", "end of the motion: the residual error is measured after it; "
                     "'torque_end': when the torques stop acting"),
    },
    "compare": {
        "signals": Key("strings", "the signals compared with tests/reference or references/", required=True),
        "atolx": Key("number", "tube half-width in time (s)", **_TIME),
        "atoly": Key("number", "tube half-height, absolute", **_TIME),
        "rtolx": Key("number", "tube half-width relative to the time span", **_TIME),
        "rtoly": Key("number", "tube half-height relative to the signal's range", **_TIME),
    },
}


def _show(value):
    return repr(value) if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else str(value)


def check_value(value, key, name, where, origin):
    """Refuse ``value`` of ``name`` in table ``where`` when it does not fit ``key``."""
    test, what = TYPES[key.type]
    head = f"{origin}: {where + ' ' if where else ''}{name} = {_show(value)}"
    if not test(value):
        got = {str: "a string", dict: "a table", int: "an integer", float: "a float", list: "a list",
               bool: "a boolean"}.get(type(value), type(value).__name__)
        raise ScenarioError(f"{head}: must be {what}, not {got}")
    if key.choices and value not in key.choices:
        close = difflib.get_close_matches(str(value), key.choices, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise ScenarioError(f"{head}: must be one of {', '.join(key.choices)} ({key.doc}){hint}")
    numbers = value if isinstance(value, list) and key.type in ("numbers", "integers") else [value]
    for x in numbers if key.type in ("number", "integer", "numbers", "integers") else ():
        if key.minimum is not None and (x <= key.minimum if key.above else x < key.minimum):
            raise ScenarioError(f"{head}: must be {'>' if key.above else '>='} {key.minimum:g}")
        if key.maximum is not None and x > key.maximum:
            raise ScenarioError(f"{head}: must be <= {key.maximum:g}")


def check_table(table, spec, where, origin):
    """Every value of ``table`` checked against ``spec`` ({key: Key}); required keys present."""
    for name, key in spec.items():
        if name in table:
            check_value(table[name], key, name, where, origin)
        elif key.required:
            raise ScenarioError(f"{origin}: {where or 'the scenario'} needs '{name}' ({key.doc})")


def cross_check(settings, origin):
    """What one key cannot say alone: start < stop, a step within the run, a model or an fmu."""
    sim = settings["simulation"]
    start, stop, step = sim.get("start", 0.0), sim["stop"], sim["step"]
    if not stop > start:
        raise ScenarioError(f"{origin}: [simulation] stop = {stop} must be after start = {start}")
    if step > stop - start:
        raise ScenarioError(f"{origin}: [simulation] step = {step} is longer than the run "
                            f"(stop - start = {stop - start:g} s)")
    for name, comp in settings["components"].items():
        if ("model" in comp) == ("fmu" in comp):
            raise ScenarioError(f"{origin}: [components.{name}] needs one of 'model' (a Modelica class) "
                                "or 'fmu' (a path)")
    metrics = settings.get("metrics", {})
    if len(metrics.get("y", [])) != len(metrics.get("y_d", [])):
        raise ScenarioError(f"{origin}: [metrics] y has {len(metrics['y'])} signals, y_d "
                            f"{len(metrics['y_d'])}: one desired value per output")
    for name, table in settings.get("tables", {}).items():
        if ("csv" in table) == bool(table.get("planner", False)):
            raise ScenarioError(f"{origin}: [tables.{name}] needs either csv = 'file.csv' or planner = true")


def check_planner_times(planner, options, settings, origin):
    """A planner's motion ends by [simulation] stop.

    Keys named ``T`` or ``t_f`` (motion durations) must fit in the run after ``t0`` (when the
    planner has one): ``t0 + T <= stop``. A motion cut off by the end of the run is not the task.
    """
    stop = settings["simulation"]["stop"]
    t0 = planner.get("t0", settings["simulation"].get("start", 0.0))
    t0 = t0 if _number(t0) else 0.0
    for name in ("T", "t_f"):
        if name in options and _number(planner.get(name)) and t0 + planner[name] > stop + 1e-12:
            offset = f"t0 + {name} = {t0 + planner[name]:g} s" if t0 else f"the motion ends at {planner[name]:g} s"
            raise ScenarioError(f"{origin}: [planner] {name} = {planner[name]}: {offset}, after "
                                f"[simulation] stop = {stop}")


def _rows(spec):
    lines = ["| key | type | required | default | meaning |", "|---|---|---|---|---|"]
    for name, key in spec.items():
        default = "" if key.default is None else f"`{_show(key.default)}`"
        lines.append(f"| `{name}` | {key.describe()} | {'yes' if key.required else ''} | {default} | {key.doc} |")
    return lines


def reference_markdown(planners):
    """The scenario reference (docs/scenarios.md).

    Parameters
    ----------
    planners : dict
        ``{kind: options}`` of the built-in planners (options: a dict of :class:`Key`).
    """
    titles = {"": "Top level", "components.*": "[components.NAME]", "tables.*": "[tables.NAME]"}
    out = ["# Scenario files", "",
           "Generated from the schema (`cosim/scenario_schema.py`) by `cosim scenario-doc`;",
           "a test checks that this file is up to date.", "",
           "A scenario is a TOML file. Every key is checked when it is read: an unknown key, a missing",
           "required key, a value of the wrong type, out of range or not among the allowed values is an",
           "error naming the file, the table and the key. Paths are relative to the scenario file.",
           "Also checked: start < stop, step <= stop - start, one of `model` or `fmu` per component,",
           "one of `csv` or `planner = true` per table, and a planner's motion (`t0 + T`, `t0 + t_f`)",
           "ending by `stop`. Component `parameters` are checked against the FMU's variable types when",
           "the system opens.", ""]
    for pattern, spec in TABLES.items():
        out += [f"## {titles.get(pattern, f'[{pattern}]')}", "", *_rows(spec), ""]
    out += ["## [planner]", "", "`kind` (required): a built-in planner below, or `'package.module:function'`",
            "(a function `plan(context) -> table`, the context a `cosim.planner.context.PlannerContext`;",
            "its `options` attribute declares its keys: an undeclared key is an error naming it, and the",
            "defaults below are filled in; its `hold_columns` names the columns that are means over each",
            "controller sample, which must be read through a table with `interpolation = \"hold\"`).", ""]
    for kind, options in planners.items():
        out += [f"### kind = `{kind}`", "", *_rows(options), ""]
    return "\n".join(out).rstrip() + "\n"
