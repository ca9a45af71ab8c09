"""Scenario planners for elastic-joint arms: feedforward tables for the motor PD (eq. 23).

``[planner] kind = "cosim.planner.elastic_joint_plans:tracking"`` (link task, also
equilibrium-to-equilibrium under gravity) or ``...:motor_trajectory`` (task on the motor side,
end of section 4.1). Tables hold, at the controller's sample times t_k (from ``[simulation]
start``), tau_d[i], theta_d[i], dtheta_d[i] (what MotorPD reads) and q_d[i], dq_d[i] (the desired
link motion, for metrics). With ``hold_aware`` (default) tau_d[i] is the mean of the torque over
[t_k, t_k + h] (:func:`cosim.planner.sampling.hold_means`): the drive holds its command over the
sample, and the mean is what makes the held torque exact on average.
"""

import numpy as np
from scipy.integrate import solve_ivp

from cosim.errors import PlannerError
from cosim.planner.context import plain
from cosim.planner.elastic_joint import Inversion, load_arm
from cosim.planner.profiles import MultiJoint, RestToRest
from cosim.planner.sampling import hold_means
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["tracking", "motor_trajectory", "equilibrium", "check_equilibrium", "table"]

EQUILIBRIUM_TOL = 1e-9


def _arm(context):
    options = context.options
    plant = context.component(options["plant"])
    parameters = options["parameters"]
    parameters = plain(parameters) if parameters is not None else context.parameters(options["plant"])
    return load_arm(plant.class_name, parameters)


def _joints(options, key, n):
    """``[planner] key`` as n joint values (one number is every joint's)."""
    value = np.atleast_1d(np.asarray(options[key], float))
    if len(value) == 1 and n > 1 and key in ("q0", "dq0"):
        value = np.full(n, value[0])
    if len(value) != n:
        raise PlannerError(f"[planner] {key} gives {len(value)} joints, the model has {n}")
    return value


def _profile(options, n, key0="q0", key1="q1"):
    q0, q1 = _joints(options, key0, n), _joints(options, key1, n)
    return MultiJoint([RestToRest(a, b, float(options["T"]), int(options["smoothness"])) for a, b in zip(q0, q1)])


def table(t, columns):
    """Structured table: ``time`` then name[i] for every (name -> (N, len(t)) array)."""
    names = ["time"] + [f"{k}[{i + 1}]" for k, v in columns.items() for i in range(len(v))]
    return to_structured(names, [t] + [row for v in columns.values() for row in v])


def equilibrium(arm, q_e):
    """(theta_e, tau_e) of the equilibrium at link angles q_e: g(q_e) = K (theta_e - q_e) = tau_e."""
    g = np.array(arm.g(np.asarray(q_e, float))).ravel()
    return np.asarray(q_e, float) + g / arm.K, g


def check_equilibrium(arm, q_e, theta_e):
    """Raise PlannerError unless (q_e, theta_e) is an equilibrium of the arm."""
    expected, g = equilibrium(arm, q_e)
    resid = arm.K * (np.asarray(theta_e, float) - np.asarray(q_e, float)) - g
    if np.max(np.abs(resid)) > EQUILIBRIUM_TOL * max(1.0, np.max(np.abs(g))):
        raise PlannerError(f"target (q = {list(q_e)}, theta = {list(theta_e)}) is not an equilibrium of "
                           f"{arm.class_name}: K (theta - q) - g(q) = {resid.tolist()} N m; the equilibrium "
                           f"motor angles at these link angles are {expected.tolist()}")


def tracking(context):
    """Link-side task: q_d rest-to-rest from q0 to q1 in T; ``mode`` exact | reduced | rigid;
    ``feedforward = false`` gives PD alone on theta_d = q_d. Optional ``theta1``: motor angles
    the move must end at (checked to be the equilibrium at q1)."""
    options = context.options
    arm = _arm(context)
    profile = _profile(options, arm.n)
    if options["theta1"] is not None:
        check_equilibrium(arm, np.atleast_1d(options["q1"]), np.atleast_1d(options["theta1"]))
    inversion = Inversion(arm, options["mode"])
    t, h = context.grid.times(), context.grid.hold
    rel = t - context.grid.start  # the move starts with the run
    ff = inversion.evaluate(profile, rel)
    if context.hold_aware:
        ff["tau_d"] = hold_means(lambda s: inversion.evaluate(profile, s)["tau_d"], rel, h)
    if not options["feedforward"]:
        ff.update(theta_d=ff["q_d"], dtheta_d=ff["dq_d"], tau_d=np.zeros_like(ff["q_d"]))
    return table(t, {k: ff[k] for k in ("tau_d", "theta_d", "dtheta_d", "q_d", "dq_d")})


