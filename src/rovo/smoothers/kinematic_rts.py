r"""The Rauch–Tung–Striebel smoothers of the kinematic Kalman filters (constant velocity, constant acceleration).

The forward pass is the per-joint kinematic Kalman filter of
:mod:`rovo.observers.kalman_kinematic` (a chain of :math:`p` integrators
driven by white noise of spectral density :math:`q_c`, exact discretisation
:math:`F(\Delta_i)`, :math:`Q(\Delta_i)` on each real interval, the
measurement noise :math:`R = \sigma^2 + s^2/12`, the same broad start). The
backward pass (Rauch, Tung and Striebel 1965) is

.. math::

    C_i = P_{i|i}F_{i+1}^T P_{i+1|i}^{-1}, \qquad
    x_{i|N} = x_{i|i} + C_i\,(x_{i+1|N} - x_{i+1|i}),

the mean of the state given every row (the exact conditional mean of the
linear-Gaussian model, ``tests/smoothers``). The gains depend on the
timestamps and the parameters only, so the smoother is linear in the
positions; many columns are smoothed with one covariance recursion. The
acceleration is the smoothed third state (CA) or the differences of the
smoothed velocity on the real timestamps (CV).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from rovo.observers._kinematic import taylor_matrix
from rovo.observers.kalman_kinematic import INITIAL_ACCELERATION_STD, INITIAL_VELOCITY_STD, KalmanCA, KalmanCV, process_noise
from rovo.smoothers.base import LinearSmoother, gradient, smoother


def kinematic_rts(t: np.ndarray, Y: np.ndarray, order: int, q_c: float, R: float) -> np.ndarray:
    """The smoothed states ``(N, order + 1, K)`` of the columns ``Y`` ``(N, K)`` (module docstring)."""
    N, K = Y.shape
    m = order + 1
    X = np.zeros((m, K))
    X[0] = Y[0]
    P = np.diag([R, INITIAL_VELOCITY_STD**2, INITIAL_ACCELERATION_STD**2][:m])
    post, prior = np.empty((N, m, K)), np.empty((N, m, K))
    gains = np.empty((N, m, m))
    P_post = P
    for i in range(N):
        if i:
            F = taylor_matrix(t[i] - t[i - 1], m)
            X, P = F @ X, F @ P_post @ F.T + q_c * process_noise(t[i] - t[i - 1], order)
            gains[i - 1] = np.linalg.solve(P, F @ P_post).T  # C_{i-1} = P_{i-1|i-1} F^T P_{i|i-1}^{-1}
        prior[i] = X
        k = P[:, 0] / (P[0, 0] + R)
        X = X + k[:, None] * (Y[i] - X[0])[None, :]
        P_post = P - np.outer(k, P[0])
        P_post = 0.5 * (P_post + P_post.T)
        post[i] = X
    out = np.empty_like(post)
    out[-1] = post[-1]
    for i in range(N - 2, -1, -1):
        out[i] = post[i] + gains[i] @ (out[i + 1] - prior[i + 1])
    return out


class _KinematicRts(LinearSmoother):
    """The RTS smoother of a kinematic Kalman filter of :attr:`order` integrators (module docstring)."""

    order: ClassVar[int] = 1

    def derive(self) -> None:
        """Refuse a joint with no measurement noise."""
        if np.any(self.sigma**2 + self.quantum**2 / 12.0 <= 0):
            raise ValueError("sigma and quantum are both 0 on some joint: the measurement noise R must be > 0")

    def columns(self, t, Y, joint):
        R = float(self.sigma[joint] ** 2 + self.quantum[joint] ** 2 / 12.0)
        states = kinematic_rts(t, Y, self.order, float(self.q_c[joint]), R)
        v = states[:, 1]
        return v, (states[:, 2] if self.order >= 2 else gradient(v, t))


@smoother
class KalmanCVRts(_KinematicRts):
    """RTS smoother of the constant-velocity Kalman filter per joint (parameters as :class:`~rovo.observers.KalmanCV`)."""

    order = 1
    parameters = KalmanCV.parameters


@smoother
class KalmanCARts(_KinematicRts):
    """RTS smoother of the constant-acceleration Kalman filter per joint (parameters as :class:`~rovo.observers.KalmanCA`)."""

    order = 2
    parameters = KalmanCA.parameters


__all__ = ["KalmanCARts", "KalmanCVRts", "kinematic_rts"]
