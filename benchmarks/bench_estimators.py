"""Speed of the model-based estimators' streaming updates, as ratios against named peers measured in the same run.

1. The extended Kalman filter (``ekf``, ``ekf-disturbance``) on the Panda of
   ``example-robot-data`` (7 joints, fingers locked, URDF damping): one
   ``update`` beside one bare ``pinocchio.aba(model, data, q, v, tau)`` and one
   ``pinocchio.computeABADerivatives`` (the filter's one dynamics call) on
   preallocated arrays. Target: EKF update <= 5 x aba.
2. The disturbance observer (``observer-dob``, torque form) beside
   ``ReducedOrderObserver.update`` (the thesis observer, same gain and
   rule) on the PUMA 2-DOF and the UR5.

Times are the best of 15 rounds of 2,000 calls. Run: ``python benchmarks/bench_estimators.py``.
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


def bench_ekf() -> None:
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
    print(f"panda ({n} joints), dt = {dt * 1e3:g} ms")
    print(f"  pinocchio.aba                   : {t_aba:6.2f} us")
    print(f"  pinocchio.computeABADerivatives : {t_der:6.2f} us   derivatives/aba = {t_der / t_aba:.2f}")
    for label, cls in (("ekf", ExtendedKalmanFilter), ("ekf-disturbance", ExtendedKalmanDisturbanceFilter)):
        t_up = streaming_us(cls(model, dt=dt), q, tau, n)
        print(f"  {label + ' update':32s}: {t_up:6.2f} us   update/aba = {t_up / t_aba:.2f}  (target <= 5)")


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
    bench_ekf()
    bench_dob()


if __name__ == "__main__":
    main()
