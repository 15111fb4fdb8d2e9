"""Results to files: time-series CSV and summary JSON, written atomically."""

from __future__ import annotations

import io

import numpy as np

from footwell.io.output import write_text
from footwell.model.schema import MUSCLE_NAMES
from footwell.simulation import SimulationResult

#: the columns of every timeseries CSV, in order
TIMESERIES_COLUMNS = (
    ["time_s", "F_RF_N", "F_AT_N", "F_AJ_N", "F_AJC_N", "F_FF_N"]
    + [f"F_{m}_N" for m in MUSCLE_NAMES]
    + ["F_foot_r_total_N", "F_foot_l_total_N", "F_seat_pan_total_N", "F_seat_back_total_N", "F_lap_belt_N", "F_shoulder_belt_N"]
    + [f"angle_{j}_deg" for j in ("hat_angle", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")]
    + ["trunk_forward_m", "heel_gap_r_m", "vehicle_x_m", "vehicle_vx_m_per_s", "vehicle_ax_m_per_s2"]
    + [f"activation_{m}" for m in MUSCLE_NAMES]
    # the knee bolster option (zero forces while it is off) and the femur load cells
    + ["F_femur_r_N", "F_femur_l_N", "F_femur_muscle_r_N", "F_knee_bolster_r_N", "F_knee_bolster_l_N", "knee_gap_r_m", "knee_gap_l_m"]
    # the intrusion option (zeros while it is off): toepan and floorpan motion relative to the car
    + ["toepan_intrusion_rearward_m", "toepan_intrusion_upward_m", "toepan_rotation_deg",
       "floorpan_intrusion_rearward_m", "floorpan_intrusion_upward_m", "floorpan_rotation_deg"]
    # restraint options (issue 13): the pelvis point's clearance from the seat back (m, < 0 behind it)
    + ["pelvis_back_gap_m"]
)


def _resultant(o: dict, regions: tuple[str, ...]) -> np.ndarray:
    fx = sum(o[f"{r}_Fx_N"] for r in regions)
    fy = sum(o[f"{r}_Fy_N"] for r in regions)
    return np.hypot(fx, fy)


def timeseries_table(result: SimulationResult) -> dict[str, np.ndarray]:
    """The CSV columns of a result (contact totals are resultant magnitudes)."""
    o = result.outputs
    derived = {
        "time_s": result.t,
        "F_foot_r_total_N": _resultant(o, ("rearfoot_r", "forefoot_r")),
        "F_foot_l_total_N": _resultant(o, ("rearfoot_l", "forefoot_l")),
        "F_seat_pan_total_N": _resultant(o, ("seat_pan_r", "seat_pan_l")),
        # the seat back's two torso points and, when that option is on, its pelvis point
        "F_seat_back_total_N": _resultant(o, ("seat_back", "seat_back_pelvis")),
        "F_knee_bolster_r_N": _resultant(o, ("knee_r",)),
        "F_knee_bolster_l_N": _resultant(o, ("knee_l",)),
    }
    return {c: np.asarray(derived[c] if c in derived else o[c], float) for c in TIMESERIES_COLUMNS}


def write_timeseries_csv(path, result: SimulationResult) -> None:
    """The time series of a result: one header row (units in the names), then numbers only, so
    plain ``pandas.read_csv`` reads it; its provenance is in the run's summary.json
    (:func:`timeseries_file_entry`)."""
    table = timeseries_table(result)
    data = np.column_stack([table[c] for c in TIMESERIES_COLUMNS]) if result.t.size else np.zeros((0, len(TIMESERIES_COLUMNS)))
    buf = io.StringIO()
    buf.write(",".join(TIMESERIES_COLUMNS) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.9g")
    write_text(path, buf.getvalue())


def timeseries_file_entry(result: SimulationResult) -> dict:
    """What summary.json says about a timeseries CSV: its scenario, rows, columns and status."""
    return {"scenario": result.scenario, "status": result.status, "rows": int(result.t.size), "columns": list(TIMESERIES_COLUMNS),
            "units": "in the column names (s, N, deg, m, m/s, m/s2)", "sample_interval_s": result.solver.get("output_interval_s")}


def read_timeseries_csv(path) -> dict[str, np.ndarray]:
    with open(path, encoding="utf-8") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]  # files of footwell < 0.2 began with comments
    cols = lines[0].strip().split(",")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2) if len(lines) > 1 else np.zeros((0, len(cols)))
    return {c: data[:, i] for i, c in enumerate(cols)}


__all__ = ["TIMESERIES_COLUMNS", "timeseries_table", "write_timeseries_csv", "timeseries_file_entry", "read_timeseries_csv"]
