"""Why the published adaptive law drifts under position noise, and a law that does not.

The set-up of ``adaptive`` (4.4) swept over the noise level σ and the
adaptation gain γ, 20 seeds each (the same noise realisations for every γ
and law), for two parameter laws of the observer-controller:

* ``published`` — the thesis's discrete law (every factor at sample i - 1),
  no projection;
* ``recommended`` — the regressor taken one sample earlier
  (``law="decorrelated"``), with â9 projected onto [0, 5] kg.

At σ = 0.0818°, γ = 5 the two halves of the recommended law are also run
apart (``published+projection``, ``decorrelated-unprojected``) to show which
one removes the drift.

Mechanism. In the published law the increment q(i) - q(i-1) carries the
noise -n(i-1), and the regressor that multiplies it is evaluated at q(i-1),
x̂(i-1) (which holds +K n(i-1)) and ψ(i-1) (through τ(i-1), which the
controller computed from q(i-1)). Their product has a mean of order σ² at
every sample — an Itô-type bias of the left-point sum ∫Yᵀdq — which
integrates into a drift of â. Its signature is a bias that grows as σ²
(doubling σ quadruples it) and with γ, until the estimate leaves the region
where the loop is stable. Evaluating the regressor on quantities known one
sample earlier removes the correlation with the increment's noise, so the
law keeps the thesis's structure (the same integral of Yᵀdq, the same
drift term) without the bias; the projection keeps Ĥ ≻ 0 (Remark 2).
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from rovo.control import AdaptiveTracking
from rovo.models import load
from rovo.logs.sensor import PositionSensor
from rovo._util.progress import ProgressCallback, silent
from rovo.sim import simulate
from rovo.sim.trajectories import HeldSetPoints, quintic_test_trajectory
from rovo.studies import figures
from rovo.studies.thesis.adaptive import A9_BOUNDS_KG, A9_TRUE_KG, DURATION_S, OBSERVER_V0_DEG_S, SET_POINT_PERIOD_S, adaptive_metrics, observer_controller
from rovo.studies.thesis.chapter3 import DT, deg
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.tables import Table, cell
from rovo.studies.study import Study

NAME = "adaptive-noise"
TITLE = "Adaptive law under position noise: published vs. recommended (sweep of sigma and gamma)"
SIGMAS_DEG = (0.0, 0.02, 0.04, 0.0818, 0.12)
GAMMAS = (1.5, 5.0, 15.0)
N_SEEDS = 20
# run(quick=True): fewer seeds and noise levels, no ablations (the cost is per simulated batch, not per seed)
QUICK_SEEDS, QUICK_SIGMAS_DEG = 4, (0.0, 0.02, 0.04, 0.0818)
LAWS = {"published": ("euler", False), "recommended": ("decorrelated", True)}
# the two halves of the recommended law apart, at the thesis's sigma and gamma
ABLATIONS = {"published+projection": ("euler", True), "decorrelated-unprojected": ("decorrelated", False)}
BIAS_WINDOW_S = 3.0  # the payload estimate's bias: mean of â9 - 1.25 over the last 3 s


def method_name(law: str, sigma_deg: float, gamma: float) -> str:
    return f"{law}/sigma={sigma_deg:g}/gamma={gamma:g}"


def swept_sigmas(result) -> list[float]:
    """The noise levels of the sweep in ``result`` (deg), in the order of ``SIGMAS_DEG``."""
    return [s for s in SIGMAS_DEG if method_name(next(iter(LAWS)), s, GAMMAS[0]) in result.metrics]


def run_laws(result) -> list[str]:
    """The laws and ablations run at the thesis's sigma and gamma in ``result``."""
    return [law for law in (*LAWS, *ABLATIONS) if method_name(law, 0.0818, 5.0) in result.metrics]


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Run the sweep over ``seeds``; one seed ``s`` stands for ``s, s + 1, ...``, ``N_SEEDS`` of them.

    ``quick`` runs ``QUICK_SEEDS`` seeds (from one seed) at the noise levels
    ``QUICK_SIGMAS_DEG``, without the ablations.
    """
    model, trajectory = load("puma560-2dof-payload"), quintic_test_trajectory()
    held = HeldSetPoints(trajectory, SET_POINT_PERIOD_S)
    law = AdaptiveTracking(model, [500.0, 500.0], [50.0, 50.0])
    run_seeds = [int(s) for s in seeds]
    if len(run_seeds) == 1:
        run_seeds = [run_seeds[0] + k for k in range(QUICK_SEEDS if quick else N_SEEDS)]
    n_seeds = len(run_seeds)
    batch_seeds = run_seeds * len(GAMMAS)  # common random numbers across gamma
    gamma = np.repeat(GAMMAS, n_seeds)[:, None]
    sigmas, ablations = (QUICK_SIGMAS_DEG, {}) if quick else (SIGMAS_DEG, ABLATIONS)
    traces, table = {}, {}
    n_batches, done = len(LAWS) * len(sigmas) + len(ablations), 0
    for law_name, (update, projected) in LAWS.items():
        estimator = observer_controller(model, trajectory, law=update, gamma=gamma, projected=projected)
        for sigma in sigmas:
            progress(done / n_batches, f"{law_name} law, sigma = {sigma:g} deg")
            done += 1
            batch = _simulate(model, law, estimator, trajectory, held, sigma, batch_seeds)
            for g_index, g in enumerate(GAMMAS):
                name = method_name(law_name, sigma, g)
                tr = batch[list(range(g_index * n_seeds, (g_index + 1) * n_seeds))]
                traces[name], table[name] = tr, _sweep_metrics(tr, model)
    for law_name, (update, projected) in ablations.items():
        progress(done / n_batches, f"{law_name} at sigma = 0.0818 deg")
        done += 1
        estimator = observer_controller(model, trajectory, law=update, projected=projected)
        tr = _simulate(model, law, estimator, trajectory, held, 0.0818, run_seeds)
        name = method_name(law_name, 0.0818, 5.0)
        traces[name], table[name] = tr, adaptive_metrics(tr, model)
        table[name]["diverged"] = tr.diverged[:, None].astype(float)
    result = ExperimentResult(NAME, TITLE, run_seeds, traces, table)
    result.findings += _findings(result, n_seeds)
    if quick:
        result.findings.append(f"Quick run: {n_seeds} seeds per point, sigma = {', '.join(f'{s:g}' for s in sigmas)} deg "
                               "only, and no ablations.")
    result.tables = sweep_tables(result, n_seeds)
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = _figures()
    return result


def _simulate(model, law, estimator, trajectory, held, sigma_deg: float, seeds: list[int]):
    """One batch of the set-up of ``adaptive``: the loop of ``law`` and ``estimator`` at noise ``sigma_deg`` (deg), divergence allowed."""
    return simulate(
        model, law, estimator, trajectory, reference=held, dt=DT, duration=DURATION_S, q0=trajectory(0.0).q,
        v_hat0=deg(np.array(OBSERVER_V0_DEG_S)), sensor=PositionSensor(float(deg(sigma_deg))), seeds=seeds,
        allow_divergence=True,
    )


def _sweep_metrics(tr, model) -> dict:
    """The metrics of one point of the sweep: ``adaptive_metrics``, the payload estimate's late bias and the runs that diverged."""
    m = adaptive_metrics(tr, model)
    late = tr.t >= tr.t[-1] - BIAS_WINDOW_S
    bias = tr.extras["a_hat"][:, late, 0].mean(axis=1, keepdims=True) - A9_TRUE_KG
    m["a9_bias_kg"] = np.where(tr.diverged[:, None], np.nan, bias)
    m["diverged"] = tr.diverged[:, None].astype(float)
    return m


