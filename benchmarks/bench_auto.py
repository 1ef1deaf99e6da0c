"""Validation of the truth-free selection (``--method auto``) and of identify-then-estimate, on the benchmark's logs.

The logs are the estimator benchmark's (:mod:`rovo.studies.benchmark`): the closed
loop on a MuJoCo plant, a tuning log and a test log of another motion and
noise per arm. Two conditions:

* ``real-log`` (250 Hz): the benchmark's model-error condition (the plant's
  masses, centres of mass and inertias perturbed, unmodelled dry friction of
  3 % of the torque limit, the logged torque offset and noisy, σ = 0.0818°)
  with its logging artefacts on top (jitter, 6 % repeated samples, 7 % gaps);
  the estimators get the nominal model;
* ``quantised-16bit`` at 1 kHz: the exact model, a 16-bit encoder, no noise.

Per arm and condition:

1. ``auto``: :func:`rovo.select_estimator` on the tuning log alone (no
   truth), run on the test log;
2. every registered method but the adaptive observer (which ``auto`` does
   not consider) tuned on the tuning log's truth (the benchmark's protocol,
   :func:`rovo.studies.benchmark.protocol.tune_and_score`) and scored on the test log;
   at 1 kHz only the methods ``auto`` chose and the filtered difference;
3. ``real-log`` only: :func:`rovo.identification.identify` of the base
   parameters plus Coulomb friction and offsets on an excitation log of the
   same robot (30 s of the benchmark's motion without the collision, whose
   unlogged torque least squares would take for dynamics; repeated rows
   dropped first, as the README's walkthrough does), its
   ``model.json`` read back by :func:`rovo.models.load_identified`, and the
   model-based methods tuned on the truth again with it, and ``auto`` with it.

Prints per joint the test-log RMS errors and the ratios the truth-free
selection is judged by, and the chosen parameters beside the truth-tuned ones.

    PYTHONPATH=src python3 benchmarks/bench_auto.py                      # PUMA, UR5, Panda; both conditions
    PYTHONPATH=src python3 benchmarks/bench_auto.py --arms ur5 --conditions real-log --trials 10
    PYTHONPATH=src python3 benchmarks/bench_auto.py --floor                   # the exact-model floor of step 3
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rovo.studies.benchmark.conditions import CONDITIONS, Artefacts, Condition, get_condition
from rovo.studies.benchmark.protocol import FULL, MethodScore, score, tune_and_score
from rovo.studies.benchmark.simulation import bench_log
from rovo.studies.benchmark.arms import get_arm

#: The rate of each condition (Hz): the 16-bit encoder at 1 kHz, the others at 250 Hz.
CONDITION_RATES = {"quantised-16bit": 1000.0}
MODEL_BASED = ("observer", "observer-dob", "ekf", "ekf-disturbance")


def condition(key: str) -> Condition:
    """``real-log``: the model-error condition with the logging artefacts; else a condition of the benchmark."""
    if key == "real-log":
        base = CONDITIONS["model-error"]
        return replace(base, key="real-log", label=base.label + " + logging artefacts", artefacts=Artefacts())
    return get_condition(key)


def auto_row(model, tune, test, trials: int, seed: int):
    """``select_estimator`` on the tuning log (no truth), then scored on the test log."""
    from rovo import select_estimator

    start = time.perf_counter()
    sel = select_estimator(model, tune.log, n_trials=trials, seed=seed)
    rms, _, _ = score(test, sel.estimate(test.log))
    return sel, rms, time.perf_counter() - start


def identified_model(model, excitation) -> tuple[object, float]:
    """Identify base parameters, Coulomb friction and offsets on the repaired excitation log; the model read from model.json."""
    from rovo.identification import identify
    from rovo.identification.model_file import write_model_file
    from rovo.models import load_identified, with_friction_offset
    from rovo.logs.repair import repair_log

    start = time.perf_counter()
    log = repair_log(excitation.log, snap=False).log
    result = identify(with_friction_offset(model), [log], "base", warn=False)
    print(f"  identification: fit RMS error {', '.join(f'{100 * e:.1f}' for e in result.fits[0].relative_rms_error)} "
          f"% of the RMS torque; {len(result.names)} base parameters, Coulomb levels and offsets")
    with tempfile.TemporaryDirectory() as folder:
        model_file = write_model_file(result, Path(folder))
        return load_identified(model_file), time.perf_counter() - start


def mrad(x) -> str:
    return f"{1e3 * x:8.2f}"


def report(arm_name: str, key: str, joint_names, auto: np.ndarray, sel, rows: dict, difference: np.ndarray):
    """The per-joint table of one arm and condition, and the ratios auto is judged by."""
    fd = rows["filtered-difference"].rms
    valid = {m: r for m, r in rows.items() if np.all(np.isfinite(r.rms))}
    best = min(valid, key=lambda m: valid[m].median_rms)
    print(f"\n{arm_name}, {key}: test-log RMS error (mrad/s); the best truth-tuned method by median joint: {best}")
    print(f"{'joint':10s} {'auto':>8s} {'(choice)':18s} {'est.':>8s} {'FD':>8s} {'best':>8s} {'diff':>8s} "
          f"{'auto/FD':>8s} {'auto/best':>9s} {'auto/diff':>9s}")
    for j, name in enumerate(joint_names):
        print(f"{name:10s} {mrad(auto[j])} {sel.choices[j].method:18s} {mrad(sel.choices[j].rms)} {mrad(fd[j])} "
              f"{mrad(valid[best].rms[j])} {mrad(difference[j])} {auto[j] / fd[j]:8.2f} "
              f"{auto[j] / valid[best].rms[j]:9.2f} {auto[j] / difference[j]:9.2f}")
    med = np.median
    print(f"{'median':10s} {mrad(med(auto))} {'':18s} {'':8s} {mrad(med(fd))} {mrad(med(valid[best].rms))} "
          f"{mrad(med(difference))} {med(auto) / med(fd):8.2f} {med(auto) / med(valid[best].rms):9.2f} "
          f"{med(auto) / med(difference):9.2f}")
    print(f"  worst joint: auto/FD {np.max(auto / fd):.2f}, auto/difference {np.max(auto / difference):.2f}")
    return best


def parameter_report(sel, rows: dict, auto: np.ndarray):
    """Per joint: the chosen parameters beside the truth-tuned ones of the same method, and the cost in RMS."""
    from rovo.tuning.truth_free import noise_keywords

    print("  chosen (truth-free) vs truth-tuned parameters of the chosen method, and auto / truth-tuned RMS on the joint:")
    for c in sel.choices:
        truth = rows.get(c.method)
        if truth is None:
            continue
        fixed = noise_keywords(c.method, sel.noise)
        mine = {k: np.round(v, 4).tolist() for k, v in c.keywords.items() if k not in fixed}
        theirs = {k: np.round(v, 4).tolist() for k, v in truth.keywords.items() if k not in fixed}
        print(f"    {c.name}: {c.method} {mine} | truth: {theirs} | RMS ratio {auto[c.joint] / truth.rms[c.joint]:.2f}")


def main():
    from rovo.observers import REGISTRY
    from rovo.tuning.truth_free import DEFAULT_EXCLUDED

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--arms", default="puma560-2dof,ur5,panda")
    ap.add_argument("--conditions", default="real-log,quantised-16bit",
                    help="real-log, or conditions of the benchmark (exact, model-error, logging-artefacts, ...)")
    ap.add_argument("--duration", type=float, default=5.0, help="length of each log (s), the benchmark's 5 s")
    ap.add_argument("--trials", type=int, default=FULL.n_trials, help=f"truth-tuning trials per method (the benchmark's {FULL.n_trials})")
    ap.add_argument("--auto-trials", type=int, default=15, help="--method auto's trials per method (its default)")
    ap.add_argument("--excitation", type=float, default=30.0,
                    help="length of the identification's excitation log (s): the same robot, no collision")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--floor", action="store_true",
                    help="only the floor of identify-then-estimate: the model-based methods, truth-tuned, on the same "
                         "motions and noise with the exact model (the benchmark's logging-artefacts condition)")
    args = ap.parse_args()
    tune_seed, test_seed = 10 * args.seed + 1, 10 * args.seed + 2  # the benchmark's seeds of a study seed
    for arm_name in args.arms.split(","):
        arm = get_arm(arm_name)
        model = arm.model()
        names = getattr(model, "joint_names", None) or [f"q{k}" for k in range(1, arm.n_dof + 1)]
        if args.floor:
            exact = get_condition("logging-artefacts")
            tune, test = (bench_log(arm_name, exact, 250.0, s, duration=args.duration, plant_seed=args.seed)
                          for s in (tune_seed, test_seed))
            print(f"\n{arm_name}, {exact.label}, 250 Hz: model-based methods, truth-tuned, median-joint RMS (mrad/s)")
            for m in MODEL_BASED:
                print(f"  {m:18s} {mrad(tune_and_score(m, model, tune, test, args.trials, args.seed).median_rms)}")
            continue
        for key in args.conditions.split(","):
            cond, rate = condition(key), CONDITION_RATES.get(key, 250.0)
            tune, test = (bench_log(arm_name, cond, rate, s, duration=args.duration, plant_seed=args.seed)
                          for s in (tune_seed, test_seed))
            sel, auto, seconds = auto_row(model, tune, test, args.auto_trials, args.seed)
            print(f"\n== {arm_name}, {cond.label}, {rate:g} Hz: selection took {seconds:.0f} s")
            for line in sel.explain(names):
                print("  " + line)
            candidates = [m for m in REGISTRY if m not in DEFAULT_EXCLUDED]
            if key != "real-log":
                candidates = sorted(set(sel.methods) | {"filtered-difference"})
            start = time.perf_counter()
            rows: dict[str, MethodScore] = {m: tune_and_score(m, model, tune, test, args.trials, args.seed)
                                            for m in candidates}
            difference = tune_and_score("difference", None, tune, test, 1, args.seed).rms
            print(f"  truth tuning of {len(rows)} methods: {time.perf_counter() - start:.0f} s")
            report(arm_name, key, names, auto, sel, rows, difference)
            parameter_report(sel, rows, auto)
            if key != "real-log":
                continue
            excitation = bench_log(arm_name, cond, rate, 10 * args.seed + 3, duration=args.excitation,
                                   plant_seed=args.seed, collision_accel=0.0)
            identified, seconds = identified_model(model, excitation)
            print(f"\n  identified in {seconds:.1f} s; model-based methods, truth-tuned, median-joint RMS (mrad/s):")
            print(f"  {'method':18s} {'nominal':>8s} {'identified':>10s} {'nominal/identified':>19s}")
            for m in MODEL_BASED:
                ident = tune_and_score(m, identified, tune, test, args.trials, args.seed)
                nominal = rows[m]
                print(f"  {m:18s} {mrad(nominal.median_rms)} {1e3 * ident.median_rms:10.2f} "
                      f"{nominal.median_rms / ident.median_rms:19.2f}")
            sel_id, auto_id, seconds = auto_row(identified, tune, test, args.auto_trials, args.seed)
            fd = rows["filtered-difference"].rms
            print(f"  auto with the identified model ({seconds:.0f} s): median {mrad(np.median(auto_id))} mrad/s, "
                  f"{np.median(auto_id) / np.median(fd):.2f}x the truth-tuned FD's median, worst joint "
                  f"{np.max(auto_id / fd):.2f}x; choices {sel_id.methods}")


if __name__ == "__main__":
    main()
