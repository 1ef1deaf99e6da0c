"""The model-free estimators tuned on one excitation log and scored on two others, beside the model-based observer.

The README's indicative comparison: the PUMA 2-DOF (payload parameterisation,
exact model) excited by :func:`rovo.identification.synthesize_logs` at
250 Hz with 0.0818° noise and timestamps jittered by up to ±0.4 ms, each
method tuned by :func:`rovo.tuning.tune_estimator` on the log of seed 4 and
scored by the median-joint RMS velocity error after 1 s, averaged over the
logs of seeds 7 and 11. The plain difference is the named peer.

Run: ``python benchmarks/bench_model_free.py [--trials 40]``.
"""

from __future__ import annotations

import argparse

import numpy as np

import rovo
from rovo.studies.excitation import synthesize_logs
from rovo.logs import Log
from rovo.observers.whole_log import estimate_velocities
from rovo.tuning.estimators import median_joint_rms, tune_estimator

METHODS = ("difference", "filtered-difference", "kalman-cv", "kalman-ca", "levant", "savitzky-golay", "high-gain",
           "observer")
DURATION_S = 1001 * 0.004  # the contract test's log


def jittered_log(model, seed: int) -> tuple[Log, np.ndarray]:
    """The excitation log of ``seed`` with its timestamps jittered by up to ±0.4 ms, and its true velocity."""
    (syn,) = synthesize_logs(model, n_logs=1, duration=DURATION_S, seed=seed)
    rng = np.random.default_rng(seed + 1)
    t = syn.log.t + np.concatenate(([0.0], rng.uniform(-4e-4, 4e-4, len(syn.log.t) - 1)))
    return Log(t, syn.log.q, syn.log.tau), syn.v


def main(trials: int) -> None:
    model = rovo.models.load("puma560-2dof-payload")
    tune = jittered_log(model, 4)
    tests = [jittered_log(model, s) for s in (7, 11)]
    print(f"tuned on seed 4 ({trials} trials), median-joint RMS after 1 s averaged over seeds 7 and 11 (rad/s)")
    peer = None
    for name in METHODS:
        m = model if rovo.observers.get(name).needs_model else None
        tuned = tune_estimator(name, m, [tune], n_trials=trials, seed=0)
        error = np.mean([median_joint_rms(estimate_velocities(m, log, name, **tuned.keywords), v, log.t)
                         for log, v in tests])
        peer = error if name == "difference" else peer
        keywords = ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in tuned.keywords.items())
        print(f"  {name:20s} {error:8.4f}   {peer / error:6.1f}x better than the difference   ({keywords})")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    main(parser.parse_args().trials)
