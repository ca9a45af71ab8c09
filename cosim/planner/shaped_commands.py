"""Shaped commands for scenarios: the rigid-model reference that a joint PD tracks, and a step.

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
from cosim.planner.flexible_link import fmu_parameters, parameter_array, sample_mean, structured
from cosim.planner.profiles import RestToRest
from cosim.planner.rest_tails import state_space
from cosim.planner.shaping import design

__all__ = ["linear_arm", "closed_loop_modes", "rigid_inertia", "rigid", "step"]


def linear_arm(path, overrides=None):
    """M, D, K, B, C_joint of a one-link plant FMU: FlexibleLink.OneLinkModal (J0, omega, zeta,
    dphi0) or FlexibleLink.OneLinkAssumedModes (M, D, K, B, C_joint)."""
    p = fmu_parameters(path, overrides)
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


def _gains(scenario, fmu_dir, name):
    from cosim.fmus import fmu_path

    comp = scenario["components"].get(name)
    if comp is None:
        raise PlannerError(f"{scenario.path}: [planner] controller = '{name}' is not a component")
    p = fmu_parameters(fmu_path(comp, fmu_dir), comp.get("parameters"))
    for kp, kd in (("Kp", "Kd"), ("Kx[1]", "Kx[2]")):
        if kp in p and kd in p:
            return p[kp], p[kd]
    raise PlannerError(f"{scenario.path}: controller '{name}' has neither Kp, Kd nor Kx[1], Kx[2]")


def _modes(cfg, scenario, fmu_dir, arm):
    """The (omega, zeta) list the shaper is designed for."""
    if "frequency" in cfg:
        w = np.atleast_1d(np.asarray(cfg["frequency"], float))
        z = np.broadcast_to(np.asarray(cfg.get("damping", 0.0), float), w.shape)
        return list(zip(w, z))
    Kp, Kd = _gains(scenario, fmu_dir, cfg["controller"]) if cfg.get("controller") else (0.0, 0.0)
    modes = closed_loop_modes(arm, Kp, Kd)
    chosen = []
    for index in cfg.get("modes", [1]):
        if not (isinstance(index, int) and 1 <= index <= len(modes)):
            raise PlannerError(f"{scenario.path}: [planner] modes: {index!r} is not a mode (1..{len(modes)})")
        chosen.append(modes[index - 1])
    return chosen


def _profile(cfg, scenario):
    """The unshaped joint motion: ``profile = "polynomial"`` (theta0, theta1, T, r) or
    ``"kwon_book"`` (distance, t_f, P: the acceleration profile of Kwon and Book)."""
    kind = cfg.get("profile", "polynomial")
    if kind == "polynomial":
        p = RestToRest(cfg.get("theta0", 0.0), cfg["theta1"], cfg["T"], int(cfg.get("r", 4)))
        return lambda t, order: p.derivative(t, order)
    if kind == "kwon_book":
        from cosim.planner.kwon_book import AccelerationProfile

        p = AccelerationProfile(cfg["distance"], cfg["t_f"], cfg["P"])
        return lambda t, order: p.derivative(t, order)
    raise PlannerError(f"{scenario.path}: [planner] profile = '{kind}': one of polynomial, kwon_book")


def _grid(scenario, cfg):
    every = scenario["components"].get(cfg.get("controller", ""), {}).get("every", 1)
    h = scenario["simulation"]["step"]
    t = np.arange(int(round(scenario["simulation"]["stop"] / h)) + 1) * h
    return t, h, h * every


def rigid(scenario, fmu_dir):
    """Planner ``cosim.planner.shaping:rigid``: the rigid-model command, shaped.

    ``[planner]``: plant, controller, shaper (none | zv | zvd | ei), tolerance (EI, 0.05), modes
    (closed-loop flexible modes to shape, 1 = slowest) or frequency / damping, profile
    (polynomial: theta0, theta1, T, r | kwon_book: distance, t_f, P), t0 (motion start).
    """
    from cosim.fmus import fmu_path

    cfg = scenario["planner"]
    plant = scenario["components"][cfg["plant"]]
    arm = linear_arm(fmu_path(plant, fmu_dir), plant.get("parameters"))
    shaper = design(cfg.get("shaper", "none"), _modes(cfg, scenario, fmu_dir, arm), cfg.get("tolerance", 0.05))
    motion, J = _profile(cfg, scenario), rigid_inertia(arm)
    t, h, every_h = _grid(scenario, cfg)
    rel = t - float(cfg.get("t0", 0.0))
    starts = np.floor(t / every_h + 1e-9) * every_h - float(cfg.get("t0", 0.0))
    torque = lambda s: J * shaper.apply(motion, s, 2)  # noqa: E731
    theta, dtheta = shaper.apply(motion, rel, 0), shaper.apply(motion, rel, 1)
    return structured({"time": t, "tau_d[1]": sample_mean(torque, starts, every_h), "theta_d[1]": theta,
                       "dtheta_d[1]": dtheta, "y_d[1]": theta, "y_tip_d[1]": theta})


def step(scenario, fmu_dir):
    """Planner ``cosim.planner.shaping:step``: a unit step at t0 (``height``), shaped for the plant's
    ``omega`` and ``zeta`` parameters (a one-mode plant) or the given frequency / damping."""
    from cosim.fmus import fmu_path

    cfg = scenario["planner"]
    if "frequency" in cfg:
        modes = _modes(cfg, scenario, fmu_dir, None)
    else:
        plant = scenario["components"][cfg["plant"]]
        p = fmu_parameters(fmu_path(plant, fmu_dir), plant.get("parameters"))
        modes = [(p["omega"], p.get("zeta", 0.0))]
    shaper = design(cfg.get("shaper", "none"), modes, cfg.get("tolerance", 0.05))
    t, _, _ = _grid(scenario, cfg)
    height = float(cfg.get("height", 1.0))
    unit = lambda s, order: np.where(s >= -1e-12, height, 0.0)  # noqa: E731
    return structured({"time": t, "u[1]": shaper.apply(unit, t - float(cfg.get("t0", 0.0)))})
