"""What one experiment leaves in its folder of a run: ``metrics.json``, a CSV trace per method, its figures.

The run folder around it, and the report, are :mod:`rovo.report.run_folder`'s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rovo._util import strict_json
from rovo._util.atomic import atomic_file, save_figure, write_text
from rovo.studies.result import ExperimentResult

__all__ = ["write_experiment"]


def _trace_csv(path: Path, trace, seed_index: int = 0) -> None:
    n = trace.q.shape[-1]
    cols = {"t": trace.t[:, None]}
    for key in ("q", "q_ref", "v", "v_ref", "v_hat", "q_meas", "tau"):
        arr = getattr(trace, key)
        cols[key] = arr if arr.ndim == 2 else arr[seed_index]
    header = ["t"] + [f"{k}{j + 1}" for k in list(cols)[1:] for j in range(n)]
    data = np.hstack(list(cols.values()))
    with atomic_file(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(header), comments="", fmt="%.9g")


def _file_stem(method: str) -> str:
    """A method name as a file-name stem (``"published/sigma=0"`` -> ``"published_sigma-0"``)."""
    return method.replace("/", "_").replace("=", "-")


def write_experiment(result: ExperimentResult, folder: Path) -> list[tuple[str, str]]:
    """Write one experiment's metrics, traces and figures; returns ``(filename, caption)`` of the figures."""
    folder.mkdir(parents=True, exist_ok=True)
    payload = {"seeds": result.seeds, "per_seed": [result.to_json(i) for i in range(len(result.seeds))]}
    write_text(folder / "metrics.json", strict_json.dumps(payload, indent=1))
    for method, trace in result.traces.items():
        _trace_csv(folder / f"{_file_stem(method)}_trace.csv", trace)
    written = []
    for spec in result.figures:
        save_figure(spec.draw(result), folder / spec.filename, dpi=110)
        written.append((spec.filename, spec.caption))
    return written
