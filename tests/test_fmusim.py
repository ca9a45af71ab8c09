"""Our FMUs in fmusim, the Modelica Association's FMI simulator (Reference-FMUs, fmusim/; last shipped
there in v0.0.39), an importer written by others: CS against our master, ME against scipy and
against its Euler rule written out, the controller against its closed form; in every run fmusim
makes no call that our state machine refuses and the FMU logs no warning or error."""


import numpy as np
import pytest
from fmpy import read_model_description

from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.master.table import TableSource
from fmusim_run import FMUSIM, MeReference, interp_like_fmusim, run_fmusim

pytestmark = pytest.mark.skipif(
    not FMUSIM, reason="fmusim is not on PATH and FMUSIM is not set (it is on neither PyPI nor Debian: "
                       "build fmusim/ of github.com/modelica/Reference-FMUs v0.0.39 to run these)")

PLANTS = [("FlexArms.ElasticJoint.OneLink", 3.0), ("FlexArms.FlexibleLink.OneLinkModal", 2.0)]


def _sine_input(stop):
    t = np.round(np.arange(0.0, stop + 1e-9, 0.01), 12)
    return t, 0.5 * np.sin(2 * np.pi * t) + 0.2


def _stairs(stop, width=0.1):
    """tau jumps every ``width`` s: rows (t_j, a_j-1), (t_j, a_j), which fmusim reads as input events."""
    edges = np.round(np.arange(0.0, stop + 1e-9, width), 12)
    a = 0.5 * np.sin(2 * np.pi * edges) + 0.2
    columns = {"time": np.repeat(edges, 2)[1:], "tau": np.repeat(a, 2)[:-1]}
    return columns, lambda t: float(a[min(int(np.floor(t / width + 1e-9)), len(a) - 1)])


def _worst(run, ref, names, prefix=""):
    """max |fmusim - reference| over each signal, relative to the reference's range: the largest."""
    return max(np.max(np.abs(run[n] - ref[prefix + n])) / np.ptp(ref[prefix + n]) for n in names)


@pytest.mark.parametrize("model,stop", PLANTS)
def test_cs_run_equals_our_master(library_fmus, tmp_path, model, stop):
    fmu = library_fmus[model]
    t, tau = _sine_input(stop)
    run = run_fmusim(fmu, tmp_path, "cs", stop, 0.001, tolerance=1e-8, inputs={"time": t, "tau": tau})
    assert run.problems() == []
    table = np.zeros(len(t), dtype=[("time", float), ("tau", float)])
    table["time"], table["tau"] = t, tau
    with System([Component("p", str(fmu), kind="cs", tolerance=1e-8)], [TableSource("u", table, "linear")],
                ["u.tau -> p.tau"]) as system:
        ref = simulate(system, 0.0, stop, 0.001, progress=False).data
    assert len(run.data) == len(ref) == round(stop / 0.001) + 1
    np.testing.assert_allclose(run.data["time"], ref["time"], rtol=1e-15, atol=0)
    # both set tau = the table's line at t_k, then fmi2DoStep(t_k, 1 ms) on the same binary: they
    # differ only by fmusim's 16-digit CSV and its order of operations in the interpolation
    # (measured: 1.2e-15 of each signal's range, OneLink; 3.5e-16, OneLinkModal)
    names = run.data.dtype.names[1:]
    assert len(names) >= 4
    assert _worst(run.data, ref, names, "p.") <= 1e-13


def _me_cvode_error(fmu, folder, stop, tolerance):
    inputs = {"time": np.array([0.0, stop]), "tau": np.array([0.2, 0.2])}
    run = run_fmusim(fmu, folder, "me", stop, 0.01, tolerance=tolerance, solver="cvode", inputs=inputs)
    assert run.problems() == []
    ref = MeReference(fmu, folder / "ref", "tau", lambda t: 0.2)
    times = run.data["time"]
    out = ref.outputs_at(times, ref.scipy(times, [0.0, stop], rtol=1e-12))
    ref.close()
    return _worst(run.data, out, run.data.dtype.names[1:])


