"""Running registered experiments one after another or in worker processes, each into its run-folder subfolder.

Each experiment is run, its folder (metrics, traces, figures) written where it
ran, and only a :meth:`~rovo.studies.ExperimentResult.detached` result
(no traces, no figure functions) comes back, so results are small and cross
process boundaries. Experiments are seeded, so the results do not depend on
``jobs``; they come back in the order asked for.

With ``jobs > 1`` the experiments run in a pool of ``jobs`` processes (started
by ``spawn``, so that the threads of the parent's progress display are not
forked), the longest first (a study's ``expected_s``, rough seconds). Workers send their progress to the parent through a manager's
queue.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rovo._util.progress import Progress, ProgressCallback, silent


@dataclass(frozen=True)
class Finished:
    """One experiment's detached result, the figures written for it and its run time."""

    result: object  # ExperimentResult, detached
    figures: list[tuple[str, str]]  # (file name, caption) in the experiment's folder; empty without a folder
    seconds: float


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity where the platform has one)."""
    if hasattr(os, "process_cpu_count"):  # Python 3.13
        return os.process_cpu_count() or 1
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def run_one(name: str, seeds: Sequence[int], quick: bool, folder: Path | None,
            progress: ProgressCallback = silent, jobs: int = 1, scheduler: str | None = None) -> Finished:
    """Run the study ``name`` and, if ``folder`` is given, write ``folder/name``; the time includes the writing.

    A study declared ``parallel`` is handed ``jobs``, the processes it may use for its own parts; one declared
    ``schedulable`` also ``scheduler``, the address of a Dask scheduler to run them on (:func:`check_schedulable`).
    """
    from rovo import studies

    start = time.perf_counter()
    study = studies.get(name)
    check_schedulable([name], scheduler)
    extra = {"jobs": jobs} if study.parallel else {}
    if scheduler is not None:
        extra["scheduler"] = scheduler
    result = study.run(list(seeds), quick=quick, progress=progress, **extra)
    figures = []
    if folder is not None:
        from rovo.studies.output import write_experiment

        progress(1.0, "writing tables and figures")
        figures = write_experiment(result, Path(folder) / name)
    return Finished(result.detached(), figures, time.perf_counter() - start)


def check_schedulable(names: Sequence[str], scheduler: str | None) -> None:
    """Refuse a ``scheduler`` for studies that do not run their parts on a cluster (``Study.schedulable``)."""
    from rovo import studies

    others = [n for n in names if not studies.get(n).schedulable]
    if scheduler is not None and others:
        able = [s.name for s in studies.STUDIES if s.schedulable]
        raise ValueError(f"scheduler: {', '.join(others)} {'runs' if len(others) == 1 else 'run'} on this machine "
                         f"only; the studies that run on a Dask cluster: {', '.join(able) or 'none'}")


def run_experiments(names: Sequence[str], seeds: Sequence[int], *, quick: bool = False, jobs: int = 1,
                    folder: Path | None = None, progress: Progress | None = None,
                    scheduler: str | None = None) -> list[Finished]:
    """Run the experiments ``names`` (see :func:`run_one`), ``jobs`` at a time, reporting to ``progress``.

    Returns one :class:`Finished` per name, in the order of ``names``.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    check_schedulable(names, scheduler)
    progress = progress or Progress("quiet")
    if len(names) > 1:
        progress.start(OVERALL, f"0 of {len(names)} done")
    if jobs == 1 or len(names) == 1:
        out = [_run_here(name, k, len(names), seeds, quick, folder, progress, jobs, scheduler)
               for k, name in enumerate(names)]
    else:
        out = _run_in_pool(names, seeds, quick, min(jobs, len(names)), folder, progress, jobs, scheduler)
    if len(names) > 1:
        progress.finish(OVERALL)
    return out


#: The task that counts the experiments done when several run.
OVERALL = "experiments"


def _finished(progress: Progress, name: str, done: int, total: int) -> None:
    """Experiment ``name`` has ended, the ``done``-th of ``total``."""
    progress.finish(name, f"{done} of {total} done")
    if total > 1:
        progress.update(OVERALL, done / total, f"{done} of {total} done")


def _run_here(name, k, n, seeds, quick, folder, progress: Progress, jobs: int, scheduler=None) -> Finished:
    progress.start(name)
    done = run_one(name, seeds, quick, folder, progress.callback(name), jobs, scheduler)
    _finished(progress, name, k + 1, n)
    return done


# ----------------------------------------------------------------------------- worker processes

_queue = None  # a worker's queue to the parent, set by _init_worker


def _init_worker(queue) -> None:
    global _queue
    _queue = queue


def _run_in_worker(name: str, seeds, quick: bool, folder, jobs: int, scheduler=None) -> Finished:
    _queue.put(("start", name, None, None))
    return run_one(name, seeds, quick, folder, lambda fraction, detail="": _queue.put(("update", name, fraction, detail)),
                   jobs, scheduler)


def _relay(queue, progress: Progress) -> None:
    """Pass the messages of the workers and of the pool's owner to ``progress`` until the ``None`` sentinel."""
    for kind, name, first, second in iter(queue.get, None):
        if kind == "start":
            progress.start(name)
        elif kind == "update":
            progress.update(name, first, second)  # fraction, detail
        else:
            _finished(progress, name, first, second)  # done, total


def _expected_seconds(name: str) -> float:
    """A study's rough run time (:attr:`~rovo.studies.study.Study.expected_s`): the longest are started first."""
    from rovo import studies

    return float(studies.get(name).expected_s)


def _run_in_pool(names, seeds, quick, jobs, folder, progress: Progress, parallel_jobs: int,
                 scheduler=None) -> list[Finished]:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    context = multiprocessing.get_context("spawn")
    # a manager's queue: a put returns once the message is queued, so every message a worker sent comes
    # before the "finish" this process sends when the worker's result has arrived
    with context.Manager() as manager:
        queue = manager.Queue()
        relay = threading.Thread(target=_relay, args=(queue, progress), name="rovo-relay", daemon=True)
        relay.start()
        out: dict[str, Finished] = {}
        try:
            with ProcessPoolExecutor(jobs, mp_context=context, initializer=_init_worker, initargs=(queue,)) as pool:
                pending = {pool.submit(_run_in_worker, name, list(seeds), quick, folder, parallel_jobs, scheduler): name
                           for name in sorted(names, key=_expected_seconds, reverse=True)}
                try:
                    while pending:
                        finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                        for future in finished:
                            name = pending.pop(future)
                            out[name] = future.result()
                            queue.put(("finish", name, len(out), len(names)))
                except BaseException:
                    for future in pending:
                        future.cancel()
                    raise
        finally:
            queue.put(None)
            relay.join()
    return [out[name] for name in names]
