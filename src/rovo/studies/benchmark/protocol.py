r"""The benchmark's protocol: every registered estimator tuned with the same budget, then scored on another log.

For each arm, condition and rate (a *scenario*):

1. two logs are simulated (:func:`~rovo.studies.benchmark.simulation.bench_log`): a
   *tuning* log and a *test* log with another motion (other phases, targets
   and collision signs) and other noise, from the same robot (in the
   model-error condition both come from the same perturbed plant);
2. every estimator of :data:`rovo.observers.REGISTRY` that can run on a log
   (:func:`check_method`) is tuned by
   :func:`~rovo.tuning.estimators.tune_estimator` on the tuning log — the same
   number of trials and the same sampler seed for every method, the score the
   median over joints of the RMS error after 1 s, every estimator handed the
   *nominal* model;
3. the tuned estimator runs on the test log and is scored there
   (:func:`score`): per joint the RMS error after 1 s, the RMS error in each
   motion window (sines, moves, collision), and the lag
   (:func:`~rovo.studies.benchmark.metrics.lag`);
4. the thesis observer with the README's untuned gain (``Arm.observer_K``) is
   scored the same way, as one more row.

The per-update cost of every method is measured once per arm (:func:`plan_arm`),
on the streaming form (:func:`update_costs`) with the parameters of its
first tuning trial, as CPU time, in one process for every arm and beside the
plain difference's. A method whose update costs more than
``StudyConfig.max_cost_ratio`` times the difference's is left out of that arm
(the reason is reported): it would take the study's time budget alone. (A
ratio of CPU times, not a wall time, so that which methods run depends as
little as possible on the machine and its load.)

:class:`StudyConfig` holds every size of the study; :data:`FULL` is ``rovo run
estimators``, :data:`QUICK` the reduced version the tests run. A *task*
(:class:`Task`) is one arm at one rate in one condition, or one level of a
sweep; :func:`run_tasks` runs tasks in worker
processes or on a Dask cluster, after :func:`plan_arm` has decided in the
calling process which methods run on each arm.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rovo.studies.benchmark.arms import get_arm
from rovo.studies.benchmark.conditions import CONDITIONS, Condition, get_condition
from rovo.studies.benchmark.metrics import lag, rms_per_joint
from rovo.studies.benchmark.real import REAL_MODELS, RealCase, real_logs, real_model
from rovo.studies.benchmark.simulation import BenchLog, bench_log

__all__ = ["FULL", "QUICK", "BASELINE", "README_ROW", "MethodScore", "Scenario", "StudyConfig", "Task", "ArmPlan", "check_method",
           "first_trial", "makespan", "plan_arm", "plan_real", "real_scenarios", "plan_tasks", "projected_cpu", "run_task", "run_tasks", "score", "tune_and_score", "update_costs"]

#: The method every cost is divided by.
BASELINE = "difference"
#: Suffix of the row of the observer with the README's untuned gain.
README_ROW = "observer (README gain)"
#: Seconds at the start of every log left out of the scores.
WARMUP_S = 1.0


@dataclass(frozen=True)
class StudyConfig:
    """Every size of the benchmark.

    Attributes
    ----------
    arms, conditions, rates : tuple
        The scenarios: names of :data:`~rovo.studies.benchmark.arms.ARMS`, keys of
        :data:`~rovo.studies.benchmark.conditions.CONDITIONS`, rates (Hz).
    duration : float
        Length of every log (s).
    n_trials : int
        Optuna trials per method and scenario (the same for every method).
        Forty: from twenty to forty the methods with two parameters still
        gain up to 15 % on the test log (the disturbance observer on the
        UR5 with model error 3.30 -> 2.90 deg/s, Savitzky-Golay on the PUMA
        3.98 -> 3.47).
    sweep_arm, sweep_rate : str, float
        Where the two sweeps run (every level with ``sweep_trials``, so that a
        curve has one budget, even at the levels of the main conditions).
    noise_sweep_deg : tuple of float
        Noise levels σ (degrees) of the noise sweep (exact model).
    error_sweep : tuple of float
        Scales of the model error (:class:`~rovo.studies.benchmark.conditions.ModelError`) of the model-error sweep.
    sweep_trials : int
        Optuna trials per method and sweep level.
    max_cost_ratio : float
        Methods whose streaming update costs more than this many times the
        plain difference's on an arm are left out on it.
    cost_updates : int
        Updates timed per method for the cost (the best of three repeats).
    max_lag : float
        Largest lag searched (s).
    workers : int
        Worker processes (1: run in this process).
    real : tuple of RealCase
        The real logs of the real condition (:mod:`rovo.studies.benchmark.real`), ``n_trials`` each.
    offline : bool
        Also rank the offline smoothers (:mod:`rovo.studies.benchmark.offline`) on the PUMA's exact-model
        log and the second half of each real case.
    """

    arms: tuple[str, ...] = ("puma560-2dof", "ur5", "panda", "xarm7")
    conditions: tuple[str, ...] = tuple(CONDITIONS)
    rates: tuple[float, ...] = (250.0, 1000.0)
    duration: float = 5.0
    n_trials: int = 40
    sweep_arm: str = "puma560-2dof"
    sweep_rate: float = 250.0
    noise_sweep_deg: tuple[float, ...] = (0.01, 0.03, 0.0818, 0.1, 0.3)
    error_sweep: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5, 2.0)
    sweep_trials: int = 20
    max_cost_ratio: float = 50.0
    cost_updates: int = 300
    max_lag: float = 0.2
    workers: int = 2
    real: tuple[RealCase, ...] = (RealCase(),)
    offline: bool = True

    def __post_init__(self):
        for a in self.arms + (self.sweep_arm,):
            get_arm(a)
        for c in self.conditions:
            get_condition(c)
        if self.n_trials < 1 or self.sweep_trials < 1:
            raise ValueError("n_trials and sweep_trials must be >= 1")


#: ``rovo run estimators``: four arms, five conditions, two rates, 40 trials (20 a sweep level); sweeps on the PUMA at 250 Hz.
FULL = StudyConfig()
#: The reduced study of the tests: the PUMA at 250 Hz, exact model and model error, 4 s logs, 12 trials, two levels per sweep.
QUICK = StudyConfig(arms=("puma560-2dof",), conditions=("exact", "model-error"), rates=(250.0,), duration=4.0,
                    n_trials=12, noise_sweep_deg=(0.03, 0.3), error_sweep=(0.0, 2.0), sweep_trials=3, workers=1,
                    real=(), offline=False)


@dataclass
class MethodScore:
    """One row of a scenario: a method's parameters and its scores (rad/s, s)."""

    method: str
    keywords: dict
    tuning_score: float
    rms: np.ndarray
    lag: np.ndarray
    windows: dict
    n_trials: int
    seconds: float
    cpu_seconds: float = math.nan
    error: str | None = None

    @property
    def median_rms(self) -> float:
        return float(np.median(self.rms))


