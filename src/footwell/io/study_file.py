"""Study files: one TOML file describes a study of many crashes (`footwell study`).

    [study]                  name, description
    [base]                   crashes = ["NM", "MN", "MX"] and/or custom crash names
    [base.pulse]             as in a scenario file: source, shape, delta_v_km_per_h | peak_g,
                             duration_s, rise_fraction, file, format, channel, curve, ...
    [base.timing]            impact_time_s, end_time_s, end_after_pulse_s
    [base.solver]            as in a scenario file
    [base.braking]           forefoot_force_N, heel_gap_m (the paper's 400 N and 5 cm)
    [base.parameters]        model parameters by dotted name, e.g. "vehicle.toepan.angle_deg" = 44
    [base.restraints]        the restraint options, as in a scenario file's [restraints]:
                             NAME = true | false or [base.restraints.NAME] tables (they become
                             the parameters restraints.NAME.KEY; factors vary them by that name,
                             e.g. target = "restraints.pretensioner.enabled", values = [false, true])
    [base.intrusion]         (beyond the paper) toepan and floorpan intrusion, as in a scenario
                             file's [intrusion]: source = "analytic" with rearward_m, upward_m,
                             rotation_deg, onset_after_impact_s, duration_s, shape, floorpan
                             (they become the parameters intrusion.toepan.KEY; factors vary them
                             by that name), or source = "file" with file, format, channel, unit,
                             sign, cfc (read once; every sample's crashes use it)
    [base.custom.NAME]       a crash with its own activations: posture ("braking_optimum" or
                             "design"), see_at_slack, and [base.custom.NAME.activations];
                             activations_from = "table" | "braking_optimum" (the MN levels);
                             dynamics = "none" | "gait2d" | "thelen2003" (activation dynamics);
                             [base.custom.NAME.excitation] shape and timing keys as in a scenario
                             file's [muscles.excitation], with its [....excitation.target] levels
    [base.activation_groups] NAME = ["muscle", ...] (built in: all, triceps_surae)
    [factors.NAME]           what the factor changes and how it varies (below)
    [design]                 kind = "grid" | "one_at_a_time" | "monte_carlo" |
                             "latin_hypercube" | "sobol"; samples; seed

A factor has ``target = "NAME"`` (or ``targets = [...]``, changed together) and either
``values = [...]`` or ``distribution = "uniform" | "normal" | "truncated_normal" |
"lognormal" | "choice" | "mixture"`` with its parameters (low, high; mean, sd; median,
sigma_log; values, weights; components). ``mode = "offset"`` adds the drawn value to the base
value, ``"scale"`` multiplies it. Targets:

    kind.table.key            any model parameter, as with --set (body, muscles, passive,
                              contact, vehicle, pulse, knee files; e.g. the knee bolster
                              option: knee.bolster.enabled, knee.bolster.gap_m,
                              knee.bolster_contact.stiffness_N_per_m)
    pulse.KEY                 the base pulse: delta_v_km_per_h, peak_g, duration_s, shape,
                              rise_fraction; pulse.file (a list of test files)
    activation.MUSCLE|GROUP   the activation of a muscle or a group in the custom crashes
    activation.enabled        true or false: whether the custom crashes have muscles at all
    excitation.KEY            a custom crash's excitation timing: time_s, start_s, end_s,
                              latency_s, rise_s; excitation.dynamics (the law, by name);
                              excitation.target.MUSCLE|GROUP|all (the level after)
    occupant.preset           (beyond the paper) the occupant: "female_05", "male_50", "male_95";
    occupant.stature_m        or stature and mass (the body, muscles and seat scaled; the
    occupant.mass_kg          braking optimisation re-run); [base.occupant] sets the base one
    braking.forefoot_force_N  the braking targets (re-optimises braking)
    braking.heel_gap_m

Validated like the scenario files: every problem at once, with file, line, key, value and
what is allowed; unknown names get suggestions.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

from footwell.errors import FootwellInputError, Problem, suggest
from footwell.experiments.design import DESIGNS, DISTRIBUTIONS, MODES, Component, Design, Distribution, Factor, n_runs
from footwell.io.scenario_file import SCENARIO_SPEC, check_excitation
from footwell.io.validated_toml import Block, Flag, Num, Spec, Text, key_lines, read_toml, validate
from footwell.model.occupant import OCCUPANTS
from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.activation_dynamics import LAWS as ACTIVATION_LAWS
from footwell.physics.vehicle_pulse import SHAPES

STANDARD_CRASHES = ("NM", "MN", "MX")
ACTIVATION_GROUPS = {"all": MUSCLE_NAMES, "triceps_surae": ("gastrocnemius", "soleus")}
PULSE_TARGETS = ("delta_v_km_per_h", "peak_g", "duration_s", "shape", "rise_fraction", "file")
BRAKING_TARGETS = ("forefoot_force_N", "heel_gap_m")
#: model parameter tables that no simulation reads (they only draw the body)
DRAWING_ONLY = ("body.outline.",)

_DIST_PARAMS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "sd"),
    "truncated_normal": ("mean", "sd", "low", "high"),
    "lognormal": ("median", "sigma_log"),
    "choice": ("values", "weights"),
}

_BASE_SPEC = Spec(
    "study",
    {
        "study": Block({"name": Text(), "description": Text(default="")}, cited=False),
        "base": Block({"crashes": Text(default="")}, cited=False, optional=True),  # crashes checked by hand (a list)
        "base.pulse": SCENARIO_SPEC.blocks["pulse"],
        "base.timing": Block({"impact_time_s": Num("s", 0.0, 10.0, default=-1.0), "end_time_s": Num("s", 0.0, 20.0, lo_open=True, default=0.3),
                              "end_after_pulse_s": Num("s", 0.0, 5.0, default=-1.0)}, cited=False, optional=True),
        "base.solver": SCENARIO_SPEC.blocks["solver"],
        "base.occupant": SCENARIO_SPEC.blocks["occupant"],
        "base.intrusion": SCENARIO_SPEC.blocks["intrusion"],
        "base.braking": Block({"forefoot_force_N": Num("N", 0.0, 5000.0, lo_open=True, default=400.0),
                               "heel_gap_m": Num("m", 0.0, 0.5, default=0.05)}, cited=False, optional=True),
        "design": Block({"kind": Text(DESIGNS), "samples": Num("1", 1, 10**7, integer=True, default=-1),
                         "seed": Num("1", 0, 2**31 - 1, integer=True, default=2004)}, cited=False),
    },
)

_CUSTOM_FIELDS = {"posture": Text(("braking_optimum", "design"), default="braking_optimum"), "see_at_slack": Flag(default=True),
                  # the levels before any excitation change: the activations table, or the braking optimum's (the paper's MN)
                  "activations_from": Text(("table", "braking_optimum"), default="table"),
                  "dynamics": Text(("none",) + ACTIVATION_LAWS, default="none")}
_EXCITATION_FIELDS = SCENARIO_SPEC.blocks["muscles.excitation"].fields
#: factor targets excitation.KEY: the timing keys, the law, and excitation.target.MUSCLE|GROUP|all
EXCITATION_TARGETS = tuple(k for k in _EXCITATION_FIELDS if k != "shape") + ("dynamics",)


@dataclass(frozen=True)
class CustomCrash:
    """A crash with its own activations (factors ``activation.*`` change them)."""

    name: str
    activations: dict
    posture: str = "braking_optimum"
    see_at_slack: bool = True
    activations_from: str = "table"
    #: shape and timing keys of an excitation history (None: constant), and its target levels
    excitation: dict | None = None
    excitation_target: dict | None = None
    dynamics: str = "none"


@dataclass
class StudyFile:
    """A validated study file."""

    path: Path
    name: str
    description: str
    crashes: tuple
    custom: dict
    activation_groups: dict
    pulse: dict
    timing: dict
    solver: dict
    braking: dict
    parameters: dict
    factors: list
    occupant: dict
    design: Design
    sha256: str
    text: str = field(repr=False, default="")
    #: the [base.intrusion] keys that were given (see _base_intrusion); empty: none
    intrusion: dict = field(default_factory=dict)

    def measured_intrusion(self):
        """The toepan intrusion read from [base.intrusion] source = "file", or None."""
        if self.intrusion.get("source") != "file":
            return None
        from footwell.io.pulse_files import read_intrusion
        from footwell.io.scenario_file import intrusion_options

        return read_intrusion(self.intrusion["file"], **intrusion_options(self))

    @property
    def n_samples(self) -> int:
        return n_runs(self.design, self.factors)

    def with_samples(self, n: int, where: str = "option --samples") -> "StudyFile":
        """The same study with another sample count (--samples N)."""
        problems = _check_sample_count(self.design.kind, n, where, None)
        if problems:
            raise FootwellInputError(problems)
        from dataclasses import replace

        return replace(self, design=Design(self.design.kind, int(n), self.design.seed))

    def with_seed(self, seed: int) -> "StudyFile":
        """The same study with another design seed (--seed S)."""
        from dataclasses import replace

        if not 0 <= int(seed) < 2**31:
            raise FootwellInputError([Problem("option --seed", f"{seed} must be between 0 and 2^31 - 1")])
        return replace(self, design=Design(self.design.kind, self.design.samples, int(seed)))

    def only(self, labels, where: str = "option --only") -> "StudyFile":
        """A one-at-a-time study reduced to the values with these labels (and the baseline)."""
        from dataclasses import replace

        keep = set(labels)
        known = {lab for f in self.factors for lab in (f.labels or ())}
        unknown = sorted(keep - known)
        if unknown:
            raise FootwellInputError([Problem(where, f"unknown variant {u!r}.{suggest(u, known)}") for u in unknown])
        factors = []
        for f in self.factors:
            idx = [i for i, lab in enumerate(f.labels or ()) if lab in keep]
            if idx:
                factors.append(replace(f, values=tuple(f.values[i] for i in idx), labels=tuple(f.labels[i] for i in idx)))
        return replace(self, factors=factors)


def _check_sample_count(kind, n, where, line) -> list[Problem]:
    if kind in ("grid", "one_at_a_time"):
        if n is not None and n != -1:
            return [Problem(where, f"a {kind} design has as many samples as its values give; samples cannot be set", key="design.samples", line=line)]
        return []
    if n is None or n < 1:
        return [Problem(where, f"a {kind} design needs samples = N (N >= 1)", key="design.samples", line=line)]
    if kind == "sobol" and n & (n - 1):
        return [Problem(where, f"samples = {n}: Saltelli's Sobol' design needs a power of 2 base samples (e.g. {1 << max(1, int(n).bit_length() - 1)} "
                               f"or {1 << int(n).bit_length()}); it runs N (factors + 2) samples", key="design.samples", line=line)]
    return []


def load_study(path: Path | str, base_model=None) -> StudyFile:
    """Read and validate a study file. ``base_model`` (default: the shipped model) gives the base
    values of offset and scale factors and checks model-parameter targets."""
    from footwell.model.model import load_model, split_name

    path = Path(path)
    data, text = read_toml(path)
    lines = key_lines(text)
    where = str(path)
    problems: list[Problem] = []
    model = base_model if base_model is not None else load_model()

    base = data.get("base", {}) if isinstance(data.get("base", {}), dict) else {}
    factors_raw = data.pop("factors", {})
    params_raw = base.pop("parameters", {})
    restraints_raw = base.pop("restraints", {})
    custom_raw = base.pop("custom", {})
    groups_raw = base.pop("activation_groups", {})
    crashes_raw = base.pop("crashes", ["NM", "MN", "MX"])
    clean, probs = validate(data, _BASE_SPEC, where, lines)
    problems += probs

    # ---- crashes and custom crashes
    groups = dict(ACTIVATION_GROUPS)
    if not isinstance(groups_raw, dict):
        problems.append(Problem(where, "[base.activation_groups] must be a table of NAME = [muscles]", line=lines.get("base.activation_groups")))
        groups_raw = {}
    for g, members in groups_raw.items():
        if not isinstance(members, list) or not members or not all(isinstance(m, str) and m in MUSCLE_NAMES for m in members):
            problems.append(Problem(where, f"must be a list of muscles ({', '.join(MUSCLE_NAMES)})", key=f"base.activation_groups.{g}",
                                    line=lines.get(f"base.activation_groups.{g}")))
        else:
            groups[g] = tuple(members)
    custom: dict[str, CustomCrash] = {}
    if not isinstance(custom_raw, dict):
        problems.append(Problem(where, "[base.custom.NAME] tables define custom crashes", line=lines.get("base.custom")))
        custom_raw = {}
    for cname, table in custom_raw.items():
        key = f"base.custom.{cname}"
        if not isinstance(table, dict):
            problems.append(Problem(where, "must be a table", key=key, line=lines.get(key)))
            continue
        acts_raw = table.get("activations", {})
        for k in table:
            if k not in _CUSTOM_FIELDS and k not in ("activations", "excitation"):
                problems.append(Problem(where, f"unknown key.{suggest(k, list(_CUSTOM_FIELDS) + ['activations', 'excitation'])}", key=f"{key}.{k}",
                                        line=lines.get(f"{key}.{k}")))
        vals = {}
        for k, spec in _CUSTOM_FIELDS.items():
            v, err = spec.check(table[k]) if k in table else (spec.default, None)
            if err:
                problems.append(Problem(where, err, key=f"{key}.{k}", line=lines.get(f"{key}.{k}")))
            vals[k] = v
        acts = {m: 0.0 for m in MUSCLE_NAMES}
        if not isinstance(acts_raw, dict):
            problems.append(Problem(where, "activations must be a table: muscle or group = level", key=f"{key}.activations", line=lines.get(f"{key}.activations")))
            acts_raw = {}
        for m, level in acts_raw.items():
            v, err = Num("1", 0.0, 1.0).check(level)
            if m not in MUSCLE_NAMES and m not in groups:
                problems.append(Problem(where, f"unknown muscle or group.{suggest(m, list(MUSCLE_NAMES) + list(groups))}", key=f"{key}.activations.{m}",
                                        line=lines.get(f"{key}.activations.{m}")))
            elif err:
                problems.append(Problem(where, err, key=f"{key}.activations.{m}", line=lines.get(f"{key}.activations.{m}")))
            else:
                for mm in (groups[m] if m in groups else (m,)):
                    acts[mm] = v
        exc, target = _custom_excitation(table.get("excitation"), groups, f"{key}.excitation", where, lines, problems)
        exc, target, law = check_excitation(exc, target, vals["dynamics"], True, where, lines, f"{key}.excitation", f"{key}.dynamics", problems)
        if vals["activations_from"] == "braking_optimum" and vals["posture"] != "braking_optimum":
            problems.append(Problem(where, "activations_from = \"braking_optimum\" needs posture = \"braking_optimum\"", key=f"{key}.activations_from",
                                    line=lines.get(f"{key}.activations_from")))
        custom[cname] = CustomCrash(cname, acts, vals["posture"], bool(vals["see_at_slack"]), vals["activations_from"], exc, target, law)
    if isinstance(crashes_raw, str):
        crashes_raw = [crashes_raw]
    crashes = []
    if not isinstance(crashes_raw, list) or not crashes_raw:
        problems.append(Problem(where, "crashes must be a non-empty list of NM, MN, MX or custom crash names", key="base.crashes", line=lines.get("base.crashes")))
    else:
        for c in crashes_raw:
            if c in STANDARD_CRASHES or c in custom:
                crashes.append(c)
            else:
                problems.append(Problem(where, f"unknown crash {c!r}: NM, MN, MX or a [base.custom.NAME] table.{suggest(str(c), list(STANDARD_CRASHES) + list(custom))}",
                                        key="base.crashes", line=lines.get("base.crashes")))
    unused = set(custom) - set(crashes)
    for c in sorted(unused):
        problems.append(Problem(where, f"custom crash {c!r} is defined but not in base.crashes", key=f"base.custom.{c}", line=lines.get(f"base.custom.{c}")))

    # ---- parameters
    if not isinstance(params_raw, dict):
        problems.append(Problem(where, "[base.parameters] must be a table of NAME = VALUE", line=lines.get("base.parameters")))
        params_raw = {}
    from footwell.io.scenario_file import _flatten

    params = _flatten(params_raw)
    for name in params:
        try:
            split_name(name)
        except FootwellInputError as exc:
            for p in exc.problems:
                problems.append(Problem(where, p.message, key=f"base.parameters.{name}", line=lines.get(f"base.parameters.{name}") or lines.get("base.parameters")))
    from footwell.io.scenario_file import restraint_overrides

    restraints, probs = restraint_overrides(restraints_raw, where, lines, table="base.restraints")
    problems += probs
    for name in sorted(set(params) & set(restraints)):
        problems.append(Problem(where, f"{name} is set in [base.parameters] and in [base.restraints]; set it in one place",
                                key=f"base.parameters.{name}", line=lines.get(f"base.parameters.{name}") or lines.get("base.parameters")))
    params.update(restraints)
    intrusion = _base_intrusion(clean.get("base", {}).get("intrusion"), params, path, lines, problems)
    base_model = model
    if params and not problems:
        try:
            base_model = model.with_overrides(params, where=f"{where} [base.parameters]")
        except FootwellInputError as exc:
            problems += exc.problems

    pulse = clean.get("base", {}).get("pulse", {"source": "default"})
    timing = clean.get("base", {}).get("timing", {})
    solver = clean.get("base", {}).get("solver", {})
    braking = clean.get("base", {}).get("braking", {"forefoot_force_N": 400.0, "heel_gap_m": 0.05})
    occupant = {k: v for k, v in clean.get("base", {}).get("occupant", {}).items() if v not in ("", -1.0)}
    if occupant and not occupant.get("preset") and not ("stature_m" in occupant and "mass_kg" in occupant):
        problems.append(Problem(where, f"[base.occupant] needs preset = one of {', '.join(OCCUPANTS)}, or both stature_m and mass_kg", key="base.occupant",
                                line=lines.get("base.occupant")))
    if occupant.get("preset") and ("stature_m" in occupant or "mass_kg" in occupant):
        problems.append(Problem(where, "give a preset or stature_m and mass_kg, not both", key="base.occupant", line=lines.get("base.occupant")))
    if pulse.get("source") == "file":
        f = pulse.get("file", "")
        fp = (path.parent / f) if f and not Path(f).is_absolute() else Path(f)
        if not f:
            problems.append(Problem(where, "source = \"file\" needs file = \"PATH\"", key="base.pulse.file", line=lines.get("base.pulse")))
        elif not fp.exists():
            problems.append(Problem(where, f"pulse file {fp} not found", key="base.pulse.file", line=lines.get("base.pulse.file")))
        pulse["file"] = str(fp)
    if pulse.get("source") == "analytic":
        if pulse.get("duration_s", -1.0) < 0:
            problems.append(Problem(where, "an analytic pulse needs duration_s", key="base.pulse.duration_s", line=lines.get("base.pulse")))
        if (pulse.get("delta_v_km_per_h", -1.0) < 0) == (pulse.get("peak_g", -1.0) < 0):
            problems.append(Problem(where, "give exactly one of delta_v_km_per_h and peak_g", key="base.pulse", line=lines.get("base.pulse")))

    # ---- factors
    ctx = _Context(where, lines, base_model, pulse, braking, crashes, custom, groups, path.parent, occupant)
    factors = []
    if not isinstance(factors_raw, dict):
        problems.append(Problem(where, "[factors.NAME] tables define the factors", line=lines.get("factors")))
        factors_raw = {}
    for fname, table in factors_raw.items():
        f, probs = _factor(fname, table, ctx)
        problems += probs
        if f is not None:
            factors.append(f)
    targets_seen: dict = {}
    for f in factors:
        for t in f.targets:
            if t in targets_seen:
                problems.append(Problem(where, f"target {t!r} is changed by two factors ({targets_seen[t]} and {f.name})", key=f"factors.{f.name}",
                                        line=lines.get(f"factors.{f.name}")))
            targets_seen[t] = f.name

    # ---- design
    dz = clean.get("design", {})
    kind = dz.get("kind", "monte_carlo")
    n = dz.get("samples", -1)
    seed = int(dz.get("seed", 2004))
    if "design" in clean:
        problems += _check_sample_count(kind, None if n == -1 else n, where, lines.get("design.samples"))
        if kind in ("grid", "one_at_a_time"):
            for f in factors:
                if f.values is None:
                    problems.append(Problem(where, f"a {kind} design needs values = [...] for every factor", key=f"factors.{f.name}", line=lines.get(f"factors.{f.name}")))
        if not factors_raw:
            problems.append(Problem(where, "a study needs at least one [factors.NAME] table", line=lines.get("design")))
    if problems:
        raise FootwellInputError(problems)
    sc = clean["study"]
    return StudyFile(path, sc["name"], sc.get("description", ""), tuple(crashes), custom, groups, pulse, timing, solver, braking, params, factors, occupant,
                     Design(kind, None if n == -1 else int(n), seed), hashlib.sha256(text.encode("utf-8")).hexdigest(), text, intrusion)


def _base_intrusion(tab: dict | None, params: dict, path: Path, lines: dict, problems: list) -> dict:
    """[base.intrusion], checked as a scenario file's [intrusion] (io/scenario_file.py): an
    analytic profile's keys go into ``params``; a file source is kept (its path absolute) for
    :meth:`StudyFile.measured_intrusion`. Problems name the study file's keys and lines."""
    from footwell.io.scenario_file import _intrusion

    if not tab:
        return {}
    pre = "base."
    sub_lines = {k[len(pre):]: v for k, v in lines.items() if k.startswith(pre + "intrusion")}
    mine: list[Problem] = []
    out = _intrusion(tab, params, path, sub_lines, mine)
    for p in mine:
        key = pre + p.key if p.key and p.key.startswith("intrusion") else p.key
        problems.append(Problem(p.where, p.message.replace("[intrusion]", "[base.intrusion]"), key=key, line=p.line))
    return out


