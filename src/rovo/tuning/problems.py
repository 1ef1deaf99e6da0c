r"""What is tuned: a method's gains, their bounds, the objective and the chatter limit.

The thesis tuned every gain by hand, raising them until the torque chatter
(3.6.1) reached 2 % of each joint's torque range :math:`\pm\tau_{max}`, i.e.
:math:`0.04\,\tau_{max}` (6.24, 2.53 N m on the PUMA 2-DOF; the thesis rounds
to 6.2, 2.5). A tuning problem states the same limit as a constraint and
minimises one metric of the method's simulation; the problems of the
thesis's experiments are :mod:`rovo.studies.tuning_problems`.

Each gain entry is searched log-uniformly within a factor of 4 either side
of the thesis's value; a gain of an explicit (Euler) update — those the
method's estimator names in its
:meth:`~rovo.observers.base.Estimator.explicit_gains`, the thesis
observer's K and the filter's K_f — is further capped where every tuner of
rovo caps it, :func:`~rovo.observers.base.explicit_cap` (0.95 × 1.5/Δ, 5 %
inside the limit the estimator itself enforces).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rovo.observers.base import explicit_cap

BOUND_FACTOR = 4.0
CHATTER_FRACTION = 0.04  # 2 % of the range +-tau_max


@dataclass(frozen=True)
class TuningProblem:
    """One method of one experiment, ready to tune.

    Attributes
    ----------
    experiment, method : str
        Names as in the experiment registry.
    thesis_gains : dict
        Gain name -> per-entry values, the thesis's choice.
    simulate : callable
        ``simulate(method, gains, seeds) -> Trace``.
    metrics : callable
        ``metrics(trace) -> {name: (B, k) array}``.
    objective_metric : str
        Metric minimised (averaged over seeds and entries).
    penalty : float
        Value of the objective where the metric is undefined (never settled).
    tau_max : tuple
        Torque limits of the arm (N m), for the chatter limit.
    dt : float
        The experiment's sampling period (s), for the caps of explicit gains.
    estimator : callable
        ``estimator(method, gains) -> Estimator``: the method's estimator with
        ``gains``, asked which of its gains are explicit.
    """

    experiment: str
    method: str
    thesis_gains: dict
    simulate: Callable
    metrics: Callable
    objective_metric: str
    penalty: float
    tau_max: tuple
    dt: float
    estimator: Callable

    @property
    def chatter_limit(self) -> np.ndarray:
        """Allowed chatter per joint (N m)."""
        return CHATTER_FRACTION * np.asarray(self.tau_max)

    def bounds(self) -> dict[str, tuple[float, float]]:
        """Search interval of every gain entry, named ``"<gain>_<j>"`` (1-based)."""
        explicit = self.estimator(self.method, self.thesis_gains).explicit_gains()
        out = {}
        for gain, values in self.thesis_gains.items():
            for j, value in enumerate(values, start=1):
                lo, hi = value / BOUND_FACTOR, value * BOUND_FACTOR
                if gain in explicit:
                    hi = min(hi, explicit_cap(self.dt))
                out[f"{gain}_{j}"] = (lo, hi)
        return out

    def gains_from(self, params: dict[str, float]) -> dict[str, tuple]:
        """Gains from flat parameters ``"<gain>_<j>"``; entries not given keep the thesis's values."""
        return {
            gain: tuple(float(params.get(f"{gain}_{j}", v)) for j, v in enumerate(values, start=1))
            for gain, values in self.thesis_gains.items()
        }
