r"""Stability analysis of the observer loops: Theorems 1–6 of the thesis (SPEC 9).

Each theorem of the thesis gives, for an observer (and controller) with given
gains, a *gain condition* and a ball of initial errors — the *region of
attraction* — from which the errors go to zero. Both are stated in a few
workspace constants of the model (:mod:`rovo.analysis.bounds`):
:math:`m_l, m_u` (eigenvalue bounds of :math:`H`), :math:`m_c` (2.13),
:math:`m_f = \lambda_{\min}(F)`, :math:`\underline\sigma = \min_q
\lambda_{\min}(KH + HK)/2`, and :math:`p_l, p_u`, the eigenvalue bounds of the
theorem's Lyapunov weight :math:`P` over the workspace. This module holds the
theorems as functions of those constants;
:func:`rovo.analysis.stability_study.analyse` computes the constants for a
model, evaluates a theorem, and optionally measures the true region by
simulation (:mod:`rovo.studies.region`), so the two radii can be compared.

The theorems, as printed (:math:`\beta > 0` is the thesis's "fixed arbitrary
constant", the decay margin of :math:`\dot v`; it is the option ``beta``,
default ``DEFAULT_BETA`` = 1e-6, small so that it barely moves the result):

* **Theorem 1** (3.2.3, reduced-order observer alone, :math:`\|\dot q\| \le m_v`):
  :math:`\underline\sigma > m_cm_v + \beta - m_f`;
  :math:`\|\tilde x(0)\| < \frac{1}{m_c}\sqrt{m_l/m_u}\,(\underline\sigma + m_f - m_cm_v - \beta)`.
* **Theorem 2** (3.3.2, observer + PD + gravity, :math:`K_d = k_dI`):
  :math:`\underline\sigma > \frac{k_d^2}{4(k_d + m_f)} - m_f + \beta`;
  :math:`\|e(0)\| < \frac{1}{m_c}\sqrt{\frac{p_l}{3p_u}}\big(\underline\sigma + m_f - \frac{k_d^2}{4(k_d+m_f)}\big)`,
  :math:`e = (\tilde x, \dot{\tilde q}, \tilde q)`, :math:`P = \mathrm{diag}(H, H, K_p)`.
* **Theorem 3** (3.4.2, observer + tracking law (3.8), :math:`\|\dot q_d\| \le m_d`):
  :math:`\underline\sigma > m_cm_d + \frac{(k_d + m_cm_d)^2}{4(k_d+m_f)} + \beta - m_f`;
  :math:`\|e(0)\| < \frac{1}{m_c}\sqrt{\frac{p_l}{3p_u}}\big(\underline\sigma + m_f - m_cm_d - \frac{(k_d+m_cm_d)^2}{4(k_d+m_f)}\big)`,
  :math:`P = \mathrm{diag}(H, H, K_p)`.
* **Theorem 4** (4.2.2, adaptive observer alone, :math:`\|\dot q\| \le m_v`,
  :math:`\tau` bounded): :math:`\underline\sigma > m_cm_v + \beta - m_f`;
  :math:`\|e(0)\| < \sqrt{p_l/p_u}\,\big(\frac{1}{m_c}(\underline\sigma + m_f - \beta) - m_v\big)`,
  :math:`e = (\tilde x, \tilde a)`, :math:`P = \mathrm{diag}(H, \Gamma^{-1})`.
* **Theorem 5** (4.3.2, adaptive observer + adaptive controller (4.11)–(4.12),
  :math:`\Lambda = I`, :math:`\|\dot q_d\| \le m_d`):
  :math:`\underline\sigma > c - \frac{b^2}{4a} - m_f + \beta` (4.14a);
  :math:`\|e(0)\| < \sqrt{p_l/p_u}\,\frac{\sqrt{4a(\underline\sigma + m_f - \beta) + b^2 - 4ac} - b}{2a}`,
  :math:`e = (s, \tilde x, \tilde q, \tilde a)`, :math:`P = \mathrm{diag}(H, H, K_p, \Gamma^{-1})`,
  with :math:`a, b, c` re-derived below.
* **Theorem 6** (5.3.1, force-compensated observer + contact controller (5.6),
  :math:`B = k_bI`): :math:`\|\xi(0)\| < \frac{1}{m_c}\sqrt{\frac{p_l}{2p_u}}
  \big[\underline\sigma + m_f - \frac{(k_b + m_x + m_cm_d)^2}{4(k_b+m_f)} - m_cm_d\big]`,
  :math:`\xi = (\dot e, e, \dot{\tilde x})`, :math:`P = \mathrm{diag}(H_x, G, H_x)`.
  Its constants are Cartesian: :math:`\underline\sigma = \min\lambda_{\min}(J^{-T}(KH +
  HK)J^{-1})/2`, :math:`m_f = \lambda_{\min}(F_x)`, :math:`m_c` of Property 7,
  :math:`m_d \ge \|\dot x_v\|`, :math:`m_x \ge \|H_x\|\|J^{-1}\|\|\dot x_v\|` (times the
  bound of :math:`\dot J` per unit joint velocity, which the proof uses and the
  statement leaves out). :func:`~rovo.analysis.stability_study.analyse` computes them for any
  model with kinematics (:func:`~rovo.analysis.bounds.cartesian_bounds`)
  over the default grid (41 per joint) with the near-singular samples removed
  (:math:`|\det J| \ge 0.3\max|\det J|`, i.e. :math:`|\sin q_2| \ge 0.3` for the
  planar 3-DOF PUMA; the chapter-5 ellipse has :math:`|\sin q_2| \ge 0.34`):
  :math:`m_l, m_u` are the eigenvalue bounds of :math:`H_x`, and
  :math:`m_x = m_d\max_q\|H_x\|\|J^{-1}\|\max_{\|u\|=1}\|\dot J(q, J^{-1}u)\|` (the
  product taken per sample, valid because the proof bounds the term at each
  :math:`q`). The gains map as ``K`` = the joint-space observer gain of (5.2),
  ``Kp`` = :math:`G` and ``Kd`` = :math:`B` of (5.6) (Cartesian: N/m, N/m, N·m/rad
  and N·s/m, N·s/m, N·m·s/rad), ``vmax`` = :math:`m_d`; :math:`\dot x` and
  :math:`\xi` mix m, rad and their rates, as in the thesis. :func:`theorem6`
  still takes bounds as arguments for other uses. The statement has no
  separate gain condition and no :math:`\beta`; the condition reported is that
  the bracket is positive (the ball is not empty). The proof's last two lines
  print :math:`\sqrt{p_l/(3p_u)}` and a ``+`` before the fraction; the statement's
  :math:`\sqrt{p_l/(2p_u)}` and ``−`` are what its (A.7) gives with
  :math:`\|\dot e\| + \|\dot{\tilde x}\| \le \sqrt 2\|\xi\|`, and are used.

Every theorem evaluated here reports ``condition_holds`` (its gain condition,
as printed), ``sigma_required`` (the condition reads
:math:`\underline\sigma >` ``sigma_required``), ``margin`` =
:math:`\underline\sigma -` ``sigma_required`` and ``radius`` — the printed ball's
radius, 0 when the condition fails or the ball is empty, ``inf`` when
:math:`m_c = 0` (no quadratic terms: the region is global, e.g. the servo).
Theorems 2 and 3 print their radius without :math:`\beta` although their
condition has it; that is kept.

Non-scalar :math:`K_d`
----------------------
Theorems 2, 3 and 5 (and 6, for :math:`B`) assume :math:`K_d = k_dI`; the thesis's
own gain sets (3.6) have unequal :math:`K_d`. With ``unequal_kd="diagonal"``
(the default) a diagonal :math:`K_d` is handled by the generalisation below,
which is exact for :math:`K_d = k_dI` and is a valid sufficient condition
otherwise; the result says so in its notes. ``unequal_kd="error"`` rejects an
unequal :math:`K_d` instead. (Using :math:`\min_j k_{d,j}` or :math:`\max_j
k_{d,j}` in the printed formulas is not justified by the proofs.) In each proof
:math:`k_d` enters twice: as :math:`-\dot{\tilde q}^T(K_d + F)\dot{\tilde q}` and in a
cross term :math:`\dot{\tilde q}^T(K_d + M)\tilde x` with :math:`\|M\| \le \mu`
(:math:`\mu = 0` in Theorem 2, :math:`m_cm_d` in Theorem 3, :math:`m_u + m_c(m_d +
\|\tilde q\|)` in Theorem 5, :math:`m_x + m_cm_d` in Theorem 6). With
:math:`w = (K_d + m_fI)^{1/2}\dot{\tilde q}` the two become
:math:`-\|w\|^2 + \|w\|\|\tilde x\|\,(\kappa + \mu/\rho)`, where

.. math::

    \kappa = \max_j \frac{k_{d,j}}{\sqrt{k_{d,j} + m_f}}, \qquad
    \rho = \sqrt{\min_j k_{d,j} + m_f},

and the completed square bounds them by :math:`\tfrac14(\kappa + \mu/\rho)^2\|\tilde x\|^2`.
For :math:`K_d = k_dI`, :math:`\kappa = k_d/\rho` and this is the printed
:math:`(k_d + \mu)^2/(4(k_d + m_f))`. So :math:`k_d^2/(4(k_d+m_f))` becomes
:math:`\kappa^2/4` in Theorem 2 (that is :math:`k_d = \max_j k_{d,j}` exactly, since
:math:`\mu = 0`), :math:`(k_d + m_cm_d)^2/(4(k_d+m_f))` becomes
:math:`\tfrac14(\kappa + m_cm_d/\rho)^2` in Theorem 3, and likewise below.

Theorem 5: the constants a, b, c re-derived from (B.6)–(B.8)
-------------------------------------------------------------
Write :math:`\Sigma = \|\tilde x\| + \|s\| + \|\tilde q\|` and
:math:`\ell = k_d + m_u + m_c(m_d + \|\tilde q\|)`.

1. (B.6): :math:`\dot v \le -(k_d + m_f)\|s\|^2 - (\underline\sigma + m_f - m_cm_d -
   m_c\Sigma)\|\tilde x\|^2 - k_p\|\tilde q\|^2 + \ell\,\|\tilde x\|\|s\|`.
2. (B.7): :math:`\dot v \le -z^TBz`, :math:`z = (\|s\|, \|\tilde x\|, \|\tilde q\|)`,
   :math:`B = \begin{bmatrix} k_d + m_f & -\ell/2 & 0 \\ -\ell/2 & \underline\sigma + m_f
   - m_cm_d - m_c\Sigma & 0 \\ 0 & 0 & k_p\end{bmatrix}` (the printed (2,2) entry
   reads :math:`\|x\| + \|\tilde s\|` for :math:`\|\tilde x\| + \|s\|`).
3. Second leading minor :math:`> 0`:
   :math:`\underline\sigma + m_f > m_cm_d + m_c\Sigma + \frac{\ell^2}{4(k_d + m_f)}`
   (the correct (B.8)).
4. Expand :math:`\ell = (k_d + m_u + m_cm_d) + m_c\|\tilde q\|`:
   :math:`\frac{\ell^2}{4(k_d+m_f)} = \frac{(k_d + m_u + m_cm_d)^2}{4(k_d+m_f)}
   + \frac{m_c(k_d + m_u + m_cm_d)}{2(k_d+m_f)}\|\tilde q\|
   + \frac{m_c^2}{4(k_d+m_f)}\|\tilde q\|^2`.
5. Bound, as the thesis does, :math:`\Sigma < 2\|e\|` and :math:`\|\tilde q\| \le \|e\|`
   (:math:`\Sigma \le \sqrt3\|e\|` would also do; the thesis's 2 is kept). Then
   step 3 holds if :math:`\underline\sigma + m_f > a\|e\|^2 + b\|e\| + c` with

   .. math::

       a = \frac{m_c^2}{4(k_d + m_f)}, \qquad
       b = \frac{m_c(k_d + m_u + m_cm_d)}{2(k_d + m_f)} + 2m_c, \qquad
       c = \frac{(k_d + m_u + m_cm_d)^2}{4(k_d + m_f)} + m_cm_d .

   (For a diagonal :math:`K_d`: :math:`A = \kappa + (m_u + m_cm_d)/\rho`,
   :math:`B' = m_c/\rho`, :math:`a = B'^2/4`, :math:`b = AB'/2 + 2m_c`,
   :math:`c = A^2/4 + m_cm_d`.)
6. (B.10)–(B.12): the positive root of :math:`ar^2 + br + c - (\underline\sigma + m_f)`
   bounds :math:`\|e\|`; with :math:`\beta` as in the statement,
   :math:`r_+ = \frac{\sqrt{b^2 + 4a(\underline\sigma + m_f - \beta - c)} - b}{2a}`, and
   the radius is :math:`\sqrt{p_l/p_u}\,r_+`.

The printed constants (4.14b–d) = (B.9a–c) differ:

* :math:`a_{printed} = m_c^2/(k_d + m_f)` — 4 times the derived :math:`a`;
* :math:`b_{printed} = \frac{2m_c^2 + m_d + 2m_c(k_d + m_u)}{k_d + m_f} + 2m_c` —
  the :math:`\|\tilde q\|` coefficient of the printed (B.8) is
  :math:`[2m_c^2m_d + 2m_c(k_d + m_u)]/(k_d + m_f)`, so ":math:`2m_c^2 + m_d`" is a
  misprint of :math:`2m_c^2m_d` (a sum of unlike units), and the factor
  :math:`\tfrac14` of :math:`\ell^2/4` is missing (2 where the derivation gives
  :math:`\tfrac12`);
* :math:`c_{printed} = \frac{\frac14(k_d + m_u)^2 + m_c^2m_d^2 + 2m_cm_d(k_d + m_u)}{k_d + m_f} + m_cm_d`
  — the :math:`\tfrac14` is applied to the first term of :math:`\ell^2` only; the
  derived :math:`c` has :math:`\tfrac14m_c^2m_d^2` and :math:`\tfrac12m_cm_d(k_d + m_u)`.

The root of all three is the printed (B.8), which divides only
:math:`(k_d + m_u)^2` by 4 (its second line also lacks a "+"). The printed
:math:`a` and :math:`c` are larger than the derived ones (a smaller, still valid
ball); the printed :math:`b` is not always larger (with :math:`m_c^2m_d > 4m_c^2 +
2m_d` it is smaller), so the printed constants are not a safe bound in general.
``constants="printed"`` evaluates the theorem with them anyway, for comparison.

Finally, (4.14a) is the condition for *real* roots of (B.10) only: the ball is
non-empty only if :math:`\underline\sigma > c - m_f + \beta`, which is stronger. The
result reports ``condition_holds`` as printed and ``radius`` = 0 (with a note)
when (4.14a) holds but the ball is empty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

THEOREMS = (1, 2, 3, 4, 5, 6)
#: Theorems of the joint-space loops (observer alone or with joint control); Theorem 6 is the Cartesian force loop.
JOINT_SPACE_THEOREMS = (1, 2, 3, 4, 5)
#: Theorems of the adaptive observer (chapter 4): their error includes the parameter error.
ADAPTIVE_THEOREMS = (4, 5)
DEFAULT_BETA = 1e-6
"""Default β of Theorems 1–5: any β > 0 is allowed; a small one keeps the bound close to its β → 0 limit."""
DEFAULT_GAMMA = 5.0
"""Default adaptation gain Γ = γI of Theorems 4–5: the γ of the simulations of 4.4."""

TITLES = {
    1: "reduced-order observer (3.2.3)",
    2: "observer + PD + gravity (3.3.2)",
    3: "observer + tracking law (3.8) (3.4.2)",
    4: "adaptive observer (4.2.2)",
    5: "adaptive observer + adaptive controller (4.3.2)",
    6: "force observer + contact controller (5.3.1)",
}
ERROR_VECTORS = {
    1: "x~(0) (rad/s)",
    2: "e(0) = (x~, qdot~, q~)(0) (rad/s, rad/s, rad)",
    3: "e(0) = (x~, qdot~, q~)(0) (rad/s, rad/s, rad)",
    4: "e(0) = (x~, a~)(0)",
    5: "e(0) = (s, x~, q~, a~)(0)",
    6: "xi(0) = (edot, e, xdot~)(0)",
}
"""What each theorem's radius bounds."""

