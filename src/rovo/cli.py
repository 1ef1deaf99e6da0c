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


@app.command()
def noise(
    logs: list[Path] = typer.Argument(None, help="Position logs with header t,q1..qn (s, rad), one ensemble per file."),
    band: str = typer.Option(None, help="Band edges lo,hi in Hz; lo is the separation cut-off (default 30 Hz to fs/2)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as one JSON object only."),
    out: Path = typer.Option(None, help="Folder for the figures and noise.json (with --synthesize: for the logs)."),
    synthesize: bool = typer.Option(False, "--synthesize", help="Write synthetic logs (smooth motion + white noise) to --out instead."),
    sigma_deg: float = typer.Option(None, "--sigma-deg", help="--synthesize: per-sample noise sigma (deg) (default 0.0818)."),
    ensembles: int = typer.Option(None, help="--synthesize: number of logs (default 20)."),
    rate: float = typer.Option(None, help="--synthesize: sampling rate (Hz) (default 150)."),
    duration: float = typer.Option(None, help="--synthesize: length of each log (s) (default 11)."),
    seed: int = typer.Option(None, help="--synthesize: random seed (default 0)."),
    joints: int = typer.Option(None, help="--synthesize: number of joints (default 2)."),
) -> None:
    """Characterise position-measurement noise (thesis Appendix A), or synthesize logs to try it on."""
    from .analysis import noise_characterisation as nc

    logs = logs or []
    options = {"--sigma-deg": sigma_deg, "--ensembles": ensembles, "--rate": rate, "--duration": duration, "--seed": seed, "--joints": joints}
    if synthesize:
        if logs:
            fail("--synthesize writes logs; give no LOG files with it")
        if band is not None:
            fail("--band applies to the analysis, not to --synthesize")
        if out is None:
            fail("--synthesize needs --out DIR for the logs")
        defaults = {"sigma_deg": 0.0818, "ensembles": 20, "rate": 150.0, "duration": 11.0, "seed": 0, "joints": 2}
        given = dict(sigma_deg=sigma_deg, ensembles=ensembles, rate=rate, duration=duration, seed=seed, joints=joints)
        settings = {k: defaults[k] if v is None else v for k, v in given.items()}
        try:
            paths = nc.write_synthetic_logs(out, **settings)
        except ValueError as exc:
            fail(str(exc))
        if as_json:
            sys.stdout.write(json.dumps({"written": [str(p) for p in paths], **settings}) + "\n")
        else:
            console.print(f"wrote {len(paths)} logs to {out}", highlight=False)
        return
    given = [name for name, value in options.items() if value is not None]
    if given:
        fail(f"{given[0]} applies only with --synthesize")
    if not logs:
        fail("give at least one LOG file (or --synthesize --out DIR)")
    edges = parse_floats(band, "--band")
    if edges is not None and len(edges) != 2:
        fail(f"--band must be two numbers lo,hi in Hz, got {band!r}")
    if out is not None and out.exists() and not out.is_dir():
        fail(f"{out}: --out is not a directory")
    try:
        result = nc.characterise_files(logs, edges)
    except ValueError as exc:
        fail(str(exc))
    payload = result.to_json()
    if out is not None:
        from .analysis.noise_figures import write_figures

        try:
            figures = write_figures(result, out)
            (out / "noise.json").write_text(json.dumps(payload, indent=1) + "\n")
        except OSError as exc:
            fail(f"{out}: cannot write the figures ({exc.strerror or exc})")
        payload["figures"] = [str(p) for p in figures]
    if as_json:
        sys.stdout.write(json.dumps(payload) + "\n")
        return
    table = Table(
        title=f"Noise of {payload['files']} log(s) at {result.fs:.4g} Hz, band {result.band[0]:g}-{result.band[1]:g} Hz",
        title_justify="left",
        box=box.SIMPLE_HEAD,
    )
    for h in ("joint", "sigma_band_deg", "sigma_full_deg", "psd_level_deg2_per_hz", "flatness_db"):
        table.add_column(h, justify="right")
    for j in range(result.n_joints):
        table.add_row(
            f"q{j + 1}",
            f"{payload['sigma_band_deg'][j]:.4g}",
            f"{payload['sigma_full_deg'][j]:.4g}",
            f"{payload['psd_level_deg2_per_hz'][j]:.3g}",
            f"{payload['flatness_db'][j]:.2f}",
        )
    console.print(table)
    verdict = "flat" if result.flat else "NOT flat"
    console.print(
        f"  • spectrum on {result.level_band[0]:.3g}-{result.level_band[1]:g} Hz: {verdict} "
        f"(max/min of {nc.SUB_BANDS} sub-band levels <= {result.flatness_threshold_db:g} dB)",
        highlight=False,
    )
    if out is not None:
        console.print(f"figures: {', '.join(payload['figures'])}", highlight=False)


