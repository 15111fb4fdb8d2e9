"""Do the crash peaks with toepan intrusion converge? The solver check of docs/model.md section 9.5.

For each intrusion case below, the paper's three crashes (NM, MN, MX; default pulse, from the
braking optimum) are simulated twice: with the default braking and crash tolerances, and with both
tightened 100x (the braking state re-solved at the tighter tolerance too). Prints every
crash-phase peak (F_RF, F_AT, F_AJ, F_AJC; NM has no F_AT) at both, its relative change, the
whole-run peaks' worst change for information, and the worst crash-phase change per case.

    python examples/intrusion_convergence.py
    python examples/intrusion_convergence.py --json OUT.json    (and writes the rows)

Exit code 1 if a crash-phase peak moves by its bound or more: 1e-3 for every peak (KNOWN, for
exceptions, is empty since the corner contact, see CORNER).
tests/integration/test_intrusion_convergence.py runs the same cases (CASES) with the same bounds.

Every case has the corner contact at the toepan-floorpan junction on (``contact.corner_contact``,
docs/model.md section 5), which is off by default.

Cases (every one starts at the impact's clock, as the option does):

* ``toepan_17cm_floorpan``: the analytic C2 ramp of the intrusion file (onset 20 ms after the
  impact, 60 ms long), 0.17 m rearward (the 1995 Taurus test's largest footwell value, centre
  17 cm), the floorpan moving with the toepan;
* ``rotation``: 0.13 m rearward, 0.02 m up and 8 deg toe-up about the toepan's lower end, the
  floorpan with it (one rigid body turning about the junction);
* ``ev5_file``: the intrusion of examples/toepan_intrusion.toml, read from its EV5 file
  (examples/data/v09002.EV5, synthetic: 130 mm) by the scenario file's reader, floorpan with it.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

EXAMPLE_SCENARIO = Path(__file__).resolve().parent / "toepan_intrusion.toml"
#: every case has the corner contact at the toepan-floorpan junction on (contact.corner_contact,
#: docs/model.md section 4): without it a heel driven into the wedge under the junction is unloaded
#: until a surface's end passes it, and its force then jumps
CORNER = {"contact.corner_contact.enabled": True}
#: name: (parameter overrides, intrusion from examples/toepan_intrusion.toml's file?)
CASES = {
    "toepan_17cm_floorpan": ({**CORNER, "intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.17,
                              "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True}, False),
    "rotation": ({**CORNER, "intrusion.toepan.enabled": True, "intrusion.toepan.rearward_m": 0.13, "intrusion.toepan.upward_m": 0.02,
                  "intrusion.toepan.rotation_deg": 8.0, "intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True}, False),
    "ev5_file": (dict(CORNER), True),
}
FACTORS = (1.0, 100.0)
BOUND = 1e-3
#: (case, crash, peak): its bound, for peaks that do not meet BOUND at the default tolerances: none.
#: (Before the corner contact, NM's rearfoot peak with 17 cm and the floorpan following moved by
#: 2.3e-3: its heel, driven 2.1 cm into the wedge under the toepan-floorpan junction, was unloaded
#: until the toepan's lower end passed it and its force jumped from 0 to about 150 N. With the
#: corner contact it is loaded by the corner point and the peak moves by 1.5e-5.)
KNOWN: dict = {}


def bound(case: str, crash: str, peak: str) -> float:
    return KNOWN.get((case, crash, peak), BOUND)


def measured_intrusion():
    """The measured intrusion of examples/toepan_intrusion.toml, through the scenario-file reader
    (io/scenario_file.py, io/pulse_files.read_intrusion) as `footwell simulate` reads it."""
    from footwell.io.pulse_files import read_intrusion
    from footwell.io.scenario_file import intrusion_options, load_scenario

    sf = load_scenario(EXAMPLE_SCENARIO)
    return read_intrusion(sf.intrusion["file"], **intrusion_options(sf))


def braking_states(model) -> tuple[dict, dict]:
    """The braking optimum's activations and its end state at each tolerance factor (intrusion acts
    only after the impact, so braking is the same for every case)."""
    from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, simulate_braking
    from footwell.experiments.run_scenario import braking_optimum
    from footwell.model.schema import MUSCLE_NAMES
    from footwell.simulation import design_state

    act = braking_optimum(model).activations
    a = np.array([act[m] for m in MUSCLE_NAMES])
    return act, {f: simulate_braking(model, a, design_state(model), BrakingTargets(), BRAKING_SOLVER.tightened(f)).end_state for f in FACTORS}


def case_peaks(model, case: str, act: dict, x_b: dict, measured=None) -> dict:
    """{factor: {crash: CrashPeaks}} of one case."""
    from footwell.experiments.crash import CRASH_SOLVER, crash_peaks, crash_scenarios, default_pulse, run_crashes

    overrides, from_file = CASES[case]
    m = model.with_overrides(overrides) if overrides else model
    if from_file and measured is None:
        measured = measured_intrusion()
    pulse = default_pulse(m)
    got = {}
    for f in FACTORS:
        scs = crash_scenarios(m, x_b[f], act, pulse=pulse, solver=CRASH_SOLVER.tightened(f))
        if from_file:
            scs = {n: replace(sc, intrusion=measured) for n, sc in scs.items()}
        res = run_crashes(m, scs)
        bad = [n for n, r in res.items() if not r.success]
        if bad:
            raise RuntimeError(f"{case}: crash {bad} failed at tolerance factor {f}: {[res[n].message for n in bad]}")
        got[f] = {n: crash_peaks(r, pulse.crash_phase_duration_s) for n, r in res.items()}
    return got


def changes(got: dict, case: str) -> list[dict]:
    """One row per crash and peak: the crash-phase peak at both tolerances, its relative change and
    its bound, and the whole-run peak's relative change."""
    from footwell.experiments.crash import PEAK_SERIES

    rows = []
    lo, hi = FACTORS
    for n in ("NM", "MN", "MX"):
        for k in PEAK_SERIES:
            if n == "NM" and k == "F_AT_N":
                continue  # no muscles
            a, b = got[lo][n].peaks[k], got[hi][n].peaks[k]
            wa, wb = got[lo][n].peaks_whole_run[k], got[hi][n].peaks_whole_run[k]
            rows.append({"crash": n, "peak": k, "default_N": a, "tight_N": b, "change": abs(a - b) / abs(b),
                         "bound": bound(case, n, k), "whole_run_change": abs(wa - wb) / abs(wb)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, default=None, help="write the rows and the worst changes here")
    ap.add_argument("--case", action="append", choices=list(CASES), help="only this case (repeatable)")
    a = ap.parse_args(argv)
    from footwell.model.model import load_model

    model = load_model()
    act, x_b = braking_states(model)
    cases = a.case or list(CASES)
    worst, all_rows, over = {}, {}, []
    print("| case | crash | peak | default tolerances (N) | 100x tighter (N) | relative change |")
    print("|---|---|---|---:|---:|---:|")
    for case in cases:
        rows = changes(case_peaks(model, case, act, x_b), case)
        all_rows[case] = rows
        for r in rows:
            mark = f" (bound {r['bound']:g})" if r["bound"] != BOUND else ""
            print(f"| {case} | {r['crash']} | {r['peak'][:-2]} | {r['default_N']:.2f} | {r['tight_N']:.2f} | {r['change']:.1e}{mark} |")
            if r["change"] >= r["bound"]:
                over.append((case, r["crash"], r["peak"]))
        worst[case] = {"MN_MX": max(r["change"] for r in rows if r["crash"] != "NM"),
                       "NM": max(r["change"] for r in rows if r["crash"] == "NM"),
                       "whole_run": max(r["whole_run_change"] for r in rows)}
    print("\n| case | worst crash-phase change, MN and MX | worst crash-phase change, NM | worst whole-run change (information) |")
    print("|---|---:|---:|---:|")
    for case, w in worst.items():
        print(f"| {case} | {w['MN_MX']:.1e} | {w['NM']:.1e} | {w['whole_run']:.1e} |")
    known = "; " + ", ".join(f"{k[1]} {k[2][:-2]} of {k[0]} {v:g}" for k, v in KNOWN.items()) if KNOWN else ""
    print(f"\nevery crash-phase peak below its bound ({BOUND:g}{known}): "
          f"{'yes' if not over else 'NO: ' + ', '.join(map(str, over))}")
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"command": "python examples/intrusion_convergence.py", "bound": BOUND,
                                      "known": [{"case": k[0], "crash": k[1], "peak": k[2], "bound": v} for k, v in KNOWN.items()],
                                      "rows": all_rows, "worst": worst}, indent=1))
    return 0 if not over else 1


if __name__ == "__main__":
    raise SystemExit(main())
