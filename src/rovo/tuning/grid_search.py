r"""The searches of the truth-free selection: per joint on a log grid, many parameter sets per pass, early stops.

:func:`rovo.tuning.truth_free.select_estimator` scores every candidate
against the log's forward reference; this module chooses which parameter
sets to score and how, so that few passes over the log are needed.

**Model-free estimators** treat each joint on its own, so one pass of a
batch tunes every joint at once: the estimator is built with parameters of
shape ``(P, n)`` and run over the log by :func:`rovo.observers.batched.run_batch`
(compiled when numba is installed). A continuous parameter is searched on
a log scale, per joint: :data:`COARSE` values over its declared range, then
:data:`FINE` values between the neighbours of each joint's best (a bracket
of one coarse step either side). An integer option (an order) is searched
coarsely at every value, and refined only at the values that are best for
some joint: the others are clearly beaten. Savitzky–Golay's window and
degree (shared by the joints, as the estimator holds them) are a coarse
grid of windows by degrees, refined around each joint's best window.

**Model-based estimators** couple the joints through the model: their
parameters are searched as one value for every joint (as
:func:`~rovo.tuning.estimators.search_space` declares them), on a log grid
of about ``n_trials`` sets with the typical values among them. Each set is
first run on a **prefix** of the log (:data:`PREFIX_S` seconds after the
warm-up) and only the sets best for some joint there go on to the whole log:
early stopping of the sets that are clearly beaten.

Every search returns ``(keywords, mean_square)`` pairs, ``mean_square`` per
joint against the reference; a joint takes the pair best for it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log
from rovo.observers import get
from rovo.observers.base import EXPLICIT_LIMIT, explicit_cap

__all__ = ["COARSE", "FINE", "PREFIX_S", "SCREEN_MARGIN", "Budget", "Scorer", "model_based_pairs", "model_free_pairs",
           "per_joint_search", "prefix_rows", "stream_velocities"]

#: Values of a continuous parameter in the coarse pass (log-spaced over its declared range).
COARSE = 12
#: Values per joint in the fine pass, within one coarse step of the joint's best.
FINE = 8
#: Seconds of the log after the warm-up on which model-based sets are screened before the whole log.
PREFIX_S = 4.0
#: Windows of the Savitzky-Golay coarse grid (log-spaced over the declared range).
SG_WINDOWS = 8


@dataclass
class Scorer:
    """Mean squares of estimates against the reference over its scored rows: ``(P, n)`` from ``out`` ``(N, n, P)``.

    With ``prefix`` (a number of rows) it also keeps, per joint, the least
    mean square seen over the scored rows of that prefix (:attr:`best_prefix`):
    what a model-based set must come near on the prefix to go on.
    """

    v_ref: np.ndarray
    rows: np.ndarray
    prefix: int | None = None
    best_prefix: np.ndarray | None = None

    def __call__(self, out: np.ndarray) -> np.ndarray:
        from rovo.observers.batched import mean_squares

        if self.prefix is not None and out.shape[0] > self.prefix:
            short = mean_squares(out[:self.prefix], self.v_ref[:self.prefix], self.rows[:self.prefix]).min(axis=1)
            self.best_prefix = short if self.best_prefix is None else np.minimum(self.best_prefix, short)
        return mean_squares(out, self.v_ref, self.rows).T

    def of(self, v_hat: np.ndarray) -> np.ndarray:
        """Per joint, the mean square of one estimate ``(N, n)``."""
        return self(np.asarray(v_hat, dtype=float)[:, :, None])[0]


class Budget:
    """Fraction of the selection done, by a cost per method (rows times a per-sample weight), reported with the time left."""

    WEIGHTS = {"savitzky-golay": 3.0, "observer": 8.0, "observer-dob": 12.0, "ekf": 40.0, "ekf-disturbance": 60.0}

    def __init__(self, methods, report):
        self.costs = {m: self.WEIGHTS.get(m, 1.0 if not get(m).needs_model else 20.0) for m in methods}
        self.total = sum(self.costs.values()) or 1.0
        self.done = 0.0
        self.report = report
        self.start = time.perf_counter()

    def say(self, method: str, within: float, detail: str) -> None:
        """Report ``method`` ``within`` (0..1) of its own cost done, doing ``detail``."""
        if self.report is None:
            return
        fraction = (self.done + within * self.costs[method]) / self.total
        spent = time.perf_counter() - self.start
        left = f", about {spent * (1 - fraction) / fraction:.0f} s left" if fraction > 0.02 else ""
        self.report(fraction, f"{method}: {detail}{left}")

    def finished(self, method: str) -> None:
        self.done += self.costs[method]


def _log_grid(low: float, high: float, count: int) -> np.ndarray:
    return np.geomspace(low, high, count) if low > 0 else np.linspace(low, high, count)


def per_joint_search(run, low: float, high: float, n: int, score) -> tuple[np.ndarray, np.ndarray]:
    r"""Per joint, the value in ``[low, high]`` (log scale) with the least mean square, and that mean square.

    ``run(values)`` takes values ``(P, n)`` and returns the estimates
    ``(N, n, P)``; ``score`` maps them to mean squares ``(P, n)``. A coarse
    pass of :data:`COARSE` values, then :data:`FINE` values per joint in
    :math:`[b/r, br]` around the joint's best :math:`b`, :math:`r` the coarse
    ratio (module docstring).
    """
    coarse = _log_grid(low, high, COARSE)
    ms = score(run(np.repeat(coarse[:, None], n, axis=1)))
    best = np.argmin(ms, axis=0)
    value, least = coarse[best], ms[best, np.arange(n)]
    ratio = (high / low) ** (1.0 / (COARSE - 1))
    fine = np.stack([_log_grid(max(low, b / ratio), min(high, b * ratio), FINE) for b in value], axis=1)
    ms2 = score(run(fine))
    best2 = np.argmin(ms2, axis=0)
    better = ms2[best2, np.arange(n)] < least
    value = np.where(better, fine[best2, np.arange(n)], value)
    least = np.where(better, ms2[best2, np.arange(n)], least)
    return value, least


def _continuous(spec):
    tuned = [p for p in spec.parameters if p.tuned and not p.integer]
    if len(tuned) != 1 or not tuned[0].per_joint:
        raise ValueError(f"{spec.name}: a per-joint search needs one per-joint continuous parameter")
    return tuned[0]


def _batch_run(method, t, q, name, fixed, dt_max, explicit):
    """``run(values (P, n)) -> (N, n, P)`` for :func:`per_joint_search`; sets an explicit update refuses give inf."""
    from rovo.observers.batched import run_batch

    spec = get(method)

    def run(values):
        out = run_batch(spec.build(None, n_dof=q.shape[1], **fixed, **{name: values}), t, q)
        if explicit:  # the stream refuses gain * dt >= the limit on the log's longest interval
            out[:, values.T * dt_max >= EXPLICIT_LIMIT] = np.inf
        return out

    return run


def model_free_pairs(method: str, log: Log, score: Scorer, fixed: dict, budget: Budget | None = None) -> list:
    """``(keywords, mean_square)`` pairs of a model-free ``method`` searched per joint (module docstring)."""
    t, q = np.ascontiguousarray(log.t), np.ascontiguousarray(log.q)
    n = q.shape[1]
    if method == "difference":
        v = np.vstack([np.zeros((1, n)), np.diff(q, axis=0) / np.diff(t)[:, None]])
        return [({}, score.of(v))]
    if method == "savitzky-golay":
        return _savitzky_golay_pairs(t, q, score, budget)
    spec = get(method)
    p = _continuous(spec)
    dts = np.diff(t)
    explicit = p.name in spec.build(None, n_dof=n, **{**{x.name: x.typical for x in spec.parameters}, **fixed}).explicit_gains()
    high = min(p.high, explicit_cap(float(dts.min()))) if explicit else p.high
    options = [x for x in spec.parameters if x.tuned and x.integer]
    if not options:
        value, ms = per_joint_search(_batch_run(method, t, q, p.name, fixed, dts.max(), explicit), p.low, high, n, score)
        return [({**fixed, p.name: value.tolist()}, ms)]
    option = options[0]  # an order: coarse at every value, refined where it is best for some joint
    values = list(range(int(option.low), int(option.high) + 1))
    coarse = {}
    for k, v in enumerate(values):
        run = _batch_run(method, t, q, p.name, {**fixed, option.name: v}, dts.max(), explicit)
        coarse[v] = score(run(np.repeat(_log_grid(p.low, high, COARSE)[:, None], n, axis=1))).min(axis=0)
        if budget is not None:
            budget.say(method, 0.5 * (k + 1) / len(values), f"{option.name} {v}, every joint in one pass")
    winners = sorted({min(values, key=lambda v: coarse[v][j]) for j in range(n)})
    pairs = []
    for v in winners:
        run = _batch_run(method, t, q, p.name, {**fixed, option.name: v}, dts.max(), explicit)
        value, ms = per_joint_search(run, p.low, high, n, score)
        pairs.append(({**fixed, p.name: value.tolist(), option.name: v}, ms))
    return pairs


def _sg_candidates(spec) -> tuple[np.ndarray, np.ndarray]:
    window = next(p for p in spec.parameters if p.name == "window")
    degree = next(p for p in spec.parameters if p.name == "degree")
    windows = np.unique(np.round(np.geomspace(window.low, window.high, SG_WINDOWS)).astype(int))
    W, D = np.meshgrid(windows, np.arange(int(degree.low), int(degree.high) + 1), indexing="ij")
    keep = W > D
    return W[keep], D[keep]


def _savitzky_golay_pairs(t, q, score: Scorer, budget: Budget | None) -> list:
    """Savitzky–Golay: a coarse grid of windows by degrees, then windows around each joint's best (module docstring)."""
    from rovo.observers.batched import run_savitzky_golay

    spec = get("savitzky-golay")
    W, D = _sg_candidates(spec)
    ms = score(run_savitzky_golay(t, q, W, D))
    if budget is not None:
        budget.say("savitzky-golay", 0.6, f"{W.size} windows x degrees, every joint in one pass")
    window = next(p for p in spec.parameters if p.name == "window")
    ratio = (window.high / window.low) ** (1.0 / (SG_WINDOWS - 1))
    tried = set(zip(W.tolist(), D.tolist()))
    fine = set()
    for k in set(np.argmin(ms, axis=0).tolist()):
        for w in np.unique(np.round(np.geomspace(W[k] / ratio, W[k] * ratio, 6)).astype(int)).tolist():
            if window.low <= w <= window.high and w > D[k] and (w, int(D[k])) not in tried:
                fine.add((w, int(D[k])))
    pairs = [({"window": int(w), "degree": int(d)}, ms[c]) for c, (w, d) in enumerate(zip(W, D))]
    if fine:
        fW, fD = (np.array(x) for x in zip(*sorted(fine)))
        ms2 = score(run_savitzky_golay(t, q, fW, fD))
        pairs += [({"window": int(w), "degree": int(d)}, ms2[c]) for c, (w, d) in enumerate(zip(fW, fD))]
    return pairs


