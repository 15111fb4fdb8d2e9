"""How far runs of the same study differ, sample by sample:
`python benchmarks/compare_studies.py A/samples.parquet B/samples.parquet [C/samples.parquet ...]`.

For two or more runs of one study file (the same samples: the same code on two machines, or
versions of the code), it prints:
- for every run: how many samples' sum of braking activations exceeds the lowest any of the runs
  found for that sample by more than 1 %, 10 % and 50 %, and by how much at most; the largest sum; the braking
  simulations in all; the samples whose braking checked a warm answer against a cold start
  (study.EFFORT_CHECK_FACTOR), for the iteration limit among them, and where the cold start was
  kept; and the samples whose braking uses the gastrocnemius (activation above 0.5 %);
- for the first two runs: how many braking optima differ (by the largest change of an
  activation), the route of the samples whose efforts differ by more than 10 %, how many of the
  first run's gastrocnemius samples cost more than 1.5 times the second run's effort, and each
  peak's relative change, for samples whose optimum did not move (by at most 1e-6) and for those
  whose optimum did. Changes are relative to max(|peak|, 100 N), so that peaks near zero do not
  dominate.

A diagnostic of docs/reproduction.md section 8; it reads only the tables.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

PEAKS = ("peak_F_RF_N", "peak_F_AT_N", "peak_F_AJ_N", "peak_F_AJC_N")
#: "uses" a muscle: activation above this (as uncertainty.json's braking_plantarflexor)
USES = 0.005


def route(message: str) -> str:
    """The braking route a sample's message names."""
    if "active-set Newton" in message:
        return "active set"
    if "warm start from" in message:
        return "cold SLSQP after a failed warm start"
    if "warm active set" in message:
        return "SLSQP from the neighbour"
    return "cold SLSQP"


def per_sample(rows: pd.DataFrame, acts: list[str]) -> pd.DataFrame:
    """One row per sample (the braking columns are the same for each of its crashes), with the
    sum of its activations in column ``effort``."""
    first = rows.groupby(level=0).first()
    return first.assign(effort=first[acts].sum(axis=1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="each run's samples.parquet (two or more)")
    args = ap.parse_args(argv)
    if len(args.runs) < 2:
        raise SystemExit("give two or more runs' samples.parquet")
    tables = [pd.read_parquet(p).set_index(["sample_id", "crash"]).sort_index() for p in args.runs]
    if not all(t.index.equals(tables[0].index) for t in tables[1:]):
        raise SystemExit("the tables do not hold the same samples and crashes: not runs of one study")
    acts = [c for c in tables[0].columns if c.startswith("braking_act_")]
    samples = [per_sample(t, acts) for t in tables]
    lowest = np.minimum.reduce([s.effort.to_numpy() for s in samples])
    print(f"{lowest.size} samples in {len(samples)} runs")
    for path, s in zip(args.runs, samples):
        excess = s.effort.to_numpy() / lowest - 1.0
        msg = s.braking_message
        print(f"{path}: above the lowest effort of the runs by >1 %: {int((excess > 0.01).sum())}, >10 %: {int((excess > 0.1).sum())}, "
              f">50 %: {int((excess > 0.5).sum())}, at most {100 * excess.max():.0f} %; largest sum {s.effort.max():.3f}; braking simulations {int(s.braking_evaluations.sum())}; "
              f"cold start checked {int(msg.str.contains('a cold start too').sum())} "
              f"(for the iteration limit {int(msg.str.contains('iteration limit: a cold start too').sum())}), "
              f"kept {int(msg.str.contains('a cold start too, kept').sum())}; "
              f"uses the gastrocnemius {int((s.braking_act_gastrocnemius > USES).sum())}")

    a, b = tables[0], tables[1]
    sa, sb = samples[0], samples[1]
    moved_by = np.abs(a[acts].to_numpy(float) - b[acts].to_numpy(float)).max(axis=1)
    moved = moved_by > 1e-6
    by_sample = pd.Series(moved_by, index=a.index).groupby(level=0).max()
    print(f"first two runs: braking optima that differ by more than 1e-9: {int((by_sample > 1e-9).sum())}, "
          f"by more than 1e-6: {int((by_sample > 1e-6).sum())}")
    pair_low = np.minimum(sa.effort, sb.effort)
    worse = (np.maximum(sa.effort, sb.effort) - pair_low) / pair_low > 0.1
    if worse.any():
        print("  efforts differing by >10 %:", int(worse.sum()), "samples; the costlier run's routes:",
              pd.Series([route(ma if ea > eb else mb) for ma, mb, ea, eb in
                         zip(sa.braking_message[worse], sb.braking_message[worse], sa.effort[worse], sb.effort[worse])]).value_counts().to_dict())
    gastro = sa.braking_act_gastrocnemius > USES
    print(f"  the first run's gastrocnemius samples: {int(gastro.sum())}; of them above 1.5 x the second run's effort: "
          f"{int((sa.effort[gastro] > 1.5 * sb.effort[gastro]).sum())}")
    for c in PEAKS:
        x, y = a[c].to_numpy(float), b[c].to_numpy(float)
        ok = np.isfinite(x) & np.isfinite(y)
        d = np.abs(x - y) / np.maximum(np.abs(y), 100.0)
        still, shifted = d[ok & ~moved], d[ok & moved]
        line = f"  {c:12s} optimum unmoved: {still.size:5d} rows, largest change {still.max() if still.size else 0.0:.1e}"
        if shifted.size:
            line += (f" | optimum moved: {shifted.size:4d} rows, median {np.median(shifted):.1e}, "
                     f"90th percentile {np.percentile(shifted, 90):.1e}, largest {shifted.max():.1e}")
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
