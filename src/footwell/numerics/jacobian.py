"""Exact analytic Jacobian df/dx of the compiled state derivative (:func:`footwell.numerics.rhs.evaluate`).

State x (24) = [q (9), qd (9), lce (6)], f = [qd, qdd, v_ce]. :func:`jacobian` writes
dx = f(t, x) (by calling ``evaluate`` itself, so dx is bit-identical) and J = df/dx (24 x 24,
dense, row i = component i of f, column k = state k). Units: J[i, k] has the units of f_i over
those of x_k (e.g. qdd per rad in 1/s^2, v_ce per L_CEopt in 1/s). Time enters only through the
vehicle's motion (surface displacement vd and velocity vv), which does not depend on x.

Conventions (those of the physics modules): SI units throughout; angles counter-clockwise
positive, joint angles relative to the parent; generalised forces are work-conjugate to q
(N for x, y; N m for the angles); penetration p > 0 inside a surface and pdot > 0 while
penetrating deeper, both relative to the moving interior; forces on the body.

Derivation
----------
Rows 0-8: dq/dt = qd, so J = [0, I, 0].

Rows 9-17 (accelerations). Write the equations of motion as a residual of generalised forces,

    R(x, qdd) = Q_ext(x, t) + tau(q, lce) - (M(q) qdd + C(q, qd)) = 0,

where Q_ext are the generalised forces of gravity, contacts and belts, tau the passive and
muscle joint torques. By d'Alembert, M qdd + C = sum_s J_s^T m_s a_s + e_s I_s alpha_s, so R is
the generalised force of all loads on every segment s including the inertial ones,
F_c = -m_s (g e_y + a_c) at its centre of mass c and the pure moment -I_s alpha_s. Since
dR/dqdd = -M, implicit differentiation gives

    d(qdd)/dx = M^-1 dR/dx |_(qdd fixed),

i.e. M^-1 (dQ/dx - (dM/dq) qdd - dC/dx): one Cholesky solve per column with the factor that
``evaluate`` left in ws.M.

dR/dx is summed segment by segment. For angle coordinate j (joint centre O_j = origin of
segment j - 2, subtree T_j): R_j = sum_(s in T_j) mo_s - O_j x f_T, R_x, R_y = f_T(root), with
f_s the total force on s and mo_s its moment about the world origin (the form of
skeleton_gait2d.generalized_forces_from_segment_loads; x is the planar cross product
a x b = a_x b_y - a_y b_x, z the unit normal to the plane, z x r = (-r_y, r_x)). Then

    dR_j = sum_(T_j) dmo_s - dO_j x f_T - O_j x df_T,   dmo_s = dmo'_s + dO_s x f_s + O_s x df_s,

with mo'_s the moment about the segment's own origin O_s. Kinematic derivatives (k an angle
coordinate on the chain of s, chain(s) = the angles that rotate s; everything else zero):

* a point P = O_s + l fixed to s: dl/dq_k = z x l, dP/dq_k = z x (P - O_k) = z x l + z x (O_s - O_k),
  dP/dq_x = e_x, dP/dq_y = e_y; so dl x F = -(l . F) for every k in chain(s) (the term W_s below);
* origin velocities v_O (recursion from the parent p, r = O_s - O_p rotating with p):
  dv_Os/dq_k = dv_Op/dq_k - omega_p r [k in chain(p)], dv_Os/dqd_k = dO_s/dq_k;
* point velocity Pdot = v_Os + omega_s z x l: dPdot/dq_k = dv_Os/dq_k - omega_s l [k in chain(s)],
  dPdot/dqd_k = dP/dq_k;
* origin accelerations with qdd held fixed, a_Os = a_Op + alpha_p z x r - omega_p^2 r:
  da_Os/dq_k = da_Op/dq_k + (-alpha_p r - omega_p^2 z x r) [k in chain(p)],
  da_Os/dqd_k = da_Op/dqd_k - 2 omega_p r [k in chain(p)]; the centre of mass likewise with l
  and segment s's own alpha_s, omega_s.

Contact and belt forces depend on P and Pdot only: F = F(P, Pdot) with K = dF/dP and
D = dF/dPdot (2 x 2). So per point dF/dq_k = K dP/dq_k + D dPdot/dq_k, dF/dqd_k = D dP/dq_k,
and the sums over a segment's points reduce to a few accumulators (SK = sum K, SD = sum D,
A = sum (K z x l - omega D l), B = sum D z x l, their moments l x ..., W = sum l . F), from which
the segment's df and dmo' follow for every coordinate in O(1) each:
  df/dq_k = A + SK z x (O_s - O_k) + SD dv_Os/dq_k,  df/dqd_k = B + SD z x (O_s - O_k),
  dmo'/dq_k = -W + AM + LK . z x (O_s - O_k) + LD . dv_Os/dq_k,
  dmo'/dqd_k = BM + LD . z x (O_s - O_k),
with AM = sum l x (K z x l - omega D l), BM = sum l x (D z x l) and the row vectors
LK = sum l x K, LD = sum l x D (k = x, y: df = SK e_k, SD e_k, dmo' = LK e_k, LD e_k). The
centre-of-mass load -m_s (g e_y + a_c) is added to the same sums with da_c from above. Within one surface n and u are common to all points, so the
loop sums scalars only and K, D, ... are rebuilt from them once per group and surface.

Contact point (surface with unit tangent u, normal n = z x u, moving with the car):
pen = -(P - S) . n, pdot = -(Pdot - V) . n, slip v_t = (Pdot - V) . u; F = F_n n + F_t u with
F_t = -mu F_n v_t / sqrt(v_t^2 + v0^2). With F_n,p = dF_n/dpen, F_n,pd = dF_n/dpdot,
dF_t/dF_n = -mu v_t / s and dF_t/dv_t = -mu F_n v0^2 / s^3 (s = sqrt(v_t^2 + v0^2)), and
w = n + (dF_t/dF_n) u:   K = -F_n,p w n^T,   D = -F_n,pd w n^T + (dF_t/dv_t) u u^T.
Foot law (Wright 1998, regularised): F_n = a p^b + G pdot, G = c p^d (pdot^2 + v^2)^((e-1)/2):
F_n,p = (b a p^b + d G pdot) / p, F_n,pd = G (v^2 + e pdot^2) / (pdot^2 + v^2) (valid on the
regularised region |pdot| < v as everywhere else: one smooth formula). Linear law:
F_n,p = k, F_n,pd = c. Knee bolster law (Hunt-Crossley, the knee option): F_n = k p + lam p pdot,
F_n,p = k + lam pdot, F_n,pd = lam p. Where the point is not within the surface's length, not behind its line
or the force is clamped at 0 the load is zero and so is its derivative (the active branch's
derivative; on a switch itself there is none).
Corner contact (a concave junction, contact_loads.corner_point): d = |P - C|, n = (C - P)/d, so
dn/dP = -(I - n n^T)/d = -u u^T/d (u = (n_y, -n_x)), du/dP = n u^T/d, and with the relative
velocity held dpdot/dP = (v_t/d) u^T, dv_t/dP = -(pdot/d) u^T; hence
K = w (-F_n,p n + F_n,pd (v_t/d) u)^T - ((dF_t/dv_t) pdot + F_n)/d u u^T + (F_t/d) n u^T and
D = -F_n,pd w n^T + (dF_t/dv_t) u u^T (the segment's D with the corner's n, u).

Belt (tension-only spring k (L - L0) along a = anchor - P, on the HAT):
K = -k (I - (L0/L)(I - a^ a^^T)) while stretched, D = 0. With the restraint options (webbing
damping, pretensioner, load limiter; :func:`belt_options_loads`) F = F(L - L0(t), sdot) and
K = e g^T - (F/L)(I - e e^T), g = -F_s e - (F_r/L) adot_perp, D = -F_r e e^T.

Joint torques: passive moments M = const + sum sign exp(c0 + cH phiH + cK phiK + cA phiA)
(phi in degrees, phiH = q_hip, phiK = -q_knee, phiA = -q_ankle), differentiated term by term.
Muscle k: L_m = L_muscle - sum MA (q - q_ref), SEE elongation u = L_m - lce L_CEopt - L_slack,
F_SEE = k1 u + k2 u^2 (u > 0): dF/dq_j = -F' MA_j, dF/dlce = -F' L_CEopt; torques MA_j Fmax F_SEE.

Rows 18-23 (CE velocities). The balance Phi(v) = g fV(v) + beta v - F_SEE = 0, g = act fL(lce)
tau(lce), gives dv/dF_SEE = 1 / (g fV'(v) + beta), dv/dg = -fV(v) / (g fV'(v) + beta), with fV'
of the branch that ce_velocity took (shortening when F_SEE < g: fV' = Vmax (1 + 1/A) /
(Vmax - v/A)^2; lengthening: fV' = c3 (gmax - 1) / (v + c3)^2; equal at v = 0). In rhs the
shortening velocity is v tau, so there dv_ce = tau dv + v dtau. dg/dlce = act (fL' tau + fL tau').

Cost: one ``evaluate`` (which also leaves the frames, the centres of mass and the Cholesky
factor in ``ws``), one more pass over the contact points (the loaded ones' laws evaluated again
with their slopes), O(1) work per segment and coordinate, and the triangular solves for all 24
columns at once: about 3 evaluations (benchmarks/jacobian.py; the finite-difference Jacobian of
the integrators costs 25). Allocates nothing (scratch in a :data:`JacobianWorkspace`); compiled
without numba's reference counting like ``evaluate``.
Tested against Richardson-extrapolated central differences in tests/unit/test_jacobian.py.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from footwell.model.assembly import LAW_FOOT, LAW_KNEE
from footwell.model.layout import NMUS, NQ, NX
from footwell.numerics.compile import njit, njit_inline, njit_noalloc, njit_pointer_target, pruned_when_none
from footwell.numerics.contact_loads import corner_point
from footwell.numerics.rhs import STATUS_OK, belt_rest_length_now, evaluate, restraint_options_on
from footwell.physics.activation_dynamics import activation_interval, activation_now
from footwell.physics.muscle_hill_gerritsen1998 import ce_velocity
from footwell.physics.passive_riener_edrich1999 import RAD2DEG
from footwell.physics.skeleton_gait2d import IN_CHAIN, NSEG, PARENT, SEG_COORD
from footwell.physics.vehicle_pulse import vehicle_motion

#: number of per-segment accumulators of the point loads (contacts, belts); layout below
_NACC = 21
_F = 0  # force (2)
_W = 2  # sum l . F
_SK = 3  # sum K, row-major (4)
_SD = 7  # sum D (4)
_A = 11  # sum K z x l - omega D l (2)
_B = 13  # sum D z x l (2)
_LK = 15  # sum l x K (row, 2)
_LD = 17  # sum l x D (row, 2)
_AM = 19  # sum l x (K z x l - omega D l)
_BM = 20  # sum l x (D z x l)

_NQD = 2 * NQ  # columns q and qd

#: scratch arrays of :func:`jacobian` (one per caller, never shared between threads)
JacobianWorkspace = namedtuple(
    "JacobianWorkspace",
    ["out1", "acc", "jo", "dov", "dao", "ao", "alpha", "fseg", "df", "dmo", "dR"],
)


@njit
def new_jacobian_workspace():
    """A fresh :data:`JacobianWorkspace`."""
    return JacobianWorkspace(
        np.empty(1),
        np.empty((NSEG, _NACC)),
        np.empty((NSEG, 2, NQ)),
        np.empty((NSEG, 2, NQ)),
        np.empty((NSEG, 2, _NQD)),
        np.empty((NSEG, 2)),
        np.empty(NSEG),
        np.empty((NSEG, 2)),
        np.empty((NSEG, 2, _NQD)),
        np.empty((NSEG, _NQD)),
        np.empty((NQ, NX)),
    )


@njit_inline
def law_slopes(law, k, c, pen, pr, fa, fb, fc, fd, fe, fv2):
    """(F_n, F_n,p, F_n,pd) of a point's law (foot, knee bolster or linear; k, c its cp_k,
    cp_c) at penetration pen > 0 and rate pr; all 0 where the force is clamped at 0."""
    if law == LAW_FOOT:
        lp = math.log(pen)
        elastic = fa * math.exp(fb * lp)
        r2 = pr * pr + fv2
        gdm = fc * math.exp(fd * lp + 0.5 * (fe - 1.0) * math.log(r2))
        fn = elastic + gdm * pr
        if fn <= 0.0:
            return 0.0, 0.0, 0.0
        return fn, (fb * elastic + fd * gdm * pr) / pen, gdm * (fv2 + fe * pr * pr) / r2
    if law == LAW_KNEE:
        fn = k * pen + c * pen * pr
        if fn <= 0.0:
            return 0.0, 0.0, 0.0
        return fn, k + c * pr, c * pen
    fn = k * pen + c * pr
    if fn <= 0.0:
        return 0.0, 0.0, 0.0
    return fn, k, c


@njit_inline
def add_point_load(a, lx, ly, fx, fy, k00, k01, k10, k11, d00, d01, d10, d11, om, wsurf):
    """Add one point load F at P = O_s + l with K = dF/dP (velocity relative to the surface held)
    and D = dF/dPdot to the segment's accumulators ``a``; om = omega_s - W and wsurf = W, the
    surface's angular velocity (whose field V(P) adds -W D Z to dF/dP, see the surface loop)."""
    zx = -ly  # z x l
    zy = lx
    cax = k00 * zx + k01 * zy - om * (d00 * lx + d01 * ly)
    cay = k10 * zx + k11 * zy - om * (d10 * lx + d11 * ly)
    cbx = d00 * zx + d01 * zy
    cby = d10 * zx + d11 * zy
    # K' = K - W D Z (Z = [[0, -1], [1, 0]])
    q00 = k00 - wsurf * d01
    q01 = k01 + wsurf * d00
    q10 = k10 - wsurf * d11
    q11 = k11 + wsurf * d10
    a[_F] += fx
    a[_F + 1] += fy
    a[_W] += lx * fx + ly * fy
    a[_SK] += q00
    a[_SK + 1] += q01
    a[_SK + 2] += q10
    a[_SK + 3] += q11
    a[_SD] += d00
    a[_SD + 1] += d01
    a[_SD + 2] += d10
    a[_SD + 3] += d11
    a[_A] += cax
    a[_A + 1] += cay
    a[_B] += cbx
    a[_B + 1] += cby
    a[_LK] += lx * q10 - ly * q00
    a[_LK + 1] += lx * q11 - ly * q01
    a[_LD] += lx * d10 - ly * d00
    a[_LD + 1] += lx * d11 - ly * d01
    a[_AM] += lx * cay - ly * cax
    a[_BM] += lx * cby - ly * cbx


