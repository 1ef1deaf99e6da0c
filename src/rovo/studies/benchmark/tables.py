"""The benchmark's tables: per arm and condition, a summary over every scenario, the motion windows and the costs.

Every table takes the collected scenarios, ``{(arm, condition, rate):
Scenario}``; errors are median-joint RMS errors in deg/s, lags median-joint
lags in ms, and a ratio to the best is the method's median-joint RMS divided
by the smallest of its scenario (1 is the best method there).
"""

from __future__ import annotations

import math

import numpy as np

from rovo._util.table import Table
from rovo.studies.benchmark.conditions import CONDITIONS
from rovo.studies.benchmark.protocol import BASELINE, README_ROW, Scenario

__all__ = ["KINEMATIC", "arm_tables", "cost_table", "geometric_mean", "method_order", "ratios", "real_findings", "real_table",
           "summary_table", "window_table"]

DEG = 180.0 / math.pi


def rate_label(rate: float) -> str:
    """``250 Hz``, ``1 kHz``."""
    return f"{rate / 1000:g} kHz" if rate >= 1000 else f"{rate:g} Hz"


def method_order(scenarios) -> list[str]:
    """Row names in registry order (the README row after the observer), as they appear in the scenarios."""
    names: list[str] = []
    for sc in scenarios:
        for name in sc.rows:
            if name not in names:
                names.append(name)
    if README_ROW in names and "observer" in names:
        names.remove(README_ROW)
        names.insert(names.index("observer") + 1, README_ROW)
    return names


def ratios(sc: Scenario, window: str | None = None) -> dict[str, float]:
    """Each row's median-joint RMS (overall or in ``window``) divided by the best row's (NaN where a row failed)."""
    values = {}
    for name, row in sc.rows.items():
        rms = row.rms if window is None else row.windows.get(window)
        values[name] = float(np.median(rms)) if rms is not None and np.all(np.isfinite(rms)) else math.nan
    finite = [v for v in values.values() if np.isfinite(v)]
    best = min(finite) if finite else math.nan
    return {k: v / best if best > 0 else math.nan for k, v in values.items()}


def geometric_mean(values) -> float:
    """Geometric mean of the finite values (NaN if none)."""
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0])
    return float(np.exp(np.mean(np.log(v)))) if v.size else math.nan


def _num(x, fmt="{:.3g}") -> str:
    return fmt.format(x) if np.isfinite(x) else "—"


def _keywords(kw: dict) -> str:
    def value(v):
        if isinstance(v, (list, tuple, np.ndarray)):
            return "[" + ", ".join(f"{float(x):.3g}" for x in v) + "]"
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    return ", ".join(f"{k}={value(v)}" for k, v in kw.items()) or "—"


def arm_tables(main: dict, arms, conditions, rates) -> list[Table]:
    """One table per arm and condition: per rate each method's median-joint RMS, its ratio to the best, its lag."""
    out = []
    for arm in arms:
        for cond in conditions:
            scs = [main[(arm, cond, r)] for r in rates if (arm, cond, r) in main]
            if not scs:
                continue
            header = ["method"]
            for sc in scs:
                rl = rate_label(sc.rate)
                header += [f"{rl}: RMS (deg/s)", f"{rl}: ×best", f"{rl}: lag (ms)"]
            header.append("tuned parameters (" + "; ".join(rate_label(sc.rate) for sc in scs) + ")")
            rows = []
            rat = [ratios(sc) for sc in scs]
            for name in method_order(scs):
                cells = [name]
                params = []
                for sc, ra in zip(scs, rat):
                    row = sc.rows.get(name)
                    if row is None:
                        cells += ["—"] * 3
                        params.append("—")
                        continue
                    cells += [_num(row.median_rms * DEG), _num(ra[name], "{:.2f}"), _num(float(np.median(row.lag)) * 1e3, "{:.1f}")]
                    params.append(_keywords(row.keywords) if row.error is None else row.error)
                cells.append("; ".join(params))
                rows.append(tuple(cells))
            note = "; ".join(f"{m}: {why}" for m, why in scs[0].skipped.items())
            out.append(Table(f"{arm}, {CONDITIONS[cond].label if cond in CONDITIONS else cond}", tuple(header),
                             tuple(rows), f"Not run: {note}." if note else ""))
    return out


def summary_table(main: dict, conditions, costs: dict) -> Table:
    """Per method, the geometric mean over arms and rates of its ratio to the best, per condition and overall; wins; cost."""
    scs = list(main.values())
    names = method_order(scs)
    header = ("method", "scenarios") + tuple(conditions) + ("overall", "wins", "worst", "cost (× difference)")
    rows = []
    per = {sc_key: ratios(sc) for sc_key, sc in main.items()}
    for name in names:
        cells = [name, str(sum(1 for r in per.values() if np.isfinite(r.get(name, math.nan))))]
        for cond in conditions:
            cells.append(_num(geometric_mean(r.get(name, math.nan) for k, r in per.items() if k[1] == cond), "{:.2f}"))
        every = [r.get(name, math.nan) for r in per.values()]
        cells.append(_num(geometric_mean(every), "{:.2f}"))
        cells.append(str(sum(1 for x in every if np.isfinite(x) and x <= 1.0 + 1e-12)))
        finite = [x for x in every if np.isfinite(x)]
        cells.append(_num(max(finite), "{:.2f}") if finite else "—")
        cells.append(_num(_cost_ratio(costs, name), "{:.1f}"))
        rows.append(tuple(cells))
    return Table("All scenarios: geometric mean of the ratio to the best (1 = best everywhere)", header, tuple(rows),
                 f"Over {len(scs)} scenarios (arm × condition × rate); 'scenarios' counts those the method was scored "
                 "in (the means are over those alone), 'wins' those where it is the best, 'worst' is its largest "
                 "ratio. Cost: the median over arms of the per-update cost of the streaming form divided "
                 "by the plain difference's.")


