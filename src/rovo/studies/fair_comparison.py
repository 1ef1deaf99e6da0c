"""Every method tuned under the same chatter limit: do the thesis's conclusions hold? (beyond the thesis)

The thesis compared each observer loop with its baseline at gains tuned by
hand (3.6.1, 4.4.5, 5.4). Here every method of ``tracking``, ``pd-step``,
``adaptive`` and ``force`` is also tuned by :mod:`rovo.tuning` (TPE, the
chatter limit 0.04 τ_max on every joint and seed as a constraint, the
thesis's gains as the first trial), and both gain sets are scored on the same
seeds the study used. ``objective`` is the tuning objective (mean position
error for tracking and adaptive, settling time for pd-step, mean force error
for force), undefined where the loop diverged on some seed (``diverged`` is
then 1); ``feasible`` is 1 where the chatter limit holds on every seed.
The budgets are small (tens of trials) so that the study runs in minutes:
tuned values are upper bounds on what each method can reach.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from rovo._util.progress import ProgressCallback, silent
from rovo.tuning import evaluate, tune
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.tables import Table, cell
from rovo.studies.tables import label as metric_label
from rovo.studies.study import Study
from rovo.studies.thesis import adaptive, force, pd_step, tracking
from rovo.studies.tuning_problems import TuningProblem, problems

NAME = "fair-comparison"
TITLE = "Fair comparison: the thesis's gains and tuned gains for every method under one chatter limit"
# experiment -> (methods, the observer method first; trials per method; seeds per trial)
PLAN = {
    "tracking": (("observer", "computed-torque"), 40, 4),
    "pd-step": (("observer-pd", "filtered-pd"), 30, 4),
    "adaptive": (("observer", "observer-published", "slotine-li", "slotine-li-raw-position"), 20, 4),
    "force": (("observer", "hogan"), 8, 2),
}
#: Rough CPU cost of one trial of each experiment relative to tracking's, to start the longest tunings first.
EXPENSE = {"tracking": 1.0, "pd-step": 0.6, "adaptive": 2.3, "force": 11.0}
# run(quick=True): the two fast experiments only, with these trials per method and seeds per trial
QUICK_EXPERIMENTS, QUICK_TRIALS, QUICK_SEEDS = ("tracking", "pd-step"), 3, 1
#: The studies compared, by name.
COMPARED = {study.name: study for study in (tracking.STUDY, pd_step.STUDY, adaptive.STUDY, force.STUDY)}


def get_problem(experiment: str, method: str) -> TuningProblem:
    """The tuning problem of ``method`` in the compared study ``experiment``."""
    return problems(COMPARED[experiment])[method]


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent,
        jobs: int = 1) -> ExperimentResult:
    """Tune and score every method; ``seeds[0]`` offsets the study's seeds and seeds the sampler.

    ``quick`` tunes the methods of ``QUICK_EXPERIMENTS`` alone, with
    ``QUICK_TRIALS`` trials per method on ``QUICK_SEEDS`` seeds instead of
    the budgets of ``PLAN``. ``jobs`` > 1 tunes that many methods at once in
    worker processes (each tuning is seeded, so the result is the same); the
    quick run stays in this process, where starting workers would cost more
    than its few trials.
    """
    plan = {experiment: (methods, QUICK_TRIALS, QUICK_SEEDS) for experiment, (methods, _, _) in PLAN.items()
            if experiment in QUICK_EXPERIMENTS} if quick else PLAN
    work = [(experiment, method, n_trials, [seeds[0] + k for k in range(n_seeds)], seeds[0])
            for experiment, (methods, n_trials, n_seeds) in plan.items() for method in methods]
    scored = _tune_all(work, 1 if quick else jobs, progress)
    traces, table, rows = {}, {}, {}
    for (experiment, method, _, study_seeds, _), runs in zip(work, scored):
        for label, (gains, ev) in runs.items():
            name = f"{experiment}/{method}/{label}"
            traces[name] = ev.trace
            n_seeds = len(study_seeds)
            table[name] = {  # a diverged run has no objective (not the tuner's 1e6 placeholder)
                "objective": np.full((n_seeds, 1), np.nan if ev.diverged else ev.objective),
                "diverged": np.full((n_seeds, 1), float(ev.diverged > 0)),  # on some seed, as the objective
                "chatter_nm": np.broadcast_to(ev.chatter_nm, (n_seeds, len(ev.chatter_nm))),
                "feasible": np.full((n_seeds, 1), float(ev.feasible(get_problem(experiment, method).chatter_limit))),
            }
            rows[name] = (ev, gains)
    result = ExperimentResult(NAME, TITLE, [seeds[0]], traces, table)
    result.findings += _findings(table)
    result.findings += [
        f"{name}: " + "; ".join(f"{g} = " + ", ".join(_gain_text(v) for v in vals) for g, vals in gains.items())
        for name, (ev, gains) in rows.items() if name.endswith("/tuned")
    ]
    if quick:
        result.findings.append(f"Quick run: {' and '.join(QUICK_EXPERIMENTS)} only, {QUICK_TRIALS} trials per method on "
                               f"{QUICK_SEEDS} seed(s), not the budgets of the full study.")
    result.notes = __doc__.split("\n\n", 1)[1]
    result.tables = [gains_table(table)]
    result.figures = [FigureSpec("objectives.png", "Objective with the thesis's and with tuned gains (hatched: chatter limit broken; ×: the loop diverged)",
                                 objectives_figure)]
    return result


def tune_and_score(experiment: str, method: str, n_trials: int, study_seeds: list, sampler_seed: int,
                   progress: ProgressCallback | None = None) -> dict:
    """Tune one method; ``{"thesis": (gains, Evaluation), "tuned": (gains, Evaluation)}``.

    Both are the study's own runs (the thesis's gains are its enqueued first
    trial), not simulated again; the thesis's gains are simulated apart only
    if the first trial did not take them (a gain outside its search range).
    """
    problem = get_problem(experiment, method)
    runs: dict = {}

    def trial_done(study, trial):
        progress((trial.number + 1) / n_trials, f"tuning {experiment}/{method}, trial {trial.number + 1} of {n_trials}")

    tuned = tune(problem, n_trials=n_trials, seeds=study_seeds, storage=None, study_name=f"{experiment}-{method}",
                 sampler_seed=sampler_seed, callback=trial_done if progress else None, evaluations=runs)
    first = runs.get(0)
    same = first is not None and all(np.allclose(first[0][g], v, rtol=1e-12) for g, v in problem.thesis_gains.items())
    thesis = first if same else (problem.thesis_gains, evaluate(problem, problem.thesis_gains, study_seeds))
    return {"thesis": thesis, "tuned": runs[tuned.best_number]}


def _tune_all(work: list, jobs: int, progress: ProgressCallback) -> list:
    """:func:`tune_and_score` of every ``(experiment, method, n_trials, seeds, sampler seed)``, ``jobs`` at a time."""
    total = sum(n_trials for _, _, n_trials, _, _ in work)
    if jobs <= 1 or len(work) <= 1:
        out, done = [], 0
        for experiment, method, n_trials, study_seeds, sampler_seed in work:
            def report(fraction, detail, before=done, n=n_trials):
                progress((before + fraction * n) / total, detail)

            report(0.0, f"tuning {experiment}/{method}")
            out.append(tune_and_score(experiment, method, n_trials, study_seeds, sampler_seed, report))
            done += n_trials
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results, done = {}, 0
    # the largest budgets first, so that the last to finish is a short one
    order = sorted(range(len(work)), key=lambda k: -work[k][2] * EXPENSE.get(work[k][0], 1.0))
    with ProcessPoolExecutor(min(jobs, len(work)), mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(tune_and_score, *work[k]): k for k in order}
        progress(0.0, f"tuning {len(work)} methods in {min(jobs, len(work))} processes")
        for future in as_completed(futures):
            k = futures[future]
            results[k] = future.result()
            done += work[k][2]
            progress(done / total, f"tuned {work[k][0]}/{work[k][1]} ({len(results)} of {len(work)} methods)")
    return [results[k] for k in range(len(work))]


def _gain_text(value: float) -> str:
    """A gain to three significant digits without an exponent where it has four digits or fewer (1000, not 1e+03)."""
    return f"{value:.0f}" if 100 <= abs(value) < 10_000 else f"{value:.3g}"


def _methods(table) -> dict[str, list[str]]:
    """Experiment -> its methods, as they appear in the result's ``EXPERIMENT/METHOD/GAINS`` names."""
    out: dict[str, list[str]] = {}
    for name in table:
        experiment, method, _ = name.split("/")
        if method not in out.setdefault(experiment, []):
            out[experiment].append(method)
    return out


