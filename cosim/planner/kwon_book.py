"""The Kwon-Book experiment (Kwon and Book 1994): the acceleration profile of section 5, the inverse
dynamic trajectories of the 2-mode model, and the planners of the kb_* scenarios (Fig. 9, Fig. 10
cases a-c, Figs. 11-12: inverse feedforward + joint PD with hub friction compensation).

The model matrices are read from the inverse-model FMU (Examples.KwonBookArm2); the plant is
Examples.KwonBookArm (4 modes). Times: the tip moves over [t0, t0 + t_f]; t0 is the pre-actuation
time given by the 0.5 % rule, rounded up to a controller sample.
"""

import numpy as np
from numpy.polynomial import Polynomial
from scipy.linalg import expm, solve_discrete_are

from cosim.errors import PlannerError
from cosim.planner.flexible_link import fmu_parameters, parameter_array, source_name
from cosim.planner.rest_tails import default_duration, state_space, with_rest_tails
from cosim.planner.sampling import hold_means
from cosim.planner.stable_inversion import InversionResult, InverseSystem, invert_time_domain, truncation_window
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["AccelerationProfile", "arm_matrices", "inverse_trajectories", "discrete_lq_gain", "plan"]


class AccelerationProfile:
    """Fig. 6: four cubic segments and two constant ones; P = cubic time / total time (0..0.25).

    The acceleration rises 0 -> a over P t_f (3 x^2 - 2 x^3), stays at a for (1/2 - 2P) t_f, falls
    to 0 over P t_f, then mirrors with -a; a is set by the distance. P = 0 is bang-bang, P = 0.25
    all cubic.
    """

    def __init__(self, distance, t_f, P):
        if not 0.0 <= P <= 0.25:
            raise PlannerError(f"acceleration profile: P must lie in [0, 0.25] (got {P})")
        if not t_f > 0:
            raise PlannerError(f"acceleration profile: t_f must be > 0 (got {t_f})")
        self.distance, self.t_f, self.P = float(distance), float(t_f), float(P)
        rise = Polynomial([0, 0, 3, -2])
        shapes = [rise, Polynomial([1]), 1 - rise]
        lengths = [P, 0.5 - 2 * P, P]
        segs, start = [], 0.0
        for sign in (1.0, -1.0):
            for shape, length in zip(shapes, lengths):
                if length > 0:
                    segs.append((start * t_f, length * t_f, sign * shape))
                start += length
        self.segments = segs
        self.a_max = 1.0
        self.a_max = self.distance / self._run(np.array([t_f]), 0)[0]

    def _run(self, t, order):
        """Piecewise evaluation; each t in (0, t_f] belongs to exactly one segment (no float gaps)."""
        starts = np.array([s[0] for s in self.segments])
        index = np.clip(np.searchsorted(starts, t, side="left") - 1, 0, len(starts) - 1)
        out = np.zeros_like(t)
        v = x = 0.0
        for k, (t0, length, shape) in enumerate(self.segments):
            m = (index == k) & (t > 0)
            s = np.clip((t[m] - t0) / length, 0.0, 1.0)
            if order == 0:
                out[m] = x + v * s * length + self.a_max * length ** 2 * shape.integ(2)(s)
            elif order == 1:
                out[m] = v + self.a_max * length * shape.integ(1)(s)
            else:
                out[m] = self.a_max * shape.deriv(order - 2)(s) / length ** (order - 2)
            x += v * length + self.a_max * length ** 2 * shape.integ(2)(1.0)
            v += self.a_max * length * shape.integ(1)(1.0)
        return out

    def derivative(self, t, order=0):
        """Tip angle (order 0), velocity, acceleration, jerk at t; rest outside [0, t_f]."""
        t = np.asarray(t, float)
        out = self._run(np.atleast_1d(t), order)
        out = np.where(np.atleast_1d(t) > self.t_f, self.distance if order == 0 else 0.0, out)
        return out.reshape(t.shape)


