"""Figures of an identification: measured against predicted torque, and the recursive estimate over time.

Plotting is kept apart from the numerics: these functions only read an
:class:`~rovo.identification.batch.IdentificationResult` (or its
:class:`~rovo.identification.batch.Fit` records) and return or write
matplotlib figures.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from rovo._util.atomic import save_figure

__all__ = ["history_figure", "torque_figure", "write_figures"]


#: Samples per line above which a figure draws each line's envelope (:func:`envelope`): at 110 dpi a panel is
#: about 800 pixels wide, so 2,000 bins hold more than two minima and maxima per pixel column.
ENVELOPE_BINS = 2000


def envelope(t: np.ndarray, y: np.ndarray, bins: int = ENVELOPE_BINS) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``y(t)`` that a plot of it shows: each of ``bins`` runs of samples by its minimum and maximum, in order.

    A line through these points covers the same pixels as the line through
    all of them, to within a bin's width (``len(t) / bins`` samples), and
    reaches every extreme; shorter series are returned whole. NaN samples
    (the breaks between a log's pieces) are kept, so the line breaks there too.
    """
    n = len(t)
    k = n // bins
    if k < 2:
        return t, y
    m = (n // k) * k
    runs = y[:m].reshape(-1, k)
    base = np.arange(runs.shape[0])[:, None] * k
    with warnings.catch_warnings():  # a run may hold a break; never only breaks (pieces are longer than 2 rows)
        warnings.simplefilter("ignore", RuntimeWarning)
        low, high = np.nanargmin(runs, axis=1), np.nanargmax(runs, axis=1)
    index = np.unique(np.concatenate([(base + low[:, None]).ravel(), (base + high[:, None]).ravel(),
                                      np.arange(m, n), np.nonzero(np.isnan(y))[0]]))
    return t[index], y[index]


def torque_figure(fit, title: str = ""):
    """Measured (filtered) and predicted torque of each joint of one log, with the residual.

    One panel per joint; the legend gives the RMS error relative to the RMS torque. Long logs are drawn by
    their lines' envelopes (:func:`envelope`), which look the same and draw in a fraction of the time.
    """
    n = fit.measured.shape[1]
    height = 1.7 * n + 0.8
    fig, axes = plt.subplots(n, 1, figsize=(7.5, height), sharex=True, squeeze=False)
    rel = fit.relative_rms_error
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(*envelope(fit.t, fit.measured[:, j]), "k-", linewidth=1.0, label="measured (filtered)")
        ax.plot(*envelope(fit.t, fit.predicted[:, j]), "r--", linewidth=1.0, label="predicted")
        ax.plot(*envelope(fit.t, fit.measured[:, j] - fit.predicted[:, j]), "b-", linewidth=0.6, alpha=0.7,
                label=f"residual ({100 * rel[j]:.2g} % RMS)")
        ax.set_ylabel(f"tau{j + 1} (N m)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title or f"{fit.name}: measured against predicted torque", fontsize=10)
    # fixed margins (inches) instead of tight_layout, which measured every tick label and took half the time
    fig.subplots_adjust(left=0.12, right=0.98, top=1 - 0.45 / height, bottom=0.5 / height, hspace=0.3)
    return fig


def history_figure(result, max_panels: int = 8):
    """The recursive estimate against time, with the final ±2 standard errors.

    Up to ``max_panels`` quantities get a panel each; more are drawn in one
    panel as (estimate − final) / scale.
    """
    if result.history is None:
        raise ValueError("result has no history (method='batch')")
    t = np.arange(result.history.shape[0]) / result.settings.fs  # data used so far (logs one after another)
    r = len(result.names)
    if r <= max_panels:
        fig, axes = plt.subplots(r, 1, figsize=(7.5, 1.6 * r + 0.8), sharex=True, squeeze=False)
        for k, ax in enumerate(axes[:, 0]):
            est, se = result.estimate[k], result.std_error[k]
            ax.plot(t, result.history[:, k], "b-", linewidth=1.0)
            ax.axhline(est, color="k", linewidth=0.8)
            ax.axhspan(est - 2 * se, est + 2 * se, color="k", alpha=0.15)
            ax.axhline(result.model_value[k], color="g", linestyle=":", linewidth=1.0, label="model value")
            spread = max(10 * se, 0.05 * abs(est), 1e-12)
            ax.set_ylim(est - spread, est + spread)
            ax.set_ylabel(result.names[k] if len(result.names[k]) < 18 else f"#{k + 1}", fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[0, 0].legend(loc="upper right", fontsize=7)
    else:
        fig, ax = plt.subplots(1, 1, figsize=(7.5, 3.5))
        rel = (result.history - result.estimate) / result.scale
        ax.plot(t, rel, linewidth=0.6)
        ax.set_ylim(-0.5, 0.5)
        ax.set_ylabel("(estimate − final) / scale")
        ax.grid(True, alpha=0.3)
        axes = np.array([[ax]])
    axes[-1, 0].set_xlabel("data used (s)")
    fig.suptitle(f"recursive least squares, forgetting {result.forgetting:g}", fontsize=10)
    fig.tight_layout()
    return fig


#: The name of a piece of a log split at its gaps (:func:`rovo.logs.smoothing.split_at_gaps`).
_PIECE = re.compile(r"^(?P<log>.+) rows \d+-\d+$")


def per_log(fits) -> list[tuple[str, object]]:
    """``(log name, fit)`` per log: the pieces of a log split at gaps joined into one fit, with a break between pieces.

    The joined fit's times and torques hold a NaN row at each gap (a plotted
    line breaks there) and its ``relative_rms_error`` is that of all its
    pieces' rows together.
    """
    from rovo.logs.torque_residual import Fit

    groups: dict[str, list] = {}
    for fit in fits:
        match = _PIECE.match(fit.name)
        groups.setdefault(match.group("log") if match else fit.name, []).append(fit)
    out = []
    for name, parts in groups.items():
        if len(parts) == 1:
            out.append((name, parts[0]))
            continue
        whole = Fit(name, *(np.concatenate([getattr(f, a) for f in parts]) for a in ("t", "measured", "predicted")))
        gap = np.full((1, whole.measured.shape[1]), np.nan)
        joined = {a: np.concatenate([x for f in parts for x in (getattr(f, a), gap if a != "t" else f.t[-1:])][:-1])
                  for a in ("t", "measured", "predicted")}
        out.append((name, SimpleNamespace(name=f"{name} ({len(parts)} pieces between gaps)", **joined,
                                          relative_rms_error=whole.relative_rms_error)))
    return out


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(name).stem)[:60] or "log"


def write_figures(result, out_dir, *, extra_fits=(), progress=None) -> list[Path]:
    """Write ``torque_<log>.png`` per log (and ``recursive.png``) into ``out_dir``, each atomically; return the paths.

    ``extra_fits`` are further :class:`Fit` records (held-out logs) drawn the same way; a log split at gaps is
    one figure of its pieces (:func:`per_log`). ``progress(fraction, detail)``
    (:data:`rovo._util.progress.ProgressCallback`) is told before each figure.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths, seen = [], set()
    fits = per_log(list(result.fits) + list(extra_fits))
    for k, (name, fit) in enumerate(fits):
        if progress is not None:
            progress(k / len(fits), f"figure {k + 1} of {len(fits)}")
        slug = _slug(name)
        while slug in seen:
            slug += "_"
        seen.add(slug)
        paths.append(save_figure(torque_figure(fit), out / f"torque_{slug}.png", dpi=110))
    if result.history is not None:
        paths.append(save_figure(history_figure(result), out / "recursive.png", dpi=110))
    return paths
