"""Scenario files: one TOML file describes one run of `footwell simulate`.

    [scenario]        name, description, seed
    [muscles]         mode = "optimised" (the static-braking optimum, the paper's MN),
                      "given" (activations in [muscles.activations]; key "all" sets all six),
                      "none" (no muscles, the paper's NM)
    [muscles.excitation]  (not in the paper) shape = "constant" (default: the activations above,
                      the paper) | "step" (time_s) | "ramp" (start_s, end_s) | "bracing"
                      (latency_s after the impact, then a rise over rise_s); from the level of
                      [muscles] to [muscles.excitation.target] (muscle = level, or all = level;
                      muscles not named keep their level)
    [muscles.dynamics]    law = "none" (default: activation = excitation) | "gait2d" | "thelen2003"
                      (constants in the muscle parameter file, [activation_dynamics.*])
    [initial_state]   posture = "braking_optimum" | "braking" | "design"; see_at_slack (MX);
                      [initial_state.braking_activations] for posture = "braking"
    [pulse]           source = "default" | "analytic" | "file"; the shape or the file, its
                      format, channel, units, sign, CFC filter class and bias window
    [timing]          impact_time_s, end_time_s
    [solver]          method, pre_impact_method, rtol, atol, atol_velocity, atol_velocity_left_leg, max_step_s, output_interval_s
    [occupant]        (not in the paper) preset = "female_05" | "male_50" | "male_95", or
                      stature_m and mass_kg: the body, muscles and seat scaled to that occupant
                      (footwell.model.occupant), after [parameters] (which describe the 50th male)
    [parameters]      model parameters overridden by name, e.g. "muscles.vasti.fmax_N" = 8000
    [restraints]      the restraint options beyond the paper (all off unless named here):
                      belt_damping, pretensioner, load_limiter, pelvis_back_contact, each either
                      NAME = true | false (on or off with the restraints file's values) or a
                      table [restraints.NAME] with any of that block's keys (a table switches
                      the option on unless it says enabled = false):
                        belt_damping:        damping_ratio (fraction of critical, 0-2)
                        pretensioner:        shoulder_pull_in_m, lap_pull_in_m (0-0.3 m),
                                             fire_after_impact_s (0-1 s), duration_s (0-0.2 s)
                        load_limiter:        shoulder_force_N, lap_limited, lap_force_N (N)
                        pelvis_back_contact: point_xy_m (on the HAT, m)
                      They are the parameters restraints.NAME.KEY (docs/model.md section 9.4)
    [outputs]         figures, animation (GIF), opensim (.mot/.sto)
    [knee_bolster]    enabled (required in the table), gap_m, angle_from_vertical_deg,
                      stiffness_N_per_m, damping_s_per_m, knee_radius_m: the knee-instrument-panel
                      contact, an option beyond the paper (off without this table); each key is a
                      shorthand for a knee-file parameter (KNEE_BOLSTER_KEYS), the file's value
                      where a key is absent
    [intrusion]       source = "analytic" | "file" (required in the table): toepan intrusion, an
                      option beyond the paper (off without this table). analytic: rearward_m,
                      upward_m, rotation_deg, pivot_along_m, onset_after_impact_s, duration_s,
                      shape, shorthands for intrusion-file parameters (INTRUSION_KEYS; the file's
                      value where absent). file: file, format, channel (ISO-MME code or CSV
                      column), curve (EV5), vehicle, time_unit, unit (mm, cm, m, in), sign, cfc.
                      floorpan = true moves the floorpan with the toepan (default false); corner_contact
                      = false leaves the floorpan-toepan junction's corner contact off (default:
                      on with intrusion, contact.corner_contact.enabled, docs/model.md section 5)

Validated like the parameter files: every problem reported at once with file, line, key, value
and what is allowed; unknown names get suggestions. Relative paths are relative to the file.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from footwell.errors import FootwellInputError, Problem, suggest
from footwell.io.cfc_filter import CFC_CLASSES
from footwell.io.pulse_files import FORMATS, INTRUSION_SIGNS, LENGTH_UNITS, SIGNS, TIME_UNITS
from footwell.io.validated_toml import Block, Flag, Num, Spec, Text, Vec, key_lines, read_toml, validate
from footwell.model.occupant import MASS_RANGE_KG, OCCUPANTS, STATURE_RANGE_M
from footwell.model.schema import INTRUSION, KNEE, MUSCLE_NAMES
from footwell.physics.activation_dynamics import LAWS as ACTIVATION_LAWS
from footwell.physics.activation_dynamics import SHAPES as EXCITATION_SHAPES
from footwell.physics.vehicle_pulse import SHAPES
from footwell.simulation import METHODS

OCCUPANT_PRESETS = tuple(OCCUPANTS)

_act = Num("1", 0.0, 1.0)

#: the scenario file's [knee_bolster] keys and the knee-file parameters they set
KNEE_BOLSTER_KEYS = {
    "enabled": "knee.bolster.enabled",
    "gap_m": "knee.bolster.gap_m",
    "angle_from_vertical_deg": "knee.bolster.angle_from_vertical_deg",
    "stiffness_N_per_m": "knee.bolster_contact.stiffness_N_per_m",
    "damping_s_per_m": "knee.bolster_contact.damping_s_per_m",
    "knee_radius_m": "knee.bolster_contact.knee_radius_m",
}


#: the scenario file's [intrusion] keys of an analytic profile and the intrusion-file parameters they set
INTRUSION_KEYS = {k: f"intrusion.toepan.{k}" for k in ("rearward_m", "upward_m", "rotation_deg", "pivot_along_m", "onset_after_impact_s",
                                                       "duration_s", "shape")}
#: the [intrusion] keys of a test-file source
INTRUSION_FILE_KEYS = ("file", "format", "channel", "curve", "vehicle", "time_unit", "unit", "sign", "cfc")
INTRUSION_SOURCES = ("analytic", "file")


def _intrusion_field(key: str):
    """The intrusion file's spec of a toepan parameter, with an "absent" default (the file's value)."""
    spec = INTRUSION.blocks["toepan"].fields[key]
    return replace(spec, default="" if key == "shape" else -1e30)


def _knee_field(name: str):
    """The knee file's spec of a parameter; numbers get the default -1 (not given: the file's value)."""
    _, table, key = name.split(".")
    spec = KNEE.blocks[table].fields[key]
    return spec if key == "enabled" else replace(spec, default=-1.0)


SCENARIO_SPEC = Spec(
    "scenario",
    {
        "scenario": Block({"name": Text(), "description": Text(default=""), "seed": Num("1", 0, 2**31 - 1, integer=True, default=2004)}, cited=False),
        "muscles": Block({"mode": Text(("optimised", "given", "none"))}, cited=False),
        "muscles.activations": Block({**{m: Num("1", 0.0, 1.0, default=0.0) for m in MUSCLE_NAMES}, "all": Num("1", 0.0, 1.0, default=-1.0)},
                                     cited=False, optional=True),
        # not in the paper: a time history of excitation and the dynamics from excitation to activation
        "muscles.excitation": Block({"shape": Text(EXCITATION_SHAPES, default="constant"),
                                     "time_s": Num("s", 0.0, 20.0, default=-1.0),
                                     "start_s": Num("s", 0.0, 20.0, default=-1.0), "end_s": Num("s", 0.0, 20.0, default=-1.0),
                                     "latency_s": Num("s", 0.0, 5.0, default=-1.0), "rise_s": Num("s", 0.0, 5.0, default=-1.0)},
                                    cited=False, optional=True),
        "muscles.excitation.target": Block({**{m: Num("1", 0.0, 1.0, default=-1.0) for m in MUSCLE_NAMES}, "all": Num("1", 0.0, 1.0, default=-1.0)},
                                           cited=False, optional=True),
        "muscles.dynamics": Block({"law": Text(("none",) + ACTIVATION_LAWS, default="none")}, cited=False, optional=True),
        "initial_state": Block({"posture": Text(("braking_optimum", "braking", "design"), default="braking_optimum"),
                                "see_at_slack": Flag(default=False)}, cited=False, optional=True),
        "initial_state.braking_activations": Block({m: Num("1", 0.0, 1.0, default=0.0) for m in MUSCLE_NAMES}, cited=False, optional=True),
        "pulse": Block(
            {
                "source": Text(("default", "analytic", "file"), default="default"),
                "shape": Text(SHAPES, default="half_sine"),
                "delta_v_km_per_h": Num("km/h", 0.0, 300.0, lo_open=True, default=-1.0),
                "peak_g": Num("g", 0.0, 1000.0, lo_open=True, default=-1.0),
                "duration_s": Num("s", 0.0, 1.0, lo_open=True, default=-1.0),
                "rise_fraction": Num("1", 0.0, 0.5, lo_open=True, default=0.2),
                "file": Text(default=""),
                "format": Text(FORMATS + ("auto",), default="auto"),
                "channel": Text(default=""),
                "curve": Num("1", 0, 999, integer=True, default=-1),
                "vehicle": Num("1", 1, 9, integer=True, default=1),
                "time_unit": Text(tuple(TIME_UNITS), default="s"),
                "accel_unit": Text(("g", "m/s2"), default="g"),
                # absent: the sign from the file's metadata (EV5 axis, ISO-MME direction; CSV: SAE assumed)
                "sign": Text(SIGNS, default=""),
                # absent: CFC 60 unless the file says the channel is already filtered; 0: no filter
                "cfc": Num("1", 0, 1000, integer=True, default=-1),
                "bias_window_s": Vec(2, Num("s", -10.0, 10.0), default=()),
            },
            cited=False,
            optional=True,
        ),
        "timing": Block({"impact_time_s": Num("s", 0.0, 10.0, default=-1.0), "end_time_s": Num("s", 0.0, 20.0, lo_open=True, default=0.3)},
                        cited=False, optional=True),
        "solver": Block(
            {
                "method": Text(METHODS, default="bdf"),
                # before the impact; absent ("" inside footwell): the same as method
                "pre_impact_method": Text(METHODS, default=""),
                "rtol": Num("1", 1e-13, 1e-2, default=3e-6),
                "atol": Num("1", 1e-15, 1e-2, default=3e-8),
                "atol_velocity": Num("m/s", 1e-15, 1e-2, default=3e-6),
                # not in the paper: the left leg's hip, knee and ankle velocities alone (absent: atol_velocity)
                "atol_velocity_left_leg": Num("rad/s", 1e-15, 1e-2, default=-1.0),
                "max_step_s": Num("s", 1e-7, 1.0, default=1e-3),
                "output_interval_s": Num("s", 1e-6, 0.1, default=1e-4),
            },
            cited=False,
            optional=True,
        ),
        # not in the paper: an occupant of another size (footwell.model.occupant)
        "occupant": Block({"preset": Text(("",) + OCCUPANT_PRESETS, default=""), "stature_m": Num("m", STATURE_RANGE_M[0], STATURE_RANGE_M[1], default=-1.0),
                           "mass_kg": Num("kg", MASS_RANGE_KG[0], MASS_RANGE_KG[1], default=-1.0)}, cited=False, optional=True),
        "outputs": Block({"figures": Flag(default=True), "animation": Flag(default=False), "opensim": Flag(default=False)}, cited=False, optional=True),
        "knee_bolster": Block({k: _knee_field(v) for k, v in KNEE_BOLSTER_KEYS.items()}, cited=False, optional=True),
        # not in the paper: toepan (and floorpan) intrusion
        "intrusion": Block(
            {
                "source": Text(INTRUSION_SOURCES),
                "floorpan": Flag(default=False),
                # the junction's corner contact (contact.corner_contact), on with intrusion
                "corner_contact": Flag(default=True),
                **{k: _intrusion_field(k) for k in INTRUSION_KEYS},
                "file": Text(default=""),
                "format": Text(FORMATS + ("auto",), default="auto"),
                "channel": Text(default=""),
                "curve": Num("1", 0, 999, integer=True, default=-1),
                "vehicle": Num("1", 1, 9, integer=True, default=1),
                "time_unit": Text(tuple(TIME_UNITS), default="s"),
                "unit": Text(tuple(LENGTH_UNITS), default="mm"),
                # absent: from the file's metadata (EV5 axis, ISO-MME direction; CSV: SAE assumed)
                "sign": Text(INTRUSION_SIGNS, default=""),
                # absent: CFC 60 unless the file says the channel is already filtered; 0: no filter
                "cfc": Num("1", 0, 1000, integer=True, default=-1),
            },
            cited=False,
            optional=True,
        ),
    },
)


@dataclass
class ScenarioFile:
    """A validated scenario file."""

    path: Path
    name: str
    description: str
    seed: int
    muscle_mode: str
    activations: dict | None
    excitation: dict | None
    excitation_target: dict | None
    dynamics_law: str
    posture: str
    see_at_slack: bool
    braking_activations: dict | None
    pulse: dict
    impact_time_s: float | None
    end_time_s: float
    solver: dict
    parameters: dict
    outputs: dict
    occupant: dict | None = None
    text: str = field(repr=False, default="")
    #: the [knee_bolster] table's keys that were given (they are also in ``parameters``, by name)
    knee_bolster: dict = field(default_factory=dict)
    #: the [intrusion] table's keys that were given: source, floorpan, and the analytic profile's
    #: keys (also in ``parameters``, by name) or the file's (``file`` an absolute path)
    intrusion: dict = field(default_factory=dict)
    #: the [restraints] table as parameter overrides by name (restraints.NAME.KEY)
    restraints: dict = field(default_factory=dict)

    def overrides(self) -> dict:
        """Every model parameter this file changes: [parameters] and [restraints]."""
        return {**self.parameters, **self.restraints}


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


#: the timing keys each excitation shape needs
EXCITATION_KEYS = {"constant": (), "step": ("time_s",), "ramp": ("start_s", "end_s"), "bracing": ("latency_s", "rise_s")}


def check_excitation(exc: dict | None, target: dict | None, law: str, has_muscles: bool, where: str, lines: dict, prefix: str,
                     law_key: str, problems: list):
    """Check type-validated excitation keys (shape and timing, ``exc``; levels, ``target``; the
    dynamics ``law``) for consistency; add problems naming ``prefix``.KEY. Returns (shape and
    timing dict or None, target levels or None, law)."""
    if (exc is not None or law != "none") and not has_muscles:
        problems.append(Problem(where, "an excitation history or activation dynamics needs muscles (mode is \"none\")",
                                key=prefix if exc is not None else law_key, line=lines.get(prefix) or lines.get(law_key)))
        return None, None, law
    if exc is None:
        if target:
            problems.append(Problem(where, f"[{prefix}.target] needs a [{prefix}] table with its shape", key=f"{prefix}.target",
                                    line=lines.get(f"{prefix}.target")))
        return None, None, law
    shape = exc.get("shape", "constant")
    timing = {k: v for k, v in exc.items() if k not in ("shape", "target") and v >= 0}
    needed = EXCITATION_KEYS[shape]
    for k in needed:
        if k not in timing:
            problems.append(Problem(where, f"shape = \"{shape}\" needs {k}", key=f"{prefix}.{k}", line=lines.get(prefix)))
    for k in timing:
        if k not in needed:
            allowed = ", ".join(needed) if needed else "none"
            problems.append(Problem(where, f"{k} is not used by shape = \"{shape}\" (its keys: {allowed})", key=f"{prefix}.{k}",
                                    line=lines.get(f"{prefix}.{k}")))
    if shape == "ramp" and "start_s" in timing and "end_s" in timing and timing["end_s"] < timing["start_s"]:
        problems.append(Problem(where, f"end_s = {timing['end_s']} must not be before start_s = {timing['start_s']}", key=f"{prefix}.end_s",
                                line=lines.get(f"{prefix}.end_s")))
    levels = None
    if shape != "constant":
        if not target or all(v < 0 for v in target.values()):
            problems.append(Problem(where, f"shape = \"{shape}\" needs a [{prefix}.target] table (muscle = level, or all = level)",
                                    key=f"{prefix}.target", line=lines.get(prefix)))
        else:
            levels = {m: v for m, v in target.items() if v >= 0}
    elif target and any(v >= 0 for v in target.values()):
        problems.append(Problem(where, "[{prefix}.target] is not used by shape = \"constant\"".format(prefix=prefix), key=f"{prefix}.target",
                                line=lines.get(f"{prefix}.target")))
    return {"shape": shape, **timing}, levels, law


def _excitation(clean: dict, mode: str, path: Path, lines: dict, problems: list):
    mus = clean.get("muscles", {})
    exc = mus.get("excitation")
    target = exc.get("target") if isinstance(exc, dict) else None
    exc = None if exc is None else {k: v for k, v in exc.items() if k != "target"}
    law = mus.get("dynamics", {}).get("law", "none")
    return check_excitation(exc, target, law, mode != "none", str(path), lines, "muscles.excitation", "muscles.dynamics.law", problems)


def restraint_overrides(raw, where: str, lines: dict, table: str = "restraints") -> tuple[dict, list[Problem]]:
    """The parameter overrides (restraints.NAME.KEY = value) of a [restraints] table, and its
    problems (file, line, key, what is allowed). See the module docstring for the form."""
    from footwell.model.schema import RESTRAINTS

    problems: list[Problem] = []
    out: dict = {}
    if not isinstance(raw, dict):
        return out, [Problem(where, f"[{table}] must be a table: NAME = true | false, or [{table}.NAME] tables", key=table, line=lines.get(table))]
    for name, value in raw.items():
        key = f"{table}.{name}"
        line = lines.get(key)
        if name not in RESTRAINTS.blocks:
            problems.append(Problem(where, f"unknown restraint option.{suggest(name, RESTRAINTS.blocks)}", key=key, line=line))
            continue
        fields = RESTRAINTS.blocks[name].fields
        if isinstance(value, bool):
            out[f"restraints.{name}.enabled"] = value
            continue
        if not isinstance(value, dict):
            problems.append(Problem(where, f"{value!r}: must be true or false (the option on or off), or a table of its keys "
                                           f"({', '.join(fields)})", key=key, line=line))
            continue
        out[f"restraints.{name}.enabled"] = True
        for k, v in value.items():
            kk = f"{key}.{k}"
            if k not in fields:
                problems.append(Problem(where, f"unknown key.{suggest(k, fields)}", key=kk, line=lines.get(kk, line)))
                continue
            clean, err = fields[k].check(v)
            if err:
                problems.append(Problem(where, err, key=kk, line=lines.get(kk, line)))
            else:
                out[f"restraints.{name}.{k}"] = clean
    return out, problems


def load_scenario(path: Path | str) -> ScenarioFile:
    path = Path(path)
    data, text = read_toml(path)
    lines = key_lines(text)
    params_raw = data.pop("parameters", {})
    restraints, problems = restraint_overrides(data.pop("restraints", {}), str(path), lines)
    if not isinstance(params_raw, dict):
        problems.append(Problem(str(path), "[parameters] must be a table of NAME = VALUE", line=lines.get("parameters")))
        params_raw = {}
    clean, probs = validate(data, SCENARIO_SPEC, str(path), lines)
    problems.extend(probs)
    params = _flatten(params_raw)
    from footwell.model.model import split_name

    for name in params:
        try:
            split_name(name)
        except FootwellInputError as exc:
            for p in exc.problems:
                problems.append(Problem(str(path), p.message, key=f"parameters.{name}", line=lines.get(f"parameters.{name}") or lines.get("parameters")))
        if name in restraints:
            problems.append(Problem(str(path), f"{name} is set in [parameters] and in [restraints]; set it in one place", key=f"parameters.{name}",
                                    line=lines.get(f"parameters.{name}") or lines.get("parameters")))
    if problems:
        raise FootwellInputError(problems)

    sc = clean["scenario"]
    mus = clean["muscles"]
    mode = mus["mode"]
    acts = None
    table = clean.get("muscles", {}).get("activations")
    if mode == "given":
        if not table:
            problems.append(Problem(str(path), "mode = \"given\" needs a [muscles.activations] table (muscle = activation, or all = level)",
                                    key="muscles.activations", line=lines.get("muscles")))
        else:
            level = table.get("all", -1.0)
            acts = {m: (level if level >= 0 else table.get(m, 0.0)) for m in MUSCLE_NAMES}
    elif table:
        problems.append(Problem(str(path), f"[muscles.activations] is only used with mode = \"given\" (mode is {mode!r})", key="muscles.activations",
                                line=lines.get("muscles.activations")))
    exc, target, law = _excitation(clean, mode, path, lines, problems)
    ini = clean.get("initial_state", {"posture": "braking_optimum", "see_at_slack": False})
    bract = ini.get("braking_activations")
    if bract and ini.get("posture") != "braking":
        problems.append(Problem(str(path), "[initial_state.braking_activations] is only used with posture = \"braking\"", key="initial_state.braking_activations",
                                line=lines.get("initial_state.braking_activations")))
    pulse = clean.get("pulse", {"source": "default"})
    src = pulse.get("source", "default")
    if src == "analytic":
        if pulse.get("duration_s", -1.0) < 0:
            problems.append(Problem(str(path), "an analytic pulse needs duration_s", key="pulse.duration_s", line=lines.get("pulse")))
        if (pulse.get("delta_v_km_per_h", -1.0) < 0) == (pulse.get("peak_g", -1.0) < 0):
            problems.append(Problem(str(path), "give exactly one of delta_v_km_per_h and peak_g", key="pulse", line=lines.get("pulse")))
    if src == "file":
        f = pulse.get("file", "")
        if not f:
            problems.append(Problem(str(path), "source = \"file\" needs file = \"PATH\"", key="pulse.file", line=lines.get("pulse")))
        else:
            fp = (path.parent / f) if not Path(f).is_absolute() else Path(f)
            if not fp.exists():
                problems.append(Problem(str(path), f"pulse file {fp} not found", key="pulse.file", line=lines.get("pulse.file")))
            pulse["file"] = str(fp)
        cfc = pulse.get("cfc", -1)
        if cfc != -1 and cfc not in (0,) + CFC_CLASSES:
            problems.append(Problem(str(path), f"cfc = {cfc} is not a J211 class; allowed: 0 (no filter), {', '.join(map(str, CFC_CLASSES))}",
                                    key="pulse.cfc", line=lines.get("pulse.cfc")))
    kb = clean.get("knee_bolster", {})
    knee = {}
    for key, name in KNEE_BOLSTER_KEYS.items():
        if key not in kb or (key != "enabled" and kb[key] == -1.0):
            continue
        if name in params:
            problems.append(Problem(str(path), f"{name} is set twice: by [knee_bolster] {key} and in [parameters]; keep one",
                                    key=f"knee_bolster.{key}", line=lines.get(f"knee_bolster.{key}")))
            continue
        knee[key] = kb[key]
        params[name] = kb[key]
    intrusion = _intrusion(clean.get("intrusion"), params, path, lines, problems)
    timing = clean.get("timing", {})
    imp = timing.get("impact_time_s", -1.0)
    end = timing.get("end_time_s", 0.3)
    if imp >= 0 and end <= imp:
        problems.append(Problem(str(path), f"end_time_s = {end} must be after impact_time_s = {imp}", key="timing.end_time_s", line=lines.get("timing.end_time_s")))
    occ = clean.get("occupant")
    if occ is not None:
        occ = {k: v for k, v in occ.items() if v not in ("", -1.0)}
        if occ.get("preset") and ("stature_m" in occ or "mass_kg" in occ):
            problems.append(Problem(str(path), "give a preset or stature_m and mass_kg, not both", key="occupant", line=lines.get("occupant")))
        elif not occ.get("preset") and not ("stature_m" in occ and "mass_kg" in occ):
            problems.append(Problem(str(path), f"[occupant] needs preset = one of {', '.join(OCCUPANT_PRESETS)}, or both stature_m and mass_kg",
                                    key="occupant", line=lines.get("occupant")))
    if problems:
        raise FootwellInputError(problems)
    return ScenarioFile(
        path=path, name=sc["name"], description=sc.get("description", ""), seed=int(sc.get("seed", 2004)), muscle_mode=mode, activations=acts, excitation=exc, excitation_target=target, dynamics_law=law,
        posture=ini.get("posture", "braking_optimum"), see_at_slack=bool(ini.get("see_at_slack", False)),
        braking_activations={m: bract.get(m, 0.0) for m in MUSCLE_NAMES} if bract else None,
        pulse=pulse, impact_time_s=None if imp < 0 else imp, end_time_s=end, solver=clean.get("solver", {}), parameters=params,
        outputs=clean.get("outputs", {"figures": True, "animation": False, "opensim": False}), text=text, occupant=occ or None,
        knee_bolster=knee, intrusion=intrusion, restraints=restraints,
    )


def _intrusion(tab: dict | None, params: dict, path: Path, lines: dict, problems: list) -> dict:
    """Check the [intrusion] table; an analytic profile's keys go into ``params`` by name (with
    intrusion.toepan.enabled, and with floorpan = true the floorpan moving with the toepan)."""
    if not tab:
        return {}
    where = str(path)
    src = tab["source"]
    given = {k for k in tab if k in lines_keys(lines, "intrusion")} | {k for k in INTRUSION_KEYS if tab.get(k) not in (-1e30, "", None)}
    out = {"source": src, "floorpan": bool(tab.get("floorpan", False)), "corner_contact": bool(tab.get("corner_contact", True))}
    # intrusion drives the heels into the floorpan-toepan junction, where the segments leave a
    # gap: the corner contact closes it unless the table says corner_contact = false
    if "contact.corner_contact.enabled" not in params:
        params["contact.corner_contact.enabled"] = out["corner_contact"]
    elif "corner_contact" in given:
        problems.append(Problem(where, "contact.corner_contact.enabled is set twice: by [intrusion] corner_contact and in [parameters]; keep one",
                                key="intrusion.corner_contact", line=lines.get("intrusion.corner_contact")))
    else:
        out["corner_contact"] = bool(params["contact.corner_contact.enabled"])
    if src == "analytic":
        for k in sorted(given & set(INTRUSION_FILE_KEYS)):
            problems.append(Problem(where, f"{k} is used by source = \"file\" only (analytic keys: {', '.join(INTRUSION_KEYS)})",
                                    key=f"intrusion.{k}", line=lines.get(f"intrusion.{k}")))
        sets = {"intrusion.toepan.enabled": True}
        if out["floorpan"]:
            sets.update({"intrusion.floorpan.enabled": True, "intrusion.floorpan.with_toepan": True})
        for k, name in INTRUSION_KEYS.items():
            if k in given:
                sets[name] = tab[k]
                out[k] = tab[k]
        for name, value in sets.items():
            if name in params:
                problems.append(Problem(where, f"{name} is set twice: by [intrusion] and in [parameters]; keep one", key="intrusion",
                                        line=lines.get("intrusion")))
            else:
                params[name] = value
        return out
    for k in sorted(given & set(INTRUSION_KEYS)):
        problems.append(Problem(where, f"{k} is used by source = \"analytic\" only (file keys: {', '.join(INTRUSION_FILE_KEYS)})",
                                key=f"intrusion.{k}", line=lines.get(f"intrusion.{k}")))
    f = tab.get("file", "")
    if not f:
        problems.append(Problem(where, "source = \"file\" needs file = \"PATH\"", key="intrusion.file", line=lines.get("intrusion")))
    else:
        fp = (path.parent / f) if not Path(f).is_absolute() else Path(f)
        if not fp.exists():
            problems.append(Problem(where, f"intrusion file {fp} not found", key="intrusion.file", line=lines.get("intrusion.file")))
        f = str(fp)
    cfc = tab.get("cfc", -1)
    if cfc != -1 and cfc not in (0,) + CFC_CLASSES:
        problems.append(Problem(where, f"cfc = {cfc} is not a J211 class; allowed: 0 (no filter), {', '.join(map(str, CFC_CLASSES))}",
                                key="intrusion.cfc", line=lines.get("intrusion.cfc")))
    for name in ("intrusion.toepan.enabled", "intrusion.floorpan.enabled"):
        if params.get(name):
            problems.append(Problem(where, f"{name} = true in [parameters] and source = \"file\": the file's intrusion replaces the "
                                           "analytic profiles; keep one", key="intrusion.source", line=lines.get("intrusion.source")))
    out.update({k: tab[k] for k in INTRUSION_FILE_KEYS if k in tab})
    out["file"] = f
    return out


def lines_keys(lines: dict, table: str) -> set:
    """The keys of ``table`` that appear in the file (by the line map of key_lines)."""
    pre = f"{table}."
    return {k[len(pre):] for k in lines if k.startswith(pre) and "." not in k[len(pre):]}


def intrusion_options(sf: "ScenarioFile") -> dict:
    """The read_intrusion keywords of a scenario file's [intrusion] source = "file"."""
    t = sf.intrusion
    return {"fmt": None if t.get("format", "auto") == "auto" else t["format"], "channel": t.get("channel") or None,
            "curve": None if t.get("curve", -1) < 0 else t["curve"], "vehicle": t.get("vehicle", 1), "time_unit": t.get("time_unit", "s"),
            "unit": t.get("unit", "mm"), "cfc": {-1: "auto", 0: None}.get(t.get("cfc", -1), t.get("cfc")), "sign": t.get("sign") or None,
            "floorpan": bool(t.get("floorpan", False))}


__all__ = ["SCENARIO_SPEC", "KNEE_BOLSTER_KEYS", "INTRUSION_KEYS", "intrusion_options", "ScenarioFile", "load_scenario", "check_excitation", "EXCITATION_KEYS", "restraint_overrides"]
