r"""Levant's robust exact differentiator of arbitrary order, per joint.

Continuous form
---------------

The order-:math:`m` differentiator (Levant 2003, "Higher-order sliding
modes, differentiation and output-feedback control", Int. J. Control 76)
estimates :math:`f, \dot f, \dots, f^{(m)}` of a signal :math:`f` whose
:math:`(m+1)`-th derivative is bounded, :math:`|f^{(m+1)}| \le L`. In its
recursive form, with :math:`\lfloor x \rceil^p = |x|^p\,\mathrm{sign}(x)`,

.. math::

    \dot z_0 = v_0, \quad v_0 = -\lambda_m L^{1/(m+1)} \lfloor z_0 - f \rceil^{m/(m+1)} + z_1,

.. math::

    \dot z_j = v_j, \quad v_j = -\lambda_{m-j} L^{1/(m+1-j)} \lfloor z_j - v_{j-1} \rceil^{(m-j)/(m+1-j)} + z_{j+1},
    \quad j = 1, \dots, m-1,

.. math::

    \dot z_m = -\lambda_0 L\,\mathrm{sign}(z_m - v_{m-1}),

with Levant's coefficients :data:`LAMBDA` :math:`= (\lambda_0, \dots,
\lambda_5) = (1.1, 1.5, 2, 3, 5, 8)`. Without noise :math:`z_j = f^{(j)}`
after a finite time; with noise of size :math:`\varepsilon` the error is of
order :math:`L^{j/(m+1)}\varepsilon^{(m+1-j)/(m+1)}` (the best possible).
Since :math:`z_j - v_{j-1}` is a function of :math:`\sigma = z_0 - f` alone,
the recursive form *is* the non-recursive one

.. math::

    \dot z_j = -\tilde\lambda_{m-j} L^{(j+1)/(m+1)} \lfloor \sigma \rceil^{(m-j)/(m+1)} + z_{j+1}, \qquad
    \tilde\lambda_m = \lambda_m, \quad
    \tilde\lambda_{m-j} = \lambda_{m-j}\,\tilde\lambda_{m-j+1}^{(m-j)/(m+1-j)}

(e.g. :math:`\tilde\lambda = (1.1, 2.12, 2)` for :math:`m = 2`,
:func:`nonrecursive_gains`), which is the one implemented: every correction
depends on the one innovation :math:`\sigma`.

Discretisation
--------------

The homogeneous discrete differentiator with Taylor terms (Livne & Levant
2014, "Proper discretization of homogeneous differentiators", Automatica
50), over each sample's own period :math:`\Delta_i = t_i - t_{i-1}`
(variable), in predict-then-correct order so that the estimate of sample
*i* uses :math:`q(i)` (Livne & Levant correct with the sample at the start
of the interval; moving the correction to its end keeps the scheme
homogeneous and consistent and removes a sample of lag):

.. math::

    z^-_j = \sum_{k=j}^{m} \frac{\Delta_i^{k-j}}{(k-j)!}\, z_k(i-1), \qquad
    \sigma_i = z^-_0 - q(i),

.. math::

    z_j(i) = z^-_j - \Delta_i\,\tilde\lambda_{m-j} L^{(j+1)/(m+1)} \lfloor \sigma_i \rceil^{(m-j)/(m+1)},
    \qquad \hat v(i) = z_1(i).

Why this one and not Euler's rule: the Taylor prediction propagates a
polynomial of degree :math:`\le m` exactly, so the only discretisation
error left is that of the sliding-mode corrections, and the scheme is
homogeneous — under :math:`\Delta \to \kappa\Delta`, :math:`z_j - f^{(j)}
\to \kappa^{m+1-j}(z_j - f^{(j)})` — which keeps the continuous
differentiator's asymptotic accuracy :math:`|z_j - f^{(j)}| \le \mu_j L
\Delta^{m+1-j}` without noise. Euler's rule drops the Taylor terms: its
:math:`z_0` misses :math:`\Delta^2\ddot f/2` per step (and likewise up the
chain), which the corrections must absorb, so its error grows with the size
of :math:`\ddot f, \dots, f^{(m)}` and not with :math:`L` alone. The scheme
is explicit and costs :math:`m + 1` powers per joint and sample. It has no
stability limit on :math:`\Delta`: by homogeneity, on a polynomial a longer
period is the same error system at a larger scale.

**What it does not do.** A discrete sign is never zero, so even on a
noise-free polynomial the error does not vanish: it settles in a band of
size :math:`\mu_j L \Delta^{m+1-j}` (velocity, :math:`j = 1`:
:math:`\propto L\Delta^m`), exact only in the limit :math:`\Delta \to 0`.
With periods jittered by ±25 % the tests measure :math:`\mu_1 \approx`
1.2, 2.2, 12 and 190 for :math:`m = 1, \dots, 4` on polynomials.
Implicit discretisations remove that band at the price of a root search
per sample (e.g. Seeber 2024, "Proper implicit discretization of
arbitrary-order robust exact differentiators"); this module does not
implement them.

**Start.** :math:`z(0) = (q_0, v_0, 0, \dots)`.
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import numpy as np

from rovo._compiled import steps
from rovo.observers._kinematic import taylor_matrix
from rovo.observers.base import Estimate, ModelFreeEstimator, Parameter, estimator, integer_parameter
from rovo.observers.scalar_stream import ScalarStream

#: Levant's coefficients :math:`\lambda_0, \dots, \lambda_5` of the recursive form (Levant 2003), orders up to 5.
LAMBDA = (1.1, 1.5, 2.0, 3.0, 5.0, 8.0)

#: Largest order for which :data:`LAMBDA` is given.
MAX_ORDER = len(LAMBDA) - 1


def nonrecursive_gains(order: int) -> np.ndarray:
    r"""Coefficients :math:`(\tilde\lambda_m, \dots, \tilde\lambda_0)` of the corrections of :math:`z_0, \dots, z_m`.

    Entry *j* multiplies :math:`L^{(j+1)/(m+1)}\lfloor\sigma\rceil^{(m-j)/(m+1)}` in
    :math:`\dot z_j` (module docstring); from :data:`LAMBDA` by
    :math:`\tilde\lambda_{m-j} = \lambda_{m-j}\tilde\lambda_{m-j+1}^{(m-j)/(m+1-j)}`.
    """
    m = integer_parameter(order, "order", 1, MAX_ORDER)
    k = [LAMBDA[m]]
    for j in range(1, m + 1):
        k.append(LAMBDA[m - j] * k[-1] ** ((m - j) / (m + 1 - j)))
    return np.array(k)


class LevantState(NamedTuple):
    """The differentiator's state ``z`` ``(..., n, m + 1)``: estimates of q, v, ..., q^(m) per joint."""

    z: np.ndarray


