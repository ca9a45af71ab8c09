"""Issue 5: the elastic-joint planner against independent checks, on the plant FMUs."""

import json

import numpy as np
import pytest

from cosim.errors import PlannerError
from cosim.planner.elastic_joint import Inversion, load_arm
from cosim.planner.elastic_joint_plans import check_equilibrium, equilibrium
from cosim.planner.profiles import MultiJoint, RestToRest, StateToState
from cosim.runner import planner_context
from cosim.scenario import load_scenario
from cosim.traces.io import read_csv
from cosim.traces.metrics import max_tracking_error, tracking_error

from test_model_library import two_link_terms

# TwoLinkPlanar.mo defaults, typed again for the independent check
P = dict(l1=0.5, d1=0.25, d2=0.25, m1=2.0, m2=1.5, mm2=0.5, I1=0.0417, I2=0.0313, g0=9.81,
         J=np.array([0.5, 0.2]), K=np.array([800.0, 400.0]))
NT2 = 5.0


FD_WEIGHTS = (-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560)


def _fd2(fun, t, h=1e-2):
    """Second derivative by the 9-point central stencil (error O(h^8)). The step is large on
    purpose: evaluating the degree-13 profile carries ~1e-12 relative noise, and the complete
    model's check nests two second differences (noise / h^4); with h = 1e-2 the truncation stays
    near 1e-8 and the noise below 1e-8 relative."""
    return sum(w * fun(t + (i - 4) * h) for i, w in enumerate(FD_WEIGHTS)) / h ** 2


def _profile(r):
    return MultiJoint([RestToRest(0, np.pi / 2, 1.5, r), RestToRest(0, np.pi / 2, 1.5, r)])


def _rigid(p, prof, t):
    q, dq, ddq = (prof.derivative(np.atleast_1d(t), k)[:, 0] for k in range(3))
    M, c, g = two_link_terms(p, q, dq)
    return q, ddq, M @ ddq + c + g


def _theta_reduced(t):
    q, _, f = _rigid(P, _profile(4), t)
    return q + f / P["K"]


def _theta_full(t):
    """Recursion (15) from the last joint up, with theta_2'' by finite differences."""
    p = dict(P, Jr2=P["J"][1] / NT2 ** 2)
    prof = _profile(6)
    q, _, f = _rigid(p, prof, t)
    th2 = lambda s: (_rigid(p, prof, s)[2][1] + P["K"][1] * _rigid(p, prof, s)[0][1]) / P["K"][1]
    s12 = P["J"][1] / NT2
    th1 = (f[0] + P["K"][0] * q[0] + s12 * _fd2(th2, t)) / P["K"][0]
    return np.array([th1, th2(t)])


T_CHECK = np.linspace(0.1, 1.4, 9)  # away from the ends


@pytest.mark.parametrize("model,mode,theta_fun", [
    ("FlexArms.ElasticJoint.TwoLinkPlanar", "exact", _theta_reduced),
    ("FlexArms.ElasticJoint.TwoLinkPlanarFull", "exact", _theta_full)])
def test_planner_matches_finite_difference_inversion(model, mode, theta_fun):
    arm = load_arm(model)
    full = model.endswith("Full")
    res = Inversion(arm, mode).evaluate(_profile(6 if full else 4), T_CHECK)
    S = np.array([[0, P["J"][1] / NT2], [0, 0]]) if full else np.zeros((2, 2))
    p = dict(P, Jr2=P["J"][1] / NT2 ** 2) if full else P
    for k, t in enumerate(T_CHECK):
        theta = theta_fun(t)
        ddtheta = _fd2(theta_fun, t)
        _, ddq, rigid = _rigid(p, _profile(6 if full else 4), t)
        tau = (np.diag(P["J"]) + S) @ ddtheta + S.T @ ddq + rigid  # eq. (16), (14) when S = 0
        np.testing.assert_allclose(res["theta_d"][:, k], theta, rtol=1e-6)
        np.testing.assert_allclose(res["tau_d"][:, k], tau, rtol=1e-6)


@pytest.fixture(scope="module")
def ej2(scenario_runs, tmp_path_factory):
    """The session's runs of ej2_tracking and ej2full_tracking, copied into one results folder
    (the comparison report writes its table there)."""
    out = tmp_path_factory.mktemp("ej2")
    return out, {name: scenario_runs.copy(name, out).metrics for name in ("ej2_tracking", "ej2full_tracking")}


