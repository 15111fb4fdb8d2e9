"""Run a scenario file: `footwell simulate SCENARIO.toml --out DIR`.

Writes DIR/summary.json (the reproduction's per-scenario keys, the injury comparison, the
pulse, and provenance: footwell version, seed, solver settings, parameter-file hashes),
DIR/timeseries.csv (the reproduction's columns), force and kinematics figures, and on request
an animation (GIF) and OpenSim .mot/.sto files.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from footwell import __version__
from footwell.errors import FootwellInputError, Problem
from footwell.experiments.braking import BRAKING_SOLVER, BrakingTargets, optimise_gradient, simulate_braking
from footwell.experiments.crash import crash_peaks, crash_solver_from_keys, default_pulse
from footwell.experiments.injury import assess, assess_femur_duration, format_assessment
from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.activation_dynamics import ActivationDynamics, history_from_keys
from footwell.physics.vehicle_pulse import G0, KMH, analytic_pulse
from footwell.simulation import NQ, Scenario, design_state, lce_at_see_slack, simulate

_OPTIMA: dict = {}

#: the femur load-cell outputs whose peaks a scenario's summary reports and flags
FEMUR_SERIES = ("F_femur_r_N", "F_femur_l_N", "F_femur_muscle_r_N")


def _finite(v):
    return float(v) if v is not None and np.isfinite(v) else None


def braking_optimum(model):
    """The static-braking optimum of a model, computed once per process and model."""
    key = (tuple(sorted(model.sha256.items())), tuple(sorted((k, str(v)) for k, v in model.overrides.items())))
    if key not in _OPTIMA:
        from footwell.experiments.reproduce import GRADIENT_START

        _OPTIMA[key] = optimise_gradient(model, BrakingTargets(), start=GRADIENT_START)
    return _OPTIMA[key]


def scenario_occupant(model, sf):
    """The model scaled to the scenario's [occupant] (after its [parameters]), or unchanged."""
    if not sf.occupant:
        return model
    from footwell.model.occupant import occupant_from_keys

    try:
        return occupant_from_keys(model, sf.occupant)
    except FootwellInputError as exc:
        raise FootwellInputError([Problem(str(sf.path), p.message, key=f"occupant.{p.key}" if p.key else "occupant") for p in exc.problems]) from None


def scenario_pulse(model, sf):
    p = sf.pulse
    src = p.get("source", "default")
    if src == "default":
        return default_pulse(model)
    if src == "analytic":
        dv = p.get("delta_v_km_per_h", -1.0)
        peak = p.get("peak_g", -1.0)
        return analytic_pulse(p.get("shape", "half_sine"), p["duration_s"], delta_v_m_per_s=dv * KMH if dv > 0 else None,
                              peak_m_per_s2=peak * G0 if peak > 0 else None, rise_fraction=p.get("rise_fraction", 0.2))
    from footwell.io.pulse_files import read_pulse

    bw = p.get("bias_window_s") or None
    return read_pulse(p["file"], None if p.get("format", "auto") == "auto" else p["format"], channel=p.get("channel") or None,
                      curve=None if p.get("curve", -1) < 0 else p["curve"], vehicle=p.get("vehicle", 1), time_unit=p.get("time_unit", "s"),
                      accel_unit=p.get("accel_unit", "g"), cfc={-1: "auto", 0: None}.get(p.get("cfc", -1), p.get("cfc")),
                      sign=p.get("sign") or None,
                      bias_window_s=tuple(bw) if bw else None)


