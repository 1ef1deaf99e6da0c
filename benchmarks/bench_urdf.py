"""Speed of the streaming observer on URDF arms, as a ratio against one bare ``pinocchio.aba`` call.

For the UR5 and the Panda of ``example-robot-data`` (URDF damping; the
Panda's fingers locked), the median time of one ``ReducedOrderObserver.update``
(default ``"auto"`` rule, which is ``"zoh"`` on these arms) and of the
``"semi-implicit"`` update (the stiff arms' rule), beside one
``pinocchio.aba(model, data, q, v, tau)`` on the same Pinocchio model with
preallocated arrays. Target: update <= 2 x aba.

Run: ``python benchmarks/bench_urdf.py``.
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np
import pinocchio

import rovo
from rovo.models.urdf import example_robot, from_urdf


def median_call_us(fn, number: int = 5000, repeat: int = 15) -> float:
    """Median over ``repeat`` rounds of the mean time of one call, in microseconds."""
    return statistics.median(t / number * 1e6 for t in timeit.repeat(fn, number=number, repeat=repeat))


def bench(name: str, dt: float) -> None:
    model = from_urdf(example_robot(name))
    n = model.n_dof
    q = model.q_reference + 0.1
    v, tau = np.full(n, 0.2), model.g(q)
    pm = model.pinocchio_model
    pd = pm.createData()
    t_aba = median_call_us(lambda: pinocchio.aba(pm, pd, q, v, tau))
    print(f"{name} ({n} joints), dt = {dt * 1e3:g} ms")
    print(f"  pinocchio.aba                : {t_aba:6.2f} us")
    qs = q + 1e-4 * np.random.default_rng(0).standard_normal((4096, n))
    for disc in ("auto", "semi-implicit"):
        obs = rovo.ReducedOrderObserver(model, 10.0, discretisation=disc).stream(dt)
        obs.reset(q)
        it = iter(range(10**9))
        t_up = median_call_us(lambda: obs.update(qs[next(it) & 4095], tau))
        label = f"update ({obs.discretisation})"
        print(f"  {label:29s}: {t_up:6.2f} us   update/aba = {t_up / t_aba:.2f}  (target <= 2)")
    ql, vl, tl = q.tolist(), v.tolist(), tau.tolist()
    t_point = median_call_us(lambda: model.fdyn_point(ql, vl, tl))
    print(f"  model.fdyn_point             : {t_point:6.2f} us   fdyn_point/aba = {t_point / t_aba:.2f}")


def main() -> None:
    bench("ur5", 0.002)
    bench("panda", 0.001)


if __name__ == "__main__":
    main()
