"""Command line.

``cosim build [MODEL ...] [--compiler auto|casadi|omc] [--platform win64]``,
``cosim plan|run|compare|bless SCENARIO``, ``cosim run --all``, ``cosim run FILE.ssp``, ``cosim regress``,
``cosim ssp export|import``, ``cosim table-fmu TABLE.csv OUT.fmu``, ``cosim list``, ``cosim info MODEL|FMU``, ``cosim sweep``.
"""

import argparse
import functools
import io
import os
import sys
import time
import traceback
from pathlib import Path

from cosim.errors import CosimError, SweepError

__all__ = ["main"]


def _build(args):
    """Build classes of the library, of --library roots, or of the current folder (a project)."""
    from cosim.compiler import build, default_models
    from cosim.compiler.library import added_roots
    from cosim.project import project_roots

    with added_roots(project_roots(Path.cwd())):
        models = args.models or default_models()
        platforms = ("linux64", *(p for p in args.platform if p != "linux64"))
        for name in models:
            start = time.perf_counter()
            (path,) = build([name], out_dir=args.out, compiler=args.compiler, platforms=platforms)
            print(f"built {path} in {time.perf_counter() - start:.2f} s")
    return 0


def _scenarios(args):
    from cosim.scenario import scenario_names

    names = scenario_names() if getattr(args, "all", False) or not args.scenario else [args.scenario]
    return names


def _plan(args):
    from cosim.compiler.library import added_roots
    from cosim.project import project_of
    from cosim.runner import load_checked, plan_scenario
    from cosim.traces.io import write_csv

    scenario = load_checked(args.scenario)
    project = project_of(scenario.path)
    with added_roots(project.library):
        table = plan_scenario(scenario, project.fmus)
    if table is None:
        print(f"{scenario.name}: no planner")
        return 0
    path = Path(args.out) if args.out else project.results / f"{scenario.name}.feedforward.csv"
    write_csv(path, table)
    print(f"wrote {path} ({len(table)} rows)")
    return 0


def _print_metrics(name, metrics):
    print(f"{name}:")
    for key, value in metrics.items():
        if key == "variants":
            for vname, vmetrics in value.items():
                _print_metrics(f"{name}:{vname}", vmetrics)
        else:
            print(f"  {key:22s} {value}")


def _incomplete(name, metrics):
    """The runs (scenario, then its variants) that did not complete, with their errors."""
    runs = [(name, metrics)] + [(f"{name}:{v}", m) for v, m in metrics.get("variants", {}).items()]
    return [(n, m.get("error", "did not complete")) for n, m in runs if not m.get("complete", False)]


def _is_ssp(name):
    from pathlib import Path

    return bool(name) and (name.endswith((".ssp", ".ssd")) or (Path(name) / "SystemStructure.ssd").is_file())


def _overrides(args, name):
    from cosim.overrides import overrides_from
    from cosim.scenario import load_scenario

    if not any(getattr(args, k, None) for k in ("set", "stop", "step")):
        return None
    return overrides_from(args.set, load_scenario(name)["components"], args.stop, args.step)


def _ssp_step(text):
    """The --step of an SSP run as a number > 0 (None: from the SSD)."""
    from cosim.overrides import parse_value

    if text is None:
        return None
    step = parse_value(text)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
        raise CosimError(f"--step {text}: a step in s, > 0")
    return float(step)


def _run(args):
    """Exit status 1 when any run (or variant) did not complete; its rows are written all the same."""
    from cosim.runner import run_scenario

    if _is_ssp(args.scenario):
        from cosim.exchange.ssp_run import run_ssp

        metrics = run_ssp(args.scenario, results=getattr(args, "results", None), step=_ssp_step(args.step))
        _print_metrics(args.scenario, metrics)
        if not metrics["complete"]:
            print(f"cosim run: {args.scenario} did not complete: {metrics.get('error')}", file=sys.stderr)
            return 1
        return 0
    status = 0
    names = _scenarios(args)
    changes = [getattr(args, k, None) for k in ("set", "stop", "step", "out")]
    if len(names) > 1 and any(changes):
        raise CosimError("--set, --stop, --step and --out apply to one scenario, not --all")
    for name in names:
        metrics = run_scenario(name, results=getattr(args, "results", None), overrides=_overrides(args, name),
                               out=getattr(args, "out", None), engine=getattr(args, "engine", None))
        _print_metrics(name, metrics)
        for run, error in _incomplete(name, metrics):
            print(f"cosim run: {run} did not complete: {error}", file=sys.stderr)
            status = 1
    return status


