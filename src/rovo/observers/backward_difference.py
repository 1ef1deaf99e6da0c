r"""Plain backward difference, :math:`\hat v(i) = [q(i) - q(i-1)]/\Delta`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..models.base import ArmModel
from .streaming import StreamingEstimator


class BackwardDifferenceState(NamedTuple):
    """The previous measurement."""

    q_prev: np.ndarray


@dataclass(frozen=True)
class BackwardDifference:
    """Functional form, batched."""

    model: ArmModel

    def init(self, q0, v0=None) -> BackwardDifferenceState:
        return BackwardDifferenceState(np.array(q0, dtype=float))

    def check_dt(self, dt: float) -> None:
        """Every period > 0 is admissible."""

    def step(self, state: BackwardDifferenceState, q, tau_prev, dt: float, f_ext=None):
        """Returns ``(new_state, (q - q_prev) / dt)``; ``tau_prev`` and ``f_ext`` are unused."""
        q = np.array(q, dtype=float)
        return BackwardDifferenceState(q), (q - state.q_prev) / dt


class BackwardDifferenceEstimator(StreamingEstimator):
    """Streaming backward difference."""

    def __init__(self, model: ArmModel, dt: float):
        super().__init__(BackwardDifference(model), dt)
