"""Occupant scaling (footwell.model.occupant) against its equations: segment lengths, masses and
inertias (Winter's fractions of stature and mass), muscle lengths (k = stature ratio) and Fmax
(Handsfield et al. 2014 volume / k), passive moments (x V/V_ref), body-fixed contact points
(x k), the seat placement ((k - 1) B, then the seat track that keeps the forefoot's clearance
from the toepan), the 50th-male preset giving exactly the default model, and input errors."""

import math

import numpy as np
import pytest

from footwell.errors import FootwellInputError
from footwell.model.assembly import design_posture_q, segment_properties
from footwell.model.model import load_model
from footwell.model.occupant import (
    OCCUPANTS,
    forefoot_clearance,
    muscle_volume_cm3,
    occupant_model,
    occupant_scaling,
    scale_occupant,
    seat_bight,
)
from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.passive_riener_edrich1999 import riener_edrich_moments
from footwell.physics.skeleton_gait2d import frames, point_world

H, M = 1.62, 58.0  # a chosen occupant
H0, M0 = 1.75, 76.6


@pytest.fixture(scope="module")
def base():
    return load_model()


@pytest.fixture(scope="module")
def scaled(base):
    return scale_occupant(base, H, M)


def test_handsfield_volume_and_factors(base):
    assert muscle_volume_cm3(1.75, 76.6) == pytest.approx(47.0 * 1.75 * 76.6 + 1285.0)
    s = occupant_scaling(base, H, M)
    k = H / H0
    vol = (47.0 * H * M + 1285.0) / (47.0 * H0 * M0 + 1285.0)
    assert s.length_factor == pytest.approx(k, rel=1e-15)
    assert s.volume_factor == pytest.approx(vol, rel=1e-14)
    assert s.force_factor == pytest.approx(vol / k, rel=1e-14)
    assert s.mass_factor == pytest.approx(M / M0)


def test_segments_scale_with_stature_and_mass(base, scaled):
    ref = segment_properties(base.params["body"])
    new = segment_properties(scaled.params["body"])
    k, mu = H / H0, M / M0
    for seg in ("hat", "thigh", "shank", "foot"):
        assert new[seg]["length_m"] == pytest.approx(k * ref[seg]["length_m"], rel=1e-13)
        assert new[seg]["mass_kg"] == pytest.approx(mu * ref[seg]["mass_kg"], rel=1e-13)
        assert new[seg]["inertia_kg_m2"] == pytest.approx(mu * k**2 * ref[seg]["inertia_kg_m2"], rel=1e-13)
        np.testing.assert_allclose(new[seg]["com_xy_m"], k * np.array(ref[seg]["com_xy_m"]), rtol=1e-13, atol=1e-15)
    # against Winter's fractions directly: thigh length 0.245 H, mass 0.100 m, k = 0.323
    assert new["thigh"]["length_m"] == pytest.approx(0.245 * H)
    assert new["thigh"]["mass_kg"] == pytest.approx(0.100 * M)
    assert new["thigh"]["inertia_kg_m2"] == pytest.approx(0.100 * M * (0.323 * 0.245 * H) ** 2)
    A, A0 = scaled.arrays, base.arrays
    assert A.seg_mass.sum() == pytest.approx(M * A0.seg_mass.sum() / M0)
    np.testing.assert_allclose(A.joint_offset, k * A0.joint_offset, rtol=1e-13, atol=1e-15)


def test_muscles_scale_lengths_with_stature_and_force_with_volume_over_length(base, scaled):
    A, A0 = scaled.arrays, base.arrays
    s = occupant_scaling(base, H, M)
    k = H / H0
    np.testing.assert_allclose(A.mus_lceopt, k * A0.mus_lceopt, rtol=1e-14)
    np.testing.assert_allclose(A.mus_lslack, k * A0.mus_lslack, rtol=1e-14)
    np.testing.assert_allclose(A.mus_lmuscle, k * A0.mus_lmuscle, rtol=1e-14)
    np.testing.assert_allclose(A.mus_ma, k * A0.mus_ma, rtol=1e-14, atol=0)
    np.testing.assert_allclose(A.mus_fmax, s.force_factor * A0.mus_fmax, rtol=1e-14)
    assert scaled.value("muscles.vasti.fmax_N") == pytest.approx(7403.0 * s.volume_factor / k)
    np.testing.assert_array_equal(A.mus_width, A0.mus_width)
    np.testing.assert_array_equal(A.mus_qref, A0.mus_qref)
    assert A.mus_k1 == pytest.approx(A0.mus_k1 / k)
    # geometric similarity: at the same joint angles every normalised CE length at SEE slack is the same
    from footwell.simulation import lce_at_see_slack

    q = design_posture_q(base.params["vehicle"])
    np.testing.assert_allclose(lce_at_see_slack(scaled, q), lce_at_see_slack(base, q), rtol=1e-12)


