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
:math:`1/\Delta`. The model's capabilities ``friction_slope(v)`` and
``fdyn_damped(q, v, tau, e)`` (and their ``*_point`` forms for the streaming
observer, :class:`~rovo.models.base.ArmModel`) supply :math:`S` and the
solve; their defaults are :math:`S = \mathrm{diag}(F)` and a dense solve of
:math:`H + E`.

**The rule of ``"auto"``**: ``"semi-implicit"`` if
:math:`\Delta\,\rho(H^{-1}(q_{ref})S_0) > 0.5` (:func:`stiffness`), where
:math:`\rho` is the spectral radius, :math:`q_{ref}` the model's
``q_reference`` (0 if it has none) and :math:`S_0` the friction slope at
rest (the model's ``damping_rate``). At 0.5 the explicit
error factor of the fastest friction mode is still 0.5, a factor 4 from
divergence; the analytic thesis arms are far below it (PUMA 2-DOF: 0.02 at
4 ms), so for them ``"auto"`` is ``"zoh"``.

**Force compensation** (5.2), (5.5): with a measured contact force
:math:`F_{ext}` the arm obeys (5.1),
:math:`\dot y = H^{-1}[\tau - C(q, y)y - Fy - g - J^TF_{ext}]`, so the same
observer takes :math:`\tau - J^T(q)F_{ext}` in place of :math:`\tau` in
:math:`\psi`: ``step(..., f_ext=...)`` / ``update(q, tau_prev, f_ext=...)``
with the force measured at the sample of ``tau_prev``. The model needs
kinematics (``has_kinematics``).
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import numpy as np

from rovo._util.checks import finite_array
from rovo.models.base import ArmModel
from rovo.observers.base import EXPLICIT_LIMIT, Estimate, ModelBasedEstimator, Option, Parameter, estimator
from rovo.observers.streaming import StreamingEstimator, check_finite_estimate, overflow_error

DISCRETISATIONS = ("euler", "zoh", "semi-implicit", "auto")

#: ``"auto"`` chooses ``"semi-implicit"`` above this value of :func:`stiffness`.
STIFF_THRESHOLD = 0.5

#: The observer gain, as every observer of the family declares it.
GAIN_K = Parameter("K", "1/s", "observer gain per joint", low=0.1, high=1000.0)

#: The update rule, as every observer of the family declares it.
DISCRETISATION = Option("discretisation", DISCRETISATIONS, "auto", "update rule of the velocity estimate")


def zoh_factor(kdt):
    r""":math:`\varphi = (1 - e^{-k\Delta})/(k\Delta)`, the zero-order-hold factor of gain :math:`k` over :math:`\Delta`.

    Below :math:`k\Delta = 10^{-8}` its series :math:`1 - k\Delta/2` (exact to
    rounding there) replaces the quotient, which would be 0/0 for a
    subnormal :math:`k\Delta`.
    """
    kdt = np.asarray(kdt, dtype=float)
    tiny = kdt < 1e-8
    return np.where(tiny, 1.0 - 0.5 * kdt, -np.expm1(-kdt) / np.where(tiny, 1.0, kdt))


def update_coefficients(K, dt, discretisation: str):
    """Coefficients ``(a, b_psi, b_q)`` of one explicit observer update (module docstring).

    ``K`` may be a float, a sequence or an array; the result has its shape.
    """
    K = np.asarray(K, dtype=float)
    kdt = K * dt
    if discretisation == "euler":
        return 1.0 - kdt, np.full_like(K, dt), K
    phi = zoh_factor(kdt)
    return np.exp(-kdt), dt * phi, K * phi


def explicit_update(K, dt: float, rule: str, x_prev, psi, dq) -> np.ndarray:
    r"""(3.4a) or its ZOH form: :math:`\hat x(i) = a\hat x(i-1) + b_\psi\psi(i-1) + b_q[q(i) - q(i-1)]`, batched."""
    a, b_psi, b_q = update_coefficients(K, dt, rule)
    return a * x_prev + b_psi * psi + b_q * dq


def stiffness(model: ArmModel, dt: float) -> float:
    r""":math:`\Delta\,\rho(H^{-1}(q_{ref})S_0)`, the number the ``"auto"`` rule compares with 0.5."""
    return float(dt) * model.damping_rate


def resolve_discretisation(discretisation: str, rate: float, dt: float) -> str:
    """The rule actually used at period ``dt``: ``"auto"`` becomes ``"semi-implicit"`` or ``"zoh"``."""
    if discretisation != "auto":
        return discretisation
    return "semi-implicit" if dt * rate > STIFF_THRESHOLD else "zoh"


def check_not_stiff(rule: str, rate: float, dt: float, allow_stiff: bool) -> None:
    r"""Refuse an explicit rule (``"euler"``, ``"zoh"``) at a period where the arm is stiff.

    The friction term multiplies the error by :math:`1 - \Delta\lambda` per
    sample, so the explicit update diverges near :math:`\Delta\rho = 2`;
    refused from :data:`~rovo.observers.base.EXPLICIT_LIMIT` on, unless
    ``allow_stiff``.
    """
    if allow_stiff or rule == "semi-implicit" or dt * rate < EXPLICIT_LIMIT:
        return
    raise ValueError(
        f"discretisation {rule!r} diverges on this arm at dt = {dt:g}: its friction makes it stiff "
        f"(dt * rho(H^-1 dF/dv) = {dt * rate:.3g} >= {EXPLICIT_LIMIT:g}); use discretisation='semi-implicit' or 'auto' "
        "(or allow_stiff=True to run it anyway)"
    )


def semi_implicit_update(model: ArmModel, K, q_prev, x_prev, tau_prev, q, dt: float) -> np.ndarray:
    """The ``"semi-implicit"`` update (module docstring), batched; returns x̂(i)."""
    K = np.asarray(K, dtype=float)
    mu = dt * zoh_factor(K * dt)
    w = (np.asarray(q, dtype=float) - q_prev) / dt - x_prev
    e = mu * model.friction_slope(x_prev)
    psi = model.fdyn_damped(q_prev, x_prev, tau_prev - e * K * w, e)
    return x_prev + mu * (psi + K * w)


def semi_implicit_coefficients(K, dt: float) -> list[tuple[float, float]]:
    r"""``[(mu_j, k_j)]`` of the ``"semi-implicit"`` update on floats: :math:`\mu_j = \Delta\varphi_j` and the gain."""
    K = np.asarray(K, dtype=float)
    return list(zip((dt * zoh_factor(K * dt)).tolist(), K.tolist()))


def semi_implicit_damping(coef, slope) -> list[float]:
    r""":math:`e = \mu \odot S`: the implicit friction term of :func:`semi_implicit_point`, from :func:`semi_implicit_coefficients` and the friction slope :math:`S`."""
    return [mu * s for (mu, _), s in zip(coef, slope)]


def semi_implicit_point(coef, x_prev, q_prev, q, tau_prev, dt: float, e, solve) -> list[float]:
    r"""The ``"semi-implicit"`` update (module docstring) of one sample on plain floats: x̂(i) as a list.

    ``coef`` is :func:`semi_implicit_coefficients`, ``e`` the list
    :math:`\mu \odot S(\hat x(i-1))` (:func:`semi_implicit_damping`) and
    ``solve(q, x, tau, e)`` the damped forward dynamics
    :math:`(H(q) + \mathrm{diag}(e))^{-1}[\tau - b(q, x)]` of the model used
    (``ArmModel.fdyn_damped_point``, or an estimated model's). A caller whose ``e`` is constant may pass the same
    list every time.
    """
    inv_dt = 1.0 / dt
    w = [(qi - qpi) * inv_dt - xi for qi, qpi, xi in zip(q, q_prev, x_prev)]
    tau_e = [t - ej * k * wj for t, ej, (_, k), wj in zip(tau_prev, e, coef, w)]
    psi = solve(q_prev, x_prev, tau_e, e)
    return [xi + mu * (p + k * wj) for xi, (mu, k), p, wj in zip(x_prev, coef, psi, w)]


def observer_update(model: ArmModel, K, rule: str, q_prev, x_prev, tau_prev, q, dt: float) -> np.ndarray:
    """One update of the velocity estimate by ``rule`` (resolved), batched: x̂(i)."""
    if rule == "semi-implicit":
        return semi_implicit_update(model, K, q_prev, x_prev, tau_prev, q, dt)
    return explicit_update(K, dt, rule, x_prev, model.fdyn(q_prev, x_prev, tau_prev), np.asarray(q) - q_prev)


def contact_joint_torque(model: ArmModel, q, f_ext) -> np.ndarray:
    """:math:`J^T(q)F_{ext}`; ``ValueError`` if the model has no kinematics."""
    return np.einsum("...ji,...j->...i", model.jacobian(q), np.asarray(f_ext, dtype=float))


def initial_velocity(q0, v0) -> np.ndarray:
    """``v0`` broadcast to the shape of ``q0`` as a new float array (zeros if ``None``)."""
    q0 = np.asarray(q0, dtype=float)
    return np.zeros_like(q0) if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), q0.shape).copy()


