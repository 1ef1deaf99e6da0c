"""Figures of a noise characterisation, after Fig. 3.2 (d), (e) of the thesis.

Plotting is kept apart from the numerics: these functions only read a
:class:`~rovo.logs.noise.NoiseCharacterisation` and
return (or save) matplotlib figures, drawn with the Agg backend.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rovo._util.atomic import save_figure  # noqa: E402
from rovo.logs.noise import NoiseCharacterisation  # noqa: E402

PSD_FILE = "noise_psd.png"
DENSITY_FILE = "noise_density.png"


def psd_figure(result: NoiseCharacterisation):
    """Ensemble-averaged power spectrum of the separated noise in dB (Fig. 3.2 (e)).

    One curve per joint, in dB re 1 deg²/Hz, with the cut-off, the band and
    the flat level read on ``result.level_band``.
    """
    f = result.frequencies
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    lo, hi = result.band
    ax.axvspan(lo, hi, color="0.92", label=f"band {lo:g}-{hi:g} Hz")
    ax.axvline(lo, color="k", linestyle=":", linewidth=1.0, label=f"cut-off {lo:g} Hz")
    for j in range(result.n_joints):
        with np.errstate(divide="ignore"):
            db = 10 * np.log10(np.rad2deg(np.rad2deg(result.psd[:, j])))
        (line,) = ax.plot(f[1:], db[1:], linewidth=1.0, label=f"joint {j + 1}")
        level = 10 * np.log10(np.rad2deg(np.rad2deg(result.psd_level[j])))
        ax.plot(result.level_band, [level, level], "--", color=line.get_color(), linewidth=1.0)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD (dB re 1 deg²/Hz)")
    ax.set_xlim(0, result.fs / 2)
    flat = "flat" if result.flat else "not flat"
    ax.set_title(
        f"Noise power spectrum, mean of {len(result.names)} ensemble(s); {flat} above the cut-off "
        f"({max(result.flatness_db):.2g} dB)",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def density_figure(result: NoiseCharacterisation, bins: int = 60):
    """Density of the separated noise (dashed) against a normal density of the same σ (solid), Fig. 3.2 (d)."""
    n = result.n_joints
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.2), squeeze=False)
    for j, ax in enumerate(axes[0]):
        x, empirical, normal = result.density_deg(j, bins)
        ax.plot(x, empirical, "k--", linewidth=1.0, label="noise")
        ax.plot(x, normal, "b-", linewidth=1.0, label="normal")
        ax.set_xlabel(f"joint {j + 1} noise (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0, 0].set_ylabel("density (1/deg)")
    fig.suptitle("Distribution density of the position measurement noise", fontsize=9)
    fig.tight_layout()
    return fig


def write_figures(result: NoiseCharacterisation, folder) -> list[Path]:
    """Save :func:`psd_figure` and :func:`density_figure` as PNGs in ``folder`` (created), each atomically; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [save_figure(draw(result), folder / name, dpi=110)
            for name, draw in ((PSD_FILE, psd_figure), (DENSITY_FILE, density_figure))]
