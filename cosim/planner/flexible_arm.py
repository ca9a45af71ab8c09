"""A multi-link flexible arm read from its Modelica source, reduced to its deformation equation
along a prescribed output path (De Luca 2000, section 5.2).

The model declares joint coordinates ``theta`` (n_j), deformation coordinates ``delta`` (n_f),
their velocities ``dtheta``, ``ddelta``, inputs ``tau`` (n_j) and the inertia matrix ``M`` of
q = (theta, delta) (names configurable). Its equation of motion is taken from the compiler
front end as the residual R = M(q) (q'' - f(q, q', tau)), f the model's own accelerations, so

    R(q, q', q'', tau) = M q'' + c + k(q, q') - B tau.

The outputs y = C_theta theta + C_delta delta (model variables, linear in the positions, e.g.
``theta[1]`` and the tip angle ``y_tip``) replace theta: theta = C_theta^-1 (y - C_delta delta).
The torque is eliminated from the mode rows with E = B_delta B_theta^-1 (mode rows minus E times
the joint rows; for a pinned-frame forearm the elbow torque reaches the modes through phi'(0)),
which leaves n_f equations F(delta, delta', delta'', y-jet) = 0. Linearized at rest,

    A delta'' + D delta' + K delta = N(delta, delta', t),   N = A delta'' + D delta' + K delta - F,

A constant (checked), N holding every nonlinear and time-varying term (zero at rest). The joint
rows then give tau, with delta'' taken from the equation itself.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from cosim.compiler.causalize import causalize
from cosim.compiler.frontend import flatten_class
from cosim.compiler.library import parse_library
from cosim.errors import PlannerError

__all__ = ["FlexibleArm", "load_flexible_arm", "NAMES"]

NAMES = {"joints": "theta", "joint_velocities": "dtheta", "modes": "delta", "mode_velocities": "ddelta",
         "input": "tau", "inertia": "M"}
CHECK_TOL = 1e-9  # relative: "constant" and "linear" checks at random configurations


@dataclass
class FlexibleArm:
    """The reduced arm along an output path.

    Attributes
    ----------
    class_name : str
    outputs : list of str
        Model variables used as outputs y (one per joint).
    n_j, n_f : int
    A, D, K : arrays (n_f, n_f)
        Linear part of the deformation equation at rest.
    residual_terms : casadi.Function
        (delta, ddelta, jet) -> N, jet = (y, y', y'') stacked (3 n_j).
    torque : casadi.Function
        (delta, ddelta, jet) -> (tau, delta'').
    evaluate : casadi.Function
        (delta, ddelta, jet) -> the model variables ``variable_names`` along the path.
    variable_names : list of str
    state : casadi.Function
        (delta, ddelta, jet) -> the model's state vector (``state_names``, the FMU's order).
    state_names : list of str
    """

    class_name: str
    outputs: list
    n_j: int
    n_f: int
    A: np.ndarray
    D: np.ndarray
    K: np.ndarray
    residual_terms: ca.Function
    torque: ca.Function
    evaluate: ca.Function
    variable_names: list
    state: ca.Function
    state_names: list

    @property
    def zero_dynamics(self):
        """Eigenvalues (1/s) of the linear zero dynamics A delta'' + D delta' + K delta = 0."""
        Ai = np.linalg.inv(self.A)
        n = self.n_f
        return np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-Ai @ self.K, -Ai @ self.D]]))

    def impedance(self, omega):
        """Z(w) = K + j w D - w^2 A, shape (len(omega), n_f, n_f)."""
        w = np.asarray(omega, float)[:, None, None]
        return self.K[None] + 1j * w * self.D[None] - w ** 2 * self.A[None]


def _names(flat, base):
    """Flat names of a scalar or array variable: ['x'] or ['x[1]', 'x[2]', ...]."""
    return [v.name for v in flat.states + flat.algebraics + flat.inputs
            if v.name == base or v.name.startswith(base + "[")]


