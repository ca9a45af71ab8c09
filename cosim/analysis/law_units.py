"""Dimensional analysis of a CasADi SX function, instruction by instruction.

Used for the generated controller (:mod:`cosim.analysis.controller_mo`): every intermediate value
gets its SI unit, and a sum of two unlike quantities is an error, so the generated law is checked
for dimensional consistency each time it is written. Radians count as 1 (SI: rad = m/m), since the
law adds K (q3 - q2/NT) in N.m/rad x rad to m l1 l2 sin(q3) dq1^2 in kg.m2 x rad2/s2; the units
written are therefore in kg, m and s only.

One input block may have an unknown unit U (the dynamic extension z of the controller): each
quantity is then c + k U, and the first sum of two quantities with different k determines U.
"""

from fractions import Fraction

import casadi as ca

from cosim.compiler.units import base_unit
from cosim.errors import AnalysisError

__all__ = ["SI", "dimension", "unit_string", "instruction_dimensions"]

SI = ("kg", "m", "s")
_BINARY_OPS = (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_POW, ca.OP_CONSTPOW)
_DIMENSIONLESS_ARG = (ca.OP_SIN, ca.OP_COS, ca.OP_TAN, ca.OP_TANH)


def dimension(unit):
    """(kg, m, s) exponents of a Modelica unit string, radians dropped; ``""``/None is unknown."""
    exps, factor = base_unit(unit)
    if factor != 1.0 or set(exps) - set(SI) - {"rad"}:
        raise AnalysisError(f"unit {unit!r}: only kg, m, s and rad without a factor are supported here")
    return tuple(Fraction(exps.get(b, 0)) for b in SI)


def unit_string(dims):
    """A Modelica unit string for (kg, m, s) exponents: ``kg.m2/s2``, ``1/s``, ``kg-2.m-4.s-2``, ``1``."""
    if any(d.denominator != 1 for d in dims):
        raise AnalysisError(f"non-integer exponents {dims}: no Modelica unit")
    term = lambda b, e: b if e == 1 else f"{b}{e}"
    pos = [term(b, int(e)) for b, e in zip(SI, dims) if e > 0]
    neg = [(b, int(-e)) for b, e in zip(SI, dims) if e < 0]
    if len(neg) == 1:
        return (".".join(pos) or "1") + "/" + term(*neg[0])
    return ".".join(pos + [term(b, -e) for b, e in neg]) or "1"


class _Dims:
    """c + k U per value, with U found by the first sum that needs it."""

    def __init__(self):
        self.unknown = None

    def value(self, d):
        c, k = d
        if k == 0 or self.unknown is None:
            return d
        return tuple(a + k * u for a, u in zip(c, self.unknown)), Fraction(0)

    def same(self, a, b, where):
        (ca_, ka), (cb, kb) = self.value(a), self.value(b)
        if ka == kb:
            if ca_ != cb:
                raise AnalysisError(f"{where}: adds {unit_string(ca_)} to {unit_string(cb)}")
            return a
        self.unknown = tuple((x - y) / (kb - ka) for x, y in zip(ca_, cb))
        return self.value(a)


def _combine(op, a, b, const_b, dims, where):
    (c1, k1), (c2, k2) = dims.value(a), dims.value(b)
    if op in (ca.OP_ADD, ca.OP_SUB):
        return dims.same(a, b, where)
    if op == ca.OP_MUL:
        return tuple(x + y for x, y in zip(c1, c2)), k1 + k2
    if op == ca.OP_DIV:
        return tuple(x - y for x, y in zip(c1, c2)), k1 - k2
    if op in (ca.OP_POW, ca.OP_CONSTPOW) and const_b is not None and (c2, k2) == ((0, 0, 0), 0):
        p = Fraction(const_b).limit_denominator(1000)
        return tuple(p * x for x in c1), p * k1
    raise AnalysisError(f"{where}: power with a non-constant or dimensioned exponent")


def _unary(op, a, dims, where):
    c, k = dims.value(a)
    scale = {ca.OP_NEG: 1, ca.OP_TWICE: 1, ca.OP_ASSIGN: 1, ca.OP_SQ: 2, ca.OP_INV: -1,
             ca.OP_SQRT: Fraction(1, 2)}
    if op in scale:
        return tuple(scale[op] * x for x in c), scale[op] * k
    if op in _DIMENSIONLESS_ARG:
        dims.same(a, ((Fraction(0),) * 3, Fraction(0)), where)
        return (Fraction(0),) * 3, Fraction(0)
    raise AnalysisError(f"{where}: CasADi operation {op} has no dimension rule")


def instruction_dimensions(fun, inputs):
    """(kg, m, s) exponents of every instruction result and of every output of ``fun``.

    Parameters
    ----------
    fun : casadi.Function
        An SX function.
    inputs : list of list
        Per input block, per element: a unit string, or ``("U", j)`` for U times s^-j (the
        unknown-unit block and its time derivatives).

    Returns
    -------
    results : dict
        ``{instruction index: dims}`` for every instruction that computes a value.
    outputs : dict
        ``{(output block, element): dims}``.
    unknown : tuple
        The exponents found for U.

    Raises
    ------
    AnalysisError
        A sum of unlike quantities, a dimensioned argument of sin/cos, or U left undetermined.
    """
    dims, slot, const, results, outputs = _Dims(), {}, {}, {}, {}
    s_only = (Fraction(0), Fraction(0), Fraction(1))
    for k in range(fun.n_instructions()):
        op, i_in, i_out = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        where = f"instruction {k}"
        if op == ca.OP_INPUT:
            spec = inputs[i_in[0]][i_in[1]]
            slot[i_out[0]] = ((tuple(-spec[1] * x for x in s_only), Fraction(1)) if isinstance(spec, tuple)
                              else (dimension(spec), Fraction(0)))
            continue
        if op == ca.OP_OUTPUT:
            outputs[(i_out[0], i_out[1])] = slot[i_in[0]]
            continue
        if op == ca.OP_CONST:
            value = ((Fraction(0),) * 3, Fraction(0))
            const[i_out[0]] = fun.instruction_constant(k)
        elif op in _BINARY_OPS:
            value = _combine(op, slot[i_in[0]], slot[i_in[1]], const.get(i_in[1]), dims, where)
            const.pop(i_out[0], None)
        else:
            value = _unary(op, slot[i_in[0]], dims, where)
            const.pop(i_out[0], None)
        slot[i_out[0]] = results[k] = value
    if dims.unknown is None:
        raise AnalysisError("the unit of the unknown-unit input block is not determined by the law")
    resolve = lambda d: dims.value(d)[0]
    return ({k: resolve(d) for k, d in results.items()}, {key: resolve(d) for key, d in outputs.items()},
            dims.unknown)

