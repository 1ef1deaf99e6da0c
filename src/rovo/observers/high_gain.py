r"""Linear high-gain observer per joint, sampled exactly.

Each joint is a chain of :math:`r + 1` integrators (``order`` :math:`= r`:
the number of derivatives estimated), observed through its position,

.. math::

    \dot{\hat x} = A\hat x + H\,(q - \hat x_0), \qquad
    \hat x = (\hat q, \hat v, \dots, \hat q^{(r)}), \qquad
    H_j = \frac{\alpha_j}{\varepsilon^j}, \quad j = 1, \dots, r + 1,

with :math:`A` the shift (:math:`\dot{\hat x}_{j} = \hat x_{j+1}` besides the
correction) and :math:`\alpha_j = \binom{r+1}{j}`, the binomial pole
placement: the error :math:`\tilde x = x - \hat x` of a motion with
:math:`q^{(r+1)} = 0` obeys :math:`\dot{\tilde x} = M\tilde x`,
:math:`M = A - He_0^T`, whose characteristic polynomial is
:math:`(s + 1/\varepsilon)^{r+1}`: every error pole at :math:`-1/\varepsilon`,
no overshoot of the slowest mode, bandwidth :math:`\approx 1/\varepsilon`.
The time constant :math:`\varepsilon` (s) is the one tuning knob: smaller
follows faster motions and passes more noise (the velocity's noise gain
grows as :math:`\varepsilon^{-3/2}` for :math:`r = 1`).

Exact sampling (any ε, any period)
----------------------------------

Between samples the position is taken as the straight line through
:math:`q(i-1)` and :math:`q(i)` (a first-order hold; a zero-order hold of
:math:`q` would bias the estimate of a ramp), and the observer is
integrated exactly over the sample's own period :math:`\Delta_i`. For the
line :math:`p(t)` with slope :math:`s_i = [q(i) - q(i-1)]/\Delta_i`, the state
:math:`x_p = (p, s_i, 0, \dots)` is itself a trajectory of the chain and
:math:`x_0 = p`, so :math:`x_p - \hat x` obeys :math:`\dot{\tilde x} = M\tilde x`
exactly and

.. math::

    \hat x(i) = x_p(t_i) - \Phi(\Delta_i)\,[x_p(t_{i-1}) - \hat x(i-1)], \qquad
    \Phi(\Delta) = e^{M\Delta}, \qquad \hat v(i) = \hat x_1(i).

Because every eigenvalue of :math:`M` is :math:`-1/\varepsilon`,
:math:`N = M + I/\varepsilon` is nilpotent and the matrix exponential is a
finite sum, computed in closed form at every period (no ``expm``, no cache):

.. math::

    \Phi(\Delta) = e^{-\Delta/\varepsilon}\sum_{k=0}^{r} \frac{N^k \Delta^k}{k!}
                 = S^{-1}\Big[e^{-\tau}\sum_{k=0}^{r} \frac{N_1^k\tau^k}{k!}\Big] S,
    \qquad \tau = \Delta/\varepsilon, \quad S = \mathrm{diag}(1, \varepsilon, \dots, \varepsilon^r),

with :math:`N_1` the matrix of :math:`\varepsilon = 1`. The update is stable
for every :math:`\varepsilon, \Delta > 0` (its eigenvalues are
:math:`e^{-\Delta/\varepsilon}`, the continuous poles sampled) and exact at
the samples for a ramp (after the error's transient, to rounding); for
:math:`r \ge 2` a motion of degree 2 or more is followed with the small
error of the line between samples.

**Start.** :math:`\hat x(0) = (q_0, v_0, 0, \dots)`.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import NamedTuple

import numpy as np

from rovo._compiled import steps
from rovo.observers.base import Estimate, ModelFreeEstimator, Parameter, estimator
from rovo.observers.scalar_stream import ScalarStream, per_joint_floats

#: Largest observer order (derivatives estimated).
MAX_ORDER = 4


def binomial_coefficients(order: int) -> np.ndarray:
    r""":math:`\alpha_j = \binom{r+1}{j}`, :math:`j = 1, \dots, r + 1`: the gains of :math:`(s + 1)^{r+1}` at ε = 1."""
    return np.array([math.comb(order + 1, j) for j in range(1, order + 2)], dtype=float)


def error_matrix(order: int, eps=1.0) -> np.ndarray:
    r"""The error dynamics :math:`M = A - He_0^T` (shape ``(r + 1, r + 1)``) for time constant ``eps`` (s)."""
    size = order + 1
    M = np.diag(np.ones(size - 1), 1)
    M[:, 0] = -binomial_coefficients(order) / float(eps) ** np.arange(1, size + 1)
    return M


def _exp_terms(order: int) -> np.ndarray:
    r""":math:`N_1^k/k!`, :math:`k = 0..r`, shape ``(r + 1,) * 3``: :math:`e^{M_1\tau} = e^{-\tau}\sum_k \tau^k N_1^k/k!`."""
    size = order + 1
    N1 = error_matrix(order, 1.0) + np.eye(size)
    out = [np.eye(size)]
    for k in range(1, size):
        out.append(out[-1] @ N1 / k)
    return np.stack(out)


class HighGainState(NamedTuple):
    """The observer's state ``x`` ``(..., n, r + 1)`` (q̂, v̂, ...) and the last measurement ``q_prev`` ``(..., n)``."""

    x: np.ndarray
    q_prev: np.ndarray


