r"""Closed-loop simulation of a sampled controller on a continuous arm (SPEC 0).

At sample *i* (:math:`t = i\Delta`) the sensor returns :math:`q_n(i)`, the
estimator turns it (with the torque :math:`\tau(i-1)` held since the last
sample) into :math:`\hat v(i)`, the controller computes :math:`\tau(i)`,
optionally saturated at the model's limits, and the plant integrates the arm
over :math:`[i\Delta, (i+1)\Delta)` with :math:`\tau(i)` held (zero-order
hold). A batch of seeds — or of gain sets, with gains shaped ``(B, n)`` — runs
as one vectorised simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rovo._util.checks import finite_array, positive_scalar
from rovo.models.base import ArmModel
from rovo.sim.rk4_plant import RK4Plant
from rovo.logs.sensor import PositionSensor
from rovo.control.base import Controller


@dataclass
class Trace:
    """Result of :func:`simulate`; arrays are batch x time x joint, ``(B, N, n)``.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s).
    q, v : ndarray
        True position (rad) and velocity (rad/s) of the plant at each sample.
    q_meas : ndarray
        Measured position (rad).
    v_hat : ndarray
        Velocity estimate used by the controller (rad/s).
    tau : ndarray
        Torque applied from each sample to the next (N m).
    q_ref, v_ref, a_ref : ndarray, shape (N, n)
        The true desired trajectory at each sample (not the held set point).
    dt : float
        Sampling period (s).
    diverged : ndarray, shape (B,)
        Runs whose loop produced a non-finite torque (``simulate(...,
        allow_divergence=True)``); their records are meaningless from then on.
    extras : dict
        Further outputs of the estimator per sample, ``(B, N, k)`` each (e.g.
        ``"a_hat"``, the parameter estimate of an adaptive estimator).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_meas: np.ndarray
    v_hat: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    a_ref: np.ndarray
    dt: float
    diverged: np.ndarray | None = None
    extras: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        if self.diverged is None:
            self.diverged = np.zeros(self.q.shape[0], dtype=bool)

    def __getitem__(self, b) -> "Trace":
        """The runs ``b`` of the batch (an int keeps a batch axis of one)."""
        b = [b] if isinstance(b, (int, np.integer)) else b
        pick = {k: getattr(self, k)[b] for k in ("q", "v", "q_meas", "v_hat", "tau")}
        extras = {k: x[b] for k, x in self.extras.items()}
        return Trace(self.t, q_ref=self.q_ref, v_ref=self.v_ref, a_ref=self.a_ref, dt=self.dt,
                     diverged=self.diverged[b], extras=extras, **pick)


def simulate(
    model: ArmModel,
    controller,
    estimator,
    trajectory,
    *,
    dt: float,
    duration: float,
    q0,
    v0=None,
    v_hat0=None,
    sensor: PositionSensor = PositionSensor(),
    seeds=(0,),
    plant=None,
    reference=None,
    saturate: bool = False,
    allow_divergence: bool = False,
    environment=None,
    substeps: int = 8,
) -> Trace:
    r"""Run the sampled closed loop for ``duration`` seconds.

    Parameters
    ----------
    model : ArmModel
        The arm; its torque limits are used when ``saturate``.
    controller : callable
        ``controller(q_n, v_hat, ref) -> tau`` (see :mod:`rovo.control`); a
        controller whose class declares ``takes_estimate = True`` is handed
        the estimator's whole :class:`~rovo.observers.base.Estimate` instead
        of ``v_hat`` (the adaptive law reads the parameter estimate).
    estimator : Estimator
        A functional estimator (:mod:`rovo.observers.base`). The fields of
        its estimate other than ``v_hat`` are recorded in ``Trace.extras``.
    trajectory : callable
        ``trajectory(t) -> Reference``: the desired motion, used for the
        trace and, unless ``reference`` is given, handed to the controller.
    dt : float
        Sampling period Δ (s).
    duration : float
        Length of the run (s); samples are ``t = 0, Δ, ..., duration``.
    q0, v0 : array_like, shape (n,) or (B, n)
        True initial position (rad) and velocity (rad/s, default 0).
    v_hat0 : array_like, optional
        The estimator's initial velocity guess (default 0).
    sensor : PositionSensor
        Noise and quantisation of the position measurement.
    seeds : sequence of int
        One noise seed per run of the batch; ``B = len(seeds)``.
    plant : object, optional
        ``plant.advance(q, v, tau, dt) -> (q, v)``; default
        :class:`RK4Plant` of ``model`` with 8 sub-steps.
    reference : callable, optional
        What the controller is handed instead of ``trajectory`` (e.g.
        :class:`~rovo.sim.trajectories.HeldSetPoints`).
    saturate : bool
        Clip the torque to ``±model.tau_max``.
    allow_divergence : bool
        If false (default), a non-finite torque raises ``FloatingPointError``.
        If true, the runs concerned are marked in ``Trace.diverged``, their
        torque is set to zero from then on, and the others go on (for
        Monte-Carlo studies where some seeds may fail).
    environment : object, optional
        A contact environment (:mod:`rovo.sim.environment`). An ideal sensor
        measures its force at every sample; the controller receives it as
        ``controller(q_n, estimate, ref, f_ext=...)`` and the estimator as
        ``step(..., f_ext=...)`` (the force of the previous sample, with the
        torque it goes with); it is recorded as ``Trace.extras["f_ext"]``.
    substeps : int
        RK4 sub-steps of the default plant per period.

    Returns
    -------
    Trace
    """
    dt, N, seeds = _run_length(dt, duration, seeds)
    n, B = model.n_dof, len(seeds)
    q, v, v_hat = _initial_state(n, B, q0, v0, v_hat0)
    plant = RK4Plant(model, substeps, environment) if plant is None else plant
    reference = trajectory if reference is None else reference

    t = np.arange(N) * dt
    desired = trajectory(t)
    handed = desired if reference is trajectory else reference(t)
    noise = sensor.draw(seeds, N, n)
    records = _Records(B, N, n)
    lim = model.tau_max
    takes_estimate = isinstance(controller, Controller) and controller.takes_estimate
    diverged = np.zeros(B, dtype=bool)
    tau = np.zeros((B, n))
    f_prev = None
    errstate = np.errstate(all="ignore") if allow_divergence else np.errstate()
    with errstate:
        for i in range(N):
            q_n = sensor.measure(q, noise[:, i])
            f_ext = None if environment is None else environment.force(model.forward_kinematics(q))
            if i == 0:
                state = estimator.init(q_n, v_hat)
                estimate = estimator.initial_estimate(state, v_hat)
            else:
                state, estimate = estimator.step(state, q_n, tau, dt, **({} if f_ext is None else {"f_ext": f_prev}))
            ref = type(handed)(*(x[i] for x in handed))
            force = {} if f_ext is None else {"f_ext": f_ext}
            tau = controller(q_n, estimate if takes_estimate else estimate.v_hat, ref, **force)
            if saturate:
                tau = np.clip(tau, -lim, lim)
            tau = _held_torque(tau, diverged, allow_divergence, t[i])
            records.record(i, estimate, f_ext, q=q, v=v, q_meas=q_n, v_hat=estimate.v_hat, tau=tau)
            f_prev = f_ext
            q, v = plant.advance(q, v, tau, dt)
    signals, extras = records.batch_major()
    return Trace(t, q_ref=desired.q, v_ref=desired.v, a_ref=desired.a, dt=dt, diverged=diverged,
                 extras=extras, **signals)


