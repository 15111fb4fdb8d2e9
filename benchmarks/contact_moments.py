"""Would locating the contact moments buy the crash a looser tolerance? `python benchmarks/contact_moments.py [--wide] [--rtol 1e-5]`.

Item 6 of docs/performance.md "What would come next": at crash rtol 1e-5 a few peaks (NM's F_RF,
MX's F_AJC) move by more than the 1e-3 bound under 100x tighter tolerances, and they peak where
a heel point touches the toepan or leaves it. This is the oracle form of the question, before
any event code: the 100x tighter reference run gives the moments at which the right foot's
contact points start or stop penetrating a surface (per point and surface, from the sampled
states, the zero of the penetration interpolated linearly between samples), and the crash is
then integrated again at the loose tolerance in pieces, a fresh BDF (order 1, a new initial step)
starting at each such moment, as an event-locating integrator would. If the peaks then stay
within the bound, events on those points are worth building; if not, the error is not made at
those moments.

Variants, each at the loose tolerance (atol rtol/100, velocities rtol, as tolerance_scan.py):
- ``plain``: the impact split alone (must equal footwell.simulation.simulate: checked);
- ``right foot``: restarts at every right-foot point's switch after the impact;
- ``right heel``: the right rearfoot's points alone;
- ``near peak``: restarts at the right foot's switches within 5 ms before the reference's peak
  of the series that moved most;
- ``tight after``: the loose tolerance until 5 ms before that peak, the tight one from there
  (where the error is made: before the peak's neighbourhood, or in it);
- ``tight braking``: plain, but from the tight reference's braking end state (the crash's own
  share of the change: the scan's measure includes the braking's).

Prints, per case and variant, the largest relative change of a crash peak against the tight
reference (the tolerance scan's measure) and the crash evaluations (NM + MN + MX).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline_numpy import kinematics, vehicle  # noqa: E402
from tolerance_scan import CASES, WIDE_CASES, _atol  # noqa: E402

from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking  # noqa: E402
from footwell.experiments.crash import CRASH_SOLVER, PEAK_SERIES, crash_scenarios  # noqa: E402
from footwell.model.assembly import REGIONS  # noqa: E402
from footwell.model.model import load_model  # noqa: E402
from footwell.model.layout import NQ  # noqa: E402
from footwell.model.schema import MUSCLE_NAMES  # noqa: E402
from footwell.numerics import integrators as integ  # noqa: E402
from footwell.numerics.rhs import OUT  # noqa: E402
from footwell.simulation import (  # noqa: E402
    design_state, integrator_arguments, make_inputs, outputs_in_two_threads, simulate,
)

WINDOW = (0.064, 0.164)
LEAD_S = 5e-3


def penetrations(A, inp, t, x) -> np.ndarray:
    """(len(t), points, surfaces) penetration (m, > 0 inside) of every contact point into every
    surface it may touch and whose extent it is within; -inf where neither."""
    npt, nsf = A.cp_seg.shape[0], A.surfaces.shape[0]
    out = np.full((t.size, npt, nsf), -np.inf)
    for k in range(t.size):
        q, qd = x[k, :NQ], x[k, NQ : 2 * NQ]
        theta, _, org, _, _ = kinematics(q, qd, A)
        c, s = np.cos(theta[A.cp_seg]), np.sin(theta[A.cp_seg])
        px = org[A.cp_seg, 0] + c * A.cp_xy[:, 0] - s * A.cp_xy[:, 1]
        py = org[A.cp_seg, 1] + s * A.cp_xy[:, 0] + c * A.cp_xy[:, 1]
        vd, _ = vehicle(t[k], inp)
        for j in range(nsf):
            sel = (A.cp_surf_lo <= j) & (j < A.cp_surf_hi)
            d = A.surfaces[j, 2:] - A.surfaces[j, :2]
            L = float(np.hypot(*d))
            u = d / L
            rx, ry = px - (A.surfaces[j, 0] + vd), py - A.surfaces[j, 1]
            along = rx * u[0] + ry * u[1]
            pen = -(-u[1] * rx + u[0] * ry)
            ok = sel & (along >= 0.0) & (along <= L)
            out[k, ok, j] = pen[ok]
    return out


def switch_times(A, inp, t, x, points) -> np.ndarray:
    """The moments (s) at which one of ``points`` starts or stops penetrating a surface, from the
    sampled run (t, x): the penetration's zero, linear between the two samples around it."""
    pen = penetrations(A, inp, t, x)[:, points, :]
    times = []
    for i in range(pen.shape[1]):
        for j in range(pen.shape[2]):
            p = pen[:, i, j]
            inside = p > 0.0
            for k in np.flatnonzero(inside[1:] != inside[:-1]):
                a, b = p[k], p[k + 1]
                if np.isfinite(a) and np.isfinite(b):
                    times.append(t[k] + (t[k + 1] - t[k]) * a / (a - b))
                else:  # entered or left the surface's extent while inside: take the sample
                    times.append(t[k + 1])
    return np.unique(np.round(times, 9))


