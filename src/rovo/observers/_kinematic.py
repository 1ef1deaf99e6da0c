r"""Pieces shared by the model-free kinematic estimators (Kalman, Levant, Savitzky–Golay, high gain).

* :func:`integer_parameter` — an integer keyword (a window, an order, a
  degree) that the command line may give as ``2.0``;
* :func:`taylor_matrix` — the transition matrix of a chain of integrators,
  :math:`F_{ij}(\Delta) = \Delta^{j-i}/(j-i)!` for :math:`j \ge i`, which
  propagates :math:`(f, \dot f, \dots, f^{(m)})` of a polynomial of degree
  :math:`\le m` exactly over a step :math:`\Delta`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from numbers import Real

import numpy as np

from rovo._util.checks import per_joint


def integer_parameter(value, name: str, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``; an integral float (``2.0``, from the command line) is accepted."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if not math.isfinite(float(value)) or float(value) != int(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an integer {span}, got {out}")
    return out


def nonnegative_per_joint(value, name: str, n: int) -> np.ndarray:
    """A per-joint quantity >= 0, broadcast to ``(..., n)`` (:func:`rovo._util.checks.per_joint`)."""
    return per_joint(value, name, n, allow_zero=True)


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


__all__ = ["integer_parameter", "nonnegative_per_joint", "taylor_matrix"]
