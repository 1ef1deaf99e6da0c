"""``rovo estimate --offline``: velocity and acceleration from the whole log, by a named smoother or the truth-free choice."""

from __future__ import annotations

from pathlib import Path

from rovo.cli.common import console, fail, parse_names


def print_smoothers() -> None:
    """``rovo estimate --offline --list-methods``: the registered smoothers and their parameters."""
    from rovo.smoothers import SMOOTHERS

    console.print("auto  per joint, the smoother of least criterion V (a truth-free estimate of its velocity error)",
                  highlight=False, markup=False)
    for name, spec in SMOOTHERS.items():
        needs = "model, torque" if spec.needs_model else "positions only"
        console.print(f"{name}  {spec.summary}  (uses {needs})", highlight=False, markup=False)
        for line in spec.describe():
            console.print(f"    {line}", highlight=False, markup=False)


def offline_keywords(method: str, params: list[str] | None) -> dict:
    """The smoother's keywords from ``--param NAME=VALUE`` (none with ``auto``), checked."""
    from rovo.smoothers import get

    if method == "auto":
        if params:
            fail("--offline --method auto chooses the parameters itself: give no --param")
        return {}
    try:
        spec = get(method)
        given = {}
        for name, sep, value in (item.partition("=") for item in params or []):
            if not sep or not name.strip():
                fail(f"--param must be NAME=VALUE[,VALUE...], got {name + sep + value!r}")
            if name.strip() in given:
                fail(f"{name.strip()} is given twice: give it once")
            given[name.strip()] = spec.parse(name.strip(), value, f"--param {name.strip()}")
        return spec.check_keywords(given)
    except ValueError as exc:
        fail(str(exc).replace("an offline method", "--method with --offline"))


def estimate_offline_command(log: Path | None, output: Path | None, arm, method: str, params: list[str] | None,
                             topic, joints, repair: bool, explain: bool, all_joints=None) -> None:
    """Read the log, smooth it (:func:`rovo.smoothers.offline.estimate_offline`), write ``t, v1..vn, a1..an``."""
    from rovo.cli.arms import read_input, report_repair
    from rovo.logs.csv import write_velocities
    from rovo.logs.log import LogError
    from rovo.smoothers import get
    from rovo.smoothers.offline import estimate_offline

    if log is None or output is None:
        fail("give a LOG file and -o OUTPUT.csv (or --list-methods)")
    keywords = offline_keywords(method, params)
    if method != "auto" and get(method).needs_model and arm is None:
        fail(f"--method {method} needs a model of the arm: give --model NAME, --urdf PATH or --model-file FILE")
    if explain and method != "auto":
        fail("--explain applies only with --method auto")
    try:
        data = read_input(log, arm, topic, joints, all_joints) if arm is not None else read_without_model(log, topic, joints)
        if repair:
            data = report_repair(data)
        result = estimate_offline(arm, data, method, **keywords)
        n = data.n_dof
        write_velocities(output, data.t, result.v, extra={f"a{k + 1}": result.a[:, k] for k in range(n)})
    except (LogError, ValueError, FloatingPointError) as exc:
        fail(str(exc))
    if result.selection is not None:
        for j in range(n):
            console.print(f"joint {j + 1}: {result.selection.describe(j)}", highlight=False, markup=False)
        if explain:
            console.print("ranking per joint, criterion V's estimated RMS velocity error (rad/s):", highlight=False)
            for line in result.selection.explain():
                console.print(f"  {line}", highlight=False, markup=False)
    console.print(f"wrote {len(data.t)} offline estimates (velocity v1..v{n}, acceleration a1..a{n}) to {output}",
                  highlight=False, markup=False)


def read_without_model(path: Path, topic, joints):
    """A log read without a model: a CSV's joints from its columns (t, q1..qn, tau1..taun), a bag's from ``--joints``."""
    from rovo.logs.bags import is_bag
    from rovo.logs.csv import read_log
    from rovo.logs.log import LogError
    from rovo.logs.readers import read_any

    if is_bag(path):
        if joints is None:
            fail("a bag without a model: name its joints with --joints (or give --model, --urdf or --model-file)")
        return read_any(path, parse_names(joints, "--joints"), topic=topic)
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            header = f.readline()
    except OSError as exc:
        raise LogError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    columns = header.count(",") + 1
    if columns < 3 or columns % 2 == 0:
        raise LogError(f"{path}: a log has the columns t,q1..qn,tau1..taun (an odd number, at least 3), got {columns}")
    return read_log(path, (columns - 1) // 2)


def offline(log, output, model, model_file, urdf, damping, armature, locked_joints, payload, method, params,
            list_methods, topic, joints, repair, explain) -> None:
    """``rovo estimate --offline ...`` (module docstring): the arm, if one is given, then :func:`estimate_offline_command`."""
    from rovo.cli.arms import estimate_arm

    if list_methods:
        return print_smoothers()
    arm, all_joints = None, None
    if model is not None or urdf is not None or model_file is not None:
        arm, all_joints = estimate_arm(model_file, model, urdf, damping, armature, parse_names(locked_joints, "--locked-joints"), payload)
    estimate_offline_command(log, output, arm, "auto" if method == "observer" else method, params, topic, joints, repair,
                             explain, all_joints)


def identify_with_offline(arm, logs: list[Path], holdout, params: str, method: str, cutoff, topic, joints, velocities: str):
    """``rovo identify --velocities offline[-refined]``: :func:`rovo.identification.offline_derivatives.identify_offline`.

    Returns the offline (or refined) identification and its held-out fits;
    the held-out error of each variant against the filter's derivatives goes
    to stderr (so ``--json`` stays one object).
    """
    import sys

    from rovo.cli.arms import read_input
    from rovo.identification import IdentificationError, predict
    from rovo.identification.offline_derivatives import identify_offline
    from rovo.logs.log import LogError

    if velocities not in ("offline", "offline-refined"):
        fail(f"--velocities must be filter, offline or offline-refined, got {velocities!r}")
    if method != "batch":
        fail("--velocities offline applies to --method batch")
    try:
        data = [read_input(p, arm, topic, joints) for p in logs]
        held = [read_input(p, arm, topic, joints) for p in holdout or []]
        out = identify_offline(arm, data, params, holdout=held, refine=velocities == "offline-refined", cutoff=cutoff,
                               log_names=[str(p) for p in logs])
        result = out.refined if out.refined is not None else out.offline
        held_fits = predict(result, held, log_names=[str(p) for p in holdout]) if held else []
    except (IdentificationError, LogError, ValueError) as exc:
        fail(str(exc))
    for line in out.report() or ["no --holdout log: the held-out error is not compared"]:
        sys.stderr.write(f"velocities {line}\n")
    return result, held_fits


__all__ = ["estimate_offline_command", "identify_with_offline", "offline", "print_smoothers"]
