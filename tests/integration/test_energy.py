"""With every dissipative and driving element off, the total mechanical energy is conserved."""

import math

import numpy as np
import pytest

from footwell.model.assembly import LAW_FOOT, REGIONS, with_derived_contacts
from footwell.numerics.integrators import SUCCESS, dopri5
from footwell.physics.skeleton_gait2d import frames, mechanical_energy, point_world
from footwell.simulation import design_state, make_inputs, Scenario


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
    return e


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
