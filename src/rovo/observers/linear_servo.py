r"""Linear full-order (1.3) and reduced-order (1.9) observers of the servo, thesis 1.1.

The plant is the linear servo-actuator (1.4), :math:`m\ddot q + b\dot q = u`,

.. math::

    \dot x = A x + b u, \quad y = c x, \qquad
    A = \begin{bmatrix} 0 & 1 \\ 0 & -b/m \end{bmatrix}, \;
    b = \begin{bmatrix} 0 \\ 1/m \end{bmatrix}, \;
    c = \begin{bmatrix} 1 & 0 \end{bmatrix}                          \quad (1.4b)

with :math:`x = (q, \dot q)` (the thesis's :math:`c/m` is :math:`-b/m`,
SPEC 10). Write :math:`a = b/m` below.

Full-order observer (1.3), Example 1.1
--------------------------------------

.. math::

    \dot{\hat x} = A\hat x + b u + l\,(y - c\hat x), \qquad
    \dot{\tilde x} = (A - lc)\,\tilde x, \quad \tilde x = x - \hat x,  \quad (1.3)

with :math:`l^T = [l_1, l_2] = [k_d, k_p]` in Example 1.1's notation. For the
servo :math:`A - lc = \begin{bmatrix} -l_1 & 1 \\ -l_2 & -a \end{bmatrix}`
has the characteristic polynomial

.. math::

    s^2 + (a + l_1)\,s + (a\,l_1 + l_2),

so poles :math:`p_1, p_2` are placed by :math:`l_1 = -(p_1 + p_2) - a`,
:math:`l_2 = p_1 p_2 - a\,l_1` (:func:`full_order_gains`, by Ackermann's
formula, which also takes a repeated pole; ``scipy.signal.place_poles`` does
not for a single output). Both poles at :math:`-\lambda` give
:math:`l = (2\lambda - a, (\lambda - a)^2)` and an error of the second-order
form :math:`(\alpha + \beta t)\,e^{-\lambda t}`, which crosses zero
(overshoots) for a suitable initial error.

Reduced-order observer (1.5)–(1.9), Example 1.2
-----------------------------------------------

Partition (1.5) with the measured :math:`x_n = q` and the unmeasured
:math:`x_r = \dot q`: :math:`a_{nn} = 0`, :math:`c_r = 1`, :math:`b_r = 0`,
:math:`A_r = -a`, :math:`g_n = 0`, :math:`g_r = 1/m`. Then (1.7) is

.. math::

    \dot{\hat x}_r = -a\,\hat x_r + \frac{u}{m} + l_r(\dot q - \hat x_r), \qquad
    \dot{\tilde x}_r = -(a + l_r)\,\tilde x_r,                         \quad (1.9)

a first-order error with the pole :math:`p = -(a + l_r)`: the error decays
as :math:`\tilde x_r(0)\,e^{pt}` with no overshoot. :math:`\dot q` enters
only through its integral, the measured position. Any :math:`l_r > -a` is
stable (the servo's own damping already is); :func:`reduced_order_gain`
gives :math:`l_r = -p - a`.

Discrete observers
------------------

At sample *i* the estimator gets :math:`y(i) = q(i)` and the torque
:math:`u(i-1)` held since the previous sample (SPEC 0).
``discretisation="zoh"`` (the default) is exact: the plant (1.4) is sampled
under the zero-order hold with ``scipy.signal.cont2discrete``,
:math:`x(i) = A_d x(i-1) + b_d u(i-1)`, and the observer is (1.3)/(1.7) on
that sampled plant, with gains placing its error poles at
:math:`z_k = e^{p_k\Delta}` — the continuous observer's poles sampled exactly:

* full order (prediction form, as the thesis's recursion of (1.3)):
  :math:`\hat x(i) = A_d\hat x(i-1) + b_d u(i-1) + l_d[y(i-1) - c\hat x(i-1)]`,
  error :math:`\tilde x(i) = (A_d - l_d c)\,\tilde x(i-1)`;
* reduced order, the partition (1.5) of :math:`(A_d, b_d)`:
  :math:`\hat x_r(i) = A_r\hat x_r(i-1) + b_r y(i-1) + g_r u(i-1) +
  l_d[y(i) - a_{nn}y(i-1) - g_n u(i-1) - c_r\hat x_r(i-1)]`,
  error :math:`\tilde x_r(i) = (A_r - l_d c_r)\,\tilde x_r(i-1)`.

With exact positions and the plant equal to the model, the error is then
autonomous at the samples. For the (scalar) reduced-order observer it is
exactly the continuous error :math:`\tilde x_r(0)e^{p i\Delta}`. For the
full-order observer its modes are the continuous ones, but two gains cannot
make :math:`A_d - l_d c` equal :math:`e^{(A - lc)\Delta}`, so the sampled
error equals the continuous one only to :math:`O(\Delta)`. (Discretising the
observer ODE itself with :math:`y` held would give the same poles but an
:math:`O(\Delta)` estimate bias on a moving plant.)

``discretisation="euler"`` is the thesis's printed recursions, Euler's rule
of (1.3) and (1.8) with the continuous gains (SPEC 10: :math:`\hat x_r(i-1)`
for the printed :math:`x_r(i-1)`):

.. math::

    \hat x(i) = [I + \Delta(A - lc)]\hat x(i-1) + \Delta[b u(i-1) + l y(i-1)],

    \hat x_r(i) = [1 + \Delta(A_r - l_r c_r)]\hat x_r(i-1) + l_r[y(i) - y(i-1)]
                  + \Delta(b_r - l_r a_{nn})y(i-1) + \Delta(g_r - l_r g_n)u(i-1),

with poles :math:`1 + p_k\Delta` (stable only while inside the unit circle).
For the servo the Euler reduced-order observer is the reduced-order observer
(3.4) of :mod:`rovo.observers.reduced_order` with :math:`K = l_r`.

Gains are one gain set (not batched); states are batched, shaped ``(..., 1)``.
"""

