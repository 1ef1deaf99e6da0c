"""Tuning throughput: trials per second on ``tracking`` with 8 seeds per trial, batched against a loop.

A trial simulates its gains over all seeds as one batched run; the peer is
the same trial as a Python loop of single-seed runs, timed in the same
process. Run: ``python benchmarks/bench_tuning.py [--trials 10] [--seeds 8]``.
"""

from __future__ import annotations

import argparse
import time

from rovo.studies.tuning_problems import get_problem
from rovo.tuning import evaluate, tune


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--seeds", type=int, default=8)
    args = parser.parse_args()
    problem = get_problem("tracking", "observer")
    seeds = list(range(args.seeds))
    evaluate(problem, problem.thesis_gains, [0])  # warm-up

    t0 = time.perf_counter()
    tune(problem, n_trials=args.trials, seeds=seeds, storage=None, study_name="bench", sampler_seed=0)
    study_s = time.perf_counter() - t0

    t0 = time.perf_counter()
    evaluate(problem, problem.thesis_gains, seeds)
    batched_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for s in seeds:
        evaluate(problem, problem.thesis_gains, [s])
    loop_s = time.perf_counter() - t0

    print(f"tracking/observer, {args.seeds} seeds per trial")
    print(f"  study of {args.trials} trials       : {study_s:6.1f} s  = {args.trials / study_s:.2f} trials/s")
    print(f"  one trial, batched seeds     : {batched_s:6.2f} s")
    print(f"  one trial, loop of {args.seeds} runs    : {loop_s:6.2f} s")
    print(f"  speed-up batched/loop        : {loop_s / batched_s:6.1f} x")


if __name__ == "__main__":
    main()
