"""Reference table of the ``hybrid_linearizing`` scenario, and the motor-PD feedforward.

Columns: ``y_d[i], dy_d[i], ddy_d[i], d3y_d[i], d4y_d[i]`` (i = 1, 2: the references of the
linearizing controller, outputs y = (q1, q3)), and for the motor PD (23) + feedforward on the same
arm and task ``tau_d[i], theta_d[i], dtheta_d[i]`` (motor coordinates: q1 for the direct-drive
joint 1, q2 for the rotor of joint 2), from the exact inversion of the HybridPlanar equations
(section 5 of De Luca; written here as printed, independently of the symbolic Lie machinery):

    q2 = NT (q3 + phi / K),  phi = (A2 + A3 cos q3) q1'' + A2 q3'' + A3 sin q3 q1'^2     (row 3)
    tau1 = (A1 + 2 A3 cos q3) q1'' + JR1 q2'' + (A2 + A3 cos q3) q3'' - A3 sin q3 (2 q1' q3' + q3'^2)
    tau2 = JR1 (q1'' + q2'') - K/NT (q3 - q2/NT)

q2'' needs y up to its 4th derivative (CasADi differentiates phi along the jet). The parameters
come from the plant FMU's model description (start values) with the scenario's overrides.

Hold-aware (``hold_aware = true``, the default): the master holds each controller output over
the controller's sample h (the grid's hold). tau_d (for the motor PD) is the mean of the inverse
torque over [t_k, t_k + h] (:func:`cosim.planner.sampling.hold_means`). The linearizing controller
approximates its own mean over the hold by the one-node Gauss rule, the midpoint: it evaluates
its law at x + h_hold x' with h_hold = h/2, so its references, the ``*_mid`` columns, are the same
rule's node values, y_d^[k](t_k + h/2) (``hold_means`` with one node). The planner sets the
controller's ``h_hold`` to h/2 from the grid (a :class:`~cosim.planner.context.Plan` parameter; a
different value in the scenario is an error); ``hold_aware = false`` sets it to 0 (the
continuous law, references at t_k). y_d (for the metrics), theta_d and dtheta_d (compared with
the plant at t) stay at t.

Reference kinds (``[planner] reference``): ``rest_to_rest`` (per output q0, q1, T, delay, from
cosim.planner.profiles.RestToRest with smoothness r) and ``pulse`` (y_d^[4] = amplitude on
[t0, t1) for one output, lower derivatives 0: with zero outer-loop gains v is that pulse).
"""

import casadi as ca
import numpy as np
from fmpy import read_model_description

from cosim.errors import PlannerError
from cosim.planner.context import Plan
from cosim.planner.profiles import RestToRest
from cosim.planner.sampling import hold_means
from cosim.scenario_schema import Key
from cosim.traces.io import to_structured

__all__ = ["PARAMETERS", "plant_parameters", "reference_jets", "inverse_dynamics", "plan", "COLUMNS"]

PARAMETERS = ("JR0", "JR1", "JRp", "m1", "mp", "l1", "l2", "K", "NT")
DERIVS = ("y_d", "dy_d", "ddy_d", "d3y_d", "d4y_d")
COLUMNS = [f"{d}[{i}]" for d in DERIVS for i in (1, 2)] + \
          [f"{d}_mid[{i}]" for d in DERIVS for i in (1, 2)] + \
          [f"{c}[{i}]" for c in ("tau_d", "theta_d", "dtheta_d") for i in (1, 2)]


def plant_parameters(source, overrides=None):
    """HybridPlanar parameters (and A1, A2, A3) from the FMU's start values and ``overrides``;
    ``source``: the FMU's path or a resolved FMU of the planner context."""
    md = source.model_description if hasattr(source, "model_description") else read_model_description(str(source))
    p = {v.name: float(v.start) for v in md.modelVariables if v.name in PARAMETERS}
    missing = set(PARAMETERS) - set(p)
    if missing:
        raise PlannerError(f"{getattr(source, 'fmu', source)}: not a HybridPlanar model "
                           f"(no {', '.join(sorted(missing))})")
    p.update({k: float(v) for k, v in (overrides or {}).items() if k in PARAMETERS})
    p["A1"] = p["JR0"] + p["JR1"] + p["JRp"] + p["m1"] * p["l1"] ** 2 + p["mp"] * (p["l1"] ** 2 + p["l2"] ** 2)
    p["A2"] = p["JRp"] + p["mp"] * p["l2"] ** 2
    p["A3"] = p["mp"] * p["l1"] * p["l2"]
    return p


def _profile_jets(spec, t, r):
    """(5, len(t)) jet of one output from {q0, q1, T, delay}."""
    prof = RestToRest(spec.get("q0", 0.0), spec.get("q1", 0.0), spec.get("T", 1.0), r)
    s = t - spec.get("delay", 0.0)
    return np.array([prof.derivative(s, k) for k in range(5)])


def reference_jets(planner, t):
    """Array (2, 5, len(t)): y_d and its 4 derivatives for both outputs."""
    kind = planner.get("reference", "rest_to_rest")
    if kind == "rest_to_rest":
        r = planner.get("smoothness", 4)
        if r < 4:
            raise PlannerError(f"the linearizing controller needs y_d^[4]: smoothness {r} < 4")
        return np.array([_profile_jets(planner.get(f"y{i}", {}), t, r) for i in (1, 2)])
    if kind == "pulse":
        jets = np.zeros((2, 5, len(t)))
        out = int(planner.get("output", 1)) - 1
        jets[out, 4] = np.where((t >= planner["t0"]) & (t < planner["t1"]), planner["amplitude"], 0.0)
        return jets
    raise PlannerError(f"unknown reference '{kind}' (rest_to_rest or pulse)")


