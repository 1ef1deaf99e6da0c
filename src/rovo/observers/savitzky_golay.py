r"""Causal Savitzky–Golay differentiator on the samples' own timestamps, per joint.

At sample *i* a polynomial of degree :math:`d` (``degree``) is fitted by
least squares to the last :math:`N` (``window``) samples
:math:`(t_k, q(k))`, :math:`k = i - N + 1, \dots, i`, at their real times
(variable periods from the log), and the velocity is the fit's slope at the
newest sample:

.. math::

    \hat c = \arg\min_c \sum_{k} \Big[q(k) - \sum_{j=0}^{d} c_j P_j(u_k)\Big]^2, \qquad
    \hat v(i) = \frac{1}{h}\sum_{j=0}^{d} \hat c_j P_j'(1) = \frac{1}{h}\sum_j \hat c_j\,\frac{j(j+1)}{2},

with time centred and scaled onto :math:`[-1, 1]`,
:math:`u_k = (t_k - \bar t)/h`, :math:`\bar t` the middle of the window and
:math:`h` its half-length, and the Legendre polynomials :math:`P_j` as the
basis: the design matrix is then well conditioned for any period and any
degree used here (monomials of raw times would not be). The estimate is a
weighted sum :math:`\hat v(i) = \sum_k w_k q(k)` whose weights depend on the
times only, so one small QR factorisation per sample serves every joint and
every batch entry. On a uniform grid the weights are those of
``scipy.signal.savgol_coeffs(N, d, deriv=1, delta=dt, pos=N - 1, use="dot")``.

The fit is exact for a polynomial of degree :math:`\le d` (any timestamps);
its lag for a smooth motion grows with the window and shrinks with the
degree, its noise gain the other way round (about
:math:`\sigma\sqrt{12}/(N^{3/2}\Delta)` for :math:`d = 1`).

**Start.** Until :math:`N` samples exist the fit uses those there are, with
the degree lowered to (samples − 1) while there are too few for :math:`d`:
the first update is the backward difference. ``v0`` is only the estimate of
the first sample.

The state is a ring buffer of the last :math:`N` samples (positions per
joint and their ages :math:`t_i - t_k`), the index of the newest slot and
the number of filled slots.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rovo._compiled import steps
from rovo.observers.base import Estimate, ModelFreeEstimator, Parameter, estimator
from rovo.observers.scalar_stream import ScalarStream


def slope_weights(ages, degree: int) -> np.ndarray:
    r"""Weights :math:`w`, :math:`\hat v = \sum_k w_k q(k)`: the slope at age 0 of the least-squares polynomial.

    Parameters
    ----------
    ages : ndarray, shape (N,)
        :math:`t_i - t_k` (s) of the samples, >= 0, the newest at 0; at least
        ``degree + 1`` distinct values.
    degree : int
        Degree of the fitted polynomial, >= 1.
    """
    ages = np.asarray(ages, dtype=float)
    half = 0.5 * float(np.max(ages))
    u = 1.0 - ages / half  # newest at +1, oldest at -1
    V = np.empty((degree + 1, u.shape[0]))  # Legendre P_j(u_k) by the three-term recurrence
    V[0] = 1.0
    V[1] = u
    for j in range(1, degree):
        V[j + 1] = ((2 * j + 1) * u * V[j] - j * V[j - 1]) / (j + 1)
    j = np.arange(degree + 1)
    g = j * (j + 1) / 2.0  # P_j'(1)
    # normal equations: the Legendre basis on [-1, 1] keeps V V^T well conditioned
    return np.linalg.solve(V @ V.T, g) @ V / half


class SavitzkyGolayState(NamedTuple):
    """Ring buffer of the last ``N`` samples.

    ``q`` ``(..., n, N)`` positions (rad); ``ages`` ``(N,)`` time since each slot's sample (s); ``head`` the
    newest slot; ``count`` the filled slots (0 .. count - 1 while the buffer fills).
    """

    q: np.ndarray
    ages: np.ndarray
    head: int
    count: int


@estimator
class SavitzkyGolay(ModelFreeEstimator):
    """Causal Savitzky–Golay differentiator on real timestamps (module docstring), batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    window : int
        Number of samples :math:`N` fitted, > ``degree``.
    degree : int
        Degree :math:`d` of the polynomial, 1 to 6.

    Notes
    -----
    The period passed to :meth:`step` is shared by every batch entry (the
    buffer's times are one vector).
    """

    needs_torque = False
    accepts_v0 = False
    parameters = (
        Parameter("window", "samples", "number of past samples fitted (the newest included)",
                  default=31, low=5, high=201, per_joint=False, log_scale=False, integer=True, minimum=2),
        Parameter("degree", "", "degree of the fitted polynomial (integer, < window)",
                  default=2, low=1, high=4, per_joint=False, log_scale=False, integer=True, maximum=6),
    )

    def derive(self) -> None:
        """Refuse a window too short for the degree."""
        if self.window <= self.degree:
            raise ValueError(f"window must be > degree (a degree-{self.degree} fit needs {self.degree + 1} samples), "
                             f"got window = {self.window}")

    def init(self, q0, v0=None) -> SavitzkyGolayState:
        q0 = np.asarray(q0, dtype=float)
        buf = np.zeros(q0.shape + (self.window,))
        buf[..., 0] = q0
        return SavitzkyGolayState(buf, np.zeros(self.window), 0, 1)

    def step(self, state: SavitzkyGolayState, q, tau_prev, dt: float, f_ext=None):
        """Store ``q`` in the buffer and fit the window (module docstring); ``tau_prev`` is unused."""
        N = self.window
        head = (state.head + 1) % N
        count = min(state.count + 1, N)
        ages = state.ages + dt
        ages[head] = 0.0
        buf = state.q.copy()
        buf[..., head] = q
        # slots 0 .. count-1 are filled (the buffer fills from slot 0); all of them once full
        w = slope_weights(ages[:count], min(self.degree, count - 1))
        v_hat = buf[..., :count] @ w
        return SavitzkyGolayState(buf, ages, head, count), Estimate(v_hat)


class _SavitzkyGolayStream(ScalarStream):
    """The streaming form: ``[ages, head, count, buffers per joint]`` as lists, weights by :func:`rovo._compiled.steps.sg_weights`."""

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        size, d1 = estimator.window, estimator.degree + 1
        self._scratch = ([[0.0] * size for _ in range(d1)], [[0.0] * d1 for _ in range(d1)], [0.0] * d1, [0.0] * size)

    def _start(self, q0, v0):
        size = self.estimator.window
        return [[0.0] * size, 0, 1, [[q] + [0.0] * (size - 1) for q in q0]]

    def _advance(self, joints, q, dt):
        ages, head, count, bufs = joints
        size = self.estimator.window
        head, count = (head + 1) % size, min(count + 1, size)
        ages = [a + dt for a in ages]
        ages[head] = 0.0
        bufs = [list(b) for b in bufs]
        for b, qi in zip(bufs, q):
            b[head] = qi
        V, A, g, w = self._scratch
        steps.sg_weights(ages, count, min(self.estimator.degree, count - 1), V, A, g, w)
        v = [sum(b[k] * w[k] for k in range(count)) for b in bufs]
        return [ages, head, count, bufs], v

    def _flat(self, joints) -> list:
        return joints[0] + [x for b in joints[3] for x in b]

    def _arrays(self, joints) -> SavitzkyGolayState:
        ages, head, count, bufs = joints
        return SavitzkyGolayState(np.array(bufs), np.array(ages), head, count)


SavitzkyGolay.streaming = _SavitzkyGolayStream


__all__ = ["SavitzkyGolay", "SavitzkyGolayState", "slope_weights"]
