"""The master on FMUs of another exporter (the Modelica Association's Reference-FMUs in
../shared/reference-fmus, used in place), against fmpy's results and closed forms."""

import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from cosim.errors import FmuError, UnsupportedFmuError, WiringError
from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.master.table import TableSource

REFERENCE_FMUS = Path(__file__).resolve().parents[1].parent / "shared" / "reference-fmus"
pytestmark = pytest.mark.skipif(not (REFERENCE_FMUS / "BouncingBall.fmu").is_file(),
                                reason="../shared/reference-fmus (third-party test FMUs) is absent")
G, E, H0 = 9.81, 0.7, 1.0  # BouncingBall's g (as -9.81), e and start height


def _fmu(name):
    return str(REFERENCE_FMUS / f"{name}.fmu")


def _run(components, tables=(), connections=(), stop=3.0, step=0.01):
    with System(components, tables, connections) as system:
        run = simulate(system, 0.0, stop, step, progress=False)
        slaves = dict(system.slaves)
        events = {n: list(getattr(s, "events", [])) for n, s in slaves.items()}
    return run, events


@pytest.fixture(scope="module")
def ball_me():
    return _run([Component("ball", _fmu("BouncingBall"), kind="me", tolerance=1e-10)])


def test_bouncing_ball_me_matches_fmpy_me(ball_me):
    run, _ = ball_me
    assert run.complete
    ref = simulate_fmu(_fmu("BouncingBall"), fmi_type="ModelExchange", stop_time=3.0, output_interval=0.01,
                       relative_tolerance=1e-10, record_events=False)
    np.testing.assert_array_equal(run.data["time"], ref["time"])
    # Both integrate with CVode at relative tolerance 1e-10, but along different step sequences
    # (fmpy: to each output point, max step 0.06 s; the master: one step at a time, restarted at
    # each event), so they agree to the integration error carried through 11 bounces (measured
    # 2e-10 m and 1e-8 m/s), not to the last bit: 1e-8 of each signal's range.
    for var in ("h", "v"):
        span = np.ptp(ref[var])
        np.testing.assert_allclose(run.data[f"ball.{var}"], ref[var], rtol=0, atol=1e-8 * span)


def _closed_form_bounces(n):
    t1 = np.sqrt(2 * H0 / G)
    return t1 + np.concatenate([[0.0], np.cumsum(2 * E ** np.arange(1, n) * t1)])


def _closed_form_height(t, bounces):
    """h(t) between bounces: each flight after bounce k starts up with v_k = e^k g t1."""
    t1 = bounces[0]
    h = np.where(t < t1, H0 - G * t ** 2 / 2, 0.0)
    for k, tk in enumerate(bounces[:-1]):
        inside = (t >= tk) & (t < bounces[k + 1])
        s = t - tk
        h = np.where(inside, E ** (k + 1) * G * t1 * s - G * s ** 2 / 2, h)
    return h


def test_bouncing_ball_me_bounces_follow_the_closed_form(ball_me):
    run, events = ball_me
    state = [e for e in events["ball"] if e.kind == "state"]
    # e^k v1 < v_min = 0.1 m/s from the 11th impact on: the FMU stops the ball there (g = 0)
    assert len(state) == 11
    bounces = _closed_form_bounces(11)
    times = np.array([e.time for e in state])
    assert np.max(np.abs(times - bounces)) <= 1e-6
    t = run.data["time"]  # at rest (h = 0) after the 11th impact
    np.testing.assert_allclose(run.data["ball.h"], _closed_form_height(t, bounces), rtol=0, atol=1e-4)
    # throughout: at every output point and at each located crossing (just past it), where h is lowest
    assert run.data["ball.h"].min() >= -1e-9
    assert min(e.before[0] for e in state) >= -1e-9
    # reinit: after each impact v = -e v_before (or 0 once below v_min)
    for e in state[:10]:
        assert e.after[1] == pytest.approx(-E * e.before[1], rel=1e-12)


def test_bouncing_ball_cs_equals_fmpy_cs_exactly():
    run, _ = _run([Component("ball", _fmu("BouncingBall"), kind="cs")])
    ref = simulate_fmu(_fmu("BouncingBall"), fmi_type="CoSimulation", stop_time=3.0, step_size=0.01,
                       output_interval=0.01)
    assert run.complete
    np.testing.assert_array_equal(run.data["time"], ref["time"])
    for var in ("h", "v"):  # same binary, same communication points: bit for bit
        np.testing.assert_array_equal(run.data[f"ball.{var}"], ref[var])


