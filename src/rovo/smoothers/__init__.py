"""Offline (non-causal) velocity and acceleration: smoothers that use the whole log, and their truth-free choice.

Every estimator of :mod:`rovo.observers` is causal; a smoother uses the rows
after :math:`i` as well as those before (:mod:`rovo.smoothers.base`). The
registered smoothers:

* ``butterworth`` — zero-phase Butterworth low-pass and differences;
* ``local-polynomial`` — centred local polynomial on the real timestamps;
* ``kalman-cv-rts``, ``kalman-ca-rts`` — the RTS pass of the kinematic Kalman filters;
* ``ekf-rts``, ``ekf-disturbance-rts`` — the RTS pass of the extended Kalman
  filter (ROS2 prediction) on the arm's model, without and with a torque
  disturbance state.

:func:`rovo.smoothers.offline.estimate_offline` runs one, or with ``"auto"``
the truth-free choice per joint (:mod:`rovo.smoothers.criterion`,
:mod:`rovo.smoothers.selection`).
"""

from __future__ import annotations

from rovo.smoothers.base import LinearSmoother, ModelBasedSmoother, ModelFreeSmoother, Smoothed, Smoother
from rovo.smoothers.butterworth import ZeroPhaseButterworth
from rovo.smoothers.ekf_rts import EkfDisturbanceRts, EkfRts
from rovo.smoothers.kinematic_rts import KalmanCARts, KalmanCVRts
from rovo.smoothers.local_polynomial import LocalPolynomial
from rovo.smoothers.registry import SMOOTHERS, SmootherSpec, get, register

register("butterworth", ZeroPhaseButterworth, "zero-phase Butterworth low-pass, then differences on the real timestamps")
register("local-polynomial", LocalPolynomial, "centred local polynomial (Savitzky-Golay) on the real timestamps")
register("kalman-cv-rts", KalmanCVRts, "RTS smoother of the constant-velocity Kalman filter per joint")
register("kalman-ca-rts", KalmanCARts, "RTS smoother of the constant-acceleration Kalman filter per joint")
register("ekf-rts", EkfRts, "RTS smoother of the extended Kalman filter (ROS2 prediction) on the arm's model")
register("ekf-disturbance-rts", EkfDisturbanceRts,
         "RTS smoother of the extended Kalman filter with a random-walk torque disturbance state (ROS2 prediction)")

__all__ = ["SMOOTHERS", "EkfDisturbanceRts", "EkfRts", "KalmanCARts", "KalmanCVRts", "LinearSmoother", "LocalPolynomial",
           "ModelBasedSmoother", "ModelFreeSmoother", "Smoothed", "Smoother", "SmootherSpec", "ZeroPhaseButterworth",
           "get", "register"]
