r"""Identification with velocities and accelerations from an offline smoother, and one refinement pass with the identified model.

Batch identification (:mod:`rovo.identification.batch`) filters each log at
zero phase and takes :math:`\dot q, \ddot q` from Savitzky–Golay derivatives
of the filtered positions; the regressor :math:`Y(q, \dot q, \ddot q)` and the
torque are then filtered alike. Here the velocity and acceleration come
instead from a smoother of :mod:`rovo.smoothers` run on the same uniform rows
(the truth-free choice per joint by default); the rest is unchanged, so the
two identifications differ only in the derivatives. With ``refine``, a second
identification takes them from the EKF's RTS smoother on the model just
identified (``ekf-disturbance-rts``, :math:`\sigma_\tau` the first fit's
torque residual per joint). Each result's error on held-out logs is the
usual prediction (:func:`rovo.identification.batch.predict`), so the
comparison says whether the derivatives changed the model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rovo.logs.log import Log
from rovo.logs.smoothing import Smoothed


def _uniform_rows(sm: Smoothed) -> Log:
    """The rows the filter ran on (the log itself, or its resampling onto the uniform grid), with the held torque."""
    from scipy import interpolate

    N, dt = len(sm.full[0]), 1.0 / sm.settings.fs
    t = sm.t[0] - sm.keep.start * dt + dt * np.arange(N)
    log = sm.log
    if not sm.resampled and len(log.t) == N:
        return Log(log.t, log.q, log.tau)
    q = interpolate.CubicSpline(log.t, log.q, axis=0)(t)
    held = np.clip(np.searchsorted(log.t, t, side="right") - 1, 0, len(log.t) - 1)
    return Log(t, q, log.tau[held])


def offline_derivatives(smoothed: list[Smoothed], model=None, method: str = "auto", **params) -> list[Smoothed]:
    """Each filtered log with its velocity and acceleration from the smoother ``method`` (module docstring)."""
    from rovo.smoothers.offline import estimate_offline

    out = []
    for sm in smoothed:
        rows = _uniform_rows(sm)
        est = estimate_offline(model, rows, method, **params)
        full = (sm.full[0], est.v, est.a)
        out.append(replace(sm, v=est.v[sm.keep], a=est.a[sm.keep], full=full))
    return out


@dataclass
class OfflineIdentification:
    """The identification with the filter's derivatives, with the offline smoother's, and refined; each one's held-out error.

    ``holdout`` maps ``"filter"``, ``"offline"`` (and ``"refined"``) to the
    relative RMS torque error per joint on the held-out logs (mean over them).
    """

    filtered: object
    offline: object
    refined: object | None
    holdout: dict

    def report(self) -> list[str]:
        """One line per variant: its held-out relative RMS torque error per joint, and the change from the filter's."""
        base = self.holdout.get("filter")
        lines = []
        for name, err in self.holdout.items():
            change = "" if name == "filter" or base is None else \
                f" ({100 * (np.mean(err) / np.mean(base) - 1):+.1f} % of the mean against the filter's derivatives)"
            lines.append(f"{name}: held-out RMS torque error {', '.join(f'{100 * e:.1f}' for e in err)} %{change}")
        return lines


def _holdout_error(result, holdout) -> np.ndarray | None:
    from rovo.identification.batch import predict

    if not holdout:
        return None
    return np.mean([f.relative_rms_error for f in predict(result, holdout)], axis=0)


def identify_offline(model, logs, params, *, holdout=None, refine: bool = False, method: str = "auto", **options) -> OfflineIdentification:
    """Identify ``params`` of ``model`` from ``logs`` with the filter's derivatives and with an offline smoother's (module docstring).

    ``options`` go to :func:`rovo.identification.batch.identify` (``cutoff``,
    ``order``, ``log_names``, ...); ``holdout`` are logs to predict.
    """
    from rovo.identification.batch import identify

    filtered = identify(model, logs, params, warn=False, **options)
    offline = identify(model, logs, params, warn=False, derivatives=lambda s: offline_derivatives(s, None, method), **options)
    refined = None
    if refine:
        arm = model.with_theta(offline.theta())
        sigma_tau = np.maximum(offline.joint_sigma, 1e-3)
        smoother = lambda s: offline_derivatives(s, arm, "ekf-disturbance-rts", sigma_tau=sigma_tau,  # noqa: E731
                                                 sigma_d=3.0 * sigma_tau)
        refined = identify(model, logs, params, warn=False, derivatives=smoother, **options)
    results = {"filter": filtered, "offline": offline, "refined": refined}
    errors = {k: _holdout_error(r, holdout) for k, r in results.items() if r is not None}
    return OfflineIdentification(filtered, offline, refined, {k: e for k, e in errors.items() if e is not None})


__all__ = ["OfflineIdentification", "identify_offline", "offline_derivatives"]
