"""Progress of long commands on stderr: a bar on a terminal, status lines when piped, nothing when quiet.

A :class:`Progress` holds named tasks (an experiment, a tuning study, an
identification). On a terminal (``mode="bar"``) each running task is a Rich
progress bar with its elapsed time and, where the task knows how far it has
got, an estimate of the time left. When stderr is not a terminal
(``mode="plain"``, a log file or a pipe) it prints plain lines instead: one
when a task starts (once it has run for a second, so that a command that
fails on its input prints its one-line error alone) and one when it ends,
and every ``heartbeat`` seconds (10
by default, or ``ROVO_HEARTBEAT_S``) a line per running task with how far it
has got and its elapsed time, so that a log shows the command is alive.
``mode="quiet"`` prints nothing.

Code that runs inside a task reports through a callback
``progress(fraction, detail)`` (:data:`ProgressCallback`): ``fraction`` of
the task done, in [0, 1], and a few words on what it is doing. Functions
that accept one default to :func:`silent`.

>>> with Progress("plain") as progress:               # doctest: +SKIP
...     progress.start("adaptive-noise")
...     progress.update("adaptive-noise", 0.4, "sigma = 0.04 deg")
...     progress.finish("adaptive-noise")
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass

MODES = ("bar", "plain", "quiet")
HEARTBEAT_S = 10.0
HEARTBEAT_ENV = "ROVO_HEARTBEAT_S"  # overrides HEARTBEAT_S, e.g. for a log with a line every minute
START_DELAY_S = 1.0  # a task's "started" line waits this long, so that input errors stay one line

#: ``progress(fraction, detail)``: how far a task has got (0..1) and what it is doing.
ProgressCallback = Callable[[float, str], None]


def silent(fraction: float, detail: str = "") -> None:
    """A :data:`ProgressCallback` that reports nothing (the default of functions that take one)."""


def choose_mode(quiet: bool = False, stream=None) -> str:
    """``"quiet"`` if asked, else ``"bar"`` when ``stream`` (default stderr) is a terminal, else ``"plain"``."""
    if quiet:
        return "quiet"
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return "bar" if isatty is not None and isatty() else "plain"


@dataclass
class _Task:
    started: float
    fraction: float | None = None
    detail: str = ""
    announced: bool = False  # its "started" line is out (plain mode)


def _seconds(s: float) -> str:
    return f"{s:.1f} s" if s < 60 else f"{int(s) // 60} min {int(s) % 60:02d} s"


class Progress:
    """Named tasks reported on stderr as a Rich bar, as plain status lines, or not at all.

    Parameters
    ----------
    mode : {"bar", "plain", "quiet"}
        See the module docstring; :func:`choose_mode` picks one for a command.
    stream : file, optional
        Where to write (default ``sys.stderr``).
    heartbeat : float, optional
        Seconds between the status lines of running tasks in plain mode
        (default: the environment variable ``ROVO_HEARTBEAT_S``, else 10).
    clock : callable, optional
        Monotonic clock in seconds (a parameter so that tests can step it).

    Notes
    -----
    Use it as a context manager: entering starts the heartbeat thread (plain
    mode) or the live bar (bar mode), leaving stops them. Its methods may be
    called from any thread.
    """

    def __init__(self, mode: str = "plain", *, stream=None, heartbeat: float | None = None, clock=time.monotonic):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if heartbeat is None:
            try:
                heartbeat = float(os.environ.get(HEARTBEAT_ENV, HEARTBEAT_S))
            except ValueError:
                raise ValueError(f"{HEARTBEAT_ENV} must be a number of seconds, got {os.environ[HEARTBEAT_ENV]!r}") from None
        if not heartbeat > 0:
            raise ValueError(f"heartbeat must be > 0 s, got {heartbeat!r}")
        self.mode, self.heartbeat, self._clock = mode, float(heartbeat), clock
        self._stream = stream
        self._tasks: dict[str, _Task] = {}
        self._lock = threading.RLock()
        self._t0 = clock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar = None
        self._bar_ids: dict[str, int] = {}

    # ------------------------------------------------------------------ context

    def __enter__(self) -> Progress:
        self._t0 = self._clock()
        if self.mode == "plain":
            self._stop.clear()
            self._thread = threading.Thread(target=self._heartbeat_loop, name="rovo-progress", daemon=True)
            self._thread.start()
        elif self.mode == "bar":
            self._bar = _rich_progress(self._stream)
            self._bar.start()
        return self

    def __exit__(self, *exc) -> bool:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
        return False

    # ------------------------------------------------------------------ tasks

    def start(self, name: str, detail: str = "", *, measured: bool = True) -> None:
        """Begin task ``name``; ``measured`` tasks report a fraction done (a bar with an ETA), others only run."""
        with self._lock:
            self._tasks[name] = _Task(self._clock(), 0.0 if measured else None, detail)
            if self._bar is not None:
                self._bar_ids[name] = self._bar.add_task(self._describe(name, detail), total=1.0 if measured else None)

    def update(self, name: str, fraction: float | None = None, detail: str | None = None) -> None:
        """Record that task ``name`` is ``fraction`` done (clipped to [0, 1]) and doing ``detail``."""
        with self._lock:
            task = self._tasks.get(name)
            if task is None:
                return
            if fraction is not None and task.fraction is not None:
                task.fraction = min(max(float(fraction), 0.0), 1.0)
            if detail is not None:
                task.detail = detail
            if self._bar is not None and name in self._bar_ids:
                self._bar.update(self._bar_ids[name], completed=task.fraction, description=self._describe(name, task.detail))

    def finish(self, name: str, summary: str = "") -> float:
        """End task ``name`` (one line in plain mode, with ``summary``); returns its duration in seconds."""
        with self._lock:
            task = self._tasks.pop(name, None)
            took = self._clock() - task.started if task is not None else 0.0
            if self.mode == "plain":
                self._line(f"{name}: done in {_seconds(took)}" + (f" ({summary})" if summary else ""))
            elif self._bar is not None and name in self._bar_ids:
                self._bar.remove_task(self._bar_ids.pop(name))
            return took

    @contextmanager
    def task(self, name: str, detail: str = "", *, measured: bool = True):
        """``with progress.task(name):`` — :meth:`start`, then :meth:`finish` if the block succeeds.

        Yields the task's :meth:`callback`. A block that raises ends the task
        without a "done" line.
        """
        self.start(name, detail, measured=measured)
        try:
            yield self.callback(name)
        except BaseException:
            self._drop(name)
            raise
        self.finish(name)

    def _drop(self, name: str) -> None:
        with self._lock:
            self._tasks.pop(name, None)
            if self._bar is not None and name in self._bar_ids:
                self._bar.remove_task(self._bar_ids.pop(name))

    def callback(self, name: str) -> ProgressCallback:
        """A :data:`ProgressCallback` that updates task ``name``."""
        return lambda fraction, detail="": self.update(name, fraction, detail)

    def note(self, text: str) -> None:
        """One line in plain mode (e.g. what the command is about to do); nothing in the other modes."""
        with self._lock:
            if self.mode == "plain":
                self._line(text)

    def announce(self) -> None:
        """Print the "started" line of each task running for ``START_DELAY_S`` (plain mode), stamped when it started.

        The lines wait so that a command that fails on its input at once
        prints its one-line error alone; the heartbeat thread calls this.
        """
        with self._lock:
            if self.mode != "plain":
                return
            now = self._clock()
            for name, task in self._tasks.items():
                if not task.announced and now - task.started >= START_DELAY_S:
                    task.announced = True
                    self._line(f"{name}: started", at=task.started)

    def beat(self) -> None:
        """Print one status line per running task (plain mode); the heartbeat thread calls this."""
        with self._lock:
            if self.mode != "plain":
                return
            self.announce()
            now = self._clock()
            for name, task in self._tasks.items():
                parts = [f"{100 * task.fraction:.0f} %"] if task.fraction is not None else []
                parts += [task.detail] if task.detail else []
                parts.append(f"{_seconds(now - task.started)} so far")
                self._line(f"{name}: " + ", ".join(parts))

    # ------------------------------------------------------------------ output

    def _heartbeat_loop(self) -> None:
        tick = min(START_DELAY_S, self.heartbeat) / 2
        last_beat = self._clock()
        while not self._stop.wait(tick):
            if self._clock() - last_beat >= self.heartbeat:
                last_beat = self._clock()
                self.beat()
            else:
                self.announce()

    def _line(self, text: str, at: float | None = None) -> None:
        stream = sys.stderr if self._stream is None else self._stream
        when = self._clock() if at is None else at
        stream.write(f"[{_seconds(when - self._t0):>10}] {text}\n")
        stream.flush()

    @staticmethod
    def _describe(name: str, detail: str) -> str:
        return f"{name}: {detail}" if detail else name


def _rich_progress(stream):
    """A transient Rich progress display on ``stream``: bar, percentage, elapsed and remaining time."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, SpinnerColumn, TaskProgressColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    console = Console(file=stream, stderr=stream is None)
    return Progress(
        SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
        TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(), console=console, transient=True,
    )
