"""Recording of a run: the time grid (computed, never stored), the rows kept every m-th base step
in a fixed-size row buffer handed on in chunks (to a sink that writes files as the run goes, or
kept in memory), and the size check that refuses a result that would not fit before anything runs.
"""

import os
import shutil

import numpy as np

from cosim.errors import CosimError, ResultTooLargeError
from cosim.traces.io import to_structured

__all__ = ["Grid", "Recorder", "check_result_size", "CHUNK_BYTES"]

#: size of the row buffer: memory does not grow with the number of steps
CHUNK_BYTES = 1 << 20


class Grid:
    """t_k = t0 + k h for k < n, and t_n = stop (exact stop): the same values as
    :func:`cosim.master.algorithm.time_grid`, computed on demand.

    ``len(grid)`` is the number of points (n + 1); ``grid[k]`` (negative k counts from the end).
    """

    def __init__(self, t0, t_stop, h):
        if not h > 0 or not t_stop > t0:
            raise CosimError(f"time grid needs step > 0 and stop > start (step {h}, start {t0}, stop {t_stop})")
        n = int(np.floor((t_stop - t0) / h + 1e-9))
        self.t0, self.t_stop, self.h = float(t0), float(t_stop), float(h)
        last = self.t0 + float(n) * self.h
        self.n_steps = n + 1 if t_stop - last > 1e-9 * h else n

    def __len__(self):
        return self.n_steps + 1

    def __getitem__(self, k):
        k = k + self.n_steps + 1 if k < 0 else k
        if not 0 <= k <= self.n_steps:
            raise IndexError(k)
        return self.t_stop if k == self.n_steps else self.t0 + float(k) * self.h


def n_recorded(n_steps, interval):
    """Rows of a complete run: t0, every ``interval``-th base step, and the stop time."""
    return 1 + n_steps // interval + (1 if n_steps % interval else 0)


def _available_memory():
    try:
        with open("/proc/meminfo") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return None


def check_result_size(n_steps, interval, n_columns, in_memory=True, folder=None):
    """Refuse a run whose recorded rows would not fit, before anything runs.

    In memory: 8 bytes a value, held up to three times while the result is assembled (the chunks,
    their concatenation, the structured array), against the memory available now. On disk
    (``folder``): at most 25 characters a value in the CSV and 8 in the MAT, against the free
    space there.

    Raises
    ------
    ResultTooLargeError
        Naming the steps, rows and columns, the bytes needed and what is available.
    """
    rows = n_recorded(n_steps, interval)
    hint = "; record fewer rows ([simulation] output_interval) or shorten the run"
    what = f"{n_steps} base steps with output_interval = {interval} record {rows} rows of {n_columns} signals"
    if in_memory:
        size, avail = rows * n_columns * 8, _available_memory()
        if avail is not None and 3 * size > avail:
            raise ResultTooLargeError(f"{what}: {size / 2**30:.3g} GiB in memory, held up to 3 times while "
                                      f"the result is assembled, more than the {avail / 2**30:.3g} GiB "
                                      f"available{hint}")
    if folder is not None:
        os.makedirs(folder, exist_ok=True)
        need, free = rows * n_columns * 33, shutil.disk_usage(folder).free
        if need > free:
            raise ResultTooLargeError(f"{what}: up to {need / 2**30:.3g} GiB of result files, more than "
                                      f"the {free / 2**30:.3g} GiB free in {folder}{hint}")


class Recorder:
    """Rows (float64: ``time``, then every port's outputs, then every table's columns) and the
    change log of String values.

    Parameters
    ----------
    names : list of str
    parts : list of numpy arrays
        Read in this order for each row (the ports' outputs, the tables' values).
    string_ports : list of (name, Port)
    sink : object with ``write(matrix)``, optional
        Receives each full chunk of rows; without one the rows are kept for :meth:`result`.
    """

    def __init__(self, names, parts, string_ports, sink=None):
        self.names, self.parts, self.string_ports, self.sink = names, parts, string_ports, sink
        self.strings, self._last, self.chunks = [], {}, []
        self.rows = np.zeros((max(64, CHUNK_BYTES // (8 * len(names))), len(names)))
        self.n = 0
        self.total = 0

    def sample(self, t):
        self.rows[self.n, 0] = t
        self.rows[self.n, 1:] = np.concatenate(self.parts) if self.parts else []
        self.n += 1
        self.log_strings(t)
        if self.n == len(self.rows):
            self.flush()

    def log_strings(self, t):
        """Log each String output whose value differs from the one logged last."""
        for name, port in self.string_ports:  # empty unless an FMU publishes String values
            for var, value in zip(port.string_names, port.strings):
                signal = f"{name}.{var}"
                if self._last.get(signal) != value:
                    self._last[signal] = value
                    self.strings.append((t, signal, value))

    def flush(self):
        """Hand the buffered rows on (to the sink, or to the kept chunks) and empty the buffer."""
        if self.n:
            if self.sink is not None:
                self.sink.write(self.rows[: self.n])
            else:
                self.chunks.append(self.rows[: self.n].copy())
            self.total += self.n
            self.n = 0

    def result(self):
        """The rows kept as a structured array (None when they went to a sink)."""
        self.flush()
        if self.sink is not None:
            return None
        rows = np.concatenate(self.chunks) if self.chunks else np.zeros((0, len(self.names)))
        self.chunks = []
        return to_structured(self.names, [rows[:, i] for i in range(len(self.names))])
