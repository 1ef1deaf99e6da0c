r"""Excitation diagnostics of an identification: dead columns, zero-value scales, the noise share of a column.

The rules (what makes a parameter *not excited*) are described in
:mod:`rovo.identification.batch`.
"""

from __future__ import annotations

import numpy as np

from rovo.logs.log import Log
from rovo.identification.base_parameters import BaseParameters, random_states
from rovo.logs.smoothing import _uniform, noise_level, smooth

EXCITATION_RATIO = 0.1  # se above 10 % of a parameter's scale: not excited
TORQUE_SHARE = 0.01  # the zero-value scale: 1 % of the torque on random states
COND_WARN = 1e3
DEAD_COLUMN = 1e-9  # a column this small against random states is numerically zero
NOISE_SHARE = 0.1  # noise above 10 % of a regressor column: not excited


def _reference_rms(model, cols_all, base: BaseParameters) -> np.ndarray:
    """RMS of each base column on the random states of the base-parameter analysis."""
    q, v, a = random_states(model, 100, seed=7)
    Yb = base.columns(model.regressor(q, v, a)[..., cols_all])
    return np.sqrt(np.mean(Yb**2, axis=(0, 1)))


def _scales(model, cols_all, base: BaseParameters) -> np.ndarray:
    """The zero-value scale of each base parameter: 1 % of the torque on random states over its column's RMS."""
    q, v, a = random_states(model, 100, seed=7)
    Y = model.regressor(q, v, a)
    tau = Y @ np.asarray(model.theta, dtype=float)
    Yb = base.columns(Y[..., cols_all])
    rms_tau = np.sqrt(np.mean(tau**2))
    rms_col = np.sqrt(np.mean(Yb**2, axis=(0, 1)))
    share = np.where(rms_col > 0, TORQUE_SHARE * rms_tau / np.where(rms_col > 0, rms_col, 1.0), np.inf)
    return share


def _noise_share(model, smoothed, X, sigma, est_cols) -> np.ndarray:
    r"""Share of each estimated regressor column that the position noise alone would change.

    A parametric bootstrap of the regressor's noise: noise of the level
    measured in each log (:func:`noise_level`) is added to its positions once
    more, the filtered regressor is recomputed, and the change is compared
    with the column: :math:`\rho_k = \|X'_k - X_k\| / \|X_k\|` over the
    weighted rows. Where :math:`\rho_k` is not small the column is made of
    noise (a log at rest), and least squares is biased by the noise's
    correlation with the closed loop's torque.
    """
    rng = np.random.default_rng(20240917)
    dX, start = [], 0
    for sm in smoothed:
        log = sm.log  # the segment the rows came from
        _, q, _, dt, _ = _uniform(log, sm.name)
        sig = noise_level(q, 1.0 / dt)
        noisy = Log(log.t, log.q + sig * rng.standard_normal(log.q.shape), log.tau)
        sm2 = smooth(noisy, sm.settings.cutoff, order=sm.settings.order, name=sm.name, reason=sm.settings.reason)
        stop = start + len(sm.t)
        dX.append(sm2.filtered_regressor(model)[..., est_cols] - X[start:stop])
        start = stop
    dX = np.concatenate(dX) / sigma[:, None]
    Xw = X / sigma[:, None]
    norm = np.sqrt(np.sum(Xw**2, axis=(0, 1)))
    return np.sqrt(np.sum(dX**2, axis=(0, 1))) / np.where(norm > 0, norm, 1.0)
