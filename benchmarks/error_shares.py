"""Which state variables hold the steps: `python benchmarks/error_shares.py [braking|NM|MN|MX] [--until T] [--windows T0 T1 ...]`.

Integrates the default braking simulation (or one crash, from the default braking optimum) with
scipy's BDF (solve_ivp), the compiled state derivative and the analytic Jacobian, at the run's
own tolerances, and records every error norm scipy's step computes. Prints per time window the
attempted steps, the rejected ones, each state variable's share of the summed squared scaled
errors (the largest five), and the variables that held the largest scaled error at the
rejections. scipy's steps are not footwell's BDF's (its Newton tolerance and step history
differ), but the solution and the error weights atol + rtol |y| are the same, so the variables
that hold the error test are too.

A diagnostic: it wraps ``norm`` in scipy's private module ``scipy.integrate._ivp.bdf`` (present
in scipy 1.x), the function the step calls on its scaled error estimates.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import scipy.integrate._ivp.bdf as scipy_bdf
from scipy.integrate import solve_ivp

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.numerics.jacobian import jacobian, new_jacobian_workspace
from footwell.numerics.rhs import derivative, new_workspace
from footwell.simulation import STATE_NAMES, Scenario, design_state, make_inputs

BRAKING_WINDOWS_S = (0.0, 0.02, 0.05, 0.07, 0.1, 0.2, 0.5, 1.0, 4.0)
CRASH_WINDOWS_S = (0.0, 0.064, 0.1, 0.15, 0.2, 0.3)


def recorded_error_norms(model, scenario, solver, t_end):
    """(t, norm, |scaled vector|) of every norm scipy's BDF step computed, and the solve_ivp result."""
    m = model.arrays
    x0 = scenario.initial_state
    inp = make_inputs(model, scenario, x0)
    ws, jws = new_workspace(), new_jacobian_workspace()

    def jac(t, x):
        J = np.zeros((x.size, x.size))
        jacobian(t, np.ascontiguousarray(x), m, inp, ws, jws, np.empty(x.size), J)
        return J

    rec = []
    plain = scipy_bdf.norm

    def recording_norm(x, ord=None):
        v = plain(x)
        f = sys._getframe(1)
        if f.f_code.co_name == "_step_impl":
            rec.append((f.f_locals["self"].t, v, np.abs(np.asarray(x))))
        return v

    scipy_bdf.norm = recording_norm
    try:
        sol = solve_ivp(lambda t, x: derivative(t, np.ascontiguousarray(x), m, inp), (0.0, t_end), x0, method="BDF",
                        rtol=solver.rtol, atol=solver.atol_vector(), jac=jac, max_step=solver.max_step_s)
    finally:
        scipy_bdf.norm = plain
    return (np.array([r[0] for r in rec]), np.array([r[1] for r in rec]), np.array([r[2] for r in rec])), sol


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", nargs="?", default="braking", choices=("braking", "NM", "MN", "MX"))
    ap.add_argument("--until", type=float, default=None, help="end time (s); default the run's own")
    ap.add_argument("--windows", type=float, nargs="+", default=None, help="window edges (s) instead of the default ones")
    args = ap.parse_args(argv)
    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    if args.run == "braking":
        sc = Scenario(name="braking", activations=opt.activations, initial_state=design_state(model), pulse=None)
        solver, t_end, windows = BRAKING_SOLVER, BrakingTargets().duration_s, BRAKING_WINDOWS_S
    else:
        sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)[args.run]
        solver, t_end, windows = sc.solver, sc.end_time_s, CRASH_WINDOWS_S
    t_end = args.until or t_end
    windows = tuple(args.windows) if args.windows else windows
    (t, v, V), sol = recorded_error_norms(model, sc, solver, t_end)
    print(f"{args.run} to {t_end:g} s, scipy BDF at rtol {solver.rtol:g}: {sol.nfev} evaluations, {sol.njev} Jacobians, "
          f"{sol.nlu} factorisations; {sol.message}")
    for lo, hi in zip(windows[:-1], windows[1:]):
        if lo >= t_end:
            break
        w = (t >= lo) & (t < hi)
        if not w.any():
            continue
        rej = w & (v > 1.0)
        share = (V[w] ** 2).sum(0)
        share /= share.sum()
        held = np.bincount(np.argmax(V[rej], 1), minlength=len(STATE_NAMES)) if rej.any() else np.zeros(len(STATE_NAMES), int)
        print(f"{lo:6.4f}-{hi:6.4f} s: {int(w.sum()):5d} norms, {int(rej.sum()):4d} above 1 | shares: "
              + ", ".join(f"{STATE_NAMES[i]} {share[i]:.2f}" for i in np.argsort(-share)[:5]))
        if rej.any():
            print("      largest at the rejections: " + ", ".join(f"{STATE_NAMES[i]} {held[i]}" for i in np.argsort(-held)[:4] if held[i]))


if __name__ == "__main__":
    main()
