"""Run metrics of docs/design.md, from a recorded result and the scenario's ``[metrics]``."""

import numpy as np

from cosim.errors import ScenarioError

__all__ = ["compute_metrics", "tracking_grid", "tracking_error", "max_tracking_error"]

_T_TOL = 1e-9  # relative: a row at T_end recorded as t0 + k*h is inside its window


def _column(data, name):
    if name not in data.dtype.names:
        raise ScenarioError(f"[metrics] names signal '{name}', which the run did not record; "
                            f"recorded: {', '.join(data.dtype.names)}")
    return np.asarray(data[name], dtype=float)


def _deformation(data, spec):
    """A deformation coordinate: a signal name, or [a, b] meaning a - b (theta - q)."""
    if isinstance(spec, str):
        return _column(data, spec)
    a, b = spec
    return _column(data, a) - _column(data, b)


def _desired(data, yd):
    if isinstance(yd, str):
        return _column(data, yd)
    return np.broadcast_to(np.asarray(yd, dtype=float), data.shape)


def tracking_error(data, ys, yds):
    """The tracking error y - y_d of every channel: the one place it is computed.

    Parameters
    ----------
    data : numpy structured array
        Recorded result, ``time`` first.
    ys : list of str
        The tracked outputs (recorded signal names).
    yds : list of str, array or float
        Their desired values: a recorded signal name (``feedforward.q_d[1]``), or an array of
        one value per row (a closed form), or a constant.

    Returns
    -------
    ndarray, shape (len(ys), len(data))

    Examples
    --------
    >>> d = np.array([(0.0, 1.0, 0.5)], dtype=[("time", float), ("y", float), ("y_d", float)])
    >>> tracking_error(d, ["y"], ["y_d"])
    array([[0.5]])
    """
    if len(ys) != len(yds):
        raise ScenarioError(f"[metrics] y has {len(ys)} signals but y_d has {len(yds)}")
    return np.stack([_column(data, y) - _desired(data, yd) for y, yd in zip(ys, yds)])


def max_tracking_error(data, ys, yds, *, until=None):
    """max |y - y_d| over all channels, on every row or on the rows with ``time <= until``.

    Parameters
    ----------
    data, ys, yds
        As :func:`tracking_error`.
    until : float, optional
        The end of the window (s), typically the scenario's ``[metrics] T_end``.

    Returns
    -------
    float
    """
    err = tracking_error(data, ys, yds)
    if until is not None:
        err = err[:, np.asarray(data["time"], dtype=float) <= until + _T_TOL * max(1.0, abs(until))]
    return float(np.max(np.abs(err)))


def _tracking(data, ys, yds):
    err = tracking_error(data, ys, yds)
    return float(np.max(np.abs(err))), float(np.sqrt(np.mean(err ** 2)))


def tracking_grid(data, yds, held_tables=None):
    """The rows on which the tracking error is measured, and their description.

    A desired signal from a table held between its samples (``interpolation = "hold"``, a
    controller at ``every = m``) is a staircase: between two samples it is the previous sample's
    value, not the desired path, so comparing it with y at every base row would count the hold as
    a tracking error. Those y_d are compared on their table's own sample instants (and after its
    last row, where it is held at rest); every other y_d on every row.

    Parameters
    ----------
    data : numpy structured array
    yds : list of str
        The desired signals, ``table.column``.
    held_tables : dict, optional
        ``{table name: sample times}`` of the tables held between samples.

    Returns
    -------
    (ndarray of bool, str)
    """
    t = np.asarray(data["time"], dtype=float)
    rows = np.ones(len(t), dtype=bool)
    held = sorted({yd.split(".")[0] for yd in yds} & set(held_tables or {}))
    for name in held:
        times = np.asarray(held_tables[name], dtype=float)
        k = np.clip(np.searchsorted(times, t), 0, len(times) - 1)
        near = np.minimum(np.abs(times[k] - t), np.abs(times[np.maximum(k - 1, 0)] - t))
        on_sample = near <= 1e-9 * np.maximum(1.0, np.abs(t))
        if np.count_nonzero(on_sample & (t < times[-1])) < 2:
            return np.ones(len(t), dtype=bool), (f"every row (the samples of held table '{name}' do not "
                                                 "fall on the recorded rows)")
        rows &= on_sample | (t >= times[-1])
    if rows.all():
        return rows, "every row"
    return rows, f"the {rows.sum()} sample instants of held table(s) {', '.join(held)} (of {len(t)} rows)"


