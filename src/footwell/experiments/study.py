"""The study engine: many crashes from one study file, on dask.distributed.

`footwell study STUDY.toml --out DIR` draws the design's samples (experiments/design.py) and
runs each one: its braking optimisation, when it needs one, then its crashes. Every batch of
footwell (studies, the paper's uncertainty, the sensitivity table, the stress test and the
activation sweep) goes through :func:`run_study`.

The work is a task graph on dask.distributed: an embedded ``LocalCluster`` (one single-threaded
worker process per core) by default, or any cluster by its scheduler's address.

- **Braking, once per input.** A sample's braking optimisation depends on the body, the
  interior, the muscles and the braking targets; pulses, belts and activations of custom
  crashes do not touch it. The braking-relevant inputs are hashed, and each distinct hash is
  one braking task shared by every sample that has it (persisted in DIR/braking/).
- **Warm starts, deterministically.** Braking problem k (in order of first use) starts from the
  optimum of the nearest earlier problem (its parent), in the braking factors' values
  normalised by their ranges; problem 0 starts cold. When the parent's active muscles do not
  work, it tries those of the parent's own parent and grandparent (its warm chain, solved
  before the parent, so no task waits longer). Parents and chains are fixed by the design
  alone, so the answers do not depend on the number of workers or on which task finished first.
- **Samples.** One task per sample runs its crashes and returns one row per crash. A failed
  sample never stops the study: its rows carry status ``failed`` (the model reported a
  failure, e.g. no braking optimum) or ``error`` (an exception), with the reason.
- **Outputs.** Rows are written in chunks to DIR/parts/ as samples finish, so an interrupted
  study keeps what it finished, and ``resume`` continues it. At the end (or on interruption)
  the chunks are merged into DIR/samples.parquet, sorted by sample and crash: the same study
  file and seed give the same table whatever the number of workers, byte for byte when timing
  is not recorded. summary.json has the counts, statistics and sensitivity indices; figures
  come from io/study_figures.py.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from footwell import __version__
from footwell.errors import FootwellInputError, Problem
from footwell.experiments.design import Sample, draw
from footwell.io.study_file import ACTIVATION_GROUPS, STANDARD_CRASHES, StudyFile, target_kind
from footwell.model.schema import MUSCLE_NAMES

PEAKS = ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N")
#: model parameters that no braking simulation reads (belts, the belt options and penetration
#: limits act only in crashes, the pulse file only defines the default pulse; the pelvis contact
#: is a contact point, so braking is solved again for it)
NOT_BRAKING = ("contact.belts.", "contact.penetration_limits.", "pulse.", "knee.femur_load_cell.", "restraints.belt_damping.",
               "restraints.pretensioner.", "restraints.load_limiter.", "intrusion.")
#: femur load-cell peaks (crash phase) in every study row; flagged with the FMVSS 208 thresholds
FEMUR_PEAKS = ("F_femur_r_N", "F_femur_l_N", "F_femur_muscle_r_N")
STATUS_ORDER = ("success", "failed", "error")
#: SLSQP iterations a warm-started braking optimisation gets before it starts again cold (a warm
#: start that converges takes 3-6)
WARM_MAX_ITER = 20
#: an SLSQP answer from a neighbour's activations whose sum of activations exceeds this factor
#: times the lowest of its warm-start chain, or that stopped at the iteration limit
#: (WARM_MAX_ITER), is checked against a cold start, and the lower sum kept.
#: In the 1000-sample paper study, SLSQP from a neighbour at times stopped at a feasible braking
#: with a hip muscle or the gastrocnemius near full activation, at up to 6 times the effort another run
#: found (docs/reproduction.md section 8); cold starts never did
EFFORT_CHECK_FACTOR = 1.25
#: ancestors of a braking problem (its parent's parent, and so on) whose optima it may try, after
#: its parent's, as active sets (all are solved before the parent, so they add no waiting)
WARM_ANCESTORS = 2


# ---------------------------------------------------------------------------- the base
@dataclass(frozen=True)
class StudyBase:
    """What every task needs: the base model and the study's base settings (picklable)."""

    model: object
    pulse: dict
    timing: dict
    solver: dict
    braking: dict
    crashes: tuple
    custom: dict
    groups: dict
    record_timing: bool = True
    #: the base occupant's keys (preset, or stature_m and mass_kg); empty: the paper's
    occupant: dict = field(default_factory=dict)
    #: a measured toepan intrusion ([base.intrusion] source = "file"; physics/intrusion.py
    #: MeasuredIntrusion) that every crash uses; None: the intrusion parameters' profiles, if on
    intrusion: object = None

    @staticmethod
    def from_file(sf: StudyFile, model, record_timing: bool = True) -> "StudyBase":
        m = model.with_overrides(sf.parameters, where=f"{sf.path} [base.parameters]") if sf.parameters else model
        return StudyBase(m, dict(sf.pulse), dict(sf.timing), dict(sf.solver), dict(sf.braking), tuple(sf.crashes), dict(sf.custom),
                         dict(sf.activation_groups), record_timing, dict(sf.occupant), sf.measured_intrusion())

    def needs_braking(self) -> bool:
        return any(c in STANDARD_CRASHES or self.custom[c].posture == "braking_optimum" for c in self.crashes)


def sample_model(base: StudyBase, params: dict):
    """The base model with a sample's model parameters (``kind.table.key``) and then its
    occupant (``occupant.*``, over [base.occupant]) applied: parameters describe the reference
    occupant, whom the scaling then resizes (footwell.model.occupant)."""
    from footwell.model.occupant import occupant_from_keys

    plain = {t: v for t, v in params.items() if target_kind(t) == "param"}
    occ = {t.split(".", 1)[1]: v for t, v in params.items() if target_kind(t) == "occupant"}
    model = base.model.with_overrides(plain) if plain else base.model
    if base.occupant or occ:
        model = occupant_from_keys(model, base.occupant, occ)
    return model