NEEDS = {1: ("vmax",), 2: ("Kp", "Kd"), 3: ("Kp", "Kd", "vmax"), 4: ("vmax",), 5: ("Kp", "Kd", "vmax"),
         6: ("Kp", "Kd", "vmax")}
"""Inputs each theorem needs besides ``K`` (``vmax`` is m_v for Theorems 1, 4, m_d for 3, 5, and the
Cartesian m_d >= ||xdot_v|| for 6, where ``Kp``, ``Kd`` are G, B of (5.6))."""


@dataclass(frozen=True)
class TheoremBound:
    """A theorem evaluated: its gain condition and region radius (see the module docstring).

    Attributes
    ----------
    theorem : int
    condition_holds : bool
        The theorem's gain condition, as printed (with the diagonal-:math:`K_d`
        generalisation where :math:`K_d` is not scalar).
    sigma_required : float
        The condition reads :math:`\\underline\\sigma >` ``sigma_required``.
    margin : float
        :math:`\\underline\\sigma -` ``sigma_required`` (positive when the condition holds).
    radius : float
        Radius of the printed ball of initial errors; 0 if the condition fails or the ball is empty,
        ``inf`` if the region is global (:math:`m_c = 0`).
    p_l, p_u : float
        Eigenvalue bounds of the theorem's :math:`P` used in the radius.
    constants : dict
        Intermediate constants (e.g. Theorem 5's ``a``, ``b``, ``c``, derived and printed).
    notes : tuple of str
        What the user should know about this evaluation.
    """

    theorem: int
    condition_holds: bool
    sigma_required: float
    margin: float
    radius: float
    p_l: float
    p_u: float
    constants: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def region_nonempty(self) -> bool:
        return self.radius > 0


