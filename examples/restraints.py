"""The restraint options beyond the paper (issue 13, part 3) on the paper's three crashes.

Hardin et al. 2004 modelled the belts as undamped, tension-only springs and the seat back with
two points on the torso. After the crash pulse the occupant rebounds off the belts and, from
about 0.22 s, the pelvis passes through the seat back (docs/reproduction.md, section 2). This
example runs NM, MN and MX (the paper's Figs. 6-8 crashes, from the static-braking optimum) with
the paper's restraints, with each option alone (belt damping, pretensioner, load limiter, pelvis
contact on the seat back, with the restraints file's default values) and with all four, and
shows what each does to the crash-phase peaks and to the late-phase artefact.

Run (about a minute on two cores, most of it numba's first compilation and the braking
optimisation):
    python examples/restraints.py docs/figures/restraints

Prints the tables (markdown, stdout) and writes into OUTDIR: restraints.csv (one row per option
set and crash), restraints.md (the same tables), restraints.json (settings, command, rows),
restraints_hip_clearance.png, restraints_time_histories.png, restraints_peaks.png,
restraints_kinematics.png. docs/restraints.md shows and explains them.

Peaks are the paper's: F_RF, F_AT, F_AJ, F_AJC over the crash phase (impact to the end of the
pulse); "whole run" is the maximum from the impact to 0.3 s, which includes the rebound. The
late phase: the deepest seat penetration (pan, back and pelvis points), the most negative
clearance of the pelvis point and of the hip joint centre from the seat-back line (the hip
behind the line: the pelvis has passed through the seat back), and the HAT's rebound (how far
its centre of mass travels back, relative to the car, past its position at the impact).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from footwell.experiments.braking import BrakingTargets, optimise_gradient, simulate_braking
from footwell.experiments.crash import PEAK_SERIES, crash_peaks, crash_scenarios, default_pulse, late_phase, seat_back_clearance
from footwell.experiments.reproduce import GRADIENT_START
from footwell.io.output import save_figure, write_csv, write_json, write_text
from footwell.model.model import load_model
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import design_state, simulate

CRASHES = ("NM", "MN", "MX")
OPTIONS = ("belt_damping", "pretensioner", "load_limiter", "pelvis_back_contact")
#: option sets: the paper's restraints, each option alone, all four
CONFIGS = {"paper": {}, **{o: {f"restraints.{o}.enabled": True} for o in OPTIONS}, "all": {f"restraints.{o}.enabled": True for o in OPTIONS}}
LABELS = {"paper": "paper (none)", "belt_damping": "belt damping", "pretensioner": "pretensioner", "load_limiter": "load limiter",
          "pelvis_back_contact": "pelvis contact", "all": "all four"}
COLORS = {"paper": "black", "belt_damping": "tab:blue", "pretensioner": "tab:orange", "load_limiter": "tab:green",
          "pelvis_back_contact": "tab:purple", "all": "tab:red"}
COMMAND = "python examples/restraints.py docs/figures/restraints"

COLUMNS = (["config", "crash", "status"] + [f"peak_{k}" for k in PEAK_SERIES] + [f"whole_run_{k}" for k in PEAK_SERIES]
           + ["max_shoulder_belt_N", "max_lap_belt_N", "max_penetration_seat_m", "min_pelvis_back_gap_m", "min_hip_back_gap_m",
              "pelvis_through_seat_back", "hat_rebound_m", "max_trunk_forward_m", "late_max_lap_belt_N", "seat_pan_unloaded_s"])


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def braking_state(model, base, base_opt):
    """The braking optimum for ``model``: the base model's, when a braking simulation with its
    activations ends in exactly the same state in both models (the belt options act only in
    crashes; the pelvis point is placed clear of every braking posture); else solved again."""
    a = np.array([base_opt.activations[m] for m in MUSCLE_NAMES])
    ev = simulate_braking(model, a, design_state(model), BrakingTargets())
    ev0 = simulate_braking(base, a, design_state(base), BrakingTargets())
    if np.array_equal(ev.end_state, ev0.end_state):
        return base_opt.evaluation.end_state, dict(base_opt.activations), True
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    return opt.evaluation.end_state, dict(opt.activations), False


def run(base) -> tuple[list, dict, dict]:
    log("braking optimisation (the paper's targets: 400 N forefoot force, 5 cm heel gap)")
    opt = optimise_gradient(base, BrakingTargets(), start=GRADIENT_START)
    log("  " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in opt.activations.items() if v > 5e-4))
    rows, results, notes = [], {}, {}
    for name, overrides in CONFIGS.items():
        model = base.with_overrides(overrides) if overrides else base
        x_b, act, same = braking_state(model, base, opt)
        notes[name] = "braking state identical to the paper model's" if same else "braking optimum solved again"
        pulse = default_pulse(model)
        scen = crash_scenarios(model, x_b, act, pulse=pulse)
        for crash in CRASHES:
            r = simulate(model, scen[crash])
            cp = crash_peaks(r, pulse.crash_phase_duration_s)
            results[(name, crash)] = (model, r, cp)
            lp = late_phase(model, r)
            after = r.t >= r.impact_time_s - 1e-12
            tf = r.outputs["trunk_forward_m"][r.t <= 0.2 + 1e-9]
            na = crash == "NM"
            row = {"config": name, "crash": crash, "status": r.status}
            for k in PEAK_SERIES:
                row[f"peak_{k}"] = None if (na and k == "F_AT_N") else cp.peaks[k]
                row[f"whole_run_{k}"] = None if (na and k == "F_AT_N") else cp.peaks_whole_run[k]
            row["max_shoulder_belt_N"] = float(r.outputs["F_shoulder_belt_N"][after].max())
            row["max_lap_belt_N"] = float(r.outputs["F_lap_belt_N"][after].max())
            row.update(lp)
            row["max_trunk_forward_m"] = float(tf.max())
            # after the crash phase: the lap belt's largest tension, and when the thighs first
            # leave the seat pan (the rebound lifts the pelvis; None if they never do)
            late = r.t > cp.window_s[1] + 1e-12
            row["late_max_lap_belt_N"] = float(r.outputs["F_lap_belt_N"][late].max()) if late.any() else None
            pan = r.outputs["seat_pan_r_Fn_N"] + r.outputs["seat_pan_l_Fn_N"]
            off = np.flatnonzero(late & (pan <= 0.0))
            row["seat_pan_unloaded_s"] = float(r.t[off[0]]) if off.size else None
            rows.append(row)
            log(f"{name:20s} {crash}: {r.status}, F_RF {cp.peaks['F_RF_N']:.0f} N, hip clearance min {100 * lp['min_hip_back_gap_m']:+.1f} cm")
    return rows, results, notes


def belt_inputs(results: dict) -> dict:
    """The belts' numbers the options use, in the MN crash with all four on (from make_inputs)."""
    from footwell.simulation import belt_stiffness, make_inputs

    model, r, _ = results[("all", "MN")]
    sc = crash_scenarios(model, r.x[0], {}, pulse=default_pulse(model))["MN"]
    inp = make_inputs(model, sc, r.x[0])
    k = belt_stiffness(model, inp.belt_rest)
    return {"belts": ["lap", "shoulder"], "rest_length_m": inp.belt_rest, "stiffness_N_per_m": k, "damping_N_s_per_m": inp.belt_damping,
            "damping_over_stiffness_s": inp.belt_damping / k, "hat_mass_kg": float(model.arrays.seg_mass[0]),
            "pretension_pull_in_m": inp.pretension_pull_in, "largest_pretension_N": inp.pretension_pull_in * k,
            "pretension_fires_s": inp.pretension_t_fire, "pretension_stroke_s": inp.pretension_duration,
            "force_limit_N": [None if not np.isfinite(v) else float(v) for v in inp.belt_force_limit]}


