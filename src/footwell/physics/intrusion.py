"""Toepan and floorpan intrusion: a prescribed rigid motion of those surfaces relative to the car.

Not in the paper, whose interior is rigid ("No toepan intrusion", Hardin et al. 2004, Methods;
issue 13). In a frontal offset crash the front structure crushes into the footwell and the
toepan (with the pedals) moves rearward, towards the occupant, and may tilt; 1990s offset tests
measured 10-17 cm of footwell intrusion (crash-data section 7). Here each of the two surfaces
(toepan, floorpan) can move as a rigid body relative to the car:

    P(t) = (x_car(t), 0) + c + d(t) + R(theta(t)) (X - c),

X a point of the surface in the vehicle frame at rest, c the pivot (on the surface line, at
``pivot_along_m`` from the surface's start: the toepan's lower end at the floor, the floorpan's
rear end), d = (d_x, d_y) the translation of the pivot relative to the car (m; d_x = -rearward,
d_y = upward), R(theta) the counter-clockwise rotation by theta (rad) about the pivot. Sign:
x forward, y up, the occupant facing +x, as everywhere in the model; **rearward intrusion is
positive** (d_x = -rearward_m) and **rotation is counter-clockwise positive, i.e. toe-up**:
the toepan's top swings rearward, towards the occupant, which dorsiflexes a foot whose heel is
on the floor. The velocity of a point P fixed to the surface is

    V(P) = (v_car, 0) + d'(t) + theta'(t) z x (P - c(t)),   c(t) = (x_car, 0) + c + d(t),

so the contacts' penetration rate and slip use P_dot - V(P) (numerics/contact_loads.py).

**Profiles.** Each of the six coordinates (d_x, d_y, theta of the toepan and of the floorpan) is
a function of time handed to the compiled state derivative as a table of knots with values and
time derivatives, interpolated by cubic Hermite polynomials (:func:`intrusion_now`): continuous
with a continuous first derivative, and the velocity used by the contacts is the exact time
derivative of the displacement used. Before the first knot the surface is at rest in place,
after the last it stays where the table ends, at rest. Two sources:

* analytic (:func:`smoothstep`): a magnitude M reached from an onset t_on over a duration T,
  s = (t - t_on) / T in [0, 1]:

      smoothstep_c1:  f = M (3 s^2 - 2 s^3),               f' = M 6 s (1 - s) / T
      smoothstep_c2:  f = M (10 s^3 - 15 s^4 + 6 s^5),     f' = M 30 s^2 (1 - s)^2 / T

  (C1: velocity continuous, acceleration jumps at the ends; C2: acceleration continuous too),
  zero before t_on and M after t_on + T. Tabulated at the onset, the end and a grid of
  ``INTRUSION_GRID_S`` between, with the exact values and derivatives at every knot; the
  Hermite interpolant is off the polynomial by at most h^4 max|f''''| / 384 (the C2 ramp's
  f'''' = 360 M / T^4: 4.8e-11 m for M = 0.2 m, T = 0.05 s).
* a test file's displacement channel (io/pulse_files.py: :func:`~footwell.io.pulse_files.read_intrusion`):
  the samples from the impact on, relative to the value at the impact, through a cubic spline
  (scipy's CubicSpline, first derivative zero at the impact, not-a-knot at the end), whose
  values and derivatives at the samples are the table (a cubic spline is piecewise cubic
  Hermite, so the table reproduces it exactly).

With no table (0 rows: the option off, or no crash) every surface moves with the car alone and
the contact sums do exactly the floating-point operations they did before the option existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from footwell.numerics.compile import njit_noalloc, pruned_when_none
from footwell.physics.activation_dynamics import activation_interval

from footwell.model.schema import INTRUSION_SHAPES as SHAPES  # noqa: E402 (the analytic ramp shapes)
#: spacing of the analytic profile's table between onset and end (s)
INTRUSION_GRID_S = 2e-4
#: table columns: toepan d_x, d_y (m), theta (rad), floorpan d_x, d_y, theta
NCOL = 6
#: the surfaces that can intrude, by index in footwell.model.assembly.SURFACES
MOVING_SURFACES = (0, 1)
#: columns of a surface pose (numerics: Workspace.pose): start point (x, y), unit tangent (x, y),
#: frame origin (x, y) and its velocity (x, y), angular velocity (rad/s), all in the world frame
POSE_COLUMNS = ("start_x", "start_y", "tangent_x", "tangent_y", "origin_x", "origin_y", "origin_vx", "origin_vy", "omega")
NPOSE = len(POSE_COLUMNS)


def smoothstep(shape: str, t, onset_s: float, duration_s: float, magnitude: float):
    """(f, f') of the analytic ramp at the times t (see the module docstring); f in the
    magnitude's unit, f' in that unit per second. A duration of 0 is a step at the onset."""
    if shape not in SHAPES:
        raise ValueError(f"unknown intrusion shape {shape!r}; allowed: {', '.join(SHAPES)}")
    t = np.asarray(t, float)
    if duration_s <= 0.0:
        return np.where(t >= onset_s, magnitude, 0.0), np.zeros_like(t)
    s = np.clip((t - onset_s) / duration_s, 0.0, 1.0)
    if shape == "smoothstep_c1":
        f = s * s * (3.0 - 2.0 * s)
        df = 6.0 * s * (1.0 - s)
    else:
        f = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
        df = 30.0 * s * s * (1.0 - s) * (1.0 - s)
    return magnitude * f, magnitude * df / duration_s


@dataclass(frozen=True)
class IntrusionProfile:
    """One surface's analytic intrusion: rearward and upward translation of its pivot (m),
    counter-clockwise (toe-up) rotation about it (deg), from ``onset_after_impact_s`` over
    ``duration_s`` with ``shape``."""

    rearward_m: float
    upward_m: float
    rotation_deg: float
    onset_after_impact_s: float
    duration_s: float
    shape: str = "smoothstep_c2"

    @classmethod
    def from_params(cls, block: dict) -> "IntrusionProfile":
        return cls(float(block["rearward_m"]), float(block["upward_m"]), float(block["rotation_deg"]),
                   float(block["onset_after_impact_s"]), float(block["duration_s"]), str(block["shape"]))

    def knots(self, impact_time_s: float, grid_s: float) -> np.ndarray:
        t0 = impact_time_s + self.onset_after_impact_s
        n = max(1, int(math.ceil(self.duration_s / grid_s - 1e-9)))
        return t0 + self.duration_s * np.arange(n + 1) / n

    def at(self, t, impact_time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(values (n, 3), rates (n, 3)) of (d_x, d_y, theta) in (m, m, rad) at the times t."""
        t0 = impact_time_s + self.onset_after_impact_s
        vals, rates = [], []
        for mag in (-self.rearward_m, self.upward_m, math.radians(self.rotation_deg)):
            f, df = smoothstep(self.shape, t, t0, self.duration_s, mag)
            vals.append(f)
            rates.append(df)
        return np.column_stack(vals), np.column_stack(rates)


@dataclass(frozen=True)
class MeasuredIntrusion:
    """A rearward displacement history from a test file: ``time_s`` (n,) from the impact (the
    test's t = 0), ``rearward_m`` (n,) relative to the car, positive towards the occupant,
    zero at the impact; ``floorpan``: the floorpan moves with the toepan (rigidly, the same
    translation) or stays in place; ``meta``: file, channel, unit, sign and filter notes."""

    time_s: np.ndarray
    rearward_m: np.ndarray
    floorpan: bool = False
    name: str = "intrusion"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        t = np.ascontiguousarray(self.time_s, float)
        d = np.ascontiguousarray(self.rearward_m, float)
        if t.ndim != 1 or t.size < 4 or d.shape != t.shape:
            raise ValueError(f"a measured intrusion needs at least 4 samples of time and displacement, got {t.shape} and {d.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d)) and np.all(np.diff(t) > 0)):
            raise ValueError("a measured intrusion needs finite values at increasing times")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "rearward_m", d)

    def spline(self):
        """The cubic spline through the samples: zero slope at the impact, not-a-knot at the end."""
        from scipy.interpolate import CubicSpline

        return CubicSpline(self.time_s, self.rearward_m, bc_type=((1, 0.0), "not-a-knot"))

    @property
    def final_rearward_m(self) -> float:
        return float(self.rearward_m[-1])

    @property
    def max_rearward_m(self) -> float:
        return float(np.max(self.rearward_m))

    def summary(self) -> dict:
        return {"source": "file", "samples": int(self.time_s.size), "from_s": float(self.time_s[0]), "to_s": float(self.time_s[-1]),
                "final_rearward_m": self.final_rearward_m, "max_rearward_m": self.max_rearward_m, "floorpan_moves": self.floorpan,
                **{k: v for k, v in self.meta.items() if isinstance(v, (str, int, float, bool)) or v is None}}


def intrusion_enabled(params: dict) -> bool:
    """Whether the intrusion parameter file moves any surface."""
    p = params["intrusion"]
    return bool(p["toepan"]["enabled"] or p["floorpan"]["enabled"])


def intrusion_table(params: dict, impact_time_s: float, measured: MeasuredIntrusion | None = None, grid_s: float = INTRUSION_GRID_S):
    """The table (times (n,), values (n, 6), rates (n, 6)) of the six surface coordinates
    (toepan d_x, d_y, theta; floorpan d_x, d_y, theta; m and rad), simulation time.

    ``measured`` given: the toepan (and with ``measured.floorpan`` the floorpan, rigidly with it)
    translates rearward by the measured history, shifted to the impact; the intrusion file's
    analytic profiles are not used. Otherwise the intrusion file's enabled surfaces follow their
    analytic profiles (a floorpan ``with_toepan`` copies the toepan's columns: the two move as
    one rigid body about the toepan's pivot, see :func:`pivots`). Nothing enabled: an empty
    table (0 rows)."""
    empty = (np.zeros(0), np.zeros((0, NCOL)), np.zeros((0, NCOL)))
    if measured is not None:
        sp = measured.spline()
        t = measured.time_s
        vals = np.zeros((t.size, NCOL))
        rates = np.zeros((t.size, NCOL))
        vals[:, 0] = -sp(t)
        rates[:, 0] = -sp(t, 1)
        if measured.floorpan:
            vals[:, 3] = vals[:, 0]
            rates[:, 3] = rates[:, 0]
        return impact_time_s + t, vals, rates
    p = params["intrusion"]
    toe = IntrusionProfile.from_params(p["toepan"]) if p["toepan"]["enabled"] else None
    fl = p["floorpan"]
    floor_with = bool(fl["enabled"] and fl["with_toepan"])
    floor = IntrusionProfile.from_params(fl) if fl["enabled"] and not fl["with_toepan"] else None
    if floor_with and toe is None:
        toe_for_floor = IntrusionProfile.from_params(p["toepan"])
    else:
        toe_for_floor = toe
    profiles = [pr for pr in (toe, floor, toe_for_floor if floor_with else None) if pr is not None]
    if not profiles:
        return empty
    t = np.unique(np.concatenate([pr.knots(impact_time_s, grid_s) for pr in profiles]))
    vals = np.zeros((t.size, NCOL))
    rates = np.zeros((t.size, NCOL))
    if toe is not None:
        vals[:, 0:3], rates[:, 0:3] = toe.at(t, impact_time_s)
    if floor is not None:
        vals[:, 3:6], rates[:, 3:6] = floor.at(t, impact_time_s)
    if floor_with:
        vals[:, 3:6], rates[:, 3:6] = toe_for_floor.at(t, impact_time_s)
    return t, vals, rates


def pivots(params: dict, surfaces: np.ndarray) -> np.ndarray:
    """The pivots c (2, 2) of toepan and floorpan in the vehicle frame at rest (m): on each
    surface's line at ``pivot_along_m`` from its start. A floorpan that moves ``with_toepan``
    turns about the toepan's pivot (one rigid body)."""
    p = params["intrusion"]
    out = np.zeros((2, 2))
    for k, name in enumerate(("toepan", "floorpan")):
        a = surfaces[k, 0:2]
        b = surfaces[k, 2:4]
        u = (b - a) / np.linalg.norm(b - a)
        out[k] = a + float(p[name]["pivot_along_m"]) * u
    if p["floorpan"]["with_toepan"]:
        out[1] = out[0]
    return out


@njit_noalloc
def intrusion_now(t, col, i, tab_t, tab_p, tab_v):
    """(value, rate) of table column ``col`` at time t by cubic Hermite interpolation on interval
    i (from activation_interval); before the table its first value, after it its last, at rest."""
    n = tab_t.shape[0]
    if t <= tab_t[0]:
        return tab_p[0, col], 0.0
    if t >= tab_t[n - 1]:
        return tab_p[n - 1, col], 0.0
    t0 = tab_t[i]
    h = tab_t[i + 1] - t0
    s = (t - t0) / h
    s2 = s * s
    p0 = tab_p[i, col]
    dp = tab_p[i + 1, col] - p0
    m0 = tab_v[i, col]
    m1 = tab_v[i + 1, col]
    value = p0 + s2 * (3.0 - 2.0 * s) * dp + h * (s * (s - 1.0) * (s - 1.0) * m0 + s2 * (s - 1.0) * m1)
    rate = 6.0 * s * (1.0 - s) * dp / h + (s * (3.0 * s - 4.0) + 1.0) * m0 + s * (3.0 * s - 2.0) * m1
    return value, rate


@njit_noalloc
def surface_poses(t, m, inp, vd, vv, pose):
    """Write every interior surface's pose at time t into ``pose`` (n_surfaces, NPOSE): start
    point, unit tangent, the origin of its frame, that origin's velocity and the frame's angular
    velocity (world frame; see POSE_COLUMNS). Every surface moves with the car (displacement
    ``vd``, velocity ``vv`` along x); with an intrusion table the toepan and floorpan also move
    rigidly relative to the car about their pivots ``m.intr_pivot`` (module docstring).
    Without one the pose is the resting line shifted by vd: start (x0 + vd, y0), the resting
    tangent, origin at the start, velocity (vv, 0), no rotation."""
    surf = m.surfaces
    frame = m.surf_frame
    for j in range(surf.shape[0]):
        sx = surf[j, 0] + vd
        sy = surf[j, 1]
        pose[j, 0] = sx
        pose[j, 1] = sy
        pose[j, 2] = frame[j, 0]
        pose[j, 3] = frame[j, 1]
        pose[j, 4] = sx
        pose[j, 5] = sy
        pose[j, 6] = vv
        pose[j, 7] = 0.0
        pose[j, 8] = 0.0
    intruded_poses(inp.intr_t, t, m, inp, vd, vv, pose)


def _no_intruded_poses(intr_t, t, m, inp, vd, vv, pose):
    return None


@pruned_when_none(_no_intruded_poses)
def intruded_poses(intr_t, t, m, inp, vd, vv, pose):
    """Overwrite the toepan's and floorpan's poses in ``pose`` with those of the intrusion table
    (``intr_t`` is ``inp.intr_t``: None without intrusion, when numba compiles the call as
    nothing (compile.pruned_when_none), so the paper's model compiles without it; an empty
    table also leaves the resting poses)."""
    n = intr_t.shape[0]
    if n == 0:
        return
    surf = m.surfaces
    frame = m.surf_frame
    i = activation_interval(t, intr_t) if n > 1 else 0
    for k in range(2):
        dx, vx = intrusion_now(t, 3 * k, i, intr_t, inp.intr_p, inp.intr_v)
        dy, vy = intrusion_now(t, 3 * k + 1, i, intr_t, inp.intr_p, inp.intr_v)
        th, w = intrusion_now(t, 3 * k + 2, i, intr_t, inp.intr_p, inp.intr_v)
        c = math.cos(th)
        s = math.sin(th)
        px = m.intr_pivot[k, 0]
        py = m.intr_pivot[k, 1]
        ox = vd + px + dx
        oy = py + dy
        rx = surf[k, 0] - px
        ry = surf[k, 1] - py
        pose[k, 0] = ox + c * rx - s * ry
        pose[k, 1] = oy + s * rx + c * ry
        pose[k, 2] = c * frame[k, 0] - s * frame[k, 1]
        pose[k, 3] = s * frame[k, 0] + c * frame[k, 1]
        pose[k, 4] = ox
        pose[k, 5] = oy
        pose[k, 6] = vv + vx
        pose[k, 7] = vy
        pose[k, 8] = w
