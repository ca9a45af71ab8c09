"""Export a scenario as an SSP 1.0 file that other tools run.

The ``.ssp`` holds ``SystemStructure.ssd``, the components' FMUs and one table FMU per table
(:mod:`cosim.exchange.table_fmu`) under ``resources/``. Every connection runs element to
element. Parameters travel as inline SSV parameter sets in each component's ParameterBindings:
libcosim applies those to variables of causality parameter or input, and skips any other with a
warning (start values of states, for instance), so such a start value is written but reported by
:func:`export_ssp`. The start and stop times are the DefaultExperiment; the step size and the
rates go into libcosim's annotation (``FixedStepAlgorithm baseStepSize``, ``StepSizeHint``); the
algorithm, the order and each component's kind, tolerance, rate and recorded variables into our
own (``org.flexarm.cosim``), which other tools ignore.
"""

import tempfile
import warnings
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from fmpy import read_model_description

from cosim.errors import ExchangeError
from cosim.exchange.ssp import FA_TYPE, FMU_TYPE, OSP_TYPE, q
from cosim.exchange.table_fmu import build_table_fmu
from cosim.fmus import FMUS, REPO, fmu_path
from cosim.generated_text import format_exact
from cosim.master.system import parse_connection
from cosim.runner import plan_run
from cosim.scenario import Scenario, load_scenario
from cosim.traces.io import atomic_path

__all__ = ["export_ssp", "ssd_text", "NotAppliedWarning"]

SSV_TAGS = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String", "Enumeration": "Integer"}


class NotAppliedWarning(UserWarning):
    """A start value written to the SSP that libcosim will not apply (not a parameter or input)."""


def _value_text(var_type, value):
    if var_type == "Real":
        return format_exact(value)
    if var_type == "Boolean":
        return "true" if value else "false"
    if var_type in ("Integer", "Enumeration"):
        return str(int(value))
    return str(value)


def _annotate(parent, kind, tag, attrs):
    notes = parent.find(q("ssd", "Annotations"))
    if notes is None:
        notes = ET.SubElement(parent, q("ssd", "Annotations"))
    note = ET.SubElement(notes, q("ssc", "Annotation"), type=kind)
    prefix = "osp" if kind == OSP_TYPE else "fa"
    return ET.SubElement(note, q(prefix, tag), {k: str(v) for k, v in attrs.items()})


def _connectors(parent, md, conns, name, extra_outputs=()):
    variables = {v.name: v for v in md.modelVariables}
    node = ET.SubElement(parent, q("ssd", "Connectors"))
    ins = sorted({c.target_var for c in conns if c.target == name})
    outs = sorted({c.source_var for c in conns if c.source == name} | set(extra_outputs))
    for kind, names in (("input", ins), ("output", outs)):
        for var in names:
            if var not in variables:
                raise ExchangeError(f"component '{name}' ({md.modelName}) has no variable '{var}'")
            conn = ET.SubElement(node, q("ssd", "Connector"), name=var, kind=kind)
            ET.SubElement(conn, q("ssc", variables[var].type if variables[var].type != "Enumeration" else "Integer"))


def _parameters(parent, name, md, values):
    if not values:
        return
    variables = {v.name: v for v in md.modelVariables}
    binding = ET.SubElement(ET.SubElement(parent, q("ssd", "ParameterBindings")), q("ssd", "ParameterBinding"))
    pset = ET.SubElement(ET.SubElement(binding, q("ssd", "ParameterValues")), q("ssv", "ParameterSet"),
                         version="1.0", name=name)
    params = ET.SubElement(pset, q("ssv", "Parameters"))
    for key, value in values.items():
        var = variables.get(key)
        if var is None:
            raise ExchangeError(f"component '{name}' ({md.modelName}): no variable '{key}' for the parameter value")
        if var.causality not in ("parameter", "input"):
            warnings.warn(f"{name}.{key} is {var.causality} (a start value, not a parameter): written to the "
                          "SSP, but libcosim applies parameter bindings to parameters and inputs only",
                          NotAppliedWarning, stacklevel=3)
        ET.SubElement(ET.SubElement(params, q("ssv", "Parameter"), name=key),
                      q("ssv", SSV_TAGS[var.type]), value=_value_text(var.type, value))


def _component(elements, name, settings, fmu, md, conns, step):
    comp = ET.SubElement(elements, q("ssd", "Component"), name=name, type=FMU_TYPE,
                         source=f"resources/{fmu.name}")
    record = list(settings.get("record", []))
    _connectors(comp, md, conns, name, record)
    _parameters(comp, name, md, settings.get("parameters", {}))
    every = int(settings.get("every", 1))
    if every != 1:
        _annotate(comp, OSP_TYPE, "StepSizeHint", {"value": format_exact(every * step)})
    attrs = {"kind": settings.get("kind", "cs"), "every": every}
    if settings.get("tolerance") is not None:
        attrs["tolerance"] = format_exact(settings["tolerance"])
    ours = _annotate(comp, FA_TYPE, "Component", attrs)
    for var in record:
        ET.SubElement(ours, q("fa", "Record"), variable=var)


