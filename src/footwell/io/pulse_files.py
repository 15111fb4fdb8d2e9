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

The same readers give a test's **intrusion** (displacement) channel with ``quantity="length"``
(lengths in mm, cm, m or in), and :func:`intrusion_from_channel` / :func:`read_intrusion` turn it
into a :class:`~footwell.physics.intrusion.MeasuredIntrusion`: the toepan's rearward motion
relative to the car from the impact on. Sign: an SAE J211 x displacement is positive forward, so
a rearward intrusion is negative; a file that stores intrusion as positive rearward is read with
``sign = "rearward_positive"``.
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
#: length units of displacement (intrusion) channels, in metres
LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}
#: signs of an intrusion channel: SAE J211 x displacement (+ forward, rearward intrusion negative),
#: or intrusion stored as positive towards the occupant
INTRUSION_SIGNS = ("sae", "rearward_positive")
QUANTITIES = ("acceleration", "length")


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
               "m/sec2": "m/s2", "m/sec**2": "m/s2", "mps2": "m/s2", "meters/sec**2": "m/s2", "meters/sec2": "m/s2", "m/s²": "m/s2", "mm/s2": "mm/s2", "ft/s2": "ft/s2"}
    return aliases.get(u)


def normalise_length_unit(unit: str) -> str | None:
    """Map the length-unit spellings of test files to 'mm', 'cm', 'm' or 'in'; None if unknown."""
    u = unit.strip().lower().replace(" ", "").replace("'", "")
    aliases = {"mm": "mm", "millimeter": "mm", "millimeters": "mm", "millimetre": "mm", "millimetres": "mm", "cm": "cm",
               "centimeter": "cm", "centimeters": "cm", "centimetre": "cm", "centimetres": "cm", "m": "m", "meter": "m",
               "meters": "m", "metre": "m", "metres": "m", "in": "in", "inch": "in", "inches": "in", '"': "in"}
    return aliases.get(u)


def _unit_of(quantity: str, unit: str) -> str | None:
    return normalise_unit(unit) if quantity == "acceleration" else normalise_length_unit(unit)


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
#: the 20 fields of an INSTRUMENTATION record, by position (NHTSA Test Reference Guide, Vol. I,
#: version 5; read the same way by the public readers of real downloads: nhtsa2mat, pycrash,
#: crash-sim, SabirHusnain/Rear-End-Collision). No line of the file names them.
EV5_INSTRUMENTATION_FIELDS = ("VEHNO", "CURNO", "SENTYP", "SENLOC", "SENATT", "AXIS", "XUNITS", "YUNITS", "PREFIL", "INSMAN", "CALDAT",
                              "INSRAT", "CHLMAX", "INIVEL", "NFP", "NLP", "DELT", "DASTAT", "CHSTAT", "INSCOM")
#: SENATT codes of occupant-compartment structure: floorpan left/right front/rear (NCAP tests code
#: their rear-seat-crossmember accelerometers FLLR/FLRR, "FLOORPAN - LEFT/RIGHT REAR")
EV5_STRUCTURE_CODES = ("FLLR", "FLRR", "FLLF", "FLRF")
#: words that mark a seat-crossmember, sill or floorpan attachment in SENATT or the comment INSCOM
EV5_STRUCTURE_WORDS = ("SEAT CROSSMEMBER", "CROSSMEMBER", "SILL", "FLOORPAN", "FLOOR PAN")
#: words in AXIS or INSCOM saying that a curve was recorded with its axis reversed
EV5_REVERSED_WORDS = ("REVERSED", "INVERTED", "POLARITY", "NEGATIVE AXIS", "SIGN FLIPPED", "OPPOSITE SIGN")
_EV5_MARKER = re.compile(r"^-{3,}\s*([A-Za-z0-9 /_]+?)\s*-{3,}$")


