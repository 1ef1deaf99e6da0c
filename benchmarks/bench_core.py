"""Speed of the streaming observer, the batched dynamics and batched studies, as ratios against named peers.

1. One ``ReducedOrderObserver.update`` on the PUMA 2-DOF arm, beside one
   forward-dynamics evaluation of the same model (``model.fdyn`` on one
   sample, the array API a user would call) and its scalar ``fdyn_point``.
2. The batched forward dynamics of the PUMA 2-DOF and 3-DOF arms at B = 4
   and B = 1000, beside the generic base-class path
   ``ArmModel.fdyn(model, ...)`` (``np.linalg.solve(H, tau - bias)`` on the
   same model's ``H`` and ``bias``); and the closed form's per-sample path
   beside its array path (``rovo.models.componentwise.SMALL_BATCH``) on small
   batches, where the crossover lies.
3. The ``tracking`` study (both methods) for 1,000 seeds as one batched run,
   beside a Python loop of single-seed runs (a sample of the loop is timed
   and scaled to 1,000), and the batch's forward dynamics: its calls
   (counted), their cost at the batch's size, and the cost of their four
   trigonometric calls alone — what the SPEC's eight RK4 sub-steps cost
   whatever the rest of the loop does.

Run: ``python benchmarks/bench_core.py [--seeds 1000] [--loop-sample 10] [--dynamics-only] [--json]``;
``--json`` prints one object with ``tracking_1000_seeds_s`` and ``update_over_fdyn_point_puma``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import timeit

import numpy as np

import rovo
from rovo.studies.thesis import chapter3, tracking
from rovo.models import componentwise, load
from rovo.models.base import ArmModel


def median_call_us(fn, number: int = 2000, repeat: int = 15) -> float:
    """Median over ``repeat`` rounds of the mean time of one call, in microseconds."""
    return statistics.median(t / number * 1e6 for t in timeit.repeat(fn, number=number, repeat=repeat))


def bench_update(say=print) -> dict:
    model = rovo.models.load("puma560-2dof")
    obs = rovo.ReducedOrderObserver(model, K=[20, 20]).stream(0.004)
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
    say("streaming update, PUMA 2-DOF (median of one call)")
    say(f"  ReducedOrderObserver.update : {t_update:7.2f} us   (target <= 5 us)")
    say(f"  model.fdyn, one sample      : {t_fdyn:7.2f} us   update/fdyn = {t_update / t_fdyn:.2f}")
    say(f"  model.fdyn_point            : {t_point:7.2f} us   update/fdyn_point = {t_update / t_point:.2f}")
    return {"update_puma_us": t_update, "fdyn_point_puma_us": t_point, "update_over_fdyn_point_puma": t_update / t_point}


def best_call_us(fn, number: int, repeat: int = 9) -> float:
    """Best over ``repeat`` rounds of the mean time of one call, in microseconds."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def paired_us(fn, peer, number: int, rounds: int = 9) -> tuple[float, float]:
    """Best-of-``rounds`` mean call times (us) of ``fn`` and ``peer``, the rounds interleaved."""
    a = b = float("inf")
    for _ in range(rounds):
        a = min(a, best_call_us(fn, number, repeat=1))
        b = min(b, best_call_us(peer, number, repeat=1))
    return a, b


def bench_dynamics() -> None:
    print("batched forward dynamics (best of 9, interleaved)")
    for name in ("puma560-2dof", "puma560-3dof-planar"):
        model = rovo.models.load(name)
        n = model.n_dof
        for B in (4, 1000):
            rng = np.random.default_rng(0)
            q, v, tau = rng.uniform(-np.pi, np.pi, (B, n)), rng.uniform(-3, 3, (B, n)), rng.uniform(-50, 50, (B, n))
            number = 2000 if B < 100 else 100
            new, peer = paired_us(lambda: model.fdyn(q, v, tau), lambda: ArmModel.fdyn(model, q, v, tau), number)
            print(f"  {name:20s} B = {B:4d}: model.fdyn {new:8.1f} us   ArmModel.fdyn (generic) {peer:8.1f} us   "
                  f"generic/new = {peer / new:5.2f}")
    print("closed form per sample (math) vs on arrays, model.fdyn")
    default = componentwise.SMALL_BATCH
    for name in ("puma560-2dof", "puma560-3dof-planar"):
        model = rovo.models.load(name)
        for B in (2, 4, 8, 16):
            rng = np.random.default_rng(0)
            q, v, tau = (rng.uniform(-1, 1, (B, model.n_dof)) for _ in range(3))

            def on(small_batch):
                def call():
                    componentwise.SMALL_BATCH = small_batch
                    model.fdyn(q, v, tau)
                return call
            per_sample, arrays = paired_us(on(B), on(0), 2000)
            print(f"  {name:20s} B = {B:4d}: per sample {per_sample:7.1f} us   arrays {arrays:7.1f} us   "
                  f"arrays/per-sample = {arrays / per_sample:5.2f}")
    componentwise.SMALL_BATCH = default
    print(f"  (SMALL_BATCH = {default}: batches up to it run per sample)")


