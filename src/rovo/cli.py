"""The ``rovo`` command line: a thin layer over the library.

Bad input ends with a one-line error on stderr and exit code 2.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import typer
from rich import box
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from . import experiments

app = typer.Typer(add_completion=False, no_args_is_help=True, help="Reduced-order velocity observers for robot arms.")
# a fixed width when piped, so tables are not squeezed to 80 columns
console = Console() if sys.stdout.isatty() else Console(width=120)
errors = Console(stderr=True)


def fail(message: str) -> None:
    """Print a one-line error and exit with code 2."""
    sys.stderr.write(f"error: {message}\n")
    raise typer.Exit(code=2)


def parse_floats(text: str | None, option: str) -> list[float] | None:
    """``"20,20"`` -> ``[20.0, 20.0]``; an error naming ``option`` otherwise."""
    if text is None:
        return None
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        fail(f"{option} must be comma-separated numbers, got {text!r}")


@app.command("list")
def list_experiments() -> None:
    """List the experiments."""
    for name, module in experiments.REGISTRY.items():
        console.print(f"[bold]{name}[/bold]  {module.TITLE}")


def _print_result(result) -> None:
    from .report import table_cells

    header, body = table_cells(result)
    table = Table(title=result.title, title_justify="left", box=box.SIMPLE_HEAD)
    for h in header:
        table.add_column(h, justify="left" if h in ("method", "metric", "source") else "right")
    for row in body:
        table.add_row(*row)
    console.print(table)
    for finding in result.findings:
        console.print(f"  • {finding}", highlight=False)


@app.command()
def run(
    name: str = typer.Argument(..., help="Experiment name (see `rovo list`) or 'all'."),
    seed: int = typer.Option(0, help="Noise seed."),
    out: Path = typer.Option(None, help="Run folder (default runs/NAME-seedN-TIME)."),
    as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON only (the run folder is written only with --out)."),
) -> None:
    """Run an experiment (or all) and write its tables, figures and report."""
    names = list(experiments.REGISTRY) if name == "all" else [name]
    try:
        modules = [experiments.get(n) for n in names]
    except ValueError as exc:
        fail(str(exc))
    results = []
    with Progress(console=errors, transient=True, disable=as_json) as progress:
        task = progress.add_task("experiments", total=len(modules))
        for module in modules:
            progress.update(task, description=f"running {module.NAME}")
            results.append(module.run([seed]))
            progress.advance(task)
    if as_json:
        payload = results[0].to_json() if len(results) == 1 else {"seed": seed, "experiments": [r.to_json() for r in results]}
        sys.stdout.write(json.dumps(payload) + "\n")
    else:
        for result in results:
            _print_result(result)
    if out is not None or not as_json:
        from .report import write_run

        folder = out or Path("runs") / f"{name}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        report = write_run(results, folder)
        if not as_json:
            console.print(f"report: {report}", highlight=False)


@app.command()
def estimate(
    log: Path = typer.Argument(..., help="CSV log with header t,q1..qn,tau1..taun (s, rad, N m)."),
    model: str = typer.Option(..., "--model", help="Model name (see rovo.models.load)."),
    method: str = typer.Option("observer", help="observer | filtered-difference | difference."),
    K: str = typer.Option(None, "--K", help="Observer gains, comma-separated (1/s)."),
    K_f: str = typer.Option(None, "--Kf", help="Filter gains for filtered-difference, comma-separated (1/s)."),
    discretisation: str = typer.Option("zoh", help="Observer update: zoh | euler."),
    output: Path = typer.Option(..., "-o", "--output", help="Output CSV t,v1..vn (rad/s)."),
) -> None:
    """Estimate joint velocities from a logged run and write them as CSV."""
    from . import models
    from .logs import LogError, read_log, write_velocities
    from .offline import estimate_velocities

    try:
        arm = models.load(model)
        data = read_log(log, arm.n_dof)
        v = estimate_velocities(
            arm, data, method, K=parse_floats(K, "--K"), K_f=parse_floats(K_f, "--Kf"), discretisation=discretisation
        )
        write_velocities(output, data.t, v)
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(str(exc))
    console.print(f"wrote {len(data.t)} estimates to {output}", highlight=False)
