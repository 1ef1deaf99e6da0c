r"""The offline section of the estimator benchmark: the smoothers ranked on logs with a known velocity, PyNumDiff's methods as peers.

Each smoother family of :mod:`rovo.smoothers` is run as a user would run it,
its parameters chosen per joint by criterion V (no truth;
:func:`rovo.smoothers.selection.select_smoother` restricted to the family),
and so is ``auto`` (every family, with the model's when a model is given).
When PyNumDiff is installed (the ``offline-peers`` extra), its Butterworth,
Savitzky–Golay, spline and RTS differentiators are run the same way: its
``optimize`` without truth, with the band limit read from the log's position
spectrum (:func:`rovo.smoothers.criterion.bandlimit`), and its own choice per
joint, the method of least ``optimize`` loss. Scores per joint: the RMS
velocity error (°/s) and acceleration error (°/s²) against the truth over
the rows criterion V evaluates (3/f₀ from each end), reported as median /
worst joint; the cost is the wall time per sample and joint.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rovo.logs.log import Log

#: PyNumDiff's methods run as peers (its names).
PEER_METHODS = ("butterdiff", "savgoldiff", "splinediff", "rtsdiff")


@dataclass
class OfflineCase:
    """A log with its true velocity and acceleration ``(N, n)`` (rad/s, rad/s²), and the model a user would have (or ``None``)."""

    name: str
    log: Log
    v: np.ndarray
    a: np.ndarray
    model: object = None


@dataclass
class OfflineRow:
    """One method's scores on one case: per-joint RMS velocity and acceleration errors (°/s, °/s²), cost (s per sample and joint)."""

    case: str
    method: str
    v_err: np.ndarray
    a_err: np.ndarray
    cost: float
    choice: list = field(default_factory=list)

    def cells(self) -> list[str]:
        """Markdown cells: case, method, velocity median / worst, acceleration median / worst, cost in µs."""
        a = "-" if not np.all(np.isfinite(self.a_err)) else f"{np.median(self.a_err):.3g} / {np.max(self.a_err):.3g}"
        return [self.case, self.method, f"{np.median(self.v_err):.3g} / {np.max(self.v_err):.3g}", a, f"{1e6 * self.cost:.0f}"]


def _errors(v, a, case: OfflineCase, rows) -> tuple[np.ndarray, np.ndarray]:
    deg = np.rad2deg
    v_err = deg(np.sqrt(np.mean((v[rows] - case.v[rows]) ** 2, axis=0)))
    a_err = deg(np.sqrt(np.mean((a[rows] - case.a[rows]) ** 2, axis=0))) if a is not None else np.full(v.shape[1], np.nan)
    return v_err, a_err


def smoother_rows(case: OfflineCase, families=None) -> list[OfflineRow]:
    """rovo's rows: each family chosen by criterion V alone, then ``auto`` over them all (module docstring)."""
    from rovo.smoothers.selection import MODEL_BASED, MODEL_FREE, select_smoother

    families = list(families or (MODEL_FREE + (MODEL_BASED if case.model is not None else ())))
    runs = [(f, [f]) for f in families] + [("auto", families)]
    rows, reference_rows = [], None
    n = case.log.n_dof
    for label, methods in runs:
        start = time.perf_counter()
        sel = select_smoother(case.model if any(m in MODEL_BASED for m in methods) else None, case.log, methods=methods)
        cost = (time.perf_counter() - start) / (len(case.log.t) * n)
        reference_rows = sel.reference.rows if reference_rows is None else reference_rows
        rows.append(OfflineRow(case.name, label, *_errors(sel.v, sel.a, case, reference_rows), cost,
                               [s.candidate.label for s in sel.chosen]))
    return rows


