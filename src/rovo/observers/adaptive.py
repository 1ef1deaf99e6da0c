r"""The adaptive reduced-order observer of thesis chapter 4, and the Slotine–Li baseline.

**Adaptive observer** (4.2), (4.3): the observer (3.2) with the model's
unknown parameters :math:`a` replaced by estimates,

.. math::

    \dot{\hat x} = \hat\psi + K(\dot q - \hat x), \quad
    \hat\psi = \hat H^{-1}(q)[\tau - \hat C(q, \hat x)\hat x - \hat F\hat x - \hat g(q)],
    \quad \dot{\hat a} = -\Gamma\,Y^T(q, \hat x, \hat\psi)\,\tilde x ,

:math:`\tilde x = \dot q - \hat x`. The unmeasured :math:`\dot q` enters only
through :math:`dq`, so one sample gives (4.9), (4.10)

.. math::

    \hat x(i) = (I - \Delta K)\hat x(i-1) + \Delta\hat\psi(i-1) + K[q(i) - q(i-1)], \\
    \hat a(i) = \hat a(i-1) + \Gamma\,Y^T(i-1)\,[\Delta\hat x(i-1) - q(i) + q(i-1)].

**Adaptive observer-controller** (4.12): with a desired trajectory the law
gains the controller's term, :math:`\dot{\hat a} = -\Gamma[Y_{ctr}^T s +
Y_{obs}^T\tilde x]`, :math:`s = \dot q - x_r`, :math:`x_r = \dot q_d -
\tilde q`, :math:`Y_{ctr} = Y(q, \hat x, x_r, \dot{\hat x}_r)`,
:math:`\dot{\hat x}_r = \ddot q_d - (\hat x - \dot q_d)`. Integrated over one
period with :math:`\dot q\,dt = dq`:

.. math::

    \hat a(i) = \hat a(i-1) - \Gamma[Y_{ctr} + Y_{obs}]^T[q(i) - q(i-1)]
                - \Delta\Gamma[Y_{ctr}^T(\tilde q - \dot q_d) - Y_{obs}^T\hat x] ,

all evaluated at :math:`i-1`. The thesis prints :math:`+Y_{obs}^T\hat x`
inside the last bracket; (4.10) and the integral of (4.12) give the minus
sign used here (the printed sign makes :math:`\hat a` integrate
:math:`2Y_{obs}^T\dot q` and drift even without noise).

**Laws.** ``law="euler"`` is the discrete law above, every factor at
:math:`i-1` (the thesis's). It is biased under position noise: the
increment :math:`q(i) - q(i-1)` carries :math:`-n(i-1)`, and the regressor
it multiplies is evaluated at :math:`q(i-1)`, :math:`\hat x(i-1)` (which holds
:math:`+K n(i-1)`) and :math:`\hat\psi(i-1)` (through :math:`\tau(i-1)`,
computed from :math:`q(i-1)`), so the product has a non-zero mean of order
:math:`\sigma^2` per sample — the difference between an Itô and a
Stratonovich reading of :math:`\int Y^T dq`. ``law="decorrelated"``
(recommended) evaluates the regressor one sample earlier, at quantities
known at :math:`i-2`, which are independent of :math:`n(i-1)` and
:math:`n(i)`; since both the increment and the drift term then multiply a
regressor that is uncorrelated with their noise, the update is unbiased to
first order, at the price of a one-sample lag in a slowly varying factor.
See :mod:`rovo.studies.thesis.adaptive_noise` for the study.

**Projection** (Remark 2 of 4.2.1): ``bounds=(lo, hi)`` clips the estimate
to a box after every update, and an update that would make :math:`\hat H(q)`
not positive definite is rejected (the previous estimate is kept).

**Slotine–Li** (baseline of 4.4.5): velocity from the filtered difference
(3.11), :math:`\dot{\hat a} = -\Gamma Y_{ctr}^T\hat s`, :math:`\hat s = \dot q_f
- x_r`; the control law uses the filtered position :math:`q_f` (the variant
whose numbers match Table 4.1) or the raw measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, NamedTuple

import numpy as np

from rovo._util.checks import finite_array, positive_gain
from rovo.models.base import ArmModel
from rovo.observers.reference import Reference
from rovo.observers.base import ModelBasedEstimator, Option, Parameter, estimator
from rovo.observers.filtered_difference import first_order_filter
from rovo.observers.reduced_order import (
    DISCRETISATION,
    GAIN_K,
    ObserverRules,
    initial_velocity,
    observer_update,
    semi_implicit_coefficients,
    semi_implicit_damping,
    semi_implicit_point,
    update_coefficients,
)
from rovo.observers.streaming import StreamingEstimator, check_finite_estimate, overflow_error

LAWS = ("euler", "decorrelated", "euler-printed-sign")


class AdaptiveEstimate(NamedTuple):
    """What an adaptive estimator hands the controller at one sample.

    ``v_hat`` velocity estimate (rad/s), ``a_hat`` unknown-parameter
    estimate, ``q_ctrl`` the position the control law is to use (the
    measurement, or the filtered position of the Slotine–Li thesis variant).
    """

    v_hat: np.ndarray
    a_hat: np.ndarray
    q_ctrl: np.ndarray


class AdaptiveState(NamedTuple):
    """Observer state at sample i; ``y_obs``, ``y_ctr`` are the last regressors (for the decorrelated law)."""

    x_hat: np.ndarray
    q_prev: np.ndarray
    a_hat: np.ndarray
    t_prev: np.ndarray
    y_obs: np.ndarray
    y_ctr: np.ndarray


def _tvec(Y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched ``Y^T x`` for ``Y`` of shape ``(..., n, p)`` and ``x`` of ``(..., n)``."""
    return np.einsum("...ij,...i->...j", Y, x)


