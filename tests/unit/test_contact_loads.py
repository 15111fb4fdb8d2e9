"""The grouped (fast) contact sum gives the same segment loads, region outputs and deepest
penetrations as the per-point reference, and the state derivative is the same with and
without outputs."""

import sys
from collections import namedtuple
from pathlib import Path

import numpy as np
import pytest

from footwell.experiments.crash import default_pulse
from footwell.model.assembly import GROUP_DISC_MARGIN_M, REGIONS, contact_group_discs, contact_groups, femur_distal_discs, with_derived_contacts
from footwell.numerics.contact_loads import contact_force_distal_of, contact_loads_grouped, contact_loads_per_point
from footwell.numerics.rhs import NOUT, evaluate, new_workspace
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.physics.skeleton_gait2d import frames_cs
from footwell.simulation import Scenario, design_state, make_inputs

sys.path.insert(0, str(Path(__file__).resolve().parent))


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


def test_group_discs_hold_their_points(model):
    A = model.arrays
    assert A.cp_group_disc.shape == (A.cp_groups.shape[0], 3)
    for (i0, i1, _, _), (cx, cy, r) in zip(A.cp_groups, A.cp_group_disc):
        d = np.hypot(A.cp_xy[i0:i1, 0] - cx, A.cp_xy[i0:i1, 1] - cy)
        assert d.max() <= r - GROUP_DISC_MARGIN_M + 1e-15  # the farthest point is on the disc's rim
        assert d.max() >= r - GROUP_DISC_MARGIN_M - 1e-15
    # made again with the points (a moved point moves its group's disc)
    xy = A.cp_xy.copy()
    xy[0] += (0.0, -0.5)
    B = with_derived_contacts(A, cp_xy=xy)
    np.testing.assert_array_equal(B.cp_group_disc, contact_group_discs(B.cp_groups, xy))
    assert B.cp_group_disc[0, 2] > A.cp_group_disc[0, 2] + 0.2


@pytest.mark.parametrize("intrusion", [False, True])
def test_group_discs_change_no_bit(model, rng, intrusion):
    """Passing a group by where its disc clears a surface gives exactly the sums of visiting
    every point (discs of infinite radius clear nothing), and at these states it does pass
    groups by (else this would test nothing)."""
    A = model.arrays
    never = A._replace(cp_group_disc=np.column_stack([A.cp_group_disc[:, :2], np.full(A.cp_groups.shape[0], np.inf)]))
    cleared = 0
    for x in random_states(model, rng, 200):
        vd, vv = rng.uniform(-0.05, 0.3), rng.uniform(-10.0, 0.0)
        pose = intruded_poses(A, rng, vd, vv) if intrusion else car_poses(A, vd, vv)
        for got, ref in zip(loads(contact_loads_grouped, A, x, pose), loads(contact_loads_grouped, never, x, pose)):
            assert np.array_equal(got, ref)
        _, _, origin, _, cs, sn = frames_cs(x[:9], x[9:18], A.joint_offset)
        for g, (i0, _, j0, j1) in enumerate(A.cp_groups):
            s = A.cp_seg[i0]
            cx, cy, r = A.cp_group_disc[g]
            px = origin[s, 0] + cs[s] * cx - sn[s] * cy
            py = origin[s, 1] + sn[s] * cx + cs[s] * cy
            cleared += sum((px - pose[j, 0]) * -pose[j, 3] + (py - pose[j, 1]) * pose[j, 2] > r for j in range(j0, j1))
    assert cleared > 100


