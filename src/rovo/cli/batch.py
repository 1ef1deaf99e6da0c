"""``rovo estimate LOGS... --out DIR``: many logs, one output each, here, in local processes or on a Dask cluster.

Each log is estimated exactly as ``rovo estimate LOG -o DIR/NAME.csv`` with
the same options would estimate it (the command itself runs once per log,
with its output and messages captured), so the files do not depend on
``--jobs`` or ``--scheduler``: they are the same, byte for byte. The logs
(paths, folders, globs) are expanded by :func:`expand_logs`; each output's
name is its log's (:func:`output_name`), two logs of one name are refused,
and ``DIR`` may be neither an input nor inside an input folder
(:func:`rovo._util.atomic.check_not_input`). Each output is written
atomically; a log that fails is reported with why, and the others go on.
The exit code is 0 if every log was estimated, 1 if some failed, 2 if the
command's own options were refused (then nothing ran).
"""

from __future__ import annotations

import glob
import io
import os
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import typer

from rovo.cli.common import console, fail

__all__ = ["Batch", "LogJob", "LogRun", "estimate_one", "expand_logs", "output_name", "plan_batch", "run_batch"]

#: File names of a log in a folder (a ROS 2 bag folder, one with metadata.yaml, is a log too).
LOG_SUFFIXES = (".csv", ".bag", ".db3", ".mcap")
#: ``rovo estimate``'s parameters that the batch sets per log or that are its own.
BATCH_PARAMETERS = {"log", "logs", "output", "out_dir", "jobs", "scheduler"}
#: Options naming one output file, which many logs cannot share.
SINGLE_OUTPUTS = {"plot": "--plot"}


def _is_bag_folder(path: Path) -> bool:
    return path.is_dir() and (path / "metadata.yaml").is_file()


def _folder_logs(folder: Path) -> list[Path]:
    """The logs directly in ``folder``: files with a log's suffix and ROS 2 bag folders, by name."""
    found = [p for p in sorted(folder.iterdir())
             if (p.is_file() and p.suffix.lower() in LOG_SUFFIXES and not _is_bag_folder(p.parent)) or _is_bag_folder(p)]
    if not found:
        fail(f"LOGS: the folder {folder} holds no log ({', '.join(LOG_SUFFIXES)} files or ROS 2 bag folders)")
    return found


def expand_logs(args) -> tuple[list[Path], list[Path]]:
    """The logs named by ``args`` (paths, folders, glob patterns) and the folders among them.

    A folder stands for the logs directly in it (a ROS 2 bag folder is one
    log); a pattern (``*``, ``?``, ``[``, ``**``) that names no existing
    path is expanded; a path that does not exist is kept (its estimate
    fails, and says so). A log named twice counts once.
    """
    logs, folders = [], []
    for arg in args:
        text = str(arg)
        if not os.path.lexists(text) and glob.has_magic(text):
            matches = sorted(glob.glob(text, recursive=True))
            if not matches:
                fail(f"LOGS: no file matches {text!r}")
        else:
            matches = [text]
        for match in map(Path, matches):
            if match.is_dir() and not _is_bag_folder(match):
                folders.append(match)
                logs += _folder_logs(match)
            else:
                logs.append(match)
    unique = {}
    for log in logs:
        unique.setdefault(os.path.realpath(log), log)
    return list(unique.values()), folders


def output_name(log: Path) -> str:
    """``DIR``'s file for ``log``: its name with ``.csv`` (a ROS 2 bag's storage file: its folder's name)."""
    log = Path(log)
    if log.suffix.lower() in (".db3", ".mcap") and _is_bag_folder(log.parent):
        return f"{log.parent.name}.csv"
    if _is_bag_folder(log):
        return f"{log.name}.csv"
    return f"{log.stem}.csv"


def _names(logs: list[Path]) -> list[str]:
    """Each log's output name; two logs of one name (ignoring case) are refused."""
    names, seen = [], {}
    for log in logs:
        name = output_name(log)
        other = seen.setdefault(name.casefold(), log)
        if other is not log:
            fail(f"--out: {other} and {log} would both be written to {name}: give logs of different names "
                 "(or estimate them into different folders)")
        names.append(name)
    return names


@dataclass(frozen=True)
class LogJob:
    """One log's run of ``rovo estimate``: its arguments (absolute paths) for ``LOG -o OUTPUT OPTIONS...``."""

    log: str
    output: str
    options: tuple[str, ...]


@dataclass(frozen=True)
class LogRun:
    """What one log's run gave: its exit code, what it printed, its wall time (s)."""

    code: int
    stdout: str
    stderr: str
    seconds: float