def _value(table, experiment, method, label):
    row = table[f"{experiment}/{method}/{label}"]
    return float(row["objective"][0, 0]), bool(row["feasible"][0, 0])


def _finding_text(value: float, feasible: bool) -> str:
    return "diverged" if _diverged(value) else f"{value:.4g}" + ("" if feasible else " (chatter limit broken)")


def _findings(table) -> list[str]:
    out = []
    for experiment, methods in _methods(table).items():
        observer, baseline = methods[0], methods[-1] if experiment != "adaptive" else "slotine-li"
        parts = []
        for label in ("thesis", "tuned"):
            (vo, fo), (vb, fb) = _value(table, experiment, observer, label), _value(table, experiment, baseline, label)
            parts.append(f"{label} gains: {observer} {_finding_text(vo, fo)} vs {baseline} {_finding_text(vb, fb)}")
        (vo, fo), (vb, fb) = _value(table, experiment, observer, "tuned"), _value(table, experiment, baseline, "tuned")
        if fo and fb:
            verdict = (f"the observer's advantage holds when both are tuned ({vb / vo:.1f}x)" if vo < vb
                       else f"the advantage does not hold when both are tuned (baseline {vo / vb:.1f}x better)")
        else:
            verdict = "no feasible tuned gains for one of the methods within the budget"
        out.append(f"{experiment}: " + "; ".join(parts) + f" — {verdict}.")
    return out