def braking_inputs(sample: Sample) -> tuple[dict, dict]:
    """The sample's model parameters and occupant keys that braking depends on, and its braking targets."""
    params = {t: v for t, v in sample.targets.items()
              if (target_kind(t) == "param" and not t.startswith(NOT_BRAKING)) or target_kind(t) == "occupant"}
    targets = {t.split(".", 1)[1]: v for t, v in sample.targets.items() if target_kind(t) == "braking"}
    return params, targets


def braking_key(base: StudyBase, params: dict, targets: dict) -> str:
    """A hash of everything a braking optimisation depends on."""
    prov = base.model.provenance()
    doc = {"files": prov["sha256"], "base_overrides": prov["overrides"], "params": params, "targets": {**base.braking, **targets}}
    if base.occupant:
        doc["base_occupant"] = base.occupant
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()[:20]


# ---------------------------------------------------------------------------- worker tasks
@dataclass
class BrakingRecord:
    """One braking optimisation's outcome, as the samples need it (and as DIR/braking/ keeps it)."""

    key: str
    activations: dict
    end_state: list
    forefoot_force_N: float
    heel_gap_m: float
    steady: bool
    success: bool
    message: str
    evaluations: int
    wall_s: float | None
    warm_start_from: str | None

    def to_json(self) -> dict:
        return self.__dict__.copy()


def record_from_optimum(key: str, opt, record_timing: bool = True) -> BrakingRecord:
    """A BrakingRecord of a BrakingOptimum computed elsewhere (the reproduction's)."""
    e = opt.evaluation
    return BrakingRecord(key, {k: float(v) for k, v in opt.activations.items()}, [float(v) for v in e.end_state], float(e.forefoot_force_N),
                         float(e.heel_gap_m), bool(e.steady), bool(opt.success), opt.message, int(opt.evaluations),
                         float(opt.wall_s) if record_timing else None, None)


def known_from_optimum(sf: StudyFile, model, opt) -> dict:
    """{key: record} for a braking optimum already computed on the study's base model with its
    base braking targets (a study that then needs it reuses it instead of solving it again)."""
    key = braking_key(StudyBase.from_file(sf, model), {}, {})
    return {key: record_from_optimum(key, opt)}


def solve_braking(base: StudyBase, params: dict, targets: dict, key: str, warm: "BrakingRecord | None", *ancestors: "BrakingRecord | None") -> BrakingRecord:
    """The braking optimisation of one braking input (one thread), warm-started from a
    neighbouring optimum when ``warm`` is given: first on two active muscles taken from the
    neighbour, or else from its ``ancestors`` (the warm-start chain above it, nearest first;
    braking.optimise_active_set: damped Newton on the two targets, KKT checked), else SLSQP
    from the neighbour's activations; if the warm start does not meet the constraints within
    WARM_MAX_ITER iterations, it starts again from the cold start (every muscle at 10 %), so a
    neighbour can only speed a problem up. If SLSQP from the neighbour meets them at a sum of
    activations above EFFORT_CHECK_FACTOR times the lowest of the warm-start chain, or only at
    its iteration limit, the cold start runs too and the lower sum is kept. The attempts share one cache of simulations, and
    ``evaluations`` counts every distinct simulation run, the failed attempts' included. Never
    raises: a failure is a record."""
    from footwell.experiments.braking import BrakingTargets, optimise_active_set, optimise_gradient
    from footwell.experiments.reproduce import GRADIENT_START

    def effort(activations: dict) -> float:
        return float(sum(activations.values()))

    t0 = time.perf_counter()
    try:
        model = sample_model(base, params)
        bt = BrakingTargets(forefoot_force_N=float({**base.braking, **targets}["forefoot_force_N"]),
                            heel_gap_m=float({**base.braking, **targets}["heel_gap_m"]))
        warm_from = warm.key if warm is not None and warm.success else None
        cache: dict = {}  # simulations of this problem, shared by the attempts
        note = ""
        cold = None  # the cold start, once run
        if warm_from is not None:
            others = tuple(r.activations for r in ancestors if r is not None and r.success)
            why: list = []
            opt = optimise_active_set(model, bt, warm.activations, threads=1, cache=cache, others=others, reasons=why)
            if opt is None:  # no KKT point on two muscles near the neighbours'
                note = "; ".join(why) + "; " if why else ""
                opt = optimise_gradient(model, bt, start=np.array([warm.activations[m] for m in MUSCLE_NAMES]), threads=1, max_iter=WARM_MAX_ITER,
                                        cache=cache)
                lowest = min(effort(r.activations) for r in (warm, *ancestors) if r is not None and r.success)
                costly = effort(opt.activations) > EFFORT_CHECK_FACTOR * lowest
                if opt.success and (costly or not opt.converged):
                    # SLSQP may stop at a feasible but far from minimal braking: a cold start as well
                    cold = optimise_gradient(model, bt, start=GRADIENT_START, threads=1, cache=cache)
                    why_check = (f"more than {EFFORT_CHECK_FACTOR:g} x the warm-start chain's lowest ({lowest:.4f})" if costly
                                 else "at SLSQP's iteration limit")
                    note += f"SLSQP from {warm_from} stopped at effort {effort(opt.activations):.4f}, {why_check}: a cold start too, "
                    if cold.success and effort(cold.activations) < effort(opt.activations):
                        note += f"kept ({effort(cold.activations):.4f}); "
                        opt, warm_from = cold, None
                    else:
                        note += f"not kept ({effort(cold.activations):.4f}, {cold.message}); "
            if not opt.success:  # a neighbour's optimum can lead SLSQP astray: start again from scratch
                note += f"warm start from {warm_from} failed ({opt.message}); "
                warm_from = None
        if warm_from is None and cold is None:
            opt = optimise_gradient(model, bt, start=GRADIENT_START, threads=1, cache=cache)
        evaluations = len(cache)
        e = opt.evaluation
        return BrakingRecord(key, {k: float(v) for k, v in opt.activations.items()}, [float(v) for v in e.end_state], float(e.forefoot_force_N),
                             float(e.heel_gap_m), bool(e.steady), bool(opt.success), note + opt.message, int(evaluations),
                             time.perf_counter() - t0 if base.record_timing else None, warm_from)
    except Exception as exc:  # a sample that cannot be realised is a result, not a crash of the study
        return BrakingRecord(key, {m: math.nan for m in MUSCLE_NAMES}, [], math.nan, math.nan, False, False,
                             f"braking optimisation raised {type(exc).__name__}: {exc}", 0, None, None)


