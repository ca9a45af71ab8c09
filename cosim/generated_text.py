"""Numbers as text, the two ways the project writes them, and generated text compared by its numbers.

- :func:`format_exact`: the lossless literal, the shortest decimal that reads back as the same
  double. For what a program reads again (model description and SSP XML attributes, C sources,
  CSV cells): nothing is rounded away.
- :func:`format_number`: 12 significant digits, for generated Modelica text that the
  repository stores and compares across machines (below): the last bits, which differ between
  machines, are rounded away on purpose.

Files that the package generates and the repository stores (the example arms written by
``cosim beam-data``, the linearizing controller) hold numbers computed with libm and BLAS, whose
last bits differ from one machine to the next. :func:`numeric_mismatches` checks such a file
against a freshly generated text: everything but the numbers must be equal, integers (no point,
no exponent: indices, sizes) must be equal, and every other pair of numbers a, b must agree within

    two units in the 12th significant digit of max(|a|, |b|)  +  1e-11 max(|a|, |b|)  +  1e-13 S,

S being the largest magnitude on that line. The first two terms let a number that rounds the
other way on another machine pass, while a real change (a new parameter, another fit: 1e-6 and
more) fails, however small the number is next to its neighbours. The last term is a floor for
noise-level entries (a computed 1e-18 where the exact value is 0, next to 1.0); a noise-level
number alone on its line has no such floor. Numbers that a generator prints with fewer digits on
purpose (frequencies in a Documentation string, 4 decimals) are held to the same tolerance: they
fail only if a machine puts the value within about 1e-15 of a rounding boundary of that format.
"""

import math
import re

__all__ = ["numeric_mismatches", "format_number", "format_exact", "format_cell", "EXACT_FORMAT", "SIGNIFICANT_DIGITS", "RTOL", "LINE_RTOL"]

SIGNIFICANT_DIGITS = 12
# format_exact's concept for numpy.savetxt, which takes a printf format: 17 significant digits
# always read back as the same double (not always the shortest text; fast on large tables)
EXACT_FORMAT = "%.17g"
# Rounding to 12 significant digits moves a number by at most 5e-12 of itself; machines were seen
# to differ by 4e-15 of it (issue 11). 1e-11 of the number covers both with a margin.
RTOL = 1e-11
# Noise-level entries move by ~1e-16 of their neighbours' magnitude; 1e-13 of the line's largest
# number covers that, and is below what a 1e-6 change of any entry above 1e-7 of it amounts to.
LINE_RTOL = 1e-13

_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def format_number(value, digits=SIGNIFICANT_DIGITS):
    """``value`` with ``digits`` significant digits, always readable as a Modelica Real literal.

    Examples
    --------
    >>> format_number(0.30380000000000007)
    '0.3038'
    >>> format_number(3.0)
    '3.0'
    """
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{value} has no Modelica literal")
    text = f"{value:.{digits}g}"
    return text if any(c in text for c in ".eE") else text + ".0"


def format_exact(value):
    """The shortest decimal text that reads back as exactly ``float(value)`` (lossless).

    Valid as an XML ``xs:double``, a C ``double`` literal and a CSV cell.

    Raises
    ------
    ValueError
        For inf and NaN, which have no literal in C and are spelled otherwise in XML: the caller
        decides what a non-finite value means.

    Examples
    --------
    >>> format_exact(0.1 + 0.2)
    '0.30000000000000004'
    >>> format_exact(1e-5)
    '1e-05'
    """
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{value} has no exact decimal literal")
    return repr(value)


def format_cell(value):
    """A CSV cell of a result table: a float exactly (:func:`format_exact`), non-finite as nan,
    inf, -inf (as numpy and Python read them), a bool as true/false, None empty, else str.

    Examples
    --------
    >>> [format_cell(v) for v in (0.1, float("nan"), float("-inf"), True, None, 3)]
    ['0.1', 'nan', '-inf', 'true', '', '3']
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return format_exact(value) if math.isfinite(value) else repr(value)
    return "" if value is None else str(value)


def _is_integer(token):
    return not any(c in token for c in ".eE")


def _allowed(a, b, scale, rtol):
    """Two units in the SIGNIFICANT_DIGITS-th digit of the larger of a, b, plus RTOL of it, plus
    ``rtol`` * scale."""
    magnitude = max(abs(a), abs(b))
    unit = 10.0 ** (math.floor(math.log10(magnitude)) - (SIGNIFICANT_DIGITS - 1)) if magnitude else 0.0
    return 2 * unit + RTOL * magnitude + rtol * scale


def _split(line):
    return _NUMBER.split(line), _NUMBER.findall(line)


def _line_mismatch(written, expected, rtol):
    """None when the two lines agree, else a short reason."""
    skeleton_w, numbers_w = _split(written)
    skeleton_e, numbers_e = _split(expected)
    if skeleton_w != skeleton_e or len(numbers_w) != len(numbers_e):
        return "text differs"
    scale = max((abs(float(n)) for n in numbers_e), default=0.0)
    for tok_w, tok_e in zip(numbers_w, numbers_e):
        if _is_integer(tok_w) or _is_integer(tok_e):
            if tok_w != tok_e:
                return f"{tok_w} != {tok_e}"
            continue
        a, b = float(tok_w), float(tok_e)
        allowed = _allowed(a, b, scale, rtol)
        if abs(a - b) > allowed:
            return f"{tok_w} != {tok_e} (difference {abs(a - b):.3g} > {allowed:.3g})"
    return None


def numeric_mismatches(written, expected, *, rtol=LINE_RTOL):
    """Where ``written`` (a stored file's text) differs from ``expected`` (generated now).

    Parameters
    ----------
    written, expected : str
        The two texts, compared line by line.
    rtol : float
        The noise floor, relative to the largest magnitude on the line (see the module text).

    Returns
    -------
    list of str
        ``"line N: reason"`` for each line that differs; empty when the texts agree.
    """
    lines_w, lines_e = written.splitlines(), expected.splitlines()
    problems = []
    if len(lines_w) != len(lines_e):
        problems.append(f"{len(lines_w)} lines written, {len(lines_e)} expected")
    for number, (line_w, line_e) in enumerate(zip(lines_w, lines_e), start=1):
        reason = _line_mismatch(line_w, line_e, rtol)
        if reason:
            problems.append(f"line {number}: {reason}")
    return problems
