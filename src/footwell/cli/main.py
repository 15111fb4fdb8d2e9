"""The `footwell` command line.

    footwell model        print the loaded model and draw it in the vehicle interior
    footwell reproduce    the paper's braking optimisation, three crashes, table and figures
    footwell sensitivity  how much each assumption moves each peak
    footwell simulate     run one scenario file (your pulse, activations, parameters)
    footwell pulse        summarise and plot a crash pulse (test file or analytic spec)
    footwell stress       many random valid crashes: every one must end cleanly
    footwell study        a study file: thousands of crashes on dask.distributed

A user's mistake (a bad file, option or value) ends with a message and exit code 2, never a
traceback; a simulation that fails ends with exit code 3.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys

from footwell import __version__
from footwell.errors import FootwellError, FootwellInputError, FootwellOutputError, Problem

EXIT_USAGE = 2
EXIT_FAILED_RUN = 3


def _parse_set(values: list[str] | None) -> dict:
    """--set NAME=VALUE pairs; VALUE is a number, true/false, a string or a JSON list."""
    out = {}
    problems = []
    for item in values or []:
        if "=" not in item:
            problems.append(Problem("option --set", f"{item!r} must be NAME=VALUE, e.g. muscles.vasti.fmax_N=8000"))
            continue
        name, raw = item.split("=", 1)
        raw = raw.strip()
        try:
            val = json.loads(raw)
        except json.JSONDecodeError:
            val = raw
        out[name.strip()] = val
    if problems:
        raise FootwellInputError(problems)
    return out


def _load(args):
    from footwell.model.model import load_model

    return load_model(param_dir=args.params, overrides=_parse_set(args.set))


def cmd_model(args) -> int:
    from footwell.io.figures import included_angles_deg, model_figure
    from footwell.io.output import check_writable
    from footwell.model.summary import model_summary
    from footwell.simulation import design_state

    model = _load(args)
    if args.markdown:
        from footwell.model.summary import model_markdown

        print(model_markdown(model))
        return 0
    print(model_summary(model))
    if args.figure != "none":
        path = check_writable(args.figure, args.overwrite, "--figure")
        if args.posture == "braking":
            from footwell.experiments.braking import optimise_gradient
            from footwell.experiments.reproduce import GRADIENT_START

            opt = optimise_gradient(model, start=GRADIENT_START)
            x = opt.evaluation.end_state
            acts = ", ".join(f"{k} {100 * v:.1f} %" for k, v in opt.activations.items() if v > 5e-4)
            title = f"Static braking steady state after 4 s (MN: {acts}; F_FF {opt.evaluation.forefoot_force_N:.0f} N, heel gap {100 * opt.evaluation.heel_gap_m:.1f} cm)"
        else:
            x = design_state(model)
            title = "footwell driver in the design posture (start of the static braking simulation)"
        model_figure(model, x, path, title=title, annotate=included_angles_deg(x))
        print(f"\nfigure: {path}")
    return 0


def _import_ahead() -> None:
    """Import, ahead of their first use, the figure module (matplotlib: about 0.4 s) and the
    braking optimiser's scipy.optimize (about 0.3 s, `python -X importtime`)."""
    import scipy.optimize  # noqa: F401

    import footwell.io.figures  # noqa: F401


@contextlib.contextmanager
def _compiling_ahead():
    """A cold start's kernels compiled in two processes at once (numerics/compile_ahead.py). The
    second process starts on entry, before the block imports the kernels and loads the model
    (about 0.5 s earlier); when the block is done, this process compiles its share (nothing if
    the cache is warm: the second process is then stopped) and imports the figures and the
    optimiser while it waits. If the block fails, the second process is stopped."""
    from footwell.numerics.compile_ahead import SecondProcess, compile_in_two_processes

    second = SecondProcess()
    try:
        yield
        status = compile_in_two_processes(log=lambda m: print(m, file=sys.stderr), while_waiting=_import_ahead, second=second)
        if status.startswith("alone"):
            print(f"note: kernels compiled in one process ({status[7:]})", file=sys.stderr)
    finally:
        second.close()


