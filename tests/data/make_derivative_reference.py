"""Write tests/data/derivative_reference.npz: the state derivative and every output of the
paper's model (the built-in defaults, every option off) at 120 states along the default braking
simulation and the three crashes, in full precision.

    python tests/data/make_derivative_reference.py

tests/integration/test_derivative_reference.py evaluates the model at the same states and
compares. Unlike the whole reproduction (tests/data/reproduction_reference.json), one evaluation
does not amplify the last-bit differences another CPU's or library's exp and log make, so this
reference holds to 1e-10 in any environment. Rerun it only when a change is meant to move the
paper's model, and say so in the commit.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np

from footwell.experiments.braking import BrakingTargets
from footwell.experiments.crash import crash_scenarios
from footwell.experiments.run_scenario import braking_optimum
from footwell.model.model import load_model
from footwell.numerics.rhs import NOUT, evaluate, new_workspace
from footwell.simulation import Scenario, design_state, make_inputs, simulate

RUNS = ("braking", "NM", "MN", "MX")
PER_RUN = 30


def scenarios(model, activations: dict, end_state: np.ndarray) -> dict:
    """The four runs whose states the reference samples, from the stored braking optimum."""
    out = {"braking": Scenario(name="braking", activations=dict(activations), initial_state=design_state(model), pulse=None,
                               end_time_s=BrakingTargets().duration_s)}
    out.update(crash_scenarios(model, end_state, activations))
    return out


def evaluate_at(model, sc, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(dx (n, 24), outputs (n, NOUT)) of ``sc``'s model and inputs at the states x at times t."""
    inp = make_inputs(model, sc, sc.initial_state)
    ws = new_workspace()
    dx = np.empty_like(x)
    out = np.empty((t.size, NOUT))
    for i in range(t.size):
        evaluate(float(t[i]), x[i], model.arrays, inp, ws, dx[i], out[i])
    return dx, out


def main() -> None:
    model = load_model()
    opt = braking_optimum(model)
    acts = {k: float(v) for k, v in opt.activations.items()}
    end = np.asarray(opt.evaluation.end_state, float)
    data = {"muscles": np.array(list(acts)), "activations": np.array(list(acts.values())), "end_state": end}
    for name, sc in scenarios(model, acts, end).items():
        r = simulate(model, sc)
        idx = np.linspace(0, r.t.size - 1, PER_RUN).round().astype(int)
        t, x = r.t[idx], r.x[idx]
        dx, out = evaluate_at(model, sc, t, x)
        data.update({f"{name}_t": t, f"{name}_x": x, f"{name}_dx": dx, f"{name}_out": out})
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    data["commit"] = np.array(commit)
    path = Path(__file__).with_name("derivative_reference.npz")
    np.savez_compressed(path, **data)
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
