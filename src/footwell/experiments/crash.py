"""The paper's three crash simulations, all from the MN braking steady state.

"Three models were tested: maximal muscle activation (MX, panic braking), minimal muscle
activation (MN), and no muscles (NM). ... Each model was placed on the vehicle contact surfaces
using initial segment positions and velocities, and muscle contractile element lengths that
existed at the end of the simulation of static braking with minimal muscle activation (MN) with
the exception of MX. It was necessary to set the L_CE at slack length for MX" (Hardin et al.
2004). Vehicle impact at 0.064 s (Fig. 9 caption).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from footwell.model.schema import MUSCLE_NAMES
from footwell.physics.vehicle_pulse import KMH, Pulse, analytic_pulse
from footwell.simulation import NQ, Scenario, SimulationResult, SolverOptions, lce_at_see_slack, simulate

#: the default crash integrator: variable-order BDF/NDF with the analytic Jacobian
#: (numerics/integrators.bdf), also before the impact, restarted at the impact. rtol 3e-6, with
#: atol rtol/100 on positions, angles and CE lengths and rtol on the velocities (m/s, rad/s;
#: looser, since the error test was otherwise held by one velocity crossing zero, which no peak
#: needs). benchmarks/tolerance_scan.py --wide: at 3e-6 no peak of 15 neighbouring cases moves
#: by 1e-3 under 100x tighter tolerances; at 1e-5 (the setting until session 19) five of them
#: did, and two restraint-option cases of tests/integration/test_restraints_convergence.py did
#: once the braking state moved in its last digits (docs/performance.md, sixth round)
CRASH_SOLVER = SolverOptions(method="bdf", pre_impact_method="bdf", rtol=3e-6, atol=3e-8, atol_velocity=3e-6, max_step_s=1e-3,
                             output_interval_s=1e-4)

PEAK_SERIES = ("F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N")


def crash_solver_from_keys(sv: dict) -> SolverOptions:
    """CRASH_SOLVER with a scenario or study file's [solver] keys (footwell.io.scenario_file):
    each key given replaces the default. ``pre_impact_method`` "" (absent) is ``method``;
    ``atol_velocity_left_leg`` -1 (absent) is None, the other velocities' tolerance."""
    method = sv.get("method", CRASH_SOLVER.method)
    left = sv.get("atol_velocity_left_leg", -1.0)
    return SolverOptions(method=method, pre_impact_method=sv.get("pre_impact_method") or method,
                         rtol=sv.get("rtol", CRASH_SOLVER.rtol), atol=sv.get("atol", CRASH_SOLVER.atol),
                         atol_velocity=sv.get("atol_velocity", CRASH_SOLVER.atol_velocity),
                         atol_velocity_left_leg=float(left) if left > 0.0 else CRASH_SOLVER.atol_velocity_left_leg,
                         max_step_s=sv.get("max_step_s", CRASH_SOLVER.max_step_s),
                         output_interval_s=sv.get("output_interval_s", CRASH_SOLVER.output_interval_s))


def default_pulse(model) -> Pulse:
    """The pulse file's reconstruction of NHTSA test 2075."""
    p = model.params["pulse"]["pulse"]
    return analytic_pulse(p["shape"], p["duration_s"], delta_v_m_per_s=p["delta_v_km_per_h"] * KMH)


def crash_scenarios(model, braking_state: np.ndarray, mn_activations: dict, pulse: Pulse | None = None,
                    impact_time_s: float | None = None, end_time_s: float = 0.3,
                    solver: SolverOptions = CRASH_SOLVER) -> dict[str, Scenario]:
    """NM, MN and MX scenarios from the MN braking end state (MX with every SEE at slack)."""
    pulse = default_pulse(model) if pulse is None else pulse
    t_imp = model.params["pulse"]["timing"]["impact_time_s"] if impact_time_s is None else impact_time_s
    x_mn = np.array(braking_state, float)
    x_mx = x_mn.copy()
    x_mx[2 * NQ :] = lce_at_see_slack(model, x_mn[:NQ])
    base = Scenario(pulse=pulse, impact_time_s=t_imp, end_time_s=end_time_s, solver=solver)
    return {
        "NM": replace(base, name="NM", activations=None, initial_state=x_mn),
        "MN": replace(base, name="MN", activations=dict(mn_activations), initial_state=x_mn),
        "MX": replace(base, name="MX", activations={m: 1.0 for m in MUSCLE_NAMES}, initial_state=x_mx),
    }


