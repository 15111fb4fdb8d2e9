"""Crash pulses and the motion of the vehicle interior they produce.

Sign convention (SAE J211): x is forward in the vehicle, so a frontal crash decelerates the
vehicle with a negative x acceleration. The simulation runs in a frame that moves with the
vehicle's pre-impact speed; in it the interior is at rest before the impact and afterwards is
displaced by d(t) = double integral of a (negative: the interior moves rearward under the
occupant). Hardin et al. 2004: "The data were twice integrated and used to generate horizontal
displacement of the vehicular contact surfaces."

A pulse is stored as samples on a uniform grid and treated as piecewise linear, so the
velocity and displacement integrals are exact (piecewise quadratic and cubic).

Idealised shapes (Varat & Husher 2003, ESV paper 501), peak A, duration T:
half-sine A sin(pi t/T), dV = 2AT/pi; haversine A sin^2(pi t/T), dV = AT/2; symmetric triangle,
dV = AT/2; trapezoid with equal rise and fall t_r, dV = A (T - t_r); square, dV = AT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from footwell.numerics.compile import njit_inline

G0 = 9.80665  # standard gravity, m/s^2 (for expressing pulses in g)
KMH = 1.0 / 3.6  # m/s per km/h

SHAPES = ("half_sine", "haversine", "triangle", "trapezoid", "square")


def _shape_unit(shape: str, tau: np.ndarray, rise_fraction: float) -> np.ndarray:
    """Pulse shape with unit peak on tau = t/T in [0, 1]."""
    if shape == "half_sine":
        return np.sin(np.pi * tau)
    if shape == "haversine":
        return np.sin(np.pi * tau) ** 2
    if shape == "triangle":
        return 1.0 - np.abs(2.0 * tau - 1.0)
    if shape == "trapezoid":
        r = rise_fraction
        return np.clip(np.minimum(tau / r, (1.0 - tau) / r), 0.0, 1.0)
    if shape == "square":
        return np.ones_like(tau)
    raise ValueError(f"unknown pulse shape {shape!r}; allowed: {', '.join(SHAPES)}")


def _delta_v_per_peak(shape: str, duration: float, rise_fraction: float) -> float:
    """Speed change (m/s) per unit peak deceleration (m/s^2) of an idealised shape."""
    return {
        "half_sine": 2.0 * duration / math.pi,
        "haversine": duration / 2.0,
        "triangle": duration / 2.0,
        "trapezoid": duration * (1.0 - rise_fraction),
        "square": duration,
    }[shape]


@dataclass(frozen=True)
class Pulse:
    """A vehicle deceleration pulse: acceleration samples (m/s^2, SAE sign, frontal crash < 0)
    on a uniform time grid starting at the impact (t = 0 s).

    ``meta`` records where it came from (shape and parameters, or the file, channel and filter).
    """

    dt_s: float
    accel_m_per_s2: np.ndarray
    name: str = "pulse"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        a = np.ascontiguousarray(self.accel_m_per_s2, dtype=np.float64)
        object.__setattr__(self, "accel_m_per_s2", a)
        if a.ndim != 1 or a.size < 2:
            raise ValueError("a pulse needs at least two acceleration samples")
        if not np.all(np.isfinite(a)):
            raise ValueError("pulse acceleration contains NaN or Inf")
        if not (self.dt_s > 0 and math.isfinite(self.dt_s)):
            raise ValueError(f"pulse sample interval must be positive, got {self.dt_s}")

    @property
    def time_s(self) -> np.ndarray:
        return np.arange(self.accel_m_per_s2.size) * self.dt_s

    @property
    def duration_s(self) -> float:
        return (self.accel_m_per_s2.size - 1) * self.dt_s

    def velocity_m_per_s(self) -> np.ndarray:
        """Vehicle velocity change from the impact, exact for the piecewise-linear pulse."""
        a = self.accel_m_per_s2
        return np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * self.dt_s)))

    def displacement_m(self) -> np.ndarray:
        """Vehicle displacement from the impact, exact for the piecewise-linear pulse."""
        a = self.accel_m_per_s2
        v = self.velocity_m_per_s()
        h = self.dt_s
        step = v[:-1] * h + a[:-1] * h * h / 2.0 + (a[1:] - a[:-1]) * h * h / 6.0
        return np.concatenate(([0.0], np.cumsum(step)))

    @property
    def crash_phase_duration_s(self) -> float:
        """How long the vehicle decelerates: the nominal duration of an idealised shape, or for a
        measured pulse the time at which 99 % of its largest speed change has accumulated."""
        if "shape" in self.meta and "duration_s" in self.meta:
            return float(self.meta["duration_s"])
        v = np.abs(self.velocity_m_per_s())
        k = int(np.argmax(v >= 0.99 * v.max())) if v.max() > 0 else v.size - 1
        return float(k * self.dt_s)

    @property
    def delta_v_m_per_s(self) -> float:
        """Speed lost in the pulse (positive for a frontal deceleration)."""
        return float(-self.velocity_m_per_s()[-1])

    @property
    def peak_deceleration_m_per_s2(self) -> float:
        return float(-self.accel_m_per_s2.min())

    @property
    def time_of_peak_s(self) -> float:
        return float(self.time_s[int(np.argmin(self.accel_m_per_s2))])

    def summary(self) -> dict:
        """Speed change, peak, duration and time of peak, in SI units and in km/h and g."""
        return {
            "name": self.name,
            "delta_v_m_per_s": self.delta_v_m_per_s,
            "delta_v_km_per_h": self.delta_v_m_per_s / KMH,
            "peak_deceleration_g": self.peak_deceleration_m_per_s2 / G0,
            "peak_deceleration_m_per_s2": self.peak_deceleration_m_per_s2,
            "duration_s": self.duration_s,
            "crash_phase_duration_s": self.crash_phase_duration_s,
            "time_of_peak_s": self.time_of_peak_s,
            **{f"meta_{k}": v for k, v in self.meta.items()},
        }

    def scaled_to_delta_v(self, delta_v_m_per_s: float) -> "Pulse":
        """The same shape scaled so that its speed change is ``delta_v_m_per_s``."""
        f = delta_v_m_per_s / self.delta_v_m_per_s
        return Pulse(self.dt_s, self.accel_m_per_s2 * f, self.name, {**self.meta, "scaled_to_delta_v_m_per_s": delta_v_m_per_s})


def analytic_pulse(
    shape: str,
    duration_s: float,
    *,
    delta_v_m_per_s: float | None = None,
    peak_m_per_s2: float | None = None,
    rise_fraction: float = 0.2,
    dt_s: float = 1e-4,
) -> Pulse:
    """An idealised frontal pulse given by its duration and either its speed change or its peak.

    ``rise_fraction`` is the trapezoid's rise (and fall) time as a fraction of the duration.
    The samples are negative (deceleration, SAE sign).
    """
    if shape not in SHAPES:
        raise ValueError(f"unknown pulse shape {shape!r}; allowed: {', '.join(SHAPES)}")
    if (delta_v_m_per_s is None) == (peak_m_per_s2 is None):
        raise ValueError("give exactly one of delta_v_m_per_s and peak_m_per_s2")
    if not (0.0 < rise_fraction <= 0.5):
        raise ValueError("rise_fraction must be in (0, 0.5]")
    n = max(2, int(round(duration_s / dt_s)) + 1)
    dt = duration_s / (n - 1)
    tau = np.linspace(0.0, 1.0, n)
    unit = _shape_unit(shape, tau, rise_fraction)
    if peak_m_per_s2 is None:
        # scale on the sampled (piecewise-linear) shape so that dV is exact
        unit_dv = float(np.sum(0.5 * (unit[1:] + unit[:-1])) * dt)
        peak = delta_v_m_per_s / unit_dv
    else:
        peak = peak_m_per_s2
    meta = {"shape": shape, "duration_s": duration_s}
    if shape == "trapezoid":
        meta["rise_fraction"] = rise_fraction
    if delta_v_m_per_s is not None:
        meta["delta_v_m_per_s"] = delta_v_m_per_s
    else:
        meta["peak_m_per_s2"] = peak_m_per_s2
    return Pulse(dt, -peak * unit, name=shape, meta=meta)


def nominal_delta_v_per_peak(shape: str, duration_s: float, rise_fraction: float = 0.2) -> float:
    """Closed-form dV / A of an idealised shape (Varat & Husher 2003), s."""
    return _delta_v_per_peak(shape, duration_s, rise_fraction)


@njit_inline
def vehicle_motion(t, t_impact, dt, accel, vel, disp):
    """Vehicle x displacement (m), velocity (m/s) and acceleration (m/s^2) at time t.

    Zero before the impact; after the last sample the acceleration is zero and the vehicle
    keeps its final velocity. Exact integrals of the piecewise-linear pulse.
    """
    tau = t - t_impact
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    n = accel.shape[0]
    k = int(tau / dt)
    if k >= n - 1:
        extra = tau - (n - 1) * dt
        return disp[n - 1] + vel[n - 1] * extra, vel[n - 1], 0.0
    s = tau - k * dt
    a0 = accel[k]
    slope = (accel[k + 1] - a0) / dt
    a = a0 + slope * s
    v = vel[k] + a0 * s + 0.5 * slope * s * s
    d = disp[k] + vel[k] * s + 0.5 * a0 * s * s + slope * s * s * s / 6.0
    return d, v, a
