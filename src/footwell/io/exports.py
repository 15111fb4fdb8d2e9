"""Exports of a simulation for other tools: OpenSim-style .mot/.sto files and an animation.

OpenSim's storage format: a name line, ``version=1``, ``nRows``, ``nColumns``, ``inDegrees``,
``endheader``, then a tab-separated table whose first column is time. Joint angles go to a
.mot (degrees), forces to a .sto, so the results open in OpenSim's plotter and in the scripts
people already have for it.
"""

from __future__ import annotations

import io

import numpy as np

from footwell.io.output import atomic_write, write_text
from footwell.model.schema import MUSCLE_NAMES

MOT_COLUMNS = ("angle_hat_angle_deg", "angle_hip_r_deg", "angle_knee_r_deg", "angle_ankle_r_deg", "angle_hip_l_deg", "angle_knee_l_deg", "angle_ankle_l_deg")
MOT_NAMES = ("pelvis_tilt", "hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l")
STO_COLUMNS = ("F_RF_N", "F_FF_N", "F_AT_N", "F_AJ_N", "F_AJC_N", "F_lap_belt_N", "F_shoulder_belt_N") + tuple(f"F_{m}_N" for m in MUSCLE_NAMES)


def _storage(name: str, t: np.ndarray, cols: dict, in_degrees: bool) -> str:
    buf = io.StringIO()
    buf.write(f"{name}\nversion=1\nnRows={t.size}\nnColumns={len(cols) + 1}\ninDegrees={'yes' if in_degrees else 'no'}\nendheader\n")
    buf.write("time\t" + "\t".join(cols) + "\n")
    data = np.column_stack([t] + list(cols.values())) if t.size else np.zeros((0, len(cols) + 1))
    np.savetxt(buf, data, delimiter="\t", fmt="%.8g")
    return buf.getvalue()


def write_opensim(result, stem) -> tuple[str, str]:
    """``stem``_kinematics.mot (joint angles, degrees; OpenSim-like names, knee flexion negative
    as in footwell) and ``stem``_forces.sto (N)."""
    o = result.outputs
    mot = _storage(f"{result.scenario} kinematics (footwell)", result.t, {n: o[c] for n, c in zip(MOT_NAMES, MOT_COLUMNS)}, True)
    sto = _storage(f"{result.scenario} forces (footwell)", result.t, {c: o[c] for c in STO_COLUMNS}, False)
    p1, p2 = f"{stem}_kinematics.mot", f"{stem}_forces.sto"
    write_text(p1, mot)
    write_text(p2, sto)
    return p1, p2


def read_storage(path) -> dict:
    """Read back a .mot/.sto (for tests and users)."""
    with open(path, encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    k = lines.index("endheader")
    cols = lines[k + 1].split("\t")
    data = np.loadtxt(lines[k + 2 :], delimiter="\t", ndmin=2)
    return {c: data[:, i] for i, c in enumerate(cols)}


def write_animation(model, result, path, fps: int = 25, slow_motion: float = 20.0, t_from: float | None = None, t_to: float | None = None) -> str:
    """A GIF of the driver in the moving vehicle, ``slow_motion`` times slower than real time."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from footwell.io.figures import draw_driver, plt

    t0 = result.t[0] if t_from is None else t_from
    t1 = result.t[-1] if t_to is None else t_to
    times = np.arange(t0, t1 + 1e-12, 1.0 / (fps * slow_motion))
    idx = [int(np.argmin(np.abs(result.t - t))) for t in times]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))

    def frame(k):
        ax.clear()
        i = idx[k]
        d = result.outputs["vehicle_x_m"][i]
        draw_driver(ax, model, result.x[i], vehicle_dx=d, show_points=False)
        ax.set_xlim(-0.6 + d, 1.35 + d)
        ax.set_ylim(-0.45, 0.95)
        ax.set_xticks([])
        ax.set_yticks([])
        imp = result.impact_time_s
        label = f"{result.scenario}  t = {1000 * result.t[i]:6.1f} ms" + ("" if imp is None else f"  (impact at {1000 * imp:.0f} ms)")
        ax.set_title(label, fontsize=9)

    anim = FuncAnimation(fig, frame, frames=len(idx))
    atomic_write(path, lambda p: anim.save(p, writer=PillowWriter(fps=fps)))
    plt.close(fig)
    return str(path)