def arm_matrices(source, overrides=None):
    """M, D, K, B and the output rows (joint, tip, strains, l) of a FlexibleLink.OneLinkAssumedModes FMU
    (``source``: its path, model description or resolved FMU, as for
    :func:`~cosim.planner.flexible_link.fmu_parameters`)."""
    p, path = fmu_parameters(source, overrides), source_name(source)
    n = int(round(p["n"])) + 1 if "n" in p else int(round(np.sqrt(sum(k.startswith("M[") for k in p))))
    mats = {k: parameter_array(p, k, (n, n), str(path)) for k in ("M", "D", "K")}
    vecs = {k: parameter_array(p, k, (n,), str(path))
            for k in ("B", "C_joint", "C_tip", "C_strain_base", "C_strain_mid")}
    if not np.allclose(vecs["C_tip"], np.eye(n)[0]):
        raise PlannerError(f"{path}: the stable inversion uses the rigid coordinate through the end point "
                           f"(C_tip = e_1); got C_tip = {vecs['C_tip']}")
    return {**mats, **vecs, "l": p["l"], "Fc": p.get("Fc", 0.0), "Bv": p.get("Bv", 0.0)}


def inverse_trajectories(arm, profile, h, window=None, level=0.005, margin=14.0, extend=0.0):
    """Time-domain inverse of ``profile`` (tip angle) on the model ``arm`` with sample time h.

    The inversion runs on [-L, t_f + L] with L = ``margin`` time constants of the slowest zero;
    then the torque is truncated by the 0.5 % rule (``level``), or to ``window`` = (pre, post)
    seconds when given (refused when too short for the rule). ``extend`` seconds are added to
    both ends of the grid (room for rest tails).

    Returns
    -------
    (InversionResult on the full grid, (t_start, t_end) of the truncated torque, InverseSystem)
    """
    system = InverseSystem(arm["M"], arm["D"], arm["K"], arm["B"], source="inverse model")
    slow = np.min(np.abs(system.eigenvalues.real))
    pre = post = margin / slow
    if window is not None:
        pre, post = window
    n_pre, n_post = int(np.ceil((pre + extend) / h)), int(np.ceil((post + extend) / h))
    n_mid = int(round(profile.t_f / h))
    t = (np.arange(n_pre + n_mid + n_post + 1) - n_pre) * h
    u = np.vstack([profile.derivative(t, k) for k in range(3)])
    result = invert_time_domain(system, t, u)
    if extend > 0:  # the rule applies to the window proper, not to the added room
        inner = (t >= -pre - 1e-9 * h) & (t <= profile.t_f + post + 1e-9 * h)
        span = truncation_window(_restrict(result, inner), level)
    else:
        span = truncation_window(result, level)
    return result, span, system


def _restrict(result, mask):
    """The InversionResult on the samples ``mask``."""
    return InversionResult(result.time[mask], result.tau[mask], result.tau_causal[mask],
                           result.tau_anticausal[mask], result.q[:, mask], result.dq[:, mask], result.note)


def discrete_lq_gain(arm, h, Q, R):
    """Discrete LQ gain (ZOH at sample time h) of the model ``arm``: tau = -K x, x = (q, q')."""
    A, b = state_space(arm["M"], arm["D"], arm["K"], arm["B"])
    m = A.shape[0]
    big = expm(np.block([[A, b[:, None]], [np.zeros((1, m + 1))]]) * h)
    Ad, Bd = big[:m, :m], big[:m, m:]
    Q, R = np.diag(np.asarray(Q, float)), np.atleast_2d(float(R))
    P = solve_discrete_are(Ad, Bd, Q, R)
    return np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad).ravel()


