"""The streaming form of the per-joint estimators whose sample step is defined once, in :mod:`rovo._compiled.steps`.

:class:`ScalarStream` keeps one small state per joint as Python floats
(or a short list) and runs the step function of :mod:`rovo._compiled.steps`
on it, joint by joint, interpreted: the same function the compiled
whole-log loops inline, so a stream and a compiled pass over a log agree to
rounding (``tests/observers/test_compiled_equals_streaming.py``). The
checks are those of :class:`~rovo.observers.streaming.StreamingEstimator`:
a sample is refused before the state changes, an update whose estimate or
state is not finite is refused and the last good state kept;
:attr:`state` and :attr:`estimate` give the functional form's state and
estimate as arrays.

A subclass defines :meth:`ScalarStream._start` (the per-joint states from
``q0`` and ``v0``), :meth:`ScalarStream._advance` (the next states and the
velocities) and :meth:`ScalarStream._arrays` (the functional state).
"""

from __future__ import annotations

from abc import ABCMeta, abstractmethod

import numpy as np

from rovo.observers.streaming import (POSITION_LIMIT, TORQUE_LIMIT, StreamingEstimator, broken_state,
                                      check_finite_estimate, overflow_error, point)

__all__ = ["ScalarStream", "per_joint_floats"]


def per_joint_floats(value, n: int) -> list[float]:
    """A scalar or ``(n,)`` parameter as ``n`` Python floats."""
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).tolist()


def _finite(values) -> bool:
    total = sum(values)
    return total - total == 0.0


class ScalarStream(StreamingEstimator, metaclass=ABCMeta):
    """A streaming estimator that runs a step of :mod:`rovo._compiled.steps` per joint on floats (module docstring)."""

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        self._joints = None
        self._v = None

    @abstractmethod
    def _start(self, q0: list, v0: list | None) -> list:
        """The per-joint states at ``q0`` (rad) with the velocity guess ``v0`` (rad/s, ``None``: not given)."""

    @abstractmethod
    def _advance(self, joints: list, q: list, dt: float) -> tuple[list, list]:
        """The per-joint states after the sample ``q`` over ``dt``, and the velocities; ``joints`` left unchanged."""

    @abstractmethod
    def _arrays(self, joints: list):
        """The functional estimator's state (arrays) of the per-joint states."""

    def _flat(self, joints: list) -> list:
        """Every float of the per-joint states (checked finite)."""
        return [x for s in joints for x in s]

    def _problem(self, joints: list) -> str | None:
        """What makes the new per-joint states unusable, or ``None``: by default a non-finite entry."""
        return None if _finite(self._flat(joints)) else "not finite"

    @property
    def state(self):
        """The state after the last good ``reset``/``update``, as the functional estimator's arrays."""
        return None if self._joints is None else self._arrays(self._joints)

    @property
    def estimate(self):
        """The full estimate of the last sample, as the functional form reports it."""
        if self._joints is None:
            return None
        if self._count == 0:
            return self.estimator.initial_estimate(self.state, np.array(self._v))
        return self._full_estimate(self._joints, self._v)

    def _full_estimate(self, joints, v):
        from rovo.observers.base import Estimate

        return Estimate(np.array(v))

    def reset(self, q0, v0=None) -> np.ndarray:
        """Start from ``q0`` (rad) and the velocity guess ``v0`` (rad/s, default 0); returns ``v0``."""
        n = self.n_dof
        q0 = point(q0, "q0", n, POSITION_LIMIT)
        v0 = None if v0 is None else point(v0, "v0", n, TORQUE_LIMIT)
        self._joints = self._start(q0, v0)
        self._v = [0.0] * n if v0 is None else list(v0)
        self._ready = True
        self._count = 0
        return np.array(self._v)

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """Take the sample ``q`` (rad) over ``dt``; return v̂ (rad/s). ``tau_prev`` is checked and unused."""
        q, _, dt = self._check_update(q, tau_prev, dt, f_ext)
        self.estimator.check_dt(dt)
        try:
            joints, v = self._advance(self._joints, q, dt)
        except ArithmeticError as exc:  # a Python float overflowed or divided by zero
            raise overflow_error(exc, self._count) from None
        check_finite_estimate(v, self._count)
        problem = self._problem(joints)
        if problem is not None:
            raise broken_state(self._count, problem)
        self._joints, self._v = joints, v
        return np.array(v)
