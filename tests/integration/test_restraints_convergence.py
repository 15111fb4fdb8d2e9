"""Convergence with the restraint options on (issue 13): every crash-phase peak, every
whole-run peak (the late phase the options act on) and the late-phase clearances move by less
than 1e-3 (relative; 1e-5 m for the clearances) when the braking and crash tolerances are
tightened 100x, for each option alone and all together (the pattern of test_reproduction.py)."""

import numpy as np
import pytest

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking
from footwell.experiments.crash import CRASH_SOLVER, PEAK_SERIES, crash_peaks, crash_scenarios, default_pulse, late_phase, run_crashes
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import design_state

OPTIONS = ("belt_damping", "pretensioner", "load_limiter", "pelvis_back_contact")
CASES = {name: {f"restraints.{name}.enabled": True} for name in OPTIONS}
CASES["all"] = {f"restraints.{name}.enabled": True for name in OPTIONS}


@pytest.fixture(scope="module")
def braking_states(model):
    from footwell.experiments.run_scenario import braking_optimum

    act = braking_optimum(model).activations
    a = np.array([act[m] for m in MUSCLE_NAMES])
    # braking does not see the belt options, and the pelvis point never touches in braking
    return act, {f: simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER.tightened(f)).end_state for f in (1.0, 100.0)}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_peaks_converge_with_restraint_options(model, braking_states, case):
    act, x_b = braking_states
    m = model.with_overrides(CASES[case])
    pulse = default_pulse(m)
    got = {}
    for f in (1.0, 100.0):
        res = run_crashes(m, crash_scenarios(m, x_b[f], act, pulse=pulse, solver=CRASH_SOLVER.tightened(f)))
        assert all(r.success for r in res.values())
        got[f] = {n: (crash_peaks(r, pulse.crash_phase_duration_s), late_phase(m, r)) for n, r in res.items()}
    worst = 0.0
    for n in ("NM", "MN", "MX"):
        (cp1, lp1), (cp2, lp2) = got[1.0][n], got[100.0][n]
        for k in PEAK_SERIES:
            if n == "NM" and k == "F_AT_N":
                continue
            for a, b in ((cp1.peaks[k], cp2.peaks[k]), (cp1.peaks_whole_run[k], cp2.peaks_whole_run[k])):
                rel = abs(a - b) / abs(b)
                worst = max(worst, rel)
                assert rel < 1e-3, (case, n, k, a, b)
        for k in ("max_penetration_seat_m", "min_pelvis_back_gap_m", "min_hip_back_gap_m", "hat_rebound_m"):
            assert abs(lp1[k] - lp2[k]) < 1e-5, (case, n, k, lp1[k], lp2[k])
        assert lp1["pelvis_through_seat_back"] == lp2["pelvis_through_seat_back"]
    print(f"\n{case}: worst relative change of a peak with 100x tighter tolerances: {worst:.2e}")
