"""Offline estimation of a long log, against the streaming update it runs, and its memory.

Times ``rovo.observers.whole_log.estimate_velocities`` with the reduced-order observer on
a PUMA 2-DOF log of ``--rows`` rows, beside the bare streaming loop
(``ReducedOrderObserver.update`` on the same rows, prepared as lists): the
ratio is the offline path's overhead per row (target <= 2). The peak memory
traced by ``tracemalloc`` during the estimate is printed as a multiple of the
log's arrays in RAM (target <= 3).

Run: ``python benchmarks/bench_offline.py [--rows 200000]``.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

import rovo
from rovo.logs import Log
from rovo.observers.whole_log import estimate_velocities


def main(rows: int) -> None:
    model = rovo.models.load("puma560-2dof")
    rng = np.random.default_rng(0)
    t = np.arange(rows) * 0.004
    q = np.column_stack([np.sin(t), np.cos(0.7 * t)]) + 1e-3 * rng.standard_normal((rows, 2))
    tau = np.column_stack([30 + 5 * np.sin(3 * t), 5 * np.cos(t)])
    log = Log(t, q, tau)
    log_bytes = t.nbytes + q.nbytes + tau.nbytes

    obs = rovo.ReducedOrderObserver(model, [20, 20]).stream(0.004)
    q_rows, tau_rows = q.tolist(), tau.tolist()
    obs.reset(q_rows[0])
    t0 = time.perf_counter()
    for i in range(1, rows):
        obs.update(q_rows[i], tau_rows[i - 1])
    t_stream = time.perf_counter() - t0

    t0 = time.perf_counter()
    estimate_velocities(model, log, "observer", K=[20, 20])
    t_offline = time.perf_counter() - t0
    tracemalloc.start()  # a second run for memory: tracing slows every allocation
    estimate_velocities(model, log, "observer", K=[20, 20])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"rows: {rows}, log in RAM: {log_bytes / 1e6:.1f} MB")
    print(f"  streaming loop     : {t_stream / rows * 1e6:6.2f} us/row")
    print(f"  estimate_velocities: {t_offline / rows * 1e6:6.2f} us/row  ratio {t_offline / t_stream:.2f} (target <= 2)")
    print(f"  peak traced memory : {peak / 1e6:.1f} MB = {peak / log_bytes:.2f}x the log (target <= 3)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, default=200_000)
    main(parser.parse_args().rows)