def parse_ev5_header(path: Path) -> dict[str, list[dict]]:
    """The sections of an NHTSA EV5 header: marker lines ``----- NAME -----`` (any number of
    dashes, sections in any order, any of them absent) and ``|``-separated records read by
    position. Lines starting with '#' (the download's 'Test Number:' comment) are kept as the
    ``'#'`` section. Each record is a dict with its fields (``'fields'``) and line (``'_line'``);
    INSTRUMENTATION records also get their 20 fields by name."""
    text = _read_text(path)
    sections: dict[str, list[dict]] = {"#": []}
    current = None
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            sections["#"].append({"text": line.lstrip("#").strip(), "_line": i})
            continue
        m = _EV5_MARKER.match(line)
        if m:
            current = " ".join(m.group(1).upper().split())
            if current == "END":
                break
            sections.setdefault(current, [])
            continue
        if current is None:
            raise _err(path, f"text before the first section marker (a line like '----- TEST -----'): {line[:40]!r}; "
                             "is this an NHTSA EV5 header?", line=i)
        fields = [f.strip() for f in line.split("|")]
        rec: dict = {"fields": fields, "_line": i}
        if current == "INSTRUMENTATION":
            if len(fields) == len(EV5_INSTRUMENTATION_FIELDS) + 1 and fields[-1] == "":
                fields = fields[:-1]  # a trailing '|'
            if len(fields) < len(EV5_INSTRUMENTATION_FIELDS):
                raise _err(path, f"INSTRUMENTATION record has {len(fields)} fields; the Test Reference Guide's record has "
                                 f"{len(EV5_INSTRUMENTATION_FIELDS)} ({', '.join(EV5_INSTRUMENTATION_FIELDS)})", line=i)
            if len(fields) > len(EV5_INSTRUMENTATION_FIELDS):  # '|' inside the free-text comment
                fields = fields[:19] + ["|".join(fields[19:])]
            rec.update(zip(EV5_INSTRUMENTATION_FIELDS, fields))
        sections[current].append(rec)
    if not sections.get("INSTRUMENTATION"):
        raise _err(path, "no INSTRUMENTATION section with records (a '----- INSTRUMENTATION -----' line and '|'-separated "
                         "records): is this an NHTSA EV5 header?")
    return sections


def _int_or_none(s: str):
    try:
        return int(s.strip())
    except ValueError:
        return None


def _ev5_describe(r: dict) -> str:
    return (f"curve {r['CURNO']}: vehicle {r['VEHNO']}, {r['SENTYP']} {r['SENATT']} {r['AXIS']} {r['YUNITS']}"
            + (f" ({r['INSCOM']})" if r.get("INSCOM") else ""))


def ev5_is_vehicle_pulse(r: dict, vehicle: int) -> bool:
    """An accelerometer (SENTYP AC) on the global x axis (AXIS XG) of vehicle ``vehicle``,
    attached to the seat crossmember, a sill or the floorpan (SENATT code or its comment)."""
    if r["SENTYP"].upper() != "AC" or r["AXIS"].upper().lstrip("-+") != "XG" or _int_or_none(r["VEHNO"]) != vehicle:
        return False
    att = r["SENATT"].upper()
    words = f"{att} {r.get('INSCOM', '').upper()}"
    return att in EV5_STRUCTURE_CODES or any(w in words for w in EV5_STRUCTURE_WORDS)


def _ev5_delt_s(r: dict, where, line) -> float:
    """DELT as seconds: real downloads hold microseconds as an integer (100 = 10 kHz); a value
    below 0.01 is taken as seconds. Anything else is refused."""
    try:
        d = float(r["DELT"])
    except ValueError:
        raise _err(where, f"DELT {r['DELT']!r} of curve {r['CURNO']} is not a number", line=line, key="DELT") from None
    if 1.0 <= d <= 10000.0:
        return d * 1e-6
    if 1e-7 <= d < 1e-2:
        return d
    raise _err(where, f"DELT {r['DELT']!r} of curve {r['CURNO']} is not a time step: allowed are microseconds (1-10000, "
                      "as in NHTSA downloads) or seconds (1e-7 to 0.01)", line=line, key="DELT")


