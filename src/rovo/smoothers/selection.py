r"""The truth-free choice of a smoother per joint (``rovo estimate --offline --method auto``).

Every candidate — a registered smoother at a point of a small grid — is
scored per joint by criterion V (:mod:`rovo.smoothers.criterion`), and each
joint takes the candidate of least :math:`R_V` (velocity and acceleration
from it). The grids are placed by the
log itself: with :math:`f_b` the median band limit of the positions
(:func:`~rovo.smoothers.criterion.bandlimit`), :math:`\Delta` the median
period and :math:`R = \sigma^2` per joint,

* ``butterworth``: order 2, 4, 6; cut-off :math:`f_b \times` 0.5 … 2.5 (9 points);
* ``local-polynomial``: degree 2, 4, 6; half-width :math:`0.1/f_b` … :math:`1.5/f_b` (12 points);
* ``kalman-cv-rts``, ``kalman-ca-rts``: the bandwidth :math:`f` of the
  steady smoother, :math:`q_c = R\Delta(2\pi f)^{2p}` (:math:`p` integrators),
  :math:`f = f_b \times` 0.4 … 4 (12 points); one operator for every joint;
* with a model that has derivatives, ``ekf-rts`` with
  :math:`\sigma_\tau = \rho \times` 0.1, 0.3, 1 and ``ekf-disturbance-rts``
  with :math:`\sigma_\tau = \rho \times` 0.03, 0.1, 0.3, :math:`\sigma_d = 3\rho`,
  :math:`\rho` the model's RMS torque residual on the log per joint
  (:func:`rovo.logs.torque_residual.torque_residual`), :math:`\sigma_q = \sigma`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rovo.logs.log import Log
from rovo.smoothers.criterion import Reference, linear_row_terms, nonlinear_divergence, risk
from rovo.smoothers.registry import get

#: Model-free families the choice draws from by default.
MODEL_FREE = ("butterworth", "local-polynomial", "kalman-cv-rts", "kalman-ca-rts")
#: Model-based families (when the model has derivatives).
MODEL_BASED = ("ekf-rts", "ekf-disturbance-rts")
#: Smallest noise sigma (rad) the criterion and the Kalman smoothers take (a noise-free log).
SIGMA_FLOOR = 1e-9


@dataclass(frozen=True)
class Candidate:
    """A smoother and its keywords; ``label`` names it in a ranking."""

    method: str
    keywords: dict

    @property
    def label(self) -> str:
        shown = {k: v for k, v in self.keywords.items() if k not in ("sigma", "sigma_q")}
        text = ", ".join(f"{k}={_short(v)}" for k, v in shown.items())
        return f"{self.method}({text})"


def _short(value) -> str:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    return f"{arr[0]:.4g}" if np.allclose(arr, arr[0]) else "[" + ",".join(f"{x:.3g}" for x in arr) + "]"


@dataclass
class Scored:
    """A candidate's criterion per joint (rad²/s², rad²/s⁴) and its estimate."""

    candidate: Candidate
    risk_v: np.ndarray
    risk_a: np.ndarray
    v: np.ndarray = field(repr=False)
    a: np.ndarray = field(repr=False)


def model_free_candidates(t: np.ndarray, sigma: np.ndarray, band: float, families=MODEL_FREE) -> list[Candidate]:
    """The model-free grid of the module docstring."""
    dt = float(np.median(np.diff(t)))
    fs, R = 1.0 / dt, sigma**2
    out = []
    if "butterworth" in families:
        out += [Candidate("butterworth", {"order": p, "cutoff": fc}) for p in (2, 4, 6)
                for fc in band * np.geomspace(0.5, 2.5, 9) if fc < 0.45 * fs]
    if "local-polynomial" in families:
        out += [Candidate("local-polynomial", {"degree": d, "half_width": h}) for d in (2, 4, 6)
                for h in np.geomspace(0.1 / band, 1.5 / band, 12) if h >= 0.5 * (d + 2) * dt]
    for family, p in (("kalman-cv-rts", 2), ("kalman-ca-rts", 3)):
        if family in families:
            out += [Candidate(family, {"q_c": R * dt * (2 * math.pi * f) ** (2 * p), "sigma": sigma})
                    for f in band * np.geomspace(0.4, 4.0, 12)]
    return out


def model_based_candidates(model, log: Log, sigma: np.ndarray, families=MODEL_BASED) -> list[Candidate]:
    """The EKF-RTS grid of the module docstring; none for a model without derivatives or a log too short to filter."""
    from rovo.logs.torque_residual import torque_residual

    try:
        z = np.zeros(model.n_dof)
        model.fdyn_damped_derivatives(z, z, z, z)
        rho = np.maximum(torque_residual(model, log).fit.rms_error, 1e-3)
    except ValueError:
        return []
    out = []
    if "ekf-rts" in families:
        out += [Candidate("ekf-rts", {"sigma_tau": s * rho, "sigma_q": sigma}) for s in (0.1, 0.3, 1.0)]
    if "ekf-disturbance-rts" in families:
        out += [Candidate("ekf-disturbance-rts", {"sigma_tau": s * rho, "sigma_d": 3.0 * rho, "sigma_q": sigma})
                for s in (0.03, 0.1, 0.3)]
    return out


