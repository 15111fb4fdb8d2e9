"""Where a cold start's compilation goes: `NUMBA_CACHE_DIR=<empty dir> python benchmarks/compile_profile.py OUT_DIR [--passes]`.

Runs `footwell reproduce --out OUT_DIR` (give a new OUT_DIR and an empty numba cache, or nothing
is compiled) and prints the total wall time, the time numba spent compiling, and each compiled
function's own compilation time (its callees' compilations, which nest inside, subtracted),
measured with numba's compile events (``numba.core.event``, kind ``numba:compile``). With
``--passes``, also numba's pass timings summed over the kernels (type inference, lowering, ...),
which include the callees compiled during a pass. With ``--second-share``, the share that
``footwell.numerics.compile_ahead`` gives its second process, compiled alone in this one (OUT_DIR
unused).
"""

from __future__ import annotations

import argparse
import collections
import time

from numba.core import event


class _OwnTime(event.Listener):
    """Each function's compile time minus the compile times nested in it."""

    def __init__(self):
        self.stack: list[list[float]] = []
        self.own: collections.Counter = collections.Counter()

    def on_start(self, ev):
        self.stack.append([time.perf_counter(), 0.0])

    def on_end(self, ev):
        t0, nested = self.stack.pop()
        dt = time.perf_counter() - t0
        d = ev.data.get("dispatcher")
        self.own[d.py_func.__qualname__ if d is not None else "?"] += dt - nested
        if self.stack:
            self.stack[-1][1] += dt


def pass_times() -> collections.Counter:
    """numba's pass timings (s) over every compiled footwell kernel, by pass name."""
    import footwell.numerics.contact_loads as cl
    import footwell.numerics.integrators as integ
    import footwell.numerics.jacobian as jac
    import footwell.numerics.rhs as rhs

    total: collections.Counter = collections.Counter()
    for mod in (rhs, jac, integ, cl):
        for name in dir(mod):
            d = getattr(mod, name)
            if hasattr(d, "overloads") and getattr(d, "__module__", "") == mod.__name__:
                for cres in d.overloads.values():
                    for passes in (cres.metadata or {}).get("pipeline_times", {}).values():
                        for pname, timing in passes.items():
                            total[pname.split("_", 1)[-1]] += timing.run
    return total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="a new folder for reproduce's outputs")
    ap.add_argument("--passes", action="store_true", help="also numba's pass timings")
    ap.add_argument("--most", type=int, default=25)
    ap.add_argument("--second-share", action="store_true",
                    help="profile the compile-ahead second process's share alone (numerics/compile_ahead.py) instead of reproduce")
    args = ap.parse_args(argv)
    listener = _OwnTime()
    event.register("numba:compile", listener)
    t0 = time.perf_counter()
    if args.second_share:
        from footwell.numerics.compile_ahead import compile_second_half

        compile_second_half()
    else:
        from footwell.cli.main import main as cli

        try:
            cli(["reproduce", "--out", args.out])
        except SystemExit:
            pass
    wall = time.perf_counter() - t0
    print(f"total {wall:.1f} s, of which numba compiling {sum(listener.own.values()):.1f} s; own compile time per function:")
    for name, s in listener.own.most_common(args.most):
        print(f"  {s:7.2f} s  {name}")
    if args.passes:
        total = pass_times()
        print(f"numba's passes over the kernels (inclusive of callees compiled within), {sum(total.values()):.1f} s in all:")
        for name, s in total.most_common(12):
            print(f"  {s:7.2f} s  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
