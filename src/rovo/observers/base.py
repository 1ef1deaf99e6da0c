r"""The estimator contract, declared (SPEC 8).

Every velocity estimator of rovo is a *functional* estimator: a frozen
description (model, gains, options) with pure functions over batches
``(..., n)``,

* ``init(q0, v0) -> state`` — the state at the first sample;
* ``initial_estimate(state, v0) -> Estimate`` — what it reports there;
* ``step(state, q, tau_prev, dt, f_ext=None) -> (state, Estimate)`` — one
  sample: the position :math:`q(i)`, the torque :math:`\tau(i-1)` held since
  the last sample, the period :math:`\Delta_i` (variable), and for the
  estimators that take it the contact force measured with ``tau_prev``.

An :class:`Estimate` always has ``v_hat`` (rad/s); estimators that know more
return a named tuple whose first field is ``v_hat`` and whose other fields
(an acceleration, a disturbance, a parameter estimate, a covariance) the
simulator records per sample.

Class attributes declare what an estimator needs — ``needs_model``,
``needs_torque``, ``accepts_f_ext``, ``accepts_v0`` —, what it reports beside
the velocity (``parameter_estimate``) and which parameters it has
(:class:`Parameter`: name, unit, default, tuning range) and which options
(:class:`Option`: a choice among named rules). The registry
(:mod:`rovo.observers.registry`), the offline estimator, the command line and
the tuner read nothing else. :class:`~rovo.observers.streaming.StreamingEstimator`
runs any of them sample by sample.

An explicit (Euler-type) update :math:`x(i) = (1 - k\Delta)x(i-1) + \dots` is
stable only for :math:`k\Delta < 2`; an estimator names the gains under such a
limit with :meth:`Estimator.explicit_gains`, and :meth:`Estimator.check_dt`
refuses a period that breaks it (:data:`EXPLICIT_LIMIT`).

**A long interval** of a log (a gap of dropped samples) is handled where it
is, by one rule for every estimator: an interval that :meth:`~Estimator.check_dt`
refuses is crossed in :meth:`~Estimator.substeps` equal steps, the fewest
power of two that it admits, with the position interpolated linearly from
the last sample to the new one and the torque held
(:meth:`Estimator.step_over`; a stream's
:meth:`~rovo.observers.streaming.StreamingEstimator.update_over`). Every
other interval is one :meth:`~Estimator.step`, as before. The estimate
after the gap is that of the same update run finely along the straight
line between the samples on either side, so the gap costs what the line
misses of the motion and nothing of the estimator's stability.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, fields, is_dataclass
from math import isfinite
from numbers import Real
from typing import Any, ClassVar, NamedTuple

import numpy as np

from rovo._util.checks import choice, finite_array, per_joint
from rovo.models.base import ArmModel

#: Largest admitted :math:`k\Delta` of an explicit update. The linear part is
#: stable below 2, but the nonlinear loop (3.4) adds :math:`\Delta H^{-1}(F +
#: 2C)` to it: in the thesis's noise-free PUMA 2-DOF tracking loop the Euler
#: observer holds to :math:`k\Delta = 1.7` and its error reaches
#: :math:`10^3` rad/s at 1.9. At 1.5 the linear error factor is :math:`-0.5`,
#: a margin of 0.5 for the model's own rates (tests/observers/test_streaming_guarantees.py).
EXPLICIT_LIMIT = 1.5
#: Most substeps an interval is crossed in (:meth:`Estimator.substeps`); an interval needing more is refused.
MAX_SUBSTEPS = 2**16


def explicit_cap(dt: float) -> float:
    r"""The largest explicit gain (1/s) a tuner searches at period ``dt``: :math:`0.95\,\ell/\Delta` (:data:`EXPLICIT_LIMIT`).

    5 % inside the limit, so that a gain at the edge of the search does not
    meet :meth:`Estimator.check_dt` on a log whose period jitters.
    """
    return 0.95 * EXPLICIT_LIMIT / dt


class Estimate(NamedTuple):
    """What every estimator reports at a sample: the velocity estimate (rad/s)."""

    v_hat: np.ndarray


@dataclass(frozen=True)
class Parameter:
    """A tunable parameter of an estimator.

    Attributes
    ----------
    name : str
        Keyword of the estimator's constructor (``"K"``, ``"K_f"``, ...).
    unit : str
        Physical unit (``"1/s"``, ``"rad"``, ``"N·m"``, ``""``).
    doc : str
        One line saying what it is.
    default : float or None
        Value used when none is given; ``None`` makes the parameter required.
    low, high : float
        Search range for tuning (per entry).
    per_joint : bool
        One value per joint (a scalar is broadcast); else a scalar or the
        estimator's own length (documented in ``doc``).
    log_scale : bool
        Search the range log-uniformly.
    integer : bool
        An integer parameter (a window length, an order).
    tuned : bool
        Searched by the tuner. ``False`` for a property of the sensor (a
        noise level, an encoder step) that is set from the log or a data
        sheet, not fitted: the tuner holds it at the given or typical value.
    domain : {"positive", "nonnegative", "real"}
        The values it may take (each entry): > 0, >= 0 or any finite number.
    minimum, maximum : int, optional
        The admitted range of an integer parameter (``minimum`` default 1).

    A :func:`estimator` class's field of this name, its default and its
    check (:meth:`check`) all come from this declaration.
    """

    name: str
    unit: str
    doc: str
    default: float | None = None
    low: float = 1e-2
    high: float = 1e3
    per_joint: bool = True
    log_scale: bool = True
    integer: bool = False
    tuned: bool = True
    domain: str = "positive"
    minimum: int | None = None
    maximum: int | None = None

    @property
    def required(self) -> bool:
        """True if the parameter has no default."""
        return self.default is None

    @property
    def typical(self) -> float:
        """The default, or without one the middle of the range (geometric on a log scale): a first value to try."""
        if self.default is not None:
            return float(self.default)
        middle = float(np.sqrt(self.low * self.high)) if self.log_scale else 0.5 * (self.low + self.high)
        return float(round(middle)) if self.integer else middle

    @property
    def annotation(self) -> str:
        """The type of the estimator's field of this parameter."""
        return "int" if self.integer else "np.ndarray"

    def check(self, value, n: int):
        """``value`` checked against the declaration and shaped as the estimator keeps it; ``ValueError`` naming it.

        An integer is an ``int`` in ``[minimum, maximum]``; a per-joint value
        an array broadcast to ``(..., n)``; any other a finite array. Every
        entry must lie in :attr:`domain`.
        """
        if self.integer:
            return integer_parameter(value, self.name, 1 if self.minimum is None else self.minimum, self.maximum)
        if self.per_joint and self.domain != "real":
            return per_joint(value, self.name, n, allow_zero=self.domain == "nonnegative")
        arr = finite_array(value, self.name)
        if self.per_joint:
            return np.broadcast_to(arr, arr.shape[:-1] + (n,)).copy() if arr.ndim else np.full(n, float(arr))
        bad = {"positive": arr <= 0, "nonnegative": arr < 0, "real": np.zeros(arr.shape, dtype=bool)}[self.domain]
        if np.any(bad):
            raise ValueError(f"{self.name} must be {'positive' if self.domain == 'positive' else '>= 0'}, got {value!r}")
        return arr


