"""The ``rovo`` command line: a thin layer over the library.

Bad input ends with a one-line error on stderr and exit code 2; Ctrl-C with
``interrupted`` and exit code 130 (:mod:`rovo._util.interrupts`). Outputs are
checked before a command starts work and written atomically
(:mod:`rovo._util.atomic`, :func:`writes_output`).
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import math
import os
import re
import shutil
import sys
import time
from pathlib import Path

import typer
from rich import box
from rich.console import Console
from rich.table import Table
from rich.text import Text

from rovo._util import strict_json
from rovo._util.checks import integer_from_text, number_from_text
from rovo._util.atomic import OutputError, atomic_directory, check_not_input, check_output_path, output_kind, write_text

# plain (Click) help: brackets stay literal ("rovo[urdf]", which Rich markup would eat), and the help starts in a
# third of the time of Rich's formatting
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  context_settings={"max_content_width": 100}, help="Reduced-order velocity observers for robot arms.")
# a fixed width when piped, so tables are not squeezed to 80 columns
console = Console() if sys.stdout.isatty() else Console(width=120)
# spinners only on a terminal: elsewhere Rich leaves a blank line on stderr
errors = Console(stderr=True, quiet=not sys.stderr.isatty())


def fail(message: str) -> None:
    """Print a one-line error and exit with code 2."""
    sys.stderr.write(f"error: {message}\n")
    raise typer.Exit(code=2)


# the library's argument names as the commands' options, for its error messages (in_option_terms)
ESTIMATE_OPTIONS = {"K": "--K", "K_f": "--Kf", "method": "--method", "discretisation": "--discretisation",
                    "damping": "--damping", "armature": "--armature"}
STABILITY_OPTIONS = {"K": "--K", "K_p": "--Kp", "K_d": "--Kd", "Kp": "--Kp", "Kd": "--Kd", "kd": "--Kd", "gamma": "--gamma",
                     "beta": "--beta", "vmax": "--vmax", "directions": "--directions", "horizon": "--horizon",
                     "dt": "--dt", "r_max": "--r-max"}
TUNE_OPTIONS = {"method": "--method", "n_trials": "--n-trials", "seeds": "--seeds"}
IDENTIFY_OPTIONS = {"params": "--params", "method": "--method", "forgetting": "--forgetting", "cutoff": "--cutoff",
                    "damping": "--damping", "armature": "--armature", "n_logs": "--logs"}


def in_option_terms(message: str, options: dict[str, str]) -> str:
    """A library error message with its argument names as the command's options.

    ``"K_f must be positive"`` -> ``"--Kf must be positive"``; a quoted value
    after a name becomes the option's argument (``"method 'difference'"``,
    ``"discretisation='zoh'"`` -> ``"--method difference"``,
    ``"--discretisation zoh"``). Names are matched as whole words.
    """
    names = "|".join(sorted(map(re.escape, options), key=len, reverse=True))
    pattern = re.compile(rf"(?<![\w.\-'])({names})(?![\w'])(?:(=| )'([^']*)')?")

    def replace(match: re.Match) -> str:
        option = options[match.group(1)]
        return f"{option} {match.group(3)}" if match.group(3) is not None else option

    return pattern.sub(replace, message)


def warn_without_armature(armature: str | None, model: str | None, urdf: Path | None) -> None:
    """A warning on stderr when a URDF arm (``--urdf``, or ``--model`` naming a .urdf file) is loaded without ``--armature``."""
    if armature is None and (urdf is not None or str(model).lower().endswith(".urdf")):
        sys.stderr.write("warning: no --armature: the URDF arm gets no motor inertia, which for a geared arm "
                         "underestimates H and makes a damped arm stiffer than it is; give the motors' reflected "
                         "inertia (kg m^2) if known\n")


def parse_floats(text: str | None, option: str) -> list[float] | None:
    """``"20,20"`` -> ``[20.0, 20.0]`` (ASCII decimal or scientific notation, finite); an error naming ``option`` otherwise."""
    if text is None:
        return None
    try:
        return [number_from_text(x, option) for x in text.split(",")]
    except ValueError as exc:
        if "must be finite" in str(exc):
            fail(f"{option} must be finite numbers, got {text!r}")
        fail(f"{option} must be comma-separated numbers (in ASCII decimal or scientific notation), got {text!r}")


def ascii_int(text: str) -> int:
    """An integer option's value: ASCII digits only (``int`` also reads ``1_0`` and other scripts' digits)."""
    return text if isinstance(text, int) else integer_from_text(text, "the value")


def ascii_float(text: str) -> float:
    """A number option's value: ASCII decimal or scientific notation, finite."""
    return text if isinstance(text, float) else number_from_text(text, "the value")


def require_logs(logs, synthesis_options: dict) -> None:
    """Analysis mode of a command with ``--synthesize``: no synthesis option given, at least one log."""
    given = [option for option, value in synthesis_options.items() if value is not None]
    if given:
        fail(f"{given[0]} applies only with --synthesize")
    if not logs:
        fail("give at least one LOG file (or --synthesize --out DIR)")


FORCE_HELP = ("Replace a read-only output, or a symbolic link given as the output (the link itself, not what it points "
              "to). A FIFO or device (/dev/null, /dev/stdout) is written into directly, without --force; a socket or "
              "block device is refused.")


