"""Planar 7-segment, 9-degree-of-freedom skeleton (topology and conventions of gait2d).

Segments (index): 0 HAT (pelvis, trunk, arms, head), 1 right thigh, 2 right shank, 3 right foot,
4 left thigh, 5 left shank, 6 left foot. Generalised coordinates q (index):
0 x and 1 y of the hip joint (m), 2 HAT angle, 3 right hip, 4 right knee, 5 right ankle,
6 left hip, 7 left knee, 8 left ankle (rad). All angles are counter-clockwise positive with the
person facing +x; the HAT angle is 0 upright and positive when reclined; hip flexion +, knee
flexion -, ankle dorsiflexion + (0 = foot perpendicular to the shank). Joint angles are
relative to the parent segment, so a segment's absolute angle is the sum along its chain.

Each segment frame has its origin at the proximal joint (HAT: the hip) and, at q = 0, x
anterior and y up. Joints are frictionless hinges. Source: van den Bogert 2010, gait2d
reference manual; Hardin et al. 2004 Methods (the paper used SD/FAST; this module derives the
equations directly: for a planar chain the Jacobian column of a point P for joint j is
z x (P - O_j), and the velocity-product acceleration of P is -sum_k omega_k^2 r_k along its chain).
Equations of motion: M(q) qdd = Q(q, qd, t) - C(q, qd), M = sum_s m_s J_s^T J_s + I_s e_s e_s^T.
"""

from __future__ import annotations

import math

import numpy as np

from footwell.numerics.compile import njit, njit_inline

from footwell.model.layout import COORDINATE_NAMES, NQ  # noqa: F401 (re-exported)

NSEG = 7
SEGMENT_NAMES = ("hat", "thigh_r", "shank_r", "foot_r", "thigh_l", "shank_l", "foot_l")

#: parent segment of each segment (-1: the HAT is the floating base)
PARENT = np.array([-1, 0, 1, 2, 0, 4, 5], dtype=np.int64)
#: generalised coordinate that rotates each segment relative to its parent
SEG_COORD = np.array([2, 3, 4, 5, 6, 7, 8], dtype=np.int64)
#: for each angle coordinate j (2..8), the segment whose origin is the joint centre O_j
COORD_SEG = np.array([-1, -1, 0, 1, 2, 3, 4, 5, 6], dtype=np.int64)


def _chain_matrix() -> np.ndarray:
    """IN_CHAIN[s, j] = 1 if angle coordinate j rotates segment s (j on the path root..s)."""
    m = np.zeros((NSEG, NQ), dtype=np.float64)
    for s in range(NSEG):
        k = s
        while k >= 0:
            m[s, SEG_COORD[k]] = 1.0
            k = PARENT[k]
    return m


IN_CHAIN = _chain_matrix()


@njit
def frames(q, qd, joint_offset):
    """Absolute angle, angular velocity, origin and origin velocity of every segment.

    ``joint_offset[s]`` is the position of segment s's origin in its parent's frame.
    Returns (theta (7,), omega (7,), origin (7,2), origin_vel (7,2)).
    """
    theta, omega, origin, vel, _, _ = frames_cs(q, qd, joint_offset)
    return theta, omega, origin, vel


@njit
def frames_cs(q, qd, joint_offset):
    """:func:`frames` plus the cos and sin of every segment angle (computed once)."""
    theta = np.empty(NSEG)
    omega = np.empty(NSEG)
    origin = np.empty((NSEG, 2))
    vel = np.empty((NSEG, 2))
    c = np.empty(NSEG)
    sn = np.empty(NSEG)
    frames_cs_into(q, qd, joint_offset, theta, omega, origin, vel, c, sn)
    return theta, omega, origin, vel, c, sn


@njit_inline
def frames_cs_into(q, qd, joint_offset, theta, omega, origin, vel, c, sn):
    """:func:`frames_cs` writing into caller-owned arrays (the state derivative allocates nothing)."""
    for s in range(NSEG):
        p = PARENT[s]
        j = SEG_COORD[s]
        if p < 0:
            theta[s] = q[j]
            omega[s] = qd[j]
            origin[s, 0] = q[0]
            origin[s, 1] = q[1]
            vel[s, 0] = qd[0]
            vel[s, 1] = qd[1]
        else:
            theta[s] = theta[p] + q[j]
            omega[s] = omega[p] + qd[j]
            rx = c[p] * joint_offset[s, 0] - sn[p] * joint_offset[s, 1]
            ry = sn[p] * joint_offset[s, 0] + c[p] * joint_offset[s, 1]
            origin[s, 0] = origin[p, 0] + rx
            origin[s, 1] = origin[p, 1] + ry
            vel[s, 0] = vel[p, 0] - omega[p] * ry
            vel[s, 1] = vel[p, 1] + omega[p] * rx
        c[s] = math.cos(theta[s])
        sn[s] = math.sin(theta[s])


