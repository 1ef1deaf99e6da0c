r"""Plain backward difference, :math:`\hat v(i) = [q(i) - q(i-1)]/\Delta`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rovo.observers.base import Estimate, Estimator, joint_count
from rovo.observers.streaming import StreamingEstimator


class BackwardDifferenceState(NamedTuple):
    """The previous measurement."""

    q_prev: np.ndarray


@dataclass(frozen=True)
class BackwardDifference(Estimator):
    """Functional form, batched; ``n_dof`` the number of joints (or a model, for its ``n_dof``)."""

    needs_model = False
    needs_torque = False
    accepts_v0 = False

    n_dof: int

    def __post_init__(self):
        object.__setattr__(self, "n_dof", joint_count(self.n_dof))

    def init(self, q0, v0=None) -> BackwardDifferenceState:
        return BackwardDifferenceState(np.array(q0, dtype=float))

    def step(self, state: BackwardDifferenceState, q, tau_prev, dt: float, f_ext=None):
        """Returns ``(new_state, Estimate((q - q_prev) / dt))``; ``tau_prev`` is unused."""
        q = np.array(q, dtype=float)
        return BackwardDifferenceState(q), Estimate((q - state.q_prev) / dt)


class BackwardDifferenceEstimator(StreamingEstimator):
    """Streaming backward difference; ``model_or_n`` is the arm's model or its number of joints."""

    def __init__(self, model_or_n, dt: float):
        super().__init__(BackwardDifference(model_or_n), dt)
