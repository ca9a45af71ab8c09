"""Units (issue 17, item 6): every Real of every library FMU carries a unit, or is on the allow-list
below with its true unit and the reason; derivative units follow their states; the BaseUnit of every
unit used is checked against a table written by hand; the unit parser and the dimensional analysis
of the generated controller refuse what they must."""

import re
import xml.etree.ElementTree as ET
import zipfile

import casadi as ca
import pytest

from cosim.analysis.law_units import instruction_dimensions
from cosim.compiler.units import UnitSyntaxError, base_unit, derivative_unit
from cosim.errors import AnalysisError

# Mass-normalised modes (unit generalised mass: sum delta_i'^2 / 2 is a kinetic energy) make a modal
# amplitude m.kg(1/2). The Modelica Language Specification 3.5 and 3.6 (section "Unit Expressions":
# unit-exponent = ["+"|"-"] integer) and the FMI 2.0 BaseUnit (xs:int exponents) cannot write it;
# rational exponents ("kg(1/2)") exist only in the specification's unreleased development version
# (since 2023-11). So these quantities get no unit attribute; their descriptions give the true unit.
MODAL = "mass-normalised modal quantity: rational exponent, not expressible in Modelica 3.6 / FMI 2.0"
# Arrays of parametric size: a per-element unit needs a literal array of that size; pymoca 0.12
# evaluates no cat/fill of strings, so the generic class cannot write it (its fixed-size
# extensions do: Examples.KwonBookArm*, Control.FullStateFeedbackTwoMode).
GENERIC = "generic class: array of parametric size mixing units; its fixed-size extensions set them"

_MODAL_PINNED = [
    (r"(delta|delta_start)\[\d\]", "m.kg(1/2)", MODAL),
    (r"ddelta\[\d\]|der\(delta\[\d\]\)", "m.kg(1/2)/s", MODAL),
    (r"der\(ddelta\[\d\]\)", "m.kg(1/2)/s2", MODAL),
    (r"(dphi0|phiL)\[\d\]", "rad/(m.kg(1/2))", MODAL),
]
_J = r"[2-9]"  # a modal index of the assumed-mode arrays (index 1 is the rigid angle)
_MODAL_ASSUMED = [
    (rf"(q|q_start)\[{_J}\]", "m.kg(1/2)", MODAL),
    (rf"dq\[{_J}\]|der\(q\[{_J}\]\)", "m.kg(1/2)/s", MODAL),
    (rf"der\(dq\[{_J}\]\)", "m.kg(1/2)/s2", MODAL),
    (rf"M\[1,{_J}\]|M\[{_J},1\]", "m.kg(1/2)", MODAL),
    (rf"D\[1,{_J}\]", "m.kg(1/2)/s", MODAL),
    (rf"D\[{_J},1\]", "m.kg(1/2)/s", MODAL),
    (rf"K\[1,{_J}\]|K\[{_J},1\]", "m.kg(1/2)/s2", MODAL),
    (rf"B\[{_J}\]|C_strain_(base|mid)\[{_J}\]", "1/(m.kg(1/2))", MODAL),
    (rf"(C_joint|C_tip)\[{_J}\]", "rad/(m.kg(1/2))", MODAL),
]
ALLOWED = {
    "FlexArms.FlexibleLink.OneLinkModal": _MODAL_PINNED,
    "FlexArms.Examples.DeLucaOneLink": _MODAL_PINNED,
    "FlexArms.FlexibleLink.TwoLinkFlexForearm": _MODAL_PINNED + [
        (r"h[12]", "m.kg(1/2)", MODAL),
        (r"M\[[12],[34]\]|M\[[34],[12]\]", "m.kg(1/2)", MODAL),
        (r"c\[[34]\]", "m.kg(1/2)/s2", MODAL)],
    "FlexArms.Examples.KwonBookArm": _MODAL_ASSUMED,
    "FlexArms.Examples.KwonBookArm2": _MODAL_ASSUMED,
    "FlexArms.FlexibleLink.OneLinkAssumedModes": [
        (r"(q|dq|q_start|der\(q|der\(dq)\[1\]\)?", "rad, rad/s, rad/s2 (rigid angle)", GENERIC),
        (r"M\[1,1\]|D\[1,1\]|K\[1,1\]|(B|C_joint|C_tip|C_strain_base|C_strain_mid)\[1\]",
         "kg.m2, N.m.s/rad, N.m/rad, 1, 1, 1, 1/rad", GENERIC),
        (r"[MDK]\[2,2\]", "1, 1/s, 1/s2", GENERIC)] + _MODAL_ASSUMED,
    "FlexArms.Control.FullStateFeedback": [
        (r"(x|x_d)\[[12]\]", "rad, rad/s for the joint PD (n = 2); per plant otherwise", GENERIC),
        (r"Kx\[[12]\]", "N.m/rad, N.m.s/rad for the joint PD (n = 2)", GENERIC)],
    "FlexArms.Control.FullStateFeedbackTwoMode": [
        (r"(x|x_d)\[[23]\]", "m.kg(1/2)", MODAL), (r"(x|x_d)\[[56]\]", "m.kg(1/2)/s", MODAL),
        (r"Kx\[[23]\]", "N.m/(m.kg(1/2))", MODAL), (r"Kx\[[56]\]", "N.m.s/(m.kg(1/2))", MODAL)],
}

