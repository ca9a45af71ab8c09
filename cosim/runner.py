"""Scenario runs: plan, co-simulate, write results and metrics; compare with the reference; bless.

Files: ``results/<name>/{feedforward.csv, result.csv, result.mat, metrics.json, compare.png}``
and ``tests/reference/<name>.csv`` (compared signals only, written by :func:`bless` alone).
"""

import copy
import json
import math
from pathlib import Path

from cosim.compiler.library import added_roots
from cosim.errors import PlannerError, ScenarioError, WiringError
from cosim.fmus import FMUS, fmu_file, fmu_path
from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.master.table import TableSource
from cosim.planner.context import Plan, build_context, check_hold, hold_aware_of, origin_of
from cosim.project import REPOSITORY, project_of
from cosim.scenario import REPO, Scenario, check_keys, load_scenario
from cosim.scenario_schema import Key, check_planner_times, check_table
from cosim.traces.compare import compare_traces, plot_comparison
from cosim.traces.io import atomic_folder, atomic_path, read_csv, to_structured, write_csv, write_strings
from cosim.traces.metrics import compute_metrics
from cosim.traces.stream import ResultFiles

__all__ = ["load_checked", "load_checked_variants", "run_scenario", "plan_scenario", "plan_run", "planner_context",
           "compare_scenario", "bless_scenario", "RESULTS", "REFERENCES"]

BUILTIN_PLANNERS = {"elastic_joint": "cosim.planner.elastic_joint_plans:tracking",
                    "elastic_joint_motor": "cosim.planner.elastic_joint_plans:motor_trajectory",
                    "flexible_link": "cosim.planner.flexible_link:plan",
                    "kwon_book": "cosim.planner.kwon_book:plan",
                    "hybrid_planar": "cosim.analysis.hybrid_planner:plan",
                    "end_effector": "cosim.planner.end_effector_plans:plan",
                    "shaped": "cosim.planner.shaping:rigid",
                    "shaped_step": "cosim.planner.shaping:step"}
PLANNER_KIND = Key("string", "a built-in planner or 'package.module:function'", required=True)
RESULTS = REPOSITORY.results
REFERENCES = REPOSITORY.references


def _planner_function(kind, scenario):
    """The planner named by ``[planner] kind``: a built-in name or ``'package.module:function'``."""
    import importlib

    target = BUILTIN_PLANNERS.get(kind, kind)
    module_name, _, func_name = target.partition(":")
    try:
        return getattr(importlib.import_module(module_name), func_name)
    except (ImportError, AttributeError, ValueError):
        raise PlannerError(f"{scenario.path}: unknown planner kind '{kind}' (built in: "
                           f"{', '.join(BUILTIN_PLANNERS)}, or 'module:function')") from None


def check_planner_keys(scenario):
    """Refuse a [planner] key the planner does not declare (its ``options``; none declared: open),
    a value that does not fit its declared :class:`~cosim.scenario_schema.Key`, a motion past stop,
    and a hold-aware column read through a linear table (:func:`~cosim.planner.context.check_hold`)."""
    planner = scenario.get("planner")
    if not planner:
        return
    origin = origin_of(scenario.name, scenario.path)
    check_table(planner, {"kind": PLANNER_KIND}, "[planner]", origin)
    function = _planner_function(planner.get("kind"), scenario)
    options = getattr(function, "options", None)
    if options is not None:
        check_keys(planner, ("kind",) + tuple(options), "[planner]", origin)
    if isinstance(options, dict):
        check_table(planner, options, "[planner]", origin)
        check_planner_times(planner, options, scenario.settings, origin)
    check_hold(scenario.settings, getattr(function, "hold_columns", ()), hold_aware_of(planner, options), origin)


def load_checked(name):
    """:func:`~cosim.scenario.load_scenario`, then every variant's planner keys and values checked."""
    return load_checked_variants(load_scenario(name))


def load_checked_variants(scenario):
    """Check the planner keys and values of ``scenario`` and of each of its variants; return it."""
    for checked in [scenario] + [scenario.variant(v) for v in scenario.get("variants", {})]:
        check_planner_keys(checked)
    return scenario


def planner_context(scenario, fmu_dir=FMUS):
    """The :class:`~cosim.planner.context.PlannerContext` of the scenario's planner, its keys
    checked first (:func:`check_planner_keys`)."""
    check_planner_keys(scenario)
    function = _planner_function(scenario["planner"].get("kind"), scenario)
    return build_context(scenario, fmu_dir, function)


def plan_scenario(scenario, fmu_dir=FMUS):
    """The feedforward table of the scenario's planner (None when it has none): :func:`plan_run`'s
    table."""
    return plan_run(scenario, fmu_dir)[1]


