"""Analytic pulses written as short specifications, and `footwell pulse FILE-or-SPEC`.

A specification is ``SHAPE:key=value,key=value`` with values carrying their units, e.g.

    half_sine:dv=35km/h,duration=100ms
    haversine:peak=20g,duration=0.12s
    trapezoid:dv=12m/s,duration=90ms,rise=0.25

Keys: ``dv`` (speed change; km/h, m/s, mph), ``peak`` (g, m/s2), ``duration`` (s, ms),
``rise`` (trapezoid rise/fall as a fraction of the duration). Give ``dv`` or ``peak``.
"""

from __future__ import annotations

import re

from footwell.errors import FootwellInputError, Problem, suggest
from footwell.physics.vehicle_pulse import G0, KMH, SHAPES, Pulse, analytic_pulse

_UNITS = {
    "dv": {"km/h": KMH, "kmh": KMH, "kph": KMH, "m/s": 1.0, "mph": 0.44704},
    "peak": {"g": G0, "m/s2": 1.0, "m/s^2": 1.0},
    "duration": {"s": 1.0, "ms": 1e-3},
    "rise": {"": 1.0},
}


def parse_pulse_spec(spec: str, where: str = "pulse specification") -> Pulse:
    problems = []
    if ":" not in spec:
        raise FootwellInputError([Problem(where, f"{spec!r} is not SHAPE:key=value,...; e.g. half_sine:dv=35km/h,duration=100ms")])
    shape, rest = spec.split(":", 1)
    shape = shape.strip()
    if shape not in SHAPES:
        problems.append(Problem(where, f"unknown shape {shape!r}.{suggest(shape, SHAPES)}"))
    vals = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        if "=" not in item:
            problems.append(Problem(where, f"{item!r} is not key=value"))
            continue
        k, v = (s.strip() for s in item.split("=", 1))
        if k not in _UNITS:
            problems.append(Problem(where, f"unknown key {k!r}.{suggest(k, _UNITS)}"))
            continue
        m = re.fullmatch(r"([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?\d+)?)\s*([A-Za-z/^0-9]*)", v)
        if not m:
            problems.append(Problem(where, f"{k} = {v!r} is not a number with a unit"))
            continue
        num, unit = float(m.group(1)), m.group(2)
        units = _UNITS[k]
        if unit not in units:
            problems.append(Problem(where, f"{k}: unit {unit!r} not allowed; allowed: {', '.join(u or '(none)' for u in units)}"))
            continue
        vals[k] = num * units[unit]
    if "duration" not in vals:
        problems.append(Problem(where, "duration is required, e.g. duration=100ms"))
    if ("dv" in vals) == ("peak" in vals):
        problems.append(Problem(where, "give exactly one of dv and peak"))
    for k, v in vals.items():
        if v <= 0 or (k == "rise" and v > 0.5) or (k == "duration" and v > 1.0):
            problems.append(Problem(where, f"{k} = {v:g} is out of range (positive; duration <= 1 s; rise <= 0.5)"))
    if problems:
        raise FootwellInputError(problems)
    return analytic_pulse(shape, vals["duration"], delta_v_m_per_s=vals.get("dv"), peak_m_per_s2=vals.get("peak"),
                          rise_fraction=vals.get("rise", 0.2))


def describe_pulse(pulse: Pulse) -> str:
    s = pulse.summary()
    return (f"speed change {s['delta_v_km_per_h']:.2f} km/h ({s['delta_v_m_per_s']:.3f} m/s), "
            f"peak {s['peak_deceleration_g']:.2f} g ({s['peak_deceleration_m_per_s2']:.1f} m/s2) at {1000 * s['time_of_peak_s']:.1f} ms, "
            f"duration {1000 * s['duration_s']:.1f} ms ({len(pulse.accel_m_per_s2)} samples every {1e3 * pulse.dt_s:.3f} ms)")


def pulse_figure(pulse: Pulse, path, title: str | None = None) -> None:
    from footwell.io.figures import plt
    from footwell.io.output import save_figure

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    t = pulse.time_s * 1000
    axes[0].plot(t, pulse.accel_m_per_s2 / G0, color="tab:red")
    axes[0].set_ylabel("vehicle x acceleration (g, SAE: frontal < 0)")
    axes[1].plot(t, pulse.velocity_m_per_s() / KMH, color="tab:blue")
    axes[1].set_ylabel("velocity change (km/h)")
    axes[2].plot(t, pulse.displacement_m(), color="0.3")
    axes[2].set_ylabel("interior displacement (m)")
    for ax in axes:
        ax.set_xlabel("time from impact (ms)")
        ax.grid(alpha=0.3)
    fig.suptitle(title or describe_pulse(pulse), fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
