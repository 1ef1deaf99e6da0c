"""``rovo estimate --method auto`` keeps its choice: ``--save-selection``, ``--selection`` and ``--json``.

:func:`choose` is the choice of ``estimate_auto``: made from the log, with
progress on stderr (method, what is scored, the time left; a bar on a
terminal, lines when piped), or read from a file written before
(:mod:`rovo.tuning.selection_file`); written to ``--save-selection`` if
asked. :func:`print_json` prints it as JSON on stdout.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

__all__ = ["Keep", "choose", "print_json"]


class Keep(NamedTuple):
    """``--save-selection``, ``--selection`` and ``--json`` of ``rovo estimate``."""

    save: Path | None = None
    load: Path | None = None
    json: bool = False


def _selected(arm, data, names, trials: int, methods):
    from rovo._util.progress import Progress, choose_mode
    from rovo.logs.inspection import inspect_log
    from rovo.tuning.truth_free import select_estimator

    inspection = inspect_log(data)  # a log that cannot be measured is refused before the progress starts
    with Progress(choose_mode()) as progress, progress.task("auto: choosing each joint's estimator") as report:
        return select_estimator(arm, data, n_trials=trials, methods=methods, joint_names=names, report=report,
                                inspection=inspection)


def _loaded(path: Path, arm, data):
    from rovo.tuning.selection_file import SelectionFileError, load_selection
    from rovo.tuning.truth_free import Selection

    saved = load_selection(path)
    if data.n_dof != saved.n_dof:
        raise SelectionFileError(f"{path}: the selection has {saved.n_dof} joints but the log has {data.n_dof}")
    saved._selection(arm)  # the model's joints and a model for the model-based methods
    return Selection(arm, saved.n_dof, saved.choices, None, None)


def choose(arm, data, source, trials: int, methods, keep: Keep, log_path: Path):
    """The selection of ``estimate_auto``: read from ``keep.load`` or chosen from ``data``; saved to ``keep.save``."""
    from rovo.tuning.selection_file import save_selection

    sel = _loaded(keep.load, arm, data) if keep.load is not None else _selected(arm, data, source.names, trials, methods)
    if keep.save is not None:
        save_selection(sel, keep.save, data, str(log_path))
    return sel


def print_json(sel, data, log_path: Path, written) -> None:
    """The selection as one JSON object on stdout (:func:`rovo.tuning.selection_file.selection_record`) and the output's path."""
    import sys

    from rovo._util.strict_json import dumps
    from rovo.tuning.selection_file import selection_record

    record = selection_record(sel, data, str(log_path))
    record["output"] = str(written)
    record["seconds"] = round(float(sel.seconds), 3)
    sys.stdout.write(dumps(record) + "\n")
