"""Writes modelica/FlexArms/Control/HybridPlanarLinearizing.mo from the symbolic control law.

The law of :func:`cosim.analysis.linearizing.control_law` (steps 1-3 on the HybridPlanar model,
in terms of its parameter symbols) is turned into Modelica equations, one per CasADi SX
instruction (``t_k = t_i op t_j``), so the block is exactly the symbolic result and compiles
with the project's compiler into an FMU like any other class. The plant parameters are declared
with the start values of the plant's Modelica source (one source of truth: a test checks that
the committed file equals :func:`controller_source`).

Sampled use: see :func:`_hold_aware` (parameter h_hold).

Singularity: ``assert(det_Q^2 >= detQ_min^2, ...)``; at a point where |det Q| < detQ_min (Q = the
step-1 matrix whose inverse is beta) the control law is not defined, and the FMU returns fmi2Error
with the assert's message.
"""

from pathlib import Path

import casadi as ca

from cosim.analysis.law_units import dimension, instruction_dimensions, unit_string
from cosim.analysis.linearizing import CASE_STUDY, control_law, linearize
from cosim.errors import AnalysisError
from cosim.generated_text import format_number

__all__ = ["CONTROLLER_PATH", "CLASS_NAME", "controller_source", "write_controller"]

CLASS_NAME = "FlexArms.Control.HybridPlanarLinearizing"
CONTROLLER_PATH = Path(__file__).resolve().parents[2] / "modelica" / "FlexArms" / "Control" / "HybridPlanarLinearizing.mo"

_BINARY = {ca.OP_ADD: "({} + {})", ca.OP_SUB: "({} - {})", ca.OP_MUL: "({}*{})", ca.OP_DIV: "({}/{})",
           ca.OP_POW: "({}^{})", ca.OP_CONSTPOW: "({}^{})"}
_UNARY = {ca.OP_NEG: "(-{})", ca.OP_SQ: "({}^2)", ca.OP_TWICE: "(2*{})", ca.OP_INV: "(1/{})",
          ca.OP_SIN: "sin({})", ca.OP_COS: "cos({})", ca.OP_SQRT: "sqrt({})", ca.OP_ASSIGN: "{}",
          ca.OP_TANH: "tanh({})", ca.OP_TAN: "tan({})"}
REF_NAMES = ["y_d", "dy_d", "ddy_d", "d3y_d", "d4y_d"]


def _input_names(param_names):
    ref = [f"{REF_NAMES[j // 2]}[{j % 2 + 1}]" for j in range(10)]
    return [[f"q[{i + 1}]" for i in range(3)], [f"dq[{i + 1}]" for i in range(3)],
            ["z[1]", "z[2]"], list(param_names), ref, ["k0", "k1", "k2", "k3"], ["h_hold"]]


def _use_counts(fun):
    """How often each instruction's result is read (by later instructions or outputs)."""
    writer, uses = {}, {}
    for k in range(fun.n_instructions()):
        op, i_in, i_out = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            writer[i_out[0]] = None
            continue
        reads = i_in[:2] if op in _BINARY else i_in[:1] if op != ca.OP_CONST else []
        for slot in reads:
            if writer[slot] is not None:
                uses[writer[slot]] = uses.get(writer[slot], 0) + 1
        if op != ca.OP_OUTPUT:
            writer[i_out[0]] = k
    return uses


def _equations(fun, inputs, outputs):
    """Modelica equations t_k = ... and the output assignments, from the SX instructions.

    A result read once is inlined in its reader; results read more often get a variable t[k].
    Returns the equations and, for t[1], t[2], ..., the index of the instruction each one holds.
    """
    uses = _use_counts(fun)
    slot, eqs, count, t_instructions = {}, [], 0, []
    for k in range(fun.n_instructions()):
        op, i_in, i_out = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            slot[i_out[0]] = inputs[i_in[0]][i_in[1]]
            continue
        if op == ca.OP_OUTPUT:
            eqs.append(f"  {outputs[i_out[0]][i_out[1]]} = {slot[i_in[0]]};")
            continue
        if op == ca.OP_CONST:
            expr = format_number(fun.instruction_constant(k))
        elif op in _BINARY:
            expr = _BINARY[op].format(slot[i_in[0]], slot[i_in[1]])
        elif op in _UNARY:
            expr = _UNARY[op].format(slot[i_in[0]])
        else:
            raise NotImplementedError(f"CasADi operation {op} has no Modelica translation")
        if uses.get(k, 0) <= 1 or op == ca.OP_CONST:
            slot[i_out[0]] = expr
        else:
            count += 1
            t_instructions.append(k)
            eqs.append(f"  t[{count}] = {expr};")
            slot[i_out[0]] = f"t[{count}]"
    return eqs, t_instructions


