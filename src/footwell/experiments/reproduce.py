"""`footwell reproduce`: the paper's braking optimisation, its three crashes, its table and
Figures 6-10, with the paper's values beside ours.

Outputs in DIR: summary.json, timeseries_NM.csv, timeseries_MN.csv, timeseries_MX.csv,
fig6_rearfoot_force.png, fig7_achilles_force.png, fig8_ankle_force.png, fig9_kinematics.png,
fig10_peaks.png, and with --sweep: sweep_activation.csv and fig11_activation_sweep.png.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np

from footwell import __version__
from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_annealing, optimise_gradient
from footwell.experiments.crash import CRASH_SOLVER, crash_peaks, crash_scenarios, default_pulse
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import simulate

#: Hardin et al. 2004: Results (peak forces, N) and Methods (MN activations)
PAPER = {
    "braking": {
        "activations": {"glutei": 0.0, "hamstrings": 0.0, "rectus_femoris": 0.0, "vasti": 0.204, "gastrocnemius": 0.225, "soleus": 0.0},
        "forefoot_force_N": 400.0,
        "heel_gap_m": 0.05,
    },
    "scenarios": {
        "NM": {"peak_F_RF_N": 1178.0, "peak_F_AT_N": None, "peak_F_AJ_N": 1451.0},
        "MN": {"peak_F_RF_N": 1202.0, "peak_F_AT_N": 1430.0, "peak_F_AJ_N": 3327.0},
        "MX": {"peak_F_RF_N": 629.0, "peak_F_AT_N": 6445.0, "peak_F_AJ_N": 10120.0},
    },
    "note": "pre-impact values are not given numerically (the impact 'resulted in a doubling of tendon force' for MN and MX)",
}
for _s in PAPER["scenarios"].values():
    _s.update({"pre_impact_F_RF_N": None, "pre_impact_F_AT_N": None, "pre_impact_F_AJ_N": None})

#: the gradient route's starting guess: every muscle at 10 % (no knowledge of the answer)
GRADIENT_START = np.full(len(MUSCLE_NAMES), 0.1)


class Progress:
    """Timestamped progress lines on stderr (the table goes to stdout)."""

    def __init__(self, stream=None):
        self.t0 = time.perf_counter()
        self.stream = stream or sys.stderr

    def __call__(self, msg: str) -> None:
        print(f"[{time.perf_counter() - self.t0:7.1f} s] {msg}", file=self.stream, flush=True)


def run_braking(model, route: str = "gradient", seed: int = 2004, quick: bool = False, progress=None,
                targets: BrakingTargets = BrakingTargets()):
    """The braking optimum by the chosen route ('gradient', 'annealing')."""
    if route == "annealing":
        return optimise_annealing(model, targets, seed=seed, maxfun=300 if quick else 1500, progress=progress)
    return optimise_gradient(model, targets, start=GRADIENT_START, max_iter=12 if quick else 60, progress=progress)


def findings(s: dict) -> dict:
    """The paper's five findings, each tested on the simulated peaks (thresholds stated here)."""
    sc = s["scenarios"]

    def g(name, key):
        v = sc[name].get(key)
        return float("nan") if v is None else float(v)

    out = {}
    rf = {k: g(k, "peak_F_RF_N") for k in ("NM", "MN", "MX")}
    ratio_mn_nm = rf["MN"] / rf["NM"]
    ratio_mn_mx = rf["MN"] / rf["MX"]
    ratio_nm_mx = rf["NM"] / rf["MX"]
    out["F_RF_MN_about_NM_and_twice_MX"] = {
        "holds": bool(0.8 <= ratio_mn_nm <= 1.25 and 1.5 <= ratio_mn_mx <= 2.5 and 1.5 <= ratio_nm_mx <= 2.5),
        "test": "0.8 <= MN/NM <= 1.25 and 1.5 <= MN/MX, NM/MX <= 2.5",
        "MN/NM": ratio_mn_nm, "MN/MX": ratio_mn_mx, "NM/MX": ratio_nm_mx, "paper": {"MN/NM": 1202 / 1178, "MN/MX": 1202 / 629, "NM/MX": 1178 / 629},
    }
    at = g("MX", "peak_F_AT_N") / g("MN", "peak_F_AT_N")
    out["F_AT_MX_over_4x_MN"] = {"holds": bool(at > 4.0), "test": "MX/MN > 4", "MX/MN": at, "paper": 6445 / 1430}
    for key in ("peak_F_AJ_N", "peak_F_AJC_N"):
        aj = {k: g(k, key) for k in ("NM", "MN", "MX")}
        out[f"{key[5:-2]}_ordered_MX_MN_NM_and_MN_over_2x_NM"] = {
            "holds": bool(aj["MX"] > aj["MN"] > aj["NM"] and aj["MN"] > 2.0 * aj["NM"]),
            "test": "MX > MN > NM and MN/NM > 2", "MN/NM": aj["MN"] / aj["NM"], "MX/MN": aj["MX"] / aj["MN"],
            "paper": {"MN/NM": 3327 / 1451, "MX/MN": 10120 / 3327},
        }
    dbl = {k: g(k, "peak_F_AT_N") / g(k, "pre_impact_F_AT_N") for k in ("MN", "MX")}
    out["impact_doubles_F_AT"] = {"holds": bool(all(1.5 <= v <= 2.5 for v in dbl.values())), "test": "1.5 <= peak/pre-impact <= 2.5 for MN and MX",
                                  **{f"{k} peak/pre-impact": v for k, v in dbl.items()}, "paper": "about 2"}
    tf = {k: sc[k]["max_trunk_forward_m"] for k in ("MN", "MX")}
    out["MX_trunk_moves_forward_less"] = {"holds": bool(tf["MX"] < tf["MN"]), "test": "max trunk_forward_m of MX < MN (to 0.2 s)",
                                          "MN_m": tf["MN"], "MX_m": tf["MX"]}
    return out


