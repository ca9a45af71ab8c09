"""One flexible link: state-to-state transfer by flat output and joint-trajectory execution
(De Luca 2000, section 5, eqs. 17-22), on the pinned-frame modal model (11)-(12):

    J0 theta'' = tau,    delta_i'' + omega_i^2 delta_i = phi_i'(0) tau.

Flat output y = theta + c^T delta (17), c from V diag(phi'(0)) c = b (18); the state transform T
(19) maps (theta, delta) to (y, y'', ..., y^[2 n_e]) and the velocities to the odd derivatives;
the torque is (20). Boundary conditions on (y, ..., y^[2 n_e + 1]) at 0 and T fix a polynomial
of degree 4 n_e + 3 (or higher, with extra zero derivatives, for a continuous torque).
Parameters come from the plant FMU's model description (one source of truth).
"""

import math
from fractions import Fraction

import numpy as np
from fmpy import read_model_description
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp

from cosim.errors import PlannerError
from cosim.planner.sampling import hold_means
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["fmu_parameters", "parameter_array", "ModalArm", "modal_arm_from_fmu", "flat_output_coefficients",
           "state_transform", "FlatOutputPlan", "plan_state_to_state", "joint_trajectory",
           "plan_rest_to_rest", "source_name", "plan"]


def _description(source):
    """The model description of ``source``: a path, a model description or a
    :class:`~cosim.planner.context.Resolved` (its own, read once)."""
    if hasattr(source, "model_description"):
        return source.model_description
    return source if hasattr(source, "modelVariables") else read_model_description(str(source))


def source_name(source):
    """How a message names ``source``: the FMU's path, else the model's name."""
    if hasattr(source, "fmu"):
        return str(source.fmu)
    return source.modelName if hasattr(source, "modelName") else str(source)


def fmu_parameters(source, overrides=None):
    """Start values of every parameter of an FMU (``{name: float}``), scenario overrides applied.

    ``source``: the FMU's path, its model description or a resolved FMU of the planner context.
    Array overrides (``omega = [..]``) are expanded to ``omega[1]``, ...
    """
    md = _description(source)
    values = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "parameter" and v.start is not None}
    for key, value in (overrides or {}).items():
        if isinstance(value, (list, tuple)):
            values.update({f"{key}[{i + 1}]": float(x) for i, x in enumerate(value)})
        else:
            values[key] = float(value)
    return values


def parameter_array(values, name, shape, source="FMU"):
    """``name[i]`` (1-D) or ``name[i,j]`` (2-D) of an :func:`fmu_parameters` dict as an array."""
    out = np.zeros(shape)
    for index in np.ndindex(*shape):
        key = f"{name}[{','.join(str(i + 1) for i in index)}]"
        if key not in values:
            raise PlannerError(f"{source}: parameter {key} missing (not the expected model?)")
        out[index] = values[key]
    return out


class ModalArm:
    """Pinned-frame modal arm (11)-(12): J0, omega (rad/s), dphi0 = phi'(0), phiL = phi(l)/l."""

    def __init__(self, J0, omega, dphi0, phiL, zeta=None):
        self.J0, self.omega = float(J0), np.asarray(omega, float)
        self.dphi0, self.phiL = np.asarray(dphi0, float), np.asarray(phiL, float)
        self.zeta = np.zeros_like(self.omega) if zeta is None else np.asarray(zeta, float)
        if len(np.unique(self.omega)) != len(self.omega) or np.any(self.omega <= 0):
            raise PlannerError(f"modal arm: eigenfrequencies must be positive and distinct (got {self.omega})")

    @property
    def n(self):
        return len(self.omega)


def modal_arm_from_fmu(source, overrides=None):
    """The :class:`ModalArm` of a FlexibleLink.OneLinkModal FMU (e.g. Examples.DeLucaOneLink);
    ``source`` as for :func:`fmu_parameters`."""
    p, path = fmu_parameters(source, overrides), source_name(source)
    n = int(round(p.get("n", 0))) or sum(1 for k in p if k.startswith("omega["))
    arm = ModalArm(p["J0"], *(parameter_array(p, k, (n,), str(path)) for k in ("omega", "dphi0", "phiL", "zeta")))
    if np.any(arm.zeta != 0):
        raise PlannerError(f"{path}: eqs. (17)-(20) hold for the undamped model; zeta = {arm.zeta}")
    return arm


