r"""A model-based extended Kalman filter of the arm's position and velocity (and a torque disturbance).

**Model.** The state is :math:`s = (q, v)`, or :math:`s = (q, v, d)` with a
torque disturbance :math:`d` (N·m) on the arm (``ekf-disturbance``). Over
the period :math:`\Delta` from sample :math:`i-1` to :math:`i` the torque
:math:`\tau(i-1)` is held (SPEC 0), and the arm obeys the model's forward
dynamics with :math:`\tau + d + w`, where :math:`w` is the *torque error
held over the sample* — an unknown N·m-scale model and actuation error,
zero mean with standard deviation :math:`\sigma_\tau` per joint and
independent between samples. The disturbance is a random walk,
:math:`d(i) = d(i-1) + w_d`, :math:`\mathrm{Var}\,w_d = \sigma_d^2\Delta`
(:math:`\sigma_d` in N·m/√s). The measurement is :math:`y(i) = q(i) + n(i)`,
:math:`n \sim N(0, \sigma_q^2)` (default 0.0818°, the thesis's encoder noise).

**First-order discretisation** (``prediction="euler"``; the prediction over one period). With
:math:`E = \Delta\,\mathrm{diag}(S)` for the friction slope :math:`S` at
:math:`\hat v(i-1)` (the model's ``friction_slope``),

.. math::

    \tilde a = (H + E)^{-1}[\tau + d - C(q, v)v - Fv - g(q)], \qquad
    v^- = v + \Delta\tilde a, \qquad
    q^- = q + \tfrac{\Delta}{2}(v + v^-), \qquad d^- = d,

all at :math:`(q, v, d)(i-1)` — the velocity by the linearly implicit Euler
step in the friction (the friction at :math:`v^-`, linearised), the position
by the trapezoidal rule. Why this step:

* *stiff arms*: :math:`H^{-1}F` reaches :math:`10^3`–:math:`10^4` 1/s on
  light wrists with joint damping (see :mod:`rovo.observers.reduced_order`);
  an explicit step multiplies a friction mode by :math:`1 - \Delta\lambda`
  and diverges once :math:`\Delta\lambda > 2`, while this one multiplies it
  by :math:`1/(1 + \Delta\lambda) \in (0, 1)` for every period, as the
  observer's semi-implicit rule does. The Coriolis and gravity rates
  (a few 1/s) stay explicit. Unlike the exact discretisation of the
  linearisation (a matrix exponential of size :math:`2n` or :math:`3n` per
  sample), it costs one forward-dynamics derivative call of the arm with
  :math:`E` added to its motor inertia (``fdyn_damped_derivatives``:
  ``pin.computeABADerivatives`` on a cached model for URDF arms, closed
  form for the planar ones).
* *no lag*: under a constant acceleration the trapezoidal position is exact
  (:math:`q^- = q + \Delta v + \Delta^2\tilde a/2`); a backward-Euler
  position :math:`q + \Delta v^-` would make the filter's velocity lag by
  :math:`\Delta\ddot q/2`.

The filter linearises this map (the EKF of the discrete model, :math:`E`
held): with :math:`J_q, J_v, B = \partial\tilde a/\partial(q, v, \tau)` and
:math:`V = [\Delta J_q,\ I + \Delta J_v,\ \Delta B]` the Jacobian of
:math:`v^-` with respect to :math:`(q, v, d)`,

.. math::

    \Phi = \begin{bmatrix} [I,\ \tfrac{\Delta}{2}I,\ 0] + \tfrac{\Delta}{2}V \\ V \\ [0,\ 0,\ I]\end{bmatrix},
    \qquad
    \Gamma = \frac{\partial s^-}{\partial\tau} = \begin{bmatrix}\tfrac{\Delta^2}{2}B \\ \Delta B \\ 0\end{bmatrix},

(without :math:`d`, the first two block rows and columns) and

.. math::

    P^- = \Phi P\Phi^T + \Gamma\,\mathrm{diag}(\sigma_\tau^2)\,\Gamma^T + \mathrm{diag}(0, 0, \sigma_d^2\Delta),

then the measurement update with :math:`S = P^-_{qq} + \mathrm{diag}(\sigma_q^2)`,
:math:`K = P^-_{\cdot q}S^{-1}`, :math:`s = s^- + K(y - q^-)`,
:math:`P = P^- - KP^-_{q\cdot}` (symmetrised). On a linear model (the servo)
this is exactly the linear Kalman filter of the discretisation above
(``tests/observers/test_ekf.py``). The estimate at sample :math:`i` is the posterior
after :math:`y(i)`, with :math:`\tau(i-1)` held over the period; it reports
the velocity, its variance (the diagonal of :math:`P_{vv}`) and, with the
disturbance, :math:`\hat d`. Under a constant torque offset the
disturbance state takes it up, so the velocity has no steady-state bias.

**Second-order prediction** (``prediction="ros2"``, the default). The step above is
first order: on an exact model its error sets a floor under the velocity
error whatever :math:`\sigma_\tau`. ROS2, the two-stage L-stable Rosenbrock
method (Verwer et al. 1999, :math:`\gamma = 1 + 1/\sqrt 2`), is second order
and as stable on stiff friction. With the torque held, the augmented state
:math:`x = (q, v[, d], u)` obeys :math:`\dot q = v`,
:math:`\dot v = a(q, v, u + d)`, :math:`\dot d = \dot u = 0`, whose Jacobian
at the start of the period is

.. math::

    J = \begin{bmatrix} 0 & I & 0 & 0 \\ J_q & J_v & B & B \\ 0 & 0 & 0 & 0 \\ 0 & 0 & 0 & 0\end{bmatrix},
    \qquad J_q, J_v, B = \partial a/\partial(q, v, \tau)

(one forward-dynamics derivative call, :math:`E = 0`), and with
:math:`W = I - \gamma\Delta J`

.. math::

    W k_1 = f(x), \qquad W k_2 = f(x + \Delta k_1) - 2k_1, \qquad
    x^- = x + \tfrac32\Delta k_1 + \tfrac12\Delta k_2

(one more forward-dynamics call, at :math:`x + \Delta k_1`). :math:`W` is
solved by block elimination, one :math:`n\times n` matrix
:math:`S = I - \gamma\Delta J_v - \gamma^2\Delta^2 J_q` per period:
:math:`k_v = S^{-1}[r_v + \gamma\Delta J_q r_q + \gamma\Delta B(r_d + r_u)]`,
:math:`k_q = r_q + \gamma\Delta k_v`, :math:`k_d = r_d`, :math:`k_u = r_u`
(:func:`ros2_solve`). The covariance propagates with the step's stability
function at :math:`\Delta J`, the derivative of the step with :math:`J` held,

.. math::

    \Phi_{aug} = R(\Delta J) = W^{-2}\,[I + (1 - 2\gamma)\Delta J], \qquad
    R(z) = \frac{1 + (1 - 2\gamma)z}{(1 - \gamma z)^2},

so :math:`R(z) \to 0` as :math:`z \to -\infty` (L-stable): a stiff mode is
damped, not reflected, at any period. :math:`\Phi` is its state block and
:math:`\Gamma` its :math:`u` columns (a torque error held over the period);
:math:`P^-` as above. On a linear model the filter is the exact Kalman
filter of the ROS2 discretisation (``tests/observers/test_ekf_ros2.py``).

**Initial state**: :math:`q(0) = y(0)`, :math:`v(0) = v_0`, :math:`d(0) = 0`
with :math:`P(0) = \mathrm{diag}(\sigma_q^2, \sigma_{v0}^2, \sigma_{d0}^2)`
(``v0_std`` 1 rad/s, ``d0_std`` 10 N·m by default).
"""

