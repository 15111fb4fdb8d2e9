"""How loose the crash tolerance may be: `python benchmarks/tolerance_scan.py`.

For the default model and the two toepan variants (40 and 50 deg, at about their braking optima
from docs/reproduction.md), runs the 4 s braking at the default and at 100x tighter braking
tolerances, then the three crashes at crash rtol 3e-6, 5e-6 and 1e-5 (atol = rtol / 100) and
at 100x tighter, and prints the largest relative change of a crash peak. The reproduction's
convergence bound is 1 %.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking
from footwell.experiments.crash import CRASH_SOLVER, PEAK_SERIES, crash_scenarios
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import design_state, simulate

CASES = (
    ("default", {}, {"vasti": 0.288, "soleus": 0.183}),
    ("toepan 40 deg", {"vehicle.toepan.angle_deg": 40.0}, {"hamstrings": 0.033, "vasti": 0.266, "soleus": 0.222}),
    ("toepan 50 deg", {"vehicle.toepan.angle_deg": 50.0}, {"vasti": 0.315, "soleus": 0.168}),
)


def peaks(model, scenario):
    r = simulate(model, scenario)
    return np.array([r.peak(k, 0.064, 0.164)[0] for k in PEAK_SERIES])


def main():
    for label, overrides, act in CASES:
        model = load_model(overrides=overrides)
        a = np.array([act.get(n, 0.0) for n in MUSCLE_NAMES])
        end = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER).end_state
        end_tight = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER.tightened(100)).end_state
        for rtol in (3e-6, 5e-6, 1e-5):
            solver = replace(CRASH_SOLVER, rtol=rtol, atol=rtol / 100)
            sc = crash_scenarios(model, end, act, solver=solver)
            sc_tight = crash_scenarios(model, end_tight, act, solver=solver.tightened(100))
            worst = 0.0
            for name in ("NM", "MN", "MX"):
                p, q = peaks(model, sc[name]), peaks(model, sc_tight[name])
                worst = max(worst, float(np.max(np.abs(p - q) / np.maximum(np.abs(q), 1.0))))
            print(f"{label:14s} crash rtol {rtol:g}: largest peak change against 100x tighter {worst:.1e}")


if __name__ == "__main__":
    main()