class _Model:
    """The model's states, algebraics and accelerations as SX of the path symbols."""

    def __init__(self, flat, names, overrides):
        self.flat, self.names = flat, names
        groups = {k: _names(flat, names[k]) for k in ("joints", "joint_velocities", "modes", "mode_velocities")}
        self.n_j, self.n_f = len(groups["joints"]), len(groups["modes"])
        inputs = _names(flat, names["input"])
        if self.n_j == 0 or self.n_f == 0 or len(groups["joint_velocities"]) != self.n_j \
                or len(groups["mode_velocities"]) != self.n_f or len(inputs) != self.n_j:
            raise PlannerError(f"{flat.class_name}: not a flexible arm of the form the planner reads: needs "
                               f"states {names['joints']}, {names['joint_velocities']} (n_j), {names['modes']}, "
                               f"{names['mode_velocities']} (n_f) and input {names['input']} (n_j); found "
                               f"{ {k: len(v) for k, v in groups.items()} }, {len(inputs)} inputs")
        self.groups = groups
        params = [v.name for v in flat.parameters]
        unknown = set(overrides) - set(params)
        if unknown:
            raise PlannerError(f"{flat.class_name}: no parameter {', '.join(sorted(unknown))}")
        self.p = np.array([float(overrides.get(v.name, v.start)) for v in flat.parameters])
        self.pc = (np.array(ca.Function("pc", [flat.p], [flat.pc_values])(self.p)).ravel()
                   if flat.calculated else np.zeros(0))
        explicit = causalize(flat)
        self.fun = ca.Function("f", [explicit.t, explicit.x, explicit.u, explicit.p, explicit.pc, explicit.wg],
                               [explicit.dx, explicit.w]).expand()

    def state_vector(self, theta, dtheta, delta, ddelta):
        states = [v.name for v in self.flat.states]
        x = [ca.SX(0)] * len(states)
        for key, syms in (("joints", theta), ("joint_velocities", dtheta), ("modes", delta),
                          ("mode_velocities", ddelta)):
            for i, name in enumerate(self.groups[key]):
                x[states.index(name)] = syms[i]
        return ca.vertcat(*x)

    def solve(self, x, tau):
        """(dx, w, all variables by name) at state x and input tau."""
        dx, w = self.fun(0.0, x, tau, self.p, self.pc, ca.SX.zeros(len(self.flat.algebraics)))
        values = dict(zip([v.name for v in self.flat.states], ca.vertsplit(x)))
        values.update(zip([v.name for v in self.flat.algebraics], ca.vertsplit(w)))
        values.update(zip(_names(self.flat, self.names["input"]), ca.vertsplit(tau)))
        return dx, values

    def variable(self, values, name):
        if name not in values:
            raise PlannerError(f"{self.flat.class_name}: no variable '{name}' (states and algebraics: "
                               f"{', '.join(sorted(values))})")
        return values[name]


def _constant(expr, syms, what, class_name):
    """The value of ``expr`` (SX) after checking numerically that it does not depend on ``syms``."""
    fun = ca.Function("check", [s for s, _ in syms], [expr])
    rng = np.random.default_rng(1)
    values = [np.array(fun(*[rng.uniform(-1, 1, s.numel()) * scale for s, scale in syms])) for _ in range(4)]
    ref = values[0]
    spread = max(np.max(np.abs(v - ref)) for v in values[1:])
    if spread > CHECK_TOL * max(1.0, np.max(np.abs(ref))):
        raise PlannerError(f"{class_name}: {what} is not constant (varies by {spread:.3g} over configurations); "
                           "the iterative inversion needs it constant")
    return ref


def _output_map(model, outputs):
    """C_theta, C_delta of y = C_theta theta + C_delta delta (checked linear, velocity-free)."""
    n_j, n_f = model.n_j, model.n_f
    th, dth, d, dd, tau = (ca.SX.sym(k, n) for k, n in
                           (("th", n_j), ("dth", n_j), ("d", n_f), ("dd", n_f), ("u", n_j)))
    _, values = model.solve(model.state_vector(th, dth, d, dd), tau)
    y = ca.vertcat(*[model.variable(values, name) for name in outputs])
    syms = [(th, 3.0), (dth, 3.0), (d, 0.1), (dd, 1.0), (tau, 10.0)]
    cls = model.flat.class_name
    C = _constant(ca.jacobian(y, ca.vertcat(th, d)), syms,
                  f"the output map d({', '.join(outputs)})/d(theta, delta)", cls)
    rest = _constant(ca.jacobian(y, ca.vertcat(dth, dd, tau)), syms,
                     "the outputs' dependence on velocities and torque", cls)
    if np.any(np.abs(rest) > CHECK_TOL) or len(outputs) != n_j:
        raise PlannerError(f"{cls}: the outputs {outputs} must be {n_j} positions (linear in theta, delta)")
    C_theta, C_delta = C[:, :n_j], C[:, n_j:]
    if abs(np.linalg.det(C_theta)) < 1e-9:
        raise PlannerError(f"{cls}: the outputs {outputs} do not determine the joint angles (C_theta singular)")
    return C_theta, C_delta