@estimator
class Levant(ModelFreeEstimator):
    r"""Levant's arbitrary-order robust exact differentiator per joint, homogeneous discretisation, batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    L : array_like
        Bound on :math:`|q^{(m+1)}|` (rad/s^(m+1)), > 0, per joint (leading
        axes: a batch). Too small a bound loses exactness (the
        differentiator cannot follow the signal); a larger one lets more
        noise through, as :math:`L^{1/(m+1)}` for the velocity.
    order : int
        Differentiation order :math:`m`, 1 to 5 (tuned over 1 to 4): the
        differentiator assumes :math:`q^{(m+1)}` bounded and reports
        :math:`z_1` as the velocity. ``order=1`` is the super-twisting
        differentiator.
    """

    needs_torque = False
    parameters = (
        Parameter("L", "rad/s^(order+1)", "Lipschitz bound on the order-th derivative of q (|q^(order+1)| <= L)",
                  default=100.0, low=1e-1, high=1e7),
        Parameter("order", "", "differentiation order m (integer): q^(m+1) is assumed bounded by L",
                  default=2, low=1, high=4, per_joint=False, log_scale=False, integer=True, maximum=MAX_ORDER),
    )

    @cached_property
    def _gain(self) -> np.ndarray:
        r""":math:`\tilde\lambda_{m-j} L^{(j+1)/(m+1)}`, shape ``(..., n, m + 1)``."""
        m = self.order
        return nonrecursive_gains(m) * self.L[..., None] ** ((np.arange(m + 1) + 1) / (m + 1))

    @cached_property
    def _exponents(self) -> np.ndarray:
        """``m - j``, ``j = 0..m``: the powers of ``|sigma|^{1/(m+1)}`` in the corrections."""
        return (self.order - np.arange(self.order + 1)).astype(float)

    def init(self, q0, v0=None) -> LevantState:
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros_like(q0) if v0 is None else np.asarray(v0, dtype=float)
        shape = np.broadcast_shapes(q0.shape, v0.shape, self.L.shape)
        z = np.zeros(shape + (self.order + 1,))
        z[..., 0] = q0
        z[..., 1] = v0
        return LevantState(z)

    def step(self, state: LevantState, q, tau_prev, dt: float, f_ext=None):
        """Taylor prediction over ``dt``, then the corrections from ``q`` (module docstring); ``tau_prev`` is unused."""
        m = self.order
        z = state.z @ taylor_matrix(dt, m + 1).T
        sigma = z[..., 0] - np.asarray(q, dtype=float)
        root = np.abs(sigma) ** (1.0 / (m + 1))  # |sigma|^{1/(m+1)}
        powers = root[..., None] ** self._exponents  # |sigma|^{(m-j)/(m+1)}, j = 0..m
        z = z - dt * self._gain * powers * np.sign(sigma)[..., None]
        return LevantState(z), Estimate(z[..., 1])


class _LevantStream(ScalarStream):
    """The streaming form: per joint the list ``z`` and :func:`rovo._compiled.steps.levant_step` on it."""

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        self._gains = np.broadcast_to(estimator._gain, (self.n_dof, estimator.order + 1)).tolist()
        self._taylor = [0.0] * (estimator.order + 1)

    def _start(self, q0, v0):
        v0 = v0 or [0.0] * self.n_dof
        return [[q, v] + [0.0] * (self.estimator.order - 1) for q, v in zip(q0, v0)]

    def _advance(self, joints, q, dt):
        m, step, taylor = self.estimator.order, steps.levant_step, self._taylor
        steps.taylor_row(dt, m, taylor)
        new = [list(z) for z in joints]
        return new, [step(z, m, qi, dt, g, taylor) for z, qi, g in zip(new, q, self._gains)]

    def _arrays(self, joints) -> LevantState:
        return LevantState(np.array(joints))


Levant.streaming = _LevantStream


__all__ = ["LAMBDA", "MAX_ORDER", "Levant", "LevantState", "nonrecursive_gains"]
