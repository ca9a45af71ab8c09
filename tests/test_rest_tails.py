"""Exact rest transfers at the edges of the stable-inversion window (cosim.planner.rest_tails),
checked against scipy solutions of the direct model M q'' + D q' + K q = B tau written here."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.signal import lsim

from cosim.errors import PlannerError
from cosim.planner.kwon_book import AccelerationProfile, arm_matrices, inverse_trajectories
from cosim.planner.rest_tails import default_duration, transfer_torque, with_rest_tails, state_space
from cosim.runner import fmu_path, run_scenario

MOVE_KB = 40 / 47
H = 1e-4


@pytest.fixture(scope="module")
def kb2():
    return arm_matrices(fmu_path({"model": "FlexArms.Examples.KwonBookArm2"}))


@pytest.fixture(scope="module")
def tails(kb2):
    profile = AccelerationProfile(MOVE_KB, 0.8, 0.2)
    duration = default_duration(kb2["K"], kb2["M"])
    res, span, _ = inverse_trajectories(kb2, profile, H, extend=duration + 0.01)
    return res, span, duration, with_rest_tails(res, span, kb2["M"], kb2["D"], kb2["K"], kb2["B"], duration)


def direct_ode(arm, t, tau, x0):
    """State at t[-1] of the direct model from x0, torque linear between samples: DOP853 per
    sample interval (the torque is smooth inside each), rtol 1e-12."""
    A, b = state_space(arm["M"], arm["D"], arm["K"], arm["B"])
    x = np.asarray(x0, float)
    for k in range(len(t) - 1):
        slope = (tau[k + 1] - tau[k]) / (t[k + 1] - t[k])
        rhs = lambda s, z, k=k, slope=slope: A @ z + b * (tau[k] + slope * (s - t[k]))
        x = solve_ivp(rhs, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    return x


def test_default_duration_is_the_slowest_period(kb2):
    w2 = eigh(kb2["K"], kb2["M"], eigvals_only=True)
    assert default_duration(kb2["K"], kb2["M"]) == pytest.approx(2 * np.pi / np.sqrt(w2[w2 > 1].min()), rel=1e-10)
    assert 1 / default_duration(kb2["K"], kb2["M"]) == pytest.approx(6.6321, abs=1e-4)  # model docs


def test_transfer_reaches_the_state(kb2):
    """From a state of 1e-3-sized deflections to rest in 0.19 s: the ODE ends there to 1e-9 of
    the start state (the KKT solve is exact up to rounding; DOP853's own error is ~1e-12)."""
    rng = np.random.default_rng(7)
    x0 = 1e-3 * rng.standard_normal(6)
    x0[0] = 0.5
    x1 = np.zeros(6)
    x1[0] = 0.5
    n, h = 190, 1e-3
    tau = transfer_torque(*state_space(kb2["M"], kb2["D"], kb2["K"], kb2["B"]), h, n, x0, x1, (0.01, 0.02, 0.0, 0.0))
    assert tau[0] == 0.02 and tau[-1] == 0.0
    x_end = direct_ode(kb2, np.arange(n + 1) * h, tau, x0)
    assert np.abs(x_end - x1).max() < 1e-9 * np.abs(x0[1:]).max()


def test_tails_leave_the_model_at_rest(kb2, tails):
    """The inverse model driven by the torque with rest tails (scipy lsim, exact for a torque
    linear between samples) follows the returned states (to 1e-5: inside the window they are the
    inversion's (12), which differ by the O(h^2) of interpolating the torque linearly) and is at
    rest after the tail to 1e-9 (rounding of the KKT solve and of 16 000 lsim steps)."""
    res, span, duration, new = tails
    t, tau = new.time, new.tau
    acting = np.flatnonzero(tau != 0)
    assert t[acting[0]] == pytest.approx(span[0] - duration, abs=1.5 * H)
    assert t[acting[-1]] == pytest.approx(span[1] + duration, abs=1.5 * H)
    n = len(kb2["B"])
    A, b = state_space(kb2["M"], kb2["D"], kb2["K"], kb2["B"])
    _, _, x = lsim((A, b[:, None], np.eye(2 * n), np.zeros((2 * n, 1))), tau, t - t[0], interp=True)
    scale = np.abs(new.q[1:]).max()
    assert np.abs(x[:, :n].T - new.q).max() < 1e-5 * scale
    after = t > span[1] + duration
    assert np.abs(x[after, 1:n]).max() < 1e-9 * scale and np.abs(x[after, n:]).max() < 1e-9 * scale * 50
    assert np.abs(x[after, 0] - MOVE_KB).max() < 1e-9 * MOVE_KB
    before = t < span[0] - duration
    assert np.all(new.q[:, before] == 0) and np.all(new.dq[:, before] == 0)


def test_tails_are_smooth_and_small(tails):
    """The tails continue the window's torque without a step and stay at the size of the cut:
    below 0.6 % of the peak (the cut is 0.5 %), steps between samples below those of the motion."""
    res, span, duration, new = tails
    peak = np.abs(res.tau).max()
    inside = (new.time >= span[0]) & (new.time <= span[1])
    tail = (new.tau != 0) & ~inside
    assert np.abs(new.tau[tail]).max() < 0.006 * peak
    steps = np.abs(np.diff(new.tau))
    assert steps.max() <= np.abs(np.diff(new.tau[inside])).max() * (1 + 1e-12)
    cut = np.where(inside, res.tau, 0.0)
    assert np.abs(np.diff(cut)).max() > 0.004 * peak > 4 * steps[~inside[1:]].max()  # the step it removes


def test_bad_inputs_of_the_rest_tails(kb2, tails, tmp_path):
    res, span, duration, _ = tails
    with pytest.raises(PlannerError, match="do not fit in the inversion grid"):
        with_rest_tails(res, span, kb2["M"], kb2["D"], kb2["K"], kb2["B"], 1.0)
    args = state_space(kb2["M"], kb2["D"], kb2["K"], kb2["B"])
    with pytest.raises(PlannerError, match="cannot move the 6 states"):
        transfer_torque(*args, 1e-3, 5, np.zeros(6), np.ones(6), (0, 0, 0, 0))
    K = kb2["K"] + np.diag([1.0, 0, 0])
    with pytest.raises(PlannerError, match="no rigid-body mode"):
        with_rest_tails(res, span, kb2["M"], kb2["D"], K, kb2["B"], duration)
    with pytest.raises(PlannerError, match="tails = 'smooth'"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.tails": "smooth"})
    with pytest.raises(PlannerError, match="and the rest tail"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.tails": "rest"})
    with pytest.raises(PlannerError, match="tail_duration = -0.1"):
        run_scenario("kb_inverse_open_loop", results=tmp_path,
                     overrides={"planner.tails": "rest", "planner.tail_duration": -0.1})
