"""Run metrics (docs/design.md) on a synthetic trace whose values are known in closed form."""

import numpy as np
import pytest

from cosim.errors import ScenarioError
from cosim.master.algorithm import RunResult
from cosim.traces.metrics import compute_metrics, max_tracking_error, tracking_error

H = 1e-3


@pytest.fixture(scope="module")
def trace():
    """Ramp 0 -> 1 over [0, 1] s; after it y rings 1 + 0.03 e^{-2 s} cos(10 pi s), s = t - 1;
    deformation sin(4 pi t) of amplitude 1 during the motion, 0.1 after; torque acting until 1.5 s."""
    t = np.round(np.arange(0, 3 + H / 2, H), 12)
    s = np.clip(t - 1, 0, None)
    y_d = np.minimum(t, 1.0)
    y = y_d + np.where(t > 1, ring(s), 0.0)
    d = np.sin(4 * np.pi * t) * np.where(t > 1, 0.1, 1.0)
    tau = np.where(t <= 1.5, 1.0 + t, 0.0)
    names = ["time", "y", "y_d", "d", "tau"]
    data = np.zeros(len(t), dtype=[(n, float) for n in names])
    for n, v in zip(names, (t, y, y_d, d, tau)):
        data[n] = v
    return data


def ring(s):
    """y - 1 after the motion (s = t - 1 > 0)."""
    return 0.03 * np.exp(-2 * s) * np.cos(10 * np.pi * s)


def metrics(data, **spec):
    base = {"y": ["y"], "y_d": ["y_d"], "deformation": ["d"], "torque": ["tau"], "T_end": 1.0}
    return compute_metrics(data, base | spec, RunResult(data, True, None, len(data) - 1, 0.0))


def test_closed_form_values(trace):
    m = metrics(trace)
    first = ring(H)  # the largest excursion: the first sample after the ramp, 0.03 e^-0.002 cos(0.01 pi)
    assert m["overshoot"] == pytest.approx(first, rel=1e-12) and m["max_tracking_error"] == pytest.approx(first, rel=1e-12)
    assert m["peak_torque"] == pytest.approx(2.5, rel=1e-12)
    # last excursion beyond 2 %: the cosine peak at s = 0.2 (0.03 e^-0.4 = 0.0201); the envelope
    # reaches 0.02 at s = ln(1.5) / 2 = 0.2027
    assert 0.2 < m["settling_time"] <= np.log(1.5) / 2 + H
    # p-p after T_end of 0.1 sin over peak 1 during the motion (sampled: within 1e-5)
    assert m["residual_vibration"] == pytest.approx(0.2, abs=1e-5)
    assert m["T_end"] == 1.0


def test_torque_end(trace):
    """T_end = "torque_end": the first sample after the last non-zero torque (1.5 s + one step)."""
    m = metrics(trace, T_end="torque_end")
    assert m["T_end"] == pytest.approx(1.5 + H, abs=1e-12)
    s = np.arange(501, 2001) * H  # samples from T_end on
    assert m["overshoot"] == pytest.approx(max(ring(s).max(), 0.0), rel=1e-9)
    assert 0.03 * np.exp(-2 * 0.6) * 0.99 < m["overshoot"] < 0.03 * np.exp(-2 * 0.58)  # near the peak at s = 0.6


def test_bad_T_end(trace):
    with pytest.raises(ScenarioError, match="T_end = 'later': a time in s or \"torque_end\""):
        metrics(trace, T_end="later")
    with pytest.raises(ScenarioError, match="needs the torque signals"):
        metrics(trace, T_end="torque_end", torque=[])
    with pytest.raises(ScenarioError, match=r"the torque \(y_d\) still acts at the end of the run \(t = 3 s\)"):
        metrics(trace, T_end="torque_end", torque=["y_d"])


def test_a_held_desired_signal_is_compared_on_its_sample_instants():
    # y follows the ramp t exactly; y_d is the ramp held over 2 ms samples (a controller at
    # every = 2). On every 1 ms row the hold would count as an error of 1 ms of ramp.
    t = np.round(np.arange(0, 1 + H / 2, H), 12)
    samples = t[::2]
    data = np.zeros(len(t), dtype=[("time", float), ("y", float), ("ff.y_d", float)])
    data["time"], data["y"] = t, t
    data["ff.y_d"] = samples[np.searchsorted(samples, t + 1e-12, side="right") - 1]
    run = RunResult(data, True, None, len(t) - 1, 0.0)
    spec = {"y": ["y"], "y_d": ["ff.y_d"], "T_end": 1.0}
    every_row = compute_metrics(data, spec, run)
    assert every_row["max_tracking_error"] == pytest.approx(H, rel=1e-9)
    assert every_row["metrics_grid"] == "every row"
    held = compute_metrics(data, spec, run, held_tables={"ff": samples})
    assert held["max_tracking_error"] == 0.0
    assert held["metrics_grid"] == "the 501 sample instants of held table(s) ff (of 1001 rows)"
    other = compute_metrics(data, spec, run, held_tables={"other_table": samples})
    assert other["metrics_grid"] == "every row"


def test_held_samples_off_the_grid_fall_back_to_every_row_and_say_so():
    t = np.round(np.arange(0, 1 + H / 2, H), 12)
    data = np.zeros(len(t), dtype=[("time", float), ("y", float), ("ff.y_d", float)])
    data["time"], data["y"], data["ff.y_d"] = t, t, t
    run = RunResult(data, True, None, len(t) - 1, 0.0)
    off_grid = np.arange(0.0005, 0.9, 0.002)  # between the rows
    m = compute_metrics(data, {"y": ["y"], "y_d": ["ff.y_d"], "T_end": 1.0}, run, held_tables={"ff": off_grid})
    assert m["metrics_grid"] == "every row (the samples of held table 'ff' do not fall on the recorded rows)"


def test_motion_window_and_tracking_error_functions(trace):
    """max_tracking_error_motion: max |y - y_d| over t <= T_end. The trace tracks exactly during the
    ramp, so it is 0 at T_end = 1 and ring(0.25) at T_end = 1.25 (the cosine is 0 at s = 0.05,
    0.15 ...: the largest excursion on [1, 1.25] is the first sample after the ramp)."""
    assert metrics(trace)["max_tracking_error_motion"] == 0.0
    late = metrics(trace, T_end=1.25)["max_tracking_error_motion"]
    assert late == pytest.approx(ring(H), rel=1e-12)
    s = np.arange(1, 51) * H  # [1.001, 1.05]: the ring decays from ring(H) to ring(0.05) = 0
    assert max_tracking_error(trace, ["y"], ["y_d"], until=1.05) == pytest.approx(np.max(np.abs(ring(s))), rel=1e-12)
    # a closed form as y_d: y against the ramp min(t, 1) typed here
    ramp = np.minimum(trace["time"], 1.0)
    np.testing.assert_allclose(tracking_error(trace, ["y"], [ramp])[0],
                               np.where(trace["time"] > 1, ring(np.clip(trace["time"] - 1, 0, None)), 0.0),
                               rtol=0, atol=1e-15)
    with pytest.raises(ScenarioError, match="y has 1 signals but y_d has 2"):
        tracking_error(trace, ["y"], ["y_d", "y_d"])