def test_femur_distal_discs_hold_their_points_and_name_their_surfaces(model):
    A = model.arrays
    for leg, thigh in enumerate((1, 4)):
        idx = [i for i in A.fem_distal_points if A.cp_seg[i] == thigh]
        assert idx
        cx, cy, r = A.fem_distal_disc[leg]
        d = np.hypot(A.cp_xy[idx, 0] - cx, A.cp_xy[idx, 1] - cy)
        assert abs(d.max() - (r - GROUP_DISC_MARGIN_M)) <= 1e-15
        lo, hi = A.fem_distal_surfaces[leg]
        assert lo == min(A.cp_surf_lo[idx]) and hi == max(A.cp_surf_hi[idx])
    # a thigh without distal points: no surfaces, so nothing to visit
    discs, surfaces = femur_distal_discs(A.cp_seg, A.cp_xy, A.cp_surf_lo, A.cp_surf_hi, [i for i in A.fem_distal_points if A.cp_seg[i] == 1])
    assert surfaces[1].tolist() == [0, 0] and discs[1].tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("intrusion", [False, True])
def test_femur_distal_discs_change_no_bit(model, rng, intrusion):
    """The femur output's contact sum is the same, bit for bit, with discs that never clear, and
    at these states the discs do clear (else this would test nothing)."""
    A = model.arrays
    never = A._replace(fem_distal_disc=np.column_stack([A.fem_distal_disc[:, :2], np.full(2, np.inf)]))
    cleared = loaded = straddled_loaded = 0
    for x in random_states(model, rng, 300):
        vd, vv = rng.uniform(-0.05, 0.3), rng.uniform(-10.0, 0.0)
        pose = intruded_poses(A, rng, vd, vv) if intrusion else car_poses(A, vd, vv)
        _, omega, origin, ovel, cs, sn = frames_cs(x[:9], x[9:18], A.joint_offset)
        for thigh in (1, 4):
            got = contact_force_distal_of(A, thigh, cs, sn, origin, omega, ovel, pose)
            ref = contact_force_distal_of(never, thigh, cs, sn, origin, omega, ovel, pose)
            assert got == ref
            k = (thigh - 1) // 3
            cx, cy, r = A.fem_distal_disc[k]
            px = origin[thigh, 0] + cs[thigh] * cx - sn[thigh] * cy
            py = origin[thigh, 1] + sn[thigh] * cx + cs[thigh] * cy
            lo, hi = A.fem_distal_surfaces[k]
            cleared += all((px - pose[j, 0]) * -pose[j, 3] + (py - pose[j, 1]) * pose[j, 2] > r for j in range(lo, hi))
            loaded += ref != (0.0, 0.0)
            # a seat line 5 mm in front of one distal point, facing roughly the disc's centre:
            # the point is behind it while the centre may lie in front of it (by up to r)
            idx = [i for i in A.fem_distal_points if A.cp_seg[i] == thigh]
            i = idx[rng.integers(len(idx))]
            qx = origin[thigh, 0] + cs[thigh] * A.cp_xy[i, 0] - sn[thigh] * A.cp_xy[i, 1]
            qy = origin[thigh, 1] + sn[thigh] * A.cp_xy[i, 0] + cs[thigh] * A.cp_xy[i, 1]
            a = np.arctan2(py - qy, px - qx) + rng.uniform(-1.0, 1.0)
            nx, ny = np.cos(a), np.sin(a)
            straddled = pose.copy()
            half = 0.5 * A.surf_frame[lo, 2]
            sx, sy = qx + 5e-3 * nx - half * ny, qy + 5e-3 * ny + half * nx  # start: along = half at the point
            straddled[lo, :] = [sx, sy, ny, -nx, sx, sy, 0.0, 0.0, 0.0]  # tangent u with n = (-u_y, u_x)
            got = contact_force_distal_of(A, thigh, cs, sn, origin, omega, ovel, straddled)
            ref = contact_force_distal_of(never, thigh, cs, sn, origin, omega, ovel, straddled)
            assert got == ref
            straddled_loaded += ref != (0.0, 0.0)
    assert cleared > 50 and loaded > 50 and straddled_loaded > 300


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


# ----------------------------------------------------------------------------------------------
# the corner contact at the floorpan-toepan junction (contact.corner_contact, an option beyond the
# paper; numerics/contact_loads.corner_point)