@dataclass
class Scenario:
    """The rows of one arm, condition and rate (or sweep level), and the methods left out with their reasons."""

    kind: str  # "main", "noise-sweep" or "error-sweep"
    arm: str
    condition: str
    rate: float
    level: float | None
    rows: dict = field(default_factory=dict)
    skipped: dict = field(default_factory=dict)
    saturated: float = 0.0


@dataclass(frozen=True)
class Task:
    """Work for one process: an arm at a rate (``kind="main"``), one level of a sweep, or a real log (``kind="real"``)."""

    kind: str
    arm: str
    rate: float
    config: StudyConfig
    seed: int
    plan: "ArmPlan"
    level: float | None = None
    case: RealCase | None = None
    condition: str | None = None  # a main task's one condition (None: every condition of the study)

    @property
    def scenarios(self) -> int:
        """How many scenarios the task tunes every method for."""
        main = len(self.config.conditions) if self.condition is None else 1
        return {"main": main, "real": len(REAL_MODELS)}.get(self.kind, 1)

    @property
    def trials(self) -> int:
        """Trials per method and scenario."""
        return self.config.sweep_trials if self.kind.endswith("sweep") else self.config.n_trials

    @property
    def weight(self) -> float:
        """A relative cost, to start the largest tasks first: samples times trials times the methods' update costs."""
        trials = self.trials * self.scenarios
        per_sample = sum(self.plan.costs.get(m, 0.0) for m in self.plan.methods)
        return self.rate * trials * per_sample


