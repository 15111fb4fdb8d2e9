"""Compiled sums of the contact forces of all body points on the car's interior surfaces.

Every contact point is a point fixed to one body segment; every interior surface is a line
segment moving with the car and, for the toepan and floorpan with the intrusion option, relative
to it: its pose ``pose[j]`` (physics.intrusion.surface_poses: start point S, unit tangent u,
frame origin O, its velocity V_O and angular velocity W; n = z x u points into the cabin). A
point P is behind the surface when (P - S) . n < 0, within its length when 0 <= (P - S) . u <= L;
its velocity relative to the surface is P_dot - V_O - W z x (P - O) (for a segment point
P = O_s + l: the segment origin's velocity relative to the surface field there,
v_Os - V_O - W z x (O_s - O), plus (omega_s - W) z x l). Without intrusion S is the resting start
moved by the car's displacement, V_O = (car velocity, 0) and W = 0, which gives the same
floating-point results as the earlier form with the car's displacement and velocity alone.
A point that is behind a surface's line, within its length, is loaded by the surface's law (Hardin et al. 2004
eq. (1) for the feet, linear spring-damper for seat and back, the Hunt-Crossley knee bolster
law for the knees when that option is on) and by smooth Coulomb friction
(laws in :mod:`footwell.physics.contact_laws`). The loads are added to each segment's total
force ``seg_f`` (N) and its moment about the world origin ``seg_mo`` (N m).

Corners (an addition beyond the paper, docs/model.md section 4): where surface a ends at surface
b's start C and the corner is concave from the cabin (``m.corners``, model.assembly.surface_corners;
the floorpan's front end at the toepan's lower end), a point that may touch both and lies behind
both lines, beyond a's end (along_a > L_a) and before b's start (along_b < 0), i.e. in the wedge
between a's end normal and b's start normal, is in contact with the point C itself
(:func:`corner_point`): penetration d = |P - C|, normal n = (C - P) / d (on the body), tangent
u = (n_y, -n_x) (the segments' u at the wedge's edges), rates from the velocity relative to
surface b's velocity field at P (as for b's segment; since P - C is along n, the normal rate is
that relative to C's own velocity), the point's own law and friction along u. On the wedge's
edges this is the adjacent segment's contact, so the force is continuous. Only while the two
ends are within CORNER_TOL_M of each other and the corner is concave where the surfaces are
now (with the intrusion option they may move apart: then there is no corner, the gap between
them is the model's). No point reaches a corner wedge in the paper's reproduction.

Two versions compute the same sums:

* :func:`contact_loads_per_point` visits the points one by one: the reference, plain and
  easy to read.
* :func:`contact_loads_grouped` visits contiguous groups of points that share segment, law,
  surfaces and output region (:func:`footwell.model.assembly.contact_groups`), with the segment's and the
  surface's constants taken out of the inner loop, one loop per law, and the linear law
  (``linear_spring_damper`` and ``smooth_coulomb_friction``) written out. Every loop skips an
  unloaded point at once: the seat's loop, without early exits up to session 20, made the
  evaluation about 10 % dearer along the crashes (docs/performance.md, eighth round). A group
  whose bounding disc (``m.cp_group_disc``, model.assembly.contact_group_discs) lies in front
  of a surface's line is passed by for that surface without visiting its points (tenth round). Two
  passes: :func:`segment_loads_grouped` (the segments) and,
  only when there are corners, :func:`corner_loads_grouped` (through
  :func:`corner_loads_if_any`, which numba compiles to nothing for a model without them), so
  that with the corner contact off the state derivative runs and compiles exactly what it did
  before the corners existed. About twice as fast as the reference (docs/performance.md).
  tests/unit/test_contact_loads.py checks that both give the same loads.
"""

from __future__ import annotations

import math

from footwell.model.assembly import CORNER_TOL_M, LAW_FOOT, LAW_KNEE
from footwell.numerics.compile import njit_inline, njit_noalloc, pruned_when_none
from footwell.physics.contact_laws import foot_contact_wright1998, knee_bolster_hunt_crossley, linear_spring_damper, smooth_coulomb_friction


