"""Independent tasks run here, in local worker processes, or on a Dask distributed cluster, with the same results.

:func:`run_all` calls ``function(item)`` for every item and returns one
:class:`Outcome` per item, in the order of the items, whichever way they ran:

* ``jobs=1`` and no scheduler: one after another in this process;
* ``jobs=N``: in ``N`` local processes (started by ``spawn``, so that the
  threads of the caller's progress display are not forked);
* ``scheduler=ADDRESS``: on the Dask distributed cluster whose scheduler
  listens at ``ADDRESS`` (``tcp://host:8786``), the engine a user with more
  than one machine already runs. Dask is an optional dependency
  (``pip install 'rovo[cluster]'``) imported only here, when a scheduler is
  given; every worker needs rovo installed and the task's files at the same
  paths (a shared file system).

A task's result does not depend on where it ran: ``function`` must be a
module-level function of its item alone (seeded, no global state). With
``capture=True`` a task that raises becomes an outcome with its error, and
the other tasks go on; otherwise the first error is raised.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

__all__ = ["Outcome", "SchedulerError", "connect", "run_all"]

#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT_S = 10.0


class SchedulerError(ValueError):
    """No cluster to run on: Dask's distributed scheduler is not installed, or no scheduler answers at the address."""


@dataclass(frozen=True)
class Outcome:
    """What one task gave: its ``value``, or (it raised) its ``error`` as ``"Type: message"``."""

    value: object = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def connect(address: str):
    """A ``distributed.Client`` of the scheduler at ``address``; :class:`SchedulerError` if there is none to use."""
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError("scheduler: running on a Dask cluster needs Dask's distributed scheduler: "
                             "pip install 'rovo[cluster]'") from None
    if not isinstance(address, str) or not address.strip():
        raise SchedulerError(f"scheduler must be an address like tcp://HOST:8786, got {address!r}")
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SchedulerError(f"scheduler {address}: no Dask scheduler answers there within {CONNECT_TIMEOUT_S:g} s "
                             f"({_error_text(exc)})") from None


def run_all(function: Callable, items: Sequence, *, jobs: int = 1, scheduler: str | None = None,
            done: Callable[[int, Outcome], None] | None = None, capture: bool = True) -> list[Outcome]:
    """``function(item)`` for every item, here, in ``jobs`` local processes, or on the cluster at ``scheduler``.

    Parameters
    ----------
    function : callable
        A module-level function (it is sent to worker processes by reference).
    items : sequence
        Its arguments, one task each (picklable).
    jobs : int
        Local processes (1: in this process); ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address of a Dask distributed scheduler (:func:`connect`), or a client already connected to one.
    done : callable, optional
        ``done(index, outcome)``, called in this thread as each task ends.
    capture : bool
        A task that raises becomes an :class:`Outcome` with its error (else the error is raised).

    Returns
    -------
    list of Outcome
        One per item, in the order of ``items``.
    """
    if int(jobs) < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    items = list(items)
    out: list[Outcome | None] = [None] * len(items)

    def record(index: int, outcome: Outcome) -> None:
        out[index] = outcome
        if done is not None:
            done(index, outcome)

    if scheduler is not None:
        _on_cluster(function, items, scheduler, record, capture)
    elif jobs == 1 or len(items) <= 1:
        for index, item in enumerate(items):
            record(index, _call(function, item, capture))
    else:
        _in_processes(function, items, min(int(jobs), len(items)), record, capture)
    return out


def _call(function, item, capture: bool) -> Outcome:
    try:
        return Outcome(function(item))
    except Exception as exc:
        if not capture:
            raise
        return Outcome(error=_error_text(exc))


def _settle(future, capture: bool) -> Outcome:
    """The outcome of a finished future (its exception captured, or raised)."""
    try:
        return Outcome(future.result())
    except Exception as exc:
        if not capture:
            raise
        return Outcome(error=_error_text(exc))


def _in_processes(function, items, jobs: int, record, capture: bool) -> None:
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(function, item): k for k, item in enumerate(items)}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    record(pending.pop(future), _settle(future, capture))
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _on_cluster(function, items, scheduler, record, capture: bool) -> None:
    from distributed import as_completed

    client = connect(scheduler) if isinstance(scheduler, str) else scheduler
    try:
        futures = client.map(function, items, pure=False)
        index = {future.key: k for k, future in enumerate(futures)}
        try:
            for future in as_completed(futures, loop=client.loop):
                record(index[future.key], _settle(future, capture))
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if client is not scheduler:
            client.close()
