"""BDF's work on the default braking simulation and the three crashes, each in one piece from
t = 0 (no restart at the impact): `python benchmarks/bdf_counts.py`.

Prints, per run, the evaluations, accepted and rejected steps, and BDF's counters: Jacobians,
Newton iterations, factorisations of W and Newton failures. Counts do not depend on the
machine's speed, so they compare two versions exactly (run it with PYTHONPATH=<other checkout>/src
for the other).

``--braking-atol-velocity V [V ...]``: the braking run again with an absolute tolerance of its
own on the velocities (m/s, rad/s). ``--windows``: the braking run's attempted and rejected
steps by time window (where its steps go); ``--crash-windows``: the crashes' by 10 ms window.
"""

import argparse
from dataclasses import replace

import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.reproduce import GRADIENT_START
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.numerics import integrators as integ
from footwell.simulation import STATE_BOUNDS, Scenario, design_state, make_inputs


WINDOWS_S = (0.0, 0.02, 0.03, 0.05, 0.07, 0.1, 0.2, 0.5, 1.0, 4.0)
#: --crash-windows: the crashes' steps by 10 ms windows (the impact at 64 ms)
CRASH_WINDOWS_S = tuple(round(0.01 * k, 2) for k in range(31))


def counts(model, sc, solver, t_end, trace=None):
    x0 = sc.initial_state
    inp = make_inputs(model, sc, x0)
    c = np.zeros(4)
    r = integ.bdf(0.0, x0, t_end, np.array([t_end]), model.arrays, inp, solver.rtol, solver.atol_vector(), 0.0, solver.max_step_s,
                  10**7, STATE_BOUNDS, np.zeros((1, x0.size)), c, np.zeros((0, 3)) if trace is None else trace, solver.newton_tol)
    return r[4], r[5], r[6], c


def print_windows(trace, n, windows=WINDOWS_S):
    """Attempted and rejected steps of a trace (t, h, kind) by time window."""
    tr = trace[:n]
    for lo, hi in zip(windows[:-1], windows[1:]):
        w = (tr[:, 0] >= lo) & (tr[:, 0] < hi + (1e-9 if hi == windows[-1] else 0.0))
        rej = int((tr[w, 2] >= 2.0).sum())
        by_error = int((tr[w, 2] == 2.0).sum())
        h = float(np.median(tr[w, 1])) if w.any() else float("nan")
        print(f"  {lo:5.2f}-{hi:4.2f} s: {int(w.sum()):5d} attempted, {rej:4d} rejected ({by_error} by the error test), "
              f"median step {h:.1e} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--braking-atol-velocity", type=float, nargs="*", default=[])
    ap.add_argument("--windows", action="store_true", help="the braking run's steps by time window")
    ap.add_argument("--crash-windows", action="store_true", help="the crashes' steps by 10 ms window")
    args = ap.parse_args(argv)
    model = load_model()
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    a = np.array(list(o.activations.values()))
    runs = {"braking 4 s": (Scenario(name="braking", activations=dict(zip(MUSCLE_NAMES, a)), initial_state=design_state(model), pulse=None),
                            BRAKING_SOLVER, BrakingTargets().duration_s)}
    for name, sc in crash_scenarios(model, o.evaluation.end_state, o.activations).items():
        runs[f"{name} crash"] = (sc, sc.solver, sc.end_time_s)
    for v in args.braking_atol_velocity:
        runs[f"braking, velocities' atol {v:g}"] = (runs["braking 4 s"][0], replace(BRAKING_SOLVER, atol_velocity=v), BrakingTargets().duration_s)
    print(f"{'run':12s} {'evaluations':>11s} {'accepted':>9s} {'rejected':>9s} {'Jacobians':>9s} {'Newton it.':>10s} {'factorisations':>14s} {'Newton fail.':>12s}")
    for name, (sc, solver, t_end) in runs.items():
        crash = name.endswith("crash")
        trace = np.zeros((200_000, 3)) if (args.windows and name == "braking 4 s") or (args.crash_windows and crash) else None
        nfev, nacc, nrej, c = counts(model, sc, solver, t_end, trace)
        print(f"{name:12s} {nfev:11d} {nacc:9d} {nrej:9d} {int(c[0]):9d} {int(c[1]):10d} {int(c[2]):14d} {int(c[3]):12d}")
        if trace is not None:
            print_windows(trace, nacc + nrej, CRASH_WINDOWS_S if crash else WINDOWS_S)


if __name__ == "__main__":
    main()