def _no_belt_options_loads(options, t, b, lx, ly, bx, by, blen, kb, rest, om, ovel, vv, inp, a):
    return False


@pruned_when_none(_no_belt_options_loads)
def belt_options_loads_if_any(options, t, b, lx, ly, bx, by, blen, kb, rest, om, ovel, vv, inp, a):
    """:func:`belt_options_loads` when a restraint option is on (then True), else nothing (False:
    the caller adds the paper's belt). ``options`` is ``inp.belt_force_limit``, None when no
    option is on: numba then compiles the call as False (compile.pruned_when_none)."""
    if not restraint_options_on(inp):
        return False
    belt_options_loads(t, b, lx, ly, bx, by, blen, kb, rest, om, ovel, vv, inp, a)
    return True


@njit_noalloc  # a call of its own: only the restraint options use it, and inlining it cost compile time
def belt_options_loads(t, b, lx, ly, bx, by, blen, kb, rest, om, ovel, vv, inp, a):
    """Add belt b's force with the restraint options and its K, D to the HAT's accumulators ``a``.

    The belt attaches at P = O_HAT + l and pulls along e = a^ (a = anchor - P, length L) with
    F = F(s, sdot) (contact_laws.belt_force): s = L - L0(t), sdot = e . adot - dL0/dt with
    adot = V - Pdot. Then dL/dP = -e^T, dsdot/dP = -adot_perp^T / L (adot_perp = adot - (e . adot) e),
    dsdot/dPdot = -e^T, de/dP = -(I - e e^T) / L, so with F_s = dF/ds, F_r = dF/dsdot (of the
    branch taken: k and c while stretched, 0 where clamped at 0 or capped at F_lim):
        K = e g^T - (F / L)(I - e e^T),  g = -F_s e - (F_r / L) adot_perp,   D = -F_r e e^T.
    (Neither option: F_s = k, F_r = 0, the paper's K above.)"""
    rest_now, rest_rate = belt_rest_length_now(t, b, rest, inp)
    stretch = blen - rest_now
    if stretch <= 0.0:
        return
    ex = bx / blen
    ey = by / blen
    adx = vv - (ovel[0, 0] - om * ly)  # adot = V - Pdot
    ady = -(ovel[0, 1] + om * lx)
    f = kb * stretch
    f_s = kb
    f_r = 0.0
    if inp.belt_damping_on:
        c = inp.belt_damping[b]
        f += c * ((ex * adx + ey * ady) - rest_rate)
        f_r = c
        if f < 0.0:
            f = 0.0
            f_s = 0.0
            f_r = 0.0
    if inp.limiter_on and f > inp.belt_force_limit[b]:
        f = inp.belt_force_limit[b]
        f_s = 0.0
        f_r = 0.0
    if f <= 0.0:
        return
    ead = ex * adx + ey * ady
    apx = adx - ead * ex  # adot_perp
    apy = ady - ead * ey
    gx = -f_s * ex - f_r * apx / blen
    gy = -f_s * ey - f_r * apy / blen
    fl = f / blen
    k00 = ex * gx - fl * (1.0 - ex * ex)
    k01 = ex * gy + fl * ex * ey
    k10 = ey * gx + fl * ex * ey
    k11 = ey * gy - fl * (1.0 - ey * ey)
    d00 = -f_r * ex * ex
    d01 = -f_r * ex * ey
    d11 = -f_r * ey * ey
    # D is symmetric here; the belt's anchor moves with the car without turning (W = 0)
    add_point_load(a, lx, ly, f * ex, f * ey, k00, k01, k10, k11, d00, d01, d01, d11, om, 0.0)


