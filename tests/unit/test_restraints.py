"""The restraint options of issue 13 (belt damping, pretensioner, load limiter, pelvis contact on
the seat back) against their equations (docs/model.md, section 5), their parameters, and the
promise that with every option off nothing changes."""

import math

import numpy as np
import pytest

from footwell.errors import FootwellInputError
from footwell.experiments.crash import default_pulse
from footwell.model.assembly import LAW_LINEAR, REGIONS
from footwell.numerics.contact_loads import contact_loads_grouped, contact_loads_per_point
from footwell.numerics.rhs import NOUT, OUT, derivative, outputs_along
from footwell.physics.contact_laws import belt_force, belt_tension, pretensioner_pull_in
from footwell.physics.intrusion import NPOSE, surface_poses
from footwell.physics.skeleton_gait2d import frames, point_world
from footwell.simulation import Scenario, belt_rest_lengths, belt_stiffness, design_state, make_inputs

from tests.unit.test_contact_loads import loads

ALL_ON = {f"restraints.{b}.enabled": True for b in ("belt_damping", "pretensioner", "load_limiter", "pelvis_back_contact")}


# ---------------------------------------------------------------------------------- the laws


def test_belt_force_equation():
    k, c, flim = 28000.0, 250.0, 4000.0
    # slack: nothing, whatever the rate and options
    for damped in (False, True):
        for limited in (False, True):
            assert belt_force(0.0, 5.0, k, c, flim, damped, limited) == 0.0
            assert belt_force(-0.01, 5.0, k, c, flim, damped, limited) == 0.0
    # neither option: the paper's spring
    for s in (1e-4, 0.05, 0.3):
        assert belt_force(s, 3.0, k, c, flim, False, False) == k * s == pytest.approx(belt_tension(1.0 + s, 1.0, k), rel=1e-10)
    # damping: k s + c sdot, clamped at 0 while it unloads faster than the spring relaxes
    assert belt_force(0.05, 2.0, k, c, flim, True, False) == pytest.approx(k * 0.05 + c * 2.0, rel=1e-15)
    assert belt_force(0.05, -2.0, k, c, flim, True, False) == pytest.approx(k * 0.05 - c * 2.0, rel=1e-15)
    assert belt_force(0.01, -2.0, k, c, flim, True, False) == 0.0  # 280 - 500 < 0: the belt goes limp
    # the limiter: min(F, F_lim), elastic (the same on the way up and down)
    assert belt_force(0.2, 0.0, k, c, flim, False, True) == flim  # k s = 5600 N
    assert belt_force(0.2, -3.0, k, c, flim, False, True) == flim
    assert belt_force(0.1, 0.0, k, c, flim, False, True) == pytest.approx(k * 0.1)  # 2800 N, below the cap
    assert belt_force(0.2, 0.0, k, c, math.inf, False, True) == pytest.approx(k * 0.2)
    assert belt_force(0.2, 0.0, k, c, flim, True, True) == flim
    assert belt_force(0.13, -2.0, k, c, flim, True, True) == pytest.approx(k * 0.13 - c * 2.0)  # 3140 N, below the cap


