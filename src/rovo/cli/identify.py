"""``rovo identify``: a model's parameters from logs, or excitation logs to try it on."""

from __future__ import annotations

import contextlib
import contextvars
import functools
import sys
import time
from pathlib import Path

import typer
from rich import box
from rich.table import Table

from rovo._util import strict_json
from rovo._util.checks import number_from_text
from rovo._util.atomic import atomic_directory, write_text
from rovo.cli.common import (app, console, errors, fail, in_option_terms, ascii_int, ascii_float, require_logs, writes_output, non_negative,
                             Quiet, UrdfArmature, UrdfDamping)
from rovo.cli.arms import (load_arm, read_input)
from rovo.cli.transmission import TransmissionFile, driven_arm


IDENTIFY_OPTIONS = {"params": "--params", "method": "--method", "forgetting": "--forgetting", "cutoff": "--cutoff",
                    "damping": "--damping", "armature": "--armature", "n_logs": "--logs"}


def _parse_settings(text: str | None, arm) -> dict[str, float]:
    """``"a9=2,f1=30"`` -> ``{"a9": 2.0, "f1": 30.0}``, names checked against the model."""
    if text is None:
        return {}
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in arm.param_names:
            fail(f"--set must be NAME=VALUE,... with names of {arm.name!r} ({', '.join(arm.param_names)}), got {item!r}")
        try:
            out[name] = number_from_text(value, f"--set {name}")
        except ValueError as exc:
            fail(str(exc))
    return out


#: ``--force`` of the command being run (the option belongs to :func:`writes_output`, which does not pass it on).
_FORCE = contextvars.ContextVar("force", default=False)
#: ``--quiet`` of the command being run, for the progress of the steps after the fit (:func:`_stage`).
_QUIET = contextvars.ContextVar("quiet", default=False)


@contextlib.contextmanager
def _stage(name: str, measured: bool = False):
    """One step after the fit (the projection, the figures) as a progress task on stderr, unless ``--quiet``."""
    from rovo._util.progress import Progress, choose_mode

    with Progress(choose_mode(_QUIET.get())) as progress, progress.task(name, measured=measured) as callback:
        yield callback


