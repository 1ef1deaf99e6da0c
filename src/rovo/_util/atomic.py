"""Outputs that are complete or absent: atomic files and folders, and the paths rovo refuses to write.

Every file and folder rovo writes is built under a hidden temporary name
beside its target, ``.NAME.rovo-<pid>.<random>.tmp``, and renamed onto the
target only when it is complete:

* :func:`atomic_file` yields the temporary path of a file; on success it
  replaces the target with ``os.replace`` (one rename: a reader sees the old
  file or the new one, never part of either);
* :func:`atomic_directory` yields the temporary path of a folder; on success
  it writes the marker file :data:`MARKER` into it and renames it onto the
  target. An existing target folder is moved aside, the new one renamed in
  its place and the old one removed; SIGINT and SIGTERM are held back during
  the two renames (in the main thread), so an interrupt leaves the old
  folder or the new one.
  Only a folder that is empty or holds the marker (one rovo wrote this way)
  is replaced; any other is refused.

If the writer fails or is interrupted (``KeyboardInterrupt``, or SIGTERM
turned into one by :mod:`rovo._util.interrupts`), the temporary is removed. After a
SIGKILL it stays behind; the next write into the same folder removes it,
whatever its target was (a run folder named after the time it started is
never written again): a temporary is stale once the process whose id it
carries has ended, and the ``rovo-`` tag makes it rovo's, see
:func:`remove_stale`.

**Only regular files are replaced.** A path that is a FIFO or a character
device (``/dev/null``, a terminal), or names a descriptor of the process
(``/dev/stdout``, ``/dev/fd/N``), is a *stream*: the complete output is
copied into it (it is not renamed over, and it cannot be atomic). Any other
kind of file — a socket, a block device — is refused (:func:`output_kind`).

:func:`check_output_path` is the command line's policy, applied before a
command starts work: an output that is one of the command's inputs (by path,
through ``..``, a symbolic link or a hard link) or, for a folder, contains one
is refused; so is a symbolic link given as the output and an existing
read-only output, unless ``force`` (which then replaces the link itself,
never its target, and the read-only file, keeping its mode).
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = [
    "MARKER",
    "OutputError",
    "atomic_directory",
    "atomic_file",
    "check_not_input",
    "check_output_path",
    "output_kind",
    "remove_stale",
    "save_figure",
    "write_text",
]

#: File that marks a folder written completely by :func:`atomic_directory`.
MARKER = ".rovo-complete"

#: Tag of rovo's temporaries, before the writer's process id: ``.NAME.rovo-<pid>.<random>.tmp``.
TAG = "rovo-"
# what follows ".NAME." in a temporary's name: rovo-<pid>.<random>.tmp, or (older writers) <pid>.<random>.tmp
_TEMPORARY = re.compile(r"(?:(?:rovo-)?(\d+)\.)?\w+\.tmp")
_TAGGED = re.compile(r"\..+\.rovo-(\d+)\.\w+\.tmp")  # a tagged temporary of any target
# a name for one of the process's own descriptors
_DESCRIPTOR = re.compile(r"/(?:dev/(?:stdout|stderr|fd/\d+)|proc/(?:self|thread-self|\d+)/fd/\d+)")


class OutputError(ValueError):
    """An output path that rovo refuses to write, or cannot write; the message starts with the path."""


# ----------------------------------------------------------------------------- temporaries


def _prefix(target: Path) -> str:
    return f".{target.name}.{TAG}{os.getpid()}."


def _process_alive(pid: int) -> bool:
    if os.name == "nt":  # os.kill would end the process there: take every writer as alive
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OverflowError:
        return False
    return True


def _remove(path: Path) -> None:
    """Remove a file or folder tree; nothing if it is gone. Read-only entries are made writable first."""

    def writable_then_retry(function, name, _exc_info):
        parent = os.path.dirname(name)
        os.chmod(parent, stat.S_IMODE(os.lstat(parent).st_mode) | stat.S_IRWXU)
        function(name)

    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, onerror=writable_then_retry)
        else:
            path.unlink()
    except FileNotFoundError:
        pass


def remove_stale(target) -> list[Path]:
    """Remove the temporaries left beside ``target`` by writers that have ended (e.g. after a SIGKILL).

    Parameters
    ----------
    target : str or os.PathLike
        The file or folder about to be written. Its own temporaries
        ``.NAME.rovo-<pid>.<random>.tmp`` (and the untagged
        ``.NAME.<pid>.<random>.tmp`` of older writers) are looked for, and so
        are the tagged temporaries of any other target in the same folder:
        an earlier run may have written a name that is never written again.

    Returns
    -------
    list of Path
        The temporaries removed. Those of a writer that is still running
        (its process id is alive) are left alone, and on Windows, where
        rovo does not probe other processes, all that carry a process id.
    """
    target = Path(target)
    head = f".{target.name}."
    removed = []
    for name in glob.glob(glob.escape(str(target.parent)) + os.sep + ".*.tmp"):
        tmp = Path(name)
        own = _TEMPORARY.fullmatch(tmp.name[len(head):]) if tmp.name.startswith(head) else None
        match = own or _TAGGED.fullmatch(tmp.name)
        if match is None:  # not a temporary of rovo's
            continue
        pid = match.group(1)
        if pid is None or not _process_alive(int(pid)):
            _remove(tmp)
            removed.append(tmp)
    return removed


def output_kind(path) -> str:
    """What writing to ``path`` means: ``"absent"``, ``"file"``, ``"link"``, ``"directory"``, ``"stream"`` or ``"special"``.

    ``"stream"`` is a FIFO or a character device (``/dev/null``, a
    terminal), a symbolic link to one, or a name of one of the process's
    descriptors (``/dev/stdout``, ``/dev/fd/1``): written into directly.
    ``"special"`` is any other kind of file (a socket, a block device),
    which rovo never writes. ``"link"`` is a symbolic link to anything else
    (or a dangling one).
    """
    path = Path(path)
    try:
        mode = path.lstat().st_mode
    except (FileNotFoundError, NotADirectoryError):  # nothing there (a file in place of a folder on its way)
        return "absent"
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISDIR(mode):
        return "directory"
    if stat.S_ISFIFO(mode) or stat.S_ISCHR(mode):
        return "stream"
    if not stat.S_ISLNK(mode):
        return "special"
    if _names_a_descriptor(path):
        return "stream"
    try:
        target = path.stat().st_mode
    except OSError:  # dangling
        return "link"
    if stat.S_ISFIFO(target) or stat.S_ISCHR(target):
        return "stream"
    return "link" if stat.S_ISREG(target) or stat.S_ISDIR(target) else "special"


def _names_a_descriptor(path: Path) -> bool:
    """Whether ``path`` or a link on its way names one of the process's descriptors (``/dev/stdout``, ``/proc/self/fd/1``)."""
    hop = Path(os.path.abspath(path))
    for _ in range(40):
        if _DESCRIPTOR.fullmatch(str(hop)):
            return True
        if not hop.is_symlink():
            return False
        hop = Path(os.path.normpath(hop.parent / os.readlink(hop)))
    return False


