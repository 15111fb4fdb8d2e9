"""Does this machine give the stored reference's states bit for bit? `python benchmarks/reference_states.py`.

tests/data/derivative_reference.npz (tests/data/make_derivative_reference.py, made on another
host) holds 30 states sampled along each of the default braking simulation and the three crashes,
with the activations and braking end state they were run from. This runs the four again from
those same inputs (``simulate``, sampled the same way) and prints, per run, whether the sampled
states are bit-identical to the stored ones, their largest difference, and the evaluations.
A check of docs/performance.md round twelve: the compiled model and integrator give the same
bits on another CPU, so a reproduction differs only where its inputs (the optimiser's answer) do.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.data.make_derivative_reference import PER_RUN, scenarios  # noqa: E402

from footwell.model.model import load_model  # noqa: E402
from footwell.simulation import simulate  # noqa: E402


def main() -> int:
    ref = np.load(ROOT / "tests" / "data" / "derivative_reference.npz")
    model = load_model()
    acts = dict(zip(ref["muscles"].tolist(), ref["activations"].tolist()))
    print(f"reference made at commit {ref['commit']}")
    same_all = True
    for name, sc in scenarios(model, acts, ref["end_state"]).items():
        r = simulate(model, sc)
        idx = np.linspace(0, r.t.size - 1, PER_RUN).round().astype(int)
        x, stored = r.x[idx], ref[f"{name}_x"]
        same = x.shape == stored.shape and np.array_equal(x, stored)
        same_all &= same
        diff = float(np.max(np.abs(x - stored))) if x.shape == stored.shape else float("nan")
        print(f"{name:8s} sampled states bit-identical: {same}  largest difference {diff:.1e}  evaluations {r.stats['nfev']}")
    return 0 if same_all else 1


if __name__ == "__main__":
    raise SystemExit(main())
