"""Atomic files and folders, stale temporaries, and the output paths that are refused."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from rovo._util.atomic import (
    MARKER,
    OutputError,
    atomic_directory,
    atomic_file,
    check_output_path,
    remove_stale,
    write_text,
)
from rovo._util.atomic import _signals_held


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def _dead_pid() -> int:
    """The id of a process that has ended."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


# --- files -------------------------------------------------------------------------


def test_atomic_file_replaces_the_target_only_when_complete(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    with atomic_file(path) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".out.csv.") and tmp.name.endswith(".tmp")
        tmp.write_text("new\n")
        assert path.read_text() == "old\n"
    assert path.read_text() == "new\n" and _names(tmp_path) == ["out.csv"]


def test_a_failed_or_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    for error in (RuntimeError, KeyboardInterrupt):
        with pytest.raises(error):
            with atomic_file(path) as tmp:
                tmp.write_text("half")
                raise error()
        assert path.read_text() == "old\n" and _names(tmp_path) == ["out.csv"]


def test_the_new_file_keeps_the_mode_of_the_file_it_replaces(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    os.chmod(path, 0o640)
    write_text(path, "new\n")
    assert path.stat().st_mode & 0o777 == 0o640


def test_a_symlink_target_is_replaced_by_a_file_and_what_it_pointed_to_is_kept(tmp_path):
    data = tmp_path / "data.csv"
    data.write_text("precious\n")
    link = tmp_path / "link.csv"
    link.symlink_to(data)
    write_text(link, "new\n")
    assert not link.is_symlink() and link.read_text() == "new\n" and data.read_text() == "precious\n"


def test_atomic_file_refuses_a_folder_and_a_missing_folder(tmp_path):
    with pytest.raises(OutputError, match="it is a directory"):
        with atomic_file(tmp_path):
            pass
    with pytest.raises(OutputError, match="does not exist"):
        with atomic_file(tmp_path / "nowhere" / "x.csv"):
            pass


# --- stale temporaries -------------------------------------------------------------


def test_stale_temporaries_of_the_target_are_removed_and_live_or_other_ones_kept(tmp_path):
    dead = _dead_pid()
    stale_file = tmp_path / f".out.csv.{dead}.abc123.tmp"
    stale_dir = tmp_path / f".out.csv.{dead}.def456.tmp"
    legacy = tmp_path / ".out.csv.k2j4h5.tmp"  # no process id: from an older writer
    live = tmp_path / f".out.csv.{os.getpid()}.ghi789.tmp"
    other = tmp_path / f".out.csv.x.{dead}.abc123.tmp"  # of the target "out.csv.x"
    for p in (stale_file, legacy, live, other):
        p.write_text("")
    stale_dir.mkdir()
    (stale_dir / "inside").write_text("")
    removed = remove_stale(tmp_path / "out.csv")
    assert sorted(removed) == sorted([stale_file, stale_dir, legacy])
    assert live.exists() and other.exists()


def test_the_next_write_of_the_same_target_removes_its_stale_temporaries(tmp_path):
    stale = tmp_path / f".out.csv.{_dead_pid()}.abc123.tmp"
    stale.write_text("half")
    write_text(tmp_path / "out.csv", "new\n")
    assert _names(tmp_path) == ["out.csv"]


# --- folders -----------------------------------------------------------------------


def test_atomic_directory_appears_complete_with_its_marker(tmp_path):
    out = tmp_path / "runs" / "a"
    with atomic_directory(out) as build:
        (build / "x.txt").write_text("x")
        assert not out.exists() and build.parent == out.parent
    assert _names(out) == [MARKER, "x.txt"]
    assert _names(tmp_path / "runs") == ["a"]


def test_atomic_directory_replaces_a_folder_it_wrote_and_an_empty_one(tmp_path):
    out = tmp_path / "a"
    out.mkdir()
    for content in ("first", "second"):
        with atomic_directory(out) as build:
            (build / f"{content}.txt").write_text(content)
        assert _names(out) == [MARKER, f"{content}.txt"]
    assert _names(tmp_path) == ["a"]


def test_an_interrupted_folder_leaves_the_old_one_and_no_temporary(tmp_path):
    out = tmp_path / "a"
    with atomic_directory(out) as build:
        (build / "old.txt").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_directory(out) as build:
            (build / "new.txt").write_text("new")
            raise KeyboardInterrupt
    assert _names(out) == [MARKER, "old.txt"] and _names(tmp_path) == ["a"]


@pytest.mark.parametrize("kind", ["foreign folder", "file"])
def test_atomic_directory_refuses_what_it_did_not_write(tmp_path, kind):
    out = tmp_path / "a"
    if kind == "file":
        out.write_text("a log")
    else:
        out.mkdir()
        (out / "log.csv").write_text("a log")
    with pytest.raises(OutputError, match="not a directory" if kind == "file" else "did not write"):
        with atomic_directory(out):
            pass
    assert _names(tmp_path) == ["a"]


def test_a_folder_that_becomes_foreign_meanwhile_is_kept_and_the_new_one_dropped(tmp_path):
    out = tmp_path / "a"
    with pytest.raises(OutputError, match="did not write"):
        with atomic_directory(out) as build:
            (build / "new.txt").write_text("new")
            out.mkdir()
            (out / "theirs.txt").write_text("theirs")
    assert _names(out) == ["theirs.txt"] and _names(tmp_path) == ["a"]


def _swap_interrupted(sigint_handler, done: list) -> None:
    """A swap during which SIGINT arrives, with ``sigint_handler`` installed around it; ``done`` gets what it finished."""
    previous = signal.signal(signal.SIGINT, sigint_handler)
    try:
        with _signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("swap finished")
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_signal_during_the_swap_of_folders_acts_after_it():
    # Python's own SIGINT handler, as in a terminal (a job started in the background of a shell has SIGINT ignored)
    done = []
    with pytest.raises(KeyboardInterrupt):
        _swap_interrupted(signal.default_int_handler, done)
    assert done == ["swap finished"]


def test_a_signal_the_process_ignores_stays_ignored_after_the_swap():
    done = []
    _swap_interrupted(signal.SIG_IGN, done)
    assert done == ["swap finished"]


# --- the policy --------------------------------------------------------------------


def test_an_output_that_is_an_input_is_refused_by_any_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = tmp_path / "log.csv"
    log.write_text("data")
    (tmp_path / "sub").mkdir()
    os.symlink(log, tmp_path / "link.csv")
    os.link(log, tmp_path / "hard.csv")
    for out in ("log.csv", str(log), "sub/../log.csv", "nosuchdir/../log.csv", "link.csv", "hard.csv"):
        with pytest.raises(OutputError, match="is the input file"):
            check_output_path(out, [log], force=True)
    with pytest.raises(OutputError, match="contains the input file"):
        check_output_path(tmp_path, [log], directory=True, force=True)
    assert check_output_path("other.csv", [log]).name == "other.csv"


def test_symlinks_and_read_only_outputs_need_force(tmp_path):
    target = tmp_path / "target.csv"
    target.write_text("x")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    read_only = tmp_path / "ro.csv"
    read_only.write_text("x")
    os.chmod(read_only, 0o444)
    with pytest.raises(OutputError, match="symbolic link"):
        check_output_path(link)
    with pytest.raises(OutputError, match="read-only"):
        check_output_path(read_only)
    assert check_output_path(link, force=True) == link
    assert check_output_path(read_only, force=True) == read_only


def test_folder_outputs_that_are_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("x")
    with pytest.raises(OutputError, match="not a directory"):
        check_output_path(tmp_path / "file", directory=True)
    with pytest.raises(OutputError, match="not a directory"):
        check_output_path(tmp_path / "file" / "sub", directory=True)
    with pytest.raises(OutputError, match="did not write"):
        check_output_path(tmp_path / "foreign", directory=True, force=True)
    with pytest.raises(OutputError, match="is a directory"):
        check_output_path(tmp_path / "foreign")
    assert check_output_path(tmp_path / "new" / "run", directory=True).name == "run"