@pytest.mark.parametrize("model,stop", PLANTS)
def test_me_cvode_converges_to_scipy_with_its_tolerance(library_fmus, tmp_path, model, stop):
    # a constant torque from rest: fmusim's CVode right-hand side sets time and states, never the
    # inputs (they change at output points only, without a solver reset), so a varying input would
    # measure fmusim's input rule, not the FMU
    fmu = library_fmus[model]
    errors = []
    for tolerance in (1e-8, 1e-10):
        (tmp_path / str(tolerance)).mkdir()
        errors.append(_me_cvode_error(fmu, tmp_path / str(tolerance), stop, tolerance))
    # CVode's global error over 2-3 s of vibration, against DOP853 at 1e-12 on the same FMU's
    # derivatives (measured 5.4e-5 and 7.9e-5 of the range at 1e-8; 8.2e-7 and 9.7e-7 at 1e-10):
    # it shrinks with the tolerance, so it is the integrator's, not a disagreement of the models
    assert errors[0] <= 5e-4
    assert errors[1] <= 1e-5
    assert errors[1] <= errors[0] / 10


@pytest.mark.parametrize("model,stop", PLANTS)
def test_me_euler_with_input_events_equals_euler_written_out(library_fmus, tmp_path, model, stop):
    fmu = library_fmus[model]
    stop = min(stop, 1.0)
    columns, u = _stairs(stop)
    run = run_fmusim(fmu, tmp_path, "me", stop, 0.001, solver="euler", inputs=columns)
    assert run.problems() == []
    # each jump of tau is an input event: fmi2EnterEventMode, fmi2NewDiscreteStates, back to
    # continuous time, at 0.1, 0.2, ..., 1 s (the last jump is at the stop time)
    assert sum(line.startswith("fmi2EnterEventMode(") for line in run.calls) == 10
    times = run.data["time"]
    keep = np.concatenate([[True], np.diff(times) > 0])  # a row before and after each event
    ref = MeReference(fmu, tmp_path / "ref", "tau", u)
    out = ref.outputs_at(times[keep], ref.euler(times[keep]))
    ref.close()
    # the same arithmetic, x + h f(t_k, x, u(t_k)), on the same binary (measured 1.3e-14 of the range)
    assert _worst(run.data[keep], out, run.data.dtype.names[1:]) <= 1e-12


def _pd_inputs():
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.01), 12)
    return {"time": t, "tau_d[1]": 0.1 * np.cos(3 * t), "theta_d[1]": np.sin(2 * t),
            "dtheta_d[1]": 2 * np.cos(2 * t), "theta[1]": 0.9 * np.sin(2 * t - 0.1),
            "dtheta[1]": 1.7 * np.cos(2 * t - 0.1)}


def _pd_closed_form(columns, start, times):
    """tau = tau_d + Kp (theta_d - theta) + Kd (dtheta_d - dtheta), the inputs interpolated at ``times``."""
    u = {n: np.array([interp_like_fmusim(columns["time"], columns[n], s) for s in times])
         for n in columns if n != "time"}
    return (u["tau_d[1]"] + start["Kp"] * (u["theta_d[1]"] - u["theta[1]"])
            + start["Kd"] * (u["dtheta_d[1]"] - u["dtheta[1]"]))


