"""Progress on stderr: plain status lines when piped, a bar on a terminal, nothing when quiet."""

from __future__ import annotations

import io
import re
import threading

import pytest

from rovo._util.progress import Progress, choose_mode, silent


class Clock:
    """A clock the test steps by hand."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_choose_mode():
    assert choose_mode(quiet=True, stream=Terminal()) == "quiet"
    assert choose_mode(stream=Terminal()) == "bar"
    assert choose_mode(stream=io.StringIO()) == "plain"


def test_plain_lines_for_start_heartbeat_and_finish():
    out, clock = io.StringIO(), Clock()
    progress = Progress("plain", stream=out, clock=clock)
    progress.start("adaptive-noise")
    clock.now += 12.0
    progress.update("adaptive-noise", 0.4, "recommended law, sigma = 0.04 deg")
    progress.beat()
    clock.now += 3.5
    assert progress.finish("adaptive-noise", "6 of 10 done") == pytest.approx(15.5)
    lines = out.getvalue().splitlines()
    assert lines == [
        "[     0.0 s] adaptive-noise: started",
        "[    12.0 s] adaptive-noise: 40 %, recommended law, sigma = 0.04 deg, 12.0 s so far",
        "[    15.5 s] adaptive-noise: done in 15.5 s (6 of 10 done)",
    ]


def test_heartbeat_names_every_running_task_and_only_those():
    out, clock = io.StringIO(), Clock()
    progress = Progress("plain", stream=out, clock=clock)
    progress.start("force")
    progress.start("identifying", measured=False)
    progress.start("servo")
    progress.finish("servo")
    clock.now += 75.0
    progress.beat()
    assert out.getvalue().splitlines() == [
        "[     0.0 s] servo: done in 0.0 s",
        "[     0.0 s] force: started",  # announced late, stamped when it started
        "[     0.0 s] identifying: started",
        "[1 min 15 s] force: 0 %, 1 min 15 s so far",
        "[1 min 15 s] identifying: 1 min 15 s so far",
    ]


def test_started_lines_wait_a_second():
    out, clock = io.StringIO(), Clock()
    progress = Progress("plain", stream=out, clock=clock)
    progress.start("identifying")
    progress.announce()
    assert out.getvalue() == ""  # an input error now would be the only line
    clock.now += 1.0
    progress.announce()
    progress.announce()
    assert out.getvalue() == "[     0.0 s] identifying: started\n"


def test_fraction_is_clipped_and_unknown_tasks_are_ignored():
    out = io.StringIO()
    progress = Progress("plain", stream=out, clock=Clock())
    progress.start("a")
    progress.update("a", 1.7)
    progress.update("never-started", 0.5, "ignored")
    progress.beat()
    assert "a: 100 %" in out.getvalue() and "never-started" not in out.getvalue()


def test_heartbeat_thread_prints_while_a_task_runs():
    out = io.StringIO()
    seen = threading.Event()

    class Watched(io.StringIO):
        def write(self, text):
            out.write(text)
            if "so far" in text:
                seen.set()
            return len(text)

    with Progress("plain", stream=Watched(), heartbeat=0.01) as progress:
        progress.start("long")
        assert seen.wait(timeout=30), out.getvalue()
    assert re.search(r"long: 0 %, .* so far", out.getvalue())


def test_task_block_finishes_on_success_only():
    out = io.StringIO()
    progress = Progress("plain", stream=out, clock=Clock())
    with progress.task("ok", measured=False) as report:
        report(0.5, "half")
    with pytest.raises(RuntimeError), progress.task("broken"):
        raise RuntimeError("boom")
    text = out.getvalue()
    assert "ok: done" in text and "broken" not in text
    progress.beat()  # neither task is running any more
    assert out.getvalue() == text


def test_quiet_prints_nothing():
    out = io.StringIO()
    with Progress("quiet", stream=out) as progress:
        progress.note("hello")
        with progress.task("a") as report:
            report(0.5, "half")
        progress.beat()
    assert out.getvalue() == ""


def test_bar_mode_draws_on_the_stream():
    out = Terminal()
    with Progress("bar", stream=out) as progress:
        with progress.task("fair-comparison") as report:
            report(0.5, "tuning tracking/observer")
    assert "fair-comparison" in out.getvalue()


def test_heartbeat_from_the_environment(monkeypatch):
    monkeypatch.setenv("ROVO_HEARTBEAT_S", "2.5")
    assert Progress("plain").heartbeat == 2.5
    monkeypatch.setenv("ROVO_HEARTBEAT_S", "often")
    with pytest.raises(ValueError, match="ROVO_HEARTBEAT_S"):
        Progress("plain")
    with pytest.raises(ValueError, match="mode"):
        Progress("loud")


def test_silent_accepts_a_report():
    assert silent(0.5, "anything") is None