@dataclass
class SampleResult:
    sample_id: int
    rows: list
    braking: BrakingRecord | None
    compute_s: float


_PULSE_FILE_CACHE: dict = {}


def sample_pulse(base: StudyBase, sample: Sample, directory: str = "."):
    """The sample's crash pulse: the base pulse with the sample's pulse targets applied."""
    from footwell.physics.vehicle_pulse import G0, KMH, analytic_pulse

    p = dict(base.pulse)
    over = {t.split(".", 1)[1]: v for t, v in sample.targets.items() if target_kind(t) == "pulse"}
    src = p.get("source", "default")
    if "file" in over:
        src = "file"
        p["file"] = over.pop("file")
        if not Path(p["file"]).is_absolute():
            p["file"] = str(Path(directory) / p["file"])
    if src == "file":
        from footwell.io.pulse_files import read_pulse

        bw = p.get("bias_window_s") or None
        key = (p["file"], json.dumps({k: v for k, v in p.items() if k != "file"}, sort_keys=True, default=repr))
        if key not in _PULSE_FILE_CACHE:
            _PULSE_FILE_CACHE[key] = read_pulse(
                p["file"], None if p.get("format", "auto") == "auto" else p["format"], channel=p.get("channel") or None,
                curve=None if p.get("curve", -1) < 0 else p["curve"], vehicle=p.get("vehicle", 1), time_unit=p.get("time_unit", "s"),
                accel_unit=p.get("accel_unit", "g"), cfc={-1: "auto", 0: None}.get(p.get("cfc", -1), p.get("cfc")), sign=p.get("sign") or None,
                bias_window_s=tuple(bw) if bw else None)
        pulse = _PULSE_FILE_CACHE[key]
        if "delta_v_km_per_h" in over:
            pulse = pulse.scaled_to_delta_v(float(over["delta_v_km_per_h"]) * KMH)
        return pulse
    if src == "default":
        d = base.model.params["pulse"]["pulse"]
        p = {"shape": d["shape"], "delta_v_km_per_h": d["delta_v_km_per_h"], "duration_s": d["duration_s"], "peak_g": -1.0,
             "rise_fraction": p.get("rise_fraction", 0.2)}
    if "delta_v_km_per_h" in over:
        p["peak_g"] = -1.0
    if "peak_g" in over:
        p["delta_v_km_per_h"] = -1.0
    p.update(over)
    dv, peak = p.get("delta_v_km_per_h", -1.0), p.get("peak_g", -1.0)
    return analytic_pulse(p["shape"], float(p["duration_s"]), delta_v_m_per_s=float(dv) * KMH if dv > 0 else None,
                          peak_m_per_s2=float(peak) * G0 if peak > 0 else None, rise_fraction=float(p.get("rise_fraction", 0.2)))


def _crash_solver(base: StudyBase):
    from footwell.experiments.crash import crash_solver_from_keys

    return crash_solver_from_keys(base.solver)


def _custom_excitation(base: StudyBase, name: str, sample: Sample, model, sc):
    """The custom crash's scenario with its excitation history and activation dynamics, after
    the sample's excitation.* targets."""
    from dataclasses import replace

    from footwell.physics.activation_dynamics import ActivationDynamics, history_from_keys

    cc = base.custom[name]
    if sc.activations is None:
        return sc
    exc = dict(cc.excitation) if cc.excitation is not None else None
    target = dict(cc.excitation_target or {})
    law = cc.dynamics
    for t, v in sample.targets.items():
        if target_kind(t) != "excitation":
            continue
        key = t.split(".", 1)[1]
        if key == "dynamics":
            law = str(v)
        elif key.startswith("target."):
            m = key.split(".", 1)[1]
            for mm in (base.groups.get(m, (m,)) if m != "all" else ("all",)):
                target[mm] = float(v)
        elif exc is not None:
            exc[key] = float(v)
    if exc is not None:
        sc = replace(sc, excitation=history_from_keys(exc, target, sc.activation_vector(), sc.impact_time_s))
    if law != "none":
        sc = replace(sc, activation_dynamics=ActivationDynamics.from_params(model.params, law))
    return sc


def _custom_activations(base: StudyBase, name: str, sample: Sample, braking=None) -> dict | None:
    cc = base.custom[name]
    acts = dict(braking.activations) if cc.activations_from == "braking_optimum" and braking is not None else dict(cc.activations)
    enabled = True
    for t, v in sample.targets.items():
        if target_kind(t) != "activation":
            continue
        key = t.split(".", 1)[1]
        if key == "enabled":
            enabled = bool(v)
            continue
        for m in base.groups.get(key, ACTIVATION_GROUPS.get(key, (key,))):
            acts[m] = float(v)
    return acts if enabled else None


