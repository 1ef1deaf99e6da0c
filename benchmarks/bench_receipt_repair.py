"""``--repair`` on logs stamped by a PC on receipt, and ``--method auto`` after it, against simulated truth.

A 21 s closed-loop excitation log of the PUMA 2-DOF at 1 kHz
(:func:`rovo.studies.excitation.synthesize_logs`, chapter-3 noise) is
stamped as a PC would stamp it on receipt
(:func:`rovo.logs.artefacts.receipt_stamped`: latency uniform 0.1-1 ms,
6 % of the rows repeating the previous sample, 7 % of the intervals gaps of
2-3 ticks). Per seed it prints

* the repair: the share of the kept rows within 10 µs of their true tick
  (after the one offset common to every stamp, the least latency, which is
  not in the log), that offset, and the median and largest shift reported;
* ``auto`` (:func:`rovo.select_estimator`, the exact model) on three logs of
  the same rows, repeats dropped: stamped at the true ticks, repaired, and
  as received; each one's RMS velocity error against the simulated truth
  (the first second left out), and the ratio repaired / true stamps.

    PYTHONPATH=src python3 benchmarks/bench_receipt_repair.py               # seeds 1 2 3, 15 trials
    PYTHONPATH=src python3 benchmarks/bench_receipt_repair.py --seeds 4 --trials 5
"""

from __future__ import annotations

import argparse
import time

import numpy as np

WARMUP = 1.0  # s left out of the RMS errors


def rms_error(v_hat, truth, t) -> float:
    """RMS over joints and rows after :data:`WARMUP` of ``v_hat - truth`` (rad/s)."""
    after = t - t[0] >= WARMUP
    return float(np.sqrt(np.mean((v_hat[after] - truth[after]) ** 2)))


def auto_error(model, log, truth, trials: int, seed: int) -> tuple[float, str]:
    """RMS error of ``auto`` chosen and run on ``log``, and its choice per joint."""
    from rovo import select_estimator

    sel = select_estimator(model, log, n_trials=trials, seed=seed)
    return rms_error(sel.estimate(log), truth, log.t), ", ".join(c.method for c in sel.choices)


def run(seed: int, trials: int, duration: float) -> dict:
    import rovo
    from rovo.logs import Log
    from rovo.logs.artefacts import receipt_stamped
    from rovo.logs.repair import repair_log
    from rovo.studies.excitation import synthesize_logs

    model = rovo.models.load("puma560-2dof")
    rec = synthesize_logs(model, n_logs=1, duration=duration, rate=1000.0, seed=seed)[0]
    art = receipt_stamped(rec.log, 1000 + seed)
    kept = ~art.repeated
    start = time.perf_counter()
    rep = repair_log(art.log)
    repair_s = time.perf_counter() - start
    err = rep.log.t - art.tick_times[kept]
    offset = float(np.median(err))
    truth = rec.v[art.ticks[kept]]
    q, tau = art.log.q[kept], art.log.tau[kept]
    logs = {"true stamps": Log(art.tick_times[kept], q, tau), "repaired": rep.log,
            "as received": Log(art.log.t[kept], q, tau)}
    out = {"seed": seed, "rows": len(art.log), "within_10us": float(np.mean(np.abs(err - offset) < 10e-6)),
           "offset_us": 1e6 * offset, "median_shift_us": 1e6 * rep.median_shift, "max_shift_us": 1e6 * rep.max_shift,
           "repair_s": repair_s, "grid": rep.grid}
    for name, log in logs.items():
        start = time.perf_counter()
        out[name] = auto_error(model, log, truth, trials, seed)
        print(f"    auto on the log {name}: {out[name][0]:.4g} rad/s ({out[name][1]}; {time.perf_counter() - start:.0f} s)",
              flush=True)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--trials", type=int, default=15)
    ap.add_argument("--duration", type=float, default=21.0)
    args = ap.parse_args()
    print("| seed | rows | within 10 µs | offset µs | median / max shift µs | repair s | auto RMS rad/s: true stamps "
          "| repaired | as received | repaired / true |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        r = run(seed, args.trials, args.duration)
        true, fixed, raw = (r[k][0] for k in ("true stamps", "repaired", "as received"))
        print(f"| {seed} | {r['rows']} | {100 * r['within_10us']:.2f} % | {r['offset_us']:.1f} | "
              f"{r['median_shift_us']:.0f} / {r['max_shift_us']:.0f} | {r['repair_s']:.2f} | {true:.4g} | {fixed:.4g} | "
              f"{raw:.4g} | {fixed / true:.3f} |", flush=True)


if __name__ == "__main__":
    main()