def _inverse_function(p):
    """CasADi function jet (2x5) -> (q2, dq2, tau1, tau2) for parameters p."""
    y = ca.SX.sym("y", 2, 5)
    shift = ca.horzcat(y[:, 1:], ca.SX.zeros(2, 1))
    vec, dvec = ca.vec(y), ca.vec(shift)
    dt = lambda e: ca.jtimes(e, vec, dvec)
    q1, dq1, ddq1 = y[0, 0], y[0, 1], y[0, 2]
    q3, dq3, ddq3 = y[1, 0], y[1, 1], y[1, 2]
    c3, s3 = ca.cos(q3), ca.sin(q3)
    phi = (p["A2"] + p["A3"] * c3) * ddq1 + p["A2"] * ddq3 + p["A3"] * s3 * dq1 ** 2
    q2 = p["NT"] * (q3 + phi / p["K"])
    dq2, ddq2 = dt(q2), dt(dt(q2))
    tau1 = ((p["A1"] + 2 * p["A3"] * c3) * ddq1 + p["JR1"] * ddq2 + (p["A2"] + p["A3"] * c3) * ddq3
            - p["A3"] * s3 * (2 * dq1 * dq3 + dq3 ** 2))
    tau2 = p["JR1"] * (ddq1 + ddq2) - p["K"] / p["NT"] * (q3 - q2 / p["NT"])
    return ca.Function("inverse", [y], [ca.vertcat(q2, dq2, tau1, tau2)])


def inverse_dynamics(p, jets):
    """q2_d, dq2_d, tau_d (2) along the jets (2, 5, n): dict of arrays."""
    fun = _inverse_function(p).map(jets.shape[2])
    out = np.array(fun(np.hstack([jets[:, :, k] for k in range(jets.shape[2])])))
    return {"q2": out[0], "dq2": out[1], "tau1": out[2], "tau2": out[3]}


def plan(context):
    """Scenario planner: ``[planner]`` plant, controller, reference and its settings.

    ``model = "nominal"`` inverts the plant's Modelica values without the scenario's parameter
    overrides of the plant (a feedforward from the nominal model on a mismatched arm).
    """
    options = context.options
    nominal = options["model"] == "nominal"
    p = plant_parameters(context.component(options["plant"]), None if nominal else context.parameters(options["plant"]))
    t, h = context.grid.times(), context.grid.hold
    jets_at = lambda s: reference_jets(options, s)  # noqa: E731
    jets = jets_at(t)
    mid = hold_means(jets_at, t, h, nodes=1) if context.hold_aware else jets
    inv = inverse_dynamics(p, jets)
    tau = hold_means(lambda s: _torques(p, jets_at(s)), t, h) if context.hold_aware else _torques(p, jets)
    columns = {f"{d}[{i}]": jets[i - 1, j] for j, d in enumerate(DERIVS) for i in (1, 2)}
    columns.update({f"{d}_mid[{i}]": mid[i - 1, j] for j, d in enumerate(DERIVS) for i in (1, 2)})
    columns.update({"tau_d[1]": tau[0], "tau_d[2]": tau[1], "theta_d[1]": jets[0, 0], "theta_d[2]": inv["q2"],
                    "dtheta_d[1]": jets[0, 1], "dtheta_d[2]": inv["dq2"]})
    table = to_structured(["time"] + COLUMNS, [t] + [columns[c] for c in COLUMNS])
    controller = context.component(options["controller"])
    if not controller.has_variable("h_hold"):
        return table
    return Plan(table, {options["controller"]: {"h_hold": h / 2 if context.hold_aware else 0.0}})


def _torques(p, jets):
    """(2, n): tau1, tau2 of the inverse dynamics along the jets."""
    inv = inverse_dynamics(p, jets)
    return np.array([inv["tau1"], inv["tau2"]])


plan.hold_columns = tuple(f"{d}_mid" for d in DERIVS) + ("tau_d",)  # hold-aware: read held
plan.options = {  # the [planner] keys it reads
    "plant": Key("string", "the arm's component", default="plant"),
    "controller": Key("string", "the controller's component: its `every` sets the hold h; a linearizing one "
                      "gets h_hold = h/2", default="controller"),
    "model": Key("string", "`nominal`: invert the Modelica values, not the scenario's parameters",
                 choices=("plant", "nominal"), default="plant"),
    "hold_aware": Key("bool", "tau_d: mean over each sample; references at its middle", default=True),
    "reference": Key("string", "desired outputs", choices=("rest_to_rest", "pulse"), default="rest_to_rest"),
    "smoothness": Key("integer", "derivatives zero at both ends (the controller needs 4)", minimum=4, default=4),
    "y1": Key("table", "rest-to-rest of output 1: {q0, q1, T, delay}"),
    "y2": Key("table", "rest-to-rest of output 2: {q0, q1, T, delay}"),
    "output": Key("integer", "pulse: the output (1 or 2)", minimum=1, maximum=2, default=1),
    "t0": Key("number", "pulse: start (s)", minimum=0.0),
    "t1": Key("number", "pulse: end (s)", minimum=0.0),
    "amplitude": Key("number", "pulse: height of the 4th derivative of y_d"),
}
