"""Validation of the truth-free selection (``--method auto``) on simulated logs whose velocity is known.

Selection on one log, measurement on a test log (another seed: other phases
and noise). Compares, per joint, ``auto`` with a filtered difference tuned
on the truth, the best method tuned on the truth, and the plain difference.

    PYTHONPATH=src python3 benchmarks/bench_auto.py puma [--duration 20] [--trials 15]
    PYTHONPATH=src python3 benchmarks/bench_auto.py ur5
    PYTHONPATH=src python3 benchmarks/bench_auto.py puma-friction   # plant with unmodelled Coulomb friction
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import rovo
from rovo.identification.synthesize import synthesize_logs
from rovo.logs_artefacts import add_logging_artefacts
from rovo.offline import estimate_velocities
from rovo.tuning.estimators import rms_per_joint, tune_estimator
from rovo.tuning.truth_free import DEFAULT_EXCLUDED, noise_keywords, select_estimator


def arm(case: str):
    if case.startswith("ur5"):
        from rovo.models.urdf import example_robot, from_urdf

        return from_urdf(example_robot("ur5"), damping=20.0)
    return rovo.models.load("puma560-2dof")


def logs(model, plant_model, seed: int, duration: float, rate: float, artefacts: bool = True, sigma=None, bits=None,
         base_frequency: float = 0.1):
    from rovo.logs import Log
    from rovo.sim import RK4Plant

    extra = {"base_frequency": base_frequency} if sigma is None else {"sigma": sigma, "base_frequency": base_frequency}
    recs = synthesize_logs(plant_model, duration=duration, rate=rate, seed=seed, plant=RK4Plant(plant_model, 8), **extra)
    rec = recs[0]
    log = rec.log
    if bits is not None:  # an encoder of 2^bits counts per turn
        step = 2 * np.pi / 2**bits
        log = Log(log.t, np.round(log.q / step) * step, log.tau)
    if not artefacts:
        return log, rec.v
    a = add_logging_artefacts(log, seed + 100)
    return a.log, rec.v[a.ticks]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=["puma", "ur5", "puma-friction", "ur5-friction"])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=250.0)
    ap.add_argument("--trials", type=int, default=15)
    ap.add_argument("--truth-trials", type=int, default=25)
    ap.add_argument("--sigma-deg", type=float, default=None, help="position noise (default the chapter-3 0.0818 deg)")
    ap.add_argument("--bits", type=int, default=None, help="quantise the positions to 2^bits counts per turn")
    ap.add_argument("--base-frequency", type=float, default=0.1, help="lowest frequency of the sum of sines (Hz)")
    args = ap.parse_args()
    sig = None if args.sigma_deg is None else np.deg2rad(args.sigma_deg)
    model = arm(args.case)
    plant_model = model
    if args.case.endswith("friction"):
        from rovo.models import FrictionOffset

        plant_model = FrictionOffset(model, coulomb=0.015 * np.asarray(model.tau_max))  # unmodelled Coulomb friction
        print("plant Coulomb friction (N m):", np.round(0.015 * np.asarray(model.tau_max), 3).tolist())
    kw = dict(sigma=sig, bits=args.bits, base_frequency=args.base_frequency)
    sel_log, _ = logs(model, plant_model, 1, args.duration, args.rate, **kw)
    test_log, v_test = logs(model, plant_model, 2, args.duration, args.rate, **kw)
    tune_log, v_tune = logs(model, plant_model, 3, args.duration, args.rate, **kw)
    t0 = time.perf_counter()
    sel = select_estimator(model, sel_log, n_trials=args.trials)
    print(f"selection: {time.perf_counter() - t0:.1f} s")
    for line in sel.explain():
        print("  " + line)
    auto = rms_per_joint(sel.estimate(test_log), v_test, test_log.t)
    diff = rms_per_joint(estimate_velocities(model, test_log, "difference"), v_test, test_log.t)
    # truth-tuned: each method on the tuning log (truth known), per joint the trial best on that joint's truth
    truth = {}
    for m in [m for m in rovo.observers.REGISTRY if m not in DEFAULT_EXCLUDED]:
        from rovo.encoder import position_noise

        fixed = noise_keywords(m, sel.noise)
        tu = tune_estimator(m, model, [(tune_log, v_tune)], n_trials=args.truth_trials, fixed=fixed, timeout=120)
        truth[m] = (tu.keywords, rms_per_joint(estimate_velocities(model, test_log, m, **tu.keywords), v_test, test_log.t))
    fd = truth["filtered-difference"][1]
    best_name = min(truth, key=lambda m: np.median(truth[m][1]))
    best_joint = np.min(np.stack([r for _, r in truth.values()]), axis=0)
    names = [c.name for c in sel.choices]
    print(f"\ntest-log RMS error (mrad/s); truth-best by median joint: {best_name}")
    print(f"{'joint':8s} {'auto(method)':28s} {'est.':>7s} {'bound':>7s} {'FD-truth':>9s} {'best-truth':>10s} {'best/joint':>10s} {'diff':>8s} {'auto/FD':>7s} {'auto/best':>9s} {'auto/diff':>9s}")
    for j, name in enumerate(names):
        print(f"{name:8s} {1e3*auto[j]:7.2f} ({sel.choices[j].method:18s}) {1e3*sel.choices[j].rms:7.2f} {1e3*sel.choices[j].rms_bound:7.2f} {1e3*fd[j]:9.2f} "
              f"{1e3*truth[best_name][1][j]:10.2f} {1e3*best_joint[j]:10.2f} {1e3*diff[j]:8.2f} {auto[j]/fd[j]:7.2f} "
              f"{auto[j]/truth[best_name][1][j]:9.2f} {auto[j]/diff[j]:9.2f}")
    med = lambda x: float(np.median(x))  # noqa: E731
    print(f"{'median':8s} {1e3*med(auto):7.2f} {'':20s} {'':7s} {'':7s} {1e3*med(fd):9.2f} {1e3*med(truth[best_name][1]):10.2f} "
          f"{1e3*med(best_joint):10.2f} {1e3*med(diff):8.2f} {med(auto)/med(fd):7.2f} {med(auto)/med(truth[best_name][1]):9.2f} "
          f"{med(auto)/med(diff):9.2f}")
    print("\nchosen vs truth-tuned parameters (the tuned ones; the noise parameters are the log's):")
    for c in sel.choices:
        fixed = noise_keywords(c.method, sel.noise)
        mine = {k: round(v, 4) for k, v in c.keywords.items() if k not in fixed}
        theirs = {k: round(v, 4) for k, v in truth[c.method][0].items() if k not in fixed}
        print(f"  {c.name}: {c.method} {mine}  |  truth-tuned: {theirs}")


if __name__ == "__main__":
    main()
