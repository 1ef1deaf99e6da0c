"""Writing an identification as ``model.json``, the file :func:`rovo.models.load_identified` reads.

The format is described in :mod:`rovo.models.identified`. The residual
covariance is that of the in-band torque residual of every log, measured
minus predicted (the fits of the identification, filtered at its cut-off),
taken about zero (a mean left in the residual is model error too),
:math:`\\hat\\Sigma = \\frac1N\\sum_i e_i e_i^T`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rovo._util import strict_json
from rovo.logs.csv import write_atomic
from rovo.models.friction_offset import FrictionOffset
from rovo.models.identified import FORMAT, nominal_source
from rovo.identification.full_parameters import full_parameters
from rovo.identification.results import IdentificationResult

__all__ = ["consistent_model_document", "model_document", "residual_covariance", "write_model_file"]


def residual_covariance(result: IdentificationResult) -> np.ndarray:
    """The ``(n, n)`` covariance (N·m)² of measured − predicted torque over every log's fit (module docstring)."""
    e = np.concatenate([f.measured - f.predicted for f in result.fits])
    return e.T @ e / e.shape[0]


def model_document(result: IdentificationResult) -> dict:
    """The content of ``model.json`` for ``result`` (:mod:`rovo.models.identified`).

    Raises
    ------
    ValueError
        If the identified model is not a :class:`~rovo.models.friction_offset.FrictionOffset`
        of a built-in or URDF model.
    """
    model = result._model
    if not isinstance(model, FrictionOffset):
        raise ValueError("model.json holds models with Coulomb friction and offsets: identify "
                         "rovo.models.friction_offset.with_friction_offset(model)")
    full = full_parameters(result)
    cov = result.covariance
    return {
        **_header(result, model),
        "params": list(result.params),
        "estimates": [{"name": n, "estimate": float(e), "std_error": float(s), "excited": bool(x)}
                      for n, e, s, x in zip(result.names, result.estimate, result.std_error, result.excited)],
        "covariance": None if cov is None else np.asarray(cov).tolist(),
        "base_parameters": None if result.base.full_rank else result.base.combinations(),
        "theta": dict(zip(model.param_names, full.theta.tolist())),
        "full_parameters": {"projected": full.projected, "physically_consistent": full.consistent,
                            "violations": list(full.violations), "torque_weighted_change_nm": full.change_norm},
        **_residual(result),
    }


def _header(result, model) -> dict:
    """The keys that say what the file is: format, nominal model, Coulomb smoothing velocity, method."""
    return {"format": FORMAT, "nominal": nominal_source(model), "coulomb_velocity": model.coulomb_velocity,
            "method": result.method}


def _residual(result) -> dict:
    """The keys of the torque the model leaves: its covariance, how it was measured, the logs."""
    return {"residual_covariance": residual_covariance(result).tolist(),
            "residual": {"cutoff_hz": result.settings.cutoff, "rows": result.rows,
                         "meaning": "in-band torque residual per sample, measured - predicted, over every log (N m)^2"},
            "logs": [f.name for f in result.fits]}


def consistent_model_document(result) -> dict:
    """The content of ``model.json`` for a :class:`~rovo.identification.consistent.ConsistentResult` (with its transmission)."""
    from rovo.identification.consistent import drive_table

    model = result.model
    return {
        **_header(result, model),
        "transmission": model.transmission.to_json(),
        "params": list(result.names),
        "estimates": [{"name": n, "estimate": float(e), "prior": float(p)}
                      for n, e, p in zip(result.names, result.estimate, result.prior)],
        "covariance": None,
        "base_parameters": None,
        "theta": dict(zip(model.param_names, np.asarray(model.theta, dtype=float).tolist())),
        "drive": drive_table(model),
        "full_parameters": {"projected": False, "physically_consistent": result.consistent,
                            "violations": list(result.violations), "constrained": list(result.constrained),
                            "prior_weight": result.prior_weight},
        **_residual(result),
    }


def write_model_file(result, folder) -> Path:
    """Write ``FOLDER/model.json`` for ``result`` (least squares or consistent), atomically; returns its path."""
    from rovo.identification.consistent import ConsistentResult

    document = consistent_model_document(result) if isinstance(result, ConsistentResult) else model_document(result)
    path = Path(folder) / "model.json"
    write_atomic(path, strict_json.dumps(document, indent=1) + "\n")
    return path
