"""Position and velocity feedback gains shared by the PD and tracking laws."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import positive_gain
from rovo.control.base import Controller
from rovo.models.base import ArmModel


@dataclass(frozen=True)
class FeedbackLaw(Controller):
    """A control law with gains ``K_p`` and ``K_d``, each ``(n,)`` or a batch ``(..., n)``.

    Subclasses are :class:`~rovo.control.base.Controller` callables
    ``law(q_n, v_hat, ref) -> tau`` and document the units of their gains.
    """

    model: ArmModel
    K_p: np.ndarray
    K_d: np.ndarray

    def __post_init__(self):
        n = self.model.n_dof
        object.__setattr__(self, "K_p", positive_gain(self.K_p, "K_p", n))
        object.__setattr__(self, "K_d", positive_gain(self.K_d, "K_d", n))
