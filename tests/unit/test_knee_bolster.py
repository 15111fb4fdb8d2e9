"""The knee bolster option and the femur load cell (issue 13): off by default, the contact law and
geometry against their equations, the femur force against Newton's law computed independently,
the injury flags, and the scenario- and study-file keys."""

import math

import numpy as np
import pytest

from footwell.errors import FootwellInputError
from footwell.experiments.injury import assess, exceedance_durations_ms, femur_force_duration, force_duration_limit
from footwell.model.assembly import LAW_KNEE, REGIONS, SURFACES, femur_distal_part, with_derived_contacts
from footwell.physics.contact_laws import knee_bolster_hunt_crossley
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.model.schema import MUSCLE_NAMES
from footwell.numerics.contact_loads import contact_loads_per_point
from footwell.numerics.rhs import OUT, derivative, outputs_along
from footwell.physics.skeleton_gait2d import frames, point_world
from footwell.simulation import Scenario, design_state, make_inputs

K_R = REGIONS.index("knee_r")
J_B = SURFACES.index("knee_bolster")


@pytest.fixture(scope="module")
def on(model):
    """The model with the bolster on, 2 cm in front of the knees in the design posture."""
    return model.with_overrides({"knee.bolster.enabled": True, "knee.bolster.gap_m": 0.02})


def knee_frame(A):
    """Tangent u and occupant-side normal n of the bolster's knee-centre line, and its start."""
    s = A.surfaces[J_B]
    u = (s[2:4] - s[0:2]) / np.hypot(*(s[2:4] - s[0:2]))
    return u, np.array([-u[1], u[0]]), s[0:2]


def pressed_state(model, dx=0.04, dy=0.0, qd=None):
    """The design posture moved forward by dx (into the bolster) and up by dy, velocities qd."""
    x = design_state(model)
    x[0] += dx
    x[1] += dy
    if qd is not None:
        x[9:18] = qd
    return x


def test_off_by_default_no_points_and_on_adds_two(model, on):
    A, B = model.arrays, on.arrays
    assert model.params["knee"]["bolster"]["enabled"] is False
    assert not np.any(A.cp_region == K_R) and not np.any(A.cp_region == K_R + 1)
    n = A.cp_seg.size
    assert B.cp_seg.size == n + 2
    for name in ("cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c"):
        np.testing.assert_array_equal(getattr(B, name)[:n], getattr(A, name), err_msg=name)
    np.testing.assert_array_equal(A.cp_groups, B.cp_groups[: A.cp_groups.shape[0]])
    # one point per knee: the knee joint centre on each thigh, against the bolster line
    assert list(B.cp_seg[n:]) == [1, 4] and list(B.cp_region[n:]) == [K_R, K_R + 1]
    lt = -A.joint_offset[2, 1]
    np.testing.assert_array_equal(B.cp_xy[n:], [[0.0, -lt], [0.0, -lt]])
    assert list(B.cp_surf_lo[n:]) == [J_B, J_B] and list(B.cp_surf_hi[n:]) == [J_B + 1, J_B + 1]
    # Hunt-Crossley: cp_k = k, cp_c = lam = alpha k
    kc = on.params["knee"]["bolster_contact"]
    assert list(B.cp_law[n:]) == [LAW_KNEE, LAW_KNEE] and LAW_KNEE not in A.cp_law
    assert B.cp_k[n] == kc["stiffness_N_per_m"] == 1e5
    assert B.cp_c[n] == kc["damping_s_per_m"] * 1e5 == 5e4


