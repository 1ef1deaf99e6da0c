"""Stream the reduced-order observer over the example log, one sample at a time, as a control loop would.

The estimator comes from the registry (``rovo estimate --list-methods``);
each update takes the position measured at this sample, the torque applied
since the previous one, and the period from the log's timestamps. The log is
simulated, so the estimate is compared with the true velocity saved beside
it, and with the plain backward difference on the same samples.

Run from anywhere: ``python3 examples/stream_estimator.py [LOG.csv [TRUTH.csv]]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import rovo
from rovo.logs import read_velocities
from rovo.observers import get

HERE = Path(__file__).resolve().parent
K = 20.0  # observer gain (1/s), both joints
SETTLED = 1.0  # s: errors are measured after the start-up transient


def stream(name: str, model, log, **params) -> np.ndarray:
    """The estimates of the registered estimator ``name`` at every sample of ``log``, fed one sample at a time."""
    estimator = get(name).stream(model, dt=float(log.t[1] - log.t[0]), **params)
    v_hat = [estimator.reset(log.q[0])]
    for i in range(1, len(log)):
        v_hat.append(estimator.update(log.q[i], log.tau[i - 1], dt=float(log.t[i] - log.t[i - 1])))
    return np.array(v_hat)


def main(log_path: Path, truth_path: Path) -> None:
    model = rovo.models.load("puma560-2dof")
    log = rovo.read_log(log_path, model.n_dof)
    _, v_true = read_velocities(truth_path, model.n_dof)
    rate = (len(log) - 1) / (log.t[-1] - log.t[0])
    print(f"{log_path.name}: {len(log)} samples, {log.t[-1] - log.t[0]:g} s at {rate:.6g} Hz, {model.name}")
    late = log.t >= SETTLED
    for label, v_hat in ((f"observer (K = {K:g} 1/s)", stream("observer", model, log, K=K)),
                         ("backward difference", stream("difference", model, log))):
        rms = np.sqrt(np.mean((v_hat[late] - v_true[late]) ** 2, axis=0))
        print(f"{label}: RMS error after {SETTLED:g} s {' '.join(f'{x:.4g}' for x in rms)} rad/s; "
              f"mean |v_hat| {' '.join(f'{x:.4g}' for x in np.mean(np.abs(v_hat), axis=0))} rad/s")


if __name__ == "__main__":
    args = [Path(a) for a in sys.argv[1:]]
    main(args[0] if args else HERE / "puma560_2dof.csv", args[1] if len(args) > 1 else HERE / "puma560_2dof_truth.csv")
