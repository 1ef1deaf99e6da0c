r"""The reduced-order velocity observer of thesis 3.2, (3.2)–(3.4).

.. math::

    \dot{\hat x} = \psi(q, \hat x, \tau) + K(\dot q - \hat x), \qquad
    \psi = H^{-1}(q)\,[\tau - C(q, \hat x)\hat x - F\hat x - g(q)]      \quad (3.2)

:math:`\psi` is the model's forward dynamics at the *estimated* velocity. The
unmeasured :math:`\dot q` enters only through its integral, the measured
position, so one sample advances the estimate by

.. math::

    \hat x(i) = a\,\hat x(i-1) + b_\psi\,\psi(i-1) + b_q\,[q(i) - q(i-1)],

with, per joint of gain :math:`k` and period :math:`\Delta`,

* ``"euler"`` — Euler's rule (3.4a): :math:`a = 1 - k\Delta`,
  :math:`b_\psi = \Delta`, :math:`b_q = k`. Stable only for :math:`k\Delta < 2`.
* ``"zoh"`` — the exact solution of the linear part
  :math:`\dot{\hat x} = -k\hat x + u` over one period with :math:`u =
  \psi(i-1) + k[q(i) - q(i-1)]/\Delta` held (zero-order hold):
  :math:`a = e^{-k\Delta}`, :math:`b_\psi = \Delta\varphi`,
  :math:`b_q = k\varphi`, :math:`\varphi = (1 - e^{-k\Delta})/(k\Delta)`.
  Stable for every :math:`k > 0`; equal to Euler to first order in
  :math:`k\Delta`. The thesis studies use Euler.
* ``"semi-implicit"`` — for stiff arms (below): the ZOH rule above for
  :math:`K`, with the friction's velocity-linear part of :math:`\psi` taken
  at the *new* estimate (linearly implicit Euler).
* ``"auto"`` (the default) — ``"semi-implicit"`` where the model is stiff at
  the period used, else ``"zoh"`` (rule below).

**Stiff arms.** Modern arms have light distal links and joint damping:
linearised in :math:`\hat x`, the observer's error obeys
:math:`\dot{\tilde x} = -[K + H^{-1}(F + 2C(q, \hat x))]\tilde x`, and
:math:`H^{-1}F` has rates of :math:`10^3`–:math:`10^4` 1/s where a
kg·m²-scale damping meets a 0.01 kg·m² link (or where a smoothed Coulomb
friction has its steep slope :math:`f_c/v_s` near rest). Treated explicitly,
as in (3.4) or ``"zoh"``, that term multiplies the error by
:math:`1 - \Delta\lambda` per sample, which diverges once
:math:`\Delta\lambda > 2` (:math:`\lambda` an eigenvalue of
:math:`H^{-1}F`) however :math:`K` is discretised. ``"semi-implicit"`` solves
the friction implicitly: with :math:`\varphi_j` the ZOH factor of gain
:math:`k_j`, :math:`\mu_j = \Delta\varphi_j`,
:math:`w = [q(i) - q(i-1)]/\Delta - \hat x(i-1)`,
:math:`S = \mathrm{diag}\,\partial(F v + \tau_c)/\partial v` at
:math:`\hat x(i-1)` and :math:`E = \mathrm{diag}(\mu)S`,

.. math::

    \hat x(i) = \hat x(i-1) + \mu \odot \big[(H + E)^{-1}(\tau - C\hat x - F\hat x
                 - \tau_c - g - EKw) + Kw\big],

everything at :math:`(q(i-1), \hat x(i-1), \tau(i-1))`. It is the solution of
:math:`(H\Phi^{-1} + \Delta S)\,\delta = \Delta[\tau - \dots + HKw]` for
the increment :math:`\delta`, i.e. the friction evaluated at
:math:`\hat x(i)`, and it reduces to ``"zoh"`` exactly when :math:`S = 0`.
On one joint with :math:`\lambda = f/h` its error factor is
:math:`e^{-k\Delta}/(1 + \mu\lambda)`: inside (0, 1) for every gain,
damping and period, and first-order accurate. Because :math:`E` is diagonal,
:math:`(H + E)^{-1}` is one forward-dynamics call of the arm with :math:`E`
added to its motor inertia — for a URDF model one ``pin.aba`` on a cached
model, so the stiff update costs what the explicit one does. The Coriolis
part :math:`H^{-1}2C` stays explicit: its rate is :math:`|\dot q|` times a
few 1/s (2–5 1/s per rad/s on the UR5 and Panda), far below
:math:`1/\Delta`. A model may supply ``friction_slope(v)`` and
``fdyn_damped(q, v, tau, e)`` (and ``*_point`` forms for the streaming
observer); otherwise :math:`S = \mathrm{diag}(F)` and :math:`H + E` is
solved densely.

**The rule of ``"auto"``**: ``"semi-implicit"`` if
:math:`\Delta\,\rho(H^{-1}(q_{ref})S_0) > 0.5` (:func:`stiffness`), where
:math:`\rho` is the spectral radius, :math:`q_{ref}` the model's
``q_reference`` (0 if it has none) and :math:`S_0` the friction slope at
rest (the model's ``damping_rate`` if it provides one). At 0.5 the explicit
error factor of the fastest friction mode is still 0.5, a factor 4 from
divergence; the analytic thesis arms are far below it (PUMA 2-DOF: 0.02 at
4 ms), so for them ``"auto"`` is ``"zoh"``.

**Force compensation** (5.2), (5.5): with a measured contact force
:math:`F_{ext}` the arm obeys (5.1),
:math:`\dot y = H^{-1}[\tau - C(q, y)y - Fy - g - J^TF_{ext}]`, so the same
observer takes :math:`\tau - J^T(q)F_{ext}` in place of :math:`\tau` in
:math:`\psi`: ``step(..., f_ext=...)`` / ``update(q, tau_prev, f_ext=...)``
with the force measured at the sample of ``tau_prev``. The model needs a
``jacobian``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._checks import choice, explicit_step_stable, finite_array, positive_gain
from ..models.base import ArmModel
from .streaming import StreamingEstimator

DISCRETISATIONS = ("euler", "zoh", "semi-implicit", "auto")

#: ``"auto"`` chooses ``"semi-implicit"`` above this value of :func:`stiffness`.
STIFF_THRESHOLD = 0.5


def update_coefficients(K, dt, discretisation: str):
    """Coefficients ``(a, b_psi, b_q)`` of one observer update (module docstring).

    ``K`` may be a float, a sequence or an array; the result has its shape.
    """
    K = np.asarray(K, dtype=float)
    kdt = K * dt
    if discretisation == "euler":
        return 1.0 - kdt, np.full_like(K, dt), K
    phi = -np.expm1(-kdt) / kdt
    return np.exp(-kdt), dt * phi, K * phi


def friction_slope(model: ArmModel, v) -> np.ndarray:
    r"""Diagonal of :math:`\partial(\text{friction})/\partial v` at ``v`` (N·m·s/rad), shape ``(..., n)``.

    The model's ``friction_slope`` if it has one, else the diagonal of ``F``.
    """
    fn = getattr(model, "friction_slope", None)
    if fn is not None:
        return np.asarray(fn(v), dtype=float)
    return np.broadcast_to(np.diagonal(model.F), np.shape(v)).copy()


def fdyn_damped(model: ArmModel, q, v, tau, e) -> np.ndarray:
    r""":math:`(H(q) + \mathrm{diag}(e))^{-1}[\tau - \text{bias}(q, v)]`: the model's ``fdyn_damped`` or a dense solve."""
    fn = getattr(model, "fdyn_damped", None)
    if fn is not None:
        return fn(q, v, tau, e)
    e = np.asarray(e, dtype=float)
    H = model.H(q) + e[..., :, None] * np.eye(model.n_dof)
    rhs = np.asarray(tau, dtype=float) - model.bias(q, v)
    return np.linalg.solve(H, rhs[..., None])[..., 0]