@dataclass(frozen=True)
class Batch:
    """The checked plan of a batch: its jobs, the folder, where they run."""

    jobs: list[LogJob]
    out: Path
    processes: int
    scheduler: str | None


def _text(value) -> str:
    """An option's value as ``rovo estimate`` reads it, with relative paths made absolute (workers may run elsewhere)."""
    if isinstance(value, Path):
        return str(value.resolve()) if os.path.lexists(value) else str(value)
    if isinstance(value, str) and value.lower().endswith(".urdf") and os.path.isfile(value):
        return str(Path(value).resolve())
    return repr(value) if isinstance(value, float) else str(value)


def per_log_options(ctx: typer.Context) -> tuple[str, ...]:
    """The options of this ``rovo estimate`` call that each log's run repeats (all but the batch's own)."""
    args = []
    for param in ctx.command.params:
        value = ctx.params.get(param.name)
        if param.name in BATCH_PARAMETERS or param.param_type_name != "option" or value is None or value == param.default:
            continue
        flag = max(param.opts, key=len)
        if param.is_flag:
            args += [flag] if value else []
            continue
        for item in value if param.multiple else [value]:
            args += [flag, _text(item)]
    return tuple(args)


def plan_batch(ctx: typer.Context, logs, output: Path | None, out: Path | None, jobs: int | None,
               scheduler: str | None) -> Batch | None:
    """``None`` for one log and ``-o`` (the command as it always was); else the checked :class:`Batch`."""
    if out is None and jobs is None and scheduler is None and len(logs or ()) == 1 and len(expand_logs(logs)[0]) == 1:
        return None
    if not logs:
        fail("give LOG files (or folders, or patterns) and --out DIR")
    if output is not None:
        fail("-o names one output file: with several logs (or --jobs, --scheduler) give --out DIR, which gets one file per log")
    if out is None:
        fail("give --out DIR for the estimates of several logs (one file per log)")
    for name, option in SINGLE_OUTPUTS.items():
        if ctx.params.get(name) is not None:
            fail(f"{option} names one file: it applies to one log (-o), not to --out DIR")
    if jobs is not None and jobs < 1:
        fail(f"--jobs must be >= 1, got {jobs}")
    if scheduler is not None and jobs is not None:
        fail("give --jobs (local processes) or --scheduler (a Dask cluster), not both")
    found, folders = expand_logs(logs)
    names = _names(found)
    targets = _check_out(out, found, folders, names, ctx)
    options = per_log_options(ctx)
    batch = [LogJob(str(Path(log).resolve()) if os.path.lexists(log) else str(log), str(target), options)
             for log, target in zip(found, targets)]
    return Batch(batch, out, jobs or 1, scheduler)


def _check_out(out: Path, logs: list[Path], folders: list[Path], names: list[str], ctx: typer.Context) -> list[Path]:
    """``--out DIR``: no input, not inside an input folder, a folder (created); each output checked; the outputs' paths."""
    from rovo._util.atomic import OutputError, check_not_input, check_output_path
    from rovo.cli.common import _files

    inputs = _files([logs, folders, ctx.params.get("urdf"), ctx.params.get("model_file")])
    try:
        check_not_input(out, inputs, directory=True)
        if os.path.lexists(out) and not out.is_dir():
            raise OutputError(f"{out}: is not a directory (--out names the folder for the estimates)")
        out.mkdir(parents=True, exist_ok=True)
        return [check_output_path(out.resolve() / name, inputs, force=bool(ctx.params.get("force"))) for name in names]
    except OutputError as exc:
        fail(f"--out: {exc}")
    except OSError as exc:
        fail(f"--out: {out}: cannot create the folder ({exc.strerror or exc})")


# ----------------------------------------------------------------------------- one log, wherever it runs


class _PerThread(io.TextIOBase):
    """A stand-in for ``sys.stdout`` or ``sys.stderr`` that sends a thread's writes to its own buffer while it has one."""

    def __init__(self, original):
        self.original = original
        self.local = threading.local()

    def _target(self):
        return getattr(self.local, "buffer", None) or self.original

    def write(self, text: str) -> int:
        return self._target().write(text)

    def flush(self) -> None:
        self._target().flush()

    def isatty(self) -> bool:
        return self._target().isatty()

    def fileno(self) -> int:
        return self._target().fileno()


_install_lock = threading.Lock()
_installed = [0]


class _Captured:
    """``with _Captured() as (out, err):`` this thread's writes to stdout and stderr go to two buffers."""

    def __enter__(self):
        with _install_lock:
            if _installed[0] == 0:
                sys.stdout, sys.stderr = _PerThread(sys.stdout), _PerThread(sys.stderr)
            _installed[0] += 1
        self.out, self.err = io.StringIO(), io.StringIO()
        sys.stdout.local.buffer, sys.stderr.local.buffer = self.out, self.err
        return self.out, self.err

    def __exit__(self, *exc) -> bool:
        sys.stdout.local.buffer = sys.stderr.local.buffer = None
        with _install_lock:
            _installed[0] -= 1
            if _installed[0] == 0:
                sys.stdout, sys.stderr = sys.stdout.original, sys.stderr.original
        return False


