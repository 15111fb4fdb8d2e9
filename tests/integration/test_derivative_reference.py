"""The paper's model (every option off) gives the state derivative and outputs it gave when
tests/data/derivative_reference.npz was written (by tests/data/make_derivative_reference.py at
the commit it names), at 30 states along each of the default braking simulation and the three
crashes. One evaluation does not amplify last-bit differences the way the whole reproduction
does, so the bound is 1e-10 relative in any environment (test_options_off.py's bit-level
bound holds only where its reference was made)."""

from pathlib import Path

import numpy as np
import pytest

from footwell.numerics.rhs import OUTPUT_NAMES

from tests.data.make_derivative_reference import RUNS, evaluate_at, scenarios

REF = np.load(Path(__file__).parents[1] / "data" / "derivative_reference.npz")


@pytest.fixture(scope="module")
def runs(model):
    acts = dict(zip(REF["muscles"].tolist(), REF["activations"].tolist()))
    return scenarios(model, acts, REF["end_state"])


@pytest.mark.parametrize("run", RUNS)
def test_derivative_and_outputs_unchanged(model, runs, run):
    t, x = REF[f"{run}_t"], REF[f"{run}_x"]
    dx, out = evaluate_at(model, runs[run], t, x)
    ref_dx, ref_out = REF[f"{run}_dx"], REF[f"{run}_out"]
    assert out.shape == ref_out.shape, "the outputs' layout changed: re-make the reference if that is meant"
    scale_dx = np.maximum(np.abs(ref_dx), 1e-6 * np.abs(ref_dx).max(axis=0, initial=1.0))
    bad = np.abs(dx - ref_dx) > 1e-10 * scale_dx
    assert not bad.any(), f"{run}: dx differs at {np.argwhere(bad)[:5].tolist()} (row, state)"
    scale_out = np.maximum(np.abs(ref_out), np.maximum(1e-6 * np.abs(ref_out).max(axis=0, initial=0.0), 1e-12))
    bad = np.abs(out - ref_out) > 1e-10 * scale_out
    assert not bad.any(), f"{run}: outputs differ: {sorted({OUTPUT_NAMES[j] for _, j in np.argwhere(bad)})[:5]}"


def test_the_reference_loads_contacts():
    """The sampled states are not trivial: the right forefoot and the seat carry load in every run
    and the rearfoot in the crashes."""
    for run in RUNS:
        out = REF[f"{run}_out"]
        assert out[:, OUTPUT_NAMES.index("F_FF_N")].max() > 100.0
        assert out[:, OUTPUT_NAMES.index("seat_pan_r_Fn_N")].max() > 100.0
        if run != "braking":
            assert out[:, OUTPUT_NAMES.index("F_RF_N")].max() > 100.0
