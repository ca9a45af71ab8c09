"""The one numerical rank (cosim.numerics) on matrices whose rank and singular values are known."""

import numpy as np
import pytest

from cosim.numerics import RANK_TOL, generic_rank, numerical_rank


def _with_singular_values(values, seed=0):
    """U diag(values) V^T with random orthogonal U, V: singular values known exactly (to rounding)."""
    rng = np.random.default_rng(seed)
    n = len(values)
    u, _ = np.linalg.qr(rng.standard_normal((n, n)))
    v, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return u @ np.diag(values) @ v.T


def test_rank_ignores_row_scaling():
    rows = np.array([[1.0, 2.0, 3.0], [0.0, 1.0, 1.0], [1.0, 3.0, 4.0]])  # row 3 = row 1 + row 2
    assert numerical_rank(rows)[0] == 2
    scaled = rows * np.array([[1e-12], [1e9], [1.0]])  # same rows, scaled: the rank is the same
    assert numerical_rank(scaled)[0] == 2
    assert numerical_rank(np.diag([1.0, 1e-12, 1e6]))[0] == 3  # independent rows, however small
    assert numerical_rank(np.zeros((2, 3))) == (0, np.inf)


def test_threshold_and_margin():
    """A matrix with singular values 1, 0.5, 1e-14: after the row scaling (computed here) the
    smallest stays at rounding level, far below RANK_TOL; the margin is its distance from the
    threshold."""
    mat = _with_singular_values([1.0, 0.5, 1e-14])
    norms = np.linalg.norm(mat, axis=1)
    sv = np.linalg.svd(mat / norms[:, None], compute_uv=False)
    rank, margin = numerical_rank(mat)
    assert rank == 2
    assert margin == pytest.approx(min(sv[1] / (RANK_TOL * sv[0]), RANK_TOL * sv[0] / sv[2]), rel=1e-12)
    assert 1e5 < margin < 1e7  # about 1e-8 / 1e-14, the dropped value's distance from the threshold


def test_generic_rank_is_the_largest_over_the_points():
    regular = np.eye(2)
    special = np.array([[1.0, 1.0], [1.0, 1.0]])  # a non-generic point where the rank drops
    assert generic_rank([special, regular])[0] == 2
    assert generic_rank([special])[0] == 1


def test_a_non_finite_matrix_has_no_rank_and_a_noise_row_is_no_row():
    with pytest.raises(ValueError, match="NaN or Inf"):
        numerical_rank([[1.0, np.nan], [0.0, 1.0]])
    noisy = [[1.0, 0.5], [2.2e-16, -1.1e-16]]
    assert numerical_rank(noisy)[0] == 2  # scaled, the noise row looks independent
    assert numerical_rank(noisy, floor=1e-12)[0] == 1