def tracking_reference(q: np.ndarray, v_hat: np.ndarray, ref: Reference):
    r"""Error and reference signals of (4.11) with :math:`\Lambda = I`.

    Returns ``(q_err, x_r, xdot_r)``: :math:`\tilde q = q - q_d`,
    :math:`x_r = \dot q_d - \tilde q`, :math:`\dot{\hat x}_r = \ddot q_d - (\hat x - \dot q_d)`.
    """
    q_err = q - ref.q
    return q_err, ref.v - q_err, ref.a - (v_hat - ref.v)


@dataclass(frozen=True)
class ParameterAdaptation:
    """The parameter part shared by the adaptive estimators: gains, box and the Ĥ ≻ 0 guard.

    Parameters
    ----------
    model : ArmModel
        A model with a linear parameterisation (``parameterisation``,
        ``with_theta``, ``split_regressor``); its ``unknown`` parameters are
        estimated.
    gamma : array_like
        Adaptation gains Γ (diagonal), one per unknown parameter.
    bounds : (array_like, array_like), optional
        Box ``lo <= a_hat <= hi`` enforced after every update.
    """

    model: ArmModel
    gamma: np.ndarray
    bounds: tuple | None = None

    def __post_init__(self):
        p_u = len(self.model.unknown)
        if p_u == 0:
            raise ValueError(f"model {self.model.name!r} has no unknown parameters to adapt: the adaptive observer "
                             "estimates a model's unknown parameters (puma560-2dof-payload's payload mass, the "
                             "two-link arm's masses, a URDF arm's payload)")
        object.__setattr__(self, "gamma", positive_gain(self.gamma, "gamma", p_u))
        if self.bounds is not None:
            lo, hi = (np.broadcast_to(finite_array(b, "bounds"), (p_u,)) for b in self.bounds)
            if np.any(lo >= hi):
                raise ValueError(f"bounds must have lo < hi, got {self.bounds}")
            object.__setattr__(self, "bounds", (lo, hi))

    def estimated_model(self, a_hat):
        """The model with its unknown parameters set to ``a_hat`` (batched)."""
        return self.model.with_theta(self.model.parameterisation.with_unknown(a_hat))

    def unknown_regressor(self, q, x, a, xi=None):
        """Columns of the regressor (2.14b) that multiply the unknown parameters."""
        return self.model.split_regressor(q, x, a, xi)[1]

    def project(self, a_old, a_new, q):
        """Box projection, then keep ``a_old`` wherever ``Ĥ(q)`` would not be positive definite.

        A non-finite ``a_new`` (the regressor overflowed on a diverging
        estimate) gives a non-finite ``Ĥ``, which counts as not positive
        definite.
        """
        if self.bounds is not None:
            a_new = np.clip(a_new, *self.bounds)
        H = self.estimated_model(a_new).H(q)
        finite = np.isfinite(H).all(axis=(-2, -1))
        H = np.where(finite[..., None, None], H, np.eye(H.shape[-1]))  # eigvalsh refuses NaN
        pd = finite & (np.linalg.eigvalsh(H)[..., 0] > 0)
        return np.where(pd[..., None], a_new, a_old)