@pytest.mark.parametrize("interface,solver", [("cs", None), ("me", "cvode"), ("me", "euler")])
def test_controller_gives_its_closed_form(library_fmus, tmp_path, interface, solver):
    fmu = library_fmus["FlexArms.Control.MotorPD"]
    variables = read_model_description(str(fmu)).modelVariables
    start = {v.name: float(v.start) for v in variables if v.name in ("Kp", "Kd")}
    columns = _pd_inputs()
    run = run_fmusim(fmu, tmp_path, interface, 1.0, 0.005, solver=solver, inputs=columns)
    assert run.problems() == []
    t = run.data["time"]
    assert len(t) == 201
    # CS: the output after fmi2DoStep(t_k, h) is computed from the inputs set at t_k; ME: from those at t
    at = np.concatenate([[0.0], t[:-1]]) if interface == "cs" else t
    tau = _pd_closed_form(columns, start, at)
    # half the output points fall between table rows, where the input is interpolated, not held
    held = _pd_closed_form(columns, start, np.floor(at / 0.01 + 1e-9) * 0.01)
    assert np.max(np.abs(run.data["tau[1]"] - held)) > 1e-3  # measured 0.29 N.m
    # the generated C and numpy sum in other orders, on values up to 30 N.m: measured 3.2e-14 N.m
    np.testing.assert_allclose(run.data["tau[1]"], tau, rtol=1e-13, atol=1e-13)


def test_a_refused_call_shows_in_fmusims_logs(library_fmus, tmp_path):
    # the checks above can fail: a start value for an output is refused, and both logs say so
    run = run_fmusim(library_fmus["FlexArms.Control.MotorPD"], tmp_path, "cs", 1.0, 0.01,
                     start_values={"tau[1]": 5.0}, check=False)
    assert run.returncode != 0
    assert run.refused_calls() == ["fmi2SetReal(vr={5}, nvr=1, value={5}) -> Error"]
    assert run.problems()[0] == ("[Error] instance1: fmi2SetReal: variable tau[1] (value reference 5) cannot be "
                                 "set in state 'instantiated'")


def test_fmu_state_saved_by_fmusim_resumes_the_run(library_fmus, tmp_path):
    fmu = library_fmus["FlexArms.ElasticJoint.OneLink"]
    t, tau = _sine_input(1.0)
    inputs = {"time": t, "tau": tau}
    for sub in ("full", "a", "b"):
        (tmp_path / sub).mkdir()
    full = run_fmusim(fmu, tmp_path / "full", "cs", 1.0, 0.001, tolerance=1e-8, inputs=inputs)
    first = run_fmusim(fmu, tmp_path / "a", "cs", 0.5, 0.001, tolerance=1e-8, inputs=inputs, check=False,
                       extra=["--final-fmu-state-file", str(tmp_path / "state.bin")])
    state = tmp_path / "state.bin"
    refused = [p for p in first.problems() if "fmi2FreeFMUstate: given an FMU state where its address" in p]
    if first.returncode != 0 and refused and state.is_file() and state.stat().st_size > 0:
        # fmusim v0.0.39 (FMIUtil.c) writes the file, then calls FMI2FreeFMUstate(S, FMUState), not
        # (S, &FMUState). Before our FMUs checked the pointer, they freed the state's first bytes as a
        # pointer and fmusim died of SIGSEGV (gdb: free() from fmi2FreeFMUstate from
        # FMISaveFMUStateToFile); now the call is fmi2Error with this log line and nothing is freed.
        pytest.xfail("fmusim passes the FMU state, not its address, to fmi2FreeFMUstate (fmusim bug): "
                     "refused with fmi2Error")
    assert first.returncode == 0 and first.problems() == []
    second = run_fmusim(fmu, tmp_path / "b", "cs", 1.0, 0.001, tolerance=1e-8, inputs=inputs,
                        extra=["--start-time", "0.5", "--initial-fmu-state-file", str(state)])
    assert second.problems() == []
    assert [c.split("(")[0] for c in second.calls[1:4]] == ["fmi2DeSerializeFMUstate", "fmi2SetFMUstate",
                                                            "fmi2FreeFMUstate"]
    tail = full.data[500:]
    np.testing.assert_allclose(second.data["time"], tail["time"], rtol=1e-15, atol=0)
    # the resumed run steps from 0.5 + k h, the full one from k h: communication points that differ
    # in the last bits, so states agree to the CS integrator's rounding (measured 1.3e-14 rad(/s))
    for name in ("q", "theta", "dq", "dtheta"):
        np.testing.assert_allclose(second.data[name], tail[name], rtol=0, atol=1e-12)