def _n(v, fmt="{:.0f}"):
    return "—" if v is None else fmt.format(v)


def tables(rows: list) -> str:
    out = ["**Crash-phase peaks** (N; impact 0.064 s to the end of the pulse, 0.164 s; in brackets the change from the paper model's)", ""]
    out.append("| option set | crash | F_RF | F_AT | F_AJ | F_AJC |")
    out.append("|---|---|---:|---:|---:|---:|")
    ref = {(r["crash"]): r for r in rows if r["config"] == "paper"}
    for r in rows:
        cells = []
        for k in PEAK_SERIES:
            v, b = r[f"peak_{k}"], ref[r["crash"]][f"peak_{k}"]
            if v is None:
                cells.append("—")
            elif r["config"] == "paper":
                cells.append(f"{v:.0f}")
            else:
                cells.append(f"{v:.0f} ({100 * (v - b) / b:+.1f} %)")
        out.append(f"| {LABELS[r['config']]} | {r['crash']} | " + " | ".join(cells) + " |")
    out += ["", "**Late phase** (impact to 0.3 s): whole-run maxima (N), belts (N), when the thighs first leave the seat pan after the "
            "pulse, seat penetration (cm), least clearances from the seat-back line (cm, negative: behind it), HAT rebound (cm)", ""]
    out.append("| option set | crash | F_RF | F_AT | F_AJ | F_AJC | shoulder belt | lap belt: max, after the pulse | thighs leave the seat pan (s) "
               "| seat penetration | pelvis point | hip | pelvis through the seat back | HAT rebound |")
    out.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|---:|")
    for r in rows:
        out.append(f"| {LABELS[r['config']]} | {r['crash']} | " + " | ".join(_n(r[f"whole_run_{k}"]) for k in PEAK_SERIES)
                   + f" | {r['max_shoulder_belt_N']:.0f} | {r['max_lap_belt_N']:.0f}, {_n(r['late_max_lap_belt_N'])}"
                   f" | {_n(r['seat_pan_unloaded_s'], '{:.3f}')} | {100 * r['max_penetration_seat_m']:.1f}"
                   f" | {100 * r['min_pelvis_back_gap_m']:+.1f} | {100 * r['min_hip_back_gap_m']:+.1f}"
                   f" | {'yes' if r['pelvis_through_seat_back'] else 'no'} | {100 * r['hat_rebound_m']:.1f} |")
    return "\n".join(out) + "\n"


