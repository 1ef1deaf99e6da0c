"""Cost of one streaming update of the reduced-order observer, as ratios against named peers.

For the PUMA 2-DOF (analytic) and the UR5 (URDF, Pinocchio) it prints the
time of one ``ReducedOrderObserver.update`` (the fast single-sample path), of
the generic :class:`~rovo.observers.streaming.StreamingEstimator` over the
same functional :class:`~rovo.observers.ReducedOrderObserver` (the path every other
estimator takes), and of one bare ``model.fdyn_point`` call, with the ratios
update / fdyn_point and generic / fast. The first ratio is what the contract
costs on top of the model; the second is why the observer keeps its own
streaming class. Last, per case, the adaptive observer's update against the
reduced-order observer's on the same arm, gains and period (the two timed in
alternating rounds), as the ratio adaptive / reduced-order (target 3 or
less): the PUMA 2-DOF with its payload mass unknown (4.4.1), the two-link
point-mass arm of 2.2 with its five lumped parameters unknown, and the UR5
and the xArm7 with their ten payload parameters unknown (the xArm7's damped
light wrist is stiff: both observers take the semi-implicit update there).
Every time is the best over 15
rounds of the mean CPU time of one call (:func:`median_call_us`).

Run: ``python benchmarks/bench_streaming.py``.
"""

from __future__ import annotations

import math
import time
import timeit

import numpy as np

import rovo
from rovo.observers import ReducedOrderObserver, StreamingEstimator


def median_call_us(fn, number: int = 2000, repeat: int = 15) -> float:
    """Best over ``repeat`` rounds of the mean CPU time of one call (µs): the least disturbed by other load.

    CPU time of this process (``time.process_time``), so that the time
    slices other jobs of a shared machine take do not count.
    """
    return min(timeit.repeat(fn, number=number, repeat=repeat, timer=time.process_time)) / number * 1e6


def arms():
    yield "PUMA 2-DOF", rovo.models.load("puma560-2dof"), 0.004, 20.0
    try:
        from rovo.models.urdf import example_robot, from_urdf
    except ImportError:
        return
    yield "UR5", from_urdf(example_robot("ur5")), 0.002, 10.0


def update_call(obs, n: int, tau=None):
    """``obs`` reset, and a call of its ``update`` on positions jittering about 0.3 rad with torque ``tau`` (default 1 N·m)."""
    rng = np.random.default_rng(0)
    q0 = np.full(n, 0.3)
    qs = (q0 + 1e-4 * rng.standard_normal((4096, n))).tolist()
    tau = [1.0] * n if tau is None else tau
    obs.reset(q0)
    it = iter(range(10**9))
    return lambda: obs.update(qs[next(it) & 4095], tau)


def time_updates(obs, n: int, tau=None) -> float:
    """Best-of mean time of one ``obs.update`` (µs), :func:`update_call`."""
    return median_call_us(update_call(obs, n, tau))


def best_alternating_us(fns, number: int = 2000, repeat: int = 15) -> list[float]:
    """:func:`median_call_us` of each of ``fns``, their rounds alternating so that a change of load meets every one."""
    best = [math.inf] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            best[k] = min(best[k], timeit.Timer(fn, timer=time.process_time).timeit(number))
    return [b / number * 1e6 for b in best]


def adaptive_cases():
    """``(name, model, K, gamma, dt, bounds, a0)`` of the adaptive-vs-reduced-order comparison."""
    yield "PUMA 2-DOF payload", rovo.models.load("puma560-2dof-payload"), [30, 20], 5.0, 0.004, (0.0, 5.0), None
    arm = rovo.models.load("two-link-point-mass")  # a0 = 0 would make H = 0: start from half the true values
    yield "two-link point mass", arm, [30, 20], 1.0, 0.004, None, 0.5 * arm.theta[arm.parameterisation.unknown_index]
    try:
        from rovo.models.urdf import example_robot, from_urdf
    except ImportError:
        return
    lo = np.array([0.0, -0.5, -0.5, -0.5] + [-0.2] * 6)
    yield "UR5 payload", from_urdf(example_robot("ur5")), 10.0, 0.5, 0.002, (lo, -lo + np.r_[5.0, [0.0] * 9]), None
    # the URDF's joint damping makes the light wrist stiff: both observers take the semi-implicit update
    yield "xArm7 payload", from_urdf(example_robot("xarm7")), 10.0, 0.5, 0.002, (lo, -lo + np.r_[5.0, [0.0] * 9]), None


def bench_adaptive() -> None:
    """The adaptive observer (4.9)-(4.10) against the reduced-order observer, case by case."""
    print(f"\n{'adaptive vs RO':20s} {'adaptive (us)':>14s} {'RO (us)':>9s} {'ratio':>7s}   (target ratio <= 3)")
    for name, model, K, gamma, dt, bounds, a0 in adaptive_cases():
        n = model.n_dof
        hold = model.g(np.full(n, 0.3)).tolist()  # the arm held still: x̂ and â stay bounded over every repeat
        adaptive, reduced = best_alternating_us([
            update_call(rovo.AdaptiveObserver(model, K, gamma, bounds=bounds, a0=a0).stream(dt), n, hold),
            update_call(rovo.ReducedOrderObserver(model, K).stream(dt), n, hold),
        ])
        print(f"{name:20s} {adaptive:14.2f} {reduced:9.2f} {adaptive / reduced:7.2f}")


def main() -> None:
    print(f"{'arm':12s} {'update (us)':>12s} {'generic (us)':>13s} {'fdyn_point (us)':>16s} {'update/fdyn':>12s} {'generic/update':>15s}")
    for name, model, dt, K in arms():
        n = model.n_dof
        fast = time_updates(rovo.ReducedOrderObserver(model, K).stream(dt), n)
        generic = time_updates(StreamingEstimator(ReducedOrderObserver(model, K), dt), n)
        q, v, tau = [0.3] * n, [0.1] * n, [1.0] * n
        bare = median_call_us(lambda: model.fdyn_point(q, v, tau))
        print(f"{name:12s} {fast:12.2f} {generic:13.2f} {bare:16.2f} {fast / bare:12.2f} {generic / fast:15.2f}")
    bench_adaptive()


if __name__ == "__main__":
    main()
