"""Helpers of tests/unit/test_jacobian.py: finite differences of the state derivative and the
branch signature of a state (every switch of the model), to keep FD steps off the switches."""

from __future__ import annotations

import numpy as np

from footwell.model.assembly import LAW_FOOT, LAW_KNEE
from footwell.numerics.jacobian import jacobian, new_jacobian_workspace
from footwell.numerics.rhs import derivative, new_workspace
from footwell.physics.muscle_hill_gerritsen1998 import ce_velocity
from footwell.physics.skeleton_gait2d import frames_cs
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.physics.vehicle_pulse import vehicle_motion


def poses(A, inp, t):
    """The surfaces' poses at t (physics.intrusion.surface_poses): start, tangent, frame origin,
    its velocity and the angular velocity, per surface."""
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = np.empty((A.surfaces.shape[0], NPOSE))
    surface_poses(t, A, inp, vd, vv, pose)
    return pose


def relative_velocity(pose_j, px, py, vx, vy):
    """A point's velocity (vx, vy) at (px, py) relative to the velocity field of surface pose_j."""
    w = pose_j[8]
    return vx - (pose_j[6] - w * (py - pose_j[5])), vy - (pose_j[7] + w * (px - pose_j[4]))


def analytic(A, inp, t, x):
    dx = np.empty(24)
    J = np.empty((24, 24))
    status = jacobian(t, np.ascontiguousarray(x, float), A, inp, new_workspace(), new_jacobian_workspace(), dx, J)
    assert status == 0
    return dx, J


def fd_steps(x, rel=1e-6):
    """Per-component central-difference steps: rel * max(1, |x_k|) (m, rad, m/s, rad/s, L_CEopt)."""
    return rel * np.maximum(1.0, np.abs(x))


def central_fd(A, inp, t, x, h):
    """Central differences of evaluate (rhs.derivative) with steps h (24,), column by column."""
    n = x.size
    J = np.empty((n, n))
    for k in range(n):
        xp = x.copy()
        xm = x.copy()
        xp[k] += h[k]
        xm[k] -= h[k]
        J[:, k] = (derivative(t, xp, A, inp) - derivative(t, xm, A, inp)) / (xp[k] - xm[k])
    return J


