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
from rovo.logs.smoothing import FilterSettings, SmoothingError, choose_cutoff, smooth_segments

__all__ = ["POOR_FIT", "Fit", "TorqueResidual", "poorly_explained_joints", "torque_residual"]

#: Relative RMS torque residual of a joint (residual RMS over measured RMS, in the band of the motion)
#: above which a model is said not to explain a log: an exactly known arm gives a few percent,
#: an identified model 5-30 % on held-out data of a real arm, a URDF without friction or rotor
#: inertia on a geared arm 50-100 %.
POOR_FIT = 0.25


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
    ``acceleration`` is the smoothed acceleration filtered by the same :math:`L`,
    at ``fit``'s rows (rad/s²): what a missing inertia's torque is proportional to.
    """

    fit: Fit
    settings: FilterSettings
    notes: tuple = ()
    acceleration: np.ndarray | None = None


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
    accel = [signal.sosfiltfilt(sm.sos, sm.full[2], axis=0)[sm.keep] for sm in pieces]
    fit = Fit(name, *(np.concatenate(x) for x in ([sm.t for sm in pieces], [sm.tau for sm in pieces], predicted)))
    return TorqueResidual(fit, pieces[0].settings, tuple(notes), np.concatenate(accel))


def poorly_explained_joints(model, log: Log, *, limit: float = POOR_FIT,
                            residual: TorqueResidual | None = None) -> dict[int, float]:
    """The joints whose torque the model misses: ``{joint index: relative RMS residual}`` above ``limit``.

    The residual is :func:`torque_residual`'s, ``‖Lτ − τ_model‖ / ‖Lτ‖`` per joint
    (:attr:`Fit.relative_rms_error`; ``residual``, if already computed). A model-based estimator trusts
    :math:`\tau_{model}`: where it misses a quarter of the torque, the
    estimate's error is set by the model rather than by the gain. Empty when
    the log is too short to filter (nothing can be said) or its torque is zero.
    """
    if residual is None:
        try:
            residual = torque_residual(model, log)
        except SmoothingError:
            return {}
    relative = residual.fit.relative_rms_error
    with np.errstate(invalid="ignore"):
        return {j: float(r) for j, r in enumerate(relative) if np.isfinite(r) and r > limit}
