"""Figures of a study (PNG, matplotlib's Agg backend):

- ``fig_peak_distributions.png``: the distribution of each peak force, a violin per crash;
- ``fig_sensitivity.png``: for each peak, the Sobol' indices (total and first order, with
  their confidence intervals) of a Sobol' design, or a tornado of rank correlations otherwise;
- ``fig_scatter_CRASH.png``: each peak of a crash against its three most important factors.
"""

from __future__ import annotations

import numpy as np

from footwell.io.figures import plt
from footwell.io.output import save_figure

PEAK_LABELS = {"peak_F_RF_N": "F_RF rearfoot (N)", "peak_F_AT_N": "F_AT Achilles (N)", "peak_F_AJ_N": "F_AJ ankle hinge (N)",
               "peak_F_AJC_N": "F_AJC bone-on-bone (N)"}


def _importance(summary: dict, key: str) -> dict:
    """|importance| of every factor for one output key ('MN.peak_F_AT_N')."""
    if "sobol" in summary and "ST" in summary["sobol"].get(key, {}):
        return {k: abs(v) for k, v in summary["sobol"][key]["ST"].items()}
    rc = summary.get("rank_correlations", {}).get(key, {})
    return {k: abs(v) for k, v in rc.items() if v is not None}


def peak_distributions(df, crashes, path, title: str):
    fig, axes = plt.subplots(1, len(PEAK_LABELS), figsize=(4.0 * len(PEAK_LABELS), 3.8))
    for ax, (col, label) in zip(axes, PEAK_LABELS.items()):
        data, names = [], []
        for c in crashes:
            v = df[(df["crash"] == c) & (df["status"] == "success")][col].dropna().to_numpy(float)
            if v.size:
                data.append(v)
                names.append(c)
        if data:
            parts = ax.violinplot(data, showmedians=True, showextrema=True)
            for b in parts["bodies"]:
                b.set_alpha(0.5)
            ax.set_xticks(range(1, len(names) + 1), names)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def sensitivity_chart(summary: dict, crashes, path, title: str):
    keys = [f"{c}.{p}" for c in crashes for p in PEAK_LABELS if _importance(summary, f"{c}.{p}")]
    if not keys:
        return
    ncol = min(4, len(keys))
    nrow = int(np.ceil(len(keys) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.8 * nrow), squeeze=False)
    sobol = "sobol" in summary
    for ax, key in zip(axes.flat, keys):
        if sobol:
            s = summary["sobol"][key]
            names = list(s["ST"])
            y = np.arange(len(names))
            ax.barh(y + 0.2, [s["ST"][n] for n in names], 0.4, xerr=[s["ST_conf"][n] for n in names], label="total", color="tab:blue")
            ax.barh(y - 0.2, [s["S1"][n] for n in names], 0.4, xerr=[s["S1_conf"][n] for n in names], label="first order", color="tab:orange")
            ax.set_yticks(y, names, fontsize=7)
            ax.set_xlim(-0.1, 1.1)
        else:
            rc = {k: v for k, v in summary["rank_correlations"][key].items() if v is not None}
            names = sorted(rc, key=lambda n: abs(rc[n]))
            ax.barh(range(len(names)), [rc[n] for n in names], color=["tab:red" if rc[n] < 0 else "tab:blue" for n in names])
            ax.set_yticks(range(len(names)), names, fontsize=7)
            ax.set_xlim(-1.05, 1.05)
            ax.axvline(0, color="0.3", lw=0.8)
        crash, col = key.split(".", 1)
        ax.set_title(f"{crash} {PEAK_LABELS.get(col, col)}", fontsize=8)
        ax.grid(alpha=0.3, axis="x")
    for ax in list(axes.flat)[len(keys):]:
        ax.axis("off")
    if sobol:
        axes.flat[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(title + (" (Sobol' indices, 95 % intervals)" if sobol else " (rank correlation with each factor; categorical: eta)"), fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def scatter_top_factors(df, summary: dict, sf, crash, path, top: int = 3):
    from footwell.experiments.study_report import factor_value_columns

    cats = dict(factor_value_columns(sf))
    d = df[(df["crash"] == crash) & (df["status"] == "success")]
    cols = [p for p in PEAK_LABELS if d[p].notna().any()]
    if d.empty or not cols:
        return
    fig, axes = plt.subplots(len(cols), top, figsize=(3.6 * top, 2.7 * len(cols)), squeeze=False)
    for i, p in enumerate(cols):
        imp = _importance(summary, f"{crash}.{p}")
        order = sorted(imp, key=lambda k: -imp[k])[:top] or [c for c in cats][:top]
        order = [c for c in order if c in d.columns] if all(c in d.columns for c in order) else _factor_for_group(order, d.columns, cats)
        for j in range(top):
            ax = axes[i, j]
            if j >= len(order):
                ax.axis("off")
                continue
            c = order[j]
            x = d[c]
            if cats.get(c, False):
                levels = sorted(x.astype(str).unique())
                xs = np.array([levels.index(v) for v in x.astype(str)]) + np.random.default_rng(0).uniform(-0.15, 0.15, len(x))
                ax.scatter(xs, d[p], s=6, alpha=0.5)
                ax.set_xticks(range(len(levels)), levels, fontsize=7, rotation=20)
            else:
                ax.scatter(x.to_numpy(float), d[p], s=6, alpha=0.5)
            ax.set_xlabel(c, fontsize=8)
            if j == 0:
                ax.set_ylabel(f"{crash} {PEAK_LABELS[p]}", fontsize=8)
            ax.grid(alpha=0.3)
    fig.suptitle(f"{sf.name}: {crash} peaks against their most important factors", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _factor_for_group(order, columns, cats):
    """Sobol' indices are per factor; a factor of several targets maps to its first column."""
    out = []
    for name in order:
        cols = [c for c in cats if c == name or c.startswith(name + ".")]
        if cols:
            out.append(cols[0])
    return out


def study_figures(sf, table, summary: dict, directory) -> str:
    """Write the study's figures into ``directory``. The scatter figures of all crashes but the
    first are drawn in a second process while this one draws the rest (figures.draw_in_two_processes:
    each scatter figure, a grid of a dozen panels, takes 1-2 s of matplotlib's layout and rendering).
    Returns how they were drawn."""
    from pathlib import Path

    from footwell.io.figures import draw_in_two_processes

    d = Path(directory)
    df = table.to_pandas()
    here = [(peak_distributions, (df, sf.crashes, d / "fig_peak_distributions.png", f"{sf.name}: peak forces over {summary['samples']} samples"), {}),
            (sensitivity_chart, (summary, sf.crashes, d / "fig_sensitivity.png", f"{sf.name}: what each peak depends on"), {})]
    scatter = [(scatter_top_factors, (df, summary, sf, crash, d / f"fig_scatter_{crash}.png"), {}) for crash in sf.crashes]
    return draw_in_two_processes(scatter[1:], here + scatter[:1])


__all__ = ["study_figures", "peak_distributions", "sensitivity_chart", "scatter_top_factors"]