@estimator
class AdaptiveObserver(ObserverRules, ModelBasedEstimator):
    r"""The adaptive observer (4.9)–(4.10), or the observer-controller law (4.12), batched; :meth:`stream` gives its fast form.

    >>> import rovo
    >>> model = rovo.models.load("puma560-2dof-payload")
    >>> obs = rovo.AdaptiveObserver(model, K=[30, 20], gamma=5.0).stream(dt=0.004)
    >>> obs.reset([1.5, 0.0])
    array([0., 0.])

    Parameters
    ----------
    model : ArmModel
        Model with a linear parameterisation (``parameterisation``,
        ``with_theta``, ``split_regressor``); its ``unknown`` parameters are
        estimated.
    K : array_like
        Observer gains (1/s).
    gamma : float or array_like
        Adaptation gains Γ, one or one per unknown parameter.
    a0 : array_like
        Initial parameter estimate (default 0).
    discretisation : {"auto", "euler", "zoh", "semi-implicit"}
        Update of x̂: the thesis's (4.9) or the ZOH, semi-implicit (stiff
        arms) or automatic forms of :mod:`rovo.observers.reduced_order`.
    law : {"euler", "decorrelated", "euler-printed-sign"}
        Parameter update (module docstring): ``"decorrelated"`` (default,
        unbiased under position noise) or ``"euler"`` (the thesis's (4.10)).
        ``"euler-printed-sign"`` is the observer-controller law with the
        printed sign of the Y_obsᵀx̂ term, kept to show its drift.
    bounds : (lo, hi), optional
        Box for the parameter estimate.
    reference : callable, optional
        The desired trajectory ``reference(t) -> Reference``; when given,
        the law is the observer-controller's (4.12), else the observer's (4.3).
    """

    allow_stiff: ClassVar[bool] = False
    parameter_estimate: ClassVar[str] = "a_hat"

    parameters = (GAIN_K, Parameter("gamma", "", "adaptation gain, one or one per unknown parameter",
                                    low=1e-3, high=1e3, per_joint=False),
                  Parameter("a0", "", "initial estimate of the model's unknown parameters, one or one per unknown "
                            "parameter (in the model's units)", default=0.0, low=-1e3, high=1e3, per_joint=False,
                            log_scale=False, tuned=False, domain="real"))
    options = (DISCRETISATION, Option("law", LAWS, "decorrelated", "parameter update law"))

    model: ArmModel
    bounds: tuple | None = None
    reference: object = None

    def derive(self) -> None:
        """The parameter adaptation (Γ, box); the printed-sign law only with a reference."""
        if self.law == "euler-printed-sign" and self.reference is None:
            raise ValueError("law 'euler-printed-sign' is the observer-controller law: give a reference")
        _ = self.adaptation  # built now: a model without unknown parameters, or a bad box, is refused here

    @cached_property
    def adaptation(self) -> ParameterAdaptation:
        """Model, Γ and projection."""
        return ParameterAdaptation(self.model, self.gamma, self.bounds)

    @cached_property
    def _rate(self) -> float:
        return self.model.damping_rate

    @classmethod
    def create(cls, model, n_dof, **params):
        """The adaptive observer (4.9)–(4.10) without a reference, from the registry's keywords."""
        return cls(model, **params)

    def init(self, q0, v0=None) -> AdaptiveState:
        q0 = np.asarray(q0, dtype=float)
        x0 = initial_velocity(q0, v0)
        p_u = len(self.model.unknown)
        a0 = np.broadcast_to(self.a0, q0.shape[:-1] + (p_u,)).copy()
        empty = np.full(q0.shape + (p_u,), np.nan)  # no regressor before the first sample
        return AdaptiveState(x0, q0.copy(), a0, np.zeros(q0.shape[:-1]), empty, empty.copy())

    def initial_estimate(self, state: AdaptiveState, v0) -> AdaptiveEstimate:
        return AdaptiveEstimate(state.x_hat, state.a_hat, state.q_prev)

    def state_problem(self, state: AdaptiveState) -> str | None:
        """The state must be finite but for the regressors, NaN until the first sample (:meth:`init`)."""
        for name in ("x_hat", "q_prev", "a_hat", "t_prev"):
            if not np.all(np.isfinite(getattr(state, name))):
                return f"not finite ({name})"
        return None

    def step(self, state: AdaptiveState, q, tau_prev, dt: float, f_ext=None):
        """One sample: returns ``(new_state, AdaptiveEstimate)``."""
        self.check_dt(dt)
        ad = self.adaptation
        q = np.asarray(q, dtype=float)
        q1, x1, a1 = state.q_prev, state.x_hat, state.a_hat
        estimated = ad.estimated_model(a1)
        psi = estimated.fdyn(q1, x1, tau_prev)
        dq = q - q1
        rule = self.resolved(dt)
        x_hat = observer_update(estimated, self.K, rule, q1, x1, tau_prev, q, dt)

        y_obs = ad.unknown_regressor(q1, x1, psi)
        if self.reference is not None:
            ref = self.reference(state.t_prev)
            q_err, x_r, xdot_r = tracking_reference(q1, x1, ref)
            y_ctr = ad.unknown_regressor(q1, x1, xdot_r, x_r)
            ctr_drift = q_err - ref.v
        else:
            y_ctr, ctr_drift = np.zeros_like(y_obs), np.zeros_like(q1)
        if self.law == "decorrelated" and not np.isnan(state.y_obs).any():
            # regressors of the previous sample: independent of the noise in dq
            ya_obs, ya_ctr = state.y_obs, state.y_ctr
        else:
            ya_obs, ya_ctr = y_obs, y_ctr
        obs_sign = -1.0 if self.law == "euler-printed-sign" else 1.0
        drive = _tvec(ya_obs, obs_sign * dt * x1 - dq) - _tvec(ya_ctr, dq + dt * ctr_drift)
        a_hat = ad.project(a1, a1 + ad.gamma * drive, q)
        new = AdaptiveState(x_hat, q.copy(), a_hat, state.t_prev + dt, y_obs, y_ctr)
        return new, AdaptiveEstimate(x_hat, a_hat, q)


