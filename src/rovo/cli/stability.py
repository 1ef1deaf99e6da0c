"""``rovo stability``: the gain condition and region of attraction of Theorems 1-6."""

from __future__ import annotations

import sys

import typer
from rich import box
from rich.table import Table

from rovo._util import strict_json
from rovo.cli.common import (app, console, fail, in_option_terms, parse_floats, ascii_int, ascii_float, non_negative)


STABILITY_OPTIONS = {"K": "--K", "K_p": "--Kp", "K_d": "--Kd", "Kp": "--Kp", "Kd": "--Kd", "kd": "--Kd", "gamma": "--gamma",
                     "beta": "--beta", "vmax": "--vmax", "directions": "--directions", "horizon": "--horizon",
                     "dt": "--dt", "r_max": "--r-max"}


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