def plan_run(scenario, fmu_dir=FMUS):
    """Run the scenario's planner: ``(scenario, table)``, the scenario with the start values the
    planner fixes set on its components (a :class:`~cosim.planner.context.Plan`'s ``parameters``,
    e.g. a controller's hold), and the table (None when there is no planner).

    A planner is a function ``plan(context) -> structured array`` (``time`` first) or
    ``-> Plan``; the context (:class:`~cosim.planner.context.PlannerContext`) is built here, once.
    """
    planner = scenario.get("planner")
    if not planner:
        return scenario, None
    function = _planner_function(planner.get("kind"), scenario)
    result = function(planner_context(scenario, fmu_dir))
    if isinstance(result, Plan):
        return _with_planned_parameters(scenario, result.parameters), result.table
    return scenario, result


def _with_planned_parameters(scenario, parameters):
    """The scenario with the planner's ``{component: {name: value}}`` set; a value the user set
    differently is a ScenarioError naming the file, the component and the parameter."""
    if not parameters:
        return scenario
    settings = copy.deepcopy(scenario.settings)
    for component, values in parameters.items():
        given = settings["components"][component].setdefault("parameters", {})
        for name, value in values.items():
            if name in given and not _same_value(given[name], value):
                raise ScenarioError(f"{scenario.path}: [components.{component}] parameters {name} = {given[name]}, "
                                    f"but the planner derives {name} = {value!r} from the grid: leave it out")
            given[name] = value
    return Scenario(scenario.name, scenario.path, settings)


def _system(scenario, table, fmu_dir):
    components = [Component(name=name, path=str(fmu_path(c, fmu_dir)), kind=c.get("kind", "cs"),
                            start_values=c.get("parameters", {}), every=int(c.get("every", 1)),
                            tolerance=c.get("tolerance"), record=c.get("record", []))
                  for name, c in scenario["components"].items()]
    tables = []
    for name, t in scenario.get("tables", {}).items():
        if t.get("planner"):
            if table is None:
                raise ScenarioError(f"{scenario.path}: table '{name}' comes from the planner, but there is none")
            tables.append(TableSource(name, table, t.get("interpolation", "linear"), origin="planner"))
        else:
            tables.append(TableSource(name, REPO / t["csv"], t.get("interpolation", "linear")))
    return System(components, tables, scenario["connections"], scenario["simulation"].get("order"))


def _with_overrides(scenario, overrides, what="command line"):
    """The scenario with dotted-key ``overrides`` applied and checked by the schema, without its
    variants (an overridden run is a single one)."""
    settings = {k: v for k, v in scenario.settings.items() if k != "variants"}
    return Scenario(scenario.name, scenario.path, settings).with_overrides(overrides, what)


def _same_value(given, derived):
    """A user's start value agrees with the planner's (numbers: to 1e-12 relative)."""
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (given, derived))
    return math.isclose(given, derived, rel_tol=1e-12, abs_tol=0.0) if numbers else given == derived


def _simulate(scenario, fmu_dir, folder, engine=None, model_error=None):
    """Plan and co-simulate; result.csv and result.mat are written into ``folder`` as the run goes.
    ``model_error`` (dotted keys) applies to the co-simulated system only, after planning."""
    scenario, table = plan_run(scenario, fmu_dir)
    plant = _with_overrides(scenario, model_error, "model error") if model_error else scenario
    sim = scenario["simulation"]
    files = ResultFiles(folder, keep="metrics" in scenario.settings)
    try:
        with _system(plant, table, fmu_dir) as system:
            run = simulate(system, sim.get("start", 0.0), sim["stop"], sim["step"],
                           sim.get("algorithm", "gauss-seidel"), engine=engine or sim.get("engine", "native"),
                           output_interval=sim.get("output_interval", 1), sink=files)
            held = {t.name: t.time for t in system.tables.values() if t.interpolation == "hold"}
        files.commit()
    except WiringError as exc:  # the master names the component and variable; this names the file
        raise WiringError(f"{scenario.path}: {exc}") from None
    finally:
        files.discard()
    metrics = {}
    if "metrics" in scenario.settings:
        run.data = files.data()
        try:
            metrics = compute_metrics(run.data, scenario["metrics"], run, held)
        except ScenarioError:
            if run.complete:
                raise
            metrics = {}  # the metrics need the whole run; an incomplete one still says why it stopped
    metrics["complete"] = run.complete
    if run.error:
        metrics["error"] = run.error
    metrics["engine"] = run.engine
    if run.engine_note:
        metrics["engine_note"] = f"the native engine does not apply: {run.engine_note}"
    return table, run, metrics