from __future__ import annotations

import math
from typing import ClassVar, NamedTuple

import numpy as np
from scipy.linalg import lapack

from rovo.models.base import ArmModel
from rovo.observers.base import ModelBasedEstimator, Option, Parameter, covariance_problem, estimator
from rovo.observers.reduced_order import initial_velocity
from rovo.observers.streaming import StreamingEstimator, broken_state, check_finite_estimate

#: 0.0818°, the position noise of the thesis's chapters 3–4, in rad.
THESIS_SIGMA_Q = float(np.deg2rad(0.0818))

SIGMA_TAU = Parameter("sigma_tau", "N·m", "std of the torque error held over each sample (process noise)",
                      default=1.0, low=1e-3, high=1e3)
SIGMA_Q = Parameter("sigma_q", "rad", "std of the position measurement noise (the sensor's; not tuned)",
                    default=THESIS_SIGMA_Q, low=1e-5, high=1e-1, tuned=False)
SIGMA_D = Parameter("sigma_d", "N·m/√s", "random-walk intensity of the torque disturbance",
                    default=1.0, low=1e-3, high=1e3)

V0_STD = Parameter("v0_std", "rad/s", "std of the initial velocity guess (a prior; not tuned)",
                   default=1.0, low=1e-2, high=1e2, tuned=False)
