r"""The figure of ``rovo inspect --plot``: a log's timing, position noise and torque residual.

* **timing**: a histogram of the sampling periods :math:`t_{i+1} - t_i`
  (ms, counts on a log scale, the tick grid's period marked), and the
  periods along the run with the rows after a gap (dropped samples) and the
  repeated rows (a sample written twice) marked;
* **position noise**: per joint the noise :math:`\sigma` and the encoder
  step the inspection measured (rad, log scale; :mod:`rovo.logs.encoder`);
* **torque residual** (given a model): per joint the measured, filtered
  torque :math:`L\tau` against the model's :math:`L[\mathrm{ID}]` (N·m;
  :mod:`rovo.logs.torque_residual`), the RMS residual in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rovo.report.plots import new_figure, save_plot

__all__ = ["plot_inspection"]


def _timing_panels(fig, grid, log, found) -> None:
    """The period histogram and the periods along the run, gaps and repeats marked."""
    period = np.rint(np.diff(log.t) * 1e9) / 1e6  # ms, to the nanosecond: a double's rounding is not jitter
    hist, along = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    hist.hist(period, bins=min(80, max(10, len(period) // 20)), color="#1f5fbf", log=True)
    hist.axvline(1e3 * found.grid.period, color="black", lw=1, ls="--", label=f"tick period {1e3 * found.grid.period:.4g} ms")
    hist.set_xlabel("sampling period (ms)")
    hist.set_ylabel("rows (count)")
    hist.set_title(f"periods: jitter {1e6 * found.grid.jitter_rms:.3g} µs RMS", loc="left", fontsize=10)
    hist.legend(fontsize=8)
    along.plot(log.t[1:], period, color="#1f5fbf", lw=0.6, label="period")
    gaps, repeats = found.grid.gap_rows, found.repeated
    if gaps.size:
        along.scatter(log.t[gaps], period[gaps - 1], color="#d62728", s=18, zorder=3,
                      label=f"after a gap ({gaps.size}, {found.grid.missing_ticks} ticks missing)")
    if repeats.size:
        along.scatter(log.t[repeats], period[np.maximum(repeats - 1, 0)], color="#ff7f0e", marker="x", s=18,
                      zorder=3, label=f"repeated row ({repeats.size})")
    along.set_xlabel("time (s)")
    along.set_ylabel("sampling period (ms)")
    along.set_title(f"periods along the run: {gaps.size} gaps, {repeats.size} repeated rows", loc="left", fontsize=10)
    along.legend(fontsize=8)
    for ax in (hist, along):
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="x" if ax is hist else "y", useOffset=False, style="plain")


def _noise_panel(ax, found) -> None:
    """Per joint the position noise σ and the encoder step (rad)."""
    x = np.arange(len(found.joint_names))
    sigma = np.asarray(found.noise.sigma, dtype=float)
    step = np.nan_to_num(np.asarray(found.noise.step, dtype=float), nan=0.0)
    ax.bar(x - 0.2, np.where(sigma > 0, sigma, np.nan), 0.4, color="#1f5fbf", label="noise σ")
    ax.bar(x + 0.2, np.where(step > 0, step, np.nan), 0.4, color="#9467bd", label="encoder step (none: not quantised)")
    shown = np.concatenate([sigma[sigma > 0], step[step > 0]])
    if shown.size and shown.max() > 30 * shown.min():
        ax.set_yscale("log")
    else:
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    ax.set_xticks(x, found.joint_names)
    ax.set_xlabel("joint")
    ax.set_ylabel("position (rad)")
    ax.set_title("position noise and encoder step", loc="left", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")


def _residual_panels(fig, grid, fit, names) -> None:
    """Per joint, measured against model torque (N·m), two joints a row."""
    for j, name in enumerate(names):
        ax = fig.add_subplot(grid[2 + j // 2, j % 2])
        ax.plot(fit.t, fit.measured[:, j], color="#7f7f7f", lw=0.9, label="measured (filtered)")
        ax.plot(fit.t, fit.predicted[:, j], color="#d62728", lw=0.9, label="model")
        ax.set_title(f"{name}: torque residual {fit.rms_error[j]:.3g} N m RMS "
                     f"({100 * fit.relative_rms_error[j]:.2g} % of the torque)", loc="left", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("torque (N m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)


def plot_inspection(path, log, found, fit=None, note: str | None = None) -> Path:
    """Draw what :func:`rovo.logs.inspection.inspect_log` found in ``log`` (module docstring) and save it to ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        ``.png``, ``.svg`` or ``.html``.
    log : Log
        The log as read.
    found : Inspection
        Its inspection.
    fit : rovo.logs.torque_residual.Fit, optional
        Its torque residual (given a model).
    note : str, optional
        Why there is no torque residual, shown in its place.

    Returns
    -------
    Path
    """
    n = log.n_dof
    residual_rows = (n + 1) // 2 if fit is not None else 0
    fig = new_figure(height=3.0 * (2 + residual_rows) + (0.6 if fit is None else 0.0))
    grid = fig.add_gridspec(2 + residual_rows, 2)
    _timing_panels(fig, grid, log, found)
    _noise_panel(fig.add_subplot(grid[1, 0]), found)
    text = fig.add_subplot(grid[1, 1])
    text.axis("off")
    summary = [f"{len(log)} rows, {found.duration:.4g} s at {found.grid.rate:.6g} Hz",
               f"{found.repeated.size} repeated rows, {found.grid.gap_rows.size} gaps",
               "torque residual: " + ("in the panels below" if fit is not None else (note or "give --model, --urdf or --model-file"))]
    text.text(0.0, 0.9, "\n".join(summary), va="top", fontsize=10, wrap=True)
    if fit is not None:
        _residual_panels(fig, grid, fit, found.joint_names)
    fig.suptitle(f"rovo inspect: {found.name}")
    return save_plot(fig, path, f"rovo inspect: {found.name}")
