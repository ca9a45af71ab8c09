"""Input shaping (Singer and Seering 1990): ZV, ZVD and EI impulse sequences, their residual
vibration, several modes by convolution, and the scenario planners that shape a command.

A shaper is a sequence of impulses (t_i, A_i), t_1 = 0, sum A_i = 1; the shaped command is the
convolution u_s(t) = sum A_i u(t - t_i). For a mode of natural frequency omega and damping zeta
the residual vibration after the last impulse, relative to a single unit impulse, is

    V(omega, zeta) = exp(-zeta omega t_N) |sum A_i exp(zeta omega t_i) exp(j omega_d t_i)|,
    omega_d = omega sqrt(1 - zeta^2).

With K = exp(-zeta pi / sqrt(1 - zeta^2)) and the damped period T_d = 2 pi / omega_d:

- ZV: A = (1, K) / (1 + K), t = (0, T_d / 2);
- ZVD: A = (1, 2K, K^2) / (1 + K)^2, t = (0, T_d / 2, T_d);
- EI (extra insensitive, vibration tolerance V_tol): V = V_tol at the design frequency, where V
  has a local maximum (dV/domega = 0), and V = 0 at two frequencies either side. Undamped this is
  A = ((1 + V_tol) / 4, (1 - V_tol) / 2, (1 + V_tol) / 4), t = (0, T / 2, T); damped, those five
  conditions are solved numerically from the undamped sequence (no curve fit).

For an undamped mode at frequency ratio r = omega / omega_design the closed forms are
ZV |cos(pi r / 2)|, ZVD cos^2(pi r / 2), EI |(1 + V_tol) / 2 cos(pi r) + (1 - V_tol) / 2|.

The scenario planners (``kind = "cosim.planner.shaping:rigid"`` and ``...:step``) are in
:mod:`cosim.planner.shaped_commands` (their options there too); they are re-exported here so
that a scenario names them from this module.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from cosim.errors import PlannerError

__all__ = ["Shaper", "zv", "zvd", "ei", "convolve", "design", "residual_vibration", "SHAPERS",
           "rigid", "step"]


@dataclass(frozen=True)
class Shaper:
    """An impulse sequence: ``times`` (s, increasing from 0) and ``amplitudes`` (sum 1)."""

    times: np.ndarray
    amplitudes: np.ndarray
    name: str = ""

    @property
    def duration(self):
        """Time of the last impulse: how much longer the shaped command is (s)."""
        return float(self.times[-1])

    def apply(self, fun, t, order=0):
        """The shaped signal sum A_i fun(t - t_i, order) at times t."""
        t = np.asarray(t, float)
        return sum(a * fun(t - ti, order) for ti, a in zip(self.times, self.amplitudes))


def _check_mode(omega, zeta):
    if not (np.isfinite(omega) and omega > 0):
        raise PlannerError(f"shaper: the mode frequency must be a finite omega > 0 rad/s (got {omega})")
    if not (np.isfinite(zeta) and 0 <= zeta < 1):
        raise PlannerError(f"shaper: the damping ratio must lie in [0, 1) (got {zeta})")
    return float(omega), float(zeta)


def _damped(omega, zeta):
    omega, zeta = _check_mode(omega, zeta)
    root = np.sqrt(1.0 - zeta ** 2)
    return np.exp(-zeta * np.pi / root), np.pi / (omega * root)   # K, half damped period


def zv(omega, zeta=0.0):
    """Zero-vibration shaper of the mode (omega rad/s, zeta): two impulses, half a damped period."""
    K, half = _damped(omega, zeta)
    return Shaper(np.array([0.0, half]), np.array([1.0, K]) / (1 + K), "ZV")


def zvd(omega, zeta=0.0):
    """Zero-vibration-and-derivative shaper: three impulses over one damped period."""
    K, half = _damped(omega, zeta)
    return Shaper(np.array([0.0, half, 2 * half]), np.array([1.0, 2 * K, K * K]) / (1 + K) ** 2, "ZVD")


def _vibration_parts(times, amps, omega, zeta):
    """Real and imaginary parts of exp(-zeta omega t_N) sum A_i exp((zeta omega + j omega_d) t_i)."""
    wd = omega * np.sqrt(1 - zeta ** 2)
    w = amps * np.exp(zeta * omega * (times - times[-1]))
    return np.sum(w * np.cos(wd * times)), np.sum(w * np.sin(wd * times))


def residual_vibration(shaper, omega, zeta=0.0):
    """V of ``shaper`` on a mode (omega rad/s, may be an array; zeta): residual amplitude after the
    last impulse over that of one unit impulse (1 = unshaped, 0 = none left)."""
    omega = np.atleast_1d(np.asarray(omega, float))
    out = np.array([np.hypot(*_vibration_parts(shaper.times, shaper.amplitudes, w, zeta)) for w in omega])
    return out if out.size > 1 else float(out[0])


def _ei_equations(x, omega, zeta, tol):
    """Residuals of the EI conditions; x = (A1, A2, t2, t3, omega_lo, omega_hi)."""
    a1, a2, t2, t3, w_lo, w_hi = x
    times, amps = np.array([0.0, t2, t3]), np.array([a1, a2, 1.0 - a1 - a2])
    v = lambda w: np.hypot(*_vibration_parts(times, amps, w, zeta))  # noqa: E731
    dw = 1e-6 * omega
    out = [v(omega) - tol, (v(omega + dw) - v(omega - dw)) / (2 * dw) * omega]
    for w in (w_lo, w_hi):  # V = 0 there: both parts vanish
        out.extend(_vibration_parts(times, amps, w, zeta))
    return out


def ei(omega, zeta=0.0, tolerance=0.05):
    """Extra-insensitive shaper: V = ``tolerance`` at omega (a local maximum), 0 at two frequencies
    around it. Closed form when undamped; for zeta > 0 solved from it (refused if it fails)."""
    omega, zeta = _check_mode(omega, zeta)
    if not 0 < tolerance < 1:
        raise PlannerError(f"EI shaper: the vibration tolerance must lie in (0, 1) (got {tolerance})")
    period = 2 * np.pi / omega
    amps = np.array([(1 + tolerance) / 4, (1 - tolerance) / 2, (1 + tolerance) / 4])
    if zeta == 0:
        return Shaper(np.array([0.0, period / 2, period]), amps, "EI")
    return _ei_damped(omega, zeta, tolerance, amps, period)


def _ei_damped(omega, zeta, tolerance, amps, period):
    shift = np.arccos(-(1 - tolerance) / (1 + tolerance)) / np.pi  # zeros of the undamped V: x = pi (1 +- ..)
    x0 = [amps[0], amps[1], period / 2, period, omega * shift, omega * (2 - shift)]
    x, _, _, msg = fsolve(_ei_equations, x0, args=(omega, zeta, tolerance), full_output=True, xtol=1e-12)
    times, a = np.array([0.0, x[2], x[3]]), np.array([x[0], x[1], 1 - x[0] - x[1]])
    residual = np.max(np.abs(_ei_equations(x, omega, zeta, tolerance)))
    if residual > 1e-8 or not (0 < x[2] < x[3]) or np.any(a <= 0):
        raise PlannerError(f"EI shaper: no solution for zeta = {zeta} at omega = {omega} rad/s "
                           f"(residual {residual:.3g}: {msg.strip()})")
    return Shaper(times, a, "EI")


def convolve(*shapers):
    """One shaper for several modes: the convolution of the sequences (times add, amplitudes multiply)."""
    if not shapers:
        raise PlannerError("convolve: no shaper given")
    times, amps = np.zeros(1), np.ones(1)
    for s in shapers:
        times = (times[:, None] + s.times[None, :]).ravel()
        amps = (amps[:, None] * s.amplitudes[None, :]).ravel()
    order = np.argsort(times, kind="stable")
    times, amps = times[order], amps[order]
    keep = np.concatenate([[True], np.diff(times) > 1e-12 * max(times[-1], 1.0)])
    groups = np.cumsum(keep) - 1
    merged = np.bincount(groups, weights=amps)
    return Shaper(times[keep], merged, "*".join(s.name for s in shapers))


SHAPERS = {"zv": zv, "zvd": zvd, "ei": ei}


def design(kind, modes, tolerance=0.05):
    """The shaper ``kind`` (zv | zvd | ei | none) for modes [(omega, zeta), ...], convolved.

    ``none`` gives the identity (one unit impulse at 0): the unshaped command.
    """
    kind = str(kind).lower()
    if kind == "none":
        return Shaper(np.zeros(1), np.ones(1), "none")
    if kind not in SHAPERS:
        raise PlannerError(f"[planner] shaper = '{kind}': one of none, {', '.join(SHAPERS)}")
    if not modes:
        raise PlannerError(f"[planner] shaper = '{kind}' needs at least one mode")
    make = SHAPERS[kind]
    parts = [make(w, z, tolerance) if kind == "ei" else make(w, z) for w, z in modes]
    shaper = convolve(*parts)
    return Shaper(shaper.times, shaper.amplitudes, kind.upper())


from cosim.planner.shaped_commands import rigid, step  # noqa: E402  the scenario planners, named from here
