"""URDF arms against MuJoCo: the observer-based tracking loop on a UR5 and a Panda.

Beyond the thesis: rovo's observer and model-based tracking law (3.8) run on
Pinocchio models of two arms of the `example-robot-data` package (UR5 at
500 Hz, the rate of its driver; Panda at 1 kHz, with its fingers locked),
while MuJoCo, loading the same URDF, is the plant: the "true" velocity of
every metric is MuJoCo's own `qvel`. Each arm follows a joint-space quintic
(every joint 20 deg out and back, rest to rest, 2 s each way, then 1 s at
rest) from an initial error of 1 deg per joint, with the chapter-3 position
noise (0.0818 deg per sample). The controller is the same for both methods,
tau = H q''_d + C(q, v) q'_d + F q'_d + g - K_d (v - q'_d) - K_p (q - q_d),
with K_p = w (w h_j + f_j), K_d = 2 w h_j, w = 20 rad/s, h_j the diagonal
of H at the start and f_j the joint damping, so that the error of joint j,
h_j e'' + (f_j + K_d) e' + K_p e = 0, has its poles at -w and -(w + f_j/h_j)
(the feedforward F q'_d compensates the damping along the desired motion
only; with K_p = w^2 h_j alone the slow pole would be at -K_p/f_j, a few
seconds on the wrists). Only the velocity v differs: the reduced-order observer
(3.2), K = 10 1/s, or the filtered difference (3.11), K_f = 20 1/s.

Damping: both arms get 20 N m s/rad of viscous damping on every joint (in
rovo's model and in MuJoCo alike), which puts them in the stiff regime of
`rovo.observers.reduced_order`: Delta rho(H^-1 F) is 2.5 on the UR5 at 500 Hz
and 3.1 on the Panda at 1 kHz (at their reference configurations), beyond the 2
at which the explicit update (3.4)
and its ZOH form diverge. The observer runs with the default
`discretisation="auto"`, which picks the semi-implicit update there. The
URDFs' own damping (0 on the UR5, 0.003 on the Panda) makes neither arm stiff
at these rates; 20 N m s/rad is a deliberately heavy value, chosen to
exercise the stiff case. No motor inertia (armature) is added: with one,
the arms would be far less stiff.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from rovo.sim import metrics
from rovo._util.progress import ProgressCallback, silent
from rovo.studies.result import ExperimentResult, FigureSpec
from rovo.studies.study import Study

NAME = "urdf-validation"
TITLE = "URDF arms (UR5, Panda) with MuJoCo as the plant: observer vs filtered difference"
NOISE_STD_DEG = 0.0818  # chapter 3
DAMPING = 20.0  # N m s/rad, every joint (module docstring)
OBSERVER_K = 10.0  # 1/s
FILTER_K = 20.0  # 1/s
BANDWIDTH = 20.0  # rad/s, of the PD part of the tracking law
AMPLITUDE_DEG = 20.0
HALF_PERIOD_S = 2.0
REST_S = 1.0
INITIAL_ERROR_DEG = 1.0
SUMMARY = ("vel_est_rms_deg_s", "pos_err_mean_deg")  # the report's columns


@dataclass(frozen=True)
class Robot:
    """One arm of the study: its ``example-robot-data`` name, loop period and start."""

    name: str
    dt: float
    q0: tuple[float, ...]


ROBOTS = (
    Robot("ur5", 0.002, (0.0, -1.2, 1.5, -1.8, -1.57, 0.0)),
    Robot("panda", 0.001, (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)),
)


def quintic(q0, amplitude, half_period: float):
    """Rest-to-rest quintic from ``q0`` to ``q0 + amplitude`` and back (rad), mirrored as (3.10)."""
    from rovo.sim.trajectories import MirroredPolynomial

    s5 = Polynomial([0.0, 0.0, 0.0, 10.0, -15.0, 6.0])(Polynomial([0.0, 1.0 / half_period]))
    polys = tuple(Polynomial([np.rad2deg(a)]) + np.rad2deg(b) * s5 for a, b in zip(q0, amplitude))
    return MirroredPolynomial(polys, half_period)


def _requirements() -> str | None:
    missing = []
    for module, extra in (("pinocchio", "urdf"), ("mujoco", "mujoco")):
        try:
            __import__(module)
        except ImportError:
            missing.append(f"{module} (pip install 'rovo[{extra}]')")
    try:
        from rovo.models.urdf import example_robot_data_dir

        example_robot_data_dir()
    except ImportError:
        missing.append("example-robot-data (pip install 'rovo[urdf]')")
    return None if not missing else "needs " + ", ".join(missing)


def setup(robot: Robot):
    """Model, plant, trajectory, start and the two methods of one arm."""
    from rovo.control import ModelBasedTracking
    from rovo.models import load_urdf
    from rovo.observers import FilteredDifference, ReducedOrderObserver
    from rovo.sim.mujoco_plant import MujocoPlant

    model = load_urdf(robot.name, damping=DAMPING)
    q0 = np.array(robot.q0)
    trajectory = quintic(q0, np.full(model.n_dof, np.deg2rad(AMPLITUDE_DEG)), HALF_PERIOD_S)
    h, f, w = np.diag(model.H(q0)), model.damping, BANDWIDTH
    controller = ModelBasedTracking(model, w * (w * h + f), 2.0 * w * h)
    methods = {
        "observer": ReducedOrderObserver(model, OBSERVER_K),
        "filtered-difference": FilteredDifference(model.n_dof, FILTER_K),
    }
    return model, MujocoPlant(model), trajectory, q0, controller, methods


def run(seeds: Sequence[int] = (0,), *, quick: bool = False, progress: ProgressCallback = silent) -> ExperimentResult:
    """Both arms, both methods, over ``seeds`` (MuJoCo advances the runs of a batch one by one).

    ``quick`` changes nothing: the study takes seconds.
    """
    from rovo.logs.sensor import PositionSensor
    from rovo.observers import ReducedOrderObserver
    from rovo.observers.reduced_order import stiffness
    from rovo.sim import simulate

    result = ExperimentResult(NAME, TITLE, list(seeds), {}, {}, summary=SUMMARY)
    result.notes = __doc__.split("\n\n", 1)[1]
    missing = _requirements()
    if missing:
        result.findings.append(f"Skipped: this study {missing}.")
        return result
    sensor = PositionSensor(float(np.deg2rad(NOISE_STD_DEG)))
    for k, robot in enumerate(ROBOTS):
        progress(k / len(ROBOTS), robot.name)
        model, plant, trajectory, q0, controller, methods = setup(robot)
        start = q0 + np.deg2rad(INITIAL_ERROR_DEG)
        common = dict(dt=robot.dt, duration=2 * HALF_PERIOD_S + REST_S, q0=start, sensor=sensor, seeds=seeds, plant=plant)
        for method, estimator in methods.items():
            trace = simulate(model, controller, estimator, trajectory, **common)
            result.traces[f"{robot.name}/{method}"] = trace
            result.metrics[f"{robot.name}/{method}"] = metrics.trace_metrics(trace)
        obs, fd = f"{robot.name}/observer", f"{robot.name}/filtered-difference"
        ratio = result.median(fd, "vel_est_rms_deg_s") / result.median(obs, "vel_est_rms_deg_s")
        track = result.median(fd, "pos_err_mean_deg") / result.median(obs, "pos_err_mean_deg")
        s = stiffness(model, robot.dt)
        rule = methods["observer"].resolved(robot.dt)
        result.findings.append(
            f"{robot.name} ({model.n_dof} joints, {1 / robot.dt:.0f} Hz, Delta rho(H^-1 F) = {s:.2g}, observer update "
            f"'{rule}'): the observer's velocity RMS error is {ratio.min():.1f}-{ratio.max():.1f}x below the filtered "
            f"difference's, and the loop's mean position error {track.min():.1f}-{track.max():.1f}x below, over the joints."
        )
        # saturated at the effort limits, so that MuJoCo's state stays finite while the estimate diverges
        explicit = simulate(model, controller, ReducedOrderObserver(model, OBSERVER_K, "zoh", allow_stiff=True), trajectory, saturate=True,
                            allow_divergence=True, **{**common, "seeds": seeds[:1], "duration": 1.0})
        bad = ~np.all(np.isfinite(explicit.v_hat[0]), axis=-1)
        if explicit.diverged[0] or bad.any():
            when = explicit.t[int(np.argmax(bad))] if bad.any() else explicit.t[-1]
            result.findings.append(f"{robot.name}: with discretisation='zoh' the same loop diverges (non-finite estimate at t = {when:.3g} s).")
        else:
            zoh_rms = metrics.trace_metrics(explicit)["vel_est_rms_deg_s"][0]
            result.findings.append(f"{robot.name}: with discretisation='zoh' the loop stays finite; velocity RMS error {np.round(zoh_rms, 3).tolist()} deg/s.")
    result.figures = _figures()
    return result


def _figures():
    from rovo.studies import figures

    specs = []
    for robot, n in (("ur5", 6), ("panda", 7)):
        names = tuple(f"joint {j + 1}" for j in range(n))
        specs.append(FigureSpec(
            f"{robot}_velocity_error.png", f"{robot}: actual minus estimated velocity, observer and filtered difference",
            lambda r, robot=robot, names=names: figures.estimate_error(  # the observer blue, as elsewhere, and on top
                {"observer": r.traces[f"{robot}/observer"], "filtered difference": r.traces[f"{robot}/filtered-difference"]},
                joint_names=names, title=f"{robot}: actual - estimated velocity (MuJoCo plant)")))
        for method in ("observer", "filtered-difference"):
            specs.append(FigureSpec(
                f"{robot}_{method}_last_joint.png", f"{robot}, {method}: response of joint {n}",
                lambda r, robot=robot, method=method, n=n: figures.joint_response(
                    r.traces[f"{robot}/{method}"], n - 1, f"{robot}, {method}: joint {n}", tracking=True)))
    return specs


#: This study, declared (:class:`rovo.studies.study.Study`).
STUDY = Study(NAME, TITLE, run)