class ReducedOrderState(NamedTuple):
    """State of the observer: estimate x̂(i) and the position q(i) it was updated with."""

    x_hat: np.ndarray
    q_prev: np.ndarray


class ObserverRules:
    """The update rules of the observers of the family (this one, the adaptive and the disturbance observer).

    Needs ``K``, ``discretisation``, ``allow_stiff`` and the model's
    friction rate ``_rate``; gives the rule used at a period and the checks
    of :meth:`~rovo.observers.base.Estimator.check_dt`.
    """

    def resolved(self, dt: float) -> str:
        """The update rule used at period ``dt`` (``"auto"`` resolved by the rule of the module docstring)."""
        return resolve_discretisation(self.discretisation, self._rate, dt)

    def explicit_gains(self) -> dict[str, np.ndarray]:
        """``K`` under Euler's rule (3.4), which is explicit in it; nothing otherwise."""
        return {"K": self.K} if self.discretisation == "euler" else {}

    def explicit_remedy(self, name: str) -> str:
        return "use discretisation='zoh' or a smaller K or dt"

    def check_dt(self, dt: float) -> None:
        """Refuse a period where Euler's rule diverges in ``K``, or where an explicit rule meets a stiff arm."""
        super().check_dt(dt)
        check_not_stiff(self.resolved(dt), self._rate, dt, self.allow_stiff)