def _figures() -> list[FigureSpec]:
    """The study's figures: the final â9 and the position error against σ, and â9(t) at the thesis's σ and γ."""
    return [
        FigureSpec("a9_final_vs_sigma.png", "Final payload estimate against noise (median and quartiles over seeds)",
                   lambda r: sweep_figure(r, "a9_final_kg", "final a9 estimate (kg)", truth=A9_TRUE_KG, ylim=(-1.0, 5.0))),
        FigureSpec("pos_err_vs_sigma.png", "Largest position error after 1 s (worse joint) against noise",
                   lambda r: sweep_figure(r, "pos_err_max_deg", "max position error (deg)")),
        FigureSpec("a9_time_sigma0.0818_gamma5.png", "a9(t) for seed 0 at sigma = 0.0818 deg, gamma = 5",
                   lambda r: figures.parameter_estimate(
                       # the recommended law first: blue, as in the sweep's figures
                       {law: r.traces[method_name(law, 0.0818, 5.0)] for law in reversed(LAWS)}, 0, A9_TRUE_KG,
                       "a9 estimate (kg)")),
    ]


def _stat(result, name, metric, fn=np.median):
    """``fn`` over the seeds that did not diverge of the worst entry of ``metric`` (NaN if none)."""
    worst = np.max(result.metrics[name][metric], axis=1)
    worst = worst[np.isfinite(worst)]
    return fn(worst) if worst.size else np.nan


