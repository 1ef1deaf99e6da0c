"""Keeping the truth-free choice: a selection written to JSON and read back, to estimate without choosing again.

``rovo estimate --method auto --save-selection SEL.json`` (or
:func:`save_selection`) writes, per joint, the chosen method, its
parameters, the estimated RMS error, its bound and the reference's
resolution, every method's estimated error, and the log the choice came
from. :func:`load_selection` reads it back, checked: the result's
:meth:`SavedSelection.stream` is the same per-joint estimator as the run
that selected (``rovo.load_selection(path).stream(model, dt=0.001)``), and
:meth:`SavedSelection.estimate` gives the same estimates to the last digit
(floats are written as their shortest exact decimal, so they read back
bit for bit).

The file::

    {"format": "rovo-selection", "version": 1, "n_dof": 7, "joint_names": [...],
     "log": {"source": "run.csv", "rows": 21000, "start_s": 0.0, "duration_s": 21.0},
     "joints": [{"joint": 0, "name": "panda_joint1", "method": "kalman-ca",
                 "parameters": {"q_c": [...], "sigma": [...], "quantum": [...]},
                 "rms": 0.0193, "rms_bound": 0.046, "resolution": 0.0021, "resolved": true,
                 "ranking": [["kalman-ca", 0.0193], ...]}, ...]}
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["FORMAT", "SavedSelection", "load_selection", "save_selection", "selection_record"]

#: The ``format`` field of a selection file.
FORMAT = "rovo-selection"
#: The version this code writes and reads.
VERSION = 1


def _plain(value):
    """Parameters as JSON values: arrays and NumPy scalars as lists and Python numbers."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in np.asarray(value, dtype=object).tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def selection_record(selection, log=None, source: str | None = None) -> dict:
    """The JSON object of ``selection`` (module docstring); ``log`` and ``source`` (its path) describe where it came from."""
    about = {"source": source}
    if log is not None:
        about.update(rows=int(len(log)), start_s=float(log.t[0]), duration_s=float(log.t[-1] - log.t[0]))
    joints = [{"joint": c.joint, "name": c.name, "method": c.method, "parameters": _plain(c.keywords),
               "rms": float(c.rms), "rms_bound": float(c.rms_bound), "resolution": float(c.resolution),
               "resolved": bool(c.resolved), "ranking": [[m, float(r)] for m, r in c.ranking]}
              for c in selection.choices]
    return {"format": FORMAT, "version": VERSION, "n_dof": selection.n_dof,
            "joint_names": [c.name for c in selection.choices], "log": about, "joints": joints}


def save_selection(selection, path, log=None, source: str | None = None) -> Path:
    """Write :func:`selection_record` of ``selection`` to ``path`` (atomically); returns the path."""
    from rovo._util.atomic import write_text
    from rovo._util.strict_json import dumps

    write_text(path, dumps(selection_record(selection, log, source), indent=1) + "\n")
    return Path(path)


class SelectionFileError(ValueError):
    """A selection file that cannot be used, with what is wrong and where."""


@dataclass(frozen=True)
class SavedSelection:
    """A selection read back by :func:`load_selection`: the choices, and the estimators they make."""

    n_dof: int
    choices: list
    log: dict
    path: str

    def _selection(self, model):
        from rovo.tuning.truth_free import Selection

        if model is not None and model.n_dof != self.n_dof:
            raise SelectionFileError(f"{self.path}: the selection has {self.n_dof} joints but the model "
                                     f"{model.name!r} has {model.n_dof}")
        needing = sorted({c.method for c in self.choices if _needs_model(c.method)})
        if model is None and needing:
            raise SelectionFileError(f"{self.path}: {', '.join(needing)} need{'s' if len(needing) == 1 else ''} "
                                     "the arm's model: give it")
        return Selection(model, self.n_dof, self.choices, None, None)

    @property
    def methods(self) -> list:
        """The chosen method of every joint."""
        return [c.method for c in self.choices]

    def stream(self, model, *, dt: float):
        """The per-joint streaming estimator of the choice at nominal period ``dt`` (s), for a control loop."""
        return self._selection(model).streaming(dt)

    def estimate(self, model, log) -> np.ndarray:
        """The velocity estimate ``(N, n)`` of ``log``, each joint from its chosen estimator (as the selecting run)."""
        if log.n_dof != self.n_dof:
            raise SelectionFileError(f"{self.path}: the selection has {self.n_dof} joints but the log has {log.n_dof}")
        return self._selection(model).estimate(log)


