"""The records of an identification: :class:`IdentificationResult` and the torque :class:`Fit` of a log."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rovo.identification.base_parameters import BaseParameters
from rovo.identification.errors import IdentificationError
from rovo.logs.smoothing import FilterSettings
from rovo.logs.torque_residual import Fit


@dataclass
class IdentificationResult:
    """Estimates, standard errors and diagnostics of one identification.

    Attributes
    ----------
    model : str
        The model's name.
    params : tuple of str
        The parameters asked for (model names).
    names : tuple of str
        The quantities estimated: ``params`` themselves, or their base
        combinations (labels like ``"a1 + 0.37*a9"``) where the parameters
        are not identifiable one by one.
    estimate, std_error : ndarray, shape (r,)
        Estimates and their standard errors (units of the parameters).
    model_value : ndarray, shape (r,)
        The model's value of each estimated quantity.
    excited : ndarray of bool, shape (r,)
        False where the data do not excite the quantity (module docstring).
    condition_number : float
        :math:`\\kappa` of the weighted, column-scaled stacked regressor.
    base : BaseParameters
        The base-parameter analysis of ``params``.
    warnings : list of str
        What limits the estimates: parameters the data do not excite, a
        large condition number, short logs, a log at rest.
    settings : FilterSettings
        The filter (cut-off, edge, lag window).
    method : str
        ``"batch"`` or ``"recursive"``.
    forgetting : float
        Forgetting factor of the recursive method (1 for batch).
    fits : list of Fit
        Measured and predicted torque of each log.
    joint_sigma : ndarray, shape (n,)
        Residual standard deviation per joint (N·m) of the first pass (the weights).
    rows : int
        Samples used (after dropping edges), over all logs.
    notes : list of str
        Facts about the parameterisation and the processing: base
        combinations, parameters without effect, resampling.
    history : ndarray, shape (rows, r), optional
        The recursive estimate after each sample.
    covariance : ndarray, shape (r, r), optional
        Covariance of ``estimate`` (the sandwich estimate whose diagonal
        ``std_error`` is the root of).
    """

    model: str
    params: tuple[str, ...]
    names: tuple[str, ...]
    estimate: np.ndarray
    std_error: np.ndarray
    model_value: np.ndarray
    excited: np.ndarray
    scale: np.ndarray
    condition_number: float
    base: BaseParameters
    warnings: list[str]
    settings: FilterSettings
    method: str
    forgetting: float
    fits: list[Fit]
    joint_sigma: np.ndarray
    rows: int
    notes: list[str] = field(default_factory=list)
    history: np.ndarray | None = None
    history_t: np.ndarray | None = None
    held: tuple[str, ...] = ()
    covariance: np.ndarray | None = None
    _model: object = field(default=None, repr=False, compare=False)

    def to_json(self) -> dict:
        """The result as JSON-friendly data (no arrays of samples)."""
        fit_err = [f.relative_rms_error.tolist() for f in self.fits]
        return {
            "model": self.model,
            "method": self.method,
            "forgetting": self.forgetting,
            "params": list(self.params),
            "estimates": [
                {"name": n, "estimate": float(e), "std_error": float(s), "model_value": float(m), "excited": bool(x)}
                for n, e, s, m, x in zip(self.names, self.estimate, self.std_error, self.model_value, self.excited)
            ],
            "condition_number": self.condition_number,
            "base_parameters": None if self.base.full_rank else self.base.combinations(),
            "no_effect": [self.base.names[k] for k in self.base.no_effect],
            "filter": self.settings.to_json(),
            "rows": self.rows,
            "joint_sigma_nm": self.joint_sigma.tolist(),
            "relative_rms_error": {f.name: e for f, e in zip(self.fits, fit_err)},
            "warnings": list(self.warnings),
            "notes": list(self.notes),
        }

    def theta(self) -> np.ndarray:
        """The model's full ``theta`` with the estimates put in (only when every parameter is identifiable alone).

        Raises
        ------
        IdentificationError
            If the estimates are base combinations (no unique full ``theta``).
        """
        if not self.base.full_rank:
            raise IdentificationError("the estimates are base combinations, which do not fix every parameter; "
                                      "use predict() for torques")
        theta = np.array(self._model.theta, dtype=float)
        names = list(self._model.param_names)
        for n, e in zip(self.names, self.estimate):
            theta[names.index(n)] = e
        return theta