CORNER_ON = {"contact.corner_contact.enabled": True}


def moved_junction(A, pose, corner_at, turn=0.0):
    """``pose`` with the toepan and floorpan moved rigidly together (turned by ``turn`` rad about
    their junction, then translated) so that the junction is at ``corner_at``."""
    pose = pose.copy()
    c0 = pose[0, 0:2].copy()  # the toepan's start, the floorpan's end
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    for k in (0, 1):
        pose[k, 0:2] = corner_at + rot @ (pose[k, 0:2] - c0)
        pose[k, 2:4] = rot @ pose[k, 2:4]
        pose[k, 4:6] = corner_at + rot @ (pose[k, 4:6] - c0)
    pose[0, 0:2] = corner_at  # exactly: the floorpan's end is within rounding of it
    return pose


def wedge_direction(A, pose, frac):
    """A unit vector from the junction into its wedge: frac = 0 along the floorpan's end normal
    (-n_floor), 1 along the toepan's start normal (-n_toe)."""
    nf = np.array([-pose[1, 3], pose[1, 2]])
    nt = np.array([-pose[0, 3], pose[0, 2]])
    a0 = np.arctan2(-nf[1], -nf[0])
    a1 = np.arctan2(-nt[1], -nt[0])
    a1 = a0 + (a1 - a0 + np.pi) % (2 * np.pi) - np.pi
    a = a0 + frac * (a1 - a0)
    return np.array([np.cos(a), np.sin(a)])


def test_the_vehicle_file_has_one_corner_and_it_is_off_by_default(model):
    """Floorpan (1) -> toepan (0) is the only pair of surfaces where one ends at the other's start
    (the seat back's lower end is 3 cm from the seat pan's rear end, and no point may touch both);
    the contact is an option, off by default (the paper's model)."""
    from footwell.model.assembly import SURFACES, surface_corners

    A = model.arrays
    assert A.corners is None  # off: a type, compiled without the corner code
    corners = surface_corners(A.surfaces)
    assert corners.tolist() == [[SURFACES.index("floorpan"), SURFACES.index("toepan")]]
    assert np.hypot(*(A.surfaces[3, 2:4] - A.surfaces[2, 0:2])) > 0.02
    assert model.with_overrides(CORNER_ON).arrays.corners.tolist() == corners.tolist()
    # a convex junction is not a corner: the same two surfaces the other way round
    flipped = A.surfaces[:2, [2, 3, 0, 1]][::-1]
    assert surface_corners(flipped).shape == (0, 2)


