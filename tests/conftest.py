"""Shared fixtures. Random tests take explicit seeds."""

import numpy as np
import pytest


@pytest.fixture(scope="session")
def model():
    from footwell.model.model import load_model

    return load_model()


@pytest.fixture
def rng():
    return np.random.default_rng(20041861)
