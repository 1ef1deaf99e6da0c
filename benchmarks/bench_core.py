"""Speed of the streaming observer and of batched studies, as ratios against named peers.

1. One ``ReducedOrderObserver.update`` on the PUMA 2-DOF arm, beside one
   forward-dynamics evaluation of the same model (``model.fdyn`` on one
   sample, the array API a user would call) and its scalar ``fdyn_point``.
2. The ``tracking`` study (both methods) for 1,000 seeds as one batched run,
   beside a Python loop of single-seed runs (a sample of the loop is timed
   and scaled to 1,000).

Run: ``python benchmarks/bench_core.py [--seeds 1000] [--loop-sample 10]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import timeit

import numpy as np

import rovo
from rovo.experiments import tracking


def median_call_us(fn, number: int = 2000, repeat: int = 15) -> float:
    """Median over ``repeat`` rounds of the mean time of one call, in microseconds."""
    return statistics.median(t / number * 1e6 for t in timeit.repeat(fn, number=number, repeat=repeat))


def bench_update() -> None:
    model = rovo.models.load("puma560-2dof")
    obs = rovo.ReducedOrderObserver(model, K=[20, 20], dt=0.004)
    q, tau = np.array([0.3, -0.2]), np.array([25.0, 5.0])
    obs.reset(q)
    rng = np.random.default_rng(0)
    qs = q + 1e-4 * rng.standard_normal((4096, 2))
    it = iter(range(10**9))

    def one_update():
        obs.update(qs[next(it) & 4095], tau)

    t_update = median_call_us(one_update)
    v = np.array([0.1, 0.2])
    t_fdyn = median_call_us(lambda: model.fdyn(q, v, tau))
    ql, vl, tl = q.tolist(), v.tolist(), tau.tolist()
    t_point = median_call_us(lambda: model.fdyn_point(ql, vl, tl))
    print("streaming update, PUMA 2-DOF (median of one call)")
    print(f"  ReducedOrderObserver.update : {t_update:7.2f} us   (target <= 5 us)")
    print(f"  model.fdyn, one sample      : {t_fdyn:7.2f} us   update/fdyn = {t_update / t_fdyn:.2f}")
    print(f"  model.fdyn_point            : {t_point:7.2f} us   update/fdyn_point = {t_update / t_point:.2f}")


def bench_batched(n_seeds: int, loop_sample: int) -> None:
    tracking.run([0])  # warm-up
    t0 = time.perf_counter()
    tracking.run(list(range(n_seeds)))
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    for s in range(loop_sample):
        tracking.run([s])
    t_loop = (time.perf_counter() - t0) / loop_sample * n_seeds
    print(f"tracking study, {n_seeds} seeds (both methods)")
    print(f"  one batched run             : {t_batch:7.2f} s    (target <= 10 s)")
    print(f"  loop of single runs (scaled): {t_loop:7.1f} s    from {loop_sample} runs")
    print(f"  speed-up batched/loop       : {t_loop / t_batch:7.1f} x  (target >= 50 x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1000)
    parser.add_argument("--loop-sample", type=int, default=10)
    args = parser.parse_args()
    bench_update()
    bench_batched(args.seeds, args.loop_sample)


if __name__ == "__main__":
    main()
