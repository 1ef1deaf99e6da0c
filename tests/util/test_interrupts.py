"""Ctrl-C, SIGTERM and SIGKILL: one line and exit 130/143, and outputs that are complete or absent.

The kill tests start ``python -m rovo`` commands, wait until the command
line has installed its signal handlers (the SIGTERM bit of ``SigCgt`` in
``/proc/PID/status``), and signal them at seeded random moments: during the
work, or just after the temporary of the output has appeared (the write).
Afterwards the output is either absent (or, for ``estimate``, the previous
file) or complete; SIGINT and SIGTERM leave no temporary; after SIGKILL a
stale temporary may remain, and the next run of the same target removes it.
"""

from __future__ import annotations

import io
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import redirect_stderr
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import rovo
from rovo._util import interrupts
from rovo._util.atomic import MARKER
from rovo.logs import Log, read_velocities, write_log

SRC = str(Path(rovo.__file__).resolve().parents[1])
HAVE_PROC = Path("/proc/self/status").is_file()
needs_proc = pytest.mark.skipif(not HAVE_PROC, reason="needs /proc to see when the command is ready")


# --- rovo._util.interrupts.run in this process ------------------------------------------------


@pytest.fixture(autouse=True)
def _in_this_process(monkeypatch):
    """``interrupts.run`` ends its process (at once after an interrupt) and leaves SIGINT and SIGTERM
    ignored; here it raises ``SystemExit`` instead, and the handlers are restored."""
    monkeypatch.setattr(interrupts, "_exit_now", lambda code: sys.exit(code))
    saved = {s: signal.getsignal(s) for s in interrupts.EXIT_CODES}
    yield
    for s, handler in saved.items():
        signal.signal(s, handler)


def _run(main):
    err = io.StringIO()
    with redirect_stderr(err), pytest.raises(SystemExit) as exit_:
        interrupts.run(main)
    return exit_.value.code, err.getvalue()


def test_a_keyboard_interrupt_ends_in_one_line_and_130():
    def main():
        raise KeyboardInterrupt

    assert _run(main) == (130, "interrupted\n")


def test_sigterm_unwinds_the_command_then_ends_in_one_line_and_143():
    unwound = []

    def main():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        finally:
            unwound.append(True)

    assert _run(main) == (143, "terminated\n")
    assert unwound == [True]
    os.kill(os.getpid(), signal.SIGTERM)  # ignored once the command has ended


def test_exit_codes_pass_through_and_an_os_error_is_one_line_and_1():
    def fails():
        sys.exit(2)

    def disk_full():
        raise OSError(28, "No space left on device")

    assert _run(fails) == (2, "")
    assert _run(disk_full) == (1, "error: [Errno 28] No space left on device\n")


# --- commands in subprocesses -------------------------------------------------------------


def _start(args, cwd):
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen([sys.executable, "-m", "rovo", *map(str, args)], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _ready(proc, timeout=60.0) -> None:
    """Wait until the command line's SIGTERM handler is installed (or the process has ended)."""
    deadline = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            status = Path(f"/proc/{proc.pid}/status").read_text()
        except OSError:
            return
        caught = next(int(line.split()[1], 16) for line in status.splitlines() if line.startswith("SigCgt:"))
        if caught >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.01)


def _temporaries(target: Path) -> list[Path]:
    return sorted(target.parent.glob(f".{target.name}.*.tmp"))


def _writing(proc, target: Path) -> None:
    """Wait until a temporary of ``target`` appears (the write has begun) or the process ends."""
    while proc.poll() is None and not _temporaries(target):
        time.sleep(0.002)


def _signal_at(args, cwd, target, signum, moment, delay):
    """Run a command, signal it ``delay`` s after ``moment`` ("working": once ready; "writing"); (rc, stderr)."""
    proc = _start(args, cwd)
    _ready(proc)
    if moment == "writing":
        _writing(proc, target)
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(signum)
    _, err = proc.communicate(timeout=180)
    return proc.returncode, _without_progress(err.decode())


def _without_progress(err: str) -> str:
    """stderr less the plain progress lines (``[   1.2 s] ...``), which a piped command prints as it works."""
    return "".join(line for line in err.splitlines(keepends=True) if not line.startswith("["))


def _run_folder_complete(folder: Path, experiment: str = "tracking") -> bool:
    names = {p.name for p in folder.iterdir()}
    return {MARKER, "report.html", "report.md", "results.json", experiment} <= names and \
        json.loads((folder / "results.json").read_text())[0]["experiment"] == experiment


def _synthesized_complete(folder: Path) -> bool:
    return {p.name for p in folder.iterdir()} == {MARKER, "excitation_01.csv", "truth.json"} and \
        json.loads((folder / "truth.json").read_text())["logs"][0]["file"] == "excitation_01.csv"


ROWS = 100_000


