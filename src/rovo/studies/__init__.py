"""The studies: the thesis's experiments, and what rovo adds to them, each a declared :class:`~rovo.studies.study.Study`.

Each study module ends with one ``STUDY = Study(...)`` (name, title, run,
whether ``rovo run all`` includes it, its rough run time, how its gains are
tuned) and is one line of :data:`STUDIES` below: adding a study is one file
and one line. ``run(seeds, *, quick=False, progress=silent)`` returns an
:class:`ExperimentResult`; ``quick=True`` makes the slow studies smaller for a
first look (each says how in its ``run``), and ``progress(fraction,
detail)`` is told how far it has got (:mod:`rovo._util.progress`).

Besides the studies, this layer holds what they share: :mod:`~rovo.studies.result`,
:mod:`~rovo.studies.tables`, :mod:`~rovo.studies.figures`, :mod:`~rovo.studies.output`
(an experiment's folder), :mod:`~rovo.studies.runner` (serially or in
processes), :mod:`~rovo.studies.tuning_problems`, the estimator benchmark's
pieces (:mod:`~rovo.studies.benchmark`), the empirical region of attraction
(:mod:`~rovo.studies.region`) and the excitation logs of identification
(:mod:`~rovo.studies.excitation`).
"""

from __future__ import annotations

from rovo.studies import estimators, fair_comparison, urdf_validation
from rovo.studies.result import ExperimentResult, FigureSpec, ThesisValue
from rovo.studies.study import Study, Tunable
from rovo.studies.thesis import adaptive, adaptive_noise, force, hardware_gains, pd_step, servo, step_size, tracking
from rovo.studies.tuning_problems import TuningProblem, problems

#: Every study, in the order ``rovo run all`` reports them.
STUDIES: tuple[Study, ...] = (
    pd_step.STUDY,
    tracking.STUDY,
    step_size.STUDY,
    hardware_gains.STUDY,
    adaptive.STUDY,
    adaptive_noise.STUDY,
    servo.STUDY,
    force.STUDY,
    urdf_validation.STUDY,
    fair_comparison.STUDY,
    estimators.STUDY,
)
REGISTRY: dict[str, Study] = {study.name: study for study in STUDIES}
#: What ``rovo run all`` runs, in report order.
ALL = tuple(study.name for study in STUDIES if study.in_all)


def get(name: str) -> Study:
    """The study registered as ``name`` (``ValueError`` listing the names otherwise)."""
    if name not in REGISTRY:
        raise ValueError(f"experiment must be one of {list(REGISTRY)} or 'all', got {name!r}")
    return REGISTRY[name]


def get_problem(experiment: str, method: str) -> TuningProblem:
    """The tuning problem of ``method`` in the study ``experiment``; ``ValueError`` listing the choices otherwise."""
    tunable = [study for study in STUDIES if study.tuning is not None]
    by_name = {study.name: study for study in tunable}
    if experiment not in by_name:
        raise ValueError(f"experiment must be one of {sorted(by_name)} for tuning, got {experiment!r}")
    found = problems(by_name[experiment])
    if method not in found:
        raise ValueError(f"method must be one of {list(found)} for {experiment!r}, got {method!r}")
    return found[method]


__all__ = ["ALL", "REGISTRY", "STUDIES", "ExperimentResult", "FigureSpec", "Study", "ThesisValue", "Tunable", "get",
           "get_problem"]
