"""Why these solvers: `python benchmarks/solvers.py`.

Runs the 4 s static-braking simulation and the NM, MN and MX crashes with every compiled method
(bdf, the default; auto = BS3/ROS34PW2 switched by stiffness; bs32; dopri5; ros34pw2), each
at the same tolerances as
the defaults (braking rtol 3e-6; crash rtol 1e-5, atol 1e-7, velocities 1e-5), and prints wall
time (median of 5), evaluations, Jacobians, accepted and rejected steps, and for the crashes the
largest relative change of a peak against a reference 1000x tighter (BDF). Jacobians: BDF
counts them; for ROS34PW2 (and auto's implicit phases) they follow from its evaluations, 4 per
accepted and 3 per rejected step plus 2 per Jacobian (the Jacobian, counted as one, and the
time derivative). Then the physical floor of the default crash: evaluations times the cost of
one evaluation, against the whole run.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import median_time  # noqa: E402
from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient, simulate_braking  # noqa: E402
from footwell.experiments.crash import CRASH_SOLVER, PEAK_SERIES, crash_scenarios  # noqa: E402
from footwell.experiments.reproduce import GRADIENT_START  # noqa: E402
from footwell.model.model import load_model  # noqa: E402
from footwell.numerics import integrators as integ  # noqa: E402
from footwell.simulation import METHODS, STATE_BOUNDS, Scenario, design_state, make_inputs, simulate  # noqa: E402


def crash_peaks(r):
    return np.array([r.peak(k, 0.064, 0.164)[0] for k in PEAK_SERIES])


def jacobians(method, model, sc, solver):
    """Jacobians of one run: counted by BDF, derived for ROS34PW2 (see the module docstring)."""
    x0 = sc.initial_state
    inp = make_inputs(model, sc, x0)
    t_end = sc.end_time_s
    t_imp = sc.impact_time_s if sc.pulse is not None else None
    atol = solver.atol_vector()
    total = 0
    phases = [(0.0, t_imp), (t_imp, t_end)] if t_imp is not None else [(0.0, t_end)]
    y = x0.copy()
    for ta, tb in phases:
        t_out = np.array([tb])
        x_out = np.zeros((1, 24))
        args = (ta, y, tb, t_out, model.arrays, inp, solver.rtol, atol, 0.0, solver.max_step_s, 10**7, STATE_BOUNDS, x_out)
        if method == "bdf":
            c = np.zeros(4)
            integ.bdf(*args, c, np.zeros((0, 3)), solver.newton_tol)
            total += int(c[0])
        elif method == "ros34pw2":
            res = integ.ros34pw2(*args, solver.jacobian_reuse, False, np.empty(24), np.empty(1))
            total += int(round((res[4] - 1 - 4 * res[5] - 3 * res[6]) / 2))
        else:
            return None
        y = x_out[0].copy()
    return total


def main():
    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    a = np.array(list(opt.activations.values()))
    x0 = design_state(model)
    print(f"static braking, 4 s (rtol {BRAKING_SOLVER.rtol:g}):")
    for method in METHODS:
        solver = replace(BRAKING_SOLVER, method=method, pre_impact_method=method)
        ms = 1000 * median_time(lambda: simulate_braking(model, a, x0, BrakingTargets(), solver), 5)
        sc = Scenario(activations=opt.activations, initial_state=x0, pulse=None, end_time_s=4.0, solver=replace(solver, output_interval_s=0.5))
        r = simulate(model, sc)
        st = r.stats
        nj = jacobians(method, model, sc, solver)
        print(f"  {method:10s} {ms:7.1f} ms, {st['nfev']:6d} evaluations, {'-' if nj is None else nj:>5} Jacobians, {st['n_accepted']:6d} accepted "
              f"and {st['n_rejected']:5d} rejected steps")
    scen = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    print(f"crashes, 0-0.3 s (rtol {CRASH_SOLVER.rtol:g}; peak change against 1000x tighter BDF):")
    for name in ("NM", "MN", "MX"):
        ref = crash_peaks(simulate(model, replace(scen[name], solver=CRASH_SOLVER.tightened(1000))))
        for method in METHODS:
            solver = replace(CRASH_SOLVER, method=method, pre_impact_method=method if method != "bs32" else "bdf")
            s = replace(scen[name], solver=solver)
            ms = 1000 * median_time(lambda: simulate(model, s), 5)
            r = simulate(model, s)
            change = np.max(np.abs(crash_peaks(r) - ref) / np.maximum(np.abs(ref), 1.0))
            st = r.stats
            nj = jacobians(method, model, s, solver)
            print(f"  {name} {method:10s} {ms:7.1f} ms, {st['nfev']:6d} evaluations, {'-' if nj is None else nj:>4} Jacobians, {st['n_accepted']:6d} "
                  f"accepted and {st['n_rejected']:5d} rejected steps, peak change {change:.1e}")
    # the floor: evaluations x cost of one evaluation, against the whole MN run
    from run import rhs_loop

    sc = scen["MN"]
    r = simulate(model, sc)
    i = int(np.argmin(np.abs(r.t - 0.114)))
    loop = rhs_loop()
    inp = make_inputs(model, sc, sc.initial_state)
    n = 20000
    us = 1e6 * median_time(lambda: loop(n, float(r.t[i]), r.x[i].copy(), model.arrays, inp), 5) / n
    whole = 1000 * median_time(lambda: simulate(model, sc), 5)
    floor = r.stats["nfev"] * us / 1000 + r.t.size * us / 1000 / 2
    print(f"MN crash floor: {r.stats['nfev']} evaluations x {us:.2f} us = {r.stats['nfev'] * us / 1000:.1f} ms integrating, "
          f"+ {r.t.size} output samples x {us:.2f} us / 2 threads = {r.t.size * us / 2000:.1f} ms; the whole run {whole:.1f} ms, "
          f"so {100 * (1 - floor / whole):.0f} % of the time is outside the state derivative")


if __name__ == "__main__":
    main()
