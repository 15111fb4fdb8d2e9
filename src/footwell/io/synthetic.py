"""Writers of small crash-test files in the formats footwell reads, with known content.

They make the test fixtures and the example data (``examples/data``): every file they write
is synthetic and says so in its header. They are also a way to hand a footwell pulse to tools
that read these formats.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from footwell.io.output import write_text
from footwell.physics.vehicle_pulse import G0, Pulse


def padded_signal(pulse: Pulse, pre_s: float = 0.02, post_s: float = 0.05, bias_g: float = 0.0, noise_g: float = 0.0, seed: int = 0):
    """Time (s) and acceleration (g, SAE sign) of ``pulse`` with pre-impact and post-pulse samples,
    a constant bias and seeded white noise, as a test file would hold it."""
    dt = pulse.dt_s
    n_pre = int(round(pre_s / dt))
    n_post = int(round(post_s / dt))
    a = np.concatenate([np.zeros(n_pre), pulse.accel_m_per_s2, np.zeros(n_post)]) / G0
    t = (np.arange(a.size) - n_pre) * dt
    rng = np.random.default_rng(seed)
    return t, a + bias_g + noise_g * rng.standard_normal(a.size)


def write_ev5(directory: Path | str, test_no: int, t: np.ndarray, accel_g: np.ndarray, curve: int = 94, attachment: str = "FLRR",
              comment: str = "RIGHT REAR SEAT CROSSMEMBER X", extra_curves: dict | None = None) -> Path:
    """An NHTSA EV5 ASCII test as the database serves it: header ``vNNNNN.EV5`` with dashed
    section markers and '|'-separated records read by position (INSTRUMENTATION: the Test
    Reference Guide's 20 fields, codes SENTYP AC, AXIS XG, YUNITS G'S, XUNITS SEC, DELT in
    microseconds, NFP negative for pre-trigger points), and one file ``vNNNNN.CCC`` per curve of
    ``time<TAB>value`` lines. ``t`` must be uniformly sampled on a grid of whole microseconds.
    ``extra_curves``: {curve: (SENATT code, AXIS code, comment)}, each holding 0.1 x the signal."""
    curves = {curve: ("AC", attachment, "XG", "G'S", comment, np.asarray(accel_g, float))}
    for c, (senatt, axis, inscom) in (extra_curves or {}).items():
        curves[c] = ("AC", senatt, axis, "G'S", inscom, 0.1 * np.asarray(accel_g, float))
    return write_ev5_curves(directory, test_no, t, curves)


def write_ev5_curves(directory: Path | str, test_no: int, t: np.ndarray, curves: dict) -> Path:
    """An EV5 test of several curves of any sensor type on one time grid (as :func:`write_ev5`):
    ``curves`` is {curve: (SENTYP, SENATT, AXIS, YUNITS, comment, values)}, e.g. an
    accelerometer ("AC", ..., "G'S") and a displacement curve ("DS", ..., "MM")."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    stem = f"v{test_no:05d}"
    delt_us = int(round((t[1] - t[0]) * 1e6))
    nfp = int(round(t[0] / (delt_us * 1e-6)))
    nlp = nfp + t.size - 1

    def record(c, sentyp, senatt, axis, yunits, inscom):
        return "|".join(["1", str(c), sentyp, "NA", senatt, axis, "SEC", yunits, "2800", "SYNTHETIC", "01/JAN/2000", "1", "100", "0",
                         str(nfp), str(nlp), str(delt_us), "AM", "P", inscom])

    lines = [
        f"# Source: SYNTHETIC file written by footwell (not NHTSA data) - Test Number: {test_no:05d}",
        "----- EV5 -----",
        "----- TEST -----",
        "|".join(["V5", "SYNTHETIC TEST FILE WRITTEN BY FOOTWELL (NOT NHTSA DATA)", "", "01/JAN/2000", "FOOTWELL", "", "", "RES", "VTV", "CON",
                  "DRY", "20", "OTH", "OTH", "0", "0", "0", "0", str(len(curves)), ""]),
        "----- VEHICLE -----",
        "|".join(["1", "SYNTHETIC", "SYNTHETIC", "2000"] + [""] * 77),
        "----- INSTRUMENTATION -----",
        *[record(c, *spec[:5]) for c, spec in curves.items()],
        "----- END -----",
    ]
    header = d / f"{stem}.EV5"
    write_text(header, "\n".join(lines) + "\n")
    for c, spec in curves.items():
        write_text(d / f"{stem}.{c:03d}", "\n".join(f"{ti:.6f}\t{vi:.6f}" for ti, vi in zip(t, spec[5])) + "\n")
    return header


def write_isomme(directory: Path | str, test: str, t: np.ndarray, accel_g: np.ndarray, code: str = "10VEHCCG0000ACX0", unit: str = "g",
                 what: str = "vehicle CG acceleration x") -> Path:
    """An ISO-MME test: test.mme, Channel/test.chn and Channel/test.001 (one channel, ``code``,
    in ``unit``; e.g. a displacement channel code ...DSX0 in mm)."""
    d = Path(directory)
    (d / "Channel").mkdir(parents=True, exist_ok=True)
    dt = float(t[1] - t[0])
    write_text(d / f"{test}.mme", "\n".join([
        "Data format edition number  :1.6",
        f"Laboratory test ref. number :{test}",
        "Title                       :SYNTHETIC TEST WRITTEN BY FOOTWELL (NOT MEASURED DATA)",
        "Number of channels          :1",
    ]) + "\n")
    write_text(d / "Channel" / f"{test}.chn", "\n".join([
        "Instrumentation standard    :ISO 6487",
        "Number of channels          :1",
        f"Name of channel 001         :{code} / {what}",
    ]) + "\n")
    header = [
        "Data format edition number  :1.6",
        f"Name of the channel         :{what}",
        f"Channel code                :{code}",
        f"Unit                        :{unit}",
        f"Sampling interval           :{dt:.8f}",
        f"Time of first sample        :{t[0]:.8f}",
        f"Number of samples           :{t.size}",
        "Channel frequency class     :NOVALUE",
    ]
    write_text(d / "Channel" / f"{test}.001", "\n".join(header + [f"{v:.6f}" for v in accel_g]) + "\n")
    return d / f"{test}.mme"


def write_csv(path: Path | str, t: np.ndarray, accel_g: np.ndarray, time_unit: str = "s") -> Path:
    f = 1000.0 if time_unit == "ms" else 1.0
    write_text(path, f"time_{time_unit},accel_g\n" + "\n".join(f"{ti * f:.6f},{ai:.6f}" for ti, ai in zip(t, accel_g)) + "\n")
    return Path(path)