def test_pretensioner_pull_in_is_a_c1_smoothstep():
    t_fire, dur, pull = 0.076, 0.01, 0.05
    assert pretensioner_pull_in(0.0, t_fire, dur, pull) == (0.0, 0.0)
    assert pretensioner_pull_in(t_fire, t_fire, dur, pull) == (0.0, 0.0)
    assert pretensioner_pull_in(t_fire + dur, t_fire, dur, pull) == pytest.approx((pull, 0.0), abs=1e-12)
    assert pretensioner_pull_in(0.3, t_fire, dur, pull) == (pull, 0.0)  # the retractor locks
    for u, s in ((0.25, 0.15625), (0.5, 0.5), (0.75, 0.84375)):
        d, r = pretensioner_pull_in(t_fire + u * dur, t_fire, dur, pull)
        assert d == pytest.approx(pull * s, rel=1e-12)
        assert r == pytest.approx(6.0 * pull * u * (1.0 - u) / dur, rel=1e-12)
    # the rate is the derivative of the shortening, and both are continuous at the ends
    for t in np.linspace(t_fire - 0.002, t_fire + dur + 0.002, 41):
        h = 1e-7
        num = (pretensioner_pull_in(t + h, t_fire, dur, pull)[0] - pretensioner_pull_in(t - h, t_fire, dur, pull)[0]) / (2 * h)
        assert pretensioner_pull_in(t, t_fire, dur, pull)[1] == pytest.approx(num, rel=1e-5, abs=1e-6)
    eps = 1e-9
    for te in (t_fire, t_fire + dur):
        lo, hi = pretensioner_pull_in(te - eps, t_fire, dur, pull), pretensioner_pull_in(te + eps, t_fire, dur, pull)
        assert abs(lo[0] - hi[0]) < 1e-9 and abs(lo[1] - hi[1]) < 1e-4
    # the mean rate over the stroke is pull / duration, the peak 1.5 times that
    assert pretensioner_pull_in(t_fire + 0.5 * dur, t_fire, dur, pull)[1] == pytest.approx(1.5 * pull / dur)


# ------------------------------------------------------------------------------- parameters


def test_shipped_restraints_file_is_all_off_and_cited(model):
    R = model.params["restraints"]
    assert {b: R[b]["enabled"] for b in R} == {"belt_damping": False, "pretensioner": False, "load_limiter": False, "pelvis_back_contact": False}
    for block in R.values():
        assert block["source"].strip() and block.get("assumption", "x").strip()
    assert R["load_limiter"]["shoulder_force_N"] == 4000.0  # Foret-Bruno et al. 2001
    inp = make_inputs(model, Scenario(pulse=default_pulse(model)), design_state(model))
    assert not (inp.belt_damping_on or inp.pretension_on or inp.limiter_on)
    assert inp.belt_force_limit is None  # all off: a type, compiled without the options' code
    assert not np.any(model.arrays.cp_region == REGIONS.index("seat_back_pelvis"))


def test_restraint_inputs_follow_their_equations(model):
    m = model.with_overrides({**ALL_ON, "restraints.load_limiter.lap_limited": True, "restraints.load_limiter.lap_force_N": 7000.0,
                              "restraints.pretensioner.lap_pull_in_m": 0.01})
    x0 = design_state(m)
    sc = Scenario(pulse=default_pulse(m), impact_time_s=0.05)
    inp = make_inputs(m, sc, x0)
    rest = belt_rest_lengths(m, x0)
    k = belt_stiffness(m, rest)
    assert k == pytest.approx([11120.0 / (0.15 * rest[0]), 11120.0 / rest[1]])
    m_hat = 0.678 * 76.6
    assert inp.belt_damping == pytest.approx(2.0 * 0.10 * np.sqrt(k * m_hat), rel=1e-12)
    assert inp.pretension_t_fire == pytest.approx(0.05 + 0.012)
    assert inp.pretension_duration == 0.010
    assert list(inp.pretension_pull_in) == [0.01, 0.05]
    assert list(inp.belt_force_limit) == [7000.0, 4000.0]
    lap_free = make_inputs(model.with_overrides({"restraints.load_limiter.enabled": True}), sc, x0)
    assert lap_free.belt_force_limit[0] == math.inf and lap_free.belt_force_limit[1] == 4000.0


def test_a_pull_in_longer_than_the_belt_is_an_input_error(model):
    m = model.with_overrides({"restraints.pretensioner.enabled": True, "restraints.pretensioner.shoulder_pull_in_m": 0.3,
                              "contact.belts.shoulder.slack_m": -0.2})
    with pytest.raises(FootwellInputError, match="shoulder_pull_in_m.*not shorter than"):
        make_inputs(m, Scenario(pulse=default_pulse(m)), design_state(m))