# -- damping terms (module docstring, "Non-scalar K_d") ------------------------------------


def damping_terms(kd, m_f: float) -> tuple[float, float, bool]:
    r"""``(kappa, rho, scalar)`` for the gain ``kd`` (scalar or per joint) and :math:`m_f`.

    :math:`\kappa = \max_j k_j/\sqrt{k_j + m_f}`, :math:`\rho = \sqrt{\min_j k_j + m_f}`;
    ``scalar`` tells whether all :math:`k_j` are equal (then :math:`\kappa = k/\rho`).
    """
    k = np.atleast_1d(np.asarray(kd, dtype=float))
    if k.ndim != 1 or k.size == 0 or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise ValueError(f"kd must be positive (a scalar or one value per joint), got {kd!r}")
    if not (math.isfinite(m_f) and m_f >= 0):
        raise ValueError(f"m_f must be finite and >= 0, got {m_f!r}")
    kappa = float(np.max(k / np.sqrt(k + m_f)))
    rho = math.sqrt(float(k.min()) + m_f)
    return kappa, rho, bool(np.all(k == k[0]))


def _ball(scale: float, bracket: float, m_c: float) -> float:
    """``scale * bracket / m_c``, 0 for an empty ball and ``inf`` for a global one."""
    if not bracket > 0:
        return 0.0
    if m_c == 0:
        return math.inf
    return scale * bracket / m_c


