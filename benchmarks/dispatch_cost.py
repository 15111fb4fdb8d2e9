"""What a call of a kernel from Python costs before it does any work: `python benchmarks/dispatch_cost.py`.

A crash simulation calls the BDF kernel once per hand-over to the output pipeline (about 20 times
for the MN crash: the integration pauses every twelfth of its rows) and the output pass once per
hand-over. Each call through numba's dispatcher types its ~20 arguments, among them the model's
and the inputs' tuples (about 450 flattened words), and looks for the overload; since session 22
the repeated calls go through the compiled entry point instead
(numerics/kernel_pointers.compiled_entry). This prints, fastest of 7 rounds of 2,000 calls:

* the BDF kernel called through the dispatcher, through ``integrators.bdf_resume`` (the Python
  wrapper that adds the pointers) and through its compiled entry point, each with nothing to do
  (paused at the row it has reached, so it returns at once);
* the output pass on no rows, through the dispatcher and through its compiled entry point;
* how many calls of each the default MN crash makes (counted by wrapping compiled_entry's
  callables), and what the difference comes to per crash. The crash is run as the process's
  first (the remembered entries, kernel_pointers._ENTRIES, emptied): its first call of each
  kernel is dispatched. Since session 23 a later simulation's first calls, with the same
  argument types, go through the remembered entry too.
"""

from __future__ import annotations

import time

import numpy as np

from footwell.experiments.braking import BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.numerics import integrators as integ
from footwell.numerics import kernel_pointers as kp
from footwell.numerics.rhs import NOUT, outputs_into_kernel
from footwell.simulation import integrator_arguments, make_inputs, simulate


def fastest_per_call(f, n=2000, rounds=7):
    f()
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main() -> int:
    model = load_model()
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    sc = crash_scenarios(model, o.evaluation.end_state, o.activations)["MN"]
    A, x0 = model.arrays, sc.initial_state
    inp = make_inputs(model, sc, x0)
    opts = sc.solver
    t_out = np.linspace(0.0, 0.01, 11)
    args = integrator_arguments(A, inp, opts, opts.atol_vector(), x0, 0.0, 0.01, t_out, np.zeros((t_out.size, x0.size)))
    state = integ.new_bdf_state(x0.size, float(opts.rtol), opts.newton_tol)
    counters, trace = np.zeros(4), np.zeros((0, 3))
    fe, fj = kp.pointers_for(A, inp)
    stop = integ.bdf_resume_kernel(*args, counters, trace, state, 3, fe, fj)[1]  # a few rows, then paused
    full = (*args, counters, trace, state, stop, fe, fj)
    entry = kp.compiled_entry(integ.bdf_resume_kernel, full)
    assert entry is not integ.bdf_resume_kernel, "no compiled entry found"
    ts, xs, res = np.zeros(0), np.zeros((0, x0.size)), np.zeros((0, NOUT))
    out_args = (ts, xs, A, inp, res, fe)
    outputs_into_kernel(*out_args)
    out_entry = kp.compiled_entry(outputs_into_kernel, out_args)
    us = {
        "BDF kernel, numba's dispatch": fastest_per_call(lambda: integ.bdf_resume_kernel(*full)),
        "BDF kernel, integrators.bdf_resume": fastest_per_call(lambda: integ.bdf_resume(*args, counters, trace, state, stop)),
        "BDF kernel, compiled entry": fastest_per_call(lambda: entry(*full)),
        "output pass, numba's dispatch": fastest_per_call(lambda: outputs_into_kernel(*out_args)),
        "output pass, compiled entry": fastest_per_call(lambda: out_entry(*out_args)),
    }
    for k, v in us.items():
        print(f"  {k:40s} {1e6 * v:6.1f} us per call")
    # the calls one MN crash makes through the entries (the first of the process dispatched)
    calls = {"bdf_resume_kernel": 0, "outputs_into_kernel": 0}
    first = dict(calls)
    real = kp.compiled_entry

    def counting(dispatcher, a):
        e = real(dispatcher, a)
        name = dispatcher.py_func.__name__

        def counted(*b):
            calls[name] += 1
            return e(*b)

        first[name] += 1  # the dispatched first call
        return counted

    kp.compiled_entry = counting
    kp._ENTRIES.clear()
    try:
        simulate(model, sc)
    finally:
        kp.compiled_entry = real
        kp._ENTRIES.clear()  # not the counting wrappers
    n_bdf, n_out = (first[k] + calls[k] for k in ("bdf_resume_kernel", "outputs_into_kernel"))
    saved_bdf = calls["bdf_resume_kernel"] * (us["BDF kernel, integrators.bdf_resume"] - us["BDF kernel, compiled entry"])
    saved_out = calls["outputs_into_kernel"] * (us["output pass, numba's dispatch"] - us["output pass, compiled entry"])
    print(f"MN crash: {n_bdf} calls of the BDF kernel ({first['bdf_resume_kernel']} dispatched), {n_out} of the output pass "
          f"({first['outputs_into_kernel']} dispatched); at these costs the entries save about {1e3 * saved_bdf:.2f} ms of the "
          f"integrating thread's time and {1e3 * saved_out:.2f} ms of the output passes' (mostly in the second thread) per crash")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