from __future__ import annotations

from dataclasses import field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from rovo._util.checks import choice, finite_array
from rovo.observers.base import Estimate, ModelBasedEstimator, estimator
from rovo.observers.reduced_order import initial_velocity
from rovo.observers.streaming import StreamingEstimator
from rovo.models.servo import LinearServo

DISCRETISATIONS = ("zoh", "euler")
OUTPUT = np.array([[1.0, 0.0]])  # c of (1.4b): y = q
_CACHE_SIZE = 64


# ----------------------------------------------------------------------------- model and partition


def plant_matrices(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, b, c)`` of (1.4b): shapes ``(2, 2)``, ``(2, 1)``, ``(1, 2)``.

    ``model`` is the linear servo (:class:`~rovo.models.LinearServo`), state ``(q, qdot)``.
    """
    if not isinstance(model, LinearServo):
        raise ValueError(f"model must be the linear servo (rovo.models.LinearServo), got {model!r}")
    A, B = np.asarray(model.A, dtype=float), np.asarray(model.B, dtype=float)
    if A.shape != (2, 2) or B.shape != (2, 1):
        raise ValueError(f"model.A must be 2x2 and model.B 2x1 (state (q, qdot)), got {A.shape} and {B.shape}")
    return A, B, OUTPUT.copy()


class Partition(NamedTuple):
    r"""The blocks of (1.5) for the measured :math:`x_n = q` and unmeasured :math:`x_r = \dot q`.

    :math:`\dot x_n = a_{nn}x_n + c_r x_r + g_n u`,
    :math:`\dot x_r = b_r x_n + A_r x_r + g_r u` (or the same with
    :math:`x(i)` on the left and :math:`x(i-1)` on the right for a sampled
    plant).
    """

    a_nn: float
    c_r: float
    b_r: float
    A_r: float
    g_n: float
    g_r: float


def partition(A, B) -> Partition:
    """Partition (1.5) of a two-state ``(A, B)`` whose first state is the measured one."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return Partition(float(A[0, 0]), float(A[0, 1]), float(A[1, 0]), float(A[1, 1]), float(B[0, 0]), float(B[1, 0]))


