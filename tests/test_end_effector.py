"""End-effector tracking of the FLEXARM (issue 13; De Luca 2000 section 5.2, Figs. 5-6): the
reduced deformation equation, the FFT fixed point, an independent boundary-value solve of the
full model written again here, the scenario on the plant FMU through the master, bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from cosim.errors import ConvergenceError, PlannerError
from cosim.fmus import FMUS, fmu_path
from cosim.planner.end_effector import OutputPath, integrate_causal, invert_periodic
from cosim.planner.end_effector_plans import inversion
from cosim.planner.flexible_arm import load_flexible_arm
from cosim.planner.flexible_link import fmu_parameters, parameter_array
from cosim.runner import plan_scenario, planner_context, run_scenario
from cosim.scenario import load_scenario
from cosim.traces.io import read_csv
from cosim.traces.metrics import max_tracking_error

FOREARM = "FlexArms.FlexibleLink.TwoLinkFlexForearm"
TIP = ["theta[1]", "y_tip"]
HALF_PI = np.pi / 2


@pytest.fixture(scope="module")
def params():
    """The FLEXARM data from the plant FMU's model description (not the planner's front end)."""
    values = fmu_parameters(fmu_path({"model": FOREARM}))
    p = {k: values[k] for k in ("h1", "h2", "h3", "J1", "J2")}
    p.update({k: parameter_array(values, k, (2,)) for k in ("omega", "zeta", "dphi0", "phiL")})
    return p


@pytest.fixture(scope="module")
def arm():
    return load_flexible_arm(FOREARM, TIP, variables=["theta[1]", "theta[2]", "y_tip"])


@pytest.fixture(scope="module")
def path():
    return OutputPath([0.0, 0.0], [HALF_PI, HALF_PI], 2.0, 1.0)


@pytest.fixture(scope="module")
def solution(arm, path):
    """The scenario's inversion: 4 s window, 16 000 samples (oversampling 4 of the 1 ms table)."""
    return invert_periodic(arm, path, (0.0, 4.0), 16_000)


