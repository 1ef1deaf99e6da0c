r"""Centred local polynomial on the real timestamps (Savitzky–Golay on a non-uniform grid).

At each row :math:`i` a polynomial of degree :math:`p` in :math:`t - t_i` is
fitted by least squares to the rows with :math:`|t_k - t_i| \le h`;

.. math::

    \hat c = \arg\min_c \sum_{|t_k - t_i| \le h} \Big(y_k - \sum_{j=0}^{p} c_j \big(\tfrac{t_k - t_i}{h}\big)^j\Big)^2,
    \qquad \hat v_i = \hat c_1/h, \qquad \hat a_i = 2\hat c_2/h^2 .

Near the ends the window keeps the number of rows it has in the middle of
the log (at least :math:`p + 2`) and shifts inwards. A polynomial of degree
:math:`\le p` is reproduced exactly at every row, ends included.
"""

from __future__ import annotations

import numpy as np

from rovo.observers.base import Parameter
from rovo.smoothers.base import LinearSmoother, smoother

DEGREE = Parameter("degree", "", "degree p of the local polynomial (>= 2: it gives the acceleration)", default=3,
                   low=2, high=6, integer=True, log_scale=False, per_joint=False, minimum=2, maximum=10)
HALF_WIDTH = Parameter("half_width", "s", "half-width h of the window: the rows with |t_k - t_i| <= h", default=0.05,
                       low=5e-3, high=1.0)


def windows(t: np.ndarray, h: float, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """First and one-past-last row of each row's window (module docstring); ``ValueError`` if the log has too few rows."""
    N = t.size
    width = max(int(np.searchsorted(t, t[N // 2] + h, side="right") - np.searchsorted(t, t[N // 2] - h)), degree + 2)
    if width > N:
        raise ValueError(f"the log has {N} rows, fewer than the {width} a window of half_width {h:g} s and degree {degree} needs")
    lo = np.searchsorted(t, t - h, side="left")
    hi = np.searchsorted(t, t + h, side="right")
    short = hi - lo < width
    at_start = short & (lo == 0)
    at_end = short & (hi == N) & ~at_start
    return np.where(at_end, N - width, lo), np.where(at_start, width, hi)


def operators(t: np.ndarray, h: float, degree: int):
    """The sparse matrices ``(D, A)`` ``(N, N)`` of the velocity and acceleration weights (module docstring).

    The rows are grouped by window length, and each group's least-squares
    weights come from one batched pseudo-inverse of its Vandermonde matrices.
    """
    from scipy import sparse

    lo, hi = windows(t, h, degree)
    widths = hi - lo
    rows, cols, wv, wa = [], [], [], []
    for w in np.unique(widths):
        sel = np.flatnonzero(widths == w)
        idx = lo[sel, None] + np.arange(w)
        pinv = np.linalg.pinv(((t[idx] - t[sel, None]) / h)[..., None] ** np.arange(degree + 1))  # (r, p + 1, w)
        rows.append(np.repeat(sel, w))
        cols.append(idx.ravel())
        wv.append((pinv[:, 1] / h).ravel())
        wa.append((2.0 * pinv[:, 2] / h**2).ravel())
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    N = t.size
    D = sparse.csr_matrix((np.concatenate(wv), (rows, cols)), shape=(N, N))
    A = sparse.csr_matrix((np.concatenate(wa), (rows, cols)), shape=(N, N))
    return D, A


@smoother
class LocalPolynomial(LinearSmoother):
    """Centred local polynomial on the real timestamps (module docstring).

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints.
    degree : int
        Degree of the polynomial (2 to 10).
    half_width : array_like
        Half-width of the window (s) per joint, > 0.
    """

    parameters = (DEGREE, HALF_WIDTH)

    def columns(self, t, Y, joint):
        D, A = operators(t, float(self.half_width[joint]), self.degree)
        return D @ Y, A @ Y


__all__ = ["DEGREE", "HALF_WIDTH", "LocalPolynomial", "operators", "windows"]
