r"""The adaptive tracking law (4.11) used with the adaptive observer and by Slotine–Li.

.. math::

    \tau = \hat H(q)\dot{\hat x}_r + \hat C(q, \hat x)x_r + \hat F x_r + \hat g(q)
           - K_d\hat s - K_p\tilde q
         = Y(q, \hat x, x_r, \dot{\hat x}_r)\,\hat\theta - K_d\hat s - K_p\tilde q,

with :math:`\tilde q = q - q_d`, :math:`x_r = \dot q_d - \tilde q`,
:math:`\dot{\hat x}_r = \ddot q_d - (\hat x - \dot q_d)`, :math:`\hat s = \hat x
- x_r` (:math:`\Lambda = I`), :math:`\hat\theta` the model's parameters with
the unknown ones replaced by the estimate. The estimate, velocity and the
position to use come from an adaptive estimator
(:class:`~rovo.observers.adaptive.AdaptiveEstimate`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

# the module, not its names: rovo.observers.adaptive imports rovo.control.reference, so when it is
# imported first this module runs while it is still half-initialised
from rovo.observers import adaptive as adaptive_observers
from rovo.control.gains import FeedbackLaw
from rovo.observers.reference import Reference

if TYPE_CHECKING:
    from rovo.observers.adaptive import AdaptiveEstimate


class AdaptiveTracking(FeedbackLaw):
    """The law (4.11). ``K_p`` (N m/rad), ``K_d`` (N m s/rad); the model needs a parameterisation."""

    takes_estimate = True

    def __call__(self, q_n, estimate: AdaptiveEstimate, ref: Reference) -> np.ndarray:
        q, v_hat = estimate.q_ctrl, estimate.v_hat
        q_err, x_r, xdot_r = adaptive_observers.tracking_reference(q, v_hat, ref)
        theta = self.model.parameterisation.with_unknown(estimate.a_hat)
        feedforward = np.einsum("...ij,...j->...i", self.model.regressor(q, v_hat, xdot_r, x_r), theta)
        return feedforward - self.K_d * (v_hat - x_r) - self.K_p * q_err