def time_tracking(n_seeds: int) -> float:
    """Seconds of one batched ``tracking`` run of ``n_seeds`` seeds (after a warm-up run)."""
    tracking.run([0])  # warm-up
    t0 = time.perf_counter()
    tracking.run(list(range(n_seeds)))
    return time.perf_counter() - t0


def bench_batched(n_seeds: int, loop_sample: int) -> None:
    t_batch = time_tracking(n_seeds)
    t0 = time.perf_counter()
    for s in range(loop_sample):
        tracking.run([s])
    t_loop = (time.perf_counter() - t0) / loop_sample * n_seeds
    print(f"tracking study, {n_seeds} seeds (both methods)")
    print(f"  one batched run             : {t_batch:7.2f} s    (target <= 3 s)")
    print(f"  loop of single runs (scaled): {t_loop:7.1f} s    from {loop_sample} runs")
    print(f"  speed-up batched/loop       : {t_loop / t_batch:7.1f} x  (target >= 50 x)")
    bench_batch_dynamics(n_seeds, t_batch)


def count_fdyn_calls(run) -> int:
    """Calls of the tracking model's ``fdyn`` during ``run()``, counted on its class."""
    cls = type(load(chapter3.MODEL))
    original, calls = cls.fdyn, 0

    def counted(self, *args, **kwargs):
        nonlocal calls
        calls += 1
        return original(self, *args, **kwargs)

    cls.fdyn = counted
    try:
        run()
    finally:
        cls.fdyn = original
    return calls


def bench_batch_dynamics(n_seeds: int, t_batch: float) -> None:
    """The batch's forward dynamics: calls x one batched call, and x the four trigonometric calls inside it."""
    calls = count_fdyn_calls(lambda: tracking.run([0]))  # the count does not depend on the seeds
    model = load(chapter3.MODEL)
    rng = np.random.default_rng(0)
    q, v, tau = rng.uniform(-np.pi, np.pi, (n_seeds, 2)), rng.uniform(-3, 3, (n_seeds, 2)), rng.uniform(-50, 50, (n_seeds, 2))
    q1, q2 = q[:, 0], q[:, 1]
    t_fdyn, t_trig = paired_us(lambda: model.fdyn(q, v, tau),
                               lambda: (np.cos(q2), np.sin(q2), np.cos(q1 + q2), np.cos(q1)), 200)
    print(f"  its forward dynamics        : {calls} calls (counted on one seed; the count does not depend on the seeds)")
    print(f"    {f'x one call at B = {n_seeds}':26s}: {calls * t_fdyn * 1e-6:7.2f} s    "
          f"({t_fdyn:.1f} us a call, {calls * t_fdyn * 1e-6 / t_batch:.0%} of the batch)")
    print(f"    {'x its 4 trig calls alone':26s}: {calls * t_trig * 1e-6:7.2f} s    "
          f"({t_trig:.1f} us a call: np.cos, np.sin of {n_seeds} values, the floor of any NumPy closed form)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1000)
    parser.add_argument("--loop-sample", type=int, default=10)
    parser.add_argument("--dynamics-only", action="store_true", help="only the batched forward dynamics (section 2)")
    parser.add_argument("--json", action="store_true", help="print one JSON object: tracking_<seeds>_seeds_s, "
                        "update_over_fdyn_point_puma (and the times they come from)")
    args = parser.parse_args()
    if args.json:
        import json

        out = bench_update(lambda *a, **k: None)
        out[f"tracking_{args.seeds}_seeds_s"] = time_tracking(args.seeds)
        print(json.dumps(out))
        return
    if not args.dynamics_only:
        bench_update()
    bench_dynamics()
    if not args.dynamics_only:
        bench_batched(args.seeds, args.loop_sample)


if __name__ == "__main__":
    main()
