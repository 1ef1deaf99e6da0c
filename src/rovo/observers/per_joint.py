"""A composite streaming estimator: each joint's velocity from its own estimator.

:func:`rovo.select_estimator` may choose a different estimator, or different
parameters, for each joint. :class:`PerJointEstimator` runs the few full
estimators this needs side by side on every sample and returns, for each
joint, the velocity of the estimator chosen for it. Model-free estimators
treat every joint on its own, so the joints that chose one of them with the
same integer settings share one instance (their per-joint parameters as a
vector); a model-based estimator couples the joints through the model, so it
is shared only by joints that chose exactly the same parameters.
"""

from __future__ import annotations

import numpy as np

from rovo.observers.streaming import POSITION_LIMIT, TORQUE_LIMIT, period, point

__all__ = ["PerJointEstimator"]


class PerJointEstimator:
    """Run ``parts`` — pairs ``(StreamingEstimator, joints)`` — and return each joint's velocity from its part.

    Every joint must belong to exactly one part. The interface is that of
    :class:`~rovo.observers.streaming.StreamingEstimator`: ``reset(q0, v0)``,
    then ``update(q, tau_prev, dt=...)`` once per sample.
    """

    def __init__(self, parts, dt: float):
        parts = [(est, tuple(int(j) for j in joints)) for est, joints in parts]
        if not parts:
            raise ValueError("parts must hold at least one (estimator, joints) pair")
        n = parts[0][0].n_dof
        owner = [None] * n
        for k, (est, joints) in enumerate(parts):
            if not all(hasattr(est, a) for a in ("reset", "update", "n_dof", "estimator")):
                raise ValueError(f"part {k} is not a streaming estimator: {type(est).__name__}")
            if est.n_dof != n:
                raise ValueError(f"part {k} has {est.n_dof} joints, the others {n}")
            for j in joints:
                if not 0 <= j < n or owner[j] is not None:
                    raise ValueError(f"joint {j} is out of range or given to two parts")
                owner[j] = k
        if any(o is None for o in owner):
            raise ValueError(f"joints {[j for j, o in enumerate(owner) if o is None]} have no estimator")
        self.parts = parts
        self.n_dof = n
        self.dt = period(dt)
        self._owner = owner

    @property
    def needs_torque(self) -> bool:
        """True if some part's ``update`` needs ``tau_prev``."""
        return any(est.needs_torque for est, _ in self.parts)

    def _compose(self, values) -> np.ndarray:
        out = np.empty(self.n_dof)
        for (_, joints), v in zip(self.parts, values):
            out[list(joints)] = np.asarray(v, dtype=float)[list(joints)]
        return out

    def reset(self, q0, v0=None) -> np.ndarray:
        """Start every part from ``q0`` (rad) and ``v0`` (rad/s, default 0); returns ``v0``."""
        q0 = point(q0, "q0", self.n_dof, POSITION_LIMIT)
        return self._compose([est.reset(q0, v0) for est, _ in self.parts])

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """One sample for every part; returns v̂ (rad/s), each joint's entry from its estimator.

        The sample is checked once, before any part takes it, so that a refused sample leaves every part as it was.
        """
        dt = self.dt if dt is None else period(dt)
        q = point(q, "q", self.n_dof, POSITION_LIMIT)
        if tau_prev is not None:
            tau_prev = point(tau_prev, "tau_prev", self.n_dof, TORQUE_LIMIT)
        values = []
        for est, _ in self.parts:
            extra = {"f_ext": f_ext} if f_ext is not None and est.estimator.accepts_f_ext else {}
            values.append(est.update(q, tau_prev if est.needs_torque else None, dt=dt, **extra))
        return self._compose(values)
