"""Cut one large SX function into a chain of smaller ones, for parallel compilation.

gcc compiles one C function on one core, and its -O2 passes grow faster than linearly with
the function's length (register allocation over hundreds of live locals). The explicit model
of a large controller (``FlexArms.Control.HybridPlanarLinearizing``: 3 300 operations in one
function) is therefore cut, in evaluation order, into parts of about the same number of
operations; each part becomes its own CasADi function (and C file), and a value computed by
one part and needed by a later one travels in a ``carry`` vector.

Exact: every operation is re-emitted with the same operands in the same order (a carried
value is the double the earlier part computed), so each result is the same bit for bit.
"""

from dataclasses import dataclass

import casadi as ca

__all__ = ["Part", "split_function"]


@dataclass
class Part:
    """One part: ``fun(inputs..., carry_in) -> (out, carry_out)``.

    ``rows``: for each entry of ``out``, its nonzero index in the original function's single
    output; ``n_carry_in`` / ``n_carry_out``: the carry sizes.
    """

    fun: ca.Function
    rows: list
    n_carry_in: int
    n_carry_out: int


def _program(fun):
    """The instructions as (op, argument value ids, constant) with one value id per
    instruction result; the outputs as (nonzero index, value id); the inputs as value id ->
    (input index, nonzero index)."""
    slot, program, outputs, inputs = {}, [], [], {}
    for k in range(fun.n_instructions()):
        op, ins, outs = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_INPUT:
            inputs[k] = (ins[0], ins[1])
            slot[outs[0]] = k
        elif op == ca.OP_OUTPUT:
            outputs.append((outs[1], slot[ins[0]]))
        else:
            args = [] if op == ca.OP_CONST else [slot[i] for i in ins]
            const = fun.instruction_constant(k) if op == ca.OP_CONST else None
            program.append((k, op, args, const))
            slot[outs[0]] = k
    return program, outputs, inputs


def _segments(program, outputs, n_parts):
    """Part number of each instruction (equal numbers of operations) and of each output."""
    size = -(-len(program) // n_parts)
    part_of = {k: i // size for i, (k, _, _, _) in enumerate(program)}
    # an output belongs to the part that computes its value (inputs: the first)
    out_part = [part_of.get(v, 0) for _, v in outputs]
    return part_of, out_part


def split_function(fun, n_parts, input_names):
    """Cut ``fun`` (SX, one output, no calls) into ``n_parts`` chained parts.

    Parameters
    ----------
    fun : casadi.Function
    n_parts : int
    input_names : list of str
        Names of the parts' inputs before ``carry``.

    Returns
    -------
    list of Part, or None when ``fun`` holds an operation this cut does not know (a call) or
    its output is not written entry by entry.
    """
    if fun.n_out() != 1 or any(fun.instruction_id(k) not in _KNOWN for k in range(fun.n_instructions())):
        return None
    program, outputs, inputs = _program(fun)
    if sorted(nz for nz, _ in outputs) != list(range(fun.nnz_out(0))):
        return None  # every entry of the output is written once (a dense output): chain.py relies on it
    part_of, out_part = _segments(program, outputs, n_parts)
    last_use = {}
    for k, _, args, _ in program:
        for v in args:
            last_use[v] = max(last_use.get(v, 0), part_of[k])
    for (_, v), p in zip(outputs, out_part):
        last_use[v] = max(last_use.get(v, 0), p)
    # a value crosses from part i to part i + 1 when it is made at or before i and used after
    crossing = [[v for v in sorted(last_use) if v in part_of and part_of[v] <= i < last_use[v]]
                for i in range(n_parts)]
    parts = []
    for i in range(n_parts):
        ins = [ca.SX.sym(f"i{j}", fun.sparsity_in(j)) for j in range(fun.n_in())]
        carry_in = ca.SX.sym("carry", len(crossing[i - 1]) if i else 0)
        value = {v: carry_in[n] for n, v in enumerate(crossing[i - 1])} if i else {}
        for k, (j, nz) in inputs.items():
            value[k] = ins[j].nz[nz]
        for k, op, args, const in program:
            if part_of[k] == i:
                value[k] = _emit(op, [value[a] for a in args], const)
        rows = [nz for (nz, v), p in zip(outputs, out_part) if p == i]
        out = [value[v] for (nz, v), p in zip(outputs, out_part) if p == i]
        carry_out = [value[v] for v in crossing[i]] if i < n_parts - 1 else []
        f = ca.Function(f"m_part{i}", ins + [carry_in], [_column(out), _column(carry_out)],
                        list(input_names) + ["carry"], ["out", "carry_out"])
        parts.append(Part(f, rows, carry_in.numel(), len(carry_out)))
    return parts


def _column(values):
    return ca.vertcat(*values) if values else ca.SX(0, 1)


def _emit(op, args, const):
    if op == ca.OP_CONST:
        return ca.SX(const)
    if len(args) == 1:
        return ca.SX.unary(op, args[0])
    return ca.SX.binary(op, args[0], args[1])


_KNOWN = {getattr(ca, name) for name in dir(ca) if name.startswith("OP_")} - {
    getattr(ca, name) for name in ("OP_CALL", "OP_PARAMETER") if hasattr(ca, name)}
