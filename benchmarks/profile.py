"""Where the time of one MN crash simulation and of one state-derivative evaluation goes:
`python benchmarks/profile.py`. Medians of 5 runs after a warm-up."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import median_time  # noqa: E402
from footwell.experiments.braking import BrakingTargets, optimise_gradient  # noqa: E402
from footwell.experiments.crash import crash_scenarios  # noqa: E402
from footwell.experiments.reproduce import GRADIENT_START  # noqa: E402
from footwell.model.assembly import with_derived_contacts  # noqa: E402
from footwell.model.model import load_model  # noqa: E402
from footwell.numerics.rhs import evaluate, new_workspace, outputs_along  # noqa: E402
from footwell.simulation import OutputPipeline, _impact_time, _integrate_phases, make_inputs, outputs_in_two_threads, simulate  # noqa: E402




@numba.njit
def loop(n, t, x, A, inp):
    dx = np.empty(24)
    ws = new_workspace()
    out = np.empty(1)
    for _ in range(n):
        evaluate(t, x, A, inp, ws, dx, out)
    return dx[0]


def subset(A, mask):
    i = np.flatnonzero(mask)
    return with_derived_contacts(A, cp_seg=A.cp_seg[i], cp_xy=np.ascontiguousarray(A.cp_xy[i]), cp_law=A.cp_law[i], cp_region=A.cp_region[i],
                                 cp_surf_lo=A.cp_surf_lo[i], cp_surf_hi=A.cp_surf_hi[i], cp_k=A.cp_k[i], cp_c=A.cp_c[i])


T_STATE = float(sys.argv[1]) if len(sys.argv) > 1 else 0.114


def main():
    model = load_model()
    A = model.arrays
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)["MN"]
    inp = make_inputs(model, sc, sc.initial_state)
    r = simulate(model, sc)
    t_out = r.t
    x_out = np.zeros_like(r.x)
    atol = np.full(24, sc.solver.atol)

    def integ():
        _integrate_phases(A, inp, sc.solver, atol, sc.initial_state, t_out, x_out, 0.0, sc.end_time_s, _impact_time(sc))

    # how long simulate() waits after the integration for the outputs still queued
    finish_s = []
    finish = OutputPipeline.finish

    def timed_finish(self):
        t0 = time.perf_counter()
        finish(self)
        finish_s.append(time.perf_counter() - t0)

    OutputPipeline.finish = timed_finish
    # the parts are timed in the same rounds (interleaved), so that a change in the machine's
    # load moves them together; medians over 15 rounds
    parts = {"total": lambda: simulate(model, sc), "integ": integ, "out1": lambda: outputs_along(t_out, r.x, A, inp),
             "out2": lambda: outputs_in_two_threads(t_out, r.x, A, inp)}
    times = {k: [] for k in parts}
    for fn in parts.values():
        fn()
    for _ in range(15):
        for k, fn in parts.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    total, ti, to1, to = (float(np.median(times[k])) for k in ("total", "integ", "out1", "out2"))
    print(f"MN crash simulation (0-0.3 s, {r.stats['nfev']} derivative evaluations, {t_out.size} output samples)")
    print(f"  total simulate()                {1000 * total:7.1f} ms")
    print(f"  integration ({sc.solver.method}, restart at impact) {1000 * ti:7.1f} ms  ({1e6 * ti / r.stats['nfev']:.2f} us per evaluation incl. solver)")
    print(f"  outputs at the samples, alone   {1000 * to:7.1f} ms  (two threads after the run; {1000 * to1:.1f} ms in one)")
    print(f"  total beyond the integration    {1000 * (total - ti):7.1f} ms  (the outputs run in a second thread while it integrates;")
    print(f"                                             this is what is not hidden behind it, and the Python glue)")
    print(f"  of which the outputs' tail       {1000 * float(np.median(finish_s[1:])):7.1f} ms  (queued rows computed after the integration ended)")
    OutputPipeline.finish = finish
    i = int(np.argmin(np.abs(r.t - T_STATE)))
    x, t = r.x[i].copy(), float(r.t[i])
    n = 20000
    full = median_time(lambda: loop(n, t, x, A, inp)) / n
    none = subset(A, np.zeros(A.cp_seg.size, bool))
    no_c = median_time(lambda: loop(n, t, x, none, inp)) / n
    foot = median_time(lambda: loop(n, t, x, subset(A, A.cp_law == 0), inp)) / n
    seat = median_time(lambda: loop(n, t, x, subset(A, A.cp_law == 1), inp)) / n
    bare = median_time(lambda: loop(n, t, x, none._replace(pe_terms=np.zeros((0, 6))), inp._replace(muscles_on=False, belts_on=False))) / n
    print(f"state derivative at a crash-phase state (t = {t:.3f} s)")
    print(f"  full                            {1e6 * full:7.2f} us")
    print(f"  skeleton + gravity only         {1e6 * bare:7.2f} us")
    print(f"  + muscles, passive, belts       {1e6 * (no_c - bare):7.2f} us")
    print(f"  + 44 foot points                {1e6 * (foot - no_c):7.2f} us")
    print(f"  + 62 seat points                {1e6 * (seat - no_c):7.2f} us")


if __name__ == "__main__":
    main()
