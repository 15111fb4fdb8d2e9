"""Occupants of other sizes: the body, its muscles and the driver's seat position scaled to a
target stature and mass.

``scale_occupant(model, stature_m, mass_kg)`` returns a new :class:`~footwell.model.model.Model`
made with :meth:`Model.with_overrides`, so its provenance lists every value the scaling changed.
Presets: :data:`OCCUPANTS` (5th-percentile female, the paper's 50th-percentile male, 95th-percentile
male), used by ``occupant_model(model, name)``. The method, with its sources and assumptions
(docs/occupants.md):

* **Body: geometric similarity in length, constant mass fractions.** Segment lengths, centres
  of mass, foot geometry and radii of gyration are fractions of stature, segment masses fractions
  of body mass (Winter 1990, Table 4.1, after Dempster 1955: the fractions the model already
  uses). Changing ``body.body.height_m`` and ``body.body.mass_kg`` is therefore the whole body
  scaling; inertias follow as m_s (rho_s L_s)^2, i.e. in proportion to mass x stature^2.
  Assumption: the same (male cadaver) fractions for every occupant.
* **Lengths on the body** (k = stature / reference stature): every length the model places on
  the body in metres scales with k: muscle L_CEopt, L_slack, L_muscle and moment arms; the thigh
  contact points' depth behind the femur, the seat-back points, the pelvis point of the optional
  pelvis contact, the belt attachment points, the cosmetic torso and thigh depths. So at the same joint angles every normalised CE length and
  SEE strain is the reference occupant's. The SEE's small linear term (Fmax per metre) is divided
  by k so that it too is the same per unit strain.
* **Muscle strength from muscle volume** (Handsfield et al. 2014, J. Biomech. 47:631, MRI of 35
  lower-limb muscles in 24 young adults): total lower-limb muscle volume
  V = 47 h m + 1285 cm^3 (h in m, m in kg). With every muscle keeping its share of V and the same
  specific tension, Fmax is proportional to the physiological cross-section V / L_CEopt:
  Fmax = Fmax_ref (V / V_ref) / k.
* **Passive joint moments** (Riener & Edrich 1999) stand in for the muscles' parallel elastic
  elements (paper, Discussion): a passive force proportional to cross-section (V / L) acting at a
  moment arm proportional to L gives a moment proportional to V, at the same angles. Every
  moment is multiplied by V / V_ref (each term's c0 += ln(V / V_ref), the constant times
  V / V_ref).
* **The seat** (the driver adjusts it): the occupant sits in the same seat, and the place of the
  hip joint in the seat's corner is a body dimension: the seat (pan, back, and the belt anchors
  with it) is placed relative to the occupant's hip joint so that the reference occupant's
  offsets scale with k. For two lines at fixed angles that is a translation by (k - 1) B, B the
  point where the seat-pan and seat-back lines meet, relative to the reference hip. Then the
  seat track moves the seat (and the occupant with it) fore-aft by ``seat_track_m`` so that, in
  the design posture (the same joint angles), the right forefoot's deepest point is as far
  behind the toepan (measured along its normal) as the reference occupant's. The car's
  footwell (toepan, floorpan) does not move in the car; the model's frame stays on the
  occupant's design hip, so in that frame the toepan and floorpan move by (k - 1) B minus the
  seat-track travel. Only the design posture is used: nothing is calibrated against a crash.
* **Unchanged**: joint angles of the design posture, the seat's and shoe's contact laws and
  stiffnesses, friction, the belts' material, the interior angles, the crash pulse, the muscle
  curves (widths, force-velocity constants), the activation levels' meaning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from footwell.errors import FootwellInputError, Problem, suggest
from footwell.model.schema import MUSCLE_NAMES

#: inputs a scaled occupant may have. Stature: adults from well below the 1st-percentile female
#: to well above the 99th-percentile male; mass and body-mass index: about the range of living
#: adults (BMI 13: extreme thinness; 50: class III obesity). Beyond these the method's sources
#: (Winter's fractions, Handsfield's regression of young adults) say nothing.
STATURE_RANGE_M = (1.30, 2.10)
MASS_RANGE_KG = (35.0, 150.0)
BMI_RANGE = (13.0, 50.0)

#: Handsfield et al. 2014 (J. Biomech. 47:631-638): total lower-limb muscle volume (cm^3) of one
#: leg against height (m) times body mass (kg): V = slope * h * m + intercept
HANDSFIELD_SLOPE_CM3 = 47.0
HANDSFIELD_INTERCEPT_CM3 = 1285.0

_MUSCLE_LENGTH_KEYS = ("lceopt_m", "lslack_m", "lmuscle_m", "moment_arm_hip_m", "moment_arm_knee_m", "moment_arm_ankle_m")


@dataclass(frozen=True)
class Occupant:
    """A preset occupant: stature, mass and where they come from."""

    name: str
    label: str
    stature_m: float
    mass_kg: float
    source: str


OCCUPANTS = {
    "female_05": Occupant(
        "female_05", "5th-percentile female", 1.501, 49.0,
        "Hybrid III 5th-percentile female dummy (49 CFR 572 subpart O): stature 59.1 in (1.501 m), weight 108.0 lb "
        "(49.0 kg), NHTSA's Hybrid III family physical-data table",
    ),
    "male_50": Occupant(
        "male_50", "50th-percentile male (the paper)", 1.75, 76.6,
        "Hardin, Su & van den Bogert 2004, Methods: 50th-percentile male, 1.75 m, 76.6 kg (the Hybrid III 50th male "
        "is 69.0 in, 172.3 lb: 1.753 m, 78.2 kg)",
    ),
    "male_95": Occupant(
        "male_95", "95th-percentile male", 1.88, 101.2,
        "Hybrid III 95th-percentile male dummy: 188 cm, 223 lb (101.2 kg) as summarised in public descriptions of the "
        "Hybrid III family (medium confidence: the dummy's own specification was not found; the same summary rounds "
        "the mass to 100 kg)",
    ),
}


def muscle_volume_cm3(stature_m: float, mass_kg: float) -> float:
    """Total lower-limb muscle volume of one leg (Handsfield et al. 2014), cm^3."""
    return HANDSFIELD_SLOPE_CM3 * stature_m * mass_kg + HANDSFIELD_INTERCEPT_CM3


@dataclass(frozen=True)
class OccupantScaling:
    """What scaling one model's occupant to a target stature and mass does.

    ``length_factor`` k = stature / reference stature; ``mass_factor`` = mass / reference mass;
    ``volume_factor`` V / V_ref (Handsfield); ``force_factor`` = volume_factor / k (Fmax);
    ``seat_offset_m`` (x, y): the seat (pan, back, belt anchors) relative to the occupant's hip,
    (k - 1) B; ``seat_track_m``: the seat's fore-aft travel in the car, forward positive;
    ``forefoot_clearance_m``: the right forefoot's signed distance from the toepan in the design
    posture (negative: pressing), the reference occupant's and the scaled one's, which the seat
    track makes equal; ``overrides``: the parameter values the scaling changes, by name."""

    stature_m: float
    mass_kg: float
    reference_stature_m: float
    reference_mass_kg: float
    length_factor: float
    mass_factor: float
    volume_factor: float
    force_factor: float
    seat_bight_xy_m: tuple
    seat_offset_m: tuple
    seat_track_m: float
    forefoot_clearance_m: float
    overrides: dict

    @property
    def footwell_shift_m(self) -> tuple:
        """How far the toepan and floorpan move in the model's frame (on the occupant's hip)."""
        return (self.seat_offset_m[0] - self.seat_track_m, self.seat_offset_m[1])


def check_inputs(stature_m: Any, mass_kg: Any, where: str = "occupant") -> tuple[float, float]:
    """Stature and mass as floats, or a FootwellInputError naming every problem."""
    problems = []
    vals = {}
    for key, value, (lo, hi), unit in (("stature_m", stature_m, STATURE_RANGE_M, "m"), ("mass_kg", mass_kg, MASS_RANGE_KG, "kg")):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(float(value)):
            problems.append(Problem(where, f"{value!r} is not a finite number; allowed: {lo:g} to {hi:g} {unit}", key=key))
            continue
        v = float(value)
        if not lo <= v <= hi:
            hint = " (a stature in centimetres?)" if key == "stature_m" and v > 100 else ""
            problems.append(Problem(where, f"{v:g} {unit} is out of range{hint}; allowed: {lo:g} to {hi:g} {unit}", key=key))
            continue
        vals[key] = v
    if not problems:
        bmi = vals["mass_kg"] / vals["stature_m"] ** 2
        if not BMI_RANGE[0] <= bmi <= BMI_RANGE[1]:
            problems.append(Problem(where, f"stature {vals['stature_m']:g} m with mass {vals['mass_kg']:g} kg is a body-mass index of "
                                           f"{bmi:.1f} kg/m^2; allowed: {BMI_RANGE[0]:g} to {BMI_RANGE[1]:g}", key="mass_kg"))
    if problems:
        raise FootwellInputError(problems)
    return vals["stature_m"], vals["mass_kg"]


def _line_intersection(p, d, q, e) -> np.ndarray:
    """Point where the lines p + t d and q + u e meet."""
    a = np.array([[d[0], -e[0]], [d[1], -e[1]]], dtype=float)
    t, _ = np.linalg.solve(a, np.asarray(q, float) - np.asarray(p, float))
    return np.asarray(p, float) + t * np.asarray(d, float)


def seat_bight(vehicle: dict) -> np.ndarray:
    """Where the seat-pan and seat-back lines meet (m, model frame)."""
    sp, sb = vehicle["seat_pan"], vehicle["seat_back"]
    a = math.radians(sp["angle_deg"])
    g = math.radians(sb["angle_from_vertical_deg"])
    return _line_intersection(sp["reference_point_xy_m"], (math.cos(a), math.sin(a)), sb["reference_point_xy_m"], (-math.sin(g), math.cos(g)))


def forefoot_clearance(model, q=None) -> float:
    """Signed distance (m) of the right forefoot's deepest contact point from the toepan line at
    rest, along the toepan's cabin-side normal (negative: behind the surface). ``q``: the
    generalised coordinates (default: the design posture). The same quantity as the output
    ``forefoot_gap_r_m`` with the car at rest."""
    from footwell.model.assembly import design_posture_q
    from footwell.physics.skeleton_gait2d import frames_python as frames, point_world_python as point_world

    A = model.arrays
    q = design_posture_q(model.params["vehicle"]) if q is None else np.asarray(q, float)
    theta, _, origin, _ = frames(np.asarray(q[:9], float), np.zeros(9), A.joint_offset)
    t = A.surf_frame[0, :2]
    n = np.array([-t[1], t[0]])
    ref = A.surfaces[0, :2]
    best = math.inf
    for i in np.flatnonzero(A.cp_region == 1):
        px, py = point_world(int(A.cp_seg[i]), A.cp_xy[i, 0], A.cp_xy[i, 1], theta, origin)
        best = min(best, (px - ref[0]) * n[0] + (py - ref[1]) * n[1])
    return float(best)


def _add(v, dx, dy) -> list:
    return [v[0] + dx, v[1] + dy]


def occupant_scaling(model, stature_m, mass_kg) -> OccupantScaling:
    """The scaling of ``model``'s occupant to ``stature_m`` and ``mass_kg`` (see the module text),
    without applying it. The reference is the model's own stature and mass, so scaling a scaled
    model composes."""
    h, m = check_inputs(stature_m, mass_kg, "scale_occupant")
    p = model.params
    h0 = float(p["body"]["body"]["height_m"])
    m0 = float(p["body"]["body"]["mass_kg"])
    k = h / h0
    vol = muscle_volume_cm3(h, m) / muscle_volume_cm3(h0, m0)
    force = vol / k
    ov: dict[str, Any] = {"body.body.height_m": h, "body.body.mass_kg": m}
    for key in ("torso_depth_m", "thigh_depth_m"):
        ov[f"body.outline.{key}"] = k * p["body"]["outline"][key]
    mus = p["muscles"]
    for name in MUSCLE_NAMES:
        ov[f"muscles.{name}.fmax_N"] = force * mus[name]["fmax_N"]
        for key in _MUSCLE_LENGTH_KEYS:
            ov[f"muscles.{name}.{key}"] = k * mus[name][key]
    ov["muscles.series_elastic.linear_stiffness_fmax_per_m"] = mus["series_elastic"]["linear_stiffness_fmax_per_m"] / k
    log_vol = math.log(vol)
    for joint in ("hip", "knee", "ankle"):
        pj = p["passive"][joint]
        ov[f"passive.{joint}.constant_Nm"] = vol * pj["constant_Nm"]
        ov[f"passive.{joint}.terms"] = [{**t, "c0": t["c0"] + log_vol} for t in pj["terms"]]
    c = p["contact"]
    ov["contact.seat_pan_contact_points.posterior_offset_m"] = k * c["seat_pan_contact_points"]["posterior_offset_m"]
    for key in ("lumbar_xy_m", "thoracic_xy_m"):
        ov[f"contact.seat_back_contact_points.{key}"] = [k * v for v in c["seat_back_contact_points"][key]]
    for belt in ("lap", "shoulder"):
        ov[f"contact.belts.{belt}.attachment_xy_m"] = [k * v for v in c["belts"][belt]["attachment_xy_m"]]
    ov["restraints.pelvis_back_contact.point_xy_m"] = [k * v for v in p["restraints"]["pelvis_back_contact"]["point_xy_m"]]
    v = p["vehicle"]
    ov["vehicle.design_posture.hip_lift_m"] = k * v["design_posture"]["hip_lift_m"]
    bight = seat_bight(v)
    tx, ty = (k - 1.0) * bight[0], (k - 1.0) * bight[1]
    # the seat (and the belt anchors) relative to the occupant's hip
    ov["vehicle.seat_pan.reference_point_xy_m"] = _add(v["seat_pan"]["reference_point_xy_m"], tx, ty)
    ov["vehicle.seat_pan.rear_end_x_m"] = v["seat_pan"]["rear_end_x_m"] + tx
    ov["vehicle.seat_pan.front_end_x_m"] = v["seat_pan"]["front_end_x_m"] + tx
    ov["vehicle.seat_back.reference_point_xy_m"] = _add(v["seat_back"]["reference_point_xy_m"], tx, ty)
    ov["vehicle.belt_anchors.lap_xy_m"] = _add(v["belt_anchors"]["lap_xy_m"], tx, ty)
    ov["vehicle.belt_anchors.shoulder_xy_m"] = _add(v["belt_anchors"]["shoulder_xy_m"], tx, ty)

    def footwell(track):
        return {
            "vehicle.toepan.reference_point_xy_m": _add(v["toepan"]["reference_point_xy_m"], tx - track, ty),
            "vehicle.floorpan.height_m": v["floorpan"]["height_m"] + ty,
            "vehicle.floorpan.rear_end_x_m": v["floorpan"]["rear_end_x_m"] + tx - track,
        }

    # the seat track: the forefoot's clearance from the toepan, linear in the track travel s
    # (the toepan moves by -s along x in the occupant's frame: the clearance changes by s n_x)
    target = forefoot_clearance(model)
    untracked = model.with_overrides({**ov, **footwell(0.0)}, where="scale_occupant")
    d0 = forefoot_clearance(untracked)
    n_x = -math.sin(math.radians(v["toepan"]["angle_deg"]))
    track = (target - d0) / n_x
    ov.update(footwell(track))
    return OccupantScaling(h, m, h0, m0, k, m / m0, vol, force, (float(bight[0]), float(bight[1])), (tx, ty), track, target, ov)


def _changed(model, overrides: dict) -> dict:
    """The overrides whose values differ from the model's (exactly), in their order."""
    out = {}
    for name, value in overrides.items():
        old = model.value(name)
        if isinstance(value, list):
            if not isinstance(old, list) or len(old) != len(value) or any(a != b for a, b in zip(old, value)):
                out[name] = value
        elif old != value:
            out[name] = value
    return out