def _no_corner_jacobian_loads(corners, m, cs, sn, origin, omega, ovel, pose, acc):
    return None


@pruned_when_none(_no_corner_jacobian_loads)
def corner_jacobian_loads_if_any(corners, m, cs, sn, origin, omega, ovel, pose, acc):
    """:func:`corner_jacobian_loads` when there are corners (``corners`` is ``m.corners``). With the
    corner contact off ``corners`` is None, and numba compiles the call as nothing
    (compile.pruned_when_none): the paper's model compiles without it."""
    if corners.shape[0] == 0:
        return
    corner_jacobian_loads(m, cs, sn, origin, omega, ovel, pose, acc)


@njit_noalloc
def corner_jacobian_loads(m, cs, sn, origin, omega, ovel, pose, acc):
    """Add every corner contact's load and its K, D (contact_loads.corner_point; the module
    docstring) to the segments' accumulators ``acc``, group by group."""
    groups = m.cp_groups
    frame = m.surf_frame
    fl = m.foot_law
    fa, fb, fc, fd, fe, fv = fl[0], fl[1], fl[2], fl[3], fl[4], fl[5]
    fv2 = fv * fv
    cp_seg = m.cp_seg
    cp_xy = m.cp_xy
    cp_law = m.cp_law
    cp_k = m.cp_k
    cp_c = m.cp_c
    mu = m.mu
    v02 = m.v_friction * m.v_friction
    for g in range(groups.shape[0]):
        i0 = groups[g, 0]
        i1 = groups[g, 1]
        s = cp_seg[i0]
        c = cs[s]
        sg = sn[s]
        ox = origin[s, 0]
        oy = origin[s, 1]
        a = acc[s]
        # corner contacts (contact_loads.corner_point): d = |P - C|, n = (C - P)/d, u = (n_y, -n_x),
        # rates relative to surface b's field. With dn/dP = -u u^T/d, du/dP = n u^T/d,
        # dpdot/dP = (v_t/d) u^T, dv_t/dP = -(pdot/d) u^T (relative velocity held):
        #   K = w (-F_n,p n + F_n,pd (v_t/d) u)^T - ((dFt/dvt) pdot + F_n)/d u u^T + (F_t/d) n u^T,
        #   D = -F_n,pd w n^T + (dFt/dvt) u u^T   (w = n + dFt/dFn u, as for a segment)
        for k in range(m.corners.shape[0]):
            ka = m.corners[k, 0]
            kb = m.corners[k, 1]
            if ka < groups[g, 2] or ka >= groups[g, 3] or kb < groups[g, 2] or kb >= groups[g, 3]:
                continue
            wsurf = pose[kb, 8]
            for i in range(i0, i1):
                lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]
                ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                px = ox + lx
                py = oy + ly
                dd, nx, ny = corner_point(pose, frame, ka, kb, px, py)
                if dd <= 0.0:
                    continue
                rvx = ovel[s, 0] - omega[s] * ly - (pose[kb, 6] - wsurf * (py - pose[kb, 5]))
                rvy = ovel[s, 1] + omega[s] * lx - (pose[kb, 7] + wsurf * (px - pose[kb, 4]))
                pr = -(rvx * nx + rvy * ny)
                fn, fp, fpd = law_slopes(cp_law[i], cp_k[i], cp_c[i], dd, pr, fa, fb, fc, fd, fe, fv2)
                if fn <= 0.0:
                    continue
                ux = ny
                uy = -nx
                vt = rvx * ux + rvy * uy
                isq = 1.0 / math.sqrt(vt * vt + v02)
                ft_fn = -mu * vt * isq
                ft = ft_fn * fn
                ftv = -mu * fn * v02 * isq * isq * isq
                wx = nx + ft_fn * ux
                wy = ny + ft_fn * uy
                gx = -fp * nx + fpd * vt / dd * ux
                gy = -fp * ny + fpd * vt / dd * uy
                cuu = -(ftv * pr + fn) / dd
                cnu = ft / dd
                add_point_load(a, lx, ly, fn * nx + ft * ux, fn * ny + ft * uy,
                               wx * gx + cuu * ux * ux + cnu * nx * ux, wx * gy + cuu * ux * uy + cnu * nx * uy,
                               wy * gx + cuu * uy * ux + cnu * ny * ux, wy * gy + cuu * uy * uy + cnu * ny * uy,
                               -fpd * wx * nx + ftv * ux * ux, -fpd * wx * ny + ftv * ux * uy,
                               -fpd * wy * nx + ftv * uy * ux, -fpd * wy * ny + ftv * uy * uy,
                               omega[s] - wsurf, wsurf)


