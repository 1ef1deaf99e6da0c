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


def require_logs(logs, synthesis_options: dict) -> None:
    """Analysis mode of a command with ``--synthesize``: no synthesis option given, at least one log."""
    given = [option for option, value in synthesis_options.items() if value is not None]
    if given:
        fail(f"{given[0]} applies only with --synthesize")
    if not logs:
        fail("give at least one LOG file (or --synthesize --out DIR)")


@app.command("list")
def list_experiments() -> None:
    """List the experiments."""
    for name, module in experiments.REGISTRY.items():
        console.print(f"[bold]{name}[/bold]  {module.TITLE}")


def _print_result(result) -> None:
    from .report import table_cells

    if result.tables:
        tables = [(f"{result.title}: {t.title}", t.header, t.rows) for t in result.tables]
    else:
        tables = [(result.title, *table_cells(result))]
    for title, header, body in tables:
        table = Table(title=title, title_justify="left", box=box.SIMPLE_HEAD)
        for k, h in enumerate(header):
            table.add_column(h, justify="left" if k == 0 or h in ("method", "metric", "source") else "right")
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


def load_arm(model: str | None, urdf: Path | None, damping: str | None, armature: str | None):
    """The arm of a command taking ``--model NAME`` or ``--urdf PATH`` (with ``--damping``, ``--armature``)."""
    from . import models

    if (model is None) == (urdf is None):
        fail("give exactly one of --model NAME and --urdf PATH")
    if urdf is None and (damping is not None or armature is not None):
        fail("--damping and --armature apply only with --urdf")
    one_or_all = lambda values: values[0] if values is not None and len(values) == 1 else values  # noqa: E731
    try:
        if model is not None:
            return models.load(model)
        options = {"damping": one_or_all(parse_floats(damping, "--damping")),
                   "armature": one_or_all(parse_floats(armature, "--armature"))}
        return models.from_urdf(urdf, **{k: v for k, v in options.items() if v is not None})
    except (ValueError, ImportError) as exc:
        fail(str(exc))


def estimator_keywords(method: str, params: list[str], aliases: dict[tuple[str, str], str | None]) -> dict:
    """The keywords of ``--param NAME=VALUE`` items and of the alias options for ``method``.

    ``aliases`` maps ``(keyword, option)``, e.g. ``("K_f", "--Kf")``, to the option's text.
    """
    from .observers import get

    spec = get(method)
    given = {}
    items = [item.partition("=") for item in params or []]
    for name, sep, value in items:
        if not sep or not name.strip():
            fail(f"--param must be NAME=VALUE[,VALUE...], got {name + sep + value!r}")
    entries = [(n.strip(), f"--param {n.strip()}", v) for n, _, v in items]
    entries += [(name, option, v) for (name, option), v in aliases.items() if v is not None]
    for name, label, value in entries:
        if name in given:
            fail(f"{name} is given twice (by --param and its alias option)")
        given[name] = spec.parse(name, value, label)
    return given


def print_methods() -> None:
    """``rovo estimate --list-methods``: the registry with each method's needs and parameters."""
    from .observers import REGISTRY

    for name, spec in REGISTRY.items():
        needs = ", ".join(k for k, v in (("model", spec.needs_model), ("torque", spec.needs_torque),
                                         ("contact force", spec.accepts_f_ext)) if v) or "positions only"
        console.print(f"[bold]{name}[/bold]  {spec.summary}  (uses {needs})", highlight=False)
        for line in spec.describe():
            console.print(f"    {line}", highlight=False, markup=False)


