"""The planner context (cosim.planner.context) and the one hold-aware sampler (cosim.planner.sampling)."""

import importlib
import sys
import textwrap

import numpy as np
import pytest

from cosim.errors import PlannerError, ScenarioError
from cosim.planner.context import Grid, PlannerContext
from cosim.planner.sampling import hold_means
from cosim.runner import load_checked_variants, plan_run, plan_scenario, planner_context, run_scenario
from cosim.scenario import Scenario, load_scenario, scenario_names
from cosim.traces.io import read_csv


# --- the sampler against closed forms ---------------------------------------------------------

def test_mean_of_sin_is_the_closed_form():
    """mean of sin(w t) over [t, t + h] = (cos w t - cos w (t + h)) / (w h)
    = sin(w (t + h/2)) sinc(w h / 2), written without cancellation. 8 nodes: the rule's error is of
    order (w h / 2)^16 / 16! = 1e-23 at w h = 0.5, so what is left is the rounding of 8 terms."""
    w, h = 5.0, 0.1
    t = np.linspace(0.0, 3.0, 31)
    exact = np.sin(w * (t + h / 2)) * np.sin(w * h / 2) / (w * h / 2)
    np.testing.assert_allclose(hold_means(lambda s: np.sin(w * s), t, h), exact, rtol=0, atol=4e-15)


def test_gauss_legendre_is_exact_up_to_degree_15_and_not_beyond():
    """The planners' profiles are polynomials of degree <= 15 on a hold: exact with 8 nodes; the
    degree-16 term shows the rule's limit, so the test can tell the two apart."""
    t, h = np.array([0.0, 0.25, 0.5]), 0.5
    for degree in range(16):
        exact = ((t + h) ** (degree + 1) - t ** (degree + 1)) / ((degree + 1) * h)
        np.testing.assert_allclose(hold_means(lambda s: s ** degree, t, h), exact, rtol=1e-14, atol=0,
                                   err_msg=f"degree {degree}")
    exact16 = ((t + h) ** 17 - t ** 17) / (17 * h)
    assert np.max(np.abs(hold_means(lambda s: s ** 16, t, h) / exact16 - 1)) > 1e-12


def test_vector_functions_and_panels():
    """A (2, N) function gives (2, len(t)); one midpoint panel per knot interval is exact for a
    piecewise-linear interpolant (the trapezoid of its samples)."""
    t = np.array([0.0, 1.0])
    means = hold_means(lambda s: np.vstack([s, 3 * s ** 2]), t, 1.0)
    np.testing.assert_allclose(means, [[0.5, 1.5], [1.0, 7.0]], rtol=1e-15)
    knots = np.linspace(0.0, 1.0, 11)
    values = np.sin(7 * knots)
    mean = hold_means(lambda s: np.interp(s, knots, values), np.array([0.0]), 1.0, nodes=1, panels=10)
    np.testing.assert_allclose(mean, [np.trapezoid(values, knots)], rtol=1e-14)
    with pytest.raises(ValueError, match="hold must be a time > 0"):
        hold_means(np.sin, t, 0.0)


# --- the grid ---------------------------------------------------------------------------------

def test_grid_starts_at_the_start_and_holds_for_the_controller_sample():
    grid = Grid(start=0.2, stop=1.0, step=1e-3, every=10)
    t = grid.times()
    assert grid.hold == pytest.approx(1e-2) and t[0] == 0.2 and len(t) == 81
    assert t[-1] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(grid.sample_starts(grid.times(base=True)[:12]), [0.2] * 10 + [0.21] * 2)


def test_a_run_from_start_0_2_is_the_run_from_0_shifted(scenario_runs, tmp_path):
    """ej1_tracking from 0.2 s to 1.7 s: the table starts at 0.2 s on the 1 ms grid and the move
    starts with the run, so the trace is the one from 0 s, 0.2 s later (to rounding: the same
    fixed-step integration at shifted times; measured 8e-15 rad, the torques 1.3e-12 N m: the
    relative times (0.2 + k h) - 0.2 differ from k h in their last bits, and the degree-9 profile's
    inverse dynamics amplify that)."""
    shifted = load_scenario("ej1_tracking").with_overrides({"simulation.start": 0.2, "simulation.stop": 1.7})
    table = plan_scenario(shifted)
    assert table["time"][0] == 0.2 and table["time"][-1] == pytest.approx(1.7, abs=1e-12)
    np.testing.assert_allclose(np.diff(table["time"]), 1e-3, rtol=1e-9)
    _, base = scenario_runs.plan("ej1_tracking")  # the session's plan and run from 0 s
    np.testing.assert_allclose(table["tau_d[1]"], base["tau_d[1]"], rtol=0, atol=1e-10)
    m0, folder = scenario_runs.get("ej1_tracking")
    m1 = run_scenario("ej1_tracking", results=tmp_path, overrides={"simulation.start": 0.2, "simulation.stop": 1.7})
    a, b = read_csv(folder / "result.csv"), read_csv(tmp_path / "ej1_tracking" / "result.csv")
    np.testing.assert_allclose(b["time"] - 0.2, a["time"], atol=1e-12)
    for signal in ("plant.q", "plant.theta"):
        np.testing.assert_allclose(b[signal], a[signal], rtol=0, atol=1e-12, err_msg=signal)
    assert m1["max_tracking_error"] == pytest.approx(m0["max_tracking_error"], rel=1e-6)
    assert m1["max_tracking_error"] < 1e-5


