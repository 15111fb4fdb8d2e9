"""footwell's speed, measured: `python benchmarks/run.py [--json FILE] [--repeats N]`.

Medians of several runs after a warm-up. The baseline (benchmarks/baseline_numpy.py: the same
state derivative in plain NumPy, integrated by scipy.integrate.solve_ivp) is measured in the
same run. Nothing here asserts a time; tests assert correctness only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from timing import median_time, time_stats  # noqa: E402

TARGETS = {
    "rhs_eval_us": ("<=", 10),
    "crash_sim_ms": ("<=", 30),
    "braking_sim_ms": ("<=", 50),
    "optimisation_s": ("<=", 20),
    "reproduce_cold_s": ("<=", 60),
    "reproduce_warm_s": ("<=", 20),
    "speedup_crash_vs_baseline": (">=", 50),
    "import_s": ("<=", 1),
}




def rhs_loop():
    import numba

    from footwell.numerics.rhs import evaluate, new_workspace

    @numba.njit(cache=False)
    def loop(n, t, x, A, inp):
        dx = np.empty(x.shape[0])
        out = np.empty(1)
        ws = new_workspace()
        s = 0.0
        for _ in range(n):
            evaluate(t, x, A, inp, ws, dx, out, False)
            s += dx[10]
        return s

    return loop


def run_cli(args, cache_dir, out_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "footwell.cli.main", *args, "--out", str(out_dir)], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-2000:])
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--skip-cli", action="store_true", help="skip the end-to-end reproduce timings")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import footwell"], check=True)
    import_s = time.perf_counter() - t0  # includes interpreter start-up
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    python_s = time.perf_counter() - t0

    from baseline_numpy import simulate_baseline
    from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient, simulate_braking
    from footwell.experiments.crash import CRASH_SOLVER, crash_scenarios
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.model.model import load_model
    from footwell.simulation import design_state, make_inputs, simulate

    model = load_model()
    res = {}
    opt_holder = {}

    def opt():
        opt_holder["o"] = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)

    res["optimisation_s"] = median_time(opt, max(1, args.repeats // 2))
    o = opt_holder["o"]
    a = np.array(list(o.activations.values()))
    x0 = design_state(model)
    med, lo, hi = time_stats(lambda: simulate_braking(model, a, x0, BrakingTargets(), BRAKING_SOLVER), args.repeats)
    res["braking_sim_ms"] = 1000 * med
    res["braking_sim_ms_min_max"] = [1000 * lo, 1000 * hi]
    scenarios = crash_scenarios(model, o.evaluation.end_state, o.activations)
    sc = scenarios["MN"]
    r = simulate(model, sc)
    med, lo, hi = time_stats(lambda: simulate(model, sc), args.repeats)
    res["crash_sim_ms"] = 1000 * med
    res["crash_sim_ms_min_max"] = [1000 * lo, 1000 * hi]
    res["crash_sim_nfev"] = r.stats["nfev"]
    for name in ("NM", "MX"):
        res[f"crash_sim_{name}_ms"] = 1000 * median_time(lambda: simulate(model, scenarios[name]), args.repeats)
    # a crash-phase state: MN 50 ms after the impact, feet, seat and belts loaded
    i = int(np.argmin(np.abs(r.t - (sc.impact_time_s + 0.05))))
    xc, tc = r.x[i].copy(), float(r.t[i])
    inp = make_inputs(model, sc, sc.initial_state)
    loop = rhs_loop()
    n = 20000
    res["rhs_eval_us"] = 1e6 * median_time(lambda: loop(n, tc, xc, model.arrays, inp), args.repeats) / n
    # the baseline, same scenario, same tolerances and maximal step, outputs on the same grid
    t_eval = r.t
    t0 = time.perf_counter()
    b = simulate_baseline(model.arrays, inp, sc.initial_state, sc.end_time_s, t_eval, CRASH_SOLVER.rtol, CRASH_SOLVER.atol, CRASH_SOLVER.max_step_s)
    res["baseline_crash_sim_ms"] = 1000 * (time.perf_counter() - t0)
    res["baseline_crash_sim_nfev"] = int(b.nfev)
    res["baseline_max_state_difference"] = float(np.max(np.abs(b.y.T[:, :9] - r.x[:, :9]))) if b.success else None
    res["speedup_crash_vs_baseline"] = res["baseline_crash_sim_ms"] / res["crash_sim_ms"]
    res["import_s"] = import_s
    res["python_startup_s"] = python_s
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            cache = Path(tmp) / "numba_cache"
            cache.mkdir()
            res["reproduce_cold_s"], _ = run_cli(["reproduce"], cache, Path(tmp) / "cold")
            res["reproduce_warm_s"], rss = run_cli(["reproduce"], cache, Path(tmp) / "warm")
            res["peak_rss_mb"] = rss
    res["machine"] = {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()}
    res["solvers"] = {
        "crash": {"method": CRASH_SOLVER.method, "pre_impact_method": CRASH_SOLVER.pre_impact_method, "rtol": CRASH_SOLVER.rtol, "atol": CRASH_SOLVER.atol, "max_step_s": CRASH_SOLVER.max_step_s,
                  "output_interval_s": CRASH_SOLVER.output_interval_s},
        "braking": {"method": BRAKING_SOLVER.method, "rtol": BRAKING_SOLVER.rtol, "atol": BRAKING_SOLVER.atol, "jacobian_reuse": BRAKING_SOLVER.jacobian_reuse},
        "baseline": "scipy.integrate.solve_ivp RK45 on benchmarks/baseline_numpy.py, same rtol, atol and max step",
    }
    print(f"{'key':28s} {'value':>12s}   target")
    for k, v in res.items():
        if isinstance(v, (dict, list)):
            continue
        tgt = TARGETS.get(k)
        mark = ""
        if tgt and v is not None:
            ok = v <= tgt[1] if tgt[0] == "<=" else v >= tgt[1]
            mark = f"{tgt[0]} {tgt[1]}  {'met' if ok else 'MISSED'}"
        print(f"{k:28s} {v:12.3f}   {mark}" if isinstance(v, float) else f"{k:28s} {v!s:>12s}   {mark}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