def _findings(result, n_seeds: int) -> list[str]:
    out = []
    bias = {s: _stat(result, method_name("published", s, 5.0), "a9_bias_kg") for s in swept_sigmas(result)}
    out.append(
        "Published law, γ = 5: median bias of â9 over the last 3 s "
        + ", ".join((f"{b:+.3f} kg" if np.isfinite(b) else "diverged") + f" at σ = {s:g}°" for s, b in bias.items())
        + f"; the bias at 0.04° is {bias[0.04] - bias[0.0]:+.3f} kg against {bias[0.02] - bias[0.0]:+.3f} kg at 0.02° "
        f"(×{(bias[0.04] - bias[0.0]) / (bias[0.02] - bias[0.0]):.1f} for ×2 in σ; σ² scaling gives ×4)."
    )
    for law in run_laws(result):
        name = method_name(law, 0.0818, 5.0)
        m = result.metrics[name]
        div = int(np.nansum(m["diverged"]))
        err = np.nanmedian(m["pos_err_max_deg"], axis=0) if div < n_seeds else [np.nan, np.nan]
        a9 = np.nanmedian(m["a9_final_kg"]) if div < n_seeds else np.nan
        in_box = bool(np.all((m["a9_min_kg"] >= A9_BOUNDS_KG[0]) & (m["a9_max_kg"] <= A9_BOUNDS_KG[1])))
        pd = bool(np.all(m["H_hat_min_eig"] > 0))
        if div == n_seeds:
            out.append(f"{law} law at σ = 0.0818°, γ = 5: the loop diverged on all {n_seeds} seeds.")
            continue
        out.append(
            f"{law} law at σ = 0.0818°, γ = 5 ({n_seeds} seeds): diverged on {div}; median max position error after 1 s "
            f"{err[0]:.2f}°, {err[1]:.2f}°; median final â9 {a9:.2f} kg ({abs(a9 / A9_TRUE_KG - 1) * 100:.0f} % from 1.25); "
            f"â9 in [0, 5] kg on every seed: {'yes' if in_box and div == 0 else 'no'}; Ĥ ≻ 0 on every seed: {'yes' if pd and div == 0 else 'no'}."
        )
    return out


