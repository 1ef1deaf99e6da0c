r"""First-order position filter and backward difference, thesis (3.11a, c).

.. math::

    q_f(i) = q_f(i-1) - \Delta K_f\,[q_f(i-1) - q_n(i-1)], \qquad
    \dot q_f(i) = [q_f(i) - q_f(i-1)]/\Delta          \quad (3.11c)

The filter is Euler's rule for :math:`\dot q_f = -K_f(q_f - q_n)` (3.11a), so
the estimate at sample *i* depends on measurements up to *i − 1* only (one
sample of delay besides the filter's lag :math:`1/K_f`), and it is stable for
:math:`K_f\Delta < 2`. ``reset(q0, v0)`` starts the filter at
:math:`q_f(0) = q_0 - v_0/K_f`, the steady lag of a ramp of slope
:math:`v_0`, so that the first update returns :math:`v_0`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rovo._compiled import steps
from rovo.observers.base import Estimate, ModelFreeEstimator, Parameter, estimator
from rovo.observers.scalar_stream import ScalarStream, per_joint_floats


def first_order_filter(q_f, q_prev, K_f, dt: float):
    r"""One Euler step of (3.11a): :math:`q_f(i) = q_f(i-1) - \Delta K_f[q_f(i-1) - q_n(i-1)]`."""
    return q_f - dt * K_f * (q_f - q_prev)


class FilteredDifferenceState(NamedTuple):
    """Filter output q_f(i) and the measurement q_n(i) that the next step uses."""

    q_f: np.ndarray
    q_prev: np.ndarray


@estimator
class FilteredDifference(ModelFreeEstimator):
    """The filtered difference (3.11a, c), batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    K_f : array_like
        Filter gains (1/s), > 0, one per joint (leading axes: a batch).
    """

    needs_torque = False
    parameters = (Parameter("K_f", "1/s", "position-filter gain per joint", low=0.5, high=1000.0),)

    def init(self, q0, v0=None) -> FilteredDifferenceState:
        q0 = np.asarray(q0, dtype=float)
        q_f = q0.copy() if v0 is None else q0 - np.asarray(v0, dtype=float) / self.K_f
        return FilteredDifferenceState(q_f, q0.copy())

    def explicit_gains(self) -> dict[str, np.ndarray]:
        """``K_f``: the filter (3.11c) is Euler's rule."""
        return {"K_f": self.K_f}

    def step(self, state: FilteredDifferenceState, q, tau_prev, dt: float, f_ext=None):
        """One step of (3.11c); ``tau_prev`` is unused (no model). Returns ``(new_state, Estimate(qdot_f))``."""
        self.check_dt(dt)
        q_f = first_order_filter(state.q_f, state.q_prev, self.K_f, dt)
        return FilteredDifferenceState(q_f, np.array(q, dtype=float)), Estimate((q_f - state.q_f) / dt)



class _FilteredDifferenceStream(ScalarStream):
    """The streaming form: per joint ``(q_f, q_prev)`` as floats, :func:`rovo._compiled.steps.fd_step` on them."""

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        self._K_f = per_joint_floats(estimator.K_f, self.n_dof)

    def _start(self, q0, v0):
        q_f = q0 if v0 is None else [q - v / K for q, v, K in zip(q0, v0, self._K_f)]
        return list(zip(q_f, q0))

    def _advance(self, joints, q, dt):
        new = [steps.fd_step(qf, qp, qi, K, dt) for (qf, qp), qi, K in zip(joints, q, self._K_f)]
        return [s[:2] for s in new], [s[2] for s in new]

    def _arrays(self, joints) -> FilteredDifferenceState:
        return FilteredDifferenceState(*(np.array(x) for x in zip(*joints)))


FilteredDifference.streaming = _FilteredDifferenceStream
