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

from cosim.errors import PlannerError
from cosim.planner import end_effector as ee
from cosim.planner.flexible_arm import load_flexible_arm
from cosim.planner.sampling import hold_means
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["plan", "inversion"]

PATHS = ("end_effector", "joint")
OVERSAMPLING = 4  # inversion samples per table step (N = 16 000 over 4 s at 1 ms)


def inversion(context):
    """(Inversion, path, table step) of the scenario's ``[planner]`` (a
    :class:`~cosim.planner.context.PlannerContext`)."""
    cfg = context.options
    plant = context.component(cfg["plant"])
    outputs, motors = list(cfg["outputs"]), list(cfg["motors"])
    variables = motors + list(cfg["motor_velocities"]) + outputs
    path = ee.OutputPath(cfg["y0"], cfg["y1"], cfg["T"], cfg["t0"], cfg["P"])
    inverted = list(cfg["joints"] or ()) if cfg["path"] == "joint" else outputs
    if cfg["path"] == "joint" and not inverted:
        raise PlannerError(f"{context.origin}: [planner] path = 'joint' needs joints (the joint angles y_d goes to)")
    arm = load_flexible_arm(plant.class_name, inverted, context.parameters(cfg["plant"]), variables, rest=path.y0)
    grid = context.grid
    window = list(cfg["window"]) if cfg["window"] is not None else [grid.start, grid.stop]
    h = grid.hold
    path.check_window(window, h)  # the jumps of y'' on the table grid: no held sample straddles one
    n = int(round((window[1] - window[0]) / h)) * int(cfg["oversampling"])
    options = {"tol": float(cfg["tolerance"]), "max_iterations": int(cfg["max_iterations"])}
    if cfg["path"] == "joint":
        return ee.integrate_causal(arm, path, window, n, **options), path, h
    result = ee.invert_periodic(arm, path, window, n, **options)
    result.check_edges(float(cfg["cut"]))
    return result, path, h


def plan(context):
    """The feedforward table (see the module docstring)."""
    result, path, h = inversion(context)
    grid = context.grid
    t = grid.times()
    if abs(t[-1] - grid.stop) > 1e-9 * h:
        raise PlannerError(f"{context.origin}: [simulation] stop = {grid.stop} is not on the table grid of {h:g} s")
    n_j = path.n
    tau = hold_means(result.torque, t[:-1], h)
    tau = np.hstack([tau, result.torque(t[-1:])])  # the last row acts over no step
    e = result.evaluate(t)
    cols = {"time": t}
    cols.update({f"tau_d[{i + 1}]": tau[i] for i in range(n_j)})
    cols.update({f"theta_d[{i + 1}]": e["variables"][i] for i in range(n_j)})
    cols.update({f"dtheta_d[{i + 1}]": e["variables"][n_j + i] for i in range(n_j)})
    y = path.jet(t)
    cols.update({f"y_d[{i + 1}]": y[i] for i in range(n_j)})
    cols.update({f"delta_d[{j + 1}]": e["delta"][j] for j in range(result.arm.n_f)})
    return to_structured(list(cols), list(cols.values()))


plan.hold_columns = ("tau_d",)  # means over each hold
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
