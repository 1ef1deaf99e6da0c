"""Shared pieces of the command line: the app and its consoles, one-line errors, option parsing, checked outputs."""

from __future__ import annotations

import functools
import inspect
import os
import re
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

from rovo._util.checks import integer_from_text, number_from_text
from rovo._util.atomic import OutputError, check_output_path, output_kind


# plain (Click) help: brackets stay literal ("rovo[urdf]", which Rich markup would eat), and the help starts in a
# third of the time of Rich's formatting
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  context_settings={"max_content_width": 100}, help="Reduced-order velocity observers for robot arms.")


# a fixed width when piped, so tables are not squeezed to 80 columns
console = Console() if sys.stdout.isatty() else Console(width=120)


# spinners only on a terminal: elsewhere Rich leaves a blank line on stderr
errors = Console(stderr=True, quiet=not sys.stderr.isatty())


def fail(message: str) -> None:
    """Print a one-line error and exit with code 2."""
    sys.stderr.write(f"error: {message}\n")
    raise typer.Exit(code=2)


def in_option_terms(message: str, options: dict[str, str]) -> str:
    """A library error message with its argument names as the command's options.

    ``"K_f must be positive"`` -> ``"--Kf must be positive"``; a quoted value
    after a name becomes the option's argument (``"method 'difference'"``,
    ``"discretisation='zoh'"`` -> ``"--method difference"``,
    ``"--discretisation zoh"``). Names are matched as whole words.
    """
    names = "|".join(sorted(map(re.escape, options), key=len, reverse=True))
    pattern = re.compile(rf"(?<![\w.\-'])({names})(?![\w'])(?:(=| )'([^']*)')?")

    def replace(match: re.Match) -> str:
        option = options[match.group(1)]
        return f"{option} {match.group(3)}" if match.group(3) is not None else option

    return pattern.sub(replace, message)


def parse_floats(text: str | None, option: str) -> list[float] | None:
    """``"20,20"`` -> ``[20.0, 20.0]`` (ASCII decimal or scientific notation, finite); an error naming ``option`` otherwise."""
    if text is None:
        return None
    try:
        return [number_from_text(x, option) for x in text.split(",")]
    except ValueError as exc:
        if "must be finite" in str(exc):
            fail(f"{option} must be finite numbers, got {text!r}")
        fail(f"{option} must be comma-separated numbers (in ASCII decimal or scientific notation), got {text!r}")


def ascii_int(text: str) -> int:
    """An integer option's value: ASCII digits only (``int`` also reads ``1_0`` and other scripts' digits)."""
    return text if isinstance(text, int) else integer_from_text(text, "the value")


def ascii_float(text: str) -> float:
    """A number option's value: ASCII decimal or scientific notation, finite."""
    return text if isinstance(text, float) else number_from_text(text, "the value")


def require_logs(logs, synthesis_options: dict) -> None:
    """Analysis mode of a command with ``--synthesize``: no synthesis option given, at least one log."""
    given = [option for option, value in synthesis_options.items() if value is not None]
    if given:
        fail(f"{given[0]} applies only with --synthesize")
    if not logs:
        fail("give at least one LOG file (or --synthesize --out DIR)")


# options that several commands declare alike: ``damping: UrdfDamping = None``
UrdfDamping = Annotated[str, typer.Option("--damping", help="--urdf: joint damping, 1 or n values (N m s/rad; default the URDF's).")]
UrdfArmature = Annotated[str, typer.Option("--armature", help="--urdf: motor inertia, 1 or n values (kg m^2; default 0).")]
Quiet = Annotated[bool, typer.Option("--quiet", help="No progress on stderr.")]


FORCE_HELP = ("Replace a read-only output, or a symbolic link given as the output (the link itself, not what it points "
              "to). A FIFO or device (/dev/null, /dev/stdout) is written into directly, without --force; a socket or "
              "block device is refused.")


def _files(values) -> list[Path]:
    """The paths occupied by the inputs among parameter values that are a path, a list of paths or ``None``.

    A ROS 2 bag's storage file brings its folder (:func:`rovo.logs.readers.footprint`).
    """
    from rovo.logs.readers import footprint

    out = []
    for value in values:
        for path in [] if value is None else list(value) if isinstance(value, (list, tuple)) else [value]:
            out += footprint(path)
    return out


def _status_to_stderr_if_stdout(path: Path) -> None:
    """Send the command's status lines to stderr when its output is the process's standard output."""
    try:
        same = os.path.samestat(os.stat(path), os.fstat(sys.stdout.fileno()))
    except (OSError, ValueError, AttributeError):
        return
    if same:
        console.file = sys.stderr


