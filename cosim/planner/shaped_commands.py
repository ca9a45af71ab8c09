"""Shaped commands for scenarios: the rigid-model reference that a joint PD tracks, and a step.

The scenario planners are named from :mod:`cosim.planner.shaping` (``kind =
"cosim.planner.shaping:rigid"``, ``...:step``), which imports them from here.

The shaper is designed for the modes the command excites: those of the closed loop of the
nominal plant (its linear model read from the plant FMU's model description) and the joint PD
(gains from the controller component), at the controller's gains, ignoring sampling and the
(compensated) hub friction. ``modes = [1]`` shapes the slowest flexible closed-loop mode; several
indices convolve one shaper per mode. A scenario may instead give ``frequency`` (rad/s, a list
for several modes) and ``damping`` explicitly.

Table columns of :func:`rigid`: tau_d[1] (rigid-model torque J theta_d'', mean over each controller
sample), theta_d[1], dtheta_d[1] (the shaped joint reference), y_d[1] and y_tip_d[1] (the shaped
motion, which a rigid arm's tip follows). :func:`step` gives u[1] (a shaped unit step).
"""

import numpy as np
from scipy.linalg import null_space

from cosim.errors import PlannerError
from cosim.planner.flexible_link import fmu_parameters, parameter_array, source_name
from cosim.planner.profiles import RestToRest
from cosim.planner.rest_tails import state_space
from cosim.planner.sampling import hold_means
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["linear_arm", "closed_loop_modes", "rigid_inertia", "rigid", "step", "RIGID_OPTIONS", "STEP_OPTIONS"]


def linear_arm(source, overrides=None):
    """M, D, K, B, C_joint of a one-link plant FMU: FlexibleLink.OneLinkModal (J0, omega, zeta,
    dphi0) or FlexibleLink.OneLinkAssumedModes (M, D, K, B, C_joint); ``source``: its path, model
    description or resolved FMU."""
    p, path = fmu_parameters(source, overrides), source_name(source)
    if "J0" in p and "omega[1]" in p:
        n = sum(1 for k in p if k.startswith("omega["))
        w, z, b = (parameter_array(p, k, (n,), str(path)) for k in ("omega", "zeta", "dphi0"))
        return {"M": np.diag(np.concatenate([[p["J0"]], np.ones(n)])),
                "D": np.diag(np.concatenate([[0.0], 2 * z * w])), "K": np.diag(np.concatenate([[0.0], w ** 2])),
                "B": np.concatenate([[1.0], b]), "C_joint": np.concatenate([[1.0], b])}
    if "M[1,1]" in p:
        m = int(round(np.sqrt(sum(k.startswith("M[") for k in p))))
        mats = {k: parameter_array(p, k, (m, m), str(path)) for k in ("M", "D", "K")}
        return {**mats, **{k: parameter_array(p, k, (m,), str(path)) for k in ("B", "C_joint")}}
    raise PlannerError(f"{path}: not a one-link flexible model (needs J0 and omega[i], or M, D, K, B, C_joint)")


def rigid_inertia(arm):
    """Inertia of the rigid motion (the null space of K) seen at the joint angle."""
    rigid = null_space(arm["K"])
    if rigid.shape[1] != 1:
        raise PlannerError(f"rigid command: the stiffness matrix must have one rigid mode (it has {rigid.shape[1]})")
    v = rigid[:, 0] / (arm["C_joint"] @ rigid[:, 0])
    return float(v @ arm["M"] @ v)


def closed_loop_modes(arm, Kp, Kd):
    """(omega, zeta) of the oscillatory closed-loop modes with tau = Kp (theta_d - theta) + Kd (...),
    slowest first. With a joint PD the rigid and flexible motions mix: the slowest pair is the
    first flexible (clamped-like) mode when the gains are soft, as in the papers' scenarios."""
    A, b = state_space(arm["M"], arm["D"], arm["K"], arm["B"])
    gain = np.concatenate([Kp * arm["C_joint"], Kd * arm["C_joint"]])
    lam = np.linalg.eigvals(A - np.outer(b, gain))
    pairs = lam[lam.imag > 1e-9]
    if np.any(lam.real > 1e-9):
        raise PlannerError(f"rigid command: the closed loop with Kp = {Kp}, Kd = {Kd} is unstable")
    if len(pairs) == 0:
        raise PlannerError(f"rigid command: the closed loop with Kp = {Kp}, Kd = {Kd} has no oscillatory mode")
    pairs = pairs[np.argsort(np.abs(pairs))]
    return [(float(abs(s)), float(-s.real / abs(s))) for s in pairs]


def _gains(context, name):
    settings = context.component_settings(name)
    p = fmu_parameters(context.component(name), context.parameters(name))
    for kp, kd in (("Kp", "Kd"), ("Kx[1]", "Kx[2]")):
        if kp in p and kd in p:
            return p[kp], p[kd]
    raise PlannerError(f"{context.origin}: controller '{name}' ({settings.get('model', settings.get('fmu'))}) "
                       "has neither Kp, Kd nor Kx[1], Kx[2]")


def _modes(context, arm):
    """The (omega, zeta) list the shaper is designed for."""
    cfg = context.options
    if cfg["frequency"] is not None:
        w = np.atleast_1d(np.asarray(cfg["frequency"], float))
        z = np.broadcast_to(np.asarray(cfg["damping"], float), w.shape)
        return list(zip(w, z))
    Kp, Kd = _gains(context, cfg["controller"]) if cfg["controller"] else (0.0, 0.0)
    modes = closed_loop_modes(arm, Kp, Kd)
    chosen = []
    for index in cfg["modes"]:
        if not 1 <= index <= len(modes):
            raise PlannerError(f"{context.origin}: [planner] modes: {index!r} is not a mode (1..{len(modes)})")
        chosen.append(modes[index - 1])
    return chosen