def _remember_force(command):
    """Keep the ``--force`` of :func:`writes_output`'s wrapper for the command: it also writes an unfit model."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        token = _FORCE.set(bool(kwargs.get("force")))
        try:
            return command(*args, **kwargs)
        finally:
            _FORCE.reset(token)

    return wrapper


@app.command("identify")
@_remember_force
@writes_output("out", inputs=("logs", "holdout", "urdf"), folder=True)
def identify_command(
    logs: list[Path] = typer.Argument(None, help="Logs: CSV t,q1..qn,tau1..taun (s, rad, N m) or ROS bags of JointState."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (needs Pinocchio, the urdf extra)."),
    params: str = typer.Option(None, "--params", help="Parameters to estimate: model names, comma-separated, or base / payload / all."),
    method: str = typer.Option("batch", "--method", help="batch | recursive."),
    forgetting: float = typer.Option(None, "--forgetting", parser=ascii_float, help="--method recursive: forgetting factor in (0, 1] (default 1)."),
    cutoff: float = typer.Option(None, "--cutoff", parser=ascii_float, help="Low-pass cut-off (Hz); default chosen from the data."),
    damping: UrdfDamping = None,
    armature: UrdfArmature = None,
    holdout: list[Path] = typer.Option(None, "--holdout", help="Further logs to predict with the estimates (not used to estimate)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as one JSON object only (files only with --out)."),
    out: Path = typer.Option(None, "--out", help="Folder for model.json, identification.json and the figures (default runs/identify-...); with --synthesize: for the logs."),
    synthesize: bool = typer.Option(False, "--synthesize", help="Write simulated excitation logs (sum of sines, chapter-3 noise) to --out instead."),
    n_logs: int = typer.Option(None, "--logs", parser=ascii_int, help="--synthesize: number of logs (default 2)."),
    duration: float = typer.Option(None, "--duration", parser=ascii_float, help="--synthesize: length of each log (s) (default 30)."),
    rate: float = typer.Option(None, "--rate", parser=ascii_float, help="--synthesize: sampling rate (Hz) (default 250)."),
    sigma_deg: float = typer.Option(None, "--sigma-deg", parser=ascii_float, help="--synthesize: position-noise sigma (deg) (default 0.0818)."),
    seed: int = typer.Option(None, "--seed", parser=ascii_int, help="--synthesize: seed of the phases and noise (default 0)."),
    set_: str = typer.Option(None, "--set", help="--synthesize: true parameter values NAME=VALUE,... (default the model's)."),
    topic: str = typer.Option(None, "--topic", help="Bags: the JointState topic (default the only one)."),
    joints: str = typer.Option(None, "--joints", help="Bags: the joint names to read, in the model's order (default the URDF's)."),
    quiet: Quiet = False,
    transmission: TransmissionFile = None,
    prior_weight: float = typer.Option(None, "--prior-weight", parser=ascii_float, help="--transmission: weight of the distance from the URDF's bodies, >= 0 (default 0.03; rovo.identification.consistent)."),
    velocities: str = typer.Option("filter", "--velocities", help="filter (the filter's derivatives) | offline (the truth-free offline smoother's, rovo estimate --offline) | offline-refined (then once more with the EKF smoother of the model identified); the held-out error of each is reported."),
) -> None:
    """Identify a model's parameters from logs of positions and torques (or synthesize logs to try it on).

    The model is written only if it is physically consistent and predicts every --holdout log within 50 % RMS
    torque error per joint (rovo.identification.quality); --force writes it anyway.
    """
    logs = logs or []
    _QUIET.set(quiet)
    synthesis = {"--logs": n_logs, "--duration": duration, "--rate": rate, "--sigma-deg": sigma_deg, "--seed": seed, "--set": set_}
    if transmission is not None:
        if synthesize:
            fail("--synthesize simulates an arm without a transmission: give no --transmission with it")
        if velocities != "filter":
            fail("--velocities applies to the least-squares identification (without --transmission)")
        arm = driven_arm(transmission, model, urdf, damping, armature)
        require_logs(logs, synthesis)
        _refuse_with_transmission({"--params": params, "--forgetting": forgetting}, method)
        result, held_fits = _identify_driven(arm, logs, holdout, cutoff, prior_weight, topic, joints, quiet)
        violations = list(result.violations)
    else:
        arm = _least_squares_arm(model, urdf, damping, armature, prior_weight)
        if synthesize:
            _refuse_with_synthesize(logs, holdout, out, {"--params": params, "--cutoff": cutoff, "--forgetting": forgetting})
            _synthesize_excitation(arm, out, as_json, n_logs=n_logs, duration=duration, rate=rate, sigma_deg=sigma_deg,
                                   seed=seed, set_=set_)
            return
        require_logs(logs, synthesis)
        _check_identification_options(arm, params, method, forgetting)
        if velocities == "filter":
            result, held_fits = _identify_logs(arm, logs, holdout, params, method, cutoff, forgetting, topic, joints, quiet)
        else:  # rovo.cli.offline: the offline smoother's derivatives
            from rovo.cli.offline import identify_with_offline

            result, held_fits = identify_with_offline(arm, logs, holdout, params, method, cutoff, topic, joints, velocities)
        violations = _violations(result)
    _report(arm, result, held_fits, violations, out, as_json, _FORCE.get())


def _least_squares_arm(model, urdf, damping, armature, prior_weight):
    """The arm of the least-squares identification: with Coulomb friction and offsets to estimate."""
    from rovo.models import with_friction_offset

    if prior_weight is not None:
        fail("--prior-weight applies to --transmission (the consistent identification)")
    return with_friction_offset(load_arm(model, urdf, damping, armature))


def _refuse_with_transmission(options: dict, method: str) -> None:
    """``--transmission``: the consistent fit estimates every body and drive parameter, in one batch."""
    for option, value in options.items():
        if value is not None:
            fail(f"{option} does not apply with --transmission: every body and drive parameter is estimated, "
                 "physically consistent (rovo.identification.consistent)")
    if method != "batch":
        fail("--method applies to the least-squares identification; with --transmission the fit is one batch")


def _violations(result) -> list[str]:
    """The physical violations of a least-squares identification's full parameter vector."""
    from rovo.identification.full_parameters import full_parameters

    try:
        with _stage("checking physical consistency"):
            return list(full_parameters(result).violations)
    except ValueError as exc:
        fail(str(exc))


