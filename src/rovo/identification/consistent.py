r"""Identification that gives a physically consistent model by construction, with the transmission's drive parameters.

Least squares on the base parameters (:mod:`rovo.identification.batch`)
fits the torque, but the base parameters it finds need not belong to any
physical arm: on a real log with model error (friction the model does not
have, a transmission it ignores) the bodies' pseudo-inertias come out
indefinite and friction negative, and a model-based estimator on such a
model diverges. Here the unknowns are parametrised so that *every* value is
physical:

* each body :math:`k` by its log-Cholesky coordinates :math:`\xi_k`
  relative to the nominal (URDF) body (:mod:`~rovo.identification.log_cholesky`):
  its pseudo-inertia is positive definite for every :math:`\xi_k`, and
  :math:`\xi_k = 0` is the URDF's body;
* each motor's rotor inertia, viscous coefficient and Coulomb level
  (:class:`~rovo.models.transmission_arm.TransmissionArm`, reflected through
  the transmission, coupled motors included) bounded :math:`\ge 0`; the
  joints' torque offsets free.

With the filtered regressor :math:`X` and torque :math:`y` of the logs (the
signals and filter of :mod:`rovo.identification.batch`), each joint's rows
divided by its residual level :math:`\sigma_j` of a first least-squares
pass, the estimate minimises

.. math::

    \frac{1}{Nn}\sum_{i,j}\Big(\frac{y_{ij} - X_{ij}\,\theta(\xi, d)}{\sigma_j}\Big)^2
        + \lambda\sum_k\|\xi_k\|^2 , \qquad d \ge 0 \text{ (drive parameters)},

by bounded nonlinear least squares (``scipy.optimize.least_squares``,
trust-region reflective). The prior term keeps what the data do not excite
at the URDF's value (the combinations least squares cannot separate), and
:math:`\lambda` (``prior_weight``, default :data:`PRIOR_WEIGHT`) sets how
far the data may move a body: on the Staubli TX40's first half, a 2-fold
cross-validation in time gave 9.3, 9.1 and 9.3 % mean torque error at
:math:`\lambda` = 0.01, 0.03 and 0.1 (13.4 % by plain least squares). The
residual is reduced once by a QR factorisation of the weighted regressor
(exact up to a constant), so each evaluation costs a :math:`p \times p`
product, and the Jacobian is :math:`R\,\partial\theta/\partial(\xi, d)`
with the 10 x 10 body blocks by central differences.

What the fit had to constrain is reported: prior bodies made regular
(:func:`~rovo.identification.log_cholesky.regular_prior`) and drive
parameters held at their bound 0.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from rovo.identification.batch import _as_identification_error, _as_logs, _smooth_logs
from rovo.identification.errors import IdentificationError, IdentificationWarning
from rovo.identification.full_parameters import _bodies, physical_violations
from rovo.identification.log_cholesky import (body_jacobian, body_parameters, min_eigenvalue, regular_prior,
                                              upper_factor)
from rovo.logs.smoothing import ORDER, FilterSettings, smooth_segments
from rovo.logs.torque_residual import Fit
from rovo.models.identified import physical_problems
from rovo.models.transmission_arm import TransmissionArm

__all__ = ["PRIOR_WEIGHT", "ConsistentResult", "identify_consistent", "predict_consistent"]

#: Weight λ of the distance from the prior bodies (module docstring).
PRIOR_WEIGHT = 0.03
_AT_BOUND = 1e-9  # a drive parameter at or below this is reported as held at 0


@dataclass
class ConsistentResult:
    """A physically consistent identification (module docstring).

    Attributes
    ----------
    model : TransmissionArm
        The identified arm (every parameter set).
    names : tuple of str
        The parameters estimated (bodies, then drive parameters).
    estimate, prior : ndarray
        Their identified and nominal values.
    fits : list of Fit
        Measured and predicted torque of each log (segment).
    settings : FilterSettings
        The filter.
    rows : int
        Samples used.
    joint_sigma : ndarray, shape (n,)
        Residual level per joint (N·m) of the first pass (the weights).
    prior_weight : float
        λ.
    constrained : list of str
        What the fit had to constrain (regularised prior bodies, drive
        parameters held at 0).
    body_eigenvalues : dict
        Joint name -> smallest pseudo-inertia eigenvalue of its body (> 0).
    violations : list of str
        What is still not physical (empty: by construction).
    seconds : float
        Time of the fit (s).
    evaluations : int
        Residual evaluations of the solver.
    """

    model: TransmissionArm
    names: tuple[str, ...]
    estimate: np.ndarray
    prior: np.ndarray
    fits: list[Fit]
    settings: FilterSettings
    rows: int
    joint_sigma: np.ndarray
    prior_weight: float
    constrained: list[str]
    body_eigenvalues: dict
    violations: list[str]
    seconds: float
    evaluations: int
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    method: str = "consistent"
    history: None = None

    @property
    def consistent(self) -> bool:
        """Whether the identified arm is physically consistent (it is, unless the solver failed)."""
        return not self.violations

    def to_json(self) -> dict:
        """The result as JSON-friendly data (no arrays of samples)."""
        model = self.model
        return {
            "model": model.name, "method": self.method, "prior_weight": self.prior_weight,
            "estimates": [{"name": n, "estimate": float(e), "prior": float(p)}
                          for n, e, p in zip(self.names, self.estimate, self.prior)],
            "drive": drive_table(model), "physically_consistent": self.consistent, "violations": list(self.violations),
            "constrained": list(self.constrained), "body_min_eigenvalue": dict(self.body_eigenvalues),
            "filter": self.settings.to_json(), "rows": self.rows, "joint_sigma_nm": self.joint_sigma.tolist(),
            "relative_rms_error": {f.name: f.relative_rms_error.tolist() for f in self.fits},
            "fit_seconds": self.seconds, "evaluations": self.evaluations,
            "warnings": list(self.warnings), "notes": list(self.notes),
        }


def drive_table(model: TransmissionArm) -> dict:
    """The drive parameters per motor, joint-equivalent and on the motor side (:mod:`rovo.models.transmission`)."""
    r = np.abs(model.transmission.ratios)
    return {"joint_equivalent": {"rotor_inertia_kgm2": model.rotor_inertia.tolist(), "viscous_nms": model.viscous.tolist(),
                                 "coulomb_nm": model.coulomb.tolist(), "coulomb_velocity_rads": model.coulomb_velocity},
            "motor_side": {"rotor_inertia_kgm2": (model.rotor_inertia / r**2).tolist(),
                           "viscous_nms": (model.viscous / r**2).tolist(), "coulomb_nm": (model.coulomb / r).tolist()},
            "offset_nm": model.offset.tolist()}


@dataclass(frozen=True)
class _Problem:
    """The reduced least-squares problem: ``|R theta - b|^2 / (N n)`` plus the prior term."""

    R: np.ndarray
    b: np.ndarray
    scale: float
    bodies: list  # (joint, positions in the estimated vector, U0)
    nonnegative: np.ndarray  # positions bounded >= 0


def _unpack(problem: _Problem, u: np.ndarray) -> np.ndarray:
    theta = u.copy()
    for _, idx, U0 in problem.bodies:
        theta[idx] = body_parameters(U0, u[idx])
    return theta


def _solve(problem: _Problem, prior: np.ndarray, weight: float):
    """``(u, evaluations)``: the bounded nonlinear least squares of the module docstring."""
    from scipy import optimize

    p = len(prior)
    body_rows = np.concatenate([idx for _, idx, _ in problem.bodies])
    root = np.sqrt(weight)

    def residual(u):
        return np.concatenate([(problem.R @ _unpack(problem, u) - problem.b) / problem.scale, root * u[body_rows]])

    def jacobian(u):
        D = np.eye(p)
        for _, idx, U0 in problem.bodies:
            D[np.ix_(idx, idx)] = body_jacobian(U0, u[idx])
        prior_rows = np.zeros((len(body_rows), p))
        prior_rows[np.arange(len(body_rows)), body_rows] = root
        return np.concatenate([problem.R @ D / problem.scale, prior_rows])

    u0 = prior.copy()
    u0[body_rows] = 0.0
    u0[problem.nonnegative] = np.maximum(u0[problem.nonnegative], 1e-6)
    lower = np.full(p, -np.inf)
    lower[problem.nonnegative] = 0.0
    solution = optimize.least_squares(residual, u0, jac=jacobian, bounds=(lower, np.full(p, np.inf)), method="trf",
                                      x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-10, max_nfev=300)
    return solution.x, int(solution.nfev)


def _estimated_columns(model: TransmissionArm):
    """``(bodies, drive, estimated, held)``: ``bodies`` as ``(joint, ten model columns)``, the rest as column lists."""
    names = list(model.param_names)
    bodies = _bodies(model.nominal)
    drive = [names.index(n) for n in model.drive_names]
    estimated = [k for _, idx in bodies for k in idx] + drive
    held = [k for k in range(len(names)) if k not in estimated]
    return bodies, drive, estimated, held


def _weights(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Each joint's residual level (N·m) of an ordinary least-squares pass (minimum norm where rank-deficient)."""
    N, n, r = X.shape
    colrms = np.sqrt(np.mean(X**2, axis=(0, 1)))
    colrms[colrms == 0] = 1.0
    beta = np.linalg.lstsq((X / colrms).reshape(-1, r), y.reshape(-1), rcond=1e-10)[0]
    sigma = np.sqrt(np.mean((y - (X / colrms) @ beta) ** 2, axis=0))
    return np.maximum(sigma, max(float(np.max(sigma)) * 1e-6, 1e-12))