@dataclass
class _Context:
    where: str
    lines: dict
    model: object
    pulse: dict
    braking: dict
    crashes: list
    custom: dict
    groups: dict
    directory: Path
    occupant: dict = field(default_factory=dict)


def _custom_excitation(raw, groups: dict, prefix: str, where: str, lines: dict, problems: list):
    """Type-check a custom crash's [excitation] table: (shape and timing keys or None, target levels or None)."""
    if raw is None:
        return None, None
    if not isinstance(raw, dict):
        problems.append(Problem(where, "must be a table: shape, its timing keys, and a target table", key=prefix, line=lines.get(prefix)))
        return None, None
    exc = {}
    for k, v in raw.items():
        if k == "target":
            continue
        if k not in _EXCITATION_FIELDS:
            problems.append(Problem(where, f"unknown key.{suggest(k, list(_EXCITATION_FIELDS) + ['target'])}", key=f"{prefix}.{k}",
                                    line=lines.get(f"{prefix}.{k}")))
            continue
        val, err = _EXCITATION_FIELDS[k].check(v)
        if err:
            problems.append(Problem(where, err, key=f"{prefix}.{k}", line=lines.get(f"{prefix}.{k}")))
        else:
            exc[k] = val
    exc.setdefault("shape", "constant")
    target = None
    traw = raw.get("target")
    if traw is not None:
        if not isinstance(traw, dict):
            problems.append(Problem(where, "must be a table: muscle, group or all = level", key=f"{prefix}.target", line=lines.get(f"{prefix}.target")))
        else:
            target = {}
            for m, level in traw.items():
                v, err = Num("1", 0.0, 1.0).check(level)
                if m not in MUSCLE_NAMES and m not in groups:
                    problems.append(Problem(where, f"unknown muscle or group.{suggest(m, list(MUSCLE_NAMES) + list(groups))}", key=f"{prefix}.target.{m}",
                                            line=lines.get(f"{prefix}.target.{m}")))
                elif err:
                    problems.append(Problem(where, err, key=f"{prefix}.target.{m}", line=lines.get(f"{prefix}.target.{m}")))
                else:
                    for mm in (groups[m] if m in groups and m != "all" else (m,)):
                        target[mm] = v
    return exc, target


