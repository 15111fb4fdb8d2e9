"""Passive joint moments (Riener & Edrich 1999) in the model's sign conventions."""

import math

import numpy as np
import pytest

from footwell.physics.passive_riener_edrich1999 import pack_terms, riener_edrich_moments

D = math.radians


@pytest.fixture(scope="module")
def coeffs(model):
    return pack_terms(model.params["passive"])


def tau(coeffs, hip_deg, knee_deg, ankle_deg):
    return np.array(riener_edrich_moments(D(hip_deg), D(knee_deg), D(ankle_deg), *coeffs))


def test_matches_the_published_equations(coeffs):
    """Independent transcription of the three fits (their convention, degrees)."""
    ph, pk, pa = 80.0, 50.0, 10.0  # hip flexion, knee flexion, ankle plantarflexion
    mh = math.exp(1.4655 - 0.0034 * pk - 0.0750 * ph) - math.exp(1.3403 - 0.0226 * pk + 0.0305 * ph) + 8.072
    mk = (
        math.exp(1.800 - 0.0460 * pa - 0.0352 * pk + 0.0217 * ph)
        - math.exp(-3.971 - 0.0004 * pa + 0.0495 * pk - 0.0128 * ph)
        - 4.820
        + math.exp(2.220 - 0.150 * pk)
    )
    ma = math.exp(2.1016 - 0.0843 * pa - 0.0176 * pk) - math.exp(-7.9763 + 0.1949 * pa + 0.0008 * pk) - 1.792
    t = tau(coeffs, ph, -pk, -pa)  # model: knee flexion and plantarflexion are negative
    assert t == pytest.approx([mh, -mk, -ma], rel=1e-12)


def test_each_moment_resists_motion_toward_its_range_limits(coeffs):
    # hip: hyperextended -> flexing torque (+); deeply flexed -> extending torque (-)
    assert tau(coeffs, -25, -30, 0)[0] > 5.0
    assert tau(coeffs, 120, -60, 0)[0] < -20.0
    # knee (flexion is negative): hyperextension -> flexing torque (-); deep flexion -> extending (+)
    assert tau(coeffs, 30, 5, 0)[1] < -5.0
    assert tau(coeffs, 30, -140, 0)[1] > 5.0
    # ankle (dorsiflexion +): dorsiflexed -> plantarflexing torque (-); plantarflexed -> dorsiflexing (+)
    assert tau(coeffs, 30, -10, 25)[2] < -5.0
    assert tau(coeffs, 30, -10, -55)[2] > 5.0


def test_two_joint_coupling(coeffs):
    # knee extension stretches the hamstrings: more hip extension torque at a flexed hip
    assert tau(coeffs, 90, 0, 0)[0] < tau(coeffs, 90, -90, 0)[0] - 2.0
    # hip flexion stretches the hamstrings: more knee flexion torque near extension
    assert tau(coeffs, 90, -10, 0)[1] < tau(coeffs, 0, -10, 0)[1] - 2.0
    # knee extension stretches the gastrocnemius: more plantarflexing torque at a dorsiflexed ankle
    assert tau(coeffs, 30, 0, 15)[2] < tau(coeffs, 30, -90, 15)[2] - 2.0


def test_small_in_a_seated_driving_posture(coeffs):
    t = tau(coeffs, 80, -50, -10)
    assert np.all(np.abs(t) < 20.0)
