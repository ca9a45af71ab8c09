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

__all__ = ["file_classes", "locate", "undeclared_name_error", "unknown_function_error",
           "BUILTIN_FUNCTIONS"]

_CLASS_KEYWORDS = r"model|block|package|class|function|record|connector|type"
_HEADER = re.compile(rf"\b(?:{_CLASS_KEYWORDS})\s+(?:extends\s+)?([A-Za-z_]\w*)")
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


def _events(code):
    """Class headers and class ends of ``code`` in text order: (offset, 'open'|'end', name)."""
    events = []
    for m in _HEADER.finditer(code):
        if not code[m.end():].lstrip().startswith("="):  # 'type T = Real' has no end
            events.append((m.start(1), "open", m.group(1)))
    events += [(m.start(1), "end", m.group(1)) for m in _END.finditer(code)
               if m.group(1) not in _NOT_CLASS_ENDS]
    return sorted(events)


def file_classes(path, text=None):
    """Full names of the classes that the Modelica file ``path`` defines.

    Raises
    ------
    ModelicaSyntaxError
        ``file:line:column`` of an ``end`` that names another class than the one it closes.
    """
    text = Path(path).read_text() if text is None else text
    code = _blank(text)
    within = _WITHIN.match(code)
    prefix = [within.group(1)] if within and within.group(1) else []
    stack, names = [], []
    for offset, kind, name in _events(code):
        if kind == "open":
            stack.append((name, offset))
            names.append(".".join(prefix + [n for n, _ in stack]))
            continue
        if not stack or stack[-1][0] != name:
            line, column = _position(text, offset)
            opened = (f"closes class '{stack[-1][0]}' (opened at line {_position(text, stack[-1][1])[0]})"
                      if stack else "closes no open class")
            raise ModelicaSyntaxError(path, line, column, f"'end {name};' {opened}")
        stack.pop()
    return names


def locate(name, paths):
    """``(path, line, column)`` of the first use of identifier ``name`` in ``paths`` (or None)."""
    pattern = re.compile(rf"(?<![\w.]){re.escape(name)}\b")
    for path in paths:
        text = Path(path).read_text()
        match = pattern.search(_blank(text))
        if match:
            return (str(path), *_position(text, match.start()))
    return None


def _where(name, paths, class_name):
    found = locate(name, paths)
    return f"{found[0]}:{found[1]}:{found[2]}: " if found else f"{class_name}: "


def _close(name, candidates):
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=5, cutoff=0.5)
    return f"; close names: {', '.join(close)}" if close else ""


def undeclared_name_error(name, class_name, paths, declared):
    """The error for a name used in ``class_name`` but declared nowhere in it or its bases."""
    return UndeclaredNameError(f"{_where(name, paths, class_name)}undeclared variable '{name}' in "
                               f"{class_name}{_close(name, declared)}")


def unknown_function_error(name, class_name, paths, functions=()):
    """The error for a call of a function that is neither built in nor in the library."""
    return UnknownFunctionError(f"{_where(name, paths, class_name)}unknown function '{name}' in "
                                f"{class_name}{_close(name, [*BUILTIN_FUNCTIONS, *functions])}")
