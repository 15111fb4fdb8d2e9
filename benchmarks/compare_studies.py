"""How far two runs of the same study differ, sample by sample:
`python benchmarks/compare_studies.py A/samples.parquet B/samples.parquet`.

For two runs of one study file (the same samples, for example the same code on two machines,
or two versions of the code), it prints:
- how many samples' braking optima differ, by the largest change of an activation;
- the braking effort: how often one run's sum of activations exceeds the other's by more
  than 1 %, 10 % and 50 %, and which route those samples took;
- each peak's relative change, for samples whose optimum did not move (by at most 1e-6) and for
  those whose optimum did. Changes are relative to max(|peak|, 100 N), so that peaks near zero
  do not dominate.

A diagnostic of docs/reproduction.md section 8; it reads only the two tables.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

PEAKS = ("peak_F_RF_N", "peak_F_AT_N", "peak_F_AJ_N", "peak_F_AJC_N")


def route(message: str) -> str:
    """The braking route a sample's message names."""
    if "active-set Newton" in message:
        return "active set"
    if "warm start from" in message:
        return "cold SLSQP after a failed warm start"
    if "warm active set" in message:
        return "SLSQP from the neighbour"
    return "cold SLSQP"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="the first run's samples.parquet")
    ap.add_argument("b", help="the second run's samples.parquet")
    args = ap.parse_args(argv)
    a = pd.read_parquet(args.a).set_index(["sample_id", "crash"]).sort_index()
    b = pd.read_parquet(args.b).set_index(["sample_id", "crash"]).sort_index()
    if not a.index.equals(b.index):
        raise SystemExit("the two tables do not hold the same samples and crashes: not two runs of one study")
    acts = [c for c in a.columns if c.startswith("braking_act_")]
    moved_by = np.abs(a[acts].to_numpy(float) - b[acts].to_numpy(float)).max(axis=1)
    moved = moved_by > 1e-6
    per_sample = pd.Series(moved_by, index=a.index).groupby(level=0).max()
    n = per_sample.size
    print(f"{n} samples; braking optima that differ by more than 1e-9: {int((per_sample > 1e-9).sum())}, "
          f"by more than 1e-6: {int((per_sample > 1e-6).sum())}")
    first = a.groupby(level=0).first()
    sa = first[acts].sum(axis=1)
    sb = b.groupby(level=0).first()[acts].sum(axis=1)
    lo = np.minimum(sa, sb)
    excess = (np.maximum(sa, sb) - lo) / lo
    for r in (0.01, 0.1, 0.5):
        print(f"  one run's sum of activations above the other's by more than {r:.0%}: {int((excess > r).sum())} samples")
    worse = excess > 0.1
    if worse.any():
        print("  their routes in the first run:", pd.Series([route(m) for m in first.braking_message[worse]]).value_counts().to_dict())
    for c in PEAKS:
        x, y = a[c].to_numpy(float), b[c].to_numpy(float)
        ok = np.isfinite(x) & np.isfinite(y)
        d = np.abs(x - y) / np.maximum(np.abs(y), 100.0)
        still, shifted = d[ok & ~moved], d[ok & moved]
        line = f"{c:12s} optimum unmoved: {still.size:5d} rows, largest change {still.max() if still.size else 0.0:.1e}"
        if shifted.size:
            line += (f" | optimum moved: {shifted.size:4d} rows, median {np.median(shifted):.1e}, "
                     f"90th percentile {np.percentile(shifted, 90):.1e}, largest {shifted.max():.1e}")
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
