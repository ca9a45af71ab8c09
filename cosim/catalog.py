"""What there is to run: the library's models, the scenarios, and an FMU's variables.

``cosim list`` prints :func:`catalog`; ``cosim info MODEL|FMU`` prints :func:`describe_fmu`.
"""

from pathlib import Path

from fmpy import read_model_description

from cosim.errors import CosimError

__all__ = ["catalog", "describe_fmu", "format_description", "variable_unit"]


def catalog(folder=None):
    """``{"models": [...], "scenarios": [...]}``: every buildable class (the shipped library's, then
    those of the added roots, MODELICAPATH and ``folder``'s own files) and every scenario (shipped,
    then the ``*.toml`` files of ``folder``)."""
    from cosim.compiler import default_models
    from cosim.compiler.library import DEFAULT_LIBRARY, added_roots, library_roots, parse_library, walk_classes
    from cosim.project import project_roots
    from cosim.scenario import scenario_names

    models = default_models()
    with added_roots(project_roots(folder) if folder else ()):
        own = [r for r in library_roots() if Path(r).resolve() != DEFAULT_LIBRARY.resolve()]
        if own:
            models += [name for name, cls in walk_classes(parse_library(own))
                       if cls.type in ("model", "block") and not cls.partial and name not in models]
    scenarios = scenario_names()
    if folder and Path(folder).resolve() != Path(scenario_names.__defaults__[0]).resolve():
        scenarios += sorted(p.name for p in Path(folder).glob("*.toml")
                            if "[simulation]" in p.read_text(errors="replace"))
    return {"models": models, "scenarios": scenarios}


def _start(var):
    return "" if var.start is None else str(var.start)


def variable_unit(var):
    """The unit of an fmpy model variable, its own or its declared type's ("" when none)."""
    return var.unit or (var.declaredType.unit if var.declaredType is not None else None) or ""


def describe_fmu(path):
    """The header facts and one row per variable of the FMU at ``path``.

    Returns
    -------
    (dict, list of dict)
        ``{fmi_version, model_name, interfaces, guid, generation_tool}`` and rows with name,
        causality, variability, type, unit, start and description.
    """
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises bare Exceptions for unreadable archives
        raise CosimError(f"{path}: not a readable FMU ({exc})") from None
    interfaces = [kind for kind, part in (("ModelExchange", md.modelExchange), ("CoSimulation", md.coSimulation))
                  if part is not None]
    header = {"fmi_version": md.fmiVersion, "model_name": md.modelName, "interfaces": interfaces,
              "guid": md.guid, "generation_tool": md.generationTool or ""}
    rows = [{"name": v.name, "causality": v.causality, "variability": v.variability, "type": v.type,
             "unit": variable_unit(v), "start": _start(v), "description": v.description or ""}
            for v in md.modelVariables]
    return header, rows


def format_description(path, header, rows):
    """The text ``cosim info`` prints: a header, then an aligned table of the variables."""
    lines = [f"{Path(path).name}: {header['model_name']} (FMI {header['fmi_version']}, "
             f"{' + '.join(header['interfaces'])}, {header['generation_tool']})"]
    keys = ("name", "causality", "variability", "type", "unit", "start", "description")
    widths = {k: max([len(k), *(len(r[k]) for r in rows)]) for k in keys[:-1]}
    lines.append("  ".join(k.ljust(widths[k]) for k in keys[:-1]) + "  description")
    for r in rows:
        lines.append("  ".join(r[k].ljust(widths[k]) for k in keys[:-1]) + "  " + r["description"])
    return "\n".join(line.rstrip() for line in lines)
