"""What an FMU was built from, so that a stale FMU is never run.

Every FMU the embedded compiler builds carries ``resources/cosim_build.json``:

- ``class``: the Modelica class; ``backend``: the compiler that built it (casadi or omc);
- ``compiler``: a digest of the compiler itself (this package's compiler sources, C wrapper
  included, and the pymoca and CasADi versions): a changed compiler rebuilds everything;
- ``library``: a digest of every ``.mo`` file of the library roots it was built from (cheap to
  recompute, changes with any edit anywhere in the library);
- ``flat``: a digest of the flattened class (its equations, variables, start values and
  parameter values), which changes only when the class itself, a base class or anything it uses
  changes.

:func:`staleness` compares an FMU with the sources now: the library digest first (the common,
unchanged case costs a few milliseconds), the flattened class only when the library changed.
"""

import functools
import hashlib
import json
import os
import zipfile
from importlib import metadata
from pathlib import Path

__all__ = ["RECORD", "compiler_digest", "library_digest", "flat_digest", "build_record", "read_record",
           "staleness"]

RECORD = "resources/cosim_build.json"
COMPILER_DIR = Path(__file__).resolve().parent
# the modules of cosim/ outside the compiler that the compiler imports (the rank that decides a
# singular block, the literals written into C and XML, the version): a change rebuilds too;
# tests/test_architecture.py checks that the list is complete
COMPILER_USES = ("__init__.py", "errors.py", "generated_text.py", "numerics.py")


def _files_digest(paths, root):
    digest = hashlib.sha256()
    for path in sorted(paths):
        digest.update(str(Path(path).relative_to(root) if root else path).encode())
        digest.update(b"\0")
        digest.update(Path(path).read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def compiler_digest():
    """Digest of the compiler's own sources, of the modules outside it that it uses
    (``COMPILER_USES``) and of the pymoca and CasADi versions (once per process: the compiler
    does not change under a running program)."""
    sources = [p for p in COMPILER_DIR.rglob("*") if p.is_file() and p.suffix in (".py", ".c", ".h")]
    sources += [COMPILER_DIR.parent / name for name in COMPILER_USES]
    versions = "|".join(f"{name}={metadata.version(name)}" for name in ("pymoca", "casadi"))
    return hashlib.sha256((versions + _files_digest(sources, COMPILER_DIR.parent)).encode()).hexdigest()


def library_digest(roots):
    """Digest of every ``.mo`` file below the library roots (directories or single files)."""
    digests = []
    for root in roots:
        root = Path(root)
        files = [root] if root.is_file() else sorted(root.rglob("*.mo"))
        digests.append(_files_digest(files, root if root.is_dir() else None))
    return hashlib.sha256("|".join(digests).encode()).hexdigest()


def flat_digest(flat):
    """Digest of a :class:`~cosim.compiler.flatmodel.FlatModel`: its description and experiment,
    its variables with their attributes, the residual equations and the parameter and start
    expressions (CasADi prints an SX expression whole)."""
    digest = hashlib.sha256(flat.class_name.encode())
    digest.update(repr((flat.description, flat.documentation, sorted(flat.experiment.items()))).encode())
    for group in (flat.states, flat.derivatives, flat.algebraics, flat.inputs, flat.parameters,
                  flat.calculated, flat.constants):
        for var in group:
            digest.update(repr(sorted(vars(var).items())).encode())
    for expression in (flat.residuals, flat.pc_values, flat.x_start):
        digest.update(str(expression).encode())
    return digest.hexdigest()


def build_record(class_name, roots, flat, backend):
    """The record written into an FMU built from ``class_name`` of the library ``roots`` by
    ``backend`` ('casadi' or 'omc'; ``flat`` None when the class was not flattened here)."""
    return {"class": class_name, "backend": backend, "compiler": compiler_digest(),
            "library": library_digest(roots), "flat": flat_digest(flat) if flat is not None else None}


def read_record(fmu):
    """The build record of an FMU, or None (not built by this compiler, or unreadable)."""
    try:
        with zipfile.ZipFile(fmu) as zf:
            return json.loads(zf.read(RECORD))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def staleness(fmu, class_name, roots, flatten):
    """Why the FMU at ``fmu`` no longer matches ``class_name`` of ``roots`` (None when it does).

    Parameters
    ----------
    fmu : path-like
    class_name : str
    roots : sequence of path-like
        The Modelica library roots the class is built from.
    flatten : callable
        ``flatten(class_name, roots) -> FlatModel``, called only when the library changed.
    """
    record = read_record(fmu)
    if record is None:
        return "it carries no build record (built by another tool or an older version)"
    if record.get("class") != class_name:
        return f"it was built from {record.get('class')}"
    if record.get("compiler") != compiler_digest():
        return "the compiler changed since it was built"
    if record.get("library") == library_digest(roots):
        return None
    if record.get("flat") and record["flat"] == flat_digest(flatten(class_name, roots)):
        _rewrite_record(fmu, dict(record, library=library_digest(roots)))  # flatten once per edit
        return None
    return "its Modelica source changed since it was built"


def _rewrite_record(fmu, record):
    """Replace the FMU's build record (a copy of the archive renamed over it)."""
    fmu = Path(fmu)
    tmp = fmu.with_name(fmu.name + ".part")
    try:
        with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                data = json.dumps(record, indent=1).encode() if item.filename == RECORD else src.read(item)
                dst.writestr(item, data)
        os.replace(tmp, fmu)
    finally:
        if tmp.exists():
            tmp.unlink()
