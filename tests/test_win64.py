"""The optional win64 binary (mingw-w64 cross compiler): exports and a 1 s CS run under wine64."""

import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from cosim.compiler import build
from cosim.compiler.package import C_DIR

MINGW = "x86_64-w64-mingw32-gcc"
OBJDUMP = shutil.which("x86_64-w64-mingw32-objdump") or shutil.which("objdump")
WINE64 = shutil.which("wine64") or next((p for p in ("/usr/lib/wine/wine64",) if os.path.exists(p)), None)
LOADER = Path(__file__).with_name("fmi2_loader.c")
HEADERS = C_DIR / "include"

needs_mingw = pytest.mark.skipif(shutil.which(MINGW) is None or OBJDUMP is None,
                                 reason=f"{MINGW} (Debian gcc-mingw-w64-x86-64) is not installed: no win64 build; "
                                        ".ci/run installs it")
needs_wine = pytest.mark.skipif(WINE64 is None, reason="wine64 (Debian wine64) is not installed: the win64 binary "
                                                       "cannot be run here; .ci/run installs it")


def _standard_functions():
    """Every function the FMI 2.0 header declares (fmi2Functions.h), independent of the wrapper."""
    text = (HEADERS / "fmi2Functions.h").read_text()
    return set(re.findall(r"FMI2_Export\s+fmi2\w+TYPE\s+(fmi2\w+)\s*;", text))


@pytest.fixture(scope="module")
def win64_fmu(tmp_path_factory):
    if shutil.which(MINGW) is None:
        pytest.skip(f"{MINGW} (Debian gcc-mingw-w64-x86-64) is not installed: no win64 build; .ci/run installs it")
    out = tmp_path_factory.mktemp("win64")
    (path,) = build(["FlexArms.ElasticJoint.OneLink"], out_dir=out, platforms=("linux64", "win64"))
    folder = out / "unzipped"
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    return path, folder


@needs_mingw
def test_win64_binary_exports_every_fmi2_function(win64_fmu):
    _, folder = win64_fmu
    dll = next((folder / "binaries" / "win64").glob("*.dll"))
    table = subprocess.run([OBJDUMP, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    exported = set(re.findall(r"\b(fmi2\w+)\b", table.split("[Ordinal/Name Pointer] Table", 1)[1]))
    standard = _standard_functions()
    assert len(standard) == 44 and standard <= exported
    imports = set(re.findall(r"DLL Name: (\S+)", table))
    assert imports <= {"KERNEL32.dll", "msvcrt.dll"}, imports  # nothing else needed on Windows


def _run(cmd, cwd, env=None):
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return np.array([[float(v) for v in line.split()] for line in proc.stdout.splitlines()])


@needs_mingw
@needs_wine
def test_win64_binary_under_wine_gives_the_linux64_run(win64_fmu, tmp_path):
    path, folder = win64_fmu
    md = read_model_description(str(path))
    n_real = sum(1 for v in md.modelVariables if v.type == "Real")
    tau = next(v.valueReference for v in md.modelVariables if v.causality == "input")
    args = [md.guid, str(n_real), str(tau), "1.0", "0.001"]
    sources = folder / "sources"
    subprocess.run(["gcc", "-std=c99", "-O2", f"-I{sources}", str(LOADER), "-o", str(tmp_path / "loader"), "-ldl",
                    "-lm"], check=True)
    subprocess.run([MINGW, "-std=c99", "-O2", "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", f"-I{sources}",
                    str(LOADER), "-o", str(tmp_path / "loader.exe")], check=True)
    so = next((folder / "binaries" / "linux64").glob("*.so"))
    dll = next((folder / "binaries" / "win64").glob("*.dll"))
    shutil.copy(dll, tmp_path)
    linux = _run([str(tmp_path / "loader"), str(so), *args], tmp_path)
    # one wine prefix per machine, kept between runs (creating one takes seconds)
    env = dict(os.environ, WINEPREFIX=str(Path(tempfile.gettempdir()) / "cosim-wine64-prefix"), WINEDEBUG="-all")
    windows = _run([WINE64, "loader.exe", dll.name, *args], tmp_path, env)
    assert linux.shape == windows.shape == (1000, n_real + 1)
    assert np.ptp(linux[:, 1:5], axis=0).min() > 1e-3  # the arm moves: the comparison means something
    # two compilers and two math libraries (glibc, msvcrt): equal to rounding, 1e-12
    np.testing.assert_allclose(windows, linux, rtol=0, atol=1e-12)
