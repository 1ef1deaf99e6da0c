r"""The benchmark's cases of a shipped log: decimated, quantised or noisy, split in halves, with a reference velocity.

A real log has no true velocity. The TX40's positions at 5 kHz are almost
noise-free (joint-side encoder steps of 1–2e-6 rad; the CSV's five
significant digits make it 2–3e-5 rad, 2e-4 rad where the motor angle
exceeds 100 rad), and its motion's band ends near 7 Hz, so a zero-phase
low-pass of the 5 kHz positions is a good reference for estimates made from
the log decimated to 1 kHz or 250 Hz:

.. math::

    v_{ref} = \frac{d}{dt}\,L_{50}\,q_{5\,kHz}, \quad\text{sampled at the decimated instants},

:math:`L_{50}` a 4th-order Butterworth low-pass at 50 Hz run forwards and
backwards (``scipy.signal.sosfiltfilt``; -6 dB at 50 Hz) and the derivative
a central difference (``numpy.gradient``) at 5 kHz.

**Its own error.** The reference misses the motion above its cut-off and
keeps what noise passes below it. :func:`reference_error` estimates the
first, the larger: the RMS of :math:`L_{200}(\dot q_{raw} - v_{ref})`, the
raw 5 kHz derivative minus the reference, low-passed at 200 Hz (above that
the raw derivative is quantisation noise). On the TX40 it is 0.004, 0.004,
0.014, 0.016, 0.017 and 0.05 rad/s on joints 1–6 (RMS velocities 2–4.6
rad/s); the quantisation noise that passes the 50 Hz filter is below 3e-4
rad/s. References at 20 and 50 Hz differ by 0.004–0.03 rad/s: an estimator
scored against it cannot be resolved below about that.

**The cases** (:func:`benchmark_cases`): every ``factor``-th row (plain
subsampling, as a controller at the lower rate logs; 1 kHz and 250 Hz by
default), with the positions as they are (``"none"``), quantised to a
12-bit encoder per joint revolution (``"quantised"``, step
:math:`2\pi/2^{12}` = 1.53e-3 rad) or with white noise of σ = 0.0818°
added (``"noise"``, seeded; the thesis's noise level), split into the first
half (the first 4.5 s, to tune or identify on) and the second (the rest, to
score on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.datasets.catalogue import DATASETS, DatasetError, load
from rovo.logs.log import Log

__all__ = ["PERTURBATIONS", "Case", "Half", "benchmark_cases", "make_case", "reference_error", "reference_velocity"]

SPLIT_S = 4.5  # the first half: the first 4.5 s
REFERENCE_CUTOFF = 50.0  # Hz
REFERENCE_ORDER = 4
ERROR_BAND = 200.0  # Hz: the band in which the reference's missed motion is measured
ENCODER_BITS = 12
SIGMA_DEG = 0.0818
PERTURBATIONS = ("none", "quantised", "noise")


@dataclass(frozen=True)
class Half:
    """One half of a case: its log and the reference velocity (rad/s) at its rows."""

    log: Log
    reference: np.ndarray


@dataclass(frozen=True)
class Case:
    """A benchmark case (module docstring).

    Attributes
    ----------
    name : str
        ``"DATASET@RATEHz/PERTURBATION"``.
    rate : float
        Its sampling rate (Hz).
    perturbation : str
        One of :data:`PERTURBATIONS`.
    log : Log
        The whole decimated (and perturbed) log.
    reference : ndarray, shape (N, n)
        The reference velocity at its rows (rad/s).
    split : int
        Index of the first row of the second half.
    """

    name: str
    rate: float
    perturbation: str
    log: Log
    reference: np.ndarray
    split: int

    def _half(self, rows: slice) -> Half:
        log = self.log
        return Half(Log(log.t[rows], log.q[rows], log.tau[rows]), self.reference[rows])

    @property
    def first(self) -> Half:
        """The first half (the first 4.5 s)."""
        return self._half(slice(0, self.split))

    @property
    def second(self) -> Half:
        """The second half (the rest)."""
        return self._half(slice(self.split, None))


def reference_velocity(q: np.ndarray, rate: float, cutoff: float = REFERENCE_CUTOFF) -> np.ndarray:
    """The derivative of the zero-phase Butterworth low-pass (order 4) of ``q`` at ``rate`` (module docstring)."""
    from scipy import signal

    sos = signal.butter(REFERENCE_ORDER, cutoff, fs=rate, output="sos")
    return np.gradient(signal.sosfiltfilt(sos, q, axis=0), 1.0 / rate, axis=0)


def reference_error(name: str = "staubli-tx40", rows: slice = slice(None)) -> np.ndarray:
    """Estimated RMS error (rad/s) per joint of the reference over ``rows`` of the full-rate log (module docstring)."""
    from scipy import signal

    log, rate = load(name), DATASETS[name].rate
    raw = np.gradient(log.q, 1.0 / rate, axis=0)
    sos = signal.butter(REFERENCE_ORDER, ERROR_BAND, fs=rate, output="sos")
    missed = signal.sosfiltfilt(sos, raw - reference_velocity(log.q, rate), axis=0)[rows]
    return np.sqrt(np.mean(missed**2, axis=0))


def _perturbed(q: np.ndarray, perturbation: str, seed: int) -> np.ndarray:
    if perturbation == "quantised":
        step = 2 * np.pi / 2**ENCODER_BITS
        return step * np.round(q / step)
    if perturbation == "noise":
        return q + np.deg2rad(SIGMA_DEG) * np.random.default_rng(seed).standard_normal(q.shape)
    return q


def make_case(name: str = "staubli-tx40", rate: float = 1000.0, perturbation: str = "none", seed: int = 0) -> Case:
    """One case: dataset ``name`` at ``rate`` (Hz, dividing the dataset's rate) with ``perturbation`` (module docstring).

    Raises
    ------
    DatasetError
        For an unknown dataset or perturbation (the message lists the known
        ones) or a rate that does not divide the dataset's.
    """
    if perturbation not in PERTURBATIONS:
        raise DatasetError(f"unknown perturbation {perturbation!r}; known: {', '.join(PERTURBATIONS)}")
    full = load(name)
    base = DATASETS[name].rate
    factor = base / rate if isinstance(rate, (int, float)) and rate > 0 else 0.0
    if not (factor >= 1 and abs(factor - round(factor)) < 1e-9):
        raise DatasetError(f"rate must divide the dataset's {base:g} Hz (1000, 250, ...), got {rate!r}")
    k = int(round(factor))
    reference = reference_velocity(full.q, base)[::k]
    t, q, tau = full.t[::k], _perturbed(full.q[::k], perturbation, seed), full.tau[::k]
    split = int(np.searchsorted(t, SPLIT_S))
    return Case(f"{name}@{rate:g}Hz/{perturbation}", float(rate), perturbation, Log(t, q, tau), reference, split)


def benchmark_cases(name: str = "staubli-tx40", rates=(1000.0, 250.0), perturbations=PERTURBATIONS,
                    seed: int = 0) -> list[Case]:
    """Every combination of ``rates`` and ``perturbations`` (:func:`make_case`), the noise seeded by ``seed``."""
    return [make_case(name, r, p, seed) for r in rates for p in perturbations]
