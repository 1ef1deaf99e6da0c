r"""Pieces shared by the model-free kinematic estimators (Kalman, Levant, Savitzky–Golay, high gain).

* :func:`taylor_matrix` — the transition matrix of a chain of integrators,
  :math:`F_{ij}(\Delta) = \Delta^{j-i}/(j-i)!` for :math:`j \ge i`, which
  propagates :math:`(f, \dot f, \dots, f^{(m)})` of a polynomial of degree
  :math:`\le m` exactly over a step :math:`\Delta`.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np



@lru_cache(maxsize=None)
def _taylor_pattern(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents ``j - i`` (0 below the diagonal) and coefficients ``1/(j - i)!`` (0 below) of :func:`taylor_matrix`."""
    i, j = np.indices((size, size))
    upper = j >= i
    exponents = np.where(upper, j - i, 0).astype(float)
    coefficients = np.where(upper, 1.0 / np.vectorize(math.factorial)(np.abs(j - i)), 0.0)
    return exponents, coefficients


def taylor_matrix(dt, size: int) -> np.ndarray:
    r"""``F`` of shape ``(size, size)``: :math:`F_{ij} = \Delta^{j-i}/(j-i)!` above the diagonal, 0 below."""
    exponents, coefficients = _taylor_pattern(size)
    return coefficients * float(dt) ** exponents


__all__ = ["taylor_matrix"]
