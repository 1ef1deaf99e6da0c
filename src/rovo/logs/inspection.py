"""What a log holds before any estimator runs on it: ``rovo inspect``.

:func:`inspect_log` gathers, for one log,

* its **timing** (:mod:`rovo.logs.timing`): nominal rate, timestamp jitter
  against the tick grid, repeated samples (stale rows) and dropped samples
  (gaps of two or more ticks). Every joint of a log shares its timestamps,
  so these are the same for every joint;
* per joint, the **sensor** (:mod:`rovo.logs.encoder`): the encoder step and the
  position-noise σ, measured on the log without its repeated rows;
* per joint, the **torque range**;
* given a model, per joint the **torque residual**: measured torque against
  the model's inverse dynamics on the smoothed motion
  (:mod:`rovo.logs.torque_residual`), the torque the model misses,
  also on the log without its repeated rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo.logs.encoder import MIN_ROWS, PositionNoise, position_noise
from rovo.logs.log import Log
from rovo.logs.timing import TickGrid, tick_grid, without_repeats

__all__ = ["Inspection", "inspect_log"]


@dataclass(frozen=True)
class Inspection:
    """The findings of :func:`inspect_log` (module docstring).

    Attributes
    ----------
    name : str
        The log's name.
    joint_names : tuple of str
        A name per joint (``q1``, ``q2``, ... where the model has none).
    rows : int
        Rows of the log.
    duration : float
        ``t[-1] - t[0]`` (s).
    grid : TickGrid
        The tick grid and jitter.
    repeated : ndarray of int
        Indices of the repeated rows (0-based).
    noise : PositionNoise
        Encoder step and noise per joint.
    torque_min, torque_max : ndarray, shape (n,)
        Torque range per joint (N·m).
    residual_rms, residual_relative : ndarray, shape (n,) or None
        Torque residual RMS per joint (N·m) and its ratio to the RMS
        measured torque, given a model.
    residual_note : str or None
        Why there is no residual although a model was given (a log too short
        for the filter).
    residual_split : tuple of str
        Where the residual's filter was split at gaps, and the rows that
        cost (:func:`~rovo.logs.smoothing.smooth_segments`).
    """

    name: str
    joint_names: tuple[str, ...]
    rows: int
    duration: float
    grid: TickGrid
    repeated: np.ndarray
    noise: PositionNoise
    torque_min: np.ndarray
    torque_max: np.ndarray
    residual_rms: np.ndarray | None = None
    residual_relative: np.ndarray | None = None
    residual_note: str | None = None
    residual_split: tuple = ()

    def to_json(self) -> dict:
        """JSON-friendly findings (rows count from 1, as in :mod:`rovo.logs` messages)."""
        g = self.grid
        floats = lambda x: None if x is None else [None if not np.isfinite(v) else float(v) for v in x]  # noqa: E731
        joints = []
        for j, name in enumerate(self.joint_names):
            entry = {
                "name": name,
                "encoder_step_rad": floats(self.noise.step)[j],
                "sigma_rad": float(self.noise.sigma[j]),
                "sigma_total_rad": float(self.noise.sigma_total[j]),
                "sigma_resolved": bool(self.noise.resolved[j]),
                "torque_min_nm": float(self.torque_min[j]),
                "torque_max_nm": float(self.torque_max[j]),
            }
            if self.residual_rms is not None:
                entry["torque_residual_rms_nm"] = float(self.residual_rms[j])
                entry["torque_residual_relative"] = float(self.residual_relative[j])
            joints.append(entry)
        return {
            "log": self.name,
            "rows": self.rows,
            "duration_s": self.duration,
            "rate_hz": g.rate,
            "period_s": g.period,
            "jitter_rms_s": g.jitter_rms,
            "jitter_max_s": g.jitter_max,
            "regular_grid": g.regular,
            "repeated_samples": {"count": int(self.repeated.size), "rows": (self.repeated + 1).tolist()},
            "dropped_samples": {"gaps": int(g.gap_rows.size), "missing_ticks": g.missing_ticks,
                                "rows_after_gap": (g.gap_rows + 1).tolist()},
            "joints": joints,
            "torque_residual_note": self.residual_note,
            "torque_residual_split": list(self.residual_split),
        }


def inspect_log(log: Log, model=None, *, name: str = "log", joint_names=None) -> Inspection:
    """Timing, sensor, torque range and (given a model) torque residual of a log (module docstring).

    Parameters
    ----------
    log : Log
        The log as read (before any repair).
    model : ArmModel, optional
        The arm's model, for the torque residual.
    name : str
        The log's name in the findings.
    joint_names : sequence of str, optional
        Names of the joints (default the model's ``joint_names``, else
        ``q1..qn``).

    Raises
    ------
    ValueError
        If the model and the log have different numbers of joints.
    """
    from rovo.logs.smoothing import SmoothingError
    from rovo.logs.torque_residual import torque_residual

    if not isinstance(log, Log):
        raise ValueError(f"log must be a rovo.logs.Log, got {type(log).__name__}")
    n = log.n_dof
    if model is not None and model.n_dof != n:
        raise ValueError(f"{name}: has {n} joints but the model has {model.n_dof}")
    if joint_names is None:
        joint_names = (model.joint_names if model is not None else None) or [f"q{k}" for k in range(1, n + 1)]
    clean, repeated = without_repeats(log, MIN_ROWS, "measure its position noise")
    rms = rel = note = None
    split = ()
    if model is not None:
        try:
            residual = torque_residual(model, clean, name=name)
            rms, rel, split = residual.fit.rms_error, residual.fit.relative_rms_error, residual.notes
        except SmoothingError as exc:
            note = str(exc)
    grid = tick_grid(log.t)
    noise = position_noise(clean.q, np.delete(grid.ticks, repeated))  # the clean rows' ticks on the log's grid
    return Inspection(name, tuple(joint_names), len(log), float(log.t[-1] - log.t[0]), grid, repeated,
                      noise, log.tau.min(axis=0), log.tau.max(axis=0), rms, rel, note, split)
