"""Result and table files: CSV with ``time`` first, always written through a temporary file in
the same folder and renamed, so an interrupted write never leaves a half file. (The MAT result:
:mod:`cosim.traces.dymola_mat`.)"""

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from cosim.generated_text import EXACT_FORMAT, format_exact

__all__ = ["atomic_path", "atomic_folder", "write_csv", "read_csv", "to_structured", "write_strings", "read_strings"]


@contextlib.contextmanager
def atomic_path(target):
    """Yield a temporary path next to ``target``; rename it onto ``target`` on success.

    The file gets the permissions of any file the user creates (0666 less the umask).
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it 0600; give it the user's umask
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


@contextlib.contextmanager
def atomic_folder(target):
    """Yield a fresh temporary folder beside ``target``; on success it takes ``target``'s place.

    The old ``target`` (if any) stays whole until the new one is complete: it is renamed aside,
    the new folder renamed onto ``target``, then the old one removed (two renames in the same
    folder, microseconds apart). On any failure, Ctrl-C included, the temporary folder is removed
    and ``target`` is left as it was, and so are the folders above it (made only for it). The folder gets the user's umask (mkdtemp makes it 0700).
    """
    target = Path(target)
    created = [p for p in target.parents if not p.exists()]  # deepest first
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.new.", dir=target.parent))
    done = False
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        old = None
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
            os.replace(target, old / target.name)
        os.replace(tmp, target)
        done = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        for folder in created if not done else ():  # a failed run leaves no empty results/ behind
            try:
                folder.rmdir()
            except OSError:
                break


def _umask():
    """The process's umask, read without changing it where Linux shows it (thread-safe)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def to_structured(names, columns):
    """Structured array with one float field per name."""
    data = np.zeros(len(columns[0]) if columns else 0, dtype=[(n, float) for n in names])
    for name, col in zip(names, columns):
        data[name] = col
    return data


def write_csv(path, data):
    """Write a structured array as CSV (header of field names, full double precision)."""
    with atomic_path(path) as tmp:
        header = ",".join(data.dtype.names)
        matrix = np.column_stack([data[n] for n in data.dtype.names]) if len(data) else np.zeros((0, len(data.dtype.names)))
        np.savetxt(tmp, matrix, delimiter=",", header=header, comments="", fmt=EXACT_FORMAT)


def read_csv(path):
    """Read a CSV written by :func:`write_csv` (or any CSV with a header row) as a structured array."""
    path = Path(path)
    with open(path) as f:
        names = f.readline().strip().split(",")
    matrix = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if matrix.shape[1] != len(names):
        from cosim.errors import TableError
        raise TableError(f"{path}: header has {len(names)} columns, rows have {matrix.shape[1]}")
    return to_structured(names, [matrix[:, i] for i in range(len(names))])


def write_strings(path, log):
    """Write the change log of String signals, rows ``time,signal,value`` (RFC 4180 quoting, UTF-8)."""
    import csv

    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["time", "signal", "value"])
            writer.writerows([(format_exact(t), signal, value) for t, signal, value in log])


def read_strings(path):
    """Read a file written by :func:`write_strings`: a list of (time, signal, value)."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))[1:]
    return [(float(t), signal, value) for t, signal, value in rows]
