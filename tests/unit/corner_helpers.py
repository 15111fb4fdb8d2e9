"""Which contact points are in a corner's wedge (numerics/contact_loads.corner_point), in plain
NumPy: for the tests of the corner contact and the counts of docs/model.md section 4."""

from __future__ import annotations

import numpy as np

try:
    from footwell.model.assembly import CORNER_TOL_M
except ImportError:  # a tree from before the corner contact (for counting its wedge visits)
    CORNER_TOL_M = 1e-9
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.physics.skeleton_gait2d import frames_cs
from footwell.physics.vehicle_pulse import vehicle_motion


def poses_at(A, inp, t):
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = np.empty((A.surfaces.shape[0], NPOSE))
    surface_poses(t, A, inp, vd, vv, pose)
    return pose


def point_positions(A, x):
    """World positions (n, 2) and velocities (n, 2) of every contact point at state x."""
    _, omega, origin, ovel, cs, sn = frames_cs(np.ascontiguousarray(x[:9], float), np.ascontiguousarray(x[9:18], float), A.joint_offset)
    s = A.cp_seg
    lx = cs[s] * A.cp_xy[:, 0] - sn[s] * A.cp_xy[:, 1]
    ly = sn[s] * A.cp_xy[:, 0] + cs[s] * A.cp_xy[:, 1]
    p = np.column_stack([origin[s, 0] + lx, origin[s, 1] + ly])
    v = np.column_stack([ovel[s, 0] - omega[s] * ly, ovel[s, 1] + omega[s] * lx])
    return p, v


def wedge_points(A, pose, x):
    """[(point, corner k, d = |P - C|)] of the points in a corner's wedge (behind both lines,
    beyond a's end, before b's start, both surfaces in the point's range, ends together, concave)."""
    if A.corners is None:  # the corner contact off
        return []
    p, _ = point_positions(A, x)
    rows = []
    for k, (a, b) in enumerate(A.corners):
        ua, ub = pose[a, 2:4], pose[b, 2:4]
        end_a = pose[a, 0:2] + A.surf_frame[a, 2] * ua
        if np.hypot(*(end_a - pose[b, 0:2])) > CORNER_TOL_M or ua[0] * ub[1] - ua[1] * ub[0] <= 0.0:
            continue
        both = (A.cp_surf_lo <= a) & (a < A.cp_surf_hi) & (A.cp_surf_lo <= b) & (b < A.cp_surf_hi)
        r = p - pose[a, 0:2]
        q = p - pose[b, 0:2]
        inside = (both & (r @ ua > A.surf_frame[a, 2]) & (-r[:, 0] * ua[1] + r[:, 1] * ua[0] < 0.0)
                  & (q @ ub < 0.0) & (-q[:, 0] * ub[1] + q[:, 1] * ub[0] < 0.0))
        for i in np.flatnonzero(inside):
            rows.append((int(i), k, float(np.hypot(*q[i]))))
    return rows


def count_in_wedges(A, inp, t, xs):
    """(number of samples with a point in a wedge, deepest d) over the states xs (n, 24) at times t."""
    n, deepest = 0, 0.0
    for ti, xi in zip(t, xs):
        w = wedge_points(A, poses_at(A, inp, float(ti)), xi)
        if w:
            n += 1
            deepest = max(deepest, max(r[2] for r in w))
    return n, deepest


def corner_contacts(A, pose, x):
    """[(point, corner k, d, pdot, v_t)] of the points in a corner's wedge: penetration d = |P - C|,
    its rate and the slip along u = (n_y, -n_x), n = (C - P)/d, relative to surface b's velocity
    field at P (numerics/contact_loads.corner_load)."""
    p, v = point_positions(A, x)
    rows = []
    for i, k, d in wedge_points(A, pose, x):
        b = A.corners[k, 1]
        n = (pose[b, 0:2] - p[i]) / d
        w = pose[b, 8]
        rv = v[i] - (pose[b, 6:8] + w * np.array([-(p[i, 1] - pose[b, 5]), p[i, 0] - pose[b, 4]]))
        rows.append((i, k, d, -rv @ n, rv @ np.array([n[1], -n[0]])))
    return rows
