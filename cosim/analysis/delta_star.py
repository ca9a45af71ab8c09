"""The dual Delta* algorithm (Isidori 1985; De Luca, section 3): D1, the indices mu_i, D2.

    Omega_0 = span{dh_i},  Omega_{k+1} = Omega_k + L_f(Omega_k ∩ G^perp) + sum_j L_{g_j}(Omega_k ∩ G^perp)

Omega_k is kept as a list of SX row covector fields, each tagged (output i, order j): dh_i is
(i, 0). Omega_k ∩ G^perp is spanned by the rows omega_r with omega_r g = 0 and, for every row r
whose pairing with g depends on the earlier rows (basis ordered by (j, i)), by
omega_r - sum_s a_s(x) omega_s, the a_s solved symbolically (CasADi) from the earlier independent
rows. Its Lie derivative along f is tagged (i_r, j_r + 1). Hence, for each output, mu_i = 1 +
the highest order tagged i: where a dependency occurs the chain of the row that comes last in
(j, i) order continues, the earlier ones stop (a fixed convention: the multiset {mu_i} does not
depend on it, the assignment to outputs does; with it the case study gives mu = (2, 4) as the
paper's choice of alpha does). Ranks are generic ranks at random points (lie.generic_rank).
D1 holds when no L_{g_j}(Omega_k ∩ G^perp) raises the rank of Omega_k (when it fails those
covectors are added too, as the algorithm prescribes); D2 when dim Omega_k* = n.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from cosim.analysis.lie import ZERO_TOL, generic_rank, lie_covector
from cosim.numerics import generic_rank as generic_rank_of_values

__all__ = ["DeltaStarResult", "delta_star"]


@dataclass
class DeltaStarResult:
    """Outcome of the Delta* algorithm.

    Attributes
    ----------
    mu : list of int
        Indices mu_i per output (Lemma 3 lists dh_i ... dL^{mu_i - 1} h_i).
    dims : list of int
        dim Omega_k for k = 0 .. k*.
    D1, D2 : bool
        Structural condition (for every k) and Delta* = 0.
    k_star : int
        Iteration at which Omega_{k*+1} = Omega_{k*}.
    tags : list of (int, int)
        (output, order) of each basis covector of Omega_k*.
    margin : float
        Smallest rank-decision margin met (see lie.generic_rank).
    """

    mu: list
    dims: list
    D1: bool
    D2: bool
    k_star: int
    tags: list
    margin: float


def _independent_rows(system, mat):
    """Greedy from the top: indices of rows of the SX ``mat`` independent of the rows above."""
    vals = system.evaluate(mat)
    keep = []
    for r in range(mat.shape[0]):
        if _rank_num(vals[:, keep + [r], :]) > len(keep):
            keep.append(r)
    return keep


def _rank_num(vals):
    """Generic rank of stacked numeric matrices (points, rows, cols): :func:`cosim.numerics.generic_rank`."""
    return generic_rank_of_values(vals)[0]


def _kernel_forms(system, basis, tags):
    """Covector fields spanning Omega ∩ G^perp, each with the tag of its pivot row."""
    omega = ca.vertcat(*basis)
    pair = ca.mtimes(omega, system.g)
    vals = system.evaluate(pair)
    row_norms = np.linalg.norm(system.evaluate(omega), axis=2)
    g_norm = np.linalg.norm(system.evaluate(system.g), axis=(1, 2))
    forms, indep = [], []
    for r in range(len(basis)):
        if np.all(np.abs(vals[:, r, :]) <= ZERO_TOL * (row_norms[:, r] * g_norm)[:, None]):
            forms.append((basis[r], tags[r]))
            continue
        if _rank_num(vals[:, indep + [r], :]) > len(indep):
            indep.append(r)
            continue
        cols = _independent_rows(system, pair[indep, :].T)
        sub = pair[indep, cols]
        coeff = ca.solve(sub.T, pair[r, cols].T)
        forms.append((basis[r] - ca.mtimes(coeff.T, omega[indep, :]), tags[r]))
    return forms


def _order(tags):
    return sorted(range(len(tags)), key=lambda k: (tags[k][1], tags[k][0]))


def delta_star(system, max_iter=None):
    """Run the dual Delta* algorithm on an :class:`~cosim.analysis.lie.AffineSystem`.

    Returns
    -------
    DeltaStarResult
    """
    x, n = system.x, system.n
    jac_f = ca.jacobian(system.f, x)
    jac_g = [ca.jacobian(system.g[:, j], x) for j in range(system.m)]
    basis = [ca.jacobian(system.h[i], x) for i in range(system.m)]
    tags = [(i, 0) for i in range(system.m)]
    dims, d1, margin = [generic_rank(system, ca.vertcat(*basis))[0]], True, np.inf
    k = 0
    for k in range(max_iter or n):
        order = _order(tags)
        basis, tags = [basis[o] for o in order], [tags[o] for o in order]
        forms = _kernel_forms(system, basis, tags)
        along_g = [(lie_covector(form, system.g[:, j], jac_g[j], x), tag) for form, tag in forms
                   for j in range(system.m)]
        d1 = d1 and all(generic_rank(system, ca.vertcat(*basis, c))[0] <= dims[-1] for c, _ in along_g)
        grown = False
        candidates = [(lie_covector(form, system.f, jac_f, x), tag) for form, tag in forms]
        for cand, (i, order_j) in candidates + ([] if d1 else along_g):
            rank, mg = generic_rank(system, ca.vertcat(*basis, cand))
            margin = min(margin, mg)
            if rank > len(basis):
                basis.append(cand)
                tags.append((i, order_j + 1))
                grown = True
        dims.append(len(basis))
        if not grown or len(basis) == n:
            break
    mu = [1 + max(j for (i, j) in tags if i == out) for out in range(system.m)]
    return DeltaStarResult(mu, dims, d1, dims[-1] == n, k, tags, margin)
