"""Front-end mends, FMI behaviour beyond plain simulation, and the omc backend."""

import ctypes
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from pymoca.backends.casadi import generator as pm_gen

from cosim.compiler import build
from cosim.compiler.omc import omc_available

TEST_LIBRARY = Path(__file__).resolve().parent / "modelica" / "CompilerTests"


def test_mends_patch_nothing_process_wide(tmp_path):
    """pymoca's operator table and casadi.Function.__init__ are the same objects, with the same
    content, after importing the front end, after a build that needs the mends (a package
    function, divisions) and after a build that fails inside the generator."""
    import casadi as ca

    from cosim.compiler import frontend  # noqa: F401  (importing it once patched OP_MAP)
    from cosim.errors import UnknownFunctionError

    op_map, init = dict(pm_gen.OP_MAP), ca.Function.__init__
    assert op_map["/"] == "__div__"  # pymoca 0.12's own entry, left alone
    build(["CompilerTests.Functions.Friction"], out_dir=tmp_path, roots=[TEST_LIBRARY])
    assert pm_gen.OP_MAP == op_map and ca.Function.__init__ is init
    bad = Path(__file__).resolve().parent / "modelica" / "bad" / "UnknownFunction"
    with pytest.raises(UnknownFunctionError):
        build(["UnknownFunction"], out_dir=tmp_path / "bad", roots=[bad])
    assert pm_gen.OP_MAP == op_map and ca.Function.__init__ is init


def test_array_start_referring_to_parameter_is_calculated(test_fmus):
    path = test_fmus["CompilerTests.MassMatrix"]
    md = read_model_description(str(path))
    x1 = next(v for v in md.modelVariables if v.name == "x[1]")
    assert x1.initial == "calculated"
    res = simulate_fmu(str(path), stop_time=0.01, output_interval=0.01, start_values={"x10": 0.3},
                       output=["x[1]"])
    assert res["x[1]"][0] == pytest.approx(0.3, abs=1e-15)


def test_function_inside_package_compiles(tmp_path):
    (path,) = build(["CompilerTests.Functions.Friction"], out_dir=tmp_path, roots=[TEST_LIBRARY])
    res = simulate_fmu(str(path), stop_time=1.5, output_interval=0.5, output=["v"])
    # v' = -Fc tanh(v / 0.01) with v >> 0.01: v = 1 - 0.5 t until v is near 0
    np.testing.assert_allclose(res["v"], [1.0, 0.75, 0.5, 0.25], atol=1e-9)


class _Log:
    def __init__(self):
        self.messages = []

    def __call__(self, env, name, status, category, message):
        self.messages.append((status, message.decode()))


def _instantiate(cls, path, tmp_path, log):
    md = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path / "x"))
    fmu = cls(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="inst")
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
        fmi2CallbackFreeMemoryTYPE
    from fmpy import calloc, free
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    fmu.instantiate(callbacks=callbacks)
    return fmu, md, callbacks


def _initialized_slave(path, tmp_path):
    """A CS instance of the FMU at ``path``, initialised at t = 0: (fmu, value references, log)."""
    log = _Log()
    fmu, md, cb = _instantiate(FMU2Slave, path, tmp_path, log)
    fmu._callbacks_keepalive = cb  # the C side holds pointers into them
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}, log


def test_diverging_state_discards_the_step_at_the_last_successful_time(tmp_path):
    """x' = x^2, x(0) = 1 has x = 1 / (1 - t): a step across t = 1 cannot be completed."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    from cosim.errors import InitializationWarning
    with pytest.warns(InitializationWarning, match="CompilerTests.BlowUp: state x without fixed = true"):
        (path,) = build(["CompilerTests.BlowUp"], out_dir=tmp_path, roots=[TEST_LIBRARY])
    fmu, _vr, log = _initialized_slave(path, tmp_path)
    fmu.doStep(0.0, 0.5)  # x(0.5) = 2: fine
    with pytest.raises(FMICallException) as info:
        fmu.doStep(0.5, 1.0)  # x escapes to infinity at t = 1
    assert info.value.status == 2  # fmi2Discard: only a part of the step was computed
    assert 0.99 < fmu.getRealStatus(fmi2LastSuccessfulTime) < 1.01
    text = " ".join(m for _, m in log.messages)
    assert "inst: " in text and ("NaN or Inf" in text or "step size underflow" in text)
    assert "fmi2LastSuccessfulTime" in text
    fmu.freeInstance()


def test_step_failing_mid_step_keeps_states_of_the_last_successful_time(tmp_path):
    """x' = -1, y = sqrt(x), x(0) = 1: every model evaluation after t = 1 is NaN."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
    (path,) = build(["CompilerTests.DomainEnd"], out_dir=tmp_path, roots=[TEST_LIBRARY])
    fmu, vr, log = _initialized_slave(path, tmp_path)
    fmu.doStep(0.0, 0.75)
    with pytest.raises(FMICallException) as info:
        fmu.doStep(0.75, 0.5)
    assert info.value.status == 2  # fmi2Discard
    t_last = fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.75 <= t_last <= 1.0
    assert fmu.getBooleanStatus(fmi2Terminated) is False or fmu.getBooleanStatus(fmi2Terminated) == 0
    x, y, dx = fmu.getReal([vr["x"], vr["y"], vr["der(x)"]])
    # Dormand-Prince integrates x' = -1 exactly: x = 1 - t_last up to rounding of the steps
    assert x == pytest.approx(1.0 - t_last, abs=1e-12)
    assert y == pytest.approx(np.sqrt(max(x, 0.0)), abs=1e-12) and dx == -1.0
    assert "stopped at t = " in " ".join(m for _, m in log.messages)
    with pytest.raises(FMICallException):
        fmu.doStep(t_last, 0.1)  # no fmi2DoStep from "step failed"
    fmu.freeInstance()