def _compare(args):
    from cosim.runner import compare_scenario

    status = 0
    for name in _scenarios(args):
        passed, reports = compare_scenario(name)
        for rep in reports:
            state = "pass" if rep.passed else f"FAIL (max {rep.max_outside:.3g} outside the tube)"
            print(f"{name}: {rep.name}: {state}")
        status |= 0 if passed else 1
    return status


def _regress(args):
    """Run, then compare, every scenario shipped, or every scenario file of ``args.folder``."""
    if args.folder:
        names = sorted(str(p) for p in Path(args.folder).glob("*.toml"))
        if not names:
            raise CosimError(f"{args.folder}: no scenario files (*.toml)")
        status = 0
        for name in names:
            args.scenario, args.all = name, False
            status |= _run(args) | _compare(args)
        return status
    args.all = True
    return _run(args) | _compare(args)


def _bless(args):
    from cosim.runner import bless_scenario

    print(f"blessed {bless_scenario(args.scenario)}")
    return 0


def _ssp(args):
    import warnings

    from cosim.exchange.ssp import read_ssp
    from cosim.exchange.ssp_export import export_ssp

    if args.action == "export":
        if not args.scenario:
            raise CosimError("cosim ssp export FILE.ssp SCENARIO: which scenario?")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            path = export_ssp(args.scenario, args.file)
        for w in caught:
            print(f"cosim ssp export: warning: {w.message}", file=sys.stderr)
        print(f"wrote {path}")
    else:
        system = read_ssp(args.file)
        for comp in system.components:
            print(f"component {comp.name}: {comp.source}")
        for conn in system.connections:
            print(f"connection {conn}")
    return 0


def _table_fmu(args):
    from cosim.exchange.table_fmu import build_table_fmu

    print(f"wrote {build_table_fmu(args.table, args.out, args.interpolation)}")
    return 0


def _sweep(args):
    from cosim.scenario import SCENARIO_DIR
    from cosim.sweep import SWEEP_DIR, load_sweep, run_sweep, spec_from_cli
    from cosim.sweep.spec import is_sweep_file
    from cosim.runner import RESULTS

    name = args.name
    is_sweep = (SWEEP_DIR / f"{name}.toml").is_file() or is_sweep_file(name)
    if is_sweep and args.vary:
        raise SweepError(f"{name} is a sweep file; --vary applies to a scenario")
    if is_sweep and (SCENARIO_DIR / f"{name}.toml").is_file():
        raise SweepError(f"'{name}' names both a sweep and a scenario; give the path of the one meant")
    if is_sweep:
        spec = load_sweep(name)
    else:
        spec = spec_from_cli(name, args.vary, args.samples, args.seed, args.sampling)
    out = args.out or RESULTS / "sweeps" / spec.name
    result = run_sweep(spec, out=out, workers=args.workers, scheduler=args.scheduler,
                       on_row=lambda row: print(_row_line(row), flush=True) if args.verbose else None)
    failed = sum(1 for r in result.rows if not r["complete"])
    print(f"{len(result.rows)} runs on {result.workers} workers in {result.wall_time_s:.1f} s "
          f"({failed} incomplete): wrote {result.csv}" + (f" and {result.plot}" if result.plot else ""))
    return 0


def _row_line(row):
    status = "ok" if row["complete"] else f"FAILED: {row['error']}"
    return f"  {row['method']} #{row['run']}: {status}"


REPORTS = ["cosim.reports.elastic_joint:main", "cosim.reports.flexible:table", "cosim.reports.hybrid:report",
           "cosim.reports.flexarm:report", "cosim.reports.shaping:report"]


def _report(args):
    """Print every comparison table the scenarios feed (and store each under results/)."""
    import importlib

    status = 0
    for target in REPORTS:
        module, _, func = target.partition(":")
        print()
        try:
            result = getattr(importlib.import_module(module), func)()
        except FileNotFoundError as exc:
            raise CosimError(f"{exc.filename} does not exist: run the scenarios first (cosim run --all)") from None
        status |= result if isinstance(result, int) else 0
    return status