def test_bolster_geometry_gap_and_angle_in_the_design_posture(on):
    A = on.arrays
    b = on.params["knee"]["bolster"]
    r = on.params["knee"]["bolster_contact"]["knee_radius_m"]
    u, n, s0 = knee_frame(A)
    # the face's tangent is angle_from_vertical_deg from vertical, its top towards the occupant (-x)
    assert math.degrees(math.atan2(-u[0], u[1])) == pytest.approx(b["angle_from_vertical_deg"], abs=1e-12)
    assert n[0] < 0.0  # the occupant side is rearward
    x = design_state(on)
    _, _, origin, _ = frames(x[:9], np.zeros(9), A.joint_offset)
    for k in (origin[2], origin[5]):
        centre_dist = (k - s0) @ n  # knee centre from the knee-centre line = knee surface from the face
        assert centre_dist == pytest.approx(b["gap_m"], abs=1e-12)
        face_dist = centre_dist + r  # the face is r behind the knee-centre line
        assert face_dist - r == pytest.approx(0.02, abs=1e-12)
    assert A.surf_frame[J_B, 2] == pytest.approx(b["extent_below_m"] + b["extent_above_m"], rel=1e-12)
    # the default file's face meets the design posture's femur at Rupp et al.'s 67 deg
    fem = origin[2] - origin[1]
    ang = math.degrees(math.acos(abs(fem @ u) / np.linalg.norm(fem)))
    assert ang == pytest.approx(67.0, abs=0.1)


def test_knee_force_is_the_law_with_friction(on):
    """The knee region's force = k p + lam p pdot along n plus smooth Coulomb friction along u, with
    p, pdot and the slip computed here from the kinematics."""
    A = on.arrays
    qd = np.array([0.4, -0.1, 0.3, -0.5, 0.8, 0.2, 0.1, -0.3, 0.4])
    x = pressed_state(on, dx=0.05, dy=0.05, qd=qd)  # lifted clear of the seat, knees in the bolster
    inp = make_inputs(on, Scenario(activations=None), x)
    out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
    u, n, s0 = knee_frame(A)
    _, omega, origin, vel = frames(x[:9], x[9:18], A.joint_offset)
    k, lam = A.cp_k[-1], A.cp_c[-1]
    for leg, s in enumerate((2, 5)):  # knee centre = shank origin (and the thigh's point (0, -l))
        p = -((origin[s] - s0) @ n)
        assert p > 0.005
        v = vel[s]  # the knee centre's velocity (the car is at rest)
        pdot = -(v @ n)
        fn = k * p + lam * p * pdot
        assert fn > 0.0 and abs(lam * p * pdot) > 0.05 * fn  # the damping term matters here
        vt = v @ u
        ft = -A.mu * fn * vt / math.sqrt(vt * vt + A.v_friction**2)
        r = REGIONS[K_R + leg]
        assert out[OUT[f"{r}_Fn_N"]] == pytest.approx(fn, rel=1e-12)
        f = fn * n + ft * u
        assert out[OUT[f"{r}_Fx_N"]] == pytest.approx(f[0], rel=1e-12, abs=1e-9)
        assert out[OUT[f"{r}_Fy_N"]] == pytest.approx(f[1], rel=1e-12, abs=1e-9)
        assert out[OUT[f"knee_gap_{'rl'[leg]}_m"]] == pytest.approx(-p, abs=1e-14)


def test_knee_contact_never_pulls_and_clears(on):
    A = on.arrays
    x = pressed_state(on, dx=0.005, dy=0.05, qd=np.array([-5.0, 0, 0, 0, 0, 0, 0, 0, 0]))  # moving away faster than 1 / alpha
    inp = make_inputs(on, Scenario(activations=None), x)
    out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
    assert out[OUT["knee_gap_r_m"]] < 0.0  # inside the bolster
    assert out[OUT["knee_r_Fn_N"]] == 0.0  # the damping term would pull: clamped
    x = pressed_state(on, dx=-0.05)
    out = outputs_along(np.array([0.0]), x[None, :], A, make_inputs(on, Scenario(activations=None), x))[0]
    assert out[OUT["knee_gap_r_m"]] > 0.0 and out[OUT["knee_r_Fn_N"]] == 0.0


