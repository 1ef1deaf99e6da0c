r"""A tunable study's methods as tuning problems (:class:`~rovo.tuning.problems.TuningProblem`).

Each method of a study that declares a :class:`~rovo.studies.study.Tunable`
(``tracking``, ``pd-step``, ``adaptive``, ``force``) is a problem: its thesis
gains, its batched simulation and metrics, the sampling period and the
torque limits of the study's arm, with the study's objective

* ``tracking``, ``adaptive`` — the mean position error (deg), averaged over
  joints and seeds;
* ``pd-step`` — the 2 % settling time (s), averaged over joints and seeds (a
  run that never settles counts as the run's length);
* ``force`` — the mean contact-force error in the wall window (N).

:func:`rovo.studies.get_problem` finds one by the study's and the method's names.
"""

from __future__ import annotations

from rovo.models import load
from rovo.studies.study import Study
from rovo.tuning.problems import TuningProblem

__all__ = ["TuningProblem", "problems"]


def problems(study: Study) -> dict[str, TuningProblem]:
    """Method -> its tuning problem, for every method of ``study`` (``{}`` if it is not tunable)."""
    t = study.tuning
    if t is None:
        return {}
    tau_max = tuple(float(x) for x in load(t.model).tau_max)
    return {method: TuningProblem(study.name, method, gains, t.simulate, t.metrics, t.objective, t.penalty, tau_max, t.dt,
                                  t.estimator)
            for method, gains in t.gains.items()}
