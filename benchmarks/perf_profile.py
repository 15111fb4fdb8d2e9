"""Profile the compiled code with Linux perf, by function: `python benchmarks/perf_profile.py [--run MN|braking] [--runs 600]`.

perf sees numba's machine code as anonymous memory. This script compiles the kernels afresh
(numba keeps no symbol names for code it loads from its cache, so give it an empty
NUMBA_CACHE_DIR and no second compile process), writes perf's map for JIT code,
``/tmp/perf-<pid>.map`` (each compiled function's start address and its size up to the next
function's start, named ``kernel:symbol``; the functions numba inlined or linked into a kernel
are part of it), prints ``READY <pid>`` and then simulates one crash ``--runs`` times. Attach
perf once it is ready, so that the compilation is not in the profile:

    NUMBA_CACHE_DIR=$(mktemp -d) FOOTWELL_COMPILE_AHEAD=0 python benchmarks/perf_profile.py --runs 600 &
    perf record -F 4000 -p <pid> -o perf.data -- sleep 10     # after READY <pid>
    perf report -i perf.data --no-children --sort sym         # or --sort dso
    perf script -i perf.data -F tid,ip,sym | awk -v tid=<pid> '$1 == tid {n++; c[$3]++}
        END {for (k in c) printf "%6.2f%% %s\n", 100 * c[k] / n, k}' | sort -rn | head   # the main thread alone

Both threads of a crash simulation are in the profile (the integration and the outputs at the
samples, simulation.OutputPipeline, whose thread is a new one in every simulation; the
integration runs in the process's main thread, whose id is the pid). ``--run braking``
profiles the 4 s braking simulation at the braking optimum instead. Linux only; a diagnostic,
not a benchmark.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

from numba.core.registry import CPUDispatcher


def write_perf_map() -> int:
    """Write /tmp/perf-<pid>.map for every function numba has compiled in this process."""
    names = {}
    for obj in gc.get_objects():
        if not isinstance(obj, CPUDispatcher):
            continue
        for cres in obj.overloads.values():
            lib = cres.library
            module = getattr(lib, "_final_module", None)
            if module is None:  # loaded from a cache: no symbols
                continue
            for f in module.functions:
                if not f.is_declaration:
                    address = lib.get_pointer_to_function(f.name)
                    if address:
                        names[address] = f"{obj.py_func.__qualname__}:{f.name[:60]}"
    starts = sorted(names)
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for i, a in enumerate(starts):
            size = min(starts[i + 1] - a, 1 << 20) if i + 1 < len(starts) else 4096
            fh.write(f"{a:x} {size:x} {names[a]}\n")
    return len(starts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", default="MN", choices=("NM", "MN", "MX", "braking"),
                    help="a crash, or the 4 s braking simulation at the braking optimum")
    ap.add_argument("--runs", type=int, default=600)
    args = ap.parse_args(argv)
    import numpy as np

    from footwell.experiments.braking import BrakingTargets, optimise_gradient, simulate_braking
    from footwell.experiments.crash import crash_scenarios
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.model.model import load_model
    from footwell.simulation import design_state, simulate

    model = load_model()
    opt = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    if args.run == "braking":
        a, x0 = np.array(list(opt.activations.values())), design_state(model)

        def run():
            return simulate_braking(model, a, x0)
    else:
        sc = crash_scenarios(model, opt.evaluation.end_state, opt.activations)[args.run]

        def run():
            return simulate(model, sc)
    run()
    n = write_perf_map()
    if n == 0:
        print("no compiled functions with symbols: run with an empty NUMBA_CACHE_DIR and FOOTWELL_COMPILE_AHEAD=0")
        return 1
    print(f"READY {os.getpid()} ({n} functions in /tmp/perf-{os.getpid()}.map)", flush=True)
    time.sleep(2.0)
    t0 = time.perf_counter()
    for _ in range(args.runs):
        r = run()
    evals = "" if args.run == "braking" else f", {r.stats['nfev']} evaluations"
    print(f"{args.run}: {1000 * (time.perf_counter() - t0) / args.runs:.2f} ms per simulation{evals}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