def run_sample(base: StudyBase, sample: Sample, braking: BrakingRecord | None, directory: str = ".") -> SampleResult:
    """Every crash of one sample: one row each. Never raises: an exception becomes rows with
    status 'error' and the exception's text."""
    t0 = time.perf_counter()
    try:
        rows = _sample_rows(base, sample, braking, directory)
    except Exception as exc:
        msg = f"{type(exc).__name__}: {exc}".replace("\n", " ")
        if isinstance(exc, FootwellInputError):
            msg = f"input: {exc}".replace("\n", " ")
        rows = [_empty_row(base, sample, c, "error", msg, braking) for c in base.crashes]
    wall = time.perf_counter() - t0
    for r in rows:
        r["wall_s"] = wall / max(len(rows), 1) if base.record_timing else None
    return SampleResult(sample.sample_id, rows, braking, wall)


def _empty_row(base, sample, crash, status, message, braking) -> dict:
    row = {"sample_id": sample.sample_id, "seed": sample.seed, "crash": crash, "label": sample.label, **sample.columns, "status": status,
           "message": message, "notes": ""}
    row.update(_braking_columns(braking))
    return row


def _braking_columns(b: BrakingRecord | None) -> dict:
    if b is None:
        return {"braking_status": "not needed"}
    d = {"braking_status": "success" if b.success else "failed", "braking_message": b.message, "braking_evaluations": b.evaluations,
         "braking_forefoot_force_N": b.forefoot_force_N, "braking_heel_gap_m": b.heel_gap_m, "braking_steady": b.steady,
         "braking_warm_start": b.warm_start_from or "", "braking_key": b.key}
    for m in MUSCLE_NAMES:
        d[f"braking_act_{m}"] = b.activations.get(m, math.nan)
    return d


def _sample_rows(base: StudyBase, sample: Sample, braking: BrakingRecord | None, directory: str) -> list[dict]:
    from footwell.experiments.crash import crash_peaks, crash_scenarios
    from footwell.experiments.injury import assess
    from footwell.io.results import timeseries_table
    from footwell.physics.vehicle_pulse import G0, KMH
    from footwell.simulation import NQ, Scenario, design_state, lce_at_see_slack, simulate

    params = {t: v for t, v in sample.targets.items() if target_kind(t) in ("param", "occupant")}
    model = sample_model(base, params)
    pulse = sample_pulse(base, sample, directory)
    t_imp = base.timing.get("impact_time_s", -1.0)
    t_imp = model.params["pulse"]["timing"]["impact_time_s"] if t_imp is None or t_imp < 0 else float(t_imp)
    after = base.timing.get("end_after_pulse_s", -1.0)
    t_end = t_imp + pulse.crash_phase_duration_s + after if after is not None and after >= 0 else float(base.timing.get("end_time_s", 0.3))
    solver = _crash_solver(base)
    needs_b = any(c in STANDARD_CRASHES or base.custom[c].posture == "braking_optimum" for c in base.crashes)
    if needs_b and (braking is None or not braking.success):
        why = "no braking optimum: " + (braking.message if braking is not None else "not computed")
        return [_empty_row(base, sample, c, "failed", why, braking) for c in base.crashes]
    std = crash_scenarios(model, np.array(braking.end_state), braking.activations, pulse=pulse, impact_time_s=t_imp, end_time_s=t_end,
                          solver=solver) if needs_b and any(c in STANDARD_CRASHES for c in base.crashes) else {}
    pinfo = {"pulse_delta_v_km_per_h": pulse.delta_v_m_per_s / KMH, "pulse_peak_g": pulse.peak_deceleration_m_per_s2 / G0,
             "pulse_duration_s": pulse.crash_phase_duration_s}
    rows = []
    for name in base.crashes:
        if name in std:
            sc = std[name]
        else:
            cc = base.custom[name]
            x0 = np.array(braking.end_state) if cc.posture == "braking_optimum" else design_state(model)
            if cc.see_at_slack:
                x0[2 * NQ :] = lce_at_see_slack(model, x0[:NQ])
            sc = Scenario(name=name, activations=_custom_activations(base, name, sample, braking), initial_state=x0, pulse=pulse,
                          impact_time_s=t_imp, end_time_s=t_end, solver=solver)
            sc = _custom_excitation(base, name, sample, model, sc)
        if base.intrusion is not None:
            sc = replace(sc, intrusion=base.intrusion)
        r = simulate(model, sc)
        cp = crash_peaks(r, pulse.crash_phase_duration_s, extra=FEMUR_PEAKS)
        summ = cp.as_summary(has_muscles=sc.activations is not None)
        row = _empty_row(base, sample, name, r.status, r.message, braking if needs_b else None)
        row["notes"] = " | ".join(r.notes)
        for k in PEAKS:
            s = k[:-2]
            for col in (f"peak_{s}_N", f"time_of_peak_{s}_s", f"pre_impact_{s}_N", f"whole_run_peak_{s}_N"):
                row[col] = summ.get(col)
        t0, t1 = cp.window_s
        mask = (r.t >= t0 - 1e-12) & (r.t <= t1 + 1e-12)
        table = timeseries_table(r) if r.t.size else None
        foot = float(np.max(table["F_foot_r_total_N"][mask])) if table is not None and mask.any() else None
        row["peak_F_foot_r_total_N"] = foot
        tf = r.outputs.get("trunk_forward_m")
        m2 = r.t <= 0.2 + 1e-9
        row["max_trunk_forward_m"] = float(np.max(tf[m2])) if tf is not None and m2.any() else None
        row["finite_outputs"] = bool(all(np.all(np.isfinite(v)) for v in r.outputs.values()) and np.all(np.isfinite(r.x)))
        row.update(pinfo)
        acts = sc.activations
        for m in MUSCLE_NAMES:
            row[f"crash_act_{m}"] = None if acts is None else float(acts.get(m, 0.0))
        for k in ("toepan_intrusion_rearward_m", "toepan_rotation_deg"):
            v = r.outputs.get(k)  # largest toepan intrusion in the crash (0 with the option off)
            row[f"max_{k}"] = float(v[np.argmax(np.abs(v))]) if v is not None and v.size else None
        row["occupant_stature_m"] = float(model.params["body"]["body"]["height_m"])
        row["occupant_mass_kg"] = float(model.params["body"]["body"]["mass_kg"])
        row["crash_excitation"] = "constant" if sc.excitation is None else ("constant" if sc.excitation.is_constant else "history")
        row["crash_dynamics"] = "none" if sc.activation_dynamics is None else sc.activation_dynamics.law
        if sc.excitation is not None and r.t.size:
            for k, m in enumerate(MUSCLE_NAMES):
                row[f"crash_final_excitation_{m}"] = float(sc.excitation.u[-1, k])
        peaks = {k: cp.peaks[k] for k in ("F_RF_N", "F_AJ_N", "F_AJC_N")}
        if acts is not None:
            peaks["F_AT_N"] = cp.peaks["F_AT_N"]
        if foot is not None:
            peaks["F_foot_r_total_N"] = foot
        for k in FEMUR_PEAKS:
            v = cp.peaks[k]
            ok = np.isfinite(v) and (k != "F_femur_muscle_r_N" or acts is not None)
            row[f"peak_{k}"] = float(v) if ok else None
            if ok:
                peaks[k] = float(v)
        for flag in assess(peaks):
            row[f"injury_{flag['key']}"] = flag["verdict"]
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------- the table
FIXED_COLUMNS = (
    [("sample_id", "int64"), ("seed", "int64"), ("crash", "string"), ("label", "string")]
    + [("status", "string"), ("message", "string"), ("notes", "string")]
    + [(f"{p}_{k[:-2]}_{u}", "float64") for k in PEAKS for p, u in (("peak", "N"), ("time_of_peak", "s"), ("pre_impact", "N"), ("whole_run_peak", "N"))]
    + [("peak_F_foot_r_total_N", "float64"), ("max_trunk_forward_m", "float64"), ("finite_outputs", "bool")]
    + [("pulse_delta_v_km_per_h", "float64"), ("pulse_peak_g", "float64"), ("pulse_duration_s", "float64")]
    + [(f"crash_act_{m}", "float64") for m in MUSCLE_NAMES]
    + [("max_toepan_intrusion_rearward_m", "float64"), ("max_toepan_rotation_deg", "float64")]
    + [("occupant_stature_m", "float64"), ("occupant_mass_kg", "float64")]
    + [("crash_excitation", "string"), ("crash_dynamics", "string")] + [(f"crash_final_excitation_{m}", "float64") for m in MUSCLE_NAMES]
    + [("braking_status", "string"), ("braking_message", "string"), ("braking_evaluations", "int64"), ("braking_forefoot_force_N", "float64"),
       ("braking_heel_gap_m", "float64"), ("braking_steady", "bool"), ("braking_warm_start", "string"), ("braking_key", "string")]
    + [(f"braking_act_{m}", "float64") for m in MUSCLE_NAMES]
    + [(f"peak_{k}", "float64") for k in FEMUR_PEAKS]
)


