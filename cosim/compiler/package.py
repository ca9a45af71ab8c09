"""Build an FMU with the embedded compiler: generate C, compile with gcc, zip, rename into place.

Nothing is written to the output folder until the archive is complete: a failed build leaves
no file behind (the archive is written next to its final name, then renamed).
"""

import hashlib
import html
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import casadi as ca

from cosim.compiler.causalize import causalize
from cosim.compiler.codegen import write_config, write_functions
from cosim.compiler.frontend import flatten_class
from cosim.compiler.model_description import model_description_xml
from cosim.errors import BackendUnavailableError, BuildError

__all__ = ["build_embedded", "source_files", "C_DIR", "CFLAGS", "PLATFORMS"]

C_DIR = Path(__file__).resolve().parent / "c"
CFLAGS = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-std=c99", "-Wall", "-Wno-unused-variable",
          "-Wno-unused-but-set-variable", "-Wno-misleading-indentation"]


def _guid(flat, generated_c):
    digest = hashlib.sha256()
    digest.update(flat.class_name.encode())
    for v in flat.real_variables() + flat.constants:
        digest.update(f"{v.name}|{v.kind}|{v.start}".encode())
    digest.update(generated_c.encode())
    return "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"


WRAPPER_SOURCES = sorted(p.name for p in C_DIR.glob("*.c"))


def source_files():
    """The C files of every FMU, in compile order: the generic wrapper, then the model's."""
    return WRAPPER_SOURCES + ["model_funcs.c"]


# FMI 2.0 platform folder -> (compiler, flags, binary suffix, Debian package of the compiler)
PLATFORMS = {
    "linux64": ("gcc", None, ".so", "gcc"),  # None: CFLAGS, read at build time
    # exports: only the fmi2 functions (FMI2_Export is __declspec(dllexport) on _WIN32); C99 printf
    # formats (%zu) from mingw's own stdio; libgcc linked in, so the DLL needs only KERNEL32 and msvcrt
    "win64": ("x86_64-w64-mingw32-gcc", ["-shared", "-O2", "-std=c99", "-Wall", "-Wno-unused-variable",
                                         "-Wno-unused-but-set-variable", "-Wno-misleading-indentation",
                                         "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc"], ".dll", "gcc-mingw-w64-x86-64"),
}


def _compile(sources_dir, binary, platform="linux64"):
    compiler, flags, _suffix, package = PLATFORMS[platform]
    flags = CFLAGS if flags is None else flags
    if shutil.which(compiler) is None:
        raise BackendUnavailableError(f"'{compiler}' is not on PATH: the {platform} binary cannot be built "
                                      f"(Debian package {package})")
    binary.parent.mkdir(parents=True, exist_ok=True)
    cmd = [compiler, *flags, f"-I{sources_dir}", *(str(sources_dir / name) for name in source_files()),
           "-o", str(binary), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{compiler} failed ({' '.join(cmd)}):\n{proc.stderr[-4000:]}")


def _documentation(flat):
    info = flat.documentation or f"<p>{html.escape(flat.description)}</p>"
    return (f"<html><head><title>{flat.class_name}</title></head><body>"
            f"<h1>{flat.class_name}</h1><p>{html.escape(flat.description)}</p>{info}"
            "<h2>Solver</h2><p>Co-Simulation: Dormand-Prince 5(4) with step-size control, relative "
            "and absolute tolerance from fmi2SetupExperiment (default 1e-8); inputs held over each "
            "communication step unless input derivatives are set (fmi2SetRealInputDerivatives, order 1, "
            "after fmi2SetReal of the input); the extrapolation never overwrites the inputs. A step that "
            "cannot be completed returns fmi2Discard with the states and outputs of the last accepted "
            "integrator step, whose time fmi2GetRealStatus(fmi2LastSuccessfulTime) reports.</p>"
            "<h2>Calling sequence</h2><p>Every function checks the state of the FMI 2.0 state machine and "
            "the interface type; a forbidden call, a wrong array length, an unknown value reference or a "
            "NULL pointer returns fmi2Error with a log message and puts the instance in the error state, "
            "where only fmi2SetDebugLogging, fmi2Reset, fmi2FreeInstance and the FMU-state functions that "
            "roll back are accepted. FMU states can be saved, restored and serialized (same binary only)."
            "</p></body></html>")


def _zip(staging, target):
    tmp = target.with_name(target.name + ".part")
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(staging.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(staging).as_posix())
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def build_embedded(class_name, out_dir, tree, platforms=("linux64",)):
    """Compile one class to ``out_dir/<modelIdentifier>.fmu`` with pymoca + CasADi + gcc.

    Parameters
    ----------
    class_name : str
    out_dir : path-like
    tree : pymoca.ast.Tree
        Parsed library (:func:`cosim.compiler.library.parse_library`).
    platforms : sequence of str
        Binaries to include, keys of :data:`PLATFORMS` (win64: cross-compiled with mingw-w64).

    Returns
    -------
    pathlib.Path
        The FMU.
    """
    flat = flatten_class(tree, class_name)
    explicit = causalize(flat)
    mid = flat.model_identifier
    with tempfile.TemporaryDirectory(prefix=f"cosim_{mid}_") as tmp:
        staging = Path(tmp) / "fmu"
        sources = staging / "sources"
        sources.mkdir(parents=True)
        guid = _guid(flat, write_functions(flat, explicit, sources).read_text())
        write_config(flat, explicit, guid, sources)
        for name in WRAPPER_SOURCES + sorted(p.name for p in C_DIR.glob("*.h")):
            shutil.copy(C_DIR / name, sources)
        for header in (C_DIR / "include").glob("*.h"):
            shutil.copy(header, sources)
        for platform in platforms:
            if platform not in PLATFORMS:
                raise BuildError(f"unknown platform '{platform}'; choose from {', '.join(PLATFORMS)}")
            _compile(sources, staging / "binaries" / platform / f"{mid}{PLATFORMS[platform][2]}", platform)
        ode = ca.Function("ode_split", [explicit.t, explicit.x, explicit.u, explicit.p, explicit.pc,
                                        explicit.wg], [explicit.dx, explicit.w])
        xml = model_description_xml(flat, ode, guid, source_files())
        (staging / "modelDescription.xml").write_text(xml)
        (staging / "documentation").mkdir()
        (staging / "documentation" / "index.html").write_text(_documentation(flat))
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / f"{mid}.fmu"
        _zip(staging, target)
    return target