@contextlib.contextmanager
def _compiling_ahead_for_workers(args):
    """For the commands that run on Dask workers (study, sensitivity, stress, reproduce
    --uncertainty): with the embedded cluster (no --scheduler), a cold start's kernels are
    compiled as by :func:`_compiling_ahead`, in this process and a second one, before the
    cluster starts. Its workers then load them from the disk cache they share with this process
    instead of each compiling all of them alone (a cold 4-sample paper-uncertainty study: 38.9
    against 59.2 s, benchmarks/cold_study.py, docs/performance.md ninth round). With --scheduler the workers
    may run on other machines, with other caches: nothing is compiled here. The output
    directory is checked before the compiling, so that a taken one is refused at once."""
    if getattr(args, "scheduler", None):
        yield
        return
    from footwell.io.output import check_output_directory

    with _compiling_ahead():
        yield
        check_output_directory(args.out, args.overwrite or getattr(args, "resume", False))


def cmd_reproduce(args) -> int:
    if args.uncertainty is not None:
        return _reproduce_uncertainty(args)
    with _compiling_ahead():
        from footwell.experiments.reproduce import run_reproduction

        model = _load(args)
    return run_reproduction(model, args)


def _reproduce_uncertainty(args) -> int:
    """`footwell reproduce --uncertainty N`: the paper's reproduction as a distribution (a study on Dask)."""
    from footwell.experiments.uncertainty import markdown_report, run_uncertainty

    if args.uncertainty < 1:
        raise FootwellInputError([Problem("option --uncertainty", f"{args.uncertainty} must be at least 1 sample")])
    with _compiling_ahead_for_workers(args):
        model = _load(args)
    report, res = run_uncertainty(model, args.out, args.uncertainty, workers=args.workers, scheduler=args.scheduler,
                                  overwrite=args.overwrite, resume=args.resume, record_timing=not args.no_timing, progress=True)
    print_study(res)
    print()
    print(markdown_report(report))
    print(f"written: {res.path}/uncertainty.json, fig10_uncertainty.png")
    return 0


def cmd_sensitivity(args) -> int:
    from footwell.experiments.sensitivity import markdown_table, sensitivity, write_sensitivity

    with _compiling_ahead_for_workers(args):
        model = _load(args)
    rows, res = sensitivity(model, args.out, only=args.only, workers=args.workers, scheduler=args.scheduler, overwrite=args.overwrite,
                            record_timing=not args.no_timing, progress=True)
    write_sensitivity(res.path, rows)
    print(markdown_table(rows))
    print(f"\nwritten: {args.out}/sensitivity.md, sensitivity.csv, sensitivity.json, samples.parquet, summary.json")
    return 0


def cmd_simulate(args) -> int:
    with _compiling_ahead():
        from footwell.experiments.run_scenario import print_result, run_scenario_file
        from footwell.io.scenario_file import load_scenario

        sf = load_scenario(args.scenario)
        model = _load(args)
    summary, result = run_scenario_file(model, sf, args.out, overwrite=args.overwrite, progress=lambda m: print(m, file=sys.stderr),
                                        record_timing=not args.no_timing)
    print_result(summary)
    print(f"\nwritten: {args.out}/summary.json, timeseries.csv and figures")
    return 0 if result.success else EXIT_FAILED_RUN


def cmd_pulse(args) -> int:
    from footwell.io.output import check_writable
    from footwell.io.pulse_spec import describe_pulse, parse_pulse_spec, pulse_figure

    src = args.source
    from pathlib import Path as _P

    if _P(src).exists():
        from footwell.io.pulse_files import read_pulse

        pulse = read_pulse(src, args.format, channel=args.channel, curve=args.curve, vehicle=args.vehicle, time_unit=args.time_unit,
                           accel_unit=args.accel_unit, cfc="auto" if args.cfc is None else args.cfc, sign=args.sign)
    elif ":" in src:
        pulse = parse_pulse_spec(src, where="pulse specification")
    else:
        raise FootwellInputError([Problem(src, "is neither an existing file nor a pulse specification like half_sine:dv=35km/h,duration=100ms")])
    print(f"{pulse.name}: {describe_pulse(pulse)}")
    notes = ("sign_note", "filter_note")
    for k, v in pulse.meta.items():
        if k not in notes:
            print(f"  {k}: {v}")
    for k in notes:
        if pulse.meta.get(k):
            print(f"{k.split('_')[0]}: {pulse.meta[k]}")
    if args.figure != "none":
        path = check_writable(args.figure, args.overwrite, "--figure")
        pulse_figure(pulse, path)
        print(f"figure: {path}")
    return 0


