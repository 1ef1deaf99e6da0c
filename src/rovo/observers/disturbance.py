r"""The reduced-order observer with a lumped-disturbance state: integral action against model error.

The thesis observer (3.2) trusts the model: an unknown constant torque
:math:`d` on the arm (a friction or payload error, a torque-sensor offset)
leaves it with a velocity bias :math:`\tilde x = (HK + F)^{-1}d`, about
:math:`H^{-1}d/K`. This observer estimates :math:`d` as well,

.. math::

    \dot{\hat x} = H^{-1}(q)\,[\tau + \hat d - C(q, \hat x)\hat x - F\hat x - g(q)] + K(\dot q - \hat x),
    \qquad
    \dot{\hat d} = H(q)\,K_d K\,(\dot q - \hat x),

with :math:`K_d` (1/s, diagonal) the disturbance gain; ``disturbance=
"acceleration"`` estimates an acceleration per joint instead,
:math:`\psi + \hat a` with :math:`\dot{\hat a} = K_d K(\dot q - \hat x)`.
The torque form (the default) is the right one for a constant torque
offset, which it holds constant as :math:`H(q)` changes; the acceleration
form needs no inertia product in its law but tracks :math:`H^{-1}(q)d`.
:math:`K_d = 0` is the thesis observer exactly.

**Error poles.** With a constant :math:`d` the arm obeys
:math:`\ddot q = H^{-1}(\tau + d - \text{bias})`. For
:math:`\tilde x = \dot q - \hat x` and :math:`z = H^{-1}(d - \hat d)`
(torque form; :math:`z = H^{-1}d - \hat a` for the acceleration one),
linearised at a frozen configuration and without the model's own rates
:math:`H^{-1}(F + 2C)` (which add to :math:`K` as in the thesis observer),

.. math::

    \dot{\tilde x} = -K\tilde x + z, \qquad \dot z = -K_dK\,\tilde x,

so each joint has :math:`s^2 + ks + kk_d`, poles
:math:`-k/2 \pm \sqrt{k^2/4 - kk_d}`: about :math:`-k` and :math:`-k_d` for
:math:`k_d \ll k` (the disturbance converges at the rate :math:`k_d`, the
velocity at the thesis rate), critically damped at :math:`k_d = k/4`. At an
equilibrium :math:`\dot z = 0` forces :math:`\tilde x = 0` and then
:math:`z = 0`: no velocity bias under a constant torque offset.

**Discrete update.** :math:`\hat x` is updated by the thesis observer's
own rule (:func:`~rovo.observers.reduced_order.observer_update`: Euler,
ZOH, or semi-implicit on stiff arms, ``"auto"`` as there) with
:math:`\hat d(i-1)` held over the period, i.e. with the torque
:math:`\tau(i-1) + \hat d(i-1)`. The disturbance integrates
:math:`\tilde x` along that rule's own solution. The ZOH and
semi-implicit rules solve :math:`\dot{\hat x} = -K\hat x + u`, :math:`u =
\psi + K[q(i) - q(i-1)]/\Delta` held, and their increment is
:math:`\delta = \hat x(i) - \hat x(i-1) = \Delta\varphi\odot(\psi + Kw)` with
:math:`w = [q(i) - q(i-1)]/\Delta - \hat x(i-1)` (:math:`\psi` with the
friction at the new estimate for the semi-implicit rule). Then
:math:`\int\hat x\,dt = (u\Delta - \delta)/K` and

.. math::

    K\!\int_{t_{i-1}}^{t_i}\!\tilde x\,dt = \Delta Kw - \rho\,\delta, \qquad
    \rho = 1/\varphi - 1 \;(\approx k\Delta/2), \qquad
    \hat d(i) = \hat d(i-1) + H(q(i-1))\,K_d\odot(\Delta Kw - \rho\,\delta),

needing neither :math:`\psi` nor :math:`\dot q` (Euler's rule has
:math:`\varphi = 1`, :math:`\rho = 0`: the rectangle rule
:math:`K[q(i) - q(i-1) - \Delta\hat x(i-1)]`). At a constant velocity
:math:`\delta = 0` at the fixed point, so :math:`w = 0`: the estimate is
then exact, not only asymptotically.

**Discrete poles.** For a frictionless joint of constant inertia (a point
mass) the error :math:`(\tilde x, z)` obeys, with :math:`\epsilon =
e^{-k\Delta}` and :math:`\varphi` the ZOH factor of :math:`k\Delta`,

.. math::

    \begin{bmatrix}\tilde x\\ z\end{bmatrix}(i) =
    \begin{bmatrix}\epsilon & \Delta\varphi \\ -kk_d\Delta\varphi & 1 - k_d\Delta(1 - \varphi)\end{bmatrix}
    \begin{bmatrix}\tilde x\\ z\end{bmatrix}(i-1) + (\text{input terms}),

characteristic polynomial :math:`\lambda^2 - [1 + \epsilon - k_d\Delta(1-\varphi)]\lambda
+ \epsilon[1 - k_d\Delta(1-\varphi)] + kk_d\Delta^2\varphi^2`, whose roots are
:math:`e^{s\Delta}` of the continuous poles to first order in :math:`\Delta`
(Euler: :math:`\epsilon = 1 - k\Delta`, :math:`\varphi = 1`). For ZOH
(and the semi-implicit rule, the same here) the Jury conditions hold for every
:math:`k > 0` while :math:`k_d\Delta < 2`:
:math:`1 - \text{tr} + \det = k_d\Delta[(1-\varphi)(1-\epsilon) + k\Delta\varphi^2] > 0`,
:math:`\det < 1 \iff k_d\Delta < (1-\epsilon)/(\varphi-\epsilon)`, which is
at least 2, and :math:`1 + \text{tr} + \det > 0 \iff k_d\Delta <
2(1+\epsilon)/(1+\epsilon-2\varphi)`, above 2. The disturbance law is thus
explicit in :math:`K_d` (:meth:`DisturbanceObserver.explicit_gains`,
refused from :data:`~rovo.observers.base.EXPLICIT_LIMIT` on). Under Euler's
rule :math:`\det = 1 - k\Delta(1 - k_d\Delta)`, so :math:`k_d\Delta < 1`
is needed as well, and refused beyond (:data:`EULER_K_D_LIMIT`).
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

from rovo.observers.base import Option, Parameter, estimator
from rovo.observers.streaming import TORQUE_LIMIT, broken_state, check_finite_estimate, point
from rovo.observers.reduced_order import (
    ReducedOrderObserver,
    _ReducedOrderStream,
    contact_joint_torque,
    initial_velocity,
    observer_update,
    zoh_factor,
)

FORMS = ("torque", "acceleration")

#: Largest admitted :math:`K_d\Delta` under Euler's rule, where the error's determinant reaches 1 (module docstring).
EULER_K_D_LIMIT = 1.0

#: The disturbance gain K_d (1/s per joint); 0 gives the thesis observer.
GAIN_K_D = Parameter("K_d", "1/s", "disturbance gain per joint (the slow error pole; 0: no integral action)",
                     default=1.0, low=1e-3, high=100.0, domain="nonnegative")

#: Where the disturbance enters.
FORM = Option("disturbance", FORMS, "torque",
              "the estimated disturbance: a torque on the arm (N·m) or an acceleration per joint (rad/s²)")


def integral_weight(K, dt: float, rule: str):
    r""":math:`\rho = 1/\varphi - 1` of the rule (0 for Euler): :math:`K\int\tilde x\,dt = \Delta Kw - \rho\delta` (module docstring)."""
    K = np.asarray(K, dtype=float)
    if rule == "euler":
        return np.zeros_like(K)
    return 1.0 / zoh_factor(K * dt) - 1.0

class DisturbanceState(NamedTuple):
    """State: estimate x̂(i), the position q(i) it was updated with, and the disturbance estimate d̂(i)."""

    x_hat: np.ndarray
    q_prev: np.ndarray
    d_hat: np.ndarray


class DisturbanceEstimate(NamedTuple):
    """Velocity (rad/s) and disturbance estimate (N·m, or rad/s² for ``disturbance="acceleration"``)."""

    v_hat: np.ndarray
    d_hat: np.ndarray


@estimator
class DisturbanceObserver(ReducedOrderObserver):
    """The disturbance-estimating observer (module docstring), batched; :meth:`stream` gives its fast form.

    >>> from rovo.models import load
    >>> from rovo.observers import DisturbanceObserver
    >>> obs = DisturbanceObserver(load("puma560-2dof"), K=[20, 20], K_d=1.0).stream(dt=0.004)
    >>> _ = obs.reset([0.1, 0.2])
    >>> v_hat, d_hat = obs.update([0.1, 0.2], [30.0, 8.0]), obs.estimate.d_hat   # rad/s, N·m

    Parameters
    ----------
    model : ArmModel
        The arm's model.
    K : array_like, shape (n,) or (..., n)
        Observer gains (1/s), > 0.
    discretisation : {"auto", "zoh", "semi-implicit", "euler"}
        Update rule of :math:`\\hat x`, as :class:`~rovo.observers.reduced_order.ReducedOrderObserver`.
    allow_stiff : bool
        As :class:`~rovo.observers.reduced_order.ReducedOrderObserver`.
    K_d : array_like, shape (n,) or (..., n)
        Disturbance gains (1/s), >= 0; 0 is the thesis observer.
    disturbance : {"torque", "acceleration"}
        The disturbance as a torque on the arm (N·m) or an acceleration per joint (rad/s²).
    """

    estimates_disturbance: ClassVar[bool] = True
    parameters: ClassVar = ReducedOrderObserver.parameters + (GAIN_K_D,)
    options: ClassVar = ReducedOrderObserver.options + (FORM,)

    def init(self, q0, v0=None) -> DisturbanceState:
        """State at the first sample: position ``q0``, estimate ``v0`` (default 0), no disturbance."""
        x = initial_velocity(q0, v0)
        return DisturbanceState(x, np.array(q0, dtype=float), np.zeros_like(x))

    def initial_estimate(self, state: DisturbanceState, v0) -> DisturbanceEstimate:
        return DisturbanceEstimate(np.asarray(v0, dtype=float), state.d_hat)

    def explicit_gains(self) -> dict[str, np.ndarray]:
        """``K_d`` (the disturbance law is explicit in it), and ``K`` under Euler's rule."""
        return {**super().explicit_gains(), "K_d": self.K_d}

    def explicit_remedy(self, name: str) -> str:
        return "use a smaller K_d or dt" if name == "K_d" else super().explicit_remedy(name)

    def check_dt(self, dt: float) -> None:
        """The thesis observer's checks, the explicit limit of ``K_d``, and ``K_d * dt < 1`` under Euler's rule."""
        super().check_dt(dt)
        worst = float(np.max(self.K_d)) * dt
        if self.resolved(dt) == "euler" and worst >= EULER_K_D_LIMIT:
            raise ValueError(f"K_d * dt must be < {EULER_K_D_LIMIT:g} on every joint under Euler's rule (got {worst:.3g} "
                             f"with dt = {dt:g}); use discretisation='zoh' or a smaller K_d or dt")

    def step(self, state: DisturbanceState, q, tau_prev, dt: float, f_ext=None):
        """One update (module docstring); returns ``(new_state, DisturbanceEstimate)``."""
        self.check_dt(dt)
        model, q = self.model, np.asarray(q, dtype=float)
        if f_ext is not None:
            tau_prev = tau_prev - contact_joint_torque(model, state.q_prev, f_ext)
        rule = self.resolved(dt)
        # the disturbance held over the period, as a torque
        held = state.d_hat if self.disturbance == "torque" else model.inertia_product(state.q_prev, state.d_hat)
        x_hat = observer_update(model, self.K, rule, state.q_prev, state.x_hat, tau_prev + held, q, dt)
        # K ∫ x̃ dt = Δ K w − ρ δ along the rule's solution
        w = (q - state.q_prev) / dt - state.x_hat
        integral = dt * self.K * w - integral_weight(self.K, dt, rule) * (x_hat - state.x_hat)
        increment = self.K_d * integral
        if self.disturbance == "torque":
            increment = model.inertia_product(state.q_prev, increment)
        d_hat = state.d_hat + increment
        return DisturbanceState(x_hat, q, d_hat), DisturbanceEstimate(x_hat, d_hat)