def read_ev5(header: Path | str, curve: int | None = None, vehicle: int = 1, quantity: str = "acceleration") -> RawChannel:
    """The vehicle pulse channel of an NHTSA EV5 ASCII test, as the database serves it.

    Without ``curve``: the one curve of vehicle ``vehicle`` that is an x accelerometer (SENTYP
    AC, AXIS XG) on the seat crossmember, a sill or the floorpan (:func:`ev5_is_vehicle_pulse`);
    several such curves are refused with their list and the option that chooses one. The curve
    file ``vNNNNN.CCC`` is checked against its record: NLP - NFP + 1 samples, a time column of
    (NFP + k) DELT, seconds (XUNITS), and an acceleration unit (YUNITS). The sign: the Test
    Reference Guide's AXIS is SAE J211 (X positive forward); a record whose AXIS or comment says
    the axis was reversed is flipped. ``meta['sign_note']`` states which was done.

    ``quantity="length"``: a displacement (intrusion) curve instead, YUNITS a length (MM, CM, M,
    IN); without ``curve`` the one x-axis (AXIS XG) curve of the vehicle with a length unit."""
    header = Path(header)
    sec = parse_ev5_header(header)
    rows = sec["INSTRUMENTATION"]
    for r in rows:
        if _int_or_none(r["CURNO"]) is None:
            raise _err(header, f"instrumentation record without a numeric curve number (CURNO {r['CURNO']!r})", line=r["_line"], key="CURNO")
    if curve is None:
        if quantity == "length":
            cands = [r for r in rows if _int_or_none(r["VEHNO"]) == vehicle and r["AXIS"].upper().lstrip("-+") == "XG"
                     and normalise_length_unit(r["YUNITS"]) is not None]
            if len(cands) != 1:
                listing = "; ".join(_ev5_describe(r) for r in rows[:20])
                raise _err(header, f"{len(cands)} x-axis curves of vehicle {vehicle} with a length unit (MM, CM, M, IN); choose the "
                                   f"intrusion curve with curve = N (scenario files: intrusion.curve). Curves: {listing}", key="curve")
        else:
            cands = [r for r in rows if ev5_is_vehicle_pulse(r, vehicle)]
        if not cands:
            acc = [r for r in rows if r["SENTYP"].upper() == "AC"] or rows
            listing = "; ".join(_ev5_describe(r) for r in acc[:20])
            raise _err(header, f"no x accelerometer (SENTYP AC, AXIS XG) on the seat crossmember, sill or floorpan of vehicle {vehicle}. "
                               f"Accelerometers: {listing}. Choose a curve with --curve N (scenario files: pulse.curve)")
        if len(cands) > 1:
            listing = "; ".join(_ev5_describe(r) for r in cands)
            raise _err(header, f"{len(cands)} curves qualify as the vehicle pulse ({listing}); choose one with --curve N "
                               "(scenario files: pulse.curve)")
        row = cands[0]
    else:
        matches = [r for r in rows if _int_or_none(r["CURNO"]) == int(curve)]
        if not matches:
            raise _err(header, f"no curve {curve}; the instrumentation lists curves {', '.join(r['CURNO'] for r in rows)}", key="curve")
        row = matches[0]
    line = row["_line"]
    curno = _int_or_none(row["CURNO"])
    chan = header.with_suffix(f".{curno:03d}")
    if not chan.exists():
        alt = [p for p in header.parent.glob(header.stem + ".*") if p.suffix.lower() == f".{curno:03d}"]
        if not alt:
            raise _err(chan, f"channel file of curve {curno} not found beside {header.name}")
        chan = alt[0]
    t, v = _parse_xy_lines(_read_text(chan), chan)
    if row["XUNITS"].upper() not in ("SEC", "S", "SECONDS", "SECS"):
        raise _err(header, f"XUNITS {row['XUNITS']!r} of curve {curno}: the time column must be in seconds (SEC)", line=line, key="XUNITS")
    unit = _unit_of(quantity, row["YUNITS"])
    if unit is None:
        allowed = "G'S, MPS2 (m/s2)" if quantity == "acceleration" else "MM, CM, M, IN"
        raise _err(header, f"YUNITS {row['YUNITS']!r} of curve {curno} is not {'an acceleration' if quantity == 'acceleration' else 'a length'} unit; "
                           f"allowed: {allowed}", line=line, key="YUNITS")
    nfp, nlp = _int_or_none(row["NFP"]), _int_or_none(row["NLP"])
    if nfp is None or nlp is None or nlp < nfp:
        raise _err(header, f"NFP {row['NFP']!r} and NLP {row['NLP']!r} of curve {curno} are not first and last point numbers", line=line, key="NFP")
    n_expected = nlp - nfp + 1
    if t.size != n_expected:
        raise _err(chan, f"holds {t.size} samples; the header's NLP - NFP + 1 = {nlp} - ({nfp}) + 1 = {n_expected} "
                         f"(curve {curno}, {header.name} line {line}): truncated or extra data", key="NLP")
    dt = _ev5_delt_s(row, header, line)
    step = float(np.median(np.diff(t)))
    expected_t = (nfp + np.arange(t.size)) * dt
    worst = int(np.argmax(np.abs(t - expected_t)))
    if abs(t[worst] - expected_t[worst]) > 0.5 * dt + 1e-6:
        raise _err(chan, f"time column disagrees with the header: DELT {row['DELT']} gives a step of {dt:.6g} s and sample {worst + 1} "
                         f"at {expected_t[worst]:.6g} s, the file steps by {step:.6g} s and has {t[worst]:.6g} s", key="DELT")
    reversed_axis = row["AXIS"].startswith("-") or any(w in f"{row['AXIS']} {row.get('INSCOM', '')}".upper() for w in EV5_REVERSED_WORDS)
    if reversed_axis:
        to_sae = -1.0
        note = (f"EV5 curve {curno}: the header says the axis was reversed (AXIS {row['AXIS']!r}, comment {row.get('INSCOM', '')!r}); "
                "the values were flipped to the SAE J211 sign (+x forward, frontal deceleration negative)")
    else:
        to_sae = 1.0
        note = (f"EV5 curve {curno}: AXIS {row['AXIS']} is the Test Reference Guide's global x, positive forward (SAE J211); "
                "the header does not say the axis was reversed, so the values are used with their sign as stored")
    test_no = ""
    for c in sec["#"]:
        m = re.search(r"test\s*(?:number|no\.?)\s*:\s*(\S+)", c["text"], re.IGNORECASE)
        if m:
            test_no = m.group(1)
            break
    test_no = test_no or header.stem.lstrip("vV")
    meta = {"format": "ev5", "test": test_no, "curve": curno, "vehicle": vehicle, "sensor": row["SENTYP"], "location": row["SENLOC"],
            "attachment": row["SENATT"], "axis": row["AXIS"], "comment": row.get("INSCOM", ""), "prefilter_hz": row["PREFIL"],
            "unit_in_file": row["YUNITS"], "data_status": row["DASTAT"], "first_point": nfp, "last_point": nlp, "delt_s": dt,
            "to_sae_factor": to_sae, "sign_note": note,
            "filtered_in_file": None, "filter_in_file_note": f"EV5 curve {curno}: raw data (PREFIL {row['PREFIL']} is the recorder's anti-alias prefilter, not a CFC class)"}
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