def _refuse_special(path: Path, kind: str) -> None:
    if kind == "special":
        raise OutputError(f"{path}: is neither a regular file nor a stream (a socket or a device rovo does not "
                          "write); refusing to replace it")


def _copy_into(tmp: Path, path: Path) -> None:
    """Write the complete temporary ``tmp`` into the stream ``path`` (which is not replaced)."""
    with open(tmp, "rb") as src, open(path, "wb") as out:
        shutil.copyfileobj(src, out)


def _default_mode(directory: bool) -> int:
    umask = os.umask(0)
    os.umask(umask)
    return (0o777 if directory else 0o666) & ~umask


def _write_error(path: Path, exc: OSError) -> OutputError:
    return OutputError(f"{path}: cannot write ({exc.strerror or exc})")


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back during the block, then act on the first that arrived.

    Only the main thread can set handlers; elsewhere the block is not protected.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append((signum, frame)))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if held:
            signum, frame = held[0]
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)  # e.g. raises KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)


# ----------------------------------------------------------------------------- files


@contextlib.contextmanager
def atomic_file(path) -> Iterator[Path]:
    """Write a file under a temporary name and rename it onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or os.PathLike
        The target. Its folder must exist. An existing file is replaced (the
        new file keeps its mode); a symbolic link is replaced by the file,
        its target is not touched. A stream (:func:`output_kind`: a FIFO, a
        character device such as ``/dev/null``, ``/dev/stdout``) gets the
        complete output copied into it instead.

    Yields
    ------
    Path
        The temporary file (created empty) to write; write it by path (a
        writer that picks the format from the extension must be told it).

    Raises
    ------
    OutputError
        If ``path`` is a folder or a socket or block device, its folder does
        not exist, or the temporary cannot be created or renamed (nothing is
        left behind).
    """
    path = Path(path)
    parent = path.parent
    kind = output_kind(path)
    if kind == "directory":
        raise OutputError(f"{path}: cannot write: it is a directory")
    _refuse_special(path, kind)
    if not parent.is_dir():
        raise OutputError(f"{path}: cannot write: {_missing_folder(parent)}")
    remove_stale(path)
    try:
        fd, name = tempfile.mkstemp(prefix=_prefix(path), suffix=".tmp", dir=parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write to {str(parent)!r} ({exc.strerror or exc})") from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        try:
            kind = output_kind(path)  # again: the target may have changed while the output was written
            _refuse_special(path, kind)
            if kind == "stream":
                _copy_into(tmp, path)
                _remove(tmp)
                return
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            old = path.lstat() if kind != "absent" else None
            keep = old is not None and stat.S_ISREG(old.st_mode)
            os.chmod(tmp, stat.S_IMODE(old.st_mode) if keep else _default_mode(directory=False))
            os.replace(tmp, path)
        except OSError as exc:
            raise _write_error(path, exc) from exc
    except BaseException:
        _remove(tmp)
        raise


def _missing_folder(parent: Path) -> str:
    """Why ``parent`` cannot hold a file: a file in its place, or no such directory."""
    blocking = next((p for p in (parent, *parent.parents) if os.path.lexists(p)), None)
    if blocking is not None and blocking != parent and not blocking.is_dir():
        return f"{str(blocking)!r} is a file, not a directory"
    if blocking == parent and not parent.is_dir():
        return f"{str(parent)!r} is a file, not a directory"
    return f"directory {str(parent)!r} does not exist"


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically (:func:`atomic_file`)."""
    with atomic_file(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)


def save_figure(fig, path, **kwargs) -> Path:
    """Save a Matplotlib figure to ``path`` atomically, in the format of its extension, and close it.

    ``kwargs`` go to ``fig.savefig`` (e.g. ``dpi``); the figure is closed
    also if saving fails. Returns ``path``.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        with atomic_file(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", **kwargs)
    finally:
        plt.close(fig)
    return path


# ----------------------------------------------------------------------------- folders


def _replaceable(folder: Path) -> bool:
    """An existing folder rovo may replace: empty, or written by :func:`atomic_directory`."""
    entries = os.listdir(folder)
    return not entries or MARKER in entries


def _refuse_folder(path: Path) -> None:
    """Raise if the existing ``path`` cannot be replaced by a folder."""
    if path.is_symlink():
        return  # the link itself is replaced
    if not path.is_dir():
        raise OutputError(f"{path}: exists and is not a directory")
    if not _replaceable(path):
        raise OutputError(
            f"{path}: is a folder that rovo did not write (not empty, no {MARKER}); "
            "refusing to replace it: choose another folder or remove this one"
        )


def _move_into_place(build: Path, path: Path) -> None:
    with _signals_held():
        if path.is_symlink():
            path.unlink()
        if not os.path.lexists(path):
            os.rename(build, path)
            return
        _refuse_folder(path)
        aside = Path(tempfile.mkdtemp(prefix=_prefix(path), suffix=".tmp", dir=path.parent))
        os.rename(path, aside)
        try:
            os.rename(build, path)
        except BaseException:
            os.rename(aside, path)
            raise
        _remove(aside)


@contextlib.contextmanager
def atomic_directory(path) -> Iterator[Path]:
    """Build a folder under a temporary name and rename it onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or os.PathLike
        The target folder; its parents are created. An existing folder is
        replaced only if it is empty or holds :data:`MARKER`; a symbolic
        link is replaced by the folder (its target is not touched).

    Yields
    ------
    Path
        The temporary folder to write into. Paths inside it name the same
        files under ``path`` once the block has succeeded.

    Raises
    ------
    OutputError
        If ``path`` is a file or a folder rovo did not write, or the folder
        cannot be created or renamed (the temporary is removed).
    """
    path = Path(path)
    if os.path.lexists(path):
        _refuse_folder(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{path}: cannot create its folder {str(path.parent)!r} ({exc.strerror or exc})") from None
    remove_stale(path)
    try:
        build = Path(tempfile.mkdtemp(prefix=_prefix(path), suffix=".tmp", dir=path.parent))
    except OSError as exc:
        raise OutputError(f"{path}: cannot write to {str(path.parent)!r} ({exc.strerror or exc})") from None
    try:
        os.chmod(build, _default_mode(directory=True))
        yield build
        try:
            (build / MARKER).write_text("written completely by rovo\n", encoding="utf-8")
            _move_into_place(build, path)
        except OSError as exc:
            raise _write_error(path, exc) from exc
    except BaseException:
        _remove(build)
        raise


# ----------------------------------------------------------------------------- the policy


def _same_or_inside(out: Path, item: Path, inside: bool) -> bool:
    """``out`` is ``item``, or (``inside``) ``item`` lies in the folder ``out``: by path, through ``..`` or links."""
    pairs = [(Path(os.path.abspath(out)), Path(os.path.abspath(item))), (out.resolve(), item.resolve())]
    if any(o == i or (inside and i.is_relative_to(o)) for o, i in pairs):
        return True
    try:
        return os.path.samefile(out, item)  # a hard link, or a link in the path
    except OSError:  # one of them does not exist
        return False


def check_not_input(out, inputs: Iterable, *, directory: bool = False) -> None:
    """Raise :class:`OutputError` if ``out`` is one of ``inputs``, lies inside an input folder, or (a folder) contains one.

    Parameters
    ----------
    out : str or os.PathLike
        The output file or folder.
    inputs : iterable of str or os.PathLike
        The files and folders the command reads (``None`` entries are
        skipped); a folder (a ROS 2 bag) is protected as a whole.
    directory : bool
        ``out`` is a folder (which is replaced as a whole).
    """
    out = Path(out)
    for item in inputs:
        if item is None:
            continue
        item = Path(item)
        if _same_or_inside(out, item, directory):
            what = "contains" if directory and not _same_or_inside(out, item, False) else "is"
            raise OutputError(f"{out}: {what} the input {'folder' if item.is_dir() else 'file'} {item}; "
                              "refusing to overwrite it")
        if item.is_dir() and _same_or_inside(item, out, True):
            raise OutputError(f"{out}: is inside the input folder {item}; refusing to write into an input "
                              "(choose a path outside it)")


def _read_only(path: Path) -> bool:
    mode = path.stat().st_mode
    return not (mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)) or not os.access(path, os.W_OK)


def check_output_path(out, inputs: Iterable = (), *, force: bool = False, directory: bool = False) -> Path:
    """Check an output path before any work is done; return it as a ``Path``.

    Parameters
    ----------
    out : str or os.PathLike
        The output file, or folder if ``directory``.
    inputs : iterable of str or os.PathLike
        The files and folders the command reads; ``out`` may not be one of
        them (by path, through ``..``, a symbolic or a hard link), lie inside
        an input folder, nor, for a folder, contain an input.
    force : bool
        Allow a symbolic link as ``out`` (the link is replaced, not its
        target) and an existing read-only ``out`` (replaced, keeping its mode).
    directory : bool
        ``out`` is a folder written by :func:`atomic_directory`.

    Raises
    ------
    OutputError
        With the path and the reason: one of the inputs or inside one; a
        socket or a block device; a symbolic link or a read-only file or
        folder (without ``force``); for a file, a folder or a missing folder
        to put it in; for a folder, a file, or a folder that is not empty and
        was not written by rovo (even with ``force``). A stream (a FIFO, a
        character device such as ``/dev/null``, ``/dev/stdout``) is accepted
        as a file output: the output is written into it.
    """
    out = Path(out)
    check_not_input(out, inputs, directory=directory)
    kind = output_kind(out)
    _refuse_special(out, kind)
    if kind == "stream":
        if directory:
            raise OutputError(f"{out}: is not a directory (a stream or device): a folder is written here")
        return out
    if kind == "link":
        if not force:
            raise OutputError(f"{out}: is a symbolic link; refusing to write through it (--force replaces the link itself)")
        return out
    if directory:
        if out.exists():
            _refuse_folder(out)
        else:
            ancestor = next(p for p in out.parents if p.exists())
            if not ancestor.is_dir():
                raise OutputError(f"{out}: cannot create it: {ancestor} is a file, not a directory")
    else:
        if out.is_dir():
            raise OutputError(f"{out}: is a directory, not a file")
        if not out.parent.is_dir():
            raise OutputError(f"{out}: cannot write: {_missing_folder(out.parent)}")
    if out.exists() and _read_only(out) and not force:
        raise OutputError(f"{out}: is read-only; refusing to replace it (--force replaces it)")
    return out
