"""The runs of a sweep: the sample points, the nominal values of the varied keys (checked
against the scenario and the FMUs), and per run the planner overrides and the plant's model error."""

import itertools

import numpy as np
from fmpy import read_model_description

from cosim.errors import SweepError
from cosim.scenario import load_scenario
from cosim.sweep.spec import Run

__all__ = ["sample_points", "nominal_values", "method_scenario", "plan_runs"]


def sample_points(spec):
    """The varied values of every run: a list of {axis name: value as given (absolute or factor)}."""
    if spec.sampling == "grid":
        return [dict(zip([a.name for a in spec.axes], combo))
                for combo in itertools.product(*[a.values for a in spec.axes])]
    rng = np.random.default_rng(spec.seed)
    d = len(spec.axes)
    if spec.sampling == "random":
        unit = rng.random((spec.samples, d))
    else:
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=d, seed=rng).random(spec.samples)
    lo, hi = np.array([a.bounds for a in spec.axes]).T
    return [dict(zip([a.name for a in spec.axes], map(float, lo + u * (hi - lo)))) for u in unit]


def nominal_values(scenario, key, fmu_dir):
    """The nominal value(s) of a dotted key: {FMI variable name or option: value}, checked.

    ``planner.<option>``: the scenario's option (must be present and numeric). ``<component>.<p>``:
    a parameter of the component's FMU (array parameters give all their elements).
    """
    from cosim.fmus import fmu_path

    head, _, name = key.partition(".")
    if not name:
        raise SweepError(f"unknown key '{key}': expected component.parameter or planner.option")
    if head == "planner":
        options = scenario.get("planner") or {}
        if name not in options:
            raise SweepError(f"unknown key '{key}': scenario {scenario.name} has no [planner] option '{name}' "
                             f"(options: {', '.join(options) or 'none'})")
        return {name: _number(options[name], key)}
    components = scenario["components"]
    if head not in components:
        raise SweepError(f"unknown key '{key}': scenario {scenario.name} has no component '{head}' "
                         f"(components: {', '.join(components)}; or planner.option)")
    md = read_model_description(str(fmu_path(components[head], fmu_dir)))
    variables = {v.name: v for v in md.modelVariables}
    chosen = [v for n, v in variables.items() if n == name or n.startswith(name + "[")]
    if not chosen:
        raise SweepError(f"unknown key '{key}': {md.modelName} has no variable '{name}'")
    wrong = [v for v in chosen if v.causality != "parameter" or v.type != "Real"]
    if wrong:
        v = wrong[0]
        raise SweepError(f"key '{key}' is not a parameter: {v.name} of {md.modelName} is a {v.type} "
                         f"{v.causality} (only Real parameters can vary)")
    given = _expanded(components[head].get("parameters", {}))
    return {v.name: _number(given.get(v.name, v.start), key) for v in chosen}


def _expanded(parameters):
    """Scenario parameters with list values (``omega = [...]``) spread to ``omega[1]``, ..."""
    out = {}
    for name, value in parameters.items():
        if isinstance(value, (list, tuple)):
            out.update({f"{name}[{i + 1}]": v for i, v in enumerate(value)})
        else:
            out[name] = value
    return out


def _number(value, key):
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise SweepError(f"key '{key}': its nominal value {value!r} is not a number") from None
    return out


def method_scenario(method):
    """The scenario of a method with its variant and overrides applied, and those dotted keys."""
    base = load_scenario(method.scenario)
    dotted = {}
    if method.variant is not None:
        variants = base.get("variants", {})
        if method.variant not in variants:
            raise SweepError(f"method '{method.name}': scenario {base.name} has no variant '{method.variant}' "
                             f"(variants: {', '.join(variants) or 'none'})")
        dotted.update(variants[method.variant])
    dotted.update(method.overrides)
    base.settings.setdefault("variants", {})["_sweep"] = dotted
    return base.variant("_sweep"), dotted


def _assign(axis, nominal, key, value, exponent):
    """Dotted key -> value for one key of an axis at one point."""
    head, _, name = key.partition(".")
    prefix = "planner." if head == "planner" else f"components.{head}.parameters."
    if axis.relative:
        return {prefix + n: float(v * value ** exponent) for n, v in nominal.items()}
    if len(nominal) != 1:
        raise SweepError(f"key '{key}' is an array of {len(nominal)} elements: vary it by a factor (0.9x) "
                         f"or name one element ({next(iter(nominal))})")
    return {prefix + next(iter(nominal)): float(value)}


def plan_runs(spec, fmu_dir):
    """Every run of the sweep, method by method, checked before anything runs.

    Raises
    ------
    SweepError
        Unknown key or variant, a key that is not a parameter, an array given one absolute value.
    """
    points = sample_points(spec)
    runs = []
    for method in spec.methods:
        scenario, dotted = method_scenario(method)
        nominal = {key: nominal_values(scenario, key, fmu_dir) for a in spec.axes for key in a.scale}
        t0 = float((scenario.get("planner") or {}).get("t0", 0.0))
        for index, point in enumerate(points):
            overrides, model_error, columns = dict(dotted), {}, {}
            for axis in spec.axes:
                value = point[axis.name]
                for key, exponent in axis.scale.items():
                    target = overrides if key.startswith("planner.") else model_error
                    target.update(_assign(axis, nominal[key], key, value, exponent))
                columns[axis.name] = _column_value(axis, nominal, value)
            runs.append(Run(method.name, index, columns, overrides, model_error, method.scenario, t0))
    return runs


def _column_value(axis, nominal, value):
    """What the column holds: the absolute value of a scalar key, else the factor."""
    (key,) = axis.scale if len(axis.scale) == 1 else (None,)
    if key is None or not axis.relative or len(nominal[key]) != 1 or axis.scale[key] != 1.0:
        return float(value)
    return float(next(iter(nominal[key].values())) * value)
