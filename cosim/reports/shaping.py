"""The papers' feedforward against input shaping under stiffness error, from the shipped sweeps
``deluca_stiffness`` and ``kwonbook_stiffness`` (cosim/sweeps/).

:func:`report` (in ``cosim report``) runs a sweep whose table is missing, prints the comparison at
stiffness -20 %, -10 %, 0, +10 %, +20 % (residual vibration, max tracking error, move time), says
at which points the paper's feedforward leaves more residual vibration than a shaper, and stores it
as results/shaping_comparison.md; :func:`plot` writes results/plots/shaping_comparison.png.
"""

import math
import time
from pathlib import Path

from cosim.runner import RESULTS
from cosim.sweep import load_sweep, read_table, run_sweep

__all__ = ["ARMS", "POINTS", "sweep_rows", "format_table", "losses", "report", "plot"]

ARMS = {"De Luca one-link arm (flat output)": ("deluca_stiffness", "flat_output"),
        "Kwon-Book arm (stable inverse)": ("kwonbook_stiffness", "stable_inverse")}
POINTS = (0.8, 0.9, 1.0, 1.1, 1.2)
SHAPERS = ("zv", "zvd", "ei")
QUANTITIES = {"residual_vibration": ("residual vibration", "-"), "max_tracking_error": ("max tip error", "rad"),
              "move_time": ("move time", "s")}


def sweep_rows(name, results=RESULTS, run=True):
    """Rows of results/sweeps/<name>/sweep.csv; the sweep is run first when the table is missing."""
    path = Path(results) / "sweeps" / name / "sweep.csv"
    if not path.is_file():
        if not run:
            raise FileNotFoundError(f"{path} is missing: run cosim sweep {name}")
        run_sweep(load_sweep(name), out=path.parent)
    return read_table(path)


def _at(rows, method, factor):
    for row in rows:
        if row["method"] == method and math.isclose(row["stiffness"], factor, abs_tol=1e-9):
            return row
    return None


def _cell(row, key):
    if row is None:
        return "missing"
    if not row["complete"]:
        return "failed"
    return f"{row[key]:.3g}"


def losses(rows, paper):
    """{stiffness factor: [shapers with less residual vibration than the paper's feedforward]}."""
    out = {}
    for factor in POINTS:
        ref = _at(rows, paper, factor)
        if ref is None or not ref["complete"]:
            continue
        better = [s.upper() for s in SHAPERS if (r := _at(rows, s, factor)) is not None and r["complete"]
                  and r["residual_vibration"] < ref["residual_vibration"]]
        if better:
            out[factor] = better
    return out


def format_table(title, rows, paper, source=""):
    """Markdown: one line per method and quantity, one column per stiffness point."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    head = "| method | quantity | " + " | ".join(f"{100 * (f - 1):+.0f} %" for f in POINTS) + " |"
    lines = [f"### {title}", ""] + ([f"From {source}.", ""] if source else []) + [head, "|" + "---|" * (len(POINTS) + 2)]
    for method in methods:
        for key, (label, unit) in QUANTITIES.items():
            cells = [_cell(_at(rows, method, f), key) for f in POINTS]
            lines.append(f"| {method} | {label} ({unit}) | " + " | ".join(cells) + " |")
    lost = losses(rows, paper)
    lines.append("")
    if lost:
        lines.append(f"The paper's feedforward ({paper}) leaves more residual vibration than a shaper at: " +
                     "; ".join(f"{100 * (f - 1):+.0f} % ({', '.join(s)})" for f, s in lost.items()) + ".")
    else:
        lines.append(f"The paper's feedforward ({paper}) leaves the least residual vibration at every point shown.")
    return "\n".join(lines)


def report(results=RESULTS, run=True):
    """Print and store the comparison for both arms; returns 0 (1 when a run failed)."""
    from cosim.traces.io import atomic_path

    parts, status = [], 0
    for title, (name, paper) in ARMS.items():
        rows = sweep_rows(name, results, run)
        status |= 0 if all(r["complete"] for r in rows) else 1
        source = Path(results) / "sweeps" / name / "sweep.csv"
        stamp = time.strftime("%Y-%m-%d %H:%M", time.localtime(source.stat().st_mtime))
        parts.append(format_table(title, rows, paper, f"{source} ({len(rows)} runs, written {stamp})"))
    text = ("## Feedforward against input shaping, stiffness -20 % .. +20 % (planners nominal)\n\n"
            "Residual vibration: peak-to-peak deformation after the move over its peak during it (max over "
            "modes); move time: from the motion start t0 to the end of the command (the shaped command is "
            "longer by the shaper's duration). The residual vibration is relative to each method's own peak "
            "deformation during the move (the papers' laws deform the arm on purpose); the tracking error of a "
            "shaped command is taken against its own, shaped, motion.\n\n" + "\n\n".join(parts))
    print(text)
    target = Path(results) / "shaping_comparison.md"
    with atomic_path(target) as tmp:
        tmp.write_text(text + "\n")
    return status


def plot(results=RESULTS, run=True):
    """results/plots/shaping_comparison.png: residual vibration and max tip error against stiffness,
    one column per arm, one line per method. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cosim.traces.io import atomic_path

    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for col, (title, (name, _)) in enumerate(ARMS.items()):
        rows = sweep_rows(name, results, run)
        for method in dict.fromkeys(r["method"] for r in rows):
            mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r["stiffness"])
            x = [100 * (r["stiffness"] - 1) for r in mine]
            for ax, key in zip(axes[:, col], QUANTITIES):
                ax.plot(x, [r[key] if r["complete"] else math.nan for r in mine], ".-", ms=3, label=method)
        axes[0, col].set_title(title)
        axes[0, col].set_yscale("log")
        for ax, (label, unit) in zip(axes[:, col], QUANTITIES.values()):
            ax.set_ylabel(f"{label} ({unit})")
            ax.grid(True, alpha=0.3)
        axes[-1, col].set_xlabel("stiffness error (%)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    target = Path(results) / "plots" / "shaping_comparison.png"
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return target