def ssd_text(scenario, fmus, tables):
    """The SystemStructure.ssd of ``scenario``: ``fmus`` maps component -> FMU path, ``tables``
    maps table -> table FMU path (both as written under resources/)."""
    conns = [parse_connection(c) for c in scenario["connections"]]
    sim = scenario["simulation"]
    step = float(sim["step"])
    root = ET.Element(q("ssd", "SystemStructureDescription"), version="1.0", name=scenario.name)
    system = ET.SubElement(root, q("ssd", "System"), name=scenario.name)
    elements = ET.SubElement(system, q("ssd", "Elements"))
    for name, settings in scenario["components"].items():
        _component(elements, name, settings, fmus[name], read_model_description(str(fmus[name])), conns, step)
    for name, path in tables.items():
        comp = ET.SubElement(elements, q("ssd", "Component"), name=name, type=FMU_TYPE,
                             source=f"resources/tables/{path.name}")
        md = read_model_description(str(path))
        _connectors(comp, md, conns, name, [v.name for v in md.modelVariables])
    links = ET.SubElement(system, q("ssd", "Connections")) if conns else None
    for c in conns:
        ET.SubElement(links, q("ssd", "Connection"), startElement=c.source, startConnector=c.source_var,
                      endElement=c.target, endConnector=c.target_var)
    exp = ET.SubElement(root, q("ssd", "DefaultExperiment"), startTime=format_exact(sim.get("start", 0.0)),
                        stopTime=format_exact(sim["stop"]))
    algo = _annotate(exp, OSP_TYPE, "Algorithm", {})
    ET.SubElement(algo, q("osp", "FixedStepAlgorithm"), baseStepSize=format_exact(step))
    master = {"algorithm": sim.get("algorithm", "gauss-seidel")}
    if sim.get("order"):
        master["order"] = " ".join(sim["order"])
    _annotate(exp, FA_TYPE, "Master", master)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _check_table_targets(scenario, fmus):
    """Table FMUs have Real outputs only: a table column feeding another type cannot be exported."""
    tables = set(scenario.get("tables", {}))
    for c in (parse_connection(text) for text in scenario["connections"]):
        if c.source in tables and c.target in fmus:
            var = {v.name: v for v in read_model_description(str(fmus[c.target])).modelVariables}.get(c.target_var)
            if var is not None and var.type != "Real":
                raise ExchangeError(f"connection '{c}': {c.target}.{c.target_var} is {var.type}, and a table "
                                    "FMU has Real outputs only; this table cannot be exported")


def _table_fmus(scenario, planned, folder):
    """One table FMU per table of the scenario, written into ``folder``."""
    out = {}
    for name, t in scenario.get("tables", {}).items():
        if t.get("planner"):
            if planned is None:
                raise ExchangeError(f"{scenario.path}: table '{name}' comes from the planner, but there is none")
            data = planned
        else:
            data = REPO / t["csv"]
        out[name] = build_table_fmu(data, Path(folder) / f"{name}.fmu", t.get("interpolation", "linear"), name=name)
    return out


def export_ssp(scenario, path, fmu_dir=FMUS):
    """Write ``path`` (.ssp) for ``scenario`` (a name, a path or a :class:`Scenario`).

    The planner runs first (its table becomes a table FMU); the archive is written through a
    temporary file and renamed, so a failed export leaves nothing behind.

    Returns
    -------
    pathlib.Path
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    fmus = {name: fmu_path(c, fmu_dir) for name, c in scenario["components"].items()}
    by_file = {}
    for name, fmu in fmus.items():
        if by_file.setdefault(fmu.name, fmu) != fmu:
            raise ExchangeError(f"component '{name}': {fmu} and {by_file[fmu.name]} would both be "
                                f"resources/{fmu.name} in the SSP")
    _check_table_targets(scenario, fmus)
    scenario, planned = plan_run(scenario, fmu_dir)  # with the start values the planner fixes
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="cosim_ssp_") as tmp:
        tables = _table_fmus(scenario, planned, tmp)
        text = ssd_text(scenario, fmus, tables)
        with atomic_path(path) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
                zf.writestr("SystemStructure.ssd", text)
                for fmu in sorted(set(fmus.values())):
                    zf.write(fmu, f"resources/{fmu.name}")
                for fmu in tables.values():
                    zf.write(fmu, f"resources/tables/{fmu.name}")
    return path
