"""The speed floor of a scenario's closed loop: the same FMUs in a plain C Gauss-Seidel loop.

``bare_loop.c`` is built with gcc here, fed the scenario's FMU binaries, start values, wiring and
feedforward table (held per base step, as the master's hold table on the planner's grid), and
timed over the whole run, best of ``repeat``. It supports multi-rate (each component's ``every``),
Gauss-Seidel and Real variables, which is what it is for: the limit against which the master's
per-step overhead is measured.
"""

import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from fmpy import read_model_description

HERE = Path(__file__).resolve().parent
INCLUDE = HERE.parent / "cosim" / "compiler" / "c" / "include"

__all__ = ["build_bare_loop", "bare_loop"]


def build_bare_loop(out_dir):
    """Compile ``bare_loop.c`` into ``out_dir``; return the executable's path."""
    exe = Path(out_dir) / "bare_loop"
    subprocess.run(["gcc", "-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-I{INCLUDE}",
                    str(HERE / "bare_loop.c"), "-o", str(exe), "-ldl"], check=True)
    return exe


def _unpack(path, folder):
    """Unzip an FMU; return (binary, model identifier, guid, resource URI, model description)."""
    md = read_model_description(str(path))
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    mid = md.coSimulation.modelIdentifier
    return Path(folder) / "binaries" / "linux64" / f"{mid}.so", mid, md.guid, \
        (Path(folder) / "resources").as_uri(), md


def _config(system, table, steps, step, folder):
    """The text configuration of bare_loop.c for an opened System and its feedforward table."""
    order = list(system.order)
    refs, lines, outputs = {}, [f"fmus {len(order)}"], []
    for i, name in enumerate(order):
        so, mid, guid, uri, md = _unpack(system.components[name].path, Path(folder) / name)
        refs[name] = {v.name: v.valueReference for v in md.modelVariables}
        starts = system.components[name].start_values
        lines.append(f"fmu {so} {mid} {guid} {uri} {system.components[name].every} {len(starts)}")
        lines += [f"{refs[name][k]} {float(v)!r}" for k, v in starts.items()]
    for conn in system.connections:
        if conn.source in refs and (conn.source, conn.source_var) not in outputs:
            outputs.append((conn.source, conn.source_var))
    lines.append(f"outputs {len(outputs)}")
    lines += [f"{order.index(c)} {refs[c][v]}" for c, v in outputs]
    columns = list(table.dtype.names[1:])
    lines.append(f"inputs {len(system.connections)}")
    for conn in system.connections:
        source = (f"-1 {columns.index(conn.source_var)}" if conn.source not in refs
                  else f"0 {outputs.index((conn.source, conn.source_var))}")
        lines.append(f"{order.index(conn.target)} {refs[conn.target][conn.target_var]} {source}")
    lines.append(f"table {len(table)} {len(columns)}")
    lines += [" ".join(repr(float(row[c])) for c in columns) for row in table]
    lines.append(f"run {steps} {step!r}")
    return "\n".join(lines) + "\n", outputs


def bare_loop(system, table, steps, step, repeat=10):
    """Best wall time (s) of the bare C loop over ``steps`` base steps, and its final outputs.

    Parameters
    ----------
    system : cosim.master.System
        Opened (its Gauss-Seidel order known); Real connections.
    table : numpy structured array
        The feedforward table, one row per base step (``time`` first).
    """
    with tempfile.TemporaryDirectory(prefix="bare_loop_") as folder:
        exe = build_bare_loop(folder)
        text, outputs = _config(system, table, steps, step, folder)
        cfg = Path(folder) / "config.txt"
        cfg.write_text(text)
        out = subprocess.run([str(exe), str(cfg), str(repeat)], check=True, capture_output=True,
                             text=True).stdout.split()
    return float(out[0]), {f"{c}.{v}": float(x) for (c, v), x in zip(outputs, out[1:])}


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    from run import bare_loop_against_master

    bare_loop_against_master()