def target_kind(t: str) -> str:
    """'param', 'pulse', 'activation', 'braking', 'occupant' or 'excitation' (by the name's form)."""
    head = t.split(".", 1)[0]
    if t.count(".") == 1 and head in ("pulse", "activation", "braking", "occupant"):
        return head
    if head == "excitation" and t.count(".") >= 1:
        return "excitation"
    return "param"


def base_value(t: str, ctx: _Context):
    """The base value of a target, for offset and scale factors and the one-at-a-time tables."""
    kind = target_kind(t)
    key = t.split(".", 1)[1]
    if kind == "param":
        return ctx.model.value(t)
    if kind == "braking":
        return ctx.braking[key]
    if kind == "activation":
        if key == "enabled":
            return True
        vals = [c.activations[m] for c in ctx.custom.values() for m in ctx.groups.get(key, (key,))]
        return vals[0] if vals and all(v == vals[0] for v in vals) else None
    if kind == "occupant":
        return ctx.occupant.get(key)
    if kind == "excitation":
        if key == "dynamics":
            vals = [c.dynamics for c in ctx.custom.values()]
        elif key.startswith("target."):
            m = key.split(".", 1)[1]
            vals = [(c.excitation_target or {}).get(mm, (c.excitation_target or {}).get("all")) for c in ctx.custom.values()
                    for mm in ctx.groups.get(m, (m,))]
        else:
            vals = [(c.excitation or {}).get(key) for c in ctx.custom.values()]
        return vals[0] if vals and all(v == vals[0] for v in vals) else None
    p = ctx.pulse
    if p.get("source", "default") == "default":
        d = ctx.model.params["pulse"]["pulse"]
        return {"delta_v_km_per_h": d["delta_v_km_per_h"], "duration_s": d["duration_s"], "shape": d["shape"]}.get(key)
    v = p.get(key)
    return None if isinstance(v, (int, float)) and not isinstance(v, bool) and v < 0 else v