def _result(theorem, sigma, required, radius, p_l, p_u, constants=None, notes=()):
    holds = bool(sigma > required)
    return TheoremBound(
        theorem, holds, float(required), float(sigma - required), float(radius if holds else 0.0),
        float(p_l), float(p_u), dict(constants or {}), tuple(notes),
    )


# -- the theorems --------------------------------------------------------------------------


def theorem1(*, sigma, m_f, m_c, m_l, m_u, m_v, beta=DEFAULT_BETA) -> TheoremBound:
    r"""Theorem 1 (reduced-order observer): :math:`\underline\sigma > m_cm_v + \beta - m_f`;
    radius :math:`\frac{1}{m_c}\sqrt{m_l/m_u}(\underline\sigma + m_f - m_cm_v - \beta)` of :math:`\|\tilde x(0)\|`.
    """
    bracket = sigma + m_f - m_c * m_v - beta
    return _result(1, sigma, m_c * m_v + beta - m_f, _ball(math.sqrt(m_l / m_u), bracket, m_c), m_l, m_u)


def theorem2(*, sigma, m_f, m_c, p_l, p_u, kd, beta=DEFAULT_BETA) -> TheoremBound:
    r"""Theorem 2 (observer + PD): :math:`\underline\sigma > \frac{k_d^2}{4(k_d+m_f)} - m_f + \beta`;
    radius :math:`\frac{1}{m_c}\sqrt{\frac{p_l}{3p_u}}(\underline\sigma + m_f - \frac{k_d^2}{4(k_d+m_f)})`.

    ``kd`` is :math:`k_d` or a per-joint diagonal (then :math:`k_d^2/(4(k_d+m_f))` → :math:`\kappa^2/4`).
    """
    kappa, rho, _ = damping_terms(kd, m_f)
    coupling = kappa**2 / 4.0
    bracket = sigma + m_f - coupling
    return _result(2, sigma, coupling - m_f + beta, _ball(math.sqrt(p_l / (3 * p_u)), bracket, m_c), p_l, p_u,
                   {"coupling": coupling})


