"""Running a tuning study: Optuna's TPE sampler with the chatter limit as a constraint.

Each trial simulates the method's gains over all the study's seeds as one
batched run. The constraint values of a trial are, per joint, the largest
chatter over the seeds minus the allowed chatter; a trial is feasible when
every value is <= 0, so the chosen gains keep the limit on every seed of the
study. The thesis's own gains are enqueued as the first trial of a new study.
Studies live in any Optuna storage (SQLite by default), so several ``rovo
tune`` processes given the same ``--storage`` and ``--study`` share one study.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from rovo.tuning.problems import TuningProblem
from rovo.tuning.storage import check_storage

DIVERGED_OBJECTIVE = 1.0e6  # objective of a trial whose loop diverged on some seed


@dataclass(frozen=True)
class Evaluation:
    """Objective, per-joint worst chatter over the seeds, the metrics and the trace of one gain set."""

    objective: float
    chatter_nm: np.ndarray
    metrics: dict
    diverged: int
    trace: object = None

    def feasible(self, limit: np.ndarray) -> bool:
        return bool(np.all(self.chatter_nm <= limit))


def evaluate(problem: TuningProblem, gains: dict, seeds: Sequence[int]) -> Evaluation:
    """Simulate ``gains`` over ``seeds`` (one batch) and score them."""
    trace = problem.simulate(problem.method, gains, list(seeds))
    table = problem.metrics(trace)
    diverged = int(trace.diverged.sum())
    if diverged:
        return Evaluation(DIVERGED_OBJECTIVE, np.full(len(problem.tau_max), np.inf), table, diverged, trace)
    values = table[problem.objective_metric]
    values = np.where(np.isnan(values), problem.penalty, values)
    return Evaluation(float(np.mean(values)), np.max(table["chatter_nm"], axis=0), table, 0, trace)


@dataclass
class TuneResult:
    """Outcome of a study: the best feasible trial (or, if none, the least infeasible) and the history."""

    experiment: str
    method: str
    best_params: dict
    best_gains: dict
    best_value: float
    chatter_nm: list
    feasible: bool
    n_trials: int
    seeds: list
    study_name: str
    history: list = field(default_factory=list)  # (trial number, value, feasible)
    best_number: int | None = None  # the chosen trial's number in the study

    def to_json(self) -> dict:
        return {
            "experiment": self.experiment, "method": self.method, "best_params": self.best_params,
            "best_gains": self.best_gains, "best_value": self.best_value, "chatter_nm": self.chatter_nm,
            "feasible": self.feasible, "n_trials": self.n_trials, "seeds": self.seeds, "study": self.study_name,
        }


def tune(
    problem: TuningProblem,
    *,
    n_trials: int,
    seeds: Sequence[int],
    storage: str | None,
    study_name: str,
    sampler_seed: int | None = 0,
    callback: Callable | None = None,
    evaluations: dict | None = None,
) -> TuneResult:
    """Run ``n_trials`` trials of ``problem`` in the study ``study_name`` at ``storage``.

    Parameters
    ----------
    problem : TuningProblem
    n_trials : int
        Trials this call adds (other workers may add more to the same study).
    seeds : sequence of int
        Noise seeds every trial is averaged over.
    storage : str or None
        An Optuna storage URL, e.g. ``"sqlite:///runs/tune.db"``; ``None``
        keeps the study in memory.
    study_name : str
        Study to create or join.
    sampler_seed : int, optional
        Seed of the TPE sampler (``None`` for a random one, as separate
        workers should have).
    callback : callable, optional
        Called as ``callback(study, trial)`` after each trial (progress).
    evaluations : dict, optional
        Filled with ``trial number -> (gains, Evaluation)`` of the trials this
        call runs, traces included, so that a caller can use a trial's run
        (the thesis's gains are trial 0 of a new study) without simulating it again.

    Raises
    ------
    ValueError
        For ``n_trials < 1``, no seeds, or a ``storage`` that is not a usable
        database URL (:func:`~rovo.tuning.storage.check_storage`) or cannot
        be opened.
    """
    import optuna

    check_storage(storage)
    if n_trials < 1:
        raise ValueError(f"n_trials must be >= 1, got {n_trials}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    limit = problem.chatter_limit
    bounds = problem.bounds()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=sampler_seed, multivariate=True)
    study = _open_study(optuna, storage, study_name, sampler)
    if not study.trials:
        study.enqueue_trial({name: float(v) for name, v in _flat(problem.thesis_gains).items() if name in bounds})

    def objective(trial):
        params = {name: trial.suggest_float(name, lo, hi, log=True) for name, (lo, hi) in bounds.items()}
        gains = problem.gains_from(params)
        ev = evaluate(problem, gains, seeds)
        if evaluations is not None:
            evaluations[trial.number] = (gains, ev)
        finite = np.where(np.isfinite(ev.chatter_nm), ev.chatter_nm, 1e9)
        trial.set_user_attr("constraint", (finite - limit).tolist())
        for j, excess in enumerate(finite - limit, start=1):
            trial.set_constraint(f"chatter_{j}", float(excess))
        trial.set_user_attr("chatter_nm", finite.tolist())
        return ev.objective

    study.optimize(objective, n_trials=n_trials, callbacks=[callback] if callback else None)
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    feasible = [t for t in done if all(c <= 0 for c in t.user_attrs["constraint"])]
    # the best feasible trial; without one, the trial that breaks the limit least
    best = min(feasible, key=lambda t: t.value) if feasible else min(
        done, key=lambda t: (sum(max(c, 0.0) for c in t.user_attrs["constraint"]), t.value))
    history = [(t.number, t.value, all(c <= 0 for c in t.user_attrs["constraint"])) for t in done]
    return TuneResult(
        problem.experiment, problem.method, dict(best.params), problem.gains_from(best.params), float(best.value),
        list(best.user_attrs["chatter_nm"]), bool(feasible), len(done), seeds, study_name, history, best.number,
    )


def _open_study(optuna, storage, study_name, sampler, attempts: int = 5):
    """Create or join a study. SQLite gets a long lock timeout, and creating the database is retried:
    two workers started together race to create its tables. A database that still cannot be opened
    is a ``ValueError`` naming the storage."""
    import time

    from sqlalchemy.exc import SQLAlchemyError

    for attempt in range(attempts):
        try:
            rdb = storage
            if isinstance(storage, str) and storage.startswith("sqlite"):
                rdb = optuna.storages.RDBStorage(storage, engine_kwargs={"connect_args": {"timeout": 60}})
            return optuna.create_study(direction="minimize", storage=rdb, study_name=study_name,
                                       load_if_exists=True, sampler=sampler)
        except SQLAlchemyError as exc:
            if attempt == attempts - 1:
                reason = str(getattr(exc, "orig", None) or exc).splitlines()[0]
                raise ValueError(f"storage {storage!r}: cannot open the study ({reason})") from exc
            time.sleep(0.5 * (attempt + 1))


def _flat(gains: dict) -> dict[str, float]:
    return {f"{gain}_{j}": v for gain, values in gains.items() for j, v in enumerate(values, start=1)}
