"""What calling the state derivative through a function pointer costs: `python benchmarks/pointer_cost.py`.

Prints (1) the 4 s braking simulation's integration alone (``integrators.bdf``, one output row,
no output pass; fastest of 25), and (2) one state-derivative evaluation in a tight compiled
loop, called directly and through its pointer (numerics/kernel_pointers.py; fastest of 7 loops
of 20,000). Run with PYTHONPATH=<other checkout>/src for another version; (2) needs the pointers.
"""

import time

import numba
import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER
from footwell.model.model import load_model
from footwell.numerics import integrators as integ
from footwell.numerics.rhs import evaluate, new_workspace
from footwell.simulation import STATE_BOUNDS, Scenario, design_state, make_inputs


def fastest(f, n):
    f()
    best = np.inf
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    model = load_model()
    x0 = design_state(model)
    s = BRAKING_SOLVER
    sc = Scenario(name="braking", activations=None, initial_state=x0, pulse=None, end_time_s=4.0, solver=s)
    inp = make_inputs(model, sc, x0)

    def braking():
        integ.bdf(0.0, x0, 4.0, np.array([4.0]), model.arrays, inp, s.rtol, s.atol_vector(), 0.0, s.max_step_s, s.max_steps,
                  STATE_BOUNDS, np.zeros((1, x0.size)), np.zeros(4), np.zeros((0, 3)), s.newton_tol)

    print(f"braking 4 s, integration alone: {1e3 * fastest(braking, 25):.2f} ms")
    try:
        from footwell.numerics.kernel_pointers import pointers_for
    except ImportError:
        return

    @numba.njit(_nrt=False)
    def direct(n, t, x, m, inp, ws, dx, out):
        s = 0
        for _ in range(n):
            s += evaluate(t, x, m, inp, ws, dx, out)
        return s

    @numba.njit(_nrt=False)
    def through(n, t, x, m, inp, ws, dx, out, f):
        s = 0
        for _ in range(n):
            s += f(t, x, m, inp, ws, dx, out)
        return s

    f_eval = pointers_for(model.arrays, inp)[0]
    args = (0.0, x0, model.arrays, inp, new_workspace(), np.zeros(x0.size), np.zeros(1))
    n = 20000
    print(f"one evaluation in a loop: direct {1e6 * fastest(lambda: direct(n, *args), 7) / n:.3f} us, "
          f"through the pointer {1e6 * fastest(lambda: through(n, *args, f_eval), 7) / n:.3f} us")


if __name__ == "__main__":
    main()
