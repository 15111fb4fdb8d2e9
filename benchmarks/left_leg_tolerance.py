"""What a looser tolerance on the left leg's joint velocities would buy: `python benchmarks/left_leg_tolerance.py
[--crash-factor 10 30 100] [--braking-atol 3e-7 3e-6 1e-5] [--wide]`.

Since session 25 the crashes' factor is the solver option ``atol_velocity_left_leg`` (factor x
CRASH_SOLVER's 3e-6 rad/s); the braking's left-leg tolerance is still patched in here.

In the crashes the left (non-braking) leg's ankle and knee angular velocities hold most of the
BDF's error tests (`python benchmarks/error_shares.py MN`), and in the braking's settling they
share it with the right leg's. This scan, for the three cases of benchmarks/tolerance_scan.py
(or its 15 ``--wide`` ones), runs the braking and the three crashes with the left hip's, knee's
and ankle's velocity atol multiplied by each ``--crash-factor`` in the crashes (CRASH_SOLVER's
3e-6 rad/s otherwise), or set to each ``--braking-atol`` in the braking (which has no velocity
atol of its own: 3e-8), and prints the evaluations (the braking's too) and the largest relative change against the
defaults run 100x tighter of the right leg's peaks (F_RF, F_AT, F_AJ, F_AJC: the convergence
tests' set) and of the left leg's (F_RF_l, F_AJ_l), over the crash window 64-164 ms.
A diagnostic of docs/performance.md's tenth round; the defaults are not changed by it.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tolerance_scan import CASES, WIDE_CASES  # noqa: E402

import footwell.experiments.braking as braking  # noqa: E402
import footwell.simulation as simulation  # noqa: E402
from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking  # noqa: E402
from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios  # noqa: E402
from footwell.model.layout import STATE_NAMES  # noqa: E402
from footwell.model.model import load_model  # noqa: E402
from footwell.model.schema import MUSCLE_NAMES  # noqa: E402
from footwell.simulation import design_state, simulate  # noqa: E402

RIGHT = ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N")
LEFT = ("F_RF_l_N", "F_AJ_l_N")
LEFT_LEG_VELOCITIES = [STATE_NAMES.index(n) for n in ("qd_hip_l", "qd_knee_l", "qd_ankle_l")]

_default_atol_vector = simulation.SolverOptions.atol_vector
_setting = {"braking_atol": None}


def _atol_vector(self):
    """SolverOptions.atol_vector with the braking's left-leg velocity tolerance of this scan
    (the braking has no velocity atol of its own): ``braking_atol`` scaled with its rtol, so that
    tightened settings stay tightened. The crashes use the solver option
    ``atol_velocity_left_leg`` itself."""
    a = _default_atol_vector(self)
    if self.atol_velocity is None and _setting["braking_atol"] is not None:
        a[LEFT_LEG_VELOCITIES] = _setting["braking_atol"] * self.rtol / BRAKING_SOLVER.rtol
    return a


_braking_integrator = braking.run_integrator
_last_braking_nfev = [0]


def _counted_braking_integrator(*args, **kw):
    result = _braking_integrator(*args, **kw)
    _last_braking_nfev[0] = result[4]
    return result


def _peaks(model, scenario):
    r = simulate(model, scenario)
    return np.array([r.peak(k, 0.064, 0.164)[0] for k in RIGHT + LEFT]), r.stats["nfev"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--crash-factor", type=float, nargs="*", default=[10.0, 30.0, 100.0])
    ap.add_argument("--braking-atol", type=float, nargs="*", default=[])
    ap.add_argument("--wide", action="store_true", help="the 15 cases of tolerance_scan.WIDE_CASES")
    args = ap.parse_args(argv)
    simulation.SolverOptions.atol_vector = _atol_vector
    braking.run_integrator = _counted_braking_integrator
    variants = [(1.0, None)] + [(f, None) for f in args.crash_factor] + [(1.0, v) for v in args.braking_atol]
    for label, overrides, act in WIDE_CASES if args.wide else CASES:
        model = load_model(overrides=overrides)
        a = np.array([act.get(n, 0.0) for n in MUSCLE_NAMES])
        _setting.update(braking_atol=None)
        tight_end = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER.tightened(100)).end_state
        tight = crash_scenarios(model, tight_end, act, solver=CRASH_SOLVER.tightened(100))
        ref = {n: _peaks(model, tight[n])[0] for n in ("NM", "MN", "MX")}
        for factor, batol in variants:
            _setting.update(braking_atol=batol)
            end = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER).end_state
            left = None if factor == 1.0 else factor * CRASH_SOLVER.atol_velocity
            scenarios = crash_scenarios(model, end, act, solver=replace(CRASH_SOLVER, atol_velocity_left_leg=left))
            cells = []
            for name in ("NM", "MN", "MX"):
                p, nfev = _peaks(model, scenarios[name])
                d = np.abs(p - ref[name]) / np.maximum(np.abs(ref[name]), 1.0)
                cells.append(f"{name} {nfev:5d} ev., right {d[:len(RIGHT)].max():.1e}, left {d[len(RIGHT):].max():.1e}")
            what = f"braking left-leg atol {batol:g}" if batol is not None else f"crash left-leg atol x{factor:g}"
            print(f"{label:26s} {what:28s} | braking {_last_braking_nfev[0]:5d} ev. | " + " | ".join(cells), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
