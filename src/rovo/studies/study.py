"""A study, declared: what ``rovo list`` shows, ``rovo run NAME`` runs, and how (:class:`Study`).

Every study module ends with one ``STUDY = Study(...)`` and is one line of
:data:`rovo.studies.STUDIES`; nothing else is read from it. A study whose
methods' gains can be tuned (``rovo tune``, the fair comparison) says how in
its :class:`Tunable`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["Study", "Tunable"]


@dataclass(frozen=True)
class Tunable:
    """How the gains of a study's methods are tuned (:mod:`rovo.studies.tuning_problems`).

    Attributes
    ----------
    gains : dict
        Method -> {gain name -> per-entry values}: the thesis's gains, the centre of the search.
    simulate : callable
        ``simulate(method, gains, seeds) -> Trace``: one batched run of every seed.
    metrics : callable
        ``metrics(trace) -> dict`` of the study's metrics.
    objective : str
        The metric minimised (averaged over joints and seeds).
    penalty : float
        The objective of a run where the metric is undefined (a loop that never settles).
    model : str
        The arm's registry name (its torque limits set the chatter limit).
    dt : float
        The sampling period (s): an explicit update's gain is capped below its stability limit.
    estimator : callable
        ``estimator(method, gains) -> Estimator``: the method's estimator, which names its explicit gains.
    """

    gains: dict
    simulate: Callable
    metrics: Callable
    objective: str
    penalty: float
    model: str
    dt: float
    estimator: Callable


@dataclass(frozen=True)
class Study:
    """One runnable study.

    Attributes
    ----------
    name : str
        ``rovo run NAME``.
    title : str
        One line for ``rovo list`` and the report.
    run : callable
        ``run(seeds, *, quick=False, progress=silent[, jobs]) -> ExperimentResult``.
    in_all : bool
        Part of ``rovo run all`` (the estimator benchmark, longer than the main job, is not).
    parallel : bool
        ``run`` takes ``jobs``, the processes it may use for its own parts.
    schedulable : bool
        ``run`` also takes ``scheduler``, the address of a Dask distributed
        scheduler to run its own parts on (:func:`rovo._util.pool.run_all`).
    expected_s : float
        Rough run time (s): in processes the longest studies start first.
    tuning : Tunable, optional
        How its methods' gains are tuned; ``None`` if they are not.
    """

    name: str
    title: str
    run: Callable = field(repr=False)
    in_all: bool = True
    parallel: bool = False
    schedulable: bool = False
    expected_s: float = 0.0
    tuning: Tunable | None = None
