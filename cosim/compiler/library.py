"""Locate and parse the Modelica library (every ``.mo`` file below the library roots)."""

import difflib
from pathlib import Path

from pymoca import ast
from pymoca import parser as pm_parser

from cosim.compiler.diagnostics import class_spans
from cosim.errors import ModelicaSyntaxError, UnknownClassError

__all__ = ["DEFAULT_LIBRARY", "parse_library", "source_places", "function_names", "find_class", "list_models"]

DEFAULT_LIBRARY = Path(__file__).resolve().parents[2] / "modelica"


def _mo_files(roots):
    for root in roots:
        root = Path(root)
        if root.is_file():
            yield root
        else:
            yield from sorted(root.rglob("*.mo"))


def parse_library(roots=(DEFAULT_LIBRARY,)):
    """Parse every Modelica file below ``roots`` into one pymoca tree.

    Parameters
    ----------
    roots : sequence of path-like
        Directories holding top-level packages (as on a MODELICAPATH), or single files.

    Returns
    -------
    pymoca.ast.Tree
        The merged tree; ``within`` clauses place each file's classes. Its ``source_spans``
        maps each class name to ``(file, start, end)`` of its text, ``library_roots`` holds
        ``roots``.

    Raises
    ------
    ModelicaSyntaxError
        With the file, line and column of the first file that does not parse, or whose ``end``
        names another class than the one it closes.
    """
    tree = ast.Tree()
    tree.source_spans = {}
    tree.library_roots = tuple(Path(r) for r in roots)
    for path in _mo_files(roots):
        try:
            parsed = pm_parser.parse_file(path)
        except pm_parser.ModelicaSyntaxError as exc:
            _, line, column = exc.args[1][:3]
            raise ModelicaSyntaxError(path, line, column, exc.args[0]) from None
        tree.source_spans.update({name: (Path(path), *span) for name, span in class_spans(path).items()})
        tree.extend(parsed)
    return tree


def source_places(tree, class_names):
    """``(path, start, end)`` of each of ``class_names`` in its file (a tree of :func:`parse_library`)."""
    spans = getattr(tree, "source_spans", {})
    return [spans[name] for name in class_names if name in spans]


def function_names(tree):
    """Short names of the functions the library defines."""
    return sorted({name.rpartition(".")[2] for name, cls in _walk(tree) if cls.type == "function"})


def _walk(cls, prefix=""):
    for name, child in cls.classes.items():
        full = f"{prefix}{name}"
        yield full, child
        yield from _walk(child, full + ".")


def find_class(tree, class_name):
    """Return the class ``class_name`` of ``tree`` or raise UnknownClassError naming close names."""
    node = tree
    for part in class_name.split("."):
        node = node.classes.get(part) if node is not None else None
    if node is None:
        names = [n for n, c in _walk(tree) if c.type in ("model", "block", "package", "class")]
        close = difflib.get_close_matches(class_name, names, n=5, cutoff=0.5)
        hint = f"; close names: {', '.join(close)}" if close else ""
        raise UnknownClassError(f"unknown class '{class_name}'{hint}")
    return node


def list_models(tree, root="FlexArms"):
    """Names of the non-partial ``model`` and ``block`` classes below package ``root``."""
    top = find_class(tree, root)
    return [
        f"{root}.{name}"
        for name, cls in _walk(top)
        if cls.type in ("model", "block") and not cls.partial
    ]
