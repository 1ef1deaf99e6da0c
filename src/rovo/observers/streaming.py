"""The streaming form of every velocity estimator (SPEC 8).

A functional estimator (:mod:`rovo.observers.base`) is pure and batched; a
control loop wants an object: ``reset(q0, v0=None)``, then one
``update(q, tau_prev)`` per sample, returning the estimate of that sample.
:class:`StreamingEstimator` is that object for any functional estimator.
Estimators with a measured faster single-sample path subclass it and
override :meth:`~StreamingEstimator.update` (the reduced-order observer).

Inputs are checked strictly, before the state changes: a sample is a
sequence (or 1-D array) of ``n`` real numbers — not a string, a mapping,
booleans or complex numbers —, finite and within what an arm can report
(:data:`POSITION_LIMIT`, :data:`TORQUE_LIMIT`), and the period a real number
in :data:`PERIOD_RANGE`; a sample outside them raises ``ValueError`` naming
the argument, and the state is the one before it. Outputs are checked too:
an update whose estimate or new state is not finite (or whose covariance
would lose its positive variances) raises ``FloatingPointError`` naming the
sample, and the estimator keeps the last good state
(:attr:`StreamingEstimator.state`), so the next valid sample continues
from it as if the refused one had not been given.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from rovo._util.checks import finite_array, positive_scalar
from rovo.logs.log import MIN_INTERVAL


#: Shortest and longest period of one update (s): below 1 ns (the resolution of ROS time) two samples are one;
#: beyond 1e6 s (11.6 days) a state carries nothing over, and the covariance algebra loses its precision.
PERIOD_RANGE = (MIN_INTERVAL, 1e6)
#: Largest magnitude of a position (rad, or m): beyond it a float's resolution of the position is coarser than
#: 1e-10, and no encoder reports it.
POSITION_LIMIT = 1e6
#: Largest magnitude of a torque (N·m) or velocity guess (rad/s) accepted from a caller.
TORQUE_LIMIT = 1e9


def point(value, name: str, n: int, limit: float | None = None) -> list[float]:
    """One sample of ``n`` finite real numbers as a list, or a ``ValueError`` naming ``name``.

    ``limit``: the largest magnitude admitted (:data:`POSITION_LIMIT`, :data:`TORQUE_LIMIT`).
    """
    kind = type(value)
    if kind is list or kind is tuple:
        for x in value:
            if type(x) is not float:  # the common case (floats) costs one type check per entry
                if not all(isinstance(y, Real) and not isinstance(y, (bool, np.bool_)) for y in value):
                    raise ValueError(f"{name} must be a sequence of {n} real numbers, got {value!r}")
                value = [float(y) for y in value]
                break
        out = list(value)
    elif isinstance(value, np.ndarray):
        if value.shape != (n,) or value.dtype.kind not in "fiu":
            raise ValueError(f"{name} must be a real array of shape ({n},), got {value.dtype} of shape {value.shape}")
        out = value.astype(float).tolist()
    else:
        raise ValueError(f"{name} must be a sequence of {n} numbers (list, tuple or array), got {type(value).__name__}")
    if len(out) != n:
        raise ValueError(f"{name} must have {n} entries (one per joint), got {len(out)}")
    if not all(map(math.isfinite, out)):
        raise ValueError(f"{name} must be finite, got {out}")
    if limit is not None and not all(-limit <= x <= limit for x in out):
        raise ValueError(f"{name} must be within ±{limit:g} on every joint (beyond what an arm reports), got {out}")
    return out


def period(value, name: str = "dt") -> float:
    """A sampling period: a real number (not a bool or a string) in :data:`PERIOD_RANGE` (s)."""
    lo, hi = PERIOD_RANGE
    if type(value) is float and lo <= value <= hi:  # the common case, checked cheaply
        return value
    if not isinstance(value, Real) or isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a number of seconds, got {value!r}")
    value = positive_scalar(value, name)
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be between {lo:g} s and {hi:g} s, got {value!r} s (timestamps that close are one "
                         "sample; a gap that long is a new log)")
    return value


def check_finite_estimate(v_hat, count: int) -> None:
    """Raise ``FloatingPointError`` if the estimate of update number ``count`` is not finite.

    One sum tells: it is NaN or infinite when an entry is (or, harmlessly,
    when finite entries beyond 1e308 overflow it), and ``s - s`` is then NaN.
    """
    total = sum(v_hat)
    if total - total != 0.0:
        raise FloatingPointError(
            f"the estimate became non-finite at update {count}: the inputs were finite, so the estimator diverged "
            "(a gain, a period or a speed beyond what its update holds on this arm); its last good state is kept "
            "(.state), reset() to start again"
        )


def broken_state(count: int, what: str = "not finite") -> FloatingPointError:
    """The ``FloatingPointError`` of an update whose new state would be ``what``; the last good state is kept."""
    return FloatingPointError(
        f"update {count} would leave the estimator's state {what} (a period, a gain or a speed beyond what its update "
        "holds); the sample is refused and the last good state is kept (.state)"
    )


def overflow_error(exc: ArithmeticError, count: int) -> FloatingPointError:
    """The ``FloatingPointError`` of a one-sample path on floats whose update ``count`` overflowed or divided by zero."""
    return FloatingPointError(f"the observer's update {count} overflowed ({exc}); its last good state is kept")


class StreamingEstimator:
    """Object form of a functional estimator for a sample-by-sample loop.

    Parameters
    ----------
    estimator : Estimator
        A functional estimator (:class:`rovo.observers.base.Estimator`).
    dt : float
        Nominal sampling period Δ in seconds; ``update(..., dt=...)``
        overrides it for one sample (variable Δ from log timestamps).
    """

    def __init__(self, estimator, dt: float):
        self.estimator = estimator
        self.n_dof = estimator.n_dof
        for p in (p for p in estimator.parameters if p.per_joint):
            shape = np.shape(getattr(estimator, p.name))
            if shape not in ((), (self.n_dof,)):
                raise ValueError(f"{p.name} must be a scalar or have shape ({self.n_dof},) (one value per joint) for a streaming "
                                 f"estimator, got {shape}")
        self.dt = period(dt)
        estimator.check_dt(self.dt)
        self._state = None
        self._estimate = None
        self._ready = False
        self._count = 0

    @property
    def needs_torque(self) -> bool:
        """True if ``update`` needs ``tau_prev``."""
        return self.estimator.needs_torque

    @property
    def state(self):
        """The estimator's state after the last good ``reset``/``update``, as arrays."""
        return self._state

    @property
    def estimate(self):
        """The full estimate of the last sample (``v_hat`` and whatever else the estimator reports)."""
        return self._estimate

    def reset(self, q0, v0=None) -> np.ndarray:
        """Start from position ``q0`` (rad) and velocity guess ``v0`` (rad/s, default 0).

        Returns the estimate of the first sample (``v0``).
        """
        n = self.n_dof
        q0 = np.array(point(q0, "q0", n, POSITION_LIMIT))
        v0 = np.zeros(n) if v0 is None else np.array(point(v0, "v0", n, TORQUE_LIMIT))
        self._state = self.estimator.init(q0, v0)
        self._estimate = self.estimator.initial_estimate(self._state, v0)
        self._ready = True
        self._count = 0
        return v0.copy()

    def _check_update(self, q, tau_prev, dt, f_ext=None):
        if not self._ready:
            raise RuntimeError("call reset(q0) before update()")
        q = point(q, "q", self.n_dof, POSITION_LIMIT)
        if tau_prev is None:
            if self.needs_torque:
                raise ValueError("tau_prev is required: this estimator uses the applied torque")
            tau_prev = [0.0] * self.n_dof
        else:
            tau_prev = point(tau_prev, "tau_prev", self.n_dof, TORQUE_LIMIT)
        if f_ext is not None and not self.estimator.accepts_f_ext:
            raise ValueError(f"f_ext is not used by {type(self.estimator).__name__}: it takes no contact force")
        dt = self.dt if dt is None else period(dt)
        self._count += 1
        return q, tau_prev, dt

    def update_over(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """:meth:`update` after an interval of any length, such as a log's gap; return v̂ (rad/s).

        An interval the estimator's explicit update does not admit is taken in
        :meth:`~rovo.observers.base.Estimator.substeps` equal updates, the
        position interpolated linearly from the last sample's to ``q`` and
        the torque held (:mod:`rovo.observers.base`); any other is one
        :meth:`update`. The sample is checked before any substep; a substep
        refused as diverged keeps the state of the substeps before it.
        """
        dt = self.dt if dt is None else period(dt)
        m = self.estimator.substeps(dt)
        if m == 1:
            return self.update(q, tau_prev, f_ext, dt=dt)
        if not self._ready:
            raise RuntimeError("call reset(q0) before update()")
        q = np.array(point(q, "q", self.n_dof, POSITION_LIMIT))
        if tau_prev is not None:
            tau_prev = point(tau_prev, "tau_prev", self.n_dof, TORQUE_LIMIT)
        q_prev = np.asarray(self.state.q_prev, dtype=float)
        for j in range(1, m + 1):
            v_hat = self.update((q if j == m else q_prev + (q - q_prev) * (j / m)).tolist(), tau_prev, f_ext, dt=dt / m)
        self._count -= m - 1  # one sample
        return v_hat

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """Take the sample ``q`` (rad) and the torque held since the last one; return v̂ (rad/s).

        ``f_ext`` is the contact force measured with ``tau_prev``, for
        estimators that accept it (the reduced-order observer, (5.5)). The
        full estimate is :attr:`estimate`.
        """
        q, tau_prev, dt = self._check_update(q, tau_prev, dt, f_ext)
        self.estimator.check_dt(dt)
        extra = {} if f_ext is None else {"f_ext": finite_array(f_ext, "f_ext")}
        with np.errstate(all="ignore"):
            try:
                state, estimate = self.estimator.step(self._state, np.array(q), np.array(tau_prev), dt, **extra)
            except np.linalg.LinAlgError as exc:
                raise ValueError(f"dt = {dt!r} s: update {self._count} cannot be computed with this sample's period "
                                 f"({exc}); the sample is refused and the last good state is kept") from None
        v_hat = np.asarray(estimate.v_hat, dtype=float)
        check_finite_estimate(v_hat.tolist(), self._count)
        problem = self.estimator.state_problem(state)
        if problem is not None:
            raise broken_state(self._count, problem)
        self._state, self._estimate = state, estimate
        return v_hat