def figures(results: dict, out: Path) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from footwell.io.figures import draw_driver

    paths = []
    # 1. the hip's clearance from the seat back: below zero the pelvis is behind the seat-back line
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, crash in zip(axes, CRASHES):
        for name in CONFIGS:
            model, r, _ = results[(name, crash)]
            ax.plot(r.t, 100 * seat_back_clearance(model, r), color=COLORS[name], lw=2.2 if name in ("paper", "all") else 1.2, label=LABELS[name])
        ax.axhline(0.0, color="grey", ls="--", lw=1)
        ax.axvline(r.impact_time_s, color="grey", ls=":", lw=1)
        ax.axvspan(r.impact_time_s, r.impact_time_s + 0.1, color="0.93", zorder=0)
        ax.set_title(f"{crash}: hip joint centre, clearance from the seat back", fontsize=9)
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("clearance (cm; < 0: behind the seat-back line)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    paths.append(save_figure(fig, out / "restraints_hip_clearance.png"))
    plt.close(fig)
    # 2. time histories: rearfoot force, shoulder and lap belt
    series = (("F_RF_N", "F_RF rearfoot (N)"), ("F_AJC_N", "F_AJC bone-on-bone (N)"), ("F_shoulder_belt_N", "shoulder belt (N)"),
              ("F_lap_belt_N", "lap belt (N)"))
    fig, axes = plt.subplots(len(series), 3, figsize=(13, 2.3 * len(series)), sharex=True)
    for j, crash in enumerate(CRASHES):
        for i, (key, label) in enumerate(series):
            ax = axes[i, j]
            for name in CONFIGS:
                _, r, _ = results[(name, crash)]
                ax.plot(r.t, r.outputs[key], color=COLORS[name], lw=1.8 if name in ("paper", "all") else 1.0, label=LABELS[name])
            ax.axvspan(r.impact_time_s, r.impact_time_s + 0.1, color="0.93", zorder=0)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if i == 0:
                ax.set_title(crash, fontsize=10)
        axes[-1, j].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Forces with each restraint option (grey: the crash phase, where the paper's peaks are taken)", fontsize=10)
    fig.tight_layout()
    paths.append(save_figure(fig, out / "restraints_time_histories.png"))
    plt.close(fig)
    # 3. crash-phase and whole-run peaks relative to the paper model's
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.2), sharey="row")
    names = [n for n in CONFIGS if n != "paper"]
    width = 0.8 / len(names)
    for j, crash in enumerate(CRASHES):
        keys = [k for k in PEAK_SERIES if not (crash == "NM" and k == "F_AT_N")]
        for i, (which, title) in enumerate((("peaks", "crash-phase peak"), ("peaks_whole_run", "whole-run maximum"))):
            ax = axes[i, j]
            for n_i, name in enumerate(names):
                p, p0 = results[(name, crash)][2], results[("paper", crash)][2]
                ratio = [getattr(p, which)[k] / getattr(p0, which)[k] for k in keys]
                ax.bar(np.arange(len(keys)) + (n_i - (len(names) - 1) / 2) * width, ratio, width, color=COLORS[name], label=LABELS[name])
            ax.axhline(1.0, color="black", lw=1)
            ax.set_xticks(range(len(keys)), [k[:-2] for k in keys])
            ax.set_title(f"{crash}: {title}", fontsize=9)
            if j == 0:
                ax.set_ylabel("relative to the paper's restraints")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(names), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    paths.append(save_figure(fig, out / "restraints_peaks.png"))
    plt.close(fig)
    # 4. MN at 0.22, 0.26 and 0.30 s: the paper's restraints and all four options
    times = (0.22, 0.26, 0.30)
    fig, axes = plt.subplots(2, len(times), figsize=(3.4 * len(times), 6.0))
    for row, name in enumerate(("paper", "all")):
        model, r, _ = results[(name, "MN")]
        for col, t in enumerate(times):
            ax = axes[row, col]
            i = int(np.argmin(np.abs(r.t - t)))
            d = r.outputs["vehicle_x_m"][i]
            draw_driver(ax, model, r.x[i], vehicle_dx=d, show_points=True, show_muscles=False)
            ax.set_xlim(-0.6 + d, 1.35 + d)
            ax.set_ylim(-0.45, 0.95)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"MN, {LABELS[name]}, t = {r.t[i]:.2f} s", fontsize=9)
    fig.suptitle("The rebound in the car's frame: with the paper's restraints the pelvis ends behind the seat back", fontsize=10)
    fig.tight_layout()
    paths.append(save_figure(fig, out / "restraints_kinematics.png"))
    plt.close(fig)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("outdir", type=Path)
    args = ap.parse_args(argv)
    out = args.outdir
    out.mkdir(parents=True, exist_ok=True)
    base = load_model()
    rows, results, notes = run(base)
    text = tables(rows)
    print(text)
    write_csv(out / "restraints.csv", COLUMNS, rows)
    write_text(out / "restraints.md", f"Made by `{COMMAND}`.\n\n" + text)
    settings = {name: {k: v for k, v in block.items() if k not in ("source", "assumption")}
                for name, block in base.params["restraints"].items()}
    write_json(out / "restraints.json", {"command": COMMAND, "option_sets": CONFIGS, "defaults_when_on": settings, "braking": notes,
                                         "belt_inputs_MN_all": belt_inputs(results), "columns": COLUMNS, "rows": rows})
    for p in figures(results, out):
        log(f"wrote {p}")
    return 0 if all(r["status"] == "success" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