def damping_rate(model: ArmModel) -> float:
    r"""Spectral radius of :math:`H^{-1}(q_{ref})S_0` (1/s): the model's ``damping_rate`` or computed."""
    rate = getattr(model, "damping_rate", None)
    if rate is not None:
        return float(rate)
    q_ref = np.asarray(getattr(model, "q_reference", np.zeros(model.n_dof)), dtype=float)
    S = friction_slope(model, np.zeros(model.n_dof))
    M = np.linalg.solve(model.H(q_ref), S[..., None, :] * np.eye(model.n_dof))
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def stiffness(model: ArmModel, dt: float) -> float:
    r""":math:`\Delta\,\rho(H^{-1}(q_{ref})S_0)`, the number the ``"auto"`` rule compares with 0.5."""
    return float(dt) * damping_rate(model)


def resolve_discretisation(discretisation: str, rate: float, dt: float) -> str:
    """The rule actually used at period ``dt``: ``"auto"`` becomes ``"semi-implicit"`` or ``"zoh"``."""
    if discretisation != "auto":
        return discretisation
    return "semi-implicit" if dt * rate > STIFF_THRESHOLD else "zoh"


def semi_implicit_update(model: ArmModel, K, q_prev, x_prev, tau_prev, q, dt: float) -> np.ndarray:
    """The ``"semi-implicit"`` update (module docstring), batched; returns x̂(i)."""
    K = np.asarray(K, dtype=float)
    kdt = K * dt
    mu = dt * (-np.expm1(-kdt) / kdt)
    w = (np.asarray(q, dtype=float) - q_prev) / dt - x_prev
    e = mu * friction_slope(model, x_prev)
    psi = fdyn_damped(model, q_prev, x_prev, tau_prev - e * K * w, e)
    return x_prev + mu * (psi + K * w)


