"""Exact rest at the edges of a truncated stable-inversion window.

The stable inverse of a non-minimum-phase output has infinite support: the anticausal part starts
before the motion, the causal part ends after it. Kwon and Book's 0.5 % rule cuts both where
|tau| falls below 0.5 % of its peak; the cut is a torque step of that size and leaves the model's
state away from rest at the window edges, so the arm keeps vibrating after the torque stops (and
the tip misses its target by the same order).

Here each cut is replaced by a short transfer of the same linear model x' = A x + b tau,
x = (q, q'): from rest at the initial output to the inverse's state at the window start, and from
its state at the window end to rest at the final output, each over ``duration`` seconds. Among the
torques that reach the state exactly (in the exact first-order-hold discretization of the grid),
the transfer takes the smoothest one: it starts (or ends) at the window's edge torque and ends (or
starts) at zero, and minimizes the sum of squared second differences, those across the join with
the window and with the zero torque outside included (so it continues their slopes, in the
least-squares sense). This equality-constrained least-squares problem is solved through a banded
Cholesky factorization of the pentadiagonal normal matrix and a Schur system of the state size.

The states returned are those the model follows under the returned torque samples (linear between
them), inside the window too: they differ from the inversion's own states (12) by the O(h^2) of
that interpolation (4.5e-6 of their scale on the Kwon-Book grid).

A transfer shorter than about half the slowest flexible period needs torques far above the cut
(at 0.05 s on the Kwon-Book arm, 13 % of the peak instead of 0.5 %); the default is one period.
"""

import numpy as np
from scipy import sparse
from scipy.linalg import expm, solveh_banded

from cosim.errors import PlannerError
from cosim.planner.stable_inversion import InversionResult

__all__ = ["state_space", "foh_discretization", "transfer_torque", "with_rest_tails", "default_duration"]


def state_space(M, D, K, B):
    """First-order form of M q'' + D q' + K q = B tau.

    Returns
    -------
    A : array (2 n, 2 n)
    b : array (2 n,)
        x' = A x + b tau with x = (q, q').
    """
    M, D, K = (np.atleast_2d(np.asarray(X, float)) for X in (M, D, K))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
    return A, np.concatenate([np.zeros(n), Minv @ np.asarray(B, float).ravel()])


def foh_discretization(A, b, h):
    """Exact discretization of x' = A x + b tau for a torque linear over each step of h.

    Returns
    -------
    Ad : array (m, m)
    g0, g1 : arrays (m,)
        x_{k+1} = Ad x_k + g0 tau_k + g1 tau_{k+1}.
    """
    m = A.shape[0]
    big = np.zeros((m + 2, m + 2))
    big[:m, :m], big[:m, m], big[m, m + 1] = A * h, b * h, 1.0
    E = expm(big)
    return E[:m, :m], E[:m, m] - E[:m, m + 1], E[:m, m + 1]


def _response(Ad, g0, g1, n_steps):
    """P = Ad^n and R with x_n = P x_0 + R @ tau (tau_0..tau_n)."""
    m = Ad.shape[0]
    R, P = np.zeros((m, n_steps + 1)), np.eye(m)
    for k in range(n_steps - 1, -1, -1):
        R[:, k] += P @ g0
        R[:, k + 1] += P @ g1
        P = Ad @ P
    return P, R


def _second_differences(n_steps, edges):
    """D (sparse), d with D @ tau_free - d = the second differences of the sequence
    (tau_-1, tau_0, tau_1..tau_{n-1} (free), tau_n, tau_n+1), each centred on tau_0..tau_n."""
    before, first, last, after = edges
    full = np.concatenate([[before, first], np.zeros(n_steps - 1), [last, after]])  # free: 2..n
    rows, cols, vals = [], [], []
    d = np.zeros(n_steps + 1)
    for row in range(n_steps + 1):              # centred on full[row + 1]
        for offset, weight in ((0, 1.0), (1, -2.0), (2, 1.0)):
            j = row + offset
            if 2 <= j <= n_steps:
                rows.append(row), cols.append(j - 2), vals.append(weight)
            else:
                d[row] -= weight * full[j]
    return sparse.csr_matrix((vals, (rows, cols)), shape=(n_steps + 1, n_steps - 1)), d