@app.command()
def stability(
    model: str = typer.Option(..., "--model", help="Model name (see rovo.models.load)."),
    theorem: int = typer.Option(..., "--theorem", help="Theorem of the thesis, 1-5 (6 needs Cartesian bounds, see the docs)."),
    K: str = typer.Option(..., "--K", help="Observer gains, comma-separated, 1 or n values (1/s)."),
    K_p: str = typer.Option(None, "--Kp", help="Position gains for theorems 2, 3, 5 (N m/rad)."),
    K_d: str = typer.Option(None, "--Kd", help="Velocity gains for theorems 2, 3, 5 (N m s/rad); the theorems assume equal entries."),
    vmax: float = typer.Option(None, "--vmax", help="Velocity bound (rad/s): m_v for theorems 1, 4; m_d (desired velocity) for 3, 5."),
    gamma: str = typer.Option(None, "--gamma", help="Adaptation gains (diagonal of Gamma) for theorems 4, 5 (default 5)."),
    beta: float = typer.Option(1e-6, "--beta", help="The theorems' arbitrary constant beta > 0."),
    strict_kd: bool = typer.Option(False, "--strict-kd", help="Reject unequal Kd instead of using the diagonal generalisation."),
    printed_constants: bool = typer.Option(False, "--printed-constants", help="Theorem 5 with the printed a, b, c (4.14b-d)."),
    empirical: bool = typer.Option(False, "--empirical", help="Also measure the region of attraction by simulation (theorems 1-3)."),
    directions: int = typer.Option(16, help="Random directions of e(0) for --empirical."),
    horizon: float = typer.Option(5.0, help="Length of each simulated run for --empirical (s)."),
    dt: float = typer.Option(0.001, help="Sampling period of the simulated loop for --empirical (s)."),
    seed: int = typer.Option(0, help="Seed of the directions for --empirical."),
    r_max: float = typer.Option(1000.0, "--r-max", help="Largest norm of e(0) tried by --empirical."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON only."),
) -> None:
    """Gain condition and region of attraction of Theorems 1-5, optionally against simulation."""
    import dataclasses

    from . import models
    from .analysis import stability as st

    try:
        arm = models.load(model)
    except ValueError as exc:
        fail(str(exc))
    if theorem not in st.THEOREMS:
        fail(f"--theorem must be one of {', '.join(map(str, st.THEOREMS))}, got {theorem}")
    n = arm.n_dof
    gains = {}
    for option, text in (("--K", K), ("--Kp", K_p), ("--Kd", K_d), ("--gamma", gamma)):
        values = parse_floats(text, option)
        if values is None:
            continue
        if option != "--gamma" and len(values) not in (1, n):
            fail(f"{option} must have {'1 value' if n == 1 else f'1 or {n} values'} (one per joint of {model}), got {len(values)}")
        if not all(v > 0 and v < float("inf") for v in values):
            fail(f"{option} must be positive and finite, got {text}")
        gains[option] = values
    names = {"Kp": "--Kp", "Kd": "--Kd", "vmax": "--vmax"}
    missing = [names[k] for k in st.NEEDS.get(theorem, ()) if {"Kp": K_p, "Kd": K_d, "vmax": vmax}[k] is None]
    if missing:
        fail(f"theorem {theorem} needs {' and '.join(missing)}")
    if empirical and theorem not in (1, 2, 3):
        fail("--empirical is implemented for theorems 1-3 only (rovo.analysis.region does not simulate the adaptive loops of theorems 4-5)")
    if vmax is not None and not (0 <= vmax < float("inf")):
        fail(f"--vmax must be finite and >= 0, got {vmax}")
    if beta is not None and not (0 < beta < float("inf")):
        fail(f"--beta must be finite and > 0, got {beta}")
    try:
        result = st.analyse(
            arm, theorem, gains["--K"], gains.get("--Kp"), gains.get("--Kd"), vmax=vmax, gamma=gains.get("--gamma"),
            beta=beta, unequal_kd="error" if strict_kd else "diagonal",
            constants="printed" if printed_constants else "derived", empirical=False,
        )
        if empirical:
            from .analysis.region import empirical_region

            with errors.status("simulating the region of attraction", spinner="dots") if not as_json else _nullcontext():
                region = empirical_region(
                    arm, theorem, result.K, result.Kp, result.Kd, vmax=vmax, directions=directions, seed=seed,
                    dt=dt, horizon=horizon, r_max=r_max,
                )
            result = dataclasses.replace(result, empirical=region)
    except (ValueError, FloatingPointError) as exc:
        fail(str(exc))
    if as_json:
        sys.stdout.write(json.dumps(result.to_json()) + "\n")
        return
    _print_stability(result)


class _nullcontext:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _print_stability(result) -> None:
    from .analysis import stability as st

    res, b, th = result.result, result.bounds, result.theorem
    fmt = lambda x: "inf" if x == float("inf") else f"{x:.4g}"  # noqa: E731
    table = Table(title=f"Theorem {th}: {st.TITLES[th]} — {result.model}", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("quantity", "value", "meaning"):
        table.add_column(h, justify="right" if h == "value" else "left")
    rows = [
        ("m_l", b.m_l, "min eigenvalue of H(q) over the workspace (kg m²)"),
        ("m_u", b.m_u, "max eigenvalue of H(q) (kg m²)"),
        ("m_c", b.m_c, "‖C(q,x)‖ ≤ m_c‖x‖ (2.13)"),
        ("m_f", b.m_f, "min eigenvalue of F (N m s/rad)"),
        ("sigma", result.sigma, "min over q of λ_min(KH + HK)/2"),
        ("p_l", res.p_l, "min eigenvalue of the Lyapunov weight P"),
        ("p_u", res.p_u, "max eigenvalue of P"),
        ("sigma needed", res.sigma_required, "the gain condition is sigma > this"),
        ("margin", res.margin, "sigma − sigma needed"),
    ]
    for name, value, meaning in rows:
        table.add_row(name, fmt(value), meaning)
    table.add_row("condition", "holds" if res.condition_holds else "FAILS", f"gain condition of Theorem {th}")
    table.add_row("radius", fmt(res.radius), f"guaranteed ball of ‖{st.ERROR_VECTORS[th]}‖")
    if result.empirical is not None:
        emp = result.empirical
        table.add_row("empirical radius", ("≥ " if emp.capped else "") + fmt(emp.radius),
                      f"simulated, min over {emp.directions} directions, dt = {emp.dt:g} s, {emp.horizon:g} s runs")
        if result.conservatism is not None:
            table.add_row("conservatism", fmt(result.conservatism), "empirical radius / guaranteed radius")
    console.print(table)
    for note in res.notes:
        console.print(f"  • {note}", highlight=False)
    console.print(f"  {_stability_verdict(result)}", highlight=False)


def _stability_verdict(result) -> str:
    res, emp = result.result, result.empirical
    if emp is not None:
        seen = ("at least " if emp.capped else "") + f"{emp.radius:.3g}"
    if not res.condition_holds:
        text = f"Theorem {result.theorem} guarantees no region for these gains."
        return text + (f" In simulation the loop still converges from errors up to {seen}." if emp is not None else "")
    if res.radius == float("inf"):
        return "The guaranteed region is the whole space (m_c = 0)."
    if res.radius == 0:
        return "The theorem's ball is empty for these gains." + (
            f" In simulation the loop converges from errors up to {seen}." if emp is not None else "")
    if emp is None:
        return f"Guaranteed radius {res.radius:.3g}; run with --empirical to compare it with the simulated region."
    ratio = result.conservatism
    verdict = "tight" if ratio < 2 else "conservative" if ratio < 10 else "very conservative"
    return (f"The simulated loop converges from errors up to {seen}, {ratio:.3g} times the guaranteed radius "
            f"{res.radius:.3g}: the bound is {verdict}.")