def _files(values) -> list[Path]:
    """The paths occupied by the inputs among parameter values that are a path, a list of paths or ``None``.

    A ROS 2 bag's storage file brings its folder (:func:`rovo.logs.readers.footprint`).
    """
    from rovo.logs.readers import footprint

    out = []
    for value in values:
        for path in [] if value is None else list(value) if isinstance(value, (list, tuple)) else [value]:
            out += footprint(path)
    return out


def _status_to_stderr_if_stdout(path: Path) -> None:
    """Send the command's status lines to stderr when its output is the process's standard output."""
    try:
        same = os.path.samestat(os.stat(path), os.fstat(sys.stdout.fileno()))
    except (OSError, ValueError, AttributeError):
        return
    if same:
        console.file = sys.stderr


def writes_output(option: str, *, inputs: tuple[str, ...] = (), folder: bool = False):
    """Decorate a command that writes to its parameter ``option``: add ``--force``, check the path first.

    Before the command runs, a given output path is checked by
    :func:`rovo._util.atomic.check_output_path` against the command's input files
    (the parameters named in ``inputs``); a refused path, and an
    :class:`~rovo._util.atomic.OutputError` raised while the command writes, end
    with a one-line error and exit code 2.

    Parameters
    ----------
    option : str
        Name of the command's parameter holding the output path.
    inputs : tuple of str
        Names of the parameters holding input paths (a path, a list or ``None``).
    folder : bool
        The output is a folder (written by :func:`rovo._util.atomic.atomic_directory`).
    """

    def decorate(command):
        signature = inspect.signature(command, eval_str=True)
        force_option = inspect.Parameter("force", inspect.Parameter.KEYWORD_ONLY, annotation=bool,
                                         default=typer.Option(False, "--force", help=FORCE_HELP))

        @functools.wraps(command)
        def wrapper(*args, force: bool = False, **kwargs):
            try:
                if kwargs.get(option) is not None:
                    path = check_output_path(kwargs[option], _files(kwargs.get(name) for name in inputs),
                                             force=force, directory=folder)
                    if output_kind(path) == "stream":
                        _status_to_stderr_if_stdout(path)
                return command(*args, **kwargs)
            except OutputError as exc:
                fail(str(exc))

        wrapper.__signature__ = signature.replace(parameters=[*signature.parameters.values(), force_option])
        return wrapper

    return decorate


def non_negative(value: int | None, option: str) -> None:
    """Refuse a negative seed given as ``option`` (NumPy's generators take seeds >= 0)."""
    if value is not None and value < 0:
        fail(f"{option} must be >= 0, got {value}")


def _version(value: bool) -> None:
    if value:
        from rovo import __version__

        sys.stdout.write(f"rovo {__version__}\n")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print rovo's version and exit."),
) -> None:
    pass


