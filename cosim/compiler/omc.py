"""Second backend: OpenModelica through OMPython (used when ``omc`` is on PATH)."""

import json
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from cosim.compiler.provenance import RECORD, build_record
from cosim.errors import BackendUnavailableError, BuildError

__all__ = ["omc_available", "build_omc"]


def omc_available():
    """True when the OpenModelica compiler ``omc`` is on PATH."""
    return shutil.which("omc") is not None


def build_omc(class_name, out_dir, roots):
    """Build ``class_name`` with OpenModelica's ``buildModelFMU`` (FMI 2.0, me_cs).

    Parameters
    ----------
    class_name : str
    out_dir : path-like
    roots : sequence of path-like
        Library roots; each top-level package's ``package.mo`` is loaded.
    """
    if not omc_available():
        raise BackendUnavailableError("--compiler omc: 'omc' is not on PATH (OpenModelica not installed)")
    from OMPython import OMCSessionZMQ  # imported here: it starts nothing until used

    model_id = class_name.replace(".", "_")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    session = OMCSessionZMQ()
    with tempfile.TemporaryDirectory(prefix=f"omc_{model_id}_") as tmp:
        session.sendExpression(f'cd("{tmp}")')
        for root in roots:
            for package in sorted(Path(root).glob("*/package.mo")):
                if not session.sendExpression(f'loadFile("{package.as_posix()}")'):
                    raise BuildError(f"omc could not load {package}: {session.sendExpression('getErrorString()')}")
        result = session.sendExpression(
            f'buildModelFMU({class_name}, version="2.0", fmuType="me_cs", fileNamePrefix="{model_id}")')
        if not result or not Path(result).is_file():
            raise BuildError(f"omc buildModelFMU({class_name}) failed: {session.sendExpression('getErrorString()')}")
        target = out_dir / f"{model_id}.fmu"
        tmp_target = target.with_name(target.name + ".part")
        shutil.copy(result, tmp_target)
        with zipfile.ZipFile(tmp_target, "a") as zf:  # what it was built from (cosim.compiler.provenance)
            zf.writestr(RECORD, json.dumps(build_record(class_name, roots, None, backend="omc"), indent=1))
        os.replace(tmp_target, target)
    return target