def read_isomme(mme: Path | str, channel: str = "??VEHC*AC[X1]?", quantity: str = "acceleration") -> RawChannel:
    """A channel of an ISO-MME (ISO/TS 13499) test by its code; '?', '*' and '[..]' are
    wildcards (the default matches a vehicle x acceleration, direction 'X' or '1'). Among
    several matches a centre-of-gravity channel (VEHCCG) is taken, otherwise the choice must be
    made explicit. The sampling metadata are checked against the data; the direction (position
    15) and filter class (position 16, and the 'Channel frequency class' header) are read into
    ``meta`` (:func:`isomme_direction`, :func:`isomme_filter_class`). ``quantity="length"``: a
    displacement channel (e.g. physical dimension DS), its unit a length (mm, cm, m, in)."""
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
    unit = _unit_of(quantity, unit_raw)
    if unit is None:
        allowed = "g, m/s**2" if quantity == "acceleration" else "mm, cm, m, in"
        raise _err(path, f"unknown unit {unit_raw!r}; allowed: {allowed}", key="Unit")
    t = t0 + dt * np.arange(v.size)
    to_sae, sign_note = isomme_direction(code, path)
    filtered, filter_note = isomme_filter_class(code, labels.get("channel frequency class", ""), path)
    meta = {"format": "isomme", "channel": code, "unit_in_file": unit_raw, "cfc_in_file": labels.get("channel frequency class", ""),
            "filter_class_letter": code[15] if len(code) == 16 else "", "direction": code[14] if len(code) == 16 else "",
            "to_sae_factor": to_sae, "sign_note": sign_note, "filtered_in_file": filtered, "filter_in_file_note": filter_note}
    return RawChannel(t, v, unit, str(path), meta)


#: ISO-MME channel-code filter classes (position 16), from the ISO code list (version 1.2): the
#: CFC of a class letter, or a description for the prefiltered and special classes
ISOMME_FILTER_CLASSES = {"A": 1000, "B": 600, "C": 180, "D": 60, "E": 1000, "F": 600, "G": 180, "H": 60,
                         "P": "prefiltered above CFC 1000", "Q": "prefiltered below CFC 60", "S": "special filter (see the channel header)"}