def _settling(t_after, y_after, final, move, t_end):
    """Time after t_end until |y - final| stays within 2 % of the move; None if it never does."""
    outside = np.abs(y_after - final) > 0.02 * abs(move)
    if not outside.any():
        return 0.0
    if outside[-1]:
        return None
    return float(t_after[np.flatnonzero(outside)[-1] + 1] - t_end)


def _after_motion(data, ys, yds, t_end):
    t = data["time"]
    after = t >= t_end - 1e-12
    overshoot, settling = 0.0, 0.0
    for y_name, yd_name in zip(ys, yds):
        y, yd = _column(data, y_name), _column(data, yd_name)
        final, move = yd[-1], yd[-1] - yd[0]
        if move == 0 or not after.any():
            continue
        past = (y[after] - final) * np.sign(move)
        overshoot = max(overshoot, float(max(past.max(), 0.0) / abs(move)))
        channel = _settling(t[after], y[after], final, move, t_end)
        settling = None if channel is None or settling is None else max(settling, channel)
    return overshoot, settling


def _residual_vibration(data, specs, t_end):
    t = data["time"]
    during, after = t <= t_end + 1e-12, t >= t_end - 1e-12
    worst = 0.0
    for spec in specs:
        d = _deformation(data, spec)
        peak = np.max(np.abs(d[during])) if during.any() else 0.0
        if peak > 0 and after.any():
            worst = max(worst, float(np.ptp(d[after]) / peak))
    return worst


def _motion_end(data, spec):
    """T_end as a number, or "torque_end": the first sample after the last non-zero torque (the end
    of the actuation of an open-loop run; a held torque acts until the next sample)."""
    value = spec["T_end"]
    if value != "torque_end":
        try:
            return float(value)
        except (TypeError, ValueError):
                raise ScenarioError(f"[metrics] T_end = {value!r}: a time in s or \"torque_end\"") from None
    names = spec.get("torque", [])
    if not names:
        raise ScenarioError('[metrics] T_end = "torque_end" needs the torque signals in [metrics] torque')
    acting = np.flatnonzero(np.any([_column(data, n) != 0 for n in names], axis=0))  # exactly non-zero
    t = data["time"]
    if acting.size == 0:
        return float(t[0])
    if acting[-1] == len(t) - 1:
        raise ScenarioError(f'[metrics] T_end = "torque_end": the torque ({", ".join(names)}) still acts at '
                            f"the end of the run (t = {t[-1]:.6g} s); give T_end as a time or run longer")
    return float(t[acting[-1] + 1])


def compute_metrics(data, spec, run, held_tables=None):
    """The metrics dictionary.

    Parameters
    ----------
    data : numpy structured array
        Recorded result, ``time`` first.
    spec : dict
        ``[metrics]`` of the scenario: y, y_d (lists of signal names), deformation (list of names
        or [a, b] pairs), torque (list of names), T_end (s, or "torque_end": when the torque
        signals stop acting).
    run : RunResult
    held_tables : dict, optional
        ``{table name: sample times}`` of the tables held between samples: their y_d are
        compared on those instants (:func:`tracking_grid`, reported as ``metrics_grid``).

    Returns
    -------
    dict
        The keys of docs/design.md; ``max_tracking_error_motion`` is max |y - y_d| over
        ``time <= T_end`` only (the motion), on the same rows as ``max_tracking_error``.
    """
    ys, yds = spec["y"], spec["y_d"]
    t_end = _motion_end(data, spec)
    rows, grid = tracking_grid(data, yds, held_tables)
    max_err, rms_err = _tracking(data[rows], ys, yds)
    motion_err = max_tracking_error(data[rows], ys, yds, until=t_end)
    overshoot, settling = _after_motion(data, ys, yds, t_end)
    torques = [np.max(np.abs(_column(data, n))) for n in spec.get("torque", [])]
    return {
        "max_tracking_error": max_err,
        "rms_tracking_error": rms_err,
        "max_tracking_error_motion": motion_err,
        "metrics_grid": grid,
        "overshoot": overshoot,
        "residual_vibration": _residual_vibration(data, spec.get("deformation", []), t_end),
        "settling_time": settling,
        "T_end": t_end,
        "peak_torque": float(max(torques)) if torques else 0.0,
        "wall_time_s": run.wall_time_s,
        "steps": run.steps,
        "complete": run.complete,
    }