def test_corner_law_by_hand(model, rng):
    """A foot point in the wedge: F = F_n n + F_t u with d = |P - C|, n = (C - P)/d, u = (n_y, -n_x),
    F_n the foot law eq. (1) (regularised) at d and pdot = -(v_rel . n), F_t = -mu F_n v_t / sqrt(v_t^2 + v0^2),
    v_rel relative to the toepan's velocity field; the same with the linear law for a seat point."""
    from footwell.numerics.contact_loads import corner_load

    A = model.with_overrides(CORNER_ON).arrays
    a, b, c, d_, e, vr = A.foot_law
    for trial in range(20):
        pose = intruded_poses(A, rng, 0.1, -5.0)
        pose[1, 4:9] = pose[0, 4:9]  # one rigid body
        pose = moved_junction(A, pose, np.array([0.7, -0.3]), rng.uniform(-0.2, 0.2))
        pose[1, 0:2] = pose[0, 0:2] - A.surf_frame[1, 2] * pose[1, 2:4]
        P = pose[0, 0:2] + rng.uniform(1e-4, 0.03) * wedge_direction(A, pose, rng.uniform(0.02, 0.98))
        V = rng.uniform(-3.0, 3.0, 2)
        C = pose[0, 0:2]
        dist = np.hypot(*(P - C))
        n = (C - P) / dist
        u = np.array([n[1], -n[0]])
        w = pose[0, 8]
        vrel = V - (pose[0, 6:8] + w * np.array([-(P[1] - pose[0, 5]), P[0] - pose[0, 4]]))
        pdot = -vrel @ n
        vt = vrel @ u
        fn = max(a * dist**b + c * dist**d_ * pdot * (pdot * pdot + vr * vr) ** ((e - 1.0) / 2.0), 0.0)
        ft = -A.mu * fn * vt / np.sqrt(vt * vt + A.v_friction**2)
        want = fn * n + ft * u
        fx, fy, fn_got, pen = corner_load(A, 0, 0, P[0], P[1], V[0], V[1], pose)
        assert pen == pytest.approx(dist, rel=1e-12)
        assert fn_got == pytest.approx(fn, rel=1e-10, abs=1e-9)
        np.testing.assert_allclose([fx, fy], want, rtol=1e-10, atol=1e-9)
    # outside the wedge (on the floorpan's or the toepan's side of it): no corner load
    pose = moved_junction(A, car_poses(A, 0.0, 0.0), np.array([0.7, -0.3]))
    for frac in (-0.05, 1.05):
        P = pose[0, 0:2] + 0.01 * wedge_direction(A, pose, frac)
        assert corner_load(A, 0, 0, P[0], P[1], 0.0, 0.0, pose) == (0.0, 0.0, 0.0, 0.0)
    # the junction opened by more than CORNER_TOL_M (the surfaces moved apart): no corner
    P = pose[0, 0:2] + 0.01 * wedge_direction(A, pose, 0.5)
    assert corner_load(A, 0, 0, P[0], P[1], 0.0, 0.0, pose)[2] > 0.0
    apart = pose.copy()
    apart[0, 0] -= 1e-6
    assert corner_load(A, 0, 0, P[0], P[1], 0.0, 0.0, apart) == (0.0, 0.0, 0.0, 0.0)


def heel_state(model):
    """The design state, the right heel's world position and the toepan's velocity field."""
    from corner_helpers import point_positions

    x = design_state(model)
    p, _ = point_positions(model.arrays, x)
    return x, p[0]


@pytest.mark.parametrize("edge", ["floorpan", "toepan"])
def test_corner_force_is_continuous_at_the_wedges_edges(model, rng, edge):
    """The right heel pressed 1 cm into the junction (the toepan and floorpan moved together to put
    it there), just inside the wedge's edge and just outside
    it (the adjacent segment loads it): the segment loads differ by O(the step); without the corner
    contact they jump by the whole heel force."""
    mc = model.with_overrides(CORNER_ON)
    A = mc.arrays
    x, heel = heel_state(mc)
    x[9:18] = rng.uniform(-0.1, 0.1, 9)  # damping and friction act too
    got = {}
    for arrays, tag in ((A, "on"), (model.arrays, "off")):
        for eps in (-1e-7, 1e-7):  # > 0: inside the wedge
            pose = car_poses(arrays, 0.0, -0.2)
            frac = eps if edge == "floorpan" else 1.0 - eps
            pose = moved_junction(arrays, pose, heel - 0.01 * wedge_direction(A, pose, frac))
            got[tag, eps] = loads(contact_loads_per_point, arrays, x, pose)
    r = 3 * REGIONS.index("rearfoot_r")
    heel_in, heel_out = got["on", 1e-7][2][r : r + 3], got["on", -1e-7][2][r : r + 3]  # (Fx, Fy, Fn) of the right rearfoot
    # the heel's own force: inside the wedge, what the corner adds (without it the heel is unloaded)
    force = heel_in[2] - got["off", 1e-7][2][r + 2]
    assert force > 20.0
    np.testing.assert_allclose(heel_in, heel_out, rtol=0, atol=1e-5 * force)
    np.testing.assert_allclose(got["on", 1e-7][0], got["on", -1e-7][0], rtol=0, atol=1e-5 * force)
    # outside the wedge the segment loads the heel with or without the corner option
    np.testing.assert_array_equal(got["off", -1e-7][0], got["on", -1e-7][0])
    # inside it, without the corner, the heel's force is lost: the jump the corner removes
    assert np.abs(got["off", 1e-7][0] - got["off", -1e-7][0]).max() > 0.5 * force