def test_hunt_crossley_law_is_continuous_and_gives_its_restitution():
    k, alpha = 1e5, 0.5
    lam = alpha * k
    # zero at first touch whatever the speed, and never pulling
    assert knee_bolster_hunt_crossley(0.0, 3.0, k, lam) == 0.0 and knee_bolster_hunt_crossley(1e-9, 3.0, k, lam) == pytest.approx(1e-4 * 2.5)
    assert knee_bolster_hunt_crossley(0.01, -2.5, k, lam) == 0.0
    assert knee_bolster_hunt_crossley(0.01, 1.0, k, lam) == pytest.approx(k * 0.01 * 1.5, rel=1e-15)
    # a 12 kg leg hitting at v: rebound speed / v = e ~ 1 - (2/3) alpha v for small alpha v
    # (Hunt & Crossley 1975); RK4 with 1e-6 s steps
    for v0 in (0.02, 0.05):
        m, x, v, h = 12.0, 0.0, v0, 1e-6

        def acc(x, v):
            return -knee_bolster_hunt_crossley(x, v, k, lam) / m

        while True:
            k1x, k1v = v, acc(x, v)
            k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
            k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
            k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
            x += h * (k1x + 2 * k2x + 2 * k3x + k4x) / 6
            v += h * (k1v + 2 * k2v + 2 * k3v + k4v) / 6
            if x <= 0.0:
                break
        e = -v / v0
        assert e == pytest.approx(1.0 - 2.0 / 3.0 * alpha * v0, abs=0.02 * alpha * v0)


def test_distal_thigh_mass_split():
    # uniform density (centre of mass at 1/2): the distal half holds half the mass at 3/4
    assert femur_distal_part(0.5, 0.5) == pytest.approx((0.5, 0.75), rel=1e-14)
    # Winter's thigh: density linear, integrated here numerically
    c, s0 = 0.433, 0.5
    b = (c - 0.5) / (1 / 3 - c / 2)
    s = np.linspace(0.0, 1.0, 200001)
    rho = 1.0 + b * s
    assert np.trapezoid(s * rho, s) / np.trapezoid(rho, s) == pytest.approx(c, rel=1e-9)  # the fit keeps the CoM
    d = s >= s0
    frac = np.trapezoid(rho[d], s[d]) / np.trapezoid(rho, s)
    com = np.trapezoid(s[d] * rho[d], s[d]) / np.trapezoid(rho[d], s[d])
    assert femur_distal_part(c, s0) == pytest.approx((frac, com), rel=1e-8)
    with pytest.raises(FootwellInputError, match="1/3 < value < 2/3"):
        femur_distal_part(0.3, 0.5)


def com_accelerations(A, x, qdd, h=2e-5):
    """Accelerations of the centres of mass of the shank, foot and the thigh's distal part, by
    central second differences along q(tau) = q + qd tau + qdd tau^2 / 2, Richardson-extrapolated
    from steps h and h/2 (truncation error O(h^4), rounding about eps / h^2 = 1e-6 m/s2)."""
    q, qd = x[:9], x[9:18]

    def points(tau, leg):
        qq = q + qd * tau + 0.5 * qdd * tau * tau
        theta, _, origin, _ = frames(qq, np.zeros(9), A.joint_offset)
        t, k, f = 1 + 3 * leg, 2 + 3 * leg, 3 + 3 * leg
        return np.array([point_world(k, *A.seg_com[k], theta, origin), point_world(f, *A.seg_com[f], theta, origin),
                         point_world(t, 0.0, A.fem_distal_com_y, theta, origin)])

    def second(leg, hh):
        return (points(hh, leg) - 2.0 * points(0.0, leg) + points(-hh, leg)) / (hh * hh)

    return [(4.0 * second(leg, 0.5 * h) - second(leg, h)) / 3.0 for leg in range(2)]


def distal_seat_force(A, x, leg, inp):
    """The contact force on the seat-pan points of the thigh distal of the cut, by the reference
    per-point loop on a copy of the arrays holding only those points."""
    t = 1 + 3 * leg
    keep = (A.cp_seg == t) & (A.cp_xy[:, 1] < A.fem_cut_y) & (A.cp_region == REGIONS.index(f"seat_pan_{'rl'[leg]}"))
    sub = with_derived_contacts(A, **{f: getattr(A, f)[keep] for f in ("cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c")})
    theta, omega, origin, ovel = frames(x[:9], x[9:18], A.joint_offset)
    cs, sn = np.cos(theta), np.sin(theta)
    seg_f = np.zeros((7, 2))
    seg_mo = np.zeros(7)
    pose = np.empty((A.surfaces.shape[0], NPOSE))
    surface_poses(0.0, A, inp, 0.0, 0.0, pose)  # no pulse (vehicle at rest), no intrusion
    contact_loads_per_point(sub, cs, sn, origin, omega, ovel, pose, seg_f, seg_mo, np.zeros(1), False, 0)
    return seg_f[t], int(keep.sum())