def _report(arm, result, held_fits, violations, out, as_json: bool, force: bool) -> None:
    """Print the identification, and write it unless the model is unfit (:mod:`rovo.identification.quality`) without ``--force``."""
    from rovo.identification.quality import model_problems

    payload = result.to_json()
    payload["holdout_relative_rms_error"] = {f.name: f.relative_rms_error.tolist() for f in held_fits}
    problems = model_problems(violations, held_fits, arm.joint_names)
    payload["problems"] = problems
    refused = bool(problems) and not force
    folder = out
    if folder is None and not as_json and not refused:
        folder = Path("runs") / f"identify-{arm.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if folder is not None and not refused:
        _write_identification(result, held_fits, payload, folder)
    if as_json:
        sys.stdout.write(strict_json.dumps(payload) + "\n")
    else:
        (_print_driven if hasattr(result, "constrained") else _print_identification)(arm, result, held_fits)
        for problem in problems:
            console.print(f"  [bold red]warning:[/bold red] {problem}", highlight=False)
    if refused:
        fail(f"not written: {'; and '.join(problems)}; give --force to write it anyway")
    if not as_json:
        console.print(f"results: {folder} (the identified model: {payload['model_file']}, for --model-file)", highlight=False)


def _refuse_with_synthesize(logs: list[Path], holdout: list[Path] | None, out: Path | None, identification: dict) -> None:
    """``--synthesize``: no logs to read, an ``--out`` folder, none of the ``identification`` options (option -> value)."""
    if logs or holdout:
        fail("--synthesize writes logs; give no LOG files (or --holdout) with it")
    if out is None:
        fail("--synthesize needs --out DIR for the logs")
    for option, value in identification.items():
        if value is not None:
            fail(f"{option} applies to the identification, not to --synthesize")


def _check_identification_options(arm, params: str | None, method: str, forgetting: float | None) -> None:
    """``--params`` given, ``--method`` batch or recursive, ``--forgetting`` only with recursive."""
    if params is None:
        fail(f"--params is required: names of {arm.name!r} ({', '.join(arm.param_names[:12])}{', ...' if len(arm.param_names) > 12 else ''}) or base / payload / all")
    if method not in ("batch", "recursive"):
        fail(f"--method must be batch or recursive, got {method!r}")
    if forgetting is not None and method != "recursive":
        fail("--forgetting applies to --method recursive only")


def _identify_logs(arm, logs: list[Path], holdout: list[Path] | None, params: str, method: str, cutoff: float | None,
                   forgetting: float | None, topic: str | None, joints: str | None, quiet: bool):
    """The identification from ``logs`` (:func:`rovo.identification.identify`) and its fits of the ``holdout`` logs."""
    from rovo.identification import IdentificationError, identify, predict
    from rovo.logs.log import LogError
    from rovo._util.progress import Progress, choose_mode

    try:
        with Progress(choose_mode(quiet)) as progress:
            with progress.task(f"identifying from {len(logs)} log{'s' if len(logs) > 1 else ''}", measured=False):
                data = [read_input(p, arm, topic, joints) for p in logs]
                result = identify(arm, data, params, method=method, cutoff=cutoff,
                                  forgetting=1.0 if forgetting is None else forgetting, warn=False,
                                  log_names=[str(p) for p in logs])
            held = [read_input(p, arm, topic, joints) for p in holdout or []]
            held_fits = predict(result, held, log_names=[str(p) for p in holdout]) if held else []
    except (IdentificationError, LogError, ValueError) as exc:
        fail(in_option_terms(str(exc), IDENTIFY_OPTIONS))
    return result, held_fits


