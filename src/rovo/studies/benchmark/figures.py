"""The benchmark's figures: error against noise and against model error, the noise–lag Pareto plot, the ratio map."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from rovo.studies.benchmark.protocol import README_ROW
from rovo.studies.benchmark.tables import DEG, method_order, rate_label, ratios

__all__ = ["pareto_front", "pareto_figure", "ratio_figure", "sweep_figure"]


def _colors(names):
    """Distinct colours: tab20's ten dark hues first, then their light partners."""
    cmap = plt.get_cmap("tab20")
    order = list(range(0, 20, 2)) + list(range(1, 20, 2))
    return {n: cmap(order[k % 20]) for k, n in enumerate(names)}


def sweep_figure(levels: dict, *, xlabel: str, title: str, log_x: bool):
    """Median-joint RMS (deg/s) of every method against the sweep's level; ``levels`` is ``{level: Scenario}``."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    xs = sorted(levels)
    names = method_order(levels[x] for x in xs)
    colors = _colors(names)
    for name in names:
        y = [levels[x].rows[name].median_rms * DEG if name in levels[x].rows else math.nan for x in xs]
        ax.plot(xs, y, marker="o", color=colors[name], label=name, lw=1.4, ms=4, ls="--" if name == README_ROW else "-")
    if log_x:
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("median-joint RMS velocity error (deg/s)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def pareto_front(points: dict) -> list[str]:
    """Names of the points ``{name: (lag, rms)}`` not dominated (no other is at most as laggy and as noisy, and better in one)."""
    out = []
    for n, (l, r) in points.items():
        if not (np.isfinite(l) and np.isfinite(r)):
            continue
        dominated = any(np.isfinite(l2) and np.isfinite(r2) and abs(l2) <= abs(l) and r2 <= r and (abs(l2) < abs(l) or r2 < r)
                        for m, (l2, r2) in points.items() if m != n)
        if not dominated:
            out.append(n)
    return out


def pareto_figure(main: dict, arms, rates, condition: str = "exact"):
    """Per arm: |lag| (ms) against median-joint RMS (deg/s) of every method at each rate; the Pareto front joined."""
    arms = [a for a in arms if any((a, condition, r) in main for r in rates)]
    width = 4.2 * max(1, len(arms)) + 2.2  # the panels and a column for the legend
    fig, axes = plt.subplots(1, max(1, len(arms)), figsize=(width, 4.2), squeeze=False)
    names = method_order(main.values())
    colors = _colors(names)
    markers = ["o", "s", "^", "D"]
    for ax, arm in zip(axes[0], arms):
        for k, rate in enumerate(rates):
            sc = main.get((arm, condition, rate))
            if sc is None:
                continue
            pts = {n: (abs(float(np.median(r.lag))) * 1e3, r.median_rms * DEG) for n, r in sc.rows.items()}
            for n, (l, r) in pts.items():
                ax.scatter(max(l, 1e-2), r, color=colors[n], marker=markers[k % 4], s=36,
                           label=n if k == 0 else None, edgecolor="k", linewidth=0.4)
            front = sorted((pts[n] for n in pareto_front(pts)), key=lambda p: p[0])
            if front:
                ax.plot([max(p[0], 1e-2) for p in front], [p[1] for p in front], color="k", ls=[":", "--"][k % 2],
                        lw=1, label=f"Pareto front, {rate_label(rate)} (marker {markers[k % 4]})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{arm}, {condition}", fontsize=10)
        ax.set_xlabel("|lag| (ms)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("median-joint RMS error (deg/s)")
    labelled = {}
    for ax in axes[0]:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            labelled.setdefault(label, handle)
    fig.tight_layout(rect=(0, 0, 1 - 2.2 / width, 1))
    fig.legend(labelled.values(), labelled.keys(), fontsize=7, loc="center right")
    return fig


def ratio_figure(main: dict, arms, conditions, rates):
    """A map of every method's ratio to the best (log colour scale) over every scenario."""
    keys = [(a, c, r) for a in arms for c in conditions for r in rates if (a, c, r) in main]
    names = method_order(main[k] for k in keys)
    data = np.full((len(names), len(keys)), np.nan)
    for j, k in enumerate(keys):
        ra = ratios(main[k])
        for i, n in enumerate(names):
            data[i, j] = ra.get(n, np.nan)
    fig, ax = plt.subplots(figsize=(max(6, 0.32 * len(keys) + 3), 0.4 * len(names) + 2.5))
    im = ax.imshow(np.log10(data), aspect="auto", cmap="viridis_r", vmin=0, vmax=max(1.0, float(np.nanmax(np.log10(data))) if np.isfinite(data).any() else 1.0))
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.set_xticks(range(len(keys)), [f"{a} {c} {rate_label(r)}" for a, c, r in keys], rotation=90, fontsize=6)
    fig.colorbar(im, ax=ax, label="log10(RMS / best RMS)")
    ax.set_title("Ratio of each method's median-joint RMS to the best of its scenario", fontsize=10)
    fig.tight_layout()
    return fig