def _table1(args):
    from cosim.analysis.table1 import main as table1_main

    return table1_main()


def _beam_data(args):
    from cosim.beam.modelica_data import write_examples

    for path in write_examples():
        print(f"wrote {path}")
    return 0


def _list(args):
    from cosim.catalog import catalog

    for kind, names in catalog(Path.cwd()).items():
        print(f"{kind}:")
        for name in names:
            print(f"  {name}")
    return 0


def _info(args):
    from cosim.catalog import describe_fmu, format_description
    from cosim.fmus import fmu_path

    from cosim.compiler.library import added_roots
    from cosim.project import project_roots

    target = args.target
    if target.endswith(".mo"):
        from cosim.compiler.library import file_class

        target = file_class(target)
    with added_roots(project_roots(Path.cwd())):  # a class of the current folder's own files
        path = Path(target) if target.endswith(".fmu") else fmu_path({"model": target}, Path.cwd() / "fmus")
    if not path.is_file():
        raise CosimError(f"{path}: no such FMU")
    print(format_description(path, *describe_fmu(path)))
    return 0


def _init(args):
    from cosim.init_project import init_project

    for path in init_project(args.folder):
        print(f"wrote {path}")
    return 0


def _scenario_doc(args):
    from cosim.scenario_doc import REFERENCE_DOC, write_scenario_reference

    print(f"wrote {write_scenario_reference(args.file or REFERENCE_DOC)}")
    return 0


