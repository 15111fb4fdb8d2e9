"""The plain-NumPy reference derivative (benchmarks/baseline_numpy.py) and the compiled one agree."""

import sys
from pathlib import Path

import numpy as np
import pytest

from footwell.numerics.rhs import derivative
from footwell.physics.vehicle_pulse import analytic_pulse
from footwell.simulation import Scenario, design_state, make_inputs

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from baseline_numpy import derivative_numpy  # noqa: E402


@pytest.mark.parametrize("muscles", [None, {"vasti": 0.3, "gastrocnemius": 0.5, "soleus": 0.2, "hamstrings": 0.1}])
def test_numpy_baseline_gives_the_same_derivative(model, rng, muscles):
    A = model.arrays
    pulse = analytic_pulse("half_sine", 0.1, delta_v_m_per_s=10.0)
    x0 = design_state(model)
    inp = make_inputs(model, Scenario(activations=muscles, initial_state=x0, pulse=pulse, impact_time_s=0.0), x0)
    worst = 0.0
    for _ in range(40):
        x = x0.copy()
        x[:9] += rng.normal(0.0, [0.02, 0.02] + [0.05] * 7)
        x[9:18] = rng.normal(0.0, 1.0, 9)
        x[18:] += rng.normal(0.0, 0.05, 6)
        t = rng.uniform(-0.01, 0.2)
        ours = derivative(t, x, A, inp)
        ref = derivative_numpy(t, x, A, inp)
        scale = np.maximum(np.abs(ref), 1.0)
        worst = max(worst, float(np.max(np.abs(ours - ref) / scale)))
    assert worst < 1e-9, worst
