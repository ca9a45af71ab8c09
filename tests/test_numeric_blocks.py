"""Linear blocks solved numerically at run time (dense LU in the generated C).

The synthetic arm of the scaling bench (n = 4, dense 4 x 4 mass matrix) is built twice: with
every block symbolic and with its mass-matrix block numeric. Both are checked against the
model's equations evaluated with numpy, against each other along a Co-Simulation run, and
their directional derivatives against central differences.
"""

import ctypes
import importlib.util
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave

from cosim.compiler import build
from test_compiler_features import _instantiate, _Log

ROOT = Path(__file__).resolve().parent.parent
TEST_LIBRARY = ROOT / "tests" / "modelica" / "CompilerTests"
N = 4


def _synthetic_module():
    spec = importlib.util.spec_from_file_location("synthetic_arm", ROOT / "bench" / "synthetic_arm.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def arm_fmus(tmp_path_factory):
    """{'symbolic': path, 'numeric': path} of the n = 4 synthetic arm."""
    arm = _synthetic_module()
    root = arm.write_synthetic_arm(tmp_path_factory.mktemp("src"), N)
    out = tmp_path_factory.mktemp("arm")
    paths = {}
    for kind, numeric_min in (("symbolic", None), ("numeric", 2)):
        (path,) = build([arm.class_name(N)], out_dir=out / kind, roots=[root], numeric_min=numeric_min)
        paths[kind] = path
    return paths


def test_numeric_build_has_the_solver_sources(arm_fmus):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(arm_fmus["numeric"])) == []
    md = read_model_description(str(arm_fmus["numeric"]))
    names = zipfile.ZipFile(arm_fmus["numeric"]).namelist()
    assert "sources/dense_lu.c" in names and "sources/model_cas.c" in names
    assert "sources/model_cas.c" not in zipfile.ZipFile(arm_fmus["symbolic"]).namelist()
    assert md.coSimulation.modelIdentifier == "SyntheticArms_Arm4"


def _reference_derivatives(md, x, tau):
    """The synthetic arm's equations with numpy: M(q) q'' = -c - K (q - theta) - D dq."""
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    a = np.array([[start[f"a[{i + 1},{j + 1}]"] for j in range(N)] for i in range(N)])
    K, D, J = (np.array([start[f"{s}[{i + 1}]"] for i in range(N)]) for s in ("K", "D", "J"))
    q, theta, dq, dtheta = x[:N], x[N:2 * N], x[2 * N:3 * N], x[3 * N:]
    diff = q[:, None] - q[None, :]
    M = a * np.cos(diff)
    c = (a * np.sin(diff)) @ dq**2
    ddq = np.linalg.solve(M, -c - K * (q - theta) - D * dq)
    ddtheta = (tau - K * (theta - q)) / J
    return np.concatenate([dq, dtheta, ddq, ddtheta])


class _ME:
    """A Model Exchange instance in continuous-time mode; derivatives at any (x, tau)."""

    def __init__(self, path, tmp_path):
        self.log = _Log()
        self.fmu, self.md, self._cb = _instantiate(FMU2Model, path, tmp_path, self.log)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.states = [d.variable.derivative.name for d in self.md.derivatives]
        self.ders = [d.variable.valueReference for d in self.md.derivatives]
        self.taus = [self.vr[f"tau[{i + 1}]"] for i in range(N)]

    def derivatives(self, x, tau):
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), x.size)
        self.fmu.setReal(self.taus, list(tau))
        return np.array(self.fmu.getReal(self.ders))

    def directional(self, known):
        return np.array(self.fmu.getDirectionalDerivative(self.ders, [known], [1.0]))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _state_order(me):
    """Permutation from the reference order (q, theta, dq, dtheta) to the FMU's state order."""
    ref = [f"{s}[{i + 1}]" for s in ("q", "theta", "dq", "dtheta") for i in range(N)]
    return [ref.index(s) for s in me.states]


def test_numeric_and_symbolic_derivatives_match_numpy(arm_fmus, tmp_path):
    rng = np.random.default_rng(7)
    for kind in ("symbolic", "numeric"):
        me = _ME(arm_fmus[kind], tmp_path / kind)
        perm = _state_order(me)
        for _ in range(5):
            x_ref, tau = rng.uniform(-2, 2, 4 * N), rng.uniform(-5, 5, N)
            got = me.derivatives(x_ref[perm], tau)
            want = _reference_derivatives(me.md, x_ref, tau)[perm]
            # a well-conditioned 4 x 4 solve: agreement to a few ulps of the largest derivative
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
        me.close()


def test_numeric_directional_derivatives_are_exact(arm_fmus, tmp_path):
    rng = np.random.default_rng(3)
    me = {kind: _ME(arm_fmus[kind], tmp_path / kind) for kind in arm_fmus}
    x0, tau0 = rng.uniform(-1, 1, 4 * N), rng.uniform(-3, 3, N)
    knowns = [me["numeric"].vr[s] for s in me["numeric"].states] + me["numeric"].taus
    eps = 1e-6
    for j, known in enumerate(knowns):
        for m in me.values():
            m.derivatives(x0, tau0)
        analytic = me["numeric"].directional(known)
        symbolic = me["symbolic"].directional(known)
        dx, dtau = np.zeros(4 * N), np.zeros(N)
        (dx if j < 4 * N else dtau)[j % (4 * N) if j < 4 * N else j - 4 * N] = eps
        num = me["numeric"]
        fd = (num.derivatives(x0 + dx, tau0 + dtau) - num.derivatives(x0 - dx, tau0 - dtau)) / (2 * eps)
        # exact derivative against the symbolic path's (round-off only) and central differences
        # (truncation O(eps^2) and cancellation O(1e-16 |f| / eps) ~ 1e-9 relative)
        scale = max(1.0, np.max(np.abs(analytic)))
        np.testing.assert_allclose(analytic, symbolic, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(analytic, fd, rtol=0, atol=1e-7 * scale)
    for m in me.values():
        m.close()


def test_cosimulation_agrees_between_symbolic_and_numeric(arm_fmus):
    runs = {kind: simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, step_size=1e-3,
                               output_interval=1e-3) for kind, path in arm_fmus.items()}
    sym, num = runs["symbolic"], runs["numeric"]
    for name in sym.dtype.names[1:]:
        span = np.ptp(sym[name])
        if span == 0:
            continue
        assert np.max(np.abs(sym[name] - num[name])) <= 1e-10 * span, name