@pytest.mark.parametrize("name, value, expect", [
    ("restraints.belt_damping.damping_ratio", -0.1, "out of range"),
    ("restraints.pretensioner.duration_s", 0.0, "out of range"),
    ("restraints.load_limiter.shoulder_force_N", "4 kN", "not a number"),
    ("restraints.pelvis_back_contact.enabled", 1, "not true or false"),
    ("restraints.pretensioner.pull_in_m", 0.1, "Did you mean"),
])
def test_bad_restraint_parameters_are_refused_by_name(model, name, value, expect):
    with pytest.raises(FootwellInputError, match=expect):
        model.with_overrides({name: value})


def test_restraints_file_problems_are_reported_with_lines(tmp_path):
    from footwell.model.model import default_file, load_model

    text = default_file("restraints").read_text()
    text = text.replace("damping_ratio = 0.10", "damping_ratio = 5.0").replace("shoulder_force_N = 4000.0", "shoulder_forse_N = 4000.0")
    bad = tmp_path / "restraints_footwell.toml"
    bad.write_text(text)
    with pytest.raises(FootwellInputError) as exc:
        load_model(files={"restraints": bad})
    msgs = [str(p) for p in exc.value.problems]
    assert any("belt_damping.damping_ratio" in s and "<= 2" in s and f"{bad}:" in s for s in msgs), msgs
    assert any("shoulder_forse_N" in s and "Did you mean 'shoulder_force_N'" in s for s in msgs), msgs
    assert any("missing key" in s and "shoulder_force_N" in s for s in msgs), msgs


# ---------------------------------------------------------------------- the state derivative


def hand_belt_tensions(m, inp, t, x):
    """Belt tensions from an independent transcription of the options' equations (numpy frames)."""
    A = m.arrays
    theta, omega, origin, _ = frames(x[:9], x[9:18], A.joint_offset)
    h = 1e-7  # the attachment's velocity by differencing its position along qd
    vd = 0.0  # the car has not moved yet
    out = []
    for b in range(2):
        px, py = point_world(0, A.belt_attach[b, 0], A.belt_attach[b, 1], theta, origin)
        th2, _, or2, _ = frames(x[:9] + h * x[9:18], x[9:18], A.joint_offset)
        qx, qy = point_world(0, A.belt_attach[b, 0], A.belt_attach[b, 1], th2, or2)
        vx, vy = (qx - px) / h, (qy - py) / h
        L = math.hypot(A.belt_anchor[b, 0] + vd - px, A.belt_anchor[b, 1] - py)
        Ldot = ((A.belt_anchor[b, 0] + vd - px) * (0.0 - vx) + (A.belt_anchor[b, 1] - py) * (-vy)) / L
        u = min(max((t - inp.pretension_t_fire) / inp.pretension_duration, 0.0), 1.0)
        pull = inp.pretension_pull_in[b] * (3 * u**2 - 2 * u**3)
        pull_rate = inp.pretension_pull_in[b] * 6 * u * (1 - u) / inp.pretension_duration
        k = A.belt_ref_force[b] / (A.belt_strain_at_ref[b] * inp.belt_rest[b])
        s = L - (inp.belt_rest[b] - pull)
        f = 0.0 if s <= 0 else min(max(k * s + inp.belt_damping[b] * (Ldot + pull_rate), 0.0), inp.belt_force_limit[b])
        out.append(f)
    return np.array(out)