def isomme_direction(code: str, where) -> tuple[float, str]:
    """The factor that brings a channel to the SAE J211 sign, from the direction character
    (position 15): X along J211's +x (factor 1); 1 longitudinal with the sign divergent from
    J211 (factor -1). Lateral, vertical, resultant and undefined directions are refused: a
    frontal pulse is a longitudinal acceleration with a known sign."""
    if len(code) != 16:
        return 1.0, f"ISO-MME channel {code}: not a 16-character code, so no direction is given; SAE J211 sign (+x forward) assumed"
    d = code[14].upper()
    if d == "X":
        return 1.0, f"ISO-MME channel {code}: direction 'X' is SAE J211 +x (forward); values used as stored"
    if d == "1":
        return -1.0, (f"ISO-MME channel {code}: direction '1' is longitudinal with the sign opposite to SAE J211 (ISO code list); "
                      "the values were flipped to the SAE sign (+x forward)")
    what = {"Y": "lateral (Y)", "Z": "vertical (Z)", "2": "lateral ('2')", "3": "vertical ('3')", "R": "a resultant ('R', no sign)",
            "0": "undefined ('0')"}.get(d, f"unknown ({d!r})")
    raise _err(where, f"channel {code}: direction {what}; a crash pulse needs a longitudinal acceleration, direction 'X' or '1' "
                      "(position 15 of the channel code)", key="channel")


def isomme_filter_class(code: str, cfc_header: str, where) -> tuple[object, str]:
    """Whether a channel is already filtered: from its filter class letter (position 16) and its
    'Channel frequency class' header line. Returns (the CFC or description, or None when
    unfiltered; a note). A letter and a header that disagree are refused."""
    letter = code[15].upper() if len(code) == 16 else ""
    from_letter = ISOMME_FILTER_CLASSES.get(letter)
    h = cfc_header.strip().upper()
    from_header = None
    if h and h not in ("NOVALUE", "NONE", "0", "-"):
        try:
            from_header = int(float(h))
        except ValueError:
            from_header = h
    if isinstance(from_letter, int) and isinstance(from_header, int) and from_letter != from_header:
        raise _err(where, f"channel {code}: filter class letter {letter!r} means CFC {from_letter} but the header says 'Channel "
                          f"frequency class :{cfc_header}'; correct the file, or choose the filter with --cfc", key="Channel frequency class")
    filtered = from_letter if from_letter is not None else from_header
    if filtered is None:
        return None, f"ISO-MME channel {code}: filter class {letter or '?'!r} and frequency class {cfc_header or 'absent'!r}: unfiltered"
    how = f"CFC {filtered}" if isinstance(filtered, int) else filtered
    src = f"filter class letter {letter!r}" if from_letter is not None else f"'Channel frequency class :{cfc_header}'"
    return filtered, f"ISO-MME channel {code}: already filtered in the file ({how}, from its {src})"