@pytest.mark.parametrize("case", ["knee_and_feet", "seat_too"])
def test_femur_force_is_newtons_law_on_the_distal_part(on, case):
    """F_femur = (sum m a - F_ext) . d over the distal thigh, shank and foot, with accelerations
    from second differences of positions and the external forces from the region outputs."""
    A = on.arrays
    qd = np.array([0.3, -0.2, 0.5, -0.4, 1.0, 0.6, 0.2, -0.5, 0.3])
    x = pressed_state(on, dx=0.05, dy=0.05 if case == "knee_and_feet" else -0.005, qd=qd)
    inp = make_inputs(on, Scenario(activations={"vasti": 0.3, "hamstrings": 0.2, "gastrocnemius": 0.4}), x)
    out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
    qdd = derivative(0.0, x, A, inp)[9:18]
    acc = com_accelerations(A, x, qdd)
    _, _, origin, _ = frames(x[:9], x[9:18], A.joint_offset)
    g = np.array([0.0, -A.gravity])
    total_knee = 0.0
    for leg, side in enumerate("rl"):
        t, k, f = 1 + 3 * leg, 2 + 3 * leg, 3 + 3 * leg
        feet = [REGIONS.index(f"rearfoot_{side}"), REGIONS.index(f"forefoot_{side}")]
        ext = sum(np.array([out[OUT[f"{REGIONS[r]}_Fx_N"]], out[OUT[f"{REGIONS[r]}_Fy_N"]]]) for r in feet + [K_R + leg])
        seat, n_distal = distal_seat_force(A, x, leg, inp)
        ext = ext + seat + (A.seg_mass[k] + A.seg_mass[f] + A.fem_distal_mass) * g
        ma = A.seg_mass[k] * acc[leg][0] + A.seg_mass[f] * acc[leg][1] + A.fem_distal_mass * acc[leg][2]
        d = origin[k] - origin[t]
        d /= np.linalg.norm(d)
        expected = (ma - ext) @ d
        # 1e-7 relative: far below the force's size, above the differences' error (about 1e-9 here)
        assert out[OUT[f"F_femur_{side}_N"]] == pytest.approx(expected, rel=1e-7, abs=1e-4)
        total_knee += out[OUT[f"knee_{side}_Fn_N"]]
        if case == "seat_too":
            assert n_distal > 5 and np.hypot(*seat) > 1.0  # the distal seat points are loaded
        else:
            assert np.hypot(*seat) == 0.0
    assert total_knee > 1000.0


def test_femur_compression_is_positive_and_muscle_variant_adds_the_spanning_muscles(on):
    A = on.arrays
    x = pressed_state(on, dx=0.06, dy=0.05)  # at rest, knees 4 cm into the bolster: pushed towards the hips
    x[18:] -= 0.1  # CE shorter than at SEE slack: the tendons pull
    act = {m: 0.5 for m in MUSCLE_NAMES}
    inp = make_inputs(on, Scenario(activations=act), x)
    out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
    assert out[OUT["knee_r_Fn_N"]] > 3000.0
    assert out[OUT["F_femur_r_N"]] > 1000.0 and out[OUT["F_femur_l_N"]] > 1000.0
    spanning = sum(out[OUT[f"F_{m}_N"]] for m in ("hamstrings", "rectus_femoris", "vasti"))
    assert spanning > 100.0
    assert out[OUT["F_femur_muscle_r_N"]] == pytest.approx(out[OUT["F_femur_r_N"]] + spanning, rel=1e-14)


