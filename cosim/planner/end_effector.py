"""End-effector tracking of a multi-link flexible arm by iterative frequency-domain inversion
(De Luca 2000, section 5.2, Figs. 5-6; the algorithm of its ref. [18]).

Along the output path y_d(t) the deformation obeys (:mod:`cosim.planner.flexible_arm`)

    A delta'' + D delta' + K delta = N(delta, delta', t),

non-minimum phase for a tip output, so exactly one bounded solution exists. It is found as one
period of a periodic motion over the window: N is taken from the previous iterate, and each
iteration is one FFT solve delta_hat(w) = Z(w)^-1 N_hat(w), Z(w) = K + j w D - w^2 A; delta' by
spectral differentiation, delta'' from the equation itself (never by spectral differentiation:
it jumps with y_d''). Only delta, N and tau are periodic over the window (the outputs and joint
angles are not and never go through the FFT). At a jump of y_d'' on the grid the sample takes
the mean of the one-sided limits (second-order accurate). The torque before the motion
(precharge) and after it (discharge) is part of the answer; the window must hold it, down to
``cut`` of its peak at the window edges.

``path = "joint"`` assigns y_d to the motor angles instead (eqs. 21-22): the deformation is
then integrated forward from rest (causal), as a joint-trajectory planner would.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from cosim.errors import ConvergenceError, PlannerError
from cosim.planner.kwon_book import AccelerationProfile
from cosim.planner.stable_inversion import _modal_run

__all__ = ["OutputPath", "Inversion", "invert_periodic", "integrate_causal", "TOLERANCE", "MAX_ITERATIONS", "CUT"]

TOLERANCE = 1e-10     # max |delta^(k+1) - delta^k| over the window
MAX_ITERATIONS = 20
CUT = 1e-6            # |tau| at the window edges, relative to its peak
JUMP_EPS = 1e-9       # s: one-sided limits of y'' at its jumps


class OutputPath:
    """y_d(t) for each output: from y0 to y1 in T from t0, the Kwon-Book acceleration shape
    (P = 0: bang-bang); at rest outside [t0, t0 + T]."""

    def __init__(self, y0, y1, T, t0, P=0.0):
        self.y0, self.y1 = np.atleast_1d(np.asarray(y0, float)), np.atleast_1d(np.asarray(y1, float))
        if self.y0.shape != self.y1.shape:
            raise PlannerError(f"output path: y0 has {self.y0.size} entries, y1 {self.y1.size}")
        self.T, self.t0, self.P = float(T), float(t0), float(P)
        self.profiles = [AccelerationProfile(b - a, self.T, self.P) for a, b in zip(self.y0, self.y1)]

    @property
    def n(self):
        return self.y0.size

    @property
    def jumps(self):
        """Times where y'' jumps (the bang-bang profile: start, middle, end)."""
        if self.P > 0:
            return np.zeros(0)
        return self.t0 + np.array([0.0, 0.5, 1.0]) * self.T

    def jet(self, t, side=0):
        """(y, y', y'') stacked, shape (3 n, len(t)); y'' at a jump: mean of the one-sided limits
        (side = 0), or the limit from the right (+1) / left (-1)."""
        s = np.atleast_1d(np.asarray(t, float)) - self.t0
        rows = [[a + p.derivative(s, 0) for a, p in zip(self.y0, self.profiles)],
                [p.derivative(s, 1) for p in self.profiles]]
        if side == 0:
            rows.append([(p.derivative(s - JUMP_EPS, 2) + p.derivative(s + JUMP_EPS, 2)) / 2 for p in self.profiles])
        else:
            rows.append([p.derivative(s + side * JUMP_EPS, 2) for p in self.profiles])
        return np.vstack([np.vstack(r) for r in rows])

    def check_window(self, window, h):
        """PlannerError unless the path is at rest at both window edges and its jumps are on the grid h."""
        w0, w1 = window
        if self.t0 < w0 or self.t0 + self.T > w1 or not self.T > 0:
            raise PlannerError(f"output path not at rest at the window edges: the motion [{self.t0:g}, "
                               f"{self.t0 + self.T:g}] s must lie inside the window [{w0:g}, {w1:g}] s")
        edges = self.jet(np.array([w0, w1]))[self.n:]
        if np.any(np.abs(edges) > 1e-12):
            raise PlannerError(f"output path not at rest at the window edges t = {w0:g}, {w1:g} s: "
                               f"y', y'' = {edges.T.tolist()}")
        for tj in self.jumps:
            k = (tj - w0) / h
            if abs(k - round(k)) > 1e-6:
                raise PlannerError(f"output path: y'' jumps at t = {tj:g} s, between samples of the {h:g} s grid "
                                   "(a held torque sample would straddle it); put t0 and T/2 on the grid")


@dataclass
class Inversion:
    """The solution on the uniform grid ``time`` (window start to end): deformation and its rate,
    the update history; :meth:`evaluate` gives the torque and any model variable at any time."""

    arm: object
    path: OutputPath
    time: np.ndarray
    delta: np.ndarray
    ddelta: np.ndarray
    history: list = field(default_factory=list)
    method: str = "periodic"

    def __post_init__(self):
        self._spline = CubicHermiteSpline(self.time, self.delta.T, self.ddelta.T, axis=0)

    def evaluate(self, t, side=0):
        """dict of tau (n_j, len t), delta, ddelta, deltadd (delta''), variables (the arm's
        ``variable_names`` rows); ``side`` picks one-sided limits at the jumps of y''."""
        t = np.clip(np.atleast_1d(np.asarray(t, float)), self.time[0], self.time[-1])
        d, dd = self._spline(t).T, self._spline(t, 1).T
        jet = self.path.jet(t, side)
        n = len(t)
        tau, ddd = (np.array(v) for v in self.arm.torque.map(n)(d, dd, jet))
        variables = np.array(self.arm.evaluate.map(n)(d, dd, jet))
        return {"tau": tau, "delta": d, "ddelta": dd, "deltadd": ddd, "variables": variables}

    def torque(self, t):
        """tau at times t, shape (n_j, len t)."""
        return self.evaluate(t)["tau"]

    @property
    def start_state(self):
        """The model's whole state at the window start (dict by state name, the FMU's names)."""
        t = self.time[:1]
        d, dd = self._spline(t).T, self._spline(t, 1).T
        x = np.array(self.arm.state(d[:, 0], dd[:, 0], self.path.jet(t, side=1)[:, 0])).ravel()
        return dict(zip(self.arm.state_names, map(float, x)))

    def peaks(self):
        """Peak |tau| per joint in the motion (one-sided limits at the jumps included), and the
        precharge (before t0) and discharge (after t0 + T) peaks as fractions of it."""
        p = self.path
        t = self.time
        grid = self.evaluate(t)["tau"]
        sides = np.hstack([self.evaluate(p.jumps, s)["tau"] for s in (-1, 1)]) if p.jumps.size else grid[:, :0]
        during = (t > p.t0) & (t < p.t0 + p.T)
        motion = np.max(np.abs(np.hstack([grid[:, during], sides])), axis=1)
        pre = np.max(np.abs(grid[:, t < p.t0]), axis=1, initial=0.0)
        post = np.max(np.abs(grid[:, t > p.t0 + p.T]), axis=1, initial=0.0)
        return {"motion": motion, "precharge": pre / motion, "discharge": post / motion}

    def check_edges(self, cut=CUT):
        """PlannerError when |tau| at the window edge is above ``cut`` of its peak (window too short)."""
        tau = self.evaluate(self.time[[0, -1]])["tau"]
        peak = self.peaks()["motion"]
        level = np.max(np.abs(tau) / peak[:, None])
        if level > cut:
            p = self.path
            raise PlannerError(f"window [{self.time[0]:g}, {self.time[-1]:g}] s too short for the precharge and "
                               f"discharge: |tau| at its edges is {level:.3g} of the peak (cut {cut:g}); "
                               f"the motion [{p.t0:g}, {p.t0 + p.T:g}] s leaves {p.t0 - self.time[0]:g} s before "
                               f"and {self.time[-1] - p.t0 - p.T:g} s after: lengthen the window")


def _check_impedance(arm, omega):
    """Z(w)^-1 on the FFT frequencies; PlannerError where Z is (numerically) singular."""
    Z = arm.impedance(omega)
    sv = np.linalg.svd(Z, compute_uv=False)
    worst = np.argmin(sv[:, -1] / sv[:, 0])
    if sv[worst, -1] < 1e-12 * sv[worst, 0]:
        raise PlannerError(f"Z(w) = K + j w D - w^2 A is singular at w = {omega[worst]:.6g} rad/s: a zero of "
                           "the output on the imaginary axis; there is no bounded periodic inverse")
    return np.linalg.inv(Z)


def _convergence_error(history, max_iterations, tol):
    ratio = history[-1] / history[-2] if len(history) > 1 and history[-2] > 0 else float("nan")
    text = ", ".join(f"{u:.3g}" for u in history)
    return ConvergenceError(f"end-effector inversion did not converge: update above {tol:g} after "
                            f"{len(history)} iterations (max_iterations {max_iterations}); last ratio "
                            f"{ratio:.3g}; update history: {text}. The nonlinear terms are too large "
                            "for this motion (a longer T converges faster)", history)


def invert_periodic(arm, path, window, n, tol=TOLERANCE, max_iterations=MAX_ITERATIONS):
    """The bounded solution by fixed-point iteration with one FFT solve per iteration.

    Parameters
    ----------
    arm : FlexibleArm
    path : OutputPath
    window : (float, float)
        The periodic window [w0, w1] (s).
    n : int
        Samples over the window (grid step (w1 - w0) / n).

    Returns
    -------
    Inversion (with the update history)

    Raises
    ------
    ConvergenceError
        Not below ``tol`` within ``max_iterations`` (or not finite), with the history.
    """
    w0, w1 = map(float, window)
    h = (w1 - w0) / n
    path.check_window((w0, w1), h)
    t = w0 + np.arange(n) * h
    jet = path.jet(t)
    omega = 2 * np.pi * np.fft.rfftfreq(n, h)
    Zi = _check_impedance(arm, omega)
    derivative = 1j * omega
    if n % 2 == 0:
        derivative[-1] = 0.0  # the Nyquist term of a real signal has no derivative
    residual = arm.residual_terms.map(n)
    d, dd = np.zeros((arm.n_f, n)), np.zeros((arm.n_f, n))
    history = []
    while True:
        spectrum = np.einsum("wij,jw->iw", Zi, np.fft.rfft(np.array(residual(d, dd, jet)), axis=1))
        d_new = np.fft.irfft(spectrum, n, axis=1)
        dd = np.fft.irfft(derivative * spectrum, n, axis=1)
        history.append(float(np.max(np.abs(d_new - d))))
        d = d_new
        if history[-1] < tol:
            break
        if len(history) >= max_iterations or not np.isfinite(history[-1]):
            raise _convergence_error(history, max_iterations, tol)
    grid = np.append(t, w1)
    return Inversion(arm, path, grid, np.hstack([d, d[:, :1]]), np.hstack([dd, dd[:, :1]]), history)


def integrate_causal(arm, path, window, n, tol=TOLERANCE, max_iterations=MAX_ITERATIONS):
    """The solution from rest at the window start (eq. 21, forward in time), for outputs whose
    zero dynamics are stable (joint paths): the same fixed point on N, each linear solve an exact
    causal modal recursion for N linear between samples (first-order hold, O(n)).

    Raises
    ------
    PlannerError
        The zero dynamics are not asymptotically stable (the forward solution is unbounded).
    ConvergenceError
        As :func:`invert_periodic`.
    """
    w0, w1 = map(float, window)
    h = (w1 - w0) / n
    path.check_window((w0, w1), h)
    t = w0 + np.arange(n + 1) * h
    lam = arm.zero_dynamics
    if np.any(lam.real >= 0):
        raise PlannerError(f"the zero dynamics of the outputs {arm.outputs} have eigenvalues {np.round(lam, 3)} "
                           "outside the open left half plane: forward integration is unbounded; use the "
                           "end-effector (periodic) inversion")
    nf = arm.n_f
    Ai = np.linalg.inv(arm.A)
    Az = np.block([[np.zeros((nf, nf)), np.eye(nf)], [-Ai @ arm.K, -Ai @ arm.D]])
    lam, V = np.linalg.eig(Az)
    Vi_input = np.linalg.inv(V)[:, nf:] @ Ai
    jet, residual = path.jet(t), arm.residual_terms.map(n + 1)
    d, dd, history = np.zeros((nf, n + 1)), np.zeros((nf, n + 1)), []
    while True:
        z = _modal_run(lam, Vi_input @ np.array(residual(d, dd, jet)), h)
        x = (V @ z).real
        history.append(float(np.max(np.abs(x[:nf] - d))))
        d, dd = x[:nf], x[nf:]
        if history[-1] < tol:
            return Inversion(arm, path, t, d, dd, history, "causal")
        if len(history) >= max_iterations or not np.isfinite(history[-1]):
            raise _convergence_error(history, max_iterations, tol)
