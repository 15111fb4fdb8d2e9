"""compile.pruned_when_none: an option's helper compiled as its ``absent`` twin when the switch is None."""

import numba
import numpy as np
import pytest

from footwell.numerics.compile import pruned_when_none


@numba.njit
def _heavy(c, scale):
    return scale * c.sum()


def _nothing(c, scale):
    return -1.0


@pruned_when_none(_nothing)
def _maybe_heavy(c, scale):
    return _heavy(c, scale)


@numba.njit
def _caller(c, scale):
    return _maybe_heavy(c, scale) + 1.0


def test_none_compiles_the_absent_twin_and_not_the_option_code():
    assert _caller(None, 2.0) == 0.0
    assert _heavy.signatures == []  # the option's code was never compiled
    assert _caller(np.ones(3), 2.0) == 7.0
    assert len(_heavy.signatures) == 1
    assert len(_caller.signatures) == 2  # one version per switch type


def test_python_calls_dispatch_on_the_value():
    assert _maybe_heavy(None, 2.0) == -1.0
    assert _maybe_heavy(np.ones(2), 3.0) == 6.0
    assert _maybe_heavy.__name__ == "_maybe_heavy" and _maybe_heavy.__doc__ is None


def test_the_absent_twin_must_take_the_same_parameters():
    with pytest.raises(TypeError, match="must take the parameters"):
        pruned_when_none(lambda c: 0.0)(lambda c, scale: 1.0)


def test_the_models_off_options_are_none():
    """The switches the paper's model runs with are None (so it compiles without the options)."""
    from footwell.model.model import load_model
    from footwell.simulation import Scenario, design_state, make_inputs
    from footwell.experiments.crash import default_pulse

    model = load_model()
    inp = make_inputs(model, Scenario(pulse=default_pulse(model)), design_state(model))
    assert model.arrays.corners is None and inp.intr_t is None and inp.belt_force_limit is None