def _priors(model: TransmissionArm, bodies, theta: np.ndarray):
    """``(factors, notes)``: the upper factor of each body's regular prior pseudo-inertia, what was regularised."""
    from rovo.identification.full_parameters import pseudo_inertia

    factors, notes = [], []
    for joint, idx in bodies:
        try:
            pi, changed = regular_prior(theta[idx])
        except ValueError as exc:
            raise IdentificationError(f"body of {joint}: {exc}") from None
        if changed:
            notes.append(f"body of {joint}: the URDF's pseudo-inertia is singular (no rotational inertia), so its prior "
                         "gets the second moment of a 2 cm ball about its centre of mass")
        factors.append(upper_factor(pseudo_inertia(pi)))
    return factors, notes


def _rows(model: TransmissionArm, smoothed, estimated, held):
    """``(X, y, blocks)``: the estimated columns and the torque less the held columns' part, stacked; per log ``(Y, ...)``."""
    theta = np.asarray(model.theta, dtype=float)
    blocks = []
    for sm in smoothed:
        Y = sm.filtered_regressor(model)
        known = Y[..., held] @ theta[held] if held else np.zeros(sm.tau.shape)
        blocks.append((Y[..., estimated], sm.tau - known, known))
    return np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks]), blocks


def _problem(model, X, y, sigma, bodies, factors, estimated, drive) -> _Problem:
    N, n, p = X.shape
    Z = (X / sigma[None, :, None]).reshape(-1, p)
    Q, R = np.linalg.qr(Z)
    position = {c: k for k, c in enumerate(estimated)}
    body_pos = [(joint, np.array([position[c] for c in idx]), U0) for (joint, idx), U0 in zip(bodies, factors)]
    nonneg = np.array([position[c] for c, name in zip(drive, model.drive_names) if not name.endswith(".offset")])
    return _Problem(R, Q.T @ (y / sigma).reshape(-1), float(np.sqrt(N * n)), body_pos, nonneg)


