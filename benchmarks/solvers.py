"""Why these solvers: `python benchmarks/solvers.py`.

Runs the static-braking simulation and the NM, MN and MX crashes with each compiled method
(auto = BS3/ROS34PW2 switched by stiffness, the default; bs32; dopri5; ros34pw2) at the default
tolerances, and prints wall time (median of 3), evaluations, steps and, for the crashes, the
largest change of a peak against a reference run at 100x tighter tolerances. Then counts
DOPRI5's steps on the MN crash at three tolerances (stability- or accuracy-limited?), splits
auto's evaluations between its two methods (and ROS34PW2's finite-difference Jacobians), and
prints the largest eigenvalues of the state derivative's Jacobian during the MN crash.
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
from footwell.numerics.rhs import derivative  # noqa: E402
from footwell.numerics import integrators as integ  # noqa: E402
from footwell.simulation import METHODS, STATE_BOUNDS, Scenario, design_state, make_inputs, simulate  # noqa: E402


def crash_peaks(r):
    return np.array([r.peak(k, 0.064, 0.164)[0] for k in PEAK_SERIES])


def auto_split(model, sc, t0, t1, y0, solver):
    """Run auto's two methods phase by phase as auto_switching does and total their evaluations.
    ROS34PW2 spends 4 evaluations per accepted and 3 per rejected step; the rest are its
    finite-difference Jacobians."""
    inp = make_inputs(model, sc, sc.initial_state)
    t_out = np.array([t1])
    x_out = np.zeros((1, 24))
    atol = np.full(24, solver.atol)
    y, t, h, explicit = y0.copy(), t0, 0.0, True
    y_end, h_end = np.empty(24), np.empty(1)
    tot = {"BS3": np.zeros(3, int), "ROS34PW2": np.zeros(3, int)}
    iout = 0
    while True:
        args = (t, y, t1, t_out[iout:], model.arrays, inp, solver.rtol, atol, h, solver.max_step_s, 10**7, STATE_BOUNDS, x_out[iout:])
        if explicit:
            res = integ.bs32(*args, True, y_end, h_end)
        else:
            res = integ.ros34pw2(*args, solver.jacobian_reuse, True, y_end, h_end)
        tot["BS3" if explicit else "ROS34PW2"] += np.array(res[4:7])
        iout += res[1]
        if res[0] != integ.SWITCH:
            break
        t, y, h, explicit = res[2], y_end.copy(), h_end[0], not explicit
    f, a, r = tot["ROS34PW2"]
    return tot, int(f - 4 * a - 3 * r)


def main():
    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    a = np.array(list(opt.activations.values()))
    x0 = design_state(model)
    print("static braking, 4 s (rtol 1e-6):")
    for method in METHODS:
        solver = replace(BRAKING_SOLVER, method=method, pre_impact_method=method)
        ms = 1000 * median_time(lambda: simulate_braking(model, a, x0, BrakingTargets(), solver), 3)
        r = simulate(model, Scenario(activations=opt.activations, initial_state=x0, pulse=None, end_time_s=4.0,
                                     solver=replace(solver, output_interval_s=0.5)))
        st = r.stats
        print(f"  {method:9s} {ms:7.1f} ms, {st['nfev']:6d} evaluations, {st['n_accepted']:6d} accepted and {st['n_rejected']:5d} rejected steps")
    scen = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    print(f"crashes, 0-0.3 s (rtol {CRASH_SOLVER.rtol:g}; peak change against 100x tighter DOPRI5):")
    for name in ("NM", "MN", "MX"):
        ref = crash_peaks(simulate(model, replace(scen[name], solver=replace(CRASH_SOLVER.tightened(100), method="dopri5", pre_impact_method="dopri5"))))
        for method in METHODS:
            s = replace(scen[name], solver=replace(CRASH_SOLVER, method=method, pre_impact_method=method if method != "bs32" else "ros34pw2"))
            ms = 1000 * median_time(lambda: simulate(model, s), 3)
            r = simulate(model, s)
            change = np.max(np.abs(crash_peaks(r) - ref) / np.maximum(np.abs(ref), 1.0))
            st = r.stats
            print(f"  {name} {method:9s} {ms:7.1f} ms, {st['nfev']:6d} evaluations, {st['n_accepted']:6d} accepted and {st['n_rejected']:5d} "
                  f"rejected steps, peak change {change:.1e}")
    print("DOPRI5 steps on the MN crash at three tolerances:")
    for rt in (1e-4, 1e-5, 1e-6):
        r = simulate(model, replace(scen["MN"], solver=replace(CRASH_SOLVER, method="dopri5", pre_impact_method="dopri5", rtol=rt, atol=rt * 1e-2)))
        print(f"  rtol {rt:g}: {r.stats['n_accepted']} accepted steps")
    print("auto's evaluations by method (crash phase from the impact state; braking from the design posture):")
    for label, sc, t0, t1, y0, solver in (
        ("braking", Scenario(activations=opt.activations, initial_state=x0, pulse=None, end_time_s=4.0), 0.0, 4.0, x0, BRAKING_SOLVER),
        ("MN crash", scen["MN"], 0.064, 0.3, None, CRASH_SOLVER), ("MX crash", scen["MX"], 0.064, 0.3, None, CRASH_SOLVER)):
        if y0 is None:
            r = simulate(model, sc)
            y0 = r.x[int(np.argmin(np.abs(r.t - t0)))]
        tot, fd = auto_split(model, sc, t0, t1, y0, solver)
        total = int(tot["BS3"][0] + tot["ROS34PW2"][0])
        print(f"  {label:9s}: {total} evaluations; BS3 {tot['BS3'][0]} ({tot['BS3'][1]} accepted, {tot['BS3'][2]} rejected steps), "
              f"ROS34PW2 {tot['ROS34PW2'][0]} ({tot['ROS34PW2'][1]} accepted, {tot['ROS34PW2'][2]} rejected), "
              f"of them finite-difference Jacobians {fd} ({100 * fd / total:.0f} %)")
    print("largest eigenvalues of the Jacobian during the MN crash:")
    r = simulate(model, scen["MN"])
    inp = make_inputs(model, scen["MN"], scen["MN"].initial_state)
    names = ("x", "y", "HAT", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
    for t in (0.03, 0.10, 0.13, 0.20):
        i = int(np.argmin(np.abs(r.t - t)))
        x = r.x[i]
        f0 = derivative(r.t[i], x, model.arrays, inp)
        J = np.zeros((24, 24))
        for j in range(24):
            xp = x.copy()
            h = 1e-7 * max(1.0, abs(x[j]))
            xp[j] += h
            J[:, j] = (derivative(r.t[i], xp, model.arrays, inp) - f0) / h
        w, V = np.linalg.eig(J)
        k = int(np.argmax(np.abs(w)))
        print(f"  t = {r.t[i]:.3f} s: {w[k].real:10.0f} {w[k].imag:+.0f}j s^-1, mostly in {names[int(np.argmax(np.abs(V[9:18, k])))]}")


if __name__ == "__main__":
    main()