def stream_velocities(model, log: Log, method: str, keywords: dict, start=None):
    """The stream of ``method`` over ``log``, velocities only (no other outputs recorded): ``(v, stream)``.

    ``start``: a ``(v, stream)`` of an earlier call on a prefix of ``log``,
    continued from where it stopped (the same numbers as a run from row 0).
    ``(None, None)`` if the stream refuses a sample or diverges.
    """
    dts = np.diff(log.t)
    try:
        if start is None:
            stream = get(method).stream(model, dt=float(dts[0]), n_dof=log.n_dof, **keywords)
            v, begin = [stream.reset(log.q[0])], 1
        else:
            (v, stream), begin = start, len(start[0])
            v = list(v)
        for q_i, tau_i, dt_i in zip(log.q[begin:].tolist(), log.tau[begin - 1:-1].tolist(), dts[begin - 1:].tolist()):
            v.append(stream.update(q_i, tau_i, dt=dt_i))
    except (ValueError, FloatingPointError):
        return None, None
    return np.array(v), stream


#: A model-based set goes on from the prefix to the whole log only if, on some joint, it is the method's best set
#: there and its mean square is within this factor of the best of every set scored so far on the prefix.
SCREEN_MARGIN = 1.5


def _grid(dims, n_trials: int, typical: dict) -> list[dict]:
    """About ``n_trials`` sets of the dimensions ``dims`` on a log grid (a product grid for several), the typical first."""
    per_axis = max(2, int(round(n_trials ** (1.0 / len(dims)))))
    axes = [np.round(_log_grid(d.low, d.high, per_axis), 12).tolist() for d in dims]
    sets = [{d.label: min(max(typical[d.keyword], d.low), d.high) for d in dims}]
    for combo in np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(dims), -1).T:
        sets.append({d.label: float(v) for d, v in zip(dims, combo)})
    return sets