@njit_inline
def corner_point(pose, frame, a, b, px, py):
    """(d, nx, ny) of point (px, py) at the corner where surface a ends and surface b starts:
    d = |P - C| (m) > 0 and n = (C - P) / d when the point is behind both lines, beyond a's end
    and before b's start (C = b's start), the two ends are within CORNER_TOL_M of each other and
    the corner is concave (cross(u_a, u_b) > 0) where the surfaces are now; else (0, 0, 0).
    The tests on a are the exact complements of a's segment test, so that at most one of
    segment a, the corner and segment b loads the point on each side."""
    uax = pose[a, 2]
    uay = pose[a, 3]
    la = frame[a, 2]
    rx = px - pose[a, 0]
    ry = py - pose[a, 1]
    if rx * uax + ry * uay <= la or -rx * uay + ry * uax >= 0.0:
        return 0.0, 0.0, 0.0
    ubx = pose[b, 2]
    uby = pose[b, 3]
    qx = px - pose[b, 0]
    qy = py - pose[b, 1]
    if qx * ubx + qy * uby >= 0.0 or -qx * uby + qy * ubx >= 0.0:
        return 0.0, 0.0, 0.0
    gx = pose[a, 0] + la * uax - pose[b, 0]
    gy = pose[a, 1] + la * uay - pose[b, 1]
    if gx * gx + gy * gy > CORNER_TOL_M * CORNER_TOL_M or uax * uby - uay * ubx <= 0.0:
        return 0.0, 0.0, 0.0
    d = math.sqrt(qx * qx + qy * qy)
    return d, -qx / d, -qy / d


@njit_inline
def normal_force(m, i, pen, pen_rate):
    """Point i's law (foot, knee bolster or linear) at penetration ``pen`` and rate ``pen_rate``."""
    if m.cp_law[i] == LAW_FOOT:
        fl = m.foot_law
        return foot_contact_wright1998(pen, pen_rate, fl[0], fl[1], fl[2], fl[3], fl[4], fl[5])
    if m.cp_law[i] == LAW_KNEE:
        return knee_bolster_hunt_crossley(pen, pen_rate, m.cp_k[i], m.cp_c[i])
    return linear_spring_damper(pen, pen_rate, m.cp_k[i], m.cp_c[i])


@njit_inline
def corner_load(m, i, k, px, py, vx, vy, pose):
    """(fx, fy, fn, d) of point i (at (px, py), velocity (vx, vy)) at corner k (module docstring):
    the load on the body (N), its normal part (N) and the penetration d (m); all 0 outside the
    corner's wedge."""
    a = m.corners[k, 0]
    b = m.corners[k, 1]
    d, nx, ny = corner_point(pose, m.surf_frame, a, b, px, py)
    if d <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    w = pose[b, 8]
    rvx = vx - (pose[b, 6] - w * (py - pose[b, 5]))
    rvy = vy - (pose[b, 7] + w * (px - pose[b, 4]))
    fn = normal_force(m, i, d, -(rvx * nx + rvy * ny))
    if fn <= 0.0:
        return 0.0, 0.0, 0.0, d
    ux = ny
    uy = -nx
    ft = smooth_coulomb_friction(fn, rvx * ux + rvy * uy, m.mu, m.v_friction)
    return fn * nx + ft * ux, fn * ny + ft * uy, fn, d


@njit_inline
def point_load(m, i, px, py, vx, vy, pose):
    """(fx, fy, fn, pen) of point i at (px, py) with velocity (vx, vy): the load summed over every
    surface in its range and every corner of two of them (the plain per-point reference), its
    normal part, and its deepest penetration, loaded or not (0: touching nothing)."""
    frame = m.surf_frame
    fx_sum = 0.0
    fy_sum = 0.0
    fn_sum = 0.0
    deepest = 0.0
    for j in range(m.cp_surf_lo[i], m.cp_surf_hi[i]):
        ux = pose[j, 2]
        uy = pose[j, 3]
        rx = px - pose[j, 0]
        ry = py - pose[j, 1]
        along = rx * ux + ry * uy
        if along < 0.0 or along > frame[j, 2]:
            continue
        nx = -uy
        ny = ux
        dist = rx * nx + ry * ny
        if dist >= 0.0:
            continue
        pen = -dist
        if pen > deepest:
            deepest = pen
        w = pose[j, 8]
        rvx = vx - (pose[j, 6] - w * (py - pose[j, 5]))
        rvy = vy - (pose[j, 7] + w * (px - pose[j, 4]))
        fn = normal_force(m, i, pen, -(rvx * nx + rvy * ny))
        if fn <= 0.0:
            continue
        ft = smooth_coulomb_friction(fn, rvx * ux + rvy * uy, m.mu, m.v_friction)
        fx_sum += fn * nx + ft * ux
        fy_sum += fn * ny + ft * uy
        fn_sum += fn
    return point_corner_loads(m.corners, m, i, px, py, vx, vy, pose, fx_sum, fy_sum, fn_sum, deepest)


def _no_point_corner_loads(corners, m, i, px, py, vx, vy, pose, fx_sum, fy_sum, fn_sum, deepest):
    return fx_sum, fy_sum, fn_sum, deepest


