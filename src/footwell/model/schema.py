"""What each parameter file must contain: names, units and physical ranges.

One spec per file kind. The ranges are physical plausibility bounds, wide enough for any
adult occupant and passenger car, narrow enough to catch a unit mistake (mm for m, g for m/s2).
"""

from __future__ import annotations

from footwell.io.validated_toml import Block, Flag, Num, Spec, TableList, Text, Vec

MUSCLE_NAMES = ("glutei", "hamstrings", "rectus_femoris", "vasti", "gastrocnemius", "soleus")

_frac = Num("1", 0.0, 1.0, lo_open=True)
_seg = Block(
    {
        "mass_fraction": Num("1", 0.0, 1.0, lo_open=True),
        "length_fraction": Num("1", 0.0, 1.0, lo_open=True),
        "com_fraction_from_proximal": Num("1", -1.0, 2.0),
        "gyration_fraction_about_com": Num("1", 0.0, 1.0, lo_open=True),
    }
)

BODY_BLOCKS = (
    "body",
    {
        "body": Block({"mass_kg": Num("kg", 20.0, 250.0), "height_m": Num("m", 1.0, 2.3)}),
        "gravity": Block({"acceleration_m_per_s2": Num("m/s2", 0.0, 30.0)}),
        "segments.hat": _seg,
        "segments.thigh": _seg,
        "segments.shank": _seg,
        "segments.foot": _seg,
        "foot_geometry": Block(
            {"ankle_height_fraction": Num("1", 0.0, 0.2, lo_open=True), "heel_behind_ankle_fraction": Num("1", 0.0, 0.2)}
        ),
        "outline": Block({"head_radius_fraction": Num("1", 0.0, 0.2), "torso_depth_m": Num("m", 0.0, 1.0), "thigh_depth_m": Num("m", 0.0, 1.0)}),
    },
)


def _mass_fractions_sum_to_one(clean, where, lines):
    from footwell.errors import Problem

    s = clean["segments.hat"]["mass_fraction"] + 2 * sum(
        clean[f"segments.{k}"]["mass_fraction"] for k in ("thigh", "shank", "foot")
    )
    if abs(s - 1.0) > 0.01:
        return [Problem(where, f"segment mass fractions sum to {s:.4f} (HAT + 2 x legs); they must sum to 1 within 0.01", key="segments.*.mass_fraction")]
    return []


BODY = Spec(*BODY_BLOCKS, extra_checks=(_mass_fractions_sum_to_one,))

_muscle = Block(
    {
        "fmax_N": Num("N", 0.0, 20000.0),
        "lceopt_m": Num("m", 0.0, 0.5, lo_open=True),
        "lslack_m": Num("m", 0.0, 1.0, lo_open=True),
        "width": Num("1", 0.0, 3.0, lo_open=True),
        "lmuscle_m": Num("m", 0.0, 1.5, lo_open=True),
        "moment_arm_hip_m": Num("m", -0.2, 0.2),
        "moment_arm_knee_m": Num("m", -0.2, 0.2),
        "moment_arm_ankle_m": Num("m", -0.2, 0.2),
    }
)

MUSCLES = Spec(
    "muscles",
    {
        "force_length": Block({"shape": Text(("quadratic", "gaussian")), "zero_length_taper_lceopt": Num("LCEopt", 0.0, 0.5)}),
        # used only by scenarios with activation dynamics (not in the paper)
        "activation_dynamics.gait2d": Block({"c1_per_s": Num("1/s", 0.0, 1000.0), "c2_per_s": Num("1/s", 0.0, 1000.0, lo_open=True)}),
        "activation_dynamics.thelen2003": Block({"tau_act_s": Num("s", 0.0, 1.0, lo_open=True), "tau_deact_s": Num("s", 0.0, 1.0, lo_open=True)}),
        "force_velocity": Block(
            {
                "hill_a": Num("1", 0.0, 2.0, lo_open=True),
                "vmax_lceopt_per_s": Num("LCEopt/s", 0.0, 50.0, lo_open=True),
                "gmax": Num("1", 1.0, 3.0, lo_open=True),
                "damping_fmax_per_lceopt_per_s": Num("Fmax/(LCEopt/s)", 0.0, 0.1, lo_open=True),
            }
        ),
        "series_elastic": Block(
            {"strain_at_fmax": Num("1", 0.0, 0.5, lo_open=True), "linear_stiffness_fmax_per_m": Num("Fmax/m", 0.0, 1000.0)}
        ),
        "length_reference": Block(
            {"hip_reference_rad": Num("rad", -3.2, 3.2), "knee_reference_rad": Num("rad", -3.2, 3.2), "ankle_reference_rad": Num("rad", -3.2, 3.2)}
        ),
        **{name: _muscle for name in MUSCLE_NAMES},
    },
)

_term = TableList(
    {
        "sign": Num("1", -1.0, 1.0),
        "c0": Num("1", -50.0, 50.0),
        "per_deg_hip": Num("1/deg", -2.0, 2.0),
        "per_deg_knee": Num("1/deg", -2.0, 2.0),
        "per_deg_ankle": Num("1/deg", -2.0, 2.0),
    },
    min_len=1,
    max_len=8,
)
_moment = Block({"constant_Nm": Num("N m", -200.0, 200.0), "terms": _term})
PASSIVE = Spec("passive", {"hip": _moment, "knee": _moment, "ankle": _moment})