_command = threading.local()


def estimate_one(job: LogJob) -> LogRun:
    """Run ``rovo estimate LOG -o OUTPUT OPTIONS...`` for one log in this process; its exit code and messages."""
    import warnings

    from rovo._util.interrupts import _one_line

    if getattr(_command, "click", None) is None:
        from rovo.cli.common import app  # importing this module imported rovo.cli, which registered its commands

        _command.click = typer.main.get_command(app)
    start = time.perf_counter()
    with _Captured() as (out, err), warnings.catch_warnings():
        warnings.simplefilter("default")  # each log's warnings, not only the first log's of a process
        warnings.showwarning = _one_line
        try:
            code = _command.click.main(["estimate", job.log, "-o", job.output, *job.options], prog_name="rovo",
                                       standalone_mode=False)
        except typer.Exit as exc:
            code = exc.exit_code
        except Exception as exc:  # a usage error of the vendored Click, which the standalone command prints
            message = getattr(exc, "format_message", None)
            if message is None:
                raise
            err.write(f"error: {message()}\n")
            code = getattr(exc, "exit_code", 2)
    return LogRun(int(code or 0), out.getvalue(), err.getvalue(), time.perf_counter() - start)


# ----------------------------------------------------------------------------- the batch


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


class _Report:
    """Each log's outcome as it ends: its messages, the failures with why, each distinct warning once."""

    def __init__(self, batch: Batch, progress):
        self.batch, self.progress = batch, progress
        self.failed: list[tuple[str, str]] = []
        self.warned: set[str] = set()
        self.count = 0

    def __call__(self, index: int, outcome) -> None:
        job = self.batch.jobs[index]
        self.count += 1
        run = outcome.value if outcome.ok else None
        if run is None or run.code != 0:
            errors = [] if run is None else [line.removeprefix("error: ") for line in _lines(run.stderr)
                                             if not line.startswith("warning:")]
            why = "; ".join(errors) or (outcome.error if run is None else f"exit code {run.code}")
            self.failed.append((job.log, why))
            sys.stderr.write(f"error: {why if why.startswith(job.log) else f'{job.log}: {why}'}\n")
        if run is not None:
            for line in _lines(run.stderr):
                if line.startswith("warning:") and line not in self.warned:
                    self.warned.add(line)
                    sys.stderr.write(f"{line} ({job.log})\n")
            if run.code == 0:
                for line in _lines(run.stdout):
                    console.print(line, highlight=False, markup=False, soft_wrap=True)
        total = len(self.batch.jobs)
        self.progress.update(TASK, self.count / total, f"{self.count} of {total} done, {len(self.failed)} failed")


#: The progress task of a batch.
TASK = "estimating logs"


def run_batch(batch: Batch) -> None:
    """Run every log of ``batch`` (:func:`estimate_one`) and report; exit 1 if any failed."""
    from rovo._util.pool import SchedulerError, connect

    client = None
    if batch.scheduler is not None:
        try:  # no scheduler at the address: one line, before any work
            client = connect(batch.scheduler)
        except SchedulerError as exc:
            fail(f"--{exc}")
    where = (f"on the Dask cluster at {batch.scheduler}" if batch.scheduler else
             f"in {batch.processes} processes" if batch.processes > 1 else "in this process")
    try:
        _run_with_progress(batch, where, client)
    finally:
        if client is not None:
            client.close()


def _run_with_progress(batch: Batch, where: str, client) -> None:
    from rovo._util.pool import run_all
    from rovo._util.progress import Progress, choose_mode

    start = time.perf_counter()
    with Progress(choose_mode()) as progress:
        progress.note(f"estimating {len(batch.jobs)} logs into {batch.out} {where}")
        progress.start(TASK, f"0 of {len(batch.jobs)} done")
        report = _Report(batch, progress)
        run_all(estimate_one, batch.jobs, jobs=batch.processes, scheduler=client, done=report)
        progress.finish(TASK)
    ok = len(batch.jobs) - len(report.failed)
    console.print(f"estimated {ok} of {len(batch.jobs)} logs into {batch.out} in {time.perf_counter() - start:.1f} s"
                  + (f"; {len(report.failed)} failed: {', '.join(Path(log).name for log, _ in report.failed)}"
                     if report.failed else ""), highlight=False, markup=False, soft_wrap=True)
    if report.failed:
        raise typer.Exit(code=1)