@pruned_when_none(_no_point_corner_loads)
def point_corner_loads(corners, m, i, px, py, vx, vy, pose, fx_sum, fy_sum, fn_sum, deepest):
    """:func:`point_load`'s sums with point i's corner loads added: ``corners`` is ``m.corners``,
    None with the corner contact off, when numba compiles the sums unchanged
    (compile.pruned_when_none): a model without corners compiles without the corner code."""
    for k in range(corners.shape[0]):
        a = corners[k, 0]
        b = corners[k, 1]
        if a < m.cp_surf_lo[i] or a >= m.cp_surf_hi[i] or b < m.cp_surf_lo[i] or b >= m.cp_surf_hi[i]:
            continue
        fx, fy, fn, pen = corner_load(m, i, k, px, py, vx, vy, pose)
        if pen > deepest:
            deepest = pen
        if fn <= 0.0:
            continue
        fx_sum += fx
        fy_sum += fy
        fn_sum += fn
    return fx_sum, fy_sum, fn_sum, deepest


@njit_noalloc
def contact_loads_per_point(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    """Add every contact point's load to seg_f and seg_mo. With ``want_out``, add each load to
    its region's (Fx, Fy, Fn) at out[o_reg + 3 r ...]. Returns the deepest foot and seat
    penetrations (m). Plain on purpose: the reference the grouped version is tested against."""
    cp_seg = m.cp_seg
    cp_xy = m.cp_xy
    max_pen_foot = 0.0
    max_pen_seat = 0.0
    for i in range(cp_seg.shape[0]):
        s = cp_seg[i]
        px = origin[s, 0] + cs[s] * cp_xy[i, 0] - sn[s] * cp_xy[i, 1]
        py = origin[s, 1] + sn[s] * cp_xy[i, 0] + cs[s] * cp_xy[i, 1]
        vx = ovel[s, 0] - omega[s] * (py - origin[s, 1])
        vy = ovel[s, 1] + omega[s] * (px - origin[s, 0])
        fx, fy, fn, pen = point_load(m, i, px, py, vx, vy, pose)
        if m.cp_law[i] == LAW_FOOT:
            max_pen_foot = max(max_pen_foot, pen)
        else:
            max_pen_seat = max(max_pen_seat, pen)
        if fn <= 0.0:
            continue
        seg_f[s, 0] += fx
        seg_f[s, 1] += fy
        seg_mo[s] += px * fy - py * fx
        if want_out:
            r = m.cp_region[i]
            out[o_reg + 3 * r] += fx
            out[o_reg + 3 * r + 1] += fy
            out[o_reg + 3 * r + 2] += fn
    return max_pen_foot, max_pen_seat


@njit_inline  # inlined into the state derivative: its two calls, as if written there
def contact_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    """Same loads, outputs and returns as :func:`contact_loads_per_point`, summed group by group
    (another order of the same sums): :func:`segment_loads_grouped`, then, only when there are
    corners (contact.corner_contact on), :func:`corner_loads_grouped` in a pass of its own."""
    max_pen_foot, max_pen_seat = segment_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg)
    pf, ps = corner_loads_if_any(m.corners, m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg)
    return max(max_pen_foot, pf), max(max_pen_seat, ps)