def theorem3(*, sigma, m_f, m_c, p_l, p_u, kd, m_d, beta=DEFAULT_BETA) -> TheoremBound:
    r"""Theorem 3 (observer + tracking): :math:`\underline\sigma > m_cm_d + \frac{(k_d + m_cm_d)^2}{4(k_d+m_f)} + \beta - m_f`;
    radius :math:`\frac{1}{m_c}\sqrt{\frac{p_l}{3p_u}}(\underline\sigma + m_f - m_cm_d - \frac{(k_d+m_cm_d)^2}{4(k_d+m_f)})`.

    ``kd`` is :math:`k_d` or a per-joint diagonal (fraction → :math:`\tfrac14(\kappa + m_cm_d/\rho)^2`).
    """
    kappa, rho, _ = damping_terms(kd, m_f)
    coupling = (kappa + m_c * m_d / rho) ** 2 / 4.0
    bracket = sigma + m_f - m_c * m_d - coupling
    required = m_c * m_d + coupling + beta - m_f
    return _result(3, sigma, required, _ball(math.sqrt(p_l / (3 * p_u)), bracket, m_c), p_l, p_u,
                   {"coupling": coupling})


def theorem4(*, sigma, m_f, m_c, p_l, p_u, m_v, beta=DEFAULT_BETA) -> TheoremBound:
    r"""Theorem 4 (adaptive observer): :math:`\underline\sigma > m_cm_v + \beta - m_f`;
    radius :math:`\sqrt{p_l/p_u}\,(\frac{1}{m_c}(\underline\sigma + m_f - \beta) - m_v)` of :math:`\|(\tilde x, \tilde a)(0)\|`.
    """
    bracket = sigma + m_f - beta - m_c * m_v
    return _result(4, sigma, m_c * m_v + beta - m_f, _ball(math.sqrt(p_l / p_u), bracket, m_c), p_l, p_u)


