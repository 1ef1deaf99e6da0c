r"""How well a model explains a log's torque: measured against inverse-dynamics torque, zero-phase filtered alike.

The velocity and acceleration of a log are not measured; they come from the
identification's non-causal smoothing derivative (:func:`~rovo.logs.smoothing.smooth`:
a zero-phase Butterworth low-pass run forwards and backwards, then
Savitzky–Golay derivatives), and the model's torque

.. math::

    \tau_{model} = L\big[\mathrm{ID}(\bar q, \dot{\bar q}, \ddot{\bar q})\big]

is filtered by the same :math:`L` as the measured (zero-order-hold centred)
torque :math:`L\tau`, so that both describe the same band: the residual
:math:`L\tau - \tau_{model}` is the torque the model misses in the band of the
motion, not the noise above it. It is what identification minimises
(:mod:`rovo.identification.batch`), so a nominal and an identified model
compare on the same footing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import signal

from rovo.logs.log import Log
from rovo.logs.smoothing import FilterSettings, choose_cutoff, smooth_segments

__all__ = ["Fit", "TorqueResidual", "torque_residual"]


@dataclass
class Fit:
    """Measured (filtered) and predicted torque of one log, ``(N, n)`` each, at times ``t``."""

    name: str
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray

    @property
    def rms_error(self) -> np.ndarray:
        """RMS of measured − predicted per joint (N·m)."""
        return np.sqrt(np.mean((self.measured - self.predicted) ** 2, axis=0))

    @property
    def relative_rms_error(self) -> np.ndarray:
        """Per joint: RMS error / RMS measured torque."""
        return self.rms_error / np.sqrt(np.mean(self.measured**2, axis=0))

    @property
    def total_relative_rms_error(self) -> float:
        """‖measured − predicted‖ / ‖measured‖ over every joint and sample."""
        return float(np.linalg.norm(self.measured - self.predicted) / np.linalg.norm(self.measured))



class TorqueResidual(NamedTuple):
    """Measured and model torque of a log (``fit``), the filter that made them comparable (``settings``), and ``notes``.

    A log with gaps is filtered segment by segment (:func:`~rovo.logs.smoothing.smooth_segments`);
    ``fit`` then holds the rows of every segment and ``notes`` say where it was split.
    """

    fit: Fit
    settings: FilterSettings
    notes: tuple = ()


def torque_residual(model, log: Log, *, cutoff: float | None = None, name: str = "log") -> TorqueResidual:
    """Measured (filtered) torque against the model's inverse dynamics on the smoothed motion (module docstring).

    Parameters
    ----------
    model : ArmModel
        Any model with ``inverse_dynamics``; its ``n_dof`` must match the log.
    log : Log
        The run.
    cutoff : float, optional
        Low-pass cut-off (Hz); default chosen from the positions' spectrum
        (:func:`~rovo.logs.smoothing.choose_cutoff`).
    name : str
        The log's name in messages.

    Returns
    -------
    TorqueResidual
        ``fit.rms_error`` is the residual RMS per joint (N·m).

    Raises
    ------
    SmoothingError
        If the log is too short for the filter, or ``cutoff`` is not in (0, fs/2).
    ValueError
        If the model and the log have different numbers of joints.
    """
    if log.n_dof != model.n_dof:
        raise ValueError(f"{name}: has {log.n_dof} joints but the model has {model.n_dof}")
    if cutoff is None:
        cutoff, reason, _ = choose_cutoff([log], [name])
    else:
        reason = "given"
    pieces, notes = smooth_segments(log, float(cutoff), name=name, reason=reason, errors=False)
    predicted = [signal.sosfiltfilt(sm.sos, model.inverse_dynamics(*sm.full), axis=0)[sm.keep] for sm in pieces]
    fit = Fit(name, *(np.concatenate(x) for x in ([sm.t for sm in pieces], [sm.tau for sm in pieces], predicted)))
    return TorqueResidual(fit, pieces[0].settings, tuple(notes))
