"""footwell's speed, measured: `python benchmarks/run.py [--json FILE] [--repeats N] [--only PART]`.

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
    "crash_sim_ms": ("<=", 8),
    "crash_sim_MX_ms": ("<=", 15),
    "braking_sim_ms": ("<=", 10),
    "optimisation_s": ("<=", 0.5),
    "reproduce_cold_s": ("<=", 20),
    "reproduce_warm_s": ("<=", 20),
    "speedup_crash_vs_baseline": (">=", 50),
    "import_s": ("<=", 1),
    "study_samples_per_s": (">=", 1.7),
    "braking_warm_start_s": ("<=", 0.4),
    "dask_overhead_fraction": ("<=", 0.05),
}
#: the MN crash's NumPy baseline (about 17,000 evaluations, the same in every run) in issue 12's
#: first run (docs/figures/benchmark.json), on the host its targets were set on; since session
#: 16 the machine is another host (docs/performance.md, seventh round). The report also prints
#: each timed figure scaled by this over the baseline of the same run: what it would read there.
ISSUE12_HOST_BASELINE_MS = 13154.07
#: the timed figures that scale with the host
SCALED = ("crash_sim_ms", "crash_sim_NM_ms", "crash_sim_MX_ms", "braking_sim_ms", "optimisation_s", "rhs_eval_us",
          "reproduce_cold_s", "reproduce_warm_s")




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
            evaluate(t, x, A, inp, ws, dx, out)
            s += dx[10]
        return s

    return loop


def _noop(i):
    return i


def study_benchmarks(n_study: int = 200, n_scaling: int = 60) -> dict:
    """The study engine: throughput of the paper's uncertainty study (a braking optimisation and
    three crashes per sample) on the embedded cluster with two workers, and with one and two
    workers on a smaller run; a warm-started braking optimisation; the scheduler's cost per task;
    and the serial parts (planning, merging, summary and figures)."""
    from distributed import Client, LocalCluster

    from footwell.experiments.study import plan_study, run_study
    from footwell.experiments.uncertainty import STUDY_FILE
    from footwell.io.study_file import load_study
    from footwell.model.model import load_model

    model = load_model()
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sf = load_study(STUDY_FILE, model).with_samples(n_study)
        t0 = time.perf_counter()
        plan = plan_study(sf, model, tmp, False, None, True)
        out["study_plan_s"] = time.perf_counter() - t0
        depth = [0] * len(plan.problems)
        for i, par in enumerate(plan.parents):
            depth[i] = 0 if par is None else depth[par] + 1
        out["study_warm_start_chain_max"] = max(depth) if depth else 0
        res = run_study(sf, tmp / "study", model, workers=2, progress=False, figures=False)
        out["study_samples"] = n_study
        out["study_wall_s"] = res.summary["timing"]["wall_s"]
        out["study_samples_per_s"] = res.summary["timing"]["samples_per_s"]
        out["study_busy_fraction"] = res.summary["timing"]["busy_fraction"]
        out["study_braking_evaluations_mean"] = res.summary["braking"]["evaluations_mean"]
        out["study_failed_samples"] = res.summary["samples_failed"]
        t0 = time.perf_counter()
        from footwell.experiments.study import merge_parts, table_schema
        from footwell.experiments.study_report import study_summary
        from footwell.io.study_figures import study_figures

        table = merge_parts(tmp / "study", table_schema(sf), sf.crashes)
        summ = study_summary(sf, table, plan.samples, {}, None, [])
        study_figures(sf, table, summ, tmp / "study")
        out["study_merge_summary_figures_s"] = time.perf_counter() - t0
        out["study_projected_1000_samples_min"] = 1000 / out["study_samples_per_s"] / 60

        # a warm start: the braking problem's own parent's optimum, as the engine does it
        out.update(warm_start_benchmark(n_study))

        # throughput on one and on two workers (same smaller study)
        small = load_study(STUDY_FILE, model).with_samples(n_scaling)
        for w in (1, 2):
            r = run_study(small, tmp / f"scale{w}", model, workers=w, progress=False, figures=False)
            out[f"study_samples_per_s_{w}_worker{'s' if w > 1 else ''}_{n_scaling}"] = r.summary["timing"]["samples_per_s"]

        # the scheduler's cost per task: no-op tasks on the same kind of cluster
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
            client.gather(client.map(_noop, range(50)))
            n = 2000
            t0 = time.perf_counter()
            client.gather(client.map(_noop, range(n), pure=False))
            per_task = (time.perf_counter() - t0) / n
        out["dask_overhead_per_task_ms"] = 1000 * per_task
        n_tasks = 2 * n_study  # a braking and a sample task per sample
        out["dask_overhead_fraction"] = n_tasks * per_task / out["study_wall_s"]
    return out


def _time_warm_starts(plan, base, record_of, n: int = 20, store: dict | None = None) -> dict:
    """Braking problems 1..n of a planned study, each warm-started from its own parent's optimum
    (and its parent's ancestors') as the engine does it (study.solve_braking): the median time and simulations, and the share
    the active-set Newton served. ``record_of(key)``: the parent's BrakingRecord (None: not
    solved, skipped); ``store``: where each answer goes (so that later problems can start from it)."""
    from footwell.experiments.study import solve_braking, warm_chain

    times, evals, active = [], [], 0
    for i in range(1, min(n + 1, len(plan.problems))):
        key, _ = plan.problems[i]
        warm, *ancestors = [record_of(plan.problems[j][0]) for j in warm_chain(plan.parents, i)]
        if warm is None or not warm.success:
            continue
        params, targets = plan.inputs[key]
        t0 = time.perf_counter()
        rec = solve_braking(base, params, targets, key, warm, *ancestors)
        times.append(time.perf_counter() - t0)
        evals.append(rec.evaluations)
        active += rec.message.startswith("active-set")
        if store is not None:
            store[key] = rec
    return {"braking_warm_start_s": float(np.median(times)) if times else None,
            "braking_warm_start_evaluations_median": float(np.median(evals)) if evals else None,
            "braking_warm_start_active_set_fraction": active / len(times) if times else None,
            "braking_warm_start_evaluations": evals, "braking_warm_start_times_s": times}


def warm_start_benchmark(n_study: int = 200) -> dict:
    """The `braking_warm_start_*` keys (alone: ``--only warm-start``, about 25 s instead of the
    studies' 6 minutes). The first braking problems of the paper-uncertainty design are solved
    in order, problem 0 cold and untimed, every later one from its parent's answer and its
    ancestors' (they come earlier), as study.solve_braking does it in the study.

    It runs in a process with the environment dask's nanny gives every study worker
    (``distributed.nanny.pre-spawn-environ``: single-threaded BLAS). SLSQP's path depends on
    last bits that BLAS's threading changes (4e-15 in problem 0's optimum, and then 0.1 in
    problem 7's), so only there is every parent's answer the one the study gives it."""
    import dask
    import distributed  # noqa: F401 (its configuration: the workers' environment)

    env = {k: str(v) for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()}
    if any(os.environ.get(k) != v for k, v in env.items()):
        with tempfile.TemporaryDirectory() as tmp:
            f = Path(tmp) / "warm_start.json"
            subprocess.run([sys.executable, str(Path(__file__).resolve()), "--only", "warm-start", "--samples", str(n_study), "--json", str(f)],
                           env={**os.environ, **env}, check=True, capture_output=True, text=True)
            return json.loads(f.read_text())
    from footwell.experiments.study import StudyBase, plan_study, solve_braking
    from footwell.experiments.uncertainty import STUDY_FILE
    from footwell.io.study_file import load_study
    from footwell.model.model import load_model

    model = load_model()
    with tempfile.TemporaryDirectory() as tmp:
        sf = load_study(STUDY_FILE, model).with_samples(n_study)
        plan = plan_study(sf, model, Path(tmp), False, None, True)
    base = StudyBase.from_file(sf, model)
    first = plan.problems[0][0]
    recs = {first: solve_braking(base, *plan.inputs[first], first, None)}
    return _time_warm_starts(plan, base, recs.get, store=recs)


def run_cli(args, cache_dir, out_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "footwell.cli.main", *args, "--out", str(out_dir)], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-2000:])
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0


def _cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), for telling hosts apart: the machine behind
    this project changes between sessions, and its speed with it (performance.md, eleventh round)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--skip-cli", action="store_true", help="skip the end-to-end reproduce timings")
    ap.add_argument("--skip-studies", action="store_true", help="skip the study-engine measurements (about 6 minutes)")
    ap.add_argument("--only", choices=("warm-start", "studies"),
                    help="measure only this part: the warm-started braking optimisations (about 20 s), or every study-engine figure")
    ap.add_argument("--samples", type=int, default=200, help="the paper-uncertainty study's size for the study figures (default 200)")
    args = ap.parse_args(argv)
    if args.only:
        res = warm_start_benchmark(args.samples) if args.only == "warm-start" else study_benchmarks(args.samples)
        return _report(res, args.json)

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
    res["host_scale_to_issue12_host"] = ISSUE12_HOST_BASELINE_MS / res["baseline_crash_sim_ms"]
    res["import_s"] = import_s
    res["python_startup_s"] = python_s
    if not args.skip_cli:
        with tempfile.TemporaryDirectory() as tmp:
            cache = Path(tmp) / "numba_cache"
            cache.mkdir()
            res["reproduce_cold_s"], _ = run_cli(["reproduce"], cache, Path(tmp) / "cold")
            res["reproduce_warm_s"], rss = run_cli(["reproduce"], cache, Path(tmp) / "warm")
            res["peak_rss_mb"] = rss
    if not args.skip_studies:
        res.update(study_benchmarks(args.samples))
    res["machine"] = {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform(), "cpu": _cpu_model()}
    res["solvers"] = {
        "crash": {"method": CRASH_SOLVER.method, "pre_impact_method": CRASH_SOLVER.pre_impact_method, "rtol": CRASH_SOLVER.rtol, "atol": CRASH_SOLVER.atol, "max_step_s": CRASH_SOLVER.max_step_s,
                  "output_interval_s": CRASH_SOLVER.output_interval_s},
        "braking": {"method": BRAKING_SOLVER.method, "rtol": BRAKING_SOLVER.rtol, "atol": BRAKING_SOLVER.atol, "jacobian_reuse": BRAKING_SOLVER.jacobian_reuse},
        "baseline": "scipy.integrate.solve_ivp RK45 on benchmarks/baseline_numpy.py, same rtol, atol and max step",
    }
    return _report(res, args.json)


def _report(res: dict, json_file: str | None) -> int:
    scale = res.get("host_scale_to_issue12_host")
    print(f"{'key':28s} {'value':>12s}   target (verdict on the value as measured)" + ("   [scaled to issue 12's host]" if scale else ""))
    for k, v in res.items():
        if isinstance(v, (dict, list)):
            continue
        tgt = TARGETS.get(k)
        mark = ""
        if tgt and v is not None:
            ok = v <= tgt[1] if tgt[0] == "<=" else v >= tgt[1]
            mark = f"{tgt[0]} {tgt[1]}  {'met' if ok else 'MISSED'}"
        if scale and k in SCALED and isinstance(v, float):
            mark = f"{mark:22s} [{v * scale:.3f}]"
        print(f"{k:28s} {v:12.3f}   {mark}" if isinstance(v, float) else f"{k:28s} {v!s:>12s}   {mark}")
    if json_file:
        Path(json_file).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
