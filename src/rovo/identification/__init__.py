r"""Identification of a model's parameters from logs of positions and torques.

A model-based observer is only as good as its model. This package estimates
the parameters of any rovo model with a regressor (Property 5, (2.14)) —
the PUMA models of 3.5.1 and 4.4.1, URDF arms — from logs
``t,q1..qn,tau1..taun`` (:mod:`rovo.logs`), through the same regressor the
adaptive observer of chapter 4 uses:

* :func:`identify` — zero-phase filtering of the positions and the torque,
  stacked weighted least squares, honest (autocorrelation-consistent)
  standard errors, the condition number and excitation warnings
  (:mod:`~rovo.identification.batch`); ``method="recursive"`` runs the same
  rows through recursive least squares (the thesis identified its friction
  coefficients f1, f2 with an integral recursive least-squares algorithm,
  3.5.1);
* :class:`RecursiveLeastSquares`, :class:`OnlineIdentifier` — the streaming
  forms for a control loop (:mod:`~rovo.identification.recursive`);
* :func:`identify_consistent` — a geared URDF arm driven through its
  transmission (:class:`~rovo.models.transmission_arm.TransmissionArm`):
  every body physically consistent by construction (log-Cholesky
  coordinates relative to the URDF's), the motors' rotor inertia and
  friction >= 0 (:mod:`~rovo.identification.consistent`);
  :mod:`~rovo.identification.quality` says when a model is unfit to write;
* :func:`base_parameters` — the identifiable combinations of a URDF arm's
  inertial parameters, by QR decomposition of a random stacked regressor
  (:mod:`~rovo.identification.base_parameters`);
* :func:`synthesize_logs` — excitation logs simulated from known parameters,
  to check the method (:mod:`~rovo.studies.excitation`);
* :mod:`~rovo.identification.figures` — measured against predicted torque.

>>> import rovo                                                      # doctest: +SKIP
>>> from rovo.identification import identify, synthesize_logs        # doctest: +SKIP
>>> model = rovo.models.load("puma560-2dof")                         # doctest: +SKIP
>>> logs = [s.log for s in synthesize_logs(model, n_logs=2)]         # doctest: +SKIP
>>> result = identify(model, logs, ["f1", "f2"])                     # doctest: +SKIP
>>> result.estimate, result.std_error                                # doctest: +SKIP
"""

from rovo.identification.base_parameters import BaseParameters, base_parameters
from rovo.identification.batch import (
    FilterSettings,
    Fit,
    IdentificationError,
    IdentificationResult,
    IdentificationWarning,
    choose_cutoff,
    identify,
    predict,
    resolve_params,
    smooth,
)
from rovo.identification.consistent import ConsistentResult, identify_consistent, predict_consistent
from rovo.identification.recursive import OnlineIdentifier, RecursiveLeastSquares

__all__ = [
    "BaseParameters",
    "ConsistentResult",
    "FilterSettings",
    "Fit",
    "IdentificationError",
    "IdentificationResult",
    "IdentificationWarning",
    "OnlineIdentifier",
    "RecursiveLeastSquares",
    "base_parameters",
    "choose_cutoff",
    "identify",
    "identify_consistent",
    "predict",
    "predict_consistent",
    "resolve_params",
    "smooth",
]
