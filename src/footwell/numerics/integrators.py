"""Compiled adaptive integrators for the footwell state derivative.

Why not scipy: scipy.integrate's solvers call back into Python at every stage, and that call
costs more than the state derivative itself (measured in benchmarks/run.py, where the
scipy route is the baseline). No maintained package offers an adaptive integrator that numba
code can call (numbalsoda and numbakit-ode were last released in 2022). So the textbook
methods below are compiled together with the model, and tests check each of them against
scipy.integrate.solve_ivp at tight tolerance.

* ``bdf`` (the default) and ``bdf_resume``: the variable-order NDF/BDF method of scipy's BDF
  with the analytic Jacobian, resumable between two steps (see bdf_resume).
* ``auto_switching`` (method ``auto``): BS3 while the problem is not stiff,
  ROS34PW2 while it is, switched on the stiffness tests of the two (as LSODA switches between
  Adams and BDF formulas). docs/performance.md gives the measurements behind the choice.
* ``bs32``: the explicit Bogacki-Shampine 3(2) pair, FSAL, Hermite dense output, with a
  stiffness test. Per evaluation it has 1.5 times DOPRI5's stability interval on the negative
  real axis, which is what limits the crash's steps (the sticky-friction mode).
* ``ros34pw2``: the 4-stage, 3rd-order Rosenbrock-W method ROS34PW2 of Rang & Angermann
  (2005, BIT 45:761), stiffly accurate, with an embedded 2nd-order solution. As a W-method it
  keeps its order with an approximate Jacobian, so the finite-difference Jacobian is reused over
  many steps. Outputs by linear interpolation (Hermite's would overshoot in stiff components).
* ``dopri5``: explicit Runge-Kutta 5(4) of Dormand & Prince with the PI step control and the
  4th-order dense output of Hairer, Norsett & Wanner (Solving ODEs I, sec. II.4-II.6, code
  DOPRI5). For smooth, non-stiff problems; the energy test uses it at 1e-11.

All write states at the requested output times, stop with a status on a non-finite or
out-of-bounds state and report the offending state index and the time.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from footwell.numerics.compile import njit, njit_noalloc
from footwell.numerics.linalg import lu_factor_inplace, lu_solve_inplace
from footwell.model.layout import NQ
from footwell.numerics.jacobian import jacobian_of_evaluated, new_jacobian_workspace
from footwell.numerics.kernel_pointers import pointers_for
from footwell.numerics.rhs import STATUS_OK, evaluate, new_workspace

# termination codes (shared with footwell.simulation)
SUCCESS = 0
MAX_STEPS = 1
STEP_TOO_SMALL = 2
RHS_FAILED = 3
OUT_OF_BOUNDS = 4
NONFINITE_STATE = 5
#: internal: a switching integrator handed over to the other method (never returned by auto)
SWITCH = 6
#: internal: bdf_resume stopped between two steps once it had written the requested outputs
PAUSED = 7

#: smallest step (s) before a run is stopped: the model's fastest physical time scales are
#: ~10 us, so a step of 0.1 ps means the solution is blowing up or the model is broken
H_MIN = 1e-13

STATUS_TEXT = {
    SUCCESS: "success",
    MAX_STEPS: "maximum number of steps reached",
    STEP_TOO_SMALL: "step size became too small",
    RHS_FAILED: "state derivative failed (mass matrix not positive definite or non-finite value)",
    OUT_OF_BOUNDS: "state left its physical bounds",
    NONFINITE_STATE: "state became NaN or Inf",
}

# Dormand-Prince 5(4) coefficients
_C2, _C3, _C4, _C5 = 0.2, 0.3, 0.8, 8.0 / 9.0
_A21 = 0.2
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
_A71, _A73, _A74, _A75, _A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
_D1 = -12715105075.0 / 11282082432.0
_D3 = 87487479700.0 / 32700410799.0
_D4 = -10690763975.0 / 1880347072.0
_D5 = 701980252875.0 / 199316789632.0
_D6 = -1453857185.0 / 822651844.0
_D7 = 69997945.0 / 29380423.0


CONTINUE = -1

# Bogacki-Shampine 3(2): third-order weights (c = 0, 1/2, 3/4, 1; a32 = 3/4) and the
# difference to the embedded second-order weights (7/24, 1/4, 1/3, 1/8)
_BS_B1, _BS_B2, _BS_B3 = 2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0
_BS_E1, _BS_E2, _BS_E3, _BS_E4 = -5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0


@njit
def _limit_step(t, t_end, h, steps, max_steps):
    """Clip the next step to the end of the interval. Returns (CONTINUE or a termination code, h):
    MAX_STEPS when the budget is spent, SUCCESS when the end is reached to within H_MIN, and
    STEP_TOO_SMALL when the step has collapsed below H_MIN before the end."""
    if steps >= max_steps:
        return MAX_STEPS, h
    if t + 1.01 * h >= t_end:
        h = t_end - t
    if h < H_MIN:
        return (SUCCESS if t_end - t <= H_MIN else STEP_TOO_SMALL), h
    return CONTINUE, h


@njit
def _fill_remaining(iout, y, x_out, t_out, t_limit):
    """Write the state y into the output rows not yet written whose time is <= t_limit;
    returns the number of rows written so far."""
    while iout < x_out.shape[0] and t_out[iout] <= t_limit:
        for i in range(y.shape[0]):
            x_out[iout, i] = y[i]
        iout += 1
    return iout


@njit
def _check_state(x, bounds):
    """-1 if the state is finite and within bounds, else the index of the first bad component
    (offset by len(x) for a bounds violation)."""
    n = x.shape[0]
    for i in range(n):
        if not math.isfinite(x[i]):
            return i
    for i in range(n):
        if abs(x[i]) > bounds[i]:
            return n + i
    return -1


@njit
def _initial_step(h0, y, f, rtol, atol, h_max):
    """h0 if given (> 0), else Hairer's starting-step heuristic (simplified): 1 % of the ratio of
    the state's to its derivative's scaled norms; never above h_max."""
    if h0 > 0.0:
        return min(h0, h_max)
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + rtol * abs(y[i])
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    return min(h, h_max)


@njit
def _error_norm(err, y0, y1, rtol, atol):
    s = 0.0
    n = y0.shape[0]
    for i in range(n):
        sc = atol[i] + rtol * max(abs(y0[i]), abs(y1[i]))
        e = err[i] / sc
        s += e * e
    return math.sqrt(s / n)


@njit
def dopri5(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out):
    """Integrate dx/dt = f(t, x) from t0 to t_end with Dormand-Prince 5(4).

    States at the sorted output times ``t_out`` (within [t0, t_end]) are written to x_out rows.
    ``atol`` is per state component. Returns (status, n_written, t_last, bad_index, nfev,
    n_accepted, n_rejected); bad_index is -1, or the state index that went non-finite, or
    len(x0) + index for a state outside ``bounds``.
    """
    n = x0.shape[0]
    nout = t_out.shape[0]
    dummy = np.empty(1)
    ws = new_workspace()
    y = x0.copy()
    y1 = np.empty(n)
    ytmp = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    err = np.empty(n)
    r1 = np.empty(n)
    r2 = np.empty(n)
    r3 = np.empty(n)
    r4 = np.empty(n)
    r5 = np.empty(n)
    t = t0
    nfev = 0
    nacc = 0
    nrej = 0
    iout = 0
    iout = _fill_remaining(iout, y, x_out, t_out, t0)
    if evaluate(t, y, m, inp, ws, k1, dummy) != STATUS_OK:
        return RHS_FAILED, iout, t, -1, 1, 0, 0
    nfev += 1
    h = _initial_step(h0, y, k1, rtol, atol, h_max)
    facold = 1e-4
    steps = 0
    while t < t_end:
        code, h = _limit_step(t, t_end, h, steps, max_steps)
        if code != CONTINUE:
            if code == SUCCESS:
                iout = _fill_remaining(iout, y, x_out, t_out, t_end)
                t = t_end
            return code, iout, t, -1, nfev, nacc, nrej
        steps += 1
        for i in range(n):
            ytmp[i] = y[i] + h * _A21 * k1[i]
        st = evaluate(t + _C2 * h, ytmp, m, inp, ws, k2, dummy)
        for i in range(n):
            ytmp[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
        st |= evaluate(t + _C3 * h, ytmp, m, inp, ws, k3, dummy)
        for i in range(n):
            ytmp[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
        st |= evaluate(t + _C4 * h, ytmp, m, inp, ws, k4, dummy)
        for i in range(n):
            ytmp[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
        st |= evaluate(t + _C5 * h, ytmp, m, inp, ws, k5, dummy)
        for i in range(n):
            ytmp[i] = y[i] + h * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
        st |= evaluate(t + h, ytmp, m, inp, ws, k6, dummy)
        for i in range(n):
            y1[i] = y[i] + h * (_A71 * k1[i] + _A73 * k3[i] + _A74 * k4[i] + _A75 * k5[i] + _A76 * k6[i])
        st |= evaluate(t + h, y1, m, inp, ws, k7, dummy)
        nfev += 6
        if st != STATUS_OK:
            # a failed stage: retry with a smaller step before giving up
            h *= 0.25
            nrej += 1
            if h < H_MIN:
                return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
            continue
        for i in range(n):
            err[i] = h * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
        e = _error_norm(err, y, y1, rtol, atol)
        if not math.isfinite(e):
            h *= 0.25
            nrej += 1
            continue
        fac11 = e**0.17
        fac = fac11 / facold**0.04
        fac = max(0.2, min(10.0, fac / 0.9))
        hnew = h / fac
        if e <= 1.0:
            facold = max(e, 1e-4)
            nacc += 1
            # dense output for the output times in (t, t + h]
            if iout < nout and t_out[iout] <= t + h:
                for i in range(n):
                    ydiff = y1[i] - y[i]
                    bspl = h * k1[i] - ydiff
                    r1[i] = y[i]
                    r2[i] = ydiff
                    r3[i] = bspl
                    r4[i] = ydiff - h * k7[i] - bspl
                    r5[i] = h * (_D1 * k1[i] + _D3 * k3[i] + _D4 * k4[i] + _D5 * k5[i] + _D6 * k6[i] + _D7 * k7[i])
                while iout < nout and t_out[iout] <= t + h:
                    th = (t_out[iout] - t) / h
                    th1 = 1.0 - th
                    for i in range(n):
                        x_out[iout, i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))
                    iout += 1
            t = t + h
            for i in range(n):
                y[i] = y1[i]
                k1[i] = k7[i]
            bad = _check_state(y, bounds)
            if bad >= 0:
                return (NONFINITE_STATE if bad < n else OUT_OF_BOUNDS), iout, t, bad, nfev, nacc, nrej
            if hnew > h_max:
                hnew = h_max
            h = hnew
        else:
            hnew = h / min(10.0, fac11 / 0.9)
            nrej += 1
            h = hnew
    return SUCCESS, iout, t, -1, nfev, nacc, nrej


@njit
def bs32(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, switch, y_end, h_end):
    """Integrate dx/dt = f(t, x) with the Bogacki-Shampine 3(2) pair (Bogacki & Shampine 1989,
    Appl. Math. Lett. 2:321; scipy's RK23), first same as last: three new evaluations a step.

    Why this low order: in the crash the step is limited by stability, not accuracy. The
    forefoot held by sticky friction is a damper with a real eigenvalue of -1e4 to -1e5 1/s
    (docs/performance.md). On the negative real axis BS3 is stable up to h|lambda| = 2.51 for
    3 evaluations, DOPRI5 up to 3.31 for 6: per evaluation BS3 goes 1.5 times as far. Output
    by Hermite-cubic interpolation (third order, matching the method). Step control: error of
    the embedded 2nd-order solution in the RMS norm of :func:`dopri5`, factor 0.9 e^(-1/3)
    within [0.2, 5], and no growth right after a rejection. Same arguments and returns as
    :func:`dopri5` plus the three below.

    With ``switch``, stiffness is watched as in Hairer's DOPRI5 (Hairer & Wanner, Solving ODEs
    II, sec. IV.2): every third step, rho = |f(t, y1 - err) - f(t, y1)| / |err| estimates the
    Jacobian's spectral radius in the direction of the local error, where a stiff mode shows
    first (one extra evaluation). When h rho > 2 (80 % of the stability bound 2.51) on 8
    checks before 3 in a row are below it, the run stops with code SWITCH, the state in
    ``y_end`` and the next step in ``h_end[0]``, for :func:`auto_switching` to go on
    implicitly.
    """
    n = x0.shape[0]
    nout = t_out.shape[0]
    dummy = np.empty(1)
    ws = new_workspace()
    y = x0.copy()
    y1 = np.empty(n)
    ytmp = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    err = np.empty(n)
    t = t0
    nfev = 0
    nacc = 0
    nrej = 0
    iout = _fill_remaining(0, y, x_out, t_out, t0)
    if evaluate(t, y, m, inp, ws, k1, dummy) != STATUS_OK:
        return RHS_FAILED, iout, t, -1, 1, 0, 0
    nfev += 1
    h = _initial_step(h0, y, k1, rtol, atol, h_max)
    rejected_last = False
    n_stiff = 0
    n_nonstiff = 0
    steps = 0
    while t < t_end:
        code, h = _limit_step(t, t_end, h, steps, max_steps)
        if code != CONTINUE:
            if code == SUCCESS:
                iout = _fill_remaining(iout, y, x_out, t_out, t_end)
                t = t_end
            return code, iout, t, -1, nfev, nacc, nrej
        steps += 1
        for i in range(n):
            ytmp[i] = y[i] + 0.5 * h * k1[i]
        st = evaluate(t + 0.5 * h, ytmp, m, inp, ws, k2, dummy)
        for i in range(n):
            ytmp[i] = y[i] + 0.75 * h * k2[i]
        st |= evaluate(t + 0.75 * h, ytmp, m, inp, ws, k3, dummy)
        for i in range(n):
            y1[i] = y[i] + h * (_BS_B1 * k1[i] + _BS_B2 * k2[i] + _BS_B3 * k3[i])
        st |= evaluate(t + h, y1, m, inp, ws, k4, dummy)
        nfev += 3
        if st != STATUS_OK:
            h *= 0.25
            nrej += 1
            rejected_last = True
            if h < H_MIN:
                return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
            continue
        for i in range(n):
            err[i] = h * (_BS_E1 * k1[i] + _BS_E2 * k2[i] + _BS_E3 * k3[i] + _BS_E4 * k4[i])
        e = _error_norm(err, y, y1, rtol, atol)
        if not math.isfinite(e):
            h *= 0.25
            nrej += 1
            rejected_last = True
            continue
        fac = 0.9 * (1.0 / max(e, 1e-10)) ** (1.0 / 3.0)
        if e <= 1.0:
            nacc += 1
            while iout < nout and t_out[iout] <= t + h:
                th = (t_out[iout] - t) / h
                h00 = (1.0 + 2.0 * th) * (1.0 - th) ** 2
                h10 = th * (1.0 - th) ** 2
                h01 = th * th * (3.0 - 2.0 * th)
                h11 = th * th * (th - 1.0)
                for i in range(n):
                    x_out[iout, i] = h00 * y[i] + h10 * h * k1[i] + h01 * y1[i] + h11 * h * k4[i]
                iout += 1
            t = t + h
            for i in range(n):
                y[i] = y1[i]
                k1[i] = k4[i]
            bad = _check_state(y, bounds)
            if bad >= 0:
                return (NONFINITE_STATE if bad < n else OUT_OF_BOUNDS), iout, t, bad, nfev, nacc, nrej
            hn = h * min(5.0, max(0.2, fac))
            if rejected_last:
                hn = min(hn, h)
            rejected_last = False
            if switch and nacc % 3 == 0:
                # every third step, one extra evaluation at the embedded solution y1 - err (same
                # time as k4): rho = |f(y1 - err) - f(y1)| / |err|
                for i in range(n):
                    ytmp[i] = y[i] - err[i]
                if evaluate(t, ytmp, m, inp, ws, k2, dummy) == STATUS_OK:
                    nfev += 1
                    num = 0.0
                    den = 0.0
                    for i in range(n):
                        num += (k2[i] - k1[i]) ** 2
                        den += err[i] ** 2
                    if den > 0.0 and (h * math.sqrt(num / den) > 2.0):
                        n_stiff += 1
                        n_nonstiff = 0
                        if n_stiff >= 8 and t < t_end:
                            for i in range(n):
                                y_end[i] = y[i]
                            h_end[0] = min(hn, h_max)
                            return SWITCH, iout, t, -1, nfev, nacc, nrej
                    else:
                        n_nonstiff += 1
                        if n_nonstiff >= 3:
                            n_stiff = 0
            h = min(hn, h_max)
        else:
            nrej += 1
            rejected_last = True
            h = h * max(0.2, fac)
    return SUCCESS, iout, t, -1, nfev, nacc, nrej


@njit
def _jacobian_fd(t, y, f0, m, inp, ws, J, ytmp, ftmp, atol):
    """Forward-difference Jacobian df/dx (``ws``: the caller's evaluation workspace); returns the
    number of evaluations (or -1 on failure)."""
    n = y.shape[0]
    dummy = np.empty(1)
    for i in range(n):
        ytmp[i] = y[i]
    for j in range(n):
        dj = math.sqrt(2.2e-16) * max(abs(y[j]), 1e3 * atol[j], 1e-6)
        ytmp[j] = y[j] + dj
        if evaluate(t, ytmp, m, inp, ws, ftmp, dummy) != STATUS_OK:
            return -1
        for i in range(n):
            J[i, j] = (ftmp[i] - f0[i]) / dj
        ytmp[j] = y[j]
    return n



@njit
def _factor_reduced_w(J, a, nq, S, piv):
    """Factor the W matrix a I - J of a mechanical system through its (n - nq) x (n - nq) Schur
    complement. The first nq states are positions whose derivative is exactly the next nq
    states (dq/dt = qd), so J's first block row is [0, I, 0] and, with v the remaining states,
    W u = r reduces to S u_v = r_v + J_vq r_q / a, u_q = (r_q + u_qd) / a, where
    S = a I - J_vv - J_vq [I 0] / a. LU of a 15 x 15 instead of a 24 x 24 matrix."""
    n = J.shape[0]
    m = n - nq
    ia = 1.0 / a
    for i in range(m):
        for j in range(m):
            S[i, j] = -J[nq + i, nq + j]
        S[i, i] += a
        for j in range(nq):
            S[i, j] -= J[nq + i, j] * ia
    return lu_factor_inplace(S, piv)


@njit
def _solve_reduced_w(J, a, nq, S, piv, r, tmp):
    """Solve W u = r with the factors of :func:`_factor_reduced_w`; r is overwritten by u."""
    n = J.shape[0]
    m = n - nq
    ia = 1.0 / a
    for i in range(m):
        acc = r[nq + i]
        for j in range(nq):
            acc += J[nq + i, j] * r[j] * ia
        tmp[i] = acc
    lu_solve_inplace(S, piv, tmp)
    for i in range(m):
        r[nq + i] = tmp[i]
    for i in range(nq):
        r[i] = (r[i] + tmp[i]) * ia


@njit
def _spectral_radius(J, v, w):
    """Estimate of the largest |eigenvalue| of J by 12 power iterations from a fixed start
    (deterministic); v and w are scratch vectors."""
    n = J.shape[0]
    for i in range(n):
        v[i] = 1.0 + 0.1 * i
    rho = 0.0
    for _ in range(12):
        nv = 0.0
        nold = 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += J[i, j] * v[j]
            w[i] = acc
            nv += acc * acc
            nold += v[i] * v[i]
        if nv == 0.0 or nold == 0.0:
            return 0.0
        nv = math.sqrt(nv)
        rho = nv / math.sqrt(nold)
        for i in range(n):
            v[i] = w[i] / nv
    return rho


@njit
def auto_switching(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, jac_age_max):
    """Integrate with BS3 while the problem is not stiff and with ROS34PW2 while it is,
    switching at the tests of :func:`bs32` and :func:`ros34pw2` (as LSODA switches between
    Adams and BDF formulas). Starts explicitly. Same arguments and returns as :func:`ros34pw2`.
    """
    n = x0.shape[0]
    y = x0.copy()
    y_end = np.empty(n)
    h_end = np.empty(1)
    t = t0
    h = h0
    iout = 0
    nfev = 0
    nacc = 0
    nrej = 0
    explicit = True
    while True:
        tt = t_out[iout:]
        xx = x_out[iout:]
        budget = max_steps - nacc - nrej
        if explicit:
            code, nw, t_last, bad, f, a, r = bs32(t, y, t_end, tt, m, inp, rtol, atol, h, h_max, budget, bounds, xx, True, y_end, h_end)
        else:
            code, nw, t_last, bad, f, a, r = ros34pw2(t, y, t_end, tt, m, inp, rtol, atol, h, h_max, budget, bounds, xx, jac_age_max,
                                                      True, y_end, h_end)
        iout += nw
        nfev += f
        nacc += a
        nrej += r
        if code != SWITCH:
            return code, iout, t_last, bad, nfev, nacc, nrej
        t = t_last
        for i in range(n):
            y[i] = y_end[i]
        h = h_end[0]
        explicit = not explicit


# ROS34PW2 (Rang & Angermann 2005): A (alpha), Gamma (gamma_ij with gamma on the diagonal), b, b_hat
_RW_GAMMA = 4.3586652150845900e-1
_RW_A = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [8.7173304301691801e-1, 0.0, 0.0, 0.0],
    [8.4457060015369423e-1, -1.1299064236484185e-1, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
])
_RW_G = np.array([
    [_RW_GAMMA, 0.0, 0.0, 0.0],
    [-8.7173304301691801e-1, _RW_GAMMA, 0.0, 0.0],
    [-9.0338057013044082e-1, 5.4180672388095326e-2, _RW_GAMMA, 0.0],
    [2.4212380706095346e-1, -1.2232505839045147, 5.4526025533510214e-1, _RW_GAMMA],
])
_RW_B = np.array([2.4212380706095346e-1, -1.2232505839045147, 1.5452602553351020, 4.3586652150845900e-1])
_RW_BHAT = np.array([3.7810903145819369e-1, -9.6042292212423178e-2, 0.5, 2.1793326075422950e-1])
# transformed form (Hairer & Wanner II, sec. IV.7): u = Gamma k avoids products with J
_RW_GINV = np.linalg.inv(_RW_G)
RW_A_T = _RW_A @ _RW_GINV
RW_C_T = np.diag(1.0 / np.diag(_RW_G)) - _RW_GINV
RW_M = _RW_B @ _RW_GINV
RW_MHAT = _RW_BHAT @ _RW_GINV
RW_ALPHA = _RW_A.sum(axis=1)
RW_GAMMA_ROW = _RW_G.sum(axis=1)


@njit
def ros34pw2(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, jac_age_max, switch, y_end,
             h_end):
    """Integrate with the Rosenbrock-W method ROS34PW2 (order 3, embedded order 2).

    The analytic Jacobian (footwell.numerics.jacobian, counted as one evaluation in nfev; df/dt by
    a forward difference) is reused until ``jac_age_max`` steps have been accepted with it or
    steps are rejected repeatedly. Output by linear interpolation between steps.
    Same arguments and returns as :func:`dopri5` plus ``jac_age_max`` and the three of
    :func:`bs32`.

    With ``switch``, the spectral radius rho of each new Jacobian is estimated (power
    iteration); when h rho < 3 on 25 accepted steps in a row, an explicit BS3 step (stable to
    h rho = 2.51, 3 evaluations) would cost less than this method's (4 evaluations, a
    factorisation and the Jacobian's share), and the run stops with code SWITCH as in
    :func:`bs32`.
    """
    n = x0.shape[0]
    nout = t_out.shape[0]
    dummy = np.empty(1)
    ws = new_workspace()
    jws = new_jacobian_workspace()
    gam = _RW_GAMMA
    aT = RW_A_T
    cT = RW_C_T
    mw = RW_M
    mh = RW_MHAT
    alpha = RW_ALPHA
    grow = RW_GAMMA_ROW
    y = x0.copy()
    ynew = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    fs = np.empty(n)
    ytmp = np.empty(n)
    ftmp = np.empty(n)
    U = np.empty((4, n))
    J = np.empty((n, n))
    T = np.empty(n)
    W = np.empty((n - NQ, n - NQ))
    piv = np.empty(n - NQ, dtype=np.int64)
    wtmp = np.empty(n - NQ)
    t = t0
    iout = 0
    nfev = 0
    nacc = 0
    nrej = 0
    iout = _fill_remaining(iout, y, x_out, t_out, t0)
    if evaluate(t, y, m, inp, ws, f0, dummy) != STATUS_OK:
        return RHS_FAILED, iout, t, -1, 1, 0, 0
    nfev += 1
    h = h0 if h0 > 0.0 else 1e-4
    h = min(h, h_max)
    jac_age = jac_age_max + 1
    jac_fresh = False
    n_rej_row = 0
    w_h = -1.0
    rho = 0.0
    n_explicit_cheaper = 0
    steps = 0
    while t < t_end:
        code, h = _limit_step(t, t_end, h, steps, max_steps)
        if code != CONTINUE:
            if code == SUCCESS:
                iout = _fill_remaining(iout, y, x_out, t_out, t_end)
                t = t_end
            return code, iout, t, -1, nfev, nacc, nrej
        steps += 1
        if jac_age > jac_age_max:
            if (evaluate(t, y, m, inp, ws, f0, jws.out1) != STATUS_OK
                    or jacobian_of_evaluated(t, y, m, inp, ws, jws, f0, J) != STATUS_OK):
                return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
            nfev += 1
            dt_fd = math.sqrt(2.2e-16) * max(abs(t), 1e-3)
            if evaluate(t + dt_fd, y, m, inp, ws, ftmp, dummy) != STATUS_OK:
                return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
            nfev += 1
            for i in range(n):
                T[i] = (ftmp[i] - f0[i]) / dt_fd
            # dq/dt = qd exactly: the reduced solve relies on these rows being [0, I, 0]
            for i in range(NQ):
                T[i] = 0.0
                for j in range(n):
                    J[i, j] = 1.0 if j == NQ + i else 0.0
            jac_age = 0
            jac_fresh = True
            w_h = -1.0
            if switch:
                rho = _spectral_radius(J, ytmp, ftmp)
        if w_h != h:
            if not _factor_reduced_w(J, 1.0 / (h * gam), NQ, W, piv):
                return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
            w_h = h
        st = STATUS_OK
        for s in range(4):
            if s == 0:
                for i in range(n):
                    fs[i] = f0[i]
            else:
                for i in range(n):
                    acc = y[i]
                    for j in range(s):
                        acc += aT[s, j] * U[j, i]
                    ytmp[i] = acc
                st |= evaluate(t + alpha[s] * h, ytmp, m, inp, ws, fs, dummy)
                nfev += 1
            for i in range(n):
                acc = fs[i] + grow[s] * h * T[i]
                for j in range(s):
                    acc += cT[s, j] / h * U[j, i]
                U[s, i] = acc
            _solve_reduced_w(J, 1.0 / (h * gam), NQ, W, piv, U[s], wtmp)
        if st != STATUS_OK:
            h *= 0.25
            nrej += 1
            jac_age = jac_age_max + 1
            continue
        ssum = 0.0
        for i in range(n):
            yn = y[i]
            ei = 0.0
            for j in range(4):
                yn += mw[j] * U[j, i]
                ei += (mw[j] - mh[j]) * U[j, i]
            ynew[i] = yn
            sc = atol[i] + rtol * max(abs(y[i]), abs(yn))
            ssum += (ei / sc) ** 2
        e = math.sqrt(ssum / n)
        if not math.isfinite(e):
            h *= 0.25
            nrej += 1
            jac_age = jac_age_max + 1
            continue
        fac = 0.8 * (1.0 / max(e, 1e-10)) ** (1.0 / 3.0)  # safety 0.8: fewer rejections at the contacts' kinks (measured)
        if e <= 1.0:
            if evaluate(t + h, ynew, m, inp, ws, f1, dummy) != STATUS_OK:
                h *= 0.25
                nrej += 1
                continue
            nfev += 1
            nacc += 1
            jac_age += 1
            # linear, not Hermite, interpolation: Hermite's end slopes are lambda times the stiff
            # components' small deviations, and its overshoot shows as chatter in the friction
            # forces of the outputs
            while iout < nout and t_out[iout] <= t + h:
                th = (t_out[iout] - t) / h
                for i in range(n):
                    x_out[iout, i] = (1.0 - th) * y[i] + th * ynew[i]
                iout += 1
            t = t + h
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = f1[i]
            bad = _check_state(y, bounds)
            if bad >= 0:
                return (NONFINITE_STATE if bad < n else OUT_OF_BOUNDS), iout, t, bad, nfev, nacc, nrej
            jac_fresh = False
            if switch:
                if h * rho < 3.0:
                    n_explicit_cheaper += 1
                    if n_explicit_cheaper >= 25 and t < t_end:
                        for i in range(n):
                            y_end[i] = y[i]
                        h_end[0] = h
                        return SWITCH, iout, t, -1, nfev, nacc, nrej
                else:
                    n_explicit_cheaper = 0
            hn = h * min(4.0, max(0.2, fac))
            if n_rej_row > 0:
                # no growth right after a rejection (Hairer & Wanner II, sec. IV.8)
                hn = min(hn, h)
            n_rej_row = 0
            # keep the factorisation when the step would change only a little
            if abs(hn - h) < 0.2 * h:
                hn = h
            h = min(hn, h_max)
        else:
            nrej += 1
            n_rej_row += 1
            # most rejections come from contacts switching, not from an outdated Jacobian:
            # refresh it only after repeated rejections
            if n_rej_row >= 3 and not jac_fresh:
                jac_age = jac_age_max + 1
            h = h * max(0.2, fac)
    return SUCCESS, iout, t, -1, nfev, nacc, nrej


# ---------------------------------------------------------------- BDF / NDF (variable order 1-5)
BDF_MAX_ORDER = 5
BDF_NEWTON_MAXITER = 4
BDF_RATE_MEMORY = True
_BDF_KAPPA = np.array([0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0])
BDF_GAMMA = np.concatenate((np.zeros(1), np.cumsum(1.0 / np.arange(1, BDF_MAX_ORDER + 1))))
BDF_ALPHA = (1.0 - _BDF_KAPPA) * BDF_GAMMA
BDF_ERROR_CONST = _BDF_KAPPA * BDF_GAMMA + 1.0 / np.arange(1, BDF_MAX_ORDER + 2)


@njit
def _bdf_change_d(D, order, factor, R, U, RU, tmp):
    """Rescale the difference array D (rows 0..order) to a step ``factor`` times the current
    one: D <- (R(factor) U)^T D with R and U of Shampine & Reichelt (1997), as scipy's BDF.
    ``tmp`` is a scratch array of at least order + 1 rows of D's width."""
    k = order + 1
    for which in range(2):
        f = factor if which == 0 else 1.0
        M = R if which == 0 else U
        for i in range(k):
            for j in range(k):
                M[i, j] = 0.0
        for j in range(k):
            M[0, j] = 1.0
        for i in range(1, k):
            for j in range(1, k):
                M[i, j] = M[i - 1, j] * (i - 1 - f * j) / i
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for l in range(k):
                acc += R[i, l] * U[l, j]
            RU[i, j] = acc
    # row by row, so that LLVM vectorises along the state; each element still sums its k
    # products from 0.0 in the order i = 0, 1, ..., k - 1 (bit-identical to a column at a time)
    n = D.shape[1]
    for j in range(k):
        out = tmp[j]
        for c in range(n):
            out[c] = 0.0
        for i in range(k):
            r = RU[i, j]
            d = D[i]
            for c in range(n):
                out[c] += r * d[c]
    for j in range(k):
        for c in range(n):
            D[j, c] = tmp[j, c]


@njit
def _rms_scaled(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        x = v[i] / scale[i]
        s += x * x
    return math.sqrt(s / v.shape[0])


#: the slots of BDFState.scal: whether started, then the scalars the step loop carries
(_BS_STARTED, _BS_T, _BS_H, _BS_ORDER, _BS_NEQUAL, _BS_LUOK, _BS_LUC, _BS_JACCUR, _BS_RATE, _BS_STEPS, _BS_NFEV, _BS_NACC,
 _BS_NREJ, _BS_IOUT, _BS_NEWTON_TOL) = range(15)

#: everything :func:`bdf_resume` carries from one step to the next: the scalars (slots _BS_*),
#: the difference array D, the Jacobian J, the factorised reduced W matrix (W, piv) and y; then
#: its scratch arrays (evaluation and Jacobian workspaces, the order-change matrices R, U, RU
#: and a scratch of D's first rows, the rows of ``vec`` (see _BV_*), a reduced vector), so that the integrator
#: itself allocates nothing and is compiled without numba's reference counting (which at every
#: call of the state derivative counted references to each array of the model's and the
#: inputs' tuples: most of the integrator's compile time)
BDFState = namedtuple("BDFState", ["scal", "D", "J", "W", "piv", "y", "ws", "jws", "R", "Um", "RU", "ctmp", "vec", "wtmp", "dummy"])
#: the rows of BDFState.vec
(_BV_F, _BV_YPRED, _BV_YNEW, _BV_PSI, _BV_DCOR, _BV_DY, _BV_SCALE, _BV_YTMP, _BV_FTMP) = range(9)


def bdf_newton_tol(rtol, newton_tol=None):
    """The Newton iteration's tolerance on the estimated error of its iterate, in units of the
    error weights atol + rtol |y| (the local error test passes at 1 / error constant, 3-10 in
    those units). ``newton_tol`` None: scipy's rule, max(10 eps / rtol, min(0.03, sqrt(rtol))),
    which at tight tolerances asks the iteration for far less than a thousandth of the local
    error (1.7e-3 at the braking's rtol 3e-6). CVODE converges at a tenth of its local error
    test (Hindmarsh et al. 2005, ACM TOMS 31:363, nlscoef 0.1), 0.3-1 in these units."""
    if newton_tol is None:
        return max(10.0 * 2.2e-16 / rtol, min(0.03, math.sqrt(rtol)))
    if not (newton_tol > 0.0 and math.isfinite(newton_tol)):
        raise ValueError(f"newton_tol must be a positive number, got {newton_tol!r}")
    return max(10.0 * 2.2e-16 / rtol, float(newton_tol))


def new_bdf_state(n, rtol, newton_tol=None):
    """A fresh :data:`BDFState` for a state of size n (not started), for an integration at
    ``rtol`` with the Newton tolerance :func:`bdf_newton_tol` (rtol, newton_tol), which the
    kernel reads from it. Made in Python, once per
    integration: compiling it cost a cold start about 1 s (benchmarks/compile_profile.py), and
    its arrays have the very types the compiled constructors give them."""
    k = BDF_MAX_ORDER + 1
    scal = np.zeros(16)
    scal[_BS_NEWTON_TOL] = bdf_newton_tol(rtol, newton_tol)
    return BDFState(scal, np.zeros((BDF_MAX_ORDER + 3, n)), np.empty((n, n)), np.empty((n - NQ, n - NQ)),
                    np.zeros(n - NQ, dtype=np.int64), np.empty(n), new_workspace.py_func(), new_jacobian_workspace.py_func(),
                    np.empty((k, k)), np.empty((k, k)), np.empty((k, k)), np.empty((k, n)), np.empty((9, n)), np.empty(n - NQ),
                    np.empty(1))


@njit_noalloc
def bdf_resume_kernel(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, counters, trace, S, iout_stop,
                      f_eval, f_jac):
    """Integrate with the variable-order (1-5) numerical differentiation formulas (NDF) of
    Shampine & Reichelt (1997, SIAM J. Sci. Comput. 18:1; MATLAB's ode15s), in the form of
    scipy.integrate's BDF: a quasi-constant step size, the solution kept as backward differences
    D, a simplified Newton iteration with the Jacobian reused until it fails to converge, and
    the order and step chosen from the error estimates of orders k - 1, k and k + 1.

    Each Newton iteration costs one evaluation; the W matrix I - c J is solved through its
    15 x 15 Schur complement as in :func:`ros34pw2`. The Jacobian is the analytic one
    (:func:`footwell.numerics.jacobian.jacobian`, about three evaluations' cost; its rows of dq/dt = qd are exactly [0, I, 0], which the reduced W solve relies on), counted as one evaluation in ``nfev``. Outputs by the BDF's interpolating polynomial through the last k + 1 points,
    which does not overshoot in the stiff components (it interpolates solution values, not
    derivatives). Same arguments and returns as :func:`dopri5`, plus ``counters`` (4,), to
    which it adds the Jacobians, Newton iterations, factorisations and Newton failures, and
    ``trace`` (k, 3) (k = 0 for none; no default value, because numba's disk cache misses on an
    omitted array argument in every new process), in whose first k rows it writes every attempted step (t, h, kind: 1 + order
    / 10 accepted, 2 rejected by the error test, 3 by a Newton failure) for diagnosis.

    ``f_eval`` and ``f_jac`` are :func:`~footwell.numerics.rhs.evaluate` and
    :func:`~footwell.numerics.jacobian.jacobian_of_evaluated` as function pointers
    (footwell.numerics.kernel_pointers), so that their code is not compiled into this one's;
    :func:`bdf_resume` passes them.

    ``S`` (a :data:`BDFState` from :func:`new_bdf_state`) holds everything carried from one
    step to the next. The run pauses between two steps, with code PAUSED, once the outputs up to
    row ``iout_stop`` are written; called again with the same arguments it goes on exactly
    where it stopped, so a run in pieces is bit-identical to one in one go (that lets the outputs
    of the rows already written be computed while it integrates on). Counts are totals.

    The Newton iteration stops when the estimated error of its iterate, rate / (1 - rate) times
    the last correction's norm, is below newton_tol (scipy's test), the tolerance S was made
    with (:func:`new_bdf_state`, :func:`bdf_newton_tol`). After the first iteration,
    whose own rate is not known yet, the rate last measured with the same factorised W stands in
    for it, as CVODE's crate does (Hindmarsh et al. 2005, ACM TOMS 31:363); a new factorisation
    forgets it. That saves a second evaluation in steps whose first correction is already small.

    Contact onsets and releases are not located as events: an experiment that cut every step
    at them and restarted at order 1 took 60 % more evaluations in the crashes
    (docs/performance.md; its code is in commit 213c0e9, method bdf_events).
    """
    n = x0.shape[0]
    nout = t_out.shape[0]
    dummy, ws, jws = S.dummy, S.ws, S.jws
    gamma = BDF_GAMMA
    alpha = BDF_ALPHA
    econst = BDF_ERROR_CONST
    R, Um, RU, ctmp, wtmp = S.R, S.Um, S.RU, S.ctmp, S.wtmp
    v = S.vec
    f, ypred, ynew, psi, dcor = v[_BV_F], v[_BV_YPRED], v[_BV_YNEW], v[_BV_PSI], v[_BV_DCOR]
    dy, scale, ytmp, ftmp = v[_BV_DY], v[_BV_SCALE], v[_BV_YTMP], v[_BV_FTMP]
    D, J, W, piv, y, sc = S.D, S.J, S.W, S.piv, S.y, S.scal
    newton_tol = sc[_BS_NEWTON_TOL]
    err = 0.0
    if sc[_BS_STARTED] == 0.0:
        for i in range(n):
            y[i] = x0[i]
        t = t0
        nfev = 0
        iout = _fill_remaining(0, y, x_out, t_out, t0)
        if f_eval(t, y, m, inp, ws, f, dummy) != STATUS_OK:
            return RHS_FAILED, iout, t, -1, 1, 0, 0
        nfev += 1
        h = _initial_step(h0, y, f, rtol, atol, h_max)
        for i in range(n):
            D[0, i] = y[i]
            D[1, i] = f[i] * h
        if f_eval(t, y, m, inp, ws, f, jws.out1) != STATUS_OK or f_jac(t, y, m, inp, ws, jws, f, J) != STATUS_OK:
            return RHS_FAILED, iout, t, -1, nfev, 0, 0
        nfev += 1
        counters[0] += 1
        sc[_BS_STARTED] = 1.0
        order, n_equal, lu_ok, lu_c, jac_current, rate_mem = 1, 0, False, -1.0, True, -1.0
        steps, nacc, nrej = 0, 0, 0
    else:
        t, h, order, n_equal = sc[_BS_T], sc[_BS_H], int(sc[_BS_ORDER]), int(sc[_BS_NEQUAL])
        lu_ok, lu_c, jac_current, rate_mem = sc[_BS_LUOK] != 0.0, sc[_BS_LUC], sc[_BS_JACCUR] != 0.0, sc[_BS_RATE]
        steps, nfev, nacc, nrej, iout = int(sc[_BS_STEPS]), int(sc[_BS_NFEV]), int(sc[_BS_NACC]), int(sc[_BS_NREJ]), int(sc[_BS_IOUT])
    while t < t_end:
        if iout >= iout_stop:
            # paused between two steps: everything the next call needs is in S
            sc[_BS_T], sc[_BS_H], sc[_BS_ORDER], sc[_BS_NEQUAL] = t, h, order, n_equal
            sc[_BS_LUOK], sc[_BS_LUC], sc[_BS_JACCUR], sc[_BS_RATE] = 1.0 if lu_ok else 0.0, lu_c, 1.0 if jac_current else 0.0, rate_mem
            sc[_BS_STEPS], sc[_BS_NFEV], sc[_BS_NACC], sc[_BS_NREJ], sc[_BS_IOUT] = steps, nfev, nacc, nrej, iout
            return PAUSED, iout, t, -1, nfev, nacc, nrej
        if steps >= max_steps:
            return MAX_STEPS, iout, t, -1, nfev, nacc, nrej
        steps += 1
        if h > h_max:
            _bdf_change_d(D, order, h_max / h, R, Um, RU, ctmp)
            h = h_max
            n_equal = 0
            lu_ok = False
        accepted = False
        while not accepted:
            if h < H_MIN:
                return STEP_TOO_SMALL, iout, t, -1, nfev, nacc, nrej
            t_new = t + h
            if t_new > t_end or t_end - t_new < H_MIN:
                t_new = t_end
                _bdf_change_d(D, order, (t_new - t) / h, R, Um, RU, ctmp)
                n_equal = 0
                lu_ok = False
                h = t_new - t
            # row by row of D, so that LLVM vectorises along the state; each element sums from
            # 0.0 in the order k = 0, 1, ... as one at a time would (bit-identical)
            for i in range(n):
                ypred[i] = 0.0
                psi[i] = 0.0
            for k in range(order + 1):
                dk = D[k]
                for i in range(n):
                    ypred[i] += dk[i]
            for k in range(1, order + 1):
                dk = D[k]
                gk = gamma[k]
                for i in range(n):
                    psi[i] += dk[i] * gk
            ia = alpha[order]
            for i in range(n):
                scale[i] = atol[i] + rtol * abs(ypred[i])
                psi[i] = psi[i] / ia
            c = h / alpha[order]
            converged = False
            n_iter = 0
            while True:
                if not lu_ok or lu_c != c:
                    if not _factor_reduced_w(J, 1.0 / c, NQ, W, piv):
                        return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
                    counters[2] += 1
                    rate_mem = -1.0
                    lu_ok = True
                    lu_c = c
                # simplified Newton: (I - c J) dy = c f(y) - psi - d
                for i in range(n):
                    ynew[i] = ypred[i]
                    dcor[i] = 0.0
                dy_norm_old = -1.0
                converged = False
                n_iter = 0
                for k in range(BDF_NEWTON_MAXITER):
                    n_iter = k + 1
                    st = f_eval(t_new, ynew, m, inp, ws, ftmp, dummy)
                    nfev += 1
                    counters[1] += 1
                    if st != STATUS_OK:
                        break
                    for i in range(n):
                        dy[i] = (c * ftmp[i] - psi[i] - dcor[i]) / c
                    _solve_reduced_w(J, 1.0 / c, NQ, W, piv, dy, wtmp)
                    dy_norm = _rms_scaled(dy, scale)
                    rate = -1.0 if dy_norm_old < 0.0 else dy_norm / dy_norm_old
                    if rate >= 0.0:
                        rate_mem = rate
                    if rate >= 0.0 and (rate >= 1.0 or rate ** (BDF_NEWTON_MAXITER - k) / (1.0 - rate) * dy_norm > newton_tol):
                        break
                    for i in range(n):
                        ynew[i] += dy[i]
                        dcor[i] += dy[i]
                    # after one iteration, the rate of the last iterations with this Jacobian
                    # stands in for the unknown one (CVODE's crate, Hindmarsh et al. 2005)
                    r_conv = rate if rate >= 0.0 else (rate_mem if BDF_RATE_MEMORY else -1.0)
                    if dy_norm == 0.0 or (0.0 <= r_conv < 1.0 and r_conv / (1.0 - r_conv) * dy_norm < newton_tol):
                        converged = True
                        break
                    dy_norm_old = dy_norm
                if converged or jac_current:
                    break
                # not converged with an old Jacobian: a new one at the predicted state
                if (f_eval(t_new, ypred, m, inp, ws, f, jws.out1) != STATUS_OK
                        or f_jac(t_new, ypred, m, inp, ws, jws, f, J) != STATUS_OK):
                    return RHS_FAILED, iout, t, -1, nfev, nacc, nrej
                nfev += 1
                counters[0] += 1
                jac_current = True
                lu_ok = False
            if not converged:
                counters[3] += 1
                k_tr = nacc + nrej
                if k_tr < trace.shape[0]:
                    trace[k_tr, 0] = t
                    trace[k_tr, 1] = h
                    trace[k_tr, 2] = 3.0
                _bdf_change_d(D, order, 0.5, R, Um, RU, ctmp)
                h *= 0.5
                n_equal = 0
                lu_ok = False
                nrej += 1
                continue
            safety = 0.9 * (2 * BDF_NEWTON_MAXITER + 1) / (2 * BDF_NEWTON_MAXITER + n_iter)
            for i in range(n):
                scale[i] = atol[i] + rtol * abs(ynew[i])
                dy[i] = econst[order] * dcor[i]
            err = _rms_scaled(dy, scale)
            if not math.isfinite(err) or err > 1.0:
                fac = 0.2 if not math.isfinite(err) else max(0.2, safety * err ** (-1.0 / (order + 1)))
                k_tr = nacc + nrej
                if k_tr < trace.shape[0]:
                    trace[k_tr, 0] = t
                    trace[k_tr, 1] = h
                    trace[k_tr, 2] = 2.0
                _bdf_change_d(D, order, fac, R, Um, RU, ctmp)
                h *= fac
                n_equal = 0
                nrej += 1
            else:
                accepted = True
        # accepted: outputs from the interpolating polynomial of the new point's differences
        k_tr = nacc + nrej
        if k_tr < trace.shape[0]:
            trace[k_tr, 0] = t
            trace[k_tr, 1] = h
            trace[k_tr, 2] = 1.0 + 0.1 * order
        n_equal += 1
        nacc += 1
        jac_current = False
        t_old = t
        t = t_new
        for i in range(n):
            D[order + 2, i] = dcor[i] - D[order + 1, i]
            D[order + 1, i] = dcor[i]
        for k in range(order, -1, -1):
            for i in range(n):
                D[k, i] += D[k + 1, i]
        while iout < nout and t_out[iout] <= t:
            # y(tq) = D0 + sum_j D_j prod_{l<j} (tq - t_n + l h) / ((l + 1) h)
            p = 1.0
            for i in range(n):
                x_out[iout, i] = D[0, i]
            for j in range(order):
                p *= (t_out[iout] - (t - h * j)) / (h * (1 + j))
                for i in range(n):
                    x_out[iout, i] += D[j + 1, i] * p
            iout += 1
        for i in range(n):
            y[i] = ynew[i]
        bad = _check_state(y, bounds)
        if bad >= 0:
            return (NONFINITE_STATE if bad < n else OUT_OF_BOUNDS), iout, t, bad, nfev, nacc, nrej
        if n_equal < order + 1:
            continue
        em = math.inf
        ep = math.inf
        if order > 1:
            for i in range(n):
                dy[i] = econst[order - 1] * D[order, i]
            em = _rms_scaled(dy, scale)
        if order < BDF_MAX_ORDER:
            for i in range(n):
                dy[i] = econst[order + 1] * D[order + 2, i]
            ep = _rms_scaled(dy, scale)
        fm = em ** (-1.0 / order) if em > 0.0 else math.inf
        fk = err ** (-1.0 / (order + 1)) if err > 0.0 else math.inf
        fp = ep ** (-1.0 / (order + 2)) if ep > 0.0 else math.inf
        best = fk
        delta = 0
        if fm > best:
            best = fm
            delta = -1
        if fp > best:
            best = fp
            delta = 1
        order += delta
        fac = min(10.0, safety * best)
        h *= fac
        _bdf_change_d(D, order, fac, R, Um, RU, ctmp)
        n_equal = 0
        lu_ok = False
    return SUCCESS, iout, t, -1, nfev, nacc, nrej

def bdf_resume(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, counters, trace, S, iout_stop):
    """:func:`bdf_resume_kernel` with the compiled state derivative and Jacobian for the types of
    ``m`` and ``inp`` (same arguments and returns, without the two function pointers)."""
    f_eval, f_jac = pointers_for(m, inp)
    return bdf_resume_kernel(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, counters,
                             trace, S, iout_stop, f_eval, f_jac)


def bdf(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, counters, trace, newton_tol=None):
    """:func:`bdf_resume` in one go, from a fresh state: same arguments and returns as
    :func:`dopri5`, plus ``counters`` and ``trace`` (see bdf_resume) and the Newton tolerance
    (:func:`bdf_newton_tol`). A Python function: a compiled wrapper would compile bdf_resume's
    code a second time (numba links callees in)."""
    return bdf_resume(t0, x0, t_end, t_out, m, inp, rtol, atol, h0, h_max, max_steps, bounds, x_out, counters, trace,
                      new_bdf_state(x0.shape[0], rtol, newton_tol), t_out.shape[0])
