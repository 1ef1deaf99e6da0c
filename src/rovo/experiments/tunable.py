r"""The experiments whose gains :mod:`rovo.tuning` tunes, as tuning problems.

Each method of ``tracking``, ``pd-step``, ``adaptive`` and ``force`` is a
:class:`~rovo.tuning.problems.TuningProblem`: its thesis gains (the module's
``GAINS``), its batched simulation (``simulate_method``) and metrics
(``method_metrics``), the sampling period (``DT``) and the torque limits of
the experiment's arm (``MODEL``), with the objective

* ``tracking``, ``adaptive`` — the mean position error (deg), averaged over
  joints and seeds;
* ``pd-step`` — the 2 % settling time (s), averaged over joints and seeds (a
  run that never settles counts as the run's length);
* ``force`` — the mean contact-force error in the wall window (N).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..models import load
from ..tuning.problems import TuningProblem
from . import adaptive, force, pd_step, tracking

#: Experiment module -> (objective metric, its value where undefined).
OBJECTIVES = {
    tracking: ("pos_err_mean_deg", np.inf),
    pd_step: ("settling_time_s", pd_step.DURATION_S),
    adaptive: ("pos_err_mean_deg", np.inf),
    force: ("force_err_mean_n", np.inf),
}


@cache
def all_problems() -> dict[tuple[str, str], TuningProblem]:
    """Every tunable ``(experiment, method)``."""
    out = {}
    for module, (metric, penalty) in OBJECTIVES.items():
        tau_max = tuple(float(x) for x in load(module.MODEL).tau_max)
        for method, gains in module.GAINS.items():
            out[(module.NAME, method)] = TuningProblem(
                module.NAME, method, gains, module.simulate_method, module.method_metrics, metric, penalty, tau_max,
                module.DT,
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


__all__ = ["OBJECTIVES", "all_problems", "get_problem"]
