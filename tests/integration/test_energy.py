"""With every dissipative and driving element off, the total mechanical energy is conserved."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from footwell.model.assembly import LAW_FOOT, REGIONS, with_derived_contacts
from footwell.numerics.integrators import SUCCESS, dopri5
from footwell.physics.skeleton_gait2d import frames, mechanical_energy, point_world
from footwell.simulation import design_state, make_inputs, Scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))  # corner_helpers


R2D = 180.0 / math.pi
SIGMA = (1.0, -1.0, -1.0)  # model angle -> Riener-Edrich angle, and moment -> model torque


def conservative_arrays(A):
    """The model's arrays with friction and contact damping off, and the passive joint moments
    decoupled (each term keeps only its own joint's angle), which makes them conservative."""
    fl = A.foot_law.copy()
    fl[2] = 0.0  # foot damping c
    terms = A.pe_terms.copy()
    for row in terms:
        own = 3 + int(row[0])
        for col in (3, 4, 5):
            if col != own:
                row[col] = 0.0
    # surfaces extended far beyond their ends: a penetrating point that slides past the end of a
    # finite segment loses its force at once, which is not conservative
    surf = A.surfaces.copy()
    for j in range(surf.shape[0]):
        a = surf[j, :2].copy()
        b = surf[j, 2:].copy()
        u = (b - a) / np.linalg.norm(b - a)
        surf[j, :2] = a - 50.0 * u
        surf[j, 2:] = b + 50.0 * u
    return with_derived_contacts(A, mu=0.0, cp_c=np.zeros_like(A.cp_c), foot_law=fl, pe_terms=terms, surfaces=surf)


def joint_potential(A, q):
    """V = -integral of the decoupled passive torques from 0 to q, both legs."""
    e = 0.0
    for leg in range(2):
        for k in range(3):
            qk = q[3 + 3 * leg + k]
            sg = SIGMA[k]
            e -= sg * A.pe_const[k] * qk
            for row in A.pe_terms:
                if int(row[0]) != k:
                    continue
                c = row[3 + k] * sg * R2D
                if c == 0.0:
                    e -= sg * row[1] * math.exp(row[2]) * qk
                else:
                    e -= sg * row[1] * (math.exp(row[2] + c * qk) - math.exp(row[2])) / c
    return e


def contact_potential(A, x):
    """Elastic energy stored in penetrating contact points: a p^(b+1)/(b+1) or k p^2/2."""
    theta, _, origin, _ = frames(x[:9], np.zeros(9), A.joint_offset)
    e = 0.0
    for i in range(A.cp_seg.shape[0]):
        px, py = point_world(A.cp_seg[i], A.cp_xy[i, 0], A.cp_xy[i, 1], theta, origin)
        for j in range(A.cp_surf_lo[i], A.cp_surf_hi[i]):
            x0, y0, x1, y1 = A.surfaces[j]
            L = math.hypot(x1 - x0, y1 - y0)
            ux, uy = (x1 - x0) / L, (y1 - y0) / L
            along = (px - x0) * ux + (py - y0) * uy
            dist = -(px - x0) * uy + (py - y0) * ux
            if 0.0 <= along <= L and dist < 0.0:
                p = -dist
                if A.cp_law[i] == LAW_FOOT:
                    a, b = A.foot_law[0], A.foot_law[1]
                    e += a * p ** (b + 1) / (b + 1)
                else:
                    e += 0.5 * A.cp_k[i] * p * p
    # points in a corner's wedge (contact.corner_contact): the same potentials of d = |P - C|
    # (corners need the surfaces at rest: no intrusion in these tests)
    if A.corners is not None and A.corners.shape[0]:
        from corner_helpers import wedge_points

        pose = resting_poses(A)
        for i, _, d in wedge_points(A, pose, x):
            if A.cp_law[i] == LAW_FOOT:
                a, b = A.foot_law[0], A.foot_law[1]
                e += a * d ** (b + 1) / (b + 1)
            else:
                e += 0.5 * A.cp_k[i] * d * d
    return e


def resting_poses(A):
    """Every surface's pose with the car at rest and no intrusion (physics.intrusion.surface_poses)."""
    from footwell.physics.intrusion import NPOSE

    pose = np.zeros((A.surfaces.shape[0], NPOSE))
    pose[:, 0:2] = A.surfaces[:, 0:2]
    pose[:, 2:4] = A.surf_frame[:, 0:2]
    pose[:, 4:6] = A.surfaces[:, 0:2]
    return pose


def potential_energy(A, x):
    grav = mechanical_energy(x[:9], np.zeros(9), A.joint_offset, A.seg_mass, A.seg_inertia, A.seg_com, A.gravity)
    return grav + contact_potential(A, x) + joint_potential(A, x[:9])


def total_energy(A, x):
    kinetic = mechanical_energy(x[:9], x[9:18], A.joint_offset, A.seg_mass, A.seg_inertia, A.seg_com, 0.0)
    return kinetic + potential_energy(A, x)


@pytest.mark.parametrize("case", ["free_flight", "elastic_contacts"])
def test_energy_is_conserved_over_one_second(model, case):
    A = conservative_arrays(model.arrays)
    x0 = design_state(model)
    if case == "free_flight":
        x0[1] += 2.0  # far above every surface
        x0[9:18] = [0.3, 4.9, 2.0, -3.0, 4.0, 5.0, 1.0, -2.0, 3.0]  # rises and falls back in 1 s
    else:
        x0[1] += 0.03  # dropped onto the seat, feet onto the floor and toepan
    inp = make_inputs(model, Scenario(activations=None, initial_state=x0), x0)
    t_out = np.linspace(0.0, 1.0, 201)
    x_out = np.zeros((201, 24))
    bounds = np.full(24, 1e6)
    res = dopri5(0.0, x0, 1.0, t_out, A, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, bounds, x_out)
    assert res[0] == SUCCESS and res[1] == 201
    E = np.array([total_energy(A, x) for x in x_out])
    kinetic = np.array([total_energy(A, x) - potential_energy(A, x) for x in x_out])
    scale = max(kinetic.max(), 1.0)  # energy exchanged between kinetic and potential forms
    drift = np.max(np.abs(E - E[0])) / scale
    print(f"\n{case}: max kinetic {kinetic.max():.2f} J, relative energy drift {drift:.2e}")
    assert kinetic.max() > 1.0  # something happened
    assert drift < 1e-6


def test_energy_is_conserved_with_the_knees_in_the_bolster(model):
    """The knee bolster option on (issue 13), its damping off (damping_s_per_m = 0) and, as above,
    friction and every other damping off: the body dropped forward onto the seat, the toepan and
    the bolster exchanges kinetic and elastic energy without loss. The knee contact is the
    linear law, so its potential is k p^2 / 2 (contact_potential)."""
    mk = model.with_overrides({"knee.bolster.enabled": True, "knee.bolster.gap_m": 0.0, "knee.bolster_contact.damping_s_per_m": 0.0})
    A = conservative_arrays(mk.arrays)
    knee = np.flatnonzero(np.isin(A.cp_region, [REGIONS.index("knee_r"), REGIONS.index("knee_l")]))
    assert knee.size == 2 and np.all(A.cp_c == 0.0)
    x0 = design_state(mk)
    x0[1] += 0.03
    x0[9] = 0.6  # moving forward into the bolster at 0.6 m/s
    inp = make_inputs(mk, Scenario(activations=None, initial_state=x0), x0)
    t_out = np.linspace(0.0, 1.0, 201)
    x_out = np.zeros((201, 24))
    res = dopri5(0.0, x0, 1.0, t_out, A, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, np.full(24, 1e6), x_out)
    assert res[0] == SUCCESS and res[1] == 201
    only_knees = with_derived_contacts(A, **{f: getattr(A, f)[knee] for f in ("cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c")})
    knee_energy = np.array([contact_potential(only_knees, x) for x in x_out])
    E = np.array([total_energy(A, x) for x in x_out])
    kinetic = np.array([total_energy(A, x) - potential_energy(A, x) for x in x_out])
    drift = np.max(np.abs(E - E[0])) / max(kinetic.max(), 1.0)
    print(f"\nknee contact: max kinetic {kinetic.max():.2f} J, max knee elastic energy {knee_energy.max():.2f} J, relative drift {drift:.2e}")
    assert knee_energy.max() > 1.0  # the knees were loaded
    assert drift < 1e-6


def test_energy_is_conserved_with_a_heel_in_the_corner(model):
    """Corner contact on (contact.corner_contact) with the toepan's and floorpan's real lengths at
    their junction (every other surface end, and their far ends, extended as above), dissipation
    off: the toepan and floorpan moved together so that the junction is 2 mm behind and 5 mm above
    the right heel, which starts 5.4 mm deep in the corner's wedge and is pushed out of it (the
    forefoot points are left out: the toepan, moved 6 cm rearward with the junction, would
    otherwise throw the legs). The corner's force f(d) (C - P)/d, d = |P - C|, is the gradient of
    a d^(b+1)/(b+1), and on the wedge's edges it equals the segments' force: the total energy is
    conserved to 1e-6 as above. Without the corner contact the same start is not (the heel's force
    appears at once when it leaves the wedge): 9e-5."""
    from corner_helpers import point_positions, wedge_points

    mc = model.with_overrides({"contact.corner_contact.enabled": True})
    A0 = mc.arrays
    x0 = design_state(mc)
    heel = point_positions(A0, x0)[0][0]
    surf = A0.surfaces.copy()
    shift = heel + np.array([-0.002, 0.005]) - surf[0, 0:2]  # the junction to heel + (-2, 5) mm
    surf[0:2, 0:2] += shift
    surf[0:2, 2:4] += shift
    for j in range(surf.shape[0]):
        a = surf[j, :2].copy()
        b = surf[j, 2:].copy()
        u = (b - a) / np.linalg.norm(b - a)
        if j != 0:  # the toepan keeps its lower end (the junction)
            surf[j, :2] = a - 50.0 * u
        if j != 1:  # the floorpan keeps its front end
            surf[j, 2:] = b + 50.0 * u
    keep = ~np.isin(A0.cp_region, [REGIONS.index("forefoot_r"), REGIONS.index("forefoot_l")])
    A = conservative_arrays(A0)
    A = with_derived_contacts(A, surfaces=surf, **{f: getattr(A, f)[keep] for f in ("cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c")})
    assert A.corners.tolist() == [[1, 0]]
    assert [w[0] for w in wedge_points(A, resting_poses(A), x0)] == [0]
    inp = make_inputs(mc, Scenario(activations=None, initial_state=x0), x0)
    n = 201
    t_out = np.linspace(0.0, 1.0, n)
    drift = {}
    for on in (True, False):
        arrays = A if on else A._replace(corner_contact=False, corners=None)
        x_out = np.zeros((n, 24))
        res = dopri5(0.0, x0, 1.0, t_out, arrays, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, np.full(24, 1e6), x_out)
        assert res[0] == SUCCESS and res[1] == n
        E = np.array([total_energy(arrays, x) for x in x_out])
        kinetic = np.array([total_energy(arrays, x) - potential_energy(arrays, x) for x in x_out])
        drift[on] = np.max(np.abs(E - E[0])) / max(kinetic.max(), 1.0)
        if on:
            in_wedge = sum(bool(wedge_points(A, resting_poses(A), x)) for x in x_out)
            print(f"\ncorner: {in_wedge} of {n} samples with the heel in the wedge, max kinetic {kinetic.max():.2f} J, relative drift {drift[on]:.2e}")
            assert in_wedge >= 2 and kinetic.max() > 1.0
    print(f"without the corner contact: relative drift {drift[False]:.2e}")
    assert drift[True] < 1e-6
    assert drift[False] > 1e-5


# ---- the restraint options (issue 13): belts and the pelvis point ----------------------------


def belt_potential(A, inp, x):
    """Elastic energy of the stretched belts: k s^2 / 2, or with the elastic load-limiter cap
    F_lim^2 / (2 k) + F_lim (s - F_lim / k) beyond s = F_lim / k (the integral of min(k s, F_lim))."""
    theta, _, origin, _ = frames(x[:9], np.zeros(9), A.joint_offset)
    e = 0.0
    for b in range(2):
        px, py = point_world(0, A.belt_attach[b, 0], A.belt_attach[b, 1], theta, origin)
        s = math.hypot(A.belt_anchor[b, 0] - px, A.belt_anchor[b, 1] - py) - inp.belt_rest[b]
        k = A.belt_ref_force[b] / (A.belt_strain_at_ref[b] * inp.belt_rest[b])
        if s <= 0.0:
            continue
        flim = inp.belt_force_limit[b] if inp.limiter_on else math.inf
        e += 0.5 * k * s * s if k * s <= flim else flim * flim / (2.0 * k) + flim * (s - flim / k)
    return e


RESTRAINT_ENERGY = {
    # name: (overrides, initial HAT velocity (x, y) in m/s, conserved?)
    "paper_belts": ({}, (3.0, 0.5), True),
    "load_limiter": ({"restraints.load_limiter.enabled": True, "restraints.load_limiter.shoulder_force_N": 1500.0,
                      "restraints.load_limiter.lap_limited": True, "restraints.load_limiter.lap_force_N": 2500.0}, (3.0, 0.5), True),
    "pelvis_back_contact": ({"restraints.pelvis_back_contact.enabled": True}, (-1.5, 0.3), True),
    "belt_damping": ({"restraints.belt_damping.enabled": True}, (3.0, 0.5), False),
    "damping_and_limiter": ({"restraints.belt_damping.enabled": True, "restraints.load_limiter.enabled": True,
                             "restraints.load_limiter.shoulder_force_N": 1500.0}, (3.0, 0.5), False),
}


@pytest.mark.parametrize("case", list(RESTRAINT_ENERGY))
def test_restraint_options_conserve_or_dissipate_energy(model, case):
    """The car at rest, belts on (just taut at the start), the body thrown forward into them (or
    back into the seat back): with no damping (and no pretensioner; the load limiter's elastic
    cap has a potential) the total energy, belts' included, is conserved to 1e-6 of the kinetic
    energy exchanged; with webbing damping it never rises and at least 10 % of the initial
    kinetic energy is gone after 0.5 s."""
    overrides, (vx, vy), conserved = RESTRAINT_ENERGY[case]
    m = model.with_overrides(overrides) if overrides else model
    A = conservative_arrays(m.arrays)
    x0 = design_state(m)
    x0[1] += 0.005  # just above the seat pan
    inp = make_inputs(m, Scenario(activations=None, initial_state=x0), x0)._replace(belts_on=True)
    x0 = x0.copy()
    x0[9] = vx
    x0[10] = vy
    n = 101
    t_out = np.linspace(0.0, 0.5, n)
    x_out = np.zeros((n, 24))
    res = dopri5(0.0, x0, 0.5, t_out, A, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, np.full(24, 1e6), x_out)
    assert res[0] == SUCCESS and res[1] == n
    E = np.array([total_energy(A, x) + belt_potential(A, inp, x) for x in x_out])
    kinetic = np.array([total_energy(A, x) - potential_energy(A, x) for x in x_out])
    belts = np.array([belt_potential(A, inp, x) for x in x_out])
    scale = max(kinetic.max(), 1.0)
    assert belts.max() > 5.0 or case == "pelvis_back_contact"  # the belts did stretch
    if case == "pelvis_back_contact":
        from footwell.model.assembly import REGIONS
        from footwell.numerics.rhs import OUT, outputs_along

        out = outputs_along(t_out, x_out, A, inp)
        assert out[:, OUT["seat_back_pelvis_Fn_N"]].max() > 100.0  # the pelvis point was loaded
        assert REGIONS[-1] == "seat_back_pelvis"
    if case == "load_limiter":
        from footwell.numerics.rhs import OUT, outputs_along

        out = outputs_along(t_out, x_out, A, inp)
        assert out[:, OUT["F_shoulder_belt_N"]].max() == 1500.0 and out[:, OUT["F_lap_belt_N"]].max() == 2500.0  # on the cap
    drift = np.max(np.abs(E - E[0])) / scale
    print(f"\n{case}: max kinetic {kinetic.max():.2f} J, belts up to {belts.max():.2f} J, energy {E[0]:.3f} -> {E[-1]:.3f} J, "
          f"relative drift {drift:.2e}")
    if conserved:
        assert drift < 1e-6
    else:
        assert np.all(np.diff(E) <= 1e-6 * scale)  # never rises
        assert E[0] - E[-1] > 0.1 * kinetic[0]


# ---- toepan and floorpan intrusion (issue 13): a prescribed motion does work on the body ----


def intrusion_contact_terms(A, inp, t, X):
    """At the sampled times t (n,) and states X (n, 24), with the surfaces' poses of the model
    (physics.intrusion.surface_poses; the car at rest): the elastic energy stored in the contacts,
    measured from the moving surfaces, E_c (n,); the power of every contact force on the body,
    F_i (normal and friction), on the velocity of the surface's material point where it acts,
    V(P_i) = V_O + W z x (P_i - O), per surface, P_s (n, n_surfaces); and the power of the
    non-elastic part of the forces (damping and friction) on the body point's velocity relative to
    that material point, P_d (n,), <= 0. With e_i the elastic force and v_i = P_dot_i - V(P_i),
    the rate of penetration is -n . v_i for a rigid motion, so dE/dt = sum F_i . V(P_i) +
    sum (F_i - e_i n) . v_i for E = kinetic + gravity + joint potential + E_c. Written out here
    from the laws' equations (docs/model.md sections 5 and 9.5), vectorised over the samples."""
    from footwell.model.assembly import SURFACES
    from footwell.physics.intrusion import NPOSE, surface_poses

    n = t.size
    theta = np.empty((n, 7))
    omega = np.empty((n, 7))
    origin = np.empty((n, 7, 2))
    ovel = np.empty((n, 7, 2))
    pose = np.empty((n, len(SURFACES), NPOSE))
    for k in range(n):
        theta[k], omega[k], origin[k], ovel[k] = frames(X[k, :9], X[k, 9:18], A.joint_offset)
        surface_poses(t[k], A, inp, 0.0, 0.0, pose[k])
    a, b, c, d, e, v_reg = A.foot_law
    energy = np.zeros(n)
    p_surf = np.zeros((n, len(SURFACES)))
    p_diss = np.zeros(n)
    for i in range(A.cp_seg.shape[0]):
        s = A.cp_seg[i]
        cs, sn = np.cos(theta[:, s]), np.sin(theta[:, s])
        lx = cs * A.cp_xy[i, 0] - sn * A.cp_xy[i, 1]
        ly = sn * A.cp_xy[i, 0] + cs * A.cp_xy[i, 1]
        px, py = origin[:, s, 0] + lx, origin[:, s, 1] + ly
        vpx, vpy = ovel[:, s, 0] - omega[:, s] * ly, ovel[:, s, 1] + omega[:, s] * lx
        for j in range(A.cp_surf_lo[i], A.cp_surf_hi[i]):
            sx, sy, ux, uy, ox, oy, vox, voy, w = pose[:, j].T
            nx, ny = -uy, ux
            along = (px - sx) * ux + (py - sy) * uy
            dist = (px - sx) * nx + (py - sy) * ny
            inside = (along >= 0.0) & (along <= A.surf_frame[j, 2]) & (dist < 0.0)
            p = np.where(inside, -dist, 0.0)
            vx, vy = vox - w * (py - oy), voy + w * (px - ox)  # the surface's material point at P
            rx, ry = vpx - vx, vpy - vy  # the body point relative to it
            p_dot = -(rx * nx + ry * ny)
            if A.cp_law[i] == LAW_FOOT:
                energy += a * p ** (b + 1) / (b + 1)
                elastic = a * p**b
                fn = elastic + c * p**d * p_dot * (p_dot * p_dot + v_reg * v_reg) ** (0.5 * (e - 1.0))
            else:
                energy += 0.5 * A.cp_k[i] * p * p
                elastic = A.cp_k[i] * p
                fn = elastic + A.cp_c[i] * p_dot
            fn = np.where(inside, np.maximum(fn, 0.0), 0.0)
            slip = rx * ux + ry * uy
            ft = -A.mu * fn * slip / np.sqrt(slip * slip + A.v_friction**2)
            fx, fy = fn * nx + ft * ux, fn * ny + ft * uy
            p_surf[:, j] += fx * vx + fy * vy
            p_diss += (fx - elastic * nx) * rx + (fy - elastic * ny) * ry
    return energy, p_surf, p_diss


def simpson_cumulative(h, p):
    """The integral of the samples p (uniform spacing h) from the first sample to every even-numbered
    one (composite Simpson rule; odd-numbered entries are left 0 and not used)."""
    out = np.zeros(p.size)
    out[2::2] = np.cumsum(h / 3.0 * (p[0:-2:2] + 4.0 * p[1:-1:2] + p[2::2]))
    return out


#: the intrusion starts 50 ms into the run (the body has dropped onto seat, floor and toepan) and
#: the car stands still: a pulse of zero acceleration puts the impact, from which the intrusion
#: table is timed (Scenario.intrusion_table), at t = 0.05 s without moving anything else
INTRUSION_IMPACT_S = 0.05
INTRUSION_RIGID = {  # toepan 0.10 m rearward and 4 deg toe-up over 50 ms, the floorpan with it (one rigid body)
    "intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.10, "intrusion.toepan.rotation_deg": 4.0,
    "intrusion.toepan.onset_after_impact_s": 0.0, "intrusion.toepan.duration_s": 0.05,
    "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True}
INTRUSION_ENERGY = {
    # name: (overrides, dissipation on?, end time (s), sample spacing (s))
    "toepan_and_floorpan_rigid": (INTRUSION_RIGID, False, 0.3, 1e-5),
    # each surface its own profile: translation in x and y, rotation about a pivot along it, C2
    # and C1; the floorpan rises (and tilts toe-up) into the heels first, then the toepan moves
    "separate_profiles": ({"intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.06, "intrusion.toepan.upward_m": 0.02,
                           "intrusion.toepan.rotation_deg": 6.0, "intrusion.toepan.pivot_along_m": 0.1,
                           "intrusion.toepan.onset_after_impact_s": 0.03, "intrusion.toepan.duration_s": 0.04,
                           "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": False,
                           "intrusion.floorpan.rearward_m": 0.03, "intrusion.floorpan.upward_m": 0.05, "intrusion.floorpan.rotation_deg": 3.0,
                           "intrusion.floorpan.pivot_along_m": 0.3, "intrusion.floorpan.onset_after_impact_s": 0.0,
                           "intrusion.floorpan.duration_s": 0.05, "intrusion.floorpan.shape": "smoothstep_c1"}, False, 0.3, 1e-5),
    # the paper's foot damping and friction on: the model's relative velocity in them is checked too
    "rigid_with_damping_and_friction": (INTRUSION_RIGID, True, 0.15, 5e-6),
}


@pytest.mark.parametrize("case", list(INTRUSION_ENERGY))
def test_work_energy_balance_with_a_moving_toepan_and_floorpan(model, case):
    """Intrusion on: the surfaces' prescribed motion does work on the body, so the mechanical
    energy E (kinetic, gravity, joint and contact potentials, the contacts' measured from the
    moving surfaces) is not conserved, but E(t) - E(0) = integral of sum_i F_i . V(P_i) dt (plus,
    with damping and friction on, the integral of their power relative to the surface, <= 0), F_i
    the contact force on the body at its point P_i and V(P_i) the velocity of the surface's
    material point there, from the model's surface pose (origin velocity + W z x (P - O)).

    Tolerance: the largest |E(t) - E(0) - W(t)| over the run, relative to the largest work, is below
    1e-6 without dissipation (the bar of the conservation tests above; measured 1.1e-8 and
    3.0e-8: the integrator's and the quadrature's error together, 8.7e-9 in the rigid case at rtol
    1e-12 and 1.5e-9 with half the sample spacing too) and 1e-5 with it (measured 1.6e-6, the
    quadrature's: the same at rtol 1e-12, 7.3e-6 with twice the spacing; Simpson's rule on a power
    that is not smooth where a point touches a surface, and that varies fast through the 1 mm/s
    regularisations of friction and foot damping). Checked by
    hand on copies of the source with one sign flipped: the surfaces' angular velocity, or their
    translational velocity, in the pose (physics/intrusion.py) leaves residuals of 0.3 to 3 in
    every case; the surface velocity, or its angular velocity, in the contact sums' relative
    velocity (numerics/contact_loads.py; seen only by damping and friction) 0.24 and 0.86 in
    the dissipative case (docs/model.md section 9.5)."""
    overrides, dissipative, t_end, h = INTRUSION_ENERGY[case]
    m = model.with_overrides(overrides)
    A = conservative_arrays(m.arrays)
    if dissipative:  # the foot law's damping and the friction back on (the seat's damping stays off:
        # its force jumps to c pdot at touch, which Simpson's rule integrates poorly)
        A = with_derived_contacts(A, mu=m.arrays.mu, foot_law=m.arrays.foot_law.copy())
    x0 = design_state(m)
    x0[1] += 0.03  # dropped onto the seat, feet onto the floor and toepan
    from footwell.physics.vehicle_pulse import Pulse

    still = Pulse(0.01, np.zeros(2))
    inp = make_inputs(m, Scenario(activations=None, initial_state=x0, pulse=still, impact_time_s=INTRUSION_IMPACT_S, belts=False), x0)
    assert inp.intr_t.size > 0 and not inp.belts_on
    n = int(round(t_end / h))
    t_out = t_end * np.arange(n + 1) / n
    x_out = np.zeros((n + 1, 24))
    res = dopri5(0.0, x0, t_end, t_out, A, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, np.full(24, 1e6), x_out)
    assert res[0] == SUCCESS and res[1] == n + 1
    contact, p_surf, p_diss = intrusion_contact_terms(A, inp, t_out, x_out)
    kinetic = np.array([mechanical_energy(x[:9], x[9:18], A.joint_offset, A.seg_mass, A.seg_inertia, A.seg_com, 0.0) for x in x_out])
    gravity = np.array([mechanical_energy(x[:9], np.zeros(9), A.joint_offset, A.seg_mass, A.seg_inertia, A.seg_com, A.gravity) for x in x_out])
    E = kinetic + gravity + np.array([joint_potential(A, x[:9]) for x in x_out]) + contact
    moving = (t_out >= inp.intr_t[0]) & (t_out <= inp.intr_t[-1])
    assert np.all(p_surf[~moving] == 0.0) and np.all(p_surf[:, 2:] == 0.0)  # only the moving surfaces work
    W_surf = simpson_cumulative(h, p_surf.sum(axis=1))
    W_diss = simpson_cumulative(h, p_diss)
    scale = max(np.abs(W_surf).max(), np.abs(W_diss).max())
    residual = np.max(np.abs(E - E[0] - W_surf - W_diss)[::2]) / scale
    work = [simpson_cumulative(h, p_surf[:, j])[-1] for j in (0, 1)]
    print(f"\n{case}: work of the toepan {work[0]:.2f} J, of the floorpan {work[1]:.2f} J, dissipated {-W_diss[-1]:.2f} J, "
          f"max kinetic {kinetic.max():.2f} J, E(end) - E(0) = {E[-1] - E[0]:.4f} J, relative residual {residual:.2e}")
    assert work[0] > 50.0  # the toepan pushed the feet: work done on the body
    if case == "separate_profiles":
        assert work[1] > 20.0  # and the floorpan the heels
    if dissipative:
        assert np.all(p_diss <= 1e-9 * np.abs(p_diss).max()) and W_diss[-1] < -50.0
        assert residual < 1e-5
    else:
        assert np.all(p_diss == 0.0)
        assert residual < 1e-6


def test_energy_is_conserved_with_intrusion_enabled_but_zero(model):
    """Intrusion switched on for both surfaces with zero magnitudes: the table is there (the
    surfaces' poses come from it) but nothing moves, and the energy is conserved as in
    test_energy_is_conserved_over_one_second's elastic case, to 1e-6 of the kinetic energy."""
    zero = {"intrusion.toepan.enabled": True, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": False,
            "intrusion.toepan.onset_after_impact_s": 0.0, "intrusion.floorpan.onset_after_impact_s": 0.0}
    for name in ("toepan", "floorpan"):
        zero.update({f"intrusion.{name}.rearward_m": 0.0, f"intrusion.{name}.upward_m": 0.0, f"intrusion.{name}.rotation_deg": 0.0})
    m = model.with_overrides(zero)
    A = conservative_arrays(m.arrays)
    x0 = design_state(m)
    x0[1] += 0.03
    from footwell.physics.vehicle_pulse import Pulse

    inp = make_inputs(m, Scenario(activations=None, initial_state=x0, pulse=Pulse(0.01, np.zeros(2)), impact_time_s=0.02, belts=False), x0)
    assert inp.intr_t.size > 2 and np.all(inp.intr_p == 0.0) and np.all(inp.intr_v == 0.0)
    t_out = np.linspace(0.0, 1.0, 2001)
    x_out = np.zeros((2001, 24))
    res = dopri5(0.0, x0, 1.0, t_out, A, inp, 1e-11, np.full(24, 1e-13), 0.0, 1e-3, 10**8, np.full(24, 1e6), x_out)
    assert res[0] == SUCCESS and res[1] == 2001
    contact, p_surf, p_diss = intrusion_contact_terms(A, inp, t_out, x_out)
    assert np.all(p_surf == 0.0) and np.all(p_diss == 0.0)
    np.testing.assert_allclose(contact, [contact_potential(A, x) for x in x_out], rtol=1e-12, atol=1e-12)
    E = np.array([total_energy(A, x) for x in x_out])
    kinetic = np.array([total_energy(A, x) - potential_energy(A, x) for x in x_out])
    drift = np.max(np.abs(E - E[0])) / max(kinetic.max(), 1.0)
    print(f"\nzero intrusion: max kinetic {kinetic.max():.2f} J, relative energy drift {drift:.2e}")
    assert kinetic.max() > 1.0 and contact.max() > 1.0
    assert drift < 1e-6