def _screen(model, prefix: Log, method: str, sets: list, score: Scorer, budget) -> list:
    """The sets that go on from the prefix (:data:`SCREEN_MARGIN`), each with its prefix run ``(v, stream)``."""
    n = prefix.n_dof
    short = Scorer(score.v_ref[:len(prefix)], score.rows[:len(prefix)])
    runs, screened = [], []
    for k, kw in enumerate(sets):
        run = stream_velocities(model, prefix, method, kw)
        runs.append(run)
        screened.append(np.full(n, np.inf) if run[0] is None else short.of(run[0]))
        if budget is not None:
            budget.say(method, 0.6 * (k + 1) / len(sets), f"set {k + 1} of {len(sets)} on the first {PREFIX_S:g} s")
    screened = np.array(screened)
    rival = screened.min(axis=0) if score.best_prefix is None else np.minimum(screened.min(axis=0), score.best_prefix)
    keep = set()
    for j in range(n):
        k = int(np.argmin(screened[:, j]))
        if np.isfinite(screened[k, j]) and screened[k, j] <= SCREEN_MARGIN * rival[j]:
            keep.add(k)
    return [(sets[k], runs[k]) for k in sorted(keep)]


def model_based_pairs(method: str, model, log: Log, score: Scorer, fixed: dict, n_trials: int, warmup: float,
                      budget: Budget | None = None) -> list:
    """``(keywords, mean_square)`` of a model-based ``method``: a grid screened on a prefix, the best on the whole log."""
    from rovo.tuning.estimators import keywords_from, search_space

    spec, n = get(method), log.n_dof
    dims = search_space(method, model, n, float(np.min(np.diff(log.t))), fixed=fixed)
    grid = _grid(dims, n_trials, {p.name: p.typical for p in spec.parameters}) if dims else [{}]
    sets = [keywords_from(dims, s, n, fixed) for s in grid]
    stop = prefix_rows(log, warmup)
    if stop is not None:
        go_on = _screen(model, Log(log.t[:stop], log.q[:stop], log.tau[:stop]), method, sets, score, budget)
    else:
        go_on = [(kw, None) for kw in sets]
    pairs = []
    for k, (kw, run) in enumerate(go_on):
        v, _ = stream_velocities(model, log, method, kw, start=run)
        if v is not None:
            pairs.append((kw, score.of(v)))
        if budget is not None:
            budget.say(method, 0.6 + 0.4 * (k + 1) / len(go_on), f"set {k + 1} of {len(go_on)} on the whole log")
    return [(kw, ms) for kw, ms in pairs if np.all(np.isfinite(ms))]


def prefix_rows(log: Log, warmup: float) -> int | None:
    """The rows of the screening prefix (the warm-up and :data:`PREFIX_S`), or ``None`` if the log is not much longer."""
    stop = int(np.searchsorted(log.t, log.t[0] + warmup + PREFIX_S))
    return stop if stop < 0.6 * len(log) else None
