"""The grouped (fast) contact sum gives the same segment loads, region outputs and deepest
penetrations as the per-point reference, and the state derivative is the same with and
without outputs."""

from collections import namedtuple

import numpy as np
import pytest

from footwell.experiments.crash import default_pulse
from footwell.model.assembly import REGIONS, contact_groups
from footwell.numerics.contact_loads import contact_loads_grouped, contact_loads_per_point
from footwell.numerics.rhs import NOUT, evaluate, new_workspace
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.physics.skeleton_gait2d import frames_cs
from footwell.simulation import Scenario, design_state, make_inputs


def random_states(model, rng, n):
    """States around the design posture, pushed into the surfaces: most points load."""
    x0 = design_state(model)
    xs = np.repeat(x0[None, :], n, axis=0)
    xs[:, 0] += rng.uniform(-0.03, 0.03, n)
    xs[:, 1] += rng.uniform(-0.04, 0.01, n)
    xs[:, 2:9] += rng.uniform(-0.15, 0.15, (n, 7))
    xs[:, 9:18] = rng.uniform(-2.0, 2.0, (n, 9))
    xs[:, 18:] += rng.uniform(-0.1, 0.1, (n, 6))
    return xs


#: the intrusion table of the inputs surface_poses reads: empty, no intrusion
_NO_INTRUSION = namedtuple("IntrusionInputs", "intr_t intr_p intr_v")(np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)))


def car_poses(A, vd, vv):
    """The surfaces' poses with the car displaced by vd and moving at vv, no intrusion."""
    pose = np.empty((A.surfaces.shape[0], NPOSE))
    surface_poses(0.0, A, _NO_INTRUSION, vd, vv, pose)
    return pose


def intruded_poses(A, rng, vd, vv):
    """Poses with the toepan and floorpan translated, turned and moving (random rigid motions
    relative to the car, within the intrusion option's range)."""
    pose = car_poses(A, vd, vv)
    for k in (0, 1):
        th = rng.uniform(-0.25, 0.25)
        c, s = np.cos(th), np.sin(th)
        o = A.surfaces[k, :2] + rng.uniform(0.0, 0.3) * A.surf_frame[k, :2]  # a pivot on the line
        d = np.array([vd - rng.uniform(0.0, 0.2), rng.uniform(-0.05, 0.05)])
        r0 = A.surfaces[k, :2] - o
        pose[k, 0:2] = o + d + [c * r0[0] - s * r0[1], s * r0[0] + c * r0[1]]
        pose[k, 2:4] = [c * A.surf_frame[k, 0] - s * A.surf_frame[k, 1], s * A.surf_frame[k, 0] + c * A.surf_frame[k, 1]]
        pose[k, 4:6] = o + d
        pose[k, 6:8] = [vv - rng.uniform(0.0, 8.0), rng.uniform(-2.0, 2.0)]
        pose[k, 8] = rng.uniform(-20.0, 20.0)
    return pose


def loads(fn, A, x, pose):
    _, omega, origin, ovel, cs, sn = frames_cs(x[:9], x[9:18], A.joint_offset)
    seg_f = np.zeros((7, 2))
    seg_mo = np.zeros(7)
    out = np.zeros(NOUT)
    pens = fn(A, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, out, True, 0)
    return seg_f, seg_mo, out[: 3 * len(REGIONS)], np.array(pens)


def test_contact_groups_cover_every_point_once(model):
    A = model.arrays
    g = A.cp_groups
    assert g[0, 0] == 0 and g[-1, 1] == A.cp_seg.size
    assert np.all(g[1:, 0] == g[:-1, 1])
    for i0, i1, lo, hi in g:
        assert len(set(A.cp_seg[i0:i1])) == 1 and len(set(A.cp_law[i0:i1])) == 1
        assert np.all(A.cp_surf_lo[i0:i1] == lo) and np.all(A.cp_surf_hi[i0:i1] == hi)
    # runs are split where a property changes, even for a point subset
    sub = contact_groups(np.array([1, 1, 3, 3, 1, 1]), np.zeros(6, int), np.zeros(6, int), np.ones(6, int), np.array([0, 0, 0, 0, 0, 2]))
    assert sub.tolist() == [[0, 2, 0, 1], [2, 4, 0, 1], [4, 5, 0, 1], [5, 6, 0, 1]]


@pytest.mark.parametrize("intrusion", [False, True])
def test_grouped_contact_loads_equal_the_per_point_reference(model, rng, intrusion):
    """With the car moving, and (intrusion) with the toepan and floorpan also translated,
    turned and moving relative to it."""
    A = model.arrays
    xs = random_states(model, rng, 300)
    n_loaded = 0
    for x in xs:
        vd, vv = rng.uniform(-0.05, 0.3), rng.uniform(-10.0, 0.0)
        pose = intruded_poses(A, rng, vd, vv) if intrusion else car_poses(A, vd, vv)
        f_ref, mo_ref, reg_ref, pen_ref = loads(contact_loads_per_point, A, x, pose)
        f_grp, mo_grp, reg_grp, pen_grp = loads(contact_loads_grouped, A, x, pose)
        scale = 1.0 + np.abs(f_ref).max()
        np.testing.assert_allclose(f_grp, f_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(mo_grp, mo_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(reg_grp, reg_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(pen_grp, pen_ref, rtol=0, atol=1e-12)
        n_loaded += np.abs(f_ref).max() > 1.0
    assert n_loaded > 200  # the comparison is not between zeros


def test_state_derivative_is_the_same_with_and_without_outputs(model, rng):
    A = model.arrays
    sc = Scenario(activations={"vasti": 0.3, "soleus": 0.2, "hamstrings": 0.1}, pulse=default_pulse(model))
    xs = random_states(model, rng, 100)
    inp = make_inputs(model, sc, xs[0])
    ws = new_workspace()
    for x in xs:
        t = rng.uniform(0.0, 0.3)
        d_fast, d_out = np.empty(24), np.empty(24)
        s1 = evaluate(t, x, A, inp, ws, d_fast, np.empty(1))
        s2 = evaluate(t, x, A, inp, ws, d_out, np.empty(NOUT))
        assert s1 == s2
        if s1 == 0:
            np.testing.assert_allclose(d_fast, d_out, rtol=1e-10, atol=1e-9)


def test_grouped_equals_per_point_with_the_knees_in_the_bolster(model, rng):
    """The same with the knee bolster option on (its own law, LAW_KNEE): states pushed forward so
    that the knees load the bolster."""
    mk = model.with_overrides({"knee.bolster.enabled": True, "knee.bolster.gap_m": 0.0})
    A = mk.arrays
    xs = random_states(mk, rng, 200)
    xs[:, 0] += 0.03
    knee = [3 * REGIONS.index("knee_r") + 2, 3 * REGIONS.index("knee_l") + 2]  # their Fn outputs
    n_knee = 0
    for x in xs:
        pose = car_poses(A, rng.uniform(-0.05, 0.05), rng.uniform(-3.0, 0.0))
        f_ref, mo_ref, reg_ref, pen_ref = loads(contact_loads_per_point, A, x, pose)
        f_grp, mo_grp, reg_grp, pen_grp = loads(contact_loads_grouped, A, x, pose)
        scale = 1.0 + np.abs(f_ref).max()
        np.testing.assert_allclose(f_grp, f_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(mo_grp, mo_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(reg_grp, reg_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(pen_grp, pen_ref, rtol=0, atol=1e-12)
        n_knee += reg_ref[knee].max() > 10.0
    assert n_knee > 50