def score(candidate: Candidate, model, log: Log, sigma: np.ndarray, reference: Reference, v0, a0) -> Scored:
    """Criterion V of ``candidate`` on ``log`` per joint (velocity and acceleration), with its estimate."""
    spec = get(candidate.method)
    sm = spec.build(model, n_dof=log.n_dof, **candidate.keywords)
    rows, n = reference.rows, log.n_dof
    if spec.linear:
        # the candidates' keywords make one operator for every joint (q_c / R is joint-independent):
        # the joints and the probe columns are smoothed in one call
        V, A = sm.columns(log.t, np.hstack([log.q, reference.probes()[0]]), 0)
        v, a = V[:, :n], A[:, :n]
        cross_v, own_v, cross_a, own_a = linear_row_terms(V[:, n:], A[:, n:], reference)
    else:
        cross_v, cross_a, (v, a) = nonlinear_divergence(lambda Y, T: sm.smooth(log.t, Y, T), log.q, log.tau, sigma, reference)
        own_v, own_a = reference.own_terms()
    return Scored(candidate, risk(v, v0, rows, sigma, cross_v, own_v), risk(a, a0, rows, sigma, cross_a, own_a), v, a)


@dataclass
class Selection:
    """The truth-free choice per joint: ``chosen[j]`` the candidate scored best for joint ``j``, ``scored`` every candidate."""

    scored: list[Scored]
    chosen: list[Scored]
    sigma: np.ndarray
    reference: Reference
    seconds: float

    @property
    def v(self) -> np.ndarray:
        """The velocity estimate ``(N, n)``, each joint's column from its chosen smoother."""
        return np.stack([s.v[:, j] for j, s in enumerate(self.chosen)], axis=1)

    @property
    def a(self) -> np.ndarray:
        """The acceleration estimate ``(N, n)``, each joint's column from the smoother chosen for its velocity.

        The acceleration risk (``risk_a``, reported) is not used to choose:
        its reference's band misses the acceleration's wide-band part that a
        model-based smoother recovers from the torque, so it favours the
        model-free candidates that miss it too (on an exact-model PUMA log it
        chose a 68 deg/s^2 error over the EKF smoother's 0.02).
        """
        return np.stack([s.a[:, j] for j, s in enumerate(self.chosen)], axis=1)

    def describe(self, joint: int) -> str:
        """One line: the joint's choice and its estimated RMS velocity error."""
        s = self.chosen[joint]
        risk = float(s.risk_v[joint])
        if risk <= 0:  # V is an unbiased estimate: below its own noise it can come out negative
            return f"{s.candidate.label}, estimated RMS velocity error below criterion V's resolution"
        return f"{s.candidate.label}, estimated RMS velocity error {math.sqrt(risk):.3g} rad/s"

    def explain(self, top: int = 5) -> list[str]:
        """Per joint, the ``top`` candidates by criterion V, best first."""
        lines = []
        for j in range(len(self.chosen)):
            order = sorted(self.scored, key=lambda s: s.risk_v[j])[:top]
            ranked = "; ".join(f"{s.candidate.label} {math.sqrt(max(float(s.risk_v[j]), 0.0)):.3g}" for s in order)
            lines.append(f"joint {j + 1}: {ranked}")
        return lines


def noise_sigma(q: np.ndarray) -> np.ndarray:
    """The position noise sigma per joint (rad) as rovo measures it, quantisation included, at least :data:`SIGMA_FLOOR`."""
    from rovo.logs.encoder import position_noise

    noise = position_noise(q)
    return np.maximum(noise.sigma_total, SIGMA_FLOOR)


def select_smoother(model, log: Log, *, methods=None, sigma=None) -> Selection:
    """Choose a smoother per joint by criterion V (module docstring).

    Parameters
    ----------
    model : ArmModel or None
        The arm's model; with derivatives, the EKF smoothers are candidates too.
    log : Log
        The log (at least :data:`rovo.logs.encoder.MIN_ROWS` rows).
    methods : sequence of str, optional
        The families to choose from (default every registered one the model allows).
    sigma : array_like, optional
        Position noise per joint (rad); default measured from the log.
    """
    start = time.perf_counter()
    families = tuple(methods) if methods is not None else MODEL_FREE + (MODEL_BASED if model is not None else ())
    for name in families:
        get(name)
    sigma = noise_sigma(log.q) if sigma is None else np.broadcast_to(np.asarray(sigma, dtype=float), (log.n_dof,))
    reference = Reference.of_log(log.t, log.q)
    v0, a0 = reference.columns(log.q)
    band = reference.cutoff / 2.5
    candidates = model_free_candidates(log.t, sigma, band, families)
    if model is not None:
        candidates += model_based_candidates(model, log, sigma, families)
    if not candidates:
        raise ValueError(f"methods: no candidate smoother among {', '.join(families)} for this log and model")
    scored = [score(c, model, log, sigma, reference, v0, a0) for c in candidates]
    chosen = [min(scored, key=lambda s: s.risk_v[j]) for j in range(log.n_dof)]
    return Selection(scored, chosen, sigma, reference, time.perf_counter() - start)


__all__ = ["MODEL_BASED", "MODEL_FREE", "Candidate", "Scored", "Selection", "model_based_candidates",
           "model_free_candidates", "noise_sigma", "score", "select_smoother"]