_pos_xy = Vec(2, Num("m", -2.0, 2.0))
_belt = Block(
    {
        "elongation_at_reference_force": Num("1", 0.0, 10.0, lo_open=True),
        "reference_force_N": Num("N", 0.0, 1e6, lo_open=True),
        "attachment_xy_m": _pos_xy,
        "slack_m": Num("m", -0.5, 1.0),
    }
)
CONTACT_BLOCKS = (
    "contact",
    {
        "foot_contact": Block(
            {
                "a_N_per_m_b": Num("N/m^b", 0.0, 1e9, lo_open=True),
                "b": Num("1", 0.5, 4.0),
                "c_N": Num("N s^e/m^(d+e)", 0.0, 1e9),
                "d": Num("1", 0.0, 4.0),
                "e": Num("1", 0.0, 2.0, lo_open=True),
                "points_per_foot": Num("1", 2, 200, integer=True),
            }
        ),
        "foot_contact_regularisation": Block({"velocity_m_per_s": Num("m/s", 0.0, 1.0, lo_open=True)}),
        "foot_contact_points": Block({"rearfoot_fraction_of_length": Num("1", 0.0, 1.0, lo_open=True, hi_open=True)}),
        "penetration_limits": Block({"foot_m": Num("m", 0.0, 1.0, lo_open=True), "seat_m": Num("m", 0.0, 2.0, lo_open=True)}),
        "seat_pan_contact": Block(
            {
                "stiffness_N_per_m": Num("N/m", 0.0, 1e9, lo_open=True),
                "damping_N_s_per_m": Num("N s/m", 0.0, 1e7),
                "points_per_thigh": Num("1", 1, 200, integer=True),
            }
        ),
        "seat_pan_contact_points": Block(
            {
                "posterior_offset_m": Num("m", 0.0, 0.3),
                "from_fraction_of_thigh": Num("1", -0.5, 1.0),
                "to_fraction_of_thigh": Num("1", -0.5, 1.0),
            }
        ),
        "seat_back_contact": Block(
            {"stiffness_N_per_m": Num("N/m", 0.0, 1e9, lo_open=True), "damping_N_s_per_m": Num("N s/m", 0.0, 1e7)}
        ),
        "seat_back_contact_points": Block({"lumbar_xy_m": _pos_xy, "thoracic_xy_m": _pos_xy}),
        "friction": Block({"coefficient": Num("1", 0.0, 5.0)}),
        "friction_smoothing": Block({"velocity_m_per_s": Num("m/s", 0.0, 10.0, lo_open=True)}),
        # an option beyond the paper (off by default): contact with the point of a concave corner
        # where one surface ends and the next starts (model.assembly.surface_corners)
        "corner_contact": Block({"enabled": Flag()}),
        "belts.lap": _belt,
        "belts.shoulder": _belt,
    },
)


def _seat_points_ordered(clean, where, lines):
    from footwell.errors import Problem

    b = clean["seat_pan_contact_points"]
    if b["from_fraction_of_thigh"] >= b["to_fraction_of_thigh"]:
        return [Problem(where, "from_fraction_of_thigh must be smaller than to_fraction_of_thigh", key="seat_pan_contact_points", line=lines.get("seat_pan_contact_points"))]
    return []


CONTACT = Spec(*CONTACT_BLOCKS, extra_checks=(_seat_points_ordered,))

_angle = Num("deg", -180.0, 180.0)
_len = Num("m", 0.0, 3.0, lo_open=True)
VEHICLE_BLOCKS = (
    "vehicle",
    {
        "toepan": Block(
            {
                "reference_point_xy_m": _pos_xy,
                "angle_deg": Num("deg", 10.0, 90.0),
                "extent_above_reference_m": _len,
            }
        ),
        "floorpan": Block({"height_m": Num("m", -1.5, 0.0), "rear_end_x_m": Num("m", -2.0, 2.0)}),
        "seat_pan": Block(
            {
                "reference_point_xy_m": _pos_xy,
                "angle_deg": Num("deg", -30.0, 45.0),
                "rear_end_x_m": Num("m", -2.0, 2.0),
                "front_end_x_m": Num("m", -2.0, 2.0),
            }
        ),
        "seat_back": Block(
            {
                "reference_point_xy_m": _pos_xy,
                "angle_from_vertical_deg": Num("deg", -10.0, 60.0),
                "extent_below_reference_m": Num("m", 0.0, 3.0),
                "extent_above_reference_m": _len,
            }
        ),
        "belt_anchors": Block({"lap_xy_m": _pos_xy, "shoulder_xy_m": _pos_xy}),
        "design_posture": Block(
            {
                "hat_angle_deg": _angle,
                "right_hip_flexion_deg": _angle,
                "right_knee_angle_deg": Num("deg", -170.0, 10.0),
                "right_ankle_angle_deg": Num("deg", -90.0, 60.0),
                "left_hip_flexion_deg": _angle,
                "left_knee_angle_deg": Num("deg", -170.0, 10.0),
                "left_ankle_angle_deg": Num("deg", -90.0, 60.0),
                "hip_lift_m": Num("m", -0.5, 0.5),
            }
        ),
    },
)


