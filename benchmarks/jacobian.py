"""Cost of the analytic Jacobian (footwell.numerics.jacobian) against one state-derivative
evaluation and the integrators' 25-evaluation finite-difference Jacobian:
`python benchmarks/jacobian.py [repeats]`.

States: the braking optimum's end state (car at rest, foot on the toepan) and the MN crash at
its peak load (t = 0.114 s). Fastest and median of several timed loops after a warm-up; the
ratios use the fastest (the machine's other load only ever adds time). Nothing asserts a time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import time_stats  # noqa: E402
from footwell.experiments.crash import crash_scenarios  # noqa: E402
from footwell.experiments.run_scenario import braking_optimum  # noqa: E402
from footwell.model.model import load_model  # noqa: E402
from footwell.numerics.integrators import _jacobian_fd  # noqa: E402
from footwell.numerics.jacobian import jacobian_of_evaluated, new_jacobian_workspace  # noqa: E402
from footwell.numerics.rhs import evaluate, new_workspace  # noqa: E402
from footwell.simulation import Scenario, make_inputs, simulate  # noqa: E402


@numba.njit
def loop_eval(n, t, x, A, inp):
    dx = np.empty(24)
    out = np.empty(1)
    ws = new_workspace()
    s = 0.0
    for _ in range(n):
        evaluate(t, x, A, inp, ws, dx, out)
        s += dx[10]
    return s


@numba.njit
def loop_jac(n, t, x, A, inp):
    dx = np.empty(24)
    J = np.empty((24, 24))
    ws = new_workspace()
    jws = new_jacobian_workspace()
    s = 0.0
    for _ in range(n):
        # what jacobian.jacobian does (a Python function since the kernels are joined by pointers)
        evaluate(t, x, A, inp, ws, dx, jws.out1)
        jacobian_of_evaluated(t, x, A, inp, ws, jws, dx, J)
        s += J[10, 3]
    return s


@numba.njit
def loop_fd(n, t, x, A, inp, atol):
    f0 = np.empty(24)
    J = np.empty((24, 24))
    ytmp = np.empty(24)
    ftmp = np.empty(24)
    out = np.empty(1)
    ws = new_workspace()
    s = 0.0
    for _ in range(n):
        # what the integrators pay: f0 is at hand there, the FD Jacobian costs 24 evaluations
        evaluate(t, x, A, inp, ws, f0, out)
        _jacobian_fd(t, x, f0, A, inp, ws, J, ytmp, ftmp, atol)
        s += J[10, 3]
    return s


def loaded_points(A, inp, t, x):
    from footwell.numerics.rhs import OUT, outputs_along

    out = outputs_along(np.array([t]), x[None, :], A, inp)[0]
    return {r: round(float(out[OUT[f"{r}_Fn_N"]]), 1) for r in ("rearfoot_r", "forefoot_r", "seat_pan_r", "seat_back")}


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    model = load_model()
    A = model.arrays
    opt = braking_optimum(model)
    x_brake = np.array(opt.evaluation.end_state, float)
    sc_brake = Scenario(activations=dict(opt.activations), initial_state=x_brake)
    sc_mn = crash_scenarios(model, x_brake, opt.activations)["MN"]
    r = simulate(model, sc_mn)
    k = int(np.argmin(np.abs(r.t - 0.114)))
    cases = {
        "braking end state (t = 0)": (make_inputs(model, sc_brake, x_brake), 0.0, x_brake),
        f"MN crash, t = {r.t[k]:.3f} s": (make_inputs(model, sc_mn, sc_mn.initial_state), float(r.t[k]), r.x[k].copy()),
    }
    atol = np.full(24, 1e-8)
    n = 20000
    for name, (inp, t, x) in cases.items():
        te = time_stats(lambda: loop_eval(n, t, x, A, inp), repeats)
        tj = time_stats(lambda: loop_jac(n, t, x, A, inp), repeats)
        tf = time_stats(lambda: loop_fd(n // 10, t, x, A, inp, atol), repeats)
        e, j, f = te[1] / n * 1e6, tj[1] / n * 1e6, tf[1] / (n // 10) * 1e6
        print(f"{name}: normal forces (N) {loaded_points(A, inp, t, x)}")
        print(f"  evaluate             {e:6.2f} us (median {te[0] / n * 1e6:.2f})")
        print(f"  jacobian (analytic)  {j:6.2f} us (median {tj[0] / n * 1e6:.2f}) = {j / e:5.2f} evaluations")
        print(f"  f0 + _jacobian_fd    {f:6.2f} us (median {tf[0] / (n // 10) * 1e6:.2f}) = {f / e:5.2f} evaluations;"
              f" analytic {f / j:4.1f}x faster")

if __name__ == "__main__":
    main()