class _AdaptiveStream(StreamingEstimator):
    r"""The streaming adaptive observer (:meth:`AdaptiveObserver.stream`): ``update(q, tau_prev)`` returns v̂; ``a_hat`` holds â.

    On a model with a one-sample form
    (:attr:`~rovo.models.base.ArmModel.unknown_point_form`: the planar
    two-joint family and URDF arms) ``update`` runs (4.9), (4.10) and the
    projection on plain floats, and the model's coefficients of â are
    computed once per accepted estimate: the projection's test
    :math:`\hat H(q(i)) \succ 0` and the next sample's :math:`\hat\psi` use
    the same; where the rule is ``"semi-implicit"`` (a stiff arm), the
    friction is taken at the new estimate through the estimated model's
    damped solve (:func:`~rovo.observers.reduced_order.semi_implicit_point`).
    It agrees with the batched :class:`AdaptiveObserver` to rounding
    (``benchmarks/bench_streaming.py`` measures it against the
    reduced-order observer). Other models take the generic path.
    """

    def __init__(self, estimator: AdaptiveObserver, dt: float):
        if estimator.reference is not None:
            raise ValueError("the streaming adaptive observer has no reference: the observer-controller law (4.12) "
                             "runs in the closed loop (rovo.control), which holds the reference")
        super().__init__(estimator, dt)
        self._point = estimator.model.unknown_point_form
        ad = estimator.adaptation
        p_u = ad.gamma.size
        lo, hi = ([-math.inf] * p_u, [math.inf] * p_u) if ad.bounds is None else (b.tolist() for b in ad.bounds)
        self._law = list(zip(ad.gamma.tolist(), lo, hi))  # (Γ, lo, hi) per parameter; no box is ±inf
        self._decorrelated = estimator.law == "decorrelated"
        self._coef_dt = None
        self._fast = None  # (x̂, q, â, coefficients of â, t, Y_obs or None) while the one-sample path runs

    def _coefficients(self, dt: float):
        if self._coef_dt is None or abs(dt - self._coef_dt) > 1e-9 * dt:
            self.estimator.check_dt(dt)
            self._rule = self.estimator.resolved(dt)
            K = self.estimator.K
            self._coef = (semi_implicit_coefficients(K, dt) if self._rule == "semi-implicit"
                          else list(zip(*(c.tolist() for c in update_coefficients(K, dt, self._rule)))))
            self._coef_dt = dt
        return self._coef

    def _fast_state(self) -> AdaptiveState:
        """The one-sample path's floats as the functional state (no regressor yet: NaN, as :meth:`AdaptiveObserver.init`)."""
        x, q, a, _, t, y = self._fast
        if y is None:
            y_obs = np.full((len(q), len(a)), np.nan)
            y_ctr = y_obs.copy()
        else:
            y_obs = np.array(y, dtype=float)
            y_ctr = np.zeros_like(y_obs)
        return AdaptiveState(np.array(x), np.array(q), np.array(a), np.array(t), y_obs, y_ctr)

    @property
    def state(self) -> AdaptiveState | None:
        return self._state if self._fast is None else self._fast_state()

    @property
    def a_hat(self) -> np.ndarray | None:
        """The current estimate of the unknown parameters (``model.unknown``)."""
        if self._fast is not None:
            return np.array(self._fast[2])
        return None if self._state is None else self._state.a_hat.copy()

    @property
    def estimate(self) -> AdaptiveEstimate | None:
        if self._fast is not None:
            x, q, a = self._fast[:3]
            return AdaptiveEstimate(np.array(x), np.array(a), np.array(q))
        state = self._state
        return None if state is None else AdaptiveEstimate(state.x_hat, state.a_hat, state.q_prev)

    def reset(self, q0, v0=None) -> np.ndarray:
        """Start from ``q0``, ``v0``; ``ValueError`` if the initial estimate ``a0`` leaves :math:`\\hat H(q_0)` singular."""
        self._fast = None
        v_hat = super().reset(q0, v0)
        model, a0 = self.estimator.model, self._state.a_hat
        if not np.linalg.eigvalsh(self.estimator.adaptation.estimated_model(a0).H(self._state.q_prev))[0] > 0:
            self._ready = False
            values = dict(zip(model.param_names, np.asarray(model.theta, dtype=float).tolist()))
            nominal = ", ".join(f"{name}={values[name]:.4g}" for name in model.unknown)
            raise ValueError(f"a0 = {a0.tolist()} leaves the estimated mass matrix of {model.name!r} singular at q0, "
                             "so the observer cannot start: give an initial estimate of its unknown parameters "
                             f"{', '.join(model.unknown)} (a0; the model's values are {nominal})")
        return v_hat

    def update(self, q, tau_prev=None, f_ext=None, *, dt: float | None = None) -> np.ndarray:
        """One sample of (4.9)–(4.10); on plain floats where the model has a one-sample form (class notes)."""
        if self._point is None:
            return super().update(q, tau_prev, f_ext, dt=dt)
        q, tau_prev, dt = self._check_update(q, tau_prev, dt, f_ext)
        coef = self._coefficients(dt)
        if self._fast is None:
            st = self._state
            a = st.a_hat.tolist()
            y = None if np.isnan(st.y_obs).any() else st.y_obs.tolist()
            self._fast = (st.x_hat.tolist(), st.q_prev.tolist(), a, self._point.coefficients(a), float(st.t_prev), y)
        try:
            x_hat = self._point_step(q, tau_prev, dt, coef)
        except (OverflowError, ZeroDivisionError) as exc:
            raise overflow_error(exc, self._count) from exc
        return np.array(x_hat)

    def _point_step(self, q, tau, dt, coef) -> list[float]:
        r"""(4.9), (4.10) and the projection on floats, as :meth:`AdaptiveObserver.step` without a reference; commits the new state.

        With :math:`w = \Delta\hat x(i-1) - [q(i) - q(i-1)]`,
        :math:`\hat a(i) = \hat a(i-1) + \Gamma Y^T w`, :math:`Y` the regressor at
        :math:`i-1` (``"euler"``) or :math:`i-2` (``"decorrelated"``), boxed,
        and kept only if :math:`\hat H(q(i)) \succ 0`.
        """
        point = self._point
        x1, q1, a1, c1, t_prev, y_prev = self._fast
        psi, y_obs = point.psi_and_regressor(c1, q1, x1, tau)
        if self._rule == "semi-implicit":  # the friction at the new estimate, with the estimated model's solve
            e = semi_implicit_damping(coef, point.friction_slope(c1, x1))
            x_hat = semi_implicit_point(coef, x1, q1, q, tau, dt, e, lambda q, x, t, e: point.damped_psi(c1, q, x, t, e))
        else:
            x_hat = [a * x + b_psi * p + b_q * (qi - qj) for (a, b_psi, b_q), x, p, qi, qj in zip(coef, x1, psi, q, q1)]
        check_finite_estimate(x_hat, self._count)
        ya = y_prev if self._decorrelated and y_prev is not None else y_obs
        drive = point.regressor_product(ya, [dt * x - (qi - qj) for x, qi, qj in zip(x1, q, q1)])
        # a + Γ Yᵀw clipped to the box as np.clip does (NaN stays NaN)
        a_new = [hi if (v := a + g * r) > hi else lo if v < lo else v for a, r, (g, lo, hi) in zip(a1, drive, self._law)]
        c = point.coefficients(a_new)
        if not point.inertia_positive(c, q):
            a_new, c = a1, c1
        self._fast = (x_hat, q, a_new, c, t_prev + dt, y_obs)
        return x_hat


