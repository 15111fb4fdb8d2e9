"""Are two versions' results bit-identical? `python benchmarks/compare_runs.py save FILE.npz`, once
per version (PYTHONPATH=<checkout>/src), then `python benchmarks/compare_runs.py compare A.npz B.npz`.

Saves the braking optimisation's end state (gradient route from the reproduction's start) and the
NM, MN and MX crashes' states and every output series; compare reports, per array, whether it is
equal (numpy.array_equal) and the largest absolute difference.
"""

import sys

import numpy as np


def save(path):
    from footwell.experiments.braking import BrakingTargets, optimise_gradient
    from footwell.experiments.crash import crash_scenarios
    from footwell.experiments.reproduce import GRADIENT_START
    from footwell.model.model import load_model
    from footwell.simulation import simulate

    model = load_model()
    o = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    arrays = {"braking_end_state": o.evaluation.end_state}
    for name, sc in crash_scenarios(model, o.evaluation.end_state, o.activations).items():
        r = simulate(model, sc)
        arrays[f"{name}_states"] = r.x
        arrays[f"{name}_outputs"] = np.column_stack([r.outputs[k] for k in sorted(r.outputs)])
    np.savez(path, **arrays)


def compare(a_path, b_path) -> int:
    a, b = np.load(a_path), np.load(b_path)
    same = True
    for k in sorted(set(a.files) | set(b.files)):
        if k not in a.files or k not in b.files or a[k].shape != b[k].shape:
            print(f"{k:22s} missing or of another shape")
            same = False
            continue
        eq = np.array_equal(a[k], b[k], equal_nan=True)
        same &= eq
        print(f"{k:22s} {'equal' if eq else 'DIFFERENT'}  max |difference| {np.nanmax(np.abs(a[k] - b[k])):.3g}")
    print("bit-identical" if same else "not bit-identical")
    return 0 if same else 1


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "save":
        save(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__.split("\n\n")[0])
