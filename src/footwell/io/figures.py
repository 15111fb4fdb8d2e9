"""Figures: the model in the vehicle interior (stick figure) and time histories.

All plotting uses matplotlib's non-interactive Agg backend, so it works on machines with no
screen. Every function draws from the model's parameter arrays and a state vector; nothing
is drawn from hand-entered coordinates.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from footwell.model.assembly import SURFACES  # noqa: E402
from footwell.io.output import save_figure  # noqa: E402
from footwell.physics.skeleton_gait2d import frames_python as frames, point_world_python as point_world  # noqa: E402

SURFACE_COLOR = "0.45"
BODY_COLOR = "0.25"
RIGHT_COLOR = "0.35"
LEFT_COLOR = "0.65"
MUSCLE_COLOR = "tab:red"


def _segment_points(A, x):
    q = np.asarray(x[:9], float)
    theta, _, origin, _ = frames(q, np.zeros(9), A.joint_offset)

    def P(s, lx, ly):
        return np.array(point_world(s, lx, ly, theta, origin))

    return origin, P


def draw_driver(ax, model, x, vehicle_dx: float = 0.0, *, show_points: bool = True, show_muscles: bool = True,
                show_belts: bool = True, body_color: str | None = None, label: str | None = None, alpha: float = 1.0,
                vehicle_dy: float = 0.0):
    """Draw the interior (displaced by ``vehicle_dx`` forward and ``vehicle_dy`` up) and the driver in state ``x``."""
    A = model.arrays
    origin, P = _segment_points(A, x)
    for s in A.surfaces[: SURFACES.index("knee_bolster")]:
        ax.plot([s[0] + vehicle_dx, s[2] + vehicle_dx], [s[1] + vehicle_dy, s[3] + vehicle_dy], "-", color=SURFACE_COLOR, lw=4, solid_capstyle="round", alpha=alpha, zorder=1)
    if model.params["knee"]["bolster"]["enabled"]:  # the bolster face: the knee-centre line moved back by the knee radius
        s = A.surfaces[SURFACES.index("knee_bolster")]
        fx, fy = A.surf_frame[SURFACES.index("knee_bolster"), :2]
        r = model.params["knee"]["bolster_contact"]["knee_radius_m"]
        ox, oy = -r * (-fy), -r * fx
        ax.plot([s[0] + ox + vehicle_dx, s[2] + ox + vehicle_dx], [s[1] + oy + vehicle_dy, s[3] + oy + vehicle_dy], "-", color=SURFACE_COLOR,
                lw=4, solid_capstyle="round", alpha=alpha, zorder=1)
    body = model.params["body"]
    height = body["body"]["height_m"]
    hat_len = body["segments"]["hat"]["length_fraction"] * height
    shoulder = P(0, 0.0, hat_len)
    head_r = body["outline"]["head_radius_fraction"] * height
    head_c = P(0, 0.06, hat_len + head_r * 1.2)  # neck flexed forward, as when seated
    c = body_color or BODY_COLOR
    # torso outline: back and front surfaces of the HAT
    depth = body["outline"]["torso_depth_m"]
    back = np.array([P(0, -0.45 * depth, y) for y in (0.0, hat_len)])
    front = np.array([P(0, 0.55 * depth, y) for y in (0.05, hat_len * 0.95)])
    ax.fill(np.r_[back[:, 0], front[::-1, 0]], np.r_[back[:, 1], front[::-1, 1]], color=c, alpha=0.12 * alpha, lw=0, zorder=2)
    ax.plot([origin[0, 0], shoulder[0]], [origin[0, 1], shoulder[1]], color=c, lw=3, alpha=alpha, zorder=4, label=label)
    ax.add_patch(Circle(head_c, head_r, fill=False, color=c, lw=2, alpha=alpha, zorder=4))
    foot_idx = np.flatnonzero(A.cp_seg == 3)
    hx, hy = A.cp_xy[foot_idx[0]]
    tx, ty = A.cp_xy[foot_idx[-1]]
    for leg, col in ((1, body_color or LEFT_COLOR), (0, body_color or RIGHT_COLOR)):
        b = 1 + 3 * leg
        pts = np.array([origin[b], origin[b + 1], origin[b + 2], P(b + 2, hx, hy), P(b + 2, tx, ty), origin[b + 2]])
        ax.plot(pts[:, 0], pts[:, 1], color=col, lw=3 if leg == 0 else 2.2, alpha=alpha, zorder=5 if leg == 0 else 3, solid_joinstyle="round")
    if show_muscles:
        _draw_muscles(ax, A, P, origin, alpha)
    if show_belts:
        for b in range(2):
            att = P(0, *A.belt_attach[b])
            anc = A.belt_anchor[b] + np.array([vehicle_dx, vehicle_dy])
            ax.plot([anc[0], att[0]], [anc[1], att[1]], "--", color="tab:blue", lw=1.2, alpha=alpha, zorder=3)
            ax.plot(*anc, "s", color="tab:blue", ms=4, alpha=alpha, zorder=3)
    if show_points:
        pts = np.array([P(A.cp_seg[i], *A.cp_xy[i]) for i in range(A.cp_seg.shape[0])])
        rear = np.isin(A.cp_region, (0, 2))
        ax.plot(pts[~rear, 0], pts[~rear, 1], ".", color="k", ms=2.5, alpha=alpha, zorder=6)
        ax.plot(pts[rear, 0], pts[rear, 1], ".", color="tab:orange", ms=3.5, alpha=alpha, zorder=6)
    ax.set_aspect("equal")


def _draw_muscles(ax, A, P, origin, alpha):
    """Schematic muscle lines on the right leg (constant moment arms; drawn for orientation only)."""
    lt = -A.joint_offset[2, 1]
    ls = -A.joint_offset[3, 1]
    lines = [
        (P(0, -0.07, 0.10), P(1, -0.05, -0.10)),  # glutei
        (P(0, -0.06, -0.03), P(2, -0.035, -0.06)),  # hamstrings
        (P(0, 0.05, 0.02), P(2, 0.04, -0.05)),  # rectus femoris
        (P(1, 0.05, -0.30 * lt), P(2, 0.04, -0.04)),  # vasti
        (P(1, -0.04, -0.95 * lt), P(3, -0.055, -0.03)),  # gastrocnemius
        (P(2, -0.03, -0.35 * ls), P(3, -0.055, -0.02)),  # soleus
    ]
    for a, b in lines:
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color=MUSCLE_COLOR, lw=1.3, alpha=0.8 * alpha, zorder=6)


def model_figure(model, x, path, title: str | None = None, annotate: dict | None = None):
    """Save a PNG of the driver in the interior at state x."""
    fig, ax = plt.subplots(figsize=(8.5, 6.2))
    draw_driver(ax, model, x)
    ax.set_xlim(-0.55, 1.45)
    ax.set_ylim(-0.45, 1.0)
    ax.set_xlabel("x, forward in the vehicle (m)")
    ax.set_ylabel("y, up (m)")
    ax.grid(alpha=0.25)
    if title:
        ax.set_title(title, fontsize=10)
    A = model.arrays
    names = ("toepan", "floorpan", "seat pan", "seat back")
    for s, n in zip(A.surfaces, names):
        mx, my = 0.5 * (s[0] + s[2]), 0.5 * (s[1] + s[3])
        ax.annotate(n, (mx, my), textcoords="offset points", xytext=(6, -12), fontsize=8, color=SURFACE_COLOR)
    if annotate:
        txt = "\n".join(f"{k}: {v}" for k, v in annotate.items())
        ax.text(0.99, 0.99, txt, transform=ax.transAxes, ha="right", va="top", fontsize=8, family="monospace",
                bbox=dict(boxstyle="round", fc="white", ec="0.8"))
    ax.plot([], [], "-", color=MUSCLE_COLOR, label="muscles (schematic)")
    ax.plot([], [], "--", color="tab:blue", label="lap and shoulder belt")
    ax.plot([], [], ".", color="tab:orange", label="rearfoot contact points")
    ax.plot([], [], ".", color="k", label="other contact points")
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path


def joint_angles_deg(x) -> dict:
    q = np.degrees(np.asarray(x[2:9], float))
    names = ("hat recline", "right hip flexion", "right knee", "right ankle", "left hip flexion", "left knee", "left ankle")
    return {n: round(float(v), 1) for n, v in zip(names, q)}


def included_angles_deg(x) -> dict:
    """Trunk-thigh, knee and foot-shank included angles (as driving-posture studies report them)."""
    q = np.degrees(np.asarray(x[2:9], float))
    return {
        "trunk-thigh (right)": round(180.0 - q[1], 1),
        "knee (right)": round(180.0 + q[2], 1),
        "foot-shank (right)": round(90.0 - q[3], 1),
        "torso recline from vertical": round(q[0], 1),
    }


__all__ = ["draw_driver", "model_figure", "joint_angles_deg", "included_angles_deg"]


SCENARIO_STYLE = {"NM": dict(color="0.55", ls="-"), "MN": dict(color="tab:blue", ls="-"), "MX": dict(color="tab:red", ls="-")}


def time_history_figure(results: dict, series: str, ylabel: str, title: str, path, impact_time_s: float,
                        paper_peaks: dict | None = None, extra_series: str | None = None, extra_label: str | None = None):
    """One force's time history for several crashes on one axis, impact marked (Figs. 6-8)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    for name, r in results.items():
        if series not in r.outputs or (series == "F_AT_N" and name == "NM"):
            continue
        st = SCENARIO_STYLE.get(name, {})
        ax.plot(r.t, r.outputs[series], lw=1.8, label=name, **st)
        if extra_series:
            ax.plot(r.t, r.outputs[extra_series], lw=1.0, color=st.get("color"), ls="--",
                    label=f"{name} {extra_label}" if extra_label else None)
        if paper_peaks and paper_peaks.get(name) is not None:
            ax.axhline(paper_peaks[name], color=st.get("color"), ls=":", lw=1.0)
    ax.axvline(impact_time_s, color="k", lw=1.0, ls="--")
    ax.annotate("vehicle impact", (impact_time_s, 1.0), xycoords=("data", "axes fraction"), xytext=(4, -14),
                textcoords="offset points", fontsize=8)
    if paper_peaks:
        ax.plot([], [], "k:", lw=1.0, label="paper's peak")
    ax.set_xlabel("time (s): static braking until the impact, then the crash")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def kinematics_figure(model, results: dict, times: tuple, path, names: tuple = ("MN", "MX")):
    """Stick figures in the moving vehicle at several instants, one row per crash (Fig. 9)."""
    fig, axes = plt.subplots(len(names), len(times), figsize=(3.3 * len(times), 3.0 * len(names)), squeeze=False)
    letters = "abcdefghijklmnop"
    k = 0
    for row, name in enumerate(names):
        r = results[name]
        for col, t in enumerate(times):
            ax = axes[row, col]
            i = int(np.argmin(np.abs(r.t - t)))
            d = r.outputs["vehicle_x_m"][i]
            draw_driver(ax, model, r.x[i], vehicle_dx=d, show_points=False, show_muscles=False)
            # draw in the vehicle's frame: shift the view with the interior
            ax.set_xlim(-0.6 + d, 1.35 + d)
            ax.set_ylim(-0.45, 0.95)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"({letters[k]}) {name}, t = {r.t[i]:.3f} s", fontsize=9)
            k += 1
    fig.suptitle("Kinematics in the vehicle (impact at the first instant)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def peaks_figure(summary: dict, paper: dict, path):
    """Grouped bars of the peak forces of each crash, with the paper's values beside them (Fig. 10)."""
    keys = [("peak_F_RF_N", "F_RF rearfoot"), ("peak_F_AT_N", "F_AT Achilles"), ("peak_F_AJ_N", "F_AJ ankle"), ("peak_F_AJC_N", "F_AJC bone-on-bone")]
    scen = ("NM", "MN", "MX")
    fig, axes = plt.subplots(1, len(keys), figsize=(14, 4.2))
    for ax, (key, label) in zip(axes, keys):
        x = np.arange(len(scen))
        ours = [summary[s].get(key) or 0.0 for s in scen]
        pk = "peak_F_AJ_N" if key == "peak_F_AJC_N" else key
        theirs = [paper[s].get(pk) or 0.0 for s in scen]
        b1 = ax.bar(x - 0.2, ours, 0.4, label="footwell", color=[SCENARIO_STYLE[s]["color"] for s in scen])
        b2 = ax.bar(x + 0.2, theirs, 0.4, label="paper" + (" (F_AJ)" if key == "peak_F_AJC_N" else ""), color="white", edgecolor="k", hatch="//")
        for bars in (b1, b2):
            for bar in bars:
                h = bar.get_height()
                if h > 0:
                    ax.annotate(f"{h:.0f}", (bar.get_x() + bar.get_width() / 2, h), ha="center", va="bottom", fontsize=7)
        ax.set_xticks(x, scen)
        ax.set_title(label, fontsize=10)
        ax.set_ylabel("peak force (N)")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def sweep_figure(levels, curves: dict, path, title: str):
    """Peak forces against activation level (``curves``: label -> {series: values})."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for ax, (key, label) in zip(axes, (("F_RF_N", "F_RF rearfoot"), ("F_AT_N", "F_AT Achilles"), ("F_AJ_N", "ankle: F_AJ hinge (solid), F_AJC bone-on-bone (dashed)"))):
        for name, c in curves.items():
            line, = ax.plot(100 * np.asarray(levels), c[key], "o-", ms=3, label=name)
            if key == "F_AJ_N":
                ax.plot(100 * np.asarray(levels), c["F_AJC_N"], "s--", ms=3, color=line.get_color())
        ax.set_xlabel("activation (% of maximum)")
        ax.set_ylabel("peak force (N)")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


class SeriesOnly:
    """The part of a SimulationResult that :func:`time_history_figure` reads (t and some
    outputs), so that a figure drawn in another process gets only that much pickled."""

    def __init__(self, result, names):
        self.t = result.t
        self.outputs = {n: result.outputs[n] for n in names if n in result.outputs}


def _draw_jobs(jobs) -> None:
    for function, args, kwargs in jobs:
        function(*args, **kwargs)


def draw_in_two_processes(there: list, here: list) -> str:
    """Draw the figures of ``there`` in a second process, forked from this one (matplotlib is
    imported already), while this one draws those of ``here``; each job is (function, args,
    kwargs) of module-level functions and picklable arguments. A figure costs 0.1-0.3 s, mostly
    matplotlib's text layout and rendering, which hold the interpreter lock, so threads would
    not overlap them. With one CPU, or where processes cannot be forked, all are drawn here in
    turn; if the second process dies, its figures are drawn here afterwards. An error in a
    figure is raised here. Returns how they were drawn ("two processes", "one process: ...")."""
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    if not there or (os.cpu_count() or 1) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        _draw_jobs(there + here)
        return "one process: one CPU or no fork"
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork")) as pool:
        future = pool.submit(_draw_jobs, there)
        _draw_jobs(here)
        try:
            future.result()
        except BrokenProcessPool:
            _draw_jobs(there)
            return "one process: the second one died"
    return "two processes"
