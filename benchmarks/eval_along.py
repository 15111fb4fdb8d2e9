"""One state-derivative evaluation's cost along the crashes: `python benchmarks/eval_along.py [--save F.npz] [--compare F.npz]`.

``benchmarks/run.py``'s ``rhs_eval_us`` times one state (MN, 50 ms after the impact); this
times the evaluation at every 25th output sample of the default MN and MX crashes (121 states
each, the contacts loaded and unloaded as they come), in a compiled loop, and prints the mean
cost per evaluation (fastest of ``--rounds`` rounds); ``--outputs`` also times one output row
(the output pass, femur load cells included). ``--save`` stores the derivatives at those
states; ``--compare`` checks them against a stored file bit for bit, so that a change meant to be
bit-identical can be timed and checked in one go, e.g. against another checkout:

    PYTHONPATH=../other/src NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/eval_along.py --save old.npz
    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/eval_along.py --compare old.npz

(give each checkout its own NUMBA_CACHE_DIR). The states come from this checkout's own crash
runs, so two checkouts whose results differ are timed at different states.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from footwell.experiments.braking import BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.numerics.rhs import evaluate, new_workspace
from footwell.simulation import make_inputs, simulate

RUNS = ("MN", "MX")


@numba.njit
def _loop(reps, ts, xs, A, inp, dxs):
    ws = new_workspace()
    out = np.empty(1)
    dx = np.empty(xs.shape[1])
    for _ in range(reps):
        for k in range(ts.size):
            evaluate(ts[k], xs[k], A, inp, ws, dx, out)
    for k in range(ts.size):
        evaluate(ts[k], xs[k], A, inp, ws, dx, out)
        dxs[k] = dx


def _row_us(t, x, A, inp, rounds=30):
    from footwell.numerics.rhs import outputs_along

    outputs_along(t, x, A, inp)
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        outputs_along(t, x, A, inp)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / t.size


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--reps", type=int, default=100, help="loops over the states per round")
    ap.add_argument("--save", metavar="F.npz")
    ap.add_argument("--compare", metavar="F.npz")
    ap.add_argument("--outputs", action="store_true",
                    help="also one output row's cost (numerics.rhs.outputs_along, the output pass of the pipeline) over all of the "
                         "crash's rows and over those after 150 ms (the ones left queued at its end), fastest of 30")
    args = ap.parse_args(argv)
    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    scenarios = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    derivatives, us = {}, {}
    for name in RUNS:
        sc = scenarios[name]
        r = simulate(model, sc)
        idx = np.arange(0, r.t.size, 25)
        ts, xs = np.ascontiguousarray(r.t[idx]), np.ascontiguousarray(r.x[idx])
        inp = make_inputs(model, sc, sc.initial_state)
        dxs = np.zeros_like(xs)
        _loop(1, ts, xs, model.arrays, inp, dxs)
        times = []
        for _ in range(args.rounds):
            t0 = time.perf_counter()
            _loop(args.reps, ts, xs, model.arrays, inp, dxs)
            times.append(time.perf_counter() - t0)
        us[name] = 1e6 * min(times) / (args.reps * ts.size)
        derivatives[name] = dxs
        print(f"{name}: {us[name]:.3f} us per evaluation over {ts.size} states (fastest of {args.rounds} rounds)")
        if args.outputs:
            late = r.t >= 0.15
            print(f"{name}: one output row {_row_us(r.t, r.x, model.arrays, inp):.3f} us over all {r.t.size} rows, "
                  f"{_row_us(r.t[late], r.x[late], model.arrays, inp):.3f} us over the {int(late.sum())} after 150 ms")
    if args.save:
        np.savez(args.save, **derivatives)
    if args.compare:
        ref = np.load(args.compare)
        same = all(np.array_equal(ref[k], derivatives[k]) for k in RUNS)
        worst = max(float(np.max(np.abs(ref[k] - derivatives[k]))) for k in RUNS)
        print("derivatives bit-identical to", args.compare if same else f"{args.compare}: NOT identical, largest difference {worst:.3g}")
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
