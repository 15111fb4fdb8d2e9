"""What the native-only calls of the kernel pointers save a cold start: `python benchmarks/kernel_compile.py [--rounds 3]`.

footwell.numerics.kernel_pointers lowers a compiled call through a KernelPointer to the native
call alone (``_install_native_call_lowering``); ``FOOTWELL_NATIVE_CALLS=0`` keeps numba's own
lowering, which adds a C-wrapper fallback and a look-up under the GIL to every call site. This
compares the two in turns, each in fresh processes with an empty numba cache:

- ``bdf``: the BDF integrator (``bdf_resume_kernel``) compiled alone, for the types a crash
  uses: its compile time (its helpers included) and the size of its LLVM IR;
- ``shares``: a cold start's two compile shares (footwell.numerics.compile_ahead) in two
  processes at once, as `footwell reproduce` runs them: the wall time until both are done and
  each share's own time.

``--against CHECKOUT [...]``: instead of the two lowerings, this checkout against other
checkouts (their ``src`` first on PYTHONPATH, this script's own compile_split.py running their
code), each with its own lowering, in turns.

Results are the same with either lowering (the call taken is the same native call):
`benchmarks/compare_runs.py` checks that across two checkouts.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPLIT = Path(__file__).resolve().parent / "compile_split.py"


def compile_bdf() -> dict:
    from footwell.numerics import compile_ahead as ca
    from footwell.numerics import integrators as integ

    model, sc, x0, inp = ca._default_problem()
    sig = ca._bdf_signature(model, sc, x0, inp)
    t0 = time.perf_counter()
    integ.bdf_resume_kernel.compile(sig)
    s = time.perf_counter() - t0
    cres = integ.bdf_resume_kernel.overloads[tuple(sig)]
    return {"compile_s": s, "ir_mb": len(cres.library.get_llvm_str()) / 1e6}


def _env(variant, cache: str) -> dict:
    """The environment of a child: ``variant`` True/False is this checkout with the native-only
    lowering on/off, a string another checkout (its src first on PYTHONPATH)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, FOOTWELL_COMPILE_AHEAD="0")
    if isinstance(variant, str):
        env["PYTHONPATH"] = str(Path(variant).resolve() / "src") + os.pathsep + env.get("PYTHONPATH", "")
        env.pop("FOOTWELL_NATIVE_CALLS", None)
    else:
        env["FOOTWELL_NATIVE_CALLS"] = "1" if variant else "0"
    return env


def run_bdf(variant) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, __file__, "--child"], env=_env(variant, tmp), capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_shares(variant) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        procs = {name: subprocess.Popen([sys.executable, str(SPLIT), "--share", name], env=_env(variant, os.path.join(tmp, name)),
                                        stdout=subprocess.PIPE, text=True) for name in ("first", "second")}
        own = {name: float(p.communicate()[0].split()[0]) for name, p in procs.items()}
        return {"both_s": time.perf_counter() - t0, "first_s": own["first"], "second_s": own["second"]}


def _label(variant) -> str:
    if isinstance(variant, str):
        return variant
    return "native-only" if variant else "numba's lowering"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", choices=("bdf", "shares"))
    ap.add_argument("--against", nargs="+", metavar="CHECKOUT", help="other checkouts to compare this one with (instead of the two lowerings)")
    ap.add_argument("--json", help="write the rounds' figures to this file")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(compile_bdf()))
        return 0
    variants = [*args.against, str(Path(__file__).resolve().parent.parent)] if args.against else [False, True]
    rows = {(what, _label(v)): [] for what in ("bdf", "shares") for v in variants if not args.only or what == args.only}
    for k in range(args.rounds):
        for what, run in (("bdf", run_bdf), ("shares", run_shares)):
            if args.only and what != args.only:
                continue
            for v in variants:
                r = run(v)
                rows[(what, _label(v))].append(r)
                print(f"round {k + 1} {what:6s} {_label(v)}: " + ", ".join(f"{key} {x:.2f}" for key, x in r.items()), flush=True)
    print("\nfigure                 median  fastest   variant")
    for (what, label), rs in rows.items():
        for key in rs[0]:
            a = [r[key] for r in rs]
            print(f"{what + ' ' + key:22s} {statistics.median(a):7.2f} {min(a):8.2f}   {label}")
    if args.json:
        Path(args.json).write_text(json.dumps({f"{w} {label}": rs for (w, label), rs in rows.items()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
