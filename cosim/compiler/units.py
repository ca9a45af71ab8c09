"""Modelica unit strings: their SI base-unit exponents (FMI 2.0 ``BaseUnit``) and time derivatives.

The grammar is the one of the Modelica Language Specification 3.6, section 19.1 (``N.m``,
``kg.m2``, ``rad/s2``, ``J/(kg.K)``, ``s-1``, ``1``): integer exponents only. Rational exponents
(``kg(1/2)``) exist only in the unreleased development version of the specification, and the FMI 2.0
``BaseUnit`` holds integer exponents, so they are refused here.
"""

import math
import re

__all__ = ["BASE_UNITS", "UnitSyntaxError", "base_unit", "derivative_unit"]

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")  # the attributes of the FMI 2.0 BaseUnit


class UnitSyntaxError(ValueError):
    """A unit string that the Modelica 3.6 unit grammar (or this table of symbols) does not cover."""


def _e(**exponents):
    return tuple(exponents.get(b, 0) for b in BASE_UNITS)


# symbol -> (exponents, factor): the SI base and derived units and the non-SI units of MLS 19.1
_SYMBOLS = {
    "kg": (_e(kg=1), 1.0), "g": (_e(kg=1), 1e-3), "m": (_e(m=1), 1.0), "s": (_e(s=1), 1.0),
    "A": (_e(A=1), 1.0), "K": (_e(K=1), 1.0), "mol": (_e(mol=1), 1.0), "cd": (_e(cd=1), 1.0),
    "rad": (_e(rad=1), 1.0), "sr": (_e(), 1.0), "deg": (_e(rad=1), math.pi / 180.0),
    "Hz": (_e(s=-1), 1.0), "N": (_e(kg=1, m=1, s=-2), 1.0), "Pa": (_e(kg=1, m=-1, s=-2), 1.0),
    "J": (_e(kg=1, m=2, s=-2), 1.0), "W": (_e(kg=1, m=2, s=-3), 1.0), "C": (_e(s=1, A=1), 1.0),
    "V": (_e(kg=1, m=2, s=-3, A=-1), 1.0), "Ohm": (_e(kg=1, m=2, s=-3, A=-2), 1.0),
    "min": (_e(s=1), 60.0), "h": (_e(s=1), 3600.0), "d": (_e(s=1), 86400.0),
    "l": (_e(m=3), 1e-3), "L": (_e(m=3), 1e-3),
}
_PREFIXES = {"Y": 1e24, "Z": 1e21, "E": 1e18, "P": 1e15, "T": 1e12, "G": 1e9, "M": 1e6, "k": 1e3,
             "h": 1e2, "da": 1e1, "d": 1e-1, "c": 1e-2, "m": 1e-3, "u": 1e-6, "n": 1e-9, "p": 1e-12,
             "f": 1e-15, "a": 1e-18, "z": 1e-21, "y": 1e-24}
_FACTOR = re.compile(r"([A-Za-z]+)([+-]?[0-9]+)?")


def _operand(text, unit):
    """A symbol, else a prefixed symbol (MLS 19.1: the symbol reading first)."""
    if text in _SYMBOLS:
        return _SYMBOLS[text]
    for prefix, scale in _PREFIXES.items():
        if text.startswith(prefix) and text[len(prefix):] in _SYMBOLS:
            exps, factor = _SYMBOLS[text[len(prefix):]]
            return exps, factor * scale
    raise UnitSyntaxError(f"unit {unit!r}: unknown unit symbol {text!r}")


def _factors(text, unit):
    """``unit-factors`` ("kg.m2.s-2") -> (exponents, factor)."""
    exps, factor = [0] * len(BASE_UNITS), 1.0
    for item in text.split("."):
        match = _FACTOR.fullmatch(item)
        if not match:
            raise UnitSyntaxError(f"unit {unit!r}: {item!r} is not a unit factor (symbol and integer exponent)")
        sym_exps, sym_factor = _operand(match.group(1), unit)
        power = int(match.group(2) or 1)
        exps = [a + power * b for a, b in zip(exps, sym_exps)]
        factor *= sym_factor ** power
    return exps, factor


def _part(text, unit):
    if text.startswith("(") and text.endswith(")"):
        return _parse(text[1:-1], unit)
    if text == "1":
        return [0] * len(BASE_UNITS), 1.0
    return _factors(text, unit)


def _parse(text, unit):
    depth, split = 0, None
    for i, ch in enumerate(text):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if ch == "/" and depth == 0:
            if split is not None:
                raise UnitSyntaxError(f"unit {unit!r}: more than one '/' (use negative exponents)")
            split = i
    if not text or depth != 0:
        raise UnitSyntaxError(f"unit {unit!r}: empty or unbalanced parentheses")
    if split is None:
        return _part(text, unit)
    num, den = _part(text[:split], unit), _part(text[split + 1:], unit)
    if "." in text[split + 1:] and not text[split + 1:].startswith("("):
        raise UnitSyntaxError(f"unit {unit!r}: several factors after '/' need parentheses")
    return [a - b for a, b in zip(num[0], den[0])], num[1] / den[1]


def base_unit(unit):
    """SI base-unit exponents and factor of a Modelica unit string.

    Parameters
    ----------
    unit : str
        A unit expression of the Modelica Language Specification 3.6, e.g. ``"N.m/rad"``.

    Returns
    -------
    exponents : dict
        Non-zero exponents by base unit name (``{"kg": 1, "m": 2, "s": -2, "rad": -1}``).
    factor : float
        value in base units = factor * value in ``unit``.

    Raises
    ------
    UnitSyntaxError
        Not a unit expression, or an unknown symbol.

    Examples
    --------
    >>> base_unit("N.m.s/rad")
    ({'kg': 1, 'm': 2, 's': -1, 'rad': -1}, 1.0)
    """
    if not isinstance(unit, str) or any(ch.isspace() for ch in unit):
        raise UnitSyntaxError(f"unit {unit!r}: not a unit string (no white space allowed)")
    exps, factor = _parse(unit, unit)
    return {b: e for b, e in zip(BASE_UNITS, exps) if e}, factor


def derivative_unit(unit):
    """The unit of the time derivative of a quantity in ``unit`` (a valid Modelica unit string).

    Examples
    --------
    >>> [derivative_unit(u) for u in ("rad", "rad/s", "1", "kg.m2", "N.m/rad")]
    ['rad/s', 'rad/s2', '1/s', 'kg.m2/s', '(N.m/rad)/s']
    """
    num, slash, den = unit.partition("/")
    if not slash:
        return f"{unit}/s"
    match = re.fullmatch(r"s([0-9]*)", den)
    if match:
        return f"{num}/s{int(match.group(1) or 1) + 1}"
    return f"({unit})/s"