class _PathEquations:
    """The residual R = M (q'' - f) with theta = C_theta^-1 (y - C_delta delta) substituted, as SX
    of delta, delta', delta'' (d, dd, ddd), the output jet and tau."""

    def __init__(self, model, outputs):
        n_j, n_f = model.n_j, model.n_f
        C_theta, C_delta = _output_map(model, outputs)
        Ci = np.linalg.inv(C_theta)
        P = Ci @ C_delta
        self.d, self.dd, self.ddd, self.tau = (ca.SX.sym(k, n) for k, n in
                                               (("d", n_f), ("dd", n_f), ("ddd", n_f), ("u", n_j)))
        self.jet = ca.SX.sym("jet", 3 * n_j)
        y, dy, ddy = self.jet[:n_j], self.jet[n_j:2 * n_j], self.jet[2 * n_j:]
        theta, dtheta, ddtheta = (ca.mtimes(ca.DM(Ci), a) - ca.mtimes(ca.DM(P), b)
                                  for a, b in ((y, self.d), (dy, self.dd), (ddy, self.ddd)))
        self.x = model.state_vector(theta, dtheta, self.d, self.dd)
        dx, self.values = model.solve(self.x, self.tau)
        states = [v.name for v in model.flat.states]
        acc = ca.vertcat(*[dx[states.index(nm)] for nm in model.groups["joint_velocities"] + model.groups["mode_velocities"]])
        n, inertia = n_j + n_f, model.names["inertia"]
        M = ca.vertcat(*[ca.horzcat(*[model.variable(self.values, f"{inertia}[{i + 1},{j + 1}]") for j in range(n)])
                         for i in range(n)])
        self.R = ca.mtimes(M, ca.vertcat(ddtheta, self.ddd) - acc)
        self.syms = [(self.d, 0.1), (self.dd, 1.0), (self.ddd, 10.0), (self.jet, 3.0), (self.tau, 10.0)]


def _eliminate_torque(eq, n_j, class_name):
    """(B_theta, R0, F): the joint rows of B, R at tau = 0, the tau-free mode rows R0_delta - E R0_theta."""
    B = -_constant(ca.jacobian(eq.R, eq.tau), eq.syms, "the input matrix B", class_name)
    if abs(np.linalg.det(B[:n_j])) < 1e-9:
        raise PlannerError(f"{class_name}: the joint rows of B are singular: the torques do not drive the joints")
    E = B[n_j:] @ np.linalg.inv(B[:n_j])
    R0 = ca.substitute(eq.R, eq.tau, ca.SX.zeros(n_j))
    return B[:n_j], R0, R0[n_j:] - ca.mtimes(ca.DM(E), R0[:n_j])


def load_flexible_arm(class_name, outputs, parameters=None, variables=(), rest=None, names=None, library=None):
    """Read a flexible arm from its Modelica class and reduce it along the outputs.

    Parameters
    ----------
    class_name : str
        e.g. ``FlexArms.FlexibleLink.TwoLinkFlexForearm``.
    outputs : list of str
        One model variable per joint, linear in the positions (``["theta[1]", "y_tip"]``).
    parameters : dict, optional
        Parameter overrides by flat name.
    variables : list of str
        Model variables to evaluate along the path (``FlexibleArm.evaluate``).
    rest : array (n_j,), optional
        Output values of the rest configuration the equation is linearized at (default 0).
    names : dict, optional
        Overrides of :data:`NAMES`.

    Raises
    ------
    PlannerError
        The model is not of this form (names, sizes, a non-constant B or A, outputs).
    """
    flat = flatten_class(library or parse_library(), class_name)
    model = _Model(flat, {**NAMES, **(names or {})}, parameters or {})
    n_j, n_f = model.n_j, model.n_f
    eq = _PathEquations(model, list(outputs))
    d, dd, ddd, jet = eq.d, eq.dd, eq.ddd, eq.jet
    B_theta, R0, F = _eliminate_torque(eq, n_j, class_name)
    A = _constant(ca.jacobian(F, ddd), eq.syms, "the deformation inertia A (coefficient of delta'')", class_name)
    rest_jet = np.concatenate([np.zeros(n_j) if rest is None else np.asarray(rest, float), np.zeros(2 * n_j)])
    at_rest = ca.Function("lin", [d, dd, ddd, jet], [ca.jacobian(F, dd), ca.jacobian(F, d)])
    D, K = (np.array(v) for v in at_rest(np.zeros(n_f), np.zeros(n_f), np.zeros(n_f), rest_jet))
    N = ca.mtimes(ca.DM(A), ddd) + ca.mtimes(ca.DM(D), dd) + ca.mtimes(ca.DM(K), d) - F
    N = ca.substitute(N, ddd, ca.SX.zeros(n_f))  # F is affine in delta'' with the constant A
    ddd_eq = ca.solve(ca.DM(A), N - ca.mtimes(ca.DM(D), dd) - ca.mtimes(ca.DM(K), d))
    tau_expr = ca.mtimes(ca.DM(np.linalg.inv(B_theta)), ca.substitute(R0[:n_j], ddd, ddd_eq))
    out = (ca.vertcat(*[ca.substitute(model.variable(eq.values, v), eq.tau, tau_expr) for v in variables])
           if variables else ca.SX.zeros(0))
    args = [d, dd, jet]
    return FlexibleArm(class_name, list(outputs), n_j, n_f, A, D, K,
                       ca.Function("N", args, [N]), ca.Function("tau", args, [tau_expr, ddd_eq]),
                       ca.Function("variables", args, [out]), list(variables), ca.Function("x", args, [eq.x]),
                       [v.name for v in flat.states])