def _seeds(seed: int) -> tuple[int, int]:
    """Seeds of the tuning and the test log of a study seed."""
    return 10 * int(seed) + 1, 10 * int(seed) + 2


def score(bench: BenchLog, v_hat: np.ndarray, max_lag: float = 0.2) -> tuple[np.ndarray, np.ndarray, dict]:
    """RMS error per joint after the warm-up, lag per joint (s), and RMS per joint in each motion window."""
    t = bench.t_true
    keep = t >= t[0] + WARMUP_S
    rms = rms_per_joint(v_hat, bench.v_true, keep)
    delay = lag(t[keep], v_hat[keep], bench.v_true[keep], max_lag=max_lag)
    windows = {name: rms_per_joint(v_hat, bench.v_true, bench.motion.window(t, name)) for name in bench.motion.segments}
    return rms, delay, windows


def first_trial(name: str, model, log) -> dict:
    """The keywords of the first trial of :func:`~rovo.tuning.estimators.tune_estimator` on ``log``.

    Every parameter's typical value, clipped into its search range (explicit
    gains capped below their stability limit at the log's shortest interval).
    """
    from rovo.observers import get
    from rovo.tuning.estimators import search_space

    spec = get(name)
    typical = {p.name: p.typical for p in spec.parameters}
    dims = search_space(name, model if spec.needs_model else None, log.n_dof, float(np.min(np.diff(log.t))))
    return {**typical, **{d.keyword: min(max(typical[d.keyword], d.low), d.high) for d in dims}}


def check_method(name: str, model, bench: BenchLog, rows: int = 40) -> str | None:
    """``None`` if the registered estimator ``name`` runs on the first ``rows`` of the log (:func:`first_trial`), else why not."""
    from rovo.logs.log import Log
    from rovo.observers import get
    from rovo.observers.whole_log import estimate_velocities

    spec = get(name)
    log = bench.log
    head = Log(log.t[:rows], log.q[:rows], log.tau[:rows])
    try:
        estimate_velocities(model if spec.needs_model else None, head, name, **first_trial(name, model, log))
    except Exception as exc:  # a method that cannot run here is reported, not fatal to the study
        return f"{type(exc).__name__}: {exc}"
    return None


def update_costs(methods, model, bench: BenchLog, n_updates: int = 200, repeats: int = 3) -> dict[str, float]:
    """Per-update cost (µs) of each method's streaming form on ``bench``'s rows (:func:`first_trial`); best of ``repeats``.

    The process's CPU time is measured, not the wall time, so that other
    processes on the machine do not enter it.
    """
    from rovo.observers import get

    log = bench.log
    n = min(n_updates, log.t.size - 1)
    dts = np.diff(log.t[: n + 1]).tolist()
    best = {m: math.inf for m in methods}
    for _ in range(repeats):
        for m in methods:
            spec = get(m)
            est = spec.stream(model if spec.needs_model else None, dt=dts[0], n_dof=log.n_dof, **first_trial(m, model, log))
            est.reset(log.q[0])
            q, tau = log.q, log.tau
            try:
                start = time.process_time()
                for i in range(1, n + 1):
                    est.update(q[i], tau[i - 1], dt=dts[i - 1])
                best[m] = min(best[m], (time.process_time() - start) / n * 1e6)
            except (ValueError, FloatingPointError):
                best[m] = math.nan
    return best


