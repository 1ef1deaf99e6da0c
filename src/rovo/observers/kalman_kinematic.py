r"""Kinematic Kalman filters per joint: constant velocity and constant acceleration.

Each joint is modelled, independently of the others and of the arm's
dynamics, as a chain of integrators driven by white noise,

.. math::

    \text{CV:}\quad \ddot q = w(t), \qquad
    \text{CA:}\quad \dddot q = w(t), \qquad
    \mathrm{E}[w(t)w(s)] = q_c\,\delta(t - s),

with the state :math:`x = (q, \dot q)` (``kalman-cv``) or
:math:`x = (q, \dot q, \ddot q)` (``kalman-ca``) and the measurement
:math:`y(i) = q(i) + n(i)`. The spectral density :math:`q_c` has the unit
rad²/s³ (CV) or rad²/s⁵ (CA): it is the one tuning knob, the squared size of
the accelerations (CV) or jerks (CA) the filter expects per unit bandwidth.

**Discretisation at each sample's period.** Over an interval
:math:`\Delta_i = t_i - t_{i-1}` (from the log's timestamps, variable) the
exact discrete model is :math:`x(i) = F(\Delta_i)x(i-1) + w_i` with
:math:`F_{jk} = \Delta^{k-j}/(k-j)!` and the covariance of :math:`w_i` from
the continuous white-noise model (Van Loan's integral
:math:`Q = \int_0^\Delta e^{As} G q_c G^T e^{A^Ts}\,ds`, closed form for a
chain of :math:`p` integrators: :math:`Q_{jk} = q_c\,\Delta^{2p+1-j-k} /
[(2p+1-j-k)\,(p-j)!\,(p-k)!]`):

.. math::

    Q_{CV} = q_c \begin{bmatrix} \Delta^3/3 & \Delta^2/2 \\ \Delta^2/2 & \Delta \end{bmatrix}, \qquad
    Q_{CA} = q_c \begin{bmatrix} \Delta^5/20 & \Delta^4/8 & \Delta^3/6 \\
                                  \Delta^4/8 & \Delta^3/3 & \Delta^2/2 \\
                                  \Delta^3/6 & \Delta^2/2 & \Delta \end{bmatrix}.

**Measurement noise.** :math:`R = \sigma^2 + s^2/12`: the sensor's white
noise of standard deviation ``sigma`` (rad) and the quantisation of an
encoder of step ``quantum`` (rad), modelled as uniform on
:math:`[-s/2, s/2]` and independent of the sensor noise, so their variances
add. (The uniform model holds when the motion or the noise moves the
reading across several steps between samples; at rest a quantised reading
is a constant bias, not white noise.)

**One sample** :math:`i` (predict with :math:`\Delta_i`, then correct with
:math:`q(i)`):

.. math::

    x^-  = F x(i-1), \quad P^- = F P(i-1) F^T + Q, \quad
    S = P^-_{00} + R, \quad k = P^-_{:,0}/S,

.. math::

    x(i) = x^- + k\,[q(i) - x^-_0], \qquad P(i) = P^- - P^-_{:,0}P^-_{0,:}/S.

The estimate reported at sample *i* is the filtered (posterior) velocity
:math:`\hat v(i) = x_1(i)`, which uses :math:`q(i)`; the estimate also carries
its variance ``v_var`` (rad²/s², as the filter sees it: correct only if the
motion and noise are as modelled) and, for CA, the acceleration ``a_hat``.

**Start.** :math:`x(0) = (q_0, v_0[, 0])` with a broad covariance
:math:`P(0) = \mathrm{diag}(R,\ \sigma_v^2[,\ \sigma_a^2])`,
:math:`\sigma_v =` :data:`INITIAL_VELOCITY_STD`, :math:`\sigma_a =`
:data:`INITIAL_ACCELERATION_STD`: the first samples are weighted as a
difference would weight them, and the gain then settles (with a constant
period) to the steady-state gain of the discrete algebraic Riccati equation.

The velocity estimate depends on :math:`q_c` and :math:`R` only through
:math:`q_c/R`: when tuning, hold ``sigma`` and ``quantum`` at the sensor's
values (``rovo noise`` measures σ) and search ``q_c``
(``tune_estimator(..., fixed={"sigma": ..., "quantum": ...})``).
"""

from __future__ import annotations

import math
from functools import cached_property, lru_cache
from typing import ClassVar, NamedTuple

import numpy as np

from rovo._compiled import steps
from rovo.observers._kinematic import taylor_matrix
from rovo.observers.base import ModelFreeEstimator, Parameter, covariance_problem, estimator
from rovo.observers.scalar_stream import ScalarStream, per_joint_floats

#: Standard deviation (rad/s) of the initial velocity guess: broad, so the first samples decide.
INITIAL_VELOCITY_STD = 10.0
#: Standard deviation (rad/s²) of the initial acceleration guess (0) of the CA filter.
INITIAL_ACCELERATION_STD = 100.0
#: Default position-noise σ (rad): the chapter-3 sensor, 0.0818°.
DEFAULT_SIGMA = float(np.deg2rad(0.0818))


