"""Cost of one streaming update of the reduced-order observer, as ratios against named peers.

For the PUMA 2-DOF (analytic) and the UR5 (URDF, Pinocchio) it prints the
median time of one ``ReducedOrderObserver.update`` (the fast single-sample
path), of the generic :class:`~rovo.observers.streaming.StreamingEstimator`
over the same functional :class:`~rovo.observers.ReducedOrder` (the path
every other estimator takes), and of one bare ``model.fdyn_point`` call, with
the ratios update / fdyn_point and generic / fast. The first ratio is what
the contract costs on top of the model; the second is why the observer keeps
its own streaming class. Last, the adaptive observer's update (its one-sample
path on the planar family) against the reduced-order observer's.

Run: ``python benchmarks/bench_streaming.py``.
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

import rovo
from rovo.observers import ReducedOrder, StreamingEstimator


def median_call_us(fn, number: int = 2000, repeat: int = 15) -> float:
    """Best over ``repeat`` rounds of the mean time of one call (µs): the least disturbed by other load."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def arms():
    yield "PUMA 2-DOF", rovo.models.load("puma560-2dof"), 0.004, 20.0
    try:
        from rovo.models.urdf import example_robot, from_urdf
    except ImportError:
        return
    yield "UR5", from_urdf(example_robot("ur5")), 0.002, 10.0


def time_updates(obs, n: int) -> float:
    rng = np.random.default_rng(0)
    q0 = np.full(n, 0.3)
    qs = (q0 + 1e-4 * rng.standard_normal((4096, n))).tolist()
    tau = [1.0] * n
    obs.reset(q0)
    it = iter(range(10**9))
    return median_call_us(lambda: obs.update(qs[next(it) & 4095], tau))


def bench_adaptive() -> None:
    """The adaptive observer (4.9)-(4.10) on the PUMA 2-DOF with its payload unknown, against the reduced-order observer."""
    model = rovo.models.load("puma560-2dof-payload")
    adaptive = time_updates(rovo.AdaptiveObserver(model, [30, 20], 5.0, 0.004, bounds=(0.0, 5.0)), 2)
    reduced = time_updates(rovo.ReducedOrderObserver(model, [30, 20], 0.004), 2)
    print(f"AdaptiveObserver.update {adaptive:.2f} us, ReducedOrderObserver.update {reduced:.2f} us, "
          f"ratio {adaptive / reduced:.2f} (target <= 3)")


def main() -> None:
    print(f"{'arm':12s} {'update (us)':>12s} {'generic (us)':>13s} {'fdyn_point (us)':>16s} {'update/fdyn':>12s} {'generic/update':>15s}")
    for name, model, dt, K in arms():
        n = model.n_dof
        fast = time_updates(rovo.ReducedOrderObserver(model, K, dt), n)
        generic = time_updates(StreamingEstimator(ReducedOrder(model, K), dt), n)
        q, v, tau = [0.3] * n, [0.1] * n, [1.0] * n
        bare = median_call_us(lambda: model.fdyn_point(q, v, tau))
        print(f"{name:12s} {fast:12.2f} {generic:13.2f} {bare:16.2f} {fast / bare:12.2f} {generic / fast:15.2f}")
    bench_adaptive()


if __name__ == "__main__":
    main()