@dataclass(frozen=True)
class Option:
    """A non-tunable choice of an estimator (an update rule, a law); its field comes from it, as a :class:`Parameter`'s."""

    name: str
    choices: tuple[str, ...]
    default: str
    doc: str

    annotation = "str"

    def check(self, value, n: int) -> str:
        """``value`` if it is one of :attr:`choices`; ``ValueError`` naming the option otherwise."""
        return choice(value, self.name, self.choices)


def estimator(cls):
    """Make ``cls`` a frozen dataclass whose parameter and option fields are made from its declarations.

    For every :class:`Parameter` and :class:`Option` of ``cls.parameters``
    and ``cls.options`` that no base class has as a field and the class
    does not answer by a property (the adaptive observers' ``gamma``, held
    by their :class:`~rovo.observers.adaptive.ParameterAdaptation`), a field
    of that name is added, with the declaration's default (none for a required
    parameter), after the class's own fields without a default and before
    those with one. The field is checked by the declaration when the
    estimator is built (:meth:`Estimator.__post_init__`). So a parameter is
    declared once: its name, unit, default, range, scale and check.
    """
    inherited = {f.name for base in cls.__mro__[1:] if is_dataclass(base) for f in fields(base)}
    own = dict(cls.__dict__.get("__annotations__", {}))
    declared = [d for d in (*cls.parameters, *cls.options)
                if d.name not in inherited and not isinstance(getattr(cls, d.name, None), property)]
    for d in declared:
        if d.name in own:
            raise TypeError(f"{cls.__name__}.{d.name} is declared as a parameter or option: give it no field of its own")
    bare = {name: kind for name, kind in own.items() if name not in cls.__dict__}
    rest = {name: kind for name, kind in own.items() if name in cls.__dict__}
    made = {}
    for d in declared:
        made[d.name] = d.annotation
        if d.default is not None:
            setattr(cls, d.name, d.default)
    cls.__annotations__ = {**bare, **made, **rest}
    return dataclass(frozen=True)(cls)