def flat_output_coefficients(arm):
    """c of the flat output (17): solve V diag(phi'(0)) c = b (18), b = (-1/J0, 0, ..., 0)."""
    if np.any(arm.dphi0 == 0):
        raise PlannerError(f"flat output: phi'(0) = 0 for a mode ({arm.dphi0}): it is not controllable")
    V = np.vander(arm.omega ** 2, increasing=True).T  # row k: omega_i^(2k)
    b = np.zeros(arm.n)
    b[0] = -1.0 / arm.J0
    return np.linalg.solve(V * arm.dphi0, b)


def state_transform(arm, c=None):
    """T of (19): (y, y'', ..., y^[2 n_e]) = T (theta, delta_1..delta_n)."""
    c = flat_output_coefficients(arm) if c is None else c
    T = np.zeros((arm.n + 1, arm.n + 1))
    T[0, 0], T[0, 1:] = 1.0, c
    for k in range(1, arm.n + 1):
        T[k, 1:] = (-1) ** k * c * arm.omega ** (2 * k)
    return T


def _solve_exact(A, b):
    """Gaussian elimination in rational arithmetic (the Hermite systems are badly conditioned)."""
    n = len(b)
    rows = [list(A[i]) + [b[i]] for i in range(n)]
    for col in range(n):
        pivot = next(r for r in range(col, n) if rows[r][col] != 0)
        rows[col], rows[pivot] = rows[pivot], rows[col]
        for r in range(n):
            if r != col and rows[r][col] != 0:
                f = rows[r][col] / rows[col][col]
                rows[r] = [x - f * y for x, y in zip(rows[r], rows[col])]
    return [rows[i][n] / rows[i][i] for i in range(n)]


def _taylor_hermite(T, near, far, degree):
    """Coefficients in u (0 at the ``near`` end, 1 at the ``far`` end) meeting d^k y/du^k there.

    The low coefficients are the near-end Taylor terms; the high ones are solved exactly (rational
    arithmetic, then rounded once), so the polynomial is accurate close to its own end.
    """
    m = len(near)
    near, far = [Fraction(float(v)) for v in near], [Fraction(float(v)) for v in far]
    low = [near[k] / math.factorial(k) for k in range(m)]
    A = [[Fraction(math.perm(j, k)) for j in range(m, degree + 1)] for k in range(m)]
    rest = [far[k] - sum(math.perm(j, k) * low[j] for j in range(k, m)) for k in range(m)]
    return Polynomial([float(c) for c in low + _solve_exact(A, rest)])


def _hermite(T, start, end, degree):
    """y(s), s = t/T, with d^k y/dt^k = start[k] at 0 and end[k] at T: two representations,
    one in s (used on [0, 1/2]) and one in u = 1 - s (used on (1/2, 1])."""
    m = len(start)
    s_start = [start[k] * T ** k for k in range(m)]
    s_end = [end[k] * T ** k for k in range(m)]
    flip = [(-1) ** k for k in range(m)]
    p0 = _taylor_hermite(T, s_start, s_end, degree)
    p1 = _taylor_hermite(T, [f * v for f, v in zip(flip, s_end)], [f * v for f, v in zip(flip, s_start)], degree)
    return p0, p1


