"""Small dense linear algebra for the compiled state derivative (9 x 9 symmetric positive definite)."""

from __future__ import annotations

import math

import numpy as np

from footwell.numerics.compile import njit, njit_inline


@njit_inline
def cholesky_solve_inplace(A, b):
    """Solve A x = b for symmetric positive definite A; A is overwritten by its Cholesky factor
    and b by x. Returns False (and leaves garbage) if A is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]
    return True


@njit
def lu_factor_inplace(A, piv):
    """LU factorisation with partial pivoting (Doolittle) of a square matrix, in place.
    Returns False if a pivot is exactly zero."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        inv = 1.0 / A[k, k]
        pivot_row = A[k]
        for i in range(k + 1, n):
            row = A[i]
            row[k] *= inv
            f = row[k]
            if f != 0.0:
                # unsigned bounds: numba then drops its negative-index wraparound and LLVM
                # vectorises the update (the same operations on each element: bit-identical)
                for j in range(np.uint64(k + 1), np.uint64(n)):
                    row[j] -= f * pivot_row[j]
    return True


@njit
def lu_solve_inplace(LU, piv, b):
    """Solve with the factors of :func:`lu_factor_inplace`; b is overwritten by the solution."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= LU[i, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= LU[i, k] * b[k]
        b[i] = s / LU[i, i]