def integrate_pieces(model, scenario, breaks, rtol_of_piece):
    """The scenario integrated by a fresh BDF on each piece between the sorted ``breaks`` (the
    impact among them), with the (rtol, atol, atol_velocity) ``rtol_of_piece(t_start)``; returns (peaks,
    evaluations, t, x)."""
    opts = scenario.solver
    x0 = np.array(scenario.initial_state, float)
    inp = make_inputs(model, scenario, x0)
    A = model.arrays
    n_out = int(np.floor((scenario.end_time_s - scenario.start_time_s) / opts.output_interval_s + 1e-9)) + 1
    t_out = scenario.start_time_s + np.arange(n_out) * opts.output_interval_s
    x_out = np.zeros((t_out.size, x0.size))
    edges = np.concatenate(([scenario.start_time_s], np.sort(breaks), [scenario.end_time_s]))
    y, nfev = x0.copy(), 0
    for ta, tb in zip(edges[:-1], edges[1:]):
        if tb - ta < 1e-9:
            continue
        rows = np.flatnonzero((t_out > ta) & (t_out <= tb))
        tp = np.append(t_out[rows], tb)
        xp = np.zeros((tp.size, x0.size))
        rtol, atol, atol_velocity = rtol_of_piece(ta)
        o = replace(opts, rtol=rtol, atol=atol, atol_velocity=atol_velocity)
        args = integrator_arguments(A, inp, o, o.atol_vector(), y, ta, tb, tp, xp)
        r = integ.bdf(*args, np.zeros(4), np.zeros((0, 3)), o.newton_tol)
        if r[0] != integ.SUCCESS:
            raise RuntimeError(f"{scenario.name}: {integ.STATUS_TEXT[r[0]]} at {r[2]}")
        nfev += r[4]
        x_out[rows] = xp[: rows.size]
        y = xp[-1].copy()
    x_out[0] = x0
    out = outputs_in_two_threads(t_out, x_out, A, inp)
    m = (t_out >= WINDOW[0] - 1e-12) & (t_out <= WINDOW[1] + 1e-12)
    return np.array([out[m, OUT[k]].max() for k in PEAK_SERIES]), nfev, t_out, x_out


