"""Modelica to FMI 2.0: the embedded compiler (pymoca + CasADi + gcc) and the omc backend."""

from pathlib import Path

from cosim.compiler.library import (DEFAULT_LIBRARY, added_roots, broken_note, file_class, library_roots,
                                    list_models, parse_library)
from cosim.compiler.omc import build_omc, omc_available
from cosim.compiler.package import NUMERIC_MIN, build_embedded
from cosim.errors import CosimError, ModelicaSyntaxError, UnknownClassError

__all__ = ["build", "build_all", "default_models", "COMPILERS"]

COMPILERS = ("auto", "casadi", "omc")


def _backend(compiler):
    if compiler not in COMPILERS:
        raise CosimError(f"unknown compiler '{compiler}'; choose one of {', '.join(COMPILERS)}")
    return "casadi" if compiler == "auto" else compiler


def _class_names(names):
    """Class names, ``.mo`` files given by path replaced by the class they define; the files."""
    files = [Path(n) for n in names if str(n).endswith(".mo")]
    return [file_class(n) if str(n).endswith(".mo") else n for n in names], files


def _noting_broken(tree, build_one):
    """``build_one()``; an error that a set-aside file may cause gets that file named."""
    try:
        return build_one()
    except (ModelicaSyntaxError, UnknownClassError):
        raise
    except CosimError as exc:
        if not broken_note(tree):
            raise
        try:
            noted = type(exc)(f"{exc}{broken_note(tree)}")
        except TypeError:
            raise exc from None
        raise noted from None


def build(class_names, out_dir="fmus", compiler="auto", roots=None, platforms=("linux64",),
          numeric_min=NUMERIC_MIN):
    """Build one FMU per class name.

    Parameters
    ----------
    class_names : list of str
        Full Modelica class names (``FlexArms.ElasticJoint.OneLink``), or ``.mo`` files (the
        class each defines; the file is searched first).
    out_dir : path-like, default 'fmus'
    compiler : {'auto', 'casadi', 'omc'}
        ``auto`` is the embedded compiler (pymoca + CasADi).
    roots : sequence of path-like, optional
        Modelica library roots (default :func:`~cosim.compiler.library.library_roots`).
    platforms : sequence of str
        Binaries of the embedded compiler's FMUs: ``linux64`` and optionally ``win64``.
    numeric_min : int or None
        Embedded compiler: linear blocks of at least this many unknowns are solved numerically
        at run time (dense LU in the generated C), smaller ones symbolically; None: all
        symbolically.

    Returns
    -------
    list of pathlib.Path

    A file of the library that does not parse stops only the classes it defines; when another
    error may come from it (a class it defines is missing), the message names it.
    """
    backend = _backend(compiler)
    names, files = _class_names(class_names)
    with added_roots(files):
        if backend == "omc":
            if tuple(platforms) != ("linux64",):
                raise CosimError("the omc backend builds linux64 binaries only; use --compiler casadi for win64")
            return [build_omc(name, out_dir, roots or library_roots()) for name in names]
        tree = parse_library(roots)
        return [_noting_broken(tree, lambda name=name: build_embedded(name, Path(out_dir), tree, platforms,
                                                                        numeric_min))
                for name in names]


def default_models(roots=(DEFAULT_LIBRARY,)):
    """Every non-partial model and block of the FlexArms library."""
    return list_models(parse_library(roots))


def build_all(out_dir="fmus", compiler="auto"):
    """Build every model of the library (``make fmus``)."""
    return build(default_models(), out_dir, compiler)