def cmd_stress(args) -> int:
    from footwell.experiments.stress import stress, write_stress

    if args.count < 1:
        raise FootwellInputError([Problem("option --count", f"{args.count} must be at least 1")])
    with _compiling_ahead_for_workers(args):
        model = _load(args)
    rep, res = stress(model, args.out, count=args.count, seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                      overwrite=args.overwrite, record_timing=not args.no_timing, progress=True)
    write_stress(res.path, rep)
    print(f"{rep['count']} random crashes (seed {rep['seed']}): {rep['succeeded']} succeeded, {rep['failed']} failed with a status,"
          f" {rep['unclear']} succeeded with non-finite outputs")
    for k, n in rep["failure_kinds"].items():
        print(f"  {n:4d}  {k}")
    print(f"written: {args.out}/stress.json, stress.csv, samples.parquet, summary.json")
    return 0 if rep["unclear"] == 0 else EXIT_FAILED_RUN


def cmd_study(args) -> int:
    from footwell.experiments.study import run_study
    from footwell.io.study_file import load_study

    with _compiling_ahead_for_workers(args):
        model = _load(args)
        sf = load_study(args.study, model)
        if args.samples is not None:
            sf = sf.with_samples(args.samples)
    res = run_study(sf, args.out, model, workers=args.workers, scheduler=args.scheduler, resume=args.resume, overwrite=args.overwrite,
                    record_timing=not args.no_timing, progress=not args.quiet)
    print_study(res)
    return 0 if not res.failures else EXIT_FAILED_RUN


def print_study(res) -> None:
    s = res.summary
    print(f"study {s['study']['name']}: {s['samples']} samples x {len(s['crashes'])} crashes = {s['rows']} rows; "
          + ", ".join(f"{n} {k}" for k, n in s["counts_by_status"].items()))
    for crash in s["crashes"]:
        cells = []
        for k in ("F_RF", "F_AT", "F_AJ", "F_AJC"):
            d = s["outputs"].get(f"{crash}.peak_{k}_N")
            if d and d.get("n"):
                cells.append(f"{k} {d['p50']:.0f} [{d['p05']:.0f}-{d['p95']:.0f}]")
        if cells:
            print(f"  {crash}: median [5-95 %] N: " + ", ".join(cells))
    if res.failures:
        print(f"{len(res.failures)} rows failed:")
        for f in res.failures[:20]:
            print(f"  sample {f['sample_id']} {f['crash']}: {f['status']}: {f['message']}")
        if len(res.failures) > 20:
            print(f"  ... and {len(res.failures) - 20} more (summary.json, samples.parquet)")
    print(f"written: {res.path}/samples.parquet, summary.json, figures")