#: Most seeds one run takes (each is a whole simulation of every method).
MAX_SEEDS = 10_000


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"0-3,7"`` -> ``[0, 1, 2, 3, 7]``: comma-separated seeds and inclusive ranges; an error naming ``option`` otherwise.

    At most :data:`MAX_SEEDS` seeds.
    """
    ranges = []
    for item in text.split(","):
        lo, dash, hi = item.strip().partition("-")
        try:
            first = integer_from_text(lo, option)
            last = integer_from_text(hi, option) if dash else first
        except ValueError:
            fail(f"{option} must be seeds and ranges like 0-19 or 0,3,5, got {text!r}")
        if first < 0 or last < first:
            fail(f"{option}: a range must go up from a seed >= 0, got {item.strip()!r}")
        ranges.append((first, last))
    count = sum(last - first + 1 for first, last in ranges)
    if count > MAX_SEEDS:
        fail(f"{option} names {count:,} seeds; a run takes at most {MAX_SEEDS:,} (each seed is a whole simulation)")
    return list(dict.fromkeys(s for first, last in ranges for s in range(first, last + 1)))


def _rich_table(t) -> Table:
    """A :class:`rovo.studies.tables.Table` for the terminal, first column left-aligned, the rest right."""
    table = Table(title=Text(t.title), title_justify="left", box=box.SIMPLE_HEAD)
    first = max([len(t.header[0]), *(len(row[0]) for row in t.rows)])
    for k, h in enumerate(t.header):
        table.add_column(Text(h), justify="left" if k == 0 else "right", min_width=first if k == 0 else None,
                         no_wrap=k == 0, overflow="fold")
    for row in t.rows:
        table.add_row(*map(Text, row))
    return table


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


@app.command("models")
def list_models() -> None:
    """List the built-in models and the example-robot-data arms (loaded with --urdf, needs rovo[urdf])."""
    from rovo import models
    from rovo.models.urdf.robots import EXAMPLE_ROBOTS, example_robot_data_dir

    table = Table(title="Built-in models (--model NAME)", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("model", "joints", "description"):
        table.add_column(h, justify="right" if h == "joints" else "left", no_wrap=h == "model")
    for name, factory in models.REGISTRY.items():
        summary = " ".join((factory.__doc__ or "").strip().split("\n\n")[0].replace("``", "").split())
        table.add_row(name, str(factory().n_dof), Text(summary))
    console.print(table, highlight=False)
    try:
        root = example_robot_data_dir()
    except ImportError:
        root = None
    table = Table(title="example-robot-data arms (--urdf PATH, needs rovo[urdf])", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("arm", "URDF under robots/", "installed"):
        table.add_column(h, no_wrap=True)
    for name, rel in EXAMPLE_ROBOTS.items():
        table.add_row(name, rel, "yes" if root and (root / rel).is_file() else "no")
    console.print(Text(table.title), highlight=False)
    table.title = None
    console.print(table, highlight=False)
    console.print(f"  robots/ is {root}" if root else "  example-robot-data is not installed: pip install 'rovo[urdf]'",
                  highlight=False, markup=False)
    console.print("  The path of an arm: python3 -c \"from rovo.models.urdf import example_robot; print(example_robot('ur5'))\"",
                  highlight=False, markup=False)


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
    quiet: bool = typer.Option(False, "--quiet", help="No progress on stderr."),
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
        finished = run_experiments(names, seed_list, quick=quick, jobs=jobs, folder=build, progress=progress)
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


def load_arm(model: str | None, urdf: Path | None, damping: str | None, armature: str | None,
             locked_joints: list[str] | None = None):
    """The arm of a command taking ``--model NAME`` or ``--urdf PATH`` (with ``--damping``, ``--armature``, ``--locked-joints``)."""
    from rovo import models

    if (model is None) == (urdf is None):
        fail("give exactly one of --model NAME and --urdf PATH")
    if urdf is None and (damping is not None or armature is not None):
        fail("--damping and --armature apply only with --urdf")
    if urdf is None and locked_joints is not None:
        fail("--locked-joints applies only with --urdf PATH")
    one_or_all = lambda values: values[0] if values is not None and len(values) == 1 else values  # noqa: E731
    try:
        if model is not None:
            return models.load(model)
        options = {"damping": one_or_all(parse_floats(damping, "--damping")),
                   "armature": one_or_all(parse_floats(armature, "--armature")), "locked_joints": locked_joints}
        arm = models.from_urdf(urdf, **{k: v for k, v in options.items() if v is not None})
        warn_without_armature(armature, model, urdf)
        return arm
    except (ValueError, ImportError) as exc:
        fail(in_option_terms(str(exc), {"locked_joints": "--locked-joints", "damping": "--damping", "armature": "--armature"}))


def parse_names(text: str | None, option: str) -> list[str] | None:
    """``"a, b"`` -> ``["a", "b"]``; an error naming ``option`` for an empty or repeated name."""
    if text is None:
        return None
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        fail(f"{option} must be names, comma-separated, got {text!r}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        fail(f"{option} names {', '.join(repeated)} more than once")
    return names


def parse_candidates(text: str | None) -> list[str] | None:
    """``--candidates``: registered estimators, comma-separated (``None``: the selection's default)."""
    from rovo.observers import REGISTRY

    names = parse_names(text, "--candidates")
    unknown = [name for name in names or () if name not in REGISTRY]
    if unknown:
        fail(f"--candidates: {', '.join(unknown)} {'is not a registered estimator' if len(unknown) == 1 else 'are not registered estimators'}"
             f" (registered: {', '.join(REGISTRY)})")
    return names


def read_input(path: Path, arm, topic: str | None, joints: str | None, all_joints: tuple[str, ...] | None = None):
    """A log of any kind (CSV, ROS bag) for ``arm``; ``--joints`` names the joints of a bag in the model's order.

    ``all_joints`` are the URDF's moving joints when ``--locked-joints``
    removed some from ``arm``: a CSV log may then hold the remaining joints'
    columns or all of them, in that order, and the locked joints' columns
    are dropped (a warning says if they are far from where the model locks
    them). A bag's joints are matched by name, so its locked joints are
    ignored.
    """
    from rovo.logs.bags import is_bag
    from rovo.logs.readers import read_any

    target = arm
    if joints is not None:
        target = parse_names(joints, "--joints")
        if len(target) != arm.n_dof:
            fail(f"--joints must name {arm.n_dof} joints (the model's), got {len(target)}: {joints!r}")
    if all_joints is None or is_bag(path):
        return read_any(path, target, topic=topic)
    return read_with_locked_columns(path, arm, all_joints)


#: Largest distance of a locked joint's logged position from where the model locks it (rad, or m) without a warning.
LOCKED_TOLERANCE = 1e-2


def read_with_locked_columns(path: Path, arm, all_joints: tuple[str, ...]):
    """A CSV log of ``arm`` (some of whose joints are locked) with its remaining joints' columns or all of them."""
    from rovo.logs.log import Log, LogError
    from rovo.logs.csv import read_log
    from rovo.logs.readers import log_joint_names

    count = len(log_joint_names(path))
    if count == arm.n_dof:
        return read_log(path, count)
    if count != len(all_joints):
        raise LogError(f"{path}: the log has {count} joint{'s' if count > 1 else ''} (q1..q{count}), but with "
                       f"--locked-joints the arm has {arm.n_dof} ({', '.join(arm.joint_names)}) and the URDF "
                       f"{len(all_joints)}: a log holds either, in that order")
    full = read_log(path, count)
    far = []
    for k, name in enumerate(all_joints):
        if name not in arm.joint_names:
            where = arm.locked_joints[name]
            off = float(abs(full.q[:, k] - where).max())
            if off > LOCKED_TOLERANCE:
                far.append(f"{name} (column q{k + 1}) is up to {off:.3g} away from where the model locks it, {where:.6g}")
    if far:
        sys.stderr.write(f"warning: --locked-joints: in the log, {'; '.join(far)} (rad, or m for a prismatic joint); "
                         "the model's kinematics are then not the arm's\n")
    keep = [all_joints.index(name) for name in arm.joint_names]
    return Log(full.t, full.q[:, keep], full.tau[:, keep])


def report_repair(data):
    """``--repair``: the repaired log, with one line per change printed."""
    from rovo.logs.repair import repair_log

    result = repair_log(data)
    for line in result.changes():
        console.print(f"repair: {line}", highlight=False)
    return result.log


def load_model_file(path: Path, model: str | None, urdf: Path | None, damping: str | None, armature: str | None,
                    locked_joints: list[str] | None = None):
    """The identified arm of ``--model-file`` (alone), else the arm of ``--model``/``--urdf``."""
    if path is None:
        return load_arm(model, urdf, damping, armature, locked_joints)
    if model is not None or urdf is not None or damping is not None or armature is not None or locked_joints is not None:
        fail("--model-file gives the whole arm; give no --model, --urdf, --damping, --armature or --locked-joints with it")
    from rovo.models import load_identified

    try:
        return load_identified(path)
    except (ValueError, ImportError) as exc:
        fail(str(exc))


def estimator_keywords(method: str, params: list[str], aliases: dict[tuple[str, str], str | None]) -> dict:
    """The keywords of ``--param NAME=VALUE`` items and of the alias options for ``method``.

    ``aliases`` maps ``(keyword, option)``, e.g. ``("K_f", "--Kf")``, to the option's text.
    """
    from rovo.observers import get

    spec = get(method)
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
@writes_output("output", inputs=("log", "urdf", "model_file"))
def estimate(
    log: Path = typer.Argument(None, help="CSV log t,q1..qn,tau1..taun (s, rad, N m), or a ROS bag of JointState (.bag, .db3, .mcap or a ROS 2 bag folder)."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load) or a .urdf path."),
    model_file: Path = typer.Option(None, "--model-file", help="An identified model: the model.json of rovo identify --out (instead of --model/--urdf)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (instead of --model; needs rovo[urdf])."),
    damping: str = typer.Option(None, "--damping", help="--urdf: joint damping, 1 or n values (N m s/rad; default the URDF's)."),
    armature: str = typer.Option(None, "--armature", help="--urdf: motor inertia, 1 or n values (kg m^2; default 0)."),
    method: str = typer.Option("observer", help="A registered estimator (see --list-methods), or auto: per joint, the estimator and parameters chosen from the log alone."),
    param: list[str] = typer.Option(None, "--param", help="NAME=VALUE[,VALUE...]: a parameter or option of the method (repeatable)."),
    K: str = typer.Option(None, "--K", help="Alias of --param K=...: observer gains, 1 or n values (1/s)."),
    K_f: str = typer.Option(None, "--Kf", help="Alias of --param K_f=...: filter gains, 1 or n values (1/s)."),
    discretisation: str = typer.Option(None, help="Alias of --param discretisation=...: auto | zoh | semi-implicit | euler."),
    output: Path = typer.Option(None, "-o", "--output", help="Output CSV t,v1..vn (rad/s), written atomically; a FIFO or device (/dev/stdout, /dev/null) is written into directly."),
    list_methods: bool = typer.Option(False, "--list-methods", help="List the registered estimators and their parameters, and exit."),
    topic: str = typer.Option(None, "--topic", help="Bag: the JointState topic (default the only one)."),
    joints: str = typer.Option(None, "--joints", help="Bag: the joint names to read, in the model's order (default the URDF's joint names)."),
    repair: bool = typer.Option(False, "--repair", help="Drop repeated samples and snap the timestamps to the tick grid where the jitter is the logger's; the changes are reported."),
    explain: bool = typer.Option(False, "--explain", help="--method auto: print, per joint, every method's truth-free estimated RMS error, best first."),
    trials: int = typer.Option(15, "--trials", parser=ascii_int, help="--method auto: tuning trials per method."),
    candidates: str = typer.Option(None, "--candidates", help="--method auto: the methods to choose from, comma-separated (default every registered one but adaptive)."),
    v0: str = typer.Option(None, "--v0", help="Initial velocity estimate, 1 or n values (rad/s; default 0), for the methods that start from one (see --list-methods)."),
    payload: str = typer.Option(None, "--payload", help="MASS[,CX,CY,CZ]: a point payload added to the model (kg; with --urdf at CX,CY,CZ m in the payload link's frame, default its origin). --urdf arms and puma560-2dof-payload."),
    locked_joints: str = typer.Option(None, "--locked-joints", help="--urdf: joints made fixed (at 0, or mid-range where 0 is outside their limits), comma-separated; --damping, --armature and --v0 then take values for the other joints. A CSV log holds the other joints' columns, or every joint's (the locked ones are dropped)."),
) -> None:
    """Estimate joint velocities from a logged run and write them as CSV."""
    from rovo.logs.log import LogError
    from rovo.logs.csv import write_velocities
    from rovo.observers import get
    from rovo.observers.whole_log import check_model_on_log, estimate_log

    if list_methods:
        print_methods()
        return
    if log is None or output is None:
        fail("give a LOG file and -o OUTPUT.csv (or --list-methods)")
    locked = parse_names(locked_joints, "--locked-joints")
    if method == "auto":
        if param or K is not None or K_f is not None or discretisation is not None:
            fail("--method auto chooses the parameters itself: give no --param, --K, --Kf or --discretisation")
        if v0 is not None:
            fail("--v0 applies to a named --method, not to auto (its choice may be an estimator that takes no initial velocity)")
        arm, all_joints = estimate_arm(model_file, model, urdf, damping, armature, locked, payload)
        return estimate_auto(log, output, arm, topic, joints, repair, explain, trials, candidates, all_joints)
    if explain or candidates is not None:
        fail("--explain and --candidates apply only with --method auto")
    try:
        keywords = estimator_keywords(method, param, {("K", "--K"): K, ("K_f", "--Kf"): K_f,
                                                      ("discretisation", "--discretisation"): discretisation})
    except ValueError as exc:
        fail(str(exc))
    spec = get(method)
    if v0 is not None and not spec.accepts_v0:
        fail(f"--v0: method {method!r} takes no initial velocity (its estimate is a function of the positions alone); give no --v0")
    try:
        spec.check_keywords(keywords)
    except ValueError as exc:  # a required parameter without an alias option is named as --param NAME
        fail(in_option_terms(str(exc), {**{p.name: f"--param {p.name}" for p in spec.parameters}, **ESTIMATE_OPTIONS}))
    arm, all_joints = estimate_arm(model_file, model, urdf, damping, armature, locked, payload, spec)
    start = parse_v0(v0, arm.n_dof)
    try:
        data = read_input(log, arm, topic, joints, all_joints)
        if repair:
            data = report_repair(data)
        if spec.needs_model:
            check_model_on_log(arm, data)
        result = estimate_log(arm, data, method, v0=start, **keywords)
        columns = parameter_columns(spec, arm, result.extras)
        write_velocities(output, data.t, result.v_hat, extra=columns)
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(in_option_terms(str(exc), ESTIMATE_OPTIONS))
    also = f", with the parameter estimates {', '.join(columns)}" if columns else ""
    console.print(f"wrote {len(data.t)} estimates to {output}{also}", highlight=False)


def estimate_arm(model_file, model, urdf, damping, armature, locked: list[str] | None, payload: str | None, spec=None):
    """The arm of ``rovo estimate`` with its locked joints and payload, and the URDF's joints before locking (or ``None``)."""
    all_joints = urdf_joints(urdf, locked)
    arm = load_model_file(model_file, model, urdf, damping, armature, locked)
    return with_payload_option(arm, payload, spec), all_joints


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


def with_payload_option(arm, text: str | None, spec=None):
    """``arm`` with the payload of ``--payload MASS[,CX,CY,CZ]`` (:func:`rovo.models.add_payload`).

    Refused where the estimator of ``spec`` estimates model parameters
    that the payload sets (on ``puma560-2dof-payload`` the adaptive
    observer estimates the payload mass ``a9`` itself).
    """
    from rovo.models import add_payload

    values = parse_floats(text, "--payload")
    if values is None:
        return arm
    if len(values) not in (1, 4):
        fail(f"--payload must be MASS or MASS,CX,CY,CZ (kg, then m), got {text!r}")
    try:
        loaded = add_payload(arm, values[0], values[1:] or None)
    except ValueError as exc:
        fail(f"--payload: {exc}")
    if spec is not None and spec.parameter_estimate:
        index = [arm.param_names.index(name) for name in arm.unknown]
        set_ = [name for name, k in zip(arm.unknown, index) if loaded.theta[k] != arm.theta[k]]
        if set_:
            fail(f"--payload sets {', '.join(set_)} of {arm.name!r}, which --method {spec.name} estimates itself "
                 "(from 0): give no --payload with it")
    return loaded


def urdf_joints(urdf: Path | None, locked: list[str] | None) -> tuple[str, ...] | None:
    """With ``--locked-joints``, the URDF's moving joints before locking (the columns of a log of every joint).

    Refuses a list that locks every joint.
    """
    if urdf is None or locked is None:
        return None
    from rovo.models.urdf import moving_joint_names

    try:
        names = moving_joint_names(urdf)
    except (ValueError, ImportError) as exc:
        fail(str(exc))
    if set(names) <= set(locked):
        fail(f"--locked-joints locks every moving joint of {urdf} ({', '.join(names)}): leave at least one")
    return names


def parameter_columns(spec, arm, extras: dict) -> dict:
    """The output columns ``theta_<name>`` of an estimator that estimates the model's unknown parameters (else none)."""
    if not spec.parameter_estimate:
        return {}
    estimate = extras[spec.parameter_estimate]
    return {f"theta_{name}": estimate[:, k] for k, name in enumerate(arm.unknown)}


def estimate_auto(log: Path, output: Path, arm, topic, joints, repair: bool, explain: bool, trials: int,
                  candidates: str | None = None, all_joints: tuple[str, ...] | None = None) -> None:
    """``rovo estimate --method auto``: the truth-free choice per joint (:mod:`rovo.tuning.truth_free`)."""
    from rovo.logs.log import LogError
    from rovo.logs.csv import write_velocities
    from rovo.tuning.truth_free import select_estimator

    if trials < 1:
        fail(f"--trials must be >= 1, got {trials}")
    try:
        data = read_input(log, arm, topic, joints, all_joints)
        if repair:
            data = report_repair(data)
        methods = parse_candidates(candidates)
        sel = select_estimator(arm, data, n_trials=trials, methods=methods)
        v = sel.estimate(data)
        write_velocities(output, data.t, v)
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(str(exc))
    for c in sel.choices:
        params = ", ".join(f"{k}={_short(v[c.joint] if isinstance(v, list) and len(v) == arm.n_dof else v)}"
                           for k, v in c.keywords.items())
        console.print(f"{c.name}: {c.method} ({params}), {c.describe()}", highlight=False, markup=False)
    if explain:
        console.print("ranking per joint, estimated RMS error against the log's own forward reference:", highlight=False)
        for line in sel.explain():
            console.print(f"  {line}", highlight=False, markup=False)
    console.print(f"wrote {len(data.t)} estimates to {output} (selection {sel.seconds:.1f} s)", highlight=False)


def _short(value) -> str:
    """A keyword's value for a report line: numbers to 4 significant digits."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_short(x) for x in value) + "]"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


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
    repair: bool = typer.Option(False, "--repair", help="Also repair the log (repeated samples dropped, timestamps snapped to the tick grid) and report every change."),
    output: Path = typer.Option(None, "-o", "--output", help="--repair: write the repaired log here (CSV t,q1..qn,tau1..taun), atomically; a FIFO or device (/dev/stdout) is written into directly."),
    as_json: bool = typer.Option(False, "--json", help="Print the findings as one JSON object only."),
) -> None:
    """Report a log's rate, jitter, repeated and dropped samples, encoder step, noise, torque range and (given a model) torque residual."""
    from rovo.logs.inspection import inspect_log
    from rovo.logs.log import LogError
    from rovo.logs.csv import write_log
    from rovo.logs.readers import log_joint_names, read_any
    from rovo.logs.repair import repair_log

    if output is not None and not repair:
        fail("-o writes the repaired log: give --repair with it")
    given = model is not None or urdf is not None or model_file is not None
    arm = load_model_file(model_file, model, urdf, damping, armature) if given else None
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


@app.command()
@writes_output("out", inputs=("logs",), folder=True)
def noise(
    logs: list[Path] = typer.Argument(None, help="Position logs with header t,q1..qn (s, rad), one ensemble per file."),
    band: str = typer.Option(None, help="Band edges lo,hi in Hz; lo is the separation cut-off (default 30 Hz to fs/2)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as one JSON object only."),
    out: Path = typer.Option(None, help="Folder for the figures and noise.json (with --synthesize: for the logs)."),
    synthesize: bool = typer.Option(False, "--synthesize", help="Write synthetic logs (smooth motion + white noise) to --out instead."),
    sigma_deg: float = typer.Option(None, "--sigma-deg", parser=ascii_float, help="--synthesize: per-sample noise sigma (deg) (default 0.0818)."),
    ensembles: int = typer.Option(None, parser=ascii_int, help="--synthesize: number of logs (default 20)."),
    rate: float = typer.Option(None, parser=ascii_float, help="--synthesize: sampling rate (Hz) (default 150)."),
    duration: float = typer.Option(None, parser=ascii_float, help="--synthesize: length of each log (s) (default 11)."),
    seed: int = typer.Option(None, parser=ascii_int, help="--synthesize: random seed (default 0)."),
    joints: int = typer.Option(None, parser=ascii_int, help="--synthesize: number of joints (default 2)."),
) -> None:
    """Characterise position-measurement noise (thesis Appendix A), or synthesize logs to try it on."""
    from rovo.logs import noise as nc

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
        non_negative(seed, "--seed")
        try:
            with atomic_directory(out) as build:
                paths = [out / p.name for p in nc.write_synthetic_logs(build, **settings)]
        except ValueError as exc:
            fail(str(exc))
        if as_json:
            sys.stdout.write(strict_json.dumps({"written": [str(p) for p in paths], **settings}) + "\n")
        else:
            console.print(f"wrote {len(paths)} logs to {out}", highlight=False)
        return
    require_logs(logs, options)
    edges = parse_floats(band, "--band")
    if edges is not None and len(edges) != 2:
        fail(f"--band must be two numbers lo,hi in Hz, got {band!r}")
    try:
        result = nc.characterise_files(logs, edges)
    except ValueError as exc:
        fail(str(exc))
    payload = result.to_json()
    if out is not None:
        from rovo.logs.noise_figures import write_figures

        try:
            with atomic_directory(out) as build:
                figures = [out / p.name for p in write_figures(result, build)]
                write_text(build / "noise.json", strict_json.dumps(payload, indent=1) + "\n")
        except OSError as exc:
            fail(f"{out}: cannot write the figures ({exc.strerror or exc})")
        payload["figures"] = [str(p) for p in figures]
    if as_json:
        sys.stdout.write(strict_json.dumps(payload) + "\n")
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
    theorem: int = typer.Option(..., "--theorem", parser=ascii_int, help="Theorem of the thesis, 1-6 (6 needs a model with kinematics, e.g. puma560-3dof-planar)."),
    K: str = typer.Option(..., "--K", help="Observer gains, comma-separated, 1 or n values (1/s)."),
    K_p: str = typer.Option(None, "--Kp", help="Position gains for theorems 2, 3, 5 (N m/rad); for theorem 6 the Cartesian G of (5.6) (N/m, N/m, N m/rad)."),
    K_d: str = typer.Option(None, "--Kd", help="Velocity gains for theorems 2, 3, 5 (N m s/rad); for theorem 6 the Cartesian B of (5.6) (N s/m, N s/m, N m s/rad); the theorems assume equal entries."),
    vmax: float = typer.Option(None, "--vmax", parser=ascii_float, help="Velocity bound: m_v >= |qdot| for theorems 1, 4; m_d >= |qdot_d| for 3, 5 (rad/s); m_d >= |xdot_v| (Cartesian, m/s and rad/s) for 6."),
    gamma: str = typer.Option(None, "--gamma", help="Adaptation gains (diagonal of Gamma) for theorems 4, 5 (default 5)."),
    beta: float = typer.Option(1e-6, "--beta", parser=ascii_float, help="The theorems' arbitrary constant beta > 0 (theorem 6 has none)."),
    strict_kd: bool = typer.Option(False, "--strict-kd", help="Reject unequal Kd instead of using the diagonal generalisation."),
    printed_constants: bool = typer.Option(False, "--printed-constants", help="Theorem 5 with the printed a, b, c (4.14b-d)."),
    empirical: bool = typer.Option(False, "--empirical", help="Also measure the region of attraction by simulation (theorems 1-5; 4-5 need unknown parameters, e.g. puma560-2dof-payload)."),
    directions: int = typer.Option(16, parser=ascii_int, help="Random directions of e(0) for --empirical."),
    horizon: float = typer.Option(5.0, parser=ascii_float, help="Length of each simulated run for --empirical (s)."),
    dt: float = typer.Option(0.001, parser=ascii_float, help="Sampling period of the simulated loop for --empirical (s)."),
    seed: int = typer.Option(0, parser=ascii_int, help="Seed of the directions for --empirical."),
    r_max: float = typer.Option(1000.0, "--r-max", parser=ascii_float, help="Largest norm of e(0) tried by --empirical."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON only."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress on stderr (--empirical)."),
) -> None:
    """Gain condition and region of attraction of Theorems 1-6, optionally against simulation (1-5)."""
    from rovo import models
    from rovo.analysis.stability_study import check_inputs, evaluate
    from rovo.studies.region import with_empirical

    labels = {"theorem": "--theorem", "K": "--K", "Kp": "--Kp", "Kd": "--Kd", "vmax": "--vmax", "gamma": "--gamma",
              "beta": "--beta", "empirical": "--empirical"}  # the study's messages name these options
    gains = {option: parse_floats(text, option) for option, text in (("--K", K), ("--Kp", K_p), ("--Kd", K_d), ("--gamma", gamma))}
    non_negative(seed, "--seed")
    if gamma is not None and theorem not in (4, 5):
        fail(f"--gamma applies to theorems 4 and 5 only (theorem {theorem} has no adaptation)")
    try:
        arm = models.load(model)
        inputs = check_inputs(arm, theorem, gains["--K"], gains["--Kp"], gains["--Kd"], vmax=vmax, gamma=gains["--gamma"],
                              beta=beta, unequal_kd="error" if strict_kd else "diagonal", empirical=empirical,
                              labels=labels)
        result = evaluate(arm, inputs, constants="printed" if printed_constants else "derived")
        if empirical:
            from rovo._util.progress import Progress, choose_mode

            with Progress(choose_mode(quiet)) as progress, progress.task("simulating the region of attraction", measured=False):
                result = with_empirical(result, arm, directions=directions, seed=seed, dt=dt, horizon=horizon, r_max=r_max)
    except (ValueError, FloatingPointError) as exc:
        fail(in_option_terms(str(exc), STABILITY_OPTIONS))
    if as_json:
        sys.stdout.write(strict_json.dumps(result.to_json()) + "\n")
        return
    _print_stability(result)