# ---------------------------------------------------------------- CSV
def read_csv_pulse(path: Path | str, time_unit: str = "s", accel_unit: str = "g", time_column: int | str = 0, accel_column: int | str = 1,
                   quantity: str = "acceleration") -> RawChannel:
    """Two columns (time, acceleration) of a CSV file; a header row is optional. Units must be
    declared: time in s or ms, acceleration in g or m/s2. ``quantity="length"``: the second
    column is a displacement, ``accel_unit`` its length unit (mm, cm, m, in)."""
    path = Path(path)
    if time_unit not in TIME_UNITS:
        raise _err(path, f"time unit {time_unit!r} not allowed; allowed: {', '.join(TIME_UNITS)}", key="time_unit")
    unit = _unit_of(quantity, accel_unit)
    if unit is None:
        if quantity == "length":
            raise _err(path, f"length unit {accel_unit!r} not allowed; allowed: {', '.join(LENGTH_UNITS)}", key="unit")
        raise _err(path, f"acceleration unit {accel_unit!r} not allowed; allowed: g, m/s2", key="accel_unit")
    text = _read_text(path)
    sample = text[:4096]
    try:
        dialect = csv.Sniffer().sniff(sample, delimiters=",;\t ")
    except csv.Error:
        dialect = csv.excel
    reader = csv.reader(io.StringIO(text), dialect)
    try:
        rows = [(i, r) for i, r in enumerate(reader, start=1) if any(c.strip() for c in r)]
    except csv.Error as exc:  # e.g. an unterminated quote, a NUL byte or a huge field
        raise _err(path, f"is not a readable CSV file: {exc}", line=reader.line_num or None) from None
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
def pulse_from_channel(raw: RawChannel, cfc: float | str | None = "auto", sign: str | None = None,
                       bias_window_s: tuple[float, float] | None = None, impact_time_in_file_s: float = 0.0,
                       remove_bias_first: bool = True) -> Pulse:
    """Convert to m/s2 and the SAE J211 sign, remove the pre-impact bias, filter, and keep the
    samples from the impact on.

    ``sign``: None (default) takes the sign from the file's metadata (the EV5 axis or ISO-MME
    direction; a CSV has none, so SAE is assumed and said); ``"sae"`` or
    ``"deceleration_positive"`` states the file's convention and overrides the metadata.
    A pulse that would speed the car up (negative speed change) is refused unless the sign was
    given explicitly: a frontal crash pulse of the wrong sign is never used silently.

    ``cfc``: ``"auto"`` (default) filters at CFC 60 (SAE J211 vehicle structure for simulation
    input) unless the file says the channel is already filtered, which is then used as it is;
    a class number filters at that class (noting when the data were already filtered); 0 or
    None does not filter. ``meta['sign_note']`` and ``meta['filter_note']`` say what was done."""
    from footwell.io.cfc_filter import CFC_CLASSES, cfc_filter, remove_bias

    where = raw.source
    if sign is not None and sign not in SIGNS:
        raise _err(where, f"sign {sign!r} not allowed; allowed: {', '.join(SIGNS)}", key="sign")
    if cfc == 0:
        cfc = None
    if cfc is not None and cfc != "auto" and cfc not in CFC_CLASSES:
        raise _err(where, f"cfc {cfc!r} is not an SAE J211 class; allowed: auto, 0 (no filter), {', '.join(map(str, CFC_CLASSES))}", key="cfc")
    t = np.asarray(raw.time_s, float)
    a = np.asarray(raw.values, float) * ACCEL_UNITS[raw.unit]
    from_file = float(raw.meta.get("to_sae_factor", 1.0))
    file_note = raw.meta.get("sign_note") or f"{raw.meta.get('format', 'file')} {Path(where).name}: no sign metadata; SAE J211 sign (+x forward, frontal deceleration negative) assumed"
    if sign is None:
        factor, sign_note = from_file, file_note
    else:
        factor = 1.0 if sign == "sae" else -1.0
        sign_note = f"sign given as {sign!r}" + ("" if sign == "sae" else " (values flipped to the SAE J211 sign)")
        if raw.meta.get("sign_note"):
            sign_note += f"; this overrides the file's metadata ({raw.meta['sign_note']})"
    a = a * factor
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
    filtered_in_file = raw.meta.get("filtered_in_file")
    in_file = raw.meta.get("filter_in_file_note", "")
    if cfc == "auto":
        if filtered_in_file is not None:
            cfc_used = None
            filter_note = f"{in_file}; used as it is (no further filtering; --cfc N filters it again)"
        else:
            cfc_used = 60
            filter_note = (f"{in_file}; " if in_file else "") + "filtered at CFC 60 (SAE J211-1, vehicle structure as simulation input)"
    elif cfc is None:
        cfc_used = None
        filter_note = (f"{in_file}; " if in_file else "") + "not filtered (cfc 0 given)"
    else:
        cfc_used = int(cfc)
        filter_note = (f"{in_file}; " if in_file else "") + f"filtered at CFC {cfc_used} as asked"
        if filtered_in_file is not None:
            filter_note += " although the data were already filtered: filtered again"
    if cfc_used is not None:
        a = cfc_filter(a, dt, cfc_used)
    keep = t >= impact_time_in_file_s - 1e-12
    if keep.sum() < 2:
        raise _err(where, f"no samples after the impact time {impact_time_in_file_s} s (data from {t[0]:.4g} to {t[-1]:.4g} s)")
    a = a[keep]
    meta = {**{k: v for k, v in raw.meta.items() if k not in ("sign_note", "to_sae_factor")}, "file": raw.source, "cfc": cfc_used,
            "bias_removed_m_per_s2": bias, "sign": sign or "from the file", "sign_note": sign_note, "filter_note": filter_note,
            "sample_interval_s": dt}
    pulse = Pulse(dt, a, name=Path(raw.source).name, meta=meta)
    if pulse.delta_v_m_per_s < 0.0 and sign is None:
        raise _err(where, f"with the sign taken from the file ({sign_note}) this pulse speeds the car up by {-pulse.delta_v_m_per_s * 3.6:.1f} km/h: "
                          "a frontal crash pulse decelerates (negative SAE x acceleration). If the file stores deceleration as positive, "
                          "pass --sign deceleration_positive (scenario files: pulse.sign); for a rear impact, --sign sae", key="sign")
    if pulse.delta_v_m_per_s < 0.0:
        meta["sign_note"] += f"; NOTE: with this sign the car speeds up by {-pulse.delta_v_m_per_s * 3.6:.1f} km/h (not a frontal crash)"
    return pulse


