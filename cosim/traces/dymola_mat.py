"""Results in the Dymola / OpenModelica MAT layout, which DyMat, buildingspy and OMPlot read.

The layout (MAT v4, version 1.1, ``binTrans``) holds six matrices:

``Aclass``
    4 text rows: ``Atrajectory``, ``1.1``, empty, ``binTrans``.
``name``, ``description``
    One column per variable (characters down the column, blank-padded), time first.
``dataInfo``
    One column per variable: data block (1 = constants, 2 = time series; 0 for the abscissa),
    1-based row in that block (negative would mean negated), interpolation 0 (linear) and -1
    (undefined outside the time range).
``data_1``
    Constants: one row per variable, values at the start and stop time. Here only time itself
    (``[t0, t_end]``): every recorded signal is a time series, including those that stay constant.
``data_2``
    Time series: one row per variable (time first), one column per recorded instant.

Columns that are not numbers (String outputs) have no place in a MAT file and are left out; the
CSV result keeps them. Integer and Boolean columns are stored as doubles (exact below 2^53).
"""

from pathlib import Path

import numpy as np
import scipy.io

from cosim.traces.io import atomic_path

__all__ = ["write_dymola_mat", "read_dymola_mat"]

_ACLASS = ("Atrajectory", "1.1", "", "binTrans")


def _char_columns(texts):
    """A char matrix with one blank-padded text per column (the binTrans orientation)."""
    width = max([1, *(len(t) for t in texts)])
    padded = [t.ljust(width) for t in texts]
    return np.array([list(t) for t in padded], dtype="U1").T.copy()


def _char_rows(texts):
    width = max(len(t) for t in texts)
    return np.array([list(t.ljust(width)) for t in texts], dtype="U1")


def _numeric_names(data):
    names = list(data.dtype.names)
    if names[0] != "time":
        raise ValueError(f"the first column must be 'time', not '{names[0]}'")
    return [n for n in names if data.dtype[n].kind in "biuf"]


def write_dymola_mat(path, data, descriptions=None):
    """Write the structured array ``data`` (``time`` first) as a Dymola/OpenModelica result.

    Parameters
    ----------
    path : str or Path
        The ``.mat`` file; written through a temporary file and renamed.
    data : numpy structured array
        ``time`` first, then one field per signal; non-numeric fields are left out.
    descriptions : dict, optional
        ``{signal: text}`` for the ``description`` matrix (empty where missing).
    """
    names = _numeric_names(data)
    descriptions = descriptions or {}
    n = len(names)
    times = np.asarray(data["time"], dtype=float)
    span = [times[0], times[-1]] if len(times) else [0.0, 0.0]
    data_info = np.zeros((4, n), dtype=np.int32)
    data_info[:, 0] = [0, 1, 0, -1]
    for k in range(1, n):
        data_info[:, k] = [2, k + 1, 0, -1]
    matrices = {
        "Aclass": _char_rows(list(_ACLASS)),
        "name": _char_columns(names),
        "description": _char_columns([descriptions.get(name, "") for name in names]),
        "dataInfo": data_info,
        "data_1": np.array([span], dtype=float),
        "data_2": np.vstack([np.asarray(data[name], dtype=float) for name in names]) if len(times)
        else np.zeros((n, 0)),
    }
    with atomic_path(path) as tmp:
        scipy.io.savemat(tmp, matrices, format="4", appendmat=False)


def read_dymola_mat(path):
    """Read a result written by :func:`write_dymola_mat` (or by Dymola / OpenModelica, binTrans).

    Returns
    -------
    dict
        ``{name: values}`` with time first; constants (block 1) are expanded to the time grid.
    """
    mat = scipy.io.loadmat(Path(path), chars_as_strings=False)
    aclass = ["".join(row).rstrip() for row in mat["Aclass"]]
    if aclass[1:4:2] != ["1.1", "binTrans"]:
        raise ValueError(f"{path}: not a version 1.1 binTrans result (Aclass {aclass})")
    names = ["".join(col).rstrip() for col in mat["name"].T]
    times = mat["data_2"][0]
    out = {}
    for k, name in enumerate(names):
        block, row = int(mat["dataInfo"][0, k]), int(mat["dataInfo"][1, k])
        values = mat[f"data_{block or 2}"][abs(row) - 1] * np.sign(row)
        out[name] = values if block != 1 else np.interp(times, [times[0], times[-1]], values)
    return out
