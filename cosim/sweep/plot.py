"""The sweep plot: one line per method against one varied column, a heatmap per method for two."""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cosim.errors import SweepError  # noqa: E402
from cosim.traces.io import atomic_path  # noqa: E402

__all__ = ["plot_sweep", "PLOTTED"]

PLOTTED = ("residual_vibration", "max_tracking_error", "move_time")


def _value(row, key):
    v = row.get(key, math.nan)
    return float(v) if row.get("complete", False) and v is not None else math.nan


def _methods(rows):
    return list(dict.fromkeys(r["method"] for r in rows))


def _lines(rows, x, axes):
    metrics = [m for m in PLOTTED if any(m in r for r in rows)]
    fig, panels = plt.subplots(len(metrics), 1, figsize=(7, 2.6 * len(metrics)), sharex=True, squeeze=False)
    for ax, metric in zip(panels[:, 0], metrics):
        for method in _methods(rows):
            mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r[x])
            ax.plot([r[x] for r in mine], [_value(r, metric) for r in mine], ".-", label=method)
            failed = [r[x] for r in mine if not r.get("complete", False)]
            ax.plot(failed, [0.0] * len(failed), "kx", ms=6)
        ax.set_ylabel(metric.replace("_", " "))
        ax.grid(True, alpha=0.3)
    if metrics[0] == "residual_vibration" and any(_value(r, metrics[0]) > 0 for r in rows):
        panels[0, 0].set_yscale("log")
    panels[0, 0].legend(fontsize=8)
    panels[-1, 0].set_xlabel(x)
    return fig


def _heatmaps(rows, x, y, grid_sampled):
    methods = _methods(rows)
    fig, panels = plt.subplots(1, len(methods), figsize=(4 * len(methods), 3.6), squeeze=False)
    for ax, method in zip(panels[0], methods):
        mine = [r for r in rows if r["method"] == method]
        if not grid_sampled:
            image = ax.scatter([r[x] for r in mine], [r[y] for r in mine],
                               c=[_value(r, "residual_vibration") for r in mine], s=25)
            fig.colorbar(image, ax=ax, label="residual vibration")
            ax.set(title=method, xlabel=x, ylabel=y)
            continue
        xs, ys = sorted({r[x] for r in mine}), sorted({r[y] for r in mine})
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in mine:
            grid[ys.index(r[y]), xs.index(r[x])] = _value(r, "residual_vibration")
        image = ax.pcolormesh(xs, ys, grid, shading="nearest")
        fig.colorbar(image, ax=ax, label="residual vibration")
        ax.set(title=method, xlabel=x, ylabel=y)
    return fig


def plot_sweep(rows, spec, path, title=None):
    """Write the plot of a sweep's rows to ``path`` (PNG); the varied columns come from ``spec``."""
    names = [a.name for a in spec.axes]
    if len(names) == 1:
        fig = _lines(rows, names[0], spec.axes)
    elif len(names) == 2:
        fig = _heatmaps(rows, *names, spec.sampling == "grid")
    else:
        raise SweepError(f"sweep {spec.name}: a plot shows one or two varied columns, not {len(names)}")
    fig.suptitle(title or spec.name)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path