def test_passive_moments_scale_with_muscle_volume(base, scaled, rng):
    s = occupant_scaling(base, H, M)
    A, A0 = scaled.arrays, base.arrays
    for _ in range(20):
        q = rng.uniform([-0.3, -2.0, -0.8], [1.8, 0.0, 0.5])
        new = np.array(riener_edrich_moments(*q, A.pe_terms, A.pe_const))
        ref = np.array(riener_edrich_moments(*q, A0.pe_terms, A0.pe_const))
        np.testing.assert_allclose(new, s.volume_factor * ref, rtol=1e-12, atol=1e-9)


def test_body_fixed_contact_points_and_belt_attachments_scale(base, scaled):
    A, A0 = scaled.arrays, base.arrays
    k = H / H0
    np.testing.assert_array_equal(A.cp_seg, A0.cp_seg)
    np.testing.assert_allclose(A.cp_xy, k * A0.cp_xy, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(A.belt_attach, k * A0.belt_attach, rtol=1e-14)
    np.testing.assert_allclose(A.pelvis_xy, k * A0.pelvis_xy, rtol=1e-14)  # the optional pelvis contact's point
    # contact laws and belt materials are not the occupant's: unchanged
    for name in ("cp_k", "cp_c", "foot_law", "belt_strain_at_ref", "belt_ref_force"):
        np.testing.assert_array_equal(getattr(A, name), getattr(A0, name))
    assert A.mu == A0.mu and A.v_friction == A0.v_friction


def test_seat_moves_to_the_scaled_place_relative_to_the_hip(base, scaled):
    """Seat-pan and seat-back lines are the k-scaled images of the reference lines about the hip,
    so a body point scaled by k is exactly as deep in them (times k); the belt anchors move with
    the seat; angles and the cushion length are unchanged."""
    k = H / H0
    s = occupant_scaling(base, H, M)
    B = seat_bight(base.params["vehicle"])
    np.testing.assert_allclose(s.seat_offset_m, (k - 1.0) * B, rtol=1e-14)
    np.testing.assert_allclose(seat_bight(scaled.params["vehicle"]), k * B, rtol=1e-12)
    A, A0 = scaled.arrays, base.arrays

    def depth(surf, p):
        t = surf[2:4] - surf[0:2]
        t /= np.hypot(*t)
        return (p - surf[0:2]) @ np.array([-t[1], t[0]])

    for i in (2, 3):  # seat pan, seat back
        for p in (np.array([0.1, -0.2]), np.array([-0.2, 0.3])):
            assert depth(A.surfaces[i], k * p) == pytest.approx(k * depth(A0.surfaces[i], p), abs=1e-13)
    v, v0 = scaled.params["vehicle"], base.params["vehicle"]
    assert v["seat_pan"]["front_end_x_m"] - v["seat_pan"]["rear_end_x_m"] == pytest.approx(v0["seat_pan"]["front_end_x_m"] - v0["seat_pan"]["rear_end_x_m"])
    for key in ("lap_xy_m", "shoulder_xy_m"):
        np.testing.assert_allclose(np.array(v["belt_anchors"][key]) - v0["belt_anchors"][key], s.seat_offset_m, atol=1e-15)
    for block, key in (("seat_pan", "angle_deg"), ("seat_back", "angle_from_vertical_deg"), ("toepan", "angle_deg")):
        assert v[block][key] == v0[block][key]
    assert v["design_posture"] == v0["design_posture"]  # same joint angles (no hip lift to scale)


def test_seat_track_keeps_the_forefoot_clearance_and_the_footwell_moves_rigidly(base, scaled):
    s = occupant_scaling(base, H, M)
    assert forefoot_clearance(scaled) == pytest.approx(forefoot_clearance(base), abs=1e-12)
    assert s.seat_track_m > 0.0  # a smaller occupant moves the seat forward
    A, A0 = scaled.arrays, base.arrays
    shift = np.array(s.footwell_shift_m)
    np.testing.assert_allclose(shift, np.array(s.seat_offset_m) - [s.seat_track_m, 0.0], atol=1e-15)
    for i in (0, 1):  # toepan and floorpan: the same surfaces, translated
        np.testing.assert_allclose(A.surfaces[i, 0:2] - A0.surfaces[i, 0:2], shift, atol=1e-12)
        np.testing.assert_allclose(A.surfaces[i, 2:4] - A0.surfaces[i, 2:4], shift, atol=1e-12)
    # in the car's frame (footwell fixed) the seat moved by the track travel along x only
    for i in (2, 3):
        np.testing.assert_allclose(A.surfaces[i] - A0.surfaces[i] - np.tile(shift, 2), [s.seat_track_m, 0.0] * 2, atol=1e-12)


def test_forefoot_clearance_is_the_output_of_the_state_derivative(scaled):
    """The Python clearance equals the compiled output forefoot_gap_r_m at rest."""
    from footwell.numerics.rhs import OUT, outputs_along
    from footwell.simulation import Scenario, design_state, make_inputs

    x0 = design_state(scaled)
    out = outputs_along(np.array([0.0]), x0[None, :], scaled.arrays, make_inputs(scaled, Scenario(activations=None), x0))
    assert out[0, OUT["forefoot_gap_r_m"]] == pytest.approx(forefoot_clearance(scaled), abs=1e-12)


def test_forefoot_clearance_by_hand(base):
    A = base.arrays
    q = design_posture_q(base.params["vehicle"])
    theta, _, origin, _ = frames(q, np.zeros(9), A.joint_offset)
    i = np.flatnonzero(A.cp_region == 1)[-1]  # toe tip: the deepest point of the straight sole
    p = np.array(point_world(3, A.cp_xy[i, 0], A.cp_xy[i, 1], theta, origin))
    a = math.radians(base.value("vehicle.toepan.angle_deg"))
    n = np.array([-math.sin(a), math.cos(a)])
    assert forefoot_clearance(base) == pytest.approx((p - base.value("vehicle.toepan.reference_point_xy_m")) @ n, abs=1e-12)


def test_the_50th_male_preset_is_exactly_the_default_model(base):
    m50 = occupant_model(base, "male_50")
    assert m50 is base  # nothing to override
    assert m50.provenance() == base.provenance()
    again = scale_occupant(base, 1.75, 76.6)
    for name, a, b in zip(base.arrays._fields, base.arrays, again.arrays):
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), name
        else:
            assert a == b, name
    # and every override the scaling would make is bit-identical to the loaded value
    s = occupant_scaling(base, 1.75, 76.6)
    for name, value in s.overrides.items():
        assert value == base.value(name) or list(value) == list(base.value(name)), name


