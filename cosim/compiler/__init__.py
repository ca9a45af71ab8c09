"""Modelica to FMI 2.0: the embedded compiler (pymoca + CasADi + gcc) and the omc backend."""

from pathlib import Path

from cosim.compiler.library import DEFAULT_LIBRARY, list_models, parse_library
from cosim.compiler.omc import build_omc, omc_available
from cosim.compiler.package import NUMERIC_MIN, build_embedded
from cosim.errors import CosimError

__all__ = ["build", "build_all", "default_models", "COMPILERS"]

COMPILERS = ("auto", "casadi", "omc")


def _backend(compiler):
    if compiler not in COMPILERS:
        raise CosimError(f"unknown compiler '{compiler}'; choose one of {', '.join(COMPILERS)}")
    return "casadi" if compiler == "auto" else compiler


def build(class_names, out_dir="fmus", compiler="auto", roots=(DEFAULT_LIBRARY,), platforms=("linux64",),
          numeric_min=NUMERIC_MIN):
    """Build one FMU per class name.

    Parameters
    ----------
    class_names : list of str
        Full Modelica class names (``FlexArms.ElasticJoint.OneLink``).
    out_dir : path-like, default 'fmus'
    compiler : {'auto', 'casadi', 'omc'}
        ``auto`` is the embedded compiler (pymoca + CasADi).
    roots : sequence of path-like
        Modelica library roots.
    platforms : sequence of str
        Binaries of the embedded compiler's FMUs: ``linux64`` and optionally ``win64``.
    numeric_min : int or None
        Embedded compiler: linear blocks of at least this many unknowns are solved numerically
        at run time (dense LU in the generated C), smaller ones symbolically; None: all
        symbolically.

    Returns
    -------
    list of pathlib.Path
    """
    backend = _backend(compiler)
    if backend == "omc":
        if tuple(platforms) != ("linux64",):
            raise CosimError("the omc backend builds linux64 binaries only; use --compiler casadi for win64")
        return [build_omc(name, out_dir, roots) for name in class_names]
    tree = parse_library(roots)
    return [build_embedded(name, Path(out_dir), tree, platforms, numeric_min) for name in class_names]


def default_models(roots=(DEFAULT_LIBRARY,)):
    """Every non-partial model and block of the FlexArms library."""
    return list_models(parse_library(roots))


def build_all(out_dir="fmus", compiler="auto"):
    """Build every model of the library (``make fmus``)."""
    return build(default_models(), out_dir, compiler)