def _check_target(t, ctx: _Context, fkey: str) -> list[str]:
    """Problems with a target name: unknown, or something no crash of this study can change."""
    kind = target_kind(t)
    if not isinstance(t, str) or not t:
        return ["target must be a name, e.g. \"vehicle.toepan.angle_deg\""]
    if kind == "param":
        from footwell.model.model import split_name

        try:
            split_name(t)
        except FootwellInputError as exc:
            hint = " (pulse, activation and braking targets have two parts, e.g. pulse.delta_v_km_per_h)"
            return [p.message + hint for p in exc.problems]
        if t.startswith(DRAWING_ONLY):
            return [f"{t!r} only changes how the body is drawn; no crash depends on it"]
        return []
    key = t.split(".", 1)[1]
    if kind == "pulse":
        if key not in PULSE_TARGETS:
            return [f"unknown pulse target {t!r}.{suggest(key, PULSE_TARGETS)}"]
        if ctx.pulse.get("source") == "file" and key not in ("file", "delta_v_km_per_h"):
            return [f"{t!r}: the base pulse is a test file, whose {key} is not a parameter (a file pulse can be scaled by "
                    "pulse.delta_v_km_per_h, or replaced by pulse.file)"]
        return []
    if kind == "braking":
        if key not in BRAKING_TARGETS:
            return [f"unknown braking target {t!r}.{suggest(key, BRAKING_TARGETS)}"]
        needs = [c for c in ctx.crashes if c in STANDARD_CRASHES or ctx.custom[c].posture == "braking_optimum"]
        if not needs:
            return [f"{t!r}: no crash of this study starts from the braking optimum, so the braking targets change nothing"]
        return []
    if kind == "occupant":
        from footwell.model.occupant import OCCUPANT_KEYS

        return [] if key in OCCUPANT_KEYS else [f"unknown occupant target {t!r}.{suggest(key, OCCUPANT_KEYS)}"]
    if kind == "excitation":
        if key.startswith("target."):
            m = key.split(".", 1)[1]
            if m not in MUSCLE_NAMES and m not in ctx.groups:
                return [f"unknown muscle or group {m!r} in {t!r}.{suggest(m, list(MUSCLE_NAMES) + list(ctx.groups))}"]
        elif key not in EXCITATION_TARGETS:
            return [f"unknown excitation target {t!r}.{suggest(key, list(EXCITATION_TARGETS) + ['target.MUSCLE'])}"]
        if not ctx.custom:
            return [f"{t!r}: only custom crashes ([base.custom.NAME]) have excitation histories"]
        if key != "dynamics" and not any(c.excitation is not None for c in ctx.custom.values()):
            return [f"{t!r}: no custom crash of this study has an [excitation] table to change"]
        return []
    if key not in MUSCLE_NAMES and key not in ctx.groups and key != "enabled":
        return [f"unknown muscle or group {key!r}.{suggest(key, list(MUSCLE_NAMES) + list(ctx.groups) + ['enabled'])}"]
    if not ctx.custom:
        return [f"{t!r}: no crash of this study takes factor activations (NM has none, MN the braking optimum's, MX 1.0); "
                "define a custom crash in [base.custom.NAME] and list it in base.crashes"]
    return []