class _DisturbanceStream(_ReducedOrderStream):
    """The streaming disturbance observer (:meth:`DisturbanceObserver.stream`): the thesis observer's fast update with :math:`\\hat d` added.

    ``update`` adds :math:`\\hat d` to the torque, runs the thesis observer's
    float update, then the disturbance law with one ``inertia_product_point``
    of the model; it agrees with :class:`DisturbanceObserver` to rounding.
    """

    def __init__(self, estimator: DisturbanceObserver, dt: float):
        super().__init__(estimator, dt)
        self._K_d = estimator.K_d.tolist()
        self._torque_form = estimator.disturbance == "torque"
        self._rho_dt = None
        self._d: list[float] = []

    @property
    def state(self) -> DisturbanceState | None:
        if not self._ready:
            return None
        return DisturbanceState(np.array(self._x), np.array(self._q), np.array(self._d))

    @property
    def estimate(self) -> DisturbanceEstimate | None:
        return DisturbanceEstimate(np.array(self._x), np.array(self._d)) if self._ready else None

    def reset(self, q0, v0=None) -> np.ndarray:
        v_hat = super().reset(q0, v0)
        self._d = [0.0] * self.n_dof
        return v_hat

    def _rho(self, dt: float) -> list[float]:
        if dt != self._rho_dt:
            self._rho_list = integral_weight(self._K, dt, self.estimator.resolved(dt)).tolist()
            self._rho_dt = dt
        return self._rho_list

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        if not self._ready:
            raise RuntimeError("call reset(q0) before update()")
        model, x_prev, q_prev, d = self.estimator.model, self._x, self._q, self._d
        if tau_prev is not None:
            tau_prev = point(tau_prev, "tau_prev", self.n_dof, TORQUE_LIMIT)
            held = d if self._torque_form else model.inertia_product_point(q_prev, d)
            tau_prev = np.array([t + h for t, h in zip(tau_prev, held)])  # an array: checked again on the fast path
        v_hat = super().update(q, tau_prev, f_ext, dt=dt)  # checks q, dt; updates self._x, self._q
        dt = self.dt if dt is None else float(dt)
        inv_dt = 1.0 / dt
        try:
            increment = [kd * (dt * k * ((qi - qp) * inv_dt - xp) - r * (xi - xp)) for kd, k, qi, qp, xp, r, xi
                         in zip(self._K_d, self._K, self._q, q_prev, x_prev, self._rho(dt), self._x)]
            if self._torque_form:
                increment = model.inertia_product_point(q_prev, increment)
            d_new = [di + inc for di, inc in zip(d, increment)]
            check_finite_estimate(d_new, self._count)
        except (ArithmeticError, FloatingPointError):  # the disturbance would break: the sample is undone
            self._x, self._q = x_prev, q_prev
            raise broken_state(self._count, "not finite (d_hat)") from None
        self._d = d_new
        return v_hat


DisturbanceObserver.streaming = _DisturbanceStream

__all__ = [
    "FORM",
    "EULER_K_D_LIMIT",
    "FORMS",
    "GAIN_K_D",
    "DisturbanceEstimate",
    "DisturbanceObserver",
    "DisturbanceState",
    "integral_weight",
]