def injury_columns() -> list[tuple[str, str]]:
    from footwell.experiments.injury import THRESHOLDS

    return [(f"injury_{t.key}", "string") for t in THRESHOLDS]


def factor_columns(sf: StudyFile) -> list[tuple[str, str]]:
    """Column names and types of the study's factors (strings for categorical values)."""
    out = []
    for f in sf.factors:
        for t in f.targets:
            vals = list(f.values) if f.values is not None else (
                [v for c in f.components for v in (c.dists[t].params.get("values") or [0.0])] if f.is_mixture
                else (f.dist.params.get("values") or [0.0]))
            if all(isinstance(v, bool) for v in vals):
                typ = "bool"
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals) and target_kind(t) != "pulse" or (
                    target_kind(t) == "pulse" and t.split(".")[1] not in ("shape", "file")):
                typ = "float64"
            else:
                typ = "string"
            out.append((f.column(t), typ))
        if f.is_mixture:
            out.append((f"{f.name}.component", "string"))
    return out


def table_schema(sf: StudyFile):
    import pyarrow as pa

    cols = FIXED_COLUMNS[:4] + factor_columns(sf) + FIXED_COLUMNS[4:] + injury_columns() + [("wall_s", "float64")]
    types = {"int64": pa.int64(), "float64": pa.float64(), "string": pa.string(), "bool": pa.bool_()}
    meta = {"footwell_version": __version__, "study_sha256": sf.sha256, "seed": str(sf.design.seed), "design": sf.design.kind,
            "study_name": sf.name}
    return pa.schema([(n, types[t]) for n, t in cols], metadata={k: str(v) for k, v in meta.items()})


def _normalise_row(row: dict, schema) -> dict:
    out = {}
    for fld in schema:
        v = row.get(fld.name)
        if v is not None and isinstance(v, float) and not math.isfinite(v):
            v = None
        if v is not None and str(fld.type) == "double":
            v = float(v)
        elif v is not None and str(fld.type) == "string":
            v = str(v)
        elif v is not None and str(fld.type) == "bool":
            v = bool(v)
        elif v is not None and str(fld.type) == "int64":
            v = int(v)
        out[fld.name] = v
    return out