def _identify_driven(arm, logs: list[Path], holdout: list[Path] | None, cutoff: float | None, prior_weight,
                     topic: str | None, joints: str | None, quiet: bool):
    """The consistent identification of a driven arm (:func:`rovo.identification.consistent.identify_consistent`) and its holdout fits."""
    from rovo.identification import IdentificationError
    from rovo.identification.consistent import PRIOR_WEIGHT, identify_consistent, predict_consistent
    from rovo.logs.log import LogError
    from rovo._util.progress import Progress, choose_mode

    try:
        with Progress(choose_mode(quiet)) as progress:
            with progress.task(f"identifying from {len(logs)} log{'s' if len(logs) > 1 else ''}", measured=False):
                data = [read_input(p, arm, topic, joints) for p in logs]
                result = identify_consistent(arm, data, cutoff=cutoff, warn=False, log_names=[str(p) for p in logs],
                                             prior_weight=PRIOR_WEIGHT if prior_weight is None else prior_weight)
            held = [read_input(p, arm, topic, joints) for p in holdout or []]
            held_fits = predict_consistent(result, held, log_names=[str(p) for p in holdout]) if held else []
    except (IdentificationError, LogError, ValueError) as exc:
        fail(in_option_terms(str(exc), {**IDENTIFY_OPTIONS, "prior_weight": "--prior-weight"}))
    return result, held_fits