def _inverse_on_grid(arm, profile, h_table, cfg):
    """Inverse trajectories with ``oversampling`` inversion samples per table sample, its torque cut
    to the window of the truncation rule (tails = "truncate", the paper's) or completed by exact
    rest transfers of ``tail_duration`` s before and after it (tails = "rest")."""
    h, level = h_table / int(cfg["oversampling"]), float(cfg["truncation"])
    tails = cfg["tails"]
    if tails not in ("truncate", "rest"):
        raise PlannerError(f"[planner] tails = '{tails}': one of truncate, rest")
    if tails == "truncate":
        result, (t_s, t_e), system = inverse_trajectories(arm, profile, h, cfg["window"], level)
        keep = (result.time >= t_s - 1e-12) & (result.time <= t_e + 1e-12)
        return result, np.where(keep, result.tau, 0.0), (t_s, t_e), system
    duration = _tail_duration(cfg, arm, h)
    result, span, system = inverse_trajectories(arm, profile, h, cfg["window"], level,
                                                extend=duration + 2 * h_table)
    result, acting = with_rest_tails(result, span, arm["M"], arm["D"], arm["K"], arm["B"], duration)
    return result, result.tau, acting, system


def _tail_duration(cfg, arm, h):
    """[planner] tail_duration (s), checked; default: one period of the slowest mode of ``arm``."""
    value = cfg["tail_duration"]
    if value is None:
        return default_duration(arm["K"], arm["M"])
    try:
        duration = float(value)
    except (TypeError, ValueError):
        raise PlannerError(f"[planner] tail_duration = {value!r}: a time in s") from None
    if not (np.isfinite(duration) and duration > 0):
        raise PlannerError(f"[planner] tail_duration = {value}: must be a finite time > 0 s")
    needed = 2 * len(arm["B"]) + 2
    if duration / h < needed:
        raise PlannerError(f"[planner] tail_duration = {value} s is {duration / h:.3g} inversion steps of "
                           f"{h:.3g} s; the {needed - 2} states of the inverse model need at least {needed}: "
                           "lengthen it or raise [planner] oversampling")
    return duration


def _table_sample(t_fine, values, t_table):
    """Value at each table time (the end values outside the fine grid)."""
    return np.interp(t_table, t_fine, values, left=values[0], right=values[-1])


def _hold_mean(t_fine, values, starts, hold, h_fine):
    """The exact mean over [t_k, t_k + hold] of the linear interpolant of the fine samples (0
    outside them): :func:`~cosim.planner.sampling.hold_means` with one panel per fine interval, so
    each panel is one piece of the interpolant (the fine grid's knots fall on the table grid)."""
    panels = max(1, int(round(hold / h_fine)))
    return hold_means(lambda s: np.interp(s, t_fine, values, left=0.0, right=0.0), starts, hold, nodes=1,
                      panels=panels)


def _references(cfg, arm, profile, t_rel, starts, h, every_h, lead):
    """Reference columns of the case ``cfg['case']`` on the plant grid t_rel (relative to the
    motion start); the torque is the mean over the controller sample holding each row (``starts``,
    relative, of length ``every_h``). ``lead``: the time from the run's start to the motion's."""
    case = cfg["case"]
    if case not in ("open_loop", "step", "nominal", "inverse"):
        raise PlannerError(f"[planner] case = '{case}': one of open_loop, step, nominal, inverse")
    res, tau, span, _ = _inverse_on_grid(arm, profile, h, cfg)
    if -span[0] > lead + 1e-12:
        tails = " and the rest tail" if cfg["tails"] == "rest" else ""
        since = "" if lead == float(cfg["t0"]) else f" (from [simulation] start: {lead:g} s)"
        raise PlannerError(f"[planner] t0 = {cfg['t0']} s{since} is shorter than the pre-actuation window "
                           f"{-span[0]:.4g} s of the {100 * float(cfg['truncation']):g} % rule{tails}")
    nq = res.q.shape[0]
    x = {f"x_d[{i + 1}]": _table_sample(res.time, np.vstack([res.q, res.dq])[i], t_rel) for i in range(2 * nq)}
    cj = arm["C_joint"]
    cols = {"tau_d[1]": _hold_mean(res.time, tau, starts, every_h, h / int(cfg["oversampling"])),
            "theta_d[1]": _table_sample(res.time, cj @ res.q, t_rel),
            "dtheta_d[1]": _table_sample(res.time, cj @ res.dq, t_rel)}
    y, v = profile.derivative(t_rel, 0), profile.derivative(t_rel, 1)
    if case in ("step", "nominal"):
        y_ref = np.where(t_rel >= 0, profile.distance, 0.0) if case == "step" else y
        v_ref = np.zeros_like(t_rel) if case == "step" else v
        cols = {"tau_d[1]": np.zeros_like(t_rel), "theta_d[1]": y_ref, "dtheta_d[1]": v_ref}
        x = {k: np.zeros_like(t_rel) for k in x}
        x["x_d[1]"], x[f"x_d[{nq + 1}]"] = y_ref, v_ref
    cols.update(x)
    cols["y_tip_d[1]"] = y
    for name, key in (("strain_base_d[1]", "C_strain_base"), ("strain_mid_d[1]", "C_strain_mid")):
        cols[name] = _table_sample(res.time, arm[key] @ res.q, t_rel)
    return cols


