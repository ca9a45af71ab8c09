"""Scenario planner of flexarm_end_effector: end-effector (or joint) paths of a multi-link
flexible arm through :mod:`cosim.planner.end_effector`, as a feedforward table for MotorPD.

``[planner]`` keys: plant (component), controller (its ``every`` sets the table step; none: the
plant step), outputs (model variables y, one per joint), motors / motor_velocities (model
variables the motor PD measures: theta_d, dtheta_d), joints (the joint angles a joint-space
plan assigns y_d to, for path = "joint"), y0, y1, T, t0, P (the path,
:class:`~cosim.planner.end_effector.OutputPath`), window ([w0, w1] s, default the run),
oversampling (inversion samples per table step, default 4), tolerance, max_iterations, cut,
path ("end_effector": the periodic inversion | "joint": y_d assigned to the motors, eqs. 21-22).

Table columns: tau_d[i] (the mean of the torque over each table step: the drive holds it),
theta_d[i], dtheta_d[i] (the motor variables of the plan at the table times), y_d[i] (the desired
outputs), delta_d[j] (the planned deformation).
"""

import numpy as np
from fmpy import read_model_description

from cosim.errors import PlannerError
from cosim.fmus import fmu_path
from cosim.planner import end_effector as ee
from cosim.planner.flexible_arm import load_flexible_arm
from cosim.planner.flexible_link import sample_mean, structured
from cosim.scenario_schema import Key

__all__ = ["plan", "inversion", "table_step"]

PATHS = ("end_effector", "joint")
OVERSAMPLING = 4  # inversion samples per table step (N = 16 000 over 4 s at 1 ms)


def table_step(scenario):
    """The table's step: the controller's sample (plant step x its ``every``)."""
    cfg = scenario["planner"]
    every = scenario["components"].get(cfg.get("controller", ""), {}).get("every", 1)
    return scenario["simulation"]["step"] * every


def _list(cfg, key):
    value = cfg.get(key)
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise PlannerError(f"[planner] {key} must be a list of model variable names (got {value!r})")
    return value


def inversion(scenario, fmu_dir):
    """(Inversion, path, table step) of the scenario's ``[planner]``."""
    cfg = scenario["planner"]
    kind = cfg.get("path", "end_effector")
    if kind not in PATHS:
        raise PlannerError(f"[planner] path = '{kind}': one of {', '.join(PATHS)}")
    plant = scenario["components"][cfg["plant"]]
    class_name = read_model_description(str(fmu_path(plant, fmu_dir))).modelName
    outputs, motors = _list(cfg, "outputs"), _list(cfg, "motors")
    variables = motors + _list(cfg, "motor_velocities") + outputs
    path = ee.OutputPath(cfg["y0"], cfg["y1"], cfg["T"], cfg["t0"], cfg.get("P", 0.0))
    inverted = _list(cfg, "joints") if kind == "joint" else outputs
    arm = load_flexible_arm(class_name, inverted, plant.get("parameters"), variables, rest=path.y0)
    sim = scenario["simulation"]
    window = cfg.get("window", [sim.get("start", 0.0), sim["stop"]])
    h = table_step(scenario)
    path.check_window(window, h)  # the jumps of y'' on the table grid: no held sample straddles one
    n = int(round((window[1] - window[0]) / h)) * int(cfg.get("oversampling", OVERSAMPLING))
    options = {"tol": float(cfg.get("tolerance", ee.TOLERANCE)),
               "max_iterations": int(cfg.get("max_iterations", ee.MAX_ITERATIONS))}
    if kind == "joint":
        return ee.integrate_causal(arm, path, window, n, **options), path, h
    result = ee.invert_periodic(arm, path, window, n, **options)
    result.check_edges(float(cfg.get("cut", ee.CUT)))
    return result, path, h


def plan(scenario, fmu_dir):
    """The feedforward table (see the module docstring)."""
    result, path, h = inversion(scenario, fmu_dir)
    sim = scenario["simulation"]
    t = sim.get("start", 0.0) + np.arange(int(round((sim["stop"] - sim.get("start", 0.0)) / h)) + 1) * h
    if abs(t[-1] - sim["stop"]) > 1e-9 * h:
        raise PlannerError(f"[simulation] stop = {sim['stop']} is not on the table grid of {h:g} s")
    n_j = path.n
    tau = sample_mean(result.torque, t[:-1], h)
    tau = np.hstack([tau, result.torque(t[-1:])])  # the last row acts over no step
    e = result.evaluate(t)
    cols = {"time": t}
    cols.update({f"tau_d[{i + 1}]": tau[i] for i in range(n_j)})
    cols.update({f"theta_d[{i + 1}]": e["variables"][i] for i in range(n_j)})
    cols.update({f"dtheta_d[{i + 1}]": e["variables"][n_j + i] for i in range(n_j)})
    y = path.jet(t)
    cols.update({f"y_d[{i + 1}]": y[i] for i in range(n_j)})
    cols.update({f"delta_d[{j + 1}]": e["delta"][j] for j in range(result.arm.n_f)})
    return structured(cols)


plan.options = {  # the [planner] keys it reads
    "plant": Key("string", "the arm's component", required=True),
    "controller": Key("string", "the controller's component (its `every` sets the table step)"),
    "outputs": Key("strings", "model variables y, one per joint", required=True),
    "motors": Key("strings", "motor angle variables the motor PD measures (theta_d)", required=True),
    "motor_velocities": Key("strings", "motor velocity variables (dtheta_d)", required=True),
    "joints": Key("strings", "joint angles a joint-space plan assigns y_d to (path = joint)"),
    "y0": Key("numbers", "outputs at the start", required=True),
    "y1": Key("numbers", "outputs at the end", required=True),
    "T": Key("number", "duration of the move (s); t0 + T <= stop", required=True, minimum=0.0, above=True),
    "t0": Key("number", "start of the move (s)", required=True, minimum=0.0),
    "P": Key("number", "cubic fraction of the acceleration profile (Kwon-Book Fig. 6; 0: bang-bang)",
             minimum=0.0, maximum=0.25, default=0.0),
    "window": Key("numbers", "[w0, w1] of the inversion (s; default the run)", minimum=0.0),
    "oversampling": Key("integer", "inversion samples per table step", minimum=1, default=OVERSAMPLING),
    "tolerance": Key("number", "max change of the deformation between iterations", minimum=0.0, above=True,
                     default=ee.TOLERANCE),
    "max_iterations": Key("integer", "iterations of the periodic inversion", minimum=1, default=ee.MAX_ITERATIONS),
    "cut": Key("number", "|tau| at the window edges relative to its peak", minimum=0.0, above=True, default=ee.CUT),
    "path": Key("string", "periodic end-effector inversion, or y_d assigned to the joints", choices=PATHS,
                default="end_effector"),
}