def write_part(run_dir: Path, rows: list[dict], schema, index: int) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from footwell.io.output import atomic_write

    table = pa.Table.from_pylist([_normalise_row(r, schema) for r in rows], schema=schema)
    return atomic_write(run_dir / "parts" / f"part-{index:05d}.parquet", lambda p: pq.write_table(table, p))


def read_parts(run_dir: Path, schema):
    """All rows written so far (parts and an earlier merged table), as a pyarrow table."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(p) for p in sorted((run_dir / "parts").glob("part-*.parquet"))]
    tables = [t.select([f.name for f in schema]).cast(schema) for t in tables if set(schema.names) <= set(t.column_names)]
    if not tables:
        return pa.Table.from_pylist([], schema=schema)
    return pa.concat_tables(tables)


def merge_parts(run_dir: Path, schema, crash_order: tuple):
    """samples.parquet: every row so far, sorted by sample and crash, duplicates dropped."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from footwell.io.output import atomic_write

    t = read_parts(run_dir, schema)
    rows = t.to_pylist()
    order = {c: i for i, c in enumerate(crash_order)}
    seen, uniq = set(), []
    for r in sorted(rows, key=lambda r: (r["sample_id"], order.get(r["crash"], 99))):
        k = (r["sample_id"], r["crash"])
        if k not in seen:
            seen.add(k)
            uniq.append(r)
    table = pa.Table.from_pylist(uniq, schema=schema)
    atomic_write(run_dir / "samples.parquet", lambda p: pq.write_table(table, p))
    return table


# ---------------------------------------------------------------------------- the engine
@dataclass
class StudyResult:
    """A finished (or interrupted) study: its table, summary and where they are."""

    path: Path
    table: object  # pyarrow.Table
    summary: dict
    status: str
    message: str
    failures: list = field(default_factory=list)

    @property
    def frame(self):
        return self.table.to_pandas()