@estimator
class ReducedOrderObserver(ObserverRules, ModelBasedEstimator):
    """The reduced-order observer (3.2)–(3.4), batched; :meth:`stream` gives its fast single-sample form.

    >>> import rovo
    >>> model = rovo.models.load("puma560-2dof")
    >>> obs = rovo.ReducedOrderObserver(model, K=[20, 20]).stream(dt=0.004)
    >>> obs.reset([0.1, 0.2])
    array([0., 0.])
    >>> v_hat = obs.update([0.1, 0.2], [30.0, 8.0])

    Parameters
    ----------
    model : ArmModel
        The arm's model; its ``fdyn`` is ψ.
    K : array_like, shape (n,) or (..., n)
        Observer gains (1/s), > 0; leading axes are a batch of gain sets.
    discretisation : {"auto", "zoh", "semi-implicit", "euler"}
        Update rule (module docstring); ``"auto"`` picks ``"semi-implicit"``
        or ``"zoh"`` from the model's stiffness at each step's period.
    allow_stiff : bool
        Run an explicit rule even where the arm is stiff at the period used
        (it then diverges; :func:`check_not_stiff` refuses it otherwise).
    """

    accepts_f_ext = True
    parameters = (GAIN_K,)
    options = (DISCRETISATION,)
    legacy_dt_position = 2

    model: ArmModel
    allow_stiff: bool = False

    @cached_property
    def _rate(self) -> float:
        return self.model.damping_rate

    def init(self, q0, v0=None) -> ReducedOrderState:
        """State at the first sample: position ``q0``, estimate ``v0`` (default 0)."""
        return ReducedOrderState(initial_velocity(q0, v0), np.array(q0, dtype=float))

    def step(self, state: ReducedOrderState, q, tau_prev, dt: float, f_ext=None):
        """One update (3.4a) or its ZOH form, (5.5) with ``f_ext``; returns ``(new_state, Estimate)``."""
        self.check_dt(dt)
        if f_ext is not None:
            tau_prev = tau_prev - contact_joint_torque(self.model, state.q_prev, f_ext)
        x_hat = observer_update(self.model, self.K, self.resolved(dt), state.q_prev, state.x_hat, tau_prev, q, dt)
        return ReducedOrderState(x_hat, np.array(q, dtype=float)), Estimate(x_hat)


