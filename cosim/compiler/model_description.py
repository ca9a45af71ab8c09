"""modelDescription.xml (FMI 2.0) from a FlatModel and the structure of its explicit form."""

import datetime
import math
import warnings
import xml.etree.ElementTree as ET

import casadi as ca

from cosim import __version__
from cosim.compiler.units import UnitSyntaxError, base_unit
from cosim.errors import UnitWarning
from cosim.generated_text import format_exact

__all__ = ["model_description_xml", "DISPLAY_UNITS", "CAPABILITIES", "ME_CAPABILITIES", "CS_CAPABILITIES"]

# display units the library uses: unit -> (display unit, factor) with display = factor * value
DISPLAY_UNITS = {"rad": ("deg", 180.0 / math.pi), "rad/s": ("deg/s", 180.0 / math.pi)}

# capability flags: each one states what the wrapper (cosim/compiler/c) does
CAPABILITIES = {
    "canNotUseMemoryManagementFunctions": "true",  # malloc/free, never the importer's callbacks
    "canGetAndSetFMUstate": "true",                 # fmu_state.c
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "true",        # m_fwd, forward-mode AD
    "canBeInstantiatedOnlyOncePerProcess": "false",  # no global state
    "needsExecutionTool": "false",
}
ME_CAPABILITIES = {"completedIntegratorStepNotNeeded": "true"}  # no events, nothing to do there
CS_CAPABILITIES = {
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "true",        # fmi2SetRealInputDerivatives, order 1
    "maxOutputDerivativeOrder": "0",
    "canRunAsynchronuously": "false",      # fmi2DoStep never returns fmi2Pending (spelling of FMI 2.0)
}

_CAUSALITY = {
    "state": ("local", "continuous", "exact"),
    "derivative": ("local", "continuous", "calculated"),
    "algebraic": ("local", "continuous", "calculated"),
    "input": ("input", "continuous", None),
    "parameter": ("parameter", "fixed", "exact"),
    "calculated_parameter": ("calculatedParameter", "fixed", "calculated"),
    "constant": ("local", "constant", "exact"),
}


def _attributes(var, calculated_start):
    causality, variability, initial = _CAUSALITY[var.kind]
    if var.output:
        causality = "output"
    if var.kind == "state" and calculated_start:
        initial = "calculated"
    attrs = {"name": var.name, "causality": causality, "variability": variability}
    if initial and not (causality == "output" and initial == "calculated"):
        attrs["initial"] = initial
    if var.description:
        attrs["description"] = var.description
    return attrs, initial


def _type_element(var, initial):
    elem = ET.Element(var.type_name)
    if var.type_name == "Real":
        if var.quantity:
            elem.set("quantity", var.quantity)
        if var.unit:
            elem.set("unit", var.unit)
        if var.display_unit and var.unit in DISPLAY_UNITS and DISPLAY_UNITS[var.unit][0] == var.display_unit:
            elem.set("displayUnit", var.display_unit)
        for key in ("min", "max"):
            value = getattr(var, key)
            if value is not None and math.isfinite(value):
                elem.set(key, format_exact(value))
    if initial in ("exact", "approx") or var.kind == "input":
        start = var.start if var.start is not None else 0.0
        elem.set("start", str(int(start)) if var.type_name == "Integer"
                 else ("true" if start else "false") if var.type_name == "Boolean" else format_exact(start))
    return elem


def _base_unit(unit, variables):
    """The BaseUnit element of a unit (SI exponents, factor); None, with a UnitWarning, when unparsable."""
    try:
        exponents, factor = base_unit(unit)
    except UnitSyntaxError as exc:
        names = ", ".join(v.name for v in variables if v.unit == unit)
        warnings.warn(f"{exc}; no BaseUnit for it (variables {names})", UnitWarning, stacklevel=4)
        return None
    attrs = {key: str(value) for key, value in exponents.items()}
    if factor != 1.0:
        attrs["factor"] = format_exact(factor)
    return ET.Element("BaseUnit", attrs)


def _unit_definitions(variables):
    units = sorted({v.unit for v in variables if v.unit})
    root = ET.Element("UnitDefinitions")
    for unit in units:
        u = ET.SubElement(root, "Unit", name=unit)
        base = _base_unit(unit, variables)
        if base is not None:
            u.append(base)
        if unit in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[unit]
            ET.SubElement(u, "DisplayUnit", name=name, factor=format_exact(factor))
    return root if units else None


def _dependencies(expr, knowns, known_index):
    """1-based indices of the knowns that an expression depends on (structurally)."""
    if knowns.numel() == 0:
        return ""
    sp = ca.jacobian_sparsity(expr, knowns)
    cols = sorted(set(sp.get_triplet()[1]))
    return " ".join(str(known_index[c]) for c in cols)


def _scalar_syms(name, n):
    return [ca.MX.sym(f"{name}{i}") for i in range(n)]


class _Indices:
    """1-based ModelVariables indices of each group (the order of FlatModel.real_variables)."""

    def __init__(self, flat):
        nx, nu, nw = len(flat.states), len(flat.inputs), len(flat.algebraics)
        self.x, self.dx, self.u = 1, 1 + nx, 1 + 2 * nx
        self.w = self.u + nu
        self.p = self.w + nw
        self.pc = self.p + len(flat.parameters)


