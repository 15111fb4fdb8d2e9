"""A small study's start-up: `python benchmarks/cold_study.py [--samples 4] [--rounds 2] [--warm --other CHECKOUT]`.

Runs `footwell reproduce --uncertainty N` (the paper-uncertainty study on an embedded Dask
cluster of two workers) with an empty numba cache, in turns with and without the compiling ahead
(``FOOTWELL_COMPILE_AHEAD=0`` switches it off: each worker then compiles every kernel alone, as
before session 22), and prints each run's wall time and the medians. About a minute a run.

``--warm --other CHECKOUT``: warm runs instead (each version's own cache, warmed by a first
run), in turns with another checkout's sources (PYTHONPATH=CHECKOUT/src): a small study's fixed
costs (imports, the cluster, the workers' start, the figures), before against after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def cold_run(samples: int, ahead: bool, other: str | None = None) -> float:
    """One run: cold (an empty cache; ``ahead`` the compile-ahead switch), or with ``other``
    warm with that checkout's sources ("" for this one's)."""
    with tempfile.TemporaryDirectory() as tmp:
        if other is None:
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"), FOOTWELL_COMPILE_AHEAD="1" if ahead else "0")
        else:
            env = dict(os.environ, PYTHONPATH=os.path.join(other, "src")) if other else dict(os.environ)
        cmd = [sys.executable, "-m", "footwell.cli.main", "reproduce", "--uncertainty", str(samples), "--out", os.path.join(tmp, "out"),
               "--workers", "2", "--no-timing"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"footwell failed ({proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}")
        return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--warm", action="store_true", help="warm runs, this checkout against --other")
    ap.add_argument("--other", help="the other checkout for --warm")
    args = ap.parse_args(argv)
    if args.warm:
        if not args.other:
            ap.error("--warm needs --other CHECKOUT")
        versions = {"this checkout": "", args.other: args.other}
        for v in versions.values():
            cold_run(args.samples, True, v)  # warms that version's cache
        walls = {k: [] for k in versions}
        for r in range(args.rounds):
            for k, v in versions.items():
                walls[k].append(cold_run(args.samples, True, v))
                print(f"round {r + 1}, {k}: {walls[k][-1]:.1f} s", flush=True)
        for k in versions:
            print(f"{k}: median {statistics.median(walls[k]):.1f} s, fastest {min(walls[k]):.1f} s")
        return 0
    walls = {True: [], False: []}
    for r in range(args.rounds):
        for ahead in (True, False):
            walls[ahead].append(cold_run(args.samples, ahead))
            print(f"round {r + 1}, compiling ahead {'on ' if ahead else 'off'}: {walls[ahead][-1]:.1f} s", flush=True)
    for ahead in (True, False):
        print(f"compiling ahead {'on ' if ahead else 'off'}: median {statistics.median(walls[ahead]):.1f} s, fastest {min(walls[ahead]):.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
