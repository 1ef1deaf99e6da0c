r"""The reduced-order velocity observer of thesis 3.2, (3.2)–(3.4).

.. math::

    \dot{\hat x} = \psi(q, \hat x, \tau) + K(\dot q - \hat x), \qquad
    \psi = H^{-1}(q)\,[\tau - C(q, \hat x)\hat x - F\hat x - g(q)]      \quad (3.2)

:math:`\psi` is the model's forward dynamics at the *estimated* velocity. The
unmeasured :math:`\dot q` enters only through its integral, the measured
position, so one sample advances the estimate by

.. math::

    \hat x(i) = a\,\hat x(i-1) + b_\psi\,\psi(i-1) + b_q\,[q(i) - q(i-1)],

with, per joint of gain :math:`k` and period :math:`\Delta`,

* ``"euler"`` — Euler's rule (3.4a): :math:`a = 1 - k\Delta`,
  :math:`b_\psi = \Delta`, :math:`b_q = k`. Stable only for :math:`k\Delta < 2`.
* ``"zoh"`` — the exact solution of the linear part
  :math:`\dot{\hat x} = -k\hat x + u` over one period with :math:`u =
  \psi(i-1) + k[q(i) - q(i-1)]/\Delta` held (zero-order hold):
  :math:`a = e^{-k\Delta}`, :math:`b_\psi = \Delta\varphi`,
  :math:`b_q = k\varphi`, :math:`\varphi = (1 - e^{-k\Delta})/(k\Delta)`.
  Stable for every :math:`k > 0`; equal to Euler to first order in
  :math:`k\Delta`. It is the library default; the thesis studies use Euler.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._checks import choice, explicit_step_stable, positive_gain
from ..models.base import ArmModel
from .streaming import StreamingEstimator

DISCRETISATIONS = ("euler", "zoh")


def update_coefficients(K, dt, discretisation: str):
    """Coefficients ``(a, b_psi, b_q)`` of one observer update (module docstring).

    ``K`` may be a float, a sequence or an array; the result has its shape.
    """
    K = np.asarray(K, dtype=float)
    kdt = K * dt
    if discretisation == "euler":
        return 1.0 - kdt, np.full_like(K, dt), K
    phi = -np.expm1(-kdt) / kdt
    return np.exp(-kdt), dt * phi, K * phi


class ReducedOrderState(NamedTuple):
    """State of the observer: estimate x̂(i) and the position q(i) it was updated with."""

    x_hat: np.ndarray
    q_prev: np.ndarray


@dataclass(frozen=True)
class ReducedOrder:
    """Functional form of the reduced-order observer (batched).

    Parameters
    ----------
    model : ArmModel
        The arm's model; its ``fdyn`` is ψ.
    K : array_like, shape (n,) or (..., n)
        Observer gains (1/s), > 0; leading axes are a batch of gain sets.
    discretisation : {"zoh", "euler"}
        Update rule (module docstring).
    """

    model: ArmModel
    K: np.ndarray
    discretisation: str = "zoh"

    def __post_init__(self):
        object.__setattr__(self, "K", positive_gain(self.K, "K", self.model.n_dof))
        choice(self.discretisation, "discretisation", DISCRETISATIONS)

    def init(self, q0, v0=None) -> ReducedOrderState:
        """State at the first sample: position ``q0``, estimate ``v0`` (default 0)."""
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros_like(q0) if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), q0.shape).copy()
        return ReducedOrderState(v0, q0.copy())

    def check_dt(self, dt: float) -> None:
        """Reject a period at which the Euler update (3.4) diverges (``K dt >= 2``)."""
        if self.discretisation == "euler":
            explicit_step_stable(self.K, dt, "K", "use discretisation='zoh' or a smaller K or dt")

    def step(self, state: ReducedOrderState, q, tau_prev, dt: float):
        """One update (3.4a) or its ZOH form; returns ``(new_state, x_hat)``."""
        self.check_dt(dt)
        psi = self.model.fdyn(state.q_prev, state.x_hat, tau_prev)
        a, b_psi, b_q = update_coefficients(self.K, dt, self.discretisation)
        x_hat = a * state.x_hat + b_psi * psi + b_q * (q - state.q_prev)
        return ReducedOrderState(x_hat, np.array(q, dtype=float)), x_hat


class ReducedOrderObserver(StreamingEstimator):
    """Streaming reduced-order observer for a control loop.

    >>> import rovo
    >>> model = rovo.models.load("puma560-2dof")
    >>> obs = rovo.ReducedOrderObserver(model, K=[20, 20], dt=0.004)
    >>> obs.reset([0.1, 0.2])
    array([0., 0.])
    >>> v_hat = obs.update([0.1, 0.2], [30.0, 8.0])

    Parameters
    ----------
    model : ArmModel
        The arm's model.
    K : array_like, shape (n,)
        Observer gains (1/s), > 0.
    dt : float
        Sampling period Δ (s); ``update(..., dt=...)`` overrides it per sample.
    discretisation : {"zoh", "euler"}
        ``"zoh"`` (default, stable for any gain) or the thesis's Euler (3.4).

    Notes
    -----
    ``update`` runs on plain floats through the model's ``fdyn_point``, so one
    sample costs a few microseconds on the analytic models; it agrees with the
    batched :class:`ReducedOrder` to rounding.
    """

    needs_torque = True

    def __init__(self, model: ArmModel, K, dt: float, *, discretisation: str = "zoh"):
        functional = ReducedOrder(model, K, discretisation)
        if functional.K.ndim != 1:
            raise ValueError(f"K must have shape ({model.n_dof},) for a streaming observer, got {functional.K.shape}")
        super().__init__(functional, dt)
        self._K = functional.K.tolist()
        self._coef_dt = None
        self._x: list[float] = []
        self._q: list[float] = []

    @property
    def state(self) -> ReducedOrderState | None:
        if not self._ready:
            return None
        return ReducedOrderState(np.array(self._x), np.array(self._q))

    def reset(self, q0, v0=None) -> np.ndarray:
        v_hat = super().reset(q0, v0)
        self._x = self._state.x_hat.tolist()
        self._q = self._state.q_prev.tolist()
        return v_hat

    def _coefficients(self, dt: float):
        if dt != self._coef_dt:
            self.estimator.check_dt(dt)
            a, b_psi, b_q = update_coefficients(self._K, dt, self.estimator.discretisation)
            self._coef = list(zip(a.tolist(), b_psi.tolist(), b_q.tolist()))
            self._coef_dt = dt
        return self._coef

    def update(self, q, tau_prev=None, *, dt: float | None = None) -> np.ndarray:
        q, tau_prev, dt = self._check_update(q, tau_prev, dt)
        psi = self.estimator.model.fdyn_point(self._q, self._x, tau_prev)
        self._x = [
            a * x + b_psi * p + b_q * (qi - qp)
            for (a, b_psi, b_q), x, p, qi, qp in zip(self._coefficients(dt), self._x, psi, q, self._q)
        ]
        self._q = q
        return np.array(self._x)


__all__ = ["ReducedOrder", "ReducedOrderObserver", "ReducedOrderState", "update_coefficients", "DISCRETISATIONS"]