# BaseUnit exponents (kg, m, s, rad) of the units with derived symbols, written by hand from the SI
# definitions; units made of kg, m, s, rad only are checked by reading their exponents off the string
EXPECTED_BASE = {
    "1": {}, "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N/m": {"kg": 1, "s": -2},
}
_BASE_ONLY = re.compile(r"(kg|m|s|rad)(-?\d+)?")


def _model_description(path):
    return ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))


def _reals(md):
    for index, sv in enumerate(md.iter("ScalarVariable"), start=1):
        real = sv.find("Real")
        if real is not None:
            yield index, sv, real


def _allowed(class_name, name):
    return [entry for entry in ALLOWED.get(class_name, []) if re.fullmatch(entry[0], name)]


def test_every_real_has_a_unit_or_a_stated_reason(library_fmus):
    missing, used = [], set()
    for class_name, path in library_fmus.items():
        for _, sv, real in _reals(_model_description(path)):
            name = sv.get("name")
            entries = _allowed(class_name, name)
            if real.get("unit") and entries:
                missing.append(f"{class_name}.{name} has unit {real.get('unit')} but is on the allow-list")
            elif not real.get("unit") and not entries:
                missing.append(f"{class_name}.{name}")
            used.update((class_name, e[0]) for e in entries)
    assert missing == [], f"{len(missing)} Real variables without unit: {missing[:20]}"
    stale = [(c, e[0]) for c, entries in ALLOWED.items() for e in entries if (c, e[0]) not in used]
    assert stale == [], f"allow-list entries that match nothing: {stale}"


def _exponents(unit_element):
    base = unit_element.find("BaseUnit")
    assert base is not None, f"unit {unit_element.get('name')} has no BaseUnit"
    assert base.get("factor", "1") in ("1", "1.0") and "offset" not in base.attrib
    return {key: int(value) for key, value in base.attrib.items() if key != "factor" and int(value)}


def _expected(unit):
    if unit in EXPECTED_BASE:
        return EXPECTED_BASE[unit]
    num, _, den = unit.partition("/")
    exps = {}
    for sign, part in ((1, num), (-1, den)):
        for item in filter(None, part.split(".")):
            if item == "1":
                continue
            match = _BASE_ONLY.fullmatch(item)
            assert match, f"unit {unit!r}: add its exponents to EXPECTED_BASE after checking them"
            exps[match.group(1)] = exps.get(match.group(1), 0) + sign * int(match.group(2) or 1)
    return {k: v for k, v in exps.items() if v}


