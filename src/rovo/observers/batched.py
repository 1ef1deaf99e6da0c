r"""Whole-log passes of the per-joint estimators over many parameter sets at once: the tuner's inner loop.

An estimator built with parameters of shape ``(P, n)`` (a batch of ``P``
sets, one value per joint each) is run over a log's rows in one call,
:func:`run_batch`, returning ``out`` of shape ``(N, n, P)``: the estimate of
row *i*, joint *j* under set *p*, exactly as a stream of that set would give
it (row 0 is ``v0``, row *i* one update over :math:`\Delta_i = t_i - t_{i-1}`).
With numba (``rovo[fast]``) the pass is the compiled loop of
:mod:`rovo._compiled.steps`, which inlines the very step the estimator's
stream runs; without it, the estimator's batched NumPy step over the rows.

:func:`mean_squares` scores such an output against a reference velocity
over chosen rows without building a difference array.
"""

from __future__ import annotations

import numpy as np

__all__ = ["KERNELS", "mean_squares", "run_batch", "run_savitzky_golay"]

#: Registered methods whose whole-log pass is a compiled loop when numba is there.
KERNELS = ("filtered-difference", "kalman-cv", "kalman-ca", "levant", "high-gain", "savitzky-golay")


def _pn(value, P: int, n: int) -> np.ndarray:
    """A parameter of the batch, ``(P, n)`` or broadcastable, as the loops' contiguous ``(n, P)``."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=float), (P, n)).T)


def _batch_size(estimator, name: str) -> int:
    shape = np.shape(getattr(estimator, name))
    return shape[0] if len(shape) == 2 else 1


def _compiled_pass(estimator, t, q, v0, out) -> bool:
    """Run the compiled loop of ``estimator`` into ``out``; False if it has none."""
    from rovo._compiled import compiled, loops
    from rovo.observers.filtered_difference import FilteredDifference
    from rovo.observers.high_gain import HighGain
    from rovo.observers.kalman_kinematic import INITIAL_ACCELERATION_STD, INITIAL_VELOCITY_STD, KalmanCA, KalmanCV
    from rovo.observers.levant import Levant

    if not compiled():
        return False
    L, n, P = loops(), q.shape[1], out.shape[2]
    if type(estimator) is FilteredDifference:
        L.fd_log(t, q, _pn(estimator.K_f, P, n), v0, out)
    elif type(estimator) is KalmanCV:
        L.kcv_log(t, q, _pn(estimator.q_c, P, n), _pn(estimator.R, P, n), v0, INITIAL_VELOCITY_STD**2, out)
    elif type(estimator) is KalmanCA:
        L.kca_log(t, q, _pn(estimator.q_c, P, n), _pn(estimator.R, P, n), v0, INITIAL_VELOCITY_STD**2,
                  INITIAL_ACCELERATION_STD**2, out)
    elif type(estimator) is Levant:
        m = estimator.order
        gain = np.broadcast_to(estimator._gain, (P, n, m + 1)).transpose(1, 0, 2)
        L.levant_log(t, q, m, np.ascontiguousarray(gain), v0, out)
    elif type(estimator) is HighGain:
        r = estimator.order
        scale = np.ascontiguousarray(np.broadcast_to(estimator._scale, (P, n, r + 1)).transpose(1, 0, 2))
        L.high_gain_log(t, q, r, _pn(estimator.eps, P, n), scale, estimator._terms.ravel().copy(), v0, out)
    else:
        return False
    return True


def _numpy_pass(estimator, t, q, v0, out) -> None:
    """The estimator's batched NumPy step over the rows (the fallback): ``out[i] = v_hat(i).T``."""
    P = out.shape[2]
    state = estimator.init(np.broadcast_to(q[0], (P,) + q.shape[1:]), np.broadcast_to(v0, (P,) + q.shape[1:]))
    out[0] = np.broadcast_to(v0[:, None], out.shape[1:])
    tau = np.zeros(q.shape[1])
    with np.errstate(all="ignore"):
        for i in range(1, q.shape[0]):
            state, est = estimator.step_over(state, q[i], tau, float(t[i] - t[i - 1]))  # a gap: substeps
            out[i] = np.broadcast_to(est.v_hat, (P, q.shape[1])).T


def run_batch(estimator, t, q, v0=None, sets: int | None = None) -> np.ndarray:
    """The estimates ``(N, n, P)`` of a model-free ``estimator`` whose per-joint parameters are ``(P, n)`` (module docstring).

    ``sets``: ``P`` (default: the leading length of the first per-joint
    parameter, 1 for plain ``(n,)`` parameters). Non-finite estimates are
    left in ``out`` (a diverged set scores infinite, :func:`mean_squares`).
    """
    t = np.ascontiguousarray(t, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    N, n = q.shape
    if sets is None:
        names = [p.name for p in estimator.parameters if p.per_joint]
        sets = max([_batch_size(estimator, name) for name in names] or [1])
    v0 = np.zeros(n) if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), (n,)).copy()
    out = np.empty((N, n, sets))
    if not _compiled_pass(estimator, t, q, v0, out):
        _numpy_pass(estimator, t, q, v0, out)
    return out


def run_savitzky_golay(t, q, windows, degrees, v0=None) -> np.ndarray:
    """Savitzky–Golay estimates ``(N, n, C)`` for candidates ``(windows[c], degrees[c])`` (each shared by the joints)."""
    from rovo._compiled import compiled, loops
    from rovo.observers.savitzky_golay import SavitzkyGolay

    t = np.ascontiguousarray(t, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    windows = np.asarray(windows, dtype=np.int64)
    degrees = np.broadcast_to(np.asarray(degrees, dtype=np.int64), windows.shape).copy()
    v0 = np.zeros(q.shape[1]) if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), (q.shape[1],)).copy()
    out = np.empty(q.shape + (windows.size,))
    if compiled():
        loops().sg_log(t, q, windows, degrees, v0, out)
        return out
    for c, (w, d) in enumerate(zip(windows.tolist(), degrees.tolist())):
        _numpy_pass(SavitzkyGolay(q.shape[1], window=w, degree=d), t, q, v0, out[:, :, c:c + 1])
    return out


def mean_squares(out, v_ref, rows) -> np.ndarray:
    """``(n, P)``: per joint and set the mean of ``(out - v_ref)^2`` over the rows where ``rows`` holds; not finite: inf."""
    from rovo._compiled import compiled, loops

    v_ref = np.ascontiguousarray(np.nan_to_num(np.asarray(v_ref, dtype=float)))
    rows = np.ascontiguousarray(rows, dtype=np.bool_)
    if compiled():
        ms = np.empty(out.shape[1:])
        loops().score_rows(out, v_ref, rows, ms)
        return ms
    with np.errstate(all="ignore"):
        ms = np.mean((out[rows] - v_ref[rows][:, :, None]) ** 2, axis=0)
    return np.where(np.isfinite(ms), ms, np.inf)
