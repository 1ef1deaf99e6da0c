"""Speed of the model-based estimators' streaming updates, as ratios against named peers measured in the same run.

1. The extended Kalman filter (``ekf``, ``ekf-disturbance``) on the Panda of
   ``example-robot-data`` (7 joints, fingers locked, URDF damping): one
   ``update`` beside one bare ``pinocchio.aba(model, data, q, v, tau)`` and one
   ``pinocchio.computeABADerivatives`` (the filter's one dynamics call) on
   preallocated arrays. Target: EKF update <= 5 x aba.
2. The disturbance observer (``observer-dob``, torque form) beside
   ``ReducedOrderObserver.update`` (the thesis observer, same gain and
   rule) on the PUMA 2-DOF and the UR5.

3. Every registered method on a 3,000-row Panda log at 1 kHz: its cost per
   sample in ``rovo estimate`` (the streaming loop) over the plain
   difference's, and for the methods with a compiled whole-log pass
   (:mod:`rovo.observers.batched`) that pass's cost over a NumPy difference
   of the whole log.

Times are the best of 15 rounds of 2,000 calls. Run: ``python benchmarks/bench_estimators.py [--json]``;
``--json`` prints one object with ``ekf_update_over_aba_panda``, ``per_sample_over_difference`` (per method) and
``compiled_pass_over_difference_pass``.
"""

from __future__ import annotations

import timeit

import numpy as np

import rovo
from rovo.observers import DisturbanceObserver, ExtendedKalmanDisturbanceFilter, ExtendedKalmanFilter, ReducedOrderObserver


def best_call_us(fn, number: int = 2000, repeat: int = 15) -> float:
    """Minimum over ``repeat`` rounds of the mean time of one call, in microseconds.

    The minimum, not the median: on a shared (loaded) machine it is the
    round least disturbed by other processes, for the estimator and its peer alike.
    """
    return min(t / number * 1e6 for t in timeit.repeat(fn, number=number, repeat=repeat))


def streaming_us(est, q, tau, n) -> float:
    """Median time of one ``update`` on positions jittered around ``q``."""
    est.reset(q)
    qs = q + 1e-4 * np.random.default_rng(0).standard_normal((4096, n))
    it = iter(range(10**9))
    return best_call_us(lambda: est.update(qs[next(it) & 4095], tau))


def bench_ekf(say=print) -> dict:
    import pinocchio

    from rovo.models.urdf import example_robot, from_urdf

    model = from_urdf(example_robot("panda"))
    n, dt = model.n_dof, 0.001
    q = model.q_reference + 0.1
    v, tau = np.full(n, 0.2), model.g(q)
    pm = model.pinocchio_model
    pd = pm.createData()
    t_aba = best_call_us(lambda: pinocchio.aba(pm, pd, q, v, tau))
    t_der = best_call_us(lambda: pinocchio.computeABADerivatives(pm, pd, q, v, tau))
    say(f"panda ({n} joints), dt = {dt * 1e3:g} ms")
    say(f"  pinocchio.aba                   : {t_aba:6.2f} us")
    say(f"  pinocchio.computeABADerivatives : {t_der:6.2f} us   derivatives/aba = {t_der / t_aba:.2f}")
    out = {"aba_panda_us": t_aba}
    for label, cls in (("ekf", ExtendedKalmanFilter), ("ekf-disturbance", ExtendedKalmanDisturbanceFilter)):
        t_up = streaming_us(cls(model).stream(dt), q, tau, n)
        say(f"  {label + ' update':32s}: {t_up:6.2f} us   update/aba = {t_up / t_aba:.2f}  (target <= 5)")
        out[f"{label.replace('-', '_')}_update_over_aba_panda"] = t_up / t_aba
    return out


def bench_per_sample(say=print, rows: int = 3000) -> dict:
    """Every registered method on a Panda log: its streaming cost per sample and, where it has one, its compiled pass's, over the plain difference's."""
    from rovo.observers import REGISTRY, get
    from rovo.observers.batched import KERNELS, run_batch, run_savitzky_golay
    from rovo.observers.whole_log import estimate_velocities
    from rovo.studies.benchmark.arms import get_arm
    from rovo.studies.excitation import synthesize_logs

    model = get_arm("panda").model()
    (rec,) = synthesize_logs(model, n_logs=1, duration=rows * 0.001, rate=1000.0, seed=0)
    log = rec.log
    t, q = log.t, log.q

    def seconds(fn) -> float:
        return min(timeit.repeat(fn, number=1, repeat=3)) / len(log)

    base = seconds(lambda: estimate_velocities(model, log, "difference"))
    base_pass = seconds(lambda: np.diff(q, axis=0) / np.diff(t)[:, None])
    stream, compiled = {}, {}
    say(f"cost per sample on a {len(log)}-row Panda log at 1 kHz, over the plain difference's "
        f"(streaming {base * 1e6:.1f} us, a NumPy difference of the whole log {base_pass * 1e9:.0f} ns)")
    for name in REGISTRY:
        required = {p.name: p.typical for p in get(name).parameters if p.required}
        try:
            stream[name] = seconds(lambda: estimate_velocities(model, log, name, **required)) / base
        except (ValueError, FloatingPointError) as exc:  # a method whose typical parameters do not hold on this log
            say(f"  {name:20s} refused with its typical parameters: {exc}")
            continue
        line = f"  {name:20s} streaming {stream[name]:7.2f} x"
        if name in KERNELS:
            if name == "savitzky-golay":
                run_savitzky_golay(t, q, [31], [2])
                cost = seconds(lambda: run_savitzky_golay(t, q, [31], [2]))
            else:
                est = get(name).build(None, n_dof=model.n_dof, **required)
                run_batch(est, t, q)  # compile (or load) once
                cost = seconds(lambda: run_batch(est, t, q))
            compiled[name] = cost / base_pass
            line += f"   compiled pass {compiled[name]:7.2f} x"
        say(line)
    return {"per_sample_over_difference": stream, "compiled_pass_over_difference_pass": compiled,
            "difference_streaming_us": base * 1e6, "difference_pass_ns": base_pass * 1e9}


def bench_dob() -> None:
    from rovo.models.urdf import example_robot, from_urdf

    for name, model, dt in (("puma560-2dof", rovo.models.load("puma560-2dof"), 0.004),
                            ("ur5", from_urdf(example_robot("ur5")), 0.002)):
        n = model.n_dof
        q = model.q_reference + 0.1
        tau = model.g(q)
        K = 20.0
        t_ro = streaming_us(ReducedOrderObserver(model, K).stream(dt), q, tau, n)
        t_dob = streaming_us(DisturbanceObserver(model, K, K_d=1.0).stream(dt), q, tau, n)
        print(f"{name} ({n} joints), dt = {dt * 1e3:g} ms")
        print(f"  ReducedOrderObserver.update : {t_ro:6.2f} us")
        print(f"  DisturbanceObserver.update  : {t_dob:6.2f} us   dob/observer = {t_dob / t_ro:.2f}")


def main() -> None:
    import argparse
    import json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object of the ratios instead of the report")
    args = parser.parse_args()
    say = (lambda *a, **k: None) if args.json else print
    out = bench_ekf(say)
    out.update(bench_per_sample(say))
    if args.json:
        print(json.dumps(out))
    else:
        bench_dob()


if __name__ == "__main__":
    main()
