"""Flexible-link planners (issue 6): De Luca (2000) section 5 flat output and joint trajectories,
Kwon and Book (1994) acceleration profile and stable inversion (time and frequency domain), the
kb_* scenarios and the Fig. 10 comparison. Every number is checked against an independent
computation written here (scipy ODE solutions of the direct model, closed forms, the other method)."""

import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp

from cosim.errors import PlannerError
from cosim.fmus import fmu_path
from cosim.planner import flexible_link as fl
from cosim.planner.kwon_book import AccelerationProfile, arm_matrices, discrete_lq_gain, inverse_trajectories
from cosim.planner.profiles import RestToRest
from cosim.planner.stable_inversion import (InverseSystem, invert_frequency_domain, invert_time_domain,
                                            output_coordinates, truncation_window)
from cosim.reports.flexible import FIG10_CASES, fig10_rows, format_table
from cosim.runner import run_scenario
from cosim.scenario import SCENARIO_DIR
from cosim.master.algorithm import RunResult
from cosim.traces.io import read_csv
from cosim.traces.metrics import compute_metrics, tracking_error

MOVE_KB = 40 / 47  # 40 in tip move on the 47 in link (48.76 deg)


@pytest.fixture(scope="module")
def deluca():
    return fl.modal_arm_from_fmu(fmu_path({"model": "FlexArms.Examples.DeLucaOneLink"}))


@pytest.fixture(scope="module")
def kb2():
    return arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm2"}))


def spline_torque(plan):
    """tau of a plan as a cubic spline on 0.5 ms (error ~ h^4 max|tau^(4)|/384 < 1e-11 N m), zero
    outside [0, T]; far cheaper inside an ODE solver than the polynomial algebra of (20)."""
    from scipy.interpolate import CubicSpline
    t = np.linspace(0, plan.T, int(round(plan.T / 5e-4)) + 1)
    spline = CubicSpline(t, plan.torque(t))
    return lambda s: float(spline(s)) if 0 <= s <= plan.T else 0.0


def modal_rhs(arm, torque):
    """Direct model (11)-(12), written again here: x = (theta, delta, dtheta, ddelta)."""
    n = arm.n

    def rhs(t, x):
        tau = float(torque(t))
        return np.concatenate([x[n + 1:], [tau / arm.J0], arm.dphi0 * tau - arm.omega ** 2 * x[1:n + 1]])
    return rhs


# ---- De Luca (2000), section 5.1 -------------------------------------------------------------

def test_deluca_arm_is_the_paper_arm(deluca):
    # the paper's data (section 5.1), printed to 4-5 digits
    assert deluca.J0 == pytest.approx(0.3038, rel=1e-12)
    np.testing.assert_allclose(deluca.omega / (2 * np.pi), [4.7175, 14.3949, 26.9193], rtol=1e-4)


def test_rest_to_rest_planner_meets_the_final_state(deluca):
    plan = fl.plan_rest_to_rest(deluca, 0.0, np.pi / 2, 2.0)
    assert len(plan.poly[0].coef) - 1 == 15  # 4 n_e + 3: the paper's 15th-degree polynomial
    _, delta, _, ddelta = plan.states(np.array([2.0, 2.0 - 1e-9, 3.0]))
    print(f"fl1 planner: |delta(T)| = {np.abs(delta[:, 0]).max():.2e}, |ddelta(T)| = {np.abs(ddelta[:, 0]).max():.2e}")
    assert np.abs(delta).max() < 1e-9 and np.abs(ddelta).max() < 1e-9  # issue 6
    # y_d is the smoothstep of order 7 (zero derivatives 1..7): closed form of profiles.RestToRest
    t = np.linspace(0, 2, 401)
    np.testing.assert_allclose(plan.y(t), RestToRest(0, np.pi / 2, 2.0, r=7)(t), atol=1e-7)  # 5e-8: float eval