class _ReducedOrderStream(StreamingEstimator):
    """The streaming reduced-order observer (:meth:`ReducedOrderObserver.stream`).

    ``update`` runs on plain floats through the model's ``fdyn_point``, so one
    sample costs a few microseconds on the analytic models (a measured 4×
    over the generic array path, ``benchmarks/bench_core.py``); it agrees with
    the batched :class:`ReducedOrderObserver` to rounding.
    """

    def __init__(self, estimator: ReducedOrderObserver, dt: float):
        super().__init__(estimator, dt)
        self._K = estimator.K.tolist()
        self._coef_dt = None
        self._x: list[float] = []
        self._q: list[float] = []

    @property
    def state(self) -> ReducedOrderState | None:
        if not self._ready:
            return None
        return ReducedOrderState(np.array(self._x), np.array(self._q))

    @property
    def estimate(self) -> Estimate | None:
        return Estimate(np.array(self._x)) if self._ready else None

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
        # periods from a log's timestamps differ in their last bits: within 1e-9 of the cached one, keep it
        if self._coef_dt is None or abs(dt - self._coef_dt) > 1e-9 * dt:
            self.estimator.check_dt(dt)
            self._rule = self.estimator.resolved(dt)
            if self._rule == "semi-implicit":
                self._coef = semi_implicit_coefficients(self._K, dt)
                model = self.estimator.model
                # E constant while dt is: the same list every update
                self._e = (semi_implicit_damping(self._coef, model.friction_slope_point([0.0] * self.n_dof))
                           if model.friction_is_linear else None)
            else:
                a, b_psi, b_q = update_coefficients(self._K, dt, self._rule)
                self._coef = list(zip(a.tolist(), b_psi.tolist(), b_q.tolist()))
            self._coef_dt = dt
        return self._coef

    def _semi_implicit(self, model, q, tau_prev, dt):
        """One ``"semi-implicit"`` update on plain floats (:func:`semi_implicit_point`)."""
        coef, x = self._coefficients(dt), self._x
        e = self._e if self._e is not None else semi_implicit_damping(coef, model.friction_slope_point(x))
        return semi_implicit_point(coef, x, self._q, q, tau_prev, dt, e, model.fdyn_damped_point)

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        q, tau_prev, dt = self._check_update(q, tau_prev, dt, f_ext)
        model = self.estimator.model
        if f_ext is not None:
            f_ext = finite_array(f_ext, "f_ext")
            tau_prev = (np.array(tau_prev) - contact_joint_torque(model, np.array(self._q), f_ext)).tolist()
        coef = self._coefficients(dt)
        try:
            if self._rule == "semi-implicit":
                x = self._semi_implicit(model, q, tau_prev, dt)
            else:
                psi = model.fdyn_point(self._q, self._x, tau_prev)
                x = [a * xi + b_psi * p + b_q * (qi - qp)
                     for (a, b_psi, b_q), xi, p, qi, qp in zip(coef, self._x, psi, q, self._q)]
        except (OverflowError, ZeroDivisionError) as exc:
            raise overflow_error(exc, self._count) from exc
        check_finite_estimate(x, self._count)
        self._x, self._q = x, q
        return np.array(x)


ReducedOrderObserver.streaming = _ReducedOrderStream

__all__ = [
    "DISCRETISATION",
    "DISCRETISATIONS",
    "GAIN_K",
    "ObserverRules",
    "ReducedOrderObserver",
    "ReducedOrderState",
    "STIFF_THRESHOLD",
    "check_not_stiff",
    "contact_joint_torque",
    "explicit_update",
    "initial_velocity",
    "observer_update",
    "resolve_discretisation",
    "semi_implicit_coefficients",
    "semi_implicit_damping",
    "semi_implicit_point",
    "semi_implicit_update",
    "stiffness",
    "update_coefficients",
    "zoh_factor",
]