D0_STD = Parameter("d0_std", "N·m", "std of the initial disturbance (a prior; not tuned)",
                   default=10.0, low=1e-1, high=1e3, tuned=False)
PREDICTION = Option("prediction", ("euler", "ros2"), "ros2",
                    "the prediction over a period: euler = linearly implicit Euler (first order), "
                    "ros2 = the L-stable Rosenbrock step ROS2 (second order)")

SUBSTEPS = Parameter("steps_per_period", "", "ROS2 steps per period (prediction=ros2; the torque and its error held over the period)",
                     default=1, low=1, high=4, integer=True, log_scale=False, per_joint=False, tuned=False,
                     minimum=1, maximum=16)

#: :math:`\gamma` of ROS2 (L-stable, second order).
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


class EkfState(NamedTuple):
    """State of the filter: the mean ``x`` = (q̂, v̂[, d̂]) ``(..., m)`` and its covariance ``P`` ``(..., m, m)``."""

    x: np.ndarray
    P: np.ndarray


class EkfEstimate(NamedTuple):
    """Velocity estimate (rad/s) and its variance (rad²/s²)."""

    v_hat: np.ndarray
    v_var: np.ndarray


class EkfDisturbanceEstimate(NamedTuple):
    """Velocity estimate (rad/s), its variance (rad²/s²), and the torque disturbance estimate (N·m)."""

    v_hat: np.ndarray
    v_var: np.ndarray
    d_hat: np.ndarray


def predicted_mean(x, a, dt: float, n: int) -> np.ndarray:
    r"""The prediction :math:`s^-` (module docstring) from the mean ``x`` and the damped acceleration ``a``."""
    q, v = x[..., :n], x[..., n:2 * n]
    v_new = v + dt * a
    return np.concatenate((q + 0.5 * dt * (v + v_new), v_new, x[..., 2 * n:]), axis=-1)


def transition(Jq, Jv, B, dt: float, disturbance: bool) -> tuple[np.ndarray, np.ndarray]:
    r""":math:`\Phi` ``(..., m, m)`` and :math:`\Gamma` ``(..., m, n)`` of the module docstring from the damped Jacobians."""
    n = Jq.shape[-1]
    eye, zero = np.broadcast_to(np.eye(n), Jq.shape), np.zeros(Jq.shape)
    dB = dt * B
    V = [dt * Jq, eye + dt * Jv] + ([dB] if disturbance else [])
    Q = [eye + 0.5 * dt * V[0], 0.5 * dt * (eye + V[1])] + ([0.5 * dt * dB] if disturbance else [])
    rows = [Q, V] + ([[zero, zero, eye]] if disturbance else [])
    Phi = np.concatenate([np.concatenate(r, axis=-1) for r in rows], axis=-2)
    Gamma = np.concatenate([0.5 * dt * dB, dB] + ([zero] if disturbance else []), axis=-2)
    return Phi, Gamma


def ros2_matrix(Jq, Jv, dt: float) -> np.ndarray:
    r""":math:`S^{-1}` ``(..., n, n)``, :math:`S = I - \gamma\Delta J_v - \gamma^2\Delta^2 J_q` (module docstring)."""
    gh = ROS2_GAMMA * dt
    return np.linalg.inv(np.eye(Jq.shape[-1]) - gh * Jv - gh * gh * Jq)