def theorem5_constants(*, m_c, m_u, m_f, m_d, kd, which: str = "derived") -> dict:
    r"""Theorem 5's :math:`a, b, c`: ``"derived"`` from (B.6)–(B.8) or as ``"printed"`` in (4.14b–d).

    See the module docstring for the derivation. The printed constants need a
    scalar ``kd``.
    """
    if which == "derived":
        kappa, rho, _ = damping_terms(kd, m_f)
        A = kappa + (m_u + m_c * m_d) / rho
        Bp = m_c / rho
        return {"a": Bp**2 / 4.0, "b": A * Bp / 2.0 + 2.0 * m_c, "c": A**2 / 4.0 + m_c * m_d}
    if which == "printed":
        _, _, scalar = damping_terms(kd, m_f)
        if not scalar:
            raise ValueError("the printed constants of Theorem 5 need a scalar kd (K_d = k_d I)")
        k = float(np.atleast_1d(kd)[0])
        den = k + m_f
        return {
            "a": m_c**2 / den,
            "b": (2 * m_c**2 + m_d + 2 * m_c * (k + m_u)) / den + 2 * m_c,
            "c": (0.25 * (k + m_u) ** 2 + m_c**2 * m_d**2 + 2 * m_c * m_d * (k + m_u)) / den + m_c * m_d,
        }
    raise ValueError(f"which must be 'derived' or 'printed', got {which!r}")


