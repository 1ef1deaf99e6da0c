r"""The figure of ``rovo estimate --plot``: each joint's estimate against the plain difference, and auto's ranking.

Per joint, one row of two panels:

* the whole run: the estimate :math:`\hat v` over the **plain difference**
  :math:`(q_i - q_{i-1}) / (t_i - t_{i-1})`, what a user would compute
  without rovo (its noise shows how much the estimate removes), and the
  log's own velocity where it has one (a bag's ``JointState.velocity``, a
  CSV log's ``v<k>`` or ``<joint>.velocity`` columns);
* a zoom on the joint's fastest motion: the window of :data:`ZOOM_SHARE`
  of the run (at least :data:`ZOOM_ROWS` rows) centred on the largest
  :math:`|\hat v|`, where the lag and overshoot of an estimator show.

For ``--method auto`` a last panel gives the ranking the choice rests on:
per joint, every candidate's truth-free estimated RMS error (mrad/s, log
scale), the chosen one marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rovo.report.plots import new_figure, save_plot

__all__ = ["ZOOM_ROWS", "ZOOM_SHARE", "plain_difference", "plot_estimate", "zoom_window"]

#: Share of the run the zoom panel shows, and the fewest rows it shows.
ZOOM_SHARE = 0.05
ZOOM_ROWS = 50

COLOURS = {"difference": "#b0b0b0", "log": "#2ca02c", "estimate": "#1f5fbf"}


def plain_difference(t, q) -> np.ndarray:
    """The backward difference :math:`(q_i - q_{i-1}) / (t_i - t_{i-1})`, ``(N, n)``; the first row is NaN."""
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    out = np.full(q.shape, np.nan)
    out[1:] = np.diff(q, axis=0) / np.diff(t)[:, None]
    return out


def zoom_window(t, v) -> tuple[float, float]:
    """``(start, end)`` (s) of the zoom on the fastest motion of one joint's estimate ``v`` (module docstring)."""
    t = np.asarray(t, dtype=float)
    rows = max(ZOOM_ROWS, int(ZOOM_SHARE * len(t)))
    centre = int(np.nanargmax(np.abs(v))) if np.any(np.isfinite(v)) else 0
    lo = min(max(centre - rows // 2, 0), max(len(t) - rows, 0))
    return float(t[lo]), float(t[min(lo + rows, len(t)) - 1])


def _joint_panels(fig, grid, row: int, name: str, t, series: list, zoom) -> None:
    """The two panels of one joint: ``series`` is ``(label, values, colour, width)`` drawn in order."""
    full, near = fig.add_subplot(grid[row, 0]), fig.add_subplot(grid[row, 1])
    inside = (t >= zoom[0]) & (t <= zoom[1])
    for label, values, colour, width in series:
        full.plot(t, values, color=colour, lw=width, label=label)
        near.plot(t[inside], values[inside], color=colour, lw=width + 0.4, label=label)
    full.axvspan(*zoom, color="#ffd27f", alpha=0.35, lw=0)
    estimate = series[-1][1]
    span = np.nanmax(np.abs(estimate)) if np.any(np.isfinite(estimate)) else 1.0
    full.set_ylim(-1.6 * span - 1e-9, 1.6 * span + 1e-9)  # the difference's noise may dwarf the motion
    full.set_title(f"{name}: whole run", loc="left", fontsize=10)
    near.set_title(f"{name}: fastest motion, {zoom[0]:.3g}-{zoom[1]:.3g} s", loc="left", fontsize=10)
    for ax in (full, near):
        ax.set_xlabel("time (s)")
        ax.set_ylabel("velocity (rad/s)")
        ax.grid(alpha=0.3)
    near.legend(fontsize=8, loc="best")


def _ranking_panel(ax, ranking) -> None:
    """Grouped bars: per joint, each candidate's estimated RMS error (mrad/s); the chosen one edged in black.

    An error below the reference's resolution cannot be told from zero: its bar
    stands at the resolution, hatched.
    """
    from matplotlib.patches import Patch

    import matplotlib

    methods = list(dict.fromkeys(m for _, entries, _, _ in ranking for m, _ in entries))
    palette = matplotlib.colormaps["tab20"]  # twenty distinct colours: every registered method its own
    colour = {m: palette(k % 20) for k, m in enumerate(methods)}
    width = 0.8 / max(len(methods), 1)
    for k, method in enumerate(methods):
        for j, (_, entries, chosen, resolution) in enumerate(ranking):
            value = dict(entries).get(method)
            if value is None or not np.isfinite(value):
                continue
            below = not value >= resolution
            ax.bar(j + (k - (len(methods) - 1) / 2) * width, 1e3 * max(value, resolution), width, color=colour[method],
                   edgecolor="black" if method == chosen else "white", lw=1.5 if method == chosen else 0.5,
                   hatch="//" if below else None)
    ax.set_yscale("log")
    ax.set_xticks(range(len(ranking)), [name for name, _, _, _ in ranking])
    ax.set_xlabel("joint")
    ax.set_ylabel("estimated RMS error (mrad/s)")
    ax.set_title("auto's ranking, per joint: black edge, the choice; hatched, below what the log's reference "
                 "resolves (drawn at it)", loc="left", fontsize=10)
    low = min((p.get_height() for p in ax.patches), default=1.0)
    ax.set_ylim(bottom=0.5 * low)
    handles = [Patch(color=colour[m], label=m) for m in methods]
    ax.legend(handles=handles, fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3, axis="y")


def plot_estimate(path, t, q, v_hat, *, names=None, method="", log_velocity=None, ranking=None) -> Path:
    """Draw the estimate of a log (module docstring) and save it by the suffix of ``path`` (:mod:`rovo.report.plots`).

    Parameters
    ----------
    path : str or os.PathLike
        ``.png``, ``.svg`` or ``.html``.
    t : array_like, shape (N,)
        Times (s).
    q : array_like, shape (N, n)
        The logged positions (rad), for the plain difference.
    v_hat : array_like, shape (N, n)
        The estimate (rad/s).
    names : sequence of str, optional
        The joints' names (default ``q1..qn``).
    method : str or sequence of str
        The method, for the title and the legend; or one per joint (``auto``'s
        choices, the title then saying ``auto``).
    log_velocity : array_like, shape (N, n), optional
        The log's own velocity (rad/s).
    ranking : list of (str, list of (str, float), str, float), optional
        ``--method auto``: per joint its name, every candidate with its
        estimated RMS error (rad/s), the chosen candidate, and the
        resolution of the log's reference (rad/s).

    Returns
    -------
    Path
    """
    t, q, v_hat = (np.asarray(x, dtype=float) for x in (t, q, v_hat))
    n = v_hat.shape[1]
    names = list(names) if names is not None else [f"q{k}" for k in range(1, n + 1)]
    difference = plain_difference(t, q)
    per_joint = [method] * n if isinstance(method, str) else list(method)
    fig = new_figure(height=2.6 * n + (3.2 if ranking else 0.0))
    grid = fig.add_gridspec(n + (1 if ranking else 0), 2)
    for j in range(n):
        series = [("plain difference", difference[:, j], COLOURS["difference"], 0.6)]
        if log_velocity is not None:
            series.append(("the log's velocity", np.asarray(log_velocity, dtype=float)[:, j], COLOURS["log"], 0.9))
        series.append((f"estimate ({per_joint[j]})" if per_joint[j] else "estimate", v_hat[:, j], COLOURS["estimate"], 1.1))
        _joint_panels(fig, grid, j, names[j], t, series, zoom_window(t, v_hat[:, j]))
    if ranking:
        _ranking_panel(fig.add_subplot(grid[n, :]), ranking)
    shown = method if isinstance(method, str) else "auto"
    title = f"rovo estimate --method {shown}" if shown else "rovo estimate"
    fig.suptitle(f"{title}: {n} joint{'s' if n > 1 else ''}, {len(t)} rows, {t[-1] - t[0]:.4g} s")
    return save_plot(fig, path, title)
