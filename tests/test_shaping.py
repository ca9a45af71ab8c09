"""Input shaping: ZV, ZVD and EI against the closed-form residual vibration of one undamped mode,
first from the impulse sequences, then on a one-mode FMU through the master and the run metrics."""

import numpy as np
import pytest

from cosim.errors import PlannerError
from cosim.planner.shaping import convolve, design, ei, residual_vibration, zv, zvd
from cosim.runner import run_scenario

OMEGA = 2 * np.pi  # the design frequency: impulses at 0, 0.5 s, 1 s, on the 1 ms grid

# closed forms at r = omega / omega_design, undamped mode (Singer and Seering 1990; EI: V_tol = 5 %)
CLOSED = {"zv": lambda r: abs(np.cos(np.pi * r / 2)), "zvd": lambda r: np.cos(np.pi * r / 2) ** 2,
          "ei": lambda r: abs(1.05 / 2 * np.cos(np.pi * r) + 0.95 / 2)}
# the issue's numbers (percent, two decimals) at +-10 % and +-20 % frequency error
ISSUE = {"zv": {0.1: 15.64, 0.2: 30.90}, "zvd": {0.1: 2.45, 0.2: 9.55}, "ei": {0.1: 2.43, 0.2: 5.03}}


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("error", [-0.2, -0.1, 0.1, 0.2])
def test_impulse_sequence_matches_closed_form(kind, error):
    shaper = design(kind, [(OMEGA, 0.0)])
    v = residual_vibration(shaper, OMEGA * (1 + error))
    assert v == pytest.approx(CLOSED[kind](1 + error), abs=1e-6)
    # the issue's values are the closed forms rounded to 0.01 %
    assert 100 * v == pytest.approx(ISSUE[kind][abs(error)], abs=0.005 + 1e-9)


def test_nominal_vibration_and_sums():
    for make in (zv, zvd):
        for zeta in (0.0, 0.05, 0.2):
            s = make(OMEGA, zeta)
            assert s.amplitudes.sum() == pytest.approx(1.0, abs=1e-15)
            assert residual_vibration(s, OMEGA, zeta) < 1e-12
    assert zv(OMEGA).duration == pytest.approx(0.5, abs=1e-15)
    assert zvd(OMEGA).duration == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.15])
def test_ei_conditions_damped(zeta):
    s = ei(OMEGA, zeta, 0.05)
    assert s.amplitudes.sum() == pytest.approx(1.0, abs=1e-12)
    assert residual_vibration(s, OMEGA, zeta) == pytest.approx(0.05, abs=1e-8)
    w = OMEGA * np.linspace(0.98, 1.02, 41)
    v = residual_vibration(s, w, zeta)
    assert np.argmax(v) == 20  # a local maximum at the design frequency
    grid = OMEGA * np.linspace(0.5, 1.5, 20001)
    assert np.sum(residual_vibration(s, grid, zeta) < 1e-3) > 0  # it vanishes either side
    assert residual_vibration(s, grid[grid < OMEGA], zeta).min() < 1e-3
    assert residual_vibration(s, grid[grid > OMEGA], zeta).min() < 1e-3


def test_several_modes_by_convolution():
    s = convolve(zvd(OMEGA), zv(3.3 * OMEGA, 0.02))
    assert len(s.times) == 6 and s.amplitudes.sum() == pytest.approx(1.0, abs=1e-15)
    assert s.duration == pytest.approx(zvd(OMEGA).duration + zv(3.3 * OMEGA, 0.02).duration, abs=1e-15)
    assert residual_vibration(s, OMEGA) < 1e-12
    assert residual_vibration(s, 3.3 * OMEGA, 0.02) < 1e-12
    # coinciding impulses merge: ZV * ZV of the same mode is ZVD
    merged = convolve(zv(OMEGA), zv(OMEGA))
    np.testing.assert_allclose(merged.amplitudes, zvd(OMEGA).amplitudes, atol=1e-15)


def test_bad_shaper_input():
    with pytest.raises(PlannerError, match="shaper = 'zz'"):
        design("zz", [(OMEGA, 0.0)])
    with pytest.raises(PlannerError, match="damping ratio"):
        zv(OMEGA, 1.0)
    with pytest.raises(PlannerError, match="frequency"):
        zvd(-1.0)


def _expected_metric(shaper, omega, t, t_end):
    """The metric on the exact response d = x - u = -sum A_i cos(omega (t - t_i)) (t >= t_i)."""
    d = -sum(a * np.cos(omega * (t - ti)) * (t >= ti - 1e-12) for ti, a in zip(shaper.times, shaper.amplitudes))
    during, after = t <= t_end + 1e-12, t >= t_end - 1e-12
    peak = np.max(np.abs(d[during]))
    return np.ptp(d[after]) / peak, peak


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
def test_shapers_on_one_mode_fmu(kind, one_mode_scenario, tmp_path):
    shaper = design(kind, [(OMEGA, 0.0)])
    scenario = one_mode_scenario(kind, t_end=shaper.duration)
    t = np.arange(3001) * 1e-3
    for error in (-0.2, -0.1, 0.1, 0.2):
        omega = OMEGA * (1 + error)
        # the planner shapes for the nominal omega; the plant runs with the wrong one
        metrics = run_scenario(str(scenario), results=tmp_path, model_error={"components.plant.parameters.omega": omega})
        expected, peak = _expected_metric(shaper, omega, t, shaper.duration)
        assert metrics["complete"]
        assert metrics["residual_vibration"] == pytest.approx(expected, rel=1e-3)
        # ptp after the move = 2 V: the closed form, through the FMU, the master and the metric
        v = metrics["residual_vibration"] * peak / 2
        assert v == pytest.approx(CLOSED[kind](1 + error), abs=1e-3)


def test_comparison_table_says_where_the_paper_loses():
    from cosim.reports.shaping import POINTS, format_table, losses

    rows = []
    for f in POINTS:
        err = abs(f - 1)
        for method, v in (("paper", 2 * err), ("zv", 0.05 + err / 4), ("zvd", 0.3), ("ei", 0.1)):
            rows.append({"method": method, "stiffness": f, "residual_vibration": v, "max_tracking_error": 0.01,
                         "move_time": 2.0, "complete": not (method == "ei" and f == 1.2)})
    lost = losses(rows, "paper")
    # paper 0.2 at +-10 %: ZV 0.075 and EI 0.1 are below; at +-20 % (0.4): all three (EI failed at +20 %)
    assert lost == {0.8: ["ZV", "ZVD", "EI"], 0.9: ["ZV", "EI"], 1.1: ["ZV", "EI"], 1.2: ["ZV", "ZVD"]}
    text = format_table("arm", rows, "paper")
    assert "| ei | residual vibration (-) | 0.1 | 0.1 | 0.1 | 0.1 | failed |" in text
    assert "+20 % (ZV, ZVD)" in text and "+0 %" not in text.split("shaper at:")[1]


def test_unknown_planner_key_is_refused(one_mode_scenario, tmp_path):
    from cosim.errors import ScenarioError

    path = one_mode_scenario()
    with pytest.raises(ScenarioError, match="shapr"):
        run_scenario(str(path), results=tmp_path, overrides={"planner.shapr": "zvd"})
