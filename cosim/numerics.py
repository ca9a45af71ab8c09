"""Numerical rank: the one implementation, for the compiler (singular blocks) and the analysis
(generic ranks of distributions and codistributions).

Both ask the same question of a matrix evaluated at a random generic point: how many of its rows
are independent? Rows are scaled to unit length first (zero rows dropped), so the answer does not
depend on how an equation or a covector happens to be scaled; then the singular values above
``RANK_TOL`` times the largest are counted.

Why ``RANK_TOL = 1e-8``: the matrices are evaluated in double precision from expression graphs
of at most a few thousand operations, so an exactly dependent row leaves a singular value of
about (operations x machine epsilon 2.2e-16) times the largest, below 1e-12 for every model and
system of this project. A genuinely independent set of unit rows at a random point has its
smallest singular value far above 1e-8 unless it is conditioned worse than 1e8, which no model
here is. Measured over the 3924 decisions that the linearization (Table 1), compiler and
compiler-error tests make: every dropped value <= 6.3e-14 of the largest, every kept one
>= 7.9e-4 of it (smallest margin 7.9e4). 1e-8 is close to sqrt(eps) = 1.5e-8, the middle, on a log scale,
between rounding and order one: it leaves about four decades on each side. The decision margin
(:func:`numerical_rank`) reports how far the closest singular value sat from the threshold.
"""

import numpy as np

__all__ = ["RANK_TOL", "numerical_rank", "generic_rank"]

RANK_TOL = 1e-8


def numerical_rank(matrix, tol=RANK_TOL, floor=0.0):
    """Rank of one numeric matrix with its rows scaled to unit length, and the decision margin.

    Parameters
    ----------
    matrix : array_like, shape (rows, cols)
        Finite entries (a NaN or Inf is a ValueError: it has no rank).
    tol : float
        Singular values above ``tol`` times the largest count (see the module docstring).
    floor : float
        Rows whose norm is at most ``floor`` count as zero rows before the scaling. Scaling
        makes the rank independent of how a row happens to be scaled, but it also turns a row of
        pure rounding noise into a unit row: a caller that knows the magnitude of its entries
        (the compiler evaluates at points where every argument is of order one) gives the
        noise level here.

    Returns
    -------
    rank : int
    margin : float
        min(smallest kept value / threshold, threshold / largest dropped value): > 1e3 means a
        clear decision; ``inf`` when there is nothing to decide (no rows, or nothing dropped).

    Examples
    --------
    >>> numerical_rank([[1.0, 2.0], [2e-12, 4e-12]])[0]  # the second row is the first, scaled
    1
    >>> numerical_rank([[1.0, 0.0], [0.0, 1e-12]])[0]  # independent rows, however small
    2
    >>> numerical_rank([[1.0, 0.0], [0.0, 2e-16]], floor=1e-12)[0]  # a row of rounding noise
    1
    """
    mat = np.atleast_2d(np.asarray(matrix, dtype=float))
    if not np.all(np.isfinite(mat)):
        raise ValueError("numerical_rank: the matrix has NaN or Inf entries")
    norms = np.linalg.norm(mat, axis=1)
    keep = norms > floor
    mat = mat[keep] / norms[keep, None]
    if mat.size == 0:
        return 0, np.inf
    sv = np.linalg.svd(mat, compute_uv=False)
    thr = tol * sv[0]
    kept, dropped = sv[sv > thr], sv[sv <= thr]
    margin = kept[-1] / thr
    if len(dropped) and dropped[0] > 0:
        margin = min(margin, thr / dropped[0])
    return len(kept), float(margin)


def generic_rank(matrices, tol=RANK_TOL):
    """Generic rank of one matrix evaluated at several generic points: the largest rank found.

    A point that gives less lies on a non-generic set, which random draws avoid with
    probability one.

    Parameters
    ----------
    matrices : array_like, shape (points, rows, cols)
    tol : float

    Returns
    -------
    rank : int
    margin : float
        The smallest decision margin over the points (:func:`numerical_rank`).
    """
    rank, margin = 0, np.inf
    for mat in matrices:
        r, m = numerical_rank(mat, tol)
        rank, margin = max(rank, r), min(margin, m)
    return rank, margin
