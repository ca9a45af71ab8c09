"""Result files written while a run goes: ``result.csv`` and ``result.mat`` receive the rows in
chunks, into temporary files next to them that are renamed at the end, so a killed run leaves no
half file under the final names (and a complete earlier result stays until the new one replaces
it). The files equal those of :func:`~cosim.traces.io.write_csv` and
:func:`~cosim.traces.dymola_mat.write_dymola_mat` for the same rows, byte for byte.

The MAT file holds the time series in ``data_2`` column by column (one column per instant, MAT v4
is column-major), so each row is appended as it comes; the column count and the stop time in
``data_1`` are patched in place at the end.
"""

import io
import os
import struct
import tempfile
from pathlib import Path

import numpy as np
import scipy.io

from cosim.generated_text import EXACT_FORMAT
from cosim.traces.dymola_mat import _ACLASS, _char_columns, _char_rows
from cosim.traces.io import _umask, to_structured

__all__ = ["ResultFiles"]


def _mat_header(names, t0):
    """Every matrix before data_2's values, with data_1 = [t0, t0] and data_2 of 0 columns."""
    n = len(names)
    data_info = np.zeros((4, n), dtype=np.int32)
    data_info[:, 0] = [0, 1, 0, -1]
    for k in range(1, n):
        data_info[:, k] = [2, k + 1, 0, -1]
    matrices = {"Aclass": _char_rows(list(_ACLASS)), "name": _char_columns(names),
                "description": _char_columns([""] * n), "dataInfo": data_info,
                "data_1": np.array([[t0, t0]], dtype=float)}
    buf = io.BytesIO()
    scipy.io.savemat(buf, matrices, format="4", appendmat=False)
    head = buf.getvalue()
    data_2 = struct.pack("<5i", 0, n, 0, 0, len("data_2") + 1) + b"data_2\0"
    return head, head + data_2


class ResultFiles:
    """A sink for :func:`cosim.master.simulate`: ``result.csv`` and ``result.mat`` in ``folder``.

    Parameters
    ----------
    folder : path-like
    keep : bool
        Also keep the rows in memory (:meth:`data`), for metrics computed after the run.
    """

    def __init__(self, folder, keep=False):
        self.folder = Path(folder)
        self.in_memory = self.keep = keep
        self.names, self.chunks, self.rows = None, [], 0
        self._files = {}

    def start(self, names):
        """Open the temporary files (the run calls this once its columns are known)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        self.names = list(names)
        for suffix in ("csv", "mat"):
            fd, tmp = tempfile.mkstemp(prefix=f".result.{suffix}.", dir=self.folder)
            self._files[suffix] = (os.fdopen(fd, "w" if suffix == "csv" else "wb"), tmp)
        self._files["csv"][0].write(",".join(self.names) + "\n")
        self._t = [None, None]

    def write(self, matrix):
        """Append rows (a 2-D float array, ``time`` first)."""
        if not len(matrix):
            return
        csv, mat = self._files["csv"][0], self._files["mat"][0]
        if self._t[0] is None:
            self._t[0] = float(matrix[0, 0])
            self._head, header = _mat_header(self.names, self._t[0])
            mat.write(header)
        np.savetxt(csv, matrix, delimiter=",", fmt=EXACT_FORMAT)
        mat.write(np.ascontiguousarray(matrix, dtype="<f8").tobytes())
        self._t[1] = float(matrix[-1, 0])
        self.rows += len(matrix)
        if self.keep:
            self.chunks.append(matrix.copy())

    def _finish_mat(self, mat):
        if self._t[0] is None:  # no rows: the layout of write_dymola_mat for an empty result
            self._head, header = _mat_header(self.names, 0.0)
            mat.write(header)
        end = len(self._head)
        mat.seek(end - 8)
        mat.write(struct.pack("<d", self._t[1] if self._t[1] is not None else 0.0))
        mat.seek(end + 8)
        mat.write(struct.pack("<i", self.rows))

    def commit(self):
        """Close both files and rename them onto result.csv and result.mat."""
        self._finish_mat(self._files["mat"][0])
        for suffix, (handle, tmp) in self._files.items():
            handle.close()
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, self.folder / f"result.{suffix}")
        self._files = {}

    def discard(self):
        """Close and remove the temporary files (nothing is renamed); a no-op after commit."""
        for handle, tmp in self._files.values():
            handle.close()
            if os.path.exists(tmp):
                os.unlink(tmp)
        self._files = {}

    def data(self):
        """The rows kept (``keep=True``) as a structured array."""
        rows = np.concatenate(self.chunks) if self.chunks else np.zeros((0, len(self.names)))
        return to_structured(self.names, [rows[:, i] for i in range(len(self.names))])