def build(model, sf):
    """The Scenario object of a scenario file (runs the braking optimisation when needed)."""
    opt = None
    if sf.posture == "braking_optimum" or sf.muscle_mode == "optimised":
        opt = braking_optimum(model)
    if sf.muscle_mode == "optimised":
        acts = dict(opt.activations)
    elif sf.muscle_mode == "given":
        acts = dict(sf.activations)
    else:
        acts = None
    if sf.posture == "braking_optimum":
        x0 = opt.evaluation.end_state.copy()
    elif sf.posture == "braking":
        ba = sf.braking_activations or acts or {}
        ev = simulate_braking(model, np.array([ba.get(m, 0.0) for m in MUSCLE_NAMES]), design_state(model), BrakingTargets(), BRAKING_SOLVER)
        if not ev.ok:
            raise FootwellInputError([Problem(str(sf.path), f"the braking simulation for the initial state failed: {ev.message}", key="initial_state")])
        x0 = ev.end_state.copy()
    else:
        x0 = design_state(model)
    if sf.see_at_slack:
        x0[2 * NQ :] = lce_at_see_slack(model, x0[:NQ])
    pulse = scenario_pulse(model, sf)
    t_imp = model.params["pulse"]["timing"]["impact_time_s"] if sf.impact_time_s is None else sf.impact_time_s
    solver = crash_solver_from_keys(sf.solver)
    if sf.end_time_s <= t_imp:
        raise FootwellInputError([Problem(str(sf.path), f"end_time_s = {sf.end_time_s} must be after the impact at {t_imp} s", key="timing.end_time_s")])
    sc = Scenario(name=sf.name, activations=acts, initial_state=x0, pulse=pulse, impact_time_s=t_imp, end_time_s=sf.end_time_s, solver=solver)
    if acts is not None and sf.excitation is not None:
        sc = replace(sc, excitation=history_from_keys(sf.excitation, sf.excitation_target, sc.activation_vector(), t_imp))
    if acts is not None and sf.dynamics_law != "none":
        sc = replace(sc, activation_dynamics=ActivationDynamics.from_params(model.params, sf.dynamics_law))
    if sf.intrusion.get("source") == "file":
        from footwell.io.pulse_files import read_intrusion
        from footwell.io.scenario_file import intrusion_options

        sc = replace(sc, intrusion=read_intrusion(sf.intrusion["file"], **intrusion_options(sf)))
    return sc, opt


def intrusion_summary(model, sc, result) -> dict | None:
    """What moved and how far: the source (file or the intrusion file's profiles), and the largest
    rearward displacement and rotation of toepan and floorpan over the run; None when off."""
    from footwell.physics.intrusion import intrusion_enabled

    if sc.pulse is None or (sc.intrusion is None and not intrusion_enabled(model.params)):
        return None
    if sc.intrusion is not None:
        d = sc.intrusion.summary()
    else:
        p = model.params["intrusion"]
        d = {"source": "analytic", **{k: {kk: vv for kk, vv in p[k].items() if kk not in ("source", "assumption")} for k in ("toepan", "floorpan")}}
    o = result.outputs
    for k in ("toepan_intrusion_rearward_m", "toepan_rotation_deg", "floorpan_intrusion_rearward_m", "floorpan_rotation_deg"):
        d[f"max_{k}"] = float(np.max(np.abs(o[k]))) if result.t.size else None
    return d


