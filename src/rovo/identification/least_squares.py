r"""Pieces of the stacked least squares: the rows of one log and the autocorrelation-consistent covariance.

The weighting, column scaling and sandwich covariance they serve are described
in :mod:`rovo.identification.batch`.
"""

from __future__ import annotations

import numpy as np

from rovo.logs.smoothing import Smoothed

RANK_TOL = 1e-10


def _hac(S: np.ndarray, M: int) -> np.ndarray:
    r"""Bartlett-weighted long-run covariance :math:`\sum_{|l|\le M}(1 - |l|/(M+1))\sum_i s_i s_{i+l}^T`.

    Computed as :math:`\frac{1}{M+1}\sum_t b_t b_t^T` with :math:`b_t` the sums of
    :math:`M+1` consecutive scores (zero-padded), which is the same number.
    """
    p = S.shape[1]
    padded = np.concatenate([np.zeros((M, p)), S, np.zeros((M, p))])
    c = np.concatenate([np.zeros((1, p)), np.cumsum(padded, axis=0)])
    b = c[M + 1:] - c[:-(M + 1)]
    return b.T @ b / (M + 1)


def _rows(model, sm: Smoothed, est_cols, held_cols, theta):
    Y = sm.filtered_regressor(model)  # (N, n, p)
    known = Y[..., held_cols] @ theta[held_cols] if held_cols else np.zeros(sm.tau.shape)
    return Y[..., est_cols], sm.tau - known, known