def test_belt_tensions_with_every_option_match_an_independent_transcription(model, rng):
    """Car at rest (no displacement: the pulse starts after t), body pushed forward into the belts."""
    m = model.with_overrides({**ALL_ON, "restraints.pretensioner.lap_pull_in_m": 0.004, "restraints.load_limiter.lap_limited": True,
                              "restraints.load_limiter.lap_force_N": 3000.0})
    x0 = design_state(m)
    pulse = default_pulse(m)
    inp = make_inputs(m, Scenario(pulse=pulse, impact_time_s=0.5), x0)
    inp = inp._replace(pretension_t_fire=0.0)  # fire at t = 0, long before the car moves
    kinds = set()
    for _ in range(60):
        x = x0.copy()
        x[0] += rng.uniform(-0.01, 0.05)
        x[2] += rng.uniform(-0.3, 0.05)
        x[9:18] = rng.uniform(-1.0, 1.0, 9)
        t = rng.uniform(-0.002, 0.015)
        out = outputs_along(np.array([t]), x[None, :], m.arrays, inp)[0]
        f = np.array([out[OUT["F_lap_belt_N"]], out[OUT["F_shoulder_belt_N"]]])
        np.testing.assert_allclose(f, hand_belt_tensions(m, inp, t, x), rtol=2e-5, atol=0.05)
        for b in range(2):
            kinds.add("slack" if f[b] == 0 else "capped" if f[b] == inp.belt_force_limit[b] else "loaded")
        u = (t - inp.pretension_t_fire) / inp.pretension_duration
        shortening = min(max(u, 0.0), 1.0)
        assert out[OUT["belt_rest_length_shoulder_m"]] == pytest.approx(inp.belt_rest[1] - 0.05 * shortening**2 * (3 - 2 * shortening))
    assert kinds == {"slack", "capped", "loaded"}


def test_pelvis_point_is_a_seat_back_point_of_its_own_region(model):
    A0 = model.arrays
    m = model.with_overrides({"restraints.pelvis_back_contact.enabled": True})
    A = m.arrays
    n0 = A0.cp_seg.size
    assert A.cp_seg.size == n0 + 1
    np.testing.assert_array_equal(A.cp_xy[:n0], A0.cp_xy)  # the paper's points unchanged, in order
    i = n0
    assert A.cp_seg[i] == 0 and A.cp_law[i] == LAW_LINEAR and A.cp_region[i] == REGIONS.index("seat_back_pelvis")
    assert (A.cp_surf_lo[i], A.cp_surf_hi[i]) == (3, 4)  # the seat back only
    assert (A.cp_k[i], A.cp_c[i]) == (19715.0, 1737.5)  # the paper's seat-back law
    assert list(A.cp_xy[i]) == [-0.08, 0.0] == list(A.pelvis_xy)
    assert A.cp_groups[-1].tolist() == [n0, n0 + 1, 3, 4]


def pelvis_states(model, rng, n):
    """States with the HAT pushed back into the seat back, trunk pitched forward (as in the rebound)."""
    x0 = design_state(model)
    xs = np.repeat(x0[None, :], n, axis=0)
    xs[:, 0] -= rng.uniform(0.0, 0.12, n)
    xs[:, 2] -= rng.uniform(0.0, 0.9, n)
    xs[:, 9:18] = rng.uniform(-2.0, 2.0, (n, 9))
    return xs