def test_open_loop_feedforward_on_the_plant_fmus(ej2):
    _, metrics = ej2
    motion = {(name, v): metrics[name]["variants"][v]["max_tracking_error_motion"]
              for name, v in (("ej2_tracking", "open_loop"), ("ej2full_tracking", "open_loop"),
                              ("ej2full_tracking", "reduced_open_loop"))}
    exact, full, reduced_on_full = motion.values()
    print(f"open loop, max link error over the motion: ej2_tracking {exact:.2e} rad, ej2full_tracking "
          f"{full:.2e} rad, reduced-model feedforward on the full plant {reduced_on_full:.2e} rad")
    assert all(metrics[name]["variants"][v]["T_end"] == 1.5 for name, v in motion)  # the scenarios' T_end
    assert exact <= 1e-4 and full <= 1e-4
    assert reduced_on_full >= 100 * full


def test_pd_with_feedforward_is_robust_to_stiffness_error(ej2):
    _, metrics = ej2
    v = metrics["ej2_tracking"]["variants"]
    with_ff, rigid = v["stiffness_off"]["max_tracking_error"], v["rigid_stiffness_off"]["max_tracking_error"]
    print(f"plant K +10 %: PD + feedforward {with_ff:.2e} rad, PD on the rigid-model command {rigid:.2e} rad")
    assert rigid >= 10 * with_ff
    assert metrics["ej2_tracking"]["max_tracking_error"] < 1e-4


def test_error_from_an_offset_start_decays(ej2):
    out, _ = ej2
    r = read_csv(out / "ej2_tracking" / "offset_start" / "result.csv")
    err = np.abs(tracking_error(r, ["plant.q[1]"], ["feedforward.q_d[1]"])[0])
    assert err[0] == pytest.approx(0.05, abs=1e-12)
    late = err[r["time"] >= 2.0]
    assert np.max(late) < 1e-3 * err[0]
    # the envelope decays: each 0.5 s window's peak below the previous one's
    peaks = [np.max(err[(r["time"] >= a) & (r["time"] < a + 0.5)]) for a in (0.0, 0.5, 1.0, 1.5, 2.0)]
    assert all(b < a for a, b in zip(peaks, peaks[1:]))


def test_rest_to_rest_between_equilibria(scenario_runs):
    metrics, folder = scenario_runs.get("ej2_rest_to_rest")
    r = read_csv(folder / "result.csv")
    scenario = load_scenario("ej2_rest_to_rest")
    q1 = np.array(scenario["planner"]["q1"])
    final_err = np.abs([r["plant.q[1]"][-1] - q1[0], r["plant.q[2]"][-1] - q1[1]])
    final_vel = np.abs([r["plant.dq[1]"][-1], r["plant.dq[2]"][-1]])
    assert np.max(final_err) <= 1e-5 and np.max(final_vel) <= 1e-5
    arm = load_arm("FlexArms.ElasticJoint.TwoLinkPlanar")
    prof = MultiJoint([RestToRest(a, b, 1.2, 4) for a, b in zip(scenario["planner"]["q0"], q1)])
    ends = Inversion(arm).evaluate(prof, [0.0, 1.2])
    table = read_csv(folder / "feedforward.csv")
    after = table["time"] >= 1.2
    for k, q_e in enumerate((np.array(scenario["planner"]["q0"]), q1)):
        _, _, g = two_link_terms(P, q_e, np.zeros(2))  # independent g(q_e)
        np.testing.assert_allclose(ends["tau_d"][:, k], g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ends["theta_d"][:, k], q_e + g / P["K"], rtol=0, atol=1e-12)
    for i in (1, 2):
        np.testing.assert_allclose(table[f"tau_d[{i}]"][after], two_link_terms(P, q1, np.zeros(2))[2][i - 1],
                                   rtol=0, atol=1e-9)
    assert metrics["complete"]


def test_motor_trajectory_task(scenario_runs):
    r = read_csv(scenario_runs.get("ej1_motor_trajectory").folder / "result.csv")
    # the motor follows theta_d; the link follows the planner's forward-integrated q_d
    assert max_tracking_error(r, ["plant.theta"], ["feedforward.theta_d[1]"]) < 1e-4
    assert max_tracking_error(r, ["plant.q"], ["feedforward.q_d[1]"]) < 1e-4