def _dist(kind, table, key, ctx: _Context, numeric: bool) -> tuple[Distribution | None, list[Problem]]:
    """One distribution from a table's keys; every impossible parameter is a problem."""
    where, lines = ctx.where, ctx.lines
    probs = []
    if kind not in _DIST_PARAMS:
        return None, [Problem(where, f"distribution {kind!r} not allowed.{suggest(str(kind), DISTRIBUTIONS)}", key=f"{key}.distribution",
                              line=lines.get(f"{key}.distribution") or lines.get(key))]
    params = {}
    for k in _DIST_PARAMS[kind]:
        if k == "weights" and k not in table:
            continue
        if k not in table:
            probs.append(Problem(where, f"a {kind} distribution needs {k}", key=f"{key}.{k}", line=lines.get(key)))
            continue
        params[k] = table[k]
    extra = set(table) - set(_DIST_PARAMS[kind]) - {"distribution", "target", "targets", "mode", "components", "labels", "weight", "name", "description"}
    for k in sorted(extra):
        probs.append(Problem(where, f"unknown key for a {kind} distribution.{suggest(k, _DIST_PARAMS[kind])}", key=f"{key}.{k}", line=lines.get(f"{key}.{k}")))
    if probs:
        return None, probs
    line = lines.get(key)
    for k, v in params.items():
        if k in ("values", "weights"):
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            probs.append(Problem(where, f"{v!r} is not a finite number", key=f"{key}.{k}", line=lines.get(f"{key}.{k}", line)))
    if probs:
        return None, probs
    if kind in ("uniform", "truncated_normal") and not params["low"] < params["high"]:
        probs.append(Problem(where, f"low = {params['low']} must be below high = {params['high']}", key=f"{key}.low", line=lines.get(f"{key}.low", line)))
    if kind in ("normal", "truncated_normal") and not params["sd"] > 0:
        probs.append(Problem(where, f"sd = {params['sd']} must be positive (a width)", key=f"{key}.sd", line=lines.get(f"{key}.sd", line)))
    if kind == "lognormal":
        if not params["median"] > 0:
            probs.append(Problem(where, f"median = {params['median']} must be positive", key=f"{key}.median", line=lines.get(f"{key}.median", line)))
        if not params["sigma_log"] > 0:
            probs.append(Problem(where, f"sigma_log = {params['sigma_log']} must be positive (a width)", key=f"{key}.sigma_log", line=lines.get(f"{key}.sigma_log", line)))
    if kind == "choice":
        vals = params["values"]
        if not isinstance(vals, list) or not vals:
            probs.append(Problem(where, "values must be a non-empty list", key=f"{key}.values", line=lines.get(f"{key}.values", line)))
        else:
            w = params.get("weights", [1.0 / len(vals)] * len(vals))
            probs += _check_weights(w, len(vals), f"{key}.weights", lines.get(f"{key}.weights", line), where)
            params["weights"] = [float(x) for x in w] if not probs else w
    if numeric and kind == "choice" and not probs and not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in params["values"]):
        pass  # categorical values are checked against the target by the caller
    return (None if probs else Distribution(kind, params)), probs