def contact_joint_torque(model: ArmModel, q, f_ext) -> np.ndarray:
    """:math:`J^T(q)F_{ext}`; ``ValueError`` if the model has no kinematics."""
    if not hasattr(model, "jacobian"):
        raise ValueError(f"f_ext needs a model with kinematics (a jacobian); {model.name!r} has none")
    return np.einsum("...ji,...j->...i", model.jacobian(q), np.asarray(f_ext, dtype=float))


class ReducedOrderState(NamedTuple):
    """State of the observer: estimate x̂(i) and the position q(i) it was updated with."""

    x_hat: np.ndarray
    q_prev: np.ndarray


@dataclass(frozen=True)
class ReducedOrder:
    """Functional form of the reduced-order observer (batched).

    Parameters
    ----------
    model : ArmModel
        The arm's model; its ``fdyn`` is ψ.
    K : array_like, shape (n,) or (..., n)
        Observer gains (1/s), > 0; leading axes are a batch of gain sets.
    discretisation : {"auto", "zoh", "semi-implicit", "euler"}
        Update rule (module docstring); ``"auto"`` picks ``"semi-implicit"``
        or ``"zoh"`` from the model's stiffness at each step's period.
    """

    model: ArmModel
    K: np.ndarray
    discretisation: str = "auto"

    def __post_init__(self):
        object.__setattr__(self, "K", positive_gain(self.K, "K", self.model.n_dof))
        choice(self.discretisation, "discretisation", DISCRETISATIONS)
        rate = damping_rate(self.model) if self.discretisation == "auto" else 0.0
        object.__setattr__(self, "_rate", rate)

    def resolved(self, dt: float) -> str:
        """The update rule used at period ``dt`` (``"auto"`` resolved by the rule of the module docstring)."""
        return resolve_discretisation(self.discretisation, self._rate, dt)

    def init(self, q0, v0=None) -> ReducedOrderState:
        """State at the first sample: position ``q0``, estimate ``v0`` (default 0)."""
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros_like(q0) if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), q0.shape).copy()
        return ReducedOrderState(v0, q0.copy())

    def check_dt(self, dt: float) -> None:
        """Reject a period at which the Euler update (3.4) diverges (``K dt >= 2``)."""
        if self.discretisation == "euler":
            explicit_step_stable(self.K, dt, "K", "use discretisation='zoh' or a smaller K or dt")

    def step(self, state: ReducedOrderState, q, tau_prev, dt: float, f_ext=None):
        """One update (3.4a) or its ZOH form, (5.5) with ``f_ext``; returns ``(new_state, x_hat)``."""
        self.check_dt(dt)
        if f_ext is not None:
            tau_prev = tau_prev - contact_joint_torque(self.model, state.q_prev, f_ext)
        rule = self.resolved(dt)
        if rule == "semi-implicit":
            x_hat = semi_implicit_update(self.model, self.K, state.q_prev, state.x_hat, tau_prev, q, dt)
            return ReducedOrderState(x_hat, np.array(q, dtype=float)), x_hat
        psi = self.model.fdyn(state.q_prev, state.x_hat, tau_prev)
        a, b_psi, b_q = update_coefficients(self.K, dt, rule)
        x_hat = a * state.x_hat + b_psi * psi + b_q * (q - state.q_prev)
        return ReducedOrderState(x_hat, np.array(q, dtype=float)), x_hat


