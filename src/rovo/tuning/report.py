"""What a tuning run leaves in its folder: the best gains as JSON and the trial history as a figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rovo._util import strict_json
from rovo._util.atomic import save_figure, write_text  # noqa: E402
from rovo.tuning.problems import TuningProblem  # noqa: E402
from rovo.tuning.study import DIVERGED_OBJECTIVE, TuneResult  # noqa: E402


def history_figure(result: TuneResult, problem: TuningProblem):
    """Objective of every trial (feasible ones filled) and the running best feasible value."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    trials = [(n, v, ok) for n, v, ok in result.history if v < DIVERGED_OBJECTIVE]
    for ok, style, label in ((True, "bo", "feasible"), (False, "rx", "chatter limit broken")):
        pts = [(n, v) for n, v, f in trials if f == ok]
        if pts:
            ax.plot(*zip(*pts), style, ms=4, label=label)
    best, run = np.inf, []
    for n, v, ok in sorted(trials):
        best = min(best, v) if ok else best
        run.append((n, best))
    if run:
        ax.plot(*zip(*run), "b-", lw=1, label="best feasible")
    ax.set_xlabel("trial")
    ax.set_ylabel(problem.objective_metric)
    ax.set_yscale("log")
    ax.set_title(f"Tuning {problem.experiment} / {problem.method}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_tuning(result: TuneResult, problem: TuningProblem, folder: Path) -> None:
    """Write ``best.json`` and ``history.png`` into ``folder``, each atomically."""
    folder = Path(folder)
    best = {**result.to_json(), "thesis_gains": problem.thesis_gains, "chatter_limit_nm": problem.chatter_limit.tolist()}
    write_text(folder / "best.json", strict_json.dumps(best, indent=1))
    save_figure(history_figure(result, problem), folder / "history.png", dpi=110)
