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

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._checks import explicit_step_stable, positive_gain
from ..models.base import ArmModel
from .streaming import StreamingEstimator


class FilteredDifferenceState(NamedTuple):
    """Filter output q_f(i) and the measurement q_n(i) that the next step uses."""

    q_f: np.ndarray
    q_prev: np.ndarray


@dataclass(frozen=True)
class FilteredDifference:
    """Functional form of (3.11a, c), batched. ``K_f`` in 1/s, > 0."""

    model: ArmModel
    K_f: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "K_f", positive_gain(self.K_f, "K_f", self.model.n_dof))

    def init(self, q0, v0=None) -> FilteredDifferenceState:
        q0 = np.asarray(q0, dtype=float)
        q_f = q0.copy() if v0 is None else q0 - np.asarray(v0, dtype=float) / self.K_f
        return FilteredDifferenceState(q_f, q0.copy())

    def check_dt(self, dt: float) -> None:
        """Reject a period at which the Euler filter (3.11c) diverges (``K_f dt >= 2``)."""
        explicit_step_stable(self.K_f, dt, "K_f", "use a smaller K_f or dt")

    def step(self, state: FilteredDifferenceState, q, tau_prev, dt: float, f_ext=None):
        """One step of (3.11c); ``tau_prev`` and ``f_ext`` are unused (no model). Returns ``(new_state, qdot_f)``."""
        self.check_dt(dt)
        q_f = state.q_f - dt * self.K_f * (state.q_f - state.q_prev)
        return FilteredDifferenceState(q_f, np.array(q, dtype=float)), (q_f - state.q_f) / dt


class FilteredDifferenceEstimator(StreamingEstimator):
    """Streaming form of :class:`FilteredDifference`: ``update(q)`` returns q̇_f (rad/s)."""

    def __init__(self, model: ArmModel, K_f, dt: float):
        super().__init__(FilteredDifference(model, K_f), dt)
