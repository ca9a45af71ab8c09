"""Build an FMU with the embedded compiler: generate C, compile with gcc, zip, rename into place.

Nothing is written to the output folder until the archive is complete: a failed build leaves
no file behind (the archive is written next to its final name, then renamed).
"""

import hashlib
import json
import html
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

from cosim.compiler.causalize import causalize
from cosim.compiler.codegen import write_config, write_functions, write_labels
from cosim.compiler.frontend import flatten_class
from cosim.compiler.model_description import model_description_xml
from cosim.compiler.provenance import RECORD, build_record, compiler_digest, flat_digest
from cosim.compiler.staging import build_stages
from cosim.errors import BackendUnavailableError, BuildError

__all__ = ["build_embedded", "WRAPPER_SOURCES", "C_DIR", "CFLAGS", "PLATFORMS", "NUMERIC_MIN"]

# Linear blocks of at least this many unknowns are solved numerically at run time (dense LU in
# the generated code), smaller ones symbolically. Measured on the synthetic arm (bench/scaling.py,
# CPU s, symbolic / numeric): build 0.74 / 0.68 (n = 4), 0.94 / 0.69 (5), 1.27 / 0.76 (6),
# 1.76 / 0.94 (7), 2.13 / 1.11 (8); 1000 CS steps 0.0126 / 0.0132, 0.0144 / 0.0145,
# 0.0173 / 0.0168, 0.0221 / 0.0185, 0.0237 / 0.0215. Up to 5 unknowns the symbolic solve runs
# as fast or faster; from 6 on the numeric one runs faster and builds faster (the symbolic
# build grows as n^5 beyond 8: 40 s at n = 16).
NUMERIC_MIN = 6

C_DIR = Path(__file__).resolve().parent / "c"
CFLAGS = ["-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-std=c99", "-Wall", "-Wno-unused-variable",
          "-Wno-unused-but-set-variable", "-Wno-misleading-indentation"]


def _guid(flat, numeric_min):
    """The FMU's GUID, from what determines every generated file: the flat model (its
    variables, equations and bindings), the compiler's own sources and its pymoca and CasADi
    versions, and ``numeric_min``. Known before any code is generated, so that the wrapper
    (whose ``model_config.h`` holds the GUID) compiles while the model's code is generated."""
    digest = hashlib.sha256()
    digest.update(flat.class_name.encode())
    for v in flat.real_variables() + flat.constants:
        digest.update(f"{v.name}|{v.kind}|{v.start}".encode())
    digest.update(f"{flat_digest(flat)}|{compiler_digest()}|{numeric_min!r}".encode())
    return "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"


WRAPPER_SOURCES = sorted(p.name for p in C_DIR.glob("*.c"))  # the generic wrapper, the dense LU included
# the stepping path (integrator, model evaluation, dense LU) at -O2; the FMI calling layer at
# COLD_LEVEL, compiled as one unit of each level
HOT_SOURCES = ("dense_lu.c", "dopri.c", "model_eval.c")
COLD_LEVEL = "-O1"


def _wrapper_levels():
    return {name: "-O2" if name in HOT_SOURCES else COLD_LEVEL for name in WRAPPER_SOURCES}


# FMI 2.0 platform folder -> (compiler, flags, binary suffix, Debian package of the compiler)
PLATFORMS = {
    "linux64": ("gcc", None, ".so", "gcc"),  # None: CFLAGS, read at build time
    # exports: only the fmi2 functions (FMI2_Export is __declspec(dllexport) on _WIN32); C99 printf
    # formats (%zu) from mingw's own stdio; libgcc linked in, so the DLL needs only KERNEL32 and msvcrt
    "win64": ("x86_64-w64-mingw32-gcc", ["-shared", "-O2", "-std=c99", "-Wall", "-Wno-unused-variable",
                                         "-Wno-unused-but-set-variable", "-Wno-misleading-indentation",
                                         "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc"], ".dll", "gcc-mingw-w64-x86-64"),
}
_LINK_FLAGS = ("-shared", "-static-libgcc")