def ros2_solve(S_inv, Jq, B, dt: float, r_q, r_v, r_du=None) -> tuple[np.ndarray, np.ndarray]:
    r"""The :math:`(k_q, k_v)` blocks of :math:`W^{-1}r` for right-hand sides ``(..., n, k)`` (module docstring).

    :math:`k_v = S^{-1}[r_v + \gamma\Delta J_q r_q + \gamma\Delta B\,r_{du}]`,
    :math:`k_q = r_q + \gamma\Delta k_v`; ``r_du`` is :math:`r_d + r_u`
    (``None``: 0); the :math:`d` and :math:`u` blocks of :math:`W^{-1}r` are
    :math:`r_d, r_u` themselves.
    """
    gh = ROS2_GAMMA * dt
    rhs = r_v + gh * (Jq @ r_q)
    if r_du is not None:
        rhs = rhs + gh * (B @ r_du)
    k_v = S_inv @ rhs
    return r_q + gh * k_v, k_v


def ros2_transition(Jq, Jv, B, dt: float, disturbance: bool, S_inv=None) -> tuple[np.ndarray, np.ndarray]:
    r""":math:`\Phi` ``(..., m, m)`` and :math:`\Gamma` ``(..., m, n)`` of ROS2: blocks of :math:`W^{-2}[I + (1 - 2\gamma)\Delta J]`.

    The columns are those of the augmented state :math:`(q, v[, d], u)`;
    the :math:`d` and :math:`u` rows of :math:`\Phi_{aug}` are the identity's.
    """
    n = Jq.shape[-1]
    S_inv = ros2_matrix(Jq, Jv, dt) if S_inv is None else S_inv
    c = (1.0 - 2.0 * ROS2_GAMMA) * dt
    eye, zero = np.broadcast_to(np.eye(n), Jq.shape), np.zeros(Jq.shape)
    inputs = [B, B] if disturbance else [B]  # the d and u columns of J's velocity rows
    r_q = np.concatenate([eye, c * eye] + [zero] * len(inputs), axis=-1)
    r_v = np.concatenate([c * Jq, eye + c * Jv] + [c * b for b in inputs], axis=-1)
    r_du = np.concatenate([zero, zero] + [eye] * len(inputs), axis=-1)  # r_d + r_u of I + cJ: the identity's d, u rows
    for _ in range(2):
        r_q, r_v = ros2_solve(S_inv, Jq, B, dt, r_q, r_v, r_du)
    rows = [r_q, r_v] + ([np.concatenate([zero, zero, eye, zero], axis=-1)] if disturbance else [])
    Phi_aug = np.concatenate(rows, axis=-2)
    m = Phi_aug.shape[-2]
    return Phi_aug[..., :m], Phi_aug[..., m:]


def ros2_mean(fdyn, x, tau, dt: float, n: int, a, S_inv, Jq) -> np.ndarray:
    r"""The ROS2 prediction :math:`x^-` (module docstring) of the mean ``x`` with ``tau`` (:math:`u + d`) held.

    ``a`` is :math:`f`'s acceleration at ``x``, ``fdyn(q, v, tau)`` the
    model's forward dynamics (called once, at :math:`x + \Delta k_1`); the
    :math:`d` and :math:`u` parts of :math:`k_1, k_2` are 0.
    """
    q, v = x[..., :n, None], x[..., n:2 * n, None]
    k1_q, k1_v = ros2_solve(S_inv, Jq, None, dt, v, a[..., None])
    q1, v1 = q + dt * k1_q, v + dt * k1_v
    a1 = np.asarray(fdyn(q1[..., 0], v1[..., 0], tau), dtype=float)[..., None]
    k2_q, k2_v = ros2_solve(S_inv, Jq, None, dt, v1 - 2.0 * k1_q, a1 - 2.0 * k1_v)
    step = np.concatenate([1.5 * k1_q + 0.5 * k2_q, 1.5 * k1_v + 0.5 * k2_v], axis=-2)[..., 0]
    return np.concatenate((x[..., :2 * n] + dt * step, x[..., 2 * n:]), axis=-1)


