"""Contact, friction and belt laws against their equations and the paper's constants."""

import math

import numpy as np
import pytest

from footwell.physics.contact_laws import belt_tension, foot_contact_wright1998, linear_spring_damper, smooth_coulomb_friction

PAPER_FOOT = dict(a=8839.0, b=1.066, c=376.8, d=0.4456, e=0.3896)


@pytest.fixture(scope="module")
def foot(model):
    fc = model.params["contact"]["foot_contact"]
    vreg = model.params["contact"]["foot_contact_regularisation"]["velocity_m_per_s"]
    return fc["a_N_per_m_b"], fc["b"], fc["c_N"], fc["d"], fc["e"], vreg


def test_paper_constants_are_loaded(model):
    c = model.params["contact"]
    fc = c["foot_contact"]
    assert (fc["a_N_per_m_b"], fc["b"], fc["c_N"], fc["d"], fc["e"]) == tuple(PAPER_FOOT.values())
    assert fc["points_per_foot"] == 22
    assert c["seat_pan_contact"]["points_per_thigh"] == 30
    assert (c["seat_pan_contact"]["stiffness_N_per_m"], c["seat_pan_contact"]["damping_N_s_per_m"]) == (657.12, 57.92)
    assert (c["seat_back_contact"]["stiffness_N_per_m"], c["seat_back_contact"]["damping_N_s_per_m"]) == (19715.0, 1737.5)
    assert c["friction"]["coefficient"] == 1.0
    assert c["belts"]["lap"]["elongation_at_reference_force"] == 0.15
    assert c["belts"]["shoulder"]["elongation_at_reference_force"] == 1.0
    assert c["belts"]["lap"]["reference_force_N"] == c["belts"]["shoulder"]["reference_force_N"] == 11120.0


def test_seat_constants_are_2cm_under_body_weight_and_critically_damped(model):
    w = 76.6 * 9.81
    assert 60 * 657.12 * 0.02 == pytest.approx(w, rel=0.05)
    assert 2 * 19715.0 * 0.02 == pytest.approx(w, rel=0.05)
    assert 2 * math.sqrt(657.12 * 76.6 / 60) == pytest.approx(57.92, rel=1e-3)
    assert 2 * math.sqrt(19715.0 * 76.6 / 2) == pytest.approx(1737.5, rel=1e-3)


def test_foot_contact_zero_when_apart(foot):
    for p in (0.0, -1e-9, -0.1):
        for pd in (-2.0, 0.0, 3.0):
            assert foot_contact_wright1998(p, pd, *foot) == 0.0


def test_foot_contact_equation_one(foot):
    a, b, c, d, e, vreg = foot
    for p in (1e-4, 0.005, 0.02, 0.06):
        assert foot_contact_wright1998(p, 0.0, *foot) == pytest.approx(a * p**b, rel=1e-14)
        for pd in (7 * vreg, 0.05, 0.5, 3.0):
            exact = a * p**b + c * p**d * pd**e
            assert foot_contact_wright1998(p, pd, *foot) == pytest.approx(exact, rel=0.01)
        for pd in (0.2, 1.0):
            exact = max(0.0, a * p**b - c * p**d * pd**e)
            assert foot_contact_wright1998(p, -pd, *foot) == pytest.approx(exact, rel=0.01, abs=1e-9)


def test_foot_contact_never_pulls_and_is_continuous_in_velocity(foot):
    a, b, c, d, e, vreg = foot
    ps = np.linspace(1e-5, 0.05, 40)
    vs = np.linspace(-10.0, 10.0, 4001)
    fine = np.linspace(-20 * vreg, 20 * vreg, 4001)
    for p in ps:
        f = np.array([foot_contact_wright1998(p, v, *foot) for v in vs])
        assert f.min() >= 0.0
        assert np.all(np.diff(f) >= -1e-12)  # monotone non-decreasing in pdot
        # continuous: near pdot = 0 the slope is bounded by the regularised value c p^d v^(e-1)
        g = np.array([foot_contact_wright1998(p, v, *foot) for v in fine])
        slope = np.max(np.abs(np.diff(g) / np.diff(fine)))
        assert slope <= 1.001 * c * p**d * vreg ** (e - 1.0)


def test_linear_spring_damper():
    k, c = 657.12, 57.92
    assert linear_spring_damper(0.0, 1.0, k, c) == 0.0
    assert linear_spring_damper(-0.01, 1.0, k, c) == 0.0
    assert linear_spring_damper(0.02, 0.0, k, c) == pytest.approx(k * 0.02)
    assert linear_spring_damper(0.02, 0.1, k, c) == pytest.approx(k * 0.02 + c * 0.1)
    assert linear_spring_damper(0.02, -1.0, k, c) == 0.0  # fast unloading: no pull


def test_smooth_coulomb_friction():
    mu, v0 = 1.0, 0.01
    assert smooth_coulomb_friction(100.0, 0.0, mu, v0) == 0.0
    for v in (-3.0, -0.05, 0.001, 0.2, 5.0):
        f = smooth_coulomb_friction(100.0, v, mu, v0)
        assert np.sign(f) == -np.sign(v)
        assert abs(f) < mu * 100.0
        assert f == pytest.approx(-mu * 100.0 * v / math.sqrt(v * v + v0 * v0), rel=1e-14)
    assert abs(smooth_coulomb_friction(100.0, 8 * v0, mu, v0)) > 0.99 * 100.0
    assert smooth_coulomb_friction(0.0, 1.0, mu, v0) == 0.0


def test_belt_is_tension_only_with_the_paper_stiffness():
    L0 = 0.6
    k_lap = 11120.0 / (0.15 * L0)
    assert belt_tension(L0 * 1.15, L0, k_lap) == pytest.approx(11120.0)
    assert belt_tension(L0, L0, k_lap) == 0.0
    assert belt_tension(0.9 * L0, L0, k_lap) == 0.0
    k_sh = 11120.0 / (1.0 * L0)
    assert belt_tension(2 * L0, L0, k_sh) == pytest.approx(11120.0)
