r"""PD control with gravity compensation, thesis (3.6) and (3.11b).

.. math::

    \tau = -K_p(q_n - q_d) - K_d\,\hat v + g(q_n)

With :math:`\hat v` from the reduced-order observer this is (3.6) (the thesis
prints :math:`\dot{\tilde q}`; :math:`K_d` multiplies the estimate
:math:`\hat x`). With :math:`\hat v = \dot q_f` from the filtered difference
(3.11a, c) it is the filtered PD controller (3.11b): the law is the same and
the estimator differs, so both are this one function.
"""

from __future__ import annotations

import numpy as np

from rovo.control.gains import FeedbackLaw
from rovo.observers.reference import Reference


class PDGravity(FeedbackLaw):
    """Set-point PD + gravity law. ``K_p`` (N m/rad), ``K_d`` (N m s/rad), each ``(n,)`` or batched."""

    def __call__(self, q_n: np.ndarray, v_hat: np.ndarray, ref: Reference) -> np.ndarray:
        """Torque (N m) from measured position, velocity estimate and reference."""
        return -self.K_p * (q_n - ref.q) - self.K_d * v_hat + self.model.g(q_n)
