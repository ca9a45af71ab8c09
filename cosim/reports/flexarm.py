"""FLEXARM end-effector tracking (De Luca 2000, section 5.2): Figs. 5-6 from the runs of
``flexarm_end_effector`` and the report of issue 13 (convergence, precharge / discharge peaks,
tracking errors of the variants).

Fig. 6 draws the forearm from the beam's mode shapes phi_i(x) (:func:`cosim.beam.fit_deluca`, the
fit the model's phiL = phi_i(l2) / l2 comes from), signs matched to the model's dphi0; a point x of
the forearm is p = l1 (c1, s1) + x (c12, s12) + w(x) (-s12, c12), w = sum phi_i(x) delta_i (the
model's Documentation), so the drawn tip lies on the model's tip angle y_tip = theta2 + phiL delta
(tested to the 6 digits the model prints).
"""

import json
from pathlib import Path

import numpy as np

from cosim.fmus import FMUS, fmu_path
from cosim.runner import RESULTS, planner_context
from cosim.traces.io import atomic_path, read_csv

__all__ = ["SCENARIO", "ISSUE_PERCENT", "plots", "report", "forearm_shapes"]

SCENARIO = "flexarm_end_effector"
ISSUE_PERCENT = {"precharge": (40, 42), "discharge": (13, 30)}  # issue 13's prototype, tau1 / tau2
INSTANTS = np.linspace(0.9, 3.1, 21)


def _plant_parameters():
    from cosim.planner.flexible_link import fmu_parameters, parameter_array

    values = fmu_parameters(fmu_path({"model": "FlexArms.FlexibleLink.TwoLinkFlexForearm"}))
    return values["l1"], values["l2"], parameter_array(values, "dphi0", (2,))


def forearm_shapes(x, l2, dphi0):
    """Mode shapes phi_i(x) (2, len x) of the fitted forearm (hub modes of
    :func:`cosim.beam.fit_deluca`), signs matched to the model's ``dphi0``; w(x) = phi(x)^T delta.

    Raises
    ------
    ValueError
        When ``l2`` is not the fitted forearm's length (the shapes would not be the model's).
    """
    from cosim.beam import fit_deluca
    from cosim.beam.modes import beam_modes

    modes = beam_modes(fit_deluca().beam, n_modes=len(dphi0), boundary="hub")
    if abs(l2 - modes.beam.length) > 1e-12:
        raise ValueError(f"TwoLinkFlexForearm: l2 = {l2} m, but its mode shapes are those of the "
                         f"{modes.beam.length} m forearm of fit_deluca")
    sign = np.sign(np.asarray(dphi0) * modes.dphi0)
    return modes.phi(np.asarray(x)) * sign[:, None]


def _fig5(d, out):
    from cosim.reports.flexible import _figure

    t = d["time"]
    return _figure(out / "deluca_fig5_flexarm_torques.png",
                   [("torque (N m)", [(t, d["feedforward.tau_d[1]"], "tau1", "--"),
                                      (t, d["feedforward.tau_d[2]"], "tau2", "-")])],
                   "De Luca Fig. 5: FLEXARM torques (1 ms means), motion in [1, 3] s")


