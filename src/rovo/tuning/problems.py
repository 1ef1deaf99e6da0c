r"""What can be tuned: for each experiment and method, its gains, their bounds and the objective.

The thesis tuned every gain by hand, raising them until the torque chatter
(3.6.1) reached 2 % of each joint's torque range :math:`\pm\tau_{max}`, i.e.
:math:`0.04\,\tau_{max}` (6.24, 2.53 N m on the PUMA 2-DOF; the thesis rounds
to 6.2, 2.5). A tuning problem states the same limit as a constraint and an
objective per experiment:

* ``tracking``, ``adaptive`` — the mean position error (deg), averaged over
  joints and seeds;
* ``pd-step`` — the 2 % settling time (s), averaged over joints and seeds (a
  run that never settles counts as the run's length);
* ``force`` — the mean contact-force error in the wall window (N).

Each gain entry is searched log-uniformly within a factor of 4 either side
of the thesis's value; a gain of an explicit (Euler) update — the observer's
K and the filter's K_f — is further capped at 1.9/Δ, below the explicit
update's stability limit 2/Δ.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

BOUND_FACTOR = 4.0
EULER_GAINS = ("K", "K_f")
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
        The experiment's sampling period (s), for the Euler caps.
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

    @property
    def chatter_limit(self) -> np.ndarray:
        """Allowed chatter per joint (N m)."""
        return CHATTER_FRACTION * np.asarray(self.tau_max)

    def bounds(self) -> dict[str, tuple[float, float]]:
        """Search interval of every gain entry, named ``"<gain>_<j>"`` (1-based)."""
        out = {}
        for gain, values in self.thesis_gains.items():
            for j, value in enumerate(values, start=1):
                lo, hi = value / BOUND_FACTOR, value * BOUND_FACTOR
                if gain in EULER_GAINS:
                    hi = min(hi, 1.9 / self.dt)
                out[f"{gain}_{j}"] = (lo, hi)
        return out

    def gains_from(self, params: dict[str, float]) -> dict[str, tuple]:
        """Gains from flat parameters ``"<gain>_<j>"``; entries not given keep the thesis's values."""
        return {
            gain: tuple(float(params.get(f"{gain}_{j}", v)) for j, v in enumerate(values, start=1))
            for gain, values in self.thesis_gains.items()
        }


@cache
def all_problems() -> dict[tuple[str, str], TuningProblem]:
    """Every tunable ``(experiment, method)`` (built on first use: the experiments import this package)."""
    from ..experiments import adaptive, force, pd_step, tracking

    specs = [
        (tracking, "pos_err_mean_deg", np.inf, (156.0, 63.3), tracking.DT),
        (pd_step, "settling_time_s", pd_step.DURATION_S, (156.0, 63.3), pd_step.DT),
        (adaptive, "pos_err_mean_deg", np.inf, (156.0, 63.3), adaptive.DT),
        (force, "force_err_mean_n", np.inf, (156.0, 63.3, 15.0), force.DT),
    ]
    out = {}
    for module, metric, penalty, tau_max, dt in specs:
        for method, gains in module.GAINS.items():
            out[(module.NAME, method)] = TuningProblem(
                module.NAME, method, gains, module.simulate_method, module.method_metrics, metric, penalty, tau_max, dt
            )
    return out


def get_problem(experiment: str, method: str) -> TuningProblem:
    """The problem of ``method`` in ``experiment``; ``ValueError`` listing the choices otherwise."""
    problems = all_problems()
    if (experiment, method) not in problems:
        experiments = sorted({e for e, _ in problems})
        if experiment not in experiments:
            raise ValueError(f"experiment must be one of {experiments} for tuning, got {experiment!r}")
        methods = [m for e, m in problems if e == experiment]
        raise ValueError(f"method must be one of {methods} for {experiment!r}, got {method!r}")
    return problems[(experiment, method)]