def identify_consistent(model: TransmissionArm, logs, *, cutoff: float | None = None, order: int = ORDER,
                        prior_weight: float = PRIOR_WEIGHT, log_names=None, warn: bool = True) -> ConsistentResult:
    r"""Identify ``model``'s bodies and drive parameters from logs, physically consistent by construction (module docstring).

    Parameters
    ----------
    model : TransmissionArm
        The nominal arm: its bodies are the prior, its drive parameters the
        start; the parameters of its links other than the bodies (joint-side
        damping, armature, payload) are held.
    logs : Log, path or sequence of them
        As :func:`rovo.identification.identify`.
    cutoff : float, optional
        Low-pass cut-off (Hz); default chosen from the data
        (:func:`rovo.logs.smoothing.choose_cutoff`).
    order : int
        Butterworth order.
    prior_weight : float
        λ >= 0 of the prior term.
    log_names : sequence of str, optional
        Names of the logs in messages.
    warn : bool
        Also issue the warnings as :class:`IdentificationWarning`.

    Raises
    ------
    IdentificationError
        A model that is not a :class:`TransmissionArm` with URDF bodies, a
        prior body without mass, a log too short for the filter, too few rows.
    """
    if not isinstance(model, TransmissionArm) or not _bodies(model.nominal):
        raise IdentificationError("model: a consistent identification needs a TransmissionArm of a URDF arm "
                                  "(rovo.models.transmission_arm; --urdf with --transmission)")
    if not (isinstance(prior_weight, (int, float)) and np.isfinite(prior_weight) and prior_weight >= 0):
        raise IdentificationError(f"prior_weight must be a finite number >= 0, got {prior_weight!r}")
    logs, labels = _as_logs(model, logs, log_names)
    smoothed, notes, info = _smooth_logs(logs, labels, cutoff, order)
    start = time.perf_counter()
    bodies, drive, estimated, held = _estimated_columns(model)
    X, y, blocks = _rows(model, smoothed, estimated, held)
    if X.shape[0] * X.shape[1] <= 2 * X.shape[2]:
        raise IdentificationError(f"logs: {X.shape[0] * X.shape[1]} torque rows are too few for {X.shape[2]} parameters")
    theta = np.asarray(model.theta, dtype=float)
    factors, constrained = _priors(model, bodies, theta)
    sigma = _weights(X, y)
    problem = _problem(model, X, y, sigma, bodies, factors, estimated, drive)
    u, evaluations = _solve(problem, theta[estimated], float(prior_weight))
    estimate = _unpack(problem, u)
    full = theta.copy()
    full[estimated] = estimate
    identified = model.with_theta(full)
    names = [model.param_names[c] for c in estimated]
    constrained += [f"{names[k]} held at 0, the least value a physical drive allows"
                    for k in problem.nonnegative if u[k] <= _AT_BOUND]
    seconds = time.perf_counter() - start
    fits = [Fit(sm.name, sm.t, sm.tau, known + Xk @ estimate) for sm, (Xk, _, known) in zip(smoothed, blocks)]
    violations = physical_violations(identified.nominal, identified.nominal.theta) + physical_problems(identified)
    result = ConsistentResult(
        identified, tuple(names), estimate, theta[estimated], fits, smoothed[0].settings, len(X), sigma,
        float(prior_weight), constrained, {j: min_eigenvalue(identified.theta[idx]) for j, idx in bodies}, violations,
        seconds, evaluations, notes=info, warnings=notes)
    if warn:
        for note in notes:
            warnings.warn(note, IdentificationWarning, stacklevel=2)
    return result


def predict_consistent(result: ConsistentResult, logs, *, log_names=None) -> list[Fit]:
    """Measured (filtered) and predicted torque of the identified arm on other logs, with the identification's filter."""
    model = result.model
    logs, labels = _as_logs(model, logs, log_names)
    theta = np.asarray(model.theta, dtype=float)
    fits = []
    for log, label in zip(logs, labels):
        with _as_identification_error():
            pieces, _ = smooth_segments(log, result.settings.cutoff, order=result.settings.order, name=label,
                                        reason=result.settings.reason)
        fits += [Fit(sm.name, sm.t, sm.tau, sm.filtered_regressor(model) @ theta) for sm in pieces]
    return fits
