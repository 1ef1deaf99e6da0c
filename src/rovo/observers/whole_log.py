r"""Offline velocity estimation: run a streaming estimator over a whole log.

The log's timestamps give the sampling period of every update, so logs with
jitter or dropped samples are handled: row 0 starts the estimator,
``reset(q[0], v0)``, and row *i ≥ 1* is one update with the position of row
*i*, the torque held since row *i − 1* and :math:`\Delta_i = t_i - t_{i-1}`:

.. math::

    \hat v_i = \mathrm{update}(q_i,\ \tau_{i-1},\ \Delta_i).

This is exactly the loop a controller runs (SPEC 0), so on a log written by
a simulation the observer reproduces the simulation's own estimate.

An interval longer than an estimator's explicit update admits (a gap of
dropped samples, :math:`k\Delta_i` beyond
:data:`~rovo.observers.base.EXPLICIT_LIMIT`) is crossed in equal substeps
along the straight line between its two samples
(:meth:`~rovo.observers.streaming.StreamingEstimator.update_over`), so one
gap is handled where it is instead of refusing the whole log.

Where a sample is missing, the torque of the row before the gap is taken as
held over the whole gap; that is an approximation if the real torque changed
during it.

>>> import numpy as np, rovo
>>> from rovo.logs import Log
>>> model = rovo.models.load("puma560-2dof")
>>> t = np.array([0.0, 0.004, 0.010])
>>> log = Log(t, np.zeros((3, 2)), np.zeros((3, 2)))
>>> estimate_velocities(model, log, "difference")
array([[0., 0.],
       [0., 0.],
       [0., 0.]])
"""

from __future__ import annotations

from os import PathLike
from typing import NamedTuple

import numpy as np

from rovo.logs.log import Log
from rovo.models.base import ArmModel
from rovo.observers import get
from rovo.observers.base import Estimator

__all__ = ["LogEstimate", "check_model_on_log", "estimate", "estimate_log", "estimate_velocities"]

#: Rows converted to plain floats at a time (bounds the memory of a long log).
CHUNK_ROWS = 4096


class LogEstimate(NamedTuple):
    """The estimate at every row of a log: ``v_hat`` ``(N, n)`` (rad/s) and the estimator's other outputs, ``(N, k)`` each."""

    v_hat: np.ndarray
    extras: dict


def long_intervals(estimator, t: np.ndarray) -> set[int]:
    """Indices ``i`` of the intervals ``t[i + 1] - t[i]`` that the estimator's explicit update crosses in substeps.

    (:meth:`~rovo.observers.base.Estimator.substeps`.) Checked longest first:
    an interval shorter than one that needs no substep needs none either.
    ``ValueError`` naming the sample after an interval too long for any.
    """
    dt = np.diff(t)
    out: set[int] = set()
    for i in np.argsort(dt)[::-1]:
        try:
            if estimator.substeps(float(dt[i])) == 1:
                break
        except ValueError as exc:
            raise ValueError(f"sample {i + 1} (t = {t[i + 1]:.6g} s): {exc}") from None
        out.add(int(i))
    return out