def frames_python(q, qd, joint_offset):
    """:func:`frames` run by the Python interpreter (the same loop, :func:`frames_cs_into`, not
    compiled), for the few calls outside the kernels (model assembly, the belts' rest lengths,
    the figures): so that a cold start compiles neither it nor :func:`frames_cs` (about 0.5 s
    in each of its two processes, benchmarks/compile_profile.py)."""
    theta, omega, c, sn = np.empty(NSEG), np.empty(NSEG), np.empty(NSEG), np.empty(NSEG)
    origin, vel = np.empty((NSEG, 2)), np.empty((NSEG, 2))
    frames_cs_into.py_func(np.asarray(q, float), np.asarray(qd, float), joint_offset, theta, omega, origin, vel, c, sn)
    return theta, omega, origin, vel


def point_world_python(s, local_x, local_y, theta, origin):
    """:func:`point_world` run by the Python interpreter (see :func:`frames_python`)."""
    return point_world.py_func(s, local_x, local_y, theta, origin)


@njit
def point_world(s, local_x, local_y, theta, origin):
    """World position of a point with local coordinates (local_x, local_y) on segment s."""
    c = math.cos(theta[s])
    sn = math.sin(theta[s])
    return origin[s, 0] + c * local_x - sn * local_y, origin[s, 1] + sn * local_x + c * local_y


@njit_inline
def point_world_cs(s, local_x, local_y, c, sn, origin):
    """:func:`point_world` with precomputed cos and sin of the segment angles."""
    return origin[s, 0] + c[s] * local_x - sn[s] * local_y, origin[s, 1] + sn[s] * local_x + c[s] * local_y


@njit_inline
def point_velocity(s, px, py, omega, origin, origin_vel):
    """World velocity of the world point (px, py) fixed to segment s."""
    return origin_vel[s, 0] - omega[s] * (py - origin[s, 1]), origin_vel[s, 1] + omega[s] * (px - origin[s, 0])


@njit_inline
def point_jacobian(s, px, py, origin, jac):
    """Fill jac (2, 9) with d(P)/dq for the world point (px, py) fixed to segment s."""
    for j in range(NQ):
        jac[0, j] = 0.0
        jac[1, j] = 0.0
    jac[0, 0] = 1.0
    jac[1, 1] = 1.0
    for j in range(2, NQ):
        if IN_CHAIN[s, j] > 0.0:
            o = COORD_SEG[j]
            jac[0, j] = -(py - origin[o, 1])
            jac[1, j] = px - origin[o, 0]


@njit
def point_bias_acceleration(s, px, py, omega, origin):
    """Velocity-product part of the acceleration of the world point (px, py) on segment s.

    a_P = J_P qdd + b_P with b_P = -sum_k omega_k^2 r_k over the links r_k of the chain from the
    hip to P (each link rotates rigidly with its segment).
    """
    w = omega[s]
    bx = -w * w * (px - origin[s, 0])
    by = -w * w * (py - origin[s, 1])
    k = s
    while PARENT[k] >= 0:
        p = PARENT[k]
        w = omega[p]
        bx -= w * w * (origin[k, 0] - origin[p, 0])
        by -= w * w * (origin[k, 1] - origin[p, 1])
        k = p
    return bx, by


@njit
def mass_matrix_and_bias(theta, omega, origin, seg_mass, seg_inertia, seg_com, M, C, com, com_bias):
    """Fill the mass matrix M (9,9), the velocity-product forces C (9,), every segment's centre of
    mass ``com`` (7,2) and its velocity-product acceleration ``com_bias`` (7,2)."""
    c = np.empty(NSEG)
    sn = np.empty(NSEG)
    for s in range(NSEG):
        c[s] = math.cos(theta[s])
        sn[s] = math.sin(theta[s])
    mass_matrix_and_bias_cs(c, sn, omega, origin, seg_mass, seg_inertia, seg_com, M, C, com, com_bias, np.empty((9, NSEG)))