def _needs_model(method: str) -> bool:
    from rovo.observers import get

    return get(method).needs_model


def _fail(path, what: str):
    raise SelectionFileError(f"{path}: {what}")


def _number(value, path, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(path, f"{where} must be a finite number, got {value!r}")
    return float(value)


def _choice(entry, k: int, n: int, path):
    """One joint's entry as a :class:`~rovo.tuning.truth_free.JointChoice`, checked."""
    from rovo.observers import REGISTRY
    from rovo.tuning.truth_free import JointChoice

    if not isinstance(entry, dict):
        _fail(path, f"joints[{k}] must be an object, got {type(entry).__name__}")
    missing = [f for f in ("joint", "method", "parameters") if f not in entry]
    if missing:
        _fail(path, f"joints[{k}] lacks {', '.join(missing)}")
    joint, method, params = entry["joint"], entry["method"], entry["parameters"]
    if isinstance(joint, bool) or not isinstance(joint, int) or not 0 <= joint < n:
        _fail(path, f"joints[{k}].joint must be an integer from 0 to {n - 1} (the file has n_dof = {n}), got {joint!r}")
    if method not in REGISTRY:
        _fail(path, f"joints[{k}] (joint {joint}): unknown method {method!r} (known: {', '.join(REGISTRY)})")
    if not isinstance(params, dict):
        _fail(path, f"joints[{k}].parameters must be an object, got {type(params).__name__}")
    names = {p.name for p in REGISTRY[method].parameters} | {o.name for o in REGISTRY[method].options}
    unknown = sorted(set(params) - names)
    if unknown:
        _fail(path, f"joints[{k}] (joint {joint}): {method} takes no parameter {', '.join(unknown)}")
    for name, value in params.items():
        if isinstance(value, list) and len(value) != n:
            _fail(path, f"joints[{k}].parameters.{name} has {len(value)} values, the selection {n} joints")
        for x in value if isinstance(value, list) else ([] if isinstance(value, str) else [value]):
            _number(x, path, f"joints[{k}].parameters.{name}")
    rms = {f: _number(entry.get(f, math.nan), path, f"joints[{k}].{f}") for f in ("rms", "rms_bound", "resolution")}
    ranking = [(str(m), float(r)) for m, r in entry.get("ranking", [])]
    return JointChoice(joint, str(entry.get("name", f"q{joint + 1}")), method, dict(params), rms["rms"],
                       rms["rms_bound"], rms["resolution"], ranking)


def load_selection(path) -> SavedSelection:
    """Read a selection file written by :func:`save_selection` (or ``--save-selection``), checked (module docstring).

    Raises :class:`SelectionFileError` (a ``ValueError``) naming the file and
    what is wrong: not JSON, not a selection, another version, a joint
    missing or given twice, an unknown method or parameter, a parameter of
    another joint count, a value that is not a finite number.
    """
    try:
        record = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        _fail(path, f"cannot be read ({exc.strerror or exc})")
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        _fail(path, f"is not a JSON selection file ({exc})")
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        _fail(path, f"is not a rovo selection file (no \"format\": \"{FORMAT}\"; write one with --save-selection)")
    if record.get("version") != VERSION:
        _fail(path, f"has version {record.get('version')!r}; this rovo reads version {VERSION}")
    n, joints = record.get("n_dof"), record.get("joints")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        _fail(path, f"n_dof must be a positive integer, got {n!r}")
    if not isinstance(joints, list) or len(joints) != n:
        _fail(path, f"has n_dof = {n} but {len(joints) if isinstance(joints, list) else 'no list of'} joints")
    choices = sorted((_choice(e, k, n, path) for k, e in enumerate(joints)), key=lambda c: c.joint)
    if [c.joint for c in choices] != list(range(n)):
        _fail(path, f"names joints {[c.joint for c in choices]}: each of 0..{n - 1} must appear once")
    return SavedSelection(n, choices, dict(record.get("log") or {}), str(path))
