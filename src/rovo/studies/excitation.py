r"""Excitation logs from known parameters, so that identification can be checked.

An excitation log is a closed-loop run of the simulator (:func:`rovo.simulate`,
RK4 plant, zero-order hold, SPEC 0) in which the arm follows a **sum of sines**
per joint,

.. math::

    q_{d,j}(t) = c_j + \sum_{k=1}^{K} A_{jk}\sin(2\pi m_{jk} f_0 t + \varphi_{jk}),
    \qquad m_{jk} = j + n(k - 1),

so that joint :math:`j` (numbered from 1) carries the harmonics
:math:`j, j + n, j + 2n, \dots` of the base frequency :math:`f_0`: no two
joints share a frequency, which keeps the columns of the regressor apart
(persistent excitation of the velocity, acceleration and gravity terms alike).
Each component has the same velocity amplitude (:math:`A_{jk} \propto 1/m_{jk}`)
and the sum is scaled so that :math:`\max_t |q_{d,j} - c_j|` equals the
requested amplitude. Phases are drawn from the seed, so logs of different
seeds are different motions (a held-out log is a new trajectory, not a new
noise draw of the same one).

The loop is computed torque with the filtered-difference velocity (3.6.4),

.. math::

    \tau = H(q_n)[\ddot q_d - K_d(\dot q_f - \dot q_d) - K_p(q_n - q_d)]
           + C(q_n, \dot q_f)\dot q_d + F\dot q_f + g(q_n),

on the model whose parameters are the "truth"; it needs no observer, so it
serves the analytic and the URDF arms alike. The plant starts on the
trajectory, the measurement carries the chapter-3 noise (σ = 0.0818°,
``PositionSensor(np.deg2rad(0.0818))``) and the torque is saturated at the
model's limits. The log holds what a real controller would record: ``t``,
the measured positions and the applied torque (row *i* held from
:math:`t_i` to :math:`t_{i+1}`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rovo._util import strict_json
from rovo._util.checks import positive_scalar
from rovo._util.atomic import write_text
from rovo.control import ComputedTorque
from rovo.observers.reference import Reference
from rovo.logs.log import Log
from rovo.logs.csv import prepare_directory, write_log
from rovo.logs.sensor import PositionSensor
from rovo.observers.filtered_difference import FilteredDifference
from rovo.sim import RK4Plant, simulate

__all__ = ["SumOfSines", "SyntheticLog", "excitation_trajectory", "synthesize_logs", "write_synthetic_logs"]

#: The chapter-3 position noise (rad), thesis 3.6.
CHAPTER3_SIGMA = float(np.deg2rad(0.0818))


@dataclass(frozen=True)
class SumOfSines:
    """A desired trajectory ``q_d(t) = center + sum_k amp[..., k] sin(2π freq[..., k] t + phase[..., k])``.

    Attributes
    ----------
    center : ndarray, shape (n,) or (B, n)
        Mean position (rad).
    amp, freq, phase : ndarray, shape (n, K) or (B, n, K)
        Amplitudes (rad), frequencies (Hz) and phases (rad) of the components.
        With a leading batch axis ``B`` (one motion per run of a batched
        simulation) the reference is shaped ``t.shape + (B, n)``.
    """

    center: np.ndarray
    amp: np.ndarray
    freq: np.ndarray
    phase: np.ndarray

    def __call__(self, t) -> Reference:
        t = np.asarray(t, dtype=float)
        t = t.reshape(t.shape + (1,) * np.ndim(self.amp))
        w = 2 * np.pi * self.freq
        arg = w * t + self.phase
        q = self.center + np.sum(self.amp * np.sin(arg), -1)
        v = np.sum(self.amp * w * np.cos(arg), -1)
        a = -np.sum(self.amp * w**2 * np.sin(arg), -1)
        return Reference(q, v, a)

    def __getitem__(self, b) -> SumOfSines:
        """Motion ``b`` of a batched trajectory."""
        return SumOfSines(*(np.asarray(getattr(self, k))[b] for k in ("center", "amp", "freq", "phase")))

    @staticmethod
    def stack(items) -> SumOfSines:
        """One batched trajectory from unbatched ones (same ``n`` and ``K``)."""
        return SumOfSines(*(np.stack([getattr(x, k) for x in items]) for k in ("center", "amp", "freq", "phase")))

    @property
    def bandwidth(self) -> float:
        """Highest frequency of the excitation (Hz)."""
        return float(np.max(self.freq))

    def to_json(self) -> dict:
        return {k: np.asarray(getattr(self, k)).tolist() for k in ("center", "amp", "freq", "phase")}


def excitation_trajectory(n_dof: int, *, center, amplitude, base_frequency: float = 0.1, n_sines: int = 5,
                          seed: int = 0) -> SumOfSines:
    r"""A persistently exciting sum of sines (module docstring).

    Parameters
    ----------
    n_dof : int
        Number of joints ``n``.
    center : array_like, shape (n,)
        Mean position per joint (rad).
    amplitude : float or array_like, shape (n,)
        Largest excursion :math:`\max_t |q_{d,j} - c_j|` per joint (rad), > 0.
    base_frequency : float
        :math:`f_0` (Hz); joint ``j`` uses the harmonics ``j, j + n, ...`` of it,
        so the highest frequency is :math:`f_0 (n K)`.
    n_sines : int
        Components per joint ``K``.
    seed : int
        Seed of the phases.
    """
    n = int(n_dof)
    K = int(n_sines)
    if n < 1 or K < 1:
        raise ValueError(f"n_dof and n_sines must be positive integers, got {n_dof!r}, {n_sines!r}")
    f0 = positive_scalar(base_frequency, "base_frequency")
    center = np.broadcast_to(np.asarray(center, dtype=float), (n,)).copy()
    amplitude = np.broadcast_to(np.asarray(amplitude, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(center)):
        raise ValueError(f"center must be finite, got {center.tolist()}")
    if not np.all(np.isfinite(amplitude) & (amplitude > 0)):
        raise ValueError(f"amplitude must be finite and > 0 on every joint, got {amplitude.tolist()}")
    harmonics = np.arange(1, n + 1)[:, None] + n * np.arange(K)[None, :]
    freq = f0 * harmonics
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, size=(n, K))
    unit = 1.0 / harmonics  # equal velocity amplitude per component
    # scale to the requested excursion over one period of the base frequency
    grid = np.linspace(0.0, 1.0 / f0, 4000)[:, None, None]
    excursion = np.max(np.abs(np.sum(unit * np.sin(2 * np.pi * freq * grid + phase), -1)), 0)
    amp = unit * (amplitude / excursion)[:, None]
    return SumOfSines(center, amp, freq, phase)


@dataclass(frozen=True)
class SyntheticLog:
    """One excitation log and its ground truth.

    Attributes
    ----------
    log : Log
        What is written: times, measured positions, applied torques.
    q, v : ndarray, shape (N, n)
        True position (rad) and velocity (rad/s) of the plant.
    trajectory : SumOfSines
        The desired motion.
    theta : ndarray, shape (p,)
        The true parameters (the model's ``theta``).
    seed : int
        Seed of the phases and of the noise.
    saturated : float
        Fraction of samples at which the torque was clipped.
    """

    log: Log
    q: np.ndarray
    v: np.ndarray
    trajectory: SumOfSines
    theta: np.ndarray
    seed: int
    saturated: float


def _default_amplitude(model, center) -> np.ndarray:
    """0.8 rad (up to 3 joints) or 0.6 rad, but 10 % inside the model's position limits around ``center``."""
    amp = np.full(model.n_dof, 0.8 if model.n_dof <= 3 else 0.6)
    room = 0.9 * np.minimum(center - model.q_min, model.q_max - center)
    amp = np.minimum(amp, np.where(np.isfinite(room), room, np.inf))
    if np.any(amp <= 0):
        raise ValueError(f"center {center.tolist()} leaves no room inside the position limits")
    return amp


def synthesize_logs(
    model,
    *,
    n_logs: int = 1,
    duration: float = 30.0,
    rate: float = 250.0,
    sigma: float = CHAPTER3_SIGMA,
    seed: int = 0,
    theta=None,
    center=None,
    amplitude=None,
    base_frequency: float = 0.1,
    n_sines: int = 5,
    K_p=100.0,
    K_d=20.0,
    K_f=50.0,
    plant=None,
    substeps: int = 8,
) -> list[SyntheticLog]:
    r"""Simulate excitation logs of ``model`` with true parameters ``theta``.

    Parameters
    ----------
    model : ArmModel
        A parameterised arm (``has_regressor``: the analytic models, a URDF
        model); it is both the plant and the controller's model.
    n_logs : int
        Number of logs; log ``k`` uses seed ``seed + k`` for its phases and
        its noise.
    duration : float
        Length of each log (s).
    rate : float
        Sampling rate (Hz); the thesis's PUMA loop ran at 250 Hz.
    sigma : float
        Position-noise σ (rad); default the chapter-3 0.0818°.
    theta : array_like, optional
        True parameters (default the model's own).
    center, amplitude : array_like, optional
        Mean and largest excursion of each joint (rad); defaults: the model's
        ``q_reference`` (for the PUMA the middle of the thesis's test motion,
        for a URDF arm its reference configuration); 0.8 rad (2-3 joints) or
        0.6 rad, kept inside the position limits.
    base_frequency, n_sines : float, int
        The sum of sines (:func:`excitation_trajectory`).
    K_p, K_d, K_f : float or array_like
        Computed-torque gains (1/s², 1/s) and filtered-difference gain (1/s).
    plant : object, optional
        The "true" robot (``advance(q, v, tau, dt)``, e.g.
        :class:`rovo.sim.MujocoPlant`); default :class:`rovo.RK4Plant` of
        the model with ``substeps`` RK4 steps per period.

    Returns
    -------
    list of SyntheticLog
    """
    n_logs = int(n_logs)
    if n_logs < 1:
        raise ValueError(f"n_logs must be >= 1, got {n_logs!r}")
    duration = positive_scalar(duration, "duration")
    rate = positive_scalar(rate, "rate")
    if not (np.isfinite(sigma) and sigma >= 0):
        raise ValueError(f"sigma must be finite and >= 0 (rad), got {sigma!r}")
    if not model.has_regressor:
        raise ValueError(f"model {model.name!r} has no parameter vector (theta) to synthesize from")
    truth = model if theta is None else model.with_theta(np.asarray(theta, dtype=float))
    center = truth.q_reference if center is None else np.asarray(center, dtype=float)
    amplitude = _default_amplitude(truth, center) if amplitude is None else amplitude
    dt = 1.0 / rate
    controller = ComputedTorque(truth, K_p, K_d)
    estimator = FilteredDifference(truth.n_dof, K_f)
    plant = RK4Plant(truth, substeps) if plant is None else plant
    seeds = [int(seed) + k for k in range(n_logs)]
    trajs = [excitation_trajectory(truth.n_dof, center=center, amplitude=amplitude, base_frequency=base_frequency,
                                   n_sines=n_sines, seed=s) for s in seeds]
    batch = SumOfSines.stack(trajs)  # every log in one vectorised run of the batch
    start = batch(0.0)
    trace = simulate(truth, controller, estimator, batch, dt=dt, duration=duration, q0=start.q, v0=start.v,
                     v_hat0=start.v, sensor=PositionSensor(sigma), seeds=seeds, plant=plant, saturate=True)
    out = []
    for b, (s, traj) in enumerate(zip(seeds, trajs)):
        tau = trace.tau[b]
        saturated = float(np.mean(np.any(np.abs(tau) >= truth.tau_max * (1 - 1e-12), axis=-1)))
        out.append(SyntheticLog(Log(trace.t, trace.q_meas[b], tau), trace.q[b], trace.v[b], traj,
                                np.array(truth.theta, dtype=float), s, saturated))
    return out


def write_synthetic_logs(out_dir, model, *, prefix: str = "excitation", **kwargs) -> list[Path]:
    """Write :func:`synthesize_logs` as ``OUT_DIR/PREFIX_01.csv ...`` plus ``OUT_DIR/truth.json``.

    ``truth.json`` holds the model's name, its parameter names and the true
    values, and per log its seed and trajectory. Keyword arguments are those
    of :func:`synthesize_logs`. Returns the paths of the logs.
    """
    records = synthesize_logs(model, **kwargs)  # validate and simulate before touching the disk
    out_dir = prepare_directory(out_dir)
    width = max(2, len(str(len(records))))
    paths = []
    for k, rec in enumerate(records, start=1):
        path = out_dir / f"{prefix}_{k:0{width}d}.csv"
        write_log(path, rec.log)
        paths.append(path)
    truth = {
        "model": model.name,
        "param_names": list(model.param_names),
        "theta": records[0].theta.tolist(),
        "logs": [{"file": p.name, "seed": r.seed, "saturated_fraction": r.saturated, "trajectory": r.trajectory.to_json()}
                 for p, r in zip(paths, records)],
    }
    write_text(out_dir / "truth.json", strict_json.dumps(truth, indent=1) + "\n")
    return paths
