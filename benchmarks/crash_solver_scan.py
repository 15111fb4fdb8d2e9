"""Crash solver settings against the crash run 100x tighter: `python benchmarks/crash_solver_scan.py`.

For each of the 42 cases of benchmarks/tolerance_scan.py (CASES, WIDE_CASES and FURTHER_CASES),
one braking simulation at BRAKING_SOLVER, then the three crashes from its end state with each
crash solver variant below and with CRASH_SOLVER 100x tighter, so that only the crash solver
differs. Prints each case's largest relative peak change per variant, then per variant the
spread over the cases and the crash evaluations in all. The variants trade the crash's rtol
against its Newton tolerance (SolverOptions.newton_tol; None is scipy's rule).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking
from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import design_state
from tolerance_scan import CASES, FURTHER_CASES, WIDE_CASES, peaks


def variant(rtol: float, newton_tol: float | None):
    return replace(CRASH_SOLVER, rtol=rtol, atol=rtol / 100, atol_velocity=rtol, newton_tol=newton_tol)


VARIANTS = {"default": CRASH_SOLVER, "rtol 2e-6, Newton 0.1": variant(2e-6, 0.1), "rtol 1.5e-6, Newton 0.1": variant(1.5e-6, 0.1),
            "rtol 1e-6, Newton 0.3": variant(1e-6, 0.3)}


def main() -> None:
    worst = {k: [] for k in VARIANTS}
    nfev = dict.fromkeys(VARIANTS, 0)
    for label, overrides, act in CASES + WIDE_CASES + FURTHER_CASES:
        model = load_model(overrides=overrides)
        a = np.array([act.get(n, 0.0) for n in MUSCLE_NAMES])
        end = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER).end_state
        ref = {k: peaks(model, s)[0] for k, s in crash_scenarios(model, end, act, solver=CRASH_SOLVER.tightened(100)).items()}
        line = f"{label:28s}"
        for name, solver in VARIANTS.items():
            w = 0.0
            for k, s in crash_scenarios(model, end, act, solver=solver).items():
                p, n = peaks(model, s)
                nfev[name] += n
                w = max(w, float(np.max(np.abs(p - ref[k]) / np.maximum(np.abs(ref[k]), 1.0))))
            worst[name].append(w)
            line += f"  {name}: {w:.1e}"
        print(line, flush=True)
    for name in VARIANTS:
        w = np.array(worst[name])
        print(f"{name:24s}: median {np.median(w):.1e}, 90 % {np.quantile(w, 0.9):.1e}, largest {w.max():.1e}, "
              f"above 1e-3 in {(w > 1e-3).sum()} of {w.size}; crash evaluations {nfev[name]}")


if __name__ == "__main__":
    main()