def test_corner_load_goes_to_the_points_region(model, rng):
    """The heel's corner load is added to its own region (rearfoot_r) and to nothing else."""
    from footwell.numerics.contact_loads import corner_load
    from corner_helpers import point_positions

    mc = model.with_overrides(CORNER_ON)
    A = mc.arrays
    x, heel = heel_state(mc)
    x[9:18] = rng.uniform(-0.1, 0.1, 9)
    pose = car_poses(A, 0.0, -0.2)
    d = wedge_direction(A, pose, 0.4)
    pose = moved_junction(A, pose, heel - 0.012 * d)
    on = loads(contact_loads_per_point, A, x, pose)
    off = loads(contact_loads_per_point, model.arrays, x, pose)
    _, v = point_positions(A, x)
    fx, fy, fn, pen = corner_load(A, 0, 0, heel[0], heel[1], v[0, 0], v[0, 1], pose)
    assert fn > 20.0 and pen == pytest.approx(0.012)
    diff = on[2] - off[2]
    r = REGIONS.index("rearfoot_r")
    np.testing.assert_allclose(diff[3 * r : 3 * r + 3], [fx, fy, fn], rtol=1e-10, atol=1e-9)
    diff[3 * r : 3 * r + 3] = 0.0
    assert np.abs(diff).max() < 1e-9
    np.testing.assert_allclose(on[0][3] - off[0][3], [fx, fy], rtol=1e-10, atol=1e-9)  # the right foot's force
    assert on[3][0] >= 0.012 - 1e-12  # the deepest foot penetration includes the corner's


def wedge_poses(A, rng, x, vd, vv):
    """Poses with the toepan and floorpan moving as one rigid body (translated, turned, moving),
    their junction placed so that a random foot point lies in its wedge (up to 3 cm deep)."""
    from corner_helpers import point_positions

    pose = intruded_poses(A, rng, vd, vv)
    pose[1, 4:9] = pose[0, 4:9]  # the floorpan's frame and velocity are the toepan's
    p, _ = point_positions(A, x)
    foot = np.flatnonzero(A.cp_law == 0)
    i = rng.choice(foot)
    turn = rng.uniform(-0.2, 0.2)
    probe = moved_junction(A, pose, np.zeros(2), turn)
    d = wedge_direction(A, probe, rng.uniform(0.0, 1.0))
    out = moved_junction(A, pose, p[i] - rng.uniform(1e-4, 0.03) * d, turn)
    out[1, 0:2] = out[0, 0:2] - A.surf_frame[1, 2] * out[1, 2:4]
    return out


def test_grouped_equals_per_point_with_points_in_the_corner(model, rng):
    """The same agreement with the corner contact on and the junction placed under a foot point
    (most states have one or more points in the wedge)."""
    from corner_helpers import wedge_points

    mc = model.with_overrides(CORNER_ON)
    A = mc.arrays
    xs = random_states(mc, rng, 300)
    n_wedge = 0
    for x in xs:
        pose = wedge_poses(A, rng, x, rng.uniform(-0.05, 0.3), rng.uniform(-10.0, 0.0))
        f_ref, mo_ref, reg_ref, pen_ref = loads(contact_loads_per_point, A, x, pose)
        f_grp, mo_grp, reg_grp, pen_grp = loads(contact_loads_grouped, A, x, pose)
        scale = 1.0 + np.abs(f_ref).max()
        np.testing.assert_allclose(f_grp, f_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(mo_grp, mo_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(reg_grp, reg_ref, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(pen_grp, pen_ref, rtol=0, atol=1e-12)
        n_wedge += bool(wedge_points(A, pose, x))
    assert n_wedge > 250