def _run_length(dt, duration, seeds) -> tuple[float, int, list[int]]:
    """The sampling period, the number of samples ``t = 0, dt, ..., duration`` and the seeds of a run, checked."""
    dt = positive_scalar(dt, "dt")
    duration = positive_scalar(duration, "duration")
    seeds = [int(s) for s in np.atleast_1d(seeds)]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    return dt, int(round(duration / dt)) + 1, seeds


def _initial_state(n: int, B: int, q0, v0, v_hat0):
    """True position and velocity (default 0) and the estimator's velocity guess (default 0), each ``(B, n)``."""
    def batch(x, name):
        return np.broadcast_to(finite_array(x, name, last_dim=n), (B, n)).copy()

    q = batch(q0, "q0")
    v = np.zeros((B, n)) if v0 is None else batch(v0, "v0")
    v_hat = np.zeros((B, n)) if v_hat0 is None else batch(v_hat0, "v_hat0")
    return q, v, v_hat


def _held_torque(tau, diverged, allow_divergence: bool, t: float) -> np.ndarray:
    """The torque to hold: runs with a non-finite torque are marked in ``diverged`` (in place) and get zero from then on.

    Without ``allow_divergence`` a non-finite torque raises ``FloatingPointError``.
    """
    bad = ~np.all(np.isfinite(tau), axis=-1)
    if bad.any():
        if not allow_divergence:
            raise FloatingPointError(f"the closed loop diverged at t = {t:.4g} s (non-finite torque)")
        diverged |= bad
    return np.where(diverged[:, None], 0.0, tau)


class _Records:
    """What :func:`simulate` records per sample: the signals of a :class:`Trace` and its ``extras``.

    Stored time-major, ``(N, B, ...)``, so that a sample's write is one
    contiguous block however large the batch; :meth:`batch_major` gives the
    ``(B, N, ...)`` arrays of a :class:`Trace`.
    """

    def __init__(self, B: int, N: int, n: int):
        self.shape = (N, B)
        self.signals = {k: np.empty((N, B, n)) for k in ("q", "v", "q_meas", "v_hat", "tau")}
        self.extras: dict[str, np.ndarray] = {}

    def record(self, i: int, estimate, f_ext, **signals) -> None:
        """Sample ``i``: the signals, the estimate's fields other than ``v_hat``, and the contact force if any."""
        for k, x in signals.items():
            self.signals[k][i] = x
        for k, x in estimate._asdict().items():
            if k != "v_hat":
                self._extra(k, i, x)
        if f_ext is not None:
            self._extra("f_ext", i, f_ext)

    def _extra(self, key: str, i: int, x) -> None:
        self.extras.setdefault(key, np.empty(self.shape + np.shape(x)[1:]))[i] = x

    @staticmethod
    def _batch_major(records: dict) -> dict:
        return {k: np.ascontiguousarray(np.swapaxes(x, 0, 1)) for k, x in records.items()}

    def batch_major(self) -> tuple[dict, dict]:
        """The signals and the extras as ``(B, N, ...)`` arrays."""
        return self._batch_major(self.signals), self._batch_major(self.extras)