def _print_driven(arm, result, held_fits) -> None:
    """The drive parameters per motor, the bodies, the fits and what the consistent fit constrained."""
    model, nominal = result.model, arm
    r = abs(model.transmission.ratios)
    table = Table(title=f"{arm.name}: physically consistent fit through the transmission on {len(result.fits)} log(s), "
                        f"{result.rows} samples, {result.seconds:.2f} s", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("motor/joint", "rotor I", "motor-side I", "viscous", "Coulomb", "offset", "mass", "URDF mass", "min eig J"):
        table.add_column(h, justify="left" if h == "motor/joint" else "right", no_wrap=True)
    names = model.joint_names
    masses = [model.theta[list(model.param_names).index(f"{j}.m")] for j in names]
    urdf = [nominal.theta[list(nominal.param_names).index(f"{j}.m")] for j in names]
    for k, joint in enumerate(names):
        table.add_row(f"{k + 1} / {joint}", f"{model.rotor_inertia[k]:.4g}", f"{model.rotor_inertia[k] / r[k] ** 2:.3g}",
                      f"{model.viscous[k]:.4g}", f"{model.coulomb[k]:.4g}", f"{model.offset[k]:.4g}", f"{masses[k]:.4g}",
                      f"{urdf[k]:.4g}", f"{result.body_eigenvalues[joint]:.3g}")
    console.print(table)
    console.print("  • per motor k (joint-equivalent, rovo.models.transmission): rotor inertia (kg m^2; motor side I/r^2), "
                  "viscous (N m s/rad), Coulomb (N m); per joint: offset (N m), its body's mass (kg) and smallest "
                  "pseudo-inertia eigenvalue (> 0: physical)", highlight=False)
    s = result.settings
    console.print(f"  • physically consistent: {'yes' if result.consistent else 'NO'}; prior weight {result.prior_weight:g}; "
                  f"{result.evaluations} evaluations; filter: zero-phase Butterworth order {s.order} at {s.cutoff:.3g} Hz "
                  f"({s.reason}); {s.edge} samples dropped at each end", highlight=False)
    _print_fits(result, held_fits)
    for note in result.constrained:
        console.print(f"  constrained: {note}", highlight=False)


def _print_fits(result, held_fits) -> None:
    for label, fits in (("fit", result.fits), ("held out", held_fits)):
        for fit in fits:
            console.print(f"  • {label} {fit.name}: RMS error {', '.join(f'{100 * e:.2g}' for e in fit.relative_rms_error)} % "
                          f"of the RMS torque ({', '.join(f'{e:.3g}' for e in fit.rms_error)} N m)", highlight=False)
    for note in result.notes:
        console.print(f"  note: {note}", highlight=False)
    for note in result.warnings:
        console.print(f"  [yellow]warning:[/yellow] {note}", highlight=False)


def _synthesize_excitation(arm, out: Path, as_json: bool, *, n_logs, duration, rate, sigma_deg, seed, set_) -> None:
    """``rovo identify --synthesize``: excitation logs and truth.json of ``arm`` in ``out``."""
    import numpy as np

    from rovo.studies.excitation import write_synthetic_logs

    truth = dict(zip(arm.param_names, np.asarray(arm.theta, dtype=float).tolist()))
    truth.update(_parse_settings(set_, arm))
    settings = {"n_logs": 2 if n_logs is None else n_logs, "duration": 30.0 if duration is None else duration,
                "rate": 250.0 if rate is None else rate, "sigma": float(np.deg2rad(0.0818 if sigma_deg is None else sigma_deg)),
                "seed": 0 if seed is None else seed}
    non_negative(seed, "--seed")
    try:
        with errors.status("simulating excitation logs", spinner="dots") if not as_json else contextlib.nullcontext():
            with atomic_directory(out) as build:
                theta = [truth[n] for n in arm.param_names]
                paths = [out / p.name for p in write_synthetic_logs(build, arm, theta=theta, **settings)]
    except (ValueError, FloatingPointError) as exc:
        fail(str(exc))
    if as_json:
        sys.stdout.write(strict_json.dumps({"written": [str(p) for p in paths], "truth": str(out / "truth.json"), **settings}) + "\n")
    else:
        console.print(f"wrote {len(paths)} logs and truth.json to {out}", highlight=False)


def _write_identification(result, held_fits, payload: dict, folder: Path) -> None:
    """The figures, model.json and identification.json of ``rovo identify`` in ``folder`` (their paths added to ``payload``)."""
    from rovo.identification.figures import write_figures
    from rovo.identification.model_file import write_model_file
    from rovo.logs.log import LogError

    try:
        with _stage("writing figures and model.json", measured=True) as progress, atomic_directory(folder) as build:
            figures = write_figures(result, build, extra_fits=held_fits, progress=progress)
            payload["figures"] = [str(folder / p.name) for p in figures]
            payload["model_file"] = str(folder / write_model_file(result, build).name)
            write_text(build / "identification.json", strict_json.dumps(payload, indent=1) + "\n")
    except (OSError, LogError) as exc:
        fail(f"{folder}: cannot write the results ({getattr(exc, 'strerror', None) or exc})")


def _print_identification(arm, result, held_fits) -> None:
    """The table of estimates, the filter, the fits, notes and warnings of ``rovo identify``."""
    table = Table(title=f"{arm.name}: {result.method} least squares on {len(result.fits)} log(s), {result.rows} samples",
                  title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("parameter", "estimate", "std error", "model value", "excited"):
        table.add_column(h, justify="left" if h == "parameter" else "right")
    for name, est, se, mv, ok in zip(result.names, result.estimate, result.std_error, result.model_value, result.excited):
        table.add_row(name, f"{est:.6g}", f"{se:.3g}", f"{mv:.6g}", "yes" if ok else "[bold red]NO[/bold red]")
    console.print(table)
    s = result.settings
    console.print(f"  • condition number {result.condition_number:.3g}; filter: zero-phase Butterworth order {s.order} at "
                  f"{s.cutoff:.3g} Hz ({s.reason}); {s.edge} samples dropped at each end", highlight=False)
    _print_fits(result, held_fits)
