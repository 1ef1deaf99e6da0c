"""``rovo inspect``: what a log holds, and its repair."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import typer
from rich import box
from rich.table import Table

from rovo._util import strict_json
from rovo.cli.common import (app, console, errors, fail, writes_output, parse_names)
from rovo.cli.estimate_io import check_plot
from rovo.cli.arms import (read_input, warn_armature_from_log)
from rovo.cli.transmission import TransmissionFile, model_file_or_driven


@app.command("inspect")
@writes_output("output", inputs=("log", "urdf", "model_file"))
def inspect_command(
    log: Path = typer.Argument(..., help="CSV log or ROS bag (.bag, .db3, .mcap or a ROS 2 bag folder)."),
    model: str = typer.Option(None, "--model", help="Model name, for the torque residual (optional)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm, for the torque residual (optional)."),
    model_file: Path = typer.Option(None, "--model-file", help="An identified model (model.json), for the torque residual."),
    damping: str = typer.Option(None, "--damping", help="--urdf: joint damping, 1 or n values (N m s/rad)."),
    armature: str = typer.Option(None, "--armature", help="--urdf: motor inertia, 1 or n values (kg m^2)."),
    topic: str = typer.Option(None, "--topic", help="Bag: the JointState topic (default the only one)."),
    joints: str = typer.Option(None, "--joints", help="Bag: the joint names to read (default the model's, else every joint of the first message)."),
    repair: bool = typer.Option(False, "--repair", help="Also repair the log (repeated samples dropped, timestamps snapped to the tick grid, or the grid rebuilt from stamps taken on receipt) and report every change."),
    output: Path = typer.Option(None, "-o", "--output", help="--repair: write the repaired log here (CSV t,q1..qn,tau1..taun), atomically; a FIFO or device (/dev/stdout) is written into directly."),
    as_json: bool = typer.Option(False, "--json", help="Print the findings as one JSON object only."),
    plot: Path = typer.Option(None, "--plot", help="Also draw the findings: the timing (period histogram, gaps, repeats), the position noise and (given a model) the torque residual; .png, .svg or .html (self-contained) by the suffix."),
    transmission: TransmissionFile = None,
) -> None:
    """Report a log's rate, jitter, repeated and dropped samples, encoder step, noise, torque range and (given a model) torque residual."""
    from rovo.logs.inspection import inspect_log
    from rovo.logs.log import LogError
    from rovo.logs.csv import write_log
    from rovo.logs.readers import log_joint_names, read_any
    from rovo.logs.repair import repair_log

    if output is not None and not repair:
        fail("-o writes the repaired log: give --repair with it")
    plot = check_plot(plot, (log, urdf, model_file, output))
    given = model is not None or urdf is not None or model_file is not None or transmission is not None
    arm = model_file_or_driven(transmission, model_file, model, urdf, damping, armature) if given else None
    try:
        names = parse_names(joints, "--joints")
        if arm is not None:
            data = read_input(log, arm, topic, joints)
        else:
            names = names or log_joint_names(log, topic=topic)
            data = read_any(log, names, topic=topic)
        with errors.status("inspecting", spinner="dots") if not as_json else contextlib.nullcontext():
            found = inspect_log(data, arm, name=str(log), joint_names=names)
        fixed = repair_log(data) if repair else None
        if output is not None:
            write_log(output, fixed.log)
        if arm is not None and armature is None and transmission is None and (urdf is not None or str(model).lower().endswith(".urdf")):
            warn_armature_from_log(arm, data)
        if plot is not None:
            draw_inspection(plot, data, found, arm)
    except (LogError, ValueError) as exc:
        fail(str(exc))
    payload = found.to_json()
    if fixed is not None:
        payload["repair"] = {**fixed.to_json(), "output": None if output is None else str(output)}
    if as_json:
        sys.stdout.write(strict_json.dumps(payload) + "\n")
        return
    _print_inspection(payload, found)
    if fixed is not None:
        for line in fixed.changes():
            console.print(f"  • repair: {line}", highlight=False)
        if output is not None:
            console.print(f"wrote the repaired log ({len(fixed.log)} rows) to {output}", highlight=False)


def draw_inspection(plot: Path, data, found, arm) -> None:
    """``--plot``: the findings drawn (:mod:`rovo.report.inspection_plot`), and where (on stderr: stdout may be JSON)."""
    from rovo.logs.inspection import MIN_ROWS
    from rovo.logs.smoothing import SmoothingError
    from rovo.logs.timing import without_repeats
    from rovo.logs.torque_residual import torque_residual
    from rovo.report.inspection_plot import plot_inspection

    fit = None
    if arm is not None and found.residual_note is None:
        try:
            fit = torque_residual(arm, without_repeats(data, MIN_ROWS, "measure its torque residual")[0], name=found.name).fit
        except SmoothingError:
            fit = None
    plot_inspection(plot, data, found, fit, found.residual_note)
    sys.stderr.write(f"plot: {plot}: the sampling periods (histogram, and along the run with gaps and repeated rows "
                     f"marked), the position noise and encoder step per joint"
                     f"{', and per joint the measured against the model torque' if fit is not None else ''}\n")


def _print_inspection(payload: dict, found) -> None:
    g = found.grid
    table = Table(title=f"{payload['log']}: {payload['rows']} rows, {payload['duration_s']:.4g} s at {g.rate:.6g} Hz",
                  title_justify="left", box=box.SIMPLE_HEAD)
    heads = ["joint", "encoder step (rad)", "noise σ (rad)", "torque min (N m)", "torque max (N m)"]
    has_residual = found.residual_rms is not None
    if has_residual:
        heads += ["torque residual RMS (N m)", "residual / RMS torque"]
    for h in heads:
        table.add_column(h, justify="left" if h == "joint" else "right")
    for entry in payload["joints"]:
        step = "not quantised" if entry["encoder_step_rad"] is None else f"{entry['encoder_step_rad']:.4g}"
        sigma = f"{entry['sigma_rad']:.3g}" + ("" if entry["sigma_resolved"] else " (below step/2)")
        row = [entry["name"], step, sigma, f"{entry['torque_min_nm']:.4g}", f"{entry['torque_max_nm']:.4g}"]
        if has_residual:
            row += [f"{entry['torque_residual_rms_nm']:.3g}", f"{100 * entry['torque_residual_relative']:.2g} %"]
        table.add_row(*row)
    console.print(table)
    rep, drop = payload["repeated_samples"], payload["dropped_samples"]
    console.print(f"  • period {1e3 * g.period:.6g} ms; jitter {1e6 * g.jitter_rms:.3g} µs RMS, {1e6 * g.jitter_max:.3g} µs max "
                  f"({100 * g.jitter_max / g.period:.2g} % of the period; {'regular' if g.regular else 'NOT a regular'} tick grid)",
                  highlight=False)
    console.print(f"  • repeated samples: {rep['count']} ({100 * rep['count'] / payload['rows']:.2g} %); dropped samples: "
                  f"{drop['missing_ticks']} ticks in {drop['gaps']} gaps", highlight=False)
    if payload["torque_residual_note"]:
        console.print(f"  • no torque residual: {payload['torque_residual_note']}", highlight=False)
    for line in payload["torque_residual_split"]:
        console.print(f"  • torque residual: {line}", highlight=False)