_COMMON = {
    "plant": Key("string", "the arm's component", required=True),
    "controller": Key("string", "the controller's component (its `every` sets the table's sample)", required=True),
    "parameters": Key("values", "the arm's parameters for the planner (default: the plant's)"),
    "T": Key("number", "duration of the move (s); t0 + T <= stop", required=True, minimum=0.0, above=True),
    "smoothness": Key("integer", "derivatives zero at both ends (profile degree 2 r + 1)", minimum=1, default=4),
    "hold_aware": Key("bool", "torque = mean over each controller sample", default=True),
}
tracking.hold_columns = ("tau_d",)  # means over each hold
tracking.options = {  # the [planner] keys it reads
    **_COMMON,
    "q0": Key("numbers", "link angles at the start (rad), one per joint", required=True),
    "q1": Key("numbers", "link angles at the end (rad)", required=True),
    "theta1": Key("numbers", "motor angles at the end (rad), checked to be the equilibrium at q1"),
    "mode": Key("string", "inversion model", choices=("exact", "reduced", "rigid"), default="exact"),
    "feedforward": Key("bool", "false: PD alone on theta_d = q_d", default=True),
}


def _link_motion(arm, motor, q0, dq0, t_end):
    """Integrate M q'' + c + g + K (q - theta_d(t)) = 0 forward (scipy DOP853, rtol 1e-11)."""
    n = arm.n

    def rhs(t, x):
        q, dq = x[:n], x[n:]
        theta = motor.derivative(t, 0).ravel()
        f = -(np.array(arm.c(q, dq)).ravel() + np.array(arm.g(q)).ravel() + arm.K * (q - theta))
        return np.concatenate([dq, np.linalg.solve(np.array(arm.M(q)), f)])

    return solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-11,
                     atol=1e-12, dense_output=True)


def motor_trajectory(context):
    """Motor-side task: theta_d rest-to-rest from theta0 to theta1 in T; the link motion q_d from
    q0, dq0 (at [simulation] start) by forward integration; tau_d = J theta_d'' + K (theta_d - q_d)
    (reduced model)."""
    options = context.options
    arm = _arm(context)
    if arm.has_coupling:
        raise PlannerError(f"{arm.class_name}: motor-trajectory tasks use the reduced model (S = 0)")
    motor = _profile(options, arm.n, "theta0", "theta1")
    if motor.r < 2:
        raise PlannerError(f"a motor trajectory needs theta_d'' continuous: smoothness {motor.r} < 2")
    q0, dq0 = _joints(options, "q0", arm.n), _joints(options, "dq0", arm.n)
    t, h = context.grid.times(), context.grid.hold
    rel = t - context.grid.start  # the move starts with the run
    link = _link_motion(arm, motor, q0, dq0, rel[-1] + h)

    def torque(s):
        q = link.sol(s)[: arm.n]
        return arm.J[:, None] * motor.derivative(s, 2) + arm.K[:, None] * (motor.derivative(s, 0) - q)

    tau = hold_means(torque, rel, h) if context.hold_aware else torque(rel)
    states = link.sol(rel)
    return table(t, {"tau_d": tau, "theta_d": motor.derivative(rel, 0), "dtheta_d": motor.derivative(rel, 1),
                     "q_d": states[: arm.n], "dq_d": states[arm.n:]})


motor_trajectory.hold_columns = ("tau_d",)
motor_trajectory.options = {  # the [planner] keys it reads
    **_COMMON,
    "theta0": Key("numbers", "motor angles at the start (rad)", required=True),
    "theta1": Key("numbers", "motor angles at the end (rad)", required=True),
    "q0": Key("numbers", "link angles at the start (rad)", default=0.0),
    "dq0": Key("numbers", "link velocities at the start (rad/s)", default=0.0),
}