def test_torque_zero_outside_and_its_jump_is_the_closed_form(deluca):
    """tau (20) is zero outside [0, T]; at t = 0+ it equals y^[8](0)/den (delta(0) = 0), the
    8th derivative of the degree-15 smoothstep: 8! C(15, 7) (pi/2) / T^8. That jump is 1.4e-6 of the
    peak (continuous to that level); a degree-17 plan (y^[8] = 0 at the ends) has no jump."""
    plan = fl.plan_rest_to_rest(deluca, 0.0, np.pi / 2, 2.0)
    t = np.linspace(-0.5, 2.5, 30001)
    tau = plan.torque(t)
    assert np.all(tau[(t < 0) | (t > 2)] == 0.0)
    jump = math.factorial(8) * math.comb(15, 7) * (np.pi / 2) / 2.0 ** 8 / plan.den
    assert plan.torque(np.array([1e-12]))[0] == pytest.approx(jump, rel=1e-6)
    peak = np.abs(tau).max()
    print(f"fl1 torque: peak {peak:.4f} N m, jump at 0+ {jump:.3e} N m = {jump / peak:.2e} of peak")
    assert abs(jump) / peak < 2e-6
    smooth = fl.plan_rest_to_rest(deluca, 0.0, np.pi / 2, 2.0, degree=17)
    assert abs(smooth.torque(np.array([1e-12]))[0]) < 1e-12 * peak


