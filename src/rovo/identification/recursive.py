r"""Recursive least squares, and a streaming identifier for a control loop.

The thesis identified the PUMA's friction coefficients with an *integral
recursive least-squares* algorithm (3.5.1) without printing it. Its recursive
part is the classical recursive least squares with a forgetting factor
:math:`\lambda \in (0, 1]`: after the rows :math:`Y_i \in \mathbb{R}^{m\times p}`
and targets :math:`y_i \in \mathbb{R}^m` of sample :math:`i`,

.. math::

    S_i = \lambda I + Y_i P_{i-1} Y_i^T, \qquad K_i = P_{i-1}Y_i^T S_i^{-1},

    \hat\theta_i = \hat\theta_{i-1} + K_i(y_i - Y_i\hat\theta_{i-1}), \qquad
    P_i = (P_{i-1} - K_i Y_i P_{i-1})/\lambda ,

which minimises :math:`\sum_{k\le i}\lambda^{i-k}\|y_k - Y_k\theta\|^2 +
\lambda^i(\theta - \theta_0)^T P_0^{-1}(\theta - \theta_0)` exactly, so with
:math:`\lambda = 1` and a large :math:`P_0` it ends at the batch
least-squares estimate of the same rows (tested). :math:`\lambda < 1`
forgets old data with a time constant of :math:`1/(1 - \lambda)` samples, to
follow slowly varying parameters (a payload picked up).

:class:`OnlineIdentifier` feeds it in a control loop. Each sample brings
:math:`q_n(i)` and the torque :math:`\tau(i-1)` held since the previous
sample (the observers' contract, SPEC 8). A centred window of :math:`2h+1`
samples is smoothed by Savitzky–Golay least-squares polynomial fits
(``scipy.signal.savgol_coeffs``, polynomial order 4), which give
:math:`\bar q, \dot{\bar q}, \ddot{\bar q}` at the window's centre with no
phase lag, and the box-averaged torque (the zero-order hold, as in
:mod:`~rovo.identification.batch`) is smoothed by the same fit; the row
:math:`Y(\bar q, \dot{\bar q}, \ddot{\bar q})` at the centre updates the
recursive least squares. The estimate thus lags the measurements by
:math:`h + 1` samples (0.1 s by default), which costs nothing for
identification and buys derivatives without phase error. (The thesis does
not print its "integral" formulation; this sliding polynomial fit plays the
same role — derivatives that do not differentiate the noise.)
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from rovo._util.checks import positive_scalar
from rovo.identification.base_parameters import base_parameters, random_states
from rovo.identification.selection import resolve_params

__all__ = ["OnlineIdentifier", "RecursiveLeastSquares"]


class RecursiveLeastSquares:
    r"""Recursive least squares with forgetting (module docstring), one sample per :meth:`update`.

    Parameters
    ----------
    n_params : int
        Number of parameters ``p``.
    forgetting : float
        :math:`\lambda \in (0, 1]`.
    theta0 : array_like, shape (p,), optional
        Initial estimate (default zeros).
    P0 : float or array_like, shape (p, p)
        Initial covariance :math:`P_0` (a scalar means :math:`P_0 I`); large
        means "no prior": the first samples decide.

    Attributes
    ----------
    theta : ndarray, shape (p,)
        The current estimate.
    P : ndarray, shape (p, p)
        The current :math:`P_i` (the covariance of the estimate is
        :math:`\sigma^2 P_i` for white residuals of variance :math:`\sigma^2`
        and :math:`\lambda = 1`).
    count : int
        Samples so far.
    """

    def __init__(self, n_params: int, *, forgetting: float = 1.0, theta0=None, P0=1e6):
        if isinstance(n_params, bool) or not isinstance(n_params, (int, np.integer)) or n_params < 1:
            raise ValueError(f"n_params must be a positive integer, got {n_params!r}")
        if not (isinstance(forgetting, (int, float)) and 0 < forgetting <= 1):
            raise ValueError(f"forgetting must be in (0, 1], got {forgetting!r}")
        self.p = int(n_params)
        self.forgetting = float(forgetting)
        self._theta0 = np.zeros(self.p) if theta0 is None else np.array(theta0, dtype=float)
        if self._theta0.shape != (self.p,) or not np.all(np.isfinite(self._theta0)):
            raise ValueError(f"theta0 must be {self.p} finite numbers, got {theta0!r}")
        P0 = np.asarray(P0, dtype=float)
        self._P0 = P0 * np.eye(self.p) if P0.ndim == 0 else P0.copy()
        if self._P0.shape != (self.p, self.p) or not np.all(np.isfinite(self._P0)) or np.any(np.linalg.eigvalsh(self._P0) <= 0):
            raise ValueError(f"P0 must be a positive number or a positive-definite ({self.p}, {self.p}) matrix")
        self.reset()

    def reset(self) -> None:
        """Back to ``theta0``, ``P0``."""
        self.theta = self._theta0.copy()
        self.P = self._P0.copy()
        self.count = 0

    def update(self, Y, y) -> np.ndarray:
        """Take the rows ``Y`` (shape ``(m, p)`` or ``(p,)``) and targets ``y`` (``(m,)``) of one sample.

        Returns the new estimate (a view of :attr:`theta`; copy it to keep it).

        Raises
        ------
        ValueError
            For wrong shapes or non-finite values (the estimator is left unchanged).
        """
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        if Y.shape[1] != self.p or y.shape != (Y.shape[0],):
            raise ValueError(f"Y must be (m, {self.p}) and y (m,), got {Y.shape} and {y.shape}")
        if not (np.all(np.isfinite(Y)) and np.all(np.isfinite(y))):
            raise ValueError("Y and y must be finite")
        lam = self.forgetting
        PYt = self.P @ Y.T
        S = Y @ PYt
        S[np.diag_indices_from(S)] += lam
        K = np.linalg.solve(S, PYt.T).T
        self.theta += K @ (y - Y @ self.theta)
        P = (self.P - K @ PYt.T) / lam
        self.P = 0.5 * (P + P.T)
        self.count += 1
        return self.theta


class OnlineIdentifier:
    r"""Streaming identification in a control loop (module docstring): ``update(q, tau_prev)`` per sample.

    Parameters
    ----------
    model : ArmModel
        A model with a regressor; parameters not estimated are held at its values.
    params : str or sequence of str
        As for :func:`rovo.identification.identify`; unidentifiable sets are
        reduced to their base combinations (:attr:`names`).
    dt : float
        Sampling period (s).
    window : float
        Length of the centred smoothing window (s); the estimate lags by
        about half of it. Longer is smoother (less noise in
        :math:`\ddot{\bar q}`), shorter follows faster motion.
    forgetting : float
        Forgetting factor of the recursive least squares.
    joint_weights : array_like, shape (n,), optional
        Weight of each joint's torque row (default ``1 / tau_max``, or 1
        where the model gives no limit).

    Attributes
    ----------
    names : tuple of str
        What is estimated (names or base-combination labels).
    theta : ndarray
        The current estimate of :attr:`names` (the model's values until the
        first window is full).
    """

    def __init__(self, model, params, dt: float, *, window: float = 0.2, polyorder: int = 4, forgetting: float = 1.0,
                 joint_weights=None, P0: float = 1e6):
        self.dt = positive_scalar(dt, "dt")
        window = positive_scalar(window, "window")
        self.model = model
        params = resolve_params(model, params)
        names_all = list(model.param_names)
        self.base = base_parameters(model, params)
        sel = [names_all.index(p) for p in params]
        self._est = [sel[k] for k in self.base.independent]
        self._held = [k for k in range(len(names_all)) if k not in sel]
        theta = np.asarray(model.theta, dtype=float)
        self._known = theta[self._held]
        self.names = tuple(self.base.labels()) if not self.base.full_rank else tuple(params[k] for k in self.base.independent)
        h = max(round(window / (2 * self.dt)), polyorder // 2 + 2)
        self.half = h
        W = 2 * h + 1
        self._c = [signal.savgol_coeffs(W, polyorder, deriv=d, delta=self.dt, use="dot") for d in range(3)]
        n = model.n_dof
        if joint_weights is None:
            lim = np.asarray(model.tau_max, dtype=float)
            joint_weights = np.where(np.isfinite(lim) & (lim > 0), 1.0 / np.where(np.isfinite(lim), lim, 1.0), 1.0)
        self._w = np.broadcast_to(np.asarray(joint_weights, dtype=float), (n,)).copy()
        # columns scaled to unit RMS on random states, so that P0 means the same for every parameter
        q, v, a = random_states(model, 100, seed=7)
        Yr = model.regressor(q, v, a)[..., self._est] * self._w[:, None]
        self._scale = np.sqrt(np.mean(Yr**2, axis=(0, 1)))
        self._scale[self._scale == 0] = 1.0
        theta0 = self.base.values(theta[sel]) * self._scale
        self.rls = RecursiveLeastSquares(len(self._est), forgetting=forgetting, theta0=theta0, P0=P0)
        self._q = np.zeros((W, n))
        self._tau = np.zeros((W, n))
        self._tau_last = None
        self._count = 0

    @property
    def theta(self) -> np.ndarray:
        return self.rls.theta / self._scale

    @property
    def delay(self) -> float:
        """Lag of the estimate behind the latest measurement (s)."""
        return (self.half + 1) * self.dt

    def reset(self) -> None:
        """Forget every sample and go back to the model's values."""
        self.rls.reset()
        self._tau_last = None
        self._count = 0

    def update(self, q, tau_prev) -> np.ndarray:
        """Take one sample: position ``q`` (rad) and the torque held since the previous one (N·m).

        Returns the current estimate of :attr:`names`.
        """
        n = self.model.n_dof
        q = np.asarray(q, dtype=float)
        tau_prev = np.asarray(tau_prev, dtype=float)
        if q.shape != (n,) or tau_prev.shape != (n,):
            raise ValueError(f"q and tau_prev must have {n} entries, got shapes {q.shape} and {tau_prev.shape}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tau_prev))):
            raise ValueError("q and tau_prev must be finite")
        # the box-averaged torque at the previous sample needs the torque before it and the one after
        if self._count >= 1:
            before = tau_prev if self._tau_last is None else self._tau_last
            self._tau = np.roll(self._tau, -1, axis=0)
            self._tau[-1] = 0.5 * (before + tau_prev)
            self._tau_last = tau_prev
            self._q = np.roll(self._q, -1, axis=0)
            self._q[-1] = self._q_pending
        self._q_pending = q
        self._count += 1
        if self._count - 1 >= len(self._c[0]):
            qb, vb, ab = (c @ self._q for c in self._c)
            tb = self._c[0] @ self._tau
            Y = self.model.regressor(qb, vb, ab)
            known = Y[:, self._held] @ self._known if self._held else 0.0
            rows = Y[:, self._est] * self._w[:, None] / self._scale
            self.rls.update(rows, (tb - known) * self._w)
        return self.theta