def ros2_prediction(model: ArmModel, x, tau, dt: float, disturbance: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The ROS2 prediction of the mean and :math:`(\Phi, \Gamma)` over ``dt``, batched (module docstring).

    ``tau`` is the torque into the model, :math:`u + \hat d`. One
    ``fdyn_damped_derivatives`` call (:math:`E = 0`) and one ``fdyn``.
    """
    n = model.n_dof
    q, v = x[..., :n], x[..., n:2 * n]
    zero = np.zeros(np.broadcast_shapes(q.shape, np.shape(tau)))
    a = model.fdyn(q, v, tau)
    Jq, Jv, B = model.fdyn_damped_derivatives(q, v, tau, zero)
    S_inv = ros2_matrix(Jq, Jv, dt)
    Phi, Gamma = ros2_transition(Jq, Jv, B, dt, disturbance, S_inv)
    return ros2_mean(model.fdyn, x, tau, dt, n, np.asarray(a, dtype=float), S_inv, Jq), Phi, Gamma


def chained(step, x, dt: float, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""``substeps`` calls of ``step(x, h) -> (x, Phi, Gamma)`` over :math:`h = \Delta/k`, chained.

    With the torque error held over the whole period,
    :math:`\Phi = \Phi_k\cdots\Phi_1` and
    :math:`\Gamma \leftarrow \Phi_j\Gamma + \Gamma_j` at each sub-step.
    """
    h = dt / substeps
    x, Phi, Gamma = step(x, h)
    for _ in range(substeps - 1):
        x, Phi_j, Gamma_j = step(x, h)
        Phi, Gamma = Phi_j @ Phi, Phi_j @ Gamma + Gamma_j
    return x, Phi, Gamma


def measurement_update(x, P, y, var_q) -> tuple[np.ndarray, np.ndarray]:
    """The Kalman update with the position measurement ``y`` of variance ``var_q`` (per joint), batched."""
    n = y.shape[-1]
    S = P[..., :n, :n] + var_q[..., None] * np.eye(n)
    gain_t = np.linalg.solve(S, P[..., :n, :])  # K^T = S^{-1} P_{q.}
    x = x + np.einsum("...ij,...i->...j", gain_t, y - x[..., :n])
    P = P - P[..., :, :n] @ gain_t
    return x, 0.5 * (P + np.swapaxes(P, -1, -2))


@estimator
class ExtendedKalmanFilter(ModelBasedEstimator):
    """The extended Kalman filter of position and velocity (module docstring), batched; :meth:`stream` gives its fast form.

    >>> import rovo
    >>> model = rovo.models.load("puma560-2dof")
    >>> ekf = rovo.observers.ExtendedKalmanFilter(model, sigma_tau=1.0).stream(dt=0.004)
    >>> ekf.reset([0.1, 0.2])
    array([0., 0.])
    >>> v_hat = ekf.update([0.1, 0.2], [30.0, 8.0])

    Parameters
    ----------
    model : ArmModel
        The arm's model; it needs ``fdyn_damped_derivatives`` (the planar
        arms, the servo, URDF arms).
    sigma_tau : array_like, shape (n,) or (..., n)
        Std of the torque error held over each sample (N·m), > 0.
    sigma_q : array_like, shape (n,) or (..., n)
        Std of the position measurement noise (rad), > 0.
    v0_std : array_like
        Std of the initial velocity guess (rad/s), > 0.
    prediction : {"euler", "ros2"}
        The prediction over a period (module docstring): the second-order
        L-stable ROS2 (default) or the first-order linearly implicit Euler step.
    steps_per_period : int
        ROS2 steps per period (1 to 16; the torque and its error held over
        the whole period): a finer step for a lower discretisation floor.
    """

    disturbance: ClassVar[bool] = False
    parameters = (SIGMA_TAU, SIGMA_Q, V0_STD, SUBSTEPS)
    options = (PREDICTION,)

    model: ArmModel

    def derive(self) -> None:
        """Fail early, naming the model, if it has no derivatives; sub-steps only with ROS2."""
        z = np.zeros(self.n_dof)
        self.model.fdyn_damped_derivatives(z, z, z, z)
        if self.steps_per_period != 1 and self.prediction != "ros2":
            raise ValueError(f"steps_per_period applies to prediction=ros2, got {self.steps_per_period} with prediction={self.prediction}")

    @property
    def state_size(self) -> int:
        """Size m of the state: 2n, or 3n with the disturbance."""
        return (3 if self.disturbance else 2) * self.n_dof

    def init(self, q0, v0=None) -> EkfState:
        """Mean (q0, v0[, 0]) and covariance diag(sigma_q², v0_std²[, d0_std²])."""
        q0 = np.array(q0, dtype=float)
        parts, stds = [q0, initial_velocity(q0, v0)], [self.sigma_q, self.v0_std]
        if self.disturbance:
            parts.append(np.zeros_like(q0))
            stds.append(self.d0_std)
        var = np.concatenate(np.broadcast_arrays(*stds), axis=-1) ** 2
        var = np.broadcast_to(var, q0.shape[:-1] + var.shape[-1:])
        return EkfState(np.concatenate(parts, axis=-1), var[..., :, None] * np.eye(self.state_size))

    def _estimate(self, x, P):
        n = self.n_dof
        v_var = np.diagonal(P, axis1=-2, axis2=-1)[..., n:2 * n]
        if self.disturbance:
            return EkfDisturbanceEstimate(x[..., n:2 * n], v_var, x[..., 2 * n:])
        return EkfEstimate(x[..., n:2 * n], v_var)

    def initial_estimate(self, state: EkfState, v0):
        est = self._estimate(*state)
        return est._replace(v_hat=np.asarray(v0, dtype=float))

    def state_problem(self, state: EkfState) -> str | None:
        return covariance_problem(state.x, state.P)

    def predict(self, x, tau, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""The predicted mean and :math:`(\Phi, \Gamma)` from the mean ``x`` over ``dt`` with ``tau`` (:math:`u + \hat d`) held."""
        if self.prediction == "ros2":
            return chained(lambda z, h: ros2_prediction(self.model, z, tau, h, self.disturbance), x, dt, self.steps_per_period)
        model, n = self.model, self.n_dof
        q_hat, v_hat = x[..., :n], x[..., n:2 * n]
        e = dt * model.friction_slope(v_hat)
        a = model.fdyn_damped(q_hat, v_hat, tau, e)
        Phi, Gamma = transition(*model.fdyn_damped_derivatives(q_hat, v_hat, tau, e), dt, self.disturbance)
        return predicted_mean(x, a, dt, n), Phi, Gamma

    def prior(self, state: EkfState, tau_prev, dt: float) -> tuple[EkfState, np.ndarray]:
        r"""The prior :math:`(s^-, P^-)` at the next sample and the transition :math:`\Phi` that made it (a smoother's backward pass uses it)."""
        n = self.n_dof
        x, P = state
        tau = tau_prev + x[..., 2 * n:] if self.disturbance else tau_prev + np.zeros_like(x[..., :n])
        x_pred, Phi, Gamma = self.predict(x, tau, dt)
        P_pred = Phi @ P @ np.swapaxes(Phi, -1, -2) + (Gamma * self.sigma_tau[..., None, :] ** 2) @ np.swapaxes(Gamma, -1, -2)
        if self.disturbance:  # the random walk of d
            walk = np.zeros(P_pred.shape[:-1])
            walk[..., 2 * n:] = self.sigma_d**2 * dt
            P_pred = P_pred + walk[..., None] * np.eye(self.state_size)
        return EkfState(x_pred, P_pred), Phi

    def step(self, state: EkfState, q, tau_prev, dt: float, f_ext=None):
        """Predict over ``dt`` with ``tau_prev`` held, then update with the measured ``q``; returns ``(state, estimate)``."""
        (x_pred, P_pred), _ = self.prior(state, tau_prev, dt)
        x, P = measurement_update(x_pred, P_pred, np.asarray(q, dtype=float), self.sigma_q**2)
        return EkfState(x, P), self._estimate(x, P)


@estimator
class ExtendedKalmanDisturbanceFilter(ExtendedKalmanFilter):
    """The extended Kalman filter with a random-walk torque disturbance state (module docstring).

    Parameters
    ----------
    model, sigma_tau, sigma_q, v0_std
        As :class:`ExtendedKalmanFilter`.
    sigma_d : array_like, shape (n,) or (..., n)
        Random-walk intensity of the disturbance (N·m/√s), > 0.
    d0_std : array_like
        Std of the initial disturbance (N·m), > 0.
    """

    disturbance: ClassVar[bool] = True
    estimates_disturbance: ClassVar[bool] = True
    parameters = (SIGMA_TAU, SIGMA_Q, V0_STD, SUBSTEPS, SIGMA_D, D0_STD)
    options = (PREDICTION,)


class _ExtendedKalmanStream(StreamingEstimator):
    """The streaming extended Kalman filter on preallocated arrays (:meth:`ExtendedKalmanFilter.stream`).

    One update is one ``fdyn_damped_derivatives_point`` of the model and a
    fixed sequence of small matrix products into preallocated arrays: the
    torque noise enters as :math:`n` extra columns of :math:`\\Phi` against
    a fixed block :math:`\\mathrm{diag}(\\sigma_\\tau^2)` of an augmented
    covariance, so :math:`P^-` is two products, and :math:`K^T` one
    Cholesky solve (LAPACK ``dposv``). It agrees with the batched filter
    to rounding, and is about 5 times faster than running it through the
    generic :class:`~rovo.observers.streaming.StreamingEstimator` on the Panda
    (``benchmarks/bench_estimators.py``). About 20 small array operations
    remain besides the model's derivatives; at about 1 µs each they, not the
    dynamics, set the cost of an update.
    """

    def __init__(self, estimator: ExtendedKalmanFilter, dt: float):
        super().__init__(estimator, dt)
        n, m = self.n_dof, estimator.state_size
        self._m, w = m, m + n
        self._Paug = np.zeros((w, w))  # [[P, 0], [0, diag(sigma_tau^2)]]
        self._Paug[m:, m:] = np.diag(estimator.sigma_tau**2)
        self._P = self._Paug[:m, :m]
        self._Phi = np.zeros((m, w))  # [Phi | Gamma]
        if estimator.disturbance:
            self._Phi[2 * n:, 2 * n:3 * n] = np.eye(n)
        self._T, self._Pp, self._C = np.empty((m, w)), np.empty((m, m)), np.empty((m, m))
        self._R, self._S = np.diag(estimator.sigma_q**2), np.empty((n, n))
        self._x, self._xp = np.zeros(m), np.zeros(m)
        self._dt = None
        self._eye_v = np.zeros((n, w))  # the I of the vv block in Phi's velocity rows
        self._eye_v[:, n:2 * n] = np.eye(n)
        self._xa = np.zeros(m + n)  # (x, a)
        self._e = None
        self._zeros = [0.0] * n

    def _constants(self, dt: float):
        """The period-dependent constants, recomputed when the period changes."""
        if dt != self._dt:
            n, m = self.n_dof, self._m
            base = np.zeros((n, m + n))
            base[:, :n] = np.eye(n)
            base[:, n:2 * n] = 0.5 * dt * np.eye(n)
            self._base = base
            X = np.eye(m + n, m)  # (x, a) @ X = (q + dt v + dt^2/2 a, v + dt a, d)
            X[n:2 * n, :n] = dt * np.eye(n)
            X[m:, :n] = 0.5 * dt * dt * np.eye(n)
            X[m:, n:2 * n] = dt * np.eye(n)
            self._X = X
            if self.estimator.disturbance:
                self._dd = np.arange(2 * n, 3 * n) * (m + 1)
                self._dd_var = self.estimator.sigma_d**2 * dt
            model = self.estimator.model
            self._e = (dt * model.friction_slope(np.zeros(n))).tolist() if model.friction_is_linear else None
            self._dt = dt

    @property
    def state(self) -> EkfState | None:
        return EkfState(self._x.copy(), self._P.copy()) if self._ready else None

    @property
    def estimate(self):
        return self.estimator._estimate(self._x.copy(), self._P.copy()) if self._ready else None

    def reset(self, q0, v0=None) -> np.ndarray:
        v_hat = super().reset(q0, v0)
        self._x = self._state.x.copy()
        self._P[:] = self._state.P
        return v_hat

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        q, tau_prev, dt = self._check_update(q, tau_prev, dt, f_ext)
        self._constants(dt)
        est, n = self.estimator, self.n_dof
        x, xp, Phi, Pp = self._x, self._xp, self._Phi, self._Pp
        tau = np.add(tau_prev, x[2 * n:]) if est.disturbance else tau_prev
        with np.errstate(all="ignore"):
            if est.prediction == "ros2":
                self._predict_ros2(x, tau, dt)
            else:
                self._predict_euler(x, tau, dt)
            # P^- = [Phi | Gamma] [[P, 0], [0, diag(sigma_tau^2)]] [Phi | Gamma]^T (+ sigma_d^2 dt on the d block)
            np.matmul(Phi, self._Paug, out=self._T)
            np.matmul(self._T, Phi.T, out=Pp)
            if est.disturbance:
                Pp.flat[self._dd] += self._dd_var
            # K^T = S^{-1} P^-_{q.} by Cholesky, s = s^- + K (y - q^-), P = P^- - K P^-_{q.} (symmetrised)
            np.add(Pp[:n, :n], self._R, out=self._S)
            _, gain_t, info = lapack.dposv(self._S, Pp[:n])
            if info != 0:
                raise FloatingPointError(f"the filter's innovation covariance is not positive definite at update {self._count}; "
                                         "its last good state is kept")
            x_new = xp + np.subtract(q, xp[:n]) @ gain_t
            check_finite_estimate(x_new[n:2 * n].tolist(), self._count)
            C = self._C
            np.matmul(Pp[:, :n], gain_t, out=C)
            np.subtract(Pp, C, out=C)
            C *= 0.5
            np.add(C, C.T, out=Pp)  # P, committed below only if it is usable
            problem = covariance_problem(x_new, Pp)
            if problem is not None:
                raise broken_state(self._count, problem)
            self._P[:] = Pp
        self._x = x_new
        return x_new[n:2 * n].copy()


    def _predict_euler(self, x, tau, dt: float) -> None:
        """The first-order prediction into ``_xp`` and ``[Phi | Gamma]`` (``_Phi``), in place."""
        est, n, m, Phi = self.estimator, self.n_dof, self._m, self._Phi
        q_hat, v_hat = x[:n], x[n:2 * n]
        e = self._e if self._e is not None else dt * est.model.friction_slope(v_hat)
        a, Jq, Jv, B = est.model.fdyn_damped_derivatives_point(q_hat, v_hat, tau, e)
        # velocity rows V = [dt Jq, I + dt Jv, (dt B,) dt B]; position rows dt/2 V + [I, dt/2 I, 0]
        V = Phi[n:2 * n]
        np.concatenate((Jq, Jv, B, B) if est.disturbance else (Jq, Jv, B), axis=1, out=V)
        V *= dt
        V += self._eye_v
        np.multiply(V, 0.5 * dt, out=Phi[:n])
        Phi[:n] += self._base
        # s^-: v^- = v + dt a, q^- = q + dt/2 (v + v^-), d^- = d
        xa = self._xa
        xa[:m] = x
        xa[m:] = a
        np.matmul(xa, self._X, out=self._xp)

    def _predict_ros2(self, x, tau, dt: float) -> None:
        """The ROS2 prediction (:func:`ros2_transition`, :func:`ros2_mean`) into ``_xp`` and ``_Phi``."""
        est, n, m = self.estimator, self.n_dof, self._m

        def step(z, h):
            a, Jq, Jv, B = (np.array(w, dtype=float) for w in
                            est.model.fdyn_damped_derivatives_point(z[:n], z[n:2 * n], tau, self._zeros))
            S_inv = ros2_matrix(Jq, Jv, h)
            return (ros2_mean(self._fdyn_point, z, tau, h, n, a, S_inv, Jq),) + ros2_transition(Jq, Jv, B, h, est.disturbance, S_inv)

        self._xp[:], self._Phi[:, :m], self._Phi[:, m:] = chained(step, x, dt, est.steps_per_period)

    def _fdyn_point(self, q, v, tau) -> np.ndarray:
        """The model's one-sample forward dynamics on arrays (ROS2's second stage)."""
        return np.asarray(self.estimator.model.fdyn_point(q.tolist(), v.tolist(), np.asarray(tau, dtype=float).tolist()))


ExtendedKalmanFilter.streaming = _ExtendedKalmanStream


__all__ = [
    "D0_STD",
    "SIGMA_D",
    "SIGMA_Q",
    "SIGMA_TAU",
    "SUBSTEPS",
    "THESIS_SIGMA_Q",
    "V0_STD",
    "EkfDisturbanceEstimate",
    "EkfEstimate",
    "EkfState",
    "PREDICTION",
    "ROS2_GAMMA",
    "ExtendedKalmanDisturbanceFilter",
    "ExtendedKalmanFilter",
    "measurement_update",
    "chained",
    "predicted_mean",
    "ros2_matrix",
    "ros2_mean",
    "ros2_prediction",
    "ros2_solve",
    "ros2_transition",
    "transition",
]
