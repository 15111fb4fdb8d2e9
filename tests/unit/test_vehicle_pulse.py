"""Crash pulses: shapes, speed change, exact double integration, and the interior following it."""

import math

import numpy as np
import pytest

from footwell.physics.vehicle_pulse import KMH, SHAPES, analytic_pulse, nominal_delta_v_per_peak, vehicle_motion


@pytest.mark.parametrize("shape", SHAPES)
def test_speed_change_by_delta_v_and_by_peak(shape):
    p = analytic_pulse(shape, 0.1, delta_v_m_per_s=35 * KMH)
    assert p.delta_v_m_per_s == pytest.approx(35 * KMH, rel=1e-12)
    assert p.duration_s == pytest.approx(0.1)
    assert np.all(p.accel_m_per_s2 <= 0.0)  # frontal deceleration is negative (SAE J211)
    q = analytic_pulse(shape, 0.1, peak_m_per_s2=300.0)
    assert q.peak_deceleration_m_per_s2 == pytest.approx(300.0)
    # Varat & Husher closed forms, to the accuracy of the 0.1 ms sampling
    assert q.delta_v_m_per_s == pytest.approx(300.0 * nominal_delta_v_per_peak(shape, 0.1), rel=2e-3)


def test_half_sine_integrals_match_closed_form():
    A, T = 150.0, 0.1
    p = analytic_pulse("half_sine", T, peak_m_per_s2=A, dt_s=1e-5)
    t = p.time_s
    v = -(A * T / math.pi) * (1 - np.cos(math.pi * t / T))
    d = -(A * T / math.pi) * (t - (T / math.pi) * np.sin(math.pi * t / T))
    np.testing.assert_allclose(p.velocity_m_per_s(), v, atol=1e-7)
    np.testing.assert_allclose(p.displacement_m(), d, atol=1e-9)
    assert p.time_of_peak_s == pytest.approx(T / 2, abs=1e-5)


def test_vehicle_motion_interpolates_exactly_and_coasts_after():
    p = analytic_pulse("triangle", 0.08, delta_v_m_per_s=10.0)
    a, v, d = p.accel_m_per_s2, p.velocity_m_per_s(), p.displacement_m()
    t0 = 0.064
    assert vehicle_motion(0.0, t0, p.dt_s, a, v, d) == (0.0, 0.0, 0.0)
    for k in (0, 1, 123, 400, len(a) - 2):
        dd, vv, aa = vehicle_motion(t0 + k * p.dt_s, t0, p.dt_s, a, v, d)
        assert (dd, vv, aa) == pytest.approx((d[k], v[k], a[k]), abs=1e-12)
    # between samples the pieces are consistent: d' = v and v' = a
    t, h = t0 + 0.0301234, 1e-7
    d1, v1, a1 = vehicle_motion(t + h, t0, p.dt_s, a, v, d)
    d0, v0, a0 = vehicle_motion(t - h, t0, p.dt_s, a, v, d)
    dm, vm, am = vehicle_motion(t, t0, p.dt_s, a, v, d)
    assert (d1 - d0) / (2 * h) == pytest.approx(vm, rel=1e-7)
    assert (v1 - v0) / (2 * h) == pytest.approx(am, rel=1e-6)
    # after the pulse: constant final velocity
    d_end, v_end, a_end = vehicle_motion(t0 + 0.2, t0, p.dt_s, a, v, d)
    assert a_end == 0.0 and v_end == pytest.approx(-10.0)
    assert d_end == pytest.approx(d[-1] + v[-1] * (0.2 - 0.08))


def test_scaling_and_bad_pulses():
    p = analytic_pulse("haversine", 0.1, delta_v_m_per_s=8.0)
    assert p.scaled_to_delta_v(12.0).delta_v_m_per_s == pytest.approx(12.0)
    with pytest.raises(ValueError):
        analytic_pulse("sawtooth", 0.1, delta_v_m_per_s=1.0)
    with pytest.raises(ValueError):
        analytic_pulse("half_sine", 0.1)
    from footwell.physics.vehicle_pulse import Pulse

    with pytest.raises(ValueError):
        Pulse(1e-4, np.array([0.0, np.nan, 1.0]))