def test_torque_drives_the_direct_model_to_rest(deluca):
    """Integrate (11)-(12) with tau (20): at T every mode is at rest (independent of T^-1)."""
    plan = fl.plan_rest_to_rest(deluca, 0.0, np.pi / 2, 2.0)
    sol = solve_ivp(modal_rhs(deluca, spline_torque(plan)), (0, 2), np.zeros(8),
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    x = sol.y[:, -1]
    assert x[0] == pytest.approx(np.pi / 2, abs=1e-8)
    peak = np.abs(sol.sol(np.linspace(0, 2, 2001))[1:4]).max(axis=1)
    assert np.all(np.abs(x[1:4]) < 1e-6 * peak)  # the ODE tolerance, not the planner, sets this


def test_state_to_state_from_any_state(deluca):
    rng = np.random.default_rng(6)
    x0 = np.concatenate([[0.1], 1e-3 * rng.standard_normal(3), [0.2], 1e-2 * rng.standard_normal(3)])
    x1 = np.concatenate([[1.0], 1e-3 * rng.standard_normal(3), [-0.1], 1e-2 * rng.standard_normal(3)])
    plan = fl.plan_state_to_state(deluca, 1.5, x0, x1)
    sol = solve_ivp(modal_rhs(deluca, spline_torque(plan)), (0, 1.5), x0,
                    method="DOP853", rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sol.y[:, -1], x1, atol=1e-7)  # states ~1e-2..1: ODE tolerance level


def test_fl1_scenario_open_loop_and_pd(scenario_runs):
    metrics, folder = scenario_runs.get("fl1_rest_to_rest")
    d = read_csv(folder / "result.csv")
    t = d["time"]
    ratios = [np.ptp(d[f"plant.delta[{i}]"][t >= 2]) / np.abs(d[f"plant.delta[{i}]"][t <= 2]).max() for i in (1, 2, 3)]
    print(f"fl1_rest_to_rest open loop: residual p-p / peak per mode {np.array(ratios)}; "
          f"pd variant: {metrics['variants']['pd']['residual_vibration']:.2e}")
    assert max(ratios) < 1e-4 and metrics["residual_vibration"] < 1e-4  # issue 6
    at_T = np.argmin(np.abs(t - 2.0))
    for name in ("plant.y_tip", "plant.theta_joint"):  # both meet y_d at T (Fig. 3)
        assert abs(tracking_error(d, [name], ["desired.y_d[1]"])[0, at_T]) < 1e-5
    assert metrics["variants"]["pd"]["max_tracking_error"] < 1.1 * metrics["max_tracking_error"]


def test_joint_trajectory_21_22(deluca):
    """Joint trajectory (21)-(22): driving the direct model with tau gives the joint angle theta_d."""
    profile = RestToRest(0.0, 1.0, 1.5, r=4)
    t = np.linspace(0, 2.0, 2001)
    out = fl.joint_trajectory(deluca, lambda s, k: float(profile.derivative(s, k)), t)
    sol = solve_ivp(modal_rhs(deluca, lambda s: np.interp(s, t, out["tau"])), (0, 2), np.zeros(8),
                    t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13, max_step=1e-3)
    joint = sol.y[0] + deluca.dphi0 @ sol.y[1:4]
    assert np.abs(joint - profile(t)).max() < 1e-5  # linear interpolation of tau at 1 ms


def test_bad_inputs_of_the_flat_output(deluca):
    with pytest.raises(PlannerError, match="degree 13"):
        fl.plan_rest_to_rest(deluca, 0, 1, 2.0, degree=13)
    with pytest.raises(PlannerError, match="distinct"):
        fl.ModalArm(1.0, [10.0, 10.0], [1.0, 1.0], [1.0, 1.0])


# ---- Kwon and Book (1994) ----------------------------------------------------------------------

def test_acceleration_profile():
    for P in (0.0, 0.2, 0.25):
        p = AccelerationProfile(MOVE_KB, 0.8, P)
        t = np.linspace(0, 0.8, 80001)
        a = p.derivative(t, 2)
        # the acceleration integrated twice numerically (trapezoid, 10 us) gives the move
        v = cumulative_trapezoid(a, t, initial=0.0)
        assert np.trapezoid(v, t) == pytest.approx(MOVE_KB, rel=1e-4) and abs(v[-1]) < 1e-4 * MOVE_KB
        assert p.derivative(np.array([0.8]), 0)[0] == pytest.approx(MOVE_KB, rel=1e-14)
        # velocity at t_f/2 in closed form: a_max t_f (1/2 - P) (cubic segments average a_max/2)
        assert p.derivative(np.array([0.4]), 1)[0] == pytest.approx(p.a_max * 0.8 * (0.5 - P), rel=1e-12)
    with pytest.raises(PlannerError, match="P must"):
        AccelerationProfile(1.0, 0.8, 0.3)


def test_inverse_zeros_are_the_transmission_zeros(kb2):
    """Eigenvalues of A_i = zeros of tau -> q_r: det [[K + s^2 M, -B], [e_1^T, 0]] = 0, solved here as
    the generalized eigenproblem of the Rosenbrock pencil in s^2 (independent of eqs. 5-9)."""
    from scipy.linalg import eigvals
    n = len(kb2["B"])
    A = np.block([[kb2["K"], -kb2["B"][:, None]], [np.eye(n)[:1], np.zeros((1, 1))]])
    Bm = np.block([[-kb2["M"], np.zeros((n, 1))], [np.zeros((1, n + 1))]])
    s2 = eigvals(A, Bm)
    s2 = np.sort(s2[np.isfinite(s2)].real)
    system = InverseSystem(kb2["M"], kb2["D"], kb2["K"], kb2["B"])
    np.testing.assert_allclose(np.sort(system.eigenvalues.real[system.eigenvalues.real > 0] ** 2), np.sort(s2), rtol=1e-9)
    assert system.causal.sum() == 2 and (~system.causal).sum() == 2


@pytest.fixture(scope="module")
def inversion(kb2):
    profile = AccelerationProfile(MOVE_KB, 0.8, 0.2)
    res, span, system = inverse_trajectories(kb2, profile, 1e-4)
    return profile, res, span, system


def test_causal_and_anticausal_parts(inversion):
    _, res, span, _ = inversion
    t = res.time
    # the causal part starts with the motion, the anticausal one ends with it (Fig. 7)
    assert np.abs(res.tau_causal[t < 0]).max() < 1e-12 and np.abs(res.tau_anticausal[t > 0.8]).max() < 1e-12
    peak = np.abs(res.tau).max()
    level = [abs(np.interp(s, t, res.tau)) / peak for s in span]
    print(f"0.5 % rule: window [{span[0]:.4f}, {span[1]:.4f}] s, |tau|/peak there {level}")
    assert all(0.004 < v <= 0.0051 for v in level)  # one 0.1 ms sample from the crossing


def direct_lsim(arm, t, tau):
    """The direct model (1), M q'' + K q = B tau, from rest with tau linear between samples:
    scipy.signal.lsim (exact discretization of the state space written here), q on t."""
    from scipy.signal import lsim
    n = len(arm["B"])
    Minv = np.linalg.inv(arm["M"])
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ arm["K"], -Minv @ arm["D"]]])
    B = np.concatenate([np.zeros(n), Minv @ arm["B"]])[:, None]
    _, _, x = lsim((A, B, np.eye(2 * n), np.zeros((2 * n, 1))), tau, t - t[0], interp=True)
    return x[:, :n].T