def _parameter_lines():
    from cosim.compiler.frontend import flatten_class
    from cosim.compiler.library import parse_library

    flat = flatten_class(parse_library(), CASE_STUDY)
    lines = [f'  parameter Real {v.name}{f"(unit = {chr(34)}{v.unit}{chr(34)})" if v.unit else ""} = {float(v.start)!r} '
             f'"{v.description or v.name} (plant model value)";' for v in flat.parameters]
    return [v.name for v in flat.parameters], [v.unit for v in flat.parameters], lines


HEADER = '''within FlexArms.Control;
block HybridPlanarLinearizing "Dynamic linearizing and decoupling controller of De Luca (section 5), generated"
{parameters}
  parameter Real pole(unit = "s-1") = 20 "outer loop: the four closed-loop poles of each chain at -pole (rad/s)";
  parameter Real k3(unit = "s-1") = 4*pole "gain on the 3rd derivative error";
  parameter Real k2(unit = "s-2") = 6*pole^2 "gain on the 2nd derivative error";
  parameter Real k1(unit = "s-3") = 4*pole^3 "gain on the 1st derivative error";
  parameter Real k0(unit = "s-4") = pole^4 "gain on the position error";
  parameter Real h_hold(unit = "s") = 0 "hold-aware evaluation: half the communication step (0: the continuous law)";
  parameter Real detQ_min(unit = "{det_q}") = 1e-3 "the controller reports a singular point when |det Q| < detQ_min";
  input Real q[3](each unit = "rad") "plant state: q1 link 1, q2 motor 2, q3 link 2";
  input Real dq[3](each unit = "rad/s") "plant state: velocities";
  input Real y_d[2](each unit = "rad") "desired outputs (q1, q3), at t + h_hold";
  input Real dy_d[2](each unit = "rad/s") "1st derivative of y_d";
  input Real ddy_d[2](each unit = "rad/s2") "2nd derivative of y_d";
  input Real d3y_d[2](each unit = "rad/s3") "3rd derivative of y_d";
  input Real d4y_d[2](each unit = "rad/s4") "4th derivative of y_d (feedforward of v)";
  output Real tau[2](each unit = "N.m") "motor torques";
  output Real det_Q(unit = "{det_q}") "det Q(x) (beta = Q^-1)";
  output Real e[2](each unit = "rad") "y_d - y (y_d as input, at t + h_hold)";
  Real z[2](unit = {{"{z1}", "{z2}"}}, each start = 0, each fixed = true) "dynamic extension: z1 = w1, z2 = z1'";
  Real tau_raw[2](each unit = "N.m") "torques of the control law";
  Real dz2(unit = "{dz2}") "z2' = wbar1";
  Real t[{count}](unit = {{{t_units}}}) "intermediate values of the generated law (units in kg, m, s; rad = 1)";
equation
  assert(det_Q*det_Q >= detQ_min*detQ_min, "singular point of the linearizing control law: |det Q(x)| < detQ_min");
  tau = tau_raw;
  der(z[1]) = z[2];
  der(z[2]) = dz2;
'''

FOOTER = '''  annotation(
    experiment(StopTime=1, Interval=0.001),
    Documentation(info="<html>
<p>Generated by cosim.analysis.controller_mo from the HybridPlanar model (do not edit by hand;
regenerate with <code>python -m cosim.analysis.controller_mo</code>). Steps 1-3 of the full
linearization procedure of De Luca: u = alpha(x) + beta(x) w with alpha = (-L_f^2 h1 / L_g1 L_f h1, 0),
beta = Q^-1; w1 = z1, z1' = z2, z2' = wbar1, w2 = wbar2; wbar = Abar^-1 (v - L^4 hbar) and
v_i = y_d,i^[4] + k3 e_i^[3] + k2 e_i'' + k1 e_i' + k0 e_i. With the exact plant parameters the
loop from v to y is two chains of four integrators. At |det Q| < detQ_min the outputs become
non-finite and the FMU returns fmi2Error.</p>
<p>Sampled use (h_hold = h/2): the co-simulation master reads tau after stepping the controller
over [t, t + h] with the plant state x(t) held, and holds tau while the plant steps. The law is
then evaluated at the midpoint, x + h_hold x'(x, tau) and z - h_hold z', with the references at
t + h/2 (the planner provides them): the held torque is the step mean of the continuous law up
to O(h^2). With h_hold = 0 the block is the continuous law.</p>
</html>"));
end HybridPlanarLinearizing;
'''


