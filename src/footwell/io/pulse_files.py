"""Crash pulses from the files the field publishes: NHTSA EV5 ASCII, ISO-MME, plain CSV.

Reader choice: pyisomme (ISO-MME) pins numpy ~= 1.26 and scipy ~= 1.12 and pulls in plotly,
kaleido, astropy and python-pptx, so it cannot be installed beside current numpy/scipy; no
maintained Python reader of NHTSA's EV5 ASCII format was found (crashmetrics has a correct
J211 filter but no EV5 or ISO-MME reader). Both formats are short line-oriented text, so they
are read here, with every value checked: a public export's metadata (units, sampling, sample
counts) is verified against the data rather than trusted.

Every reader returns a :class:`RawChannel` (time in s, values in the file's unit);
:func:`pulse_from_channel` converts units and sign, removes the pre-impact bias, applies the
SAE J211 CFC filter and returns a :class:`~footwell.physics.vehicle_pulse.Pulse` starting at the
impact (t = 0 of the test, the trigger).

Sign: SAE J211, +x forward, so a frontal deceleration is negative. A file whose deceleration is
positive is read with ``sign = "deceleration_positive"``.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from footwell.errors import FootwellInputError, Problem
from footwell.physics.vehicle_pulse import G0, Pulse

ACCEL_UNITS = {"g": G0, "m/s2": 1.0, "m/s^2": 1.0, "m/s**2": 1.0, "mm/s2": 1e-3, "ft/s2": 0.3048}
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
SIGNS = ("sae", "deceleration_positive")
FORMATS = ("ev5", "isomme", "csv")


@dataclass
class RawChannel:
    """One measured channel as read: time (s), values in ``unit``, and where it came from."""

    time_s: np.ndarray
    values: np.ndarray
    unit: str
    source: str
    meta: dict = field(default_factory=dict)


def _err(where, msg, line=None, key=None):
    return FootwellInputError([Problem(str(where), msg, key=key, line=line)])


def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise _err(path, "file not found") from None
    except IsADirectoryError:
        raise _err(path, "is a directory, expected a file") from None
    if b"\x00" in raw[:4096]:
        raise _err(path, "is a binary file, expected text (EV5 ASCII, ISO-MME or CSV)")
    for enc in ("utf-8", "latin-1"):
        try:
            return raw.decode(enc)
        except UnicodeDecodeError:
            continue
    raise _err(path, "cannot be decoded as text")  # pragma: no cover (latin-1 decodes anything)


def normalise_unit(unit: str) -> str | None:
    """Map the unit spellings of test files to 'g' or 'm/s2' etc.; None if unknown."""
    u = unit.strip().lower().replace(" ", "").replace("'", "")
    aliases = {"g": "g", "gs": "g", "gravity": "g", "g-s": "g", "m/s2": "m/s2", "m/s**2": "m/s2", "m/s^2": "m/s2",
               "m/sec2": "m/s2", "m/sec**2": "m/s2", "mps2": "m/s2", "mm/s2": "mm/s2", "ft/s2": "ft/s2"}
    return aliases.get(u)


def _parse_xy_lines(text: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """'time value' pairs, one per line (tab, spaces or comma); every bad line is reported."""
    t, v, problems = [], [], []
    for i, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        parts = re.split(r"[\t ,;]+", s)
        if len(parts) < 2:
            problems.append(Problem(str(path), f"expected 'time value', got {s[:40]!r}", line=i))
            continue
        try:
            a, b = float(parts[0]), float(parts[1])
        except ValueError:
            problems.append(Problem(str(path), f"not two numbers: {s[:40]!r}", line=i))
            continue
        if not (math.isfinite(a) and math.isfinite(b)):
            problems.append(Problem(str(path), f"non-finite value: {s[:40]!r}", line=i))
            continue
        t.append(a)
        v.append(b)
        if len(problems) > 20:
            break
    if problems:
        raise FootwellInputError(problems)
    if len(t) < 4:
        raise _err(path, f"holds {len(t)} samples; a pulse needs at least 4")
    return np.array(t), np.array(v)


# ---------------------------------------------------------------- NHTSA EV5 ASCII
def parse_ev5_header(path: Path) -> dict[str, list[dict]]:
    """Sections of an EV5 header ('--- NAME ---'); in each, the first '|' line names the fields
    and every following line is a record."""
    text = _read_text(path)
    sections: dict[str, list[dict]] = {}
    current = None
    names = None
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        m = re.match(r"^-{2,}\s*([A-Za-z ]+?)\s*-{2,}$", line)
        if m:
            current = m.group(1).upper()
            if current == "END":
                break
            sections[current] = []
            names = None
            continue
        if current is None:
            raise _err(path, "text before the first '--- SECTION ---' line", line=i)
        fields = [f.strip() for f in line.split("|")]
        if names is None:
            names = [f.upper() for f in fields]
            continue
        if len(fields) != len(names):
            raise _err(path, f"section {current}: {len(fields)} fields, the header row has {len(names)}", line=i)
        rec = dict(zip(names, fields))
        rec["_line"] = i
        sections[current].append(rec)
    if "INSTRUMENTATION" not in sections:
        raise _err(path, "no '--- INSTRUMENTATION ---' section: is this an NHTSA EV5 header?")
    return sections


#: preferred sensor locations for the vehicle pulse, best first (crash-data section 2)
EV5_PREFERRED_LOCATIONS = ("VEHICLE CG", "CG", "REAR SEAT CROSSMEMBER", "SEAT CROSSMEMBER", "LEFT REAR SILL", "RIGHT REAR SILL",
                           "SILL", "FLOOR PAN", "FLOORPAN", "FLOOR")


def _int_or_none(s: str):
    try:
        return int(s.strip())
    except ValueError:
        return None


def read_ev5(header: Path | str, curve: int | None = None, vehicle: int = 1) -> RawChannel:
    """A channel of an NHTSA EV5 ASCII test: the vehicle's x accelerometer, chosen from the
    instrumentation rows, or the curve number ``curve``."""
    header = Path(header)
    sec = parse_ev5_header(header)
    rows = sec["INSTRUMENTATION"]
    for r in rows:
        if "CURNO" not in r or _int_or_none(r["CURNO"]) is None:
            raise _err(header, "instrumentation row without a numeric curve number (CURNO)", line=r["_line"], key="CURNO")
    if curve is None:
        cands = []
        for r in rows:
            sen = r.get("SENTYPD", "").upper()
            axis = r.get("AXISD", "").upper()
            veh = r.get("VEHNO", "1").strip()
            if "ACCEL" in sen and axis.startswith("X") and veh == str(vehicle):
                loc = r.get("SENLOCD", "").upper()
                rank = next((k for k, p in enumerate(EV5_PREFERRED_LOCATIONS) if p in loc), len(EV5_PREFERRED_LOCATIONS))
                cands.append((rank, _int_or_none(r["CURNO"]), r))
        if not cands:
            listing = "; ".join(f"curve {r['CURNO']}: {r.get('SENTYPD', '?')} {r.get('SENLOCD', '?')} {r.get('AXISD', '?')}" for r in rows[:12])
            raise _err(header, f"no x-axis accelerometer on vehicle {vehicle} in the instrumentation; give curve = N. Curves: {listing}")
        cands.sort(key=lambda c: (c[0], c[1]))
        row = cands[0][2]
    else:
        matches = [r for r in rows if _int_or_none(r["CURNO"]) == int(curve)]
        if not matches:
            raise _err(header, f"no curve {curve}; the instrumentation lists curves {', '.join(r['CURNO'] for r in rows)}", key="curve")
        row = matches[0]
    curno = _int_or_none(row["CURNO"])
    chan = header.with_suffix(f".{curno:03d}")
    if not chan.exists():
        alt = [p for p in header.parent.glob(header.stem + ".*") if p.suffix.lower() == f".{curno:03d}"]
        if not alt:
            raise _err(chan, f"channel file of curve {curno} not found beside {header.name}")
        chan = alt[0]
    t, v = _parse_xy_lines(_read_text(chan), chan)
    unit_raw = row.get("YUNITSD", "G'S")
    unit = normalise_unit(unit_raw)
    if unit is None:
        raise _err(header, f"unknown acceleration unit {unit_raw!r} of curve {curno}; allowed: G's, m/s2", line=row["_line"], key="YUNITSD")
    meta = {"format": "ev5", "curve": curno, "vehicle": vehicle, "sensor": row.get("SENTYPD", ""), "location": row.get("SENLOCD", ""),
            "axis": row.get("AXISD", ""), "prefilter": row.get("PREFIL", ""), "unit_in_file": unit_raw, "data_status": row.get("DASTATD", "")}
    test = sec.get("TEST", [{}])
    if test:
        meta["test"] = test[0].get("TSTNO", "")
    return RawChannel(t, v, unit, str(chan), meta)


# ---------------------------------------------------------------- ISO-MME
def _label_lines(text: str, path: Path) -> tuple[dict[str, str], int]:
    """'Label :value' header lines; returns the labels and the index of the first data line."""
    labels: dict[str, str] = {}
    lines = text.splitlines()
    for i, line in enumerate(lines):
        s = line.strip()
        if not s:
            continue
        if ":" in s and not re.match(r"^[-+]?(\d|\.\d)", s):
            k, val = s.split(":", 1)
            labels.setdefault(k.strip().lower(), val.strip())
            continue
        return labels, i
    return labels, len(lines)


def read_isomme(mme: Path | str, channel: str = "??VEHC*ACX?") -> RawChannel:
    """A channel of an ISO-MME (ISO/TS 13499) test by its code; '?' and '*' are wildcards. Among
    several matches a centre-of-gravity channel (VEHCCG) is taken, otherwise the choice must be
    made explicit."""
    mme = Path(mme)
    if mme.is_dir():
        found = sorted(mme.glob("*.mme")) + sorted(mme.glob("*.MME"))
        if not found:
            raise _err(mme, "directory without a .mme file")
        mme = found[0]
    _read_text(mme)  # exists and is text
    chdir = next((d for d in (mme.parent / "Channel", mme.parent / "CHANNEL", mme.parent / "channel") if d.is_dir()), None)
    if chdir is None:
        raise _err(mme, "no 'Channel' directory beside the .mme file")
    chn = next(iter(sorted(chdir.glob("*.chn")) + sorted(chdir.glob("*.CHN"))), None)
    if chn is None:
        raise _err(chdir, "no .chn channel list")
    text = _read_text(chn)
    codes: dict[int, str] = {}
    for i, line in enumerate(text.splitlines(), start=1):
        m = re.match(r"^\s*name of channel\s+(\d+)\s*:\s*([^\s/]+)", line, re.IGNORECASE)
        if m:
            codes[int(m.group(1))] = m.group(2).strip()
    if not codes:
        raise _err(chn, "lists no 'Name of channel NNN :CODE' lines")
    pat = channel.upper()
    hits = [(n, c) for n, c in codes.items() if fnmatch.fnmatchcase(c.upper(), pat)]
    if not hits:
        raise _err(chn, f"no channel matches {channel!r}; channels: {', '.join(c for c in codes.values())}", key="channel")
    if len(hits) > 1:
        cg = [h for h in hits if "VEHCCG" in h[1].upper()]
        if len(cg) == 1:
            hits = cg
        else:
            raise _err(chn, f"{len(hits)} channels match {channel!r} ({', '.join(c for _, c in hits)}); give the full code", key="channel")
    num, code = hits[0]
    path = chn.with_suffix(f".{num:03d}")
    if not path.exists():
        raise _err(path, f"channel file of {code} not found")
    text = _read_text(path)
    labels, start = _label_lines(text, path)
    try:
        dt = float(labels.get("sampling interval", "nan"))
        t0 = float(labels.get("time of first sample", "0"))
        nsamp = int(float(labels.get("number of samples", "nan")))
    except ValueError:
        raise _err(path, "sampling interval, time of first sample or number of samples is not a number") from None
    if not (math.isfinite(dt) and 1e-7 <= dt <= 1e-2):
        raise _err(path, f"sampling interval {labels.get('sampling interval')!r} s is not plausible (1e-7 to 1e-2 s)", key="Sampling interval")
    values, problems = [], []
    body = text.splitlines()[start:]
    for k, line in enumerate(body, start=start + 1):
        s = line.strip()
        if not s:
            continue
        try:
            x = float(s)
        except ValueError:
            problems.append(Problem(str(path), f"not a number: {s[:40]!r}", line=k))
            if len(problems) > 20:
                break
            continue
        values.append(x)
    if problems:
        raise FootwellInputError(problems)
    if len(values) != nsamp:
        raise _err(path, f"header says {nsamp} samples, the file holds {len(values)}", key="Number of samples")
    v = np.array(values)
    if not np.all(np.isfinite(v)):
        raise _err(path, "holds NaN or Inf values")
    unit_raw = labels.get("unit", "")
    unit = normalise_unit(unit_raw)
    if unit is None:
        raise _err(path, f"unknown unit {unit_raw!r}; allowed: g, m/s**2", key="Unit")
    t = t0 + dt * np.arange(v.size)
    meta = {"format": "isomme", "channel": code, "unit_in_file": unit_raw, "cfc_in_file": labels.get("channel frequency class", ""),
            "filter_class_letter": code[-1] if len(code) == 16 else ""}
    return RawChannel(t, v, unit, str(path), meta)


# ---------------------------------------------------------------- CSV
def read_csv_pulse(path: Path | str, time_unit: str = "s", accel_unit: str = "g", time_column: int | str = 0, accel_column: int | str = 1) -> RawChannel:
    """Two columns (time, acceleration) of a CSV file; a header row is optional. Units must be
    declared: time in s or ms, acceleration in g or m/s2."""
    path = Path(path)
    if time_unit not in TIME_UNITS:
        raise _err(path, f"time unit {time_unit!r} not allowed; allowed: {', '.join(TIME_UNITS)}", key="time_unit")
    unit = normalise_unit(accel_unit)
    if unit is None:
        raise _err(path, f"acceleration unit {accel_unit!r} not allowed; allowed: g, m/s2", key="accel_unit")
    text = _read_text(path)
    sample = text[:4096]
    try:
        dialect = csv.Sniffer().sniff(sample, delimiters=",;\t ")
    except csv.Error:
        dialect = csv.excel
    reader = csv.reader(io.StringIO(text), dialect)
    rows = [(i, r) for i, r in enumerate(reader, start=1) if any(c.strip() for c in r)]
    if not rows:
        raise _err(path, "is empty")
    header = None
    first = rows[0][1]
    try:
        [float(c) for c in first if c.strip()]
    except ValueError:
        header = [c.strip() for c in first]
        rows = rows[1:]

    def col(c):
        if isinstance(c, int):
            return c
        if header is None or c not in header:
            raise _err(path, f"no column named {c!r}; columns: {', '.join(header or [])}", key="column")
        return header.index(c)

    it, ia = col(time_column), col(accel_column)
    t, v, problems = [], [], []
    for i, r in rows:
        try:
            a, b = float(r[it]), float(r[ia])
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
        except (ValueError, IndexError):
            problems.append(Problem(str(path), f"row {','.join(r)[:40]!r} has no finite numbers in columns {it} and {ia}", line=i))
            if len(problems) > 20:
                break
            continue
        t.append(a)
        v.append(b)
    if problems:
        raise FootwellInputError(problems)
    if len(t) < 4:
        raise _err(path, f"holds {len(t)} samples; a pulse needs at least 4")
    return RawChannel(np.array(t) * TIME_UNITS[time_unit], np.array(v), unit, str(path), {"format": "csv", "unit_in_file": accel_unit, "time_unit": time_unit})


# ---------------------------------------------------------------- to a Pulse
def pulse_from_channel(raw: RawChannel, cfc: float | None = 60, sign: str = "sae", bias_window_s: tuple[float, float] | None = None,
                       impact_time_in_file_s: float = 0.0, remove_bias_first: bool = True) -> Pulse:
    """Convert to m/s2 and the SAE sign, remove the pre-impact bias, filter (CFC, None for no
    filter), and keep the samples from the impact on."""
    from footwell.io.cfc_filter import cfc_filter, remove_bias

    where = raw.source
    if sign not in SIGNS:
        raise _err(where, f"sign {sign!r} not allowed; allowed: {', '.join(SIGNS)}", key="sign")
    t = np.asarray(raw.time_s, float)
    a = np.asarray(raw.values, float) * ACCEL_UNITS[raw.unit]
    if sign == "deceleration_positive":
        a = -a
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise _err(where, f"time does not increase at sample {k + 1} (t = {t[k]:.6g} then {t[k + 1]:.6g} s)")
    dt = float(np.median(d))
    if np.max(np.abs(d - dt)) > 1e-3 * dt:
        # non-uniform sampling: resample onto the median interval
        tt = np.arange(t[0], t[-1] + 0.5 * dt, dt)
        a = np.interp(tt, t, a)
        t = tt
    bias = 0.0
    if remove_bias_first:
        a, bias = remove_bias(t - impact_time_in_file_s, a, bias_window_s)
    if cfc is not None:
        a = cfc_filter(a, dt, cfc)
    keep = t >= impact_time_in_file_s - 1e-12
    if keep.sum() < 2:
        raise _err(where, f"no samples after the impact time {impact_time_in_file_s} s (data from {t[0]:.4g} to {t[-1]:.4g} s)")
    a = a[keep]
    meta = {**raw.meta, "file": raw.source, "cfc": cfc, "bias_removed_m_per_s2": bias, "sign": sign, "sample_interval_s": dt}
    return Pulse(dt, a, name=Path(raw.source).name, meta=meta)


def read_pulse(path: Path | str, fmt: str | None = None, *, channel: str | None = None, curve: int | None = None, vehicle: int = 1,
               time_unit: str = "s", accel_unit: str = "g", cfc: float | None = 60, sign: str = "sae",
               bias_window_s: tuple[float, float] | None = None) -> Pulse:
    """Read a pulse file of any supported format (by extension when ``fmt`` is None)."""
    path = Path(path)
    if fmt is None:
        ext = path.suffix.lower()
        fmt = "ev5" if ext == ".ev5" else "isomme" if ext == ".mme" or path.is_dir() else "csv"
    if fmt not in FORMATS:
        raise _err(path, f"format {fmt!r} not allowed; allowed: {', '.join(FORMATS)}", key="format")
    if fmt == "ev5":
        raw = read_ev5(path, curve=curve, vehicle=vehicle)
    elif fmt == "isomme":
        raw = read_isomme(path, channel=channel or "??VEHC*ACX?")
    else:
        raw = read_csv_pulse(path, time_unit=time_unit, accel_unit=accel_unit)
    return pulse_from_channel(raw, cfc=cfc, sign=sign, bias_window_s=bias_window_s)