class ReducedOrderObserver(StreamingEstimator):
    """Streaming reduced-order observer for a control loop.

    >>> import rovo
    >>> model = rovo.models.load("puma560-2dof")
    >>> obs = rovo.ReducedOrderObserver(model, K=[20, 20], dt=0.004)
    >>> obs.reset([0.1, 0.2])
    array([0., 0.])
    >>> v_hat = obs.update([0.1, 0.2], [30.0, 8.0])

    Parameters
    ----------
    model : ArmModel
        The arm's model.
    K : array_like, shape (n,)
        Observer gains (1/s), > 0.
    dt : float
        Sampling period Δ (s); ``update(..., dt=...)`` overrides it per sample.
    discretisation : {"auto", "zoh", "semi-implicit", "euler"}
        ``"auto"`` (default): ``"zoh"`` (stable for any gain), or
        ``"semi-implicit"`` on a model that is stiff at ``dt`` (module
        docstring); or the thesis's Euler (3.4).

    Notes
    -----
    ``update`` runs on plain floats through the model's ``fdyn_point``, so one
    sample costs a few microseconds on the analytic models; it agrees with the
    batched :class:`ReducedOrder` to rounding.
    """

    needs_torque = True

    def __init__(self, model: ArmModel, K, dt: float, *, discretisation: str = "auto"):
        functional = ReducedOrder(model, K, discretisation)
        if functional.K.ndim != 1:
            raise ValueError(f"K must have shape ({model.n_dof},) for a streaming observer, got {functional.K.shape}")
        super().__init__(functional, dt)
        self._K = functional.K.tolist()
        self._coef_dt = None
        self._x: list[float] = []
        self._q: list[float] = []

    @property
    def state(self) -> ReducedOrderState | None:
        if not self._ready:
            return None
        return ReducedOrderState(np.array(self._x), np.array(self._q))

    def reset(self, q0, v0=None) -> np.ndarray:
        v_hat = super().reset(q0, v0)
        self._x = self._state.x_hat.tolist()
        self._q = self._state.q_prev.tolist()
        return v_hat

    @property
    def discretisation(self) -> str:
        """The update rule at the constructor's period (``"auto"`` resolved)."""
        return self.estimator.resolved(self.dt)

    def _coefficients(self, dt: float):
        if dt != self._coef_dt:
            self.estimator.check_dt(dt)
            self._rule = self.estimator.resolved(dt)
            if self._rule == "semi-implicit":
                kdt = np.asarray(self._K) * dt
                mu = dt * (-np.expm1(-kdt) / kdt)
                self._coef = list(zip(mu.tolist(), self._K))
                model = self.estimator.model
                if getattr(model, "friction_is_linear", True):  # E and E K constant while dt is
                    self._e = (mu * friction_slope(model, np.zeros(self.n_dof))).tolist()
                    self._ek = [e * k for e, k in zip(self._e, self._K)]
                else:
                    self._e = self._ek = None
            else:
                a, b_psi, b_q = update_coefficients(self._K, dt, self._rule)
                self._coef = list(zip(a.tolist(), b_psi.tolist(), b_q.tolist()))
            self._coef_dt = dt
        return self._coef

    def _semi_implicit(self, model, q, tau_prev, dt):
        """One ``"semi-implicit"`` update on plain floats (module docstring)."""
        coef, x, qp = self._coefficients(dt), self._x, self._q
        inv_dt = 1.0 / dt
        w = [(qi - qpi) * inv_dt - xi for qi, qpi, xi in zip(q, qp, x)]
        e, ek = self._e, self._ek
        if e is None:
            slope_point = getattr(model, "friction_slope_point", None)
            slope = slope_point(x) if slope_point is not None else friction_slope(model, np.array(x)).tolist()
            e = [mu * s for (mu, _), s in zip(coef, slope)]
            ek = [ej * k for ej, (_, k) in zip(e, coef)]
        tau_e = [t - c * wj for t, c, wj in zip(tau_prev, ek, w)]
        damped_point = getattr(model, "fdyn_damped_point", None)
        if damped_point is not None:
            psi = damped_point(qp, x, tau_e, e)
        else:
            psi = fdyn_damped(model, np.array(qp), np.array(x), np.array(tau_e), np.array(e)).tolist()
        return [xi + mu * (p + k * wj) for xi, (mu, k), p, wj in zip(x, coef, psi, w)]

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        q, tau_prev, dt = self._check_update(q, tau_prev, dt)
        model = self.estimator.model
        if f_ext is not None:
            f_ext = finite_array(f_ext, "f_ext")
            tau_prev = (np.array(tau_prev) - contact_joint_torque(model, np.array(self._q), f_ext)).tolist()
        coef = self._coefficients(dt)
        if self._rule == "semi-implicit":
            self._x = self._semi_implicit(model, q, tau_prev, dt)
        else:
            psi = model.fdyn_point(self._q, self._x, tau_prev)
            self._x = [
                a * x + b_psi * p + b_q * (qi - qp)
                for (a, b_psi, b_q), x, p, qi, qp in zip(coef, self._x, psi, q, self._q)
            ]
        self._q = q
        return np.array(self._x)


__all__ = [
    "ReducedOrder",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "update_coefficients",
    "DISCRETISATIONS",
    "STIFF_THRESHOLD",
    "damping_rate",
    "fdyn_damped",
    "friction_slope",
    "resolve_discretisation",
    "semi_implicit_update",
    "stiffness",
]
