"""SAE J211-1 channel frequency class (CFC) filtering of crash-test signals.

SAE J211-1 (Appendix C) defines the CFC filter as a 2-pole Butterworth low-pass filter run
forward and then backward (4-pole, zero phase), with design frequency
omega_d = 2 pi CFC 2.0775 prewarped by the bilinear transform: omega_a = tan(omega_d T / 2).
That is exactly what ``scipy.signal.butter(2, 2.0775 * CFC, fs=1/T)`` designs (bilinear transform
with prewarping at the cut-off), and ``scipy.signal.filtfilt`` runs it forward and backward, so
the well-kept scipy routines are used rather than a hand-written recursion; a test checks the
coefficients against Appendix C's formulas. The combined filter is -3 dB at 5/3 CFC (F_N of the
standard), flat to within +0.5/-1 dB up to CFC (F_H), and rolls off at 24 dB per octave.
(A cut-off of 5/3 CFC per pass, seen in some public scripts, is wrong: that is the combined
-3 dB point, not the design frequency of each pass.)

Classes (crash-data section 3): vehicle structure as simulation input CFC 60, for integration to
velocity or displacement CFC 180; belt loads CFC 60; femur, tibia and ankle forces CFC 600.
"""

from __future__ import annotations

import math

import numpy as np

J211_FACTOR = 2.0775
CFC_CLASSES = (60, 180, 600, 1000)


def j211_coefficients(cfc: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of one pass of the CFC filter, from scipy's Butterworth design."""
    fs = 1.0 / dt_s
    fd = J211_FACTOR * cfc
    if fd >= fs / 2.0:
        raise ValueError(f"sampling rate {fs:.6g} Hz is too low for CFC {cfc:g}: it must exceed {2 * fd:.6g} Hz")
    from scipy import signal  # here, not at the top: its import takes about 1 s, and most runs filter nothing

    b, a = signal.butter(2, fd, btype="low", fs=fs)
    return b, a


def j211_appendix_c_coefficients(cfc: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The difference-equation coefficients exactly as SAE J211-1 Appendix C prints them
    (for the test that checks scipy's design against the standard)."""
    wd = 2.0 * math.pi * cfc * J211_FACTOR
    wa = math.sin(wd * dt_s / 2.0) / math.cos(wd * dt_s / 2.0)
    den = 1.0 + math.sqrt(2.0) * wa + wa * wa
    a0 = wa * wa / den
    a1 = 2.0 * a0
    a2 = a0
    b1 = -2.0 * (wa * wa - 1.0) / den
    b2 = (-1.0 + math.sqrt(2.0) * wa - wa * wa) / den
    # y[i] = a0 x[i] + a1 x[i-1] + a2 x[i-2] + b1 y[i-1] + b2 y[i-2]  ->  scipy (b, a) form
    return np.array([a0, a1, a2]), np.array([1.0, -b1, -b2])


def cfc_filter(x: np.ndarray, dt_s: float, cfc: float, pad_s: float = 0.01) -> np.ndarray:
    """Filter a uniformly sampled signal with CFC ``cfc``: zero phase, with the ends extended by
    ``pad_s`` of odd reflection (value and slope continuous) to reduce start-up transients.
    The padding is a numerical choice, not part of J211; check it against your protocol."""
    x = np.asarray(x, dtype=float)
    if x.size < 4:
        raise ValueError("a signal to filter needs at least 4 samples")
    b, a = j211_coefficients(cfc, dt_s)
    padlen = min(x.size - 1, max(9, int(round(pad_s / dt_s))))
    from scipy import signal

    return signal.filtfilt(b, a, x, padtype="odd", padlen=padlen)


def remove_bias(t: np.ndarray, x: np.ndarray, window_s: tuple[float, float] | None = None) -> tuple[np.ndarray, float]:
    """Subtract the mean over the pre-impact window (default: every sample before t = 0).
    Returns the corrected signal and the bias removed (0 when there is no pre-impact sample)."""
    t = np.asarray(t, float)
    lo, hi = window_s if window_s is not None else (-np.inf, 0.0)
    mask = (t >= lo) & (t < hi)
    if not mask.any():
        return np.asarray(x, float).copy(), 0.0
    bias = float(np.mean(np.asarray(x, float)[mask]))
    return np.asarray(x, float) - bias, bias


def response_db(cfc: float, dt_s: float, freq_hz: np.ndarray) -> np.ndarray:
    """Magnitude (dB) of the combined forward-backward filter at the given frequencies."""
    b, a = j211_coefficients(cfc, dt_s)
    from scipy import signal

    _, h = signal.freqz(b, a, worN=np.asarray(freq_hz, float), fs=1.0 / dt_s)
    return 20.0 * np.log10(np.abs(h) ** 2)