# --- options ----------------------------------------------------------------------------------

def _edited(name, edit):
    scenario = load_scenario(name)
    edit(scenario.settings)
    return scenario


def test_an_unknown_planner_option_is_a_named_error():
    scenario = _edited("ej1_tracking", lambda s: s["planner"].update(hold_awre=True))
    with pytest.raises(ScenarioError, match=r"ej1_tracking.toml: unknown key 'hold_awre' in \[planner\]; "
                                            r"close names: hold_aware"):
        load_checked_variants(scenario)


def test_shaping_options_are_typed():
    scenario = _edited("fl1_shaped", lambda s: s["planner"].update(shapr="zv"))
    with pytest.raises(ScenarioError, match=r"fl1_shaped.toml: unknown key 'shapr' in \[planner\]"):
        load_checked_variants(scenario)
    scenario = _edited("fl1_shaped", lambda s: s["planner"].update(modes=[1.5]))
    with pytest.raises(ScenarioError, match=r"\[planner\] modes = \[1.5\]: must be a list of integers"):
        load_checked_variants(scenario)


def test_the_context_fills_declared_defaults_and_refuses_undeclared_reads():
    context = planner_context(load_scenario("ej2_tracking"))
    assert isinstance(context, PlannerContext)
    assert context.options["smoothness"] == 4 and context.options["mode"] == "exact"
    assert context.options["theta1"] is None  # declared, no default, not given
    with pytest.raises(PlannerError, match="reads \\[planner\\] stiffness, which it does not declare"):
        context.options["stiffness"]
    with pytest.raises(TypeError):
        context.settings["components"]["plant"]["model"] = "Other"  # read-only
    with pytest.raises(TypeError):
        context.settings["planner"]["q1"][0] = 0.0
    plant = context.component("plant")
    assert context.component("plant") is plant and plant.class_name == "FlexArms.ElasticJoint.TwoLinkPlanar"


def test_a_controller_that_is_no_component_is_named():
    scenario = _edited("ej1_tracking", lambda s: s["planner"].update(controller="pd"))
    with pytest.raises(ScenarioError, match="controller = 'pd' is not a component"):
        plan_scenario(scenario)


# --- interpolation and hold_aware -------------------------------------------------------------

def _linear(settings, table="feedforward"):
    settings["tables"][table]["interpolation"] = "linear"


def test_a_hold_aware_torque_read_linear_is_refused():
    scenario = _edited("ej1_tracking", _linear)
    with pytest.raises(ScenarioError, match=r"ej1_tracking.toml: \[tables.feedforward\] interpolation = 'linear', "
                                            r"but 'feedforward.tau_d\[1\] -> controller.tau_d\[1\]' reads the "
                                            r"hold-aware column tau_d\[1\]"):
        load_checked_variants(scenario)
    scenario = _edited("fl1_rest_to_rest", _linear)  # always hold-aware: no option to turn it off
    with pytest.raises(ScenarioError, match=r"\[tables.feedforward\] interpolation = 'linear'"):
        load_checked_variants(scenario)


def test_point_samples_may_be_read_either_way():
    """hold_aware = false: point samples, held (the plain zero-order hold) or interpolated."""
    for edit in (lambda s: None, _linear):
        scenario = _edited("ej1_tracking", lambda s: (s["planner"].update(hold_aware=False), edit(s)))
        load_checked_variants(scenario)


# --- the hybrid controller's hold -------------------------------------------------------------

