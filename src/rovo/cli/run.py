"""``rovo list`` and ``rovo run``: the studies, and a run folder of one or all of them."""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import typer
from rich import box
from rich.table import Table

from rovo._util import strict_json
from rovo._util.atomic import atomic_directory
from rovo.cli.common import (app, console, fail, ascii_int, writes_output, non_negative, parse_seeds, _rich_table, Quiet)


@app.command("list")
def list_experiments() -> None:
    """List the experiments."""
    from rovo import studies as experiments

    table = Table(box=box.SIMPLE_HEAD)
    table.add_column("experiment", style="bold", no_wrap=True)
    table.add_column("what it runs")
    for study in experiments.STUDIES:
        table.add_row(study.name, study.title + ("" if study.in_all else " (not in 'all': run it by name)"))
    console.print(table, highlight=False)


def _print_result(result) -> None:
    from rovo.studies.tables import tables_of

    console.print(f"[bold]{result.title}[/bold]", highlight=False)
    for t in tables_of(result):
        console.print(_rich_table(t))
        if t.note:
            console.print(f"  {t.note}", highlight=False)
    for finding in result.findings:
        console.print(f"  • {finding}", highlight=False)


def _json_payload(results, seeds: list[int]) -> dict:
    """One experiment's JSON, or all of them; several seeds give medians over the seeds where defined."""
    if len(seeds) == 1:
        per = [r.to_json() for r in results]
        return per[0] if len(per) == 1 else {"seed": seeds[0], "experiments": per}
    per = [r.median_json() for r in results]
    return per[0] if len(per) == 1 else {"seeds": seeds, "experiments": per}


def _check_scheduler(names: list[str], scheduler: str | None) -> None:
    """``--scheduler``: studies that run their tasks on a cluster, and a scheduler that answers (before any work)."""
    if scheduler is None:
        return
    from rovo._util.pool import SchedulerError, connect
    from rovo.studies.runner import check_schedulable

    try:
        check_schedulable(names, scheduler)
        connect(scheduler).close()
    except (SchedulerError, ValueError) as exc:
        fail(f"--{exc}")


@app.command()
@writes_output("out", folder=True)
def run(
    name: str = typer.Argument(..., help="Experiment name (see `rovo list`) or 'all'."),
    seed: int = typer.Option(None, parser=ascii_int, help="Noise seed (default 0)."),
    seeds: str = typer.Option(None, "--seeds", help="Noise seeds, ranges and commas: 0-19 or 0,3,5; tables give medians over them."),
    out: Path = typer.Option(None, help="Run folder (default runs/NAME-seedN-TIME)."),
    as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON only (the run folder is written only with --out)."),
    quick: bool = typer.Option(False, "--quick", help="A first look in about a minute: the slow studies on fewer seeds, trials and sub-steps."),
    jobs: int = typer.Option(None, "--jobs", parser=ascii_int, help="Experiments run at once, each in its own process (default: the cores available)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Run the study's own tasks (the estimator benchmark's tuning tasks) on the Dask cluster whose scheduler is at this address (tcp://HOST:8786; needs rovo[cluster])."),
    quiet: Quiet = False,
) -> None:
    """Run an experiment (or all) and write its tables, figures and report."""
    non_negative(seed, "--seed")
    from rovo import studies as experiments
    from rovo._util.progress import Progress, choose_mode
    from rovo.studies.runner import available_cores, run_experiments

    if seed is not None and seeds is not None:
        fail("give --seed or --seeds, not both")
    seed_list = parse_seeds(seeds) if seeds is not None else [0 if seed is None else seed]
    if jobs is not None and jobs < 1:
        fail(f"--jobs must be >= 1, got {jobs}")
    names = list(experiments.ALL) if name == "all" else [name]
    try:
        for n in names:
            experiments.get(n)
    except ValueError as exc:
        fail(str(exc))
    _check_scheduler(names, scheduler)
    jobs = jobs or available_cores()  # experiments at once (at most len(names)); a parallel study may use them all
    folder = None
    if out is not None or not as_json:
        label = f"seed{seed_list[0]}" if len(seed_list) == 1 else f"seeds{seeds.replace(',', '_')}"
        folder = out or Path("runs") / f"{name}-{label}-{time.strftime('%Y%m%d-%H%M%S')}"
    started = time.perf_counter()
    # the run folder is built under a temporary name and renamed when complete (rovo._util.atomic)
    with Progress(choose_mode(quiet)) as progress, \
            (atomic_directory(folder) if folder is not None else contextlib.nullcontext()) as build:
        what = f"{len(names)} experiment{'s' if len(names) > 1 else ''}"
        at_once = min(jobs, len(names))
        progress.note(f"running {what} on {at_once} process{'es' if at_once > 1 else ''}" + (" (quick)" if quick else ""))
        finished = run_experiments(names, seed_list, quick=quick, jobs=jobs, folder=build, progress=progress,
                                   scheduler=scheduler)
        results = [f.result for f in finished]
        if folder is not None:
            from rovo.report.document import RunTime
            from rovo.report.run_folder import write_report

            progress.start("report", measured=False)
            run_time = RunTime(time.perf_counter() - started, jobs, {f.result.name: f.seconds for f in finished})
            write_report(results, {f.result.name: f.figures for f in finished}, build, run_time, quick)
            report = folder / "report.html"
            progress.finish("report", str(report))
    if as_json:
        sys.stdout.write(strict_json.dumps(_json_payload(results, seed_list)) + "\n")
    else:
        for result in results:
            _print_result(result)
        console.print(f"report: {report}", highlight=False)