@app.command()
def estimate(
    log: Path = typer.Argument(None, help="CSV log with header t,q1..qn,tau1..taun (s, rad, N m)."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load) or a .urdf path."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (instead of --model; needs rovo\\[urdf])."),
    damping: str = typer.Option(None, "--damping", help="--urdf: joint damping, 1 or n values (N m s/rad; default the URDF's)."),
    armature: str = typer.Option(None, "--armature", help="--urdf: motor inertia, 1 or n values (kg m^2; default 0)."),
    method: str = typer.Option("observer", help="A registered estimator (see --list-methods)."),
    param: list[str] = typer.Option(None, "--param", help="NAME=VALUE[,VALUE...]: a parameter or option of the method (repeatable)."),
    K: str = typer.Option(None, "--K", help="Alias of --param K=...: observer gains, 1 or n values (1/s)."),
    K_f: str = typer.Option(None, "--Kf", help="Alias of --param K_f=...: filter gains, 1 or n values (1/s)."),
    discretisation: str = typer.Option(None, help="Alias of --param discretisation=...: auto | zoh | semi-implicit | euler."),
    output: Path = typer.Option(None, "-o", "--output", help="Output CSV t,v1..vn (rad/s)."),
    list_methods: bool = typer.Option(False, "--list-methods", help="List the registered estimators and their parameters, and exit."),
) -> None:
    """Estimate joint velocities from a logged run and write them as CSV."""
    from .logs import LogError, read_log, write_velocities
    from .offline import estimate_velocities

    if list_methods:
        print_methods()
        return
    if log is None or output is None:
        fail("give a LOG file and -o OUTPUT.csv (or --list-methods)")
    try:
        keywords = estimator_keywords(method, param, {("K", "--K"): K, ("K_f", "--Kf"): K_f,
                                                      ("discretisation", "--discretisation"): discretisation})
    except ValueError as exc:
        fail(str(exc))
    arm = load_arm(model, urdf, damping, armature)
    try:
        data = read_log(log, arm.n_dof)
        v = estimate_velocities(arm, data, method, **keywords)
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
    require_logs(logs, options)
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
    theorem: int = typer.Option(..., "--theorem", help="Theorem of the thesis, 1-6 (6 needs a model with kinematics, e.g. puma560-3dof-planar)."),
    K: str = typer.Option(..., "--K", help="Observer gains, comma-separated, 1 or n values (1/s)."),
    K_p: str = typer.Option(None, "--Kp", help="Position gains for theorems 2, 3, 5 (N m/rad); for theorem 6 the Cartesian G of (5.6) (N/m, N/m, N m/rad)."),
    K_d: str = typer.Option(None, "--Kd", help="Velocity gains for theorems 2, 3, 5 (N m s/rad); for theorem 6 the Cartesian B of (5.6) (N s/m, N s/m, N m s/rad); the theorems assume equal entries."),
    vmax: float = typer.Option(None, "--vmax", help="Velocity bound: m_v >= |qdot| for theorems 1, 4; m_d >= |qdot_d| for 3, 5 (rad/s); m_d >= |xdot_v| (Cartesian, m/s and rad/s) for 6."),
    gamma: str = typer.Option(None, "--gamma", help="Adaptation gains (diagonal of Gamma) for theorems 4, 5 (default 5)."),
    beta: float = typer.Option(1e-6, "--beta", help="The theorems' arbitrary constant beta > 0 (theorem 6 has none)."),
    strict_kd: bool = typer.Option(False, "--strict-kd", help="Reject unequal Kd instead of using the diagonal generalisation."),
    printed_constants: bool = typer.Option(False, "--printed-constants", help="Theorem 5 with the printed a, b, c (4.14b-d)."),
    empirical: bool = typer.Option(False, "--empirical", help="Also measure the region of attraction by simulation (theorems 1-5; 4-5 need unknown parameters, e.g. puma560-2dof-payload)."),
    directions: int = typer.Option(16, help="Random directions of e(0) for --empirical."),
    horizon: float = typer.Option(5.0, help="Length of each simulated run for --empirical (s)."),
    dt: float = typer.Option(0.001, help="Sampling period of the simulated loop for --empirical (s)."),
    seed: int = typer.Option(0, help="Seed of the directions for --empirical."),
    r_max: float = typer.Option(1000.0, "--r-max", help="Largest norm of e(0) tried by --empirical."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON only."),
) -> None:
    """Gain condition and region of attraction of Theorems 1-6, optionally against simulation (1-5)."""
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
    if empirical and theorem not in (1, 2, 3, 4, 5):
        fail("--empirical is implemented for theorems 1-5 only (rovo.analysis.region does not simulate the force loop of theorem 6)")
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
                    dt=dt, horizon=horizon, r_max=r_max, **({"gamma": result.gamma} if theorem in (4, 5) else {}),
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
def tune(
    experiment: str = typer.Argument(..., help="tracking | pd-step | adaptive | force."),
    method: str = typer.Option(..., "--method", help="Method of the experiment whose gains are tuned."),
    n_trials: int = typer.Option(30, "--n-trials", help="Trials this worker adds to the study."),
    seeds: int = typer.Option(4, "--seeds", help="Noise seeds 0..S-1 every trial is averaged over."),
    storage: str = typer.Option(None, "--storage", help="Optuna storage URL (default: SQLite in the run folder)."),
    study: str = typer.Option(None, "--study", help="Study name (default EXPERIMENT-METHOD); workers sharing it cooperate."),
    out: Path = typer.Option(None, "--out", help="Run folder (default runs/tune-EXPERIMENT-METHOD-TIME)."),
    sampler_seed: int = typer.Option(None, "--sampler-seed", help="TPE seed (default random, as parallel workers need)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON only."),
) -> None:
    """Tune a method's gains under the torque-chatter limit (Optuna, one batched run of all seeds per trial)."""
    from .tuning import get_problem
    from .tuning import tune as run_study
    from .tuning.report import write_tuning

    try:
        problem = get_problem(experiment, method)
    except ValueError as exc:
        fail(str(exc))
    if n_trials < 1 or seeds < 1:
        fail(f"--n-trials and --seeds must be >= 1, got {n_trials} and {seeds}")
    folder = out or Path("runs") / f"tune-{experiment}-{method}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder.mkdir(parents=True, exist_ok=True)
    storage = storage or f"sqlite:///{(folder / 'tune.db').resolve()}"
    with Progress(console=errors, transient=True, disable=as_json) as progress:
        task = progress.add_task(f"tuning {experiment}/{method}", total=n_trials)
        try:
            result = run_study(problem, n_trials=n_trials, seeds=range(seeds), storage=storage,
                               study_name=study or f"{experiment}-{method}", sampler_seed=sampler_seed,
                               callback=lambda s, t: progress.advance(task))
        except ValueError as exc:
            fail(str(exc))
    write_tuning(result, problem, folder)
    if as_json:
        sys.stdout.write(json.dumps(result.to_json()) + "\n")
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
            out[name] = float(value)
        except ValueError:
            fail(f"--set: {name} must be a number, got {value!r}")
    return out


