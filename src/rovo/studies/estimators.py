"""The estimator benchmark: every registered velocity estimator, tuned alike, on exact and wrong models (beyond the thesis)

Which velocity estimator should one use on a given arm, at a given rate, when
the model is exact or not, when the encoder quantises, when the log has gaps?
Every estimator of ``rovo.observers.REGISTRY`` — whatever is registered when
the study runs — gets the same treatment (``rovo.studies.benchmark.protocol``): it is
tuned by Optuna (TPE, the same number of trials and the same sampler seed for
every method) on a tuning log, then scored on a test log of another motion
with other noise, against the plant's true velocity. Estimators are handed
the nominal model, logged torques and measured positions only.

Arms (``rovo.studies.benchmark.arms``): the thesis's PUMA 2-DOF, the UR5, the Panda
and the stiff light-wrist xArm7, all simulated by MuJoCo from their URDFs
(the PUMA's estimators use the analytic model, equal to its URDF to 1e-9).
Motions (``rovo.studies.benchmark.motions``): each log holds smooth sums of sines,
then quintic point-to-point moves with rests, and during the first rest an
unmodelled external torque step (a collision). Torques come from computed
torque on the nominal model with a filtered-difference velocity of the
measured positions, so they carry the feedback's noise. Conditions
(``rovo.studies.benchmark.conditions``), each at 250 Hz and 1 kHz: the exact model
with σ = 0.0818° noise; 12- and 16-bit encoder quantisation instead of
noise; model error (masses ±20 %, centres of mass ±1 cm, inertias ±30 %,
dry friction of 3 % of the torque limits, logged torque offset ±1 % and
noise 0.5 % of the limits); logging artefacts (timestamp jitter, 6 %
repeated samples, 7 % gaps of 2–3 ticks).

Scores: per joint the RMS error after 1 s (``rms_deg_s``; medians over joints
in the tables, ratio to the best method of the scenario), the RMS error in
each motion window, the lag (the cross-correlation delay of the estimate
behind the truth, ``lag_ms``), and the per-update cost of the streaming form
(``cost_us``, ``cost_ratio`` to the plain difference's, measured in the
process that ran the arm). The observer with the README's untuned gain
(K = 20 1/s on the PUMA, 10 1/s on URDF arms) is one more row. Sweeps of
the noise level and of the model-error scale run on the PUMA at 250 Hz with
fewer trials. Tuned values are upper bounds on what the budget buys: a
method with more parameters gets the same trials for a larger space.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Sequence

import numpy as np

from rovo.studies.benchmark.protocol import FULL, QUICK, README_ROW, StudyConfig, makespan, plan_arm, plan_real, plan_tasks, projected_cpu, run_tasks
from rovo.studies.benchmark.tables import DEG, arm_tables, cost_table, geometric_mean, method_order, rate_label, ratios, real_findings, real_table, summary_table, window_table
from rovo._util.progress import ProgressCallback, silent
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.study import Study

NAME = "estimators"
TITLE = "Estimator benchmark: every registered estimator tuned alike, on exact and wrong models"
#: Wall-time budget of the full study (s); a larger projection is warned about before the run.
BUDGET_S = 30 * 60.0


def _key(kind: str, arm: str, cond: str, rate: float, row: str) -> str:
    return f"{arm}/{cond}/{rate:g}Hz/{row}" if kind == "main" else f"{kind}/{arm}/{rate:g}Hz/{cond}/{row}"


def _metrics(kind, sc, costs) -> dict:

    out = {}
    ra = ratios(sc)
    for name, row in sc.rows.items():
        base = "observer" if name == README_ROW else name
        cost = costs.get(base, math.nan)
        diff = costs.get("difference", math.nan)
        table = {
            "rms_deg_s": row.rms[None] * DEG,
            "lag_ms": row.lag[None] * 1e3,
            "median_rms_deg_s": np.array([[row.median_rms * DEG]]),
            "ratio_to_best": np.array([[ra[name]]]),
            "tuning_rms_deg_s": np.array([[row.tuning_score * DEG]]),
            "tuning_s": np.array([[row.seconds]]),
            "tuning_cpu_s": np.array([[row.cpu_seconds]]),
        }
        for w, values in row.windows.items():
            table[f"rms_{w}_deg_s"] = np.asarray(values)[None] * DEG
        if kind == "main":
            table["cost_us"] = np.array([[cost]])
            table["cost_ratio"] = np.array([[cost / diff if diff > 0 else math.nan]])
        out[_key(kind, sc.arm, sc.condition, sc.rate, name)] = table
    return out


#: ``rovo run all`` leaves it out: alone it takes several times the main job's budget (``rovo run estimators``).


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent,
        config: StudyConfig | None = None, warn=None, jobs: int | None = None,
        scheduler: str | None = None) -> ExperimentResult:
    """Run the benchmark of ``config`` (default the full study, or :data:`QUICK` with ``quick``); ``seeds[0]`` seeds the logs, the plant and the sampler.

    ``progress(fraction, detail)`` is told after each task; ``warn(text)``
    with the methods left out and why (default: printed to stderr). The
    tuning tasks run in ``jobs`` local processes (default
    ``config.workers``) or on the Dask cluster whose scheduler is at
    ``scheduler``; the scores do not depend on where they ran.
    """
    config = config or (QUICK if quick else FULL)
    if jobs is not None:
        config = dataclasses.replace(config, workers=int(jobs))
    warn = warn or (lambda text: print(text, file=sys.stderr))
    seed = int(seeds[0])
    start = time.perf_counter()
    cpu = time.process_time()
    arms = list(dict.fromkeys(config.arms + (config.sweep_arm,)))
    plans = {arm: plan_arm(arm, config, seed) for arm in arms}
    plans.update({case.key: plan_real(case, config) for case in config.real})
    planning = time.process_time() - cpu
    for plan in plans.values():
        for m, why in plan.skipped.items():
            warn(f"estimators: {m} not run on {plan.arm}: {why}")
    tasks = plan_tasks(config, seed, plans)
    projected = projected_cpu(tasks)
    if makespan([projected / max(1, len(tasks))] * len(tasks), config.workers) > BUDGET_S:
        warn(f"estimators: the study should take about {projected:.0f} s of CPU time, more than {BUDGET_S / 60:.0f} "
             f"minutes on {config.workers} core(s): fewer trials (StudyConfig.n_trials) or a lower cost cap "
             "(max_cost_ratio) would keep it in budget")
    finished = []

    def task_done(task):
        finished.append(task)
        progress(len(finished) / len(tasks), f"{len(finished)} of {len(tasks)} tuning tasks")

    done = run_tasks(tasks, config.workers, task_done, scheduler=scheduler)
    elapsed = time.perf_counter() - start

    main, sweeps, real = _collect(done)
    costs = {arm: plan.costs for arm, plan in plans.items() if arm in config.arms}
    metrics = {}
    for sc in main.values():
        metrics.update(_metrics("main", sc, costs.get(sc.arm, {})))
    for kind, scenarios in (*sweeps.items(), ("real", real)):
        for sc in scenarios.values():
            metrics.update(_metrics(kind, sc, {}))

    result = ExperimentResult(NAME, TITLE, [seed], {}, metrics)
    result.notes = __doc__.split("\n\n", 1)[1]
    result.findings += [f"Not run: {m} on {plan.arm}: {why}." for plan in plans.values() for m, why in plan.skipped.items()]
    planned = {(plan.arm, m) for plan in plans.values() for m in plan.skipped}
    result.findings += [f"Not run: {m} on {sc.arm} ({sc.condition}): {why}." for sc in real.values()
                        for m, why in sc.skipped.items() if (sc.arm, m) not in planned]
    result.findings += _findings(config, main, sweeps, done, elapsed, planning, projected, scheduler) + real_findings(real)
    result.tables = [summary_table(main, config.conditions, costs), window_table(main), cost_table(costs)]
    result.tables += [real_table(real)] if real else []
    result.tables += [_offline(config)] if config.offline else []
    result.tables += arm_tables(main, config.arms, config.conditions, config.rates)
    result.figures = _figures(config, main, sweeps)
    return result


def _offline(config):
    """The offline section: the smoothers on the PUMA's exact-model log and on each real case's second half."""
    from rovo.studies.benchmark.offline import offline_section, real_case, simulated_case

    return offline_section([simulated_case()] + [real_case(c) for c in config.real])


def _collect(done) -> tuple[dict, dict, dict]:
    """The scenarios of the finished tasks: main ``{(arm, condition, rate): sc}``, sweeps ``{kind: {level: sc}}``, real."""
    main, sweeps, real = {}, {"noise-sweep": {}, "error-sweep": {}}, {}
    for _, scenarios, _ in done:
        for sc in scenarios:
            if sc.kind == "main":
                main[(sc.arm, sc.condition, sc.rate)] = sc
            elif sc.kind == "real":
                real[(sc.arm, sc.condition, sc.rate)] = sc
            else:
                sweeps[sc.kind][sc.level] = sc
    return main, sweeps, real


def _findings(cfg, main, sweeps, done, elapsed, planning, projected, scheduler=None) -> list[str]:

    out = []
    for cond in cfg.conditions:
        per = [ratios(sc) for k, sc in main.items() if k[1] == cond]
        names = method_order(sc for k, sc in main.items() if k[1] == cond)
        gm = {n: geometric_mean(r.get(n, math.nan) for r in per) for n in names}
        ranked = sorted((n for n in gm if np.isfinite(gm[n])), key=gm.get)
        if ranked:
            out.append(f"{cond}: best on average {ranked[0]} (geometric-mean ratio to the best {gm[ranked[0]]:.2f})"
                       + (f", then {ranked[1]} ({gm[ranked[1]]:.2f})" if len(ranked) > 1 else "")
                       + (f"; last {ranked[-1]} ({gm[ranked[-1]]:.2f})." if len(ranked) > 2 else "."))
    pairs = [(sc.rows["observer"], sc.rows[README_ROW]) for sc in main.values() if "observer" in sc.rows and README_ROW in sc.rows]
    if pairs:
        tune_better = sum(a.tuning_score <= b.tuning_score for a, b in pairs)
        test_better = sum(a.median_rms <= b.median_rms for a, b in pairs)
        out.append(f"Tuned observer against the README gain: better on the tuning log in {tune_better} of {len(pairs)} "
                   f"scenarios, on the test log in {test_better}.")
    model_based = {n for sc in main.values() for n in sc.rows if n in _model_based()}
    model_free = {n for sc in main.values() for n in sc.rows if n not in model_based and n != README_ROW}
    for cond in ("exact",):
        wins = [(k, sc) for k, sc in main.items() if k[1] == cond]
        if wins and model_based and model_free:
            beat = sum(min(sc.rows[n].median_rms for n in model_based if n in sc.rows)
                       < min(sc.rows[n].median_rms for n in model_free if n in sc.rows) for _, sc in wins)
            out.append(f"{cond}: the best model-based estimator beats the best model-free one in {beat} of {len(wins)} scenarios.")
    for window in ("sines", "moves", "collision"):
        per = [ratios(sc, window) for sc in main.values()]
        names = method_order(main.values())
        gm = {n: geometric_mean(r.get(n, math.nan) for r in per) for n in names}
        ranked = sorted((n for n in gm if np.isfinite(gm[n])), key=gm.get)
        if ranked:
            out.append(f"Window '{window}': best on average {ranked[0]} ({gm[ranked[0]]:.2f})"
                       + (f", then {ranked[1]} ({gm[ranked[1]]:.2f})." if len(ranked) > 1 else "."))
    for kind, label in (("noise-sweep", "σ"), ("error-sweep", "model-error scale")):
        levels = sweeps[kind]
        if levels:
            bests = []
            for x in sorted(levels):
                r = levels[x].rows
                finite = {n: row.median_rms for n, row in r.items() if np.isfinite(row.median_rms)}
                if finite:
                    bests.append(f"{x:g}: {min(finite, key=finite.get)}")
            out.append(f"{kind} ({cfg.sweep_arm}, {rate_label(cfg.sweep_rate)}), best per {label}: " + "; ".join(bests) + ".")
    seconds = {}
    for _, scenarios, _ in done:
        for sc in scenarios:
            for n, row in sc.rows.items():
                seconds[n] = seconds.get(n, 0.0) + row.cpu_seconds
    cpu = [c for *_, c in done]
    where = f"on the Dask cluster at {scheduler}" if scheduler else f"with {cfg.workers} worker process(es)"
    out.append(f"Wall time {elapsed:.0f} s {where}; CPU time of the {len(cpu)} tasks "
               f"{sum(cpu):.0f} s, which on {cfg.workers} free core(s) is a wall time of about "
               f"{makespan(cpu, cfg.workers) + planning:.0f} s (with the {planning:.0f} s of checking and timing the "
               "methods first). CPU time of tuning and scoring per method (summed over scenarios): "
               + ", ".join(f"{n} {s:.0f} s" for n, s in sorted(seconds.items(), key=lambda x: -x[1])) + "; "
               f"the rest ({max(0.0, sum(cpu) - sum(seconds.values())):.0f} s) simulates the logs. Projected before the run from "
               f"the update costs: {projected:.0f} s of CPU time.")
    return out


def _model_based() -> set[str]:
    from rovo.observers import REGISTRY

    return {n for n, spec in REGISTRY.items() if spec.needs_model}


def _figures(cfg, main, sweeps):
    from rovo.studies.benchmark import figures

    specs = []
    if sweeps["noise-sweep"]:
        specs.append(FigureSpec("noise_sweep.png", f"Error against the position-noise level ({cfg.sweep_arm}, "
                                f"{rate_label(cfg.sweep_rate)}, exact model, every method tuned at each level)",
                                lambda r: figures.sweep_figure(sweeps["noise-sweep"], xlabel="position noise σ (deg)",
                                                               title=f"{cfg.sweep_arm}, {rate_label(cfg.sweep_rate)}: tuned error against noise", log_x=True)))
    if sweeps["error-sweep"]:
        specs.append(FigureSpec("model_error_sweep.png", f"Error against the size of the model error ({cfg.sweep_arm}, "
                                f"{rate_label(cfg.sweep_rate)}; 1 = the model-error condition; every method tuned at each level)",
                                lambda r: figures.sweep_figure(sweeps["error-sweep"], xlabel="model-error scale",
                                                               title=f"{cfg.sweep_arm}, {rate_label(cfg.sweep_rate)}: tuned error against model error", log_x=False)))
    if any(k[1] == "exact" for k in main):
        specs.append(FigureSpec("pareto.png", "Noise (median-joint RMS error) against lag, exact model, per arm and rate; "
                                "dotted: the Pareto front", lambda r: figures.pareto_figure(main, cfg.arms, cfg.rates)))
    if main:
        specs.append(FigureSpec("ratios.png", "Every method's ratio to the best, every scenario",
                                lambda r: figures.ratio_figure(main, cfg.arms, cfg.conditions, cfg.rates)))
    return specs


#: This study, declared (:class:`rovo.studies.study.Study`); ``expected_s``: rough run time on two cores: in processes the longest start first.
STUDY = Study(NAME, TITLE, run, in_all=False, parallel=True, schedulable=True, expected_s=1200)
