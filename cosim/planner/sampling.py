"""Hold-aware sampling: the mean of a function of time over each hold interval [t_k, t_k + h].

A drive (or a controller running every ``every`` communication steps) holds its command over the
sample; the torque that makes a held command exact on average is the mean of the continuous one
over the hold. The planners take that mean here, by Gauss-Legendre quadrature: ``nodes`` nodes on
each of ``panels`` equal sub-intervals of the hold. The Kwon-Book planner, whose torque is a
linear interpolant of fine inversion samples, takes one node per fine interval (exact for it).

Accuracy: n Gauss-Legendre nodes integrate polynomials of degree <= 2 n - 1 exactly. The planners'
torques are polynomials in t of degree <= 15 on each hold (the rest-to-rest and flat-output
profiles of degree 2 r + 1 <= 15 and their derivatives; with the motion's start and end on the
grid, as in the shipped scenarios, no hold straddles the kinks there), so the default 8 nodes give
their mean to rounding. For smooth non-polynomial torques (the elastic-joint inverse dynamics, sin
and cos of the profile) the 8-node rule's error is of order (h/2)^16 max|f^(16)| / 16!, far below
rounding at millisecond holds. A torque known only as samples on a finer grid (a stable
inversion) is piecewise linear between them: with one panel per fine interval, the panels' edges
on its knots, one node per panel (the midpoint) is exact for it. The hold h itself comes from the
:class:`~cosim.planner.context.Grid` (the controller's rate), never typed by hand.
"""

import numpy as np

__all__ = ["hold_means", "GAUSS_NODES"]

GAUSS_NODES = 8  # exact for degree <= 15 on each panel


def _rule(hold, nodes, panels):
    """Offsets in [0, h] and weights (summing to 1) of the composite Gauss-Legendre rule."""
    x, w = np.polynomial.legendre.leggauss(int(nodes))
    p = np.arange(int(panels))[:, None]
    offsets = (hold * (p + (x[None, :] + 1) / 2) / int(panels)).ravel()
    weights = np.broadcast_to(w / 2 / int(panels), (int(panels), len(w))).ravel()
    return offsets, weights


def hold_means(fun, starts, hold, nodes=GAUSS_NODES, panels=1):
    """The mean of ``fun`` over [t_k, t_k + hold] for each t_k of ``starts``.

    Parameters
    ----------
    fun : callable
        ``fun(times) -> array``: takes a 1-D array of N times and returns an array whose last axis
        has length N (one value or a column of values per time, e.g. (n_joints, N)).
    starts : array_like
        The starts t_k of the hold intervals (1-D).
    hold : float
        The hold h (s), > 0: the controller's sample (:attr:`~cosim.planner.context.Grid.hold`).
    nodes : int
        Gauss-Legendre nodes per panel (default 8: exact for polynomials up to degree 15).
    panels : int
        Equal sub-intervals of the hold, each with its own rule (default 1).

    Returns
    -------
    numpy.ndarray
        Shape ``fun``'s leading axes + (len(starts),).

    Examples
    --------
    >>> t = np.array([0.0, 0.5])
    >>> np.round(hold_means(lambda s: s ** 3, t, 0.5), 12)  # ((t + h)^4 - t^4) / (4 h)
    array([0.03125, 0.46875])
    """
    starts = np.asarray(starts, float)
    if not (np.isfinite(hold) and hold > 0):
        raise ValueError(f"hold_means: the hold must be a time > 0 s (got {hold})")
    offsets, weights = _rule(float(hold), nodes, panels)
    values = np.asarray(fun((starts[:, None] + offsets[None, :]).ravel()), float)
    values = values.reshape(values.shape[:-1] + (len(starts), len(offsets)))
    return values @ weights