class Estimator(ABC):
    """Abstract base of every functional estimator (module docstring).

    Subclasses are frozen dataclasses made by :func:`estimator` (their
    parameters' fields come from their declarations). They set the class
    attributes, implement :meth:`init` and :meth:`step`, derive from
    :class:`ModelFreeEstimator` (``n_dof`` a field) or
    :class:`ModelBasedEstimator` (``n_dof`` the model's), and compute what
    their parameters imply in :meth:`derive`. :meth:`stream` gives the
    object a control loop holds.
    """

    n_dof: int

    #: The estimator uses the arm's dynamic model.
    needs_model: ClassVar[bool] = False
    #: The estimator uses the applied torque (``tau_prev``).
    needs_torque: ClassVar[bool] = True
    #: The estimator takes a measured contact force in ``step(..., f_ext=...)``.
    accepts_f_ext: ClassVar[bool] = False
    #: The estimator starts from the velocity guess ``v0`` of :meth:`init`. ``False`` for an estimate
    #: that is a function of the positions alone (a backward difference, a polynomial fit), for which
    #: ``v0`` is only what is reported at the first sample.
    accepts_v0: ClassVar[bool] = True
    #: The field of the estimator's :class:`Estimate` that holds an estimate of the model's
    #: ``unknown`` parameters, in that order (the adaptive observer's ``"a_hat"``); ``None`` if none.
    parameter_estimate: ClassVar[str | None] = None
    #: The estimator also estimates the torque the model misses (a disturbance state), so a model
    #: that explains the log's torque badly costs it less than an estimator that trusts the model.
    estimates_disturbance: ClassVar[bool] = False
    #: Tunable parameters, keywords of the constructor.
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    #: Named choices, keywords of the constructor.
    options: ClassVar[tuple[Option, ...]] = ()
    #: The streaming class :meth:`stream` builds (a faster single-sample path); ``None``: the generic one.
    streaming: ClassVar[type | None] = None
    #: Where the period stood among the positional arguments of the streaming class of rovo 0.1 that had
    #: this class's name (``ReducedOrderObserver(model, K, dt)``), if a number there cannot be one of the
    #: class's own arguments; such a call, or one with ``dt=``, still gives the stream (:meth:`__new__`).
    legacy_dt_position: ClassVar[int | None] = None

    def __new__(cls, *args, **kwargs):
        """The estimator, or for a call in the form of rovo 0.1's streaming class (a period ``dt``) its :meth:`stream`, with a ``DeprecationWarning``."""
        at = cls.legacy_dt_position
        if "dt" in kwargs or (at is not None and len(args) > at and isinstance(args[at], Real)
                              and not isinstance(args[at], bool)):
            args = list(args)
            dt = kwargs.pop("dt") if "dt" in kwargs else args.pop(at)
            warnings.warn(f"{cls.__name__}(..., dt) is the streaming form of rovo 0.1: build the estimator and take "
                          f"its stream, {cls.__name__}(...).stream(dt)", DeprecationWarning, stacklevel=2)
            return cls(*args, **kwargs).stream(dt)
        return super().__new__(cls)

    def __post_init__(self):
        """Check every declared parameter and option (their fields as given; ``None``: the default), then :meth:`derive`."""
        n = self._joints()
        names = {f.name for f in fields(self)}
        for declaration in (*self.parameters, *self.options):
            if declaration.name in names:
                value = getattr(self, declaration.name)
                if value is None and declaration.default is not None:
                    value = declaration.default
                object.__setattr__(self, declaration.name, declaration.check(value, n))
        self.derive()

    def _joints(self) -> int:
        return self.n_dof

    def derive(self) -> None:
        """Check what involves several parameters and compute what they imply; nothing by default.

        Derived values are :func:`functools.cached_property` where they can be.
        """

    def stream(self, dt: float):
        """The streaming form for a control loop at nominal period ``dt`` (s): ``reset(q0)``, then ``update(q, tau_prev)``.

        A :class:`~rovo.observers.streaming.StreamingEstimator`, or the
        estimator's own faster single-sample path (:attr:`streaming`),
        tested equal to it.
        """
        from rovo.observers.streaming import StreamingEstimator

        return (self.streaming or StreamingEstimator)(self, dt)

    @abstractmethod
    def init(self, q0, v0=None) -> Any:
        """State at the first sample: position ``q0`` (rad), velocity guess ``v0`` (rad/s, default 0)."""

    def initial_estimate(self, state, v0) -> Estimate:
        """The estimate at the first sample (``v0``); estimators that report more override it."""
        return Estimate(np.asarray(v0, dtype=float))

    @abstractmethod
    def step(self, state, q, tau_prev, dt: float, f_ext=None) -> tuple[Any, Estimate]:
        """One sample: returns ``(new_state, Estimate)``."""

    def state_problem(self, state) -> str | None:
        """What makes ``state`` unusable (``"not finite"``, a negative variance), or ``None``.

        The streaming form refuses an update that would leave such a state
        (:mod:`rovo.observers.streaming`). By default every entry of every
        field must be finite; estimators with a covariance or fields that are
        NaN by design override it.
        """
        for field, value in zip(getattr(state, "_fields", ()), state):
            if not np.all(np.isfinite(value)):
                return f"not finite ({field})"
        return None

    def explicit_gains(self) -> dict[str, np.ndarray]:
        r"""Gains (1/s) of an explicit update, whose :math:`k\Delta` must stay below :data:`EXPLICIT_LIMIT`."""
        return {}

    def check_dt(self, dt: float) -> None:
        r"""Refuse a period at which an explicit update of this estimator diverges (:math:`k\Delta \ge` limit)."""
        for name, gain in self.explicit_gains().items():
            worst = float(np.max(gain)) * dt
            if worst >= EXPLICIT_LIMIT:
                raise ValueError(
                    f"{name} * dt must be < {EXPLICIT_LIMIT:g} on every joint for {type(self).__name__}'s "
                    f"explicit update (got {worst:.3g} with dt = {dt:g}); {self.explicit_remedy(name)}"
                )

    def explicit_remedy(self, name: str) -> str:
        """What to do when the gain ``name`` breaks the explicit limit."""
        return f"use a smaller {name} or dt"

    def substeps(self, dt: float) -> int:
        """Equal steps an interval ``dt`` is crossed in: 1 where :meth:`check_dt` admits it, else the fewest power of two it admits.

        ``ValueError`` if even :data:`MAX_SUBSTEPS` are not enough (module docstring).
        """
        m = 1
        while True:
            try:
                self.check_dt(dt / m)
                return m
            except ValueError as exc:
                if m >= MAX_SUBSTEPS:
                    raise ValueError(f"an interval of {dt:g} s is too long for {MAX_SUBSTEPS} substeps of "
                                     f"{type(self).__name__}'s explicit update ({exc})") from None
                m *= 2

    def step_over(self, state, q, tau_prev, dt: float, f_ext=None) -> tuple[Any, Estimate]:
        """:meth:`step` over an interval of any length: :meth:`substeps` equal steps (module docstring).

        The position runs linearly from ``state.q_prev`` (the last sample's,
        kept by every estimator with explicit gains) to ``q``; the torque and
        the contact force are held.
        """
        m = self.substeps(dt)
        extra = {} if f_ext is None else {"f_ext": f_ext}
        if m == 1:
            return self.step(state, q, tau_prev, dt, **extra)
        q = np.asarray(q, dtype=float)
        q_prev = np.asarray(state.q_prev, dtype=float)
        for j in range(1, m + 1):
            state, estimate = self.step(state, q if j == m else q_prev + (q - q_prev) * (j / m), tau_prev, dt / m,
                                        **extra)
        return state, estimate

    @classmethod
    def create(cls, model, n_dof: int, **params) -> "Estimator":
        """Build from the registry's keywords: ``cls(model, **params)``, or ``cls(n_dof, **params)`` without a model."""
        return cls(model, **params) if cls.needs_model else cls(n_dof, **params)


