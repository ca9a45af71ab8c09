"""Where a component's FMU lives: a path given by the scenario, or the Modelica class built into
``fmus/`` (a project's own, or the repository's for a FlexArms class it already holds up to date),
and rebuilt whenever it no longer matches its source. Sits below the master's users
(runner, planners, exchange), so none of them has to import another for it."""

import sys
from pathlib import Path

from cosim.errors import ScenarioError

__all__ = ["fmu_path", "fmu_file", "model_fmu", "REPO", "FMUS"]

REPO = Path(__file__).resolve().parents[1]
FMUS = REPO / "fmus"


def fmu_path(settings, fmu_dir=FMUS, roots=None):
    """The FMU of a component: ``fmu`` (a path) or ``model`` (built into ``fmu_dir``).

    A ``model`` FMU is built when it is missing and rebuilt when it no longer matches its
    Modelica source or the compiler (:func:`cosim.compiler.provenance.staleness`), saying so on
    stderr: a stale FMU is never run.

    Parameters
    ----------
    settings : dict
        The component's scenario table (``fmu`` or ``model``).
    fmu_dir : path-like
        Folder of the built FMUs (default ``fmus/`` of the repository).
    roots : sequence of path-like, optional
        The Modelica library roots (default: :func:`cosim.compiler.library.library_roots`).

    Returns
    -------
    pathlib.Path
    """
    if "fmu" in settings:
        return fmu_file(settings, fmu_dir)
    if "model" not in settings:
        raise ScenarioError("a component needs 'model' (a Modelica class) or 'fmu' (a path)")
    return model_fmu(settings["model"], fmu_dir, roots)


def fmu_file(settings, fmu_dir=FMUS):
    """Where the component's FMU is or would be, building nothing (e.g. for plot labels): ``fmu``
    (relative to the repository) or ``fmu_dir/<modelIdentifier>.fmu`` of ``model``; None
    without either."""
    if "fmu" in settings:
        path = Path(settings["fmu"])
        return path if path.is_absolute() else REPO / path
    if "model" not in settings:
        return None
    return Path(fmu_dir) / (settings["model"].replace(".", "_") + ".fmu")


def model_fmu(class_name, fmu_dir=FMUS, roots=None):
    """``fmu_dir/<modelIdentifier>.fmu`` of ``class_name``, built or rebuilt as it needs to be."""
    from cosim.compiler import build
    from cosim.compiler.library import library_roots
    from cosim.compiler.provenance import read_record, staleness

    path = fmu_file({"model": class_name}, fmu_dir)
    shipped = None if roots else _shipped(class_name, path, library_roots())
    if shipped is not None:
        return shipped
    roots = tuple(roots or library_roots())
    if path.is_file():
        reason = staleness(path, class_name, roots, _flatten)
        if reason is None:
            return path
        print(f"rebuilding {path}: {reason}", file=sys.stderr)
    backend = (read_record(path) or {}).get("backend", "auto") if path.is_file() else "auto"
    build([class_name], out_dir=fmu_dir, roots=roots, compiler="omc" if backend == "omc" else "auto")
    return path


def _shipped(class_name, path, roots):
    """The repository's FMU of a FlexArms class for a project without one: None unless FlexArms
    comes from the shipped library alone (no other root of ``roots`` holds one) and the FMU is up to
    date with it (checked against it alone, so its build record is never rewritten)."""
    from cosim.compiler.library import DEFAULT_LIBRARY
    from cosim.compiler.provenance import staleness

    shipped = FMUS / path.name
    if path.is_file() or not class_name.startswith("FlexArms.") or not shipped.is_file():
        return None
    others = [Path(r) for r in roots if Path(r).resolve() != DEFAULT_LIBRARY.resolve()]
    if any(r.name in ("FlexArms", "FlexArms.mo") or (r / "FlexArms").exists() or (r / "FlexArms.mo").exists()
           for r in others):
        return None
    if shipped.resolve() == path.resolve():
        return None
    return shipped if staleness(shipped, class_name, (DEFAULT_LIBRARY,), _flatten) is None else None


def _flatten(class_name, roots):
    from cosim.compiler.frontend import flatten_class
    from cosim.compiler.library import parse_library

    return flatten_class(parse_library(roots), class_name)