def _check_weights(w, n, key, line, where) -> list[Problem]:
    if not isinstance(w, list) or len(w) != n:
        return [Problem(where, f"weights must be a list of {n} numbers, one per value", key=key, line=line)]
    if any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0 for x in w):
        return [Problem(where, f"weights {w} must be non-negative numbers", key=key, line=line)]
    if abs(sum(w) - 1.0) > 1e-9:
        return [Problem(where, f"weights {w} sum to {sum(w):.6g}; they must sum to 1", key=key, line=line)]
    return []


def _check_value(t, v, ctx: _Context) -> str | None:
    """Is v an allowed value of target t (types and ranges; model parameters by their spec)?"""
    kind = target_kind(t)
    key = t.split(".", 1)[1]
    if kind == "pulse":
        if key == "shape":
            return None if v in SHAPES else f"{v!r} is not a pulse shape.{suggest(str(v), SHAPES)}"
        if key == "file":
            fp = (ctx.directory / v) if isinstance(v, str) and not Path(v).is_absolute() else Path(str(v))
            return None if isinstance(v, str) and fp.exists() else f"pulse file {fp} not found"
        spec = SCENARIO_SPEC.blocks["pulse"].fields[key]
        return spec.check(v)[1]
    if kind == "braking":
        return _BASE_SPEC.blocks["base.braking"].fields[key].check(v)[1]
    if kind == "activation":
        if key == "enabled":  # whether the custom crashes have muscles at all
            return None if isinstance(v, bool) else f"{v!r} is not true or false"
        return Num("1", 0.0, 1.0).check(v)[1]
    if kind == "occupant":
        return SCENARIO_SPEC.blocks["occupant"].fields[key].check(v)[1] if key != "preset" or v else f"{v!r} is not a preset"
    if kind == "excitation":
        if key == "dynamics":
            return _CUSTOM_FIELDS["dynamics"].check(v)[1]
        if key.startswith("target."):
            return Num("1", 0.0, 1.0).check(v)[1]
        return _EXCITATION_FIELDS[key].check(v)[1] or (None if v >= 0 else f"{v} must be >= 0")
    from footwell.model.model import split_name
    from footwell.model.schema import SPECS

    k, table, fld = split_name(t)
    return SPECS[k].blocks[table].fields[fld].check(v)[1]


