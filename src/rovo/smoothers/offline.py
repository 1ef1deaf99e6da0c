r"""The offline estimate of a log: velocity and acceleration from a named smoother or the truth-free choice.

:func:`estimate_offline` is what ``rovo estimate --offline`` runs;
:func:`estimate` is ``rovo.estimate``: the causal estimate of
:func:`rovo.observers.whole_log.estimate`, or with ``offline=True`` this one.

>>> import numpy as np, rovo
>>> t = np.arange(200) * 0.004
>>> q = np.stack([np.sin(t), np.cos(t)], axis=1)
>>> out = rovo.estimate(None, (t, q, np.zeros_like(q)), method="local-polynomial", offline=True)
>>> out.v.shape, out.a.shape
((200, 2), (200, 2))
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rovo.logs.log import Log
from rovo.observers.whole_log import as_log, check_model_on_log
from rovo.smoothers.registry import get
from rovo.smoothers.selection import Selection, select_smoother


class OfflineEstimate(NamedTuple):
    """Velocity ``v`` (rad/s) and acceleration ``a`` (rad/s²) at every row ``(N, n)``; ``selection`` the truth-free choice (``auto``) or ``None``."""

    v: np.ndarray
    a: np.ndarray
    selection: Selection | None = None


def estimate_offline(model, log: Log, method: str = "auto", *, methods=None, **params) -> OfflineEstimate:
    """The offline estimate of ``log`` by the smoother ``method`` (:data:`rovo.smoothers.SMOOTHERS`) or ``"auto"``.

    Parameters
    ----------
    model : ArmModel or None
        The arm's model: needed by the model-based smoothers; with ``auto``,
        a model with derivatives adds them to the candidates.
    log : Log
        The log.
    method : str
        ``"auto"`` (:func:`rovo.smoothers.selection.select_smoother`) or a registered smoother.
    methods : sequence of str, optional
        ``auto``: the smoothers to choose from.
    **params
        A named smoother's parameters and options (none with ``auto``).
    """
    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log (see rovo.logs.read_log), got {type(log).__name__}")
    if model is not None and model.n_dof != log.n_dof:
        raise ValueError(f"the log has {log.n_dof} joints but the model has {model.n_dof}")
    if method == "auto":
        if params:
            raise ValueError(f"method auto chooses the parameters itself; got {', '.join(params)}")
        if model is not None:
            check_model_on_log(model, log)
        selection = select_smoother(model, log, methods=methods)
        return OfflineEstimate(selection.v, selection.a, selection)
    if methods is not None:
        raise ValueError("methods applies only to method auto")
    spec = get(method)
    if spec.needs_model and model is not None:
        check_model_on_log(model, log)
    smoothed = spec.build(model, n_dof=log.n_dof, **params).smooth(log.t, log.q, log.tau)
    return OfflineEstimate(smoothed.v, smoothed.a)


def estimate(model, log, method: str = "observer", *, offline: bool = False, v0=None, **params):
    """The whole-log API: causal velocities ``(N, n)``, or with ``offline=True`` an :class:`OfflineEstimate` (velocity and acceleration).

    ``log`` is a :class:`~rovo.logs.Log`, the path of a CSV log or ROS bag,
    or arrays ``(t, q, tau)``. Causal: ``method`` and ``params`` as for
    :func:`rovo.observers.whole_log.estimate`. Offline: ``method`` is
    ``"auto"`` or a registered smoother (``rovo estimate --offline --list-methods``).
    """
    if not offline:
        from rovo.observers.whole_log import estimate as causal

        return causal(model, log, method, v0=v0, **params)
    if v0 is not None:
        raise ValueError("v0 applies to a causal estimate, not to offline=True (a smoother uses the whole log)")
    return estimate_offline(model, as_log(log, model), method, **params)


__all__ = ["OfflineEstimate", "estimate", "estimate_offline"]