def scale_occupant(model, stature_m, mass_kg):
    """``model`` with its occupant scaled to ``stature_m`` (m) and ``mass_kg`` (kg) and the seat
    adjusted (module text). Values that do not change are not overridden, so the paper's own
    stature and mass return ``model`` itself; the new model's provenance lists the rest."""
    s = occupant_scaling(model, stature_m, mass_kg)
    scaled = model.with_overrides(_changed(model, s.overrides), where=f"scale_occupant({s.stature_m:g} m, {s.mass_kg:g} kg)")
    _check_interior(scaled, s)
    return scaled


def _check_interior(model, s: OccupantScaling) -> None:
    """The adjusted interior must still be one: the floor must reach back under the seat from
    its junction with the toepan, and the seat cushion must end behind the toepan."""
    from footwell.model.assembly import interior_surfaces

    surf = interior_surfaces(model.params["vehicle"])
    junction_x = surf[0, 0]
    problems = []
    if model.params["vehicle"]["floorpan"]["rear_end_x_m"] >= junction_x:
        problems.append(Problem("scale_occupant", f"with the seat {s.seat_track_m:+.3f} m along its track the floorpan would end in front of the toepan", key="stature_m"))
    if surf[2, 2] >= junction_x:
        problems.append(Problem("scale_occupant", f"with the seat {s.seat_track_m:+.3f} m along its track the seat cushion would reach the toepan", key="stature_m"))
    if problems:
        raise FootwellInputError(problems)