H_HOLD = ca.SX.sym("h_hold")


def _hold_aware(lin, law):
    """tau at the mid-step point (x + h_hold x', z - h_hold z'), and z2' at (x + h_hold x', z).

    The master (Gauss-Seidel, controller before plant) sets the plant state x(t_k), steps the
    controller over [t_k, t_k + h], reads tau and holds it while the plant steps over the same
    interval. So when tau is read, x is at t_k and z already at t_k + h: both are moved to the
    midpoint t_k + h/2 (h_hold = h/2; the planner gives the references at t_k + h/2), where the
    held torque equals the mean of the continuous law over the step up to O(h^2) (midpoint rule).
    During its own step the controller integrates z2' = wbar1 with x at the midpoint too.
    With h_hold = 0 the block is the continuous law itself.
    """
    sysm, x, z = lin.system, law["x"], law["z"]
    tau0, w0 = law["tau"], law["dz"][1]
    x_mid = x + H_HOLD * (sysm.f + ca.mtimes(sysm.g, tau0))
    z_mid = z - H_HOLD * ca.vertcat(z[1], w0)
    tau_mid = ca.substitute(tau0, ca.vertcat(x, z), ca.vertcat(x_mid, z_mid))
    w_mid = ca.substitute(w0, x, x_mid)
    return ca.vertcat(tau_mid, w_mid, law["det_Q"], law["e"])


def controller_source():
    """The Modelica text of the controller block (deterministic)."""
    lin = linearize()
    law = control_law(lin)
    names, units, param_lines = _parameter_lines()
    out = ca.cse(_hold_aware(lin, law))
    fun = ca.Function("law", [law["x"], law["z"], law["p"], law["ref"], law["k"], H_HOLD],
                      [out[0:2], out[2], out[3], out[4:6]])
    inputs = _input_names(names)
    inputs = [inputs[0] + inputs[1]] + inputs[2:]
    outputs = [["tau_raw[1]", "tau_raw[2]"], ["dz2"], ["det_Q"], ["e[1]", "e[2]"]]
    eqs, t_instructions = _equations(fun, inputs, outputs)
    units = _units(fun, units, t_instructions)
    return HEADER.format(parameters="\n".join(param_lines), count=len(t_instructions), **units) + "\n".join(eqs) + "\n" + FOOTER


def _units(fun, param_units, t_instructions):
    """Units of z, dz2, det_Q and every t[k], by dimensional analysis of the law (which also checks
    that it only adds like quantities and that tau comes out in N.m)."""
    x = ["rad"] * 3 + ["rad/s"] * 3
    ref = [["rad", "rad/s", "rad/s2", "rad/s3", "rad/s4"][j // 2] for j in range(10)]
    specs = [x, [("U", 0), ("U", 1)], param_units, ref, ["s-4", "s-3", "s-2", "s-1"], ["s"]]
    results, outs, z1 = instruction_dimensions(fun, specs)
    expected = {(0, 0): dimension("N.m"), (0, 1): dimension("N.m"), (3, 0): dimension("1"), (3, 1): dimension("1"),
                (1, 0): tuple(a - b for a, b in zip(z1, dimension("s2")))}
    for key, dims in expected.items():
        if outs[key] != dims:
            raise AnalysisError(f"output {key} of the control law in {unit_string(outs[key])}, not {unit_string(dims)}")
    t_units = [f'"{unit_string(results[k])}"' for k in t_instructions]
    rows = [", ".join(t_units[i:i + 10]) for i in range(0, len(t_units), 10)]
    return {"det_q": unit_string(outs[(2, 0)]), "z1": unit_string(z1),
            "z2": unit_string(tuple(a - b for a, b in zip(z1, dimension("s")))),
            "dz2": unit_string(outs[(1, 0)]), "t_units": ",\n    ".join(rows)}


def write_controller(path=CONTROLLER_PATH):
    """Write the controller .mo file; returns its path."""
    Path(path).write_text(controller_source())
    return Path(path)


if __name__ == "__main__":
    print(write_controller())
