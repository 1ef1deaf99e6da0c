"""``rovo tune``: a method's gains tuned under the chatter limit."""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path

import typer

from rovo._util import strict_json
from rovo._util.atomic import atomic_directory, check_not_input
from rovo.cli.common import (app, console, fail, in_option_terms, ascii_int, writes_output, non_negative, Quiet)


TUNE_OPTIONS = {"method": "--method", "n_trials": "--n-trials", "seeds": "--seeds"}


@app.command()
@writes_output("out", folder=True)
def tune(
    experiment: str = typer.Argument(..., help="tracking | pd-step | adaptive | force."),
    method: str = typer.Option(..., "--method", help="Method of the experiment whose gains are tuned."),
    n_trials: int = typer.Option(30, "--n-trials", parser=ascii_int, help="Trials this worker adds to the study."),
    seeds: int = typer.Option(4, "--seeds", parser=ascii_int, help="Noise seeds 0..S-1 every trial is averaged over."),
    storage: str = typer.Option(None, "--storage", help="Optuna storage URL (default: SQLite in the run folder)."),
    study: str = typer.Option(None, "--study", help="Study name (default EXPERIMENT-METHOD); workers sharing it cooperate."),
    out: Path = typer.Option(None, "--out", help="Run folder (default runs/tune-EXPERIMENT-METHOD-TIME)."),
    sampler_seed: int = typer.Option(None, "--sampler-seed", parser=ascii_int, help="TPE seed (default random, as parallel workers need)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON only."),
    quiet: Quiet = False,
) -> None:
    """Tune a method's gains under the torque-chatter limit (Optuna, one batched run of all seeds per trial)."""
    from rovo.studies import get_problem
    from rovo._util.progress import Progress, choose_mode
    from rovo.tuning import tune as run_study
    from rovo.tuning.report import write_tuning
    from rovo.tuning.storage import check_storage

    try:
        problem = get_problem(experiment, method)
    except ValueError as exc:
        fail(in_option_terms(str(exc), TUNE_OPTIONS))
    if n_trials < 1 or seeds < 1:
        fail(f"--n-trials and --seeds must be >= 1, got {n_trials} and {seeds}")
    non_negative(sampler_seed, "--sampler-seed")
    try:
        database = check_storage(storage)
    except ValueError as exc:
        fail(str(exc))
    folder = out or Path("runs") / f"tune-{experiment}-{method}-{time.strftime('%Y%m%d-%H%M%S')}"
    check_not_input(folder, [database], directory=True)  # the folder is replaced when the study ends
    trials_done = []

    def trial_done(study, trial, report):
        trials_done.append(trial.number)
        last = "—" if trial.value is None else f"{trial.value:.4g}"
        report(len(trials_done) / n_trials, f"trial {len(trials_done)} of {n_trials}, last objective {last}")

    with atomic_directory(folder) as build:
        if storage is None and (folder / "tune.db").is_file():  # a tuning folder given again: continue its study
            shutil.copy2(folder / "tune.db", build / "tune.db")
        with Progress(choose_mode(quiet)) as progress, progress.task(f"tuning {experiment}/{method}") as report:
            try:
                result = run_study(problem, n_trials=n_trials, seeds=range(seeds),
                                   storage=storage or f"sqlite:///{(build / 'tune.db').resolve()}",
                                   study_name=study or f"{experiment}-{method}", sampler_seed=sampler_seed,
                                   callback=lambda s, t: trial_done(s, t, report))
            except ValueError as exc:
                fail(in_option_terms(str(exc), TUNE_OPTIONS))
        write_tuning(result, problem, build)
    if as_json:
        sys.stdout.write(strict_json.dumps(result.to_json()) + "\n")
        return
    console.print(f"best {problem.objective_metric} = {result.best_value:.4g} (feasible: {result.feasible}) "
                  f"after {result.n_trials} trials; chatter {', '.join(f'{c:.2f}' for c in result.chatter_nm)} N m "
                  f"(limit {', '.join(f'{c:.2f}' for c in problem.chatter_limit)})", highlight=False)
    for gain, values in result.best_gains.items():
        console.print(f"  {gain} = {', '.join(f'{v:.4g}' for v in values)}  (thesis {', '.join(f'{v:g}' for v in problem.thesis_gains[gain])})", highlight=False)
    console.print(f"results: {folder}", highlight=False)