def _least_squares_with_constraints(D, d, A_eq, b_eq):
    """argmin |D x - d|^2 subject to A_eq x = b_eq, for a banded D^T D (pentadiagonal here):
    x = y - Z lam with (D^T D) [y, Z] = [D^T d, A_eq^T] by a banded Cholesky solve and the small
    Schur system (A_eq Z) lam = A_eq y - b_eq: O(n m) instead of a dense KKT solve's O(n^3)."""
    H = (D.T @ D).tocsr()
    bands = np.zeros((3, H.shape[0]))
    for k in range(3):
        bands[2 - k, k:] = H.diagonal(k)
    Y = solveh_banded(bands, np.column_stack([D.T @ d, A_eq.T]))
    y, Z = Y[:, 0], Y[:, 1:]
    lam = np.linalg.solve(A_eq @ Z, A_eq @ y - b_eq)
    return y - Z @ lam


def transfer_torque(A, b, h, n_steps, x_from, x_to, edges):
    """Smoothest torque samples tau_0..tau_n taking x_from to x_to in n steps of h.

    Parameters
    ----------
    A, b : arrays
        The linear model x' = A x + b tau (m states).
    h : float
        Grid step (the torque is linear between samples).
    n_steps : int
        Number of steps of the transfer (at least m + 2).
    x_from, x_to : arrays
        States at sample 0 and sample n.
    edges : tuple of 4 floats
        (tau_-1, tau_0, tau_n, tau_n+1): tau_0 and tau_n are the transfer's end values (fixed);
        the outer two are the neighbouring samples outside it, which enter the second
        differences at the ends (the transfer continues their slope, in the least-squares sense).

    Returns
    -------
    array (n_steps + 1,)

    Raises
    ------
    PlannerError
        Too few steps for the states, or a model the torque does not control (the state cannot
        be reached).
    """
    m = A.shape[0]
    if n_steps < m + 2:
        raise PlannerError(f"rest tails: {n_steps} steps of {h:.3g} s cannot move the {m} states of the "
                           f"model (at least m + 2 = {m + 2}); lengthen the tail or refine the grid")
    P, R = _response(*foh_discretization(A, b, h), n_steps)
    fixed = np.zeros(n_steps + 1)
    fixed[0], fixed[-1] = edges[1], edges[2]
    A_eq, b_eq = R[:, 1:-1], np.asarray(x_to, float) - P @ np.asarray(x_from, float) - R @ fixed
    scale = np.linalg.norm(A_eq, axis=1)
    if np.any(scale == 0):
        raise PlannerError("rest tails: the torque does not reach every state (uncontrollable model)")
    A_eq, b_eq = A_eq / scale[:, None], b_eq / scale
    try:
        free = _least_squares_with_constraints(*_second_differences(n_steps, edges), A_eq, b_eq)
    except np.linalg.LinAlgError:
        free = np.full(n_steps - 1, np.nan)
    miss = np.linalg.norm(A_eq @ free - b_eq)
    if not np.isfinite(miss) or miss > 1e-6 * (np.linalg.norm(b_eq) + np.linalg.norm(free)):
        raise PlannerError(f"rest tails: the transfer misses the state (residual {miss:.3g}): the torque "
                           "does not control every state of the model (e.g. two modes at one frequency)")
    return np.concatenate([[edges[1]], free, [edges[2]]])


def _rest_state(K, y):
    """State at rest with output q[0] = y: q = y v with K v = 0, v[0] = 1 (the rigid mode)."""
    K = np.atleast_2d(K)
    v = np.linalg.svd(K)[2][-1]
    if np.linalg.norm(K @ v) > 1e-9 * (np.linalg.norm(K) + 1.0) or abs(v[0]) < 1e-12:
        raise PlannerError("rest tails: the model has no rigid-body mode through the output (K v = 0, v[0] != 0)")
    return np.concatenate([y * v / v[0], np.zeros(len(v))])


