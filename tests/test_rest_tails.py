"""Exact rest transfers at the edges of the stable-inversion window (cosim.planner.rest_tails),
checked against scipy solutions of the direct model M q'' + D q' + K q = B tau written here."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.signal import lsim

from cosim.errors import PlannerError, ScenarioError
from cosim.fmus import fmu_path
from cosim.planner.kwon_book import AccelerationProfile, arm_matrices, inverse_trajectories
from cosim.planner.rest_tails import (_least_squares_with_constraints, _second_differences, default_duration,
                                      state_space, transfer_torque, with_rest_tails)
from cosim.runner import run_scenario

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
    new, acting = with_rest_tails(res, span, kb2["M"], kb2["D"], kb2["K"], kb2["B"], duration)
    return res, span, duration, new, acting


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


def test_second_differences_and_constrained_solve():
    """The objective rows are np.diff(., 2) of the whole sequence; the banded + Schur solve equals
    a dense KKT solve (random problem, 40 unknowns, 6 constraints)."""
    rng = np.random.default_rng(3)
    n, edges = 41, (0.3, -0.2, 0.5, 0.1)
    x = rng.standard_normal(n - 1)
    D, d = _second_differences(n, edges)
    full = np.concatenate([edges[:2], x, edges[2:]])
    np.testing.assert_allclose(D @ x - d, np.diff(full, 2), atol=1e-14)
    A, b = rng.standard_normal((6, n - 1)), rng.standard_normal(6)
    H = (D.T @ D).toarray()
    kkt = np.block([[H, A.T], [A, np.zeros((6, 6))]])
    dense = np.linalg.solve(kkt, np.concatenate([D.T @ d, b]))[:n - 1]
    np.testing.assert_allclose(_least_squares_with_constraints(D, d, A, b), dense, rtol=1e-9, atol=1e-12)


def test_tails_leave_the_model_at_rest(kb2, tails):
    """The inverse model driven by the torque with rest tails (scipy lsim, exact for a torque
    linear between samples) follows the returned states to rounding (16 000 steps: 1e-10 of their
    scale) and is at rest after the tail; the acting span is that of the non-zero torque."""
    res, span, duration, new, acting = tails
    t, tau = new.time, new.tau
    nonzero = np.flatnonzero(tau != 0)
    assert acting == (t[nonzero[0] - 1], t[nonzero[-1] + 1])
    assert acting[0] == pytest.approx(span[0] - duration, abs=H / 2)
    assert acting[1] == pytest.approx(span[1] + duration, abs=H / 2)
    n = len(kb2["B"])
    A, b = state_space(kb2["M"], kb2["D"], kb2["K"], kb2["B"])
    _, _, x = lsim((A, b[:, None], np.eye(2 * n), np.zeros((2 * n, 1))), tau, t - t[0], interp=True)
    for sim, ours in ((x[:, :n].T, new.q), (x[:, n:].T, new.dq)):
        scale = np.abs(ours[1:]).max()
        assert np.abs(sim - ours).max() < 1e-10 * scale
        after = t >= acting[1]
        assert np.abs(sim[1:, after]).max() < 1e-10 * scale
    assert np.abs(x[t >= acting[1], 0] - MOVE_KB).max() < 1e-10 * MOVE_KB
    before = t <= acting[0]
    assert np.all(new.q[:, before] == 0) and np.all(new.dq[:, before] == 0)
    # inside the window the states are the inversion's (12) up to the O(h^2) of the interpolation
    inside = (t >= span[0]) & (t <= span[1])
    assert np.abs(new.q[:, inside] - res.q[:, inside]).max() < 1e-5 * np.abs(res.q[1:]).max()


def test_tails_are_smooth_and_small(tails):
    """The tails continue the window's torque without a step or a kink and stay at the size of
    the cut: below 0.6 % of the peak (the cut is 0.5 %); steps and second differences, the joins
    included, no larger than those inside the window."""
    res, span, duration, new, acting = tails
    peak = np.abs(res.tau).max()
    t = new.time
    inside = (t >= span[0]) & (t <= span[1])
    tail = (t >= acting[0]) & (t <= acting[1]) & ~inside
    assert np.abs(new.tau[tail]).max() < 0.006 * peak
    for order in (1, 2):
        window = np.abs(np.diff(new.tau[inside], order)).max()
        assert np.abs(np.diff(new.tau, order)).max() <= window * (1 + 1e-12), order
    for i in np.flatnonzero(np.diff(inside.astype(int))):  # the two joins: second differences there
        assert np.abs(np.diff(new.tau[i - 3:i + 4], 2)).max() <= np.abs(np.diff(new.tau[inside], 2)).max()
    cut = np.where(inside, res.tau, 0.0)
    tail_steps = np.abs(np.diff(new.tau))[tail[1:] & tail[:-1]]
    assert np.abs(np.diff(cut)).max() > 0.004 * peak > 4 * tail_steps.max()  # the step removed


def test_bad_inputs_of_the_rest_tails(kb2, tails, tmp_path):
    res, span, duration, _, _ = tails
    with pytest.raises(PlannerError, match="do not fit in the inversion grid"):
        with_rest_tails(res, span, kb2["M"], kb2["D"], kb2["K"], kb2["B"], 1.0)
    args = state_space(kb2["M"], kb2["D"], kb2["K"], kb2["B"])
    with pytest.raises(PlannerError, match="cannot move the 6 states"):
        transfer_torque(*args, 1e-3, 5, np.zeros(6), np.ones(6), (0, 0, 0, 0))
    # two flexible modes at one frequency with the same input: the torque cannot set them apart
    twin = state_space(np.eye(3), np.zeros((3, 3)), np.diag([0.0, 100.0, 100.0]), np.ones(3))
    with pytest.raises(PlannerError, match="misses the state"):
        transfer_torque(*twin, 1e-3, 200, np.array([0, 1e-3, 0, 0, 0, 0]), np.zeros(6), (0, 0, 0, 0))
    K = kb2["K"] + np.diag([1.0, 0, 0])
    with pytest.raises(PlannerError, match="no rigid-body mode"):
        with_rest_tails(res, span, kb2["M"], kb2["D"], K, kb2["B"], duration)
    with pytest.raises(ScenarioError, match=r"\[planner\] tails = 'smooth': must be one of truncate, rest"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.tails": "smooth"})
    with pytest.raises(PlannerError, match="and the rest tail"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides={"planner.tails": "rest"})
    rest = {"planner.tails": "rest", "planner.t0": 0.3}
    for value, message in ((-0.1, "tail_duration = -0.1: must be > 0"),  # the scenario schema's checks
                           (float("inf"), "tail_duration = inf: must be a finite number"),
                           ("0.1s", "tail_duration = '0.1s': must be a finite number, not a string"),
                           (1e-4, "1.5 inversion steps .* lengthen it or raise \\[planner\\] oversampling")):
        with pytest.raises(PlannerError if value == 1e-4 else ScenarioError, match=message):
            run_scenario("kb_inverse_open_loop", results=tmp_path, overrides=rest | {"planner.tail_duration": value})
    with pytest.raises(PlannerError, match="window too short"):
        run_scenario("kb_inverse_open_loop", results=tmp_path, overrides=rest | {"planner.window": [0.02, 0.02]})