def _fig6(d, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    l1, l2, dphi0 = _plant_parameters()
    x = np.linspace(0.0, l2, 50)
    phi = forearm_shapes(x, l2, dphi0)
    idx = np.searchsorted(d["time"], INSTANTS - 1e-9)
    fig, (ax, ax_w) = plt.subplots(1, 2, figsize=(11, 5.2), gridspec_kw={"width_ratios": [1.2, 1]})
    colors = plt.cm.viridis(np.linspace(0, 1, len(idx)))
    for k, c in zip(idx, colors):
        th1, th2 = d["plant.theta[1]"][k], d["plant.theta[2]"][k]
        w = np.array([d["plant.delta[1]"][k], d["plant.delta[2]"][k]]) @ phi
        elbow = l1 * np.array([np.cos(th1), np.sin(th1)])
        a = th1 + th2
        px = elbow[0] + x * np.cos(a) - w * np.sin(a)
        py = elbow[1] + x * np.sin(a) + w * np.cos(a)
        ax.plot([0, elbow[0]], [0, elbow[1]], color=c, lw=2.2)
        ax.plot(px, py, color=c, lw=1.2)
        ax_w.plot(x, 1e3 * w, color=c, lw=1.0)
    yE = d["desired.y_d[1]"], d["desired.y_d[2]"]
    tip = l1 * np.array([np.cos(yE[0]), np.sin(yE[0])]) + l2 * np.array([np.cos(yE[0] + yE[1]), np.sin(yE[0] + yE[1])])
    ax.plot(*tip, "k:", lw=1, label="desired tip path")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"De Luca Fig. 6: FLEXARM, plant FMU, {len(idx)} instants {INSTANTS[0]:g}-{INSTANTS[-1]:g} s",
                 fontsize=10)
    ax_w.set_xlabel("x along the forearm (m)"), ax_w.set_ylabel("deflection w(x) (mm)")
    ax_w.set_title("forearm deflection at the same instants (true scale left)", fontsize=10)
    ax_w.grid(alpha=0.3)
    sm = plt.cm.ScalarMappable(cmap="viridis", norm=plt.Normalize(INSTANTS[0], INSTANTS[-1]))
    fig.colorbar(sm, ax=ax_w, label="time (s)")
    fig.tight_layout()
    path = out / "deluca_fig6_flexarm_stroboscopic.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plots(results=RESULTS, out=None):
    """Figs. 5 and 6 from results/flexarm_end_effector/result.csv; returns the paths."""
    out = Path(results) / "plots" if out is None else Path(out)
    d = read_csv(Path(results) / SCENARIO / "result.csv")
    return [_fig5(d, out), _fig6(d, out)]


def _grid_peaks(result, h):
    """In-motion peak |tau| per joint on the table grid t = k h, and where it is."""
    p = result.path
    t = result.time[0] + h * np.arange(int(round((result.time[-1] - result.time[0]) / h)) + 1)
    t = t[(t > p.t0) & (t < p.t0 + p.T)]
    tau = np.abs(result.torque(t))
    k = np.argmax(tau, axis=1)
    return tau[np.arange(len(k)), k], t[k]


def _report_lines(results):
    from cosim.planner.end_effector_plans import inversion
    from cosim.scenario import load_scenario

    lines = ["FLEXARM end-effector tracking (De Luca 2000, section 5.2):"]
    result, _, h = inversion(planner_context(load_scenario(SCENARIO), FMUS))
    lines.append("  update history: " + ", ".join(f"{u:.2g}" for u in result.history))
    pk = result.peaks()
    lines.append("  in-motion peaks: " + ", ".join(f"tau{i + 1} {v:.3f} N m" for i, v in enumerate(pk["motion"])))
    grid, at = _grid_peaks(result, h)
    lines.append(f"  (the peak is the supremum, the one-sided limit after a jump included; on the {1e3 * h:g} ms "
                 "grid, as the prototype took it: " + ", ".join(f"tau{i + 1} {v:.3f} N m at t = {s:.3f} s"
                                                                for i, (v, s) in enumerate(zip(grid, at))) + ")")
    for key, issue in ISSUE_PERCENT.items():
        lines.append(f"  {key} peak: " + ", ".join(f"tau{i + 1} {100 * v:.1f} % (issue {n} %)"
                                                   for i, (v, n) in enumerate(zip(pk[key], issue))))
    path = Path(results) / SCENARIO / "metrics.json"
    if not path.is_file():
        return lines + [f"  no run in {path.parent}: cosim run {SCENARIO}"], False
    m = json.loads(path.read_text())
    runs = {"PD + ff": m, **m.get("variants", {})}
    for name, v in runs.items():
        lines.append(f"  {name:10s} max |y_E - y_Ed| over both outputs: {v['max_tracking_error']:.3g} rad")
    if "joint_path" in runs:
        ratio = runs["joint_path"]["max_tracking_error"] / m["max_tracking_error"]
        lines.append(f"  joint path / end-effector inversion: x{ratio:.3g}")
    return lines, True


def report(results=RESULTS):
    """Print the issue-13 figures (update history, peaks, precharge / discharge percentages against
    the prototype's, tracking errors of the runs and the joint-path ratio) and store them as
    results/flexarm_end_effector_report.txt; 1 when the run is missing."""
    lines, complete = _report_lines(results)
    text = "\n".join(lines)
    print(text)
    Path(results).mkdir(parents=True, exist_ok=True)
    with atomic_path(Path(results) / f"{SCENARIO}_report.txt") as tmp:
        tmp.write_text(text + "\n")
    return 0 if complete else 1
