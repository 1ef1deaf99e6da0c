r"""The smoother contract: a whole log in, velocity and acceleration per joint out.

A *smoother* is the non-causal counterpart of an estimator
(:mod:`rovo.observers.base`): at row :math:`i` it uses every row of the log,
before and after. It is a frozen description (model, parameters, options)
declared as estimators are (:class:`~rovo.observers.base.Parameter`,
:class:`~rovo.observers.base.Option`, the :func:`smoother` decorator), with
one pure function

* ``smooth(t, q, tau=None) -> Smoothed(v, a)`` — the timestamps
  :math:`t` ``(N,)`` (strictly increasing, may be non-uniform), the measured
  positions ``(..., N, n)`` (leading axes: a batch of logs on the same
  timestamps) and, for the smoothers that use the model, the torque
  ``(..., N, n)`` applied from :math:`t_i` to :math:`t_{i+1}`; it returns the
  velocity (rad/s) and acceleration (rad/s²) at every row, shaped as ``q``.

*Linear* smoothers (every model-free one here) are linear in the positions
of each joint, with weights that depend on the timestamps and the
parameters only: :math:`\hat v = D y`, :math:`\hat a = A y` per joint. They
implement :meth:`LinearSmoother.columns` (one joint, many columns at once);
the truth-free choice (:mod:`rovo.smoothers.criterion`) uses their weights
exactly by smoothing unit vectors.

The registry (:mod:`rovo.smoothers.registry`) lists them by name for
``rovo estimate --offline --method NAME`` and ``rovo.estimate(..., offline=True)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, NamedTuple

import numpy as np

from rovo.models.base import ArmModel
from rovo.observers.base import Estimator, Option, Parameter, estimator, joint_count

#: Fewest rows a smoother takes (a derivative of a derivative needs three).
MIN_ROWS = 5


class Smoothed(NamedTuple):
    """Velocity (rad/s) and acceleration (rad/s²) at every row, each shaped as the positions ``(..., N, n)``."""

    v: np.ndarray
    a: np.ndarray


def smoother(cls):
    """Make ``cls`` a frozen dataclass whose parameter and option fields come from its declarations (:func:`rovo.observers.base.estimator`)."""
    return estimator(cls)


def check_timestamps(t) -> np.ndarray:
    """``t`` as a finite, strictly increasing float array of at least :data:`MIN_ROWS` rows; ``ValueError`` naming it."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < MIN_ROWS:
        raise ValueError(f"t must have shape (N,) with N >= {MIN_ROWS}, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t must be finite")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        raise ValueError(f"t must be strictly increasing, but t[{i + 1}] = {t[i + 1]:.9g} s follows t[{i}] = {t[i]:.9g} s")
    return t


def check_rows(value, name: str, N: int, n: int) -> np.ndarray:
    """``value`` as a finite float array ``(..., N, n)``; ``ValueError`` naming ``name`` and the expected shape."""
    x = np.asarray(value, dtype=float)
    if x.ndim < 2 or x.shape[-2:] != (N, n):
        raise ValueError(f"{name} must have shape (..., {N}, {n}) (one row per timestamp, one column per joint), "
                         f"got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite (it has NaN or infinite entries)")
    return x


class Smoother(ABC):
    """Abstract base of every smoother (module docstring): subclasses declare ``parameters`` and ``options`` and implement :meth:`_smooth`."""

    n_dof: int

    #: The smoother uses the arm's dynamic model (and the torque).
    needs_model: ClassVar[bool] = False
    #: The smoother uses the applied torque.
    needs_torque: ClassVar[bool] = False
    #: Linear in the positions of each joint (:class:`LinearSmoother`).
    linear: ClassVar[bool] = False
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    options: ClassVar[tuple[Option, ...]] = ()

    #: Every declared parameter and option checked as an estimator's are, then :meth:`derive`.
    __post_init__ = Estimator.__post_init__

    def _joints(self) -> int:
        return self.n_dof

    def derive(self) -> None:
        """Check what involves several parameters; nothing by default."""

    def smooth(self, t, q, tau=None) -> Smoothed:
        """Velocity and acceleration at every row of the log ``(t, q[, tau])`` (module docstring); inputs checked, naming the argument."""
        t = check_timestamps(t)
        q = check_rows(q, "q", t.size, self.n_dof)
        if self.needs_torque:
            if tau is None:
                raise ValueError(f"{type(self).__name__} needs the torque tau (it uses the model)")
            tau = check_rows(tau, "tau", t.size, self.n_dof)
            q, tau = np.broadcast_arrays(q, tau)
        return self._smooth(t, q, tau)

    @abstractmethod
    def _smooth(self, t: np.ndarray, q: np.ndarray, tau) -> Smoothed:
        """:meth:`smooth` on checked inputs."""

    @classmethod
    def create(cls, model, n_dof: int, **params) -> "Smoother":
        """Build from the registry's keywords: ``cls(model, **params)``, or ``cls(n_dof, **params)`` without a model."""
        return cls(model, **params) if cls.needs_model else cls(n_dof, **params)


@smoother
class ModelFreeSmoother(Smoother):
    """A smoother that uses no model: ``n_dof`` (a number of joints, or a model for its ``n_dof``) is its first field."""

    n_dof: int

    def _joints(self) -> int:
        object.__setattr__(self, "n_dof", joint_count(self.n_dof))
        return self.n_dof


class LinearSmoother(ModelFreeSmoother):
    """A model-free smoother linear in each joint's positions: :meth:`columns` smooths many columns of one joint at once."""

    linear: ClassVar[bool] = True

    @abstractmethod
    def columns(self, t: np.ndarray, Y: np.ndarray, joint: int) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration ``(N, K)`` of the columns ``Y`` ``(N, K)`` of joint ``joint`` (its parameters)."""

    def _smooth(self, t, q, tau) -> Smoothed:
        batch = q.shape[:-2]
        N, n = q.shape[-2:]
        flat = q.reshape((-1, N, n))
        v, a = np.empty_like(flat), np.empty_like(flat)
        for j in range(n):
            vj, aj = self.columns(t, flat[:, :, j].T, j)
            v[:, :, j], a[:, :, j] = vj.T, aj.T
        return Smoothed(v.reshape(batch + (N, n)), a.reshape(batch + (N, n)))


class ModelBasedSmoother(Smoother):
    """A smoother that uses the arm's dynamic model (attribute ``model``) and the torque."""

    needs_model: ClassVar[bool] = True
    needs_torque: ClassVar[bool] = True

    @property
    def n_dof(self) -> int:
        """Number of joints of the model."""
        return self.model.n_dof

    def _joints(self) -> int:
        if not isinstance(self.model, ArmModel):
            raise ValueError(f"model must be a rovo ArmModel, got {type(self.model).__name__}")
        return self.model.n_dof


def gradient(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    r"""Second-order differences on the real timestamps along axis 0 (:func:`numpy.gradient`, one-sided of order 2 at the ends).

    At an interior row with intervals :math:`h_l, h_r`,
    :math:`\dot x_i = [h_l^2 x_{i+1} - h_r^2 x_{i-1} + (h_r^2 - h_l^2)x_i]/[h_l h_r(h_l + h_r)]`,
    exact for a parabola.
    """
    return np.gradient(x, t, axis=0, edge_order=2)


__all__ = ["MIN_ROWS", "LinearSmoother", "ModelBasedSmoother", "ModelFreeSmoother", "Smoothed", "Smoother",
           "check_rows", "check_timestamps", "gradient", "smoother"]
