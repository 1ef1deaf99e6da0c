"""Results of the slow experiments with fabricated metrics, for testing their tables, figures and report cheaply."""

from __future__ import annotations

import numpy as np

from rovo.studies import fair_comparison
from rovo.studies.thesis import adaptive_noise
from rovo.studies.result import ExperimentResult

N_SEEDS = 4


def fabricated_sweep() -> ExperimentResult:
    """The metrics of an adaptive-noise run: the published law diverges from sigma = 0.0818 deg on."""
    rng = np.random.default_rng(1)
    names = [(law, s, g) for law in adaptive_noise.LAWS for s in adaptive_noise.SIGMAS_DEG for g in adaptive_noise.GAMMAS]
    names += [(law, 0.0818, 5.0) for law in adaptive_noise.ABLATIONS]
    metrics = {}
    for law, s, g in names:
        diverged = np.full((N_SEEDS, 1), law == "published" and s >= 0.0818)
        m = {"a9_final_kg": rng.uniform(1.0, 1.5, (N_SEEDS, 1)), "pos_err_max_deg": rng.uniform(0.2, 0.4, (N_SEEDS, 2)),
             "a9_min_kg": np.zeros((N_SEEDS, 1)), "a9_max_kg": np.full((N_SEEDS, 1), 2.0),
             "H_hat_min_eig": np.ones((N_SEEDS, 1))}
        if law in adaptive_noise.LAWS:
            m["a9_bias_kg"] = rng.normal(0.0, 0.05, (N_SEEDS, 1))
        m = {k: np.where(diverged, np.nan, v) for k, v in m.items()}
        m["diverged"] = diverged.astype(float)
        metrics[adaptive_noise.method_name(law, s, g)] = m
    return ExperimentResult(adaptive_noise.NAME, adaptive_noise.TITLE, list(range(N_SEEDS)), {}, metrics)


def fabricated_comparison() -> dict:
    """A fair-comparison metrics table; adaptive/observer-published diverges, the tuned observers keep the limit."""
    table = {}
    for experiment, (methods, _, n_seeds) in fair_comparison.PLAN.items():
        n_joints = 3 if experiment == "force" else 2
        for k, method in enumerate(methods):
            for gains in ("thesis", "tuned"):
                diverged = method == "observer-published"
                feasible = gains == "tuned" and k == 0
                table[f"{experiment}/{method}/{gains}"] = {
                    "objective": np.full((n_seeds, 1), np.nan if diverged else 0.1 * (k + 1)),
                    "diverged": np.full((n_seeds, 1), float(diverged)),
                    "chatter_nm": np.full((n_seeds, n_joints), np.inf if diverged else 1.0 if feasible else 9.0),
                    "feasible": np.full((n_seeds, 1), float(feasible)),
                }
    return table