def test_reduced_equation_is_the_issue_model(arm, params):
    """A = I + J2 dphi0 phiL^T (not symmetric), D = 2 zeta omega, K = omega^2; det A = 1 + J2
    phiL . dphi0 = 2.03 (the issue's 1.72 was on phiL = phi_i(l), 0.7 times the tip gain phi_i(l)/l);
    the zero dynamics, the roots of det(A s^2 + D s + K) here, are real: -72.1, -25.4, +31.9, +60.6
    1/s (non-minimum phase; the issue's +39.9 +- 22.6j, -42.9 +- 12.0j likewise); Z least at w = 0
    (7.2e6: Z(0) = K does not depend on phiL)."""
    p = params
    A = np.eye(2) + p["J2"] * np.outer(p["dphi0"], p["phiL"])
    np.testing.assert_allclose(arm.A, A, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(arm.D, np.diag(2 * p["zeta"] * p["omega"]), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(arm.K, np.diag(p["omega"] ** 2), rtol=1e-12, atol=1e-9)
    assert np.linalg.det(arm.A) == pytest.approx(1 + p["J2"] * p["phiL"] @ p["dphi0"], rel=1e-12)
    assert np.linalg.det(arm.A) == pytest.approx(2.03, abs=0.005)
    lam = np.sort_complex(arm.zero_dynamics)
    print(f"zero dynamics: {np.round(lam, 2)}; det A = {np.linalg.det(arm.A):.4f}")
    P = [[np.polynomial.Polynomial([np.diag(p["omega"] ** 2)[i, j], np.diag(2 * p["zeta"] * p["omega"])[i, j], A[i, j]])
          for j in range(2)] for i in range(2)]
    roots = np.sort_complex((P[0][0] * P[1][1] - P[0][1] * P[1][0]).roots())
    np.testing.assert_allclose(lam, roots, rtol=1e-9)
    np.testing.assert_allclose(lam, [-72.15, -25.38, 31.87, 60.62], atol=0.06)
    w = np.linspace(0, 2000, 20001)
    det = np.abs(np.linalg.det(arm.impedance(w)))
    assert np.argmin(det) == 0 and det[0] == pytest.approx(7.18e6, rel=1e-3)


@pytest.mark.parametrize("T, ratio", [(2.0, 0.0071), (1.0, 0.025), (0.5, 0.087)])
def test_fixed_point_converges_at_the_issue_rates(arm, T, ratio):
    """Update below 1e-10 within 8 iterations (T = 2 s: 8.2e-3, 4.3e-5, 3.2e-7, 2.4e-9, 1.8e-11);
    the contraction ratio of the last updates as measured by the prototype (+-15 %); this model
    (phiL = phi_i(l)/l) gives 0.0076, 0.028, 0.096, the prototype's (phiL = phi_i(l)) 0.0071, 0.025,
    0.087 and T = 2 s history 8.4e-3, 4.1e-5, 2.9e-7, 2.1e-9, 1.5e-11."""
    result = invert_periodic(arm, OutputPath([0, 0], [HALF_PI, HALF_PI], T, 2.0 - T / 2), (0.0, 4.0), 4000)
    h = result.history
    print(f"T = {T} s: update history {', '.join(f'{u:.2g}' for u in h)}")
    assert h[-1] < 1e-10 and (len(h) <= 8 or T < 2.0)
    assert h[-1] / h[-2] == pytest.approx(ratio, rel=0.15)
    if T == 2.0:
        np.testing.assert_allclose(h, [8.17e-3, 4.26e-5, 3.22e-7, 2.43e-9, 1.85e-11], rtol=0.03)


# ---- the independent check: solve_bvp on the full model, written again here ------------------

def _forearm(p, theta2, d, dtheta, dd):
    """M (m, 4, 4) and c (m, 4) of the FLEXARM (its .mo equations, vectorized here)."""
    h1, h2, h3, J1, J2 = (p[k] for k in ("h1", "h2", "h3", "J1", "J2"))
    c2, s2 = np.cos(theta2), np.sin(theta2)
    H, dH = h1 * d[0] + h2 * d[1], h1 * dd[0] + h2 * dd[1]
    M = np.zeros((len(theta2), 4, 4))
    M[:, 0, 0] = J1 + J2 + 2 * h3 * c2 - 2 * H * s2
    M[:, 0, 1] = M[:, 1, 0] = J2 + h3 * c2 - H * s2
    M[:, 0, 2] = M[:, 2, 0] = h1 * c2
    M[:, 0, 3] = M[:, 3, 0] = h2 * c2
    M[:, 1, 1], M[:, 2, 2], M[:, 3, 3] = J2, 1.0, 1.0
    w = h3 * s2 + H * c2
    c = np.stack([-(2 * dtheta[0] * dtheta[1] + dtheta[1] ** 2) * w - 2 * (dtheta[0] + dtheta[1]) * dH * s2,
                  dtheta[0] ** 2 * w, dtheta[0] ** 2 * h1 * s2, dtheta[0] ** 2 * h2 * s2], axis=1)
    return M, c


def _accelerations(p, path, t, d, dd, side=0):
    """(delta'', tau) from the 4 equations of motion with theta1 = y1, theta2 = y2 - phiL delta:
    one 4 x 4 linear solve per time for (delta''_1, delta''_2, tau_1, tau_2)."""
    y = path.jet(t, side)
    phiL, dphi0 = p["phiL"], p["dphi0"]
    theta2, dtheta = y[1] - phiL @ d, np.vstack([y[2], y[3] - phiL @ dd])
    M, c = _forearm(p, theta2, d, dtheta, dd)
    L = np.zeros_like(M)
    L[:, :, 0] = M[:, :, 2] - M[:, :, 1] * phiL[0]
    L[:, :, 1] = M[:, :, 3] - M[:, :, 1] * phiL[1]
    L[:, 0, 2], L[:, 1, 3], L[:, 2, 3], L[:, 3, 3] = -1.0, -1.0, -dphi0[0], -dphi0[1]
    k = np.zeros_like(c)
    k[:, 2:] = (2 * p["zeta"] * p["omega"] * dd.T + p["omega"] ** 2 * d.T)
    rhs = -(M[:, :, 0] * y[4][:, None] + M[:, :, 1] * y[5][:, None] + c + k)
    z = np.linalg.solve(L, rhs[..., None])[..., 0]
    return z[:, :2].T, z[:, 2:].T


def _bvp_solution(p, path):
    """delta on [1, 2] and [2, 3] (one BVP of 8 states), no stable component at t = 1, no unstable
    one at t = 3, continuity at t = 2; tails by eigenvector projection. Returns state(t), tau(t)."""
    eps = 1e-7
    Jac = np.column_stack([_accelerations(p, path, np.zeros(1), *np.split(eps * np.eye(4)[:, [j]], 2))[0][:, 0] / eps
                           for j in range(4)])
    lam, V = np.linalg.eig(np.block([[np.zeros((2, 2)), np.eye(2)], [Jac]]))
    Vi, stable = np.linalg.inv(V), lam.real < 0
    # "no stable component" as 2 real conditions, whether the eigenvalues are real or complex
    # pairs: the row space of the (real) spectral projector on the stable / unstable subspace
    rows = lambda keep: np.linalg.svd((V[:, keep] @ Vi[keep]).real)[2][:2]  # noqa: E731
    R_s, R_u = rows(stable), rows(~stable)

    def fun(s, Y):
        out = np.empty_like(Y)
        for k, start in enumerate((1.0, 2.0)):
            d, dd = Y[4 * k:4 * k + 2], Y[4 * k + 2:4 * k + 4]
            out[4 * k:4 * k + 2] = dd
            out[4 * k + 2:4 * k + 4] = _accelerations(p, path, start + np.clip(s, 1e-6, 1 - 1e-6), d, dd)[0]
        return out

    def bc(ya, yb):
        return np.concatenate([R_s @ ya[:4], ya[4:] - yb[:4], R_u @ yb[4:]])

    s = np.linspace(0, 1, 201)
    sol = solve_bvp(fun, bc, s, np.zeros((8, s.size)), tol=1e-8, max_nodes=100_000)
    assert sol.status == 0, sol.message

    def state(t):
        X = np.zeros((4, len(t)))
        first, second = (t >= 1) & (t < 2), (t >= 2) & (t <= 3)
        X[:, first], X[:, second] = sol.sol(t[first] - 1)[:4], sol.sol(t[second] - 2)[4:]
        pre, post = t < 1, t > 3
        x1, x3 = sol.sol(0.0)[:4], sol.sol(1.0)[4:]
        X[:, pre] = (V[:, ~stable] @ ((Vi[~stable] @ x1)[:, None] * np.exp(lam[~stable, None] * (t[pre] - 1)))).real
        X[:, post] = (V[:, stable] @ ((Vi[stable] @ x3)[:, None] * np.exp(lam[stable, None] * (t[post] - 3)))).real
        return X
    return state


def test_inversion_matches_an_independent_boundary_value_solve(params, path, solution):
    """Torques within 1e-3 of peak everywhere (at the jumps t = 1, 2, 3 both one-sided limits),
    within 3e-4 more than 20 ms from them; delta within 1e-6 (issue 13)."""
    state = _bvp_solution(params, path)
    t = np.arange(4001) * 1e-3
    jumps = path.jumps
    smooth = np.min(np.abs(t[:, None] - jumps[None]), axis=1) > 1e-9
    X = state(t)
    tau_ref = _accelerations(params, path, t, X[:2], X[2:])[1]
    tau = solution.evaluate(t)["tau"]
    sides = []
    for side in (-1, 1):  # one-sided limits at the jumps: the BVP's own segments
        Xj = state(jumps + side * 1e-9)
        sides.append((solution.evaluate(jumps, side)["tau"], _accelerations(params, path, jumps, Xj[:2], Xj[2:], side)[1]))
    peak = np.max(np.abs(np.hstack([tau_ref] + [r for _, r in sides])), axis=1)
    err = np.abs(tau - tau_ref)[:, smooth] / peak[:, None]
    err_jumps = max(np.max(np.abs(a - b) / peak[:, None]) for a, b in sides)
    far = np.min(np.abs(t[smooth, None] - jumps[None]), axis=1) > 0.02
    d_err = np.max(np.abs(solution.evaluate(t)["delta"] - X[:2]))
    print(f"vs solve_bvp: tau {max(err.max(), err_jumps):.2e} of peak everywhere (one-sided at the jumps "
          f"{err_jumps:.2e}), {err[:, far].max():.2e} beyond 20 ms from them; delta {d_err:.2e}")
    assert max(err.max(), err_jumps) < 1e-3
    assert err[:, far].max() < 3e-4
    assert d_err < 1e-6


def test_peaks_precharge_and_discharge(solution):
    """Precharge 40 % / 42 %, discharge 13 % / 30 % of the in-motion peak (the prototype's, within 3
    points). The peak here is the supremum: tau1 3.204 N m, the one-sided limit at t = 2+ (the 1 ms
    grid's first sample after the jump, t = 2.001 s, has 2.969, so the grid percentages of tau1 are
    3.204/2.969 higher), tau2 1.375 N m. The prototype's 3.38 / 1.41 N m (1 ms grid) were on phiL =
    phi_i(l), 0.7 times the tip gain phi_i(l)/l of this model."""
    pk = solution.peaks()
    print("in-motion peaks (N m): " + ", ".join(f"tau{i + 1} {v:.3f}" for i, v in enumerate(pk["motion"])))
    for key, issue in (("precharge", (40, 42)), ("discharge", (13, 30))):
        print(f"{key}: " + ", ".join(f"tau{i + 1} {100 * v:.1f} % (issue {n} %)" for i, (v, n) in enumerate(zip(pk[key], issue))))
        np.testing.assert_allclose(100 * pk[key], issue, atol=3.0)
    np.testing.assert_allclose(pk["motion"], [3.204, 1.375], rtol=2e-3)
    assert abs(solution.torque(np.array([2.001]))[0, 0]) == pytest.approx(2.969, abs=0.01)


def test_table_torque_is_the_mean_over_each_sample():
    """tau_d[k] = mean of tau over [t_k, t_k + h] (the drive holds it), checked against a
    64-point trapezoid of the planner's own torque; point values differ by O(h tau')."""
    scenario = load_scenario("flexarm_end_effector")
    table = plan_scenario(scenario)
    result, _, h = inversion(planner_context(scenario, FMUS))
    k = np.arange(0, 4000, 7)
    s = table["time"][k][:, None] + np.linspace(0.0, h, 65)[None]
    tau = result.torque(s.ravel()).reshape(2, *s.shape)
    mean = np.trapezoid(tau, s[0] - s[0, 0], axis=2) / h
    peak = result.peaks()["motion"]
    for i in range(2):
        err = np.max(np.abs(table[f"tau_d[{i + 1}]"][k] - mean[i])) / peak[i]
        point = np.max(np.abs(table[f"tau_d[{i + 1}]"][k] - tau[i, :, 0])) / peak[i]
        print(f"tau{i + 1}: table vs sample mean {err:.1e} of peak; vs point value {point:.1e}")
        assert err < 1e-6 and point > 1e-3


def test_window_start_state_is_rest(solution):
    """The whole state at t = 0 (all 8 states of the FMU): rest to within the window's cost."""
    state = solution.start_state
    print(f"state at the window start: {state}")
    assert len(state) == 8 and "ddelta[2]" in state and "dtheta[1]" in state
    assert max(abs(v) for v in state.values()) < 1e-10


# ---- the scenario on the plant FMU through the master ----------------------------------------

@pytest.fixture(scope="module")
def runs(scenario_runs, tmp_path_factory):
    """The session's run of flexarm_end_effector, copied (the report and plots write beside it)."""
    out = tmp_path_factory.mktemp("flexarm")
    metrics, folder = scenario_runs.copy("flexarm_end_effector", out)
    data = {None: read_csv(folder / "result.csv")}
    data.update({v: read_csv(folder / v / "result.csv") for v in metrics["variants"]})
    return metrics, data, out


def _errors(d):
    return [max_tracking_error(d, [y], [yd]) for y, yd in (("plant.theta[1]", "desired.y_d[1]"),
                                                           ("plant.y_tip", "desired.y_d[2]"))]


def test_scenario_tracks_the_end_effector(runs):
    """Open loop <= 2e-5 rad on both outputs over [0, 4]; motor PD (Kp 200, Kd 20) + ff <= 1e-5;
    the joint path leaves >= 0.1 rad; max_tracking_error is the max over both outputs."""
    metrics, data, _ = runs
    base, open_loop, joint = (_errors(data[k]) for k in (None, "open_loop", "joint_path"))
    ratio = max(joint) / max(base)
    print(f"max |y_E - y_Ed| (theta1, tip): PD + ff {base[0]:.2e}, {base[1]:.2e}; open loop {open_loop[0]:.2e}, "
          f"{open_loop[1]:.2e}; joint path {joint[0]:.2e}, {joint[1]:.3f} rad ({ratio:.3g} x PD + ff); "
          f"T1 {metrics['variants']['T1']['max_tracking_error']:.2e}")
    assert max(open_loop) <= 2e-5 and max(base) <= 1e-5 and max(joint) >= 0.1
    assert metrics["max_tracking_error"] == pytest.approx(max(base), rel=1e-12)
    assert metrics["variants"]["joint_path"]["max_tracking_error"] == pytest.approx(max(joint), rel=1e-12)
    assert all(m["complete"] for m in [metrics] + list(metrics["variants"].values()))
    after = data["joint_path"]["time"] > 3.0
    vib = np.ptp(data["joint_path"]["plant.y_tip"][after]) / 2
    print(f"joint path: tip vibration amplitude after t = 3 s: {vib:.3f} rad (issue 0.09)")
    assert vib == pytest.approx(0.09, abs=0.01)


def test_figures_5_and_6_and_the_report_are_written(runs):
    from cosim.reports.flexarm import plots, report

    assert report(results=runs[2]) == 0
    assert "joint path / end-effector inversion" in (runs[2] / "flexarm_end_effector_report.txt").read_text()
    paths = plots(results=runs[2])
    assert [p.name for p in paths] == ["deluca_fig5_flexarm_torques.png", "deluca_fig6_flexarm_stroboscopic.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_drawn_forearm_tip_is_the_model_tip_angle(params):
    """Fig. 6 draws w(x) = phi(x)^T delta with the fit's unscaled mode shapes; they meet the model
    at the tip, phi_i(l2) / l2 = phiL_i, to the 6 digits the model prints (5e-6)."""
    from cosim.reports.flexarm import _plant_parameters, forearm_shapes

    _, l2, dphi0 = _plant_parameters()
    np.testing.assert_allclose(forearm_shapes(np.array([0.0, l2]), l2, dphi0)[:, 1] / l2, params["phiL"],
                               rtol=0, atol=5e-6 + 1e-12)
    np.testing.assert_allclose(forearm_shapes(np.array([0.0]), l2, dphi0)[:, 0], 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="l2 = 0.8 m"):
        forearm_shapes(np.array([0.0]), 0.8, dphi0)


# ---- bad input ----------------------------------------------------------------------------------

def test_path_not_at_rest_at_the_window_edges(arm):
    with pytest.raises(PlannerError, match="not at rest at the window edges"):
        invert_periodic(arm, OutputPath([0, 0], [HALF_PI, HALF_PI], 2.0, 2.5), (0.0, 4.0), 4000)


def test_window_too_short_for_the_precharge():
    scenario = load_scenario("flexarm_end_effector")
    scenario.settings["planner"]["t0"] = 0.1  # 0.1 s before the motion: e^(-31.9 x 0.1) = 4 %
    with pytest.raises(PlannerError, match=r"too short for the precharge.*\(cut 1e-06\)"):
        plan_scenario(scenario)


def test_no_convergence_is_a_named_error_with_the_history():
    scenario = load_scenario("flexarm_end_effector")
    scenario.settings["planner"].update(T=0.2, t0=1.9)
    with pytest.raises(ConvergenceError, match="did not converge.*update history") as err:
        inversion(planner_context(scenario, FMUS))
    h = err.value.history
    # it contracts slowly (ratio 0.34) rather than diverging: below 1e-10 only after 22 iterations
    # (23 on the prototype's phiL = phi_i(l)), so the default limit of 20 is what it hits
    print(f"T = 0.2 s: {len(h)} iterations, last update {h[-1]:.2e}, ratio {h[-1] / h[-2]:.3f}")
    assert len(h) == 20 and h[-1] > 1e-10


def test_jumps_between_table_samples_are_refused(arm):
    with pytest.raises(PlannerError, match="between samples"):
        invert_periodic(arm, OutputPath([0, 0], [HALF_PI, HALF_PI], 2.0, 1.0005), (0.0, 4.0), 4000)


def test_jumps_between_table_samples_are_refused_by_the_scenario_planner():
    """On the inversion grid (1/4 ms) but not on the 1 ms table grid: a held sample would straddle it."""
    scenario = load_scenario("flexarm_end_effector")
    scenario.settings["planner"]["t0"] = 1.0005
    with pytest.raises(PlannerError, match="between samples of the 0.001 s grid"):
        plan_scenario(scenario)


def test_misspelt_planner_key_is_named(tmp_path):
    from cosim.errors import ScenarioError

    with pytest.raises(ScenarioError, match="tolerence"):
        run_scenario("flexarm_end_effector", results=tmp_path, overrides={"planner.tolerence": 1e-9})


def test_tip_output_cannot_be_integrated_forward(arm, path):
    with pytest.raises(PlannerError, match="outside the open left half plane"):
        integrate_causal(arm, path, (0.0, 4.0), 4000)


def test_outputs_must_be_positions():
    with pytest.raises(PlannerError, match="must be 2 positions"):
        load_flexible_arm(FOREARM, ["theta[1]", "dtheta[2]"])