def _structure(flat, ode):
    """ModelStructure: Outputs, Derivatives, InitialUnknowns with dependencies.

    ``ode`` is the MX function (t, x, u, p, pc, wg) -> (dx, w) of the explicit model.
    """
    idx = _Indices(flat)
    nx, nu = len(flat.states), len(flat.inputs)
    x, u = _scalar_syms("x", nx), _scalar_syms("u", nu)
    p, pc = ca.MX.sym("p", flat.p.shape), ca.MX.sym("pc", flat.pc.shape)
    dx_e, w_e = ode(0.0, ca.vertcat(*x), ca.vertcat(*u), p, pc, ca.MX.zeros(flat.w.shape))
    knowns = ca.vertcat(*x, *u)
    known_index = [idx.x + i for i in range(nx)] + [idx.u + i for i in range(nu)]
    root = ET.Element("ModelStructure")
    outputs = ET.SubElement(root, "Outputs")
    for i, v in enumerate(flat.states):
        if v.output:
            ET.SubElement(outputs, "Unknown", index=str(idx.x + i), dependencies=str(idx.x + i))
    for i, v in enumerate(flat.algebraics):
        if v.output:
            ET.SubElement(outputs, "Unknown", index=str(idx.w + i),
                          dependencies=_dependencies(w_e[i], knowns, known_index))
    ders = ET.SubElement(root, "Derivatives")
    for i in range(nx):
        ET.SubElement(ders, "Unknown", index=str(idx.dx + i),
                      dependencies=_dependencies(dx_e[i], knowns, known_index))
    if not len(outputs):
        root.remove(outputs)
    if not len(ders):
        root.remove(ders)
    _initial_unknowns(root, flat, ode, idx)
    return root


def _initial_unknowns(root, flat, ode, idx):
    """Unknowns at initialization depend on exact states, inputs and independent parameters."""
    nx, nu = len(flat.states), len(flat.inputs)
    x, u = _scalar_syms("x", nx), _scalar_syms("u", nu)
    p = _scalar_syms("p", len(flat.parameters))
    p_vec = ca.vertcat(*p) if p else ca.MX.zeros(0, 1)
    init = ca.Function("init_values", [flat.p], [flat.pc_values, flat.x_start])
    pc_e, x_start = init(p_vec)
    exact = [i for i, c in enumerate(flat.x_start_calculated) if not c]
    x_init = ca.vertcat(*[x[i] if i in exact else x_start[i] for i in range(nx)])
    dx_e, w_e = ode(0.0, x_init, ca.vertcat(*u), p_vec, pc_e, ca.MX.zeros(flat.w.shape))
    knowns = ca.vertcat(*[x[i] for i in exact], *u, *p)
    known_index = ([idx.x + i for i in exact] + [idx.u + i for i in range(nu)]
                   + [idx.p + i for i in range(len(p))])
    entries = [(idx.x + i, x_start[i]) for i in range(nx) if i not in exact]
    entries += [(idx.dx + i, dx_e[i]) for i in range(nx)]
    entries += [(idx.w + i, w_e[i]) for i, v in enumerate(flat.algebraics) if v.output]
    entries += [(idx.pc + i, pc_e[i]) for i in range(len(flat.calculated))]
    if not entries:
        return
    node = ET.SubElement(root, "InitialUnknowns")
    for index, expr in sorted(entries, key=lambda e: e[0]):
        ET.SubElement(node, "Unknown", index=str(index),
                      dependencies=_dependencies(expr, knowns, known_index))


def model_description_xml(flat, ode, guid, source_files):
    """The text of modelDescription.xml.

    Parameters
    ----------
    flat : FlatModel
    ode : casadi.Function
        (t, x, u, p, pc, wg) -> (dx, w) of the explicit model, for the dependency structure.
    guid : str
    source_files : list of str
        C files under ``sources/`` (listed for importers that build from source).
    """
    model_id = flat.model_identifier
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": flat.class_name, "guid": guid,
        "description": flat.description, "generationTool": f"FlexArm CoSim {__version__} (pymoca + CasADi)",
        "generationDateAndTime": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    me = ET.SubElement(root, "ModelExchange", {"modelIdentifier": model_id, **CAPABILITIES, **ME_CAPABILITIES})
    cs = ET.SubElement(root, "CoSimulation", {"modelIdentifier": model_id, **CAPABILITIES, **CS_CAPABILITIES})
    for parent in (me, cs):
        files = ET.SubElement(parent, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", name=name)
    units = _unit_definitions(flat.real_variables())
    if units is not None:
        root.append(units)
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", name="logStatusError", description="errors: the call failed or was not allowed")
    ET.SubElement(cats, "Category", name="logStatusDiscard",
                  description="a step or evaluation that could not be completed (fmi2Discard)")
    names = {"StartTime": "startTime", "StopTime": "stopTime", "Tolerance": "tolerance", "Interval": "stepSize"}
    experiment = {names[k]: format_exact(v) for k, v in flat.experiment.items() if k in names}
    if experiment:
        ET.SubElement(root, "DefaultExperiment", experiment)
    _model_variables(root, flat)
    root.append(_structure(flat, ode))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _model_variables(root, flat):
    mv = ET.SubElement(root, "ModelVariables")
    nx = len(flat.states)
    for vr, var in enumerate(flat.real_variables()):
        calc = var.kind == "state" and flat.x_start_calculated[vr]
        attrs, initial = _attributes(var, calc)
        sv = ET.SubElement(mv, "ScalarVariable", dict(attrs, valueReference=str(vr)))
        elem = _type_element(var, initial)
        if var.kind == "derivative":
            elem.set("derivative", str(vr - nx + 1))
        sv.append(elem)
    counters = {"Integer": 0, "Boolean": 0}
    for var in (c for c in flat.constants if c.type_name in counters):
        attrs, initial = _attributes(var, False)
        vr = counters[var.type_name]
        counters[var.type_name] = vr + 1
        sv = ET.SubElement(mv, "ScalarVariable", dict(attrs, valueReference=str(vr)))
        sv.append(_type_element(var, initial))
