"""Flexible-link reports: the Kwon-Book Fig. 10 table and the counterparts of De Luca (2000)
Figs. 1-4 and Kwon and Book (1994) Figs. 7, 8, 9, 10, 12, each from a run of the product.

``python -m cosim.reports.flexible`` (or :func:`main`) runs the scenarios, prints the table,
stores it as results/kb_fig10_table.{csv,md} and writes results/plots/*.png;
``python -m cosim.reports.flexible --table`` only prints and stores the table from existing runs.
"""

import json
from pathlib import Path

import numpy as np

from cosim.fmus import fmu_path
from cosim.generated_text import format_cell
from cosim.runner import RESULTS, run_scenario
from cosim.traces.io import atomic_path, read_csv
from cosim.traces.metrics import tracking_error

__all__ = ["FIG10_CASES", "COLUMNS", "fig10_rows", "format_table", "write_table", "plot_all", "table", "main"]

FIG10_CASES = {"(a) step + joint PD": "kb_step_pd", "(b) nominal + LQ full state": "kb_nominal_lq",
               "(c) inverse + full state": "kb_inverse_full_state", "(d) inverse + joint PD": "kb_inverse_joint_pd"}
COLUMNS = {"overshoot": ("overshoot", "%", 100.0), "settling_time": ("settling time 2 %", "s", 1.0),
           "max_tracking_error": ("max tip error", "mm", None), "residual_vibration": ("residual vibration", "-", 1.0),
           "peak_torque": ("peak torque", "N m", 1.0)}


def _link_length():
    """l of the Kwon-Book plant FMU (m): tip arc = l x tip angle (display only)."""
    from cosim.planner.kwon_book import arm_matrices
    return arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm"}))["l"]


def fig10_rows(results=RESULTS, run=True):
    """{case label: metrics dict} for the four feedback cases (runs them when ``run``)."""
    rows = {}
    for label, name in FIG10_CASES.items():
        if run:
            rows[label] = run_scenario(name, results=results)
        else:
            rows[label] = json.loads((Path(results) / name / "metrics.json").read_text())
    return rows


def _cell(key, value):
    if value is None:
        return "never"
    scale = COLUMNS[key][2]
    return f"{value * (_link_length() * 1e3 if scale is None else scale):.4g}"


def format_table(rows):
    """The table as Markdown text (tip error in mm of arc: angle error x link length)."""
    head = "| case | " + " | ".join(f"{n} ({u})" for n, u, _ in COLUMNS.values()) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 1)]
    for label, m in rows.items():
        lines.append(f"| {label} | " + " | ".join(_cell(k, m.get(k)) for k in COLUMNS) + " |")
    return "\n".join(lines)


def write_table(rows, results=RESULTS):
    """Store results/kb_fig10_table.md and .csv; returns the Markdown path."""
    folder = Path(results)
    folder.mkdir(parents=True, exist_ok=True)
    md = folder / "kb_fig10_table.md"
    with atomic_path(md) as tmp:
        tmp.write_text(format_table(rows) + "\n")
    lines = ["case," + ",".join(COLUMNS)] + [f"{label}," + ",".join(format_cell(m.get(k)) for k in COLUMNS)
                                              for label, m in rows.items()]
    with atomic_path(folder / "kb_fig10_table.csv") as tmp:
        tmp.write_text("\n".join(lines) + "\n")
    return md