def test_base_units_are_the_si_definitions(library_fmus, library_unit_warnings):
    assert library_unit_warnings == []
    checked = set()
    for path in library_fmus.values():
        units = _model_description(path).find("UnitDefinitions")
        for unit in units.iter("Unit"):
            assert _exponents(unit) == _expected(unit.get("name")), (path.name, unit.get("name"))
            checked.add(unit.get("name"))
    assert {"N.m", "N.m.s/rad", "kg.m2", "rad/s2", "1"} <= checked and len(checked) > 30


def test_derivative_units_are_state_units_per_second(library_fmus):
    pairs = 0
    for path in library_fmus.values():
        md = _model_description(path)
        exps = {u.get("name"): _exponents(u) for u in md.find("UnitDefinitions").iter("Unit")}
        reals = {index: real for index, _, real in _reals(md)}
        for index, sv, real in _reals(md):
            if real.get("derivative") is None:
                continue
            state = reals[int(real.get("derivative"))]
            if state.get("unit") is None:
                assert real.get("unit") is None, (path.name, sv.get("name"))
                continue
            want = dict(exps[state.get("unit")])
            want["s"] = want.get("s", 0) - 1
            assert exps[real.get("unit")] == {k: v for k, v in want.items() if v}, (path.name, sv.get("name"))
            pairs += 1
    assert pairs > 60


def test_unit_strings_follow_the_modelica_3_6_grammar():
    assert base_unit("N.m.s/rad") == ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0)
    assert base_unit("J/(kg.K)") == ({"m": 2, "s": -2, "K": -1}, 1.0)
    exps, factor = base_unit("mm/s")
    assert exps == {"m": 1, "s": -1} and factor == pytest.approx(1e-3, rel=1e-15)
    for bad in ("m.kg(1/2)", "N.m/rad.s", "N m", "Nm", ""):
        with pytest.raises(UnitSyntaxError):
            base_unit(bad)
    assert [derivative_unit(u) for u in ("rad", "rad/s", "1", "N.m/rad")] == ["rad/s", "rad/s2", "1/s", "(N.m/rad)/s"]
    assert base_unit(derivative_unit("N.m/rad"))[0] == {"kg": 1, "m": 2, "s": -3, "rad": -1}


def _law(expr, *syms):
    return ca.Function("f", list(syms), [expr])


def test_dimensional_analysis_refuses_unlike_sums_and_finds_the_unknown_unit():
    x, y, z = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("z")
    with pytest.raises(AnalysisError, match="adds m to s"):
        instruction_dimensions(_law(x + y, x, y), [["m"], ["s"]])
    with pytest.raises(AnalysisError, match="adds m to 1"):
        instruction_dimensions(_law(ca.sin(x) * y, x, y), [["m"], ["s"]])
    # z has an unknown unit U: z / y + x forces U = m.s
    _, outputs, unknown = instruction_dimensions(_law(z / y + x, x, y, z), [["m"], ["s"], [("U", 0)]])
    assert unknown == (0, 1, 1) and outputs[(0, 0)] == (0, 1, 0)


def test_a_unit_outside_the_grammar_is_said_and_gets_no_base_unit():
    from cosim.compiler.flatmodel import Variable
    from cosim.compiler.model_description import _unit_definitions
    from cosim.errors import UnitWarning

    variables = [Variable(name="a", kind="parameter", unit="N.M"), Variable(name="b", kind="parameter", unit="N.m")]
    with pytest.warns(UnitWarning, match=r"unknown unit symbol 'M'.*variables a\)"):
        root = _unit_definitions(variables)
    units = {u.get("name"): u.find("BaseUnit") for u in root.iter("Unit")}
    assert units["N.M"] is None and units["N.m"].attrib == {"kg": "1", "m": "2", "s": "-2"}