def test_pelvis_contact_loads_and_gap(model, rng):
    """Grouped sum = per-point reference with the pelvis point; its force is the seat-back law at
    its own penetration; the pelvis_back_gap_m output is its signed distance from the seat back."""
    m = model.with_overrides({"restraints.pelvis_back_contact.enabled": True})
    A = m.arrays
    S = A.surfaces[3]
    u = (S[2:] - S[:2]) / np.linalg.norm(S[2:] - S[:2])
    nrm = np.array([-u[1], u[0]])
    inp = make_inputs(m, Scenario(), design_state(m))
    r = REGIONS.index("seat_back_pelvis")
    pose = np.empty((A.surfaces.shape[0], NPOSE))
    surface_poses(0.0, A, inp, 0.0, 0.0, pose)  # the car at rest, no intrusion
    loaded = 0
    for x in pelvis_states(m, rng, 80):
        f_ref, mo_ref, reg_ref, pen_ref = loads(contact_loads_per_point, A, x, pose)
        f_grp, mo_grp, reg_grp, pen_grp = loads(contact_loads_grouped, A, x, pose)
        np.testing.assert_allclose(f_grp, f_ref, rtol=0, atol=1e-9 * (1 + np.abs(f_ref).max()))
        np.testing.assert_allclose(reg_grp, reg_ref, rtol=0, atol=1e-9 * (1 + np.abs(f_ref).max()))
        theta, omega, origin, _ = frames(x[:9], x[9:18], A.joint_offset)
        px, py = point_world(0, -0.08, 0.0, theta, origin)
        gap = (np.array([px, py]) - S[:2]) @ nrm
        out = outputs_along(np.array([0.0]), x[None, :], A, inp)[0]
        assert out[OUT["pelvis_back_gap_m"]] == pytest.approx(gap, abs=1e-12)
        # penetration rate from the point's velocity (differenced)
        h = 1e-7
        th2, _, or2, _ = frames(x[:9] + h * x[9:18], x[9:18], A.joint_offset)
        qx, qy = point_world(0, -0.08, 0.0, th2, or2)
        pdot = -((np.array([qx, qy]) - np.array([px, py])) / h) @ nrm
        along = (np.array([px, py]) - S[:2]) @ u
        fn = max(19715.0 * -gap + 1737.5 * pdot, 0.0) if gap < 0 and 0 <= along <= np.linalg.norm(S[2:] - S[:2]) else 0.0
        assert reg_ref[3 * r + 2] == pytest.approx(fn, rel=1e-5, abs=1e-3)
        loaded += fn > 0
    assert loaded > 20
    # the paper's model has no such point, but reports its gap all the same
    out0 = outputs_along(np.array([0.0]), pelvis_states(model, rng, 1), model.arrays, make_inputs(model, Scenario(), design_state(model)))[0]
    assert out0[OUT["seat_back_pelvis_Fn_N"]] == 0.0 and out0[OUT["pelvis_back_gap_m"]] != 0.0


def test_options_off_compute_what_the_paper_model_computes(model, rng):
    """Switches off with other values set (coefficients, pull-in, limits) change no bit."""
    m = model.with_overrides({"restraints.belt_damping.damping_ratio": 0.5, "restraints.pretensioner.shoulder_pull_in_m": 0.1,
                              "restraints.load_limiter.shoulder_force_N": 100.0, "restraints.pelvis_back_contact.point_xy_m": [-0.2, 0.0]})
    x0 = design_state(m)
    sc = Scenario(activations={"vasti": 0.3}, pulse=default_pulse(m))
    inp_m, inp_0 = make_inputs(m, sc, x0), make_inputs(model, sc, x0)
    for _ in range(20):
        x = x0 + rng.normal(0.0, 0.02, 24)
        x[0] += 0.05
        t = rng.uniform(0.06, 0.2)
        assert np.array_equal(derivative(t, x, m.arrays, inp_m), derivative(t, x, model.arrays, inp_0))


def test_pelvis_point_does_not_touch_in_braking(model):
    """The pelvis point is placed clear of the seat back in every braking posture, so the braking
    steady state (and the optimum) is the same bit for bit with the contact on."""
    from footwell.experiments.braking import BrakingTargets, simulate_braking

    m = model.with_overrides({"restraints.pelvis_back_contact.enabled": True})
    a = np.array([0.0, 0.0, 0.0, 0.288, 0.0, 0.183])
    e0 = simulate_braking(model, a, design_state(model), BrakingTargets())
    e1 = simulate_braking(m, a, design_state(m), BrakingTargets())
    assert e0.ok and np.array_equal(e0.end_state, e1.end_state)
    out = outputs_along(np.array([4.0]), e1.end_state[None, :], m.arrays, make_inputs(m, Scenario(), e1.end_state))[0]
    assert 0.01 < out[OUT["pelvis_back_gap_m"]] < 0.03  # 15 mm clear
    assert NOUT == len(OUT)