def test_the_hybrid_controllers_hold_comes_from_the_grid():
    """h_hold = h/2 of the controller's sample (no longer in the TOML); --step moves it along; a
    different h_hold set by hand is refused; hold_aware = false gives the continuous law."""
    base = load_scenario("hybrid_linearizing").with_overrides({"simulation.stop": 0.05})
    assert "h_hold" not in base["components"]["controller"]["parameters"]
    planned, table = plan_run(base)
    assert planned["components"]["controller"]["parameters"]["h_hold"] == pytest.approx(2.5e-5, rel=1e-15)
    np.testing.assert_allclose(table["time"][1], 5e-5)
    planned, _ = plan_run(base.with_overrides({"simulation.step": 1e-4}))
    assert planned["components"]["controller"]["parameters"]["h_hold"] == pytest.approx(5e-5, rel=1e-15)
    planned, _ = plan_run(base.with_overrides({"planner.hold_aware": False}))
    assert planned["components"]["controller"]["parameters"]["h_hold"] == 0.0
    same = base.with_overrides({"components.controller.parameters.h_hold": 2.5e-5})
    assert plan_run(same)[0]["components"]["controller"]["parameters"]["h_hold"] == 2.5e-5
    wrong = base.with_overrides({"components.controller.parameters.h_hold": 1e-5})
    with pytest.raises(ScenarioError, match=r"hybrid_linearizing.toml: \[components.controller\] parameters "
                                            r"h_hold = 1e-05, but the planner derives h_hold = 2.5e-05"):
        plan_run(wrong)
    motor_pd = base.variant("motor_pd")  # MotorPD has no h_hold: nothing set
    assert "h_hold" not in plan_run(motor_pd)[0]["components"]["controller"]["parameters"]


# --- every planner gets the context ------------------------------------------------------------

@pytest.fixture
def recorded(monkeypatch):
    """The arguments every planner function is called with."""
    import cosim.runner as runner

    calls, original = [], runner._planner_function

    def wrapped(kind, scenario):
        function = original(kind, scenario)

        def spy(*args, **kwargs):
            calls.append((args, kwargs))
            return function(*args, **kwargs)

        spy.options, spy.hold_columns = getattr(function, "options", None), getattr(function, "hold_columns", ())
        return spy

    monkeypatch.setattr(runner, "_planner_function", wrapped)
    return calls


@pytest.mark.parametrize("name", scenario_names())
def test_every_shipped_planner_gets_the_context_alone(recorded, name):
    scenario = load_scenario(name)
    if not scenario.get("planner"):
        pytest.skip(f"{name} has no planner")
    table = plan_scenario(scenario)
    (args, kwargs), = recorded
    assert len(args) == 1 and not kwargs and isinstance(args[0], PlannerContext)
    assert args[0].grid.start == scenario["simulation"].get("start", 0.0) == table["time"][0]


def test_a_user_planner_gets_the_context(tmp_path, monkeypatch):
    """The template README's example planner, as a user module."""
    (tmp_path / "my_planners.py").write_text(textwrap.dedent('''
        import numpy as np
        from cosim.planner.sampling import hold_means
        from cosim.scenario_schema import Key
        from cosim.traces.io import to_structured

        def plan(context):
            t, h = context.grid.times(), context.grid.hold
            amplitude = context.options["amplitude"]
            torque = lambda s: amplitude * np.sin(2 * np.pi * (s - context.grid.start))
            return to_structured(["time", "tau_d[1]"], [t, hold_means(torque, t, h)])

        plan.options = {"controller": Key("string", "its every sets the hold"),
                        "amplitude": Key("number", "N m", default=1.0)}
        plan.hold_columns = ("tau_d",)
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    settings = load_scenario("ej1_tracking").settings
    settings["planner"] = {"kind": "my_planners:plan", "controller": "controller", "amplitude": 2.0}
    settings["components"]["controller"]["every"] = 4
    table = plan_scenario(Scenario("mine", tmp_path / "mine.toml", settings))
    h = 4e-3
    t = np.arange(len(table)) * h
    np.testing.assert_allclose(table["time"], t, atol=1e-12)
    exact = 2.0 * np.sin(2 * np.pi * (t + h / 2)) * np.sin(np.pi * h) / (np.pi * h)  # no cancellation
    np.testing.assert_allclose(table["tau_d[1]"], exact, rtol=0, atol=1e-14)
    settings["planner"]["amplitud"] = 1.0
    with pytest.raises(ScenarioError, match="unknown key 'amplitud' in \\[planner\\]; close names: amplitude"):
        plan_scenario(Scenario("mine", tmp_path / "mine.toml", settings))
    sys.modules.pop("my_planners", None)
