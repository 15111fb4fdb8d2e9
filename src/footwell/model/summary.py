"""A readable summary of a loaded model (what `footwell model` prints)."""

from __future__ import annotations

import math

import numpy as np

from footwell.model.assembly import SURFACES, segment_properties
from footwell.model.schema import MUSCLE_NAMES


def model_summary(model) -> str:
    p = model.params
    A = model.arrays
    seg = segment_properties(p["body"])
    lines = []
    b = p["body"]["body"]
    lines.append(f"footwell model: {b['mass_kg']} kg, {b['height_m']} m driver; 7 segments, 9 degrees of freedom, 24 states")
    lines.append("")
    lines.append("Segments            mass kg   length m   CoM (local x, y) m       inertia kg m2")
    for name in ("hat", "thigh", "shank", "foot"):
        s = seg[name]
        cx, cy = s["com_xy_m"]
        n = "HAT" if name == "hat" else f"{name} (x2)"
        lines.append(f"  {n:16s} {s['mass_kg']:8.3f} {s['length_m']:10.4f}   ({cx:+.4f}, {cy:+.4f})      {s['inertia_kg_m2']:.4f}")
    lines.append(f"  total mass {A.seg_mass.sum():.3f} kg; gravity {A.gravity} m/s2")
    lines.append("")
    lines.append("Muscles (right leg)  Fmax N  LCEopt m  Lslack m  width  Lmuscle m   MA hip/knee/ankle m")
    for k, name in enumerate(MUSCLE_NAMES):
        ma = A.mus_ma[k]
        lines.append(
            f"  {name:16s} {A.mus_fmax[k]:8.0f} {A.mus_lceopt[k]:9.3f} {A.mus_lslack[k]:9.3f} {A.mus_width[k]:6.3f} {A.mus_lmuscle[k]:9.3f}"
            f"   {ma[0]:+.3f} {ma[1]:+.3f} {ma[2]:+.3f}"
        )
    lines.append(
        f"  force-velocity: A = {A.hill_a}, Vmax = {A.vmax} LCEopt/s, gmax = {A.gmax}; SEE strain {A.mus_umax} at Fmax; "
        f"force-length {'Gaussian' if A.fl_gaussian else 'quadratic'}"
    )
    lines.append("")
    fl = A.foot_law
    n_foot = int(np.sum(A.cp_seg == 3))
    n_rear = int(np.sum(A.cp_region == 0))
    n_thigh = int(np.sum(A.cp_seg == 1))
    lines.append(f"Contacts: {n_foot} points per foot ({n_rear} rearfoot), {n_thigh} per thigh, {int(np.sum(A.cp_seg == 0))} on the back")
    lines.append(f"  foot law F = {fl[0]:g} p^{fl[1]:g} + {fl[2]:g} p^{fl[3]:g} pdot^{fl[4]:g} (regularised below {fl[5]:g} m/s)")
    lines.append(f"  seat pan k = {A.cp_k[A.cp_seg == 1][0]:g} N/m, c = {A.cp_c[A.cp_seg == 1][0]:g} N s/m per point;"
                 f" seat back k = {A.cp_k[A.cp_seg == 0][0]:g} N/m, c = {A.cp_c[A.cp_seg == 0][0]:g} N s/m")
    lines.append(f"  friction mu = {A.mu:g}, smoothing velocity {A.v_friction:g} m/s")
    lines.append("")
    lines.append("Interior (vehicle frame, origin at the design H-point)      start (x, y) m       end (x, y) m    angle deg")
    for name, s in zip(SURFACES, A.surfaces):
        ang = math.degrees(math.atan2(s[3] - s[1], s[2] - s[0]))
        if name == "knee_bolster":
            on = "on" if p["knee"]["bolster"]["enabled"] else "off"
            name = f"knee bolster ({on}; line of the knee centres at contact, {p['knee']['bolster_contact']['knee_radius_m']:g} m in front of its face)"
            lines.append(f"  {name}")
            name = ""
        lines.append(f"  {name:10s} ({s[0]:+.3f}, {s[1]:+.3f})   ({s[2]:+.3f}, {s[3]:+.3f})   {ang:7.1f}")
    belts = p["contact"]["belts"]
    for k, name in enumerate(("lap", "shoulder")):
        lines.append(
            f"  {name} belt: anchor ({A.belt_anchor[k, 0]:+.3f}, {A.belt_anchor[k, 1]:+.3f}), attached at HAT ({A.belt_attach[k, 0]:+.3f}, {A.belt_attach[k, 1]:+.3f}),"
            f" {100 * belts[name]['elongation_at_reference_force']:.0f} % elongation at {belts[name]['reference_force_N']:.0f} N"
        )
    pu = p["pulse"]["pulse"]
    lines.append("")
    lines.append(
        f"Default pulse: {pu['shape']}, dV {pu['delta_v_km_per_h']} km/h over {pu['duration_s'] * 1000:.0f} ms,"
        f" impact at {p['pulse']['timing']['impact_time_s']} s"
    )
    r = p["restraints"]
    on = lambda b: "on" if r[b]["enabled"] else "off"  # noqa: E731
    lines.append(
        f"Restraint options (issue 13): belt damping {on('belt_damping')} (zeta {r['belt_damping']['damping_ratio']:g}); "
        f"pretensioner {on('pretensioner')} (shoulder {r['pretensioner']['shoulder_pull_in_m']:g} m, lap {r['pretensioner']['lap_pull_in_m']:g} m, "
        f"{r['pretensioner']['fire_after_impact_s'] * 1000:g} ms after impact over {r['pretensioner']['duration_s'] * 1000:g} ms); "
        f"load limiter {on('load_limiter')} (shoulder {r['load_limiter']['shoulder_force_N']:g} N"
        + (f", lap {r['load_limiter']['lap_force_N']:g} N" if r["load_limiter"]["lap_limited"] else ", lap none")
        + f"); pelvis contact on the seat back {on('pelvis_back_contact')}"
    )
    lines.append("")
    ass = model.assumptions()
    lines.append(f"Assumptions (values the paper does not give): {len(ass)} tables")
    for kind, table, _ in ass:
        lines.append(f"  - {kind}.{table}")
    lines.append("")
    lines.append("Files:")
    for kind in model.files:
        lines.append(f"  {kind:8s} {model.files[kind]}  sha256 {model.sha256[kind][:12]}")
    if model.overrides:
        lines.append("Overrides: " + ", ".join(f"{k} = {v}" for k, v in model.overrides.items()))
    return "\n".join(lines)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        if v and isinstance(v[0], dict):
            return "<br>".join(", ".join(f"{k} {_fmt(x)}" for k, x in row.items()) for row in v)
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def model_markdown(model) -> str:
    """Every parameter of every file, with its table's source and assumption (for docs/model.md)."""
    from footwell.model.schema import SPECS

    out = []
    for kind, spec in SPECS.items():
        fname = model.files[kind].split("/")[-1]
        out.append(f"### {kind}: `{fname}`\n")
        out.append("| table | parameter | value | source; assumption |")
        out.append("|---|---|---|---|")
        for table, block in spec.blocks.items():
            node = model.params[kind]
            for part in table.split("."):
                node = node[part]
            note = node.get("source", "")
            if "assumption" in node:
                note += f"; **assumption:** {node['assumption']}"
            first = True
            for key in block.fields:
                if key not in node:
                    continue
                cell = note.replace("|", "/") if first else "〃"
                out.append(f"| `{table}` | `{key}` | {_fmt(node[key])} | {cell} |")
                first = False
        out.append("")
    return "\n".join(out)