@pytest.fixture(scope="module")
def singular_fmu(tmp_path_factory):
    (path,) = build(["CompilerTests.SingularLater"], out_dir=tmp_path_factory.mktemp("singular"),
                    roots=[TEST_LIBRARY], numeric_min=2)
    return path


def test_block_singular_at_run_time_is_named_in_cosimulation(singular_fmu, tmp_path):
    log = _Log()
    fmu, md, _cb = _instantiate(FMU2Slave, singular_fmu, tmp_path, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.4)
    x = fmu.getReal([next(v.valueReference for v in md.modelVariables if v.name == "x")])[0]
    # while regular, y = (1 - x, x) and x' = 1 - 3 x: x(t) = 1/3 + (0.2 - 1/3) exp(-3 t)
    assert x == pytest.approx(1 / 3 + (0.2 - 1 / 3) * np.exp(-1.2), abs=1e-7)
    with pytest.raises(FMICallException) as info:
        fmu.doStep(0.4, 0.3)
    # a step that cannot be completed is fmi2Discard (issue 17: the states stay those of the last
    # accepted step); the block is named either way
    assert info.value.status == 2
    text = " ".join(m for _, m in log.messages)
    assert "linear block 2 (y[1], y[2]) is singular at t = 0.5" in text


def test_block_singular_at_run_time_is_named_in_model_exchange(singular_fmu, tmp_path):
    log = _Log()
    fmu, md, _cb = _instantiate(FMU2Model, singular_fmu, tmp_path, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    fmu.setTime(0.6)
    dx = (ctypes.c_double * 1)()
    with pytest.raises(FMICallException) as info:
        fmu.getDerivatives(dx, 1)
    assert info.value.status == 2  # Model Exchange: a failed evaluation is fmi2Discard (issue 17)
    assert any("inst: linear block 2 (y[1], y[2]) is singular at t = 0.6" in m for _, m in log.messages)


def test_numeric_block_between_nonlinear_blocks(tmp_path):
    """Nonlinear -> numeric linear -> nonlinear: values and directional derivatives as symbolic."""
    paths = {kind: build(["CompilerTests.MixedBlocks"], out_dir=tmp_path / kind, roots=[TEST_LIBRARY],
                         numeric_min=numeric_min)[0]
             for kind, numeric_min in (("symbolic", None), ("numeric", 2))}
    assert "sources/dense_lu.c" in zipfile.ZipFile(paths["numeric"]).namelist()
    me = {}
    for kind, path in paths.items():
        log = _Log()
        fmu, md, cb = _instantiate(FMU2Model, path, tmp_path / f"x_{kind}", log)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        me[kind] = (fmu, {v.name: v.valueReference for v in md.modelVariables}, cb)
    rng = np.random.default_rng(11)
    for _ in range(4):
        x, u = rng.uniform(-0.8, 0.8, 2), rng.uniform(-1, 1)
        values, derivs = {}, {}
        for kind, (fmu, vr, _cb) in me.items():
            fmu.setContinuousStates((ctypes.c_double * 2)(*x), 2)
            fmu.setReal([vr["u"]], [u])
            names = ["der(x[1])", "der(x[2])", "v[1]", "v[2]", "v[3]", "r", "y1"]
            values[kind] = np.array(fmu.getReal([vr[n] for n in names]))
            derivs[kind] = np.array([fmu.getDirectionalDerivative([vr[n] for n in names], [vr[k]], [1.0])
                                     for k in ("x[1]", "x[2]", "u")])
        # both Newton iterations converge to 1e-12; the rest is round-off
        np.testing.assert_allclose(values["numeric"], values["symbolic"], rtol=0, atol=1e-11)
        np.testing.assert_allclose(derivs["numeric"], derivs["symbolic"], rtol=0, atol=1e-10)
    for fmu, _vr, _cb in me.values():
        fmu.terminate()
        fmu.freeInstance()


def test_fold_odd_even_halves_the_trigonometry_and_keeps_values():
    import casadi as ca

    from cosim.compiler.sxopt import fold_odd_even
    q, dq = ca.SX.sym("q", 3), ca.SX.sym("dq", 3)
    M = ca.vertcat(*[ca.cos(q[i] - q[j]) for i in range(3) for j in range(3) if i != j])
    c = ca.vertcat(*[ca.sin(q[i] - q[j]) * dq[j] ** 2 for i in range(3) for j in range(3) if i != j])
    f = ca.Function("f", [q, dq], [M, c, ca.fmax(q[0], 0.1) + 2])
    g = fold_odd_even(f)

    def n_trig(fun):
        return sum(fun.instruction_id(k) in (ca.OP_COS, ca.OP_SIN) for k in range(fun.n_instructions()))

    assert (n_trig(f), n_trig(g)) == (12, 6)
    rng = np.random.default_rng(5)
    for _ in range(5):
        args = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        for a, b in zip(f(*args), g(*args)):
            # cos is even and sin odd: equal up to the last bit with glibc; 1e-15 allows other libms
            np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-15, atol=1e-15)