def peer_rows(case: OfflineCase, rows_mask) -> list[OfflineRow]:
    """PyNumDiff's rows (module docstring); none when it is not installed."""
    try:
        import pynumdiff
        from pynumdiff.optimize import optimize
    except ImportError:
        return []
    from rovo.smoothers.criterion import bandlimit

    t, q = case.log.t, case.log.q
    dt = float(np.median(np.diff(t)))
    band = bandlimit(t, q)
    v = {m: np.empty_like(q) for m in PEER_METHODS}
    loss = {m: np.empty(q.shape[1]) for m in PEER_METHODS}
    cost = {}
    for m in PEER_METHODS:
        func = getattr(pynumdiff, m)
        start = time.perf_counter()
        for j in range(q.shape[1]):
            params, loss[m][j] = optimize(func, q[:, j], dt, bandlimit=float(band[j]))
            v[m][:, j] = func(q[:, j], dt, **params)[1]
        cost[m] = (time.perf_counter() - start) / q.size
    rows = [OfflineRow(case.name, f"pynumdiff {m}", _errors(v[m], None, case, rows_mask)[0], np.full(q.shape[1], np.nan),
                       cost[m]) for m in PEER_METHODS]
    best = [min(PEER_METHODS, key=lambda m: loss[m][j]) for j in range(q.shape[1])]
    chosen = np.stack([v[m][:, j] for j, m in enumerate(best)], axis=1)
    rows.append(OfflineRow(case.name, "pynumdiff own choice", _errors(chosen, None, case, rows_mask)[0],
                           np.full(q.shape[1], np.nan), sum(cost.values()), best))
    return rows


def offline_ranking(cases, *, peers: bool = True, families=None) -> list[OfflineRow]:
    """Every case's rows, rovo's smoothers then PyNumDiff's (when installed and ``peers``), each case's rows by median velocity error."""
    from rovo.smoothers.criterion import Reference

    out = []
    for case in cases:
        rows = smoother_rows(case, families)
        if peers:
            rows += peer_rows(case, Reference.of_log(case.log.t, case.log.q).rows)
        out += sorted(rows, key=lambda r: float(np.median(r.v_err)))
    return out


def offline_table(rows: list[OfflineRow]) -> str:
    """The ranking as a Markdown table (velocity °/s and acceleration °/s², median / worst joint; cost µs per sample and joint)."""
    lines = ["| log | method | velocity error (°/s) | acceleration error (°/s²) | cost (µs/sample/joint) |",
             "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(row.cells()) + " |" for row in rows]
    return "\n".join(lines)


def real_case(case=None) -> OfflineCase:
    """The second half of a real case (:class:`~rovo.studies.benchmark.real.RealCase`, default the TX40 at 250 Hz with
    noise), its reference velocity as the truth (no acceleration reference), and the model identified on the first half."""
    from rovo.studies.benchmark.real import RealCase, real_logs, real_model

    case = case or RealCase()
    _, test = real_logs(case)
    return OfflineCase(f"{case.key}, second half", test.log, test.v_true, np.full_like(test.v_true, np.nan),
                       real_model(case.dataset, "identified"))


def offline_section(cases, *, peers: bool = True, families=None):
    """The offline section of ``rovo run estimators``: :func:`offline_ranking` of ``cases`` as a :class:`~rovo._util.table.Table`."""
    from rovo._util.table import Table

    rows = offline_ranking(cases, peers=peers, families=families)
    return Table("Offline (whole-log smoothers): chosen per joint by criterion V, no truth; PyNumDiff's methods as peers",
                 ("log", "method", "velocity error (deg/s): median / worst joint",
                  "acceleration error (deg/s²): median / worst", "cost (µs per sample and joint)"),
                 tuple(tuple(row.cells()) for row in rows),
                 "rovo.studies.benchmark.offline: errors over the rows criterion V evaluates (3/f0 from each end); "
                 "PyNumDiff rows only when it is installed (rovo[offline-peers]), its optimize given the same log "
                 "and a band limit read from its spectrum; on the real log the truth is the reference velocity.")


def simulated_case(model_name: str = "puma560-2dof", duration: float = 10.0, rate: float = 250.0,
                   sigma_deg: float = 0.0818, seed: int = 0) -> OfflineCase:
    """An exact-model excitation log of a catalogue arm (:func:`rovo.studies.excitation.synthesize_logs`), its truth and the model."""
    import rovo
    from rovo.studies.excitation import synthesize_logs

    model = rovo.models.load(model_name)
    (syn,) = synthesize_logs(model, n_logs=1, duration=duration, rate=rate, sigma=float(np.deg2rad(sigma_deg)), seed=seed)
    a = model.fdyn(syn.q, syn.v, syn.log.tau)
    return OfflineCase(f"{model_name} exact model, {rate:g} Hz", syn.log, syn.v, a, model)


__all__ = ["PEER_METHODS", "OfflineCase", "OfflineRow", "offline_ranking", "offline_section", "offline_table", "peer_rows",
           "real_case", "simulated_case", "smoother_rows"]