def _ratio(v, p):
    return None if v is None or p in (None, 0) else v / p


def print_table(summary: dict, stream=None) -> None:
    """The paper's numbers beside ours."""
    w = stream or sys.stdout
    b = summary["braking"]
    pb = PAPER["braking"]
    print("\nStatic braking (MN activations)          footwell     paper", file=w)
    for m in MUSCLE_NAMES:
        print(f"  {m:22s}                 {100 * b['activations'][m]:7.1f} %  {100 * pb['activations'][m]:6.1f} %", file=w)
    print(f"  forefoot (pedal) force                {b['forefoot_force_N']:8.1f} N  {pb['forefoot_force_N']:6.0f} N", file=w)
    print(f"  heel-to-toepan distance               {100 * b['heel_gap_m']:8.2f} cm {100 * pb['heel_gap_m']:6.1f} cm", file=w)
    print(f"  steady at 4 s: {b['steady']} (max joint speed {b['max_joint_speed']:.4f}, max CE speed {b['max_ce_speed']:.4f});"
          f" {b['evaluations']} simulations, {b['wall_s']:.1f} s ({b['route']} route)", file=w)
    win = summary["scenarios"]["MN"]["peak_window_s"]
    print(f"\nPeak forces in the crash phase {win[0]:.3f}-{win[1]:.3f} s (N)   footwell      paper   ratio", file=w)
    for s in ("NM", "MN", "MX"):
        for key, label in (("peak_F_RF_N", "F_RF rearfoot"), ("peak_F_AT_N", "F_AT Achilles"), ("peak_F_AJ_N", "F_AJ ankle joint"), ("peak_F_AJC_N", "F_AJC bone-on-bone")):
            v = summary["scenarios"][s].get(key)
            pk = key if key != "peak_F_AJC_N" else "peak_F_AJ_N"
            p = PAPER["scenarios"][s].get(pk)
            if v is None and p is None:
                continue
            r = _ratio(v, p)
            vs = "       -" if v is None else f"{v:9.0f}"
            ps = "      -" if p is None else f"{p:9.0f}"
            rs = "     -" if r is None else f"{r:7.2f}"
            note = "  (vs the paper's F_AJ)" if key == "peak_F_AJC_N" else ""
            print(f"  {s} {label:22s} {vs}  {ps}  {rs}{note}", file=w)
    print("\nThe paper's findings:", file=w)
    for k, v in summary["findings"].items():
        print(f"  {'holds   ' if v['holds'] else 'DOES NOT'}  {k}  ({v['test']})", file=w)