def change(p, q) -> np.ndarray:
    return np.abs(p - q) / np.maximum(np.abs(q), 1.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rtol", type=float, default=1e-5, help="the crash's loose tolerance (default 1e-5, the one before round six)")
    ap.add_argument("--wide", action="store_true", help="tolerance_scan.py's 15 WIDE_CASES instead of its three CASES")
    args = ap.parse_args(argv)
    loose = replace(CRASH_SOLVER, rtol=args.rtol, atol=_atol(CRASH_SOLVER, args.rtol), atol_velocity=args.rtol)
    tight = loose.tightened(100)
    tol_loose = (loose.rtol, loose.atol, loose.atol_velocity)
    tol_tight = (tight.rtol, tight.atol, tight.atol_velocity)
    variants = ("plain", "right foot", "right heel", "near peak", "tight after", "tight braking")
    worst = {v: [] for v in variants}
    nfev_total = {v: 0 for v in variants}
    for label, overrides, act in (WIDE_CASES if args.wide else CASES):
        model = load_model(overrides=overrides)
        A = model.arrays
        a = np.array([act.get(n, 0.0) for n in MUSCLE_NAMES])
        end = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER).end_state
        end_tight = simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER.tightened(100)).end_state
        sc = crash_scenarios(model, end, act, solver=loose)
        sc_tight = crash_scenarios(model, end_tight, act, solver=tight)
        sc_tb = crash_scenarios(model, end_tight, act, solver=loose)
        right = np.flatnonzero(np.isin(A.cp_region, [REGIONS.index("rearfoot_r"), REGIONS.index("forefoot_r")]))
        heel = np.flatnonzero(A.cp_region == REGIONS.index("rearfoot_r"))
        case_worst = {v: 0.0 for v in variants}
        line = []
        for name in ("NM", "MN", "MX"):
            s, st = sc[name], sc_tight[name]
            ref = simulate(model, st)
            q = np.array([ref.peak(k, *WINDOW)[0] for k in PEAK_SERIES])
            t_imp = s.impact_time_s
            inp_t = make_inputs(model, st, np.array(st.initial_state, float))
            after = ref.t >= t_imp
            sw_foot = switch_times(A, inp_t, ref.t[after], ref.x[after], right)
            sw_heel = switch_times(A, inp_t, ref.t[after], ref.x[after], heel)
            direct = simulate(model, s)
            p_direct = np.array([direct.peak(k, *WINDOW)[0] for k in PEAK_SERIES])
            j = int(np.argmax(change(p_direct, q)))
            t_pk = ref.peak(PEAK_SERIES[j], *WINDOW)[1]
            for v in variants:
                breaks = {"plain": [t_imp], "tight braking": [t_imp], "right foot": np.append(sw_foot, t_imp), "right heel": np.append(sw_heel, t_imp),
                          "near peak": np.append(sw_foot[(sw_foot > t_pk - LEAD_S) & (sw_foot < t_pk)], t_imp),
                          "tight after": [t_imp, t_pk - LEAD_S]}[v]
                rule = (lambda ta, t0=t_pk - LEAD_S: tol_tight if ta >= t0 - 1e-12 else tol_loose) if v == "tight after" else (lambda ta: tol_loose)
                p, nf, _, _ = integrate_pieces(model, sc_tb[name] if v == "tight braking" else s, np.asarray(breaks, float), rule)
                if v == "plain" and not np.array_equal(p, p_direct):
                    raise SystemExit(f"{label} {name}: the plain pieces differ from simulate ({p} against {p_direct})")
                case_worst[v] = max(case_worst[v], float(change(p, q).max()))
                nfev_total[v] += nf
            line.append(f"{name}: {len(sw_foot)} right-foot switches ({len(sw_heel)} heel), most moved {PEAK_SERIES[j]} at {1e3 * t_pk:.1f} ms")
        for v in variants:
            worst[v].append(case_worst[v])
        print(f"{label:26s} " + "  ".join(f"{v} {case_worst[v]:.1e}" for v in variants) + "\n    " + "; ".join(line), flush=True)
    print(f"\ncrash rtol {args.rtol:g} against 100x tighter, largest peak change per case:")
    for v in variants:
        w = np.array(worst[v])
        print(f"  {v:12s} median {np.median(w):.1e}, largest {w.max():.1e}, above 1e-3 in {(w > 1e-3).sum()} of {w.size}; "
              f"crash evaluations {nfev_total[v]}")


if __name__ == "__main__":
    main()