def test_femur_force_without_contacts_is_the_inertial_and_gravity_load(model):
    """In free flight (no contact loaded) the femur force is the distal part's inertia and weight
    alone: sum m (a - g) . d, the bolster off (the default model)."""
    A = model.arrays
    x = design_state(model)
    x[1] += 0.5
    x[9:18] = [0.1, 0.2, 1.0, -2.0, 3.0, 1.0, 0.5, -1.0, 2.0]
    inp = make_inputs(model, Scenario(activations=None), x)
    out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
    qdd = derivative(0.0, x, A, inp)[9:18]
    acc = com_accelerations(A, x, qdd)
    _, _, origin, _ = frames(x[:9], x[9:18], A.joint_offset)
    for leg, side in enumerate("rl"):
        t, k, f = 1 + 3 * leg, 2 + 3 * leg, 3 + 3 * leg
        m = np.array([A.seg_mass[k], A.seg_mass[f], A.fem_distal_mass])
        force = (m[:, None] * (acc[leg] - [0.0, -A.gravity])).sum(axis=0)
        d = (origin[k] - origin[t]) / np.linalg.norm(origin[k] - origin[t])
        assert out[OUT[f"F_femur_{side}_N"]] == pytest.approx(force @ d, rel=1e-7, abs=1e-4)
        assert out[OUT[f"{REGIONS[K_R + leg]}_Fn_N"]] == 0.0


# ---------------------------------------------------------------------------------- injury flags


def test_exceedance_durations_of_a_triangle_and_the_r94_curve():
    t = np.linspace(0.0, 0.02, 2001)  # 20 ms triangle, peak 10 kN at 10 ms
    f = 10000.0 * (1.0 - np.abs(t - 0.01) / 0.01)
    levels = np.array([1000.0, 5000.0, 9000.0])
    np.testing.assert_allclose(exceedance_durations_ms(t, f, levels), 20.0 * (1.0 - levels / 10000.0), rtol=1e-9)
    np.testing.assert_allclose(force_duration_limit([0.0, 5.0, 10.0, 30.0]), [9070.0, 8325.0, 7580.0, 7580.0])
    # a square pulse of 8 kN for 20 ms exceeds 7.58 kN at 20 ms: utilisation 8 / 7.58
    sq = np.where((t > 0.0) & (t < 0.02), 8000.0, 0.0)
    r = femur_force_duration(t, sq)
    assert r["utilisation"] == pytest.approx(8000.0 / 7580.0, rel=1e-3) and r["peak_N"] == 8000.0
    # a short 9 kN spike (1 ms above 8.5 kN) passes
    spike = 9000.0 * np.exp(-(((t - 0.01) / 0.0008) ** 2))
    assert femur_force_duration(t, spike)["utilisation"] < 1.0


def test_femur_thresholds_flag_the_fmvss208_limit():
    rows = {r["key"]: r for r in assess({"F_femur_r_N": 10500.0, "F_femur_l_N": 9000.0, "F_femur_muscle_r_N": 12000.0})}
    assert rows["femur_fmvss208_r"]["verdict"] == "above" and rows["femur_fmvss208_r"]["low_N"] == 10000.0
    assert rows["femur_fmvss208_l"]["verdict"] == "below"
    assert rows["femur_bone_fmvss208_r"]["verdict"] == "above"
    assert "571.208" in rows["femur_fmvss208_r"]["citation"]


# ---------------------------------------------------------------------------- scenario and study keys


def _scenario(tmp_path, extra):
    p = tmp_path / "s.toml"
    p.write_text('[scenario]\nname = "k"\n\n[muscles]\nmode = "none"\n\n[initial_state]\nposture = "design"\n\n' + extra)
    return p


def test_scenario_knee_bolster_keys_become_parameters(tmp_path):
    from footwell.io.scenario_file import load_scenario

    sf = load_scenario(_scenario(tmp_path, "[knee_bolster]\nenabled = true\ngap_m = 0.05\nstiffness_N_per_m = 2e5\n"))
    assert sf.parameters == {"knee.bolster.enabled": True, "knee.bolster.gap_m": 0.05, "knee.bolster_contact.stiffness_N_per_m": 2e5}
    assert sf.knee_bolster == {"enabled": True, "gap_m": 0.05, "stiffness_N_per_m": 2e5}
    assert load_scenario(_scenario(tmp_path, "")).parameters == {}