def theorem5(*, sigma, m_f, m_c, m_u, p_l, p_u, kd, m_d, beta=DEFAULT_BETA, constants: str = "derived") -> TheoremBound:
    r"""Theorem 5 (adaptive observer + adaptive controller): (4.14a) and its ball, with ``constants`` a, b, c.

    ``constants="derived"`` (default) uses the re-derived :math:`a, b, c`,
    ``"printed"`` those of (4.14b–d). Both sets are returned in ``constants``
    (the printed one only for a scalar ``kd``).
    """
    abc = theorem5_constants(m_c=m_c, m_u=m_u, m_f=m_f, m_d=m_d, kd=kd, which=constants)
    a, b, c = abc["a"], abc["b"], abc["c"]
    room = sigma + m_f - beta - c  # the ball is non-empty iff room > 0
    required = (c - b**2 / (4 * a) - m_f + beta) if a > 0 else (c - m_f + beta)
    if room <= 0:
        r_plus = 0.0
    elif a > 0:
        r_plus = 2 * room / (math.sqrt(b**2 + 4 * a * room) + b)  # = (sqrt(b^2 + 4a room) - b) / 2a, stably
    elif b > 0:
        r_plus = room / b
    else:
        r_plus = math.inf
    notes = []
    if sigma > required and room <= 0:
        notes.append(
            f"the printed condition (4.14a) holds, but it only makes the roots of (B.10) real: the ball is empty "
            f"unless sigma > c - m_f + beta = {c - m_f + beta:.4g}"
        )
    derived = theorem5_constants(m_c=m_c, m_u=m_u, m_f=m_f, m_d=m_d, kd=kd, which="derived")
    try:
        printed = theorem5_constants(m_c=m_c, m_u=m_u, m_f=m_f, m_d=m_d, kd=kd, which="printed")
    except ValueError:
        printed = None
    info = {"used": constants, "derived": derived, "printed": printed, "sigma_nonempty": c - m_f + beta}
    return _result(5, sigma, required, math.sqrt(p_l / p_u) * r_plus, p_l, p_u, info, notes)


def theorem6(*, sigma, m_f, m_c, p_l, p_u, kb, m_x, m_d) -> TheoremBound:
    r"""Theorem 6 (force observer + contact controller), from Cartesian bounds given as arguments.

    Radius :math:`\frac{1}{m_c}\sqrt{\frac{p_l}{2p_u}}[\underline\sigma + m_f - \frac{(k_b + m_x + m_cm_d)^2}{4(k_b+m_f)} - m_cm_d]`
    of :math:`\|(\dot e, e, \dot{\tilde x})(0)\|`; the condition is that the bracket is positive.

    Parameters
    ----------
    sigma : float
        :math:`\min_q\lambda_{\min}(J^{-T}(KH + HK)J^{-1})/2`.
    m_f : float
        :math:`\min_q\lambda_{\min}(F_x)`.
    m_c : float
        Property 7: :math:`\|J^{-T}C(q, J^{-1}\dot x)J^{-1}\| \le m_c\|\dot x\|`.
    p_l, p_u : float
        Eigenvalue bounds of :math:`\mathrm{diag}(H_x, G, H_x)` over the workspace.
    kb : float or array_like
        :math:`B = k_bI` (a diagonal is handled as :math:`K_d` is, module docstring).
    m_x, m_d : float
        Bounds of :math:`\|H_x\|\|J^{-1}\|\|\dot x_v\|` (times the :math:`\dot J` bound) and of :math:`\|\dot x_v\|`.
    """
    kappa, rho, _ = damping_terms(kb, m_f)
    coupling = (kappa + (m_x + m_c * m_d) / rho) ** 2 / 4.0
    bracket = sigma + m_f - coupling - m_c * m_d
    return _result(6, sigma, coupling + m_c * m_d - m_f, _ball(math.sqrt(p_l / (2 * p_u)), bracket, m_c), p_l, p_u,
                   {"coupling": coupling, "m_x": float(m_x), "m_d": float(m_d), "bracket": float(bracket)})


__all__ = [
    "ADAPTIVE_THEOREMS",
    "JOINT_SPACE_THEOREMS",
    "DEFAULT_BETA",
    "DEFAULT_GAMMA",
    "ERROR_VECTORS",
    "NEEDS",
    "THEOREMS",
    "TITLES",
    "TheoremBound",
    "damping_terms",
    "theorem1",
    "theorem2",
    "theorem3",
    "theorem4",
    "theorem5",
    "theorem5_constants",
    "theorem6",
]
