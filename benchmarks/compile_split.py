"""A cold start's compile shares in two processes or three: `python benchmarks/compile_split.py`.

footwell.numerics.compile_ahead compiles a cold start's kernels in two processes: this one the
state derivative and the output pass (``first``), a second one the Jacobian and the BDF
integrator (``second``). This starts, each with an empty numba cache of its own and at the same
time, first the two shares as compile_ahead splits them, then three (the Jacobian and the
integrator each in a process of its own), and prints each process's time and the wall time
until the last is done. ``--share NAME`` compiles one share in this process (what the children
run). A diagnostic for how to split the cold start; it compiles everything twice (about a minute).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

SHARES = ("first", "second", "jacobian", "bdf")


def compile_share(name: str) -> None:
    from footwell.numerics import compile_ahead as ca

    if name == "first":
        ca.compile_first_half()
        return
    if name == "second":
        ca.compile_second_half()
        return
    from footwell.numerics import integrators as integ
    from footwell.numerics.kernel_pointers import jacobian_pointer, types_of

    model, sc, x0, inp = ca._default_problem()
    if name == "jacobian":
        jacobian_pointer(*types_of(model.arrays, inp)).__wrapper_address__()  # compiles it
    else:
        integ.bdf_resume_kernel.compile(ca._bdf_signature(model, sc, x0, inp))


def run_together(shares: tuple) -> float:
    t0 = time.perf_counter()
    procs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, name in enumerate(shares):
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, str(k)), FOOTWELL_COMPILE_AHEAD="0")
            procs.append(subprocess.Popen([sys.executable, __file__, "--share", name], env=env, stdout=subprocess.PIPE, text=True))
        for name, p in zip(shares, procs):
            out, _ = p.communicate()
            print(f"    {name:9s} {out.strip()}")
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--share", choices=SHARES)
    args = ap.parse_args(argv)
    if args.share:
        t0 = time.perf_counter()
        compile_share(args.share)
        print(f"{time.perf_counter() - t0:.1f} s")
        return 0
    for shares in (("first", "second"), ("first", "jacobian", "bdf")):
        print(f"{len(shares)} processes:")
        print(f"  all done after {run_together(shares):.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