@estimator
class ModelFreeEstimator(Estimator):
    """An estimator that uses no model: ``n_dof`` (a number of joints, or a model for its ``n_dof``) is its first field."""

    n_dof: int

    def _joints(self) -> int:
        object.__setattr__(self, "n_dof", joint_count(self.n_dof))
        return self.n_dof


class ModelBasedEstimator(Estimator):
    """An estimator that uses the arm's dynamic model (attribute ``model``)."""

    needs_model: ClassVar[bool] = True

    @property
    def n_dof(self) -> int:
        """Number of joints of the model."""
        return self.model.n_dof

    def _joints(self) -> int:
        return self.model.n_dof


def covariance_problem(x, P) -> str | None:
    """What makes a Kalman filter's mean ``x`` and covariance ``P`` unusable (non-finite entries, a negative variance), or ``None``."""
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(P))):
        return "not finite"
    if np.any(np.diagonal(P, axis1=-2, axis2=-1) < 0):
        return "with a negative variance in its covariance"
    return None


def joint_count(model_or_n) -> int:
    """``n_dof`` of a model, or a positive int itself (the first argument of a model-free estimator)."""
    if isinstance(model_or_n, (int, np.integer)) and not isinstance(model_or_n, bool):
        if model_or_n < 1:
            raise ValueError(f"n_dof must be >= 1, got {model_or_n}")
        return int(model_or_n)
    if not isinstance(model_or_n, ArmModel):
        raise ValueError(f"expected a model or a number of joints, got {model_or_n!r}")
    return int(model_or_n.n_dof)


def integer_parameter(value, name: str, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``; an integral float (``2.0``, from the command line) is accepted."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) or not isfinite(float(value)) \
            or float(value) != int(value):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an integer {span}, got {out}")
    return out


__all__ = ["EXPLICIT_LIMIT", "MAX_SUBSTEPS", "Estimate", "explicit_cap", "Estimator", "ModelBasedEstimator", "ModelFreeEstimator", "Option", "Parameter",
           "covariance_problem", "estimator", "integer_parameter", "joint_count"]
