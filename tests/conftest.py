"""Shared fixtures: FMUs built fresh from the current sources into a temporary folder."""

import warnings
from pathlib import Path

import pytest

from cosim.compiler import build, default_models
from cosim.errors import InitializationWarning, UnitWarning

TESTS = Path(__file__).resolve().parent
TEST_LIBRARY = TESTS / "modelica"


@pytest.fixture(scope="session")
def library_fmus(tmp_path_factory):
    """Every model of the FlexArms library, built by the embedded compiler: {class name: path}."""
    out = tmp_path_factory.mktemp("fmus")
    names = default_models()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InitializationWarning)
        warnings.simplefilter("always", UnitWarning)
        fmus = dict(zip(names, build(names, out_dir=out)))
    LIBRARY_WARNINGS.extend(str(w.message) for w in caught if issubclass(w.category, InitializationWarning))
    UNIT_WARNINGS.extend(str(w.message) for w in caught if issubclass(w.category, UnitWarning))
    return fmus


LIBRARY_WARNINGS = []  # InitializationWarning messages of the library build (library_fmus)
UNIT_WARNINGS = []  # UnitWarning messages of the same build (a unit without BaseUnit)


@pytest.fixture(scope="session")
def library_warnings(library_fmus):
    """The InitializationWarning messages that building the library gave."""
    return list(LIBRARY_WARNINGS)


@pytest.fixture(scope="session")
def library_unit_warnings(library_fmus):
    """The UnitWarning messages that building the library gave."""
    return list(UNIT_WARNINGS)


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """The compiler test models of tests/modelica/CompilerTests: {class name: path}."""
    out = tmp_path_factory.mktemp("test_fmus")
    names = ["CompilerTests.MassMatrix", "CompilerTests.NonlinearBlock"]
    return dict(zip(names, build(names, out_dir=out, roots=[TEST_LIBRARY / "CompilerTests"])))


@pytest.fixture(scope="session")
def one_mode_fmu(tmp_path_factory):
    """tests/modelica/ShapingTests/OneMode.mo as an FMU (the input-shaping and sweep checks)."""
    out = tmp_path_factory.mktemp("shaping_fmus")
    (path,) = build(["ShapingTests.OneMode"], out_dir=out, roots=[TEST_LIBRARY / "ShapingTests"])
    return path


ONE_MODE_SCENARIO = """
description = "shaped unit step into one mode (tests)"
connections = ["feedforward.u[1] -> plant.u"]

[simulation]
stop = {stop}
step = 0.001

[components.plant]
fmu = "{fmu}"
tolerance = 1e-10
parameters = {{ omega = 6.283185307179586, zeta = 0.0 }}

[tables.feedforward]
planner = true
interpolation = "hold"

[planner]
kind = "cosim.planner.shaping:step"
plant = "plant"
shaper = "{shaper}"
t0 = {t0}

[metrics]
y = ["plant.x"]
y_d = ["feedforward.u[1]"]
deformation = [["plant.x", "feedforward.u[1]"]]
T_end = {t_end}
"""


@pytest.fixture()
def one_mode_scenario(tmp_path, one_mode_fmu):
    """A factory: write the one-mode scenario for a shaper into tmp_path and return its path."""
    def make(shaper="zv", t_end=0.5, stop=3.0, t0=0.0, name="one_mode"):
        path = tmp_path / f"{name}.toml"
        path.write_text(ONE_MODE_SCENARIO.format(stop=stop, fmu=one_mode_fmu, shaper=shaper, t0=t0, t_end=t_end))
        return path
    return make
