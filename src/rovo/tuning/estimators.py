r"""Tuning a registered velocity estimator on logs with a known velocity (Optuna).

Every estimator declares its parameters with their ranges
(:class:`~rovo.observers.base.Parameter`); this module searches them with
Optuna's TPE sampler to minimise an error score of the estimate against the
true velocity on one or more *tuning* logs. The same budget and the same
score for every method make a fair comparison: parameters are tuned on one
log and scored on another (:func:`score_estimator`).

**Search space.** A per-joint parameter is searched as one value for every
joint (``per_joint=False``, the default: the same budget buys a finer search)
or one value per joint. Where a gain is explicit in an update
(:meth:`~rovo.observers.base.Estimator.explicit_gains`), its upper bound is
cut to :math:`0.95\,\ell/\Delta_{min}` below the stability limit
:math:`\ell` (:data:`~rovo.observers.base.EXPLICIT_LIMIT`), with
:math:`\Delta_{min}` the shortest interval of the tuning logs.

Parameters declared ``tuned=False`` (a sensor's noise level or encoder
step) are not searched: give them in ``fixed`` (from the log's inspection or
a data sheet), else they keep their typical value.

**Budget.** The sampler's random start is :data:`STARTUP_TRIALS` whatever
the budget, so a tuning of *n* trials is the first *n* trials of any longer
one with the same seed: more trials never end at a worse score. After it,
TPE models the parameters jointly (``multivariate``): two gains of one
estimator interact (the disturbance observer's ``K`` and ``K_d``).

**Score.** The default is :func:`median_joint_rms`: per joint the RMS error
after a warm-up (1 s), then the median over joints (rad/s). A trial whose
estimator is refused or diverges scores :data:`FAILED_SCORE`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from rovo.logs.log import Log
from rovo.sim.metrics import rms
from rovo.observers import get
from rovo.observers.base import explicit_cap

#: Score of a trial whose estimator was refused or diverged.
FAILED_SCORE = 1.0e6

#: Seconds at the start of a log left out of the score (the estimators' transients).
WARMUP_S = 1.0

#: Random trials before TPE models the results, whatever ``n_trials`` (Optuna's default). When it grew
#: with the budget (a quarter of it), a 20-trial tuning of the disturbance observer on the PUMA ended at
#: 3.35 deg/s where 10 trials of the same seed had found 1.90; with five, 40 trials missed that mode too.
STARTUP_TRIALS = 10


def rms_per_joint(v_hat: np.ndarray, v_true: np.ndarray, t: np.ndarray, warmup: float = WARMUP_S) -> np.ndarray:
    """RMS of ``v_hat - v_true`` per joint over the rows after ``t[0] + warmup`` (rad/s), shape ``(n,)``: :func:`rovo.sim.metrics.rms`."""
    return rms(np.asarray(v_hat) - np.asarray(v_true), t, t[0] + warmup)


def median_joint_rms(v_hat, v_true, t) -> float:
    """The median over joints of :func:`rms_per_joint`."""
    return float(np.median(rms_per_joint(v_hat, v_true, t)))


@dataclass(frozen=True)
class Dimension:
    """One searched entry: keyword, joint (``None``: every joint), range, scale."""

    keyword: str
    joint: int | None
    low: float
    high: float
    log: bool
    integer: bool

    @property
    def label(self) -> str:
        return self.keyword if self.joint is None else f"{self.keyword}_{self.joint + 1}"


def search_space(method: str, model, n_dof: int, dt_min: float, *, per_joint: bool = False,
                 fixed: dict | None = None) -> list[Dimension]:
    """The dimensions searched for ``method`` (module docstring); parameters in ``fixed`` are not searched."""
    spec = get(method)
    fixed = dict(fixed or {})
    probe = spec.build(model, n_dof=n_dof, **{**{p.name: p.typical for p in spec.parameters}, **fixed})
    explicit = probe.explicit_gains()
    dims = []
    for p in spec.parameters:
        if p.name in fixed or not p.tuned:
            continue
        high = min(p.high, explicit_cap(dt_min)) if p.name in explicit else p.high
        joints = range(n_dof) if (per_joint and p.per_joint) else [None]
        dims += [Dimension(p.name, j, p.low, high, p.log_scale, p.integer) for j in joints]
    return dims


def keywords_from(dims: Sequence[Dimension], values: dict, n_dof: int, fixed: dict | None = None) -> dict:
    """Constructor keywords from the values of a trial, keyed by :attr:`Dimension.label`."""
    out = dict(fixed or {})
    for d in dims:
        v = int(values[d.label]) if d.integer else float(values[d.label])
        if d.joint is None:
            out[d.keyword] = v
        else:
            out.setdefault(d.keyword, [0.0] * n_dof)[d.joint] = v
    return out


def score_estimator(method: str, model, logs: Sequence[tuple[Log, np.ndarray]], keywords: dict,
                    score: Callable = median_joint_rms) -> float:
    """Mean over ``logs`` of ``score(v_hat, v_true, t)``; :data:`FAILED_SCORE` if refused or diverged."""
    from rovo.observers.whole_log import estimate_velocities

    values = []
    for log, v_true in logs:
        try:
            v_hat = estimate_velocities(model, log, method, **keywords)
        except (ValueError, FloatingPointError):
            return FAILED_SCORE
        values.append(score(v_hat, v_true, log.t))
    return float(np.mean(values))


@dataclass
class EstimatorTuning:
    """The outcome: the best keywords, their tuning score, the number of trials and every trial's (keywords, score) in order."""

    method: str
    keywords: dict
    score: float
    n_trials: int
    trials: list = field(default_factory=list)


