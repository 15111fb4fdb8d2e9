"""How do the foot and ankle peaks grow with toepan intrusion, and does its timing matter?

Runs the study examples/studies/toepan_intrusion.toml (the study engine, dask.distributed): the
paper's NM, MN and MX crashes with the toepan (the pedal) and the floorpan pushed rearward by
0-20 cm along a 60 ms C2 ramp that starts 0-60 ms after the impact. Then draws the peaks
against the magnitude, one line per onset, and the time histories of the MN crash at 0, 10 and
20 cm; and simulates examples/toepan_intrusion.toml (13 cm from an EV5 test file's displacement
curve) beside the analytic ramp of the same size.

    python examples/intrusion_study.py docs/figures/intrusion

Writes into OUTDIR: study/ (the study's own outputs: samples.parquet, summary.json, figures),
intrusion.csv and intrusion.md (every sample's peaks, and each peak's change from no intrusion),
file_vs_ramp.md, fig_intrusion_peaks.png, fig_intrusion_time_histories.png.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
STUDY = HERE / "studies" / "toepan_intrusion.toml"
SCENARIO = HERE / "toepan_intrusion.toml"
FORCES = (("F_RF", "rearfoot F_RF"), ("F_AT", "Achilles tendon F_AT"), ("F_AJ", "ankle hinge F_AJ"), ("F_AJC", "ankle bone-on-bone F_AJC"))
CRASHES = ("NM", "MN", "MX")


def run(out: Path, workers: int | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from footwell.experiments.crash import crash_peaks, crash_scenarios, default_pulse
    from footwell.experiments.reproduce import run_braking
    from footwell.experiments.study import run_study
    from footwell.io.output import save_figure, write_text
    from footwell.io.scenario_file import intrusion_options, load_scenario
    from footwell.io.pulse_files import read_intrusion
    from footwell.io.study_file import load_study
    from footwell.model.model import load_model
    from footwell.simulation import simulate

    model = load_model()
    out.mkdir(parents=True, exist_ok=True)
    res = run_study(load_study(STUDY), out / "study", model, workers=workers, overwrite=True, progress=False, record_timing=False)
    if res.status != "success":
        raise SystemExit(f"study {res.status}: {res.message}")
    d = pd.read_parquet(out / "study" / "samples.parquet")
    if (d.status != "success").any():
        raise SystemExit(f"failed samples:\n{d[d.status != 'success'][['crash', 'magnitude_m', 'onset_s', 'message']]}")
    d = d.sort_values(["crash", "onset_s", "magnitude_m"])
    cols = ["crash", "magnitude_m", "onset_s"] + [f"peak_{f}_N" for f, _ in FORCES] + [f"time_of_peak_{f}_s" for f, _ in FORCES]
    table = d[cols + ["max_toepan_intrusion_rearward_m"]].copy()
    for f, _ in FORCES:
        zero = d[d.magnitude_m == 0.0].set_index(["crash", "onset_s"])[f"peak_{f}_N"]
        table[f"change_{f}"] = [p / zero[(c, o)] - 1 if np.isfinite(p) else np.nan for c, o, p in zip(d.crash, d.onset_s, d[f"peak_{f}_N"])]
    write_text(out / "intrusion.csv", table.to_csv(index=False, float_format="%.6g"))

    # the table in the docs: onset 20 ms (the parameter file's), every magnitude; and the range over onsets at 20 cm
    md = ["| crash | intrusion (cm) | F_RF (N) | F_AT (N) | F_AJ (N) | F_AJC (N) | change from 0 cm: F_RF, F_AT, F_AJ, F_AJC |",
          "|---|---:|---:|---:|---:|---:|---|"]
    for _, r in table[table.onset_s == 0.02].iterrows():
        pk = " | ".join("" if not np.isfinite(r[f"peak_{f}_N"]) else f"{r[f'peak_{f}_N']:.0f}" for f, _ in FORCES)
        ch = ", ".join("-" if not np.isfinite(r[f"change_{f}"]) else f"{100 * r[f'change_{f}']:+.0f} %" for f, _ in FORCES)
        md.append(f"| {r['crash']} | {100 * r['magnitude_m']:.1f} | {pk} | {ch} |")
    md += ["", "| crash | peak at 20 cm | onset 0 ms | 20 ms | 40 ms | 60 ms |", "|---|---|---:|---:|---:|---:|"]
    for c in CRASHES:
        for f, _ in FORCES:
            s = table[(table.crash == c) & (table.magnitude_m == 0.2)].sort_values("onset_s")[f"peak_{f}_N"]
            if np.all(np.isfinite(s)):
                md.append(f"| {c} | {f} (N) | " + " | ".join(f"{v:.0f}" for v in s) + " |")
    write_text(out / "intrusion.md", "\n".join(md) + "\n")
    print("\n".join(md))

    onsets = sorted(d.onset_s.unique())
    colors = plt.cm.viridis(np.linspace(0, 0.85, len(onsets)))
    fig, axes = plt.subplots(len(FORCES), len(CRASHES), figsize=(11, 10), sharex=True)
    for i, (f, title) in enumerate(FORCES):
        for j, c in enumerate(CRASHES):
            ax = axes[i, j]
            s = d[d.crash == c]
            if not np.isfinite(s[f"peak_{f}_N"]).any():
                ax.text(0.5, 0.5, f"no {f}: no muscles in {c}", ha="center", va="center", transform=ax.transAxes, fontsize=8, color="0.4")
                ax.set_yticks([])
            else:
                for o, col in zip(onsets, colors):
                    so = s[s.onset_s == o]
                    ax.plot(100 * so.magnitude_m, so[f"peak_{f}_N"] / 1000, "o-", ms=3, color=col, label=f"onset {1000 * o:.0f} ms")
                ax.axvspan(10, 17, color="0.92", zorder=0)
            if i == 0:
                ax.set_title(c, fontsize=10)
            if j == 0:
                ax.set_ylabel(f"{title}\npeak (kN)", fontsize=8)
            if i == len(FORCES) - 1:
                ax.set_xlabel("toepan intrusion (cm rearward)")
    axes[0, 1].legend(fontsize=7, title="after the impact", title_fontsize=7)
    fig.suptitle("Crash-phase peaks against toepan intrusion (60 ms C2 ramp; grey: 10-17 cm, 1990s offset tests)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "fig_intrusion_peaks.png")
    plt.close(fig)

    # time histories: MN at 0, 10 and 20 cm (onset 20 ms), and the EV5 file's 13 cm beside a 13 cm ramp
    opt = run_braking(model)
    pulse = default_pulse(model)
    t_imp = float(model.params["pulse"]["timing"]["impact_time_s"])
    runs = {}
    for cm in (0.0, 10.0, 20.0):
        m = model.with_overrides({"intrusion.toepan.enabled": True, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True,
                                  "contact.corner_contact.enabled": True,
                                  "intrusion.toepan.rearward_m": cm / 100, "intrusion.toepan.duration_s": 0.06})
        runs[f"ramp {cm:.0f} cm"] = simulate(m, crash_scenarios(m, opt.evaluation.end_state, opt.activations)["MN"])
    sf = load_scenario(SCENARIO)
    measured = read_intrusion(sf.intrusion["file"], **intrusion_options(sf))
    m_file = model.with_overrides(sf.overrides())  # [intrusion] switches the corner contact on
    runs["EV5 file (13 cm)"] = simulate(m_file, replace(crash_scenarios(m_file, opt.evaluation.end_state, opt.activations)["MN"], intrusion=measured))
    m13 = model.with_overrides({"intrusion.toepan.enabled": True, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True,
                                  "contact.corner_contact.enabled": True})
    runs["ramp 13 cm (parameter file)"] = simulate(m13, crash_scenarios(m13, opt.evaluation.end_state, opt.activations)["MN"])
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), sharex=True)
    cmp = ["| MN crash | intrusion (cm) | F_RF (N) | F_AT (N) | F_AJ (N) | F_AJC (N) |", "|---|---:|---:|---:|---:|---:|"]
    for name, r in runs.items():
        assert r.success, r.message
        ms = 1000 * (r.t - t_imp)
        style = "--" if "file" in name else ":" if "parameter" in name else "-"
        axes[0].plot(ms, 100 * r.outputs["toepan_intrusion_rearward_m"], style, label=name)
        for ax, f in zip(axes[1:], ("F_RF", "F_AT", "F_AJC")):
            ax.plot(ms, r.outputs[f"{f}_N"] / 1000, style)
        p = crash_peaks(r, pulse.duration_s).peaks
        cmp.append(f"| {name} | {100 * np.max(r.outputs['toepan_intrusion_rearward_m']):.1f} | "
                   + " | ".join(f"{p[f'{f}_N']:.0f}" for f, _ in FORCES) + " |")
    for ax, lab in zip(axes, ("toepan intrusion (cm rearward)", "rearfoot force F_RF (kN)", "Achilles tendon force F_AT (kN)",
                              "bone-on-bone ankle force F_AJC (kN)")):
        ax.set_ylabel(lab)
        ax.set_xlabel("time after the impact (ms)")
        ax.set_xlim(-20, 200)
        ax.axvspan(0, 1000 * pulse.duration_s, color="0.95", zorder=0)
    axes[0].legend(fontsize=7)
    fig.suptitle("MN crash with toepan intrusion (grey: the crash phase; onset 20 ms, 60 ms ramp; dashed: the EV5 file)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "fig_intrusion_time_histories.png")
    plt.close(fig)
    write_text(out / "file_vs_ramp.md", "\n".join(cmp) + "\n")
    print("\n" + "\n".join(cmp))
    print(f"written: {out}/intrusion.csv, intrusion.md, file_vs_ramp.md, fig_intrusion_peaks.png, fig_intrusion_time_histories.png, study/")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path, nargs="?", default=Path("docs/figures/intrusion"))
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    run(a.out, a.workers)


if __name__ == "__main__":
    main()
