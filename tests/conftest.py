"""Shared fixtures: the library's FMUs (through the FMU resolver), the compiler test models built
fresh into a temporary folder, and the scenario runs shared by the session (tests/shared_runs.py)."""

import warnings
from pathlib import Path

import pytest

from cosim.compiler import build, default_models
from cosim.compiler.frontend import flatten_class
from cosim.compiler.library import parse_library
from cosim.compiler.model_description import _unit_definitions
from cosim.errors import InitializationWarning, UnitWarning
from cosim.fmus import FMUS, model_fmu

from shared_runs import ScenarioRuns

TESTS = Path(__file__).resolve().parent
TEST_LIBRARY = TESTS / "modelica"


@pytest.fixture(scope="session")
def library_fmus():
    """Every model of the FlexArms library as an FMU of fmus/: {class name: path}.

    Through the FMU resolver (:func:`cosim.fmus.model_fmu`), as the runner and the planners get
    them: an FMU is built when missing and rebuilt when it no longer matches its Modelica source
    or the compiler, so these are the current sources' FMUs, and the library is built once for
    the session (and not at all when ``make fmus`` left them up to date) instead of once more
    into a temporary folder."""
    return {name: model_fmu(name, FMUS) for name in default_models()}


@pytest.fixture(scope="session")
def _library_front_end_warnings():
    """The warnings that building every library class gives before any C is compiled, whether
    the FMUs are built now or not: flattening (InitializationWarning) and the unit definitions
    of the model description (UnitWarning, from the same call on the flattened variables)."""
    tree = parse_library()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InitializationWarning)
        warnings.simplefilter("always", UnitWarning)
        for name in default_models():
            _unit_definitions(flatten_class(tree, name).real_variables())
    return caught


@pytest.fixture(scope="session")
def library_warnings(_library_front_end_warnings):
    """The InitializationWarning messages of the library's classes."""
    return [str(w.message) for w in _library_front_end_warnings if issubclass(w.category, InitializationWarning)]


@pytest.fixture(scope="session")
def library_unit_warnings(_library_front_end_warnings):
    """The UnitWarning messages of the library's classes (a unit without BaseUnit)."""
    return [str(w.message) for w in _library_front_end_warnings if issubclass(w.category, UnitWarning)]


@pytest.fixture(scope="session")
def scenario_runs(tmp_path_factory):
    """Scenario runs and plans made once per session (:class:`shared_runs.ScenarioRuns`): tests
    that only read a run's results share it; one that writes takes ``scenario_runs.copy``. At the
    end of the session, every shared folder is checked unchanged."""
    runs = ScenarioRuns(tmp_path_factory.mktemp("shared_runs"))
    yield runs
    runs.check_all()


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """The compiler test models of tests/modelica/CompilerTests: {class name: path}."""
    out = tmp_path_factory.mktemp("test_fmus")
    names = ["CompilerTests.MassMatrix", "CompilerTests.NonlinearBlock"]
    return dict(zip(names, build(names, out_dir=out, roots=[TEST_LIBRARY / "CompilerTests"])))


@pytest.fixture(scope="session")
def blow_up_fmu(tmp_path_factory):
    """tests/modelica/CompilerTests/BlowUp.mo (x' = x^2, x(0) = 1: finite escape at t = 1, so the
    FMU fails between 0.99 and 1.02 s), built once for the master's and the runner's failure tests."""
    (path,) = build(["CompilerTests.BlowUp"], out_dir=tmp_path_factory.mktemp("blow"),
                    roots=[TEST_LIBRARY / "CompilerTests"])
    return path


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
