"""Regression comparison with tolerance tubes (pyfunnel), and its plot."""

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyfunnel

from cosim.errors import ScenarioError
from cosim.traces.io import atomic_path, read_csv

__all__ = ["SignalReport", "compare_traces", "plot_comparison", "TOLERANCE_KEYS"]

TOLERANCE_KEYS = ("atolx", "atoly", "rtolx", "rtoly")


@dataclass
class SignalReport:
    """One compared signal: pass when the result lies in the tube everywhere."""

    name: str
    passed: bool
    max_outside: float
    time: np.ndarray
    result: np.ndarray
    reference_time: np.ndarray
    reference: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    outside_time: np.ndarray = None
    outside: np.ndarray = None


def _tube(folder, name):
    bound = read_csv(Path(folder) / name)
    return bound["x"], bound["y"]


def _compare_one(name, result, reference, tolerances):
    for table, label in ((result, "result"), (reference, "reference")):
        if name not in table.dtype.names:
            raise ScenarioError(f"compared signal '{name}' is missing from the {label}; it has "
                                f"{', '.join(table.dtype.names)}")
    with tempfile.TemporaryDirectory(prefix="funnel_") as out:
        pyfunnel.compareAndReport(list(map(float, reference["time"])), list(map(float, reference[name])),
                                  list(map(float, result["time"])), list(map(float, result[name])),
                                  outputDirectory=out, **tolerances)
        errors = read_csv(Path(out) / "errors.csv")
        (lx, ly), (ux, uy) = _tube(out, "lowerBound.csv"), _tube(out, "upperBound.csv")
    lower = np.interp(reference["time"], lx, ly)
    upper = np.interp(reference["time"], ux, uy)
    distance = errors["y"]
    worst = float(np.max(np.abs(distance))) if len(distance) else 0.0
    out_of_tube = distance != 0
    return SignalReport(name, worst == 0.0, worst, result["time"], result[name], reference["time"],
                        reference[name], lower, upper, errors["x"][out_of_tube], distance[out_of_tube])


def compare_traces(result, reference, signals, tolerances):
    """Compare each signal of ``result`` with ``reference`` inside pyfunnel's tubes.

    Parameters
    ----------
    result, reference : numpy structured arrays (``time`` first)
    signals : list of str
    tolerances : dict
        Any of atolx, atoly (absolute) and rtolx, rtoly (relative to the signal's range).

    Returns
    -------
    list of SignalReport
    """
    unknown = set(tolerances) - set(TOLERANCE_KEYS)
    if unknown:
        raise ScenarioError(f"[compare] unknown tolerance key(s) {', '.join(sorted(unknown))}; "
                            f"use {', '.join(TOLERANCE_KEYS)}")
    return [_compare_one(name, result, reference, tolerances) for name in signals]


def _label(name, units):
    unit = (units or {}).get(name)
    return f"{name} [{unit}]" if unit else name


def _plot_signal(ax_value, ax_error, rep, units):
    """Upper panel: result, reference and tube; lower panel: result - reference inside the
    tube's band around the reference, the points pyfunnel found outside the tube in red."""
    ax_value.fill_between(rep.reference_time, rep.lower, rep.upper, color="0.8", label="tube")
    ax_value.plot(rep.reference_time, rep.reference, "k--", lw=1, label="reference")
    ax_value.plot(rep.time, rep.result, "C0", lw=1, label="result")
    ax_value.set_ylabel(_label(rep.name, units), fontsize=8)
    verdict = "PASS" if rep.passed else f"FAIL (max distance outside the tube {rep.max_outside:.3g})"
    ax_value.set_title(f"{rep.name}: {verdict}", fontsize=9, color="k" if rep.passed else "C3")
    result = np.interp(rep.reference_time, rep.time, rep.result)
    error = result - rep.reference
    ax_error.fill_between(rep.reference_time, rep.lower - rep.reference, rep.upper - rep.reference,
                          color="0.8", label="tube - reference")
    ax_error.plot(rep.reference_time, error, "C0", lw=1, label="result - reference")
    if rep.outside_time is not None and len(rep.outside_time):  # pyfunnel's own verdict, at its points
        at = np.interp(rep.outside_time, rep.time, rep.result) - np.interp(rep.outside_time, rep.reference_time,
                                                                           rep.reference)
        ax_error.plot(rep.outside_time, at, "C3.", ms=3, label="outside the tube")
    ax_error.axhline(0.0, color="k", lw=0.5)
    ax_error.set_ylabel("error" + (f" [{units[rep.name]}]" if (units or {}).get(rep.name) else ""), fontsize=8)


def plot_comparison(reports, path, title, units=None):
    """Result, reference and tube of every compared signal, each over its error panel (PNG).

    Parameters
    ----------
    reports : list of SignalReport
    path : str or Path
        The PNG, written through a temporary file.
    title : str
        Headed by PASS or FAIL for the whole comparison.
    units : dict, optional
        ``{signal: unit}`` for the axis labels.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2 * len(reports), 1, figsize=(8, 3.6 * len(reports)), sharex=True,
                             squeeze=False, gridspec_kw={"height_ratios": [2, 1] * len(reports)})
    for k, rep in enumerate(reports):
        _plot_signal(axes[2 * k, 0], axes[2 * k + 1, 0], rep, units)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[1, 0].legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    verdict = "PASS" if all(r.passed for r in reports) else "FAIL"
    fig.suptitle(f"{verdict}: {title}", fontsize=10, color="k" if verdict == "PASS" else "C3")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