@lru_cache(maxsize=None)
def _noise_pattern(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents ``2p + 1 - j - k`` and coefficients ``1/[(2p + 1 - j - k)(p - j)!(p - k)!]`` of the Q pattern."""
    p = order
    j, k = np.indices((p + 1, p + 1))
    exponents = 2 * p + 1 - j - k
    fact = np.vectorize(math.factorial)
    return exponents.astype(float), 1.0 / (exponents * fact(p - j) * fact(p - k))


def process_noise(dt, order: int) -> np.ndarray:
    r"""The discrete process-noise covariance per unit :math:`q_c` of a chain of ``order`` integrators over ``dt``.

    :math:`Q_{jk} = \Delta^{2p+1-j-k}/[(2p+1-j-k)(p-j)!(p-k)!]` with :math:`p` = ``order``,
    shape ``(p + 1, p + 1)`` (module docstring).
    """
    exponents, coefficients = _noise_pattern(order)
    return coefficients * float(dt) ** exponents


class KalmanState(NamedTuple):
    """Posterior mean ``x`` ``(..., n, p + 1)`` — (q, v[, a]) per joint — and covariance ``P`` ``(..., n, p + 1, p + 1)``."""

    x: np.ndarray
    P: np.ndarray


class KalmanCVEstimate(NamedTuple):
    """Filtered velocity (rad/s) and its variance (rad²/s²)."""

    v_hat: np.ndarray
    v_var: np.ndarray


class KalmanCAEstimate(NamedTuple):
    """Filtered velocity (rad/s), acceleration (rad/s²) and the velocity's variance (rad²/s²)."""

    v_hat: np.ndarray
    a_hat: np.ndarray
    v_var: np.ndarray


def _sensor_parameters(unit: str, q_default: float, q_low: float, q_high: float, what: str) -> tuple[Parameter, ...]:
    return (
        Parameter("q_c", unit, f"process-noise spectral density of the white {what}",
                  default=q_default, low=q_low, high=q_high),
        Parameter("sigma", "rad", "position-noise standard deviation (the sensor's; not tuned); "
                  "R = sigma^2 + quantum^2/12",
                  default=DEFAULT_SIGMA, low=1e-6, high=1e-1, tuned=False, domain="nonnegative"),
        Parameter("quantum", "rad", "quantisation step of the position reading (0: none); R = sigma^2 + quantum^2/12",
                  default=0.0, low=0.0, high=1e-2, log_scale=False, tuned=False, domain="nonnegative"),
    )


class _KinematicKalman(ModelFreeEstimator):
    """A chain of :attr:`order` integrators driven by white noise, one Kalman filter per joint (module docstring)."""

    needs_torque = False
    #: Number of integrators: 1 (CV) or 2 (CA).
    order: ClassVar[int] = 1

    def derive(self) -> None:
        """Refuse a joint with no measurement noise (``sigma`` and ``quantum`` both 0)."""
        if np.any(self.R <= 0):
            raise ValueError("sigma and quantum are both 0 on some joint: the measurement noise R must be > 0")

    @cached_property
    def R(self) -> np.ndarray:
        r"""Measurement-noise variance per joint (rad²): :math:`\sigma^2 + s^2/12`."""
        return self.sigma**2 + self.quantum**2 / 12.0

    def init(self, q0, v0=None) -> KalmanState:
        q0 = np.asarray(q0, dtype=float)
        v0 = np.zeros_like(q0) if v0 is None else np.asarray(v0, dtype=float)
        shape = np.broadcast_shapes(q0.shape, v0.shape, self.R.shape)
        size = self.order + 1
        x = np.zeros(shape + (size,))
        x[..., 0] = q0
        x[..., 1] = v0
        P = np.zeros(shape + (size, size))
        P[..., 0, 0] = self.R
        P[..., 1, 1] = INITIAL_VELOCITY_STD**2
        if size > 2:
            P[..., 2, 2] = INITIAL_ACCELERATION_STD**2
        return KalmanState(x, P)

    def _estimate(self, state: KalmanState):
        return KalmanCVEstimate(state.x[..., 1], state.P[..., 1, 1])

    def state_problem(self, state: KalmanState) -> str | None:
        return covariance_problem(state.x, state.P)

    def initial_estimate(self, state: KalmanState, v0):
        return self._estimate(state)

    def step(self, state: KalmanState, q, tau_prev, dt: float, f_ext=None):
        """Predict over ``dt`` and correct with ``q`` (module docstring); ``tau_prev`` is unused."""
        size = self.order + 1
        F = taylor_matrix(dt, size)
        x = state.x @ F.T
        P = F @ state.P @ F.T + self.q_c[..., None, None] * process_noise(dt, self.order)
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        S = P[..., 0, 0] + self.R
        residual = np.asarray(q, dtype=float) - x[..., 0]
        x = x + P[..., :, 0] * (residual / S)[..., None]
        P = P - P[..., :, 0, None] * P[..., None, 0, :] / S[..., None, None]
        new = KalmanState(x, P)
        return new, self._estimate(new)

    def gain(self, state: KalmanState) -> np.ndarray:
        r"""The gain :math:`k` used by the last step, from the posterior: :math:`k = P_{:,0}/R` ``(..., n, p + 1)``."""
        return state.P[..., :, 0] / self.R[..., None]


@estimator
class KalmanCV(_KinematicKalman):
    r"""Constant-velocity Kalman filter per joint (white acceleration), batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    q_c : array_like
        Spectral density of the white acceleration (rad²/s³), > 0, per joint
        (leading axes: a batch).
    sigma : array_like
        Position-noise standard deviation (rad), >= 0, per joint.
    quantum : array_like
        Quantisation step (rad), >= 0, per joint; :math:`R = \sigma^2 + s^2/12 > 0`.

    Notes
    -----
    State :math:`(q, \dot q)`, :math:`F = [[1, \Delta], [0, 1]]`,
    :math:`Q = q_c[[\Delta^3/3, \Delta^2/2], [\Delta^2/2, \Delta]]` at each
    period (module docstring). Reports :class:`KalmanCVEstimate`.
    """

    order = 1
    parameters = _sensor_parameters("rad^2/s^3", 1.0, 1e-3, 1e5, "acceleration")


@estimator
class KalmanCA(_KinematicKalman):
    r"""Constant-acceleration Kalman filter per joint (white jerk), batched.

    Parameters
    ----------
    n_dof : int or ArmModel
        Number of joints (a model is accepted for its ``n_dof``).
    q_c : array_like
        Spectral density of the white jerk (rad²/s⁵), > 0, per joint.
    sigma, quantum : array_like
        As for :class:`KalmanCV`.

    Notes
    -----
    State :math:`(q, \dot q, \ddot q)`, :math:`F = [[1, \Delta, \Delta^2/2],
    [0, 1, \Delta], [0, 0, 1]]`, :math:`Q` the CA matrix of the module
    docstring. Reports :class:`KalmanCAEstimate` (velocity, acceleration,
    velocity variance).
    """

    order = 2
    parameters = _sensor_parameters("rad^2/s^5", 30.0, 1e-1, 1e9, "jerk")

    def _estimate(self, state: KalmanState):
        return KalmanCAEstimate(state.x[..., 1], state.x[..., 2], state.P[..., 1, 1])


class _KinematicKalmanStream(ScalarStream):
    """The streaming form: per joint the mean and the upper triangle of ``P`` as floats, one :mod:`rovo._compiled.steps` step each.

    CV carries ``(x0, x1, p00, p01, p11)`` (:func:`~rovo._compiled.steps.kcv_step`), CA
    ``(x0, x1, x2, p00, p01, p02, p11, p12, p22)`` (:func:`~rovo._compiled.steps.kca_step`).
    """

    def __init__(self, estimator, dt: float):
        super().__init__(estimator, dt)
        n = self.n_dof
        self._q_c = per_joint_floats(estimator.q_c, n)
        self._R = per_joint_floats(estimator.R, n)
        self._step = steps.kcv_step if estimator.order == 1 else steps.kca_step

    def _start(self, q0, v0):
        v0 = v0 or [0.0] * self.n_dof
        if self.estimator.order == 1:
            return [(q, v, R, 0.0, INITIAL_VELOCITY_STD**2) for q, v, R in zip(q0, v0, self._R)]
        return [(q, v, 0.0, R, 0.0, 0.0, INITIAL_VELOCITY_STD**2, 0.0, INITIAL_ACCELERATION_STD**2)
                for q, v, R in zip(q0, v0, self._R)]

    def _advance(self, joints, q, dt):
        step = self._step
        new = [step(*s, qi, dt, qc, R) for s, qi, qc, R in zip(joints, q, self._q_c, self._R)]
        return new, [s[1] for s in new]

    def _variances(self, s) -> tuple:
        return (s[2], s[4]) if self.estimator.order == 1 else (s[3], s[6], s[8])

    def _problem(self, joints):
        problem = super()._problem(joints)
        if problem is None and any(p < 0 for s in joints for p in self._variances(s)):
            return "with a negative variance in its covariance"
        return problem

    def _arrays(self, joints) -> KalmanState:
        size = self.estimator.order + 1
        x = np.array([s[:size] for s in joints])
        upper = np.array([s[size:] for s in joints])
        P = np.zeros((self.n_dof, size, size))
        rows, cols = np.triu_indices(size)
        P[:, rows, cols] = upper
        P[:, cols, rows] = upper
        return KalmanState(x, P)

    def _full_estimate(self, joints, v):
        return self.estimator._estimate(self._arrays(joints))


KalmanCV.streaming = _KinematicKalmanStream
KalmanCA.streaming = _KinematicKalmanStream


__all__ = ["INITIAL_ACCELERATION_STD", "INITIAL_VELOCITY_STD", "KalmanCA", "KalmanCAEstimate", "KalmanCV",
           "KalmanCVEstimate", "KalmanState", "process_noise"]
