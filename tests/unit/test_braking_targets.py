"""The braking optimisation's constraint residuals (experiments/braking.py), against their
equations: (F_FF - 400 N)/400 N and (gap - 5 cm)/5 cm, and off the toepan the continuation
-1 - clearance/1 cm, continuous at contact, whose gradient leads the optimiser back."""

import math

import numpy as np
import pytest

from footwell.experiments.braking import BrakingEvaluation, BrakingTargets

T = BrakingTargets()


def ev(force, gap, ff_gap=math.nan):
    return BrakingEvaluation(np.zeros(6), np.zeros(24), force, gap, 0.0, 0.0, 0.0, True, True, "", ff_gap)


def test_residuals_on_the_toepan_are_the_normalised_errors():
    assert ev(400.0, 0.05, -0.002).residuals(T) == pytest.approx([0.0, 0.0])
    assert ev(500.0, 0.06, -0.003).residuals(T) == pytest.approx([0.25, 0.2])


def test_off_the_toepan_the_force_residual_continues_with_the_clearance():
    assert ev(0.0, 0.2, 0.02).residuals(T)[0] == pytest.approx(-3.0)
    assert ev(0.0, 0.2, 1e-9).residuals(T)[0] == pytest.approx(-1.0, abs=1e-6)  # continuous at contact
    assert ev(0.0, 0.2, 0.03).residuals(T)[0] < ev(0.0, 0.2, 0.01).residuals(T)[0]  # further off, worse
    assert ev(0.0, 0.2).residuals(T)[0] == -1.0  # no clearance known: the plain residual


def test_the_braking_state_reports_the_forefoot_clearance(model):
    from footwell.experiments.run_scenario import braking_optimum

    e = braking_optimum(model).evaluation
    assert e.forefoot_force_N == pytest.approx(400.0, abs=1.0) and e.forefoot_gap_m < 0.0  # pressing: negative clearance


def test_the_active_set_warm_start_finds_slsqps_optimum_in_a_few_simulations(model):
    """From the default optimum (vasti and soleus), the optimum of a slightly different interior
    by Newton on the two targets in the same two muscles, KKT-checked: the same activations as
    a cold SLSQP run to 2e-3, the targets met more tightly, in at most 13 simulations (Broyden
    updates instead of differences after the first step); from a neighbour with a third active
    muscle, the same optimum on its two most activated muscles; and no answer (None, so the
    caller runs SLSQP) when the neighbour has a single active muscle."""
    from footwell.experiments.braking import optimise_active_set, optimise_gradient
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.experiments.run_scenario import braking_optimum

    base = braking_optimum(model).activations
    m = model.with_overrides(INTERIOR)
    warm = optimise_active_set(m, T, base)
    cold = optimise_gradient(m, T, start=GRADIENT_START)
    assert warm is not None and warm.success and warm.evaluations <= 13
    for k in base:
        assert abs(warm.activations[k] - cold.activations[k]) < 2e-3, k
    assert abs(warm.evaluation.forefoot_force_N - 400.0) < 1e-2 and abs(warm.evaluation.heel_gap_m - 0.05) < 1e-6
    three = optimise_active_set(m, T, {**base, "glutei": 0.05})
    assert three is not None and three.activations == pytest.approx(warm.activations, abs=1e-9)
    assert optimise_active_set(m, T, {**base, "vasti": 0.0}) is None


INTERIOR = {"vehicle.toepan.angle_deg": 45.6, "vehicle.seat_pan.angle_deg": 12.7}


def test_the_warm_active_set_is_the_neighbours_two_or_its_two_most_activated_muscles():
    from footwell.experiments.braking import warm_active_set
    from footwell.model.schema import MUSCLE_NAMES

    z = dict.fromkeys(MUSCLE_NAMES, 0.0)
    V, S = MUSCLE_NAMES.index("vasti"), MUSCLE_NAMES.index("soleus")
    assert warm_active_set({**z, "vasti": 0.3, "soleus": 0.2}) == [V, S]
    assert warm_active_set({**z, "glutei": 0.09, "hamstrings": 0.08, "vasti": 0.28, "soleus": 0.22}) == [V, S]
    assert warm_active_set({**z, "glutei": 0.4, "vasti": 0.16, "soleus": 0.3}) == [MUSCLE_NAMES.index("glutei"), S]
    assert warm_active_set({**z, "vasti": 0.3, "soleus": 5e-5}) is None  # below 1e-4 counts as inactive
    assert warm_active_set({**z, "vasti": 0.2, "soleus": 0.2, "gastrocnemius": 0.2}) == [V, MUSCLE_NAMES.index("gastrocnemius")]  # ties: first