def connect(scheduler: str | None = None, workers: int | None = None, timeout_s: float = 5.0):
    """A dask.distributed Client: to the scheduler at ``scheduler`` (checked: a scheduler that
    does not answer is a user error), or to a new embedded LocalCluster of ``workers``
    single-threaded worker processes (default: one per core)."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=f"{timeout_s}s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise FootwellInputError([Problem("option --scheduler", f"no Dask scheduler answers at {scheduler} within {timeout_s:g} s ({type(exc).__name__}: "
                                                                    f"{str(exc).splitlines()[0] if str(exc) else 'no reply'}); start one with 'dask scheduler' "
                                                                    "or leave --scheduler out to use an embedded cluster")]) from None
    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise FootwellInputError([Problem("option --workers", f"{workers} must be at least 1")])
    # ":0": the scheduler's HTTP server on a free port (its default 8787 may be taken by another study)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster


def warm_start_parents(problems: list[tuple[str, dict]], supports: dict) -> list[int | None]:
    """For braking problems in order (key, braking-relevant target values), the index of the
    nearest earlier problem (None for the first). Distance: squared differences of numeric
    values normalised by their ranges, plus 1 for every categorical value that differs. Ties go
    to the earliest. Depends on the design alone."""
    if not problems:
        return []
    names = sorted(supports)
    num = [t for t in names if supports[t] is not None]
    cat = [t for t in names if supports[t] is None]
    X = np.zeros((len(problems), len(num)))
    C = np.zeros((len(problems), len(cat)), dtype=np.int64)
    codes: dict = {}
    for i, (_, v) in enumerate(problems):
        for j, t in enumerate(num):
            lo, hi = supports[t]
            x = v.get(t)
            X[i, j] = (float(x) - lo) / (hi - lo) if isinstance(x, (int, float)) and not isinstance(x, bool) and hi > lo else 0.0
        for j, t in enumerate(cat):
            C[i, j] = codes.setdefault((t, repr(v.get(t))), len(codes))
    parents: list[int | None] = [None]
    for i in range(1, len(problems)):
        d = ((X[:i] - X[i]) ** 2).sum(axis=1) + (C[:i] != C[i]).sum(axis=1)
        parents.append(int(np.argmin(d)))
    return parents


def warm_chain(parents: list, i: int, ancestors: int = WARM_ANCESTORS) -> list[int]:
    """Braking problem i's warm-start parent, then up to ``ancestors`` of the parent's own
    ancestors (its parent, and so on): the optima problem i may start from, nearest first."""
    chain: list[int] = []
    j = parents[i]
    while j is not None and len(chain) < 1 + ancestors:
        chain.append(j)
        j = parents[j]
    return chain


def needed_braking(problems: list, parents: list, wanted: list, known) -> set:
    """The braking problems (keys) to solve: every wanted one not ``known``, and every unknown
    problem of their warm chains (:func:`warm_chain`), and of theirs. So every problem finds
    the optima it may start from, and the same ones whether it runs in a first or a resumed run."""
    index = {k: i for i, (k, _) in enumerate(problems)}
    needed: set = set()
    stack = list(wanted)
    while stack:
        k = stack.pop()
        if k in needed or k in known:
            continue
        needed.add(k)
        stack.extend(problems[j][0] for j in warm_chain(parents, index[k]))
    return needed


@dataclass
class StudyPlan:
    """What a study will compute: its samples, those still to do, and the braking problems with
    their warm-start parents (all fixed by the design, before any task runs)."""

    base: StudyBase
    samples: list
    todo: list
    done_ids: set
    problems: list  # (key, braking-relevant values)
    parents: list
    inputs: dict  # key -> (params, targets)
    key_of: dict  # sample id -> braking key
    records: dict  # braking key -> BrakingRecord already known
    needed: set  # braking keys to compute


def plan_study(sf: StudyFile, model, run_path: Path, resume: bool, known_braking: dict | None, record_timing: bool) -> StudyPlan:
    base = StudyBase.from_file(sf, model, record_timing)
    samples = draw(sf.design, sf.factors)
    done_ids: set = set()
    if resume:
        old = read_parts(run_path, table_schema(sf))
        done_ids = set(old.column("sample_id").to_pylist()) if old.num_rows else set()
    todo = [s for s in samples if s.sample_id not in done_ids]
    records: dict[str, BrakingRecord] = {}
    for p in sorted((run_path / "braking").glob("*.json")):
        d = json.loads(p.read_text())
        records[d["key"]] = BrakingRecord(**d)
    for k, rec in (known_braking or {}).items():
        records.setdefault(k, rec)
    problems: list[tuple[str, dict]] = []
    key_of: dict[int, str] = {}
    index: dict[str, int] = {}
    inputs: dict[str, tuple[dict, dict]] = {}
    if base.needs_braking():
        for smp in samples:
            params, targets = braking_inputs(smp)
            k = braking_key(base, params, targets)
            key_of[smp.sample_id] = k
            if k not in index:
                index[k] = len(problems)
                problems.append((k, {**params, **{f"braking.{t}": v for t, v in targets.items()}}))
                inputs[k] = (params, targets)
    supports = {t: f.support(t) for f in sf.factors for t in f.targets
                if (target_kind(t) == "param" and not t.startswith(NOT_BRAKING)) or target_kind(t) in ("braking", "occupant")}
    parents = warm_start_parents(problems, supports)
    needed = needed_braking(problems, parents, [key_of[smp.sample_id] for smp in todo if smp.sample_id in key_of], records)
    return StudyPlan(base, samples, todo, done_ids, problems, parents, inputs, key_of, records, needed)


#: DIR/study_run.json: what made a study's run directory, checked before it is resumed
RUN_MANIFEST = "study_run.json"


def run_manifest(sf: StudyFile, model) -> dict:
    """What a study run's results depend on besides its samples: the study file, the model's
    files and overrides, and footwell's code (version and the SHA-256 of its sources, which
    cover the solver settings and the engine). A resumed run must match it."""
    from footwell.io.output import package_sha256

    prov = model.provenance()
    return {"footwell_version": __version__, "footwell_sha256": package_sha256(), "study_sha256": sf.sha256,
            "model_sha256": prov["sha256"], "model_overrides": prov["overrides"]}


_MANIFEST_WHAT = {"footwell_version": "footwell version", "footwell_sha256": "footwell code (SHA-256 of its sources)",
                  "study_sha256": "study file (SHA-256)", "model_sha256": "model parameter files (SHA-256)",
                  "model_overrides": "model overrides"}


def check_resumable(out: Path, manifest: dict) -> None:
    """Raise FootwellOutputError unless the run in ``out`` was made by what ``manifest``
    describes (run_manifest): resuming it otherwise would mix the rows and braking optima of two
    study files, models or footwell versions in one table. A directory with no finished rows and
    no manifest starts afresh."""
    from footwell.errors import FootwellOutputError

    path = out / RUN_MANIFEST
    if not path.exists():
        if _earlier_results(out):
            raise FootwellOutputError(
                f"{out}: cannot resume this run: it has results but no {RUN_MANIFEST} (made before footwell recorded "
                f"what made a run, or not by a study), so nothing shows that this study file, model and footwell made them. "
                f"Run it again with --overwrite, or into a new --out directory.")
        return
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise FootwellOutputError(f"{path}: cannot resume: the run's manifest is unreadable ({e}); run again with --overwrite") from None
    diff = [k for k in _MANIFEST_WHAT if old.get(k) != manifest.get(k)]
    if diff:
        what = "; ".join(f"{_MANIFEST_WHAT[k]} {_short(old.get(k))} then, {_short(manifest.get(k))} now" for k in diff)
        raise FootwellOutputError(
            f"{out}: cannot resume: this run was made with a different {', '.join(_MANIFEST_WHAT[k] for k in diff)} ({what}). "
            f"Resuming would mix the results of both in one table. Run it again with --overwrite, or into a new --out directory.")


def _short(v) -> str:
    s = json.dumps(v, sort_keys=True) if not isinstance(v, str) else v
    return s if len(s) <= 16 else s[:12] + "..."


def _earlier_results(run_path: Path) -> list[Path]:
    """An earlier run's results in run_path: its row parts, braking records and merged table."""
    found = list((run_path / "parts").glob("part-*.parquet")) + list((run_path / "braking").glob("*.json"))
    merged = run_path / "samples.parquet"
    if merged.exists():
        found.append(merged)
    return found


def _forget_earlier_run(run_path: Path) -> None:
    """An overwritten study starts afresh: remove an earlier run's row parts, merged table and
    braking records. Kept, they were read back as this run's (samples.parquet keeps the first
    row of each sample and crash, and braking records are reused by key, which does not see the
    code or the solver), so --overwrite used to return the earlier run's results. Only --resume
    continues an earlier run."""
    for p in _earlier_results(run_path):
        p.unlink()