@pytest.mark.parametrize("kind,fmi_type", [("me", "ModelExchange"), ("cs", "CoSimulation")])
def test_stair_counter_equals_fmpy_at_every_output_point(kind, fmi_type):
    # h = 0.3 puts time events (every 1 s) between output points; the FMU terminates at t = 9
    for step in (0.2, 0.3):
        run, events = _run([Component("stair", _fmu("Stair"), kind=kind)], stop=10.0, step=step)
        ref = simulate_fmu(_fmu("Stair"), fmi_type=fmi_type, stop_time=10.0, output_interval=step,
                           step_size=step if kind == "cs" else None, record_events=False)
        assert len(run.data) == len(ref)
        np.testing.assert_array_equal(run.data["time"], ref["time"])
        np.testing.assert_array_equal(run.data["stair.counter"], ref["counter"])
        # the counter's end (10 at t = 9) ends the run early, which the run says
        assert not run.complete
        if kind == "me":
            assert "requested terminateSimulation (time event) at t = 9" in run.error
            # time events at 1, ..., 8 s handled; the one at 9 s terminates
            times = [e.time for e in events["stair"] if e.kind == "time"]
            np.testing.assert_allclose(times, np.arange(1.0, 9.0), rtol=1e-12)
        else:
            assert "fmi2Discard from fmi2DoStep" in run.error and "fmi2Terminated = True" in run.error