def test_the_active_set_newton_comes_back_to_the_toepan_from_a_start_that_lifts_the_foot_off(model):
    """Activations whose braking simulation ends with the forefoot off the toepan (no pedal
    force): the damped Newton steps on the clearance continuation bring it back and find the
    same optimum as from a pressing start."""
    from footwell.experiments.braking import optimise_active_set, simulate_braking
    from footwell.model.schema import MUSCLE_NAMES
    from footwell.simulation import design_state

    m = model.with_overrides(INTERIOR)
    z = dict.fromkeys(MUSCLE_NAMES, 0.0)
    lifted = {**z, "vasti": 0.33, "soleus": 0.15}
    assert simulate_braking(m, np.array(list(lifted.values())), design_state(m), T).forefoot_force_N == 0.0
    a = optimise_active_set(m, T, lifted)
    b = optimise_active_set(m, T, {**z, "vasti": 0.30, "soleus": 0.17})
    assert a is not None and b is not None and a.evaluations <= 18
    assert a.activations == pytest.approx(b.activations, abs=1e-5)


def test_the_active_set_warm_start_tries_further_neighbours(model):
    """A start from which Newton cannot reach the toepan: the same two muscles again from a
    further neighbour's values; an active set whose KKT check failed at a pressing foot is not
    tried again; the reasons are reported."""
    from footwell.experiments.braking import optimise_active_set
    from footwell.model.schema import MUSCLE_NAMES

    m = model.with_overrides(INTERIOR)
    z = dict.fromkeys(MUSCLE_NAMES, 0.0)
    stuck, good = {**z, "vasti": 0.32, "soleus": 0.16}, {**z, "vasti": 0.30, "soleus": 0.17}
    why: list = []
    assert optimise_active_set(m, T, stuck, reasons=why) is None and "no step reduces the residual" in why[0]
    why = []
    o = optimise_active_set(m, T, stuck, others=(good,), reasons=why)
    assert o is not None and o.success and "neighbour 2" in o.message and len(why) == 1
    assert o.activations == pytest.approx(optimise_active_set(m, T, good).activations, abs=1e-5)
    wrong = {**z, "vasti": 0.28, "gastrocnemius": 0.2}  # the optimum needs the soleus
    why = []
    assert optimise_active_set(m, T, wrong, others=({**wrong, "vasti": 0.27},), reasons=why) is None
    assert len(why) == 1 and "KKT: raising soleus pays" in why[0]


def test_the_warm_start_and_its_fallbacks_share_and_count_their_simulations(model):
    """study.solve_braking: when no active set works, SLSQP from the neighbour reuses the
    simulations already run at the same activations, and the record counts every distinct
    simulation of the problem, the failed attempt's included."""
    from footwell.experiments import braking
    from footwell.experiments.study import BrakingRecord, StudyBase, solve_braking
    from footwell.model.schema import MUSCLE_NAMES

    calls = []
    orig = braking.simulate_braking

    def counting(model, activations, *args, **kw):
        calls.append(tuple(activations))
        return orig(model, activations, *args, **kw)

    base = StudyBase(model, {}, {}, {}, {"forefoot_force_N": 400.0, "heel_gap_m": 0.05}, ("MN",), {}, {}, False)
    acts = {**dict.fromkeys(MUSCLE_NAMES, 0.0), "vasti": 0.28, "gastrocnemius": 0.2}
    warm = BrakingRecord("parent", acts, [], 400.0, 0.05, True, True, "", 0, None, None)
    braking.simulate_braking = counting
    try:
        rec = solve_braking(base, dict(INTERIOR), {}, "child", warm)
    finally:
        braking.simulate_braking = orig
    assert rec.success and rec.message.startswith("warm active set (vasti, gastrocnemius) failed: KKT")
    assert rec.evaluations == len(calls) and len(set(calls)) == len(calls)  # nothing simulated twice


