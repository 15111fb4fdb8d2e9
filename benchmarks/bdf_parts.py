"""The BDF integrator's own pieces, each in a tight compiled loop: `python benchmarks/bdf_parts.py`.

Prints the cost (fastest of 9 loops of 20,000 calls) of factorising a 15 x 15 reduced W matrix
(numerics/linalg.lu_factor_inplace, including the copy of the matrix it overwrites, printed
apart), of one solve with its factors (lu_solve_inplace), and of rescaling the difference array
(integrators._bdf_change_d) at orders 1, 3 and 5. The braking's 4 s simulation makes about
1,000 factorisations, 4,100 solves and 1,000 rescalings; the MN crash 600, 3,700 and 700
(benchmarks/bdf_counts.py). Run with PYTHONPATH=<other checkout>/src for another version.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from footwell.numerics import integrators
from footwell.numerics.linalg import lu_factor_inplace, lu_solve_inplace


@numba.njit
def _factor_loop(n, A0, A, piv):
    ok = 0
    for _ in range(n):
        A[:, :] = A0
        ok += lu_factor_inplace(A, piv)
    return ok


@numba.njit
def _copy_loop(n, A0, A):
    s = 0.0
    for _ in range(n):
        A[:, :] = A0
        s += A[3, 3]
    return s


@numba.njit
def _solve_loop(n, LU, piv, b0, b):
    s = 0.0
    for _ in range(n):
        b[:] = b0
        lu_solve_inplace(LU, piv, b)
        s += b[0]
    return s


@numba.njit
def _change_d_loop(n, D0, D, order, R, U, RU, tmp):
    for _ in range(n):
        D[:, :] = D0
        integrators._bdf_change_d(D, order, 0.93, R, U, RU, tmp)
    return D[0, 0]


def _fastest_us(loop, *args, calls=20000, rounds=9):
    loop(10, *args)
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        loop(calls, *args)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / calls


def main() -> int:
    rng = np.random.default_rng(1)
    A0 = rng.normal(size=(15, 15)) + 15.0 * np.eye(15)
    A, piv = A0.copy(), np.zeros(15, dtype=np.int64)
    print(f"factor 15 x 15:      {_fastest_us(_factor_loop, A0, A, piv):.3f} us (of which the copy {_fastest_us(_copy_loop, A0, A):.3f} us)")
    LU = A0.copy()
    lu_factor_inplace(LU, piv)
    print(f"solve 15:            {_fastest_us(_solve_loop, LU, piv, A0[0].copy(), np.zeros(15)):.3f} us")
    S = integrators.new_bdf_state(24, 3e-6)
    D0 = rng.normal(size=S.D.shape)
    for order in (1, 3, 5):
        print(f"rescale D, order {order}:  {_fastest_us(_change_d_loop, D0, S.D.copy(), order, S.R, S.Um, S.RU, S.ctmp):.3f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
