"""Why these solvers: `python benchmarks/solvers.py`.

Compares DOPRI5 and ROS34PW2 on the static-braking simulation and on the MN and MX crashes,
counts DOPRI5's steps at three tolerances (stability- or accuracy-limited?), and prints the
largest eigenvalues of the state derivative's Jacobian during the MN crash.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from timing import median_time  # noqa: E402
from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient, simulate_braking
from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.numerics.rhs import derivative
from footwell.simulation import design_state, make_inputs, simulate




def main():
    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    a = np.array(list(opt.activations.values()))
    x0 = design_state(model)
    print("static braking, 4 s:")
    for solver in (BRAKING_SOLVER, replace(BRAKING_SOLVER, method="dopri5", max_step_s=0.01)):
        ms = 1000 * median_time(lambda: simulate_braking(model, a, x0, BrakingTargets(), solver), 3)
        sc = crash_scenarios(model, x0, opt.activations)["MN"]
        r = simulate(model, replace(sc, pulse=None, end_time_s=4.0, solver=replace(solver, output_interval_s=0.05)))
        print(f"  {solver.method:9s} rtol {solver.rtol:g}: {ms:7.1f} ms, {r.stats['n_accepted']} accepted and {r.stats['n_rejected']} rejected steps, {r.stats['nfev']} evaluations")
    sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    print("crashes, 0-0.3 s:")
    for name in ("MN", "MX"):
        for solver in (CRASH_SOLVER, replace(CRASH_SOLVER, method="ros34pw2", jacobian_reuse=30)):
            s = replace(sc[name], solver=solver)
            ms = 1000 * median_time(lambda: simulate(model, s), 3)
            r = simulate(model, s)
            print(f"  {name} {solver.method:9s}: {ms:7.1f} ms, {r.stats['n_accepted']} accepted and {r.stats['n_rejected']} rejected steps, {r.stats['nfev']} evaluations")
    print("DOPRI5 steps on the MN crash at three tolerances:")
    for rt in (1e-4, 1e-5, 1e-6):
        r = simulate(model, replace(sc["MN"], solver=replace(CRASH_SOLVER, rtol=rt, atol=rt * 1e-2)))
        print(f"  rtol {rt:g}: {r.stats['n_accepted']} accepted steps")
    print("largest eigenvalues of the Jacobian during the MN crash:")
    r = simulate(model, sc["MN"])
    inp = make_inputs(model, sc["MN"], sc["MN"].initial_state)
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