def _print_stability(result) -> None:
    from rovo.analysis import stability as st

    res, b, th = result.result, result.bounds, result.theorem
    fmt = lambda x: "inf" if x == float("inf") else f"{x:.4g}"  # noqa: E731
    table = Table(title=f"Theorem {th}: {st.TITLES[th]} — {result.model}", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("quantity", "value", "meaning"):
        table.add_column(h, justify="right" if h == "value" else "left")
    cart = th == 6
    rows = [
        ("m_l", b.m_l, "min eigenvalue of H_x = J⁻ᵀHJ⁻¹ over the non-singular workspace (Property 6)" if cart
         else "min eigenvalue of H(q) over the workspace (kg m²)"),
        ("m_u", b.m_u, "max eigenvalue of H_x (Property 6)" if cart else "max eigenvalue of H(q) (kg m²)"),
        ("m_c", b.m_c, "‖J⁻ᵀC(q,J⁻¹x)J⁻¹‖ ≤ m_c‖x‖ (Property 7)" if cart else "‖C(q,x)‖ ≤ m_c‖x‖ (2.13)"),
        ("m_f", b.m_f, "min eigenvalue of F_x = J⁻ᵀFJ⁻¹" if cart else "min eigenvalue of F (N m s/rad)"),
        ("sigma", result.sigma, "min over q of λ_min(J⁻ᵀ(KH + HK)J⁻¹)/2" if cart else "min over q of λ_min(KH + HK)/2"),
        ("p_l", res.p_l, "min eigenvalue of the Lyapunov weight P"),
        ("p_u", res.p_u, "max eigenvalue of P"),
        ("sigma needed", res.sigma_required, "the gain condition is sigma > this"),
        ("margin", res.margin, "sigma − sigma needed"),
    ]
    if cart:
        rows.append(("m_x", res.constants["m_x"], "‖H_x‖‖J⁻¹‖‖xdot_v‖ times the J̇ bound"))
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
    quiet: bool = typer.Option(False, "--quiet", help="No progress on stderr."),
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


@app.command("identify")
@writes_output("out", inputs=("logs", "holdout", "urdf"), folder=True)
def identify_command(
    logs: list[Path] = typer.Argument(None, help="Logs: CSV t,q1..qn,tau1..taun (s, rad, N m) or ROS bags of JointState."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (needs Pinocchio, the urdf extra)."),
    params: str = typer.Option(None, "--params", help="Parameters to estimate: model names, comma-separated, or base / payload / all."),
    method: str = typer.Option("batch", "--method", help="batch | recursive."),
    forgetting: float = typer.Option(None, "--forgetting", parser=ascii_float, help="--method recursive: forgetting factor in (0, 1] (default 1)."),
    cutoff: float = typer.Option(None, "--cutoff", parser=ascii_float, help="Low-pass cut-off (Hz); default chosen from the data."),
    damping: str = typer.Option(None, "--damping", help="--urdf: joint damping, 1 or n values (N m s/rad; default the URDF's)."),
    armature: str = typer.Option(None, "--armature", help="--urdf: motor inertia, 1 or n values (kg m^2; default 0)."),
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
    quiet: bool = typer.Option(False, "--quiet", help="No progress on stderr."),
) -> None:
    """Identify a model's parameters from logs of positions and torques (or synthesize logs to try it on)."""
    from rovo.identification import IdentificationError, identify, predict
    from rovo.logs.log import LogError
    from rovo.models import with_friction_offset
    from rovo._util.progress import Progress, choose_mode

    arm = with_friction_offset(load_arm(model, urdf, damping, armature))  # Coulomb friction and offsets can be estimated
    logs = logs or []
    synth_options = {"--logs": n_logs, "--duration": duration, "--rate": rate, "--sigma-deg": sigma_deg, "--seed": seed, "--set": set_}
    if synthesize:
        if logs or holdout:
            fail("--synthesize writes logs; give no LOG files (or --holdout) with it")
        if out is None:
            fail("--synthesize needs --out DIR for the logs")
        for option, value in (("--params", params), ("--cutoff", cutoff), ("--forgetting", forgetting)):
            if value is not None:
                fail(f"{option} applies to the identification, not to --synthesize")
        _synthesize_excitation(arm, out, as_json, n_logs=n_logs, duration=duration, rate=rate, sigma_deg=sigma_deg,
                               seed=seed, set_=set_)
        return
    require_logs(logs, synth_options)
    if params is None:
        fail(f"--params is required: names of {arm.name!r} ({', '.join(arm.param_names[:12])}{', ...' if len(arm.param_names) > 12 else ''}) or base / payload / all")
    if method not in ("batch", "recursive"):
        fail(f"--method must be batch or recursive, got {method!r}")
    if forgetting is not None and method != "recursive":
        fail("--forgetting applies to --method recursive only")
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
    payload = result.to_json()
    payload["holdout_relative_rms_error"] = {f.name: f.relative_rms_error.tolist() for f in held_fits}
    folder = out
    if folder is None and not as_json:
        folder = Path("runs") / f"identify-{arm.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if folder is not None:
        _write_identification(result, held_fits, payload, folder)
    if as_json:
        sys.stdout.write(strict_json.dumps(payload) + "\n")
        return
    _print_identification(arm, result, held_fits)
    console.print(f"results: {folder} (the identified model: {payload['model_file']}, for --model-file)", highlight=False)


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
        with atomic_directory(folder) as build:
            figures = write_figures(result, build, extra_fits=held_fits)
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
    for label, fits in (("fit", result.fits), ("held out", held_fits)):
        for fit in fits:
            console.print(f"  • {label} {fit.name}: RMS error {', '.join(f'{100 * e:.2g}' for e in fit.relative_rms_error)} % of the RMS torque", highlight=False)
    for note in result.notes:
        console.print(f"  note: {note}", highlight=False)
    for note in result.warnings:
        console.print(f"  [yellow]warning:[/yellow] {note}", highlight=False)
