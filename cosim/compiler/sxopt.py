"""Rewrites of SX functions that keep every result bit for bit and save work at run time.

``fold_odd_even``: cos(b - a) becomes cos(a - b) and sin(b - a) becomes -sin(a - b) when the
other order was computed first. A mass matrix M_ij = a_ij cos(q_i - q_j) and its Coriolis terms
a_ij sin(q_i - q_j) then cost n (n - 1) / 2 sines and cosines instead of n (n - 1). Exact in
IEEE arithmetic: b - a = -(a - b), and the C library's cos and sin are even and odd.
"""

import casadi as ca

__all__ = ["fold_odd_even"]


def _emit(op, args, k, fun):
    if op == ca.OP_CONST:
        return ca.SX(fun.instruction_constant(k))
    if len(args) == 1:
        return ca.SX.unary(op, args[0])
    return ca.SX.binary(op, args[0], args[1])


def fold_odd_even(fun):
    """The SX function ``fun`` re-emitted with odd/even trigonometric pairs shared.

    Returns ``fun`` itself when it holds an instruction this pass does not know (a call).
    """
    inputs = fun.sx_in()
    out_nz = [[None] * fun.nnz_out(i) for i in range(fun.n_out())]
    work, diff_of, trig = {}, {}, {}
    for k in range(fun.n_instructions()):
        op, ins, outs = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            work[outs[0]] = inputs[ins[0]].nz[ins[1]]
            continue
        if op == ca.OP_OUTPUT:
            out_nz[outs[0]][outs[1]] = work[ins[0]]
            continue
        if op not in _KNOWN:
            return fun
        args = [work[i] for i in ins] if op != ca.OP_CONST else []
        value = None
        if op in (ca.OP_COS, ca.OP_SIN) and args[0].element_hash() in diff_of:
            a, b = diff_of[args[0].element_hash()]
            other = trig.get((op, b, a))
            if other is not None:
                value = other if op == ca.OP_COS else -other
        if value is None:
            value = _emit(op, args, k, fun)
            if op in (ca.OP_COS, ca.OP_SIN) and args[0].element_hash() in diff_of:
                a, b = diff_of[args[0].element_hash()]
                trig[(op, a, b)] = value
        if op == ca.OP_SUB:
            diff_of[value.element_hash()] = (args[0].element_hash(), args[1].element_hash())
        work[outs[0]] = value
    outputs = [ca.SX(fun.sparsity_out(i), ca.vertcat(*[ca.SX(0) if v is None else v for v in nz]))
               if nz else ca.SX(fun.sparsity_out(i)) for i, nz in enumerate(out_nz)]
    return ca.Function(fun.name(), inputs, outputs, fun.name_in(), fun.name_out())


_KNOWN = {getattr(ca, name) for name in dir(ca) if name.startswith("OP_")} - {
    getattr(ca, name) for name in ("OP_CALL", "OP_PARAMETER", "OP_INPUT", "OP_OUTPUT") if hasattr(ca, name)}