def jacobian(t, x, m, inp, ws, jws, dx, J):
    """Write dx = f(t, x) into ``dx`` (24,) and J = df/dx into ``J`` (24, 24).

    ``ws`` is an evaluation :data:`~footwell.numerics.rhs.Workspace`, ``jws`` a
    :data:`JacobianWorkspace`. Returns the status of ``evaluate`` (J is not written unless
    STATUS_OK). At a switch of the model (a contact point exactly on a surface or its ends, a
    clamp, a branch of a muscle curve) the derivative of the branch taken is returned.

    The two compiled steps, ``evaluate(t, x, m, inp, ws, dx, jws.out1)`` and
    :func:`jacobian_of_evaluated`; compiled code calls them in turn itself (see
    footwell.numerics.kernel_pointers for why the Jacobian's code does not call ``evaluate``).
    """
    st = evaluate(t, x, m, inp, ws, dx, jws.out1)
    if st != STATUS_OK:
        return st
    return jacobian_of_evaluated(t, x, m, inp, ws, jws, dx, J)


@njit_pointer_target
def jacobian_of_evaluated(t, x, m, inp, ws, jws, dx, J):
    """J = df/dx into ``J`` (24, 24) at (t, x), right after ``evaluate(t, x, m, inp, ws, dx,
    jws.out1)`` returned STATUS_OK: it reads what that evaluation left in ``dx``, ``ws`` and
    ``jws.out1`` (the accelerations, frames, centres of mass, Cholesky factor and forces).
    Returns STATUS_OK. Not calling ``evaluate`` itself keeps its compiled code out of this
    function's (numba links a callee's code into every caller and compiles it again there).
    """
    qd = x[NQ : 2 * NQ]
    origin = ws.origin
    omega = ws.omega
    ovel = ws.ovel
    cs = ws.cs
    sn = ws.sn
    com = ws.com
    L = ws.M  # lower triangle: the Cholesky factor left by evaluate
    acc = jws.acc
    jo = jws.jo
    dov = jws.dov
    dao = jws.dao
    ao = jws.ao
    alpha = jws.alpha
    fseg = jws.fseg
    df = jws.df
    dmo = jws.dmo
    dR = jws.dR

    # ---- kinematics: origin Jacobians, origin velocity and acceleration derivatives ----
    for s in range(NSEG):
        p = PARENT[s]
        for k in range(NQ):
            jo[s, 0, k] = 0.0
            jo[s, 1, k] = 0.0
        jo[s, 0, 0] = 1.0
        jo[s, 1, 1] = 1.0
        if p < 0:
            alpha[s] = dx[NQ + SEG_COORD[s]]
            ao[s, 0] = dx[NQ]
            ao[s, 1] = dx[NQ + 1]
            for k in range(NQ):
                dov[s, 0, k] = 0.0
                dov[s, 1, k] = 0.0
            for k in range(_NQD):
                dao[s, 0, k] = 0.0
                dao[s, 1, k] = 0.0
        else:
            alpha[s] = alpha[p] + dx[NQ + SEG_COORD[s]]
            rx = origin[s, 0] - origin[p, 0]
            ry = origin[s, 1] - origin[p, 1]
            wp = omega[p]
            ap = alpha[p]
            w2 = wp * wp
            ao[s, 0] = ao[p, 0] - ap * ry - w2 * rx
            ao[s, 1] = ao[p, 1] + ap * rx - w2 * ry
            for k in range(NQ):
                dov[s, 0, k] = dov[p, 0, k]
                dov[s, 1, k] = dov[p, 1, k]
                dao[s, 0, k] = dao[p, 0, k]
                dao[s, 1, k] = dao[p, 1, k]
                dao[s, 0, NQ + k] = dao[p, 0, NQ + k]
                dao[s, 1, NQ + k] = dao[p, 1, NQ + k]
            for k in range(2, NQ):
                if IN_CHAIN[p, k] > 0.0:
                    o = k - 2  # the segment whose origin is O_k
                    jo[s, 0, k] = -(origin[s, 1] - origin[o, 1])
                    jo[s, 1, k] = origin[s, 0] - origin[o, 0]
                    # r rotates with p: dr/dq_k = z x r
                    dov[s, 0, k] -= wp * rx
                    dov[s, 1, k] -= wp * ry
                    dao[s, 0, k] += -ap * rx + w2 * ry
                    dao[s, 1, k] += -ap * ry - w2 * rx
                    dao[s, 0, NQ + k] -= 2.0 * wp * rx
                    dao[s, 1, NQ + k] -= 2.0 * wp * ry
        for i in range(_NACC):
            acc[s, i] = 0.0

    # ---- contact points: forces and their K = dF/dP, D = dF/dPdot, summed per segment ----
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = ws.pose  # the surfaces' poses at t, left by evaluate
    frame = m.surf_frame
    groups = m.cp_groups
    fl = m.foot_law
    fa, fb, fc, fd, fe, fv = fl[0], fl[1], fl[2], fl[3], fl[4], fl[5]
    fv2 = fv * fv
    cp_seg = m.cp_seg
    cp_xy = m.cp_xy
    cp_law = m.cp_law
    cp_k = m.cp_k
    cp_c = m.cp_c
    mu = m.mu
    v0 = m.v_friction
    v02 = v0 * v0
    for g in range(groups.shape[0]):
        i0 = groups[g, 0]
        i1 = groups[g, 1]
        s = cp_seg[i0]
        c = cs[s]
        sg = sn[s]
        ox = origin[s, 0]
        oy = origin[s, 1]
        foot = cp_law[i0] == LAW_FOOT
        knee = cp_law[i0] == LAW_KNEE
        a = acc[s]
        for j in range(groups[g, 2], groups[g, 3]):
            ux = pose[j, 2]
            uy = pose[j, 3]
            length = frame[j, 2]
            sx = pose[j, 0]
            sy = pose[j, 1]
            nx = -uy
            ny = ux
            # velocities relative to the surface (as in contact_loads_grouped); om is the segment's
            # angular velocity relative to the surface's, W
            wsurf = pose[j, 8]
            ovx = ovel[s, 0] - (pose[j, 6] - wsurf * (oy - pose[j, 5]))
            ovy = ovel[s, 1] - (pose[j, 7] + wsurf * (ox - pose[j, 4]))
            om = omega[s] - wsurf
            # scalar sums over the points of this group on this surface; n and u are common,
            # so K, D and the rest are rebuilt from them below (w = n + dFt/dFn u per point)
            s_fn = 0.0  # F_n
            s_ft = 0.0  # F_t
            s_w = 0.0  # l . F
            s_kn = 0.0  # F_n,p                       K = -(s_kn n + s_ku u) n^T
            s_ku = 0.0  # F_n,p dFt/dFn
            s_dn = 0.0  # F_n,pd                      D = -(s_dn n + s_du u) n^T + s_dv u u^T
            s_du = 0.0  # F_n,pd dFt/dFn
            s_dv = 0.0  # dFt/dvt
            s_an = 0.0  # K z x l - omega D l = s_an n + s_au u
            s_au = 0.0
            s_bn = 0.0  # D z x l = s_bn n + s_bu u
            s_bu = 0.0
            s_lk = 0.0  # l x K = -s_lk n^T
            s_ld = 0.0  # l x D = -s_ld n^T + s_lu u^T
            s_lu = 0.0
            s_am = 0.0  # l x (K z x l - omega D l)
            s_bm = 0.0  # l x (D z x l)
            for i in range(i0, i1):
                lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]
                ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                rx = ox + lx - sx
                ry = oy + ly - sy
                along = rx * ux + ry * uy
                dist = rx * nx + ry * ny
                if along < 0.0 or along > length or dist >= 0.0:
                    continue  # off the surface: no load, no derivative
                rvx = ovx - om * ly
                rvy = ovy + om * lx
                pen = -dist
                pr = -(rvx * nx + rvy * ny)
                if foot:
                    lp = math.log(pen)
                    elastic = fa * math.exp(fb * lp)
                    r2 = pr * pr + fv2
                    gdm = fc * math.exp(fd * lp + 0.5 * (fe - 1.0) * math.log(r2))
                    fn = elastic + gdm * pr
                    if fn <= 0.0:
                        continue
                    fp = (fb * elastic + fd * gdm * pr) / pen
                    fpd = gdm * (fv2 + fe * pr * pr) / r2
                elif knee:
                    # Hunt-Crossley knee law F_n = k p + lam p pdot: F_n,p = k + lam pdot, F_n,pd = lam p
                    fn = cp_k[i] * pen + cp_c[i] * pen * pr
                    if fn <= 0.0:
                        continue
                    fp = cp_k[i] + cp_c[i] * pr
                    fpd = cp_c[i] * pen
                else:
                    fn = cp_k[i] * pen + cp_c[i] * pr
                    if fn <= 0.0:
                        continue
                    fp = cp_k[i]
                    fpd = cp_c[i]
                vt = rvx * ux + rvy * uy
                isq = 1.0 / math.sqrt(vt * vt + v02)
                ft_fn = -mu * vt * isq  # dFt/dFn
                ft = ft_fn * fn
                ftv = -mu * fn * v02 * isq * isq * isq  # dFt/dvt
                ln = lx * ny - ly * nx  # l x n = n . (z x l)
                lu = lx * uy - ly * ux  # l x u = u . (z x l)
                ldn = lx * nx + ly * ny
                ldu = lx * ux + ly * uy
                lw = ln + ft_fn * lu  # l x w
                cw = om * fpd * ldn - fp * ln
                cu = -om * ftv * ldu
                bw = -fpd * ln
                bu = ftv * lu
                s_fn += fn
                s_ft += ft
                s_w += fn * ldn + ft * ldu
                s_kn += fp
                s_ku += fp * ft_fn
                s_dn += fpd
                s_du += fpd * ft_fn
                s_dv += ftv
                s_an += cw
                s_au += cw * ft_fn + cu
                s_bn += bw
                s_bu += bw * ft_fn + bu
                s_lk += fp * lw
                s_ld += fpd * lw
                s_lu += ftv * lu
                s_am += cw * lw + cu * lu
                s_bm += bw * lw + bu * lu
            a[_F] += s_fn * nx + s_ft * ux
            a[_F + 1] += s_fn * ny + s_ft * uy
            a[_W] += s_w
            kx = s_kn * nx + s_ku * ux
            ky = s_kn * ny + s_ku * uy
            a[_SK] -= kx * nx
            a[_SK + 1] -= kx * ny
            a[_SK + 2] -= ky * nx
            a[_SK + 3] -= ky * ny
            dxn = s_dn * nx + s_du * ux
            dyn = s_dn * ny + s_du * uy
            a[_SD] += s_dv * ux * ux - dxn * nx
            a[_SD + 1] += s_dv * ux * uy - dxn * ny
            a[_SD + 2] += s_dv * uy * ux - dyn * nx
            a[_SD + 3] += s_dv * uy * uy - dyn * ny
            a[_A] += s_an * nx + s_au * ux
            a[_A + 1] += s_an * ny + s_au * uy
            a[_B] += s_bn * nx + s_bu * ux
            a[_B + 1] += s_bn * ny + s_bu * uy
            a[_LK] -= s_lk * nx
            a[_LK + 1] -= s_lk * ny
            a[_LD] += s_lu * ux - s_ld * nx
            a[_LD + 1] += s_lu * uy - s_ld * ny
            a[_AM] += s_am
            a[_BM] += s_bm
            if wsurf != 0.0:
                # a rotating surface's velocity field V(P) = V_O + W z x (P - O) makes the relative
                # velocity depend on P: dF/dP = K - W D Z (Z = [[0, -1], [1, 0]], z x r = Z r), and
                # l x dF/dP = l x K - W (l x D) Z, with this surface's D and l x D. (A and AM need
                # nothing more: K' z x l - omega_s D l = K z x l - (omega_s - W) D l, om above.)
                d00 = s_dv * ux * ux - dxn * nx
                d01 = s_dv * ux * uy - dxn * ny
                d10 = s_dv * uy * ux - dyn * nx
                d11 = s_dv * uy * uy - dyn * ny
                a[_SK] -= wsurf * d01
                a[_SK + 1] += wsurf * d00
                a[_SK + 2] -= wsurf * d11
                a[_SK + 3] += wsurf * d10
                ld0 = s_lu * ux - s_ld * nx
                ld1 = s_lu * uy - s_ld * ny
                a[_LK] -= wsurf * ld1
                a[_LK + 1] += wsurf * ld0
    corner_jacobian_loads_if_any(m.corners, m, cs, sn, origin, omega, ovel, pose, acc)

    # ---- belts (on the HAT): K = -k (I - (L0/L)(I - a^ a^^T)), D = 0 ----
    if inp.belts_on:
        a = acc[0]
        for b in range(2):
            rest = inp.belt_rest[b]
            if rest <= 0.0:
                continue
            lx = cs[0] * m.belt_attach[b, 0] - sn[0] * m.belt_attach[b, 1]
            ly = sn[0] * m.belt_attach[b, 0] + cs[0] * m.belt_attach[b, 1]
            bx = m.belt_anchor[b, 0] + vd - (origin[0, 0] + lx)
            by = m.belt_anchor[b, 1] - (origin[0, 1] + ly)
            blen = math.sqrt(bx * bx + by * by)
            kb = m.belt_ref_force[b] / (m.belt_strain_at_ref[b] * rest)
            if belt_options_loads_if_any(inp.belt_force_limit, t, b, lx, ly, bx, by, blen, kb, rest, omega[0], ovel, vv, inp, a):
                continue
            if blen - rest <= 0.0:
                continue
            tension = kb * (blen - rest)
            ex = bx / blen
            ey = by / blen
            fx = tension * ex
            fy = tension * ey
            rho = rest / blen
            ci = -kb * (1.0 - rho)  # K = ci I + ce e e^T
            ce = -kb * rho
            le = lx * ey - ly * ex  # l x e = e . (z x l)
            a[_F] += fx
            a[_F + 1] += fy
            a[_W] += lx * fx + ly * fy
            a[_SK] += ci + ce * ex * ex
            a[_SK + 1] += ce * ex * ey
            a[_SK + 2] += ce * ey * ex
            a[_SK + 3] += ci + ce * ey * ey
            # K z x l = ci z x l + ce e (l x e)
            a[_A] += -ci * ly + ce * ex * le
            a[_A + 1] += ci * lx + ce * ey * le
            # l x K = ci (z x l)^T + ce (l x e) e^T
            a[_LK] += -ci * ly + ce * le * ex
            a[_LK + 1] += ci * lx + ce * le * ey
            # l x (K z x l) = ci |l|^2 + ce (l x e)^2
            a[_AM] += ci * (lx * lx + ly * ly) + ce * le * le

    # ---- per segment: df/d(q, qd) and dmo/d(q, qd) (moment about the world origin) ----
    grav = m.gravity
    for s in range(NSEG):
        a = acc[s]
        ox = origin[s, 0]
        oy = origin[s, 1]
        lx = com[s, 0] - ox
        ly = com[s, 1] - oy
        om = omega[s]
        w2 = om * om
        al = alpha[s]
        ms = m.seg_mass[s]
        # gravity and inertia (d'Alembert) at the centre of mass
        fcx = -ms * (ao[s, 0] - al * ly - w2 * lx)
        fcy = -ms * (grav + ao[s, 1] + al * lx - w2 * ly)
        fx = a[_F] + fcx
        fy = a[_F + 1] + fcy
        fseg[s, 0] = fx
        fseg[s, 1] = fy
        wsum = a[_W] + lx * fcx + ly * fcy
        for k in range(_NQD):
            df[s, 0, k] = 0.0
            df[s, 1, k] = 0.0
            dmo[s, k] = 0.0
        # translations: dP/dq_x = e_x, dP/dq_y = e_y, and nothing else moves
        df[s, 0, 0] = a[_SK]
        df[s, 1, 0] = a[_SK + 2]
        df[s, 0, 1] = a[_SK + 1]
        df[s, 1, 1] = a[_SK + 3]
        dmo[s, 0] = a[_LK]
        dmo[s, 1] = a[_LK + 1]
        df[s, 0, NQ] = a[_SD]
        df[s, 1, NQ] = a[_SD + 2]
        df[s, 0, NQ + 1] = a[_SD + 1]
        df[s, 1, NQ + 1] = a[_SD + 3]
        dmo[s, NQ] = a[_LD]
        dmo[s, NQ + 1] = a[_LD + 1]
        for k in range(2, NQ):
            if IN_CHAIN[s, k] == 0.0:
                continue
            o = k - 2
            zdx = -(oy - origin[o, 1])  # z x (O_s - O_k)
            zdy = ox - origin[o, 0]
            dvx = dov[s, 0, k]
            dvy = dov[s, 1, k]
            # point loads
            gx = a[_A] + a[_SK] * zdx + a[_SK + 1] * zdy + a[_SD] * dvx + a[_SD + 1] * dvy
            gy = a[_A + 1] + a[_SK + 2] * zdx + a[_SK + 3] * zdy + a[_SD + 2] * dvx + a[_SD + 3] * dvy
            gm = -wsum + a[_AM] + a[_LK] * zdx + a[_LK + 1] * zdy + a[_LD] * dvx + a[_LD + 1] * dvy
            hx = a[_B] + a[_SD] * zdx + a[_SD + 1] * zdy
            hy = a[_B + 1] + a[_SD + 2] * zdx + a[_SD + 3] * zdy
            hm = a[_BM] + a[_LD] * zdx + a[_LD + 1] * zdy
            # centre-of-mass load -m a_c: da_c/dq_k = da_O/dq_k - alpha l - omega^2 z x l
            dfx = -ms * (dao[s, 0, k] - al * lx + w2 * ly)
            dfy = -ms * (dao[s, 1, k] - al * ly - w2 * lx)
            gx += dfx
            gy += dfy
            gm += lx * dfy - ly * dfx  # (-l . F_c is in wsum)
            dfx = -ms * (dao[s, 0, NQ + k] - 2.0 * om * lx)
            dfy = -ms * (dao[s, 1, NQ + k] - 2.0 * om * ly)
            hx += dfx
            hy += dfy
            hm += lx * dfy - ly * dfx
            df[s, 0, k] = gx
            df[s, 1, k] = gy
            dmo[s, k] = gm
            df[s, 0, NQ + k] = hx
            df[s, 1, NQ + k] = hy
            dmo[s, NQ + k] = hm
        # about the world origin: mo = mo' + O_s x f_s
        for k in range(NQ):
            dmo[s, k] += jo[s, 0, k] * fy - jo[s, 1, k] * fx
        for k in range(_NQD):
            dmo[s, k] += ox * df[s, 1, k] - oy * df[s, 0, k]

    # ---- subtree sums and generalised forces ----
    for s in range(NSEG - 1, 0, -1):
        p = PARENT[s]
        fseg[p, 0] += fseg[s, 0]
        fseg[p, 1] += fseg[s, 1]
        for k in range(_NQD):
            df[p, 0, k] += df[s, 0, k]
            df[p, 1, k] += df[s, 1, k]
            dmo[p, k] += dmo[s, k]
    for i in range(NQ):
        for k in range(NX):
            dR[i, k] = 0.0
    for k in range(_NQD):
        dR[0, k] = df[0, 0, k]
        dR[1, k] = df[0, 1, k]
    for j in range(2, NQ):
        s = j - 2
        ox = origin[s, 0]
        oy = origin[s, 1]
        fx = fseg[s, 0]
        fy = fseg[s, 1]
        for k in range(_NQD):
            dR[j, k] = dmo[s, k] - (ox * df[s, 1, k] - oy * df[s, 0, k])
        for k in range(NQ):
            dR[j, k] -= jo[s, 0, k] * fy - jo[s, 1, k] * fx

    # ---- passive joint moments ----
    terms = m.pe_terms
    for leg in range(2):
        j0 = 3 + 3 * leg
        ph = x[j0] * RAD2DEG
        pk = -x[j0 + 1] * RAD2DEG
        pa = -x[j0 + 2] * RAD2DEG
        for i in range(terms.shape[0]):
            val = terms[i, 1] * math.exp(terms[i, 2] + terms[i, 3] * ph + terms[i, 4] * pk + terms[i, 5] * pa)
            jt = int(terms[i, 0])
            sgn = 1.0 if jt == 0 else -1.0  # tau_hip = M_H, tau_knee = -M_K, tau_ankle = -M_A
            v = sgn * val * RAD2DEG
            dR[j0 + jt, j0] += v * terms[i, 3]
            dR[j0 + jt, j0 + 1] -= v * terms[i, 4]
            dR[j0 + jt, j0 + 2] -= v * terms[i, 5]

    # ---- muscles: SEE force in q and lce, CE velocity by implicit differentiation ----
    for i in range(NMUS):
        for k in range(NX):
            J[2 * NQ + i, k] = 0.0
    if inp.muscles_on:
        act = inp.act
        n_tab = inp.act_t.shape[0]
        i_tab = activation_interval(t, inp.act_t) if n_tab > 1 else 0
        ma = m.mus_ma
        umax, k1, gauss, taper = m.mus_umax, m.mus_k1, m.fl_gaussian, m.fl_taper
        vmax, hill_a, gmax, beta = m.vmax, m.hill_a, m.gmax, m.beta
        for k in range(NMUS):
            # activation depends on t only (prescribed excitation), so it adds no column
            a_k = act[k] if n_tab == 0 else activation_now(t, k, i_tab, inp.act_t, inp.act_a, inp.act_da, inp.act_a_before, inp.act_da_before)
            lceopt = m.mus_lceopt[k]
            lslack = m.mus_lslack[k]
            lm = m.mus_lmuscle[k]
            for jj in range(3):
                lm -= ma[k, jj] * (x[3 + jj] - m.mus_qref[jj])
            lce = x[2 * NQ + k]
            u = lm - lce * lceopt - lslack
            f_see = k1 * u
            dfs = k1  # dF_SEE/du (1/m)
            if u > 0.0:
                k2 = 1.0 / (umax * lslack) ** 2
                f_see += k2 * u * u
                dfs += 2.0 * k2 * u
            # taper tau(lce) and its slope
            if lce >= taper:
                tau = 1.0
                dtau = 0.0
            elif lce <= 0.0:
                tau = 0.0
                dtau = 0.0
            else:
                ut = lce / taper
                tau = ut * ut * (3.0 - 2.0 * ut)
                dtau = 6.0 * ut * (1.0 - ut) / taper
            xw = (lce - 1.0) / m.mus_width[k]
            if gauss:
                flv = math.exp(-xw * xw)
                dfl = -2.0 * xw * flv / m.mus_width[k]
            else:
                flv = 1.0 - xw * xw
                dfl = -2.0 * xw / m.mus_width[k]
                if flv <= 0.0:
                    flv = 0.0
                    dfl = 0.0
            gg = a_k * flv * tau
            dg = a_k * (dfl * tau + flv * dtau)
            v = ce_velocity(f_see, gg, vmax, hill_a, gmax, beta)
            if f_see < gg:  # the branch ce_velocity took
                den_v = vmax - v / hill_a
                fvv = (vmax + v) / den_v
                dfv = vmax * (1.0 + 1.0 / hill_a) / (den_v * den_v)
            else:
                c3 = vmax * hill_a * (gmax - 1.0) / (hill_a + 1.0)
                fvv = (gmax * v + c3) / (v + c3)
                dfv = c3 * (gmax - 1.0) / ((v + c3) * (v + c3))
            den = gg * dfv + beta
            dv_df = 1.0 / den
            dv_dg = -fvv / den
            scale = tau if v < 0.0 else 1.0
            for jj in range(3):
                J[2 * NQ + k, 3 + jj] = -scale * dv_df * dfs * ma[k, jj]
            dl = scale * (-dv_df * dfs * lceopt + dv_dg * dg)
            if v < 0.0:
                dl += v * dtau
            J[2 * NQ + k, 2 * NQ + k] = dl
            fm = m.mus_fmax[k] * dfs
            for jj in range(3):
                for ii in range(3):
                    dR[3 + jj, 3 + ii] -= ma[k, jj] * fm * ma[k, ii]
                dR[3 + jj, 2 * NQ + k] -= ma[k, jj] * fm * lceopt

    # ---- accelerations: d(qdd)/dx = M^-1 dR/dx, with M = L L^T from evaluate ----
    # row-wise substitutions over all 24 columns at once (contiguous inner loops)
    for i in range(NQ):
        for k in range(NX):
            J[i, k] = 0.0
        J[i, NQ + i] = 1.0
    for i in range(NQ):
        inv = 1.0 / L[i, i]
        for k in range(NX):
            J[NQ + i, k] = dR[i, k]
        for r in range(i):
            lir = L[i, r]
            for k in range(NX):
                J[NQ + i, k] -= lir * J[NQ + r, k]
        for k in range(NX):
            J[NQ + i, k] *= inv
    for i in range(NQ - 1, -1, -1):
        inv = 1.0 / L[i, i]
        for r in range(i + 1, NQ):
            lri = L[r, i]
            for k in range(NX):
                J[NQ + i, k] -= lri * J[NQ + r, k]
        for k in range(NX):
            J[NQ + i, k] *= inv
    return np.int64(STATUS_OK)  # not a literal: its function pointer declares int64