def test_an_optimum_reports_the_activations_its_braking_simulation_ran_with(model):
    """Both routes report the activations their braking was simulated with (the iterate
    clipped and rounded to 12 decimals, the evaluator's key), not the optimiser's own last
    digits, which differ from one CPU or library build to another: the crashes start from that
    simulation's end state with those very activations, and simulating them again gives that
    end state bit for bit."""
    from footwell.experiments.braking import BRAKING_SOLVER, optimise_active_set, simulate_braking
    from footwell.experiments.run_scenario import braking_optimum
    from footwell.simulation import design_state

    cold = braking_optimum(model)
    warm = optimise_active_set(model.with_overrides(INTERIOR), T, cold.activations)
    assert warm is not None
    for o in (cold, warm):
        a = np.array(list(o.activations.values()))
        assert np.array_equal(a, o.evaluation.activations), o.route
        assert np.array_equal(a, np.round(a, 12)), o.route
    again = simulate_braking(model, np.array(list(cold.activations.values())), design_state(model), T, BRAKING_SOLVER)
    assert np.array_equal(again.end_state, cold.evaluation.end_state)


@pytest.mark.parametrize("warm_effort, warm_converged, cold_effort, cold_runs, kept", [
    (2.0, True, 0.55, True, "cold"),   # far above the chain's lowest (0.5): the cold start runs and wins
    (0.6, True, 0.55, False, "warm"),  # within 1.25 x 0.5 and converged: accepted as it is
    (2.0, True, 2.5, True, "warm"),    # the cold start runs but costs more: the warm answer stays
    (0.6, False, 0.55, True, "cold"),  # within 1.25 x but at SLSQP's iteration limit: checked too
])
def test_a_costly_answer_from_a_neighbour_is_checked_against_a_cold_start(model, monkeypatch, warm_effort, warm_converged, cold_effort,
                                                                          cold_runs, kept):
    """study.solve_braking: when SLSQP from the neighbour meets the targets at a sum of
    activations above EFFORT_CHECK_FACTOR times the lowest of the warm-start chain, or only at
    its iteration limit, a cold start runs as well and the lower sum is kept (the optimisers
    stubbed: only the rule is tested)."""
    from footwell.experiments import braking, study
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.model.schema import MUSCLE_NAMES

    def optimum(total, converged=True):
        a = np.zeros(6)
        a[MUSCLE_NAMES.index("vasti")], a[MUSCLE_NAMES.index("soleus")] = 0.6 * total, 0.4 * total
        e = BrakingEvaluation(a, np.zeros(24), 400.0, 0.05, 0.0, 0.0, 0.0, True, True, "steady")
        return braking.BrakingOptimum("gradient", braking.simulated_activations(e), e, 10, 0.0, True, f"stub {total}", converged=converged)

    starts = []

    def fake_gradient(model, targets, start=None, **kw):
        cold = np.array_equal(np.asarray(start), GRADIENT_START)
        starts.append("cold" if cold else "warm")
        return optimum(cold_effort) if cold else optimum(warm_effort, warm_converged)

    monkeypatch.setattr(braking, "optimise_active_set", lambda *a, **k: None)
    monkeypatch.setattr(braking, "optimise_gradient", fake_gradient)
    base = study.StudyBase(model, {}, {}, {}, {"forefoot_force_N": 400.0, "heel_gap_m": 0.05}, ("MN",), {}, {}, False)
    neighbour = {**dict.fromkeys(MUSCLE_NAMES, 0.0), "vasti": 0.35, "soleus": 0.25}  # effort 0.6
    ancestor = {**dict.fromkeys(MUSCLE_NAMES, 0.0), "vasti": 0.3, "soleus": 0.2}     # effort 0.5, the chain's lowest
    warm = study.BrakingRecord("parent", neighbour, [], 400.0, 0.05, True, True, "", 0, None, None)
    older = study.BrakingRecord("grandparent", ancestor, [], 400.0, 0.05, True, True, "", 0, None, None)
    rec = study.solve_braking(base, {}, {}, "child", warm, older)
    assert starts == (["warm", "cold"] if cold_runs else ["warm"])
    assert sum(rec.activations.values()) == pytest.approx(cold_effort if kept == "cold" else warm_effort)
    assert rec.warm_start_from == (None if kept == "cold" else "parent")
    if cold_runs:
        assert "a cold start too, " + ("kept" if kept == "cold" else "not kept") in rec.message, rec.message


def test_slsqp_says_whether_it_stopped_at_its_iteration_limit(model):
    """optimise_gradient's ``converged``: False when SLSQP ran out of iterations (its status 9),
    True when it converged or the stall rule stopped it."""
    from footwell.experiments.braking import optimise_gradient
    from footwell.experiments.reproduce import GRADIENT_START

    short = optimise_gradient(model, T, start=GRADIENT_START, max_iter=1)
    assert not short.converged and "Iteration limit" in short.message
    assert optimise_gradient(model, T, start=GRADIENT_START).converged
