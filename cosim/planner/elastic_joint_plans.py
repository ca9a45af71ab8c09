"""Scenario planners for elastic-joint arms: feedforward tables for the motor PD (eq. 23).

``[planner] kind = "cosim.planner.elastic_joint_plans:tracking"`` (link task, also
equilibrium-to-equilibrium under gravity) or ``...:motor_trajectory`` (task on the motor side,
end of section 4.1). Tables hold, at the controller's sample times t_k, tau_d[i], theta_d[i],
dtheta_d[i] (what MotorPD reads) and q_d[i], dq_d[i] (the desired link motion, for metrics).
With ``hold_aware`` (default) tau_d[i] is the mean of the torque over [t_k, t_k + h]: the drive
holds its command over the sample, and the mean is what makes the held torque exact on average.
"""

import numpy as np
from fmpy import read_model_description
from scipy.integrate import solve_ivp

from cosim.errors import PlannerError
from cosim.fmus import fmu_path
from cosim.planner.elastic_joint import Inversion, load_arm
from cosim.planner.profiles import MultiJoint, RestToRest
from cosim.scenario_schema import Key

__all__ = ["tracking", "motor_trajectory", "equilibrium", "check_equilibrium", "table"]

GAUSS_NODES = 8
EQUILIBRIUM_TOL = 1e-9


def _arm(scenario, fmu_dir):
    planner = scenario["planner"]
    plant = scenario["components"][planner["plant"]]
    class_name = read_model_description(str(fmu_path(plant, fmu_dir))).modelName
    parameters = planner.get("parameters", plant.get("parameters", {}))
    return load_arm(class_name, parameters)


def _profile(planner, n, key0="q0", key1="q1"):
    q0, q1 = (np.atleast_1d(np.asarray(planner[k], float)) for k in (key0, key1))
    if len(q0) != n or len(q1) != n:
        raise PlannerError(f"[planner] {key0}/{key1} give {len(q0)}/{len(q1)} joints, the model has {n}")
    r = int(planner.get("smoothness", 4))
    return MultiJoint([RestToRest(a, b, float(planner["T"]), r) for a, b in zip(q0, q1)])


def _sample_grid(scenario):
    planner = scenario["planner"]
    every = scenario["components"][planner["controller"]].get("every", 1)
    h = scenario["simulation"]["step"] * every
    n = int(round(scenario["simulation"]["stop"] / h))
    return np.arange(n + 1) * h, h


def _sample_means(fun, t, h):
    """Mean over [t_k, t_k + h] of a vector function of time, by Gauss-Legendre."""
    x, w = np.polynomial.legendre.leggauss(GAUSS_NODES)
    nodes = (t[:, None] + h * (x[None, :] + 1) / 2).ravel()
    values = fun(nodes).reshape(-1, len(t), GAUSS_NODES)
    return np.einsum("ikj,j->ik", values, w) / 2


def table(t, columns):
    """Structured table: ``time`` then name[i] for every (name -> (N, len(t)) array)."""
    fields = [("time", float)] + [(f"{k}[{i + 1}]", float) for k, v in columns.items() for i in range(len(v))]
    out = np.zeros(len(t), dtype=fields)
    out["time"] = t
    for key, values in columns.items():
        for i, row in enumerate(values):
            out[f"{key}[{i + 1}]"] = row
    return out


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


def tracking(scenario, fmu_dir):
    """Link-side task: q_d rest-to-rest from q0 to q1 in T; ``mode`` exact | reduced | rigid;
    ``feedforward = false`` gives PD alone on theta_d = q_d. Optional ``theta1``: motor angles
    the move must end at (checked to be the equilibrium at q1)."""
    planner = scenario["planner"]
    arm = _arm(scenario, fmu_dir)
    profile = _profile(planner, arm.n)
    if "theta1" in planner:
        check_equilibrium(arm, np.atleast_1d(planner["q1"]), np.atleast_1d(planner["theta1"]))
    inversion = Inversion(arm, planner.get("mode", "exact"))
    t, h = _sample_grid(scenario)
    ff = inversion.evaluate(profile, t)
    if planner.get("hold_aware", True):
        ff["tau_d"] = _sample_means(lambda s: inversion.evaluate(profile, s)["tau_d"], t, h)
    if not planner.get("feedforward", True):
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


def motor_trajectory(scenario, fmu_dir):
    """Motor-side task: theta_d rest-to-rest from theta0 to theta1 in T; the link motion q_d from
    q0, dq0 by forward integration; tau_d = J theta_d'' + K (theta_d - q_d) (reduced model)."""
    planner = scenario["planner"]
    arm = _arm(scenario, fmu_dir)
    if arm.has_coupling:
        raise PlannerError(f"{arm.class_name}: motor-trajectory tasks use the reduced model (S = 0)")
    motor = _profile(planner, arm.n, "theta0", "theta1")
    if motor.r < 2:
        raise PlannerError(f"a motor trajectory needs theta_d'' continuous: smoothness {motor.r} < 2")
    q0 = np.atleast_1d(np.asarray(planner.get("q0", np.zeros(arm.n)), float))
    dq0 = np.atleast_1d(np.asarray(planner.get("dq0", np.zeros(arm.n)), float))
    t, h = _sample_grid(scenario)
    link = _link_motion(arm, motor, q0, dq0, t[-1] + h)

    def torque(s):
        q = link.sol(s)[: arm.n]
        return arm.J[:, None] * motor.derivative(s, 2) + arm.K[:, None] * (motor.derivative(s, 0) - q)

    tau = _sample_means(torque, t, h) if planner.get("hold_aware", True) else torque(t)
    states = link.sol(t)
    return table(t, {"tau_d": tau, "theta_d": motor.derivative(t, 0), "dtheta_d": motor.derivative(t, 1),
                     "q_d": states[: arm.n], "dq_d": states[arm.n:]})


motor_trajectory.options = {  # the [planner] keys it reads
    **_COMMON,
    "theta0": Key("numbers", "motor angles at the start (rad)", required=True),
    "theta1": Key("numbers", "motor angles at the end (rad)", required=True),
    "q0": Key("numbers", "link angles at the start (rad)", default=0.0),
    "dq0": Key("numbers", "link velocities at the start (rad/s)", default=0.0),
}
