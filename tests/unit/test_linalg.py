"""The integrators' small dense linear algebra and the BDF's difference-array rescaling.

Each compiled kernel is checked twice: against an independent library (numpy, scipy) to
rounding, and bit for bit against a plain-Python statement of the same operations in the order
the kernel's docstring names. The second check is what lets the kernels be restructured for
speed (rows instead of columns, so that LLVM vectorises) without moving any result.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from footwell.numerics.integrators import _bdf_change_d
from footwell.numerics.linalg import cholesky_solve_inplace, lu_factor_inplace, lu_solve_inplace


def _random_systems(n_cases=200, n=15, seed=12):
    rng = np.random.default_rng(seed)
    for k in range(n_cases):
        A = rng.normal(size=(n, n)) * rng.uniform(0.1, 10.0) + rng.uniform(0.0, 20.0) * np.eye(n)
        if k % 4 == 0:  # exact zero multipliers: the kernel skips those rows' updates
            A[rng.integers(1, n), : rng.integers(1, n)] = 0.0
        if k % 5 == 0:  # a badly scaled row: pivoting
            A[rng.integers(n)] *= 1e-6
        yield A, rng.normal(size=n)


def _lu_reference(A):
    """Doolittle with partial pivoting, one element at a time (numerics/linalg.py's order)."""
    A = A.copy()
    n = A.shape[0]
    piv = np.zeros(n, dtype=np.int64)
    for k in range(n):
        big = abs(A[k, k])
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big, p = abs(A[i, k]), i
        piv[k] = p
        A[[k, p]] = A[[p, k]]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] = A[i, j] - f * A[k, j]
    return A, piv


def _lu_solve_reference(LU, piv, b):
    b = b.copy()
    n = b.size
    for k in range(n):
        b[[k, piv[k]]] = b[[piv[k], k]]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s = s - LU[i, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s = s - LU[i, k] * b[k]
        b[i] = s / LU[i, i]
    return b


def test_lu_solves_like_numpy_and_pivots_like_lapack():
    for A, b in _random_systems():
        LU, piv = A.copy(), np.zeros(A.shape[0], dtype=np.int64)
        assert lu_factor_inplace(LU, piv)
        x = b.copy()
        lu_solve_inplace(LU, piv, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-9, atol=1e-12)
        lu_ref, piv_ref = scipy.linalg.lu_factor(A)
        np.testing.assert_array_equal(piv, piv_ref)
        np.testing.assert_allclose(LU, lu_ref, rtol=1e-9, atol=1e-12)


def test_lu_bit_identical_to_its_stated_order():
    for A, b in _random_systems():
        LU, piv = A.copy(), np.zeros(A.shape[0], dtype=np.int64)
        lu_factor_inplace(LU, piv)
        LU_ref, piv_ref = _lu_reference(A)
        assert np.array_equal(piv, piv_ref)
        assert np.array_equal(LU, LU_ref)
        x = b.copy()
        lu_solve_inplace(LU, piv, x)
        assert np.array_equal(x, _lu_solve_reference(LU_ref, piv_ref, b))


def test_lu_reports_a_zero_pivot():
    A = np.ones((4, 4))
    assert not lu_factor_inplace(A, np.zeros(4, dtype=np.int64))


def test_cholesky_solves_like_numpy():
    rng = np.random.default_rng(3)
    for _ in range(50):
        B = rng.normal(size=(9, 9))
        A = B @ B.T + 0.1 * np.eye(9)
        b = rng.normal(size=9)
        L, x = A.copy(), b.copy()
        assert cholesky_solve_inplace(L, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-8, atol=1e-10)
    assert not cholesky_solve_inplace(-np.eye(3), np.ones(3))


def _scipy_change_d(D, order, factor):
    """scipy.integrate's BDF change_D, written out here: D[:order + 1] <- (R(factor) U)^T D."""
    def compute_R(order, factor):
        I = np.arange(1, order + 1)[:, None]
        J = np.arange(1, order + 1)
        M = np.zeros((order + 1, order + 1))
        M[1:, 1:] = (I - 1 - factor * J) / I
        M[0] = 1
        return np.cumprod(M, axis=0)

    out = D.copy()
    RU = compute_R(order, factor).dot(compute_R(order, 1))
    out[: order + 1] = RU.T.dot(D[: order + 1])
    return out


def _change_d_reference(D, order, factor):
    """The kernel's arithmetic in its stated order, written with numpy's elementwise operations
    (each one rounding as the kernel's scalar one): R and U built row from row, RU summed from
    0.0 over l = 0, 1, ..., order, and each new D[j, c] summed from 0.0 over i = 0, 1, ..., order,
    one column of D at a time (the order before the kernel went row by row)."""
    k = order + 1
    cols = np.arange(1, k, dtype=np.float64)
    mats = []
    for f in (factor, 1.0):
        M = np.zeros((k, k))
        M[0, :] = 1.0
        for i in range(1, k):
            M[i, 1:] = M[i - 1, 1:] * (i - 1 - f * cols) / i
        mats.append(M)
    R, U = mats
    RU = np.zeros((k, k))
    for l in range(k):
        RU = RU + np.outer(R[:, l], U[l, :])
    out = D.copy()
    for c in range(D.shape[1]):
        acc = np.zeros(k)
        for i in range(k):
            acc = acc + RU[i, :] * D[i, c]
        out[:k, c] = acc
    return out


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("factor", [0.2, 0.5, 0.93, 1.0, 1.7, 10.0])
def test_bdf_change_d_matches_scipy_and_its_stated_order(order, factor):
    rng = np.random.default_rng(order * 100 + int(10 * factor))
    D = rng.normal(size=(8, 24)) * 10.0 ** rng.uniform(-8, 2, size=(8, 1))
    k = 6
    R, U, RU, tmp = np.empty((k, k)), np.empty((k, k)), np.empty((k, k)), np.empty((k, 24))
    got = D.copy()
    _bdf_change_d(got, order, factor, R, U, RU, tmp)
    # rows of very different sizes: the small ones carry the large ones' rounding
    np.testing.assert_allclose(got, _scipy_change_d(D, order, factor), rtol=1e-10, atol=1e-13 * np.abs(D).max())
    assert np.array_equal(got, _change_d_reference(D, order, factor))
    assert np.array_equal(got[order + 1 :], D[order + 1 :])  # the rows above the order untouched
