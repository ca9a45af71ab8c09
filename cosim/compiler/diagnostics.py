"""Source positions for compiler errors that pymoca reports without one.

pymoca parses and flattens but forgets where things came from: an undeclared name surfaces as a
bare ``KeyError``, an unknown function as ``Unknown function f``, and ``end B;`` closing
``model A`` is accepted. This module scans the Modelica text itself (comments and strings
blanked out, positions kept) to find the classes a file defines, check that every ``end``
names the class it closes, and locate the first use of a name.
"""

import difflib
import re
from pathlib import Path

from cosim.errors import ModelicaSyntaxError, UndeclaredNameError, UnknownFunctionError

__all__ = ["class_spans", "file_classes", "locate", "undeclared_name_error", "unknown_function_error",
           "BUILTIN_FUNCTIONS"]

_CLASS_KEYWORDS = r"model|block|package|class|function|record|connector|type"
# 'operator record C', 'operator function f', and 'operator plus' (an operator class)
_HEADER = re.compile(rf"\b(?:(?:operator\s+)?(?:{_CLASS_KEYWORDS})|operator)\s+(?:extends\s+)?([A-Za-z_]\w*)")
_END = re.compile(r"\bend\s+([A-Za-z_]\w*)\s*;")
_WITHIN = re.compile(r"^\s*within\s+([\w.]*)\s*;")
_BLANKED = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"', re.S)
_NOT_CLASS_ENDS = {"if", "for", "when", "while"}

BUILTIN_FUNCTIONS = ("abs", "acos", "asin", "atan", "atan2", "cat", "ceil", "cos", "cosh", "delay",
                     "der", "diagonal", "exp", "fill", "floor", "identity", "linspace", "log",
                     "log10", "max", "min", "noEvent", "ones", "sign", "sin", "sinh", "smooth",
                     "sqrt", "sum", "tan", "tanh", "transpose", "zeros")


def _blank(text):
    """``text`` with comments and string literals replaced by spaces (newlines kept)."""
    return _BLANKED.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def _position(text, offset):
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def _is_header(code, match):
    """False for a short class definition ('type T = Real' has no end) and for a function
    given as an argument ('apply(function h(), 1.0)')."""
    if code[match.end():].lstrip().startswith("="):
        return False
    before = code[:match.start()].rstrip()
    return not before.endswith(("(", ",", "="))


def _events(code):
    """Class headers and class ends of ``code`` in text order: (offset, 'open'|'end', name)."""
    events = [(m.start(1), "open", m.group(1)) for m in _HEADER.finditer(code) if _is_header(code, m)]
    events += [(m.start(1), "end", m.group(1)) for m in _END.finditer(code)
               if m.group(1) not in _NOT_CLASS_ENDS]
    return sorted(events)


def class_spans(path, text=None):
    """Where each class of the Modelica file ``path`` stands: ``{full name: (start, end)}``
    (character offsets of its header name and of the end of its ``end`` clause).

    Raises
    ------
    ModelicaSyntaxError
        ``file:line:column`` of an ``end`` that names another class than the one it closes.
    """
    text = Path(path).read_text() if text is None else text
    code = _blank(text)
    within = _WITHIN.match(code)
    prefix = [within.group(1)] if within and within.group(1) else []
    stack, spans = [], {}
    for offset, kind, name in _events(code):
        if kind == "open":
            stack.append((name, offset))
            spans[".".join(prefix + [n for n, _ in stack])] = (offset, len(code))
            continue
        if not stack or stack[-1][0] != name:
            line, column = _position(text, offset)
            opened = (f"closes class '{stack[-1][0]}' (opened at line {_position(text, stack[-1][1])[0]})"
                      if stack else "closes no open class")
            raise ModelicaSyntaxError(path, line, column, f"'end {name};' {opened}")
        full = ".".join(prefix + [n for n, _ in stack])
        spans[full] = (spans[full][0], offset + len(name))
        stack.pop()
    return spans


def file_classes(path, text=None):
    """Full names of the classes that the Modelica file ``path`` defines (see :func:`class_spans`)."""
    return list(class_spans(path, text))


def locate(name, places):
    """``(path, line, column)`` of the first use of identifier ``name`` (or None).

    Parameters
    ----------
    name : str
    places : iterable of (path, start, end)
        The text spans to search, in order (a class and the classes it extends).
    """
    pattern = re.compile(rf"(?<![\w.]){re.escape(name)}\b")
    for path, start, end in places:
        text = Path(path).read_text()
        match = pattern.search(_blank(text), start, end)
        if match:
            return (str(path), *_position(text, match.start()))
    return None


def _where(name, places, class_name):
    found = locate(name, places)
    return f"{found[0]}:{found[1]}:{found[2]}: " if found else f"{class_name}: "


def _close(name, candidates):
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=5, cutoff=0.5)
    return f"; close names: {', '.join(close)}" if close else ""


def undeclared_name_error(name, class_name, places, declared):
    """The error for a name used in ``class_name`` but declared nowhere in it or its bases."""
    return UndeclaredNameError(f"{_where(name, places, class_name)}undeclared variable '{name}' in "
                               f"{class_name}{_close(name, declared)}")


def unknown_function_error(name, class_name, places, functions=()):
    """The error for a call of a function that is neither built in nor in the library."""
    return UnknownFunctionError(f"{_where(name, places, class_name)}unknown function '{name}' in "
                                f"{class_name}{_close(name, [*BUILTIN_FUNCTIONS, *functions])}")
