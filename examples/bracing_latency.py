"""Does bracing that starts after the impact change the foot and ankle peaks?

Runs the study examples/studies/bracing_latency.toml (the study engine, dask.distributed): the
paper's MN (braking activations throughout) and MX (all muscles fully active from before the
impact), and "late_brace": braking as in MN, then every muscle's excitation steps to 1 at a
latency after the impact, and activation follows through first-order dynamics (gait2d,
van den Bogert 2010; Thelen 2003). Then draws the peaks against the latency, and the time
histories of a few latencies (four single simulations).

    python examples/bracing_latency.py docs/figures/bracing
    python examples/bracing_latency.py OUTDIR --convergence     (and the solver-convergence check)

Writes into OUTDIR: study/ (the study's own outputs: samples.parquet, summary.json, figures),
bracing.csv and bracing.md (the peaks and each peak's fraction of the way from MN to MX),
fig_bracing_peaks.png, fig_bracing_time_histories.png.

--convergence: bracing at 30 ms with a 20 ms rise, both laws, simulated with the default crash
tolerances, 100x tighter, and 100x tighter with the activation table's spacing halved; prints the
relative change of every peak and writes convergence.json (exit code 1 if a change exceeds 1e-3).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

STUDY = Path(__file__).parent / "studies" / "bracing_latency.toml"
FORCES = (("F_RF", "rearfoot F_RF"), ("F_AT", "Achilles tendon F_AT"), ("F_AJ", "ankle hinge F_AJ"), ("F_AJC", "ankle bone-on-bone F_AJC"))
#: latency ranges of crash-data.md section 7 (general knowledge, medium confidence)
RANGES = (("stretch reflex", 0.030, 0.050), ("startle", 0.060, 0.100))


def run(out: Path, workers: int | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from footwell.experiments.crash import crash_peaks, crash_scenarios, default_pulse
    from footwell.experiments.reproduce import run_braking
    from footwell.experiments.study import run_study
    from footwell.io.output import save_figure, write_text
    from footwell.io.study_file import load_study
    from footwell.model.model import load_model
    from footwell.model.schema import MUSCLE_NAMES
    from footwell.physics.activation_dynamics import ActivationDynamics, excitation_history
    from footwell.simulation import simulate

    model = load_model()
    out.mkdir(parents=True, exist_ok=True)
    res = run_study(load_study(STUDY), out / "study", model, workers=workers, overwrite=True, progress=False, record_timing=False)
    if res.status != "success":
        raise SystemExit(f"study {res.status}: {res.message}")
    d = pd.read_parquet(out / "study" / "samples.parquet")
    mn = d[d.crash == "MN"].iloc[0]
    mx = d[d.crash == "MX"].iloc[0]
    late = d[d.crash == "late_brace"].sort_values(["latency", "law"])

    rows = []
    for _, r in late.iterrows():
        row = {"law": r["law"], "latency_ms": 1000 * r["latency"]}
        for f, _ in FORCES:
            p = r[f"peak_{f}_N"]
            row[f"peak_{f}_N"] = p
            row[f"fraction_{f}"] = (p - mn[f"peak_{f}_N"]) / (mx[f"peak_{f}_N"] - mn[f"peak_{f}_N"])
        rows.append(row)
    table = pd.DataFrame(rows)
    ref = pd.DataFrame([{"law": c, "latency_ms": np.nan, **{f"peak_{f}_N": s[f"peak_{f}_N"] for f, _ in FORCES},
                         **{f"fraction_{f}": v for f, _ in FORCES}} for c, s, v in (("MN", mn, 0.0), ("MX", mx, 1.0))])
    full = pd.concat([ref, table], ignore_index=True)
    write_text(out / "bracing.csv", full.to_csv(index=False, float_format="%.6g"))
    md = ["| excitation | latency (ms) | F_RF (N) | F_AT (N) | F_AJ (N) | F_AJC (N) | fraction of MN→MX: F_RF, F_AT, F_AJ, F_AJC |",
          "|---|---:|---:|---:|---:|---:|---|"]
    for _, r in full.iterrows():
        lat = "" if np.isnan(r["latency_ms"]) else f"{r['latency_ms']:.0f}"
        fr = ", ".join(f"{round(r[f'fraction_{f}'], 2) + 0.0:.2f}" for f, _ in FORCES)  # + 0.0: no "-0.00"
        md.append(f"| {r['law']} | {lat} | " + " | ".join(f"{r[f'peak_{f}_N']:.0f}" for f, _ in FORCES) + f" | {fr} |")
    write_text(out / "bracing.md", "\n".join(md) + "\n")
    print("\n".join(md))

    t_imp = float(model.params["pulse"]["timing"]["impact_time_s"])
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (f, title) in zip(axes.flat, FORCES):
        for name, lo, hi in RANGES:
            ax.axvspan(1000 * lo, 1000 * hi, color="0.9", zorder=0)
            ax.text(1000 * (lo + hi) / 2, 0.02, name, transform=ax.get_xaxis_transform(), ha="center", fontsize=7, color="0.4")
        for law, style in (("gait2d", "o-"), ("thelen2003", "s--")):
            s = table[table.law == law]
            ax.plot(s.latency_ms, s[f"peak_{f}_N"] / 1000, style, ms=4, label=f"bracing after the impact ({law})")
        ax.axhline(mn[f"peak_{f}_N"] / 1000, color="k", lw=1, ls=":", label="MN (braking activations throughout)")
        ax.axhline(mx[f"peak_{f}_N"] / 1000, color="k", lw=1, ls="-.", label="MX (fully active from before the impact)")
        ax.axvline(1000 * (mn[f"time_of_peak_{f}_s"] - t_imp), color="tab:red", lw=0.8, alpha=0.6)
        ax.set_title(title + " (red: MN's peak time)", fontsize=9)
        ax.set_ylabel("crash-phase peak (kN)")
    for ax in axes[1]:
        ax.set_xlabel("latency of the bracing excitation after the impact (ms)")
    axes[0, 0].legend(fontsize=7, loc="center right")
    fig.suptitle("Peaks against the latency of bracing after the impact (default pulse, 35 km/h)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "fig_bracing_peaks.png")
    plt.close(fig)

    # time histories of a few latencies (gait2d)
    opt = run_braking(model)
    sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)
    a_mn = np.array([opt.activations[m] for m in MUSCLE_NAMES])
    dyn = ActivationDynamics.from_params(model.params, "gait2d")
    runs = {"MN": simulate(model, sc["MN"]), "MX": simulate(model, sc["MX"])}
    for lat in (0.0, 0.03, 0.06, 0.1):
        h = excitation_history("bracing", a_mn, np.ones(6), impact_time_s=t_imp, latency_s=lat, rise_s=0.0)
        runs[f"brace {1000 * lat:.0f} ms"] = simulate(model, replace(sc["MN"], name="brace", excitation=h, activation_dynamics=dyn))
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharex=True)
    for name, r in runs.items():
        style = ":" if name == "MN" else "-." if name == "MX" else "-"
        color = "k" if name in ("MN", "MX") else None
        ms = 1000 * (r.t - t_imp)
        axes[0].plot(ms, r.outputs["activation_soleus"], style, color=color, label=name)
        axes[1].plot(ms, r.outputs["F_AT_N"] / 1000, style, color=color)
        axes[2].plot(ms, r.outputs["F_AJC_N"] / 1000, style, color=color)
        assert crash_peaks(r, default_pulse(model).duration_s).status == "success"
    for ax, lab in zip(axes, ("soleus activation", "Achilles tendon force F_AT (kN)", "bone-on-bone ankle force F_AJC (kN)")):
        ax.set_ylabel(lab)
        ax.set_xlabel("time after the impact (ms)")
        ax.set_xlim(-20, 150)
        ax.axvspan(0, 1000 * default_pulse(model).duration_s, color="0.95", zorder=0)
    axes[0].legend(fontsize=7)
    fig.suptitle("Bracing after the impact, gait2d activation dynamics (grey: the crash phase)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "fig_bracing_time_histories.png")
    plt.close(fig)
    print(f"written: {out}/bracing.csv, bracing.md, fig_bracing_peaks.png, fig_bracing_time_histories.png, study/")


def convergence(out: Path) -> bool:
    """The solver and table convergence of a bracing crash; True if every change is below 1e-3."""
    from footwell.experiments.crash import crash_peaks, crash_scenarios, default_pulse
    from footwell.experiments.reproduce import run_braking
    from footwell.io.output import write_json
    from footwell.model.model import load_model
    from footwell.model.schema import MUSCLE_NAMES
    from footwell.physics.activation_dynamics import ActivationDynamics, excitation_history
    from footwell.simulation import simulate

    model = load_model()
    opt = run_braking(model)
    sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)["MN"]
    a_mn = np.array([opt.activations[m] for m in MUSCLE_NAMES])
    t_imp = sc.impact_time_s
    dur = default_pulse(model).duration_s
    rows, worst = [], 0.0
    print("| law | peak | default (N) | 100x tighter (N) | change | + table spacing / 2 (N) | change |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for law in ("gait2d", "thelen2003"):
        h = excitation_history("bracing", a_mn, np.ones(6), impact_time_s=t_imp, latency_s=0.03, rise_s=0.02)
        base = replace(sc, name="brace", excitation=h, activation_dynamics=ActivationDynamics.from_params(model.params, law))
        runs = [base, replace(base, solver=base.solver.tightened(100.0)),
                replace(base, solver=base.solver.tightened(100.0), activation_grid_s=base.activation_grid_s / 2)]
        p = [crash_peaks(simulate(model, r), dur).peaks for r in runs]
        for k in p[0]:
            c1 = abs(p[1][k] / p[0][k] - 1)
            c2 = abs(p[2][k] / p[1][k] - 1)
            worst = max(worst, c1, c2)
            rows.append({"law": law, "peak": k, "default_N": p[0][k], "tight_N": p[1][k], "tight_half_grid_N": p[2][k],
                         "change_tolerance": c1, "change_grid": c2})
            print(f"| {law} | {k} | {p[0][k]:.2f} | {p[1][k]:.2f} | {c1:.1e} | {p[2][k]:.2f} | {c2:.1e} |")
    print(f"\nworst relative change {worst:.1e} ({'below' if worst < 1e-3 else 'ABOVE'} 1e-3)")
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "convergence.json", {"command": "python examples/bracing_latency.py OUTDIR --convergence", "rows": rows, "worst": worst})
    return worst < 1e-3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path, nargs="?", default=Path("docs/figures/bracing"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--convergence", action="store_true", help="only the solver-convergence check")
    a = ap.parse_args()
    if a.convergence:
        raise SystemExit(0 if convergence(a.out) else 1)
    run(a.out, a.workers)


if __name__ == "__main__":
    main()