def _profile(context):
    """The unshaped joint motion: ``profile = "polynomial"`` (theta0, theta1, T, r) or
    ``"kwon_book"`` (distance, t_f, P: the acceleration profile of Kwon and Book)."""
    cfg = context.options
    needed = ("theta1", "T") if cfg["profile"] == "polynomial" else ("distance", "t_f", "P")
    missing = [k for k in needed if cfg[k] is None]
    if missing:
        raise PlannerError(f"{context.origin}: [planner] profile = '{cfg['profile']}' needs {', '.join(missing)}")
    if cfg["profile"] == "polynomial":
        p = RestToRest(cfg["theta0"], cfg["theta1"], cfg["T"], int(cfg["r"]))
        return lambda t, order: p.derivative(t, order)
    from cosim.planner.kwon_book import AccelerationProfile

    p = AccelerationProfile(cfg["distance"], cfg["t_f"], cfg["P"])
    return lambda t, order: p.derivative(t, order)


def _t0(context):
    """Start of the motion: ``[planner] t0``, else the run's start."""
    t0 = context.options["t0"]
    return context.grid.start if t0 is None else float(t0)


def rigid(context):
    """Planner ``cosim.planner.shaping:rigid``: the rigid-model command, shaped.

    ``[planner]``: plant, controller, shaper (none | zv | zvd | ei), tolerance (EI, 0.05), modes
    (closed-loop flexible modes to shape, 1 = slowest) or frequency / damping, profile
    (polynomial: theta0, theta1, T, r | kwon_book: distance, t_f, P), t0 (motion start).
    """
    from cosim.planner.shaping import design

    cfg = context.options
    arm = linear_arm(context.component(cfg["plant"]), context.parameters(cfg["plant"]))
    shaper = design(cfg["shaper"], _modes(context, arm), cfg["tolerance"])
    motion, J = _profile(context), rigid_inertia(arm)
    grid, t0 = context.grid, _t0(context)
    t = grid.times(base=True)
    torque = lambda s: J * shaper.apply(motion, s, 2)  # noqa: E731
    theta, dtheta = shaper.apply(motion, t - t0, 0), shaper.apply(motion, t - t0, 1)
    return to_structured(["time", "tau_d[1]", "theta_d[1]", "dtheta_d[1]", "y_d[1]", "y_tip_d[1]"],
                         [t, hold_means(torque, grid.sample_starts(t) - t0, grid.hold), theta, dtheta, theta, theta])


def step(context):
    """Planner ``cosim.planner.shaping:step``: a unit step at t0 (``height``), shaped for the plant's
    ``omega`` and ``zeta`` parameters (a one-mode plant) or the given frequency / damping."""
    from cosim.planner.shaping import design

    cfg = context.options
    if cfg["frequency"] is not None:
        modes = _modes(context, None)
    else:
        if cfg["plant"] is None:
            raise PlannerError(f"{context.origin}: [planner] needs plant (its omega, zeta) or frequency")
        p = fmu_parameters(context.component(cfg["plant"]), context.parameters(cfg["plant"]))
        modes = [(p["omega"], p.get("zeta", 0.0))]
    shaper = design(cfg["shaper"], modes, cfg["tolerance"])
    t = context.grid.times(base=True)
    height = float(cfg["height"])
    unit = lambda s, order: np.where(s >= -1e-12, height, 0.0)  # noqa: E731
    return to_structured(["time", "u[1]"], [t, shaper.apply(unit, t - _t0(context))])


_SHAPER = {
    "plant": Key("string", "the arm's component (its linear model)"),
    "shaper": Key("string", "the impulse sequence", choices=("none", "zv", "zvd", "ei"), default="none"),
    "tolerance": Key("number", "EI: vibration tolerance V_tol", minimum=0.0, above=True, maximum=1.0, default=0.05),
    "frequency": Key("numbers", "mode frequencies to shape (rad/s), instead of the closed-loop modes",
                     minimum=0.0, above=True),
    "damping": Key("numbers", "damping ratios of those modes", minimum=0.0, default=0.0),
    "t0": Key("number", "start of the motion (s; default [simulation] start)", minimum=0.0),
}
RIGID_OPTIONS = {
    **_SHAPER,
    "plant": Key("string", "the arm's component (its linear model)", required=True),
    "controller": Key("string", "the joint PD's component: its gains set the closed-loop modes, its `every` "
                      "the torque's sample"),
    "modes": Key("integers", "closed-loop flexible modes to shape (1: the slowest)", minimum=1, default=[1]),
    "profile": Key("string", "the unshaped motion", choices=("polynomial", "kwon_book"), default="polynomial"),
    "theta0": Key("number", "polynomial: joint angle at the start (rad)", default=0.0),
    "theta1": Key("number", "polynomial: joint angle at the end (rad)"),
    "T": Key("number", "polynomial: duration of the move (s)", minimum=0.0, above=True),
    "r": Key("integer", "polynomial: derivatives zero at both ends", minimum=1, default=4),
    "distance": Key("number", "kwon_book: tip angle of the move (rad)"),
    "t_f": Key("number", "kwon_book: duration of the move (s)", minimum=0.0, above=True),
    "P": Key("number", "kwon_book: cubic fraction of the acceleration profile", minimum=0.0, maximum=0.25),
}
STEP_OPTIONS = {
    **_SHAPER,
    "height": Key("number", "the step's height", default=1.0),
}
rigid.options, rigid.hold_columns = RIGID_OPTIONS, ("tau_d",)  # the [planner] keys; the means over each hold
step.options = STEP_OPTIONS
