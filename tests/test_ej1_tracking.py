"""ej1_tracking: the co-simulated closed loop against a monolithic scipy simulation written here,
the tracking numbers, and the regression comparison catching a 5 % change of Kp."""

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.runner import REFERENCES, compare_scenario, run_scenario
from cosim.traces.io import read_csv

from test_accuracy import one_link_rhs

PLANT = dict(M=0.4, J=0.2, K=100.0, D=0.0, m=1.0, d=0.25, g0=9.81)  # OneLink.mo defaults, D as in the scenario
KP, KD = 400.0, 40.0  # ej1_tracking.toml


def monolithic(table, stop, h, kp=KP, kd=KD, delay=0):
    """Plant ODE with the PD sampled every h and held (ZOH); ``delay`` samples of control delay."""
    n = int(round(stop / h))
    x = np.zeros((n + 1, 4))
    taus = []
    for k in range(n):
        tau = (table["tau_d[1]"][k] + kp * (table["theta_d[1]"][k] - x[k, 1])
               + kd * (table["dtheta_d[1]"][k] - x[k, 3]))
        taus.append(tau)
        applied = taus[max(k - delay, 0)]
        sol = solve_ivp(lambda t, s: one_link_rhs(t, s, applied, **PLANT), (k * h, (k + 1) * h), x[k],
                        method="DOP853", rtol=1e-11, atol=1e-12)
        x[k + 1] = sol.y[:, -1]
    return x


@pytest.fixture()
def ej1(scenario_runs):
    """The session's run of ej1_tracking: (results folder, read only; metrics)."""
    metrics, folder = scenario_runs.get("ej1_tracking")
    return folder, metrics


def test_cosimulation_matches_monolithic_scipy(ej1):
    folder, _ = ej1
    result, table = read_csv(folder / "result.csv"), read_csv(folder / "feedforward.csv")
    np.testing.assert_allclose(result["time"], np.arange(1501) * 1e-3, rtol=0, atol=1e-12)
    x = monolithic(table, 1.5, 1e-3)
    err = np.max(np.abs(result["plant.q"] - x[:, 0]))
    print(f"ej1_tracking: co-simulation vs monolithic scipy, max |q error| = {err:.3e} rad")
    assert err <= 1e-6


def test_feedforward_tracks_and_pd_alone_does_not(ej1):
    folder, metrics = ej1
    saved = json.loads((folder / "metrics.json").read_text())
    assert saved["max_tracking_error"] == metrics["max_tracking_error"]
    with_ff = saved["max_tracking_error"]
    without = saved["variants"]["no_feedforward"]["max_tracking_error"]
    print(f"ej1_tracking: max link error {with_ff:.3e} rad with feedforward, {without:.3e} rad without "
          f"(ratio {without / with_ff:.0f})")
    assert with_ff < 1e-4
    assert without >= 100 * with_ff
    for key in ("max_tracking_error", "rms_tracking_error", "overshoot", "residual_vibration",
                "settling_time", "peak_torque", "wall_time_s", "steps", "complete"):
        assert key in saved
    assert saved["complete"] is True and saved["steps"] == 1500
    # the gravity torque that holds the link at 90 deg: m g0 d
    assert saved["peak_torque"] > PLANT["m"] * PLANT["g0"] * PLANT["d"]


def test_compare_passes_unperturbed_and_fails_with_kp_off_by_5_percent(scenario_runs, tmp_path):
    reference = REFERENCES / "ej1_tracking.csv"
    before = reference.read_bytes()
    nominal = scenario_runs.copy("ej1_tracking", tmp_path / "nominal").folder  # compare writes compare.png
    passed, _ = compare_scenario("ej1_tracking", results=nominal.parent)
    assert passed
    run_scenario("ej1_tracking", results=tmp_path, overrides={"components.controller.parameters.Kp": KP * 1.05})
    passed, reports = compare_scenario("ej1_tracking", results=tmp_path)
    assert not passed
    assert (tmp_path / "ej1_tracking" / "compare.png").stat().st_size > 0
    # neither a run nor a comparison writes the reference
    assert reference.read_bytes() == before


def test_jacobi_equals_monolithic_with_one_sample_delay(tmp_path):
    run_scenario("ej1_tracking", results=tmp_path, overrides={"simulation.algorithm": "jacobi"})
    folder = tmp_path / "ej1_tracking"
    result, table = read_csv(folder / "result.csv"), read_csv(folder / "feedforward.csv")
    x = monolithic(table, 1.5, 1e-3, delay=1)
    assert np.max(np.abs(result["plant.q"] - x[:, 0])) <= 1e-6


def test_model_exchange_plant_matches_cosimulation_plant(ej1, tmp_path):
    folder, _ = ej1
    run_scenario("ej1_tracking", results=tmp_path,
                 overrides={"components.plant.kind": "me", "components.plant.tolerance": 1e-10,
                            "variants": {}})
    me = read_csv(tmp_path / "ej1_tracking" / "result.csv")
    cs = read_csv(folder / "result.csv")
    assert np.max(np.abs(me["plant.q"] - cs["plant.q"])) <= 1e-6


def test_multi_rate_tracking_error_is_measured_on_the_controller_samples(tmp_path):
    # Controller and table at 2 ms: q_d is held for two 1 ms rows. Compared at every row the
    # hold alone would count 3.9e-3 rad (q' x 1 ms); on the 2 ms samples the error is the
    # sampled loop's own, the same order as the 1 ms run's 3.6e-6 rad.
    metrics = run_scenario("ej1_tracking", results=tmp_path,
                           overrides={"components.controller.every": 2, "variants": {}})
    assert metrics["metrics_grid"] == "the 751 sample instants of held table(s) feedforward (of 1501 rows)"
    assert metrics["max_tracking_error"] < 3e-5