def run_study(sf: StudyFile, out_dir, model=None, *, workers: int | None = None, scheduler: str | None = None, client=None,
              resume: bool = False, overwrite: bool = False, record_timing: bool = True, progress: bool = True,
              known_braking: dict | None = None, figures: bool = True, chunk_rows: int = 200, chunk_seconds: float = 10.0,
              write_summary: bool = True) -> StudyResult:
    """Run a study file's design on dask.distributed and write DIR/samples.parquet,
    summary.json and figures (see the module docstring). ``client``: an existing
    dask.distributed Client (else one is made by :func:`connect` and closed at the end);
    ``known_braking``: braking records already solved in this process (by key), reused."""
    from footwell.io.output import RunDirectory, check_output_directory, write_json
    from footwell.model.model import load_model

    model = load_model() if model is None else model
    out = Path(out_dir)
    check_output_directory(out, overwrite or resume)  # before any work, and before connecting
    manifest = run_manifest(sf, model)
    if resume:
        check_resumable(out, manifest)
    own_client = client is None
    cluster = None
    if own_client:
        client, cluster = connect(scheduler, workers)
    try:
        run = RunDirectory.reopen(out) if resume else RunDirectory(out, overwrite)
        if not resume:
            _forget_earlier_run(run.path)
        write_json(run.path / RUN_MANIFEST, manifest)
        (run.path / "braking").mkdir(exist_ok=True)
        plan = plan_study(sf, model, run.path, resume, known_braking, record_timing)
        n_workers = len(client.scheduler_info().get("workers", {})) or None
        t0 = time.perf_counter()
        failures, compute = _execute(sf, plan, client, run.path, progress, chunk_rows, chunk_seconds)
        wall = time.perf_counter() - t0
    finally:
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()
    schema = table_schema(sf)
    table = merge_parts(run.path, schema, sf.crashes)
    timing = {"wall_s": wall, "samples_per_s": len(plan.todo) / wall if wall > 0 else None, "compute_s": compute, "workers": n_workers,
              "scheduler": scheduler or ("embedded LocalCluster" if own_client else "given client"),
              "busy_fraction": compute / (wall * n_workers) if n_workers and wall > 0 else None} if record_timing else None
    from footwell.experiments.study_report import study_summary

    summary = study_summary(sf, table, plan.samples, plan.records, timing, failures)
    if write_summary:
        write_json(run.path / "summary.json", summary)
    if figures and table.num_rows:
        from footwell.io.study_figures import study_figures

        study_figures(sf, table, summary, run.path)
    run.complete()
    status = "success" if not failures else "completed with failures"
    msg = f"{len(plan.samples)} samples ({len(plan.done_ids)} from an earlier run), {len(failures)} failed rows"
    return StudyResult(run.path, table, summary, status, msg, failures)


def _execute(sf: StudyFile, plan: StudyPlan, client, run_path: Path, progress: bool, chunk_rows: int, chunk_seconds: float):
    """Submit the plan's braking and sample tasks and collect the rows as samples finish,
    writing them in chunks. Returns (failed rows, compute seconds)."""
    from distributed import as_completed

    from footwell.io.output import write_text

    schema = table_schema(sf)
    records = plan.records
    rows_buffer: list[dict] = []
    part_index = len(list((run_path / "parts").glob("part-*.parquet"))) if (run_path / "parts").exists() else 0
    failures: list[dict] = []
    n_failed = 0
    compute = 0.0
    last_write = time.perf_counter()
    bar = None
    try:
        base_f = client.scatter(plan.base, broadcast=True)
        futures_b: dict = {}
        index = {k: i for i, (k, _) in enumerate(plan.problems)}

        def braking_future(k):
            """The braking task of key k, submitted (after its warm chain: parent and ancestors) when first needed."""
            if k in futures_b or k not in plan.needed:
                return futures_b.get(k, records.get(k))
            chain = [braking_future(plan.problems[j][0]) for j in warm_chain(plan.parents, index[k])]  # parent first
            params, targets = plan.inputs[k]
            futures_b[k] = client.submit(solve_braking, base_f, params, targets, k, chain[0] if chain else None, *chain[1:], key=f"braking-{k}",
                                         pure=False)
            return futures_b[k]

        directory = str(sf.path.parent)
        sample_futures = []
        # sample by sample, each after its braking task: dask runs tasks in about the order they were
        # submitted, so samples finish (and are written) all along instead of after every braking
        for smp in plan.todo:
            k = plan.key_of.get(smp.sample_id)
            b = None if k is None else braking_future(k)
            sample_futures.append(client.submit(run_sample, base_f, smp, b, directory, key=f"sample-{sf.sha256[:12]}-{smp.sample_id}", pure=False))
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(plan.todo), desc=f"study {sf.name}", unit="sample", dynamic_ncols=True, smoothing=0.05)
        for fut in as_completed(sample_futures):
            res: SampleResult = fut.result()
            compute += res.compute_s
            if res.braking is not None and res.braking.key not in records:
                records[res.braking.key] = res.braking
                compute += res.braking.wall_s or 0.0
                write_text(run_path / "braking" / f"{res.braking.key}.json", json.dumps(res.braking.to_json(), default=repr))
            rows_buffer.extend(res.rows)
            bad = [r for r in res.rows if r["status"] != "success"]
            if bad:
                n_failed += 1
                failures.extend({"sample_id": r["sample_id"], "crash": r["crash"], "status": r["status"], "message": r["message"]} for r in bad)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=n_failed, refresh=False)
            if len(rows_buffer) >= chunk_rows or time.perf_counter() - last_write > chunk_seconds:
                write_part(run_path, rows_buffer, schema, part_index)
                part_index += 1
                rows_buffer = []
                last_write = time.perf_counter()
    except KeyboardInterrupt:
        if rows_buffer:
            write_part(run_path, rows_buffer, schema, part_index)
            rows_buffer = []
        merge_parts(run_path, schema, sf.crashes)
        raise
    finally:
        if bar is not None:
            bar.close()
    if rows_buffer:
        write_part(run_path, rows_buffer, schema, part_index)
    failures.sort(key=lambda f: (f["sample_id"], sf.crashes.index(f["crash"]) if f["crash"] in sf.crashes else 99))
    return failures, compute


__all__ = ["run_study", "plan_study", "StudyPlan", "run_sample", "solve_braking", "StudyBase", "BrakingRecord", "StudyResult", "connect", "braking_key",
           "warm_start_parents", "warm_chain", "needed_braking", "table_schema", "sample_pulse"]
