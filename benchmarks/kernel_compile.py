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


def _env(native: bool, cache: str) -> dict:
    return dict(os.environ, NUMBA_CACHE_DIR=cache, FOOTWELL_COMPILE_AHEAD="0", FOOTWELL_NATIVE_CALLS="1" if native else "0")


def run_bdf(native: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, __file__, "--child"], env=_env(native, tmp), capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_shares(native: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        procs = {name: subprocess.Popen([sys.executable, str(SPLIT), "--share", name], env=_env(native, os.path.join(tmp, name)),
                                        stdout=subprocess.PIPE, text=True) for name in ("first", "second")}
        own = {name: float(p.communicate()[0].split()[0]) for name, p in procs.items()}
        return {"both_s": time.perf_counter() - t0, "first_s": own["first"], "second_s": own["second"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", choices=("bdf", "shares"))
    ap.add_argument("--json", help="write the rounds' figures to this file")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(compile_bdf()))
        return 0
    rows = {("bdf", n): [] for n in (False, True)} | {("shares", n): [] for n in (False, True)}
    for k in range(args.rounds):
        for what, run in (("bdf", run_bdf), ("shares", run_shares)):
            if args.only and what != args.only:
                continue
            for native in (False, True):
                r = run(native)
                rows[(what, native)].append(r)
                print(f"round {k + 1} {what:6s} {'native-only' if native else 'numba     '}: "
                      + ", ".join(f"{key} {v:.2f}" for key, v in r.items()), flush=True)
    print("\nfigure                 numba's lowering (median, fastest)   native-only (median, fastest)")
    for (what, native), rs in rows.items():
        if not rs or native:
            continue
        for key in rs[0]:
            a = [r[key] for r in rs]
            b = [r[key] for r in rows[(what, True)]]
            print(f"{what + ' ' + key:22s} {statistics.median(a):10.2f} {min(a):8.2f}             {statistics.median(b):10.2f} {min(b):8.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({f"{w} {'native-only' if n else 'numba'}": rs for (w, n), rs in rows.items()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
