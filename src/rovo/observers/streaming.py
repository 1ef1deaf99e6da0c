"""The streaming contract shared by every velocity estimator (SPEC 8).

Each estimator exists in two forms:

* a *functional* form — a frozen description (model and gains) with pure
  ``init(q0, v0) -> state`` and ``step(state, q, tau_prev, dt) -> (state, v_hat)``
  that work on batches ``(..., n)``; the simulator runs many seeds or gain
  sets through it at once;
* a *streaming* object for a control loop: ``reset(q0, v0=None)``, then one
  ``update(q, tau_prev)`` per sample, returning the estimate of that sample.

:class:`StreamingEstimator` is the object form of any functional estimator;
estimators with a faster single-sample path override :meth:`update`.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite_array, positive_scalar


def point(value, name: str, n: int) -> list[float]:
    """One sample of ``n`` finite floats as a list, or a ``ValueError`` naming ``name``."""
    if isinstance(value, np.ndarray) and value.shape == (n,):
        out = value.tolist()
    else:
        try:
            out = [float(x) for x in value]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a sequence of {n} numbers, got {value!r}") from exc
        if len(out) != n:
            raise ValueError(f"{name} must have {n} entries (one per joint), got {len(out)}")
    if not all(map(math.isfinite, out)):
        raise ValueError(f"{name} must be finite, got {out}")
    return out


class StreamingEstimator:
    """Object form of a functional estimator for a sample-by-sample loop.

    Parameters
    ----------
    estimator
        A functional estimator: ``init``, ``step``, ``check_dt`` and attribute ``model``.
    dt : float
        Sampling period Δ in seconds; ``update(..., dt=...)`` overrides it
        for one sample (variable Δ from log timestamps).
    """

    needs_torque = False

    def __init__(self, estimator, dt: float):
        self.estimator = estimator
        self.n_dof = estimator.model.n_dof
        self.dt = positive_scalar(dt, "dt")
        estimator.check_dt(self.dt)
        self._state = None
        self._ready = False

    @property
    def state(self):
        """The estimator's state after the last ``reset``/``update``, as arrays."""
        return self._state

    def reset(self, q0, v0=None) -> np.ndarray:
        """Start from position ``q0`` (rad) and velocity guess ``v0`` (rad/s, default 0).

        Returns the estimate of the first sample (``v0``).
        """
        n = (self.n_dof,)
        q0 = finite_array(q0, "q0", shape=n)
        v0 = np.zeros(n) if v0 is None else finite_array(v0, "v0", shape=n)
        self._state = self.estimator.init(q0, v0)
        self._ready = True
        return v0.copy()

    def _check_update(self, q, tau_prev, dt):
        if not self._ready:
            raise RuntimeError("call reset(q0) before update()")
        q = point(q, "q", self.n_dof)
        if tau_prev is None:
            if self.needs_torque:
                raise ValueError("tau_prev is required: this estimator uses the applied torque")
            tau_prev = [0.0] * self.n_dof
        else:
            tau_prev = point(tau_prev, "tau_prev", self.n_dof)
        dt = self.dt if dt is None else positive_scalar(dt, "dt")
        return q, tau_prev, dt

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """Take the sample ``q`` (rad) and the torque held since the last one; return v̂ (rad/s).

        ``f_ext`` is the contact force measured with ``tau_prev``, for
        estimators that use it (the reduced-order observer, (5.5)).
        """
        q, tau_prev, dt = self._check_update(q, tau_prev, dt)
        extra = {} if f_ext is None else {"f_ext": finite_array(f_ext, "f_ext")}
        self._state, v_hat = self.estimator.step(self._state, np.array(q), np.array(tau_prev), dt, **extra)
        return v_hat