def _no_corner_loads(corners, m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    return 0.0, 0.0


@pruned_when_none(_no_corner_loads)
def corner_loads_if_any(corners, m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    """:func:`corner_loads_grouped` when there are corners (``corners`` is ``m.corners``), else
    nothing and (0, 0). With the corner contact off ``corners`` is None, and numba compiles the
    call as nothing (compile.pruned_when_none): the paper's model compiles without the corner pass."""
    if corners.shape[0] == 0:
        return 0.0, 0.0
    return corner_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg)


@njit_noalloc
def segment_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    """The segment contacts of :func:`contact_loads_grouped`, group by group (the whole sum
    without corners)."""
    frame = m.surf_frame
    groups = m.cp_groups
    disc = m.cp_group_disc
    fl = m.foot_law
    fa, fb, fc, fd, fe, fv = fl[0], fl[1], fl[2], fl[3], fl[4], fl[5]
    cp_seg = m.cp_seg
    cp_xy = m.cp_xy
    cp_law = m.cp_law
    cp_k = m.cp_k
    cp_c = m.cp_c
    cp_region = m.cp_region
    mu = m.mu
    v_fric = m.v_friction
    max_pen_foot = 0.0
    max_pen_seat = 0.0
    for g in range(groups.shape[0]):
        i0 = groups[g, 0]
        i1 = groups[g, 1]
        s = cp_seg[i0]
        c = cs[s]
        sg = sn[s]
        ox = origin[s, 0]
        oy = origin[s, 1]
        sfx = 0.0
        sfy = 0.0
        sfn = 0.0
        smo = 0.0
        deepest = 0.0
        dcx = c * disc[g, 0] - sg * disc[g, 1]  # the group's bounding disc, relative to the origin
        dcy = sg * disc[g, 0] + c * disc[g, 1]
        for j in range(groups[g, 2], groups[g, 3]):
            ux = pose[j, 2]
            uy = pose[j, 3]
            sx = pose[j, 0]
            sy = pose[j, 1]
            nx = -uy
            ny = ux
            if (ox + dcx - sx) * nx + (oy + dcy - sy) * ny > disc[g, 2]:
                continue  # the disc, so every point of the group, is in front of this line
            length = frame[j, 2]
            # the segment origin's velocity relative to the surface's velocity field there, and
            # the segment's angular velocity relative to the surface's
            ws = pose[j, 8]
            ovx = ovel[s, 0] - (pose[j, 6] - ws * (oy - pose[j, 5]))
            ovy = ovel[s, 1] - (pose[j, 7] + ws * (ox - pose[j, 4]))
            w = omega[s] - ws
            if cp_law[i0] == LAW_FOOT:
                for i in range(i0, i1):
                    lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]  # point relative to the origin
                    ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                    rx = ox + lx - sx
                    ry = oy + ly - sy
                    along = rx * ux + ry * uy
                    dist = rx * nx + ry * ny
                    if along < 0.0 or along > length or dist >= 0.0:
                        continue
                    deepest = max(deepest, -dist)
                    rvx = ovx - w * ly
                    rvy = ovy + w * lx
                    fn = foot_contact_wright1998(-dist, -(rvx * nx + rvy * ny), fa, fb, fc, fd, fe, fv)
                    if fn <= 0.0:
                        continue
                    ft = smooth_coulomb_friction(fn, rvx * ux + rvy * uy, mu, v_fric)
                    fx = fn * nx + ft * ux
                    fy = fn * ny + ft * uy
                    sfx += fx
                    sfy += fy
                    sfn += fn
                    smo += lx * fy - ly * fx  # about the segment origin; shifted below
            elif cp_law[i0] == LAW_KNEE:
                for i in range(i0, i1):
                    lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]
                    ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                    rx = ox + lx - sx
                    ry = oy + ly - sy
                    along = rx * ux + ry * uy
                    dist = rx * nx + ry * ny
                    if along < 0.0 or along > length or dist >= 0.0:
                        continue
                    deepest = max(deepest, -dist)
                    rvx = ovx - w * ly
                    rvy = ovy + w * lx
                    fn = knee_bolster_hunt_crossley(-dist, -(rvx * nx + rvy * ny), cp_k[i], cp_c[i])
                    if fn <= 0.0:
                        continue
                    ft = smooth_coulomb_friction(fn, rvx * ux + rvy * uy, mu, v_fric)
                    fx = fn * nx + ft * ux
                    fy = fn * ny + ft * uy
                    sfx += fx
                    sfy += fy
                    sfn += fn
                    smo += lx * fy - ly * fx
            else:
                for i in range(i0, i1):
                    lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]
                    ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                    rx = ox + lx - sx
                    ry = oy + ly - sy
                    along = rx * ux + ry * uy
                    dist = rx * nx + ry * ny
                    if along < 0.0 or along > length or dist >= 0.0:
                        continue
                    deepest = max(deepest, -dist)
                    rvx = ovx - w * ly
                    rvy = ovy + w * lx
                    fn = cp_k[i] * (-dist) - cp_c[i] * (rvx * nx + rvy * ny)
                    if fn <= 0.0:
                        continue
                    vt = rvx * ux + rvy * uy
                    ft = -mu * fn * vt / math.sqrt(vt * vt + v_fric * v_fric)
                    fx = fn * nx + ft * ux
                    fy = fn * ny + ft * uy
                    sfx += fx
                    sfy += fy
                    sfn += fn
                    smo += lx * fy - ly * fx
        seg_f[s, 0] += sfx
        seg_f[s, 1] += sfy
        seg_mo[s] += smo + ox * sfy - oy * sfx
        if cp_law[i0] == LAW_FOOT:
            max_pen_foot = max(max_pen_foot, deepest)
        else:
            max_pen_seat = max(max_pen_seat, deepest)
        if want_out:
            r = cp_region[i0]
            out[o_reg + 3 * r] += sfx
            out[o_reg + 3 * r + 1] += sfy
            out[o_reg + 3 * r + 2] += sfn
    return max_pen_foot, max_pen_seat


