"""Build and load the native stepping core (``cosim/master/c/engine.c``).

The library is compiled with gcc on first use (the same compiler that builds the FMUs) into a
cache folder inside the package, ``cosim/master/c/_build/`` (or ``~/.cache/flexarm-cosim`` when
the package folder is read-only), under a name hashed from the source, the flags and the gcc
version: an edited source or another compiler never loads a stale library. ``make install``
builds it once, so the first run does not pay for it; a fresh clone works without that step too.
"""

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from cosim.errors import BuildError

__all__ = ["engine_library", "FLAGS", "SOURCE"]

SOURCE = Path(__file__).resolve().parent / "c" / "engine.c"
#: -ffp-contract=off: no fused multiply-add, so the table arithmetic equals numpy's bit for bit
FLAGS = ["-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-fPIC", "-shared", "-ffp-contract=off"]
_LOADED = {}


def _gcc():
    gcc = shutil.which("gcc")
    if gcc is None:
        raise BuildError("the native engine needs gcc to build cosim/master/c/engine.c and none is on "
                         "PATH; install gcc, or run with [simulation] engine = \"python\" (cosim run "
                         "--engine python)")
    return gcc


def _cache_dirs():
    yield SOURCE.parent / "_build"
    yield Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "flexarm-cosim"


def _library_name(gcc):
    version = subprocess.run([gcc, "--version"], capture_output=True, text=True).stdout
    digest = hashlib.sha256(SOURCE.read_bytes() + " ".join(FLAGS).encode() + version.encode())
    return f"engine-{digest.hexdigest()[:16]}.so"


def _compile(gcc, target):
    """Compile into a temporary file next to ``target`` and rename (concurrent builds are safe)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".engine.", suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        proc = subprocess.run([gcc, *FLAGS, str(SOURCE), "-o", tmp], capture_output=True, text=True)
        if proc.returncode:
            raise BuildError(f"gcc could not build {SOURCE}:\n{proc.stderr.strip()}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def engine_library():
    """The loaded engine (ctypes CDLL), built first when no cached build matches.

    Raises
    ------
    BuildError
        gcc is missing, or the source does not compile.
    """
    if "lib" in _LOADED:
        return _LOADED["lib"]
    gcc = _gcc()
    name = _library_name(gcc)
    path, last_error = None, None
    for folder in _cache_dirs():
        candidate = folder / name
        if candidate.is_file():
            path = candidate
            break
        try:
            _compile(gcc, candidate)
            path = candidate
            break
        except OSError as exc:  # a read-only package folder: try the user's cache
            last_error = exc
    if path is None:
        raise BuildError(f"cannot write the native engine's build anywhere: {last_error}")
    lib = ctypes.CDLL(str(path))
    lib.engine_run.restype = ctypes.c_int
    _LOADED["lib"] = lib
    return lib


if __name__ == "__main__":
    print(engine_library()._name)