def result_summary(model, sf, sc, result, pulse, opt, wall_s) -> dict:
    from footwell.io.results import timeseries_table

    cp = crash_peaks(result, pulse.crash_phase_duration_s, extra=FEMUR_SERIES)
    d = cp.as_summary(has_muscles=sc.activations is not None)
    table = timeseries_table(result)
    t_imp, t_end = cp.window_s
    mask = (result.t >= t_imp - 1e-12) & (result.t <= t_end + 1e-12)
    peaks_for_injury = {k: cp.peaks[k] for k in ("F_RF_N", "F_AJ_N", "F_AJC_N")}
    if sc.activations is not None:
        peaks_for_injury["F_AT_N"] = cp.peaks["F_AT_N"]
    if mask.any():
        peaks_for_injury["F_foot_r_total_N"] = float(np.max(table["F_foot_r_total_N"][mask]))
    for k in FEMUR_SERIES:
        if k != "F_femur_muscle_r_N" or sc.activations is not None:
            peaks_for_injury[k] = cp.peaks[k]
        d[f"peak_{k[:-2]}_N"] = _finite(cp.peaks[k]) if k in peaks_for_injury else None
        d[f"time_of_peak_{k[:-2]}_s"] = _finite(cp.peak_times[k]) if k in peaks_for_injury else None
    for k in ("F_knee_bolster_r_N", "F_knee_bolster_l_N"):
        d[f"peak_{k[:-2]}_N"] = float(np.max(table[k][mask])) if mask.any() else None
    injuries = assess(peaks_for_injury)
    if mask.any():
        injuries += assess_femur_duration(result.t[mask], {k: result.outputs[k][mask] for k in ("F_femur_r_N", "F_femur_l_N")})
    tf = result.outputs["trunk_forward_m"]
    return {
        "footwell_version": __version__,
        "seed": sf.seed,
        "scenario": {"name": sf.name, "description": sf.description, "file": str(sf.path), "muscles": sf.muscle_mode,
                     "activations": sc.activations,
                     "excitation": None if sf.excitation is None else {**sf.excitation, "target": sf.excitation_target},
                     "activation_dynamics": None if sc.activation_dynamics is None else
                     {"law": sc.activation_dynamics.law, "constants": list(sc.activation_dynamics.constants)},
                     "occupant": None if not sf.occupant else {**sf.occupant, "stature_m": model.params["body"]["body"]["height_m"],
                                                                   "mass_kg": model.params["body"]["body"]["mass_kg"]},
                     "posture": sf.posture, "see_at_slack": sf.see_at_slack, "impact_time_s": sc.impact_time_s,
                     "end_time_s": sc.end_time_s, "knee_bolster": bool(model.params["knee"]["bolster"]["enabled"]),
                     "intrusion": intrusion_summary(model, sc, result),
                     "restraints": restraint_settings(model)},
        "result": {**d, "max_trunk_forward_m": float(np.max(tf[mask])) if mask.any() else None, "failure_time_s": result.failure_time_s,
                   "failure_variable": result.failure_variable, **late_phase_summary(model, result)},
        "injury_assessment": injuries,
        "pulse": pulse.summary(),
        "braking": None if opt is None else {"activations": opt.activations, "forefoot_force_N": opt.evaluation.forefoot_force_N,
                                             "heel_gap_m": opt.evaluation.heel_gap_m, "evaluations": opt.evaluations, "steady": opt.evaluation.steady},
        "solver": result.solver,
        "provenance": model.provenance(),
        "wall_s": wall_s,
    }


def restraint_settings(model) -> dict:
    """The restraint options of a model (restraints file plus overrides), without their citations."""
    return {name: {k: v for k, v in block.items() if k not in ("source", "assumption")} for name, block in model.params["restraints"].items()}


def late_phase_summary(model, result) -> dict:
    """What the restraint options act on after the crash phase: the deepest seat penetration,
    the pelvis point's and the hip's most negative clearance from the seat back (negative:
    behind the seat-back line; the hip behind it means the pelvis has passed through), and the
    HAT centre of mass's rearward travel past its position at the impact (the rebound)."""
    from footwell.experiments.crash import late_phase

    return late_phase(model, result)