def sampled_plant(model, dt: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Zero-order-hold sampling of (1.4): ``(A_d, b_d)`` with :math:`x(i) = A_d x(i-1) + b_d u(i-1)`.

    :math:`A_d = e^{A\Delta}`, :math:`b_d = \int_0^\Delta e^{As}\,ds\;b`,
    from ``scipy.signal.cont2discrete``.
    """
    from scipy.signal import cont2discrete  # imported here: scipy.signal takes most of a second to load

    A, B, c = plant_matrices(model)
    Ad, Bd, *_ = cont2discrete((A, B, c, np.zeros((1, 1))), float(dt), method="zoh")
    return Ad, Bd


def _observer_gain(A: np.ndarray, c: np.ndarray, poles) -> np.ndarray:
    r"""Ackermann's formula for an observer: ``l`` with ``eig(A - l c) = poles``.

    :math:`l = \varphi(A)\,\mathcal O^{-1} e_n`, :math:`\varphi` the
    polynomial with roots ``poles``, :math:`\mathcal O = [c; cA; \dots]`.
    Takes repeated poles; complex poles must come in conjugate pairs.
    """
    n = A.shape[0]
    poles = np.asarray(poles, dtype=complex).ravel()
    if poles.size != n:
        raise ValueError(f"poles must have {n} entries, got {poles.size}")
    if not np.all(np.isfinite(poles)):
        raise ValueError(f"poles must be finite, got {poles.tolist()}")
    coeffs = np.poly(poles)
    if np.max(np.abs(coeffs.imag)) > 1e-9 * np.max(np.abs(coeffs)):
        raise ValueError(f"complex poles must come in conjugate pairs, got {poles.tolist()}")
    coeffs = coeffs.real
    phi = sum(a * np.linalg.matrix_power(A, n - k) for k, a in enumerate(coeffs))
    obsv = np.vstack([c @ np.linalg.matrix_power(A, k) for k in range(n)])
    e_n = np.zeros((n, 1))
    e_n[-1, 0] = 1.0
    return (phi @ np.linalg.solve(obsv, e_n)).ravel()


def _scalar(value, name: str) -> float:
    """A finite float from a number or a one-entry sequence (the servo has one joint)."""
    arr = finite_array(value, name)
    if arr.size != 1:
        raise ValueError(f"{name} must be one number (the servo has one joint), got shape {arr.shape}")
    return float(arr.reshape(()))


def _sorted(poles) -> np.ndarray:
    """Poles in a fixed order (by real, then imaginary part); real if all imaginary parts vanish."""
    poles = np.asarray(poles)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    return poles.real.copy() if np.all(poles.imag == 0) else poles


# ----------------------------------------------------------------------------- continuous design


def full_order_error_matrix(model, l) -> np.ndarray:
    r"""Error dynamics matrix :math:`A - lc` of the full-order observer (1.3), shape ``(2, 2)``."""
    A, _, c = plant_matrices(model)
    l = finite_array(l, "l", shape=(2,))
    return A - np.outer(l, c)


def full_order_poles(model, l) -> np.ndarray:
    r"""Poles of (1.3) for the gain ``l = (l1, l2)``: roots of :math:`s^2 + (a + l_1)s + (a l_1 + l_2)`."""
    return _sorted(np.linalg.eigvals(full_order_error_matrix(model, l)))


def full_order_gains(model, poles) -> np.ndarray:
    r"""The gain :math:`l = (l_1, l_2)` (Example 1.1's :math:`(k_d, k_p)`) placing the poles of (1.3).

    Parameters
    ----------
    model
        The servo (:class:`~rovo.models.LinearServo`).
    poles : array_like, shape (2,)
        Desired error poles (1/s): real, or a complex-conjugate pair; may repeat.

    Returns
    -------
    ndarray, shape (2,)
        :math:`l_1 = -(p_1 + p_2) - a`, :math:`l_2 = p_1 p_2 - a l_1`.
    """
    A, _, c = plant_matrices(model)
    return _observer_gain(A, c, poles)


def reduced_order_error_matrix(model, l_r) -> np.ndarray:
    r"""Error dynamics matrix :math:`A_r - l_r c_r` of (1.7)/(1.9), shape ``(1, 1)``."""
    A, B, _ = plant_matrices(model)
    part = partition(A, B)
    l_r = _scalar(l_r, "l_r")
    return np.array([[part.A_r - l_r * part.c_r]])


def reduced_order_pole(model, l_r) -> float:
    r"""Pole of (1.9) for the gain ``l_r``: :math:`p = -(b/m + l_r)` (1/s)."""
    return float(reduced_order_error_matrix(model, l_r)[0, 0])


def reduced_order_gain(model, pole) -> float:
    r"""The gain :math:`l_r = -p - b/m` placing the pole of (1.9) at ``pole`` (1/s, real)."""
    A, B, _ = plant_matrices(model)
    part = partition(A, B)
    pole = _scalar(pole, "pole")
    return (part.A_r - pole) / part.c_r


def _check_stable(poles, what: str) -> None:
    if not np.all(np.real(poles) < 0):
        raise ValueError(f"{what} gives error poles {np.round(poles, 6).tolist()}, not all in the open left half-plane")


# ----------------------------------------------------------------------------- full-order observer


class LinearFullOrderState(NamedTuple):
    """State of the full-order observer: estimate ``(q_hat, v_hat)`` at sample i and the measured q(i)."""

    q_hat: np.ndarray
    v_hat: np.ndarray
    q_prev: np.ndarray


@estimator
class LinearFullOrderObserver(ModelBasedEstimator):
    r"""The discrete full-order observer (1.3) of the servo (batched states); :meth:`stream` for a loop.

    >>> import rovo
    >>> from rovo.observers import LinearFullOrderObserver
    >>> servo = rovo.models.load("servo")
    >>> obs = LinearFullOrderObserver.from_poles(servo, [-20.0, -20.0]).stream(dt=0.004)
    >>> obs.reset([0.0])
    array([0.])
    >>> v_hat = obs.update([0.001], [2.0])

    Parameters
    ----------
    model
        The servo (:class:`~rovo.models.LinearServo`).
    l : array_like, shape (2,)
        Continuous gain :math:`(l_1, l_2)` = Example 1.1's :math:`(k_d, k_p)`
        (1/s, 1/s²); its poles (:func:`full_order_poles`) must be stable.
    discretisation : {"zoh", "euler"}
        ``"zoh"``: the observer of the exactly sampled plant with poles
        :math:`e^{p_k\Delta}`; ``"euler"``: the thesis's recursion (module
        docstring).

    Notes
    -----
    One update is :math:`\hat x(i) = \Phi\hat x(i-1) + \gamma_u u(i-1) +
    \gamma_y y(i-1)` (:meth:`coefficients`); the estimate of sample *i* uses
    positions up to *i − 1* and the torque :math:`u(i-1)`, as the thesis's
    recursion does. The position estimate ``state.q_hat`` is part of the
    state. Coefficients are computed once per period and kept for the last
    64 periods; a new period costs about a millisecond (mostly
    ``cont2discrete``), which a log with jittered timestamps pays per row.
    """

    legacy_dt_position = 2

    model: object
    l: np.ndarray
    discretisation: str = "zoh"
    position_offset: float = 0.0
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def derive(self) -> None:
        """Check the model is the servo, ``l`` two numbers, the rule known and the poles stable."""
        plant_matrices(self.model)
        object.__setattr__(self, "l", finite_array(self.l, "l", shape=(2,)))
        choice(self.discretisation, "discretisation", DISCRETISATIONS)
        _check_stable(self._poles, f"l = {self.l.tolist()}")

    @cached_property
    def _poles(self) -> np.ndarray:
        return full_order_poles(self.model, self.l)

    @classmethod
    def from_poles(cls, model, poles, discretisation: str = "zoh", **legacy) -> "LinearFullOrderObserver":
        """The observer whose continuous error poles are ``poles`` (1/s)."""
        return cls(model, full_order_gains(model, poles), discretisation, **legacy)

    @property
    def poles(self) -> np.ndarray:
        """Continuous error poles, eigenvalues of :math:`A - lc` (1/s)."""
        return self._poles.copy()

    def coefficients(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""``(Phi, gamma_u, gamma_y)`` of one update at period ``dt``; shapes ``(2, 2)``, ``(2,)``, ``(2,)``.

        ``"zoh"``: :math:`\Phi = A_d - l_d c`, :math:`\gamma_u = b_d`,
        :math:`\gamma_y = l_d`, :math:`l_d` placing :math:`\mathrm{eig}\,\Phi`
        at :math:`e^{p_k\Delta}`. ``"euler"``: :math:`\Phi = I + \Delta(A - lc)`,
        :math:`\gamma_u = \Delta b`, :math:`\gamma_y = \Delta l`.
        """
        dt = float(dt)
        hit = self._cache.get(dt)
        if hit is not None:
            return hit
        A, B, c = plant_matrices(self.model)
        if self.discretisation == "zoh":
            Ad, Bd = sampled_plant(self.model, dt)
            l_d = _observer_gain(Ad, c, np.exp(self._poles * dt))
            coef = (Ad - np.outer(l_d, c), Bd[:, 0].copy(), l_d)
        else:
            coef = (np.eye(2) + dt * (A - np.outer(self.l, c)), dt * B[:, 0], dt * self.l)
        if len(self._cache) >= _CACHE_SIZE:
            self._cache.clear()
        self._cache[dt] = coef
        return coef

    def error_matrix(self, dt: float) -> np.ndarray:
        r"""The update's state matrix :math:`\Phi`; for ``"zoh"`` the sampled error dynamics :math:`\tilde x(i) = \Phi\tilde x(i-1)`."""
        return self.coefficients(dt)[0].copy()

    def discrete_poles(self, dt: float) -> np.ndarray:
        r"""Eigenvalues of :math:`\Phi`: :math:`e^{p_k\Delta}` (``"zoh"``) or :math:`1 + p_k\Delta` (``"euler"``)."""
        return _sorted(np.linalg.eigvals(self.coefficients(dt)[0]))

    def init(self, q0, v0=None) -> LinearFullOrderState:
        """State at the first sample: position estimate ``q0 - position_offset``, velocity ``v0`` (default 0)."""
        q0 = np.asarray(q0, dtype=float)
        return LinearFullOrderState(q0 - self.position_offset, initial_velocity(q0, v0), q0.copy())

    def check_dt(self, dt: float) -> None:
        """Reject a period at which the Euler recursion is unstable (a pole :math:`|1 + p\\Delta| \\ge 1`)."""
        if self.discretisation == "euler":
            worst = float(np.max(np.abs(1.0 + self._poles * dt)))
            if worst >= 1.0:
                raise ValueError(
                    f"the Euler full-order observer is unstable at dt = {dt:g} (|1 + p dt| = {worst:.3g} >= 1); "
                    "use discretisation='zoh' or a smaller dt"
                )

    def step(self, state: LinearFullOrderState, q, tau_prev, dt: float, f_ext=None):
        """One update; returns ``(new_state, Estimate(v_hat))`` with ``v_hat`` the velocity estimate (rad/s)."""
        self.check_dt(dt)
        Phi, gamma_u, gamma_y = self.coefficients(dt)
        (p00, p01), (p10, p11) = Phi.tolist()
        gu0, gu1 = gamma_u.tolist()
        gy0, gy1 = gamma_y.tolist()
        q_hat, v_hat, y, u = state.q_hat, state.v_hat, state.q_prev, tau_prev
        q_new = p00 * q_hat + p01 * v_hat + gu0 * u + gy0 * y
        v_new = p10 * q_hat + p11 * v_hat + gu1 * u + gy1 * y
        return LinearFullOrderState(q_new, v_new, np.array(q, dtype=float)), Estimate(v_new)


class _LinearFullOrderStream(StreamingEstimator):
    """The streaming full-order observer (1.3) of the servo (:meth:`LinearFullOrderObserver.stream`), with its position estimate."""

    def reset(self, q0, v0=None, *, q_hat0=None) -> np.ndarray:
        """Start from the measured ``q0``, velocity guess ``v0`` and position estimate ``q_hat0`` (default ``q0``)."""
        v_hat = super().reset(q0, v0)
        if q_hat0 is not None:
            q_hat0 = finite_array(q_hat0, "q_hat0", shape=(1,))
            self._state = self._state._replace(q_hat=q_hat0.copy())
        return v_hat

    @property
    def position_estimate(self) -> np.ndarray:
        """The observer's position estimate q̂ (rad) after the last ``reset``/``update``."""
        if not self._ready:
            raise RuntimeError("call reset(q0) before reading the position estimate")
        return self._state.q_hat.copy()


# ----------------------------------------------------------------------------- reduced-order observer


class LinearReducedOrderState(NamedTuple):
    """State of the reduced-order observer: estimate x̂_r(i) and the position q(i) it was updated with."""

    v_hat: np.ndarray
    q_prev: np.ndarray


@estimator
class LinearReducedOrderObserver(ModelBasedEstimator):
    r"""The discrete reduced-order observer (1.9) of the servo (batched states); :meth:`stream` for a loop.

    >>> from rovo.models import load
    >>> from rovo.observers import LinearReducedOrderObserver
    >>> stream = LinearReducedOrderObserver.from_pole(load("servo"), -20.0).stream(dt=0.004)
    >>> _ = stream.reset([0.0])
    >>> v_hat = stream.update([0.002], [1.0])

    Parameters
    ----------
    model
        The servo (:class:`~rovo.models.LinearServo`).
    l_r : float
        Continuous gain (1/s); the pole :math:`-(b/m + l_r)` must be negative.
    discretisation : {"zoh", "euler"}
        ``"zoh"``: exact, error :math:`\tilde x_r(i) = e^{p\Delta}\tilde x_r(i-1)`
        on the sampled plant; ``"euler"``: the thesis's recursion of (1.8)
        (module docstring).

    Notes
    -----
    One update is :math:`\hat x_r(i) = \alpha\hat x_r(i-1) + \beta_q[y(i) - y(i-1)]
    + \beta_n y(i-1) + \beta_u u(i-1)` (:meth:`coefficients`), computed once
    per period and kept for the last 64 periods (a new period costs about
    half a millisecond, mostly ``cont2discrete``).
    """

    legacy_dt_position = 2

    model: object
    l_r: float
    discretisation: str = "zoh"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def derive(self) -> None:
        """Check the model is the servo, ``l_r`` one number, the rule known and the pole stable."""
        plant_matrices(self.model)
        object.__setattr__(self, "l_r", _scalar(self.l_r, "l_r"))
        choice(self.discretisation, "discretisation", DISCRETISATIONS)
        _check_stable([self.pole], f"l_r = {self.l_r}")

    @classmethod
    def from_pole(cls, model, pole, discretisation: str = "zoh", **legacy) -> "LinearReducedOrderObserver":
        """The observer whose continuous error pole is ``pole`` (1/s)."""
        return cls(model, reduced_order_gain(model, pole), discretisation, **legacy)

    @property
    def pole(self) -> float:
        """Continuous error pole :math:`A_r - l_r c_r = -(b/m + l_r)` (1/s)."""
        return reduced_order_pole(self.model, self.l_r)

    def coefficients(self, dt: float) -> tuple[float, float, float, float]:
        r"""``(alpha, beta_q, beta_n, beta_u)`` of one update at period ``dt``.

        ``"zoh"``, from the partition of :math:`(A_d, b_d)`:
        :math:`l_d = (A_r - e^{p\Delta})/c_r`, :math:`\alpha = A_r - l_d c_r
        = e^{p\Delta}`, :math:`\beta_q = l_d`, :math:`\beta_n = b_r + l_d(1 - a_{nn})`,
        :math:`\beta_u = g_r - l_d g_n`. ``"euler"``, from the continuous
        partition: :math:`\alpha = 1 + \Delta(A_r - l_r c_r)`,
        :math:`\beta_q = l_r`, :math:`\beta_n = \Delta(b_r - l_r a_{nn})`,
        :math:`\beta_u = \Delta(g_r - l_r g_n)`.
        """
        dt = float(dt)
        hit = self._cache.get(dt)
        if hit is not None:
            return hit
        if self.discretisation == "zoh":
            d = partition(*sampled_plant(self.model, dt))
            l_d = (d.A_r - np.exp(self.pole * dt)) / d.c_r
            coef = (d.A_r - l_d * d.c_r, l_d, d.b_r + l_d * (1.0 - d.a_nn), d.g_r - l_d * d.g_n)
        else:
            A, B, _ = plant_matrices(self.model)
            p, l_r = partition(A, B), self.l_r
            coef = (1.0 + dt * (p.A_r - l_r * p.c_r), l_r, dt * (p.b_r - l_r * p.a_nn), dt * (p.g_r - l_r * p.g_n))
        coef = tuple(float(x) for x in coef)
        if len(self._cache) >= _CACHE_SIZE:
            self._cache.clear()
        self._cache[dt] = coef
        return coef

    def error_matrix(self, dt: float) -> np.ndarray:
        r"""``[[alpha]]``; for ``"zoh"`` the sampled error dynamics :math:`\tilde x_r(i) = \alpha\tilde x_r(i-1)`."""
        return np.array([[self.coefficients(dt)[0]]])

    def discrete_pole(self, dt: float) -> float:
        r""":math:`\alpha`: :math:`e^{p\Delta}` (``"zoh"``) or :math:`1 + p\Delta` (``"euler"``)."""
        return self.coefficients(dt)[0]

    def init(self, q0, v0=None) -> LinearReducedOrderState:
        """State at the first sample: position ``q0``, estimate ``v0`` (default 0)."""
        return LinearReducedOrderState(initial_velocity(q0, v0), np.array(q0, dtype=float))

    def check_dt(self, dt: float) -> None:
        """Reject a period at which the Euler recursion is unstable (:math:`|1 + p\\Delta| \\ge 1`)."""
        if self.discretisation == "euler" and abs(1.0 + self.pole * dt) >= 1.0:
            raise ValueError(
                f"the Euler reduced-order observer is unstable at dt = {dt:g} (|1 + p dt| = {abs(1.0 + self.pole * dt):.3g} >= 1); "
                "use discretisation='zoh' or a smaller dt"
            )

    def step(self, state: LinearReducedOrderState, q, tau_prev, dt: float, f_ext=None):
        """One update; returns ``(new_state, Estimate(v_hat))`` (rad/s)."""
        self.check_dt(dt)
        alpha, beta_q, beta_n, beta_u = self.coefficients(dt)
        q = np.array(q, dtype=float)
        v_hat = alpha * state.v_hat + beta_q * (q - state.q_prev) + beta_n * state.q_prev + beta_u * tau_prev
        return LinearReducedOrderState(v_hat, q), Estimate(v_hat)


LinearFullOrderObserver.streaming = _LinearFullOrderStream


__all__ = [
    "DISCRETISATIONS",
    "LinearFullOrderObserver",
    "LinearFullOrderState",
    "LinearReducedOrderObserver",
    "LinearReducedOrderState",
    "Partition",
    "full_order_error_matrix",
    "full_order_gains",
    "full_order_poles",
    "partition",
    "plant_matrices",
    "reduced_order_error_matrix",
    "reduced_order_gain",
    "reduced_order_pole",
    "sampled_plant",
]
