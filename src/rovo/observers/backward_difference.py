r"""Plain backward difference, :math:`\hat v(i) = [q(i) - q(i-1)]/\Delta`."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rovo.observers.base import Estimate, ModelFreeEstimator, estimator


class BackwardDifferenceState(NamedTuple):
    """The previous measurement."""

    q_prev: np.ndarray


@estimator
class BackwardDifference(ModelFreeEstimator):
    """The backward difference, batched; ``n_dof`` the number of joints (or a model, for its ``n_dof``)."""

    needs_torque = False
    accepts_v0 = False

    def init(self, q0, v0=None) -> BackwardDifferenceState:
        return BackwardDifferenceState(np.array(q0, dtype=float))

    def step(self, state: BackwardDifferenceState, q, tau_prev, dt: float, f_ext=None):
        """Returns ``(new_state, Estimate((q - q_prev) / dt))``; ``tau_prev`` is unused."""
        q = np.array(q, dtype=float)
        return BackwardDifferenceState(q), Estimate((q - state.q_prev) / dt)