def test_assert_becomes_fmi2error_with_its_message(tmp_path):
    """assert(x > 0.5) with x = 1 - t: CS stops at t = 0.5 with fmi2Error; ME refuses x = 0.4."""
    (path,) = build(["CompilerTests.AssertFloor"], out_dir=tmp_path, roots=[TEST_LIBRARY])
    fmu, vr, log = _initialized_slave(path, tmp_path)
    fmu.doStep(0.0, 0.4)
    with pytest.raises(FMICallException) as info:
        fmu.doStep(0.4, 0.2)
    assert info.value.status == 3  # fmi2Error: an assert is an error, not a shorter step
    text = " ".join(m for _, m in log.messages)
    assert "assert failed: x fell to 0.5: the model is valid for x > 0.5 only" in text
    fmu.freeInstance()
    log = _Log()
    me, md, _cb = _instantiate(FMU2Model, path, tmp_path / "me", log)
    me.setupExperiment(startTime=0.0)
    me.enterInitializationMode()
    me.exitInitializationMode()
    me.enterContinuousTimeMode()
    x = np.array([0.4])
    me.setContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 1)
    with pytest.raises(FMICallException) as info:
        me.getDerivatives(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 1)
    assert info.value.status == 3 and "x fell to 0.5" in " ".join(m for _, m in log.messages)
    me.freeInstance()


def test_directional_derivatives_match_finite_differences(library_fmus, tmp_path):
    path = library_fmus["FlexArms.ElasticJoint.OneLink"]
    log = _Log()
    fmu, md, _cb = _instantiate(FMU2Model, path, tmp_path, log)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    x0 = np.array([0.3, -0.2, 1.0, 0.5])
    fmu.setContinuousStates(x0.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 4)
    fmu.setReal([vr["tau"]], [0.7])
    unknowns = [vr[n] for n in ("der(q)", "der(theta)", "der(dq)", "der(dtheta)")]
    knowns = [vr[n] for n in ("q", "theta", "dq", "dtheta", "tau")]

    def derivatives(x, tau):
        fmu.setContinuousStates(np.ascontiguousarray(x).ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 4)
        fmu.setReal([vr["tau"]], [tau])
        return np.array(fmu.getReal(unknowns))

    for j, known in enumerate(knowns):
        derivatives(x0, 0.7)
        analytic = np.array(fmu.getDirectionalDerivative(unknowns, [known], [1.0]))
        eps = 1e-6
        xp, xm, tp, tm = x0.copy(), x0.copy(), 0.7, 0.7
        if j < 4:
            xp[j] += eps; xm[j] -= eps
        else:
            tp += eps; tm -= eps
        numeric = (derivatives(xp, tp) - derivatives(xm, tm)) / (2 * eps)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-7, atol=1e-7)
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.skipif(not omc_available(), reason="OpenModelica 'omc' is not on PATH: the omc backend cannot run here")
def test_omc_backend_builds_valid_fmu(tmp_path):
    from fmpy.validation import validate_fmu
    (path,) = build(["FlexArms.ElasticJoint.OneLink"], out_dir=tmp_path, compiler="omc")
    assert path.name == "FlexArms_ElasticJoint_OneLink.fmu"
    assert validate_fmu(str(path)) == []


def test_omc_backend_absent_is_reported(tmp_path, monkeypatch):
    from cosim.errors import BackendUnavailableError
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(BackendUnavailableError, match="'omc' is not on PATH"):
        build(["FlexArms.ElasticJoint.OneLink"], out_dir=tmp_path, compiler="omc")


def test_cosimulation_handles_irregular_communication_steps(library_fmus, tmp_path):
    """Steps from 0.1 ms to 30 ms in random order, each with its own held torque, against scipy."""
    from scipy.integrate import solve_ivp
    from test_accuracy import one_link_rhs, torque

    path = library_fmus["FlexArms.ElasticJoint.OneLink"]
    fmu, md, _cb = _instantiate(FMU2Slave, path, tmp_path, _Log())
    vr = {v.name: v.valueReference for v in md.modelVariables}
    rng = np.random.default_rng(7)
    steps = rng.uniform(1e-4, 3e-2, 120)
    grid = np.concatenate([[0.0], np.cumsum(steps)])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["D"]], [0.05])
    fmu.exitInitializationMode()
    x = np.zeros(4)
    for t0, t1 in zip(grid[:-1], grid[1:]):
        u = float(torque(t0))
        fmu.setReal([vr["tau"]], [u])
        fmu.doStep(t0, t1 - t0)
        x = solve_ivp(lambda s, y: one_link_rhs(s, y, u), (t0, t1), x, method="DOP853",
                      rtol=1e-11, atol=1e-12).y[:, -1]
    q, theta = fmu.getReal([vr["q"], vr["theta"]])
    assert abs(x[0]) > 0.05
    assert abs(q - x[0]) <= 1e-6 and abs(theta - x[1]) <= 1e-6
    fmu.terminate()
    fmu.freeInstance()