def test_scenario_knee_bolster_errors_name_file_line_key_and_allowed(tmp_path):
    from footwell.io.scenario_file import load_scenario

    p = _scenario(tmp_path, "[knee_bolster]\ngap_m = 2.0\ndamping = 1\n\n[parameters]\n\"knee.bolster.gap_m\" = 0.1\n")
    with pytest.raises(FootwellInputError) as e:
        load_scenario(p)
    text = str(e.value)
    assert "knee_bolster.enabled" in text and "true or false" in text  # enabled is required in the table
    assert "s.toml:11: knee_bolster.gap_m" in text and "<= 1" in text
    assert "knee_bolster.damping" in text and "damping_s_per_m" in text  # unknown key, with a suggestion
    p = _scenario(tmp_path, "[knee_bolster]\nenabled = true\ngap_m = 0.1\n\n[parameters]\n\"knee.bolster.gap_m\" = 0.1\n")
    with pytest.raises(FootwellInputError, match="set twice"):
        load_scenario(p)


def test_knee_file_is_validated_on_load(tmp_path):
    import shutil

    from footwell.model.model import default_file, load_model

    dst = tmp_path / default_file("knee").name
    shutil.copy(default_file("knee"), dst)
    dst.write_text(dst.read_text().replace("stiffness_N_per_m = 100000.0", "stiffness_N_per_m = -5.0").replace("enabled = false", "enabled = 0"))
    with pytest.raises(FootwellInputError) as e:
        load_model(param_dir=tmp_path)
    text = str(e.value)
    assert "bolster_contact.stiffness_N_per_m" in text and "> 0" in text
    assert "bolster.enabled" in text and "true or false" in text


def test_study_can_vary_the_bolster_by_name(tmp_path, model):
    from footwell.io.study_file import load_study

    p = tmp_path / "study.toml"
    p.write_text('[study]\nname = "knee"\n\n[base]\ncrashes = ["NM"]\n\n[base.parameters]\n"knee.bolster.enabled" = true\n\n'
                 '[factors.gap]\ntarget = "knee.bolster.gap_m"\nvalues = [0.02, 0.05, 0.2]\n\n'
                 '[factors.stiff]\ntarget = "knee.bolster_contact.stiffness_N_per_m"\nmode = "scale"\nvalues = [0.5, 2.0]\n\n'
                 '[design]\nkind = "grid"\n')
    sf = load_study(p, model)
    assert sf.parameters == {"knee.bolster.enabled": True}
    f = {x.name: x for x in sf.factors}
    assert f["gap"].values == (0.02, 0.05, 0.2) and f["stiff"].base["knee.bolster_contact.stiffness_N_per_m"] == 1e5
    assert sf.n_samples == 6
    m = model.with_overrides({**sf.parameters, "knee.bolster.gap_m": 0.05})
    assert np.sum(m.arrays.cp_region == K_R) == 1
    p.write_text(p.read_text().replace("values = [0.02, 0.05, 0.2]", "values = [0.02, 1.5]"))
    with pytest.raises(FootwellInputError, match=r"knee.bolster.gap_m = 1.5.*<= 1"):
        load_study(p, model)
    p.write_text(p.read_text().replace('target = "knee.bolster.gap_m"\nvalues = [0.02, 1.5]', 'target = "knee.bolster.enabled"\nvalues = [false, true]'))
    assert load_study(p, model).factors[0].values == (False, True)


def test_femur_distal_points_are_the_thighs_points_below_the_cut(model):
    """The femur output's list of points: every point of either thigh (segments 1 and 4) with local
    y below the cut, ascending, none else; made again when the points change."""
    from footwell.model.assembly import femur_distal_points

    A = model.arrays
    rule = [i for i in range(A.cp_seg.size) if A.cp_seg[i] in (1, 4) and A.cp_xy[i, 1] < A.fem_cut_y]
    assert A.fem_distal_points.tolist() == rule and len(rule) > 0 and A.fem_distal_points.dtype == np.int64
    keep = np.arange(A.cp_seg.size) % 2 == 0  # every other point
    sub = with_derived_contacts(A, **{f: getattr(A, f)[keep] for f in ("cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c")})
    assert sub.fem_distal_points.tolist() == femur_distal_points(sub.cp_seg, sub.cp_xy, A.fem_cut_y).tolist()
    assert sub.fem_distal_points.size < A.fem_distal_points.size and (np.isin(sub.cp_seg[sub.fem_distal_points], (1, 4))).all()