def _parser():
    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show the traceback of an error")
    debug.add_argument("--library", action="append", default=argparse.SUPPRESS, metavar="DIR",
                       help="a Modelica library root (folder or .mo file), searched before MODELICAPATH "
                            "and the shipped library (repeatable)")
    parser = argparse.ArgumentParser(prog="cosim", description="FlexArm CoSim", parents=[debug])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser = functools.partial(sub.add_parser, parents=[debug])  # --debug after the command too
    build = sub.add_parser("build", help="compile Modelica classes to FMI 2.0 FMUs")
    build.add_argument("models", nargs="*", help="full class names or .mo files (default: every model of FlexArms)")
    build.add_argument("--compiler", default="auto", choices=("auto", "casadi", "omc"),
                       help="auto = the embedded pymoca + CasADi compiler")
    build.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    build.add_argument("--platform", action="append", default=[], choices=("linux64", "win64"),
                       help="add a binary for this platform besides linux64 (win64: mingw-w64 cross compiler)")
    build.set_defaults(func=_build)
    for name, func, doc in (("plan", _plan, "write results/SCENARIO.feedforward.csv"),
                            ("run", _run, "plan, co-simulate, write results and metrics (or run an SSP file)"),
                            ("compare", _compare, "compare with tests/reference (exit 1 on a difference)"),
                            ("bless", _bless, "store the latest result as the reference, on purpose")):
        cmd = sub.add_parser(name, help=doc)
        cmd.add_argument("scenario", nargs="?" if name in ("run", "compare") else None)
        if name in ("run", "compare"):
            cmd.add_argument("--all", action="store_true", help="every scenario")
        if name == "run":
            cmd.add_argument("--results", help="results root (default: results/ beside the scenario file, "
                                               "or of the repository for a shipped scenario)")
            cmd.add_argument("--set", action="append", metavar="KEY=VALUE",
                             help="COMPONENT.PARAMETER=VALUE or TABLE.KEY=VALUE (repeatable)")
            cmd.add_argument("--stop", metavar="T", help="stop time (s)")
            cmd.add_argument("--step", metavar="H", help="communication step (s); of an SSP run: its base step (default from the SSD)")
            cmd.add_argument("--engine", choices=("native", "python"),
                             help="stepping loop (default: [simulation] engine, else native where it applies)")
        if name in ("run", "plan"):
            cmd.add_argument("--out", help="write here instead of results/ (run: a folder; plan: a CSV)")
        cmd.set_defaults(func=func)
    regress = sub.add_parser("regress", help="run and compare every scenario (shipped, or of FOLDER)")
    regress.add_argument("folder", nargs="?", help="a project folder: its scenario files")
    regress.set_defaults(func=_regress, scenario=None)
    ssp = sub.add_parser("ssp", help="export a scenario as SSP 1.0 (table FMUs included), or list an .ssp")
    ssp.add_argument("action", choices=("export", "import"))
    ssp.add_argument("file", help=".ssp archive")
    ssp.add_argument("scenario", nargs="?", help="scenario to export")
    ssp.set_defaults(func=_ssp)
    tab = sub.add_parser("table-fmu", help="write a table (CSV, time first) as an FMI 2.0 Co-Simulation FMU")
    tab.add_argument("table", help="CSV file with a header, time first")
    tab.add_argument("out", help="the .fmu to write")
    tab.add_argument("--interpolation", default="linear", choices=("hold", "linear"),
                     help="as the master's tables (default linear); the last row is held after the end")
    tab.set_defaults(func=_table_fmu)
    table1 = sub.add_parser("table1", help="Table 1 of De Luca (elastic joints) recomputed from the models")
    table1.set_defaults(func=_table1)
    sweep = sub.add_parser("sweep", help="run a scenario over varied parameters on dask (one row per run)")
    sweep.add_argument("name", help="a scenario (with --vary) or a sweep of cosim/sweeps/")
    sweep.add_argument("--vary", action="append", default=[], metavar="KEY=VALUES",
                       help="plant.K=0.8x:1.2x:21 (grid), 0.8x:1.2x with --samples, a value; repeatable")
    sweep.add_argument("--samples", type=int, help="random sampling: this many runs")
    sweep.add_argument("--seed", type=int, help="seed of the random / Latin-hypercube sample")
    sweep.add_argument("--sampling", choices=("grid", "random", "lhs"), help="default: grid, random with --samples")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="a running dask scheduler (default: a LocalCluster)")
    sweep.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core)")
    sweep.add_argument("--out", help="output folder (default: results/sweeps/NAME)")
    sweep.add_argument("--verbose", action="store_true", help="print each run as it finishes")
    sweep.set_defaults(func=_sweep)
    report = sub.add_parser("report", help="print the comparison tables of the last runs")
    report.set_defaults(func=_report)
    listing = sub.add_parser("list", help="the library's models and the shipped scenarios")
    listing.set_defaults(func=_list)
    info = sub.add_parser("info", help="an FMU's variables: causality, variability, type, unit, start")
    info.add_argument("target", help="a Modelica class (built when missing) or an .fmu file")
    info.set_defaults(func=_info)
    init = sub.add_parser("init", help="write a small working project of your own (a model, a scenario, a README)")
    init.add_argument("folder", help="the project folder (created when missing)")
    init.set_defaults(func=_init)
    doc = sub.add_parser("scenario-doc", help="write the scenario reference (docs/scenarios.md) from the schema")
    doc.add_argument("file", nargs="?", help="where (default: docs/scenarios.md of the repository)")
    doc.set_defaults(func=_scenario_doc)
    beam = sub.add_parser("beam-data", help="write the paper arms' modal data as FlexArms.Examples")
    beam.set_defaults(func=_beam_data)
    return parser


def _fail(args, message, code):
    """One line on stderr (and the traceback with --debug); the exit code."""
    if getattr(args, "debug", False):
        traceback.print_exc()
    print(f"cosim {args.command}: {message}", file=sys.stderr)
    return code


def main(argv=None):
    """Entry point of the ``cosim`` console script.

    Every failure ends in one line on stderr and exit code 1 (130 on Ctrl-C); ``--debug`` adds
    the traceback.
    """
    from cosim.compiler.library import added_roots

    args = _parser().parse_args(argv)
    try:
        with added_roots(getattr(args, "library", [])):
            return args.func(args)
    except KeyboardInterrupt:
        return _fail(args, "interrupted", 130)
    except BrokenPipeError:  # the reader went away (cosim list | head): stop quietly, as SIGPIPE would
        try:  # so that the interpreter's last flush at exit does not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
            pass
        return 141
    except CosimError as exc:
        return _fail(args, f"error: {exc}", 1)
    except OSError as exc:
        return _fail(args, f"error: {exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else ""), 1)
    except Exception as exc:  # a bug, or input nothing checked: still one line
        return _fail(args, f"internal error: {type(exc).__name__}: {exc} (--debug shows the traceback)", 1)


if __name__ == "__main__":
    sys.exit(main())
