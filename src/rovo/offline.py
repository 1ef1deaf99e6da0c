r"""Offline velocity estimation: run a streaming estimator over a whole log.

The log's timestamps give the sampling period of every update, so logs with
jitter or dropped samples are handled: row 0 starts the estimator,
``reset(q[0], v0)``, and row *i ≥ 1* is one update with the position of row
*i*, the torque held since row *i − 1* and :math:`\Delta_i = t_i - t_{i-1}`:

.. math::

    \hat v_i = \mathrm{update}(q_i,\ \tau_{i-1},\ \Delta_i).

This is exactly the loop a controller runs (SPEC 0), so on a log written by
a simulation the observer reproduces the simulation's own estimate.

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

import numpy as np

from ._checks import choice, positive_gain
from .logs import Log
from .models.base import ArmModel
from .observers import BackwardDifferenceEstimator, FilteredDifferenceEstimator, ReducedOrderObserver
from .observers.reduced_order import DISCRETISATIONS

__all__ = ["METHODS", "estimate_velocities"]

#: Estimation methods and the gain option each one needs.
METHODS = {
    "observer": "K",
    "filtered-difference": "K_f",
    "difference": None,
}


def _check_gains(method: str, K, K_f) -> None:
    given = {"K": K is not None, "K_f": K_f is not None}
    needed = METHODS[method]
    if needed is not None and not given[needed]:
        raise ValueError(f"method {method!r} needs {needed}")
    for option, is_given in given.items():
        if is_given and option != needed:
            uses = f"it uses {needed}" if needed else "it has no gain"
            raise ValueError(f"method {method!r} does not use {option} ({uses})")


def _check_stable_steps(gain: np.ndarray, option: str, dt: np.ndarray, t: np.ndarray, what: str) -> None:
    """Reject an Euler-type update whose ``gain * dt`` reaches 2 on some interval, naming the sample."""
    if dt.size == 0:
        return
    kdt = np.max(gain) * dt
    if np.max(kdt) >= 2.0:
        i = int(np.argmax(kdt >= 2.0))
        raise ValueError(
            f"{what} needs {option} * dt < 2 on every interval, but the interval of {dt[i]:.6g} s "
            f"before sample {i + 1} (t = {t[i + 1]:.6g} s) gives {option} * dt = {kdt[i]:.3g}; "
            f"use a smaller gain{' or discretisation=' + repr('zoh') if option == 'K' else ''}"
        )


def estimate_velocities(
    model: ArmModel,
    log: Log,
    method: str,
    *,
    K=None,
    K_f=None,
    discretisation: str = "auto",
    v0=None,
) -> np.ndarray:
    r"""Estimate joint velocities at every row of a log.

    Parameters
    ----------
    model : ArmModel
        The arm's model; the observer's :math:`\psi` is its forward dynamics.
        Its ``n_dof`` must match the log.
    log : Log
        Times, measured positions and applied torques (:func:`rovo.logs.read_log`).
    method : {"observer", "filtered-difference", "difference"}
        ``"observer"``: the reduced-order observer (3.2)–(3.4),
        :class:`rovo.ReducedOrderObserver`, needs ``K``.
        ``"filtered-difference"``: first-order position filter plus backward
        difference (3.11a, c), :class:`rovo.FilteredDifferenceEstimator`,
        needs ``K_f``. ``"difference"``: plain backward difference,
        :class:`rovo.BackwardDifferenceEstimator`, takes no gain.
    K : array_like, shape (n,) or float, optional
        Observer gains (1/s), > 0. Only for ``"observer"``.
    K_f : array_like, shape (n,) or float, optional
        Position-filter gains (1/s), > 0. Only for ``"filtered-difference"``.
    discretisation : {"auto", "zoh", "semi-implicit", "euler"}
        The observer's update rule (see :mod:`rovo.observers.reduced_order`):
        ``"auto"`` (default) is ``"semi-implicit"`` on the intervals at which
        the model is stiff and ``"zoh"`` on the others; ``"zoh"`` is
        stable for any gain and interval but not for a stiff arm,
        ``"semi-implicit"`` is stable on both, ``"euler"`` is the thesis's
        (3.4). Checked for every method, used only by ``"observer"``.
    v0 : array_like, shape (n,), optional
        Velocity guess at row 0 (rad/s, default 0); it is the estimate
        returned for row 0.

    Returns
    -------
    ndarray, shape (N, n)
        The velocity estimate (rad/s) at each row of the log.

    Raises
    ------
    ValueError
        For an unknown method (the message lists the methods), a missing gain
        or one the method does not use (the message names the option), bad
        gains or ``v0``, a log with another number of joints than the model,
        or an Euler-type update (``"euler"`` observer, filtered difference)
        with ``gain * dt >= 2`` on some interval of the log.
    FloatingPointError
        If the estimate becomes non-finite.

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
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {method!r}")
    choice(discretisation, "discretisation", DISCRETISATIONS)
    _check_gains(method, K, K_f)
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log (see rovo.logs.read_log), got {type(log).__name__}")
    n = model.n_dof
    if log.n_dof != n:
        raise ValueError(f"the log has {log.n_dof} joints but the model has {n}")

    t, q, tau = log.t, log.q, log.tau
    dt = np.diff(t)
    dt0 = float(dt[0]) if dt.size else 1.0  # the constructor's Δ; every update passes its own
    if method == "observer":
        if discretisation == "euler":
            _check_stable_steps(positive_gain(K, "K", n), "K", dt, t, "discretisation 'euler'")
        est = ReducedOrderObserver(model, K, dt=dt0, discretisation=discretisation)
    elif method == "filtered-difference":
        _check_stable_steps(positive_gain(K_f, "K_f", n), "K_f", dt, t, "method 'filtered-difference'")
        est = FilteredDifferenceEstimator(model, K_f, dt=dt0)
    else:
        est = BackwardDifferenceEstimator(model, dt=dt0)

    v_hat = np.empty((t.shape[0], n))
    v_hat[0] = est.reset(q[0], v0)
    # Plain floats and lists: the streaming update is fastest on them.
    dts = dt.tolist()
    q_rows = q.tolist()
    tau_rows = tau.tolist()
    for i in range(1, t.shape[0]):
        v_hat[i] = est.update(q_rows[i], tau_rows[i - 1], dt=dts[i - 1])
    if not np.all(np.isfinite(v_hat)):
        i = int(np.argmax(~np.all(np.isfinite(v_hat), axis=1)))
        raise FloatingPointError(f"the {method} estimate became non-finite at sample {i} (t = {t[i]:.6g} s)")
    return v_hat
