"""Solver failures and non-physical runs end with a status, the time and the variable that went
bad, and keep their partial series."""

import numpy as np
import pytest

from footwell.physics.vehicle_pulse import G0, analytic_pulse
from footwell.simulation import Scenario, SolverOptions, simulate


def test_500g_pulse_is_reported_not_raised(model):
    pulse = analytic_pulse("half_sine", 0.1, peak_m_per_s2=500 * G0)
    r = simulate(model, Scenario(name="500g", activations={"vasti": 0.3}, pulse=pulse, end_time_s=0.3))
    assert r.status == "failed" and not r.success
    assert r.failure_time_s is not None and 0.064 < r.failure_time_s < 0.3
    assert r.failure_variable is not None
    assert f"{r.failure_time_s:.6f}" in r.message
    assert r.t.size > 10 and r.t[-1] <= r.failure_time_s + 1e-3  # partial series kept
    assert np.all(np.isfinite(r.outputs["F_RF_N"]))


def test_contact_stiffness_times_1e9_ends_cleanly(model):
    """Far beyond what the parameter files allow, so the arrays are changed directly."""
    import copy

    m = copy.copy(model)
    fl = model.arrays.foot_law.copy()
    fl[0] *= 1e9
    object.__setattr__(m, "arrays", model.arrays._replace(foot_law=fl))
    pulse = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0)
    r = simulate(m, Scenario(name="stiff", activations={"vasti": 0.2}, pulse=pulse, impact_time_s=0.0, end_time_s=0.05,
                             solver=SolverOptions(max_steps=20000)))
    if r.success:
        assert all(np.all(np.isfinite(v)) for v in r.outputs.values())
    else:
        assert r.failure_time_s is not None and "at t =" in r.message
        assert r.stats["code"] in (1, 2, 3, 4, 5)


def test_nan_in_the_initial_state_is_reported(model):
    from footwell.simulation import design_state

    x = design_state(model)
    x[4] = np.nan
    r = simulate(model, Scenario(activations=None, initial_state=x, end_time_s=0.01))
    assert r.status == "failed" and "derivative failed" in r.message


def test_penetration_bound_stops_the_run(model):
    m = model.with_overrides({"contact.penetration_limits.foot_m": 0.001})
    pulse = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0)
    r = simulate(m, Scenario(activations={"vasti": 0.3}, pulse=pulse, end_time_s=0.2))
    assert r.status == "failed" and r.failure_variable == "max_penetration_foot_m"
    assert "physical bound" in r.message and r.t[-1] == pytest.approx(r.failure_time_s)