def _seat_pan_ordered(clean, where, lines):
    from footwell.errors import Problem

    b = clean["seat_pan"]
    if b["rear_end_x_m"] >= b["front_end_x_m"]:
        return [Problem(where, "rear_end_x_m must be behind (smaller than) front_end_x_m", key="seat_pan", line=lines.get("seat_pan"))]
    return []


VEHICLE = Spec(*VEHICLE_BLOCKS, extra_checks=(_seat_pan_ordered,))

PULSE_SHAPES = ("half_sine", "haversine", "triangle", "trapezoid", "square")
PULSE = Spec(
    "pulse",
    {
        "pulse": Block(
            {
                "shape": Text(PULSE_SHAPES),
                "delta_v_km_per_h": Num("km/h", 0.0, 200.0),
                "duration_s": Num("s", 0.0, 1.0, lo_open=True),
            }
        ),
        "timing": Block({"impact_time_s": Num("s", 0.0, 10.0)}),
    },
)

#: knee-instrument-panel contact (knee bolster) and the femur load cell: an option beyond the paper
#: (issue 13), off unless ``knee.bolster.enabled`` is true; see physics/contact_laws.knee_bolster_hunt_crossley
KNEE = Spec(
    "knee",
    {
        "bolster": Block(
            {
                "enabled": Flag(),
                "gap_m": Num("m", 0.0, 1.0),
                "angle_from_vertical_deg": Num("deg", -60.0, 60.0),
                "extent_below_m": Num("m", 0.0, 1.0, lo_open=True),
                "extent_above_m": Num("m", 0.0, 1.0, lo_open=True),
            }
        ),
        "bolster_contact": Block(
            {
                "stiffness_N_per_m": Num("N/m", 0.0, 1e8, lo_open=True),
                "damping_s_per_m": Num("s/m", 0.0, 10.0),
                "knee_radius_m": Num("m", 0.0, 0.2),
            }
        ),
        "femur_load_cell": Block({"fraction_of_thigh_from_hip": Num("1", 0.0, 1.0, lo_open=True, hi_open=True)}),
    },
)

#: toepan and floorpan intrusion (a prescribed rigid motion relative to the car): an option beyond
#: the paper (issue 13), off unless ``intrusion.toepan.enabled`` or ``intrusion.floorpan.enabled``
#: is true; see physics/intrusion.py. Rearward, upward and counter-clockwise (toe-up) positive.
INTRUSION_SHAPES = ("smoothstep_c1", "smoothstep_c2")
_intrusion_surface = {
    "enabled": Flag(),
    "rearward_m": Num("m", -0.3, 0.6),
    "upward_m": Num("m", -0.3, 0.3),
    "rotation_deg": Num("deg", -45.0, 45.0),
    "pivot_along_m": Num("m", -1.0, 2.0),
    "onset_after_impact_s": Num("s", 0.0, 1.0),
    "duration_s": Num("s", 0.0, 1.0, lo_open=True),
    "shape": Text(INTRUSION_SHAPES),
}
INTRUSION = Spec(
    "intrusion",
    {
        "toepan": Block(dict(_intrusion_surface)),
        "floorpan": Block({**_intrusion_surface, "with_toepan": Flag()}),
    },
)

RESTRAINTS = Spec(
    "restraints",
    {
        "belt_damping": Block({"enabled": Flag(), "damping_ratio": Num("1", 0.0, 2.0)}),
        "pretensioner": Block(
            {
                "enabled": Flag(),
                "shoulder_pull_in_m": Num("m", 0.0, 0.3),
                "lap_pull_in_m": Num("m", 0.0, 0.3),
                "fire_after_impact_s": Num("s", 0.0, 1.0),
                "duration_s": Num("s", 0.0, 0.2, lo_open=True),
            }
        ),
        "load_limiter": Block(
            {
                "enabled": Flag(),
                "shoulder_force_N": Num("N", 0.0, 1e5, lo_open=True),
                "lap_limited": Flag(),
                "lap_force_N": Num("N", 0.0, 1e5, lo_open=True),
            }
        ),
        "pelvis_back_contact": Block({"enabled": Flag(), "point_xy_m": _pos_xy}),
    },
)

SPECS = {s.kind: s for s in (BODY, MUSCLES, PASSIVE, CONTACT, VEHICLE, PULSE, KNEE, INTRUSION, RESTRAINTS)}

DEFAULT_FILES = {
    "body": "body_winter1990.toml",
    "muscles": "muscles_gerritsen1998.toml",
    "passive": "passive_riener_edrich1999.toml",
    "contact": "contact_hardin2004.toml",
    "vehicle": "vehicle_taurus1992.toml",
    "pulse": "pulse_nhtsa2075.toml",
    "knee": "knee_bolster_rupp2008.toml",
    "intrusion": "intrusion_iihs1995.toml",
    "restraints": "restraints_footwell.toml",
}