def _figure(path, panels, title):
    """panels: list of (ylabel, [(t, y, label, style)]) or (ylabel, curves, options) with options
    ylim, yscale and (for yscale "symlog") linthresh; one subplot each, shared time axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True, squeeze=False)
    for ax, (ylabel, curves, *options) in zip(axes[:, 0], panels):
        for t, y, label, style in curves:
            ax.plot(t, y, style, label=label, lw=1.2)
        options = options[0] if options else {}
        scale = options.get("yscale", "linear")
        ax.set_yscale(scale, **({"linthresh": options["linthresh"]} if scale == "symlog" else {}))
        if "ylim" in options:
            ax.set_ylim(*options["ylim"])
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if any(c[2] for c in curves):
            ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _deluca_plots(results, out):
    d = read_csv(Path(results) / "fl1_rest_to_rest" / "result.csv")
    t, deg = d["time"], 180 / np.pi
    yd = d["desired.y_d[1]"] * deg
    err = tracking_error(d, ["plant.theta_joint", "plant.y_tip"], ["desired.y_d[1]"] * 2)
    return [
        _figure(out / "deluca_fig1_flat_output.png", [("y_d (deg)", [(t, yd, "", "-")])],
                "De Luca Fig. 1: interpolating profile of the design output (15th degree)"),
        _figure(out / "deluca_fig2_torque.png", [("tau (N m)", [(t, d["feedforward.tau_d[1]"], "", "-")])],
                "De Luca Fig. 2: torque (20) for the rest-to-rest motion, held per 1 ms sample"),
        _figure(out / "deluca_fig3_joint_tip.png",
                [("angle (deg)", [(t, d["plant.theta_joint"] * deg, "clamped joint angle", "-"),
                                  (t, d["plant.y_tip"] * deg, "tip angle (8)", "--"), (t, yd, "y_d", ":")]),
                 ("minus y_d (deg)", [(t, err[0] * deg, "joint - y_d", "-"), (t, err[1] * deg, "tip - y_d", "--")])],
                "De Luca Fig. 3: plant FMU, open loop"),
        _figure(out / "deluca_fig4_modes.png",
                [(f"delta_{i}", [(t, d[f"plant.delta[{i}]"], "", "-")]) for i in (1, 2, 3)],
                "De Luca Fig. 4: the three flexible modes (plant FMU, open loop)")]


def _kwon_fig7_8(out):
    from cosim.planner.kwon_book import AccelerationProfile, arm_matrices, inverse_trajectories

    arm = arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm2"}))
    res, span, _ = inverse_trajectories(arm, AccelerationProfile(40 / 47, 0.8, 0.2), 1e-4)
    t = res.time
    show = (t >= span[0] - 0.1) & (t <= span[1] + 0.1)
    t = t[show]
    return [
        _figure(out / "kwonbook_fig7_torque_split.png",
                [("torque (N m)", [(t, res.tau_causal[show], "causal", "--"),
                                   (t, res.tau_anticausal[show], "anticausal", ":"),
                                   (t, res.tau[show], "total", "-")])],
                f"Kwon-Book Fig. 7: inverse torque; 0.5 % window [{span[0]:.4f}, {span[1]:.4f}] s"),
        _figure(out / "kwonbook_fig8_references.png",
                [("joint angle (deg)", [(t, np.degrees(arm["C_joint"] @ res.q[:, show]), "", "-")]),
                 ("strain", [(t, arm["C_strain_base"] @ res.q[:, show], "base", "-"),
                             (t, arm["C_strain_mid"] @ res.q[:, show], "mid-span", "--")])],
                "Kwon-Book Fig. 8: references from the inverse dynamics (2-mode model)")]


def _kwon_runs(results, out):
    inch = _link_length() / 0.0254  # tip arc in inches per rad of tip angle
    d = read_csv(Path(results) / "kb_inverse_open_loop" / "result.csv")
    figs = [_figure(out / "kwonbook_fig9_open_loop.png",
                    [("tip (in)", [(d["time"], d["desired.y_tip_d[1]"] * inch, "desired", ":"),
                                   (d["time"], d["plant.y_tip"] * inch, "4-mode plant", "-")]),
                     ("strain at base", [(d["time"], d["plant.strain_base"], "", "-")])],
                    "Kwon-Book Fig. 9: open-loop inverse torque on the 4-mode plant FMU")]
    figs.append(_kwon_fig10(results, out, inch))
    r = read_csv(Path(results) / "kb_inverse_joint_pd" / "result.csv")
    joint_error, strain_error = tracking_error(r, ["plant.theta_joint", "plant.strain_base"],
                                               ["desired.theta_d[1]", "desired.strain_base_d[1]"])
    joint_error = np.degrees(joint_error)
    figs.append(_figure(out / "kwonbook_fig12_joint_pd.png",
                        [("joint angle (deg)", [(r["time"], np.degrees(r["desired.theta_d[1]"]), "desired", ":"),
                                                (r["time"], np.degrees(r["plant.theta_joint"]), "plant", "-")]),
                         ("joint error (deg)", [(r["time"], joint_error, "plant - desired", "-")]),
                         ("strain at base", [(r["time"], r["desired.strain_base_d[1]"], "desired", ":"),
                                             (r["time"], r["plant.strain_base"], "plant", "-")]),
                         ("strain error", [(r["time"], strain_error, "plant - desired", "-")])],
                        "Kwon-Book Fig. 12: inverse feedforward + joint PD, friction compensated"))
    return figs


def _kwon_fig10(results, out, inch):
    """Fig. 10 with an error panel on a symmetric log scale: the inverse cases (c), (d) follow the
    desired tip to a few hundredths of an inch, invisible under it on the tip panel."""
    curves, errors = [], []
    for (label, name), style in zip(FIG10_CASES.items(), ("-", "--", "-.", ":")):
        r = read_csv(Path(results) / name / "result.csv")
        curves.append((r["time"], r["plant.y_tip"] * inch, label, style))
        errors.append((r["time"], tracking_error(r, ["plant.y_tip"], ["desired.y_tip_d[1]"])[0] * inch, label, style))
    curves.append((r["time"], r["desired.y_tip_d[1]"] * inch, "desired", "k:"))
    return _figure(out / "kwonbook_fig10_comparison.png",
                   [("tip (in)", curves), ("tip error (in)", errors, {"yscale": "symlog", "linthresh": 1e-2})],
                   "Kwon-Book Fig. 10: feedback cases at 150 Hz, hub friction in the plant")


def _kwon_rest_tails(results, out):
    """The 0.5 % cut against exact rest tails (variants of kb_inverse_open_loop), time from the
    motion start: torque near the window edges, and the base strain's decay to the residual."""
    from cosim.scenario import load_scenario

    scenario = load_scenario("kb_inverse_open_loop")
    folder = Path(results) / "kb_inverse_open_loop"
    runs = [("cut (paper), 2-mode inverse", None, "-"), ("rest tails, 2-mode inverse", "rest_tails", "--"),
            ("rest tails, 4-mode inverse", "four_mode_rest_tails", ":")]
    torque, strain = [], []
    for label, variant, style in runs:
        d = read_csv(folder / (variant or "") / "result.csv")
        t0 = (scenario.variant(variant) if variant else scenario)["planner"]["t0"]
        t, tau = d["time"] - t0, d["feedforward.tau_d[1]"]
        torque.append((t, 100 * tau / np.abs(tau).max(), label, style))
        strain.append((t, np.abs(d["plant.strain_base"]) + 1e-14, label, style))
    return [_figure(out / "kwonbook_rest_tails.png",
                    [("torque (% of peak)", torque, {"ylim": (-1.5, 1.5)}),
                     ("|strain at base|", strain, {"yscale": "log", "ylim": (1e-12, 1e-3)})],
                    "Kwon-Book open loop on the 4-mode plant FMU: 0.5 % cut vs exact rest tails")]