class _Compiler:
    """Compiles C sources for each platform while the build goes on, then links.

    ``compile(path, level)`` starts the compiler on one source in a pool of one worker per core
    (the platform's flags with -O2 replaced by ``level``): the build hands over each generated
    file as soon as it is written and keeps generating the next. ``compile_unit`` compiles
    several sources as one translation unit (one compiler process and one parse of the shared
    headers: the wrapper's eight sources). ``link`` waits for every object (the first failure is
    raised) and links the binaries. Leaving the ``with`` block waits for running compilers.
    """

    def __init__(self, obj_dir, platforms):
        for platform in platforms:
            if platform not in PLATFORMS:
                raise BuildError(f"unknown platform '{platform}'; choose from {', '.join(PLATFORMS)}")
            compiler, _flags, _suffix, package = PLATFORMS[platform]
            if shutil.which(compiler) is None:
                raise BackendUnavailableError(f"'{compiler}' is not on PATH: the {platform} binary cannot "
                                              f"be built (Debian package {package})")
        self.obj_dir, self.platforms = Path(obj_dir), tuple(platforms)
        self.obj_dir.mkdir(parents=True, exist_ok=True)
        self.objects = {platform: [] for platform in self.platforms}
        self.futures = []
        self.pool = ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.pool.shutdown(wait=True, cancel_futures=True)

    def compile(self, path, level, include_dir=None):
        """Start compiling ``path`` at ``level`` for every platform."""
        include_dir = Path(include_dir or Path(path).parent)
        for platform in self.platforms:
            compiler, flags, _suffix, _package = PLATFORMS[platform]
            obj = self.obj_dir / platform / f"{Path(path).name}.o"
            obj.parent.mkdir(exist_ok=True)
            cmd = [compiler, *(level if f == "-O2" else f for f in (flags or CFLAGS) if f not in _LINK_FLAGS),
                   f"-I{include_dir}", "-c", str(path), "-o", str(obj)]
            self.objects[platform].append(str(obj))
            self.futures.append(self.pool.submit(_run, cmd))

    def compile_unit(self, sources_dir, names, level, unit_name="wrapper"):
        """Start compiling the sources ``names`` of ``sources_dir`` as one translation unit."""
        unit = self.obj_dir / f"{unit_name}{level}.c"
        unit.write_text("".join(f'#include "{name}"\n' for name in sorted(names)))
        self.compile(unit, level, include_dir=sources_dir)

    def link(self, binaries):
        """Wait for the objects, then link ``binaries[platform]`` for each platform."""
        for future in self.futures:
            future.result()
        for platform in self.platforms:
            compiler, flags, _suffix, _package = PLATFORMS[platform]
            binaries[platform].parent.mkdir(parents=True, exist_ok=True)
            _run([compiler, *(f for f in (flags or CFLAGS) if f in _LINK_FLAGS), *self.objects[platform],
                  "-o", str(binaries[platform]), "-lm"])


def _run(cmd, cwd=None):
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        raise BuildError(f"{cmd[0]} failed ({' '.join(cmd)}):\n{proc.stderr[-4000:]}")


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


def build_embedded(class_name, out_dir, tree, platforms=("linux64",), numeric_min=NUMERIC_MIN):
    """Compile one class to ``out_dir/<modelIdentifier>.fmu`` with pymoca + CasADi + gcc.

    Parameters
    ----------
    class_name : str
    out_dir : path-like
    tree : pymoca.ast.Tree
        Parsed library (:func:`cosim.compiler.library.parse_library`).
    platforms : sequence of str
        Binaries to include, keys of :data:`PLATFORMS` (win64: cross-compiled with mingw-w64).
    numeric_min : int or None
        Linear blocks of at least this many unknowns are solved numerically at run time;
        None solves all symbolically.

    Returns
    -------
    pathlib.Path
        The FMU.
    """
    flat = flatten_class(tree, class_name)
    model_id = flat.model_identifier
    with tempfile.TemporaryDirectory(prefix=f"cosim_{model_id}_") as tmp, _Compiler(Path(tmp) / "obj", platforms) as cc:
        staging = Path(tmp) / "fmu"
        sources = staging / "sources"
        sources.mkdir(parents=True)
        # the wrapper compiles while the model is causalized and its code generated, each
        # generated file as soon as it is written
        guid = _guid(flat, numeric_min)
        write_config(flat, guid, sources)
        for name in WRAPPER_SOURCES + sorted(p.name for p in C_DIR.glob("*.h")):
            shutil.copy(C_DIR / name, sources)
        for header in (C_DIR / "include").glob("*.h"):
            shutil.copy(header, sources)
        levels = _wrapper_levels()
        for level in sorted(set(levels.values()), reverse=True):
            cc.compile_unit(sources, [name for name in WRAPPER_SOURCES if levels[name] == level], level)
        explicit = causalize(flat, numeric_min)
        staged = build_stages(flat, explicit) if explicit.numeric_blocks else None
        labels_c = write_labels(staged.residual_labels() if staged else explicit.residual_labels(), sources)
        cc.compile(labels_c, "-O1")
        generated = write_functions(flat, explicit, sources, staged, ready=cc.compile)
        generated[labels_c] = "-O1"
        files = {**levels, **{path.name: opt for path, opt in generated.items()}}
        ode = ca.Function("ode_split", [explicit.t, explicit.x, explicit.u, explicit.p, explicit.pc,
                                        explicit.wg], [explicit.dx, explicit.w])
        xml = model_description_xml(flat, ode, guid, list(files))
        (staging / "modelDescription.xml").write_text(xml)
        (staging / "documentation").mkdir()
        (staging / "documentation" / "index.html").write_text(_documentation(flat))
        record = build_record(class_name, getattr(tree, "library_roots", ()), flat, backend="casadi")
        (staging / RECORD).parent.mkdir(parents=True, exist_ok=True)
        (staging / RECORD).write_text(json.dumps(record, indent=1))
        cc.link({platform: staging / "binaries" / platform / f"{model_id}{PLATFORMS[platform][2]}"
                 for platform in platforms})
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / f"{model_id}.fmu"
        _zip(staging, target)
    return target