def _feedthrough_table():
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.1), 12)
    k = np.arange(len(t))
    cols = {"time": t, "x": np.sin(7 * t) + 1 / 3, "xd": np.cos(3 * t) * 1e-300, "i": k * 100000 - 2**31,
            "b": (k % 2).astype(float), "e": 1.0 + (k // 3) % 2}
    data = np.zeros(len(t), dtype=[(c, float) for c in cols])
    for c, v in cols.items():
        data[c] = v
    return data


FEED = [("x", "Float64_continuous"), ("xd", "Float64_discrete"), ("i", "Int32"), ("b", "Boolean"),
        ("e", "Enumeration")]


@pytest.mark.parametrize("kind", ["cs", "me"])
def test_feedthrough_every_type_from_a_table_and_a_parameter_unchanged(kind):
    data = _feedthrough_table()
    conns = [f"tab.{c} -> ft.{v}_input" for c, v in FEED]
    conns += ["ft.String_output -> ft2.String_input", "ft.Int32_output -> ft2.Int32_input",
              "ft.Boolean_output -> ft2.Boolean_input", "ft.Enumeration_output -> ft2.Enumeration_input"]
    start = {"String_input": "héllo, \"FMI\", 2.0", "Float64_fixed_parameter": 2.5,
             "Float64_tunable_parameter": -1.25e-7}
    comps = [Component("ft", _fmu("Feedthrough"), kind=kind, start_values=start,
                       record=["Float64_fixed_parameter", "Float64_tunable_parameter"]),
             Component("ft2", _fmu("Feedthrough"), kind=kind)]
    run, _ = _run(comps, [TableSource("tab", data, "hold")], conns, stop=1.0, step=0.1)
    assert run.complete, run.error
    d = run.data
    for column, var in FEED:
        out = d[f"ft.{var}_output"]
        # the row at t_k+1 holds the output over the step [t_k, t_k+1], fed the table's value at t_k
        np.testing.assert_array_equal(out[1:], data[column][:-1])
        assert out[0] == data[column][0]
    for var in ("Int32", "Boolean", "Enumeration"):  # FMU to FMU, Gauss-Seidel: the fresh value
        np.testing.assert_array_equal(d[f"ft2.{var}_output"], d[f"ft.{var}_output"])
    assert set(d["ft.Float64_fixed_parameter"]) == {2.5}
    assert set(d["ft.Float64_tunable_parameter"]) == {-1.25e-7}
    assert run.strings == [(0.0, "ft.String_output", start["String_input"]),
                           (0.0, "ft2.String_output", start["String_input"])]


def test_integer_and_enumeration_parameters_by_value_and_item_name():
    start = {"Int32_input": -7, "Enumeration_input": "Option 2", "Boolean_input": True}
    run, _ = _run([Component("ft", _fmu("Feedthrough"), start_values=start)], stop=0.2, step=0.1)
    assert set(run.data["ft.Int32_output"]) == {-7}
    assert set(run.data["ft.Enumeration_output"]) == {2}
    assert set(run.data["ft.Boolean_output"]) == {1.0}


@pytest.mark.parametrize("value,message", [
    (1.5, "Int32_input is Integer; the value 1.5 (float) is not an Integer"),
    ("3", "Int32_input is Integer; the value '3' (str) is not an Integer"),
    (True, "Int32_input is Integer; the value True (bool) is not an Integer"),
])
def test_start_value_of_the_wrong_type_is_refused(value, message):
    with pytest.raises(WiringError, match="component 'ft' \\(Feedthrough.fmu\\): " + message.replace("(", "\\(").replace(")", "\\)")):
        System([Component("ft", _fmu("Feedthrough"), start_values={"Int32_input": value})]).open()


def test_connection_between_types_names_both_types():
    comps = [Component("a", _fmu("Feedthrough")), Component("b", _fmu("Feedthrough"))]
    with pytest.raises(WiringError) as info:
        System(comps, connections=["a.Int32_output -> b.Float64_continuous_input"]).open()
    assert str(info.value) == ("connection 'a.Int32_output -> b.Float64_continuous_input': a.Int32_output is "
                               "Integer, b.Float64_continuous_input is Real; connect variables of one type "
                               "(the master converts none)")


def test_table_feeding_integer_needs_hold_and_integral_values():
    data = _feedthrough_table()
    comps = [Component("ft", _fmu("Feedthrough"))]
    with pytest.raises(WiringError, match="the target is Integer; a table feeds it only with interpolation"):
        System(comps, [TableSource("tab", data, "linear")], ["tab.i -> ft.Int32_input"]).open()
    data["i"][3] = 0.5
    with pytest.raises(WiringError, match="needs integral values within int32; row 4 holds 0.5"):
        System(comps, [TableSource("tab", data, "hold")], ["tab.i -> ft.Int32_input"]).open()
    with pytest.raises(WiringError, match="the target is Boolean, which needs 0 or 1; row 4 holds 0.5"):
        data["b"][3] = 0.5
        System(comps, [TableSource("tab", data, "hold")], ["tab.b -> ft.Boolean_input"]).open()


def _patched_step(slave, status, after):
    real = slave.fmu.fmi2DoStep

    def step(c, t, h, flag):
        if t >= after - 1e-12:
            raise FMICallException(function="fmi2DoStep", status=status)
        return real(c, t, h, flag)

    slave.fmu.fmi2DoStep = step


@pytest.mark.parametrize("status,expect", [
    (2, "returned fmi2Discard from fmi2DoStep at t = 0.5: the FMU discarded the step (fmi2Terminated = False"),
    (5, "returned fmi2Pending from fmi2DoStep at t = 0.5: asynchronous steps are not supported"),
])
def test_discard_and_pending_stop_the_run_with_the_reason(status, expect):
    with System([Component("ball", _fmu("BouncingBall"))]) as system:
        _patched_step(system.slaves["ball"], status, 0.5)  # the FMU's answer, simulated at t = 0.5
        run = simulate(system, 0.0, 1.0, 0.1, progress=False)
    assert not run.complete and expect in run.error
    assert run.data["time"][-1] == pytest.approx(0.5) and len(run.data) == 6


def test_fixed_step_fmu_refuses_a_clipped_last_step_or_a_rate_that_does_not_divide(monkeypatch):
    with System([Component("ball", _fmu("BouncingBall"), every=2)]) as system:
        system.slaves["ball"].fixed_step = True  # as if canHandleVariableCommunicationStepSize = false
        with pytest.raises(UnsupportedFmuError, match="cannot handle a variable communication step size.*"
                           "a last step of 0.05 s instead of 0.1 s"):
            simulate(system, 0.0, 1.05, 0.1, progress=False)
        with pytest.raises(UnsupportedFmuError, match="every = 2 over 9 base steps leaves a last step of 1"):
            simulate(system, 0.0, 0.9, 0.1, progress=False)
    with System([Component("ball", _fmu("BouncingBall"), every=2)]) as system:
        system.slaves["ball"].fixed_step = True
        steps = []
        real = system.slaves["ball"].step
        system.slaves["ball"].step = lambda t, h: (steps.append(h), real(t, h))
        assert simulate(system, 0.0, 1.0, 0.1, progress=False).complete
    assert set(steps) == {0.2}  # one constant step, not t_k+2 - t_k with its rounding



def _patched_completed_step(slave, when, enter=False, terminate=False):
    """fmi2CompletedIntegratorStep answering enterEventMode / terminateSimulation from t >= when."""
    real = slave.fmu.completedIntegratorStep
    calls = []

    def completed(*args):
        calls.append(slave.time)
        answer = real(*args)
        return (True, False) if enter and slave.time >= when and len(calls) % 50 == 0 else \
            (answer[0], terminate and slave.time >= when)

    slave.fmu.completedIntegratorStep = completed
    return calls


def test_me_step_events_enter_event_mode_and_leave_the_trace_unchanged(ball_me):
    reference, _ = ball_me
    with System([Component("ball", _fmu("BouncingBall"), kind="me", tolerance=1e-10)]) as system:
        slave = system.slaves["ball"]
        assert slave.needs_step_call
        calls = _patched_completed_step(slave, 0.0, enter=True)
        run = simulate(system, 0.0, 3.0, 0.01, progress=False)
        kinds = [e.kind for e in slave.events]
    off_grid = [t for t in calls if abs(t / 0.01 - round(t / 0.01)) > 1e-6]
    assert run.complete and len(off_grid) > 100  # after every internal step, not once per output point
    assert kinds.count("step") >= 10 and kinds.count("state") == 11
    # each step event restarts CVode (BDF order 1, local error up to rtol = 1e-10): the trace moves
    # by about (restarts) x 1e-10, here below 1e-7 m; the bounces stay on the closed form
    np.testing.assert_allclose(run.data["ball.h"], reference.data["ball.h"], rtol=0, atol=1e-7)
    times = [e.time for e in slave.events if e.kind == "state"]
    assert np.max(np.abs(np.array(times) - _closed_form_bounces(11))) <= 1e-6


def test_me_terminate_simulation_ends_the_run_at_that_time_and_says_so():
    with System([Component("ball", _fmu("BouncingBall"), kind="me")]) as system:
        _patched_completed_step(system.slaves["ball"], 0.5, terminate=True)
        run = simulate(system, 0.0, 3.0, 0.01, progress=False)
    assert not run.complete
    match = re.search(r"FMU 'ball' requested terminateSimulation \(fmi2CompletedIntegratorStep\) at t = ([0-9.]+): "
                      "the run ends there", run.error)
    t_stop = float(match.group(1))
    assert 0.5 <= t_stop <= 0.51
    # the rows up to the last communication point completed before it (t_stop ends a step only
    # at the step's end; the FMU's values past the request are not recorded)
    assert t_stop - 0.01 - 1e-12 <= run.data["time"][-1] < t_stop


def test_real_only_ports_keep_the_batched_fast_path():
    from cosim.master.ports import Port

    with System([Component("ball", _fmu("BouncingBall")), Component("ft", _fmu("Feedthrough"))]) as system:
        ball = Port(system.slaves["ball"], [], ["h", "v"])
        ft = Port(system.slaves["ft"], [], ["Float64_continuous_output", "Int32_output"])
    assert ball._fast_out and ball.outputs.base is not None  # a view on the ctypes buffer fmi2GetReal fills
    assert not ft._fast_out and ft.out_names == ["Float64_continuous_output", "Int32_output"]


SCENARIO = """
connections = ["drive.i -> ft.Int32_input", "drive.x -> ft.Float64_continuous_input"]

[simulation]
stop = 0.3
step = 0.1

[components.ft]
fmu = "{fmu}"
parameters = {{ String_input = "a, \\"quoted\\" text", Boolean_input = true }}

[tables.drive]
csv = "drive.csv"
interpolation = "hold"
"""


def test_scenario_run_writes_numeric_types_in_result_and_strings_beside_it(tmp_path):
    from cosim.runner import run_scenario
    from cosim.traces.io import read_csv, read_strings

    (tmp_path / "drive.csv").write_text("time,i,x\n0,3,0.25\n0.1,-4,0.5\n0.2,5,1e-3\n")
    path = tmp_path / "ft.toml"
    path.write_text(SCENARIO.format(fmu=_fmu("Feedthrough")))
    metrics = run_scenario(str(path), results=tmp_path / "results")
    assert metrics == {"complete": True, "engine": "native"}
    folder = tmp_path / "results" / "ft"
    result = read_csv(folder / "result.csv")
    np.testing.assert_array_equal(result["ft.Int32_output"], [3, 3, -4, 5])
    np.testing.assert_array_equal(result["ft.Float64_continuous_output"], [0.25, 0.25, 0.5, 1e-3])
    np.testing.assert_array_equal(result["ft.Boolean_output"], [1, 1, 1, 1])
    assert read_strings(folder / "strings.csv") == [(0.0, "ft.String_output", 'a, "quoted" text')]


def test_scenario_connection_between_types_is_refused_before_running(tmp_path):
    from cosim.runner import run_scenario

    (tmp_path / "drive.csv").write_text("time,i,x\n0,3,0.25\n")
    text = SCENARIO.format(fmu=_fmu("Feedthrough")).replace(
        '"drive.x -> ft.Float64_continuous_input"', '"drive.x -> ft.Float64_continuous_input", '
        '"ft.Boolean_output -> ft2.Int32_input"')
    text += f'\n[components.ft2]\nfmu = "{_fmu("Feedthrough")}"\n'
    path = tmp_path / "mixed.toml"
    path.write_text(text)
    with pytest.raises(WiringError, match=re.escape("connection 'ft.Boolean_output -> ft2.Int32_input': "
                                                    "ft.Boolean_output is Boolean, ft2.Int32_input is Integer")):
        run_scenario(str(path), results=tmp_path / "results")
    assert not (tmp_path / "results").exists()