def plot_all(results=RESULTS):
    """Write every figure to results/plots/ (the runs must exist); returns the paths."""
    from cosim.reports import flexarm

    out = Path(results) / "plots"
    return (_deluca_plots(results, out) + _kwon_fig7_8(out) + _kwon_runs(results, out) + _kwon_rest_tails(results, out)
            + flexarm.plots(results, out))


def table(results=RESULTS):
    """Print and store the Fig. 10 table from the metrics.json of runs already made (``make cosim``)."""
    rows = fig10_rows(results, run=False)
    print("Kwon and Book (1994) Fig. 10 comparison (tip angle metrics of metrics.json):")
    print(format_table(rows))
    print(f"stored {write_table(rows, results)}")
    return rows


def main(results=RESULTS):
    """Run the flexible-link scenarios, print and store the Fig. 10 table, write the plots."""
    for name in ("fl1_rest_to_rest", "kb_inverse_open_loop"):
        run_scenario(name, results=results)
    rows = fig10_rows(results, run=True)
    print("Kwon and Book (1994) Fig. 10 comparison (tip angle metrics of metrics.json):")
    print(format_table(rows))
    print(f"stored {write_table(rows, results)}")
    for path in plot_all(results):
        print(f"wrote {path}")


if __name__ == "__main__":
    import sys

    table() if sys.argv[1:] == ["--table"] else main()
