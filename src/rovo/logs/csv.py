r"""Reading and writing the CSV logs of offline velocity estimation.

Two kinds of file, both comma-separated with one header line:

* a **log** of a run, header ``t,q1,...,qn,tau1,...,taun``: time ``t`` (s),
  joint positions ``q`` (rad) and joint torques ``tau`` (N·m). The torque on
  row *i* is the torque applied from :math:`t_i` to :math:`t_{i+1}` (the
  zero-order hold of SPEC 0), so the observer update at row *i* uses the
  torque of row *i − 1*;
* a **velocity file**, header ``t,v1,...,vn``, or ``t,<joint>.velocity,...``
  where the log or the model names its joints: the estimate (rad/s) at each
  time of the log it came from.

Choices the thesis leaves open, made here:

* columns are found by name, in any order; columns other than ``t``,
  ``q<k>`` and ``tau<k>`` (for instance a logged ground-truth velocity) are
  ignored. Joint columns beyond the model's joint count are an error, since
  they mean the log is of another arm;
* a leading ``#`` on the header line is allowed (``np.savetxt`` writes one);
  blank lines are skipped; there are no other comment lines;
* a value is a number in ASCII decimal or scientific notation (``-1.5``,
  ``.5``, ``2e-3``), with ASCII spaces around it allowed: the other forms
  Python's ``float`` reads (``1_000``, Arabic-Indic or fullwidth digits) are
  non-numeric values, and ``nan``, ``inf`` or a number beyond the range of a
  double (``1e999``) non-finite ones;
* row numbers in messages count data rows from 1 and are followed by the
  line number in the file (the header is line 1).

Every problem with a file raises :class:`LogError` (a ``ValueError``) with a
one-line message that starts with the file's path. Files are written
atomically (:mod:`rovo._util.atomic`): the text goes to a temporary file in the
target's directory, which then replaces the target (``os.replace``), so an
error never leaves a half-written file behind.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np

from rovo._util import atomic
from rovo._util.checks import ASCII_SPACE, NON_FINITE, NUMBER
from rovo.logs.log import MIN_INTERVAL, Log, LogError

__all__ = ["read_log", "read_velocities", "velocity_names", "write_log", "write_velocities"]


_JOINT_COLUMN = re.compile(r"^([A-Za-z_]+?)(\d+)$")


def _n_dof(n_dof) -> int:
    if isinstance(n_dof, bool) or not isinstance(n_dof, (int, np.integer)) or n_dof < 1:
        raise ValueError(f"n_dof must be a positive integer, got {n_dof!r}")
    return int(n_dof)


def _joint_span(prefix: str, k: int) -> str:
    return f"{prefix}1" if k == 1 else f"{prefix}1..{prefix}{k}"


def _header_names(header: list[str]) -> list[str]:
    """The column names of a header line (a leading ``#`` dropped)."""
    names = [h.strip() for h in header]
    if names and names[0].startswith("#"):
        names[0] = names[0][1:].strip()
    return names


#: The suffix of a named joint's velocity column: ``shoulder.velocity``.
VELOCITY_SUFFIX = ".velocity"


def _named_velocities(names: list[str]) -> dict[str, str]:
    """``{"<joint>.velocity": "v<k>"}`` for the named velocity columns of a header, in their order."""
    named = [name for name in names if name.endswith(VELOCITY_SUFFIX) and len(name) > len(VELOCITY_SUFFIX)]
    return {name: f"v{k}" for k, name in enumerate(named, start=1)}


def _columns(path: Path, header: list[str], prefixes: tuple[str, ...], n: int) -> list[int]:
    """Indices in the header of ``t`` then ``<prefix>1..n`` for each prefix (a velocity file's named columns as ``v<k>``)."""
    names = _header_names(header)
    if prefixes == ("v",):
        rename = _named_velocities(names)
        names = [rename.get(name, name) for name in names]
    seen: dict[str, int] = {}
    for j, name in enumerate(names):
        if name in seen:
            raise LogError(f"{path}: duplicate column {name} in the header")
        seen[name] = j
    # Joint columns beyond the model: the log is of an arm with more joints.
    extra = []
    found = dict.fromkeys(prefixes, 0)
    for name in names:
        m = _JOINT_COLUMN.match(name)
        if m and m.group(1) in found:
            k = int(m.group(2))
            if k < 1:
                raise LogError(f"{path}: unknown column {name}: joints are numbered from 1")
            found[m.group(1)] = max(found[m.group(1)], k)
            if k > n:
                extra.append(name)
    if extra:
        spans = ", ".join(_joint_span(p, found[p]) for p in prefixes if found[p] > 0)
        raise LogError(
            f"{path}: wrong number of joints: the model has {n} joint{'s' if n > 1 else ''} "
            f"but the log has {spans} (extra columns: {', '.join(extra)})"
        )
    wanted = ["t"] + [f"{p}{k}" for p in prefixes for k in range(1, n + 1)]
    missing = [w for w in wanted if w not in seen]
    if missing:
        # Fewer joints than the model, consistently: say so rather than "missing q3".
        m = max(found.values())
        complete = "t" in seen and all(f"{p}{k}" in seen for p in prefixes for k in range(1, m + 1))
        if 0 < m < n and complete and all(found[p] == m for p in prefixes):
            raise LogError(
                f"{path}: wrong number of joints: the log has {m} joint{'s' if m > 1 else ''} "
                f"({', '.join(_joint_span(p, m) for p in prefixes)}) but the model has {n} "
                f"(missing column {missing[0]})"
            )
        what = "column" if len(missing) == 1 else "columns"
        raise LogError(f"{path}: missing {what} {', '.join(missing)} (header: {','.join(names)})")
    return [seen[w] for w in wanted]


def read_table(path, prefixes: tuple[str, ...], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Read ``t`` and the ``(N, n * len(prefixes))`` joint columns, checked."""
    path = Path(path)
    try:
        f = open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        raise LogError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise LogError(f"{path}: is a directory, not a CSV file") from None
    except OSError as exc:
        raise LogError(f"{path}: cannot open the file ({exc.strerror or exc})") from None
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader, None)
            while header is not None and not any(h.strip() for h in header):
                header = next(reader, None)
            if header is None:
                raise LogError(f"{path}: the file is empty (no header line)")
            cols = _columns(path, header, prefixes, n)
            names = ["t"] + [f"{p}{k}" for p in prefixes for k in range(1, n + 1)]
            width = len(header)
            rows: list[list[float]] = []
            for fields in reader:
                if not any(x.strip() for x in fields):
                    continue  # blank line
                row = len(rows) + 1
                where = f"row {row} (line {reader.line_num})"
                if len(fields) != width:
                    raise LogError(f"{path}: {where} has {len(fields)} fields but the header has {width}")
                values = []
                for name, j in zip(names, cols):
                    raw = fields[j].strip(ASCII_SPACE)
                    x = float(raw) if NUMBER.fullmatch(raw) else None
                    if x is None or not math.isfinite(x):  # not a number, or one beyond the doubles (1e999)
                        shown = ("an empty value" if not raw else f"non-finite value {raw!r}"
                                 if x is not None or NON_FINITE.fullmatch(raw) else f"non-numeric value {raw!r}")
                        raise LogError(f"{path}: {where}, column {name}: {shown}")
                    values.append(x)
                if rows and not values[0] > rows[-1][0]:
                    raise LogError(
                        f"{path}: {where}: time does not strictly increase "
                        f"(t = {values[0]!r} after t = {rows[-1][0]!r})"
                    )
                if rows and values[0] - rows[-1][0] < MIN_INTERVAL:
                    raise LogError(f"{path}: {where}: t = {values[0]!r} is only {values[0] - rows[-1][0]:.3g} s after "
                                   f"the row before; rows must be at least {MIN_INTERVAL:g} s apart (the resolution "
                                   "of ROS time): closer ones are one sample")
                rows.append(values)
        except csv.Error as exc:
            raise LogError(f"{path}: line {reader.line_num}: malformed CSV ({exc})") from None
        except UnicodeDecodeError:
            raise LogError(f"{path}: not a text (UTF-8) file") from None
    if len(rows) < 2:
        raise LogError(f"{path}: has {len(rows)} data row{'' if len(rows) == 1 else 's'}; need at least 2")
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1:]


def read_log(path, n_dof: int) -> Log:
    """Read a log ``t,q1..qn,tau1..taun`` for a model with ``n_dof`` joints.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (format in the module docstring).
    n_dof : int
        The model's number of joints ``n``.

    Returns
    -------
    Log
        ``t`` (N,), ``q`` (N, n) and ``tau`` (N, n) as floats, ``N >= 2``.

    Raises
    ------
    LogError
        With the file's path and the problem: file not found, missing column
        (named), a number of joints other than ``n_dof``, a non-numeric or
        non-finite value (row and column), fewer than 2 rows, or a time that
        does not strictly increase (row).
    ValueError
        If ``n_dof`` is not a positive integer.
    """
    n = _n_dof(n_dof)
    t, data = read_table(path, ("q", "tau"), n)
    return Log(t, data[:, :n], data[:, n:])


def read_velocities(path, n_dof: int) -> tuple[np.ndarray, np.ndarray]:
    """Read a velocity file ``t,v1..vn`` or ``t,<joint>.velocity,...`` as written by :func:`write_velocities`.

    Named columns are taken in the file's order (:func:`velocity_names` gives the names).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    n_dof : int
        Number of joints ``n``.

    Returns
    -------
    t : ndarray, shape (N,)
        Times (s).
    v : ndarray, shape (N, n)
        Velocities (rad/s).

    Raises
    ------
    LogError
        For the same problems as :func:`read_log`.
    """
    n = _n_dof(n_dof)
    return read_table(path, ("v",), n)


def velocity_names(path) -> tuple[str, ...] | None:
    """The joint names of a velocity file's ``<joint>.velocity`` columns, in order (``None`` for ``v1..vn``)."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = next((row for row in csv.reader(f) if any(x.strip() for x in row)), [])
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogError(f"{path}: cannot read the header ({exc})") from None
    named = list(_named_velocities(_header_names(header)))
    return tuple(name[: -len(VELOCITY_SUFFIX)] for name in named) or None


def format_rows(t: np.ndarray, columns: np.ndarray) -> str:
    # repr of a Python float is the shortest text that reads back to the same
    # double, so a write/read round trip is exact.
    return "".join(",".join(map(repr, row)) + "\n" for row in np.column_stack([t, columns]).tolist())


def write_atomic(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`rovo._util.atomic.atomic_file`); ``LogError`` if it cannot."""
    try:
        atomic.write_text(path, text)
    except atomic.OutputError as exc:
        raise LogError(str(exc)) from None
    except OSError as exc:
        raise LogError(f"{path}: cannot write ({exc.strerror or exc})") from exc


def prepare_directory(out_dir) -> Path:
    """Create ``out_dir`` for log files (parents too); ``LogError`` if it cannot be a directory."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise LogError(f"{out_dir}: cannot write logs: it is not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LogError(f"{out_dir}: cannot create the directory ({exc.strerror or exc})") from None
    return out_dir


def _check_columns(t, x, name: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t must have shape (N,) with N >= 1, got shape {t.shape}")
    if x.ndim != 2 or x.shape[0] != t.shape[0] or x.shape[1] == 0:
        raise ValueError(f"{name} must have shape ({t.shape[0]}, n) to match t, got shape {x.shape}")
    for label, arr in (("t", t), (name, x)):
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise ValueError(f"{label} must be finite; first bad entry at index {tuple(int(i) for i in bad)}")
    return t, x


def _velocity_header(names, n: int) -> list[str]:
    """``v1..vn``, or ``<joint>.velocity`` for joint names (checked: ``n`` distinct names fit for a CSV header)."""
    if names is None:
        return [f"v{k}" for k in range(1, n + 1)]
    names = [str(x) for x in names]
    if len(names) != n or len(set(names)) != n or not all(x and not re.search(r'[\s,"]', x) for x in names):
        raise ValueError(f"names must be {n} distinct joint names without commas, quotes or spaces, got {names!r}")
    return [f"{x}{VELOCITY_SUFFIX}" for x in names]


def write_velocities(path, t, v, extra=None, names=None) -> None:
    """Write velocity estimates as CSV ``t,v1..vn`` or ``t,<joint>.velocity,...`` (then any extra columns), atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; replaced if it exists. Its directory must exist.
    t : array_like, shape (N,)
        Times (s), one per row.
    v : array_like, shape (N, n)
        Velocities (rad/s).
    extra : mapping of str to array_like, shape (N,), optional
        Further columns after ``v1..vn``, by header name (an estimator's
        parameter estimate, say); :func:`read_velocities` ignores them.
    names : sequence of str, optional
        The joints' names: the columns are then ``<name>.velocity``.

    Raises
    ------
    ValueError
        If the shapes disagree, a value is not finite, or an extra column's
        name is empty, holds a comma, a quote or white space, or is ``t`` or
        ``v<k>``, or ``names`` are not ``n`` distinct names of that kind
        (nothing is written).
    LogError
        If the file cannot be written; the previous file, if any, is left as
        it was and no temporary file remains.

    Notes
    -----
    Numbers are written with Python's shortest round-trip representation,
    so :func:`read_velocities` returns exactly the arrays written.
    """
    t, v = _check_columns(t, v, "v")
    n = v.shape[1]
    names = ["t"] + _velocity_header(names, n)
    columns = [v]
    for name, values in (extra or {}).items():
        if not isinstance(name, str) or not name or re.search(r'[\s,"]', name) or name in names or re.fullmatch(r"v\d+", name):
            raise ValueError(f"extra column names must be non-empty, without commas, quotes or spaces, and not t "
                             f"or v<k>; got {name!r}")
        _, values = _check_columns(t, np.asarray(values, dtype=float).reshape(-1, 1), name)
        names.append(name)
        columns.append(values)
    write_atomic(path, ",".join(names) + "\n" + format_rows(t, np.hstack(columns)))


def write_log(path, log: Log) -> None:
    """Write ``log`` as CSV ``t,q1..qn,tau1..taun``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; replaced if it exists. Its directory must exist.
    log : Log
        The run to write.

    Raises
    ------
    LogError
        If the file cannot be written (the previous file is left as it was).

    Notes
    -----
    :func:`read_log` of the file returns exactly ``log``.
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    n = log.n_dof
    header = ",".join(["t"] + [f"q{k}" for k in range(1, n + 1)] + [f"tau{k}" for k in range(1, n + 1)]) + "\n"
    write_atomic(path, header + format_rows(log.t, np.column_stack([log.q, log.tau])))