def _file_format(path: Path, fmt: str | None) -> str:
    """The format: ``fmt`` checked, or by extension when None (.ev5, .mme or a folder: ISO-MME, else CSV)."""
    if fmt is None:
        ext = path.suffix.lower()
        fmt = "ev5" if ext == ".ev5" else "isomme" if ext == ".mme" or path.is_dir() else "csv"
    if fmt not in FORMATS:
        raise _err(path, f"format {fmt!r} not allowed; allowed: {', '.join(FORMATS)}", key="format")
    return fmt


def read_pulse(path: Path | str, fmt: str | None = None, *, channel: str | None = None, curve: int | None = None, vehicle: int = 1,
               time_unit: str = "s", accel_unit: str = "g", cfc: float | str | None = "auto", sign: str | None = None,
               bias_window_s: tuple[float, float] | None = None) -> Pulse:
    """Read a pulse file of any supported format (by extension when ``fmt`` is None); ``cfc`` and
    ``sign`` as in :func:`pulse_from_channel`."""
    path = Path(path)
    fmt = _file_format(path, fmt)
    if fmt == "ev5":
        raw = read_ev5(path, curve=curve, vehicle=vehicle)
    elif fmt == "isomme":
        raw = read_isomme(path, channel=channel or "??VEHC*AC[X1]?")
    else:
        raw = read_csv_pulse(path, time_unit=time_unit, accel_unit=accel_unit)
    return pulse_from_channel(raw, cfc=cfc, sign=sign, bias_window_s=bias_window_s)