def tune_and_score(name: str, model, tune: BenchLog, test: BenchLog, n_trials: int, seed: int,
                   max_lag: float = 0.2) -> MethodScore:
    """Tune ``name`` on ``tune``'s truth (``model`` for the model-based methods), then score it on ``test`` (steps 2-3)."""
    from rovo.observers import get
    from rovo.observers.whole_log import estimate_velocities
    from rovo.tuning.estimators import FAILED_SCORE, tune_estimator

    spec = get(name)
    m = model if spec.needs_model else None
    start, cpu = time.perf_counter(), time.process_time()
    tuned = tune_estimator(name, m, [tune.pair], n_trials=n_trials, seed=seed)
    n = test.log.n_dof
    nan = np.full(n, np.nan)
    if tuned.score >= FAILED_SCORE:
        return MethodScore(name, tuned.keywords, math.nan, nan, nan, {}, tuned.n_trials, time.perf_counter() - start,
                           time.process_time() - cpu, "no trial ran on the tuning log")
    try:
        v_hat = estimate_velocities(m, test.log, name, **tuned.keywords)
    except (ValueError, FloatingPointError) as exc:
        return MethodScore(name, tuned.keywords, tuned.score, nan, nan, {}, tuned.n_trials, time.perf_counter() - start,
                           time.process_time() - cpu, f"failed on the test log: {exc}")
    rms, delay, windows = score(test, v_hat, max_lag)
    return MethodScore(name, tuned.keywords, tuned.score, rms, delay, windows, tuned.n_trials,
                       time.perf_counter() - start, time.process_time() - cpu)


def _readme_row(arm, model, tune: BenchLog, test: BenchLog, max_lag: float) -> MethodScore:
    from rovo.observers.whole_log import estimate_velocities
    from rovo.tuning.estimators import median_joint_rms

    keywords = {"K": arm.observer_K}
    start, cpu = time.perf_counter(), time.process_time()
    tuning_score = median_joint_rms(estimate_velocities(model, tune.log, "observer", **keywords), tune.v_true, tune.t_true)
    v_hat = estimate_velocities(model, test.log, "observer", **keywords)
    rms, delay, windows = score(test, v_hat, max_lag)
    return MethodScore(README_ROW, keywords, tuning_score, rms, delay, windows, 0, time.perf_counter() - start,
                       time.process_time() - cpu)


def _scenario(kind: str, arm_name: str, condition: Condition, key: str, rate: float, level, cfg: StudyConfig,
              seed: int, n_trials: int, methods: list[str]) -> Scenario:
    arm = get_arm(arm_name)
    model = arm.model()
    tune_seed, test_seed = _seeds(seed)
    logs = [bench_log(arm_name, condition, rate, s, duration=cfg.duration, plant_seed=seed) for s in (tune_seed, test_seed)]
    out = Scenario(kind, arm_name, key, rate, level, saturated=max(b.saturated for b in logs))
    for name in methods:
        out.rows[name] = tune_and_score(name, model, logs[0], logs[1], n_trials, seed, cfg.max_lag)
    from rovo.observers import REGISTRY

    if "observer" in REGISTRY and "observer" in methods:
        out.rows[README_ROW] = _readme_row(arm, model, logs[0], logs[1], cfg.max_lag)
    return out


@dataclass(frozen=True)
class ArmPlan:
    """Which registered methods run on an arm, why the others do not, and every method's per-update cost (µs)."""

    arm: str
    methods: tuple[str, ...]
    skipped: dict
    costs: dict