def simulate_tip(arm, t, tau):
    return direct_lsim(arm, t, tau)[0]


def test_time_and_frequency_domain_agree_and_reproduce_the_tip(kb2, inversion):
    """Window: [-0.26, 1.06] s (14 time constants of the slowest zero, 53.7 1/s, on each side of
    the 0.8 s move), h = 0.1 ms; FFT with the window padded by its own length of zeros."""
    profile, res, _, _ = inversion
    tau_f = invert_frequency_domain(kb2["M"], kb2["D"], kb2["K"], kb2["B"], res.time,
                                    profile.derivative(res.time, 2), padding=1.0)
    peak = np.abs(res.tau).max()
    diff = np.abs(tau_f - res.tau).max() / peak
    desired = profile.derivative(res.time, 0)
    errs = [np.abs(simulate_tip(kb2, res.time, tau) - desired).max() / MOVE_KB for tau in (res.tau, tau_f)]
    print(f"window [{res.time[0]:.3f}, {res.time[-1]:.3f}] s: max |tau_time - tau_FFT| = {diff:.2e} of peak "
          f"{peak:.4f} N m; tip error / move: time {errs[0]:.2e}, FFT {errs[1]:.2e}")
    assert diff < 0.01 and max(errs) < 1e-4  # issue 6


def test_state_trajectories_eq12_solve_the_direct_model(kb2, inversion):
    """q_f of (12) equals the flexible coordinates of the direct model driven by tau."""
    _, res, _, _ = inversion
    q = direct_lsim(kb2, res.time, res.tau)
    scale = np.abs(res.q[1:]).max()
    assert np.abs(q[1:] - res.q[1:]).max() < 1e-4 * scale


def test_bad_inputs_of_the_stable_inversion(kb2):
    profile = AccelerationProfile(MOVE_KB, 0.8, 0.2)
    with pytest.raises(PlannerError, match="window too short"):
        inverse_trajectories(kb2, profile, 1e-4, window=(0.02, 0.02))
    # the joint angle has no non-minimum-phase zeros: undamped -> refused, damped -> causal fallback
    with pytest.raises(PlannerError, match="imaginary axis"):
        InverseSystem(*output_coordinates(kb2["M"], kb2["D"], kb2["K"], kb2["B"], kb2["C_joint"]))
    D = np.diag([0.0, 0.66, 1.79])
    args = output_coordinates(kb2["M"], D, kb2["K"], kb2["B"], kb2["C_joint"])
    with pytest.raises(PlannerError, match="no non-minimum-phase zeros"):
        InverseSystem(*args)
    system = InverseSystem(*args, allow_causal=True)
    t = np.arange(-0.1, 3.0, 1e-4)
    res = invert_time_domain(system, t, np.vstack([profile.derivative(t, k) for k in range(3)]))
    assert "causal fallback" in res.note
    with pytest.raises(PlannerError, match="uniform"):
        invert_time_domain(system, np.array([0.0, 1.0, 3.0]), np.zeros((3, 3)))
    with pytest.raises(PlannerError, match="window too short"):
        truncation_window(res)  # the causal-only torque has not decayed (damped zeros, slow)