class FlatOutputPlan:
    """The planned flat output y_d(t) and everything derived from it (eqs. 19-20)."""

    def __init__(self, arm, T, poly, y0, y1):
        self.arm, self.T, self.poly, self.y0, self.y1 = arm, float(T), poly, y0, y1
        self.c = flat_output_coefficients(arm)
        self.Tm = state_transform(arm, self.c)
        self.Tinv = np.linalg.inv(self.Tm)
        n = arm.n
        self.den = (-1) ** n * np.sum(self.c * arm.omega ** (2 * n) * arm.dphi0)

    def y(self, t, order=0):
        """d^order y_d/dt^order; outside [0, T] the boundary state continued (rest: constant)."""
        t = np.asarray(t, float)
        s = np.clip(t / self.T, 0, 1)
        p0, p1 = self.poly
        inside = np.where(s <= 0.5, p0.deriv(order)(s), (-1) ** order * p1.deriv(order)(1 - s)) / self.T ** order
        lo = self.y0[order] if order < len(self.y0) else 0.0
        hi = self.y1[order] if order < len(self.y1) else 0.0
        return np.where(t < 0, lo, np.where(t > self.T, hi, inside))

    def states(self, t):
        """theta, delta (n x N), dtheta, ddelta by inverting (19) along y_d."""
        even = np.stack([self.y(t, 2 * k) for k in range(self.arm.n + 1)])
        odd = np.stack([self.y(t, 2 * k + 1) for k in range(self.arm.n + 1)])
        pos, vel = self.Tinv @ even, self.Tinv @ odd
        return pos[0], pos[1:], vel[0], vel[1:]

    def torque(self, t):
        """tau_d of (20); zero outside [0, T] for rest-to-rest."""
        n, w = self.arm.n, self.arm.omega
        _, delta, _, _ = self.states(t)
        top = self.y(t, 2 * n + 2) - (-1) ** (n + 1) * (self.c * w ** (2 * n + 2)) @ delta
        return top / self.den

    def references(self, t):
        """Dictionary of y_d, theta, delta, joint (clamped) angle and velocity, tip angle (8), tau."""
        theta, delta, dtheta, ddelta = self.states(t)
        return {"y_d": self.y(t), "theta": theta, "delta": delta, "ddelta": ddelta,
                "theta_joint": theta + self.arm.dphi0 @ delta, "dtheta_joint": dtheta + self.arm.dphi0 @ ddelta,
                "y_tip": theta + self.arm.phiL @ delta, "tau": self.torque(t)}


