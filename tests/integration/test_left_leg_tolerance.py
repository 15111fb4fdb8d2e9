"""SolverOptions.atol_velocity_left_leg (not in the paper, off by default): 30x the crash
solver's velocity tolerance on the left leg's hip, knee and ankle angular velocities takes fewer
evaluations in the MN crash, and the braking (right) leg's peaks still agree with the defaults
run 100x tighter to the tolerance convergence bound of 1e-3. That is the trade-off
docs/performance.md describes: the left leg's own peaks are then the less accurate ones."""

from dataclasses import replace

import numpy as np

from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios
from footwell.experiments.run_scenario import braking_optimum
from footwell.simulation import simulate

RIGHT = ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N")


def test_a_looser_left_leg_saves_evaluations_and_keeps_the_braking_legs_peaks(model):
    opt = braking_optimum(model)
    end, acts = opt.evaluation.end_state, opt.activations
    runs = {}
    for label, solver in (("default", CRASH_SOLVER), ("tight", CRASH_SOLVER.tightened(100)),
                          ("loose left", replace(CRASH_SOLVER, atol_velocity_left_leg=30 * CRASH_SOLVER.atol_velocity))):
        r = simulate(model, crash_scenarios(model, end, acts, solver=solver)["MN"])
        assert r.success, r.message
        runs[label] = r
    assert runs["loose left"].solver["atol_velocity_left_leg"] == 30 * CRASH_SOLVER.atol_velocity
    assert runs["default"].solver["atol_velocity_left_leg"] is None
    assert runs["loose left"].stats["nfev"] < 0.95 * runs["default"].stats["nfev"]
    for k in RIGHT:
        ref = runs["tight"].peak(k, 0.064, 0.164)[0]
        got = runs["loose left"].peak(k, 0.064, 0.164)[0]
        assert abs(got - ref) <= 1e-3 * max(abs(ref), 1.0), (k, got, ref)
    assert not np.array_equal(runs["loose left"].x, runs["default"].x)
