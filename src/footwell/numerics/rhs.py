"""The compiled state derivative of the footwell model: a pure function of (t, x, model, inputs).

State x (24): q (9 generalised coordinates, see physics/skeleton_gait2d.py), qd (9), and the
normalised CE length L_CE/L_CEopt of the six right-leg muscles (order of
``footwell.model.schema.MUSCLE_NAMES``). ``evaluate`` writes dx/dt and, on request, every force
of interest (layout :data:`OUTPUT_NAMES`) into caller-owned arrays and returns a status code.
Its scratch arrays come in a :data:`Workspace` (one per integration or output pass, never shared
between threads): it allocates nothing, and is compiled without numba's reference counting.

The equations come from the physics modules; this module only assembles them:
gravity, foot/seat/back contacts with friction (relative to the moving interior, summed in
numerics/contact_loads.py), belts, passive joint moments, muscles, then M qdd = Q - C.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from footwell.model.assembly import REGIONS, SURFACES
from footwell.model.layout import NMUS, NX, STATE_NAMES  # noqa: F401 (re-exported)
from footwell.model.schema import MUSCLE_NAMES
from footwell.numerics.compile import njit, njit_inline, njit_noalloc, njit_pointer_target, pruned_when_none
from footwell.numerics.kernel_pointers import pointers_for
from footwell.numerics.linalg import cholesky_solve_inplace
from footwell.numerics.contact_loads import contact_force_distal_of, contact_loads_grouped
from footwell.physics.activation_dynamics import activation_interval, activation_now
from footwell.physics.contact_laws import belt_force, belt_tension, pretensioner_pull_in
from footwell.physics.intrusion import NPOSE, intrusion_now, surface_poses
from footwell.physics.muscle_hill_gerritsen1998 import ce_velocity, force_length, see_force, zero_length_taper
from footwell.physics.passive_riener_edrich1999 import riener_edrich_moments
from footwell.physics.skeleton_gait2d import (
    NQ,
    NSEG,
    frames_cs_into,
    generalized_forces_from_segment_loads,
    mass_matrix_and_bias_cs,
    point_jacobian,
    point_world_cs,
)
from footwell.physics.vehicle_pulse import vehicle_motion


#: numeric inputs of one simulation (activations, switches, belt rest lengths, vehicle motion,
#: and the restraint options of issue 13, all off unless their switch is on: belt damping
#: coefficients (N s/m, lap and shoulder), pretensioner pull-in (m, lap and shoulder), firing
#: time (s, simulation time) and duration (s), load-limiter plateaus (N, inf = none))
Inputs = namedtuple(
    "Inputs",
    ["act", "muscles_on", "belts_on", "belt_rest", "pulse_t0", "pulse_dt", "pulse_a", "pulse_v", "pulse_d",
     # activation table (physics/activation_dynamics.py); empty (0 rows): the constant ``act``
     "act_t", "act_a", "act_da", "act_a_before", "act_da_before",
     # toepan and floorpan intrusion table (physics/intrusion.py): knot times (n,), values and
     # rates (n, 6) of (d_x, d_y, theta) of the toepan and of the floorpan; times None (and the
     # others 0 rows): off (a type, so that numba compiles the model without intrusion's code)
     "intr_t", "intr_p", "intr_v",
     # restraint options (physics/contact_laws.py belt_force, pretensioner_pull_in); the
     # plateaus None while no option is on (a type: the paper's belts compile without their code)
     "belt_damping_on", "belt_damping", "pretension_on", "pretension_pull_in", "pretension_t_fire", "pretension_duration",
     "limiter_on", "belt_force_limit"],
)

# ----- output layout -----
_names: list[str] = []
for _r in REGIONS:
    _names += [f"{_r}_Fx_N", f"{_r}_Fy_N", f"{_r}_Fn_N"]
_names += [f"F_{m}_N" for m in MUSCLE_NAMES]
_names += [f"vce_{m}_lceopt_per_s" for m in MUSCLE_NAMES]
_names += ["F_lap_belt_N", "F_shoulder_belt_N"]
_names += [f"M_passive_{j}_Nm" for j in ("hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")]
_names += [f"M_muscle_{j}_Nm" for j in ("hip_r", "knee_r", "ankle_r")]
_names += ["F_ankle_hinge_r_x_N", "F_ankle_hinge_r_y_N", "F_ankle_hinge_l_x_N", "F_ankle_hinge_l_y_N"]
_names += ["F_RF_N", "F_FF_N", "F_AT_N", "F_AJ_N", "F_AJC_N", "F_RF_l_N", "F_AJ_l_N"]
_names += ["heel_gap_r_m", "heel_gap_l_m", "max_penetration_foot_m", "max_penetration_seat_m", "forefoot_gap_r_m"]
_names += ["vehicle_x_m", "vehicle_vx_m_per_s", "vehicle_ax_m_per_s2", "hat_com_x_m", "hat_com_y_m"]
_names += [f"activation_{m}" for m in MUSCLE_NAMES]
# femur load cells (knee file's femur_load_cell): axial force at the cut, compression positive,
# hinge-type (muscles act as joint torques), and for the right leg with the pull of the muscles
# that cross the cut added (the bone's share); clearance of each knee from the knee bolster
_names += ["F_femur_r_N", "F_femur_l_N", "F_femur_muscle_r_N", "knee_gap_r_m", "knee_gap_l_m"]
# toepan and floorpan intrusion (intrusion option; zero while it is off): the pivot's rearward and
# upward displacement relative to the car, and the counter-clockwise (toe-up) rotation about it
_names += ["toepan_intrusion_rearward_m", "toepan_intrusion_upward_m", "toepan_rotation_deg",
           "floorpan_intrusion_rearward_m", "floorpan_intrusion_upward_m", "floorpan_rotation_deg"]
# restraint options (issue 13): the belts' current rest lengths (shortened by a pretensioner), and
# the signed distance of the pelvis point (restraints.pelvis_back_contact) from the seat-back
# line, positive in the cabin, whether or not its contact is on
_names += ["belt_rest_length_lap_m", "belt_rest_length_shoulder_m", "pelvis_back_gap_m"]
OUTPUT_NAMES = tuple(_names)
NOUT = len(OUTPUT_NAMES)
OUT = {n: i for i, n in enumerate(OUTPUT_NAMES)}

_O_REG = OUT[f"{REGIONS[0]}_Fx_N"]
_O_MUS = OUT["F_glutei_N"]
_O_VCE = OUT["vce_glutei_lceopt_per_s"]
_O_BELT = OUT["F_lap_belt_N"]
_O_PASS = OUT["M_passive_hip_r_Nm"]
_O_MMOM = OUT["M_muscle_hip_r_Nm"]
_O_HINGE = OUT["F_ankle_hinge_r_x_N"]
_O_RF = OUT["F_RF_N"]
_O_GAP = OUT["heel_gap_r_m"]
_O_VEH = OUT["vehicle_x_m"]
_O_ACT = OUT["activation_glutei"]
_O_FEM = OUT["F_femur_r_N"]
_O_KGAP = OUT["knee_gap_r_m"]
_O_INTR = OUT["toepan_intrusion_rearward_m"]
_S_KNEE = SURFACES.index("knee_bolster")
_O_BREST = OUT["belt_rest_length_lap_m"]
_O_PELVIS = OUT["pelvis_back_gap_m"]

STATUS_OK = 0
STATUS_SINGULAR = 1
STATUS_NONFINITE = 2

#: caller-owned scratch arrays of one evaluation, so that :func:`evaluate` allocates nothing
#: (one allocation costs about as much as 50 floating-point operations here). Not shared
#: between threads: every integration and every output pass makes its own.
Workspace = namedtuple(
    "Workspace",
    ["theta", "omega", "origin", "ovel", "cs", "sn", "M", "C", "com", "com_bias", "seg_f", "seg_mo", "Q", "acc", "crba", "jac",
     # the interior surfaces' poses at the evaluation's time (physics.intrusion.surface_poses)
     "pose"],
)


@njit
def new_workspace():
    """A fresh :data:`Workspace`."""
    return Workspace(
        np.empty(NSEG), np.empty(NSEG), np.empty((NSEG, 2)), np.empty((NSEG, 2)), np.empty(NSEG), np.empty(NSEG),
        np.empty((NQ, NQ)), np.empty(NQ), np.empty((NSEG, 2)), np.empty((NSEG, 2)), np.empty((NSEG, 2)), np.empty(NSEG),
        np.empty(NQ), np.empty(NQ), np.empty((9, NSEG)), np.empty((2, NQ)), np.empty((len(SURFACES), NPOSE)),
    )


@njit_pointer_target
def evaluate(t, x, m, inp, ws, dx, out):
    """Write dx/dt into ``dx`` (24,) and, when ``out`` has room for them (NOUT,), the outputs
    into ``out``; pass a (1,) array for none. (A flag argument would be a literal constant at
    every call site, and numba would compile one copy of this function per literal value.)

    ``m`` is a :data:`~footwell.model.assembly.ModelArrays`, ``inp`` an :data:`Inputs`, ``ws``
    a :data:`Workspace` (from :func:`new_workspace`).
    Returns STATUS_OK, STATUS_SINGULAR (mass matrix not positive definite) or STATUS_NONFINITE.
    """
    want_out = out.shape[0] >= NOUT
    q = x[0:NQ]
    qd = x[NQ : 2 * NQ]
    omega = ws.omega
    origin = ws.origin
    ovel = ws.ovel
    cs = ws.cs
    sn = ws.sn
    frames_cs_into(q, qd, m.joint_offset, ws.theta, omega, origin, ovel, cs, sn)
    M = ws.M
    C = ws.C
    com = ws.com
    com_bias = ws.com_bias
    mass_matrix_and_bias_cs(cs, sn, omega, origin, m.seg_mass, m.seg_inertia, m.seg_com, M, C, com, com_bias, ws.crba)

    seg_f = ws.seg_f
    seg_mo = ws.seg_mo
    g = m.gravity
    for s in range(NSEG):
        fy = -m.seg_mass[s] * g
        seg_f[s, 0] = 0.0
        seg_f[s, 1] = fy
        seg_mo[s] = com[s, 0] * fy

    if want_out:
        for i in range(out.shape[0]):
            out[i] = 0.0

    # ---- interior motion; surface j is the line from (sx, sy) with unit tangent (ux, uy) and
    # normal (-uy, ux) pointing to the occupant side, moving with the car by vd and, with the
    # intrusion option, the toepan and floorpan relative to it: their poses ----
    vd, vv, va = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = ws.pose
    surface_poses(t, m, inp, vd, vv, pose)

    # ---- contact points ----
    max_pen_foot, max_pen_seat = contact_loads_grouped(m, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, want_out, _O_REG)

    # ---- belts (on the HAT) ----
    if inp.belts_on:
        for b in range(2):
            rest = inp.belt_rest[b]
            if rest <= 0.0:
                continue
            px, py = point_world_cs(0, m.belt_attach[b, 0], m.belt_attach[b, 1], cs, sn, origin)
            ax = m.belt_anchor[b, 0] + vd - px
            ay = m.belt_anchor[b, 1] - py
            length = math.sqrt(ax * ax + ay * ay)
            k = m.belt_ref_force[b] / (m.belt_strain_at_ref[b] * rest)
            tension, rest_now = belt_tension_now(inp.belt_force_limit, t, b, px, py, ax, ay, length, k, rest, origin, omega, ovel, vv, inp)
            if want_out:
                out[_O_BREST + b] = rest_now
            if tension > 0.0:
                fx = tension * ax / length
                fy = tension * ay / length
                seg_f[0, 0] += fx
                seg_f[0, 1] += fy
                seg_mo[0] += px * fy - py * fx
            if want_out:
                out[_O_BELT + b] = tension

    Q = ws.Q
    for i in range(NQ):
        Q[i] = 0.0
    # seg_f and seg_mo become subtree sums here; the feet are leaves, so theirs stay their own
    generalized_forces_from_segment_loads(seg_f, seg_mo, origin, Q)

    # ---- passive joint moments (both legs) ----
    pe_terms = m.pe_terms
    pe_const = m.pe_const
    for leg in range(2):
        j0 = 3 + 3 * leg
        th, tk, ta = riener_edrich_moments(q[j0], q[j0 + 1], q[j0 + 2], pe_terms, pe_const)
        Q[j0] += th
        Q[j0 + 1] += tk
        Q[j0 + 2] += ta
        if want_out:
            out[_O_PASS + 3 * leg] = th
            out[_O_PASS + 3 * leg + 1] = tk
            out[_O_PASS + 3 * leg + 2] = ta

    # ---- muscles (right leg) ----
    f_at = 0.0
    for k in range(NMUS):
        dx[2 * NQ + k] = 0.0
    if inp.muscles_on:
        act = inp.act
        n_tab = inp.act_t.shape[0]
        i_tab = activation_interval(t, inp.act_t) if n_tab > 1 else 0
        ma = m.mus_ma
        qref = m.mus_qref
        lmuscle = m.mus_lmuscle
        lceopts = m.mus_lceopt
        lslack = m.mus_lslack
        width = m.mus_width
        fmax = m.mus_fmax
        umax, k1, gauss, taper = m.mus_umax, m.mus_k1, m.fl_gaussian, m.fl_taper
        vmax, hill_a, gmax, beta = m.vmax, m.hill_a, m.gmax, m.beta
        for k in range(NMUS):
            lm = lmuscle[k]
            for jj in range(3):
                lm -= ma[k, jj] * (q[3 + jj] - qref[jj])
            lce = x[2 * NQ + k]
            f_see = see_force(lm - lce * lceopts[k] - lslack[k], lslack[k], umax, k1)
            tau = zero_length_taper(lce, taper)
            a_k = act[k] if n_tab == 0 else activation_now(t, k, i_tab, inp.act_t, inp.act_a, inp.act_da, inp.act_a_before, inp.act_da_before)
            act_fl = a_k * force_length(lce, width[k], gauss) * tau
            v = ce_velocity(f_see, act_fl, vmax, hill_a, gmax, beta)
            if v < 0.0:
                v *= tau  # the zero-length floor: shortening slows to a stop near L_CE = 0
            dx[2 * NQ + k] = v
            force = f_see * fmax[k]
            for jj in range(3):
                Q[3 + jj] += ma[k, jj] * force
            if k >= 4:
                f_at += force
            if want_out:
                out[_O_MUS + k] = force
                out[_O_VCE + k] = v
                out[_O_ACT + k] = a_k
                for jj in range(3):
                    out[_O_MMOM + jj] += ma[k, jj] * force

    # ---- accelerations ----
    rhs = ws.acc
    for i in range(NQ):
        rhs[i] = Q[i] - C[i]
    ok = cholesky_solve_inplace(M, rhs)
    for i in range(NQ):
        dx[i] = qd[i]
        dx[NQ + i] = rhs[i]
    if not ok:
        return STATUS_SINGULAR
    for i in range(dx.shape[0]):
        if not math.isfinite(dx[i]):
            return STATUS_NONFINITE

    if want_out:
        # ankle hinge reactions: force from shank on foot, Newton's law on the foot
        jac = ws.jac
        for leg in range(2):
            s = 3 + 3 * leg
            point_jacobian(s, com[s, 0], com[s, 1], origin, jac)
            acx = com_bias[s, 0]
            acy = com_bias[s, 1]
            for i in range(NQ):
                acx += jac[0, i] * rhs[i]
                acy += jac[1, i] * rhs[i]
            hx = m.seg_mass[s] * acx - seg_f[s, 0]
            hy = m.seg_mass[s] * acy - seg_f[s, 1]
            out[_O_HINGE + 2 * leg] = hx
            out[_O_HINGE + 2 * leg + 1] = hy
            if leg == 0:
                out[_O_RF + 3] = math.sqrt(hx * hx + hy * hy)
                # bone-on-bone: remove the triceps surae pull, taken along the shank
                kx = origin[2, 0] - origin[3, 0]
                ky = origin[2, 1] - origin[3, 1]
                kl = math.sqrt(kx * kx + ky * ky)
                bx = hx - f_at * kx / kl
                by = hy - f_at * ky / kl
                out[_O_RF + 4] = math.sqrt(bx * bx + by * by)
            else:
                out[_O_RF + 6] = math.sqrt(hx * hx + hy * hy)
        rfx = out[_O_REG + 0]
        rfy = out[_O_REG + 1]
        out[_O_RF + 0] = math.sqrt(rfx * rfx + rfy * rfy)
        ffx = out[_O_REG + 3]
        ffy = out[_O_REG + 4]
        out[_O_RF + 1] = math.sqrt(ffx * ffx + ffy * ffy)
        out[_O_RF + 2] = f_at
        lfx = out[_O_REG + 6]
        lfy = out[_O_REG + 7]
        out[_O_RF + 5] = math.sqrt(lfx * lfx + lfy * lfy)
        # heel clearance from the toepan (surface 0, where it is now), signed, positive in the cabin
        nx = -pose[0, 3]
        ny = pose[0, 2]
        for leg in range(2):
            s = 3 + 3 * leg
            first = -1
            for i in range(m.cp_seg.shape[0]):
                if m.cp_seg[i] == s:
                    first = i
                    break
            hxw, hyw = point_world_cs(s, m.cp_xy[first, 0], m.cp_xy[first, 1], cs, sn, origin)
            out[_O_GAP + leg] = (hxw - pose[0, 0]) * nx + (hyw - pose[0, 1]) * ny
        out[_O_GAP + 2] = max_pen_foot
        out[_O_GAP + 3] = max_pen_seat
        # right forefoot clearance from the toepan: the smallest signed distance of its points
        # (negative while pressing); continues the pedal-force target where the force is zero
        ff = 1e30
        for i in range(m.cp_seg.shape[0]):
            if m.cp_region[i] == 1:
                pxw, pyw = point_world_cs(m.cp_seg[i], m.cp_xy[i, 0], m.cp_xy[i, 1], cs, sn, origin)
                d = (pxw - pose[0, 0]) * nx + (pyw - pose[0, 1]) * ny
                if d < ff:
                    ff = d
        out[_O_GAP + 4] = ff
        out[_O_VEH] = vd
        out[_O_VEH + 1] = vv
        out[_O_VEH + 2] = va
        out[_O_VEH + 3] = com[0, 0]
        out[_O_VEH + 4] = com[0, 1]
        femur_outputs(m, rhs, cs, sn, origin, omega, ovel, com, com_bias, seg_f, pose, jac, out)
        # knee clearance: the knee centre's signed distance from the bolster's knee-centre line
        # (= the knee surface's distance from the bolster face), positive in the cabin
        kx = -pose[_S_KNEE, 3]
        ky = pose[_S_KNEE, 2]
        for leg in range(2):
            s = 2 + 3 * leg
            out[_O_KGAP + leg] = (origin[s, 0] - pose[_S_KNEE, 0]) * kx + (origin[s, 1] - pose[_S_KNEE, 1]) * ky
        intrusion_outputs(inp.intr_t, t, inp, out)
        # pelvis point's clearance from the seat back (surface 3, where it is now), positive in the cabin
        j = 3
        pxw, pyw = point_world_cs(0, m.pelvis_xy[0], m.pelvis_xy[1], cs, sn, origin)
        out[_O_PELVIS] = (pxw - pose[j, 0]) * (-pose[j, 3]) + (pyw - pose[j, 1]) * pose[j, 2]
    return STATUS_OK


def _no_intrusion_outputs(intr_t, t, inp, out):
    return None


@pruned_when_none(_no_intrusion_outputs)
def intrusion_outputs(intr_t, t, inp, out):
    """The intrusion table's coordinates at t (d_x = -rearward, d_y, theta) of the toepan and the
    floorpan, into ``out``. ``intr_t`` is ``inp.intr_t``: None without intrusion, when numba
    compiles the call as nothing (compile.pruned_when_none; the outputs stay 0)."""
    n_in = intr_t.shape[0]
    if n_in == 0:
        return
    i_in = activation_interval(t, intr_t) if n_in > 1 else 0
    for k in range(2):
        dxk, _ = intrusion_now(t, 3 * k, i_in, intr_t, inp.intr_p, inp.intr_v)
        dyk, _ = intrusion_now(t, 3 * k + 1, i_in, intr_t, inp.intr_p, inp.intr_v)
        thk, _ = intrusion_now(t, 3 * k + 2, i_in, intr_t, inp.intr_p, inp.intr_v)
        out[_O_INTR + 3 * k] = -dxk
        out[_O_INTR + 3 * k + 1] = dyk
        out[_O_INTR + 3 * k + 2] = math.degrees(thk)


@njit_noalloc
def femur_outputs(m, qdd, cs, sn, origin, omega, ovel, com, com_bias, seg_f, pose, jac, out):
    """Femur axial force at the load cell of each leg, like a Hybrid III femur load cell.

    Cut the thigh at local y = m.fem_cut_y (mid-thigh). The force F_cut (N) that the proximal
    part exerts on everything distal of the cut (the distal part D of the thigh, the shank and
    the foot) follows from Newton's law on that part:

        F_cut = m_D a_D + m_shank a_shank + m_foot a_foot - F_ext,

    a the centre-of-mass accelerations (J qdd + the velocity-product term, qdd the solved
    accelerations), F_ext every external force on the part: gravity, the contact loads on the
    shank and foot (``seg_f`` of the shank holds them summed with the foot's, after
    generalized_forces_from_segment_loads) and on the thigh's points distal of the cut (the knee
    bolster and the distal seat-pan points). D holds m.fem_distal_mass with its centre of mass at
    local (0, m.fem_distal_com_y). The femur force is F_cut . d, d the unit vector from hip to
    knee: positive in compression (the proximal femur pushing the distal part away from the hip).

    It is a hinge-type force: the muscles act as joint torques, which are couples and do not enter
    Newton's force law, so the muscle-tendon forces that cross the cut are not in it (the force
    of the thigh as a whole, bone and muscles together). The bone's share is larger by their pull:
    for the right leg ``F_femur_muscle_r_N`` adds the SEE forces of the muscles crossing the cut
    (m.fem_spanning: hamstrings, rectus femoris, vasti), taken along the thigh axis (the model's
    constant moment arms give no lines of action), as F_AJC does for the ankle. Passive joint
    moments are couples too and are in neither.
    """
    g = m.gravity
    for leg in range(2):
        t = 1 + 3 * leg  # thigh
        k = t + 1  # shank
        f = t + 2  # foot
        fx = m.seg_mass[k] * com_bias[k, 0] + m.seg_mass[f] * com_bias[f, 0]
        fy = m.seg_mass[k] * com_bias[k, 1] + m.seg_mass[f] * com_bias[f, 1]
        for seg in (k, f):
            point_jacobian(seg, com[seg, 0], com[seg, 1], origin, jac)
            for i in range(NQ):
                fx += m.seg_mass[seg] * jac[0, i] * qdd[i]
                fy += m.seg_mass[seg] * jac[1, i] * qdd[i]
        # the distal part of the thigh: acceleration of its centre of mass P, a_P = J_P qdd +
        # a_bias(com) - omega^2 (P - com) (the angular-acceleration term is in J_P qdd)
        md = m.fem_distal_mass
        px, py = point_world_cs(t, 0.0, m.fem_distal_com_y, cs, sn, origin)
        point_jacobian(t, px, py, origin, jac)
        w2 = omega[t] * omega[t]
        ax = com_bias[t, 0] - w2 * (px - com[t, 0])
        ay = com_bias[t, 1] - w2 * (py - com[t, 1])
        for i in range(NQ):
            ax += jac[0, i] * qdd[i]
            ay += jac[1, i] * qdd[i]
        fx += md * ax
        fy += md * ay
        # external forces: shank and foot (seg_f[k] is their subtree sum, gravity included),
        # gravity on D, contacts on the thigh's points distal of the cut
        cx, cy = contact_force_distal_of(m, t, cs, sn, origin, omega, ovel, pose)
        fx -= seg_f[k, 0] + cx
        fy -= seg_f[k, 1] + cy - md * g
        dx = origin[k, 0] - origin[t, 0]
        dy = origin[k, 1] - origin[t, 1]
        dl = math.sqrt(dx * dx + dy * dy)
        out[_O_FEM + leg] = (fx * dx + fy * dy) / dl
    spanning = 0.0
    for k in range(NMUS):
        spanning += m.fem_spanning[k] * out[_O_MUS + k]
    out[_O_FEM + 2] = out[_O_FEM] + spanning


@njit_inline
def belt_rest_length_now(t, b, rest, inp):
    """Belt b's rest length (m) at t and its rate (m/s): ``rest`` shortened by the pretensioner's
    pull-in while it is on (physics.contact_laws.pretensioner_pull_in), else ``rest`` and 0."""
    if not inp.pretension_on:
        return rest, 0.0
    pull, pull_rate = pretensioner_pull_in(t, inp.pretension_t_fire, inp.pretension_duration, inp.pretension_pull_in[b])
    return rest - pull, -pull_rate


def _paper_belt_tension(options, t, b, px, py, ax, ay, length, k, rest, origin, omega, ovel, vv, inp):
    return belt_tension(length, rest, k), rest


@pruned_when_none(_paper_belt_tension)
def belt_tension_now(options, t, b, px, py, ax, ay, length, k, rest, origin, omega, ovel, vv, inp):
    """Belt b's tension (N) and current rest length (m): the paper's belt
    (contact_laws.belt_tension), or :func:`belt_with_options` when a restraint option is on.
    ``options`` is ``inp.belt_force_limit``: None when no option is on, and then numba compiles
    the call as the paper's belt alone (compile.pruned_when_none)."""
    if not restraint_options_on(inp):
        return belt_tension(length, rest, k), rest
    return belt_with_options(t, b, px, py, ax, ay, length, k, rest, origin, omega, ovel, vv, inp)