def plan_arm(arm_name: str, cfg: StudyConfig, seed: int) -> ArmPlan:
    """Check every registered method on the arm and time its update (module docstring).

    On the exact-model test log at the highest rate of the study; done once
    per arm, in one process, so that the decision holds for all the arm's
    scenarios and the costs of all arms are comparable.
    """
    bench = bench_log(arm_name, CONDITIONS["exact"], max(cfg.rates + (cfg.sweep_rate,)), _seeds(seed)[1],
                      duration=cfg.duration, plant_seed=seed)
    return _plan(arm_name, get_arm(arm_name).model(), bench, cfg)


def real_scenarios(case: RealCase, methods, n_trials: int, seed: int, max_lag: float) -> list:
    """One :class:`Scenario` per model of :data:`~rovo.studies.benchmark.real.REAL_MODELS` (:mod:`rovo.studies.benchmark.real`).

    Every method tuned on the case's first half against its reference and
    scored on the second (:func:`tune_and_score`); the model-free methods do
    not use the model, so their rows are computed once and stand in every
    scenario, and each scenario ranks every method. A method that cannot run
    on a model (the adaptive observer on one without unknown parameters) is
    left out of that scenario with the reason.
    """
    from rovo.observers import get

    tune, test = real_logs(case)
    out, free = [], {}
    for which in REAL_MODELS:
        model = real_model(case.dataset, which)
        sc = Scenario("real", case.dataset, f"real-{which}", case.rate, None)
        for name in methods:
            if not get(name).needs_model and name in free:
                sc.rows[name] = free[name]
                continue
            reason = check_method(name, model, tune)
            if reason is not None:  # e.g. the adaptive observer on a model without unknown parameters
                sc.skipped[name] = reason
                continue
            sc.rows[name] = tune_and_score(name, model, tune, test, n_trials, seed, max_lag)
            if not get(name).needs_model:
                free[name] = sc.rows[name]
        out.append(sc)
    return out


def plan_real(case: RealCase, cfg: StudyConfig) -> ArmPlan:
    """:func:`plan_arm` for a real log: the methods checked and timed on its tuning half with the nominal model."""
    return _plan(case.dataset, real_model(case.dataset, "nominal"), real_logs(case)[0], cfg)


def _plan(arm_name: str, model, bench: BenchLog, cfg: StudyConfig) -> ArmPlan:
    from rovo.observers import REGISTRY

    skipped, methods = {}, []
    for name in REGISTRY:
        reason = check_method(name, model, bench)
        if reason is None:
            methods.append(name)
        else:
            skipped[name] = reason
    extra = [BASELINE] if BASELINE in REGISTRY and BASELINE not in methods else []
    costs = update_costs(methods + extra, model, bench, cfg.cost_updates)
    base = costs.get(BASELINE, math.nan)
    for name in list(methods):
        ratio = costs[name] / base
        if ratio > cfg.max_cost_ratio:
            skipped[name] = (f"its update costs {costs[name]:.0f} µs on this arm, {ratio:.0f}x the plain difference's, "
                             f"above the study's cap of {cfg.max_cost_ratio:g}x (StudyConfig.max_cost_ratio)")
            methods.remove(name)
    return ArmPlan(arm_name, tuple(methods), skipped, costs)


def run_task(task: Task) -> tuple[list[Scenario], float]:
    """Run one task; returns its scenarios and its CPU time (s)."""
    cpu = time.process_time()
    cfg, seed, methods = task.config, task.seed, list(task.plan.methods)
    scenarios = []
    if task.kind == "real":
        scenarios = real_scenarios(task.case, methods, cfg.n_trials, seed, cfg.max_lag)
    elif task.kind == "main":
        for key in cfg.conditions if task.condition is None else (task.condition,):
            scenarios.append(_scenario("main", task.arm, CONDITIONS[key], key, task.rate, None, cfg, seed, cfg.n_trials,
                                       methods))
    else:
        if task.kind == "noise-sweep":
            cond = Condition(f"sigma={task.level:g}", f"σ = {task.level:g}°", sigma_deg=task.level)
        else:
            base = CONDITIONS["model-error"].model_error
            cond = Condition(f"scale={task.level:g}", f"model error ×{task.level:g}", model_error=base.scaled(task.level))
        scenarios.append(_scenario(task.kind, task.arm, cond, cond.key, task.rate, task.level, cfg, seed,
                                   cfg.sweep_trials, methods))
    for sc in scenarios:
        sc.skipped = {**task.plan.skipped, **sc.skipped}
    return scenarios, time.process_time() - cpu