def _large_log(path: Path) -> Path:
    t = np.arange(ROWS) * 0.004
    q = np.column_stack([0.5 * np.sin(t), 0.2 * np.cos(t)])
    tau = rovo.models.load("puma560-2dof").inverse_dynamics(q, np.gradient(q, t, axis=0), np.zeros_like(q))
    write_log(path, Log(t, q, tau))
    return path


OLD_VELOCITIES = "t,v1,v2\n0.0,1.0,2.0\n1.0,1.0,2.0\n"


@dataclass
class Case:
    """A command whose output is signalled: how to run it, where it writes, what a complete output is."""

    command: Callable[[Path], list]  # the arguments for an output path
    output: Callable[[str], Path]  # the output path of the run that gets a signal (by name)
    complete: Callable[[Path], bool]  # the output is complete, or absent (or, for estimate, the previous file)
    work_s: float  # about how long the work takes once the command is ready (s)


def _case(name, tmp_path) -> Case:
    if name == "run":
        return Case(lambda out: ["run", "tracking", "--out", out], lambda s: tmp_path / f"run-{s}",
                    lambda out: not out.exists() or _run_folder_complete(out), 6.0)
    if name == "estimate":
        log = _large_log(tmp_path / "large.csv")

        def output(s):
            out = tmp_path / f"v-{s}.csv"
            out.write_text(OLD_VELOCITIES)  # the previous result, which must survive whole or be replaced whole
            return out

        return Case(lambda out: ["estimate", log, "--model", "puma560-2dof", "--K", "20,20", "-o", out], output,
                    lambda out: out.read_text() == OLD_VELOCITIES or read_velocities(out, 2)[1].shape == (ROWS, 2), 1.5)
    args = ["identify", "--synthesize", "--model", "puma560-2dof", "--logs", "1", "--duration", "10", "--seed", "1"]
    return Case(lambda out: [*args, "--out", out], lambda s: tmp_path / f"syn-{s}",
                lambda out: not out.exists() or _synthesized_complete(out), 1.0)


SIGNALS = [(signal.SIGINT, "working"), (signal.SIGTERM, "writing"), (signal.SIGKILL, "writing")]


@pytest.mark.slow
@needs_proc
@pytest.mark.parametrize("name, seed", [("run", 0), ("estimate", 1), ("identify", 2)])
def test_killed_commands_leave_complete_outputs_or_none(tmp_path, name, seed):
    case = _case(name, tmp_path)
    rng = random.Random(seed)
    plans = []
    for signum, moment in SIGNALS:
        delay = rng.uniform(0.0, case.work_s if moment == "working" else 0.2)
        plans.append((signum, moment, delay, case.output(signum.name)))
    with ThreadPoolExecutor(len(plans)) as pool:  # the three processes at once: the test stays short
        outcomes = list(pool.map(lambda p: _signal_at(case.command(p[3]), tmp_path, p[3], p[0], p[1], p[2]), plans))
    for (signum, moment, delay, out), (rc, err) in zip(plans, outcomes):
        what = f"{name}: {signum.name} {delay:.3f} s after {moment}: rc {rc}, stderr {err!r}"
        assert case.complete(out), what
        if signum == signal.SIGKILL:
            assert rc in (0, -signal.SIGKILL), what
            continue
        code, message = interrupts.EXIT_CODES[signum], interrupts.MESSAGES[signum]
        assert (rc, err) in ((0, ""), (code, message + "\n")), what
        assert _temporaries(out) == [], what
    # the next run of the target a SIGKILL hit removes its stale temporary and completes (for the run
    # folder a shorter experiment than tracking: the target is the folder)
    killed = plans[-1][3]
    proc = _start(["run", "servo", "--out", killed] if name == "run" else case.command(killed), tmp_path)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err.decode()
    assert _temporaries(killed) == []
    assert _run_folder_complete(killed, "servo") if name == "run" else killed.exists() and case.complete(killed)


LONG_COMMANDS = [
    ["stability", "--model", "puma560-2dof", "--theorem", "1", "--K", "100,100", "--vmax", "1", "--empirical"],
    ["tune", "pd-step", "--method", "filtered-pd", "--n-trials", "50", "--seeds", "1", "--out", "tuned"],
]


@pytest.mark.slow
@needs_proc
def test_ctrl_c_in_long_commands_is_one_line_and_130(tmp_path):
    def interrupt(args):
        proc = _start(args, tmp_path)
        _ready(proc)
        time.sleep(1.0)
        running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        return running, proc.returncode, _without_progress(err.decode())

    with ThreadPoolExecutor(len(LONG_COMMANDS)) as pool:
        for args, outcome in zip(LONG_COMMANDS, pool.map(interrupt, LONG_COMMANDS)):
            assert outcome == (True, 130, "interrupted\n"), args[0]
    assert list(tmp_path.iterdir()) == []  # no tuning folder, no temporary
