r"""The model-based smoother: the extended Kalman filter's Rauch–Tung–Striebel pass.

The forward pass is the extended Kalman filter of :mod:`rovo.observers.ekf`
with the second-order L-stable prediction (ROS2): state :math:`(q, v)` or
:math:`(q, v, d)` with a random-walk torque disturbance, the logged torque
:math:`\tau_{i-1}` held over each real interval, the torque error
:math:`\sigma_\tau` as process noise. It stores the posterior
:math:`(s_{i|i}, P_{i|i})`, the prior :math:`(s_{i+1|i}, P_{i+1|i})` and the
transition :math:`\Phi_{i+1}` (the ROS2 step's stability function at the
Jacobian, :func:`rovo.observers.ekf.ros2_transition`), and the backward pass
is the extended RTS smoother linearised about the filtered trajectory,

.. math::

    C_i = P_{i|i}\Phi_{i+1}^T P_{i+1|i}^{-1}, \qquad
    s_{i|N} = s_{i|i} + C_i\,(s_{i+1|N} - s_{i+1|i}).

On a linear model it is the exact conditional mean of the ROS2-discretised
linear-Gaussian model (``tests/smoothers``). The acceleration at row
:math:`i` is the model's, :math:`a(q_{i|N}, v_{i|N}, \tau_i + d_{i|N})`.
The filter starts from :math:`q = y_0`, :math:`v` the first difference,
with the standard deviations ``sigma_q`` and ``v0_std``.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cached_property
from typing import ClassVar

import numpy as np

from rovo.models.base import ArmModel
from rovo.observers.ekf import (D0_STD, SIGMA_D, SIGMA_Q, SIGMA_TAU, SUBSTEPS, V0_STD, EkfState, ExtendedKalmanDisturbanceFilter,
                                ExtendedKalmanFilter, measurement_update)
from rovo.smoothers.base import ModelBasedSmoother, Smoothed, smoother

#: Two ROS2 steps per period by default offline: the smoother's error on an exact model is then a quarter of
#: one step's (0.0016 / 0.0054 against 0.0060 / 0.018 deg/s on the PUMA 2-DOF at 250 Hz), for twice the cost.
STEPS = replace(SUBSTEPS, default=2)


def rts_pass(post: np.ndarray, prior: np.ndarray, P_post: np.ndarray, P_prior: np.ndarray, Phi: np.ndarray) -> np.ndarray:
    r"""The smoothed means ``(N, ..., m)`` from the forward pass's (module docstring); row ``i`` of ``prior``, ``P_prior``, ``Phi`` is the step into row ``i``."""
    out = np.empty_like(post)
    out[-1] = post[-1]
    for i in range(post.shape[0] - 2, -1, -1):
        gain_t = np.linalg.solve(P_prior[i + 1], Phi[i + 1] @ P_post[i])  # C_i^T
        out[i] = post[i] + np.einsum("...ji,...j->...i", gain_t, out[i + 1] - prior[i + 1])
    return out


@smoother
class EkfRts(ModelBasedSmoother):
    """The extended Kalman filter (ROS2 prediction) and its RTS pass (module docstring).

    Parameters
    ----------
    model : ArmModel
        The arm's model, with forward-dynamics derivatives (URDF arms, the
        planar arms, the servo, an identified ``model.json``).
    sigma_tau, sigma_q, v0_std, steps_per_period
        As :class:`~rovo.observers.ExtendedKalmanFilter` (``steps_per_period`` default 2).
    """

    filter_class: ClassVar[type] = ExtendedKalmanFilter
    parameters = (SIGMA_TAU, SIGMA_Q, V0_STD, STEPS)

    model: ArmModel

    @cached_property
    def filter(self) -> ExtendedKalmanFilter:
        """The forward filter (ROS2 prediction)."""
        keywords = {p.name: getattr(self, p.name) for p in self.parameters}
        return self.filter_class(self.model, prediction="ros2", **keywords)

    def derive(self) -> None:
        """Fail early, naming the model, if it has no derivatives."""
        self.filter  # noqa: B018 (builds it, and the filter checks the model)

    def forward(self, t, q, tau) -> tuple[np.ndarray, ...]:
        """The forward pass: posterior and prior means and covariances and the transitions, row first ``(N, ..., ·)``."""
        f, N = self.filter, t.size
        q, tau = np.moveaxis(q, -2, 0), np.moveaxis(tau, -2, 0)
        state = f.init(q[0], (q[1] - q[0]) / (t[1] - t[0]))
        m = f.state_size
        post, prior = np.empty((N,) + state.x.shape), np.empty((N,) + state.x.shape)
        P_post, P_prior = np.empty((N,) + state.P.shape), np.empty((N,) + state.P.shape)
        Phi = np.empty_like(P_post)
        post[0], P_post[0], prior[0], P_prior[0], Phi[0] = state.x, state.P, state.x, state.P, np.eye(m)
        with np.errstate(all="ignore"):
            for i in range(1, N):
                (x_pred, P_pred), Phi[i] = f.prior(state, tau[i - 1], t[i] - t[i - 1])
                prior[i], P_prior[i] = x_pred, P_pred
                state = EkfState(*measurement_update(x_pred, P_pred, q[i], f.sigma_q**2))
                post[i], P_post[i] = state.x, state.P
        if not (np.all(np.isfinite(post)) and np.all(np.isfinite(P_post))):
            bad = int(np.argmax(~np.isfinite(post).reshape(N, -1).all(axis=1)))
            raise FloatingPointError(f"the {type(self).__name__} forward pass became non-finite at row {bad} (t = {t[bad]:.6g} s)")
        return post, prior, P_post, P_prior, Phi

    def _smooth(self, t, q, tau) -> Smoothed:
        n = self.n_dof
        states = rts_pass(*self.forward(t, q, tau))
        qs, vs = states[..., :n], states[..., n:2 * n]
        torque = np.moveaxis(tau, -2, 0) + (states[..., 2 * n:3 * n] if self.filter.disturbance else 0.0)
        a = self.model.fdyn(qs, vs, torque)
        return Smoothed(np.moveaxis(vs, 0, -2), np.moveaxis(np.asarray(a, dtype=float), 0, -2))


@smoother
class EkfDisturbanceRts(EkfRts):
    """The EKF with a random-walk torque disturbance state (ROS2 prediction) and its RTS pass.

    Parameters
    ----------
    model, sigma_tau, sigma_q, v0_std
        As :class:`EkfRts`.
    sigma_d, d0_std
        As :class:`~rovo.observers.ExtendedKalmanDisturbanceFilter`.
    """

    filter_class: ClassVar[type] = ExtendedKalmanDisturbanceFilter
    parameters = (SIGMA_TAU, SIGMA_Q, V0_STD, STEPS, SIGMA_D, D0_STD)


__all__ = ["EkfDisturbanceRts", "EkfRts", "rts_pass"]