def test_motor_trajectory_planner_against_scipy(tmp_path):
    """q_d from an integration of the link equation typed here; tau_d = J theta_d'' + K (theta_d - q_d)."""
    from scipy.integrate import solve_ivp
    from cosim.planner.elastic_joint_plans import motor_trajectory

    scenario = load_scenario("ej1_motor_trajectory")
    scenario.settings["planner"]["hold_aware"] = False
    table = motor_trajectory(planner_context(scenario))
    M, J, K, mgd = 0.4, 0.2, 100.0, 1.0 * 9.81 * 0.25  # OneLink.mo defaults
    motor = RestToRest(0.0, np.pi / 2, 1.0, 4)
    sol = solve_ivp(lambda t, x: [x[1], (-mgd * np.sin(x[0]) - K * (x[0] - motor(t))) / M], (0, 2.0), [0, 0],
                    method="Radau", rtol=1e-12, atol=1e-13, t_eval=table["time"])
    np.testing.assert_allclose(table["q_d[1]"], sol.y[0], rtol=0, atol=1e-8)
    np.testing.assert_allclose(table["tau_d[1]"], J * motor.derivative(table["time"], 2)
                               + K * (table["theta_d[1]"] - sol.y[0]), rtol=0, atol=1e-6)


def test_state_to_state_profile_meets_its_boundary_states():
    start, end = [0.2, 1.0, -3.0, 0.5], [1.5, -0.5, 2.0, 0.0]
    prof = StateToState(start, end, 1.3)
    for k in range(4):
        assert prof.derivative(0.0, k) == pytest.approx(start[k], abs=1e-10)
        assert prof.derivative(1.3, k) == pytest.approx(end[k], abs=1e-9)
    t = np.linspace(0.2, 1.1, 5)
    np.testing.assert_allclose(prof.derivative(t, 1), (prof(t + 1e-6) - prof(t - 1e-6)) / 2e-6, rtol=1e-6)


def test_bad_input():
    arm = load_arm("FlexArms.ElasticJoint.TwoLinkPlanarFull")
    with pytest.raises(PlannerError) as info:
        Inversion(arm).evaluate(_profile(4), [0.5])
    assert str(info.value) == ("the exact inversion of FlexArms.ElasticJoint.TwoLinkPlanarFull needs q_d up to "
                               "its 6th derivative continuous at both ends: profile smoothness r = 4 < 6")
    with pytest.raises(PlannerError, match="has 2 joints, the profile 1"):
        Inversion(arm, "reduced").evaluate(MultiJoint([RestToRest(0, 1, 1, 4)]), [0.5])
    reduced = load_arm("FlexArms.ElasticJoint.TwoLinkPlanar")
    theta_e, _ = equilibrium(reduced, [0.3, 0.1])
    check_equilibrium(reduced, [0.3, 0.1], theta_e)  # the true equilibrium passes
    with pytest.raises(PlannerError, match="is not an equilibrium of FlexArms.ElasticJoint.TwoLinkPlanar"):
        check_equilibrium(reduced, [0.3, 0.1], theta_e + [0.01, 0.0])
    with pytest.raises(PlannerError, match="not an elastic-joint model"):
        load_arm("FlexArms.FlexibleLink.OneLinkModal")


def test_comparison_table_is_written_and_lists_every_case(ej2, capsys):
    from cosim.reports.elastic_joint import ROWS, main

    out, _ = ej2
    assert main(results=out) == 0
    text = (out / "elastic_joint_comparison.txt").read_text()
    for _, _, label in ROWS:
        assert label in text
    assert "complete model: reduced feedforward (13)-(14), open loop" in capsys.readouterr().out


def test_comparison_table_refuses_metrics_without_the_motion_error(tmp_path):
    """A metrics.json of an older run (no max_tracking_error_motion) is an error naming the file."""
    from cosim.errors import CosimError
    from cosim.reports.elastic_joint import comparison_rows

    folder = tmp_path / "ej2_tracking"
    folder.mkdir()
    (folder / "metrics.json").write_text(json.dumps({"max_tracking_error": 1e-5, "peak_torque": 1.0, "T_end": 1.5}))
    with pytest.raises(CosimError, match=r"ej2_tracking/metrics.json: no max_tracking_error_motion"):
        comparison_rows(tmp_path)


def test_parameter_overrides_reach_every_model_term():
    """M of OneLink is a parameter, g an equation of m, d, g0: both must see the overrides."""
    arm = load_arm("FlexArms.ElasticJoint.OneLink", {"M": 0.8, "m": 2.0, "K": 150.0})
    assert float(arm.M([0.3])) == pytest.approx(0.8, abs=1e-15)
    assert float(arm.g([0.3])) == pytest.approx(2.0 * 9.81 * 0.25 * np.sin(0.3), rel=1e-14)
    assert arm.K[0] == 150.0