@dataclass
class CrashPeaks:
    """Peak and pre-impact values of the paper's dependent variables in one crash.

    ``peaks`` are taken over the crash phase, from the impact to the end of the deceleration
    pulse: the paper's peaks "occur very early in the kinematic response" (Results). After the
    pulse the occupant rebounds off the elastic belts (the paper's belts are undamped springs)
    and the model, which has no seat-back contact at the pelvis, is thrown back through the seat
    back; those late forces are reported separately as ``peaks_whole_run``, not compared.
    """

    scenario: str
    peaks: dict
    peak_times: dict
    pre_impact: dict
    status: str
    message: str
    wall_s: float
    window_s: tuple = (0.0, 0.0)
    peaks_whole_run: dict = None
    peak_times_whole_run: dict = None
    notes: list = None

    def as_summary(self, has_muscles: bool) -> dict:
        d = {}
        for key in PEAK_SERIES:
            short = key[:-2]
            na = (key == "F_AT_N" and not has_muscles)
            d[f"peak_{short}_N"] = None if na else _f(self.peaks[key])
            d[f"pre_impact_{short}_N"] = None if na else _f(self.pre_impact[key])
            d[f"time_of_peak_{short}_s"] = None if na else _f(self.peak_times[key])
            d[f"whole_run_peak_{short}_N"] = None if na else _f(self.peaks_whole_run[key])
            d[f"whole_run_time_of_peak_{short}_s"] = None if na else _f(self.peak_times_whole_run[key])
        d["peak_window_s"] = [float(self.window_s[0]), float(self.window_s[1])]
        d["status"] = self.status
        d["message"] = self.message
        d["notes"] = list(self.notes or [])
        d["wall_s"] = self.wall_s
        return d


def _f(v):
    return None if v is None or not np.isfinite(v) else float(v)


def crash_peaks(result: SimulationResult, pulse_duration_s: float, extra: tuple = ()) -> CrashPeaks:
    """Peaks over the crash phase [impact, impact + pulse duration], values at the impact (just
    before the pulse acts), and peaks over the whole run after the impact."""
    t_imp = result.impact_time_s if result.impact_time_s is not None else 0.0
    t_end = t_imp + pulse_duration_s
    peaks, times, pre, whole, whole_t = {}, {}, {}, {}, {}
    for key in PEAK_SERIES + tuple(extra):
        if result.t.size == 0:
            peaks[key] = times[key] = pre[key] = whole[key] = whole_t[key] = float("nan")
            continue
        peaks[key], times[key] = result.peak(key, t_from=t_imp, t_to=t_end)
        whole[key], whole_t[key] = result.peak(key, t_from=t_imp)
        pre[key] = result.value_at(key, t_imp)
    return CrashPeaks(result.scenario, peaks, times, pre, result.status, result.message, result.wall_s, (t_imp, t_end), whole, whole_t,
                      list(result.notes))


#: a pelvis "passes through" the seat back when the hip joint centre is behind the seat-back line
LATE_PHASE_KEYS = ("max_penetration_seat_m", "min_pelvis_back_gap_m", "min_hip_back_gap_m", "pelvis_through_seat_back", "hat_rebound_m")


def seat_back_clearance(model, result: SimulationResult, local_xy=(0.0, 0.0)) -> np.ndarray:
    """Signed distance (m) of a point fixed to the HAT (local coordinates, m; default the hip
    joint centre, the HAT's origin) from the seat-back line at every sample, positive in the
    cabin, measured in the moving car."""
    A = model.arrays
    S = A.surfaces[3]
    u = (S[2:] - S[:2]) / np.hypot(*(S[2:] - S[:2]))
    n = np.array([-u[1], u[0]])
    q = result.x[:, :NQ]
    c, sn = np.cos(q[:, 2]), np.sin(q[:, 2])
    px = q[:, 0] + c * local_xy[0] - sn * local_xy[1] - result.outputs["vehicle_x_m"]
    py = q[:, 1] + sn * local_xy[0] + c * local_xy[1]
    return (px - S[0]) * n[0] + (py - S[1]) * n[1]


def late_phase(model, result: SimulationResult) -> dict:
    """What happens after the impact beyond the paper's peaks (the rebound the paper's undamped
    belts cause): the deepest seat (pan, back, pelvis) penetration; the most negative clearance
    of the pelvis point (restraints.pelvis_back_contact.point_xy_m, whether or not its contact
    is on) and of the hip joint centre from the seat back; whether the pelvis passes through the
    seat back (the hip behind its line); and the HAT centre of mass's rebound, how far it travels
    back (relative to the car) past its position at the impact, after its forward maximum."""
    t_imp = result.impact_time_s if result.impact_time_s is not None else 0.0
    mask = result.t >= t_imp - 1e-12
    if not mask.any():
        return {k: None for k in LATE_PHASE_KEYS}
    hip = seat_back_clearance(model, result)[mask]
    tf = result.outputs["trunk_forward_m"][mask]
    after = tf[int(np.argmax(tf)):]
    return {
        "max_penetration_seat_m": float(np.max(result.outputs["max_penetration_seat_m"][mask])),
        "min_pelvis_back_gap_m": float(np.min(result.outputs["pelvis_back_gap_m"][mask])),
        "min_hip_back_gap_m": float(np.min(hip)),
        "pelvis_through_seat_back": bool(np.min(hip) < 0.0),
        "hat_rebound_m": float(max(0.0, -np.min(after))),
    }


def run_crashes(model, scenarios: dict[str, Scenario]) -> dict[str, SimulationResult]:
    return {name: simulate(model, sc) for name, sc in scenarios.items()}