def test_presets_and_provenance(base):
    assert set(OCCUPANTS) == {"female_05", "male_50", "male_95"}
    assert (OCCUPANTS["female_05"].stature_m, OCCUPANTS["female_05"].mass_kg) == (1.501, 49.0)
    assert (OCCUPANTS["male_50"].stature_m, OCCUPANTS["male_50"].mass_kg) == (1.75, 76.6)
    assert (OCCUPANTS["male_95"].stature_m, OCCUPANTS["male_95"].mass_kg) == (1.88, 101.2)
    for name in ("female_05", "male_95"):
        m = occupant_model(base, name)
        o = OCCUPANTS[name]
        prov = m.provenance()["overrides"]
        assert prov["body.body.height_m"] == o.stature_m and prov["body.body.mass_kg"] == o.mass_kg
        assert "vehicle.toepan.reference_point_xy_m" in prov and "muscles.soleus.fmax_N" in prov
        assert m.sha256 == base.sha256  # same files
    assert occupant_scaling(base, 1.88, 101.2).seat_track_m < 0.0  # a larger occupant moves the seat back


def test_scaling_a_scaled_model_composes(base):
    direct = scale_occupant(base, 1.88, 101.2)
    via = scale_occupant(scale_occupant(base, 1.62, 58.0), 1.88, 101.2)
    for name in ("seg_mass", "seg_inertia", "mus_fmax", "mus_lceopt", "mus_ma", "cp_xy", "surfaces", "belt_anchor", "pe_const"):
        np.testing.assert_allclose(getattr(via.arrays, name), getattr(direct.arrays, name), rtol=1e-12, atol=1e-12, err_msg=name)


@pytest.mark.parametrize(
    "stature, mass, key, text",
    [
        (1.2, 60.0, "stature_m", "out of range"),
        (175.0, 76.6, "stature_m", "centimetres"),
        (2.2, 90.0, "stature_m", "out of range"),
        (1.75, 30.0, "mass_kg", "out of range"),
        (1.75, 160.0, "mass_kg", "out of range"),
        (float("nan"), 70.0, "stature_m", "not a finite number"),
        ("1.75", 70.0, "stature_m", "not a finite number"),
        (True, 70.0, "stature_m", "not a finite number"),
        (1.35, 95.0, "mass_kg", "body-mass index"),
        (2.05, 50.0, "mass_kg", "body-mass index"),
    ],
)
def test_input_errors(base, stature, mass, key, text):
    with pytest.raises(FootwellInputError) as exc:
        scale_occupant(base, stature, mass)
    p = exc.value.problems
    assert any(q.key == key and text in q.message for q in p), [str(q) for q in p]


def test_both_inputs_wrong_reports_both(base):
    with pytest.raises(FootwellInputError) as exc:
        scale_occupant(base, 3.0, 500.0)
    assert {q.key for q in exc.value.problems} == {"stature_m", "mass_kg"}


def test_unknown_preset_suggests(base):
    with pytest.raises(FootwellInputError, match="female_05"):
        occupant_model(base, "female_5")


def test_extremes_of_the_range_make_valid_models(base):
    for h, m in ((1.30, 35.0), (2.10, 150.0)):
        sm = scale_occupant(base, h, m)
        assert np.all(np.isfinite(sm.arrays.seg_inertia))
        assert forefoot_clearance(sm) == pytest.approx(forefoot_clearance(base), abs=1e-12)
