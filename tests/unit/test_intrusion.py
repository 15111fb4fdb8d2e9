"""Toepan and floorpan intrusion (issue 13): the ramp profiles and their derivatives, the
Hermite table, the surfaces' poses and a contact point's penetration and relative velocity
against a hand computation, the test-file readers (units, sign, filter) and bad input."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from footwell.errors import FootwellInputError
from footwell.io.pulse_files import RawChannel, intrusion_from_channel, read_intrusion
from footwell.io.synthetic import write_ev5_curves, write_isomme
from footwell.model.assembly import SURFACES
from footwell.numerics.rhs import OUT, NOUT, evaluate, new_workspace
from footwell.physics.activation_dynamics import activation_interval
from footwell.physics.intrusion import NPOSE, MeasuredIntrusion, intrusion_now, intrusion_table, smoothstep, surface_poses
from footwell.physics.skeleton_gait2d import frames_cs
from footwell.physics.vehicle_pulse import analytic_pulse, vehicle_motion
from footwell.simulation import Scenario, design_state, make_inputs

#: every coordinate of both surfaces moving (as in test_jacobian.INTRUSION_ON)
MOVING = {"intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.15, "intrusion.toepan.upward_m": 0.04,
          "intrusion.toepan.rotation_deg": 12.0, "intrusion.toepan.pivot_along_m": 0.1, "intrusion.toepan.onset_after_impact_s": 0.01,
          "intrusion.toepan.duration_s": 0.05, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": False,
          "intrusion.floorpan.rearward_m": 0.08, "intrusion.floorpan.upward_m": 0.02, "intrusion.floorpan.rotation_deg": -6.0,
          "intrusion.floorpan.pivot_along_m": 0.5, "intrusion.floorpan.onset_after_impact_s": 0.02, "intrusion.floorpan.duration_s": 0.04,
          "intrusion.floorpan.shape": "smoothstep_c1"}
PULSE = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0)


def _inputs(model, overrides=None, measured=None):
    m = model.with_overrides(overrides) if overrides else model
    sc = Scenario(activations=None, pulse=PULSE, impact_time_s=0.064, intrusion=measured)
    return m, make_inputs(m, sc, design_state(m))


def _poses(A, inp, t):
    vd, vv, _ = vehicle_motion(t, inp.pulse_t0, inp.pulse_dt, inp.pulse_a, inp.pulse_v, inp.pulse_d)
    pose = np.empty((len(SURFACES), NPOSE))
    surface_poses(t, A, inp, vd, vv, pose)
    return pose, vd, vv


# ---------------------------------------------------------------------------------------- profiles
@pytest.mark.parametrize("shape", ["smoothstep_c1", "smoothstep_c2"])
def test_ramp_values_and_exact_derivatives(shape):
    t0, T, M = 0.02, 0.05, 0.13
    f, df = smoothstep(shape, [0.0, t0, t0 + T / 2, t0 + T, 1.0], t0, T, M)
    assert f.tolist() == pytest.approx([0.0, 0.0, M / 2, M, M], abs=1e-15)  # both symmetric about the middle
    peak = 1.5 if shape == "smoothstep_c1" else 1.875  # max f' = peak M / T at the middle
    assert df.tolist() == pytest.approx([0.0, 0.0, peak * M / T, 0.0, 0.0], abs=1e-12)
    # f' is the derivative of f: central differences at interior points
    t = np.linspace(t0 + 1e-3, t0 + T - 1e-3, 37)
    h = 1e-7
    fd = (smoothstep(shape, t + h, t0, T, M)[0] - smoothstep(shape, t - h, t0, T, M)[0]) / (2 * h)
    np.testing.assert_allclose(smoothstep(shape, t, t0, T, M)[1], fd, rtol=1e-7, atol=1e-9)
    # the hand formulas at s = 0.3
    s = 0.3
    expect = (3 * s**2 - 2 * s**3, 6 * s * (1 - s)) if shape == "smoothstep_c1" else (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 * (1 - s) ** 2)
    f, df = smoothstep(shape, t0 + s * T, t0, T, M)
    assert float(f) == pytest.approx(M * expect[0], rel=1e-14) and float(df) == pytest.approx(M * expect[1] / T, rel=1e-14)


def test_c2_ramp_has_continuous_acceleration_and_c1_does_not():
    t0, T, M, h = 0.0, 0.05, 0.1, 1e-6
    for shape, jump in (("smoothstep_c1", True), ("smoothstep_c2", False)):
        v = lambda t: float(smoothstep(shape, t, t0, T, M)[1])  # noqa: E731
        acc_inside = (v(2 * h) - v(h)) / h
        assert (abs(acc_inside) > 1.0) == jump  # C1: 6 M / T^2 = 240 m/s^2 just after the onset; C2: ~0


def test_table_interpolation_reproduces_the_ramp_and_its_velocity(model):
    """The Hermite table between knots: within 1e-10 m of the polynomial, and the rate it
    returns is the exact derivative of the displacement it returns."""
    m, inp = _inputs(model, MOVING)
    p = m.params["intrusion"]["toepan"]
    t0 = 0.064 + p["onset_after_impact_s"]
    ts = np.linspace(0.06, 0.14, 1001) + 1.234e-6
    h = 1e-8
    for t in ts:
        i = activation_interval(t, inp.intr_t)
        v, r = intrusion_now(t, 0, i, inp.intr_t, inp.intr_p, inp.intr_v)
        f, df = smoothstep(p["shape"], t, t0, p["duration_s"], -p["rearward_m"])
        assert v == pytest.approx(float(f), abs=1e-10) and r == pytest.approx(float(df), abs=1e-6)
        vp, _ = intrusion_now(t + h, 0, activation_interval(t + h, inp.intr_t), inp.intr_t, inp.intr_p, inp.intr_v)
        vm, _ = intrusion_now(t - h, 0, activation_interval(t - h, inp.intr_t), inp.intr_t, inp.intr_p, inp.intr_v)
        assert r == pytest.approx((vp - vm) / (2 * h), abs=2e-5)


def test_no_table_without_the_option_or_without_a_crash(model):
    inp = make_inputs(model, Scenario(activations=None, pulse=PULSE), design_state(model))
    assert inp.intr_t is None and inp.intr_p.shape == (0, 6) and inp.intr_v.shape == (0, 6)  # off: a type, compiled without its code
    mi = model.with_overrides({"intrusion.toepan.enabled": True})
    assert make_inputs(mi, Scenario(activations=None, pulse=None), design_state(mi)).intr_t is None  # no impact, no intrusion
    assert make_inputs(mi, Scenario(activations=None, pulse=PULSE), design_state(mi)).intr_t.size > 100


def test_floorpan_with_toepan_moves_as_one_rigid_body(model):
    mi = model.with_overrides({"intrusion.toepan.enabled": True, "intrusion.toepan.rotation_deg": 8.0, "intrusion.floorpan.enabled": True})
    t, vals, rates = intrusion_table(mi.params, 0.064)
    np.testing.assert_array_equal(vals[:, 3:6], vals[:, 0:3])
    np.testing.assert_array_equal(rates[:, 3:6], rates[:, 0:3])
    A = mi.arrays
    np.testing.assert_array_equal(A.intr_pivot[1], A.intr_pivot[0])
    _, inp = _inputs(model, {"intrusion.toepan.enabled": True, "intrusion.toepan.rotation_deg": 8.0, "intrusion.floorpan.enabled": True})
    pose, _, _ = _poses(A, inp, 0.12)
    # the junction (toepan start = floorpan end) stays closed
    floor_end = pose[1, 0:2] + A.surf_frame[1, 2] * pose[1, 2:4]
    np.testing.assert_allclose(floor_end, pose[0, 0:2], atol=1e-12)


# ------------------------------------------------------------------------------------------- poses
def test_pose_against_a_hand_computation(model):
    """Start, tangent, pivot and their velocities from the rigid-motion equation by hand, and the
    velocity of a point fixed to the surface against the time derivative of its position."""
    m, inp = _inputs(model, MOVING)
    A = m.arrays
    t = 0.064 + 0.035
    pose, vd, vv = _poses(A, inp, t)
    p = m.params["intrusion"]
    for k, name in enumerate(("toepan", "floorpan")):
        b = p[name]
        f = {}
        for c, mag in (("x", -b["rearward_m"]), ("y", b["upward_m"]), ("th", math.radians(b["rotation_deg"]))):
            f[c] = smoothstep(b["shape"], t, 0.064 + b["onset_after_impact_s"], b["duration_s"], mag)
        th = float(f["th"][0])
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        a0, b0 = A.surfaces[k, :2], A.surfaces[k, 2:]
        u0 = (b0 - a0) / np.linalg.norm(b0 - a0)
        c = a0 + b["pivot_along_m"] * u0
        o = np.array([vd, 0.0]) + c + [float(f["x"][0]), float(f["y"][0])]
        np.testing.assert_allclose(pose[k, 0:2], o + R @ (a0 - c), atol=1e-9)
        np.testing.assert_allclose(pose[k, 2:4], R @ u0, atol=1e-9)
        np.testing.assert_allclose(pose[k, 4:6], o, atol=1e-9)
        np.testing.assert_allclose(pose[k, 6:8], [vv + float(f["x"][1]), float(f["y"][1])], atol=1e-6)
        assert pose[k, 8] == pytest.approx(float(f["th"][1]), abs=1e-6)
        # a material point of the surface (0.2 m along it): its velocity by differences in time
        h = 1e-6

        def material(tt):
            ps, _, _ = _poses(A, inp, tt)
            return ps[k, 0:2] + 0.2 * ps[k, 2:4]

        v_fd = (material(t + h) - material(t - h)) / (2 * h)
        P = material(t)
        w = pose[k, 8]
        v_field = pose[k, 6:8] + w * np.array([-(P[1] - pose[k, 5]), P[0] - pose[k, 4]])
        np.testing.assert_allclose(v_field, v_fd, rtol=1e-6, atol=1e-6)
    # the other surfaces move with the car only
    for j in range(2, len(SURFACES)):
        assert pose[j, 0] == A.surfaces[j, 0] + vd and pose[j, 6] == vv and pose[j, 8] == 0.0


def test_positive_rotation_is_toe_up_the_top_swings_rearward(model):
    m, inp = _inputs(model, {"intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.0, "intrusion.toepan.rotation_deg": 10.0})
    A = m.arrays
    pose, vd, _ = _poses(A, inp, 1.0)  # complete
    top_rest = A.surfaces[0, 2:] + [vd, 0.0]
    top_now = pose[0, 0:2] + A.surf_frame[0, 2] * pose[0, 2:4]
    assert top_now[0] < top_rest[0] - 0.05  # rearward, towards the occupant
    np.testing.assert_allclose(pose[0, 0:2], A.surfaces[0, :2] + [vd, 0.0], atol=1e-12)  # the pivot (lower end) stays
    assert math.degrees(math.atan2(pose[0, 3], pose[0, 2])) == pytest.approx(m.params["vehicle"]["toepan"]["angle_deg"] + 10.0)


def test_contact_point_penetration_and_relative_velocity_by_hand(model):
    """The right foot pushed into the moving, turning toepan and floorpan: the force the state
    derivative reports is the foot law of the penetration and penetration rate, and the friction
    of the slip, all computed by hand from the rigid motion: P_dot - V_O - W z x (P - O)."""
    m, inp = _inputs(model, MOVING)
    A = m.arrays
    t = 0.064 + 0.03
    x = design_state(m)
    pose, vd, vv = _poses(A, inp, t)
    x[0] += vd  # with the car; the toepan has moved rearward (4.8 cm) into the foot
    x[9] = vv + 0.3
    x[9 + 5] = 1.5  # ankle turning
    _, omega, origin, ovel, cs, sn = frames_cs(x[:9].copy(), x[9:18].copy(), A.joint_offset)
    a, b, c, d, e, vr = A.foot_law
    force = np.zeros(2)
    fn_sum = 0.0
    n_loaded = np.zeros(2, int)
    for j in (0, 1):
        u = pose[j, 2:4]
        n = np.array([-u[1], u[0]])
        for i in np.flatnonzero(A.cp_seg == 3):
            lx = cs[3] * A.cp_xy[i, 0] - sn[3] * A.cp_xy[i, 1]
            ly = sn[3] * A.cp_xy[i, 0] + cs[3] * A.cp_xy[i, 1]
            P = origin[3] + [lx, ly]
            Pd = ovel[3] + omega[3] * np.array([-ly, lx])
            r = P - pose[j, 0:2]
            if not (0.0 <= r @ u <= A.surf_frame[j, 2] and r @ n < 0.0):
                continue
            V = pose[j, 6:8] + pose[j, 8] * np.array([-(P[1] - pose[j, 5]), P[0] - pose[j, 4]])
            rel = Pd - V
            pen, pdot, vt = -(r @ n), -(rel @ n), rel @ u
            fn = a * pen**b + c * pen**d * pdot * (pdot * pdot + vr * vr) ** (0.5 * (e - 1.0))
            if fn <= 0.0:
                continue
            n_loaded[j] += 1
            fn_sum += fn
            force += fn * n - A.mu * fn * vt / math.sqrt(vt * vt + A.v_friction**2) * u
    assert n_loaded[0] >= 3  # points on the moving, turning toepan
    out = np.empty(NOUT)
    evaluate(t, x, A, inp, new_workspace(), np.empty(24), out)
    got = [sum(out[OUT[f"{r}_{q}_N"]] for r in ("rearfoot_r", "forefoot_r")) for q in ("Fx", "Fy", "Fn")]
    assert got[2] == pytest.approx(fn_sum, rel=1e-10)
    np.testing.assert_allclose(got[:2], force, rtol=1e-10, atol=1e-9 * fn_sum)


def test_heel_gap_uses_the_moved_toepan(model):
    m, inp = _inputs(model, {"intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.1, "intrusion.toepan.rotation_deg": 5.0})
    A = m.arrays
    x = design_state(m)
    t = 1.0
    pose, vd, _ = _poses(A, inp, t)
    x[0] += vd
    out = np.empty(NOUT)
    evaluate(t, x, A, inp, new_workspace(), np.empty(24), out)
    _, _, origin, _, cs, sn = frames_cs(x[:9].copy(), np.zeros(9), A.joint_offset)
    i = int(np.flatnonzero(A.cp_seg == 3)[0])  # the heel point
    P = origin[3] + [cs[3] * A.cp_xy[i, 0] - sn[3] * A.cp_xy[i, 1], sn[3] * A.cp_xy[i, 0] + cs[3] * A.cp_xy[i, 1]]
    gap = (P - pose[0, 0:2]) @ [-pose[0, 3], pose[0, 2]]
    assert out[OUT["heel_gap_r_m"]] == pytest.approx(gap, abs=1e-12)
    # and the design posture's heel is closer to the intruded toepan than to the resting one
    m0, inp0 = _inputs(model)
    out0 = np.empty(NOUT)
    evaluate(t, x, m0.arrays, inp0, new_workspace(), np.empty(24), out0)
    assert out[OUT["heel_gap_r_m"]] < out0[OUT["heel_gap_r_m"]] - 0.05
    assert out[OUT["toepan_intrusion_rearward_m"]] == pytest.approx(0.1) and out[OUT["toepan_rotation_deg"]] == pytest.approx(5.0)
    assert out0[OUT["toepan_intrusion_rearward_m"]] == 0.0


# -------------------------------------------------------------------------------------- test files
def _history(noise=0.0, seed=1):
    t = np.round(np.arange(-100, 1501) * 1e-4, 10)
    rear, _ = smoothstep("smoothstep_c2", t, 0.02, 0.05, 120.0)  # mm
    rng = np.random.default_rng(seed)
    return t, rear + noise * rng.standard_normal(t.size)


def test_the_three_formats_read_the_same_history(tmp_path):
    t, rear_mm = _history()
    write_ev5_curves(tmp_path / "ev5", 1, t, {7: ("DS", "TOEP", "XG", "MM", "TOEPAN X", -rear_mm)})
    write_isomme(tmp_path / "iso", "T1", t, -rear_mm / 10.0, code="10TOPA000000DSX0", unit="cm", what="toepan x")
    (tmp_path / "i.csv").write_text("t_ms,intrusion_in\n" + "\n".join(f"{a * 1000:.4f},{b / 25.4:.9f}" for a, b in zip(t, rear_mm)))
    got = [read_intrusion(tmp_path / "ev5" / "v00001.EV5", cfc=0),
           read_intrusion(tmp_path / "iso" / "T1.mme", cfc=0),
           read_intrusion(tmp_path / "i.csv", time_unit="ms", unit="in", sign="rearward_positive", cfc=0)]
    for g in got:
        assert g.time_s[0] == 0.0 and g.rearward_m[0] == 0.0
        assert g.final_rearward_m == pytest.approx(0.120, abs=2e-6)
        np.testing.assert_allclose(g.rearward_m, rear_mm[t >= 0] / 1000.0, atol=2e-6)
    assert "SAE" in got[0].meta["sign_note"] and "rearward intrusion = -x" in got[0].meta["sign_note"]


def test_units_and_sign_conversions(tmp_path):
    t, rear_mm = _history()
    raw = RawChannel(t, -rear_mm / 10.0, "cm", "x.csv", {"format": "csv"})
    sae = intrusion_from_channel(raw, cfc=0)  # CSV: SAE assumed, rearward = -x
    assert sae.final_rearward_m == pytest.approx(0.12)
    flipped = intrusion_from_channel(replace(raw, values=rear_mm / 10.0), sign="rearward_positive", cfc=0)
    np.testing.assert_allclose(flipped.rearward_m, sae.rearward_m, atol=1e-15)
    meters = intrusion_from_channel(replace(raw, values=-rear_mm / 1000.0, unit="m"), cfc=0)
    np.testing.assert_allclose(meters.rearward_m, sae.rearward_m, atol=1e-12)
    # an ISO-MME '1' direction (longitudinal, sign opposite to J211) is flipped by its metadata
    iso1 = intrusion_from_channel(replace(raw, values=rear_mm / 10.0, meta={"to_sae_factor": -1.0, "sign_note": "direction 1"}), cfc=0)
    np.testing.assert_allclose(iso1.rearward_m, sae.rearward_m, atol=1e-15)


def test_offset_removed_and_filter_applied(tmp_path):
    t, rear_mm = _history(noise=0.3)
    raw = RawChannel(t, -(rear_mm + 2.0), "mm", "x.csv", {"format": "csv"})  # 2 mm sensor offset
    raw_f = intrusion_from_channel(raw, cfc="auto")
    raw_n = intrusion_from_channel(raw, cfc=0)
    assert raw_f.rearward_m[0] == 0.0 and abs(raw_f.rearward_m[:100].mean()) < 2e-4
    assert "CFC 60" in raw_f.meta["filter_note"] and "not filtered" in raw_n.meta["filter_note"]
    v_f = np.abs(raw_f.spline()(raw_f.time_s, 1)).max()
    v_n = np.abs(raw_n.spline()(raw_n.time_s, 1)).max()
    v_true = 1.875 * 0.12 / 0.05  # the C2 ramp's peak speed, m/s
    assert abs(v_f - v_true) < 0.15 * v_true < v_n - v_true  # filtered: near the ramp's; unfiltered: noise


def test_a_forward_intrusion_is_refused_unless_the_sign_is_given(tmp_path):
    t, rear_mm = _history()
    raw = RawChannel(t, rear_mm, "mm", str(tmp_path / "x.csv"), {"format": "csv"})  # rearward stored positive, read as SAE
    with pytest.raises(FootwellInputError, match="forward of where it started.*rearward_positive"):
        intrusion_from_channel(raw)
    assert intrusion_from_channel(raw, sign="sae").final_rearward_m == pytest.approx(-0.12)


def test_bad_intrusion_input_gets_clear_errors(tmp_path):
    t, rear_mm = _history()
    (tmp_path / "i.csv").write_text("t,x\n" + "\n".join(f"{a},{b}" for a, b in zip(t, rear_mm)))
    with pytest.raises(FootwellInputError, match="length unit 'kg' not allowed; allowed: mm, cm, m, in"):
        read_intrusion(tmp_path / "i.csv", unit="kg")
    with pytest.raises(FootwellInputError, match="sign 'up' not allowed; allowed: sae, rearward_positive"):
        read_intrusion(tmp_path / "i.csv", sign="up")
    with pytest.raises(FootwellInputError, match="cfc 55 is not an SAE J211 class"):
        read_intrusion(tmp_path / "i.csv", cfc=55, sign="rearward_positive")
    # an EV5 test with two x displacement curves: the choice is asked for
    write_ev5_curves(tmp_path / "e", 2, t, {1: ("DS", "TOEP", "XG", "MM", "A", -rear_mm), 2: ("DS", "BRPE", "XG", "MM", "B", -rear_mm)})
    with pytest.raises(FootwellInputError, match="2 x-axis curves of vehicle 1 with a length unit.*curve = N"):
        read_intrusion(tmp_path / "e" / "v00002.EV5")
    assert read_intrusion(tmp_path / "e" / "v00002.EV5", curve=2).final_rearward_m == pytest.approx(0.12, abs=1e-4)
    # an accelerometer curve is not a length
    write_ev5_curves(tmp_path / "a", 3, t, {5: ("AC", "FLRR", "XG", "G'S", "ACC", -rear_mm)})
    with pytest.raises(FootwellInputError, match="YUNITS \"G'S\" of curve 5 is not a length unit; allowed: MM, CM, M, IN"):
        read_intrusion(tmp_path / "a" / "v00003.EV5", curve=5)
    with pytest.raises(FootwellInputError, match="no samples|holds 2 samples from the impact"):
        intrusion_from_channel(RawChannel(np.array([-0.3, -0.2, -0.1, 0.0, 0.0001]), np.zeros(5), "mm", "x", {}), cfc=0)
    with pytest.raises(ValueError, match="at least 4 samples"):
        MeasuredIntrusion(np.array([0.0, 1.0]), np.array([0.0, 1.0]))


def test_a_measured_intrusion_drives_the_toepan(model):
    t, rear_mm = _history()
    meas = intrusion_from_channel(RawChannel(t, rear_mm, "mm", "x.csv", {}), sign="rearward_positive", cfc=0, floorpan=True)
    m, inp = _inputs(model, None, meas)
    assert inp.intr_t[0] == pytest.approx(0.064) and inp.intr_t[-1] == pytest.approx(0.064 + 0.15)
    A = m.arrays
    for tt, expect in ((0.05, 0.0), (0.064 + 0.045, float(smoothstep("smoothstep_c2", 0.045, 0.02, 0.05, 0.12)[0])), (0.5, 0.12)):
        out = np.empty(NOUT)
        evaluate(tt, design_state(m), A, inp, new_workspace(), np.empty(24), out)
        assert out[OUT["toepan_intrusion_rearward_m"]] == pytest.approx(expect, abs=1e-6)
        assert out[OUT["floorpan_intrusion_rearward_m"]] == out[OUT["toepan_intrusion_rearward_m"]]


def test_the_intrusion_parameters_are_validated(model):
    with pytest.raises(FootwellInputError, match="intrusion_iihs1995.toml.*toepan.rearward_m: 13.0 is out of range; allowed: a number >= -0.3 and <= 0.6 m"):
        model.with_overrides({"intrusion.toepan.rearward_m": 13.0})  # cm for m
    with pytest.raises(FootwellInputError, match="duration_s.*allowed: a number > 0"):
        model.with_overrides({"intrusion.toepan.duration_s": 0.0})
    with pytest.raises(FootwellInputError, match="shape.*not allowed"):
        model.with_overrides({"intrusion.toepan.shape": "linear"})
    assert model.params["intrusion"]["toepan"]["enabled"] is False and model.params["intrusion"]["floorpan"]["enabled"] is False