@estimator
class HighGain(ModelFreeEstimator):
    r"""Linear high-gain observer, binomial poles at :math:`-1/\varepsilon`, sampled exactly, batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    eps : array_like
        Time constant :math:`\varepsilon` (s), > 0, per joint (leading axes: a batch).
    order : int
        Derivatives estimated :math:`r`, 1 to 4: the state is
        :math:`(\hat q, \hat v)` for 1, :math:`(\hat q, \hat v, \hat a)` for 2, ...
    """

    needs_torque = False
    parameters = (
        Parameter("eps", "s", "time constant: every error pole at -1/eps", default=0.02, low=1e-3, high=1.0),
        Parameter("order", "", "derivatives estimated r (integer): states q, v, ..., q^(r)",
                  default=2, low=1, high=3, per_joint=False, log_scale=False, integer=True, maximum=MAX_ORDER),
    )

    @cached_property
    def _scale(self) -> np.ndarray:
        r"""The diagonal of :math:`S = \mathrm{diag}(\varepsilon^j)`, shape ``(..., n, r + 1)``."""
        return self.eps[..., None] ** np.arange(self.order + 1)

    @cached_property
    def _terms(self) -> np.ndarray:
        return _exp_terms(self.order)

    def transition(self, dt) -> np.ndarray:
        r""":math:`\Phi(\Delta) = e^{M\Delta}` per joint, shape ``(..., n, r + 1, r + 1)``, in closed form."""
        tau = dt / self.eps
        powers = tau[..., None] ** np.arange(self.order + 1)  # (..., n, r + 1)
        phi1 = np.exp(-tau)[..., None, None] * np.tensordot(powers, self._terms, axes=(-1, 0))
        return phi1 * self._scale[..., None, :] / self._scale[..., :, None]

    def init(self, q0, v0=None) -> HighGainState:
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros_like(q0) if v0 is None else np.asarray(v0, dtype=float)
        shape = np.broadcast_shapes(q0.shape, v0.shape, self.eps.shape)
        x = np.zeros(shape + (self.order + 1,))
        x[..., 0] = q0
        x[..., 1] = v0
        return HighGainState(x, np.broadcast_to(q0, shape).copy())

    def step(self, state: HighGainState, q, tau_prev, dt: float, f_ext=None):
        """Exact update over ``dt``, ``q`` interpolated linearly from ``q_prev``; ``tau_prev`` is unused."""
        q = np.asarray(q, dtype=float)
        slope = (q - state.q_prev) / dt
        residual = -state.x
        residual[..., 0] += state.q_prev
        residual[..., 1] += slope
        x = -(self.transition(dt) @ residual[..., None])[..., 0]
        x[..., 0] += q
        x[..., 1] += slope
        return HighGainState(x, q.copy()), Estimate(x[..., 1])


class _HighGainStream(ScalarStream):
    """The streaming form: per joint ``[x_0..x_r, scratch_0..scratch_r, q_prev]`` and :func:`rovo._compiled.steps.high_gain_step`."""

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        self._eps = per_joint_floats(estimator.eps, self.n_dof)
        self._scales = np.broadcast_to(estimator._scale, (self.n_dof, estimator.order + 1)).tolist()
        self._terms = estimator._terms.ravel().tolist()

    def _start(self, q0, v0):
        size = self.estimator.order + 1
        v0 = v0 or [0.0] * self.n_dof
        return [[q, v] + [0.0] * (2 * size - 2) + [q] for q, v in zip(q0, v0)]

    def _advance(self, joints, q, dt):
        r, step, terms = self.estimator.order, steps.high_gain_step, self._terms
        new, v = [], []
        for x, qi, eps, scale in zip(joints, q, self._eps, self._scales):
            x = list(x)
            v.append(step(x, r, x[-1], qi, dt, eps, scale, terms))
            x[-1] = qi
            new.append(x)
        return new, v

    def _arrays(self, joints) -> HighGainState:
        size = self.estimator.order + 1
        x = np.array(joints)
        return HighGainState(x[:, :size], x[:, -1].copy())


HighGain.streaming = _HighGainStream


__all__ = ["MAX_ORDER", "HighGain", "HighGainState", "binomial_coefficients", "error_matrix"]