def occupant_model(model, name: str):
    """``model`` scaled to the preset occupant ``name`` (a key of :data:`OCCUPANTS`)."""
    if name not in OCCUPANTS:
        raise FootwellInputError([Problem("occupant", f"unknown occupant {name!r}.{suggest(name, OCCUPANTS)} Presets: {', '.join(OCCUPANTS)}", key="name")])
    o = OCCUPANTS[name]
    return scale_occupant(model, o.stature_m, o.mass_kg)


#: the keys of an occupant in scenario and study files ([occupant], [base.occupant], factors occupant.*)
OCCUPANT_KEYS = ("preset", "stature_m", "mass_kg")


def resolve_occupant(*layers: dict) -> tuple[float, float] | None:
    """Stature and mass from layers of occupant keys, later layers winning: a preset sets both,
    stature_m and mass_kg set one each. None when no layer names an occupant. A layer's
    missing or negative value is absent."""
    h = m = None
    for layer in layers:
        preset = (layer or {}).get("preset") or ""
        if preset:
            if preset not in OCCUPANTS:
                raise FootwellInputError([Problem("occupant", f"unknown occupant {preset!r}.{suggest(preset, OCCUPANTS)} Presets: {', '.join(OCCUPANTS)}",
                                                  key="preset")])
            h, m = OCCUPANTS[preset].stature_m, OCCUPANTS[preset].mass_kg
        for key in ("stature_m", "mass_kg"):
            v = (layer or {}).get(key)
            if v is not None and not isinstance(v, str) and v >= 0:
                if key == "stature_m":
                    h = float(v)
                else:
                    m = float(v)
    if h is None and m is None:
        return None
    if h is None or m is None:
        raise FootwellInputError([Problem("occupant", "an occupant needs a preset, or both stature_m and mass_kg", key="stature_m" if h is None else "mass_kg")])
    return h, m


def occupant_from_keys(model, *layers: dict):
    """``model`` scaled to the occupant the layers of keys name (:func:`resolve_occupant`), or
    ``model`` itself when they name none."""
    hm = resolve_occupant(*layers)
    return model if hm is None else scale_occupant(model, *hm)


__all__ = ["OCCUPANTS", "OCCUPANT_KEYS", "resolve_occupant", "occupant_from_keys", "Occupant", "OccupantScaling", "scale_occupant", "occupant_model", "occupant_scaling",
           "muscle_volume_cm3", "forefoot_clearance", "seat_bight", "check_inputs"]
