"""Every scenario value checked by the one schema (cosim.scenario_schema): the file, the table and
the key named; the scenario reference in docs/ generated from it."""

import re

import pytest

from cosim.errors import ScenarioError
from cosim.runner import check_planner_keys
from cosim.scenario import SCENARIO_DIR, load_scenario, scenario_names
from cosim.scenario_doc import REFERENCE_DOC, scenario_reference
from cosim.scenario_schema import ALGORITHMS, INTERPOLATIONS

EJ1 = (SCENARIO_DIR / "ej1_tracking.toml").read_text()

# (replace this, with that, the message expected after "<file>: ")
BAD = [
    ("step = 0.001", 'step = "1ms"', "[simulation] step = '1ms': must be a finite number, not a string"),
    ("step = 0.001", "step = -0.001", "[simulation] step = -0.001: must be > 0"),
    ("step = 0.001", "step = 0", "[simulation] step = 0: must be > 0"),
    ("step = 0.001", "step = 2.0", "[simulation] step = 2.0 is longer than the run (stop - start = 1.5 s)"),
    ("stop = 1.5", "stop = 0.0", "[simulation] stop = 0.0 must be after start = 0.0"),
    ("stop = 1.5", "stop = nan", "[simulation] stop = nan: must be a finite number, not a float"),
    ('algorithm = "gauss-seidel"', 'algorithm = "gauss_seidel"',
     "[simulation] algorithm = 'gauss_seidel': must be one of gauss-seidel, jacobi (coupling of the components) "
     "(did you mean 'gauss-seidel'?)"),
    ("every = 1", "every = 0", "[components.controller] every = 0: must be >= 1"),
    ("every = 1", "every = 2.0", "[components.controller] every = 2.0: must be an integer, not a float"),
    ('model = "FlexArms.Control.MotorPD"', 'model = "FlexArms.Control.MotorPD"\nkind = "xx"',
     "[components.controller] kind = 'xx': must be one of cs, me"),
    ('model = "FlexArms.Control.MotorPD"', 'fmu = "x.fmu"\nmodel = "FlexArms.Control.MotorPD"',
     "[components.controller] needs one of 'model' (a Modelica class) or 'fmu' (a path)"),
    ("parameters = { Kp = 400.0, Kd = 40.0 }", "parameters = { Kp = { a = 1 } }",
     "[components.controller] parameters = {'Kp': {'a': 1}}: must be a table of numbers, booleans or strings"),
    ('interpolation = "hold"', 'interpolation = "spline"', "[tables.feedforward] interpolation = 'spline': "
     "must be one of linear, hold"),
    ("planner = true", "planner = 1", "[tables.feedforward] planner = 1: must be true or false, not an integer"),
    ('T_end = 1.0', 'T_end = "end"', "[metrics] T_end = 'end': must be a time >= 0 (s) or 'torque_end'"),
    ('y = ["plant.q"]', 'y = ["plant.q", "plant.theta"]', "[metrics] y has 2 signals, y_d 1"),
    ("atoly = 1e-8", "atoly = -1e-8", "[compare] atoly = -1e-08: must be >= 0"),
    ('signals = ["plant.q", "plant.theta", "controller.tau[1]"]', 'signals = "plant.q"',
     "[compare] signals = 'plant.q': must be a list of strings, not a string"),
    ('[simulation]\nstart = 0.0\n', '[simulation]\nstart = 0.0\nstop = 1.5\n', None),  # TOML error: named
    ('"planner.feedforward" = false', '"simulation.step" = "x"',
     "(variant 'no_feedforward'): [simulation] step = 'x': must be a finite number"),
]

PLANNER_BAD = [
    ("T = 1.0", 'T = "0.8"', "[planner] T = '0.8': must be a finite number, not a string"),
    ("T = 1.0", "T = 3.0", "[planner] T = 3.0: the motion ends at 3 s, after [simulation] stop = 1.5"),
    ("T = 1.0", "T = 0.0", "[planner] T = 0.0: must be > 0"),
    ("smoothness = 4", "smoothness = 4.5", "[planner] smoothness = 4.5: must be an integer, not a float"),
    ("smoothness = 4", "smoothness = 0", "[planner] smoothness = 0: must be >= 1"),
    ("q1 = 1.5707963267948966", 'q1 = ["a"]', "[planner] q1 = ['a']: must be a number or a list of numbers"),
    ("q1 = 1.5707963267948966\n", "", "[planner] needs 'q1'"),
    ("hold_aware = true", 'hold_aware = "yes"', "[planner] hold_aware = 'yes': must be true or false"),
    ('kind = "cosim.planner.elastic_joint_plans:tracking"\n', "", "[planner] needs 'kind'"),
    ("feedforward = true", 'mode = "exakt"', "[planner] mode = 'exakt': must be one of exact, reduced, rigid "
     "(inversion model) (did you mean 'exact'?)"),
]


def _scenario(tmp_path, old, new):
    assert old in EJ1
    path = tmp_path / "mine" / "ej1_tracking.toml"
    path.parent.mkdir()
    path.write_text(EJ1.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", BAD)
def test_a_bad_value_is_named_with_its_file_table_and_key(tmp_path, old, new, message):
    path = _scenario(tmp_path, old, new)
    sep = " " if message and message.startswith("(") else ": "
    expected = re.escape(f"{path}{sep}{message}") if message else re.escape(f"{path}: ") + ".*line"
    with pytest.raises(ScenarioError, match=expected):
        load_scenario(path)


@pytest.mark.parametrize("old, new, message", PLANNER_BAD)
def test_a_bad_planner_value_is_named(tmp_path, old, new, message):
    path = _scenario(tmp_path, old, new)
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: {message}")):
        check_planner_keys(load_scenario(path))


def test_every_shipped_scenario_passes_the_schema():
    for name in scenario_names():
        scenario = load_scenario(name)
        for checked in [scenario] + [scenario.variant(v) for v in scenario.get("variants", {})]:
            check_planner_keys(checked)


def test_the_schema_allows_what_the_master_runs():
    from cosim.master.algorithm import ALGORITHMS as MASTER_ALGORITHMS
    from cosim.master.table import INTERPOLATIONS as MASTER_INTERPOLATIONS

    assert tuple(ALGORITHMS) == tuple(MASTER_ALGORITHMS)
    assert set(INTERPOLATIONS) == set(MASTER_INTERPOLATIONS)


def test_the_scenario_reference_is_up_to_date():
    """docs/scenarios.md is what ``cosim scenario-doc`` writes (text, no numbers computed)."""
    assert REFERENCE_DOC.read_text() == scenario_reference(), "run: cosim scenario-doc"
    for key in ("`step`", "`every`", "`interpolation`", "kind = `flexible_link`", "`t_f`"):
        assert key in REFERENCE_DOC.read_text()