def estimate_log(model: ArmModel | None, log: Log, method: str | Estimator, *, v0=None, **params) -> LogEstimate:
    r"""Run an estimator over every row of a log.

    Parameters
    ----------
    model : ArmModel or None
        The arm's model (``None`` for a model-free method). Its ``n_dof``
        must match the log.
    log : Log
        Times, measured positions and applied torques (:func:`rovo.logs.read_log`).
    method : str or Estimator
        A name of :data:`rovo.observers.REGISTRY` (``rovo estimate --list-methods``),
        built with ``params``, or an estimator already built (then no ``params``).
    v0 : array_like, shape (n,), optional
        Velocity guess at row 0 (rad/s, default 0); it is the estimate
        returned for row 0.
    **params
        The method's parameters and options (``K=[20, 20]``,
        ``discretisation="euler"``, ...); ``None`` values are ignored.

    Returns
    -------
    LogEstimate
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log (see rovo.logs.read_log), got {type(log).__name__}")
    if model is not None and log.n_dof != model.n_dof:
        raise ValueError(f"the log has {log.n_dof} joints but the model has {model.n_dof}")
    if isinstance(method, Estimator):
        if params:
            raise ValueError(f"an estimator already built takes no parameters, got {', '.join(params)}")
        estimator, method = method, type(method).__name__
    else:
        estimator = get(method).build(model, n_dof=log.n_dof, **params)
    if estimator.n_dof != log.n_dof:
        raise ValueError(f"the log has {log.n_dof} joints but the estimator has {estimator.n_dof}")
    t, q, tau = log.t, log.q, log.tau
    dt = np.diff(t)
    long = long_intervals(estimator, t)  # crossed in substeps (rovo.observers.base): a gap is handled where it is
    # the stream's nominal period, one it admits (every update passes its own)
    dt0 = float(dt.min()) / estimator.substeps(float(dt.min())) if dt.size else 1.0
    est = estimator.stream(dt0)

    n = log.n_dof
    v_hat = np.empty((t.shape[0], n))
    v_hat[0] = est.reset(q[0], v0)
    extras = {}

    def record(i, estimate):
        for k, x in estimate._asdict().items():
            if k != "v_hat":
                extras.setdefault(k, np.empty((t.shape[0],) + np.shape(x)))[i] = x

    record(0, est.estimate)
    reports_more = len(est.estimate) > 1
    # rows as plain floats (the streaming update's fastest input), a chunk at a time to bound the memory
    for start in range(1, t.shape[0], CHUNK_ROWS):
        stop = min(start + CHUNK_ROWS, t.shape[0])
        q_rows, tau_rows, dts = q[start:stop].tolist(), tau[start - 1:stop - 1].tolist(), dt[start - 1:stop - 1].tolist()
        chunk = []
        for k, (q_i, tau_i, dt_i) in enumerate(zip(q_rows, tau_rows, dts)):
            try:
                if start + k - 1 in long:
                    chunk.append(est.update_over(q_i, tau_i, dt=dt_i))
                else:
                    chunk.append(est.update(q_i, tau_i, dt=dt_i))
            except FloatingPointError as exc:
                i = start + k
                raise FloatingPointError(f"the {method} estimate became non-finite at sample {i} (t = {t[i]:.6g} s)") from exc
            except ValueError as exc:
                i = start + k
                raise ValueError(f"sample {i} (t = {t[i]:.6g} s): {exc}") from None
            if reports_more:
                record(start + k, est.estimate)
        v_hat[start:stop] = chunk
    return LogEstimate(v_hat, extras)


def estimate_velocities(model: ArmModel | None, log: Log, method: str, *, v0=None, **params) -> np.ndarray:
    r"""Estimate joint velocities at every row of a log: :func:`estimate_log`'s ``v_hat``.

    Parameters
    ----------
    model : ArmModel or None
        The arm's model; the observer's :math:`\psi` is its forward dynamics.
        Its ``n_dof`` must match the log. ``None`` for a model-free method.
    log : Log
        Times, measured positions and applied torques (:func:`rovo.logs.read_log`).
    method : str
        A registered estimator (:data:`rovo.observers.REGISTRY`), e.g.
        ``"observer"`` (the reduced-order observer (3.2)–(3.4), needs ``K``),
        ``"filtered-difference"`` (3.11a, c, needs ``K_f``) or
        ``"difference"`` (no parameter).
    v0 : array_like, shape (n,), optional
        Velocity guess at row 0 (rad/s, default 0).
    **params
        The method's parameters and options, e.g. ``K=[2.0, 1.5]``,
        ``discretisation="euler"``.

    Returns
    -------
    ndarray, shape (N, n)
        The velocity estimate (rad/s) at each row of the log.

    Raises
    ------
    ValueError
        For an unknown method (the message lists the methods), a missing
        parameter or one the method does not take (the message names it),
        bad parameters or ``v0``, a log with another number of joints than
        the model, or an interval too long for even
        :data:`~rovo.observers.base.MAX_SUBSTEPS` substeps of an explicit
        update (module docstring).
    FloatingPointError
        If the estimate becomes non-finite (the message names the sample).

    Notes
    -----
    Messages name a sample by its index *i* in the log's arrays (row 0 is
    the first data row) and by its time :math:`t_i`.

    Examples
    --------
    >>> import rovo
    >>> from rovo.logs import read_log                        # doctest: +SKIP
    >>> model = rovo.models.load("puma560-2dof")              # doctest: +SKIP
    >>> log = read_log("run.csv", model.n_dof)                # doctest: +SKIP
    >>> v_hat = estimate_velocities(model, log, "observer", K=[2.0, 1.5])  # doctest: +SKIP
    """
    return estimate_log(model, log, method, v0=v0, **params).v_hat


def check_model_on_log(model: ArmModel, log: Log) -> None:
    """Refuse a model whose mass matrix :math:`H(q)` is not positive definite at some row of ``log``.

    Such a model is not an arm where the log went (wrong inertial parameters,
    or positions outside where the model holds): a model-based estimator
    would divide by it. ``ValueError`` naming the first such row.
    """
    with np.errstate(all="ignore"):
        H = np.asarray(model.H(log.q), dtype=float)
        finite = np.all(np.isfinite(H), axis=(-2, -1))
        lowest = np.where(finite, np.linalg.eigvalsh(np.where(finite[:, None, None], H, np.eye(model.n_dof)))[:, 0], np.nan)
    bad = ~(lowest > 0)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ValueError(f"the model {model.name!r} is not physical along the log: its mass matrix H(q) is not positive "
                         f"definite at row {i} (t = {log.t[i]:.6g} s, lowest eigenvalue {lowest[i]:.3g} kg m^2) and at "
                         f"{int(bad.sum())} of {len(log)} rows; check the model (its inertial parameters, model.json) "
                         "or use a model-free method")


def as_log(log, model=None) -> Log:
    """A :class:`~rovo.logs.Log` from a log, a path (CSV or ROS bag, joints matched to ``model``) or arrays ``(t, q, tau)``."""
    if isinstance(log, Log):
        return log
    if isinstance(log, (str, PathLike)):
        if model is None:
            raise ValueError("log: reading a file needs the model (its joints name the columns)")
        from rovo.logs.readers import read_any

        return read_any(log, model)
    if isinstance(log, tuple) and len(log) == 3:
        return Log(*(np.asarray(x, dtype=float) for x in log))
    raise ValueError(f"log must be a rovo.logs.Log, a path or a tuple (t, q, tau), got {type(log).__name__}")


def estimate(model, log, method: str = "observer", *, v0=None, **params) -> np.ndarray:
    """The whole-log API: velocity estimates ``(N, n)`` (rad/s) at every row of ``log``.

    ``log`` is a :class:`~rovo.logs.Log`, the path of a CSV log or ROS bag,
    or arrays ``(t, q, tau)``; ``method`` and ``params`` as for
    :func:`estimate_velocities` (``rovo estimate --list-methods``).

    >>> import numpy as np, rovo
    >>> model = rovo.models.load("puma560-2dof")
    >>> t = np.arange(5) * 0.004
    >>> q, tau = np.zeros((5, 2)), np.zeros((5, 2))
    >>> v = rovo.estimate(model, (t, q, tau), method="observer", K=20)
    >>> v.shape
    (5, 2)
    """
    log = as_log(log, model)
    if get(method).needs_model and model is not None:
        check_model_on_log(model, log)
    return estimate_velocities(model, log, method, v0=v0, **params)