def _simulate(A, b, h, x0, tau):
    """States at every sample of tau (exact for a torque linear between samples)."""
    Ad, g0, g1 = foh_discretization(A, b, h)
    x = np.empty((len(tau), len(x0)))
    x[0] = x0
    for k in range(len(tau) - 1):
        x[k + 1] = Ad @ x[k] + g0 * tau[k] + g1 * tau[k + 1]
    return x


def default_duration(K, M):
    """The default tail length: one period 2 pi / omega_1 of the slowest flexible mode of (M, K)
    (omega^2: the non-zero eigenvalues of M^-1 K), in s."""
    w2 = np.linalg.eigvals(np.linalg.solve(np.atleast_2d(M), np.atleast_2d(K))).real
    flexible = w2[w2 > 1e-9 * max(w2.max(), 1.0)]
    if flexible.size == 0:
        raise PlannerError("rest tails: the model has no flexible mode")
    return 2 * np.pi / np.sqrt(flexible.min())


def with_rest_tails(result, span, M, D, K, B, duration):
    """The inversion ``result`` cut to ``span`` with exact rest transfers before and after it.

    Parameters
    ----------
    result : InversionResult
        Untruncated inversion on a uniform grid of step h with at least round(duration / h) + 2
        samples before and after ``span``.
    span : (t_s, t_e)
        The window of the truncation rule.
    M, D, K, B : arrays
        The model that was inverted.
    duration : float
        Length of each transfer (s), rounded to whole steps.

    Returns
    -------
    tails : InversionResult
        On the same grid: the torque is zero outside the acting span, the states are those the
        model follows under it from rest (exactly at rest outside the span).
    acting : (float, float)
        The first and last sample of the transfers, t_s - n h and t_e + n h.
    """
    t = result.time
    h = t[1] - t[0]
    n = int(round(duration / h))
    i_s, i_e = np.searchsorted(t, span[0] - 1e-9 * h), np.searchsorted(t, span[1] - 1e-9 * h)
    if i_s - n < 1 or i_e + n > len(t) - 2:
        raise PlannerError(f"rest tails of {duration:g} s do not fit in the inversion grid "
                           f"[{t[0]:.4g}, {t[-1]:.4g}] s around the window [{span[0]:.4g}, {span[1]:.4g}] s")
    A, b = state_space(M, D, K, B)
    tau = result.tau
    start, stop = _rest_state(K, result.q[0, 0]), _rest_state(K, result.q[0, -1])
    X_s = np.concatenate([result.q[:, i_s], result.dq[:, i_s]])
    pre = transfer_torque(A, b, h, n, start, X_s, (0.0, 0.0, tau[i_s], tau[i_s + 1]))
    reached = _simulate(A, b, h, start, np.concatenate([pre, tau[i_s + 1:i_e + 1]]))
    post = transfer_torque(A, b, h, n, reached[-1], stop, (tau[i_e - 1], tau[i_e], 0.0, 0.0))
    new_tau = np.zeros_like(tau)
    new_tau[i_s - n:i_s + 1], new_tau[i_s:i_e + 1], new_tau[i_e:i_e + n + 1] = pre, tau[i_s:i_e + 1], post
    X = np.empty((len(start), len(t)))
    X[:, :i_s - n + 1] = start[:, None]
    X[:, i_s - n:i_e + 1] = reached.T
    X[:, i_e:i_e + n + 1] = _simulate(A, b, h, reached[-1], post).T
    X[:, i_e + n:] = stop[:, None]
    nq = result.q.shape[0]
    note = (result.note + "; " if result.note else "") + f"rest tails of {n * h:.4g} s"
    window = np.zeros(len(t), bool)
    window[i_s:i_e + 1] = True  # the causal and anticausal parts inside the window; the tails are neither
    tails = InversionResult(t, new_tau, np.where(window, result.tau_causal, 0.0),
                            np.where(window, result.tau_anticausal, 0.0), X[:nq], X[nq:], note)
    return tails, (t[i_s - n], t[i_e + n])