@app.command("identify")
def identify_command(
    logs: list[Path] = typer.Argument(None, help="Logs with header t,q1..qn,tau1..taun (s, rad, N m)."),
    model: str = typer.Option(None, "--model", help="Model name (see rovo.models.load)."),
    urdf: Path = typer.Option(None, "--urdf", help="URDF file of the arm (needs Pinocchio, the urdf extra)."),
    params: str = typer.Option(None, "--params", help="Parameters to estimate: model names, comma-separated, or base / payload / all."),
    method: str = typer.Option("batch", "--method", help="batch | recursive."),
    forgetting: float = typer.Option(None, "--forgetting", help="--method recursive: forgetting factor in (0, 1] (default 1)."),
    cutoff: float = typer.Option(None, "--cutoff", help="Low-pass cut-off (Hz); default chosen from the data."),
    damping: str = typer.Option(None, "--damping", help="--urdf: joint damping, 1 or n values (N m s/rad; default the URDF's)."),
    armature: str = typer.Option(None, "--armature", help="--urdf: motor inertia, 1 or n values (kg m^2; default 0)."),
    holdout: list[Path] = typer.Option(None, "--holdout", help="Further logs to predict with the estimates (not used to estimate)."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as one JSON object only (files only with --out)."),
    out: Path = typer.Option(None, "--out", help="Folder for identification.json and the figures (default runs/identify-...); with --synthesize: for the logs."),
    synthesize: bool = typer.Option(False, "--synthesize", help="Write simulated excitation logs (sum of sines, chapter-3 noise) to --out instead."),
    n_logs: int = typer.Option(None, "--logs", help="--synthesize: number of logs (default 2)."),
    duration: float = typer.Option(None, "--duration", help="--synthesize: length of each log (s) (default 30)."),
    rate: float = typer.Option(None, "--rate", help="--synthesize: sampling rate (Hz) (default 250)."),
    sigma_deg: float = typer.Option(None, "--sigma-deg", help="--synthesize: position-noise sigma (deg) (default 0.0818)."),
    seed: int = typer.Option(None, "--seed", help="--synthesize: seed of the phases and noise (default 0)."),
    set_: str = typer.Option(None, "--set", help="--synthesize: true parameter values NAME=VALUE,... (default the model's)."),
) -> None:
    """Identify a model's parameters from logs of positions and torques (or synthesize logs to try it on)."""
    import numpy as np

    from .identification import IdentificationError, identify, predict
    from .logs import LogError

    arm = load_arm(model, urdf, damping, armature)
    logs = logs or []
    synth_options = {"--logs": n_logs, "--duration": duration, "--rate": rate, "--sigma-deg": sigma_deg, "--seed": seed, "--set": set_}
    if synthesize:
        from .identification import write_synthetic_logs

        if logs or holdout:
            fail("--synthesize writes logs; give no LOG files (or --holdout) with it")
        if out is None:
            fail("--synthesize needs --out DIR for the logs")
        for option, value in (("--params", params), ("--cutoff", cutoff), ("--forgetting", forgetting)):
            if value is not None:
                fail(f"{option} applies to the identification, not to --synthesize")
        truth = dict(zip(arm.param_names, np.asarray(arm.theta, dtype=float).tolist()))
        truth.update(_parse_settings(set_, arm))
        settings = {"n_logs": 2 if n_logs is None else n_logs, "duration": 30.0 if duration is None else duration,
                    "rate": 250.0 if rate is None else rate, "sigma": float(np.deg2rad(0.0818 if sigma_deg is None else sigma_deg)),
                    "seed": 0 if seed is None else seed}
        try:
            with errors.status("simulating excitation logs", spinner="dots") if not as_json else _nullcontext():
                paths = write_synthetic_logs(out, arm, theta=[truth[n] for n in arm.param_names], **settings)
        except (ValueError, FloatingPointError) as exc:
            fail(str(exc))
        if as_json:
            sys.stdout.write(json.dumps({"written": [str(p) for p in paths], "truth": str(out / "truth.json"), **settings}) + "\n")
        else:
            console.print(f"wrote {len(paths)} logs and truth.json to {out}", highlight=False)
        return
    require_logs(logs, synth_options)
    if params is None:
        fail(f"--params is required: names of {arm.name!r} ({', '.join(arm.param_names[:12])}{', ...' if len(arm.param_names) > 12 else ''}) or base / payload / all")
    if method not in ("batch", "recursive"):
        fail(f"--method must be batch or recursive, got {method!r}")
    if forgetting is not None and method != "recursive":
        fail("--forgetting applies to --method recursive only")
    if out is not None and out.exists() and not out.is_dir():
        fail(f"{out}: --out is not a directory")
    try:
        with errors.status("identifying", spinner="dots") if not as_json else _nullcontext():
            result = identify(arm, logs, params, method=method, cutoff=cutoff,
                              forgetting=1.0 if forgetting is None else forgetting, warn=False)
            held_fits = predict(result, holdout) if holdout else []
    except (IdentificationError, LogError, ValueError) as exc:
        fail(str(exc))
    payload = result.to_json()
    payload["holdout_relative_rms_error"] = {f.name: f.relative_rms_error.tolist() for f in held_fits}
    folder = out
    if folder is None and not as_json:
        folder = Path("runs") / f"identify-{arm.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if folder is not None:
        from .identification.figures import write_figures

        try:
            figures = write_figures(result, folder, extra_fits=held_fits)
            payload["figures"] = [str(p) for p in figures]
            (folder / "identification.json").write_text(json.dumps(payload, indent=1) + "\n")
        except OSError as exc:
            fail(f"{folder}: cannot write the results ({exc.strerror or exc})")
    if as_json:
        sys.stdout.write(json.dumps(payload) + "\n")
        return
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
    for fit in result.fits:
        console.print(f"  • fit {fit.name}: RMS error {', '.join(f'{100 * e:.2g}' for e in fit.relative_rms_error)} % of the RMS torque", highlight=False)
    for fit in held_fits:
        console.print(f"  • held out {fit.name}: RMS error {', '.join(f'{100 * e:.2g}' for e in fit.relative_rms_error)} % of the RMS torque", highlight=False)
    for note in result.notes:
        console.print(f"  note: {note}", highlight=False)
    for note in result.warnings:
        console.print(f"  [yellow]warning:[/yellow] {note}", highlight=False)
    console.print(f"results: {folder}", highlight=False)