def _write(folder, table, run, metrics):
    """The files besides result.csv / result.mat (written by the run itself), inside the fresh folder
    of :func:`~cosim.traces.io.atomic_folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    if table is not None:
        write_csv(folder / "feedforward.csv", table)
    if run.strings:
        write_strings(folder / "strings.csv", run.strings)
    with atomic_path(folder / "metrics.json") as tmp:
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")


def run_scenario(name, results=None, fmu_dir=None, overrides=None, engine=None, model_error=None, out=None):
    """Plan, co-simulate and write ``results/<name>/``; variants go to ``results/<name>/<variant>/``.

    Everything is written into a fresh folder that replaces ``results/<name>/`` at the end
    (:func:`~cosim.traces.io.atomic_folder`): the folder always holds one run, an interrupted
    run leaves the old one whole.

    Parameters
    ----------
    name : str
        Scenario name or path.
    results, fmu_dir : path-like, optional
        Default: the scenario's project (:func:`cosim.project.project_of`).
    overrides : dict, optional
        Dotted keys applied on top of the scenario (checked by the schema; its variants are not
        run then), e.g.
        ``{"components.controller.parameters.Kp": 420.0}``.
    engine : {'native', 'python'}, optional
        Overrides ``[simulation] engine`` for the scenario and its variants.
    model_error : dict, optional
        Dotted keys applied after planning, to the co-simulated system only: the planner plans
        with the nominal model while the plant runs with these values (``cosim sweep``). Like
        ``overrides``, they make the run a single one (the scenario's variants are not run).
    out : path-like, optional
        The folder to write instead of ``results/<name>/``.

    Returns
    -------
    dict
        The metrics (with ``variants`` holding each variant's metrics).
    """
    scenario = load_checked(name)
    if overrides or model_error:
        scenario = load_checked_variants(_with_overrides(scenario, overrides or {}))
    project = project_of(scenario.path)
    folder = Path(out) if out else Path(results or project.results) / scenario.name.split(":")[0]
    fmu_dir = fmu_dir or project.fmus
    with added_roots(project.library), atomic_folder(folder) as tmp:
        table, run, metrics = _simulate(scenario, fmu_dir, tmp, engine, model_error)
        variants = {}
        for vname in scenario.get("variants", {}):
            v_table, v_run, v_metrics = _simulate(scenario.variant(vname), fmu_dir, tmp / vname, engine)
            _write(tmp / vname, v_table, v_run, v_metrics)
            variants[vname] = v_metrics
        if variants:
            metrics["variants"] = variants
        _write(tmp, table, run, metrics)
    return metrics


def _argument(scenario):
    """How the command line names ``scenario``: its name when shipped, else its file."""
    return scenario.name if project_of(scenario.path) is REPOSITORY else str(scenario.path)


def _reference_path(name, references):
    return Path(references) / f"{name}.csv"


def _signal_units(scenario, fmu_dir=FMUS):
    """``{"component.variable": unit}`` for the compared signals, from the FMUs that exist (a plot
    label: nothing is built for it, and a missing FMU just gives no units)."""
    from fmpy import read_model_description

    from cosim.catalog import variable_unit

    units = {}
    for comp, settings in scenario["components"].items():
        path = fmu_file(settings, fmu_dir)
        if path is None or not path.is_file():
            continue
        for var in read_model_description(str(path)).modelVariables:
            if variable_unit(var):
                units[f"{comp}.{var.name}"] = variable_unit(var)
    return {name: units[name] for name in scenario["compare"]["signals"] if name in units}


def compare_scenario(name, results=None, references=None, plot=True):
    """Compare ``results/<name>/result.csv`` with the stored reference; write ``compare.png``
    (unless ``plot`` is false: the comparison alone, which writes nothing).

    Returns
    -------
    (bool, list of SignalReport)
    """
    scenario = load_checked(name)
    project = project_of(scenario.path)
    results, references = results or project.results, references or project.references
    spec = scenario.get("compare")
    if not spec:
        raise ScenarioError(f"{scenario.path}: no [compare] section")
    result_file = Path(results) / scenario.name / "result.csv"
    ref_file = _reference_path(scenario.name, references)
    for path, what in ((result_file, "run it first: cosim run"), (ref_file, "bless it: cosim bless")):
        if not path.is_file():
            raise ScenarioError(f"{path} does not exist ({what} {_argument(scenario)})")
    tolerances = {k: v for k, v in spec.items() if k != "signals"}
    reports = compare_traces(read_csv(result_file), read_csv(ref_file), spec["signals"], tolerances)
    if plot:
        plot_comparison(reports, Path(results) / scenario.name / "compare.png", f"{scenario.name} vs reference",
                        units=_signal_units(scenario, project.fmus))
    return all(r.passed for r in reports), reports


def bless_scenario(name, results=None, references=None):
    """Store the compared signals of the latest result as the reference (on purpose only)."""
    scenario = load_checked(name)
    project = project_of(scenario.path)
    results, references = results or project.results, references or project.references
    if not scenario.get("compare"):
        raise ScenarioError(f"{scenario.path}: no [compare] section: nothing to bless")
    result_file = Path(results) / scenario.name / "result.csv"
    if not result_file.is_file():
        raise ScenarioError(f"{result_file} does not exist (run it first: cosim run {_argument(scenario)})")
    result = read_csv(result_file)
    signals = ["time"] + list(scenario["compare"]["signals"])
    missing = [s for s in signals if s not in result.dtype.names]
    if missing:
        raise ScenarioError(f"cannot bless {scenario.name}: the result lacks {', '.join(missing)}")
    target = _reference_path(scenario.name, references)
    write_csv(target, to_structured(signals, [result[s] for s in signals]))
    return target
