r"""Trajectory controllers of thesis 3.4 and 3.6.4.

Model-based tracking with the observer (3.8):

.. math::

    \tau = H(q)\ddot q_d + C(q, \hat x)\dot q_d + F\dot q_d + g(q)
           - K_d(\hat x - \dot q_d) - K_p\tilde q, \qquad \tilde q = q_n - q_d

Computed torque with a filtered velocity (3.6.4):

.. math::

    \tau = H(q_n)[\ddot q_d - K_d(\dot q_f - \dot q_d) - K_p(q_n - q_d)]
           + C(q_n, \dot q_f)\dot q_d + F\dot q_f + g(q_n)

Positions in the model terms are the measured :math:`q_n`; the robot's true
position is never available to a controller.
"""

from __future__ import annotations

import numpy as np

from rovo.models.base import matvec
from rovo.control.gains import FeedbackLaw
from rovo.observers.reference import Reference


class ModelBasedTracking(FeedbackLaw):
    """The observer-based tracking law (3.8). ``K_p`` (N m/rad), ``K_d`` (N m s/rad)."""

    def __call__(self, q_n, v_hat, ref: Reference) -> np.ndarray:
        m = self.model
        feedforward = matvec(m.H(q_n), ref.a) + matvec(m.C(q_n, v_hat), ref.v) + ref.v @ m.F.T + m.g(q_n)
        return feedforward - self.K_d * (v_hat - ref.v) - self.K_p * (q_n - ref.q)


class ComputedTorque(FeedbackLaw):
    """Computed torque with the velocity of a filtered difference (3.6.4). ``K_p`` (1/s²), ``K_d`` (1/s)."""

    def __call__(self, q_n, v_f, ref: Reference) -> np.ndarray:
        m = self.model
        servo = ref.a - self.K_d * (v_f - ref.v) - self.K_p * (q_n - ref.q)
        return matvec(m.H(q_n), servo) + matvec(m.C(q_n, v_f), ref.v) + v_f @ m.F.T + m.g(q_n)
