"""scipy's implicit methods on the crashes, as a yardstick for footwell's BDF: `python benchmarks/scipy_methods.py [NM MN MX]`.

Integrates each crash (from the default braking optimum, in two phases split at the impact as
footwell does) with ``scipy.integrate.solve_ivp``'s BDF and Radau (order 5 implicit Runge-Kutta),
the compiled state derivative and the analytic Jacobian, at the crash's own atol vector and
maximal step, at its rtol and at 1e-5, and prints their evaluations (nfev: Radau counts each of
its three stages), Jacobians and LU factorisations beside footwell's own count, and the largest
difference of the end state's positions and velocities from footwell's run. A diagnostic: it
asks whether another method family would take fewer evaluations than footwell's BDF here.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.integrate import solve_ivp

from footwell.experiments.braking import BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.numerics.jacobian import jacobian, new_jacobian_workspace
from footwell.numerics.rhs import derivative, new_workspace
from footwell.simulation import make_inputs, simulate


def main(argv=None) -> int:
    runs = (argv if argv is not None else sys.argv[1:]) or ["MN", "MX"]
    model = load_model()
    m = model.arrays
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    for name, sc in crash_scenarios(model, o.evaluation.end_state, o.activations).items():
        if name not in runs:
            continue
        r = simulate(model, sc)
        x0 = sc.initial_state
        inp = make_inputs(model, sc, x0)
        ws, jws = new_workspace(), new_jacobian_workspace()

        def f(t, x):
            return derivative(t, np.ascontiguousarray(x), m, inp)

        def jac(t, x):
            J = np.zeros((x.size, x.size))
            jacobian(t, np.ascontiguousarray(x), m, inp, ws, jws, np.empty(x.size), J)
            return J

        opts = sc.solver
        print(f"{name}: footwell's BDF {r.stats['nfev']} evaluations (rtol {opts.rtol:g})")
        for method in ("BDF", "Radau"):
            for rtol in (opts.rtol, 1e-5):
                n = {"nfev": 0, "njev": 0, "nlu": 0}
                y = x0
                for a, b in ((0.0, sc.impact_time_s), (sc.impact_time_s, sc.end_time_s)):
                    s = solve_ivp(f, (a, b), y, method=method, rtol=rtol, atol=opts.atol_vector(), max_step=opts.max_step_s, jac=jac, t_eval=[b])
                    if not s.success:
                        print(f"  scipy {method} rtol {rtol:g}: {s.message}")
                        break
                    y = s.y[:, -1]
                    for k in n:
                        n[k] += getattr(s, k)
                else:
                    d = float(np.max(np.abs(y[:18] - r.x[-1, :18])))
                    print(f"  scipy {method:5s} rtol {rtol:g}: {n['nfev']} evaluations, {n['njev']} Jacobians, {n['nlu']} factorisations; "
                          f"end positions and velocities within {d:.1e} of footwell's")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