@njit_inline
def mass_matrix_and_bias_cs(c, sn, omega, origin, seg_mass, seg_inertia, seg_com, M, C, com, com_bias, scratch):
    """:func:`mass_matrix_and_bias` with precomputed cos and sin of the segment angles.

    Composite-rigid-body form of M = sum_s m_s J_s^T J_s + I_s e_s e_s^T (Featherstone 2008,
    ch. 6, written out for a planar tree). Angle coordinate j rotates the subtree T_j of segment
    j - 2 about the joint centre O_j, so with the subtree sums m_T = sum m_s, h_T = sum m_s c_s
    and S_T = sum (I_s + m_s c_s.c_s):
    M[x, j] = -(h_T,y - m_T O_j,y), M[y, j] = h_T,x - m_T O_j,x and, for i an ancestor of j (or
    i = j), M[i, j] = S_T - (O_i + O_j).h_T + m_T O_i.O_j over T = T_j; zero between the legs.
    C_j = sum_T m_s (c_s - O_j) x b_s with b_s the velocity-product acceleration of c_s, and
    C_x, C_y = sum m_s b_s (all segments). ``scratch`` (9, 7) holds the subtree sums.
    """
    mt = scratch[0]
    hx = scratch[1]
    hy = scratch[2]
    st = scratch[3]
    bx_t = scratch[4]
    by_t = scratch[5]
    cb_t = scratch[6]
    box = scratch[7]
    boy = scratch[8]
    # forward: centres of mass and their velocity-product accelerations (b_O of each origin)
    for s in range(NSEG):
        p = PARENT[s]
        if p < 0:
            box[s] = 0.0
            boy[s] = 0.0
        else:
            w2 = omega[p] * omega[p]
            box[s] = box[p] - w2 * (origin[s, 0] - origin[p, 0])
            boy[s] = boy[p] - w2 * (origin[s, 1] - origin[p, 1])
        cx, cy = point_world_cs(s, seg_com[s, 0], seg_com[s, 1], c, sn, origin)
        com[s, 0] = cx
        com[s, 1] = cy
        w2 = omega[s] * omega[s]
        bx = box[s] - w2 * (cx - origin[s, 0])
        by = boy[s] - w2 * (cy - origin[s, 1])
        com_bias[s, 0] = bx
        com_bias[s, 1] = by
        m = seg_mass[s]
        mt[s] = m
        hx[s] = m * cx
        hy[s] = m * cy
        st[s] = seg_inertia[s] + m * (cx * cx + cy * cy)
        bx_t[s] = m * bx
        by_t[s] = m * by
        cb_t[s] = m * (cx * by - cy * bx)
    # backward: subtree sums (a parent's index is always below its children's)
    for s in range(NSEG - 1, 0, -1):
        p = PARENT[s]
        mt[p] += mt[s]
        hx[p] += hx[s]
        hy[p] += hy[s]
        st[p] += st[s]
        bx_t[p] += bx_t[s]
        by_t[p] += by_t[s]
        cb_t[p] += cb_t[s]
    for i in range(NQ):
        for j in range(NQ):
            M[i, j] = 0.0
    M[0, 0] = mt[0]
    M[1, 1] = mt[0]
    C[0] = bx_t[0]
    C[1] = by_t[0]
    for j in range(2, NQ):
        k = j - 2
        ojx = origin[k, 0]
        ojy = origin[k, 1]
        M[0, j] = -(hy[k] - mt[k] * ojy)
        M[1, j] = hx[k] - mt[k] * ojx
        C[j] = cb_t[k] - (ojx * by_t[k] - ojy * bx_t[k])
        for i in range(2, j + 1):
            if IN_CHAIN[k, i] > 0.0:
                oix = origin[i - 2, 0]
                oiy = origin[i - 2, 1]
                M[i, j] = st[k] - (oix + ojx) * hx[k] - (oiy + ojy) * hy[k] + mt[k] * (oix * ojx + oiy * ojy)
    for i in range(NQ):
        for j in range(i):
            M[i, j] = M[j, i]


@njit_inline
def generalized_forces_from_segment_loads(force, moment_about_origin, origin, Q):
    """Add to Q the generalised forces of loads summed per segment.

    ``force[s]`` is the total external force on segment s and ``moment_about_origin[s]`` its
    total moment about the world origin (z). For angle coordinate j, Q_j is the moment about
    the joint centre O_j of all loads on the subtree that j rotates:
    Q_j = sum_T (mo_s - O_j x f_s), summed over the subtree first. ``force`` and
    ``moment_about_origin`` are overwritten by the subtree sums.
    """
    for s in range(NSEG - 1, 0, -1):
        p = PARENT[s]
        force[p, 0] += force[s, 0]
        force[p, 1] += force[s, 1]
        moment_about_origin[p] += moment_about_origin[s]
    Q[0] += force[0, 0]
    Q[1] += force[0, 1]
    for j in range(2, NQ):
        k = j - 2
        Q[j] += moment_about_origin[k] - (origin[k, 0] * force[k, 1] - origin[k, 1] * force[k, 0])


@njit
def mechanical_energy(q, qd, joint_offset, seg_mass, seg_inertia, seg_com, gravity):
    """Kinetic plus gravitational potential energy (J), zero potential at y = 0."""
    theta, omega, origin, vel = frames(q, qd, joint_offset)
    kinetic = 0.0
    potential = 0.0
    for s in range(NSEG):
        cx, cy = point_world(s, seg_com[s, 0], seg_com[s, 1], theta, origin)
        vx, vy = point_velocity(s, cx, cy, omega, origin, vel)
        kinetic += 0.5 * seg_mass[s] * (vx * vx + vy * vy) + 0.5 * seg_inertia[s] * omega[s] ** 2
        potential += seg_mass[s] * gravity * cy
    return kinetic + potential