def plan_state_to_state(arm, T, x0, x1, degree=None):
    """Flat-output polynomial from state x0 to x1 = (theta, delta[n], dtheta, ddelta[n]) in time T.

    Parameters
    ----------
    degree : int, optional
        Default 4 n_e + 3 (the paper). Each 2 more degrees set one more derivative y^[2 n_e + 2 + k]
        to zero at both ends (only meaningful for rest states: it makes the torque continuous).
    """
    n = arm.n
    if not T > 0:
        raise PlannerError(f"state-to-state: duration T must be > 0 (got {T})")
    degree = 4 * n + 3 if degree is None else int(degree)
    if degree < 4 * n + 3 or (degree - 4 * n - 3) % 2:
        raise PlannerError(f"state-to-state: degree {degree} cannot meet 2 x {2 * n + 2} boundary conditions; "
                           f"use 4 n_e + 3 = {4 * n + 3} (+ 2 k)")
    Tm = state_transform(arm)
    ends = []
    for x in (x0, x1):
        x = np.asarray(x, float)
        if x.shape != (2 * n + 2,):
            raise PlannerError(f"state-to-state: a state has 2 n_e + 2 = {2 * n + 2} entries (got {x.shape})")
        even, odd = Tm @ x[: n + 1], Tm @ x[n + 1:]
        derivs = np.empty(2 * n + 2)
        derivs[0::2], derivs[1::2] = even, odd
        ends.append(np.concatenate([derivs, np.zeros((degree - 4 * n - 3) // 2)]))
    poly = _hermite(T, ends[0], ends[1], degree)
    return FlatOutputPlan(arm, T, poly, ends[0], ends[1])


def plan_rest_to_rest(arm, theta0, theta1, T, degree=None):
    """Rest-to-rest from theta0 to theta1 (undeformed) in time T: :func:`plan_state_to_state`."""
    zeros = np.zeros(arm.n)
    x0 = np.concatenate([[theta0], zeros, [0.0], zeros])
    x1 = np.concatenate([[theta1], zeros, [0.0], zeros])
    return plan_state_to_state(arm, T, x0, x1, degree)


def joint_trajectory(arm, theta_d, t, delta0=None, ddelta0=None, rtol=1e-10):
    """Joint trajectory execution (21)-(22) on the modal model, the joint (clamped) angle as input.

    With theta_joint = theta + phi'(0)^T delta, (11)-(12) give
    (J0^-1 + phi'^T phi') tau = theta_joint'' + phi'^T Omega^2 delta, so the deformation obeys the
    marginally stable forced system delta'' + Omega^2 delta = phi' tau, integrated forward (21), and
    tau follows (22).

    Parameters
    ----------
    theta_d : callable ``theta_d(t, order)``
        Desired joint angle and its derivatives (order 0..2); must be twice differentiable.
    t : array
        Output times (increasing, from the start of the motion).

    Returns
    -------
    dict with delta, ddelta (n x N), theta (pinned frame), tau.
    """
    n, w2, b = arm.n, arm.omega ** 2, arm.dphi0
    gain = 1.0 / arm.J0 + b @ b
    try:
        acc = lambda s: float(theta_d(s, 2))  # noqa: E731
        acc(t[0])
    except TypeError as exc:
        raise PlannerError(f"joint trajectory: theta_d(t, order) must give the 2nd derivative ({exc})") from None

    def rhs(s, x):
        tau = (acc(s) + b @ (w2 * x[:n])) / gain
        return np.concatenate([x[n:], b * tau - w2 * x[:n]])

    x0 = np.concatenate([np.zeros(n) if delta0 is None else delta0, np.zeros(n) if ddelta0 is None else ddelta0])
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, t_eval=t, method="DOP853", rtol=rtol, atol=1e-12, max_step=0.01)
    delta, ddelta = sol.y[:n], sol.y[n:]
    tau = (np.array([acc(s) for s in t]) + (b * w2) @ delta) / gain
    theta = np.array([theta_d(s, 0) for s in t]) - b @ delta
    return {"delta": delta, "ddelta": ddelta, "theta": theta, "tau": tau}


def plan(context):
    """Scenario planner of fl1_rest_to_rest: ``[planner]`` plant, controller, theta0, theta1, T, degree, t0.

    Table columns: tau_d[1] (mean over each controller sample), theta_d[1], dtheta_d[1] (joint
    clamped angle and velocity, by inverting (19)), y_d[1] (flat output), y_tip_d[1] (tip angle
    (8) of the plan), delta_d[i].
    """
    options = context.options
    arm = modal_arm_from_fmu(context.component(options["plant"]), context.parameters(options["plant"]))
    plan_ = plan_rest_to_rest(arm, options["theta0"], options["theta1"], options["T"], options["degree"])
    t, h = context.grid.times(), context.grid.hold
    t0 = context.grid.start if options["t0"] is None else float(options["t0"])
    ref = plan_.references(t - t0)
    cols = {"time": t, "tau_d[1]": hold_means(plan_.torque, t - t0, h), "theta_d[1]": ref["theta_joint"],
            "dtheta_d[1]": ref["dtheta_joint"], "y_d[1]": ref["y_d"], "y_tip_d[1]": ref["y_tip"]}
    cols.update({f"delta_d[{i + 1}]": ref["delta"][i] for i in range(arm.n)})
    return to_structured(list(cols), list(cols.values()))


plan.hold_columns = ("tau_d",)  # means over each hold
plan.options = {  # the [planner] keys it reads
    "plant": Key("string", "the arm's component", required=True),
    "controller": Key("string", "the controller's component (its `every` sets the torque's sample)"),
    "theta0": Key("number", "joint angle at the start (rad)", required=True),
    "theta1": Key("number", "joint angle at the end (rad)", required=True),
    "T": Key("number", "duration of the move (s); t0 + T <= stop", required=True, minimum=0.0, above=True),
    "degree": Key("integer", "degree of the flat-output polynomial (default: the least that fits)", minimum=1),
    "t0": Key("number", "start of the move (s; default [simulation] start)", minimum=0.0),
}