def switch_signature(A, inp, t, x):
    """The branch taken at every switch of the state derivative at (t, x), as a bool vector:
    per contact point and surface (within the length at either end, behind the line, force
    above the clamp), per belt (stretched), per muscle (SEE stretched, shortening branch of
    the force balance, above the taper, positive length, quadratic fL above zero, v < 0)."""
    _, omega, origin, ovel, cs, sn = frames_cs(x[:9].copy(), x[9:18].copy(), A.joint_offset)
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = poses(A, inp, t)
    s = A.cp_seg
    lx = cs[s] * A.cp_xy[:, 0] - sn[s] * A.cp_xy[:, 1]
    ly = sn[s] * A.cp_xy[:, 0] + cs[s] * A.cp_xy[:, 1]
    px = origin[s, 0] + lx
    py = origin[s, 1] + ly
    foot = A.cp_law == LAW_FOOT
    a, b, c, d, e, vr = A.foot_law
    sig = []
    for j in range(A.surfaces.shape[0]):
        on = (A.cp_surf_lo <= j) & (j < A.cp_surf_hi)
        ux, uy = pose[j, 2:4]
        length = A.surf_frame[j, 2]
        rx = px - pose[j, 0]
        ry = py - pose[j, 1]
        rvx, rvy = relative_velocity(pose[j], px, py, ovel[s, 0] - omega[s] * ly, ovel[s, 1] + omega[s] * lx)
        along = rx * ux + ry * uy
        dist = -rx * uy + ry * ux
        pen = np.maximum(-dist, 1e-300)
        pr = rvx * uy - rvy * ux
        knee = A.cp_law == LAW_KNEE  # Hunt-Crossley: k p + lam p pdot
        fn = np.where(foot, a * pen**b + c * pen**d * pr * (pr * pr + vr * vr) ** (0.5 * (e - 1.0)),
                      np.where(knee, A.cp_k * pen + A.cp_c * pen * pr, A.cp_k * pen + A.cp_c * pr))
        inside = (along >= 0.0) & (along <= length) & (dist < 0.0)
        sig += [along[on] >= 0.0, along[on] <= length, dist[on] < 0.0, (inside & (fn > 0.0))[on]]
    if A.corners is not None and A.corners.shape[0]:
        # corners (contact.corner_contact): per point that may touch both surfaces, in the wedge and
        # its force above the clamp (the wedge's edges are the segments' along switches above)
        from corner_helpers import corner_contacts

        wedge = np.zeros((A.corners.shape[0], s.size), bool)
        loaded = np.zeros_like(wedge)
        for i, k, dd, pdot, _ in corner_contacts(A, pose, x):
            wedge[k, i] = True
            if foot[i]:
                f = a * dd**b + c * dd**d * pdot * (pdot * pdot + vr * vr) ** (0.5 * (e - 1.0))
            elif A.cp_law[i] == LAW_KNEE:
                f = A.cp_k[i] * dd + A.cp_c[i] * dd * pdot
            else:
                f = A.cp_k[i] * dd + A.cp_c[i] * pdot
            loaded[k, i] = f > 0.0
        sig += [wedge.ravel(), loaded.ravel()]
    if inp.belts_on:
        options = inp.belt_damping_on or inp.pretension_on or inp.limiter_on
        stretched = []
        for k in range(2):
            th = x[2]
            bx = origin[0, 0] + np.cos(th) * A.belt_attach[k, 0] - np.sin(th) * A.belt_attach[k, 1]
            by = origin[0, 1] + np.sin(th) * A.belt_attach[k, 0] + np.cos(th) * A.belt_attach[k, 1]
            length = np.hypot(A.belt_anchor[k, 0] + vd - bx, A.belt_anchor[k, 1] - by)
            if not options:
                stretched.append(length > inp.belt_rest[k])
                continue
            # the restraint options' switches: stretched (against the pretensioned rest length),
            # force above the clamp at 0, below the load limiter's cap; and the pretensioner's
            # stroke (before, during, after)
            u = (t - inp.pretension_t_fire) / inp.pretension_duration
            z = min(max(u, 0.0), 1.0)
            pull = inp.pretension_pull_in[k] * z * z * (3.0 - 2.0 * z) if inp.pretension_on else 0.0
            pull_rate = 6.0 * inp.pretension_pull_in[k] * z * (1.0 - z) / inp.pretension_duration if inp.pretension_on else 0.0
            rest = inp.belt_rest[k] - pull
            lvx = ovel[0, 0] - omega[0] * (by - origin[0, 1])
            lvy = ovel[0, 1] + omega[0] * (bx - origin[0, 0])
            ax, ay = A.belt_anchor[k, 0] + vd - bx, A.belt_anchor[k, 1] - by
            rate = (ax * (vv - lvx) - ay * lvy) / length + pull_rate
            kb = A.belt_ref_force[k] / (A.belt_strain_at_ref[k] * inp.belt_rest[k])
            f = kb * (length - rest) + (inp.belt_damping[k] * rate if inp.belt_damping_on else 0.0)
            sig.append(np.array([f > 0.0, (f < inp.belt_force_limit[k]) if inp.limiter_on else True, u > 0.0, u < 1.0]))
            stretched.append(length > rest)
        sig.append(np.array(stretched))
    if inp.muscles_on:
        for k in range(6):
            lm = A.mus_lmuscle[k] - np.dot(A.mus_ma[k], x[3:6] - A.mus_qref)
            lce = x[18 + k]
            u = lm - lce * A.mus_lceopt[k] - A.mus_lslack[k]
            f = A.mus_k1 * u + (u * u / (A.mus_umax * A.mus_lslack[k]) ** 2 if u > 0 else 0.0)
            xw = (lce - 1.0) / A.mus_width[k]
            fl = np.exp(-xw * xw) if A.fl_gaussian else max(0.0, 1.0 - xw * xw)
            z = lce / A.fl_taper if A.fl_taper > 0 else 1.0
            tau = 1.0 if lce >= A.fl_taper else (0.0 if lce <= 0 else z * z * (3 - 2 * z))
            g = inp.act[k] * fl * tau
            v = ce_velocity(f, g, A.vmax, A.hill_a, A.gmax, A.beta)
            sig.append(np.array([u > 0, f < g, lce >= A.fl_taper, lce > 0, 1.0 - xw * xw > 0, v < 0]))
    return np.concatenate(sig)


def off_switches(A, inp, t, x, h, factor=4.0):
    """True if no branch changes within factor * h of x along any coordinate (the FD steps are
    h and h/2, so then no difference quotient straddles a switch)."""
    s0 = switch_signature(A, inp, t, x)
    for k in range(x.size):
        for sgn in (1.0, -1.0):
            xp = x.copy()
            xp[k] += sgn * factor * h[k]
            if not np.array_equal(switch_signature(A, inp, t, xp), s0):
                return False
    return True