def reproduce(model, out_dir, route: str = "gradient", seed: int = 2004, quick: bool = False, sweep: bool = False,
              overwrite: bool = False, progress=None, record_timing: bool = True, workers=None, scheduler=None) -> dict:
    """Run the whole reproduction and write its files. Returns the summary dict."""
    from footwell.io.figures import SeriesOnly, draw_in_two_processes, kinematics_figure, peaks_figure, time_history_figure
    from footwell.io.output import RunDirectory, write_json
    from footwell.io.results import timeseries_file_entry, write_timeseries_csv

    progress = progress or Progress()
    run = RunDirectory(out_dir, overwrite)
    targets = BrakingTargets()
    progress(f"footwell {__version__}: static braking optimisation ({route} route)")
    routes = ["gradient", "annealing"] if route == "both" else [route]
    optima = {}
    for r in routes:
        optima[r] = run_braking(model, r, seed, quick, progress, targets)
        o = optima[r]
        progress(f"  {r} route: {o.evaluations} simulations in {o.wall_s:.1f} s: "
                 + ", ".join(f"{k} {100 * v:.1f} %" for k, v in o.activations.items() if v > 5e-4))
    main = optima[routes[0]]
    ev = main.evaluation
    pulse = default_pulse(model)
    crash_solver = replace(CRASH_SOLVER, output_interval_s=2e-4) if quick else CRASH_SOLVER
    scenarios = crash_scenarios(model, ev.end_state, main.activations, pulse=pulse, solver=crash_solver)
    results = {}
    for name, sc in scenarios.items():
        progress(f"crash {name}: simulating {sc.start_time_s:.3f}-{sc.end_time_s:.3f} s, impact at {sc.impact_time_s:.3f} s")
        results[name] = simulate(model, sc)
        progress(f"  {name}: {results[name].status} ({results[name].stats['nfev']} evaluations, {results[name].wall_s:.2f} s)")

    summary = {
        "footwell_version": __version__,
        "seed": int(seed),
        "braking": {
            "activations": {k: float(v) for k, v in main.activations.items()},
            "forefoot_force_N": ev.forefoot_force_N,
            "heel_gap_m": ev.heel_gap_m,
            "evaluations": int(main.evaluations),
            "wall_s": float(main.wall_s),
            "route": main.route,
            "success": bool(main.success),
            "message": main.message,
            "steady": bool(ev.steady),
            "max_joint_speed": ev.max_joint_speed,
            "max_ce_speed": ev.max_ce_speed,
            "rearfoot_force_N": ev.rearfoot_force_N,
            "constraint_residuals": main.constraint_residuals(targets),
            "end_state": [float(v) for v in ev.end_state],
            "joint_angles_deg": {n: float(np.degrees(v)) for n, v in zip(("hat_angle", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"), ev.end_state[2:9])},
            "targets": {"forefoot_force_N": targets.forefoot_force_N, "heel_gap_m": targets.heel_gap_m, "duration_s": targets.duration_s,
                        "max_joint_speed": targets.max_joint_speed, "max_ce_speed": targets.max_ce_speed},
            "solver": {"method": BRAKING_SOLVER.method, "rtol": BRAKING_SOLVER.rtol, "atol": BRAKING_SOLVER.atol,
                       "newton_tol": BRAKING_SOLVER.newton_tol},
        },
        "scenarios": {},
        "paper": PAPER,
        "pulse": pulse.summary(),
        "provenance": model.provenance(),
        "quick": bool(quick),
    }
    if len(optima) > 1:
        summary["braking_routes"] = {r: {"activations": o.activations, "evaluations": o.evaluations, "wall_s": o.wall_s,
                                         "forefoot_force_N": o.evaluation.forefoot_force_N, "heel_gap_m": o.evaluation.heel_gap_m,
                                         "sum": float(sum(o.activations.values())), "message": o.message}
                                     for r, o in optima.items()}
    for name, res in results.items():
        cp = crash_peaks(res, pulse.crash_phase_duration_s)
        d = cp.as_summary(has_muscles=scenarios[name].activations is not None)
        tf = res.outputs["trunk_forward_m"]
        mask = res.t <= 0.2 + 1e-9
        d["max_trunk_forward_m"] = float(np.max(tf[mask])) if mask.any() else None
        d["solver"] = res.solver
        summary["scenarios"][name] = d
        write_timeseries_csv(run.file(f"timeseries_{name}.csv"), res)
        summary.setdefault("files", {})[f"timeseries_{name}.csv"] = timeseries_file_entry(res)
    summary["findings"] = findings(summary)
    imp = scenarios["MN"].impact_time_s
    progress("figures")
    # Figs. 6-8 in a second process (only their series pickled), Figs. 9-10 here meanwhile
    series = {n: SeriesOnly(r, ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N")) for n, r in results.items()}
    paper_peak = {key: {k: v.get(key) for k, v in PAPER["scenarios"].items()} for key in ("peak_F_RF_N", "peak_F_AT_N", "peak_F_AJ_N")}
    draw_in_two_processes(
        [(time_history_figure, (series, "F_RF_N", "external rearfoot force F_RF (N)", "Fig. 6: rearfoot force",
                                run.file("fig6_rearfoot_force.png"), imp, paper_peak["peak_F_RF_N"]), {}),
         (time_history_figure, (series, "F_AT_N", "Achilles tendon force F_AT (N)", "Fig. 7: Achilles tendon force",
                                run.file("fig7_achilles_force.png"), imp, paper_peak["peak_F_AT_N"]), {}),
         (time_history_figure, (series, "F_AJ_N", "ankle joint force (N)",
                                "Fig. 8: ankle joint force F_AJ (solid) and bone-on-bone F_AJC (dashed)",
                                run.file("fig8_ankle_force.png"), imp, paper_peak["peak_F_AJ_N"]),
          dict(extra_series="F_AJC_N", extra_label="F_AJC"))],
        [(kinematics_figure, (model, results, (imp, imp + 0.04, imp + 0.08, imp + 0.12), run.file("fig9_kinematics.png")), {}),
         (peaks_figure, (summary["scenarios"], PAPER["scenarios"], run.file("fig10_peaks.png")), {})])
    if sweep:
        from footwell.experiments.sweep import activation_sweep, write_sweep

        progress("activation sweep (a study on the embedded dask cluster; its table in sweep/)")
        sw, _ = activation_sweep(model, run.file("sweep"), braking_optimum=main, workers=workers, scheduler=scheduler,
                                 record_timing=record_timing)
        write_sweep(run.path, sw)
        summary["sweep"] = {"levels": sw["levels"], "files": ["sweep_activation.csv", "fig11_activation_sweep.png", "sweep/samples.parquet"]}
    from footwell.io.output import without_timing

    write_json(run.file("summary.json"), summary if record_timing else without_timing(summary))
    run.complete()
    progress(f"done: {run.path}")
    return summary


def run_reproduction(model, args) -> int:
    route = {"fast": "gradient"}.get(args.route, args.route)
    summary = reproduce(model, args.out, route=route, seed=args.seed, quick=args.quick, sweep=args.sweep, overwrite=args.overwrite,
                        record_timing=not args.no_timing, workers=getattr(args, "workers", None), scheduler=getattr(args, "scheduler", None))
    print_table(summary)
    print(f"\nwritten: {args.out}/summary.json, timeseries_*.csv, fig6-fig10")
    failed = [k for k, v in summary["scenarios"].items() if v["status"] != "success"]
    return 3 if failed else 0


__all__ = ["PAPER", "reproduce", "run_reproduction", "print_table", "findings"]