def writes_output(option: str, *, inputs: tuple[str, ...] = (), folder=False):
    """Decorate a command that writes to its parameter ``option``: add ``--force``, check the path first.

    Before the command runs, a given output path is checked by
    :func:`rovo._util.atomic.check_output_path` against the command's input files
    (the parameters named in ``inputs``); a refused path, and an
    :class:`~rovo._util.atomic.OutputError` raised while the command writes, end
    with a one-line error and exit code 2.

    Parameters
    ----------
    option : str
        Name of the command's parameter holding the output path.
    inputs : tuple of str
        Names of the parameters holding input paths (a path, a list or ``None``).
    folder : bool or callable
        The output is a folder (written by :func:`rovo._util.atomic.atomic_directory`);
        a callable decides from the command's keyword arguments (``rovo estimate``'s
        ``-o`` is a ROS 2 bag folder or a file by its name).
    """

    def decorate(command):
        signature = inspect.signature(command, eval_str=True)
        force_option = inspect.Parameter("force", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                                         default=typer.Option(False, "--force", help=FORCE_HELP))

        @functools.wraps(command)
        def wrapper(*args, force: bool = False, **kwargs):
            try:
                if kwargs.get(option) is not None:
                    directory = folder(kwargs) if callable(folder) else folder
                    path = check_output_path(kwargs[option], _files(kwargs.get(name) for name in inputs),
                                             force=force, directory=directory)
                    if output_kind(path) == "stream":
                        _status_to_stderr_if_stdout(path)
                return command(*args, **kwargs)
            except OutputError as exc:
                fail(str(exc))

        wrapper.__signature__ = signature.replace(parameters=[*signature.parameters.values(), force_option])
        return wrapper

    return decorate


def non_negative(value: int | None, option: str) -> None:
    """Refuse a negative seed given as ``option`` (NumPy's generators take seeds >= 0)."""
    if value is not None and value < 0:
        fail(f"{option} must be >= 0, got {value}")


def _version(value: bool) -> None:
    if value:
        from rovo import __version__

        sys.stdout.write(f"rovo {__version__}\n")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print rovo's version and exit."),
) -> None:
    pass


#: Most seeds one run takes (each is a whole simulation of every method).
MAX_SEEDS = 10_000


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"0-3,7"`` -> ``[0, 1, 2, 3, 7]``: comma-separated seeds and inclusive ranges; an error naming ``option`` otherwise.

    At most :data:`MAX_SEEDS` seeds.
    """
    ranges = []
    for item in text.split(","):
        lo, dash, hi = item.strip().partition("-")
        try:
            first = integer_from_text(lo, option)
            last = integer_from_text(hi, option) if dash else first
        except ValueError:
            fail(f"{option} must be seeds and ranges like 0-19 or 0,3,5, got {text!r}")
        if first < 0 or last < first:
            fail(f"{option}: a range must go up from a seed >= 0, got {item.strip()!r}")
        ranges.append((first, last))
    count = sum(last - first + 1 for first, last in ranges)
    if count > MAX_SEEDS:
        fail(f"{option} names {count:,} seeds; a run takes at most {MAX_SEEDS:,} (each seed is a whole simulation)")
    return list(dict.fromkeys(s for first, last in ranges for s in range(first, last + 1)))


def parse_names(text: str | None, option: str) -> list[str] | None:
    """``"a, b"`` -> ``["a", "b"]``; an error naming ``option`` for an empty or repeated name."""
    if text is None:
        return None
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        fail(f"{option} must be names, comma-separated, got {text!r}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        fail(f"{option} names {', '.join(repeated)} more than once")
    return names


def _rich_table(t) -> Table:
    """A :class:`rovo.studies.tables.Table` for the terminal, first column left-aligned, the rest right."""
    table = Table(title=Text(t.title), title_justify="left", box=box.SIMPLE_HEAD)
    first = max([len(t.header[0]), *(len(row[0]) for row in t.rows)])
    for k, h in enumerate(t.header):
        table.add_column(Text(h), justify="left" if k == 0 else "right", min_width=first if k == 0 else None,
                         no_wrap=k == 0, overflow="fold")
    for row in t.rows:
        table.add_row(*map(Text, row))
    return table


def _short(value) -> str:
    """A keyword's value for a report line: numbers to 4 significant digits."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_short(x) for x in value) + "]"
    return f"{value:.4g}" if isinstance(value, float) else str(value)