def run_scenario_file(model, sf, out_dir, overwrite=False, progress=print, record_timing: bool = True) -> tuple[dict, object]:
    from footwell.io.exports import write_animation, write_opensim
    from footwell.io.figures import kinematics_figure, time_history_figure
    from footwell.io.output import RunDirectory, write_json
    from footwell.io.results import timeseries_file_entry, write_timeseries_csv

    run = RunDirectory(out_dir, overwrite)
    t0 = time.perf_counter()
    if sf.overrides():
        model = model.with_overrides(sf.overrides(), where=f"{sf.path} [parameters] and [restraints]")
    model = scenario_occupant(model, sf)
    progress(f"scenario {sf.name}: preparing (initial posture '{sf.posture}', muscles '{sf.muscle_mode}')")
    sc, opt = build(model, sf)
    for key in ("sign_note", "filter_note"):
        if sc.pulse.meta.get(key):
            progress(f"scenario {sf.name}: pulse {key.split('_')[0]}: {sc.pulse.meta[key]}")
        if sc.intrusion is not None and sc.intrusion.meta.get(key):
            progress(f"scenario {sf.name}: intrusion {key.split('_')[0]}: {sc.intrusion.meta[key]}")
    progress(f"scenario {sf.name}: simulating to {sc.end_time_s} s, impact at {sc.impact_time_s} s")
    result = simulate(model, sc)
    summary = result_summary(model, sf, sc, result, sc.pulse, opt, time.perf_counter() - t0)
    write_timeseries_csv(run.file("timeseries.csv"), result)
    summary["files"] = {"timeseries.csv": timeseries_file_entry(result)}
    if sf.outputs.get("figures", True) and result.t.size > 1:
        rs = {sf.name: result}
        imp = sc.impact_time_s
        time_history_figure(rs, "F_RF_N", "external rearfoot force F_RF (N)", f"{sf.name}: rearfoot force", run.file("fig_rearfoot_force.png"), imp)
        if sc.activations is not None:
            time_history_figure(rs, "F_AT_N", "Achilles tendon force F_AT (N)", f"{sf.name}: Achilles tendon force", run.file("fig_achilles_force.png"), imp)
        time_history_figure(rs, "F_AJ_N", "ankle joint force (N)", f"{sf.name}: F_AJ (solid), F_AJC bone-on-bone (dashed)", run.file("fig_ankle_force.png"),
                            imp, extra_series="F_AJC_N", extra_label="F_AJC")
        times = tuple(t for t in (imp, imp + 0.04, imp + 0.08, imp + 0.12) if t <= result.t[-1])
        kinematics_figure(model, rs, times, run.file("fig_kinematics.png"), names=(sf.name,))
    if sf.outputs.get("opensim"):
        write_opensim(result, str(run.file(sf.name)))
    if sf.outputs.get("animation"):
        progress(f"scenario {sf.name}: animation")
        write_animation(model, result, run.file(f"{sf.name}_animation.gif"), t_from=max(0.0, sc.impact_time_s - 0.02))
    from footwell.io.output import without_timing

    write_json(run.file("summary.json"), summary if record_timing else without_timing(summary))
    if result.success:
        run.complete()
    else:
        run.mark_failed(result.message)
    return summary, result


def print_result(summary: dict) -> None:
    r = summary["result"]
    print(f"\nscenario {summary['scenario']['name']}: {r['status']} ({r['message']})")
    print(f"peaks over the crash phase {r['peak_window_s'][0]:.3f}-{r['peak_window_s'][1]:.3f} s:")
    for k, label in (("F_RF", "rearfoot F_RF"), ("F_AT", "Achilles tendon F_AT"), ("F_AJ", "ankle hinge F_AJ"), ("F_AJC", "ankle bone-on-bone F_AJC"),
                     ("F_femur_r", "femur, right"), ("F_femur_l", "femur, left"), ("F_femur_muscle_r", "femur incl. muscles, right")):
        v = r.get(f"peak_{k}_N")
        if v is not None:
            pre = r.get(f"pre_impact_{k}_N")
            print(f"  {label:26s} {v:9.0f} N at {r[f'time_of_peak_{k}_s']:.4f} s" + (f"   (at impact {pre:.0f} N)" if pre is not None else ""))
    if summary["scenario"].get("knee_bolster"):
        print(f"  {'knee bolster, right/left':26s} {r['peak_F_knee_bolster_r_N']:9.0f} N / {r['peak_F_knee_bolster_l_N']:.0f} N")
    intr = summary["scenario"].get("intrusion")
    if intr:
        print(f"  {'toepan intrusion (' + intr['source'] + ')':26s} {100 * intr['max_toepan_intrusion_rearward_m']:9.1f} cm rearward, "
              f"{intr['max_toepan_rotation_deg']:.1f} deg")
    print(format_assessment(summary["injury_assessment"]))


__all__ = ["run_scenario_file", "build", "braking_optimum", "print_result"]