def _cost_ratio(costs: dict, name: str) -> float:
    base = name if name != README_ROW else "observer"
    values = [c[base] / c[BASELINE] for c in costs.values() if base in c and BASELINE in c and c[BASELINE] > 0]
    values = [v for v in values if np.isfinite(v)]
    return float(np.median(values)) if values else math.nan


def window_table(main: dict) -> Table:
    """Per method and motion window, the geometric mean over every scenario of its ratio to the best in that window."""
    scs = list(main.values())
    names = [n for n in method_order(scs)]
    windows = ("sines", "moves", "collision")
    per = {w: [ratios(sc, w) for sc in scs] for w in windows}
    rows = [tuple([name] + [_num(geometric_mean(r.get(name, math.nan) for r in per[w]), "{:.2f}") for w in windows])
            for name in names]
    return Table("Per motion: geometric mean over every scenario of the ratio to the best in each window",
                 ("method", "sines", "quintic moves and rests", "collision"), tuple(rows),
                 "Windows: the sines after the 1 s warm-up; the moves and rests without the collision window; "
                 "the collision from the torque step on to 0.1 s after it ends.")


def cost_table(costs: dict) -> Table:
    """Per method and arm, the per-update cost of the streaming form (µs) and its ratio to the difference's."""
    names: list[str] = []
    for c in costs.values():
        names += [m for m in c if m not in names]
    rows = []
    for m in names:
        cells = [m]
        for c in costs.values():
            us, base = c.get(m, math.nan), c.get(BASELINE, math.nan)
            cells.append(f"{us:.1f} µs ({us / base:.1f}×)" if np.isfinite(us) and np.isfinite(base) and base > 0 else "—")
        rows.append(tuple(cells))
    return Table("Per-update cost of the streaming form (µs, and × the plain difference's)", ("method",) + tuple(costs),
                 tuple(rows), "CPU time of one update with the parameters of each method's first tuning trial: the "
                 "best of three runs over the first updates of the exact-model test log at the highest rate, every "
                 "arm in the same process.")


#: The model-free methods the real condition compares the model-based ones with (its "best kinematic").
KINEMATIC = ("kalman-cv", "kalman-ca", "levant", "savitzky-golay", "high-gain")


def _median_and_worst(row) -> tuple[float, float]:
    if row is None or not np.all(np.isfinite(row.rms)):
        return math.nan, math.nan
    return row.median_rms * DEG, float(np.max(row.rms)) * DEG


def real_table(real: dict) -> Table:
    """Per method, the median-joint and worst-joint RMS error (deg/s) on each real scenario (one column pair per model)."""
    scs = list(real.values())
    header = ["method"]
    for sc in scs:
        label = f"{sc.arm} {rate_label(sc.rate)}, {sc.condition.removeprefix('real-')} model"
        header += [f"{label}: median (deg/s)", f"{label}: worst"]
    rows = []
    for name in method_order(scs):
        cells = [name]
        for sc in scs:
            cells += [_num(x) for x in _median_and_worst(sc.rows.get(name))]
        rows.append(tuple(cells))
    return Table("Real log: tuned on its first half against the reference velocity, scored on the second",
                 tuple(header), tuple(rows),
                 "Errors against the reference (the derivative of the zero-phase low-pass of the 5 kHz positions; "
                 "its own error 0.2-3 deg/s per joint bounds what can be resolved). Model-free rows are the same "
                 "in every column pair (rovo.studies.benchmark.real).")


def real_findings(real: dict) -> list[str]:
    """Per real scenario: the best model-based method over the best kinematic one (:data:`KINEMATIC`), median joint."""
    from rovo.observers import get

    out = []
    for sc in real.values():
        errors = {n: _median_and_worst(r)[0] for n, r in sc.rows.items() if n != README_ROW}
        based = {n: e for n, e in errors.items() if np.isfinite(e) and get(n).needs_model}
        kinematic = {n: e for n, e in errors.items() if np.isfinite(e) and n in KINEMATIC}
        if based and kinematic:
            b, k = min(based, key=based.get), min(kinematic, key=kinematic.get)
            out.append(f"{sc.arm} at {rate_label(sc.rate)}, {sc.condition}: best model-based {b} "
                       f"{based[b]:.3g} deg/s, best kinematic {k} {kinematic[k]:.3g} deg/s on the median joint "
                       f"(ratio {based[b] / kinematic[k]:.2f}).")
    return out
