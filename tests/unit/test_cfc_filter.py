"""The SAE J211-1 CFC filter: coefficients of Appendix C, and the response at the frequencies
that define the standard's corridor (flat to CFC, -3 dB at 5/3 CFC, 24 dB per octave beyond)."""

import numpy as np
import pytest

from footwell.io.cfc_filter import CFC_CLASSES, cfc_filter, j211_appendix_c_coefficients, j211_coefficients, remove_bias


@pytest.mark.parametrize("cfc", CFC_CLASSES)
@pytest.mark.parametrize("fs", [10_000.0, 20_000.0, 50_000.0])
def test_coefficients_equal_appendix_c(cfc, fs):
    if 2 * 2.0775 * cfc >= fs:
        pytest.skip("sampling too slow for this class")
    b, a = j211_coefficients(cfc, 1.0 / fs)
    b2, a2 = j211_appendix_c_coefficients(cfc, 1.0 / fs)
    np.testing.assert_allclose(b, b2, rtol=1e-10)
    np.testing.assert_allclose(a, a2, rtol=1e-10)


def measured_gain_db(cfc, fs, f):
    """Steady-state amplitude ratio of a sine filtered end to end (middle third of the record)."""
    n_periods = 60
    t = np.arange(int(n_periods / f * fs)) / fs
    x = np.sin(2 * np.pi * f * t)
    y = cfc_filter(x, 1.0 / fs, cfc)
    mid = slice(len(t) // 3, 2 * len(t) // 3)
    amp = np.sqrt(2.0 * np.mean(y[mid] ** 2))
    return 20 * np.log10(amp)


@pytest.mark.parametrize("cfc", CFC_CLASSES)
def test_response_at_the_corridor_frequencies(cfc):
    fs = 100.0 * cfc  # far above 8 CFC, so the bilinear warping does not bend the roll-off
    # pass band: within +0.5 / -1 dB up to F_H = CFC
    for f in (0.1 * cfc, 0.5 * cfc, cfc):
        g = measured_gain_db(cfc, fs, f)
        assert -1.0 <= g <= 0.5, (f, g)
    # F_N = 5/3 CFC: the combined filter is at -3 dB
    assert measured_gain_db(cfc, fs, 5.0 / 3.0 * cfc) == pytest.approx(-3.0, abs=0.3)
    # stop band: 4 poles, about 24 dB per octave far above F_N
    g4 = measured_gain_db(cfc, fs, 4 * cfc)
    g8 = measured_gain_db(cfc, fs, 8 * cfc)
    assert g4 < -15.0
    assert g4 - g8 == pytest.approx(24.0, abs=2.5)


def test_zero_phase_and_unit_gain_at_dc():
    fs, cfc = 10_000.0, 60
    t = np.arange(4000) / fs
    x = np.exp(-((t - 0.2) / 0.02) ** 2)  # a smooth pulse, well inside the pass band
    y = cfc_filter(x, 1.0 / fs, cfc)
    assert np.argmax(y) == np.argmax(x)  # no delay
    np.testing.assert_allclose(cfc_filter(np.full(500, 3.0), 1e-4, 60), 3.0, rtol=1e-12)


def test_sampling_too_slow_and_bias_removal():
    with pytest.raises(ValueError, match="too low for CFC 1000"):
        j211_coefficients(1000, 1.0 / 2000.0)
    t = np.linspace(-0.02, 0.1, 1201)
    x = np.where(t < 0, 0.3, 0.3 + np.sin(t * 30))
    y, bias = remove_bias(t, x)
    assert bias == pytest.approx(0.3) and abs(y[t < 0]).max() < 1e-12