@njit_inline
def restraint_options_on(inp):
    """Whether any restraint option (belt damping, pretensioner, load limiter) is on."""
    return inp.belt_damping_on or inp.pretension_on or inp.limiter_on


@njit_noalloc  # a call of its own: only the restraint options use it, and inlining it cost compile time
def belt_with_options(t, b, px, py, ax, ay, length, k, rest, origin, omega, ovel, vv, inp):
    """Tension (N) of belt b (0 lap, 1 shoulder) with the restraint options of ``inp``, and
    its current rest length (m). (px, py) is the attachment on the HAT, (ax, ay) the vector
    from it to the anchor (length ``length``), k the paper's stiffness (N/m), rest the belt's
    rest length before any pretensioner (m). The pretensioner shortens the rest length by
    its pull-in (physics.contact_laws.pretensioner_pull_in); the damping acts on the stretch
    rate sdot = dL/dt - dL0/dt, dL/dt = a . (V - Pdot) / L with V the anchor's velocity (the
    car's, vv along x) and Pdot the attachment's; the force law is contact_laws.belt_force."""
    rest_now, rest_rate = belt_rest_length_now(t, b, rest, inp)
    stretch = length - rest_now
    if stretch <= 0.0:
        return 0.0, rest_now
    rate = 0.0
    if inp.belt_damping_on:
        pvx = ovel[0, 0] - omega[0] * (py - origin[0, 1])
        pvy = ovel[0, 1] + omega[0] * (px - origin[0, 0])
        rate = (ax * (vv - pvx) - ay * pvy) / length - rest_rate
    f = belt_force(stretch, rate, k, inp.belt_damping[b], inp.belt_force_limit[b], inp.belt_damping_on, inp.limiter_on)
    return f, rest_now


