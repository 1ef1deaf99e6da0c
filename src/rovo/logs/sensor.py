"""Position-sensor models: seeded Gaussian noise and optional encoder quantisation (SPEC 0)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import positive_scalar


@dataclass(frozen=True)
class PositionSensor:
    """Joint position sensor: ``q_n = quantise(q + w)``, ``w ~ N(0, std²)`` i.i.d. per sample and joint.

    Parameters
    ----------
    std : float
        Noise standard deviation in rad (0 for a perfect sensor). The thesis's
        0.0818° is ``np.deg2rad(0.0818)``.
    counts_per_rev : int, optional
        Encoder resolution; ``None`` for no quantisation.
    """

    std: float = 0.0
    counts_per_rev: int | None = None

    def __post_init__(self):
        if not (np.isfinite(self.std) and self.std >= 0):
            raise ValueError(f"std must be finite and >= 0, got {self.std!r}")
        if self.counts_per_rev is not None:
            positive_scalar(self.counts_per_rev, "counts_per_rev")

    def draw(self, seeds, n_samples: int, n_dof: int) -> np.ndarray:
        """Noise for a batch of runs, ``(len(seeds), n_samples, n_dof)``; one Generator per seed.

        Run ``b`` depends on ``seeds[b]`` alone, so a batched run equals the
        single runs it is made of.
        """
        return np.stack([self.std * np.random.default_rng(s).standard_normal((n_samples, n_dof)) for s in seeds])

    def measure(self, q: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The measured position for true ``q`` and drawn ``noise``."""
        q_n = q + noise
        if self.counts_per_rev is not None:
            resolution = 2 * np.pi / self.counts_per_rev
            q_n = np.round(q_n / resolution) * resolution
        return q_n