@njit_noalloc
def corner_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, o_reg):
    """The corner contacts of :func:`contact_loads_grouped`, group by group: for every group
    whose surfaces include both of a corner's, one test of the first surface's along per point
    (which almost every point fails), and the corner's load where it is in the wedge. Adds to
    seg_f, seg_mo and the region outputs; returns the deepest foot and seat corner penetrations."""
    groups = m.cp_groups
    cp_xy = m.cp_xy
    max_pen_foot = 0.0
    max_pen_seat = 0.0
    for g in range(groups.shape[0]):
        i0 = groups[g, 0]
        i1 = groups[g, 1]
        s = m.cp_seg[i0]
        c = cs[s]
        sg = sn[s]
        ox = origin[s, 0]
        oy = origin[s, 1]
        for k in range(m.corners.shape[0]):
            ka = m.corners[k, 0]
            kb = m.corners[k, 1]
            if ka < groups[g, 2] or ka >= groups[g, 3] or kb < groups[g, 2] or kb >= groups[g, 3]:
                continue
            sfx = 0.0
            sfy = 0.0
            sfn = 0.0
            smo = 0.0
            deepest = 0.0
            for i in range(i0, i1):
                lx = c * cp_xy[i, 0] - sg * cp_xy[i, 1]
                ly = sg * cp_xy[i, 0] + c * cp_xy[i, 1]
                fx, fy, fn, pen = corner_load(m, i, k, ox + lx, oy + ly, ovel[s, 0] - omega[s] * ly, ovel[s, 1] + omega[s] * lx, pose)
                deepest = max(deepest, pen)
                if fn <= 0.0:
                    continue
                sfx += fx
                sfy += fy
                sfn += fn
                smo += lx * fy - ly * fx
            seg_f[s, 0] += sfx
            seg_f[s, 1] += sfy
            seg_mo[s] += smo + ox * sfy - oy * sfx
            if m.cp_law[i0] == LAW_FOOT:
                max_pen_foot = max(max_pen_foot, deepest)
            else:
                max_pen_seat = max(max_pen_seat, deepest)
            if want_out:
                r = m.cp_region[i0]
                out[o_reg + 3 * r] += sfx
                out[o_reg + 3 * r + 1] += sfy
                out[o_reg + 3 * r + 2] += sfn
    return max_pen_foot, max_pen_seat


@njit_noalloc
def contact_force_distal_of(m, s, cs, sn, origin, omega, ovel, pose):
    """The summed contact force (fx, fy) (N) on the points of thigh ``s`` distal of the femur load
    cell's cut (``m.fem_distal_points``: local y below m.fem_cut_y; the thigh's y runs from 0 at
    the hip to minus its length at the knee), in the order of their indices. The same laws and
    friction as :func:`contact_loads_per_point`, point by point, corners included. Used for the
    femur load cell's output only (the state derivative does not call it). Where the points'
    bounding disc (``m.fem_distal_disc``) lies in front of every surface they may touch, none is
    loaded and the sum is (0, 0) without visiting them, as each would have added nothing."""
    cp_seg = m.cp_seg
    cp_xy = m.cp_xy
    k = (s - 1) // 3  # the thigh's row: 0 right (segment 1), 1 left (segment 4)
    disc = m.fem_distal_disc
    dx = origin[s, 0] + cs[s] * disc[k, 0] - sn[s] * disc[k, 1]
    dy = origin[s, 1] + sn[s] * disc[k, 0] + cs[s] * disc[k, 1]
    clear = True
    for j in range(m.fem_distal_surfaces[k, 0], m.fem_distal_surfaces[k, 1]):
        if (dx - pose[j, 0]) * -pose[j, 3] + (dy - pose[j, 1]) * pose[j, 2] <= disc[k, 2]:
            clear = False
            break
    if clear:
        return 0.0, 0.0
    fx_sum = 0.0
    fy_sum = 0.0
    for i in m.fem_distal_points:
        if cp_seg[i] != s:
            continue
        px = origin[s, 0] + cs[s] * cp_xy[i, 0] - sn[s] * cp_xy[i, 1]
        py = origin[s, 1] + sn[s] * cp_xy[i, 0] + cs[s] * cp_xy[i, 1]
        vx = ovel[s, 0] - omega[s] * (py - origin[s, 1])
        vy = ovel[s, 1] + omega[s] * (px - origin[s, 0])
        fx, fy, _, _ = point_load(m, i, px, py, vx, vy, pose)
        fx_sum += fx
        fy_sum += fy
    return fx_sum, fy_sum