@njit
def derivative(t, x, m, inp):
    """dx/dt as a new array (convenience for tests and scipy; the integrators use evaluate)."""
    dx = np.empty(x.shape[0])
    out = np.empty(1)
    evaluate(t, x, m, inp, new_workspace(), dx, out)
    return dx


@njit
def outputs_into_kernel(ts, xs, m, inp, res, f_eval):
    """Write the outputs at the states xs (n, 24) and times ts (n,) into the rows of res (n, NOUT);
    ``f_eval`` is :func:`evaluate` as a function pointer (footwell.numerics.kernel_pointers)."""
    dx = np.empty(xs.shape[1])
    ws = new_workspace()
    for i in range(ts.shape[0]):
        f_eval(ts[i], xs[i], m, inp, ws, dx, res[i])


def outputs_into(ts, xs, m, inp, res):
    """Write the outputs at the states xs (n, 24) and times ts (n,) into the rows of res (n, NOUT).
    (A Python function: the compiled loop calls evaluate through a pointer, so that the state
    derivative's code is compiled once, not once more inside the loop.)"""
    outputs_into_kernel(ts, xs, m, inp, res, pointers_for(m, inp)[0])


def outputs_along(ts, xs, m, inp):
    """Outputs (n, NOUT) at the states xs (n, 24) and times ts (n,)."""
    res = np.empty((ts.shape[0], NOUT))
    outputs_into(ts, xs, m, inp, res)
    return res
