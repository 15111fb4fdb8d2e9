"""BDF's work on the default braking simulation and the three crashes, each in one piece from
t = 0 (no restart at the impact): `python benchmarks/bdf_counts.py`.

Prints, per run, the evaluations, accepted and rejected steps, and BDF's counters: Jacobians,
Newton iterations, factorisations of W and Newton failures. Counts do not depend on the
machine's speed, so they compare two versions exactly (run it with PYTHONPATH=<other checkout>/src
for the other).
"""

import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.numerics import integrators as integ
from footwell.simulation import STATE_BOUNDS, Scenario, design_state, make_inputs


def counts(model, sc, solver, t_end):
    x0 = sc.initial_state
    inp = make_inputs(model, sc, x0)
    c = np.zeros(4)
    r = integ.bdf(0.0, x0, t_end, np.array([t_end]), model.arrays, inp, solver.rtol, solver.atol_vector(), 0.0, solver.max_step_s,
                  10**7, STATE_BOUNDS, np.zeros((1, x0.size)), c, np.zeros((0, 3)), solver.newton_tol)
    return r[4], r[5], r[6], c


def main():
    model = load_model()
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    a = np.array(list(o.activations.values()))
    runs = {"braking 4 s": (Scenario(name="braking", activations=dict(zip(MUSCLE_NAMES, a)), initial_state=design_state(model), pulse=None),
                            BRAKING_SOLVER, BrakingTargets().duration_s)}
    for name, sc in crash_scenarios(model, o.evaluation.end_state, o.activations).items():
        runs[f"{name} crash"] = (sc, sc.solver, sc.end_time_s)
    print(f"{'run':12s} {'evaluations':>11s} {'accepted':>9s} {'rejected':>9s} {'Jacobians':>9s} {'Newton it.':>10s} {'factorisations':>14s} {'Newton fail.':>12s}")
    for name, (sc, solver, t_end) in runs.items():
        nfev, nacc, nrej, c = counts(model, sc, solver, t_end)
        print(f"{name:12s} {nfev:11d} {nacc:9d} {nrej:9d} {int(c[0]):9d} {int(c[1]):10d} {int(c[2]):14d} {int(c[3]):12d}")


if __name__ == "__main__":
    main()
