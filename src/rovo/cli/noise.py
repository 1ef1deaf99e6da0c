"""``rovo noise``: the position noise of logs (Appendix A), or logs to try it on."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import typer
from rich import box
from rich.table import Table

from rovo._util import strict_json
from rovo._util.atomic import atomic_directory, write_text
from rovo.cli.common import (app, console, fail, parse_floats, ascii_int, ascii_float, require_logs, writes_output, non_negative)
from rovo.logs import noise as nc


#: The keywords of :func:`rovo.logs.noise.synthesize` and the options that give them.
SYNTHESIS_OPTIONS = {"sigma_deg": "--sigma-deg", "ensembles": "--ensembles", "rate": "--rate", "duration": "--duration",
                     "seed": "--seed", "joints": "--joints"}
#: What ``--synthesize`` uses for an option not given: the defaults of :func:`rovo.logs.noise.synthesize`.
SYNTHESIS_DEFAULTS = {name: inspect.signature(nc.synthesize).parameters[name].default for name in SYNTHESIS_OPTIONS}


@app.command()
@writes_output("out", inputs=("logs",), folder=True)
def noise(
    logs: list[Path] = typer.Argument(None, help="Position logs with header t,q1..qn (s, rad), one ensemble per file."),
    band: str = typer.Option(None, help=f"Band edges lo,hi in Hz; lo is the separation cut-off (default {nc.DEFAULT_CUTOFF_HZ:g} Hz to fs/2)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as one JSON object only."),
    out: Path = typer.Option(None, help="Folder for the figures and noise.json (with --synthesize: for the logs)."),
    synthesize: bool = typer.Option(False, "--synthesize", help="Write synthetic logs (smooth motion + white noise) to --out instead."),
    sigma_deg: float = typer.Option(None, "--sigma-deg", parser=ascii_float, help=f"--synthesize: per-sample noise sigma (deg) (default {SYNTHESIS_DEFAULTS['sigma_deg']:g})."),
    ensembles: int = typer.Option(None, parser=ascii_int, help=f"--synthesize: number of logs (default {SYNTHESIS_DEFAULTS['ensembles']})."),
    rate: float = typer.Option(None, parser=ascii_float, help=f"--synthesize: sampling rate (Hz) (default {SYNTHESIS_DEFAULTS['rate']:g})."),
    duration: float = typer.Option(None, parser=ascii_float, help=f"--synthesize: length of each log (s) (default {SYNTHESIS_DEFAULTS['duration']:g})."),
    seed: int = typer.Option(None, parser=ascii_int, help=f"--synthesize: random seed (default {SYNTHESIS_DEFAULTS['seed']})."),
    joints: int = typer.Option(None, parser=ascii_int, help=f"--synthesize: number of joints (default {SYNTHESIS_DEFAULTS['joints']})."),
) -> None:
    """Characterise position-measurement noise (thesis Appendix A), or synthesize logs to try it on."""
    logs = logs or []
    given = {"sigma_deg": sigma_deg, "ensembles": ensembles, "rate": rate, "duration": duration, "seed": seed, "joints": joints}
    if synthesize:
        return synthesize_logs(logs, band, out, as_json, given)
    require_logs(logs, {SYNTHESIS_OPTIONS[name]: value for name, value in given.items()})
    result = characterise_logs(logs, band)
    payload = result.to_json()
    if out is not None:
        payload["figures"] = write_results(result, payload, out)
    if as_json:
        sys.stdout.write(strict_json.dumps(payload) + "\n")
        return
    print_noise(result, payload)


def synthesize_logs(logs: list[Path], band: str | None, out: Path | None, as_json: bool, given: dict) -> None:
    """``rovo noise --synthesize``: synthetic logs in ``out``, the options not given at the library's defaults."""
    if logs:
        fail("--synthesize writes logs; give no LOG files with it")
    if band is not None:
        fail("--band applies to the analysis, not to --synthesize")
    if out is None:
        fail("--synthesize needs --out DIR for the logs")
    settings = {name: SYNTHESIS_DEFAULTS[name] if value is None else value for name, value in given.items()}
    non_negative(given["seed"], "--seed")
    try:
        with atomic_directory(out) as build:
            paths = [out / p.name for p in nc.write_synthetic_logs(build, **settings)]
    except ValueError as exc:
        fail(str(exc))
    if as_json:
        sys.stdout.write(strict_json.dumps({"written": [str(p) for p in paths], **settings}) + "\n")
    else:
        console.print(f"wrote {len(paths)} logs to {out}", highlight=False)


def characterise_logs(logs: list[Path], band: str | None):
    """The noise of ``logs`` in the band of ``--band`` (:func:`rovo.logs.noise.characterise_files`)."""
    edges = parse_floats(band, "--band")
    if edges is not None and len(edges) != 2:
        fail(f"--band must be two numbers lo,hi in Hz, got {band!r}")
    try:
        return nc.characterise_files(logs, edges)
    except ValueError as exc:
        fail(str(exc))


def write_results(result, payload: dict, out: Path) -> list[str]:
    """The figures and ``noise.json`` (``payload``) of ``rovo noise --out`` in ``out``; the figures' paths."""
    from rovo.logs.noise_figures import write_figures

    try:
        with atomic_directory(out) as build:
            figures = [out / p.name for p in write_figures(result, build)]
            write_text(build / "noise.json", strict_json.dumps(payload, indent=1) + "\n")
    except OSError as exc:
        fail(f"{out}: cannot write the figures ({exc.strerror or exc})")
    return [str(p) for p in figures]


def print_noise(result, payload: dict) -> None:
    """The table of the noise per joint, the flatness verdict and the figures written (if any)."""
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
    if "figures" in payload:
        console.print(f"figures: {', '.join(payload['figures'])}", highlight=False)