# ---------------------------------------------------------------- intrusion (displacement) channels
def intrusion_from_channel(raw: RawChannel, sign: str | None = None, cfc: int | str | None = "auto", floorpan: bool = False,
                           impact_time_in_file_s: float = 0.0):
    """A displacement channel as a :class:`~footwell.physics.intrusion.MeasuredIntrusion`: in
    metres, positive rearward (towards the occupant), relative to the car, from the impact on.

    ``sign``: None takes the file's metadata (EV5 axis, ISO-MME direction; a CSV has none, so SAE
    J211 is assumed and said): an SAE x displacement is positive forward, so rearward = -x.
    ``"sae"`` or ``"rearward_positive"`` states the file's convention. An intrusion that would
    end forward of where it started is refused unless the sign was given (a sign error is never
    used silently). The pre-impact mean is removed (when there are samples before the impact),
    then the value at the impact, so the toepan starts in place. ``cfc``: ``"auto"`` (default)
    filters at CFC 60 unless the file says the channel is already filtered (the contacts use the
    displacement's time derivative, and a derivative of unfiltered noise is large: the synthetic
    file's 0.3 mm noise at 10 kHz gives 12 m/s peaks unfiltered, 4.5 m/s at CFC 60 against the
    ramp's 4.4 m/s); 60, 180, 600 or 1000 filters with that SAE J211 class; None or 0, no filter. ``floorpan``:
    the floorpan moves with the toepan. ``meta['sign_note']`` and ``meta['filter_note']`` say
    what was done."""
    from footwell.io.cfc_filter import CFC_CLASSES, cfc_filter, remove_bias
    from footwell.physics.intrusion import MeasuredIntrusion

    where = raw.source
    if sign is not None and sign not in INTRUSION_SIGNS:
        raise _err(where, f"sign {sign!r} not allowed; allowed: {', '.join(INTRUSION_SIGNS)}", key="sign")
    if cfc is not None and cfc != "auto" and cfc != 0 and cfc not in CFC_CLASSES:
        raise _err(where, f"cfc {cfc!r} is not an SAE J211 class; allowed: auto, 0 (no filter), {', '.join(map(str, CFC_CLASSES))}", key="cfc")
    if raw.unit not in LENGTH_UNITS:
        raise _err(where, f"unit {raw.unit!r} is not a length unit; allowed: {', '.join(LENGTH_UNITS)}", key="unit")
    t = np.asarray(raw.time_s, float) - impact_time_in_file_s
    x = np.asarray(raw.values, float) * LENGTH_UNITS[raw.unit]
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise _err(where, f"time does not increase at sample {k + 1} (t = {t[k]:.6g} then {t[k + 1]:.6g} s)")
    file_note = raw.meta.get("sign_note") or f"{raw.meta.get('format', 'file')} {Path(where).name}: no sign metadata; SAE J211 sign (+x forward, rearward intrusion negative) assumed"
    if sign is None:
        to_rear, sign_note = -float(raw.meta.get("to_sae_factor", 1.0)), file_note + "; rearward intrusion = -x"
    else:
        to_rear = -1.0 if sign == "sae" else 1.0
        sign_note = f"sign given as {sign!r}" + (" (rearward intrusion = -x)" if sign == "sae" else " (values are rearward intrusion)")
        if raw.meta.get("sign_note"):
            sign_note += f"; this overrides the file's metadata ({raw.meta['sign_note']})"
    r = to_rear * x
    in_file = raw.meta.get("filter_in_file_note", "")
    if cfc == "auto":
        cfc_used = None if raw.meta.get("filtered_in_file") is not None else 60
    else:
        cfc_used = None if not cfc else int(cfc)
    if cfc_used is not None:
        dt = float(np.median(d))
        if np.max(np.abs(d - dt)) > 1e-3 * dt:  # non-uniform sampling: resample onto the median interval
            tt = np.arange(t[0], t[-1] + 0.5 * dt, dt)
            r = np.interp(tt, t, r)
            t = tt
        r = cfc_filter(r, dt, cfc_used)
        filter_note = (f"{in_file}; " if in_file else "") + (f"filtered at CFC {cfc_used} (SAE J211-1)"
                                                              + (" (cfc auto)" if cfc == "auto" else " as asked"))
        if raw.meta.get("filtered_in_file") is not None:
            filter_note += " although the data were already filtered: filtered again"
    elif cfc == "auto":
        filter_note = f"{in_file}; used as it is (no further filtering; cfc = N filters it again)"
    else:
        filter_note = (f"{in_file}; " if in_file else "") + "not filtered (cfc 0 given)"
    r, bias = remove_bias(t, r)
    keep = t >= -1e-12
    if keep.sum() < 4:
        raise _err(where, f"holds {int(keep.sum())} samples from the impact (t = 0) on; an intrusion needs at least 4 "
                          f"(data from {t[0]:.4g} to {t[-1]:.4g} s)")
    at_impact = float(np.interp(0.0, t, r))
    t, r = t[keep], r[keep] - at_impact
    if t[0] > 1e-12:  # the impact itself, where the toepan is in place
        t, r = np.concatenate(([0.0], t)), np.concatenate(([0.0], r))
    else:
        t[0], r[0] = 0.0, 0.0
    if r[-1] < 0.0 and sign is None:
        raise _err(where, f"with the sign taken from the file ({sign_note}) the toepan ends {-r[-1] * 100:.1f} cm forward of where it "
                          "started, away from the occupant. If the file stores intrusion as positive rearward, give sign = "
                          "\"rearward_positive\" (scenario files: intrusion.sign); to use it as it is, sign = \"sae\"", key="sign")
    meta = {**{k: v for k, v in raw.meta.items() if k not in ("sign_note", "to_sae_factor")}, "file": raw.source, "unit": raw.unit,
            "sign": sign or "from the file", "sign_note": sign_note, "filter_note": filter_note, "cfc": cfc_used,
            "bias_removed_m": bias, "value_at_impact_removed_m": at_impact}
    return MeasuredIntrusion(t, r, floorpan=bool(floorpan), name=Path(raw.source).name, meta=meta)


def read_intrusion(path: Path | str, fmt: str | None = None, *, channel: str | None = None, curve: int | None = None, vehicle: int = 1,
                   time_unit: str = "s", unit: str = "mm", cfc: int | str | None = "auto", sign: str | None = None, floorpan: bool = False):
    """Read a toepan intrusion (displacement) channel of any supported format (by extension when
    ``fmt`` is None): EV5 (``curve``, or the one x-axis curve with a length unit), ISO-MME
    (``channel``: a code or pattern, default any x displacement ``*DS[X1]?``), CSV (columns time
    and displacement; ``time_unit``, ``unit`` and, by name or index, ``channel`` for the value
    column). ``sign``, ``cfc`` and ``floorpan`` as in :func:`intrusion_from_channel`."""
    path = Path(path)
    fmt = _file_format(path, fmt)
    if fmt == "ev5":
        raw = read_ev5(path, curve=curve, vehicle=vehicle, quantity="length")
    elif fmt == "isomme":
        raw = read_isomme(path, channel=channel or "*DS[X1]?", quantity="length")
    else:
        col: int | str = 1
        if channel:
            col = int(channel) if channel.isdigit() else channel
        raw = read_csv_pulse(path, time_unit=time_unit, accel_unit=unit, accel_column=col, quantity="length")
    return intrusion_from_channel(raw, sign=sign, cfc=cfc, floorpan=floorpan)