def _factor(fname, table, ctx: _Context) -> tuple[Factor | None, list[Problem]]:
    where, lines = ctx.where, ctx.lines
    key = f"factors.{fname}"
    line = lines.get(key)
    if not isinstance(table, dict):
        return None, [Problem(where, "must be a table", key=key, line=line)]
    probs: list[Problem] = []
    if ("target" in table) == ("targets" in table):
        return None, [Problem(where, "give target = \"NAME\" (or targets = [...], changed together)", key=key, line=line)]
    targets = [table["target"]] if "target" in table else table["targets"]
    if not isinstance(targets, list) or not targets or not all(isinstance(t, str) for t in targets):
        return None, [Problem(where, "targets must be a non-empty list of names", key=f"{key}.targets", line=lines.get(f"{key}.targets", line))]
    for t in targets:
        for msg in _check_target(t, ctx, key):
            probs.append(Problem(where, msg, key=f"{key}.target" + ("s" if "targets" in table else ""), line=lines.get(f"{key}.target", lines.get(f"{key}.targets", line))))
    mode = table.get("mode", "absolute")
    if mode not in MODES:
        probs.append(Problem(where, f"mode {mode!r} not allowed.{suggest(str(mode), MODES)}", key=f"{key}.mode", line=lines.get(f"{key}.mode", line)))
    if probs:
        return None, probs
    base = {t: base_value(t, ctx) for t in targets}
    if mode != "absolute":
        for t in targets:
            if not isinstance(base[t], (int, float)) or isinstance(base[t], bool):
                probs.append(Problem(where, f"mode = {mode!r} needs a numeric base value; {t} has {base[t]!r}", key=f"{key}.mode", line=lines.get(f"{key}.mode", line)))
    has_values = "values" in table and "distribution" not in table
    kind = table.get("distribution")
    if not has_values and kind is None:
        probs.append(Problem(where, "give values = [...] or distribution = \"uniform\" | \"normal\" | \"truncated_normal\" | \"lognormal\" | \"choice\" | \"mixture\"",
                             key=key, line=line))
    if probs:
        return None, probs

    def check_applied(v, t, k):
        if mode == "offset":
            v = base[t] + v
        elif mode == "scale":
            v = base[t] * v
        err = _check_value(t, v, ctx)
        return [] if err is None else [Problem(where, f"{t} = {v!r}: {err}", key=k, line=lines.get(k, line))]

    values = labels = dist = components = None
    if has_values:
        values = table["values"]
        if not isinstance(values, list) or not values:
            return None, [Problem(where, "values must be a non-empty list", key=f"{key}.values", line=lines.get(f"{key}.values", line))]
        for t in targets:
            for v in values:
                probs += check_applied(v, t, f"{key}.values")
        if "labels" in table:
            labels = table["labels"]
            if not isinstance(labels, list) or len(labels) != len(values) or not all(isinstance(x, str) for x in labels):
                probs.append(Problem(where, f"labels must be a list of {len(values)} strings, one per value", key=f"{key}.labels", line=lines.get(f"{key}.labels", line)))
        extra = set(table) - {"target", "targets", "mode", "values", "labels", "description"}
        for k in sorted(extra):
            probs.append(Problem(where, f"unknown key for a factor with values.{suggest(k, ['values', 'labels', 'mode', 'target'])}", key=f"{key}.{k}", line=lines.get(f"{key}.{k}", line)))
        values = tuple(values)
        labels = tuple(labels) if labels else None
    elif kind == "mixture":
        comps = table.get("components")
        if not isinstance(comps, list) or len(comps) < 2:
            return None, [Problem(where, "a mixture needs components = at least two tables ([[factors.NAME.components]]) with a weight each",
                                  key=f"{key}.components", line=line)]
        w = [c.get("weight") if isinstance(c, dict) else None for c in comps]
        probs += _check_weights(w, len(comps), f"{key}.components.weight", line, where)
        components = []
        for i, c in enumerate(comps):
            ckey = f"{key}.components[{i}]"
            if not isinstance(c, dict):
                probs.append(Problem(where, "must be a table", key=ckey, line=line))
                continue
            name = c.get("name", f"component {i + 1}")
            dists = {}
            for t in targets:
                sub = c if len(targets) == 1 else c.get(t)
                if len(targets) > 1 and not isinstance(sub, dict):
                    probs.append(Problem(where, f"each component needs \"{t}\" = {{distribution = ..., ...}} for every target", key=ckey, line=line))
                    continue
                d, p = _dist(sub.get("distribution"), {k: v for k, v in sub.items() if k not in ("weight", "name")}, ckey, ctx, True)
                probs += p
                if d is not None:
                    for v in _probe(d):
                        probs += check_applied(v, t, ckey)
                    dists[t] = d
            for k in c:
                if k not in ("weight", "name", "distribution") and k not in targets and (len(targets) > 1 or k not in _DIST_PARAMS.get(c.get("distribution"), ())):
                    probs.append(Problem(where, f"unknown key {k!r} in a mixture component.{suggest(k, list(targets) + ['weight', 'name'])}", key=ckey, line=line))
            components.append(Component(str(name), float(w[i]) if isinstance(w[i], (int, float)) else 0.0, dists))
        components = tuple(components)
    else:
        dist, p = _dist(kind, table, key, ctx, True)
        probs += p
        if dist is not None:
            for t in targets:
                for v in _probe(dist):
                    probs += check_applied(v, t, key)
    if probs:
        return None, probs
    return Factor(fname, tuple(targets), mode, values, labels, dist, components, base), []


def _probe(d: Distribution) -> list:
    """Values that show whether a distribution can reach outside a target's range: its bounds
    (or far quantiles of unbounded ones) and every choice."""
    p = d.params
    if d.kind == "choice":
        return list(p["values"])
    if d.kind in ("uniform", "truncated_normal"):
        return [p["low"], p["high"]]
    import numpy as np

    return [float(v) for v in d.ppf(np.array([1e-6, 1.0 - 1e-6]))]


__all__ = ["StudyFile", "CustomCrash", "load_study", "target_kind", "STANDARD_CRASHES", "ACTIVATION_GROUPS"]