def tune_estimator(
    method: str,
    model,
    logs: Sequence[tuple[Log, np.ndarray]],
    *,
    n_trials: int = 40,
    seed: int = 0,
    per_joint: bool = False,
    fixed: dict | None = None,
    score: Callable = median_joint_rms,
    storage: str | None = None,
    study_name: str | None = None,
    timeout: float | None = None,
    startup_trials: int = STARTUP_TRIALS,
) -> EstimatorTuning:
    """Tune the parameters of ``method`` on ``logs`` (pairs of a log and its true velocity).

    Parameters
    ----------
    method : str
        A name of :data:`rovo.observers.REGISTRY`.
    model : ArmModel or None
        The model the estimator uses (the nominal one in a model-error study).
    logs : sequence of (Log, ndarray)
        Tuning logs and their true velocities ``(N, n)``.
    n_trials : int
        Optuna trials (the first is every parameter's :attr:`~rovo.observers.base.Parameter.typical` value).
    seed : int
        Seed of the TPE sampler.
    per_joint : bool
        Search per-joint parameters joint by joint (module docstring).
    fixed : dict, optional
        Keywords held fixed (options such as ``discretisation``, or parameters).
    score : callable
        ``score(v_hat, v_true, t) -> float`` to minimise.
    storage, study_name : str, optional
        An Optuna storage URL (e.g. ``"sqlite:///tune.db"``) and study name;
        default an in-memory study.
    timeout : float, optional
        Stop starting new trials after this many seconds (at least one trial runs).
    startup_trials : int
        Random trials before TPE (module docstring): a caller's constant, not
        a share of ``n_trials``.
    """
    import optuna

    if not logs:
        raise ValueError("logs must hold at least one (log, v_true) pair")
    n = logs[0][0].n_dof
    dt_min = min(float(np.min(np.diff(log.t))) for log, _ in logs)
    dims = search_space(method, model, n, dt_min, per_joint=per_joint, fixed=fixed)
    if not dims:
        keywords = dict(fixed or {})
        value = score_estimator(method, model, logs, keywords, score)
        return EstimatorTuning(method, keywords, value, 0, [(keywords, value)])

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup_trials, multivariate=True)
    study = optuna.create_study(direction="minimize", sampler=sampler, storage=storage, study_name=study_name,
                                load_if_exists=storage is not None)
    spec = get(method)
    typical = {p.name: p.typical for p in spec.parameters}
    study.enqueue_trial({d.label: min(max(typical[d.keyword], d.low), d.high) for d in dims})

    def objective(trial):
        values = {d.label: (trial.suggest_int(d.label, int(d.low), int(d.high)) if d.integer
                            else trial.suggest_float(d.label, d.low, d.high, log=d.log)) for d in dims}
        return score_estimator(method, model, logs, keywords_from(dims, values, n, fixed), score)

    study.optimize(objective, n_trials=n_trials, timeout=timeout)
    best = keywords_from(dims, study.best_params, n, fixed)
    trials = [(keywords_from(dims, tr.params, n, fixed), float(tr.value)) for tr in study.trials if tr.value is not None]
    return EstimatorTuning(method, best, float(study.best_value), len(study.trials), trials)


__all__ = ["FAILED_SCORE", "STARTUP_TRIALS", "WARMUP_S", "Dimension", "EstimatorTuning", "keywords_from", "median_joint_rms",
           "rms_per_joint", "score_estimator", "search_space", "tune_estimator"]