def test_bang_bang_profile_is_refused_by_the_planner(tmp_path):
    with pytest.raises(PlannerError, match="bang-bang"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.P": 0.0})
    with pytest.raises(PlannerError, match="pre-actuation"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.t0": 0.03})


def _toml(name):
    return tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())


def test_scenario_gains_and_damping_come_from_the_model(kb2):
    """The LQ gain in the scenarios equals the discrete LQ solution of the FMU's model, checked by
    value iteration of the Riccati difference equation (independent of scipy's DARE); the plant
    damping is 2 zeta omega_i with zeta = 0.01 of the FMU's stiffness."""
    from scipy.linalg import expm
    s = _toml("kb_nominal_lq")
    gains = np.array([s["components"]["controller"]["parameters"][f"Kx[{i}]"] for i in range(1, 7)])
    h, Q, R = 1 / 150, np.diag(s["planner"]["lq_q"]), s["planner"]["lq_r"]
    # The gains in the TOML were computed from the model data; that data is stored with 12
    # significant digits (<= 5e-12 relative, issue 11), which the Riccati solution amplifies about
    # 3.5x (1.7e-11 measured). 1e-9 covers it; other weights or another model move it by far more.
    np.testing.assert_allclose(gains, discrete_lq_gain(kb2, h, s["planner"]["lq_q"], R), rtol=1e-9)
    n = 3
    Minv = np.linalg.inv(kb2["M"])
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ kb2["K"], np.zeros((n, n))]])
    big = expm(np.block([[A, np.concatenate([np.zeros(n), Minv @ kb2["B"]])[:, None]], [np.zeros((1, 7))]]) * h)
    Ad, Bd = big[:6, :6], big[:6, 6:]
    P = Q.copy()
    for _ in range(20000):
        Kg = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
        P = Q + Ad.T @ P @ (Ad - Bd @ Kg)
    np.testing.assert_allclose(gains, Kg.ravel(), rtol=1e-6)
    assert s["components"]["controller"]["parameters"] == _toml("kb_inverse_full_state")["components"]["controller"]["parameters"]
    k4 = arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm"}))["K"]
    for name in FIG10_CASES.values():
        plant = _toml(name)["components"]["plant"]["parameters"]
        for i in range(2, 6):
            # K stored with 12 significant digits: sqrt(K) to 2.5e-12 relative
            assert plant[f"D[{i},{i}]"] == pytest.approx(2 * 0.01 * np.sqrt(k4[i - 1, i - 1]), rel=1e-10)


@pytest.fixture(scope="module")
def open_loop(scenario_runs):
    """kb_inverse_open_loop and its variants, the session's run: (metrics, results folder)."""
    return tuple(scenario_runs.get("kb_inverse_open_loop"))


def test_kb_inverse_open_loop(open_loop):
    m, _ = open_loop
    print(f"kb_inverse_open_loop: max tip error {m['max_tracking_error'] / MOVE_KB:.2e} of the move, "
          f"overshoot {m['overshoot']:.2e}, residual vibration {m['residual_vibration']:.3f}")
    assert m["max_tracking_error"] < 0.02 * MOVE_KB and m["overshoot"] < 0.005  # issue 6


@pytest.fixture(scope="module")
def fig10(scenario_runs):
    """The four cases' rows as the report reads them from the session's runs (metrics.json)."""
    folders = {scenario_runs.get(name).folder.parent for name in FIG10_CASES.values()}
    (out,) = folders  # plain runs share one results folder
    return fig10_rows(out, run=False), out


def test_fig10_inverse_cases_beat_step_and_nominal(fig10):
    rows, _ = fig10
    print(format_table(rows))
    a, b, c, d = (rows[k] for k in FIG10_CASES)
    for key in ("overshoot", "max_tracking_error", "residual_vibration"):
        for good in (c, d):
            assert good[key] < min(a[key], b[key]), key
    for good in (c, d):  # None = never settles within 2 %
        assert all(x["settling_time"] is None or good["settling_time"] < x["settling_time"] for x in (a, b))


def _step_pd_residual(fig10):
    return fig10[0]["(a) step + joint PD"]["residual_vibration"]


def test_open_loop_residual_against_step_pd(fig10, open_loop):
    """Issue 6 asks the open-loop residual vibration below 1 % of kb_step_pd's; the paper's method
    (2-mode inverse, torque cut by the 0.5 % rule) does not reach it. After the tip stops
    (T_end = 0.9 s) the causal part still releases the deflection for 0.06 s: designed motion,
    counted by the metric (the exact 4-mode inverse scores 43 % of kb_step_pd's that way); after
    the torque ends the cut and the 2-mode model remain (variants below). Checked: the inverse
    open loop leaves less residual vibration than the step with joint PD, measured either way."""
    m, folder = open_loop
    step = _step_pd_residual(fig10)
    spec = _toml("kb_inverse_open_loop")["metrics"] | {"T_end": "torque_end"}
    data = read_csv(folder / "result.csv")
    after_torque = compute_metrics(data, spec, RunResult(data, True, None, len(data) - 1, 0.0))
    print(f"kb_inverse_open_loop residual vibration = {m['residual_vibration'] / step:.3f} of kb_step_pd's "
          f"after the tip stops, {after_torque['residual_vibration'] / step:.3f} after the torque ends "
          f"({after_torque['T_end']:.4f} s) (issue goal: < 0.01)")
    assert m["residual_vibration"] < step and after_torque["residual_vibration"] < 0.2 * step


