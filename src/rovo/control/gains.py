"""Position and velocity feedback gains shared by the PD and tracking laws."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rovo._util.checks import positive_gain
from rovo.models.base import ArmModel


@dataclass(frozen=True)
class FeedbackLaw:
    """A control law with gains ``K_p`` and ``K_d``, each ``(n,)`` or a batch ``(..., n)``.

    Subclasses are callables ``law(q_n, v_hat, ref) -> tau`` and document the
    units of their gains. A law that reads more of the estimator's estimate
    than ``v_hat`` sets ``takes_estimate = True`` and is handed the whole
    :class:`~rovo.observers.base.Estimate` by the simulator.
    """

    takes_estimate: ClassVar[bool] = False

    model: ArmModel
    K_p: np.ndarray
    K_d: np.ndarray

    def __post_init__(self):
        n = self.model.n_dof
        object.__setattr__(self, "K_p", positive_gain(self.K_p, "K_p", n))
        object.__setattr__(self, "K_d", positive_gain(self.K_d, "K_d", n))
