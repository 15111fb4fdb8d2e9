"""How loose the tolerances may be: `python benchmarks/tolerance_scan.py [--method bdf] [--crash-rtol ...] [--braking-rtol ...]`.

For the default model and the two toepan variants (40 and 50 deg, at about their braking optima
from docs/reproduction.md), runs the 4 s braking at each braking rtol and at 100x tighter, then
the three crashes at each crash rtol (atol = rtol / 100, the solvers' own atol at their own rtol
(_atol), and rtol for the velocities as in CRASH_SOLVER) and at 100x tighter, all with one
integration method, and prints the largest relative change of a crash peak and the evaluations.
``--wide``: 15 neighbouring cases instead (WIDE_CASES), and the spread of their largest changes;
``--further``: 24 more (FURTHER_CASES, other angles and activation sets, hip and gastrocnemius
activations among them), first run in session 20.
The reproduction's convergence bound is 1e-3 (issue 12; the tests' bound is 1 %).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking
from footwell.experiments.crash import CRASH_SOLVER, PEAK_SERIES, crash_scenarios
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import design_state, simulate

CASES = (
    ("default", {}, {"vasti": 0.288, "soleus": 0.183}),
    ("toepan 40 deg", {"vehicle.toepan.angle_deg": 40.0}, {"hamstrings": 0.033, "vasti": 0.266, "soleus": 0.222}),
    ("toepan 50 deg", {"vehicle.toepan.angle_deg": 50.0}, {"vasti": 0.315, "soleus": 0.168}),
)
#: --wide: 15 neighbours of the default, five toepan angles by three activation sets (not
#: optima: braking forces and heel gaps near the targets), to see the spread of the peaks'
#: changes rather than three draws of it
WIDE_CASES = tuple(
    (f"toepan {ang:g} deg, act. {k}", {"vehicle.toepan.angle_deg": ang}, act)
    for ang in (38.0, 42.0, 45.0, 48.0, 52.0)
    for k, act in enumerate(({"vasti": 0.288, "soleus": 0.183}, {"vasti": 0.26, "soleus": 0.21},
                             {"vasti": 0.31, "soleus": 0.16, "hamstrings": 0.02}))
)

#: --further: 24 cases apart from the others, four toepan angles by six activation sets (session 20)
FURTHER_CASES = tuple(
    (f"toepan {ang:g} deg, set {k}", {"vehicle.toepan.angle_deg": ang}, act)
    for ang in (40.0, 44.0, 46.0, 50.0)
    for k, act in enumerate(({"vasti": 0.27, "soleus": 0.19}, {"vasti": 0.30, "soleus": 0.175},
                             {"vasti": 0.25, "soleus": 0.20, "hamstrings": 0.03}, {"vasti": 0.29, "soleus": 0.18, "glutei": 0.02},
                             {"vasti": 0.28, "soleus": 0.17, "gastrocnemius": 0.03}, {"vasti": 0.32, "soleus": 0.15}))
)


def _atol(solver, rtol):
    """rtol / 100, or the solver's own atol at its own rtol: 3e-6 / 100 is 3.0000000000000004e-08,
    one unit in the last place from the defaults' 3e-8, and that alone moves the sensitive peaks'
    changes by a factor of up to 3 (docs/performance.md, seventh round). Until session 20 the
    scan used rtol / 100 throughout."""
    return solver.atol if rtol == solver.rtol else rtol / 100


def peaks(model, scenario, with_result: bool = False):
    r = simulate(model, scenario)
    p = np.array([r.peak(k, 0.064, 0.164)[0] for k in PEAK_SERIES])
    return (p, r.stats["nfev"], r) if with_result else (p, r.stats["nfev"])


def where_it_moved(name, q_res, p, q) -> str:
    """The peak that moved most, when it peaks, and the right foot's contact there: what a change
    above the bound hangs on."""
    j = int(np.argmax(np.abs(p - q) / np.maximum(np.abs(q), 1.0)))
    k = PEAK_SERIES[j]
    _, t = q_res.peak(k, 0.064, 0.164)
    gap = q_res.value_at("heel_gap_r_m", t)
    g = q_res.series("heel_gap_r_m")
    after = (q_res.t >= 0.064) & (q_res.t <= t)
    touch = q_res.t[after][g[after] < 0.0]
    most = float(np.max(g[after]))
    return (f"{name} {k} {p[j]:.2f} against {q[j]:.2f} N, peaking at {1e3 * t:.1f} ms; right heel gap there {100 * gap:.1f} cm, "
            f"up to {100 * most:.1f} cm since the impact, heel in contact since "
            + (f"{1e3 * touch[0]:.1f} ms" if touch.size else "never") + f"; rearfoot force {q_res.value_at('F_RF_N', t):.0f} N")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--method", default=CRASH_SOLVER.method)
    ap.add_argument("--crash-rtol", type=float, nargs="*", default=[CRASH_SOLVER.rtol])
    ap.add_argument("--braking-rtol", type=float, nargs="*", default=[BRAKING_SOLVER.rtol])
    ap.add_argument("--braking-atol-velocity", type=float, nargs="*", default=[BRAKING_SOLVER.atol_velocity],
                    help="the braking's absolute tolerance on the velocities (m/s, rad/s; default BRAKING_SOLVER's); "
                         "0: none of its own (atol, as before session 20)")
    ap.add_argument("--wide", action="store_true", help="the 15 cases of WIDE_CASES instead of the three of CASES")
    ap.add_argument("--further", action="store_true", help="the 24 cases of FURTHER_CASES instead")
    args = ap.parse_args(argv)
    worst_of_case = []
    for label, overrides, act in (FURTHER_CASES if args.further else WIDE_CASES if args.wide else CASES):
        model = load_model(overrides=overrides)
        a = np.array([act.get(n, 0.0) for n in MUSCLE_NAMES])
        for brtol, bav in ((r, v) for r in args.braking_rtol for v in args.braking_atol_velocity):
            bs = replace(BRAKING_SOLVER, method=args.method, pre_impact_method=args.method, rtol=brtol, atol=_atol(BRAKING_SOLVER, brtol),
                         atol_velocity=bav or None)
            end = simulate_braking(model, a, design_state(model), BrakingTargets(), bs).end_state
            end_tight = simulate_braking(model, a, design_state(model), BrakingTargets(), bs.tightened(100)).end_state
            for rtol in args.crash_rtol:
                solver = replace(CRASH_SOLVER, method=args.method, pre_impact_method=args.method, rtol=rtol, atol=_atol(CRASH_SOLVER, rtol),
                                 atol_velocity=None if CRASH_SOLVER.atol_velocity is None else rtol)
                sc = crash_scenarios(model, end, act, solver=solver)
                sc_tight = crash_scenarios(model, end_tight, act, solver=solver.tightened(100))
                worst, nfev, context = 0.0, 0, ""
                for name in ("NM", "MN", "MX"):
                    (p, nf), (q, _, rq) = peaks(model, sc[name]), peaks(model, sc_tight[name], True)
                    nfev += nf
                    w_name = float(np.max(np.abs(p - q) / np.maximum(np.abs(q), 1.0)))
                    if w_name > 1e-3 and w_name > worst:
                        context = where_it_moved(name, rq, p, q)
                    worst = max(worst, w_name)
                worst_of_case.append(worst)
                print(f"{label:26s} {args.method}: braking rtol {brtol:g} (velocities' atol {bs.atol_velocity}), crash rtol {rtol:g}: largest peak change against 100x tighter "
                      f"{worst:.1e}; crash evaluations {nfev}" + (f"\n    above 1e-3: {context}" if context else ""), flush=True)
    w = np.array(worst_of_case)
    print(f"{w.size} runs: largest change median {np.median(w):.1e}, largest {w.max():.1e}, above 1e-3 in {(w > 1e-3).sum()}")


if __name__ == "__main__":
    main()