def _dask_options(sp):
    sp.add_argument("--workers", type=int, metavar="N", help="worker processes of the embedded cluster (default: one per core)")
    sp.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster, e.g. tcp://HOST:8786")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="footwell", description=__doc__.split("\n\n")[0])
    p.add_argument("--version", action="version", version=f"footwell {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp):
        sp.add_argument("--params", metavar="DIR", help="directory with your own copies of parameter files (default names)")
        sp.add_argument("--set", metavar="NAME=VALUE", action="append", help="override one parameter by name, e.g. muscles.vasti.fmax_N=8000")
        sp.add_argument("--overwrite", action="store_true", help="replace earlier outputs")
        sp.add_argument("--no-timing", action="store_true", help="write no wall-clock times, so reruns give bit-identical summary.json")

    m = sub.add_parser("model", help="print the loaded model and draw it")
    common(m)
    m.add_argument("--figure", default="footwell_model.png", metavar="PATH", help="PNG to draw the model to ('none' to skip)")
    m.add_argument("--posture", choices=("design", "braking"), default="design",
                   help="draw the design posture, or the static braking steady state (runs the braking optimisation)")
    m.add_argument("--markdown", action="store_true", help="print every parameter as Markdown tables (docs/model.md) and exit")
    m.set_defaults(func=cmd_model)

    r = sub.add_parser("reproduce", help="reproduce Hardin et al. 2004 (braking optimisation, three crashes)")
    common(r)
    r.add_argument("--out", default="footwell-reproduction", metavar="DIR", help="output directory")
    r.add_argument("--seed", type=int, default=2004, help="seed of the simulated-annealing route")
    r.add_argument("--route", choices=("fast", "annealing", "both"), default="fast", help="braking optimisation route")
    r.add_argument("--quick", action="store_true", help="coarser settings for a fast check (CI)")
    r.add_argument("--sweep", action="store_true", help="also run the activation sweep (peaks against activation level)")
    r.add_argument("--uncertainty", type=int, nargs="?", const=1000, metavar="N",
                   help="instead: the reproduction as a distribution over the paper's unknown inputs, N samples (default 1000)")
    r.add_argument("--resume", action="store_true", help="with --uncertainty: continue an interrupted run in DIR")
    _dask_options(r)  # for --uncertainty and --sweep
    r.set_defaults(func=cmd_reproduce)

    sn = sub.add_parser("sensitivity", help="peaks under alternative assumptions (pulse, toepan, rearfoot, friction, ...)")
    common(sn)
    sn.add_argument("--out", default="footwell-sensitivity", metavar="DIR", help="output directory")
    sn.add_argument("--only", nargs="*", metavar="VARIANT", help="run only these variants (and the baseline)")
    _dask_options(sn)
    sn.set_defaults(func=cmd_sensitivity)

    si = sub.add_parser("simulate", help="run one scenario file")
    common(si)
    si.add_argument("scenario", metavar="SCENARIO.toml")
    si.add_argument("--out", required=True, metavar="DIR", help="output directory")
    si.set_defaults(func=cmd_simulate)

    stp = sub.add_parser("stress", help="many random valid crashes; each must end with finite outputs or a clear failure")
    common(stp)
    stp.add_argument("--count", type=int, default=100)
    stp.add_argument("--seed", type=int, default=1)
    _dask_options(stp)
    stp.add_argument("--out", default="footwell-stress", metavar="DIR")
    stp.set_defaults(func=cmd_stress)

    st = sub.add_parser("study", help="run a study file: many crashes on dask.distributed (docs/studies.md)")
    common(st)
    st.add_argument("study", metavar="STUDY.toml")
    st.add_argument("--out", required=True, metavar="DIR", help="output directory")
    st.add_argument("--samples", type=int, metavar="N", help="override the design's sample count")
    _dask_options(st)
    st.add_argument("--resume", action="store_true", help="continue an interrupted study in DIR without recomputing finished samples")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    st.set_defaults(func=cmd_study)

    pu = sub.add_parser("pulse", help="summarise and plot a crash pulse")
    pu.add_argument("source", metavar="FILE-or-SPEC", help="an EV5 header, ISO-MME .mme, CSV file, or e.g. half_sine:dv=35km/h,duration=100ms")
    pu.add_argument("--format", choices=("ev5", "isomme", "csv"), help="file format (default: from the extension)")
    pu.add_argument("--channel", help="ISO-MME channel code (wildcards ? and *)")
    pu.add_argument("--curve", type=int, help="EV5 curve number")
    pu.add_argument("--vehicle", type=int, default=1, help="EV5 vehicle number")
    pu.add_argument("--time-unit", default="s", choices=("s", "ms"), help="CSV time unit")
    pu.add_argument("--accel-unit", default="g", choices=("g", "m/s2"), help="CSV acceleration unit")
    pu.add_argument("--sign", default=None, choices=("sae", "deceleration_positive"),
                    help="the file's sign convention (default: from its metadata: EV5 axis, ISO-MME direction; CSV: SAE assumed)")
    pu.add_argument("--cfc", type=int, default=None, choices=(0, 60, 180, 600, 1000),
                    help="SAE J211 filter class (default: 60 unless the file says the channel is already filtered; 0: none)")
    pu.add_argument("--figure", default="footwell_pulse.png", metavar="PATH", help="PNG of the pulse ('none' to skip)")
    pu.add_argument("--overwrite", action="store_true")
    pu.set_defaults(func=cmd_pulse)
    return p


def _on_sigterm(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: list[str] | None = None) -> int:
    import signal

    from footwell.io.output import mark_active_runs_interrupted

    if threading_main():
        signal.signal(signal.SIGTERM, _on_sigterm)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0) if exc.code in (0, None) else EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except (FootwellInputError, FootwellOutputError) as exc:
        mark_active_runs_interrupted(f"stopped: {exc}")
        print(f"footwell: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FootwellError as exc:
        print(f"footwell: {exc}", file=sys.stderr)
        return EXIT_FAILED_RUN
    except KeyboardInterrupt as exc:
        why = str(exc) or "Ctrl-C"
        mark_active_runs_interrupted(f"interrupted ({why})")
        print(f"footwell: interrupted ({why}); outputs so far are kept and marked incomplete (RUN_INCOMPLETE)", file=sys.stderr)
        return 130


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
