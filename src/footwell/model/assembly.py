"""Turn validated parameters into the numeric arrays of the compiled state derivative.

Everything derived from the parameter files is computed here, once per model: segment masses,
inertias and centres of mass, joint offsets, contact point coordinates on the body, interior
surfaces as line segments, muscle constants. The result is a named tuple of numpy arrays and
floats (:data:`ModelArrays`) that numba compiles against and that pickles cleanly.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.passive_riener_edrich1999 import pack_terms

#: contact regions, for output sums
REGIONS = ("rearfoot_r", "forefoot_r", "rearfoot_l", "forefoot_l", "seat_pan_r", "seat_pan_l", "seat_back", "knee_r", "knee_l", "seat_back_pelvis")
#: interior surfaces, in this order in ``surfaces``. "knee_bolster" is the line of the knee
#: centres at contact (the bolster face moved towards the occupant by the knee radius); it is
#: always there, but only loads the knees when the knee file's bolster is enabled.
SURFACES = ("toepan", "floorpan", "seat_pan", "seat_back", "knee_bolster")
#: muscles whose force crosses the femur load cell at mid-thigh (origin proximal of it,
#: insertion on the shank): hamstrings and rectus femoris (pelvis to tibia), vasti (femoral shaft,
#: mostly its proximal two thirds, to the tibia via the patella); the glutei end at the proximal
#: femur, the gastrocnemius starts on the femoral condyles, the soleus on the shank
FEMUR_SPANNING_MUSCLES = ("hamstrings", "rectus_femoris", "vasti")
LAW_FOOT, LAW_LINEAR = 0, 1
#: the knee bolster's law (physics.contact_laws.knee_bolster_hunt_crossley); cp_c holds its lam
LAW_KNEE = 2

ModelArrays = namedtuple(
    "ModelArrays",
    [
        # skeleton
        "seg_mass", "seg_inertia", "seg_com", "joint_offset", "gravity",
        # muscles (6, order MUSCLE_NAMES)
        "mus_fmax", "mus_lceopt", "mus_lslack", "mus_width", "mus_lmuscle", "mus_ma", "mus_qref",
        "mus_umax", "mus_k1", "hill_a", "vmax", "gmax", "beta", "fl_gaussian", "fl_taper",
        # passive joint moments
        "pe_terms", "pe_const",
        # contact points
        # (cp_k, cp_c: the linear law's k and c; the knee law's k and lam)
        # (cp_groups, cp_group_disc: derived, contact_groups and contact_group_discs)
        "cp_seg", "cp_xy", "cp_law", "cp_region", "cp_surf_lo", "cp_surf_hi", "cp_k", "cp_c", "cp_groups", "cp_group_disc",
        "foot_law", "surfaces", "surf_frame", "mu", "v_friction",
        # the corner contact option (contact.corner_contact.enabled) and the concave corners between
        # surfaces (surface_corners): rows [a, b], a's end is b's start; None while the option is
        # off (a type, not an empty table: numba then compiles the paper's model without the
        # corner code, numerics/contact_loads.py corner_loads_if_any)
        "corner_contact", "corners",
        # belts (0 lap, 1 shoulder)
        "belt_anchor", "belt_attach", "belt_strain_at_ref", "belt_ref_force",
        # femur load cell (knee file): the cut's local y on the thigh, the mass distal of it on the
        # thigh and that part's centre of mass (local y), muscles crossing the cut (6, 1 or 0), and
        # the contact points on either thigh distal of the cut (indices, ascending; derived), and
        # per thigh their bounding disc and the surfaces they may touch (derived, femur_distal_discs)
        "fem_cut_y", "fem_distal_mass", "fem_distal_com_y", "fem_spanning", "fem_distal_points", "fem_distal_disc",
        "fem_distal_surfaces",
        # toepan and floorpan intrusion (intrusion file): the pivots (2, 2) of their rotation, in
        # the vehicle frame at rest (physics/intrusion.py); used only with an intrusion table
        "intr_pivot",
        # restraint options (issue 13): the pelvis point on the HAT (local, m), whether or not
        # its contact is on (the outputs report its clearance from the seat back either way)
        "pelvis_xy",
    ],
)


def segment_properties(body: dict) -> dict:
    """Masses (kg), lengths (m), centres of mass (local, m) and inertias (kg m^2) of the 7 segments."""
    m = body["body"]["mass_kg"]
    h = body["body"]["height_m"]
    seg = body["segments"]
    fg = body["foot_geometry"]
    out = {}
    for name in ("hat", "thigh", "shank", "foot"):
        s = seg[name]
        length = s["length_fraction"] * h
        mass = s["mass_fraction"] * m
        out[name] = {
            "mass_kg": mass,
            "length_m": length,
            "inertia_kg_m2": mass * (s["gyration_fraction_about_com"] * length) ** 2,
        }
    ankle_h = fg["ankle_height_fraction"] * h
    heel_x = -fg["heel_behind_ankle_fraction"] * h
    foot_len = out["foot"]["length_m"]
    out["hat"]["com_xy_m"] = (0.0, seg["hat"]["com_fraction_from_proximal"] * out["hat"]["length_m"])
    out["thigh"]["com_xy_m"] = (0.0, -seg["thigh"]["com_fraction_from_proximal"] * out["thigh"]["length_m"])
    out["shank"]["com_xy_m"] = (0.0, -seg["shank"]["com_fraction_from_proximal"] * out["shank"]["length_m"])
    out["foot"]["com_xy_m"] = (heel_x + seg["foot"]["com_fraction_from_proximal"] * foot_len, -0.5 * ankle_h)
    out["foot"]["heel_xy_m"] = (heel_x, -ankle_h)
    out["foot"]["toe_xy_m"] = (heel_x + foot_len, -ankle_h)
    out["hat"]["shoulder_xy_m"] = (0.0, out["hat"]["length_m"])
    return out


def interior_surfaces(vehicle: dict) -> np.ndarray:
    """Line segments (start x, start y, end x, end y) of toepan, floorpan, seat pan, seat back in
    the vehicle frame at rest. The occupant side is to the left of start -> end."""
    tp = vehicle["toepan"]
    fl = vehicle["floorpan"]
    a = math.radians(tp["angle_deg"])
    d = np.array([math.cos(a), math.sin(a)])
    ref = np.array(tp["reference_point_xy_m"], dtype=float)
    # junction of the toepan line with the floor
    s_j = (fl["height_m"] - ref[1]) / d[1]
    junction = ref + s_j * d
    top = ref + tp["extent_above_reference_m"] * d
    sp = vehicle["seat_pan"]
    b = math.tan(math.radians(sp["angle_deg"]))
    rp = sp["reference_point_xy_m"]
    pan0 = (sp["rear_end_x_m"], rp[1] + (sp["rear_end_x_m"] - rp[0]) * b)
    pan1 = (sp["front_end_x_m"], rp[1] + (sp["front_end_x_m"] - rp[0]) * b)
    sb = vehicle["seat_back"]
    g = math.radians(sb["angle_from_vertical_deg"])
    up = np.array([-math.sin(g), math.cos(g)])
    sref = np.array(sb["reference_point_xy_m"], dtype=float)
    back_top = sref + sb["extent_above_reference_m"] * up
    back_bottom = sref - sb["extent_below_reference_m"] * up
    return np.array(
        [
            [junction[0], junction[1], top[0], top[1]],
            [fl["rear_end_x_m"], fl["height_m"], junction[0], junction[1]],
            [pan0[0], pan0[1], pan1[0], pan1[1]],
            [back_top[0], back_top[1], back_bottom[0], back_bottom[1]],
        ],
        dtype=np.float64,
    )


def knee_bolster_surface(vehicle: dict, knee: dict, joint_offset: np.ndarray) -> np.ndarray:
    """The knee bolster as the line of knee-joint centres at contact: (start x, start y, end x, end y).

    The bolster face is tilted ``angle_from_vertical_deg`` (delta) from vertical, top towards the
    occupant: tangent u = (-sin delta, cos delta) (bottom to top), occupant-side normal
    n = (-cos delta, -sin delta). A knee is a circle of radius r about its joint centre C, so its
    penetration into the face is r - (C - F).(-n) for a point F on the face, which is the
    penetration of the point C into the face moved by r along n: that line is returned, and the
    knee centre is the contact point. In the vehicle file's design posture, the knee nearer the
    bolster is ``gap_m`` from the face (its surface, along n): the line passes through
    C - gap n and runs from ``extent_below_m`` below to ``extent_above_m`` above that point.
    """
    from footwell.physics.skeleton_gait2d import frames_python as frames

    b = knee["bolster"]
    d = math.radians(b["angle_from_vertical_deg"])
    u = np.array([-math.sin(d), math.cos(d)])
    n = np.array([-math.cos(d), -math.sin(d)])
    q = design_posture_q(vehicle)
    _, _, origin, _ = frames(q, np.zeros(q.size), joint_offset)
    knees = (origin[2], origin[5])  # right and left knee joint centres (shank origins)
    c = max(knees, key=lambda k: float(-(k @ n)))  # the one further along -n, i.e. nearer the bolster
    ref = c - b["gap_m"] * n
    start = ref - b["extent_below_m"] * u
    end = ref + b["extent_above_m"] * u
    return np.array([start[0], start[1], end[0], end[1]], dtype=np.float64)


def femur_distal_part(com_fraction: float, cut_fraction: float) -> tuple[float, float]:
    """Mass fraction and centre of mass (fraction of the length from the hip) of the thigh distal
    of a cut at ``cut_fraction``, for a density linear along the thigh, rho(s) ~ 1 + b s
    (s = 0 at the hip, 1 at the knee), with b set so that the whole thigh's centre of mass is at
    ``com_fraction``: b = (c - 1/2) / (1/3 - c/2). The density is positive on the whole thigh
    only for 1/3 < c < 2/3 (Winter's thigh: 0.433)."""
    c = com_fraction
    if not 1.0 / 3.0 < c < 2.0 / 3.0:
        from footwell.errors import FootwellInputError, Problem

        raise FootwellInputError([Problem("body", f"thigh com_fraction_from_proximal = {c:g}: the femur load cell's mass split needs "
                                                  "1/3 < value < 2/3 (a density linear along the thigh and positive on all of it)",
                                          key="segments.thigh.com_fraction_from_proximal")])
    b = (c - 0.5) / (1.0 / 3.0 - 0.5 * c)
    s0 = cut_fraction
    total = 1.0 + 0.5 * b
    distal = (1.0 - s0) + 0.5 * b * (1.0 - s0 * s0)
    moment = 0.5 * (1.0 - s0 * s0) + b * (1.0 - s0**3) / 3.0
    return distal / total, moment / distal


def foot_point_coordinates(seg: dict, contact: dict) -> tuple[np.ndarray, np.ndarray]:
    """Local coordinates of the foot contact points (evenly on the sole, heel to toe tip) and
    whether each is a rearfoot point."""
    n = contact["foot_contact"]["points_per_foot"]
    hx, hy = seg["foot"]["heel_xy_m"]
    tx, _ = seg["foot"]["toe_xy_m"]
    x = np.linspace(hx, tx, n)
    rear = (x - hx) <= contact["foot_contact_points"]["rearfoot_fraction_of_length"] * (tx - hx) + 1e-12
    return np.column_stack([x, np.full(n, hy)]), rear


def contact_groups(cp_seg, cp_law, cp_surf_lo, cp_surf_hi, cp_region) -> np.ndarray:
    """Contiguous runs of contact points with the same segment, law, surfaces and output region:
    (n_groups, 4) rows [first point, end point (exclusive), first surface, end surface]."""
    rows = []
    n = len(cp_seg)
    start = 0

    def key(i):
        return cp_seg[i], cp_law[i], cp_surf_lo[i], cp_surf_hi[i], cp_region[i]

    for i in range(1, n + 1):
        if i == n or key(i) != key(start):
            rows.append([start, i, cp_surf_lo[start], cp_surf_hi[start]])
            start = i
    return np.array(rows, dtype=np.int64).reshape(-1, 4)


#: how much (m) each group's bounding disc is enlarged beyond its farthest point: far more than
#: the rounding of a point's distance from a line (about 1e-15 m here), so that a line the disc
#: clears is cleared by every point of the group as the evaluation computes it
GROUP_DISC_MARGIN_M = 1e-9


def bounding_disc(pts: np.ndarray) -> list[float]:
    """[x, y, r] of points (n, 2), segment-local m: the centre of their bounding box and the
    radius of the disc about it that holds all of them, plus GROUP_DISC_MARGIN_M."""
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    return [centre[0], centre[1], float(np.max(np.hypot(pts[:, 0] - centre[0], pts[:, 1] - centre[1]))) + GROUP_DISC_MARGIN_M]


def contact_group_discs(cp_groups, cp_xy) -> np.ndarray:
    """(n_groups, 3) rows [x, y, r]: for each contact group (:func:`contact_groups`), the centre
    (segment-local, m) of its points' bounding box and the radius (m) of the disc about it that
    holds all of them, plus GROUP_DISC_MARGIN_M. A surface line that the disc lies in front of
    by more than r can load none of the group's points, so numerics/contact_loads.py passes the
    group by for that surface without visiting its points (the same sums to the last bit: each
    point would have been skipped as not behind the line)."""
    xy = np.asarray(cp_xy, dtype=np.float64)
    rows = []
    for i0, i1, _, _ in np.asarray(cp_groups):
        rows.append(bounding_disc(xy[i0:i1]))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def surface_frames(surfaces: np.ndarray) -> np.ndarray:
    """Unit tangent (x, y) and length (m) of every surface line segment, (n, 3)."""
    d = surfaces[:, 2:4] - surfaces[:, 0:2]
    length = np.hypot(d[:, 0], d[:, 1])
    return np.column_stack([d / length[:, None], length])


#: how close (m) one surface's end and another's start must be to form a corner, at rest and,
#: at every evaluation, where the surfaces are then (numerics/contact_loads.py)
CORNER_TOL_M = 1e-9


def surface_corners(surfaces: np.ndarray) -> np.ndarray:
    """The concave corners (seen from the cabin) where one surface ends and another starts:
    (n, 2) int rows [a, b], surface a's end within CORNER_TOL_M of surface b's start in the
    vehicle frame at rest, and b turning left of a (cross(u_a, u_b) > 0: the cabin, on the left
    of each, sees an interior angle below 180 deg). A contact point that may touch both
    (cp_surf_lo <= a, b < cp_surf_hi) and lies behind both lines beyond a's end and before b's
    start is in contact with the corner point (numerics/contact_loads.py, docs/model.md
    section 4). The vehicle file's surfaces have one: floorpan (1) -> toepan (0)."""
    frame = surface_frames(surfaces)
    rows = []
    for a in range(surfaces.shape[0]):
        for b in range(surfaces.shape[0]):
            if a == b:
                continue
            gap = math.hypot(surfaces[a, 2] - surfaces[b, 0], surfaces[a, 3] - surfaces[b, 1])
            turn = frame[a, 0] * frame[b, 1] - frame[a, 1] * frame[b, 0]
            if gap <= CORNER_TOL_M and turn > 0.0:
                rows.append([a, b])
    return np.array(rows, dtype=np.int64).reshape(-1, 2)


def femur_distal_points(cp_seg, cp_xy, cut_y: float) -> np.ndarray:
    """Indices (ascending, int64) of the contact points on either thigh whose local y is below
    the femur load cell's cut ``cut_y`` (m; the thigh's y runs from 0 at the hip to minus its
    length at the knee): the points whose contact loads the femur output adds
    (numerics/contact_loads.py contact_force_distal_of), listed once so that it need not scan
    every point of the model at each output sample."""
    thighs = (1, 4)  # segment 1 + 3 leg (the order hat, thigh, shank, foot, thigh, shank, foot)
    return np.flatnonzero(np.isin(np.asarray(cp_seg), thighs) & (np.asarray(cp_xy)[:, 1] < cut_y)).astype(np.int64)


def femur_distal_discs(cp_seg, cp_xy, cp_surf_lo, cp_surf_hi, distal_points) -> tuple[np.ndarray, np.ndarray]:
    """Per thigh (row 0 the right, segment 1; row 1 the left, segment 4): the bounding disc
    [x, y, r] (segment-local, m; r enlarged by GROUP_DISC_MARGIN_M, as for
    :func:`contact_group_discs`) of its points in ``distal_points`` (:func:`femur_distal_points`),
    (2, 3) float64, and the range [lo, hi) of every surface any of them may touch, (2, 2) int64
    ([0, 0) for a thigh without such points). Where the disc lies in front of each of those
    surfaces by more than r, none of the points is loaded, corners included (a corner needs a
    point behind both its lines), and the femur output passes them by
    (numerics/contact_loads.contact_force_distal_of)."""
    seg = np.asarray(cp_seg)
    xy = np.asarray(cp_xy, dtype=np.float64)
    discs = np.zeros((2, 3))
    surfaces = np.zeros((2, 2), dtype=np.int64)
    for leg, thigh in enumerate((1, 4)):
        idx = [i for i in distal_points if seg[i] == thigh]
        if not idx:
            continue
        discs[leg] = bounding_disc(xy[idx])
        surfaces[leg] = [min(int(cp_surf_lo[i]) for i in idx), max(int(cp_surf_hi[i]) for i in idx)]
    return discs, surfaces


def corners_of(surfaces: np.ndarray, enabled: bool) -> np.ndarray | None:
    """The corners that load points: :func:`surface_corners` with the option on (possibly none,
    (0, 2)), None with it off."""
    return surface_corners(surfaces) if enabled else None


def with_derived_contacts(A: ModelArrays, **changes) -> ModelArrays:
    """``A`` with ``changes`` (contact points or surfaces) and its derived fields, the contact
    groups and their bounding discs, the surface frames and (with the corner contact on) the corners, computed again to
    match them."""
    A = A._replace(**changes)
    groups = contact_groups(A.cp_seg, A.cp_law, A.cp_surf_lo, A.cp_surf_hi, A.cp_region)
    distal = femur_distal_points(A.cp_seg, A.cp_xy, A.fem_cut_y)
    discs, surfaces = femur_distal_discs(A.cp_seg, A.cp_xy, A.cp_surf_lo, A.cp_surf_hi, distal)
    return A._replace(cp_groups=groups, cp_group_disc=contact_group_discs(groups, A.cp_xy),
                      surf_frame=surface_frames(A.surfaces), corners=corners_of(A.surfaces, A.corner_contact),
                      fem_distal_points=distal, fem_distal_disc=discs, fem_distal_surfaces=surfaces)


def assemble(model) -> ModelArrays:
    """Build the :data:`ModelArrays` of a validated model."""
    p = model.params
    seg = segment_properties(p["body"])
    names = ["hat", "thigh", "shank", "foot", "thigh", "shank", "foot"]
    seg_mass = np.array([seg[n]["mass_kg"] for n in names])
    seg_inertia = np.array([seg[n]["inertia_kg_m2"] for n in names])
    seg_com = np.array([seg[n]["com_xy_m"] for n in names], dtype=np.float64)
    lt = seg["thigh"]["length_m"]
    ls = seg["shank"]["length_m"]
    joint_offset = np.array([[0, 0], [0, 0], [0, -lt], [0, -ls], [0, 0], [0, -lt], [0, -ls]], dtype=np.float64)

    mus = p["muscles"]
    rows = [mus[n] for n in MUSCLE_NAMES]
    ref = mus["length_reference"]
    fv = mus["force_velocity"]
    see = mus["series_elastic"]

    c = p["contact"]
    foot_xy, rear = foot_point_coordinates(seg, c)
    spp = c["seat_pan_contact_points"]
    nt = c["seat_pan_contact"]["points_per_thigh"]
    along = np.linspace(spp["from_fraction_of_thigh"], spp["to_fraction_of_thigh"], nt) * lt
    thigh_xy = np.column_stack([np.full(nt, -spp["posterior_offset_m"]), -along])
    sbp = c["seat_back_contact_points"]
    back_xy = np.array([sbp["lumbar_xy_m"], sbp["thoracic_xy_m"]], dtype=np.float64)

    cp_seg, cp_xy, cp_law, cp_region, lo, hi, k, cc = [], [], [], [], [], [], [], []

    def add(seg_index, xy, law, region, surf_lo, surf_hi, kk=0.0, cd=0.0):
        for i in range(xy.shape[0]):
            cp_seg.append(seg_index)
            cp_xy.append(xy[i])
            cp_law.append(law)
            cp_region.append(region[i] if np.ndim(region) else region)
            lo.append(surf_lo)
            hi.append(surf_hi)
            k.append(kk)
            cc.append(cd)

    add(3, foot_xy, LAW_FOOT, np.where(rear, 0, 1), 0, 2)
    add(6, foot_xy, LAW_FOOT, np.where(rear, 2, 3), 0, 2)
    spc = c["seat_pan_contact"]
    add(1, thigh_xy, LAW_LINEAR, 4, 2, 3, spc["stiffness_N_per_m"], spc["damping_N_s_per_m"])
    add(4, thigh_xy, LAW_LINEAR, 5, 2, 3, spc["stiffness_N_per_m"], spc["damping_N_s_per_m"])
    sbc = c["seat_back_contact"]
    add(0, back_xy, LAW_LINEAR, 6, 3, 4, sbc["stiffness_N_per_m"], sbc["damping_N_s_per_m"])
    pelvis = p["restraints"]["pelvis_back_contact"]
    pelvis_xy = np.array(pelvis["point_xy_m"], dtype=np.float64)
    if pelvis["enabled"]:
        # option: a third seat-back point at the pelvis, with the seat back's law (its own region)
        add(0, pelvis_xy[None, :], LAW_LINEAR, REGIONS.index("seat_back_pelvis"), 3, 4, sbc["stiffness_N_per_m"], sbc["damping_N_s_per_m"])

    # knee bolster (an option beyond the paper): one point per knee, the knee joint centre on the
    # thigh, against the knee-centre line of the bolster, law LAW_KNEE (cp_k = k, cp_c = lam);
    # no points at all when it is off
    knee = p["knee"]
    v = p["vehicle"]
    surfaces = np.vstack([interior_surfaces(v), knee_bolster_surface(v, knee, joint_offset)])
    if knee["bolster"]["enabled"]:
        kc = knee["bolster_contact"]
        jb = SURFACES.index("knee_bolster")
        k_b = kc["stiffness_N_per_m"]
        lam = kc["damping_s_per_m"] * k_b  # Hunt-Crossley lam = alpha k (N s/m^2)
        knee_xy = np.array([[0.0, -lt]])
        add(1, knee_xy, LAW_KNEE, REGIONS.index("knee_r"), jb, jb + 1, k_b, lam)
        add(4, knee_xy, LAW_KNEE, REGIONS.index("knee_l"), jb, jb + 1, k_b, lam)
    cut = knee["femur_load_cell"]["fraction_of_thigh_from_hip"]
    f_mass, f_com = femur_distal_part(p["body"]["segments"]["thigh"]["com_fraction_from_proximal"], cut)

    from footwell.physics.intrusion import pivots

    fc = c["foot_contact"]
    pe_terms, pe_const = pack_terms(p["passive"])
    belts = c["belts"]
    groups = contact_groups(cp_seg, cp_law, lo, hi, cp_region)
    distal = femur_distal_points(cp_seg, cp_xy, -cut * lt)
    fem_discs, fem_surfaces = femur_distal_discs(cp_seg, cp_xy, lo, hi, distal)
    return ModelArrays(
        seg_mass=seg_mass,
        seg_inertia=seg_inertia,
        seg_com=seg_com,
        joint_offset=joint_offset,
        gravity=float(p["body"]["gravity"]["acceleration_m_per_s2"]),
        mus_fmax=np.array([r["fmax_N"] for r in rows]),
        mus_lceopt=np.array([r["lceopt_m"] for r in rows]),
        mus_lslack=np.array([r["lslack_m"] for r in rows]),
        mus_width=np.array([r["width"] for r in rows]),
        mus_lmuscle=np.array([r["lmuscle_m"] for r in rows]),
        mus_ma=np.array([[r["moment_arm_hip_m"], r["moment_arm_knee_m"], r["moment_arm_ankle_m"]] for r in rows]),
        mus_qref=np.array([ref["hip_reference_rad"], ref["knee_reference_rad"], ref["ankle_reference_rad"]]),
        mus_umax=float(see["strain_at_fmax"]),
        mus_k1=float(see["linear_stiffness_fmax_per_m"]),
        hill_a=float(fv["hill_a"]),
        vmax=float(fv["vmax_lceopt_per_s"]),
        gmax=float(fv["gmax"]),
        beta=float(fv["damping_fmax_per_lceopt_per_s"]),
        fl_gaussian=mus["force_length"]["shape"] == "gaussian",
        fl_taper=float(mus["force_length"]["zero_length_taper_lceopt"]),
        pe_terms=pe_terms,
        pe_const=pe_const,
        cp_seg=np.array(cp_seg, dtype=np.int64),
        cp_xy=np.array(cp_xy, dtype=np.float64),
        cp_law=np.array(cp_law, dtype=np.int64),
        cp_region=np.array(cp_region, dtype=np.int64),
        cp_surf_lo=np.array(lo, dtype=np.int64),
        cp_surf_hi=np.array(hi, dtype=np.int64),
        cp_k=np.array(k, dtype=np.float64),
        cp_c=np.array(cc, dtype=np.float64),
        cp_groups=groups,
        cp_group_disc=contact_group_discs(groups, cp_xy),
        foot_law=np.array([fc["a_N_per_m_b"], fc["b"], fc["c_N"], fc["d"], fc["e"], c["foot_contact_regularisation"]["velocity_m_per_s"]]),
        surfaces=surfaces,
        surf_frame=surface_frames(surfaces),
        corner_contact=bool(c["corner_contact"]["enabled"]),
        corners=corners_of(surfaces, bool(c["corner_contact"]["enabled"])),
        mu=float(c["friction"]["coefficient"]),
        v_friction=float(c["friction_smoothing"]["velocity_m_per_s"]),
        belt_anchor=np.array([v["belt_anchors"]["lap_xy_m"], v["belt_anchors"]["shoulder_xy_m"]], dtype=np.float64),
        belt_attach=np.array([belts["lap"]["attachment_xy_m"], belts["shoulder"]["attachment_xy_m"]], dtype=np.float64),
        belt_strain_at_ref=np.array([belts["lap"]["elongation_at_reference_force"], belts["shoulder"]["elongation_at_reference_force"]]),
        belt_ref_force=np.array([belts["lap"]["reference_force_N"], belts["shoulder"]["reference_force_N"]]),
        fem_cut_y=float(-cut * lt),
        fem_distal_mass=float(f_mass * seg["thigh"]["mass_kg"]),
        fem_distal_com_y=float(-f_com * lt),
        fem_spanning=np.array([1.0 if name in FEMUR_SPANNING_MUSCLES else 0.0 for name in MUSCLE_NAMES]),
        fem_distal_points=distal,
        fem_distal_disc=fem_discs,
        fem_distal_surfaces=fem_surfaces,
        intr_pivot=pivots(p, surfaces),
        pelvis_xy=pelvis_xy,
    )


def design_posture_q(vehicle: dict) -> np.ndarray:
    """Generalised coordinates (9,) of the vehicle file's design posture (hip at the H-point)."""
    d = vehicle["design_posture"]
    r = math.radians
    return np.array(
        [
            0.0,
            d["hip_lift_m"],
            r(d["hat_angle_deg"]),
            r(d["right_hip_flexion_deg"]),
            r(d["right_knee_angle_deg"]),
            r(d["right_ankle_angle_deg"]),
            r(d["left_hip_flexion_deg"]),
            r(d["left_knee_angle_deg"]),
            r(d["left_ankle_angle_deg"]),
        ]
    )