def plan_tasks(cfg: StudyConfig, seed: int, plans: dict) -> list[Task]:
    """Every task of the study, largest first; ``plans`` maps each arm to its :class:`ArmPlan`.

    A main task is one arm, rate and condition: the largest indivisible piece
    of the study (an arm at 1 kHz with every condition was a quarter of the
    full study's CPU time, longer than the whole study can take on many cores).
    """
    tasks = [Task("main", a, r, cfg, seed, plans[a], condition=c) for a in cfg.arms for r in cfg.rates
             for c in cfg.conditions]
    tasks += [Task("noise-sweep", cfg.sweep_arm, cfg.sweep_rate, cfg, seed, plans[cfg.sweep_arm], float(x))
              for x in cfg.noise_sweep_deg]
    tasks += [Task("error-sweep", cfg.sweep_arm, cfg.sweep_rate, cfg, seed, plans[cfg.sweep_arm], float(x))
              for x in cfg.error_sweep]
    tasks += [Task("real", c.dataset, c.rate, cfg, seed, plans[c.key], case=c) for c in cfg.real]
    return sorted(tasks, key=lambda t: -t.weight)


def run_tasks(tasks: list[Task], workers: int, progress=None,
              scheduler: str | None = None) -> list[tuple[Task, list[Scenario], float]]:
    """Run ``tasks`` in ``workers`` local processes (here if 1) or on the Dask cluster at ``scheduler``.

    ``progress(task)`` after each; results in task order, the same wherever
    the tasks ran (each is seeded; :func:`rovo._util.pool.run_all`).
    """
    from rovo._util.pool import run_all

    def done(index, _outcome):
        if progress:
            progress(tasks[index])

    outcomes = run_all(run_task, tasks, jobs=max(1, int(workers)), scheduler=scheduler, done=done, capture=False)
    return [(task, *outcome.value) for task, outcome in zip(tasks, outcomes)]


#: CPU time per simulated sample of a log (s): MuJoCo's steps and the controller's inverse dynamics.
SIMULATION_S = 150e-6
#: CPU time an offline estimate spends per sample besides the streaming update (s): the loop and its checks.
LOOP_S = 5e-6


def projected_cpu(tasks) -> float:
    """CPU seconds the tasks should take, from the measured update costs of their arms' methods.

    Per method and log sample one update (its measured cost plus
    :data:`LOOP_S`), for every trial plus the test log; plus the simulation
    of the tuning and test logs (:data:`SIMULATION_S` per sample). A plan for
    the budget: with the full study every microsecond of per-update cost of
    one method costs about 5.4 s of CPU time (5.4 million updates at 40 trials).
    """
    total = 0.0
    for task in tasks:
        cfg = task.config
        n = int(round(cfg.duration * task.rate)) + 1
        per_sample = sum(task.plan.costs.get(m, 0.0) * 1e-6 + LOOP_S for m in task.plan.methods)
        total += task.scenarios * n * ((task.trials + 1) * per_sample + 2 * SIMULATION_S)
    return total


def makespan(seconds, workers: int) -> float:
    """Wall time of tasks of these CPU times on ``workers`` free cores, largest first to the least loaded (s)."""
    loads = [0.0] * max(1, int(workers))
    for s in sorted(seconds, reverse=True):
        loads[loads.index(min(loads))] += s
    return max(loads)