class SlotineLiState(NamedTuple):
    """Filter state of (3.11c) and the parameter estimate."""

    q_f: np.ndarray
    q_prev: np.ndarray
    a_hat: np.ndarray
    t: np.ndarray


@estimator
class SlotineLiAdaptation(ModelBasedEstimator):
    r"""Slotine–Li's adaptation with a filtered-difference velocity (baseline of 4.4.5).

    At sample *i*: :math:`q_f, \dot q_f` from (3.11c), then
    :math:`\hat a(i) = \hat a(i-1) - \Delta\Gamma\,Y_{ctr}^T\hat s` with
    :math:`Y_{ctr}`, :math:`\hat s = \dot q_f - x_r` evaluated at sample *i*
    from the position the law uses (``filtered_position``: :math:`q_f`, the
    thesis's variant; else the measurement).
    """

    accepts_v0: ClassVar[bool] = False  # the velocity is the filter's difference from the first sample on
    parameter_estimate: ClassVar[str] = "a_hat"

    parameters = (Parameter("K_f", "1/s", "position-filter gain per joint", low=0.5, high=1000.0),
                  Parameter("gamma", "", "adaptation gain", low=1e-3, high=1e3, per_joint=False))

    adaptation: ParameterAdaptation
    reference: object = None
    filtered_position: bool = True
    a0: np.ndarray | None = None

    def derive(self) -> None:
        """The law tracks a reference: one must be given."""
        if self.reference is None:
            raise ValueError("Slotine-Li's adaptation is a tracking law: give a reference")

    @property
    def model(self) -> ArmModel:
        return self.adaptation.model

    @property
    def gamma(self) -> np.ndarray:
        """The adaptation gains Γ (of :attr:`adaptation`)."""
        return self.adaptation.gamma

    def explicit_gains(self) -> dict[str, np.ndarray]:
        """``K_f``: the filter (3.11c) is Euler's rule."""
        return {"K_f": self.K_f}

    def init(self, q0, v0=None) -> SlotineLiState:
        q0 = np.asarray(q0, dtype=float)
        p_u = len(self.model.unknown)
        a0 = np.zeros(p_u) if self.a0 is None else finite_array(self.a0, "a0", last_dim=p_u)
        return SlotineLiState(q0.copy(), q0.copy(), np.broadcast_to(a0, q0.shape[:-1] + (p_u,)).copy(), np.zeros(q0.shape[:-1]))

    def initial_estimate(self, state: SlotineLiState, v0) -> AdaptiveEstimate:
        q_ctrl = state.q_f if self.filtered_position else state.q_prev
        return AdaptiveEstimate(np.zeros_like(state.q_f), state.a_hat, q_ctrl)

    def step(self, state: SlotineLiState, q, tau_prev, dt: float, f_ext=None):
        self.check_dt(dt)
        ad = self.adaptation
        q = np.asarray(q, dtype=float)
        q_f = first_order_filter(state.q_f, state.q_prev, self.K_f, dt)
        v_f = (q_f - state.q_f) / dt
        t = state.t + dt
        q_ctrl = q_f if self.filtered_position else q
        q_err, x_r, xdot_r = tracking_reference(q_ctrl, v_f, self.reference(t))
        y_ctr = ad.unknown_regressor(q_ctrl, v_f, xdot_r, x_r)
        a_hat = ad.project(state.a_hat, state.a_hat - dt * ad.gamma * _tvec(y_ctr, v_f - x_r), q_ctrl)
        return SlotineLiState(q_f, q, a_hat, t), AdaptiveEstimate(v_f, a_hat, q_ctrl)


AdaptiveObserver.streaming = _AdaptiveStream
