r"""Criterion V: a truth-free estimate of a smoother's velocity error, whose bias is known.

The causal selection's forward reference (:mod:`rovo.tuning.truth_free`)
does not apply to a smoother: it uses the same rows. Criterion V compares a
smoother :math:`f` with a *wide-band reference* :math:`v_0 = D_0 y` built
from the same rows, and removes the shared noise exactly through the
weights. With :math:`y = q + n`, :math:`n \sim (0, \sigma^2 I)` per joint,

.. math::

    R_V(f) = \frac1{|I|}\sum_{i \in I}\Big[(f(y) - D_0 y)_i^2
             + \sigma^2\big(2\,\langle \partial f_i/\partial y,\ D_{0,i}\rangle - \lVert D_{0,i}\rVert^2\big)\Big],

.. math::

    \mathrm E\,R_V = \frac1{|I|}\sum_{i \in I}\mathrm E\,(f(y)_i - v_{0,i})^2,
    \qquad v_0 = D_0 q,

an unbiased estimate of the mean square error against the band-limited
velocity :math:`v_0` (Stein's lemma for the cross term; exact for a linear
smoother :math:`f = Dy`, whose :math:`\partial f_i/\partial y = D_i`). Its
bias against the true velocity :math:`v` is
:math:`\lVert\beta\rVert^2/|I| - 2\langle b_f, \beta\rangle/|I|` with
:math:`\beta = v_0 - v` the motion above the reference's band and
:math:`b_f` the smoother's bias: small when the reference's band holds the
motion, and the same for every candidate but the cross term.

* **Reference.** :math:`D_0` is a zero-phase Butterworth of order 8 at
  :math:`f_0 = 2.5 f_b` (flat over the motion, nothing above :math:`f_0`)
  followed by differences, :math:`f_b` the median over joints of the
  position spectrum's band limit (:func:`bandlimit`); capped at 0.45 of the
  sampling rate.
* **Rows.** :math:`I` leaves :math:`3/f_0` seconds at each end, where the
  reference's own transient would dominate.
* **Traces.** For a linear smoother the row products
  :math:`\langle D_i, D_{0,i}\rangle` are exact, from smoothing unit vectors
  (for logs over :data:`EXACT_ROWS` rows, :data:`PROBES`
  Rademacher probes instead, Hutchinson's unbiased estimate). For a
  nonlinear smoother (the EKF's) the divergence is estimated with Gaussian
  probes :math:`z`: :math:`\langle\partial f_i/\partial y, D_{0,i}\rangle \approx
  \overline{(D_0 z)_i\,[f(y + \epsilon z) - f(y)]_i/\epsilon}`,
  :math:`\epsilon = 0.1\sigma` (one batched run for all probes).
* **Noise.** :math:`\sigma` per joint is rovo's noise measurement of the log
  (:func:`rovo.logs.encoder.position_noise`).

The same with second differences (:math:`A, A_0`) gives the acceleration risk.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rovo.smoothers.base import gradient
from rovo.smoothers.butterworth import zero_phase_lowpass

#: Order of the reference's Butterworth.
REFERENCE_ORDER = 8
#: The reference's cut-off over the log's band limit.
REFERENCE_FACTOR = 2.5
#: Largest log whose traces are computed exactly (columns of unit vectors); longer ones use probes.
EXACT_ROWS = 1500
#: Probes of the Hutchinson / Stein estimates.
PROBES = 64
#: Probes of the nonlinear (EKF) divergence: each is one more batched forward pass.
NONLINEAR_PROBES = 4


def bandlimit(t: np.ndarray, q: np.ndarray, factor: float = 10.0, segment: float = 1.0) -> np.ndarray:
    """Per joint, the band limit (Hz) of the motion: the first frequency above the spectral peak where the position PSD falls below ``factor`` times the noise floor.

    Welch's PSD on ``segment``-second windows (linear detrend); the floor is
    the median PSD above a quarter of the sampling rate; the crossing is
    interpolated on the log of the PSD.
    """
    from scipy import signal

    fs = 1.0 / float(np.median(np.diff(t)))
    f, P = signal.welch(q, fs=fs, nperseg=min(q.shape[0], max(16, int(segment * fs))), axis=0, detrend="linear")
    out = []
    for p in P.T:
        p = np.maximum(p, np.finfo(float).tiny)
        threshold = factor * np.median(p[f > fs / 4])
        k0 = int(np.argmax(p))
        below = p[k0:] < threshold
        if not below.any():
            out.append(0.45 * fs)
            continue
        k = k0 + int(np.argmax(below))
        if k == 0:
            out.append(f[1])
            continue
        lp0, lp1 = np.log(p[k - 1]), np.log(p[k])
        frac = (lp0 - np.log(threshold)) / (lp0 - lp1) if lp0 != lp1 else 0.0
        out.append(float(f[k - 1] + frac * (f[k] - f[k - 1])))
    return np.array(out)


@dataclass
class Reference:
    """The wide-band reference of criterion V on one log's timestamps (module docstring), with its row terms cached."""

    t: np.ndarray
    cutoff: float
    rows: np.ndarray = field(init=False)
    _terms: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self):
        margin = 3.0 / self.cutoff
        self.rows = (self.t >= self.t[0] + margin) & (self.t <= self.t[-1] - margin)
        if self.rows.sum() < 3:
            self.rows = np.ones(self.t.size, dtype=bool)

    @classmethod
    def of_log(cls, t: np.ndarray, q: np.ndarray) -> "Reference":
        """The reference at :data:`REFERENCE_FACTOR` times the median band limit of ``q``, below 0.45 of the sampling rate."""
        fs = 1.0 / float(np.median(np.diff(t)))
        return cls(t, float(min(REFERENCE_FACTOR * np.median(bandlimit(t, q)), 0.45 * fs)))

    def columns(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference velocity and acceleration of the columns ``Y`` ``(N, K)``."""
        v = gradient(zero_phase_lowpass(self.t, Y, REFERENCE_ORDER, self.cutoff), self.t)
        return v, gradient(v, self.t)

    def probes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The probe columns ``Z`` (:func:`probe_columns`) and the reference's velocity and acceleration of them (computed once)."""
        if "probes" not in self._terms:
            Z = probe_columns(self.t.size)
            self._terms["probes"] = (Z, *self.columns(Z))
        return self._terms["probes"]

    def own_terms(self) -> tuple[float, float]:
        r"""Row means of :math:`\lVert D_{0,i}\rVert^2` and :math:`\lVert A_{0,i}\rVert^2`."""
        _, D0Z, A0Z = self.probes()
        terms = linear_row_terms(D0Z, A0Z, self)
        return float(terms[1]), float(terms[3])


def probe_columns(N: int, seed: int = 0) -> np.ndarray:
    """The unit vectors ``(N, N)`` for an exact trace, or :data:`PROBES` Rademacher columns for a log over :data:`EXACT_ROWS` rows."""
    if N <= EXACT_ROWS:
        return np.eye(N)
    return np.random.default_rng(seed).choice([-1.0, 1.0], size=(N, PROBES))


def linear_row_terms(DZ: np.ndarray, AZ: np.ndarray, reference: Reference) -> np.ndarray:
    r"""Mean over the rows :math:`I` of :math:`\langle D_i, D_{0,i}\rangle`, :math:`\lVert D_{0,i}\rVert^2` and the same for A: ``(4,)``.

    ``DZ``, ``AZ`` are the smoother's velocity and acceleration of the
    reference's probe columns (:meth:`Reference.probes`); with Rademacher
    probes the products are averaged over them (Hutchinson's estimate).
    """
    Z, D0Z, A0Z = reference.probes()
    r = reference.rows
    scale = 1.0 if Z.shape[1] == Z.shape[0] else 1.0 / Z.shape[1]
    sums = np.array([np.sum(DZ[r] * D0Z[r]), np.sum(D0Z[r] ** 2), np.sum(AZ[r] * A0Z[r]), np.sum(A0Z[r] ** 2)])
    return sums * scale / r.sum()


def risk(estimate: np.ndarray, reference_estimate: np.ndarray, rows: np.ndarray, sigma: np.ndarray,
         cross: np.ndarray, own: np.ndarray) -> np.ndarray:
    """Criterion V per joint (module docstring) from the estimate, the reference's, the row-mean trace terms ``cross`` and ``own`` ``(n,)``."""
    data = np.mean((estimate[rows] - reference_estimate[rows]) ** 2, axis=0)
    return data + sigma**2 * (2.0 * cross - own)


def nonlinear_divergence(smooth, y: np.ndarray, tau, sigma: np.ndarray, reference: Reference,
                         probes: int = NONLINEAR_PROBES, seed: int = 0) -> tuple[np.ndarray, np.ndarray, tuple]:
    r"""Monte-Carlo divergence terms of a nonlinear smoother: ``(cross_v, cross_a)`` per joint ``(n,)`` and its output on ``y``.

    ``smooth(Y, TAU)`` takes a batch ``(K, N, n)``; the probes are run with
    ``y`` in one batch (module docstring).
    """
    rng = np.random.default_rng(seed)
    Z = rng.standard_normal((probes,) + y.shape)
    eps = 0.1 * sigma
    batch = np.concatenate([y[None], y[None] + eps * Z])
    out = smooth(batch, np.broadcast_to(tau, batch.shape))
    r = reference.rows
    refs = [reference.columns(z) for z in Z]  # (v0, a0) of each probe, (N, n) each
    cross = []
    for k, est in enumerate(out):  # velocity, acceleration
        diff = (est[1:] - est[0]) / eps
        ref = np.stack([pair[k] for pair in refs])
        cross.append(np.mean(np.sum(diff[:, r] * ref[:, r], axis=1), axis=0) / r.sum())
    return cross[0], cross[1], (out[0][0], out[1][0])


__all__ = ["EXACT_ROWS", "NONLINEAR_PROBES", "PROBES", "REFERENCE_FACTOR", "REFERENCE_ORDER", "Reference", "bandlimit",
           "linear_row_terms", "nonlinear_divergence", "probe_columns", "risk"]
