r"""The benchmark's logs: the closed loop on the MuJoCo plant, logged as a controller would log it.

At sample *i* the sensor returns :math:`q_n(i)` (noise or quantisation of
the condition), a filtered difference (3.11, :math:`K_f` = 50 1/s) gives the
controller its velocity :math:`\dot q_f`, and computed torque on the
*nominal* model with the velocity terms taken along the desired motion,

.. math::

    \tau = H(q_n)\big[\ddot q_d - K_d(\dot q_f - \dot q_d) - K_p(q_n - q_d)\big]
           + C(q_n, \dot q_d)\dot q_d + F\dot q_d + g(q_n),
    \qquad K_p = \omega^2,\ K_d = 2\omega,\ \omega = 10\ \mathrm{rad/s}

(one inverse-dynamics call), saturated at the torque limits, is held over the period while MuJoCo
advances the plant with :math:`\tau` plus the motion's external torque (the
collision, which the log does not see). So the logged torque carries the
noise of the feedback, as a real one does. (Compensating the damping with
the filtered velocity, :math:`F\dot q_f`, would feed the filter's lag back
with the gain of the damping, which on the xArm7's light damped wrist is
far faster than the filter, and makes the loop oscillate.) The log holds ``t``, ``q_n`` and
the applied torque (with the model-error condition's offset and noise
added); the truth is MuJoCo's ``qvel`` at the sample instants.

Runs are cached per process by what determines them (arm, sensor, model
error, rate, seed, duration), so the logging-artefacts condition reuses the
``exact`` runs, and a sweep level equal to a condition reuses its runs.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from rovo.logs.log import Log
from rovo.studies.benchmark.arms import get_arm, perturb_plant
from rovo.logs.artefacts import add_logging_artefacts
from rovo.studies.benchmark.conditions import Condition
from rovo.studies.benchmark.motions import Motion, benchmark_motion

__all__ = ["BANDWIDTH", "FILTER_K", "BenchLog", "bench_log", "simulate_loop"]

#: Bandwidth of the tracking controller's PD part (rad/s).
BANDWIDTH = 10.0
#: Gain of the controller's filtered difference (1/s).
FILTER_K = 50.0

# Stable tags of the random streams, so that streams of one seed never coincide.
_NOISE, _TORQUE, _PLANT, _ARTEFACTS = 11, 12, 13, 14


@dataclass(frozen=True)
class BenchLog:
    """One benchmark log and its truth.

    Attributes
    ----------
    log : Log
        What the estimators get: times, measured positions, logged torques.
    v_true : ndarray, shape (N, n)
        The plant's velocity at the rows of the log (rad/s).
    t_true : ndarray, shape (N,)
        The instants the rows were sampled at (s; equal to ``log.t`` unless the timestamps jitter).
    motion : Motion
        The desired motion and the collision (score windows).
    saturated : float
        Fraction of samples with a torque at its limit.
    """

    log: Log
    v_true: np.ndarray
    t_true: np.ndarray
    motion: Motion
    saturated: float

    @property
    def pair(self) -> tuple[Log, np.ndarray]:
        """``(log, v_true)``, as :func:`rovo.tuning.estimators.tune_estimator` takes it."""
        return self.log, self.v_true


def simulate_loop(arm_name: str, condition: Condition, rate: float, seed: int, duration: float,
                  plant_seed: int, collision_accel: float = 5.0) -> BenchLog:
    """Simulate one closed-loop run (module docstring) without logging artefacts.

    ``collision_accel`` sizes the collision (:func:`~rovo.studies.benchmark.motions.benchmark_motion`; 0: free motion).
    """
    arm = get_arm(arm_name)
    model = arm.model()
    n = arm.n_dof
    tau_max = np.asarray(model.tau_max, dtype=float)
    motion = benchmark_motion(arm.center, arm.amplitude, model.H(np.asarray(arm.center)), seed=seed,
                              duration=duration, collision_accel=collision_accel)
    plant = arm.plant()
    error = condition.model_error
    if error is not None and error.scale > 0:
        s = error.scale
        perturb_plant(plant, np.random.default_rng([plant_seed, _PLANT]), mass=s * error.mass, com=s * error.com,
                      inertia=s * error.inertia, coulomb=s * error.coulomb * tau_max)
    dt = 1.0 / float(rate)
    N = int(round(duration * rate)) + 1
    t = np.arange(N) * dt
    ref = motion(t)
    external = motion.disturbance(t)
    sensor = condition.sensor()
    noise = sensor.draw([int(seed) * 100 + _NOISE], N, n)[0]
    from rovo.observers import FilteredDifference

    filt = FilteredDifference(n, FILTER_K)
    K_p, K_d = BANDWIDTH**2, 2.0 * BANDWIDTH
    q, v = ref.q[0].copy(), ref.v[0].copy()
    qs, vs, qms, taus = (np.empty((N, n)) for _ in range(4))
    state, tau = None, np.zeros(n)
    for i in range(N):
        q_n = sensor.measure(q, noise[i])
        if state is None:
            state = filt.init(q_n, ref.v[0])
            v_f = ref.v[0]
        else:
            state, est = filt.step(state, q_n, tau, dt)
            v_f = est.v_hat
        a_cmd = ref.a[i] - K_d * (v_f - ref.v[i]) - K_p * (q_n - ref.q[i])
        tau = np.clip(model.inverse_dynamics(q_n, ref.v[i], a_cmd), -tau_max, tau_max)
        qs[i], vs[i], qms[i], taus[i] = q, v, q_n, tau
        q, v = plant.advance(q, v, tau + external[i], dt)
    saturated = float(np.mean(np.any(np.abs(taus) >= tau_max * (1 - 1e-12), axis=-1)))
    logged = taus
    if error is not None and error.scale > 0:
        rng = np.random.default_rng([int(seed), _TORQUE])
        offset = error.scale * error.torque_offset * tau_max * rng.choice([-1.0, 1.0], n)
        logged = taus + offset + error.scale * error.torque_noise * tau_max * rng.standard_normal((N, n))
    return BenchLog(Log(t, qms, logged), vs, t, motion, saturated)


@functools.lru_cache(maxsize=64)
def _cached_loop(arm_name, physical: Condition, rate, seed, duration, plant_seed, collision_accel) -> BenchLog:
    return simulate_loop(arm_name, physical, rate, seed, duration, plant_seed, collision_accel)


def bench_log(arm_name: str, condition: Condition, rate: float, seed: int, *, duration: float = 5.0,
              plant_seed: int = 0, collision_accel: float = 5.0) -> BenchLog:
    """The log of ``condition`` for the motion and noise of ``seed`` (cached; module docstring).

    ``plant_seed`` draws the perturbation of the model-error condition: the
    tuning and the test log of a study share it (one robot, two runs).
    ``collision_accel`` = 0 gives a log without the collision (an excitation
    run in free space, as identification wants one).
    """
    run = _cached_loop(arm_name, condition.physical, float(rate), int(seed), float(duration), int(plant_seed),
                       float(collision_accel))
    config = condition.artefacts
    if config is None:
        return run
    art = add_logging_artefacts(run.log, np.random.default_rng([int(seed), _ARTEFACTS]), jitter=config.jitter,
                                repeat_fraction=config.repeat_fraction, gap_fraction=config.gap_fraction,
                                gap_ticks=config.gap_ticks)
    return BenchLog(art.log, run.v_true[art.ticks], run.t_true[art.ticks], run.motion, run.saturated)