def _diverged(value: float) -> bool:
    """Whether an objective of the table is that of a run that diverged (undefined)."""
    return not np.isfinite(value)


def _objective_text(value: float, feasible: bool) -> str:
    return "diverged" if _diverged(value) else cell([value]) + ("" if feasible else " †")


def gains_table(table) -> Table:
    """Both gain sets of every method side by side: the objective and the worst chatter against the limit."""
    rows = []
    for experiment, methods in _methods(table).items():
        for method in methods:
            problem = get_problem(experiment, method)
            thesis, tuned = (_value(table, experiment, method, g) for g in ("thesis", "tuned"))
            chatter = [table[f"{experiment}/{method}/{g}"]["chatter_nm"][0] for g in ("thesis", "tuned")]
            rows.append((experiment, method, metric_label(problem.objective_metric), _objective_text(*thesis), _objective_text(*tuned),
                         cell(chatter[0]), cell(chatter[1]), cell(problem.chatter_limit)))
    return Table("Objective with the thesis's and with tuned gains (seed 0 first)",
                 ("experiment", "method", "objective", "thesis's gains", "tuned gains", "chatter, thesis's gains (N m)",
                  "chatter, tuned (N m)", "chatter limit (N m)"), tuple(rows),
                 "† the chatter limit is broken on some joint and seed; chatter is the worst over the seeds, per joint.")


def objectives_figure(result):
    """One panel per experiment: a bar per method and gain set (hatched where the chatter limit is broken).

    A gain set whose loop diverged has no objective and gets no bar: an x
    on the axis where its bar would stand, and the word "diverged".
    """
    from matplotlib.patches import Patch
    from matplotlib.ticker import LogFormatterSciNotation, NullFormatter

    colors = {"thesis": "tab:gray", "tuned": "tab:blue"}
    plan = _methods(result.metrics)
    rows = (len(plan) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3.75 * rows + 0.5), squeeze=False)
    for ax in axes.flat[len(plan):]:
        ax.set_visible(False)
    for ax, (experiment, methods) in zip(axes.flat, plan.items()):
        x = np.arange(len(methods))
        drawn = []
        for k, gains in enumerate(colors):
            for xi, method in zip(x + (k - 0.5) * 0.38, methods):
                value, ok = _value(result.metrics, experiment, method, gains)
                if _diverged(value):  # no bar: an x on the axis in the gain set's colour, and the word
                    ax.plot([xi], [0.0], "x", color=colors[gains], ms=10, mew=2.5, transform=ax.get_xaxis_transform(),
                            clip_on=False, zorder=4)
                    ax.text(xi, 0.05, "diverged", rotation=90, ha="center", va="bottom", fontsize=9,
                            color="0.15", transform=ax.get_xaxis_transform())
                    continue
                ax.bar(xi, value, 0.38, color=colors[gains], hatch=None if ok else "//", edgecolor="white" if ok else "black")
                drawn.append(value)
        ax.set_xticks(x, [m.replace("-", "-\n", 1) if len(m) > 12 else m for m in methods], fontsize=8)
        if drawn and max(drawn) > 20 * min(drawn):  # a log axis only where the bars span decades
            ax.set_yscale("log")
            ax.set_ylim(min(drawn) / 3, max(drawn) * 3)
            ax.yaxis.set_major_formatter(LogFormatterSciNotation())
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_ylabel(metric_label(get_problem(experiment, methods[0]).objective_metric))
        ax.set_title(experiment)
        ax.grid(True, axis="y", alpha=0.3)
    handles = [Patch(color=colors["thesis"], label="thesis's gains"), Patch(color=colors["tuned"], label="tuned gains"),
               Patch(facecolor="white", edgecolor="black", hatch="//", label="chatter limit broken")]
    fig.suptitle("Objective with the thesis's and with tuned gains (lower is better)", fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0.4 / fig.get_figheight(), 1, 1))
    return fig


#: This study, declared (:class:`rovo.studies.study.Study`); ``expected_s``: rough run time on one core: in processes the longest start first.
STUDY = Study(NAME, TITLE, run, parallel=True, expected_s=600)
