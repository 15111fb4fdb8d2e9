"""Two checkouts timed in turns: `python benchmarks/ab.py BEFORE_CHECKOUT [--rounds N] [--cold N]`.

This machine's speed changes by up to a factor of two within minutes (another tenant of the
shared host), so two benchmark runs minutes apart can differ by more than a change being
measured. Here each round runs the same short measurement once with BEFORE_CHECKOUT's package
(its ``src`` first on PYTHONPATH) and once with this checkout's, in fresh processes, and the
report gives, per figure, the median and the fastest of the rounds for each. Slowdowns from the
host only ever add time, so the fastest is the steadier figure of the two.

The measurement (``--measure``): the cold braking optimisation (median of 3), the 4 s braking
simulation, the NM, MN and MX crashes (medians of 9), the MN crash's evaluations and one
state-derivative evaluation at a crash-phase state, as in benchmarks/run.py. ``--cold N`` adds N
rounds of `footwell reproduce` with an empty compile cache.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
FIGURES = ("optimisation_s", "braking_sim_ms", "crash_sim_NM_ms", "crash_sim_ms", "crash_sim_MX_ms", "crash_sim_nfev", "rhs_eval_us")


def measure() -> dict:
    import numpy as np

    sys.path.insert(0, str(HERE))
    from run import rhs_loop
    from timing import median_time

    from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient, simulate_braking
    from footwell.experiments.crash import crash_scenarios
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.model.model import load_model
    from footwell.simulation import design_state, make_inputs, simulate

    model = load_model()
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)  # compiles (or loads) everything
    a = np.array(list(o.activations.values()))
    x0 = design_state(model)
    res = {"optimisation_s": median_time(lambda: optimise_gradient(model, BrakingTargets(), start=GRADIENT_START), 3),
           "braking_sim_ms": 1000 * median_time(lambda: simulate_braking(model, a, x0, BrakingTargets(), BRAKING_SOLVER), 9)}
    sc = crash_scenarios(model, o.evaluation.end_state, o.activations)
    for name, key in (("NM", "crash_sim_NM_ms"), ("MN", "crash_sim_ms"), ("MX", "crash_sim_MX_ms")):
        res[key] = 1000 * median_time(lambda: simulate(model, sc[name]), 9)
    r = simulate(model, sc["MN"])
    res["crash_sim_nfev"] = r.stats["nfev"]
    i = int(np.argmin(np.abs(r.t - (sc["MN"].impact_time_s + 0.05))))
    inp = make_inputs(model, sc["MN"], sc["MN"].initial_state)
    loop = rhs_loop()  # compiled at its first call, the warm-up of median_time
    res["rhs_eval_us"] = 1e6 * median_time(lambda: loop(20000, float(r.t[i]), r.x[i].copy(), model.arrays, inp), 9) / 20000
    return res


def run_version(src: Path, args: list[str], env_extra: dict | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep), **(env_extra or {}))
    return subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("before", nargs="?", type=Path, help="the other checkout (its src/ is imported)")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--cold", type=int, default=0, help="rounds of a cold `footwell reproduce` as well")
    ap.add_argument("--measure", action="store_true", help="(internal) print one measurement as JSON")
    ap.add_argument("--json", metavar="FILE", help="write every round's figures as JSON")
    args = ap.parse_args(argv)
    if args.measure:
        print(json.dumps(measure()))
        return 0
    if args.before is None or not (args.before / "src" / "footwell").is_dir():
        ap.error("give the other checkout, a folder holding src/footwell")
    versions = {"before": args.before.resolve() / "src", "after": HERE.parent / "src"}
    rounds: dict[str, list[dict]] = {v: [] for v in versions}
    for k in range(args.rounds):
        for v, src in versions.items():
            p = run_version(src, [str(HERE / "ab.py"), "--measure"])
            if p.returncode != 0:
                print(p.stderr[-3000:], file=sys.stderr)
                return 1
            rounds[v].append(json.loads(p.stdout.strip().splitlines()[-1]))
            print(f"round {k + 1} {v}: " + ", ".join(f"{f} {rounds[v][-1][f]:.4g}" for f in FIGURES), file=sys.stderr)
    cold: dict[str, list[float]] = {v: [] for v in versions}
    for k in range(args.cold):
        for v, src in versions.items():
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                p = run_version(src, ["-m", "footwell.cli.main", "reproduce", "--out", str(Path(d) / "out")], {"NUMBA_CACHE_DIR": str(Path(d) / "cache")})
                wall = time.perf_counter() - t0
            if p.returncode != 0:
                print(p.stderr[-3000:], file=sys.stderr)
                return 1
            cold[v].append(wall)
            print(f"cold round {k + 1} {v}: {wall:.1f} s", file=sys.stderr)
    import numpy as np

    print(f"{'figure':18s} {'before median':>14s} {'after median':>13s} {'before fastest':>15s} {'after fastest':>14s} {'change (fastest)':>17s}")
    table = [(f, [r[f] for r in rounds["before"]], [r[f] for r in rounds["after"]]) for f in FIGURES]
    if args.cold:
        table.append(("reproduce_cold_s", cold["before"], cold["after"]))
    for f, b, a in table:
        if not b or not a:
            continue
        print(f"{f:18s} {np.median(b):14.4g} {np.median(a):13.4g} {min(b):15.4g} {min(a):14.4g} {100 * (min(a) / min(b) - 1):+16.1f} %")
    if args.json:
        Path(args.json).write_text(json.dumps({"command": "python benchmarks/ab.py " + " ".join(argv or sys.argv[1:]), "rounds": rounds,
                                               "reproduce_cold_s": cold}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