def test_rest_tails_remove_the_cut(fig10, open_loop):
    """Variant rest_tails (2-mode inverse, 0.5 % window, exact rest transfers at its edges): the
    tip error falls from 9.8e-4 to 2.1e-5 of the move (the cut's torque step was its cause), the
    residual to the floor of the 2-mode model: modes 3-4 of the plant, excited by the torque's
    content at 41.8 and 82.6 Hz, ring at 2.1 % of kb_step_pd's (the issue's 1 % is not reached by a
    2-mode inverse; asserted as a band so that a change of either source shows)."""
    m, _ = open_loop
    v = m["variants"]["rest_tails"]
    ratio = v["residual_vibration"] / _step_pd_residual(fig10)
    print(f"rest_tails: residual {ratio:.2e} of kb_step_pd's; max tip error {v['max_tracking_error'] / MOVE_KB:.1e}"
          f" of the move (cut: {m['max_tracking_error'] / MOVE_KB:.1e})")
    assert v["max_tracking_error"] < min(1e-4 * MOVE_KB, 0.1 * m["max_tracking_error"])
    assert 0.01 < ratio < 0.05


def test_four_mode_inverse_with_rest_tails_meets_the_residual_goal(fig10, open_loop):
    """Variant four_mode_rest_tails: the inverse of the 4-mode plant model, same 0.5 % window, rest
    tails: residual below 1 % of kb_step_pd's (measured 5e-7), tip error 4e-7 of the move (the
    remainder: the plant's 1.5 kHz hold of the torque)."""
    m, _ = open_loop
    v = m["variants"]["four_mode_rest_tails"]
    step = _step_pd_residual(fig10)
    print(f"four_mode_rest_tails: residual {v['residual_vibration'] / step:.2e} of kb_step_pd's; "
          f"max tip error {v['max_tracking_error'] / MOVE_KB:.1e} of the move")
    assert v["residual_vibration"] < 0.01 * step and v["max_tracking_error"] < 1e-5 * MOVE_KB


def test_full_state_feedback_block_is_its_equation():
    """The controller FMU against its equation evaluated here: tau = tau_d + Fc tanh(w_d/v_eps)
    + Bv w_d + Kx (x_d - x), saturated."""
    from fmpy import simulate_fmu
    path = fmu_path({"model": "FlexArms.Control.FullStateFeedbackTwoMode"})
    rng = np.random.default_rng(3)
    kx, xd, x = rng.standard_normal(6), rng.standard_normal(6), rng.standard_normal(6)
    names = ["tau_d", "dtheta_joint_d"] + [f"x_d[{i}]" for i in range(1, 7)] + [f"x[{i}]" for i in range(1, 7)]
    row = [0.3, 0.004] + list(xd) + list(x)
    signals = np.array([(0.0, *row), (1.0, *row)], dtype=[("time", float)] + [(n, float) for n in names])
    params = {f"Kx[{i + 1}]": kx[i] for i in range(6)} | {"Fc": 0.05, "Bv": 0.01, "v_eps": 0.01}
    out = simulate_fmu(str(path), stop_time=0.01, output_interval=0.01, input=signals, start_values=params,
                       output=["tau"], fmi_type="CoSimulation")
    expected = 0.3 + 0.05 * np.tanh(0.4) + 0.01 * 0.004 + kx @ (xd - x)
    assert out["tau"][-1] == pytest.approx(expected, rel=1e-12)
    out = simulate_fmu(str(path), stop_time=0.01, output_interval=0.01, input=signals,
                       start_values=params | {"tau_max": 0.1}, output=["tau"], fmi_type="CoSimulation")
    assert out["tau"][-1] == pytest.approx(np.clip(expected, -0.1, 0.1), rel=1e-12)
