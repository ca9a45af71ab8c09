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

Hold-aware (``hold_aware = true``, the default): the master holds each controller output over a
communication step h, so the ``*_mid`` columns (what the controller reads) and tau_d are taken at
t + h/2 (the midpoint rule gives the step mean to O(h^2)); y_d (for the metrics), theta_d and
dtheta_d (compared with the plant at t) stay at t.

Reference kinds (``[planner] reference``): ``rest_to_rest`` (per output q0, q1, T, delay, from
cosim.planner.profiles.RestToRest with smoothness r) and ``pulse`` (y_d^[4] = amplitude on
[t0, t1) for one output, lower derivatives 0: with zero outer-loop gains v is that pulse).
"""

import casadi as ca
import numpy as np
from fmpy import read_model_description

from cosim.errors import PlannerError
from cosim.fmus import fmu_path
from cosim.planner.profiles import RestToRest
from cosim.scenario_schema import Key

__all__ = ["PARAMETERS", "plant_parameters", "reference_jets", "inverse_dynamics", "plan", "COLUMNS"]

PARAMETERS = ("JR0", "JR1", "JRp", "m1", "mp", "l1", "l2", "K", "NT")
DERIVS = ("y_d", "dy_d", "ddy_d", "d3y_d", "d4y_d")
COLUMNS = [f"{d}[{i}]" for d in DERIVS for i in (1, 2)] + \
          [f"{d}_mid[{i}]" for d in DERIVS for i in (1, 2)] + \
          [f"{c}[{i}]" for c in ("tau_d", "theta_d", "dtheta_d") for i in (1, 2)]


def plant_parameters(fmu_path, overrides=None):
    """HybridPlanar parameters (and A1, A2, A3) from the FMU's start values and ``overrides``."""
    md = read_model_description(str(fmu_path))
    p = {v.name: float(v.start) for v in md.modelVariables if v.name in PARAMETERS}
    missing = set(PARAMETERS) - set(p)
    if missing:
        raise PlannerError(f"{fmu_path}: not a HybridPlanar model (no {', '.join(sorted(missing))})")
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


def plan(scenario, fmu_dir):
    """Scenario planner: ``[planner]`` plant, reference and its settings.

    ``model = "nominal"`` inverts the plant's Modelica values without the scenario's parameter
    overrides of the plant (a feedforward from the nominal model on a mismatched arm).
    """
    planner = scenario["planner"]
    plant = scenario["components"][planner.get("plant", "plant")]
    nominal = planner.get("model", "plant") == "nominal"
    p = plant_parameters(fmu_path(plant, fmu_dir), None if nominal else plant.get("parameters"))
    step = scenario["simulation"]["step"]
    n = int(round(scenario["simulation"]["stop"] / step))
    t = np.arange(n + 1) * step
    jets = reference_jets(planner, t)
    shift = step / 2 if planner.get("hold_aware", True) else 0.0
    mid = reference_jets(planner, t + shift)
    inv = inverse_dynamics(p, jets)
    inv_mid = inverse_dynamics(p, mid)
    table = np.zeros(n + 1, dtype=[("time", float)] + [(c, float) for c in COLUMNS])
    table["time"] = t
    for j, d in enumerate(DERIVS):
        for i in (1, 2):
            table[f"{d}[{i}]"] = jets[i - 1, j]
            table[f"{d}_mid[{i}]"] = mid[i - 1, j]
    table["tau_d[1]"], table["tau_d[2]"] = inv_mid["tau1"], inv_mid["tau2"]
    table["theta_d[1]"], table["theta_d[2]"] = jets[0, 0], inv["q2"]
    table["dtheta_d[1]"], table["dtheta_d[2]"] = jets[0, 1], inv["dq2"]
    return table


plan.options = {  # the [planner] keys it reads
    "plant": Key("string", "the arm's component", default="plant"),
    "model": Key("string", "`nominal`: invert the Modelica values, not the scenario's parameters",
                 choices=("plant", "nominal"), default="plant"),
    "hold_aware": Key("bool", "inverse at the middle of each sample", default=True),
    "reference": Key("string", "desired outputs", choices=("rest_to_rest", "pulse"), default="rest_to_rest"),
    "smoothness": Key("integer", "derivatives zero at both ends (the controller needs 4)", minimum=4, default=4),
    "y1": Key("table", "rest-to-rest of output 1: {q0, q1, T, delay}"),
    "y2": Key("table", "rest-to-rest of output 2: {q0, q1, T, delay}"),
    "output": Key("integer", "pulse: the output (1 or 2)", minimum=1, maximum=2, default=1),
    "t0": Key("number", "pulse: start (s)", minimum=0.0),
    "t1": Key("number", "pulse: end (s)", minimum=0.0),
    "amplitude": Key("number", "pulse: height of the 4th derivative of y_d"),
}