def plan(context):
    """Planner of the kb_* scenarios.

    ``[planner]``: inverse_model (component name or Modelica class of the inverse model, default
    Examples.KwonBookArm2), controller (its ``every`` sets the table sample; none: the plant step),
    distance (tip angle, rad), t_f, P, t0 (motion start; must cover the pre-actuation), case
    (open_loop | step | nominal | inverse), truncation (0.005), window ([pre, post] s, optional),
    oversampling (inversion samples per table sample), tails ("truncate": the paper's cut at the
    window edges | "rest": exact transfers to rest there, :mod:`cosim.planner.rest_tails`),
    tail_duration (s; default one period of the slowest flexible mode of the inverse model).
    """
    cfg = context.options
    model = cfg["inverse_model"]
    inverse = context.component(model) if model in context.settings["components"] else context.model(model)
    arm = arm_matrices(inverse)
    profile = AccelerationProfile(cfg["distance"], cfg["t_f"], cfg["P"])
    if profile.P == 0.0:
        raise PlannerError("[planner] P = 0 is the bang-bang profile: its acceleration jumps, so the inverse "
                           "torque (feedthrough F_i2 y'') jumps by F_i2 a_max; the inversion needs a "
                           "continuous acceleration (P > 0)")
    grid, t0 = context.grid, float(cfg["t0"])
    t = grid.times(base=True)
    cols = {"time": t, **_references(cfg, arm, profile, t - t0, grid.sample_starts(t) - t0, grid.step, grid.hold,
                                     t0 - grid.start)}
    return to_structured(list(cols), list(cols.values()))


plan.hold_columns = ("tau_d",)  # means over each hold
plan.options = {  # the [planner] keys it reads (lq_q, lq_r document the LQ gain, checked by the tests)
    "controller": Key("string", "the controller's component (its `every` sets the table's sample)"),
    "case": Key("string", "which feedforward", choices=("open_loop", "step", "nominal", "inverse"),
                default="inverse"),
    "distance": Key("number", "tip angle of the move (rad)", required=True),
    "t_f": Key("number", "duration of the move (s); t0 + t_f <= stop", required=True, minimum=0.0, above=True),
    "P": Key("number", "cubic fraction of the acceleration profile (Fig. 6; 0: bang-bang, refused)",
             required=True, minimum=0.0, maximum=0.25),
    "t0": Key("number", "start of the move (s); covers the pre-actuation", required=True, minimum=0.0),
    "inverse_model": Key("string", "component or Modelica class of the inverse model",
                         default="FlexArms.Examples.KwonBookArm2"),
    "oversampling": Key("integer", "inversion samples per table sample", minimum=1, default=10),
    "truncation": Key("number", "relative size at which the inverse's tails are cut", minimum=0.0, above=True,
                      maximum=1.0, default=0.005),
    "window": Key("numbers", "[pre, post] window of the inversion (s)", minimum=0.0),
    "tails": Key("string", "the paper's cut at the window edges, or exact transfers to rest",
                 choices=("truncate", "rest"), default="truncate"),
    "tail_duration": Key("number", "duration of a rest tail (s; default one period of the slowest mode)",
                         minimum=0.0, above=True),
    "lq_q": Key("numbers", "diagonal of the LQ weight Q (documents the gain Kx)"),
    "lq_r": Key("number", "LQ weight R (documents the gain Kx)", minimum=0.0, above=True),
}