def sweep_tables(result, n_seeds: int) -> list[Table]:
    """The sweep in two compact tables: the final â9 over σ and γ, and the four laws at the thesis's σ and γ."""

    def final_a9(name):
        div = int(np.nansum(result.metrics[name]["diverged"]))
        if div == n_seeds:
            return "all diverged"
        a9 = cell([np.nanmedian(result.metrics[name]["a9_final_kg"])])
        return a9 + (f" ({div} diverged)" if div else "")

    sigmas = swept_sigmas(result)
    sweep = Table(
        f"Final â9 (kg, true {A9_TRUE_KG}): median over the seeds that did not diverge ({n_seeds} seeds per point)",
        ("law", "γ", *(f"σ = {s:g}°" for s in sigmas)),
        tuple((law, f"{g:g}", *(final_a9(method_name(law, s, g)) for s in sigmas)) for law in LAWS for g in GAMMAS),
    )
    rows = []
    for law in run_laws(result):
        m = result.metrics[method_name(law, 0.0818, 5.0)]
        div = int(np.nansum(m["diverged"]))
        ok = div < n_seeds
        rows.append((law, f"{div} of {n_seeds}", cell(np.nanmedian(m["pos_err_max_deg"], axis=0)) if ok else "—",
                     cell([np.nanmedian(m["a9_final_kg"])]) if ok else "—",
                     ("" if "a9_bias_kg" not in m else cell([np.nanmedian(m["a9_bias_kg"])]) if ok else "—")))
    at_thesis = Table("At the thesis's σ = 0.0818°, γ = 5: the two laws and their halves apart",
                      ("law", "diverged", "max |q − q_d| (deg)", "final â9 (kg)", "â9 bias (kg)"), tuple(rows),
                      "Medians over the seeds that did not diverge; the bias is the mean of â9 − 1.25 kg over the last 3 s.")
    return [sweep, at_thesis]


def sweep_figure(result, metric: str, ylabel: str, truth: float | None = None, ylim=None):
    """Median and quartiles of ``metric`` (worse joint) against σ, one panel per γ.

    Points where the loop diverged on more than half of the seeds are left
    out and marked with an × in the law's colour along the top of the axes
    (not at a value, which they have none of); ``ylim`` crops the axis, and
    a median it crops is marked with a triangle on the edge it leaves by.
    """
    sigmas = swept_sigmas(result)
    fig, axes = plt.subplots(1, len(GAMMAS), figsize=(11, 3.6), sharey=True)
    cropped = []
    for ax, g in zip(axes, GAMMAS):
        for law, style in zip(LAWS, ("r", "b")):
            stats = []
            for s in sigmas:
                v = np.max(result.metrics[method_name(law, s, g)][metric], axis=1)  # NaN where diverged
                ok = np.isfinite(v)
                stats.append(np.percentile(v[ok], [25, 50, 75]) if ok.mean() >= 0.5 else [np.nan] * 3)
                if ok.mean() < 0.5:
                    ax.plot([s], [0.95], style + "x", ms=10, mew=2, transform=ax.get_xaxis_transform(), clip_on=False)
            lo, med, hi = np.array(stats).T
            ax.plot(sigmas, med, style + "o-", label=law, zorder=2.5 if law == "recommended" else 2.0)
            ax.fill_between(sigmas, lo, hi, color=style, alpha=0.2)
            cropped.append((ax, style, sigmas, med))
        if truth is not None:
            ax.axhline(truth, color="k", ls="--", lw=0.8)
        if ylim is not None:
            ax.set_ylim(*ylim)
        ax.set_title(f"γ = {g:g}")
        ax.set_xlabel("noise σ (deg)")
        ax.grid(True, alpha=0.3)
    bottom, top = axes[0].get_ylim()
    for ax, style, xs, med in cropped:
        for x, m in zip(xs, med):
            if np.isfinite(m) and not bottom <= m <= top:
                ax.plot([x], [bottom if m < bottom else top], style + ("v" if m < bottom else "^"), ms=9, clip_on=False)
    axes[0].set_ylabel(ylabel)
    axes[0].legend(title="× diverged on most seeds\n▲▼ off the axis" if ylim is not None else "× diverged on most seeds",
                   fontsize=8, title_fontsize=8, loc="center left")
    fig.tight_layout()
    return fig


#: This study, declared (:class:`rovo.studies.study.Study`); ``expected_s``: rough run time on one core: in processes the longest start first.
STUDY = Study(NAME, TITLE, run, expected_s=25)
