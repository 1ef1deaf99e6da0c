"""``rovo estimate``: the velocity estimate of a log, by a named estimator or the truth-free choice (``auto``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import typer

from rovo.cli.common import (app, console, fail, in_option_terms, parse_floats, ascii_int, writes_output, parse_names, _short,
                             UrdfArmature, UrdfDamping)
from rovo.cli.arms import (report_repair, warn_armature_from_log)
from rovo.cli.batch import plan_batch, run_batch
from rovo.cli.estimate_io import check_also_written, check_plot, draw_estimate, output_is_folder, read_estimate_input, write_estimate
from rovo.cli.selection_io import Keep, choose, print_json
from rovo.cli.transmission import TransmissionFile, estimate_arm_or_driven


# the library's argument names as the commands' options, for its error messages (in_option_terms)
ESTIMATE_OPTIONS = {"K": "--K", "K_f": "--Kf", "method": "--method", "discretisation": "--discretisation",
                    "damping": "--damping", "armature": "--armature"}


def parse_candidates(text: str | None) -> list[str] | None:
    """``--candidates``: registered estimators, comma-separated (``None``: the selection's default)."""
    from rovo.observers import REGISTRY

    names = parse_names(text, "--candidates")
    unknown = [name for name in names or () if name not in REGISTRY]
    if unknown:
        fail(f"--candidates: {', '.join(unknown)} {'is not a registered estimator' if len(unknown) == 1 else 'are not registered estimators'}"
             f" (registered: {', '.join(REGISTRY)})")
    return names


def estimator_keywords(spec, params: list[str], aliases: dict[tuple[str, str], str | None]) -> dict:
    """The keywords of ``--param NAME=VALUE`` items and of the alias options for the estimator ``spec``.

    ``aliases`` maps ``(keyword, option)``, e.g. ``("K_f", "--Kf")``, to the option's text.
    """
    given = {}
    items = [item.partition("=") for item in params or []]
    for name, sep, value in items:
        if not sep or not name.strip():
            fail(f"--param must be NAME=VALUE[,VALUE...], got {name + sep + value!r}")
    entries = [(n.strip(), f"--param {n.strip()}", v) for n, _, v in items]
    entries += [(name, option, v) for (name, option), v in aliases.items() if v is not None]
    shown = {}  # keyword -> how it was given, for a repeat's message
    for name, label, value in entries:
        text = f"{label}={value}" if label.startswith("--param") else f"{label} {value}"
        if name in given:
            fail(f"{name} is given twice, as {shown[name]} and as {text}: give it once")
        given[name] = spec.parse(name, value, label)
        shown[name] = text
    return given


def print_methods() -> None:
    """``rovo estimate --list-methods``: the registry with each method's needs and parameters."""
    from rovo.observers import REGISTRY

    for name, spec in REGISTRY.items():
        needs = ", ".join(k for k, v in (("model", spec.needs_model), ("torque", spec.needs_torque),
                                         ("contact force", spec.accepts_f_ext)) if v) or "positions only"
        notes = "".join(["" if spec.accepts_v0 else "; takes no --v0",
                         "; writes its estimate of the model's unknown parameters as theta_NAME columns"
                         if spec.parameter_estimate else ""])
        console.print(f"[bold]{name}[/bold]  {spec.summary}  (uses {needs}{notes})", highlight=False)
        for line in spec.describe():
            console.print(f"    {line}", highlight=False, markup=False)


@app.command()
@writes_output("output", inputs=("log", "logs", "urdf", "model_file"), folder=output_is_folder)
def estimate(
    ctx: typer.Context,
    log: Path = typer.Argument(None, help="CSV log t,q1..qn,tau1..taun (s, rad, N m), or a ROS bag of JointState (.bag, .db3, .mcap or a ROS 2 bag folder)."),
    logs: list[Path] = typer.Argument(None, help="More logs, folders of logs or patterns (logs/*.csv): with --out DIR, one estimate per log."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load) or a .urdf path."),
    model_file: Path = typer.Option(None, "--model-file", help="An identified model: the model.json of rovo identify --out (instead of --model/--urdf)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (instead of --model; needs rovo[urdf])."),
    damping: UrdfDamping = None,
    armature: UrdfArmature = None,
    method: str = typer.Option("observer", help="A registered estimator (see --list-methods), or auto: per joint, the estimator and parameters chosen from the log alone."),
    param: list[str] = typer.Option(None, "--param", help="NAME=VALUE[,VALUE...]: a parameter or option of the method (repeatable)."),
    K: str = typer.Option(None, "--K", help="Alias of --param K=...: observer gains, 1 or n values (1/s)."),
    K_f: str = typer.Option(None, "--Kf", help="Alias of --param K_f=...: filter gains, 1 or n values (1/s)."),
    discretisation: str = typer.Option(None, help="Alias of --param discretisation=...: auto | zoh | semi-implicit | euler."),
    output: Path = typer.Option(None, "-o", "--output", help="Output: a CSV t,<joint>.velocity,... (t,v1..vn where no joint is named; rad/s), or for a bag log a bag of the estimates (.bag, .db3, .mcap, or a name without suffix: a ROS 2 bag folder) with a JointState topic whose velocity is the estimate; written atomically; a FIFO or device (/dev/stdout, /dev/null) gets the CSV."),
    out_dir: Path = typer.Option(None, "--out", help="Many logs: the folder for one estimate per log, LOGNAME.csv (instead of -o); a log that fails is reported and the others go on; exit code 1 if any failed."),
    jobs: int = typer.Option(None, "--jobs", parser=ascii_int, help="--out: logs estimated at once, each in its own process (default 1)."),
    scheduler: str = typer.Option(None, "--scheduler", help="--out: run the logs on the Dask cluster whose scheduler is at this address (tcp://HOST:8786; needs rovo[cluster], and the logs at the same paths on every worker)."),
    list_methods: bool = typer.Option(False, "--list-methods", help="List the registered estimators and their parameters, and exit."),
    offline: bool = typer.Option(False, "--offline", help="Non-causal: velocity and acceleration from the whole log (columns t, v1..vn, a1..an) by a smoother (see --offline --list-methods), or auto (the default with --offline): per joint, the smoother of least truth-free error."),
    topic: str = typer.Option(None, "--topic", help="Bag: the JointState topic (default the only one)."),
    joints: str = typer.Option(None, "--joints", help="Bag: the joint names to read, in the model's order (default the URDF's joint names)."),
    repair: bool = typer.Option(False, "--repair", help="Drop repeated samples and put the timestamps on the tick grid: snapped where the jitter is the logger's, rebuilt where a PC stamped them on receipt; the changes are reported."),
    explain: bool = typer.Option(False, "--explain", help="--method auto: print, per joint, every method's truth-free estimated RMS error, best first."),
    trials: int = typer.Option(15, "--trials", parser=ascii_int, help="--method auto: parameter sets tried per model-based method (the model-free ones are searched per joint on their own grid)."),
    candidates: str = typer.Option(None, "--candidates", help="--method auto: the methods to choose from, comma-separated (default every registered one but adaptive)."),
    save_selection: Path = typer.Option(None, "--save-selection", help="--method auto: also write the choice (per joint the method, its parameters, its estimated error and bound, the log) to this JSON file."),
    selection: Path = typer.Option(None, "--selection", help="--method auto: use the choice of a --save-selection file instead of choosing again (the same estimates)."),
    as_json: bool = typer.Option(False, "--json", help="--method auto: print the choice as one JSON object on stdout instead of lines."),
    v0: str = typer.Option(None, "--v0", help="Initial velocity estimate, 1 or n values (rad/s; default 0), for the methods that start from one (see --list-methods)."),
    payload: str = typer.Option(None, "--payload", help="MASS[,CX,CY,CZ]: a point payload added to the model (kg; with --urdf at CX,CY,CZ m in the payload link's frame, default its origin). --urdf arms and puma560-2dof-payload."),
    locked_joints: str = typer.Option(None, "--locked-joints", help="--urdf: joints made fixed (at 0, or mid-range where 0 is outside their limits), comma-separated; --damping, --armature and --v0 then take values for the other joints. A CSV log holds the other joints' columns, or every joint's (the locked ones are dropped)."),
    plot: Path = typer.Option(None, "--plot", help="Also draw the estimate: per joint against the plain difference (and the log's own velocity), a zoom on the fastest motion, auto's ranking; .png, .svg or .html (self-contained) by the suffix."),
    estimated_topic: str = typer.Option(None, "--estimated-topic", help="Bag output: the topic of the estimates (default the input's topic + _estimated)."),
    transmission: TransmissionFile = None,
) -> None:
    """Estimate joint velocities from a logged run and write them as CSV."""
    if offline:  # rovo.cli.offline: a smoother of the whole log
        from rovo.cli.offline import offline as run_offline

        return run_offline(log, output, model, model_file, urdf, damping, armature, locked_joints, payload, method, param,
                           list_methods, topic, joints, repair, explain)
    if list_methods:
        print_methods()
        return
    batch = plan_batch(ctx, [log, *(logs or [])] if log is not None else [], output, out_dir, jobs, scheduler)
    if batch is not None:  # many logs (rovo.cli.batch); one log with -o is estimated here
        return run_batch(batch)
    if log is None or output is None:
        fail("give a LOG file and -o OUTPUT.csv (or --list-methods)")
    locked = parse_names(locked_joints, "--locked-joints")
    out = Outputs(output, check_plot(plot, (log, urdf, model_file, output)), estimated_topic,
                  armature is None and transmission is None and (urdf is not None or str(model).lower().endswith(".urdf")))
    given = model is not None or urdf is not None or model_file is not None or transmission is not None
    if not given:
        refuse_model_options(damping, armature, payload, locked_joints)
    if method == "auto":
        refuse_named_options(param, K, K_f, discretisation, v0)
        arm, all_joints = estimate_arm_or_driven(transmission, model_file, model, urdf, damping, armature, locked, payload) if given else (None, None)
        return estimate_auto(log, out, arm, topic, joints, repair, explain, trials, candidates, all_joints,
                             Keep(check_also_written("--save-selection", save_selection,
                                                     (log, urdf, model_file, output, plot, selection)), selection, as_json))
    if explain or candidates is not None or save_selection or selection or as_json:
        fail("--explain, --candidates, --save-selection, --selection and --json apply only with --method auto")
    if not given:
        refuse_without_model(method)
    spec, keywords = method_keywords(method, param, K, K_f, discretisation, v0)
    arm, all_joints = estimate_arm_or_driven(transmission, model_file, model, urdf, damping, armature, locked, payload, spec) if given else (None, None)
    start = parse_v0(v0, arm.n_dof) if arm is not None else parse_floats(v0, "--v0") and v0
    estimate_named(log, out, arm, spec, keywords, start, topic, joints, repair, all_joints)


class Outputs(NamedTuple):
    """What ``rovo estimate`` writes: ``-o``, ``--plot``, ``--estimated-topic``; and whether to look for motor-side torque."""

    output: Path
    plot: Path | None
    topic: str | None
    armature_check: bool


def model_free_methods() -> list[str]:
    """The registered estimators that need no model."""
    from rovo.observers import REGISTRY

    return [name for name, spec in REGISTRY.items() if not spec.needs_model]


def refuse_without_model(method: str) -> None:
    """Without ``--model``/``--urdf``/``--model-file``: a model-based ``--method`` is an error naming the options."""
    from rovo.observers import REGISTRY

    if method in REGISTRY and REGISTRY[method].needs_model:
        fail(f"--method {method} needs a model of the arm: give --model NAME, --urdf PATH or --model-file FILE "
             f"(or a model-free method: {', '.join(model_free_methods())})")


def refuse_model_options(damping, armature, payload, locked_joints) -> None:
    """Without ``--model``/``--urdf``/``--model-file``: none of the options that change a model."""
    for option, value in (("--damping", damping), ("--armature", armature), ("--payload", payload),
                          ("--locked-joints", locked_joints)):
        if value is not None:
            fail(f"{option} changes the arm's model: give --model NAME, --urdf PATH or --model-file FILE with it")


def refuse_named_options(param, K, K_f, discretisation, v0) -> None:
    """``--method auto``: none of the options of a named method."""
    if param or K is not None or K_f is not None or discretisation is not None:
        fail("--method auto chooses the parameters itself: give no --param, --K, --Kf or --discretisation")
    if v0 is not None:
        fail("--v0 applies to a named --method, not to auto (its choice may be an estimator that takes no initial velocity)")


def method_keywords(method: str, param, K, K_f, discretisation, v0):
    """The registered estimator ``method`` (resolved once, here) and its keywords from ``--param`` and the alias options, checked."""
    from rovo.observers import get

    try:
        spec = get(method)
        keywords = estimator_keywords(spec, param, {("K", "--K"): K, ("K_f", "--Kf"): K_f,
                                                    ("discretisation", "--discretisation"): discretisation})
    except ValueError as exc:
        fail(str(exc))
    if v0 is not None and not spec.accepts_v0:
        fail(f"--v0: method {method!r} takes no initial velocity (its estimate is a function of the positions alone); give no --v0")
    try:
        return spec, spec.check_keywords(keywords)
    except ValueError as exc:  # a required parameter without an alias option is named as --param NAME
        fail(in_option_terms(str(exc), {**{p.name: f"--param {p.name}" for p in spec.parameters}, **ESTIMATE_OPTIONS}))


def read_for_estimate(log: Path, arm, topic, joints, repair: bool, all_joints, armature_check: bool):
    """The log of ``rovo estimate`` (:func:`rovo.cli.estimate_io.read_estimate_input`), repaired if asked."""
    source = read_estimate_input(log, arm, topic, joints, all_joints)
    if repair:
        source = source.repaired(report_repair(source.log))
    if armature_check and arm is not None:
        warn_armature_from_log(arm, source.log)
    return source


def estimate_named(log: Path, out: Outputs, arm, spec, keywords: dict, start, topic, joints, repair: bool,
                   all_joints: tuple[str, ...] | None) -> None:
    """``rovo estimate --method NAME``: the log read, the estimate written (:func:`rovo.observers.whole_log.estimate_log`)."""
    from rovo.logs.log import LogError
    from rovo.observers.whole_log import check_model_on_log, estimate_log

    try:
        source = read_for_estimate(log, arm, topic, joints, repair, all_joints, armature_check=False)
        data = source.log
        if arm is None and start:
            start = parse_v0(start, data.n_dof)
        if spec.needs_model:  # one torque residual serves both warnings
            residual = measured_residual(arm, data)
            if out.armature_check:
                warn_armature_from_log(arm, data, residual)
            check_model_on_log(arm, data)
            warn_if_model_misses_torque(arm, data, spec, residual)
        result = estimate_log(arm, data, spec.create(arm, data.n_dof, keywords), v0=start or None)
        columns = parameter_columns(spec, arm, result.extras)
        written = write_estimate(out.output, source, result.v_hat, extra=columns, topic=out.topic)
        if out.plot is not None:
            draw_estimate(out.plot, source, result.v_hat, spec.name)
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(in_option_terms(str(exc), ESTIMATE_OPTIONS))
    also = f", with the parameter estimates {', '.join(columns)}" if columns else ""
    console.print(f"wrote {written}{also}", highlight=False)


def measured_residual(arm, data):
    """The log's torque residual under ``arm`` (:func:`rovo.logs.torque_residual.torque_residual`), ``None`` if it cannot be measured."""
    from rovo.logs.torque_residual import torque_residual

    try:
        return torque_residual(arm, data)
    except ValueError:  # too short to filter: the warnings say what they can without it
        return None


def warn_if_model_misses_torque(arm, data, spec, residual=None) -> None:
    """A warning on stderr when the model explains less than ``1 − POOR_FIT`` of a joint's logged torque.

    A model-based estimate is then set by the model's error, whatever the gain
    (:func:`rovo.logs.torque_residual.poorly_explained_joints`); the warning
    names what helps: a model identified from the robot's own logs, the
    truth-free choice, or a method that estimates the missing torque.
    """
    import sys

    from rovo.logs.torque_residual import POOR_FIT, poorly_explained_joints

    missed = poorly_explained_joints(arm, data, residual=residual)
    if not missed:
        return
    names = arm.joint_names or tuple(f"joint {j + 1}" for j in range(arm.n_dof))
    where = ", ".join(f"{names[j]} {100 * r:.0f} %" for j, r in missed.items())
    cure = ("its disturbance state absorbs part of it" if spec.estimates_disturbance
            else "try a method that estimates the missing torque (--method ekf-disturbance or observer-dob)")
    sys.stderr.write(f"warning: the model {arm.name!r} misses more than {100 * POOR_FIT:.0f} % of the logged torque "
                     f"(RMS residual over RMS torque: {where}; see rovo inspect --model); a model-based estimate "
                     f"will be off by the model's error: identify a model from this robot's logs (rovo identify, then "
                     f"--model-file), let --method auto choose, or {cure}\n")


def parse_v0(text: str | None, n: int) -> list[float] | None:
    """``--v0``: 1 value (every joint) or ``n``, finite (rad/s)."""
    values = parse_floats(text, "--v0")
    if values is None:
        return None
    if not all(map(math.isfinite, values)):
        fail(f"--v0 must be finite numbers (rad/s), got {text!r}")
    if len(values) not in (1, n):
        fail(f"--v0 must have 1 or {n} values (one per joint), got {len(values)}: {text!r}")
    return values * n if len(values) == 1 else values


def parameter_columns(spec, arm, extras: dict) -> dict:
    """The output columns ``theta_<name>`` of an estimator that estimates the model's unknown parameters (else none)."""
    if not spec.parameter_estimate:
        return {}
    estimate = extras[spec.parameter_estimate]
    return {f"theta_{name}": estimate[:, k] for k, name in enumerate(arm.unknown)}


def estimate_auto(log: Path, out: Outputs, arm, topic, joints, repair: bool, explain: bool, trials: int,
                  candidates: str | None = None, all_joints: tuple[str, ...] | None = None, keep: Keep = Keep()) -> None:
    """``rovo estimate --method auto``: the truth-free choice per joint (:mod:`rovo.tuning.truth_free`), or a kept one."""
    from rovo.logs.log import LogError

    if trials < 1:
        fail(f"--trials must be >= 1, got {trials}")
    methods = parse_candidates(candidates)
    if arm is None:
        refuse_model_based(methods)
    try:
        source = read_for_estimate(log, arm, topic, joints, repair, all_joints, out.armature_check)
        data = source.log
        sel = choose(arm, data, source, trials, methods, keep, log)
        v = sel.estimate(data)
        written = write_estimate(out.output, source, v, topic=out.topic)
        if out.plot is not None:
            draw_estimate(out.plot, source, v, "auto", sel)
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(str(exc))
    if keep.json:
        return print_json(sel, data, log, out.output)
    for c in sel.choices:
        params = ", ".join(f"{k}={_short(v[c.joint] if isinstance(v, list) and len(v) == sel.n_dof else v)}"
                           for k, v in c.keywords.items())
        console.print(f"{c.name}: {c.method} ({params}), {c.describe()}", highlight=False, markup=False)
    if explain:
        console.print("ranking per joint, estimated RMS error against the log's own forward reference:", highlight=False)
        for line in sel.explain():
            console.print(f"  {line}", highlight=False, markup=False)
    if arm is None:
        console.print(without_model_note(sel), highlight=False, markup=False)
    console.print(f"wrote {written} (selection {sel.seconds:.1f} s)", highlight=False)


def refuse_model_based(methods: list[str] | None) -> None:
    """``--method auto`` without a model: ``--candidates`` may name only model-free methods."""
    from rovo.observers import get

    needing = [m for m in methods or () if get(m).needs_model]
    if needing:
        fail(f"--candidates: {', '.join(needing)} need{'s' if len(needing) == 1 else ''} a model of the arm: give "
             "--model NAME, --urdf PATH or --model-file FILE, or leave them out")


def without_model_note(sel) -> str:
    """What a model would add to a choice made without one."""
    from rovo.observers import REGISTRY
    from rovo.tuning.truth_free import DEFAULT_EXCLUDED

    based = [name for name, spec in REGISTRY.items() if spec.needs_model and name not in DEFAULT_EXCLUDED]
    return (f"no model: ranked the model-free methods only ({', '.join(sel.scores())}); a model (--model NAME, "
            f"--urdf PATH or --model-file FILE) would add {', '.join(based)}, which predict the motion from the "
            "logged torque and so can follow it with less lag at the same noise where the model is right")
