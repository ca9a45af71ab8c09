"""Locate and parse the Modelica library (every ``.mo`` file below the library roots).

The roots: those added by the caller (``cosim --library DIR``, a project's own files:
:func:`added_roots`), then each folder of the ``MODELICAPATH`` environment variable, then the
shipped FlexArms library. A file that does not parse is set aside (``tree.broken``): it stops only
a build that needs a class it defines (:func:`find_class` raises its syntax error then).
"""

import collections
import contextlib
import difflib
import os
import re
from pathlib import Path

from pymoca import ast
from pymoca import parser as pm_parser

from cosim.compiler.diagnostics import class_spans
from cosim.compiler.provenance import library_digest
from cosim.errors import ModelicaSyntaxError, UnknownClassError

__all__ = ["DEFAULT_LIBRARY", "library_roots", "added_roots", "parse_library", "broken_note", "file_class", "walk_classes", "source_places", "function_names", "find_class", "list_models"]

DEFAULT_LIBRARY = Path(__file__).resolve().parents[2] / "modelica"
_ADDED = []  # roots added for this process (--library) or for a project's run (added_roots)
_HEADER = re.compile(r"^\s*(?:within\s+([\w.]*)\s*;)?.*?\b(?:partial\s+)?(?:model|block|package|class|"
                     r"connector|record|function|type)\s+(\w+)", re.S)


def library_roots():
    """The Modelica roots searched, in order: added ones, MODELICAPATH, the shipped library."""
    env = [Path(p) for p in os.environ.get("MODELICAPATH", "").split(os.pathsep) if p]
    roots = []
    for root in [*_ADDED, *env, DEFAULT_LIBRARY]:
        if Path(root).resolve() not in [Path(r).resolve() for r in roots]:
            roots.append(Path(root))
    return tuple(roots)


@contextlib.contextmanager
def added_roots(roots):
    """Search ``roots`` (folders or ``.mo`` files) first while the block runs."""
    roots = [Path(r) for r in roots]
    missing = [str(r) for r in roots if not r.exists()]
    if missing:
        from cosim.errors import CosimError

        raise CosimError(f"no such Modelica library folder or file: {', '.join(missing)}")
    _ADDED[:0] = roots
    try:
        yield
    finally:
        del _ADDED[:len(roots)]


def _guess_class(path):
    """Full name of the top class of a file that does not parse (a best effort, from its header)."""
    match = _HEADER.match(Path(path).read_text(errors="replace"))
    if not match:
        return None
    return f"{match.group(1)}.{match.group(2)}" if match.group(1) else match.group(2)


def _mo_files(roots):
    for root in roots:
        root = Path(root)
        if root.is_file():
            yield root
        else:
            yield from sorted(root.rglob("*.mo"))


_PARSED = collections.OrderedDict()  # (roots, sources digest) -> tree, the newest last
_PARSED_KEEP = 8  # trees kept (a library tree is ~1 MB; a test session uses a few roots)


def _sources_key(roots):
    """What a parsed tree depends on: the roots, as given and resolved (the tree keeps them as
    given, in library_roots and source_spans, so a relative root read again from another working
    folder must not get the first caller's tree), and every file's name and bytes
    (:func:`~cosim.compiler.provenance.library_digest`)."""
    return (tuple(str(r) for r in roots), tuple(str(Path(r).resolve()) for r in roots),
            library_digest(roots))


def parse_library(roots=None):
    """Parse every Modelica file below ``roots`` into one pymoca tree, once per content.

    The tree is cached by the roots and the bytes of every file (an edited file, however small
    the edit, parses again; the check reads the files, ~1 ms for the shipped library, against
    ~0.2 s for parsing it). Callers share the tree and must not change it: flattening and
    building leave it as it was (``tests/test_fmu_resolver.py`` checks it).

    Parameters
    ----------
    roots : sequence of path-like, optional
        Directories holding top-level packages (as on a MODELICAPATH), or single files
        (default: :func:`library_roots`).

    Returns
    -------
    pymoca.ast.Tree
        The merged tree; ``within`` clauses place each file's classes. Its ``source_spans``
        maps each class name to ``(file, start, end)`` of its text, ``library_roots`` holds
        the roots searched; ``broken`` lists
        ``(class name or None, ModelicaSyntaxError)`` of the files that do not parse (with file,
        line and column), or whose ``end`` names another class than the one it closes.
    """
    roots = library_roots() if roots is None else roots
    key = _sources_key(roots)
    if key in _PARSED:
        _PARSED.move_to_end(key)
        return _PARSED[key]
    tree = _parse_files(roots)
    _PARSED[key] = tree
    while len(_PARSED) > _PARSED_KEEP:
        _PARSED.popitem(last=False)
    return tree


def _parse_files(roots):
    """One pymoca tree of the files below ``roots`` (see :func:`parse_library`)."""
    tree = ast.Tree()
    tree.source_spans, tree.broken = {}, []
    tree.library_roots = tuple(Path(r) for r in roots)
    for path in _mo_files(roots):
        try:
            spans = class_spans(path)
            parsed = pm_parser.parse_file(path)
        except ModelicaSyntaxError as exc:
            tree.broken.append((_guess_class(path), exc))
            continue
        except pm_parser.ModelicaSyntaxError as exc:
            _, line, column = exc.args[1][:3]
            tree.broken.append((_guess_class(path), ModelicaSyntaxError(path, line, column, exc.args[0])))
            continue
        tree.source_spans.update({name: (Path(path), *span) for name, span in spans.items()})
        tree.extend(parsed)
    return tree


def broken_note(tree):
    """``' (skipped, they do not parse: file:line: ...)'`` for a message, or '' when none is broken."""
    broken = getattr(tree, "broken", [])
    return f" (skipped, as they do not parse: {'; '.join(str(e) for _, e in broken)})" if broken else ""


def file_class(path):
    """The full name of the top class a ``.mo`` file defines (``within`` included).

    Raises
    ------
    CosimError
        No such file, or no class in it; ModelicaSyntaxError for a mismatched ``end``.
    """
    from cosim.errors import CosimError

    path = Path(path)
    if not path.is_file():
        raise CosimError(f"{path}: no such Modelica file")
    spans = class_spans(path)
    if not spans:
        raise CosimError(f"{path}: defines no class")
    return next(iter(spans))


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


def walk_classes(tree):
    """``(full name, class)`` of every class of ``tree``, depth first."""
    return list(_walk(tree))


def find_class(tree, class_name):
    """Return the class ``class_name`` of ``tree`` or raise UnknownClassError naming close names."""
    node = tree
    for part in class_name.split("."):
        node = node.classes.get(part) if node is not None else None
    if node is None:
        for name, error in getattr(tree, "broken", []):
            if name and (class_name == name or class_name.startswith(name + ".")):
                raise error
        names = [n for n, c in _walk(tree) if c.type in ("model", "block", "package", "class")]
        close = difflib.get_close_matches(class_name, names, n=5, cutoff=0.5)
        hint = f"; close names: {', '.join(close)}" if close else ""
        raise UnknownClassError(f"unknown class '{class_name}'{hint}{broken_note(tree)}")
    return node


def list_models(tree, root="FlexArms"):
    """Names of the non-partial ``model`` and ``block`` classes below package ``root``."""
    top = find_class(tree, root)
    return [
        f"{root}.{name}"
        for name, cls in _walk(top)
        if cls.type in ("model", "block") and not cls.partial
    ]
